//! One scene at 1e-6, 1 and 1e6 scene units gives the same radiosity: nothing in the
//! pipeline depends on the unit of length.

mod support;

use std::ops::ControlFlow;
use std::path::Path;

use glam::DVec3;
use radiosity_scene::{FormFactorMethod, Scene};
use radiosity_solve::Solver;

fn object_means(name: &str, method: FormFactorMethod) -> Vec<DVec3> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../tests/data/odd")
        .join(name);
    let mut scene = Scene::load(path).unwrap();
    scene.solver.form_factors = method;
    let mut solver = Solver::from_scene(&scene).unwrap();
    solver.run(|_| ControlFlow::Continue(())).unwrap();
    support::object_means(&scene, &solver)
}

#[test]
fn radiosity_does_not_depend_on_the_unit_of_length() {
    for method in FormFactorMethod::ALL {
        let unit = object_means("scale_unit.json", method);
        for name in ["scale_tiny.json", "scale_huge.json"] {
            let other = object_means(name, method);
            for (a, b) in unit.iter().zip(&other) {
                let err = ((*a - *b).abs() / a.max(DVec3::splat(1e-9))).max_element();
                assert!(err < 1e-3, "{} {name}: {a} vs {b}", method.name());
            }
        }
    }
}

/// Every patch of the Cornell box is a valid shooter at every mesh size up to 400k elements:
/// at 100k, 35 patches of the (slightly leaning) red wall, 13 mm across at 555 mm from the
/// origin, were refused as not planar (Newell's sums in absolute f32 coordinates).
#[test]
fn every_patch_of_a_fine_mesh_is_a_valid_shooter() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/cornell_box.json");
    let mut scene = Scene::load(path).unwrap();
    for n in [10_000, 100_000, 400_000] {
        scene.mesh.elements = Some(n);
        // Patches of five elements, the smallest shooters a mesh makes (an element target
        // alone keeps the default patches).
        let sizes = radiosity_mesh::MeshSizes::resolve(&scene, &scene.mesh).unwrap();
        let settings = radiosity_scene::MeshSettings {
            patch_size: Some(5.0 * sizes.element_size),
            element_size: Some(sizes.element_size),
            ..scene.mesh
        };
        let mesh = radiosity_mesh::Mesh::from_scene_with(&scene, &settings).unwrap();
        assert!(mesh.n_patches() as f64 >= mesh.n_elements() as f64 / 30.0);
        for p in 0..mesh.n_patches() {
            let corners = mesh.patch_corners(radiosity_mesh::PatchId(p as u32));
            if let Err(e) = radiosity_formfactor::Shooter::new(p as u32, corners, false) {
                panic!("{n} elements, patch {p} ({corners:?}): {e}");
            }
        }
    }
}
