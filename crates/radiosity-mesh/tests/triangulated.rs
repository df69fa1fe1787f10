//! Meshing does not depend on how the input was triangulated: the two coplanar triangles of a
//! quad mesh as the quad (closed-form lattice counts), whichever diagonal split it and wherever
//! its corners start, and pairs that are not one flat convex quad of one object stay apart.

mod support;

use std::path::Path;

use radiosity_mesh::Mesh;
use radiosity_scene::{MeshSettings, Polygon, Scene};
use support::*;

/// The rectangle [0, w] × [0, h] in z = 0 split along the diagonal from corner `first` (0 or 1
/// of the counter-clockwise corners), each triangle's corners rotated by `rotate`.
fn split_rectangle(w: f32, h: f32, first: usize, rotate: usize) -> Vec<Polygon> {
    let c = [[0.0, 0.0, 0.0], [w, 0.0, 0.0], [w, h, 0.0], [0.0, h, 0.0]];
    let (a, b) = (first, first + 2);
    let triangles = [[a, a + 1, b], [b, (b + 1) % 4, a]];
    triangles
        .iter()
        .map(|t| {
            let corners: Vec<[f32; 3]> = (0..3).map(|k| c[t[(k + rotate) % 3] % 4]).collect();
            polygon(&corners, 0)
        })
        .collect()
}

fn one_object(polygons: Vec<Polygon>, mesh: MeshSettings) -> Scene {
    scene(vec![object("wall", polygons)], vec![grey()], mesh)
}

#[test]
fn a_split_rectangle_meshes_as_the_rectangle() {
    // 3 × 2 with patches of 1 and elements of 0.25: 3·2 patches, 12·8 elements, 13·9 vertices.
    for first in 0..2 {
        for rotate in 0..3 {
            let s = one_object(split_rectangle(3.0, 2.0, first, rotate), sizes(1.0, 0.25));
            let mesh = meshed(&s);
            let what = format!("diagonal from corner {first}, corners rotated by {rotate}");
            assert_eq!(mesh.n_polygons(), 1, "{what}");
            assert_eq!(mesh.polygon_inputs(0), &[0, 1], "{what}");
            assert_eq!(mesh.n_patches(), 3 * 2, "{what}");
            assert_eq!(mesh.n_elements(), 12 * 8, "{what}");
            assert_eq!(mesh.n_vertices(), 13 * 9, "{what}");
            assert_area_conserved(&s, &mesh, &what);
        }
    }
}

#[test]
fn a_tiled_floor_pairs_each_tile_with_itself() {
    // A 4 × 3 floor of unit tiles, each split along one diagonal (alternating, as some exporters
    // do): every triangle also borders coplanar triangles of the neighbouring tiles, and the
    // pairing must still restore the twelve squares (4·3 patches of 2 × 2 elements).
    let mut polygons = Vec::new();
    for i in 0..4 {
        for j in 0..3 {
            for t in split_rectangle(1.0, 1.0, (i + j) % 2, 0) {
                let moved: Vec<[f32; 3]> = t
                    .vertices
                    .iter()
                    .map(|v| [v.x + i as f32, v.y + j as f32, 0.0])
                    .collect();
                polygons.push(polygon(&moved, 0));
            }
        }
    }
    let s = one_object(polygons, sizes(1.0, 0.5));
    let mesh = meshed(&s);
    assert_eq!(mesh.n_polygons(), 12);
    assert_eq!(mesh.n_patches(), 12);
    assert_eq!(mesh.n_elements(), 12 * 4);
    assert_eq!(mesh.n_vertices(), 9 * 7);
    for p in 0..12 {
        let inputs = mesh.polygon_inputs(p);
        assert_eq!(inputs.len(), 2);
        assert_eq!(
            inputs[0] / 2,
            inputs[1] / 2,
            "polygon {p} pairs {inputs:?} across tiles"
        );
    }
    assert_area_conserved(&s, &mesh, "tiled floor");
}

#[test]
fn pairs_that_are_not_one_flat_convex_quad_stay_triangles() {
    let settings = sizes(1.0, 0.5);
    let tri = |c: [[f32; 3]; 3]| polygon(&c, 0);
    // Folded along the diagonal by 10°: not coplanar.
    let z = 0.18;
    let folded = vec![
        tri([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, z]]),
        tri([[1.0, 1.0, z], [0.0, 1.0, 0.0], [0.0, 0.0, 0.0]]),
    ];
    // Coplanar but concave: a dart.
    let dart = vec![
        tri([[0.0, 0.0, 0.0], [2.0, 1.0, 0.0], [0.5, 1.0, 0.0]]),
        tri([[0.5, 1.0, 0.0], [2.0, 1.0, 0.0], [0.0, 2.0, 0.0]]),
    ];
    for (what, polygons) in [("folded", folded), ("dart", dart)] {
        let s = one_object(polygons, settings);
        let mesh = meshed(&s);
        assert_eq!(mesh.n_polygons(), 2, "{what}");
        assert_area_conserved(&s, &mesh, what);
    }
    // The two halves of one rectangle in two objects, or in two materials, stay two.
    let halves = split_rectangle(1.0, 1.0, 0, 0);
    let two_objects = scene(
        vec![
            object("a", vec![halves[0].clone()]),
            object("b", vec![halves[1].clone()]),
        ],
        vec![grey()],
        settings,
    );
    let mut other = halves[1].clone();
    other.material = radiosity_scene::MaterialId(1);
    let two_materials = scene(
        vec![object("a", vec![halves[0].clone(), other])],
        vec![
            grey(),
            material("dark", glam::Vec3::splat(0.2), glam::Vec3::ZERO),
        ],
        settings,
    );
    for (what, s) in [("objects", two_objects), ("materials", two_materials)] {
        let mesh = meshed(&s);
        assert_eq!(mesh.n_polygons(), 2, "two {what}");
        assert_area_conserved(&s, &mesh, what);
    }
}

#[test]
fn a_two_sided_split_rectangle_is_one_quad_each_side() {
    let mut s = one_object(split_rectangle(2.0, 1.0, 1, 0), sizes(1.0, 0.5));
    s.materials[0].two_sided = true;
    let mesh = meshed(&s);
    assert_eq!(mesh.n_polygons(), 2);
    assert_eq!(mesh.n_elements(), 2 * 4 * 2);
    let normals: Vec<f32> = (0..2)
        .map(|p| {
            let e = (0..mesh.n_elements())
                .find(|&e| mesh.element_polygon()[e] as usize == p)
                .expect("elements on both sides");
            mesh.element_normals()[e].z
        })
        .collect();
    assert_eq!(normals, [1.0, -1.0]);
    assert_area_conserved(&s, &mesh, "two-sided");
}

/// The Cornell box as 32 triangles meshes to the counts of the 16-quad file (whose non-planar
/// red wall arrives as two triangles in both), object by object.
#[test]
fn the_cornell_box_as_triangles_meshes_as_its_quads() {
    let scenes = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes");
    let load = |name: &str| {
        let s = Scene::load(scenes.join(name)).expect("loads");
        let mesh = Mesh::from_scene(&s).expect("meshes");
        mesh.validate().expect("valid");
        assert_area_conserved(&s, &mesh, name);
        (s, mesh)
    };
    let (_, quads) = load("cornell_box.obj");
    let (triangles, tri_mesh) = load("cornell_box_triangles.obj");
    assert_eq!(triangles.n_polygons(), 32);
    assert_eq!(tri_mesh.n_polygons(), quads.n_polygons());
    assert_eq!(tri_mesh.n_patches(), quads.n_patches());
    assert_eq!(tri_mesh.n_elements(), quads.n_elements());
    let per_object = |mesh: &Mesh| {
        let mut counts = vec![0usize; triangles.objects.len()];
        for &o in mesh.element_object() {
            counts[o as usize] += 1;
        }
        counts
    };
    assert_eq!(per_object(&tri_mesh), per_object(&quads));
}
