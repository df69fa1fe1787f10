//! The `bake` and `render` commands over the session API: load, configure, solve with
//! progress, write, report.

use std::path::Path;
use std::process::ExitCode;

use anyhow::Context as _;
use radiosity::Session;
use radiosity::display::{
    AtlasLayout, BakeFormat, ImageFormat, InputMesh, OntoObject, RenderOptions,
};
use radiosity::scene::{GltfAsset, Scene, SourceLocation};
use radiosity::solve::{StepReport, StopReason};

use crate::args::{BakeArgs, ColoursArg, LightmapMaterialArg, Onto, RenderArgs, SolveArgs};
use crate::progress::{Progress, interrupted};
use crate::{EXIT_INTERRUPTED, Failure, bad_input, failure};

/// `radiosity bake`.
pub fn bake(args: &BakeArgs) -> Result<ExitCode, Failure> {
    BakeFormat::from_path(&args.output).map_err(bad_input)?;
    if args.colours != ColoursArg::Auto && args.onto != Onto::Input {
        return Err(bad_input(anyhow::anyhow!(
            "--colours applies to --onto input only"
        )));
    }
    let layout = match (args.lightmap, args.lightmap_texel) {
        (Some(size), _) => Some(AtlasLayout::Shared(size)),
        (None, Some(density)) => Some(AtlasLayout::PerObject(density)),
        (None, None)
            if args.lightmap_png || args.lightmap_material != LightmapMaterialArg::Unlit =>
        {
            return Err(bad_input(anyhow::anyhow!(
                "--lightmap-png and --lightmap-material need --lightmap or --lightmap-texel"
            )));
        }
        (None, None) => None,
    };
    if let Some(layout) = layout {
        return bake_lightmap(args, layout);
    }
    if args.onto == Onto::Input {
        return bake_onto_input(args);
    }
    start_workers(&args.solve)?;
    // The whole bake on one worker of the pool, so that the export reuses the memory the
    // solve frees ([`Session::save_bake`]).
    rayon::scope(|_| {
        let scene = load(&args.scene)?;
        let mut session = prepare(scene, &args.scene, &args.solve)?;
        let reason = solve(&mut session, &args.solve)?;
        let written = session
            .save_bake(&args.output, &args.options())
            .context("cannot write the bake");
        finish(&session, &args.solve, reason, &args.output, written)
    })
}

/// `radiosity bake --onto input`: the light on the input's own meshes (a glTF file's as it is
/// written, an OBJ or JSON scene's polygons with their corners as the files share them).
fn bake_onto_input(args: &BakeArgs) -> Result<ExitCode, Failure> {
    require_glb(&args.output, "--onto input")?;
    start_workers(&args.solve)?;
    rayon::scope(|_| {
        let scene = load(&args.scene)?;
        let input = match GltfAsset::of_scene_file(&args.scene).map_err(bad_input)? {
            Some(asset) => Input::Gltf(asset),
            None => Input::Mesh(InputMesh::from_scene(&scene)),
        };
        let mut session = prepare(scene, &args.scene, &args.solve)?;
        let reason = solve(&mut session, &args.solve)?;
        let options = args.onto_options();
        let written = match &input {
            Input::Gltf(asset) => session.save_bake_onto_gltf(&args.output, asset, &options),
            Input::Mesh(mesh) => session.save_bake_onto_mesh(&args.output, mesh, &options),
        }
        .context("cannot write the bake");
        if let Ok(objects) = &written {
            summarise_onto(objects, args.solve.quiet);
        }
        finish(
            &session,
            &args.solve,
            reason,
            &args.output,
            written.map(|_| ()),
        )
    })
}

/// `radiosity bake --lightmap SIZE` or `--lightmap-texel L`: the atlases beside the output,
/// and the output a .glb that reads them: a glTF scene's own document, or an OBJ or JSON
/// scene's polygons.
fn bake_lightmap(args: &BakeArgs, layout: AtlasLayout) -> Result<ExitCode, Failure> {
    require_glb(&args.output, "--lightmap")?;
    layout.validate().map_err(bad_input)?;
    start_workers(&args.solve)?;
    rayon::scope(|_| {
        let scene = load(&args.scene)?;
        // A glTF document is kept, hierarchy and all: through its author's lightmap
        // coordinates where it has them, else in charts made for its primitives.
        let asset = GltfAsset::of_scene_file(&args.scene).map_err(bad_input)?;
        let (own_uvs, asset) = match (layout, asset) {
            (AtlasLayout::Shared(size), Some(asset)) if asset.has_lightmap_uvs() => {
                (Some((asset, size)), None)
            }
            (_, asset) => (None, asset),
        };
        let input = match asset {
            Some(asset) => Input::Gltf(asset),
            None if own_uvs.is_none() && args.lightmap_material == LightmapMaterialArg::Moz => {
                return Err(bad_input(anyhow::anyhow!(
                    "{}: --lightmap-material moz keeps the author's glTF materials; this scene has none (use unlit)",
                    args.scene.display()
                )));
            }
            None => Input::Mesh(InputMesh::from_scene(&scene)),
        };
        let mut session = prepare(scene, &args.scene, &args.solve)?;
        let reason = solve(&mut session, &args.solve)?;
        let options = args.lightmap_options();
        if let Some((asset, size)) = own_uvs {
            let written = session
                .save_lightmap_onto_gltf(&args.output, &asset, size, &options)
                .context("cannot write the lightmap");
            if let (Ok((atlas, files)), false) = (&written, args.solve.quiet) {
                eprintln!(
                    "lightmap: the file's own TEXCOORD_1, {size} x {size} texels, {:.3} texels per unit, in {}",
                    atlas.texels_per_unit,
                    files
                        .first()
                        .map_or(String::new(), |f| f.display().to_string())
                );
            }
            return finish(
                &session,
                &args.solve,
                reason,
                &args.output,
                written.map(|_| ()),
            );
        }
        let written = match &input {
            Input::Gltf(asset) => {
                session.save_lightmap_into_gltf(&args.output, asset, layout, &options)
            }
            Input::Mesh(mesh) => session.save_lightmap(&args.output, mesh, layout, &options),
        }
        .context("cannot write the lightmap");
        if let (Ok((lightmap, files)), false) = (&written, args.solve.quiet) {
            let charts: usize = lightmap.atlases.iter().map(|a| a.n_charts).sum();
            let texels: u64 = lightmap
                .atlases
                .iter()
                .map(|a| u64::from(a.image.width()) * u64::from(a.image.height()))
                .sum();
            let covered: u64 = lightmap.atlases.iter().map(|a| a.covered_texels).sum();
            eprintln!(
                "lightmap: {charts} charts in {} atlas(es) of {texels} texels in all, {:.1}% of them covered, {:.3} texels per unit (first atlas), in {}",
                lightmap.atlases.len(),
                100.0 * covered as f64 / texels.max(1) as f64,
                lightmap.atlases.first().map_or(0.0, |a| a.texels_per_unit),
                files
                    .first()
                    .map_or(String::new(), |f| f.display().to_string())
            );
        }
        finish(
            &session,
            &args.solve,
            reason,
            &args.output,
            written.map(|_| ()),
        )
    })
}

/// Refuses an output that is not a `.glb`, which `flag` writes.
fn require_glb(output: &Path, flag: &str) -> Result<(), Failure> {
    if BakeFormat::from_path(output).ok() == Some(BakeFormat::Glb) {
        Ok(())
    } else {
        Err(bad_input(anyhow::anyhow!(
            "{}: {flag} writes a .glb",
            output.display()
        )))
    }
}

/// What `--onto input` bakes onto.
enum Input {
    Gltf(GltfAsset),
    Mesh(InputMesh),
}

/// Says how well the input's meshes hold the solution, and warns where they miss part of it.
fn summarise_onto(objects: &[OntoObject], quiet: bool) {
    for o in objects.iter().filter(|o| o.coverage < 0.99) {
        eprintln!(
            "warning: {}: the solution covers {:.1}% of its input triangles (the rest are not in the scene)",
            o.name,
            100.0 * o.coverage
        );
    }
    let worst = objects
        .iter()
        .max_by(|a, b| a.relative_rms.total_cmp(&b.relative_rms));
    if let (false, Some(worst)) = (quiet, worst) {
        eprintln!(
            "onto input: {} objects, {} vertices; worst relative RMS against the solution {:.2}% ({})",
            objects.len(),
            objects.iter().map(|o| o.vertices).sum::<usize>(),
            100.0 * worst.relative_rms,
            worst.name
        );
    }
}

/// `radiosity render`.
pub fn render(args: &RenderArgs) -> Result<ExitCode, Failure> {
    ImageFormat::from_path(&args.output).map_err(bad_input)?;
    start_workers(&args.solve)?;
    let scene = load(&args.scene)?;
    let camera = args.camera(&scene.camera);
    camera
        .validate(&SourceLocation::named(&args.scene))
        .map_err(bad_input)?;
    let options = RenderOptions {
        camera,
        shading: args.shading,
        supersampling: args.supersampling,
        specular: args.specular,
    };
    options.validate().map_err(bad_input)?;
    let mut session = prepare(scene, &args.scene, &args.solve)?;
    let reason = solve(&mut session, &args.solve)?;
    let image = session
        .render(&options)
        .context("cannot render")
        .map_err(failure)?;
    let written = image
        .save_with(&args.output, &args.image_options())
        .context("cannot write the image");
    finish(&session, &args.solve, reason, &args.output, written)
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

/// Loads the scene and prints its warnings.
fn load(path: &Path) -> Result<Scene, Failure> {
    let scene = Scene::load(path).map_err(bad_input)?;
    for warning in &scene.warnings {
        eprintln!("warning: {warning}");
    }
    Ok(scene)
}

/// Applies the flags, meshes the scene and prepares the solver.
fn prepare(scene: Scene, path: &Path, args: &SolveArgs) -> Result<Session, Failure> {
    let session = args
        .configure(Session::builder(scene))
        .build()
        .with_context(|| format!("cannot prepare {}", path.display()))
        .map_err(bad_input)?;
    let report = session.orientation();
    if let Some(warning) = crate::info::back_light_warning(report) {
        eprintln!("warning: {warning}");
    }
    if !args.quiet && report.faces_flipped() > 0 {
        for o in report.flipped_objects() {
            eprintln!(
                "orientation: {}: {} of {} face(s) turned, {} piece(s) turned round",
                o.name, o.faces_flipped, o.n_faces, o.pieces_flipped
            );
        }
    }
    Ok(session)
}

/// Solves with progress until a stop criterion or Ctrl-C.
fn solve(session: &mut Session, args: &SolveArgs) -> Result<StopReason, Failure> {
    let stop = session.solver().options().stop.unshot_fraction;
    let mut progress = Progress::new(args);
    let mut last: Option<StepReport> = None;
    let reason = if interrupted() {
        StopReason::Cancelled
    } else {
        session
            .solve_with(|step| {
                progress.update(step, stop, false);
                last = Some(step.clone());
                if interrupted() {
                    std::ops::ControlFlow::Break(())
                } else {
                    std::ops::ControlFlow::Continue(())
                }
            })
            .context("solving failed")
            .map_err(failure)?
    };
    if let Some(step) = &last {
        progress.update(step, stop, true);
    }
    progress.clear();
    if !args.quiet {
        let solver = session.solver();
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
    Ok(reason)
}

/// After writing the output (`written`, the bake or the image): its failure, else the
/// `--report` if asked for, then success, or the interrupted exit after saying what was written.
fn finish(
    session: &Session,
    args: &SolveArgs,
    reason: StopReason,
    output: &Path,
    written: anyhow::Result<()>,
) -> Result<ExitCode, Failure> {
    written.map_err(failure)?;
    if let Some(path) = &args.report {
        session
            .report()
            .save(path)
            .context("cannot write the report")
            .map_err(failure)?;
    }
    if reason == StopReason::Cancelled {
        eprintln!(
            "interrupted: wrote the solution so far to {}",
            output.display()
        );
        Ok(ExitCode::from(EXIT_INTERRUPTED))
    } else {
        Ok(ExitCode::SUCCESS)
    }
}
