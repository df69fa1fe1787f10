//! Fuzz target: the whole pipeline on tiny scenes decoded from the input (a closed room, a
//! few polygons, three materials, a light, bounded numbers): JSON → load → mesh (4 to 123
//! elements) → up to eight solver steps → vertex radiosity → a .glb/.ply/.obj bake and a
//! 12×9 image. Errors are fine; panics are bugs. After every step the energy books balance
//! within 1e-6 and B is finite and ≥ 0.
#![no_main]

use libfuzzer_sys::fuzz_target;
use radiosity_display::{
    BakeOptions, Boundary, DisplayOptions, Exposure, RenderOptions, Shading, Solution,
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
    let solution = match Solution::new(&scene, &solver, &options) {
        Ok(solution) => solution,
        Err(e) => panic!("the solver's own scene is refused: {e}\n{json}"),
    };
    let bake = solution.bake();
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
    let export = BakeOptions {
        exposure: Exposure::Auto,
        ascii: tiny.output % 4 == 2,
    };
    let _ = bake.save_with(dir.join(format!("bake.{ext}")), &export);
    let _ = solution.report().to_json();
    let shading = [
        Shading::Constant,
        Shading::Flat,
        Shading::Gouraud,
        Shading::Wireframe,
    ][usize::from(tiny.output / 16 % 4)];
    let render = RenderOptions {
        shading,
        supersampling: 1 + u32::from(tiny.output / 64 % 2),
        specular: true,
        ..RenderOptions::new(scene.camera)
    };
    let image = match solution.render(&render) {
        Ok(image) => image,
        Err(e) => panic!("a valid scene's camera is refused: {e}\n{json}"),
    };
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
