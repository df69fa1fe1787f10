//! glTF input against OBJ input of the same surfaces: `tests/data/gltf/cornell_box_triangles.glb`
//! is Blender 3.4's own glTF export of `scenes/cornell_box_triangles.obj` (made by
//! `tools/export_gltf.py`: Blender's OBJ importer, then its glTF exporter, which writes the
//! y-up conversion as a rotation on every node and the MTL's Ke as emissiveFactor times
//! KHR_materials_emissive_strength). Both solved with the same settings give the same
//! per-object radiosity.

mod support;

use glam::{DVec3, Vec3};
use radiosity::scene::Scene;
use support::reference as refs;

/// Per-object mean radiosity by object name, solved with `settings`' mesh and solver settings.
fn solve(mut scene: Scene, settings: &Scene) -> Vec<(String, DVec3)> {
    scene.solver = settings.solver;
    scene.mesh = settings.mesh;
    let mut solver = refs::solver(&scene);
    refs::run(&mut solver);
    let means = refs::object_means(&scene, &solver, solver.radiosity());
    scene
        .objects
        .iter()
        .map(|o| o.name.clone())
        .zip(means)
        .collect()
}

#[test]
fn blenders_gltf_export_of_the_cornell_box_solves_as_its_obj() {
    let mut obj = refs::scene(
        "scenes/cornell_box_triangles.json",
        radiosity::scene::FormFactorMethod::Hemicube,
        Some(2000),
    );
    // Converged far enough that the stopping point does not show.
    obj.solver.stop = 1e-6;
    let gltf =
        Scene::load(support::repo().join("tests/data/gltf/cornell_box_triangles.glb")).unwrap();
    assert!(gltf.warnings.is_empty(), "{:?}", gltf.warnings);
    assert_eq!(gltf.n_polygons(), obj.n_polygons());
    // The emitter came through as emission, one-sided as in the OBJ.
    let light = gltf.objects.iter().find(|o| o.name == "light").unwrap();
    let lamp = gltf.material(light.polygons[0].material);
    assert!(
        (lamp.emission - Vec3::new(17.0, 12.0, 4.0))
            .abs()
            .max_element()
            < 1e-5
    );
    assert!(!lamp.two_sided);

    // Blender writes the objects in name order. The solution depends on the patches' order
    // at the 1e-3 level (the form factors' seeded sampling follows patch indices), so the
    // glTF's objects are put in the OBJ's order: the same surfaces, numbered the same.
    let mut gltf = gltf;
    let order: Vec<&str> = obj.objects.iter().map(|o| o.name.as_str()).collect();
    gltf.objects
        .sort_by_key(|o| order.iter().position(|n| *n == o.name));
    let ours = solve(gltf, &obj);
    let theirs = solve(obj.clone(), &obj);
    assert_eq!(ours.len(), theirs.len());
    for (name, b_obj) in &theirs {
        // Blender names each node after its OBJ object.
        let (_, b_gltf) = ours
            .iter()
            .find(|(n, _)| n == name)
            .unwrap_or_else(|| panic!("no glTF object {name}"));
        let err = (*b_gltf / *b_obj - DVec3::ONE).abs().max_element();
        eprintln!("{name:12} obj {b_obj:.6} gltf {b_gltf:.6} relative {err:.2e}");
        assert!(err <= 1e-4, "{name}: {b_gltf} against {b_obj}");
    }
}
