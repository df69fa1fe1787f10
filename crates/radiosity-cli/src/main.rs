//! The `radiosity` command: parse arguments, validate them into settings, call the libraries,
//! report. Nothing here that a library user cannot do (see `radiosity::Session`).
//!
//! Exit codes: 0 success, 1 failure while running (for example an unwritable output), 2 bad
//! input or usage, 130 interrupted by Ctrl-C (after writing the solution so far).

use std::fmt::Write as _;
use std::io::IsTerminal as _;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::Context as _;
use clap::{Args, Parser, Subcommand, ValueEnum};
use glam::Vec3;
use indicatif::{ProgressBar, ProgressStyle};
use radiosity::Session;
use radiosity::display::{
    self, ExportOptions, Exposure, RenderOptions, Shading, Tonemap, write_bake, write_report,
};
use radiosity::scene::{self, FormFactorMethod, LightKind, Quality, Scene};
use radiosity::solve::{StepReport, StopReason};

const EXIT_CODES: &str = "Exit codes: 0 success, 1 failure while running, 2 bad input or \
usage, 130 interrupted (Ctrl-C; the solution so far is written).";

/// Diffuse global illumination by progressive-refinement radiosity.
#[derive(Debug, Parser)]
#[command(name = "radiosity", version, about, long_about = None, after_help = EXIT_CODES)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Solve a scene and bake the light into vertex colours (.glb, .ply or .obj).
    #[command(after_help = EXIT_CODES)]
    Bake(BakeArgs),
    /// Solve a scene and render an image (.exr linear radiance, .png tone mapped).
    #[command(after_help = EXIT_CODES)]
    Render(RenderArgs),
    /// Describe a scene: objects, polygons, area, materials, lights, bounds, warnings.
    Info {
        /// A .json scene or an .obj file.
        scene: PathBuf,
    },
    /// Print the JSON Schema of the scene format (for editors: "$schema" in a scene file).
    Schema,
}

#[derive(Debug, Args)]
struct BakeArgs {
    /// A .json scene or an .obj file.
    scene: PathBuf,
    /// Output file; the format follows the extension: .glb, .ply or .obj (+ .mtl).
    #[arg(short, long, value_name = "OUT")]
    output: PathBuf,
    /// Display colours are radiance × 2^EV (default: brightest non-emitting surface at 1).
    #[arg(long, value_name = "EV", value_parser = finite_f32, allow_negative_numbers = true)]
    exposure: Option<f32>,
    /// PLY only: ASCII instead of binary little-endian.
    #[arg(long)]
    ascii: bool,
    #[command(flatten)]
    solve: SolveArgs,
}

#[derive(Debug, Args)]
struct RenderArgs {
    /// A .json scene or an .obj file.
    scene: PathBuf,
    /// Output image: .exr (linear radiance) or .png (tone mapped sRGB).
    #[arg(short, long, value_name = "IMAGE")]
    output: PathBuf,
    /// Image width in pixels (default: the scene camera's).
    #[arg(long, value_name = "W", value_parser = clap::value_parser!(u32).range(1..=16384))]
    width: Option<u32>,
    /// Image height in pixels (default: the scene camera's).
    #[arg(long, value_name = "H", value_parser = clap::value_parser!(u32).range(1..=16384))]
    height: Option<u32>,
    /// Eye position.
    #[arg(long, value_name = "X,Y,Z", value_parser = vec3, allow_negative_numbers = true)]
    camera_position: Option<Vec3>,
    /// Point looked at.
    #[arg(long, value_name = "X,Y,Z", value_parser = vec3, allow_negative_numbers = true)]
    camera_target: Option<Vec3>,
    /// Up direction.
    #[arg(long, value_name = "X,Y,Z", value_parser = vec3, allow_negative_numbers = true)]
    camera_up: Option<Vec3>,
    /// Vertical field of view, degrees in (0, 180).
    #[arg(long, value_name = "DEG", value_parser = fov)]
    fov_y: Option<f32>,
    /// Shading model.
    #[arg(long, value_enum, default_value_t = ShadingArg::Gouraud)]
    shading: ShadingArg,
    /// Add Phong highlights from lights and emitters (materials with a specular term).
    #[arg(long)]
    specular: bool,
    /// PNG only: pixels are radiance × 2^EV (default: automatic from the image).
    #[arg(long, value_name = "EV", value_parser = finite_f32, allow_negative_numbers = true)]
    exposure: Option<f32>,
    /// PNG only: tone curve.
    #[arg(long, value_enum, default_value_t = TonemapArg::Clamp)]
    tonemap: TonemapArg,
    /// Samples per pixel along each axis (box filter).
    #[arg(long, value_name = "N", default_value_t = 4, value_parser = clap::value_parser!(u32).range(1..=16))]
    supersampling: u32,
    #[command(flatten)]
    solve: SolveArgs,
}

/// Mesh, solver, report and progress flags shared by `bake` and `render`.
#[derive(Debug, Args)]
struct SolveArgs {
    /// Also write per-object means and the solver's numbers as JSON.
    #[arg(long, value_name = "FILE.json")]
    report: Option<PathBuf>,
    /// Form-factor estimator (default: the scene's, else hemicube).
    #[arg(long, value_enum)]
    form_factors: Option<MethodArg>,
    /// Quality preset (default: the scene's, else default).
    #[arg(long, value_enum)]
    quality: Option<QualityArg>,
    /// Stop when unshot power / emitted power is below F, in (0, 1).
    #[arg(long, value_name = "F", value_parser = stop_fraction)]
    stop: Option<f64>,
    /// Stop after N shots.
    #[arg(long, value_name = "N")]
    max_shots: Option<u64>,
    /// Stop after S seconds of shooting.
    #[arg(long, value_name = "S", value_parser = positive_f64)]
    time_limit: Option<f64>,
    /// Largest patch edge, scene units.
    #[arg(long, value_name = "L", value_parser = positive_f32)]
    patch_size: Option<f32>,
    /// Largest element edge, scene units.
    #[arg(long, value_name = "L", value_parser = positive_f32)]
    element_size: Option<f32>,
    /// Target number of elements (sets both sizes when they are not given).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..))]
    elements: Option<u32>,
    /// Worker threads (default: all cores). Results are the same bits on any number.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=1024))]
    threads: Option<u32>,
    /// Seed for every random choice.
    #[arg(long, value_name = "N")]
    seed: Option<u64>,
    /// No progress display.
    #[arg(long)]
    quiet: bool,
    /// Progress as one JSON object per line on stderr instead of a bar.
    #[arg(long, value_enum, value_name = "FORMAT")]
    progress: Option<ProgressArg>,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
enum MethodArg {
    Raycast,
    Hemicube,
    Analytic,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
enum QualityArg {
    Draft,
    Default,
    High,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
enum ShadingArg {
    Constant,
    Flat,
    Gouraud,
    Wireframe,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
enum TonemapArg {
    Clamp,
    Reinhard,
    Aces,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum ProgressArg {
    Json,
}

fn finite_f32(s: &str) -> Result<f32, String> {
    match s.parse::<f32>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(format!("'{s}' is not a finite number")),
    }
}

fn positive_f32(s: &str) -> Result<f32, String> {
    match s.parse::<f32>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!("'{s}' is not a positive number")),
    }
}

fn positive_f64(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!("'{s}' is not a positive number")),
    }
}

fn stop_fraction(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v > 0.0 && v < 1.0 => Ok(v),
        _ => Err(format!("'{s}' must be a number in (0, 1)")),
    }
}

fn fov(s: &str) -> Result<f32, String> {
    match s.parse::<f32>() {
        Ok(v) if v > 0.0 && v < 180.0 => Ok(v),
        _ => Err(format!("'{s}' must be a number of degrees in (0, 180)")),
    }
}

fn vec3(s: &str) -> Result<Vec3, String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    let values: Option<Vec<f32>> = parts
        .iter()
        .map(|p| p.parse::<f32>().ok().filter(|v| v.is_finite()))
        .collect();
    match values {
        Some(v) if v.len() == 3 => Ok(Vec3::new(v[0], v[1], v[2])),
        _ => Err(format!("'{s}' is not three finite numbers X,Y,Z")),
    }
}

/// Exit code for a failure while running.
const EXIT_FAILURE: u8 = 1;
/// Exit code for bad input or usage (clap uses it for usage errors too).
const EXIT_BAD_INPUT: u8 = 2;
/// Exit code after Ctrl-C (128 + SIGINT, as shells report it).
const EXIT_INTERRUPTED: u8 = 130;

/// An error with the exit code it maps to.
struct Failure {
    error: anyhow::Error,
    code: u8,
}

fn bad_input(error: impl Into<anyhow::Error>) -> Failure {
    Failure {
        error: error.into(),
        code: EXIT_BAD_INPUT,
    }
}

fn failure(error: impl Into<anyhow::Error>) -> Failure {
    Failure {
        error: error.into(),
        code: EXIT_FAILURE,
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Bake(args) => bake(&args),
        Command::Render(args) => render(&args),
        Command::Info { scene } => match Scene::load(&scene) {
            Ok(scene) => {
                print!("{}", describe(&scene));
                Ok(ExitCode::SUCCESS)
            }
            Err(e) => Err(bad_input(e)),
        },
        Command::Schema => {
            print!("{}", scene::JSON_SCHEMA);
            Ok(ExitCode::SUCCESS)
        }
    };
    result.unwrap_or_else(|f| fail(&f.error, f.code))
}

/// Prints the whole error chain and returns the exit code.
fn fail(error: &anyhow::Error, code: u8) -> ExitCode {
    eprintln!("error: {error}");
    for cause in error.chain().skip(1) {
        eprintln!("  caused by: {cause}");
    }
    ExitCode::from(code)
}

/// The output's lower-case extension, if it is one of `allowed`.
fn check_extension(path: &Path, allowed: &[&str], what: &str) -> Result<(), Failure> {
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase());
    match ext {
        Some(e) if allowed.contains(&e.as_str()) => Ok(()),
        _ => Err(bad_input(anyhow::anyhow!(
            "{}: unknown {what} format (expected {})",
            path.display(),
            allowed
                .iter()
                .map(|e| format!(".{e}"))
                .collect::<Vec<_>>()
                .join(", ")
        ))),
    }
}

/// Loads the scene, applies the flags, meshes it and prepares the solver.
fn prepare(scene_path: &Path, args: &SolveArgs) -> Result<Session, Failure> {
    let mut scene = Scene::load(scene_path).map_err(bad_input)?;
    for warning in &scene.warnings {
        eprintln!("warning: {warning}");
    }
    let m = &mut scene.mesh;
    if args.patch_size.is_some() || args.element_size.is_some() || args.elements.is_some() {
        // Flags replace the scene's sizes as a whole, so that --elements is not overridden by
        // a size the scene file gives.
        m.patch_size = args.patch_size;
        m.element_size = args.element_size;
        m.elements = args.elements;
    }
    let s = &mut scene.solver;
    if let Some(f) = args.form_factors {
        s.form_factors = match f {
            MethodArg::Raycast => FormFactorMethod::Raycast,
            MethodArg::Hemicube => FormFactorMethod::Hemicube,
            MethodArg::Analytic => FormFactorMethod::Analytic,
        };
    }
    if let Some(q) = args.quality {
        s.quality = match q {
            QualityArg::Draft => Quality::Draft,
            QualityArg::Default => Quality::Default,
            QualityArg::High => Quality::High,
        };
    }
    if let Some(stop) = args.stop {
        s.stop = stop;
    }
    if let Some(n) = args.max_shots {
        s.max_shots = Some(n);
    }
    if let Some(t) = args.time_limit {
        s.time_limit_s = Some(t);
    }
    if let Some(seed) = args.seed {
        s.seed = seed;
    }
    Session::new(scene)
        .with_context(|| format!("cannot prepare {}", scene_path.display()))
        .map_err(bad_input)
}

/// The thread pool, with `--threads` workers if given.
fn start_workers(args: &SolveArgs) -> Result<(), Failure> {
    if let Some(n) = args.threads {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n as usize)
            .build_global()
            .context("cannot start the worker threads")
            .map_err(failure)?;
    }
    Ok(())
}

/// Progress on stderr: a bar on a terminal, JSON lines on request, else nothing.
enum Progress {
    Hidden,
    Bar(ProgressBar),
    Json { last: Option<Instant> },
}

/// Bar positions: progress is measured in orders of magnitude of unshot energy, from 1 down
/// to the stop fraction, which progressive refinement crosses at a roughly steady pace.
const BAR_LENGTH: u64 = 1000;

impl Progress {
    fn new(args: &SolveArgs) -> Self {
        if args.progress == Some(ProgressArg::Json) {
            Progress::Json { last: None }
        } else if args.quiet || !std::io::stderr().is_terminal() {
            Progress::Hidden
        } else {
            let bar = ProgressBar::new(BAR_LENGTH);
            bar.set_style(
                ProgressStyle::with_template(
                    "{spinner} [{elapsed_precise}] {bar:30} {msg} (ETA {eta})",
                )
                .expect("a valid template"),
            );
            Progress::Bar(bar)
        }
    }

    fn update(&mut self, step: &StepReport, stop: f64, last: bool) {
        let seconds = step.elapsed.as_secs_f64();
        let rate = if seconds > 0.0 {
            step.shots as f64 / seconds
        } else {
            0.0
        };
        match self {
            Progress::Hidden => {}
            Progress::Bar(bar) => {
                let done = if step.unshot_fraction > 0.0 {
                    (step.unshot_fraction.ln() / stop.ln()).clamp(0.0, 1.0)
                } else {
                    1.0
                };
                bar.set_position((done * BAR_LENGTH as f64) as u64);
                bar.set_message(format!(
                    "{:.3}% unshot, {} shots, {rate:.1} shots/s",
                    100.0 * step.unshot_fraction,
                    step.shots
                ));
            }
            Progress::Json { last: printed } => {
                let due = printed.is_none_or(|t| t.elapsed() >= Duration::from_millis(100));
                if due || last {
                    *printed = Some(Instant::now());
                    eprintln!(
                        "{}",
                        serde_json::json!({
                            "shots": step.shots,
                            "unshot_fraction": step.unshot_fraction,
                            "unshot_percent": 100.0 * step.unshot_fraction,
                            "seconds": seconds,
                            "shots_per_second": rate,
                            "rays": step.rays,
                            "done": last,
                        })
                    );
                }
            }
        }
    }

    fn finish(&self) {
        if let Progress::Bar(bar) = self {
            bar.finish_and_clear();
        }
    }
}

/// Solves with progress until a stop criterion or Ctrl-C; returns whether interrupted.
fn solve(session: &mut Session, args: &SolveArgs) -> Result<bool, Failure> {
    let interrupted = Arc::new(AtomicBool::new(false));
    let flag = interrupted.clone();
    // Once per process: a second call (tests driving main twice) keeps the first handler.
    let _ = ctrlc::set_handler(move || flag.store(true, Ordering::SeqCst));
    let stop = session.solver().options().stop.unshot_fraction;
    let mut progress = Progress::new(args);
    let mut last: Option<StepReport> = None;
    let reason = if interrupted.load(Ordering::SeqCst) {
        StopReason::Cancelled
    } else {
        session
            .solve(|step| {
                progress.update(step, stop, false);
                last = Some(step.clone());
                if interrupted.load(Ordering::SeqCst) {
                    ControlFlow::Break(())
                } else {
                    ControlFlow::Continue(())
                }
            })
            .context("solving failed")
            .map_err(failure)?
    };
    if let Some(step) = &last {
        progress.update(step, stop, true);
    }
    progress.finish();
    let solver = session.solver();
    let interrupted = reason == StopReason::Cancelled;
    if !args.quiet {
        let why = match reason {
            StopReason::Converged => "converged",
            StopReason::MaxShots => "shot limit reached",
            StopReason::TimeLimit => "time limit reached",
            StopReason::Cancelled => "interrupted",
            StopReason::NothingToShoot => "nothing left to shoot",
        };
        eprintln!(
            "{why}: {} shots, {:.3}% unshot, {} patches, {} elements, {:.2} s",
            solver.shots(),
            100.0 * solver.unshot_fraction(),
            solver.mesh().n_patches(),
            solver.mesh().n_leaves(),
            solver.elapsed().as_secs_f64()
        );
    }
    Ok(interrupted)
}

fn write_outputs_report(session: &Session, args: &SolveArgs) -> Result<(), Failure> {
    if let Some(path) = &args.report {
        write_report(path, &session.report())
            .context("cannot write the report")
            .map_err(failure)?;
    }
    Ok(())
}

fn finish(interrupted: bool, output: &Path) -> ExitCode {
    if interrupted {
        eprintln!(
            "interrupted: wrote the solution so far to {}",
            output.display()
        );
        ExitCode::from(EXIT_INTERRUPTED)
    } else {
        ExitCode::SUCCESS
    }
}

fn bake(args: &BakeArgs) -> Result<ExitCode, Failure> {
    check_extension(&args.output, &["glb", "ply", "obj"], "bake")?;
    start_workers(&args.solve)?;
    // The whole bake on one worker of the pool: the memory the solve frees before the export
    // is then in the allocator's pool (arena) that the export allocates from. From the main
    // thread, the export took fresh pages: the 100k bake's peak resident memory was 10% more.
    rayon::scope(|_| {
        let session = prepare(&args.scene, &args.solve)?;
        bake_prepared(args, session)
    })
}

fn bake_prepared(args: &BakeArgs, mut session: Session) -> Result<ExitCode, Failure> {
    let interrupted = solve(&mut session, &args.solve)?;
    // The export needs the solution, not the shooting structures: the peak memory of a bake
    // is the export's on top of what the solve holds.
    session
        .solver_mut()
        .release_shooting_buffers()
        .map_err(failure)?;
    let bake = session.bake();
    let exposure = args.exposure.map_or(Exposure::Auto, Exposure::Ev);
    let options = ExportOptions {
        exposure_scale: exposure.scale(&bake),
        ascii: args.ascii,
    };
    write_bake(&args.output, &bake, &options)
        .context("cannot write the bake")
        .map_err(failure)?;
    drop(bake);
    write_outputs_report(&session, &args.solve)?;
    Ok(finish(interrupted, &args.output))
}

fn render(args: &RenderArgs) -> Result<ExitCode, Failure> {
    check_extension(&args.output, &["exr", "png"], "image")?;
    start_workers(&args.solve)?;
    let mut session = prepare(&args.scene, &args.solve)?;
    let mut camera = session.scene().camera;
    if let Some(p) = args.camera_position {
        camera.position = p;
    }
    if let Some(t) = args.camera_target {
        camera.target = t;
    }
    if let Some(u) = args.camera_up {
        camera.up = u;
    }
    if let Some(f) = args.fov_y {
        camera.fov_y_deg = f;
    }
    if let Some(w) = args.width {
        camera.width = w;
    }
    if let Some(h) = args.height {
        camera.height = h;
    }
    let forward = camera.target - camera.position;
    if forward.length_squared() <= 0.0 {
        return Err(bad_input(anyhow::anyhow!(
            "camera position {} equals its target",
            camera.position
        )));
    }
    if forward.cross(camera.up).length_squared() <= 1e-12 * forward.length_squared() {
        return Err(bad_input(anyhow::anyhow!(
            "camera up {} is parallel to the view direction {}",
            camera.up,
            forward
        )));
    }
    let interrupted = solve(&mut session, &args.solve)?;
    let options = RenderOptions {
        shading: match args.shading {
            ShadingArg::Constant => Shading::Constant,
            ShadingArg::Flat => Shading::Flat,
            ShadingArg::Gouraud => Shading::Gouraud,
            ShadingArg::Wireframe => Shading::Wireframe,
        },
        supersampling: args.supersampling,
    };
    let image = session.render(&camera, &options, args.specular);
    let is_png = args
        .output
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("png"));
    let written = if is_png {
        let scale = args
            .exposure
            .map_or_else(|| display::auto_exposure(&image), f32::exp2);
        let tonemap = match args.tonemap {
            TonemapArg::Clamp => Tonemap::Clamp,
            TonemapArg::Reinhard => Tonemap::Reinhard,
            TonemapArg::Aces => Tonemap::Aces,
        };
        display::write_png(&args.output, &image, scale, tonemap)
    } else {
        display::write_exr(&args.output, &image)
    };
    written.context("cannot write the image").map_err(failure)?;
    write_outputs_report(&session, &args.solve)?;
    Ok(finish(interrupted, &args.output))
}

fn rgb(v: scene::Rgb) -> String {
    format!("({:.4}, {:.4}, {:.4})", v.x, v.y, v.z)
}

fn describe(scene: &Scene) -> String {
    let mut s = String::new();
    let (min, max) = scene.bounds();
    let _ = writeln!(s, "scene      {}", scene.source.display());
    let _ = writeln!(
        s,
        "geometry   {} object(s), {} polygon(s), total area {:.6e} square units",
        scene.objects.len(),
        scene.n_polygons(),
        scene.total_area()
    );
    let _ = writeln!(s, "bounds     min {} max {}", rgb(min), rgb(max));
    let _ = writeln!(s, "\nobjects");
    for o in &scene.objects {
        let mut materials: Vec<&str> = o
            .polygons
            .iter()
            .map(|p| scene.material(p.material).name.as_str())
            .collect();
        materials.sort_unstable();
        materials.dedup();
        let _ = writeln!(
            s,
            "  {:<20} {:>6} polygon(s)  area {:.6e}  material {}",
            o.name,
            o.polygons.len(),
            o.area(),
            materials.join(", ")
        );
    }
    let _ = writeln!(s, "\nmaterials");
    for m in &scene.materials {
        let _ = writeln!(
            s,
            "  {:<20} reflectance {}  emission {}{}{}",
            m.name,
            rgb(m.reflectance),
            rgb(m.emission),
            if m.two_sided { "  two-sided" } else { "" },
            match m.specular {
                Some(sp) => format!("  specular {} ^{}", rgb(sp.color), sp.exponent),
                None => String::new(),
            }
        );
    }
    let _ = writeln!(s, "\nlights");
    if scene.lights.is_empty() {
        let _ = writeln!(s, "  (none besides emissive surfaces)");
    }
    for l in &scene.lights {
        let line = match l.kind {
            LightKind::Point {
                position,
                intensity,
            } => format!(
                "point at {} intensity {} W/sr",
                rgb(position),
                rgb(intensity)
            ),
            LightKind::Spot {
                position,
                direction,
                inner_angle_deg,
                outer_angle_deg,
                intensity,
            } => format!(
                "spot at {} towards {} cone {inner_angle_deg}°–{outer_angle_deg}° intensity {} W/sr",
                rgb(position),
                rgb(direction),
                rgb(intensity)
            ),
            LightKind::Directional {
                direction,
                irradiance,
            } => format!(
                "directional towards {} irradiance {} W/m²",
                rgb(direction),
                rgb(irradiance)
            ),
        };
        let _ = writeln!(s, "  {:<20} {line}", l.name);
    }
    let emitted = scene.surface_emitted_power();
    let _ = writeln!(
        s,
        "  emissive surfaces emit ({:.6e}, {:.6e}, {:.6e}) W (with the scene in metres)",
        emitted.x, emitted.y, emitted.z
    );
    let c = &scene.camera;
    let _ = writeln!(
        s,
        "\ncamera     at {} looking at {} up {} fov_y {}° {}×{}",
        rgb(c.position),
        rgb(c.target),
        rgb(c.up),
        c.fov_y_deg,
        c.width,
        c.height
    );
    let m = &scene.mesh;
    let opt = |v: Option<f32>| v.map_or("auto".to_owned(), |v| format!("{v}"));
    let _ = writeln!(
        s,
        "mesh       patch size {}, element size {}, elements {}, smooth angle {}°",
        opt(m.patch_size),
        opt(m.element_size),
        m.elements.map_or("auto".to_owned(), |n| n.to_string()),
        m.smooth_angle_deg
            .unwrap_or(scene::MeshSettings::DEFAULT_SMOOTH_ANGLE_DEG)
    );
    let v = &scene.solver;
    let _ = writeln!(
        s,
        "solver     {} form factors, {} quality, stop {:e}, seed {}, overshoot {}{}{}",
        v.form_factors.name(),
        v.quality.name(),
        v.stop,
        v.seed,
        if v.overshoot { "on" } else { "off" },
        v.max_shots
            .map_or(String::new(), |n| format!(", at most {n} shots")),
        v.time_limit_s
            .map_or(String::new(), |t| format!(", at most {t} s"))
    );
    let _ = writeln!(s, "\nwarnings   {}", scene.warnings.len());
    for w in &scene.warnings {
        let _ = writeln!(s, "  {w}");
    }
    s
}
