//! Welding: shared vertices across coplanar polygons and smooth tessellations, none across
//! creases or material boundaries, counted against closed forms.

mod support;

use std::collections::HashSet;

use glam::Vec3;
use radiosity_mesh::Mesh;
use radiosity_scene::MeshSettings;
use support::*;

fn quad_at(origin: [f32; 3], u: [f32; 3], v: [f32; 3], material: u32) -> radiosity_scene::Polygon {
    let (o, u, v) = (Vec3::from(origin), Vec3::from(u), Vec3::from(v));
    polygon(
        &[o.into(), (o + u).into(), (o + u + v).into(), (o + v).into()],
        material,
    )
}

/// Positions that occur at more than one vertex: a welded surface has none.
fn duplicate_positions(mesh: &Mesh) -> usize {
    let mut seen = HashSet::new();
    mesh.positions()
        .iter()
        .filter(|p| !seen.insert(p.to_array().map(f32::to_bits)))
        .count()
}

#[test]
fn a_wall_of_several_quads_is_one_grid() {
    // A 3 × 2 wall of unit quads at element size 0.25 (patch 0.5): one 12 × 8 grid of
    // elements, (12 + 1)(8 + 1) vertices, against 6 · 5² if nothing were shared.
    let mut polygons = Vec::new();
    for j in 0..2 {
        for i in 0..3 {
            polygons.push(quad_at(
                [i as f32, j as f32, 0.0],
                [1.0, 0.0, 0.0],
                [0.0, 1.0, 0.0],
                0,
            ));
        }
    }
    let s = scene(
        vec![object("wall", polygons)],
        vec![grey()],
        sizes(0.5, 0.25),
    );
    let mesh = meshed(&s);
    assert_eq!(mesh.n_elements(), 12 * 8);
    assert_eq!(mesh.n_vertices(), 13 * 9);
    assert_eq!(duplicate_positions(&mesh), 0);
}

#[test]
fn welded_neighbours_are_divided_alike() {
    // A 1 × 1 and a 1 × 0.3 quad share an edge of length 1; divisions along it follow the
    // longer of the two opposite edges in each quad, so the shared edge gets the same count
    // from both sides (no T-vertex): element size 0.25 → 4 along x in both; 4 and 2 rows.
    let polygons = vec![
        quad_at([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], 0),
        quad_at([0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.3, 0.0], 0),
    ];
    let s = scene(
        vec![object("wall", polygons)],
        vec![grey()],
        sizes(1.0, 0.25),
    );
    let mesh = meshed(&s);
    assert_eq!(mesh.n_elements(), 4 * 4 + 4 * 2);
    assert_eq!(mesh.n_vertices(), 5 * (4 + 2 + 1));
}

#[test]
fn welding_spans_objects_of_one_material() {
    let s = scene(
        vec![
            object(
                "left",
                vec![quad_at(
                    [0.0, 0.0, 0.0],
                    [1.0, 0.0, 0.0],
                    [0.0, 1.0, 0.0],
                    0,
                )],
            ),
            object(
                "right",
                vec![quad_at(
                    [1.0, 0.0, 0.0],
                    [1.0, 0.0, 0.0],
                    [0.0, 1.0, 0.0],
                    0,
                )],
            ),
        ],
        vec![grey()],
        sizes(0.5, 0.25),
    );
    let mesh = meshed(&s);
    assert_eq!(mesh.n_vertices(), 9 * 5);
    // Elements still report their own object.
    let on_right = mesh.element_object().iter().filter(|&&o| o == 1).count();
    assert_eq!(on_right, 16);
}

#[test]
fn no_welding_across_a_right_angle() {
    // An L of two unit quads meeting at 90° along x = 1: two separate 4 × 4 grids.
    let polygons = vec![
        quad_at([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0], 0),
        quad_at([1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0], 0),
    ];
    let s = scene(vec![object("l", polygons)], vec![grey()], sizes(0.5, 0.25));
    let mesh = meshed(&s);
    assert_eq!(mesh.n_vertices(), 2 * 5 * 5);
    assert_eq!(
        duplicate_positions(&mesh),
        5,
        "the crease's 5 positions exist twice"
    );
}

#[test]
fn a_shallow_bend_welds_below_the_smoothing_angle_only() {
    // Two unit quads bent by 20° along their shared edge: smooth at the default 30°, a crease
    // at 10°.
    let (c, s20) = (20f32.to_radians().cos(), 20f32.to_radians().sin());
    let polygons = || {
        vec![
            quad_at([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], 0),
            quad_at([1.0, 0.0, 0.0], [c, 0.0, -s20], [0.0, 1.0, 0.0], 0),
        ]
    };
    let smooth = scene(
        vec![object("bend", polygons())],
        vec![grey()],
        sizes(0.5, 0.25),
    );
    let mesh = meshed(&smooth);
    assert_eq!(mesh.n_vertices(), 9 * 5);
    // The shared vertices' normals bisect the bend: 10° from each face.
    let seam = mesh
        .positions()
        .iter()
        .position(|p| (*p - Vec3::new(1.0, 0.5, 0.0)).length() < 1e-6)
        .expect("seam vertex");
    let n = mesh.vertex_normals()[seam];
    assert!(
        (n.angle_between(Vec3::Z).to_degrees() - 10.0).abs() < 1e-3,
        "{n}"
    );

    let sharp = scene(
        vec![object("bend", polygons())],
        vec![grey()],
        MeshSettings {
            smooth_angle_deg: Some(10.0),
            ..sizes(0.5, 0.25)
        },
    );
    let mesh = meshed(&sharp);
    assert_eq!(mesh.n_vertices(), 2 * 5 * 5);
}

#[test]
fn no_welding_across_a_material_boundary() {
    let polygons = vec![
        quad_at([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], 0),
        quad_at([1.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], 1),
    ];
    let s = scene(
        vec![object("wall", polygons)],
        vec![
            grey(),
            material("red", Vec3::new(0.6, 0.1, 0.1), Vec3::ZERO),
        ],
        sizes(0.5, 0.25),
    );
    let mesh = meshed(&s);
    assert_eq!(mesh.n_vertices(), 2 * 5 * 5);
    assert_eq!(mesh.element_reflectance()[0], Vec3::splat(0.5));
    assert_eq!(
        *mesh.element_reflectance().last().expect("elements"),
        Vec3::new(0.6, 0.1, 0.1)
    );
}

#[test]
fn a_smooth_sphere_shares_its_vertices() {
    let (n_lon, n_lat) = (16, 8);
    // Coarse (one element per polygon): the polyhedron's own vertices, each once.
    let coarse = uv_sphere(1.0, n_lon, n_lat, true, sizes(2.0, 2.0));
    let mesh = meshed(&coarse);
    assert_eq!(mesh.n_elements(), n_lon * n_lat);
    assert_eq!(mesh.n_vertices(), n_lon * (n_lat - 1) + 2);
    // Shading normals are the given ones: the exact sphere normals.
    for (p, n) in mesh.positions().iter().zip(mesh.vertex_normals()) {
        assert!(p.normalize().dot(*n) > 1.0 - 1e-6);
    }

    // Fine: still one closed surface, no position twice, every display edge used twice and
    // Euler's V − E + F = 2.
    for normals in [true, false] {
        let fine = uv_sphere(1.0, n_lon, n_lat, normals, sizes(0.3, 0.1));
        let mesh = meshed(&fine);
        assert_eq!(duplicate_positions(&mesh), 0, "normals {normals}");
        let display = mesh.display();
        let mut edges = HashSet::new();
        for t in &display.triangles {
            for k in 0..3 {
                let (a, b) = (t[k].0, t[(k + 1) % 3].0);
                edges.insert((a.min(b), a.max(b)));
            }
        }
        let (v, e, f) = (
            mesh.n_vertices() as i64,
            edges.len() as i64,
            display.triangles.len() as i64,
        );
        assert_eq!(2 * e, 3 * f, "every edge is shared by two triangles");
        assert_eq!(v - e + f, 2, "a sphere's Euler characteristic");
    }
}

#[test]
fn a_faceted_sphere_keeps_its_facets() {
    // Vertex normals that differ at a shared corner (flat shading written out) mean a crease:
    // each facet keeps its own vertices.
    let mut s = uv_sphere(1.0, 8, 4, true, sizes(4.0, 4.0));
    for p in &mut s.objects[0].polygons {
        let n = p.normal();
        p.normals = Some(vec![n; p.vertices.len()]);
    }
    let mesh = meshed(&s);
    let corners: usize = s.polygons().map(|p| p.vertices.len()).sum();
    assert_eq!(mesh.n_vertices(), corners);
}

#[test]
fn smoothing_groups_decide_when_normals_are_absent() {
    // A cube whose faces share smoothing group 1 is smooth (as OBJ says); with group 0 the
    // 90° edges are creases.
    let mut s = furnace_box(1.0, sizes(2.0, 2.0));
    let creased = Mesh::from_scene(&s).expect("meshes");
    assert_eq!(creased.n_vertices(), 24);
    for p in &mut s.objects[0].polygons {
        p.smoothing_group = 1;
    }
    let smooth = meshed(&s);
    assert_eq!(smooth.n_vertices(), 8);
}
