//! Every scene shipped in `scenes/` meshes with its own settings, validates, and conserves each
//! polygon's area.

mod support;

use std::path::Path;

use radiosity_mesh::Mesh;

#[test]
fn every_shipped_scene_meshes_and_conserves_area() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes");
    let mut paths: Vec<_> = std::fs::read_dir(&dir)
        .expect("scenes/ exists")
        .map(|entry| entry.expect("readable").path())
        .filter(|p| p.extension().is_some_and(|e| e == "json" || e == "obj"))
        .collect();
    paths.sort();
    assert!(
        paths.iter().any(|p| p.ends_with("cornell_box.json")),
        "the Cornell box ships: {paths:?}"
    );
    for path in &paths {
        let scene = radiosity_scene::Scene::load(path).expect("loads");
        let mesh = Mesh::from_scene(&scene).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        mesh.validate()
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        if path.ends_with("cornell_box.json") {
            // The defaults are calibrated for the Cornell box: about 500 patches and 10,000
            // elements.
            let (n_p, n_e) = (mesh.n_patches() as f64, mesh.n_elements() as f64);
            assert!((n_e / 10_000.0 - 1.0).abs() <= 0.1, "{n_e} elements");
            assert!((n_p / 500.0 - 1.0).abs() <= 0.2, "{n_p} patches");
        }
        println!(
            "{}: {} polygons, {} patches, {} elements, {} vertices",
            path.display(),
            mesh.n_polygons(),
            mesh.n_patches(),
            mesh.n_elements(),
            mesh.n_vertices()
        );
        support::assert_area_conserved(&scene, &mesh, &path.display().to_string());
    }
}
