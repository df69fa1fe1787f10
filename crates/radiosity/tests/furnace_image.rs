//! The furnace rendered end to end: a closed box of reflectance ρ = 0.5 emitting Le = 1
//! everywhere has outgoing radiance L = Le / (1 − ρ) = 2 on every surface, so every pixel of
//! its image must be 2 in the EXR file, in every shading mode but wireframe.

mod support;

use radiosity::display::{RenderOptions, Shading};
use radiosity::scene::FormFactorMethod;
use radiosity::solve::Stop;
use radiosity::{Scene, Session};

fn furnace() -> Session {
    let scene = Scene::load(support::scene_path("furnace.json")).unwrap();
    let mut session = Session::builder(scene)
        .elements(150)
        .form_factors(FormFactorMethod::Analytic)
        .stop(Stop::below(1e-6))
        .build()
        .unwrap();
    session.solve().unwrap();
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
            ..RenderOptions::new(camera)
        };
        let path = dir.join(format!("furnace-{shading}.exr"));
        session.render(&options).unwrap().save(&path).unwrap();
        let read = image::open(&path).unwrap().into_rgb32f();
        assert_eq!(read.dimensions(), (48, 48));
        for p in read.pixels() {
            for c in p.0 {
                worst = worst.max((c / 2.0 - 1.0).abs());
            }
        }
        assert!(worst < 2e-3, "{shading}: worst relative error {worst}");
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
        ..RenderOptions::new(camera)
    };
    let image = session.render(&options).unwrap();
    let lit = image
        .pixels()
        .iter()
        .filter(|p| p.max_element() > 0.0)
        .count();
    // Lines, not surfaces: some pixels, far from all.
    assert!(lit > 64 && lit < 64 * 64 / 2, "{lit} lit pixels");
    assert!(image.pixels().iter().all(|p| p.x == 0.0 || p.x == 1.0));
}
