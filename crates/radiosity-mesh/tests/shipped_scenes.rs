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
        let mut sums = vec![0.0f64; mesh.n_polygons()];
        for &e in mesh.leaves() {
            sums[mesh.element_polygon()[e.index()] as usize] +=
                f64::from(mesh.element_areas()[e.index()]);
        }
        for (i, p) in scene.polygons().enumerate() {
            let want = support::polygon_area(p);
            assert!(
                (sums[i] - want).abs() <= 1e-6 * want,
                "{} polygon {i}: {} vs {want}",
                path.display(),
                sums[i]
            );
        }
    }
}
