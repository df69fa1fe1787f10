//! Bakes the Cornell box to a glTF file with vertex colours and prints the per-object report:
//! `cargo run --release -p radiosity --example bake_cornell [OUT.glb]`.

use std::ops::ControlFlow;

use radiosity::scene::Quality;
use radiosity::{Scene, Session};

fn main() -> Result<(), radiosity::Error> {
    let repo = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let out = std::env::args()
        .nth(1)
        .map_or_else(|| repo.join("target/cornell_box.glb"), Into::into);
    // A quick preview: fewer elements and draft form factors than the scene asks for.
    let scene = Scene::load(repo.join("scenes/cornell_box.json"))?;
    let mut session = Session::builder(scene)
        .elements(3000)
        .quality(Quality::Draft)
        .build()?;
    let stop = session.solve_with(|step| {
        if step.shots % 100 == 0 {
            eprintln!(
                "{} shots, {:.2}% unshot",
                step.shots,
                100.0 * step.unshot_fraction
            );
        }
        ControlFlow::Continue(())
    })?;
    session.save_bake(&out, &Default::default())?;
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
