//! Solves a shipped scene with each form-factor method and compares it with Mitsuba 3's
//! reference (`tests/data/reference/`), writing the numbers `tools/reference/make_validation.py`
//! turns into `docs/validation.md`.
//!
//! ```sh
//! cargo run --release -p radiosity --example validation -- \
//!     scenes/cornell_box.json cornell_box target/validation hemicube raycast:1500 analytic:1500
//! ```
//!
//! Arguments: the scene (relative to the repository root), the reference's folder name, an
//! output folder, then `method[:elements]` for each run. Per run it writes `<scene>_<method>.json`
//! (per-object and per-point comparison, a convergence trace of error against solve time) and
//! `<scene>_<method>.exr` (our render at the reference image's size).

#[path = "../tests/support/reference.rs"]
mod refs;

/// The repository root, for the reference module (the tests' `support::repo`).
fn repo() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

use glam::DVec3;
use radiosity::scene::FormFactorMethod;

fn json_vec(v: DVec3) -> String {
    format!("[{:e}, {:e}, {:e}]", v.x, v.y, v.z)
}

/// Largest |error| over objects and channels, and the RMS over them, of `means` against the
/// reference (objects with zero reference radiosity in a channel are skipped).
fn errors(means: &[DVec3], scene: &radiosity::scene::Scene, r: &refs::Reference) -> (f64, f64) {
    let (mut worst, mut sq, mut n) = (0.0f64, 0.0f64, 0usize);
    for o in &r.objects {
        let ours = means[refs::object_index(scene, &o.name) as usize];
        for c in 0..3 {
            if o.radiosity[c] > 0.0 {
                let e = ours[c] / o.radiosity[c] - 1.0;
                worst = worst.max(e.abs());
                sq += e * e;
                n += 1;
            }
        }
    }
    (worst, (sq / n as f64).sqrt())
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    assert!(
        args.len() >= 4,
        "usage: validation SCENE REFERENCE OUTDIR method[:elements]..."
    );
    let (scene_path, ref_name, out) = (&args[0], &args[1], PathBuf::from(&args[2]));
    std::fs::create_dir_all(&out).unwrap();
    let reference = refs::reference(ref_name);
    let stem = std::path::Path::new(scene_path)
        .file_stem()
        .unwrap()
        .to_string_lossy()
        .into_owned();
    for run in &args[3..] {
        let (name, elements) = match run.split_once(':') {
            Some((m, e)) => (m, Some(e.parse::<u32>().unwrap())),
            None => (run.as_str(), None),
        };
        let method: FormFactorMethod = name.parse().unwrap();
        let scene = refs::scene(scene_path, method, elements);
        let setup = Instant::now();
        let mut solver = refs::solver(&scene);
        let setup_s = setup.elapsed().as_secs_f64();
        let mut trace = String::new();
        let mut next = 0.0;
        loop {
            let t = solver.elapsed().as_secs_f64();
            let done = solver.unshot_fraction() < solver.options().stop.unshot_fraction;
            if t >= next || done {
                let plain = refs::object_means(&scene, &solver, solver.radiosity());
                let ambient = refs::object_means(&scene, &solver, &solver.radiosity_with_ambient());
                let (w, r) = errors(&plain, &scene, &reference);
                let (wa, ra) = errors(&ambient, &scene, &reference);
                if !trace.is_empty() {
                    trace.push_str(",\n");
                }
                write!(
                    trace,
                    "  {{\"seconds\": {t:.4}, \"shots\": {}, \"unshot\": {:e}, \"max_error\": {w:e}, \"rms_error\": {r:e}, \"max_error_ambient\": {wa:e}, \"rms_error_ambient\": {ra:e}}}",
                    solver.shots(),
                    solver.unshot_fraction()
                )
                .unwrap();
                next = (t * 1.15).max(t + 0.05);
            }
            if done || solver.step().unwrap().is_none() {
                break;
            }
        }
        let solve_s = solver.elapsed().as_secs_f64();
        let objects = refs::compare_objects(&scene, &solver, &reference);
        let points = refs::compare_points(&scene, &solver, &reference);
        // Per-face references hold no image.
        let rmse = if reference.image.width > 0 {
            let image = refs::render(&scene, &solver, &reference);
            let mut rgb = image::Rgb32FImage::new(image.width, image.height);
            for (p, v) in rgb.pixels_mut().zip(&image.pixels) {
                p.0 = v.to_array();
            }
            rgb.save(out.join(format!("{stem}_{name}.exr"))).unwrap();
            refs::relative_rmse(&image, &reference.image)
        } else {
            -1.0
        };
        let mut json = String::new();
        writeln!(json, "{{\"scene\": \"{scene_path}\", \"method\": \"{name}\", \"elements\": {}, \"patches\": {}, \"shots\": {}, \"setup_seconds\": {setup_s:.3}, \"solve_seconds\": {solve_s:.3}, \"render_relative_rmse\": {rmse:e}, \"reference_image_noise\": {:e},",
            solver.leaves().len(), solver.mesh().n_patches(), solver.shots(), if reference.image_noise.is_nan() { -1.0 } else { reference.image_noise }).unwrap();
        writeln!(json, "\"objects\": [").unwrap();
        let rows: Vec<String> = objects
            .iter()
            .map(|(n, r, o, e, s)| {
                format!(
                    "  {{\"name\": \"{n}\", \"reference\": {}, \"ours\": {}, \"error\": {}, \"relative_standard_error\": {}}}",
                    json_vec(*r),
                    json_vec(*o),
                    json_vec(*e),
                    json_vec(*s)
                )
            })
            .collect();
        writeln!(json, "{}\n],", rows.join(",\n")).unwrap();
        let rows: Vec<String> = points
            .iter()
            .zip(&reference.points)
            .map(|((r, o, e), p)| {
                format!(
                    "  {{\"object\": \"{}\", \"reference\": {}, \"ours\": {}, \"error\": {}}}",
                    p.object,
                    json_vec(*r),
                    json_vec(*o),
                    json_vec(*e)
                )
            })
            .collect();
        writeln!(json, "\"points\": [\n{}\n],", rows.join(",\n")).unwrap();
        writeln!(json, "\"convergence\": [\n{trace}\n]}}").unwrap();
        std::fs::write(out.join(format!("{stem}_{name}.json")), json).unwrap();
        let worst_point = points
            .iter()
            .map(|(_, _, e)| e.abs().max_element())
            .fold(0.0, f64::max);
        println!(
            "{stem} {name}: {} leaves, {} shots, solve {solve_s:.1} s, worst object error {:.2}%, worst point {:.2}%, render rel. RMSE {:.2}%",
            solver.leaves().len(),
            solver.shots(),
            objects
                .iter()
                .map(|o| o.3.abs().max_element())
                .fold(0.0, f64::max)
                * 100.0,
            worst_point * 100.0,
            rmse * 100.0
        );
        println!("{}", refs::describe(&objects));
    }
}
