//! Fuzz target: the whole pipeline on tiny scenes decoded from the input (a closed room, a
//! few polygons, three materials, a light, bounded numbers): JSON → load → mesh (4 to 123
//! elements) → up to eight solver steps → vertex radiosity → a .glb/.ply/.obj bake and a
//! 12×9 image. Errors are fine; panics are bugs. After every step the energy books balance
//! within 1e-6 and B is finite and ≥ 0.
#![no_main]

use libfuzzer_sys::fuzz_target;
use radiosity_display::{
    Boundary, DisplayOptions, ExportOptions, Highlights, RenderOptions, Report, Shaded, Shading,
    SolverSummary, render, write_bake,
};
use radiosity_fuzz::{TinyScene, check_scene, check_solver, scratch};
use radiosity_mesh::Mesh;
use radiosity_scene::Scene;
use radiosity_solve::{Solver, SolverOptions};

fuzz_target!(|tiny: TinyScene| {
    let dir = scratch("pipeline");
    let json = tiny.to_json();
    let Ok(scene) = Scene::from_json_str(&json, dir.join("tiny.json")) else {
        return;
    };
    check_scene(&scene);
    let Ok(mesh) = Mesh::from_scene_with(&scene, &scene.mesh) else {
        return;
    };
    if let Err(e) = mesh.validate() {
        panic!("mesh of a valid scene fails validate(): {e}\n{json}");
    }
    let Ok(mut solver) = Solver::new(&scene, mesh, SolverOptions::from_scene(&scene)) else {
        return;
    };
    if let Err(e) = check_solver(&solver) {
        panic!("before the first step: {e}\n{json}");
    }
    for step in 1..=1 + usize::from(tiny.shots % 8) {
        match solver.step() {
            Ok(Some(report)) => {
                if let Err(e) = check_solver(&solver) {
                    panic!("step {step} ({:?}): {e}\n{json}", report.shot);
                }
            }
            Ok(None) | Err(_) => break,
        }
    }
    let options = DisplayOptions {
        boundary: if tiny.output & 4 == 0 {
            Boundary::Extrapolate
        } else {
            Boundary::Mean
        },
        ambient: tiny.output & 8 == 0,
    };
    let shaded = Shaded::from_solver(&solver, &options);
    let bake = shaded.to_bake(solver.mesh(), &scene);
    for object in &bake.objects {
        for l in &object.radiance {
            assert!(
                l.is_finite() && l.min_element() >= 0.0,
                "baked radiance {l} ({options:?}, ambient {})\n{json}",
                solver.ambient()
            );
        }
    }
    let ext = ["glb", "ply", "ply", "obj"][usize::from(tiny.output % 4)];
    let export = ExportOptions {
        exposure_scale: bake.auto_exposure(),
        ascii: tiny.output % 4 == 2,
    };
    let _ = write_bake(&dir.join(format!("bake.{ext}")), &bake, &export);
    let report = Report {
        objects: shaded.object_summaries(solver.mesh(), &scene),
        solver: SolverSummary::from_solver(&solver),
    };
    let _ = report.to_json();
    let render_mesh = shaded.to_render_mesh(solver.mesh(), &scene);
    let highlights = Highlights::new(&scene, &solver, &shaded);
    let shading = [
        Shading::Constant,
        Shading::Flat,
        Shading::Gouraud,
        Shading::Wireframe,
    ][usize::from(tiny.output / 16 % 4)];
    let image = render(
        &render_mesh,
        &scene.camera,
        &RenderOptions {
            shading,
            supersampling: 1 + u32::from(tiny.output / 64 % 2),
        },
        &|f| highlights.at(f),
    );
    for y in 0..scene.camera.height {
        for x in 0..scene.camera.width {
            let p = image.pixel(x, y);
            assert!(
                p.is_finite() && p.min_element() >= 0.0,
                "pixel ({x}, {y}) = {p} ({shading:?})\n{json}"
            );
        }
    }
});
