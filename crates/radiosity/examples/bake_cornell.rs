//! Bakes the Cornell box to a glTF file with vertex colours and prints the per-object report:
//! `cargo run --release -p radiosity --example bake_cornell [OUT.glb]`.

use std::ops::ControlFlow;
use std::path::{Path, PathBuf};

use radiosity::display::{ExportOptions, Exposure, write_bake};

fn main() -> Result<(), radiosity::Error> {
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let out = std::env::args()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| repo.join("target/cornell_box.glb"));
    let mut scene = radiosity::Scene::load(repo.join("scenes/cornell_box.json"))?;
    // A quick preview: fewer elements and draft form factors than the scene asks for.
    scene.mesh.elements = Some(3000);
    scene.solver.quality = radiosity::scene::Quality::Draft;
    let mut session = radiosity::Session::new(scene)?;
    let stop = session.solve(|step| {
        if step.shots % 100 == 0 {
            eprintln!(
                "{} shots, {:.2}% unshot",
                step.shots,
                100.0 * step.unshot_fraction
            );
        }
        ControlFlow::Continue(())
    })?;
    let bake = session.bake();
    let exposure_scale = Exposure::Auto.scale(&bake);
    write_bake(
        &out,
        &bake,
        &ExportOptions {
            exposure_scale,
            ascii: false,
        },
    )?;
    let report = session.report();
    println!("stopped: {stop:?} after {} shots", report.solver.shots);
    for o in &report.objects {
        let l = o.radiance;
        println!(
            "{:<12} {:>8} elements  radiance ({:.3}, {:.3}, {:.3}) W/(sr m²)",
            o.name, o.n_elements, l.x, l.y, l.z
        );
    }
    println!("wrote {}", out.display());
    Ok(())
}
