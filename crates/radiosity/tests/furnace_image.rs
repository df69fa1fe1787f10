//! The furnace rendered end to end: a closed box of reflectance ρ = 0.5 emitting Le = 1
//! everywhere has outgoing radiance L = Le / (1 − ρ) = 2 on every surface, so every pixel of
//! its image must be 2 in the EXR file, in every shading mode but wireframe.

mod support;

use std::ops::ControlFlow;

use radiosity::display::{self, RenderOptions, Shading};
use radiosity::scene::FormFactorMethod;
use radiosity::{Scene, Session};

fn furnace() -> Session {
    let mut scene = Scene::load(support::scene_path("furnace.json")).unwrap();
    scene.mesh.elements = Some(150);
    scene.solver.form_factors = FormFactorMethod::Analytic;
    scene.solver.stop = 1e-6;
    let mut session = Session::new(scene).unwrap();
    session.solve(|_| ControlFlow::Continue(())).unwrap();
    session
}

#[test]
fn the_furnace_exr_is_le_over_one_minus_rho_in_every_pixel() {
    let session = furnace();
    let mut camera = session.scene().camera;
    camera.width = 48;
    camera.height = 48;
    let dir = support::write_files("furnace_image", &[]);
    let mut worst = 0.0f32;
    for shading in [Shading::Constant, Shading::Flat, Shading::Gouraud] {
        let options = RenderOptions {
            shading,
            supersampling: 2,
        };
        let image = session.render(&camera, &options, false);
        let path = dir.join(format!("furnace-{}.exr", shading.name()));
        display::write_exr(&path, &image).unwrap();
        let read = image::open(&path).unwrap().into_rgb32f();
        assert_eq!(read.dimensions(), (48, 48));
        for p in read.pixels() {
            for c in p.0 {
                worst = worst.max((c / 2.0 - 1.0).abs());
            }
        }
        assert!(
            worst < 2e-3,
            "{}: worst relative error {worst}",
            shading.name()
        );
    }
    eprintln!("furnace EXR: worst relative pixel error {worst:.2e}");
}

#[test]
fn wireframe_draws_element_edges_over_black() {
    let session = furnace();
    let mut camera = session.scene().camera;
    camera.width = 64;
    camera.height = 64;
    let options = RenderOptions {
        shading: Shading::Wireframe,
        supersampling: 1,
    };
    let image = session.render(&camera, &options, false);
    let lit = image
        .pixels
        .iter()
        .filter(|p| p.max_element() > 0.0)
        .count();
    // Lines, not surfaces: some pixels, far from all.
    assert!(lit > 64 && lit < 64 * 64 / 2, "{lit} lit pixels");
    assert!(image.pixels.iter().all(|p| p.x == 0.0 || p.x == 1.0));
}
