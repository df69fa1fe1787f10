//! Meshing against closed forms: grid counts, area conservation, default and targeted sizes,
//! the memory guard, and degenerate scales and shapes.

mod support;

use radiosity_mesh::{Error, Mesh, Mesher};
use radiosity_scene::MeshSettings;
use support::*;

#[test]
fn unit_square_grid_counts_are_closed_form() {
    // Patch 0.5, element 0.25 on a unit square: 2 × 2 patches of 2 × 2 elements, a 4 × 4 grid.
    for (patch, element, n_p, n_e) in [
        (0.5, 0.25, 2, 4),
        (1.0, 0.3, 1, 4),
        (0.34, 0.1, 3, 12),
        (2.0, 2.0, 1, 1),
    ] {
        let s = unit_square(sizes(patch, element));
        let mesh = meshed(&s);
        assert_eq!(
            mesh.n_patches(),
            n_p * n_p,
            "patch {patch} element {element}"
        );
        assert_eq!(mesh.n_elements(), n_e * n_e);
        assert_eq!(mesh.n_vertices(), (n_e + 1) * (n_e + 1));
        for p in 0..mesh.n_patches() {
            let pid = radiosity_mesh::PatchId(p as u32);
            assert_eq!(mesh.patch_elements(pid).len(), (n_e / n_p) * (n_e / n_p));
            assert_eq!(mesh.patch_corners(pid).len(), 4);
        }
    }
}

#[test]
fn rectangle_grid_keeps_cells_near_square() {
    // 3 × 1 at element size 0.5 (patch 1): 6 × 2 elements of 0.5 × 0.5, 7 × 3 vertices.
    let s = scene(
        vec![object(
            "strip",
            vec![polygon(
                &[
                    [0.0, 0.0, 0.0],
                    [3.0, 0.0, 0.0],
                    [3.0, 1.0, 0.0],
                    [0.0, 1.0, 0.0],
                ],
                0,
            )],
        )],
        vec![grey()],
        sizes(1.0, 0.5),
    );
    let mesh = meshed(&s);
    assert_eq!(mesh.n_patches(), 3);
    assert_eq!(mesh.n_elements(), 12);
    assert_eq!(mesh.n_vertices(), 7 * 3);
    for e in 0..mesh.n_elements() {
        assert!((mesh.element_areas()[e] - 0.25).abs() < 1e-6);
    }
}

#[test]
fn triangle_subdivision_is_regular() {
    // Right triangle with legs 1 at element size 0.26: longest edge √2 → 6 divisions per edge,
    // 36 sub-triangles, (6 + 1)(6 + 2)/2 = 28 vertices, each sub-triangle 1/36 of the area.
    let s = unit_triangle(sizes(0.5, 0.26));
    let mesh = meshed(&s);
    // Patches: ⌈√2 / 0.5⌉ = 3 per edge → 9 patch triangles, each ⌈(√2/3)/0.26⌉ = 2 → 4 elements.
    assert_eq!(mesh.n_patches(), 9);
    assert_eq!(mesh.n_elements(), 36);
    assert_eq!(mesh.n_vertices(), 28);
    for e in 0..mesh.n_elements() {
        assert!((f64::from(mesh.element_areas()[e]) - 0.5 / 36.0).abs() < 1e-7);
    }
    for p in 0..mesh.n_patches() {
        assert_eq!(
            mesh.patch_elements(radiosity_mesh::PatchId(p as u32)).len(),
            4
        );
    }
}

#[test]
fn hexagon_is_fanned_around_its_centre() {
    // A regular hexagon of circumradius 1 at a size above its edges: 6 fan triangles, one
    // element each, 7 vertices (6 corners and the centre).
    let v: Vec<[f32; 3]> = (0..6)
        .map(|k| {
            let a = std::f32::consts::TAU * k as f32 / 6.0;
            [a.cos(), a.sin(), 0.0]
        })
        .collect();
    let s = scene(
        vec![object("hex", vec![polygon(&v, 0)])],
        vec![grey()],
        sizes(1.5, 1.5),
    );
    let mesh = meshed(&s);
    assert_eq!(mesh.n_elements(), 6);
    assert_eq!(mesh.n_vertices(), 7);
    assert_area_conserved(&s, &mesh, "");
}

#[test]
fn cornell_box_conserves_area_and_gets_the_default_counts() {
    let s = cornell_box(MeshSettings::default());
    let mesh = meshed(&s);
    assert_area_conserved(&s, &mesh, "");
    let (n_p, n_e) = (mesh.n_patches() as f64, mesh.n_elements() as f64);
    assert!(
        (n_e / 10_000.0 - 1.0).abs() <= 0.1,
        "{n_e} elements, about 10,000 expected"
    );
    assert!(
        (n_p / 500.0 - 1.0).abs() <= 0.2,
        "{n_p} patches, about 500 expected"
    );
    // Every element and patch is within the sizes (edges; the slack is 1e-6).
    let sizes = *mesh.sizes();
    for e in 0..mesh.n_elements() {
        assert!(
            mesh.element_longest_edge(radiosity_mesh::ElementId(e as u32))
                <= sizes.element_size * 1.00001
        );
    }
}

#[test]
fn furnace_box_conserves_area() {
    for element in [0.1, 0.07, 0.5] {
        let s = furnace_box(1.0, sizes(0.5, element));
        let mesh = meshed(&s);
        assert_area_conserved(&s, &mesh, "");
        let total: f64 = mesh.element_areas().iter().map(|&a| f64::from(a)).sum();
        assert!((total - 6.0).abs() < 6e-6, "total {total}");
        // Faces meet at 90°: no vertex is shared between faces, 6 separate (n+1)² grids, with
        // n = 2 patches of ⌈0.5 / element⌉ elements along each edge.
        let n = 2 * (0.5f64 / f64::from(element) * (1.0 - 1e-6)).ceil() as usize;
        assert_eq!(
            mesh.n_vertices(),
            6 * (n + 1) * (n + 1),
            "element {element}"
        );
    }
}

#[test]
fn element_target_is_met_within_a_quarter() {
    let s = cornell_box(MeshSettings::default());
    for target in [200u32, 1_000, 5_000, 10_000, 50_000, 200_000] {
        let settings = MeshSettings {
            elements: Some(target),
            ..Default::default()
        };
        let mesher = Mesher::new(&s, &settings).expect("welds");
        let sizes = mesher.resolve_sizes().expect("reachable");
        let estimate = mesher.estimate(&sizes);
        let mesh = mesher.build(&sizes).expect("meshes");
        assert_eq!(
            mesh.n_elements() as u128,
            estimate.n_elements,
            "the estimate is exact"
        );
        assert_eq!(mesh.n_vertices() as u128, estimate.n_vertices);
        assert_eq!(mesh.n_patches() as u128, estimate.n_patches);
        let ratio = mesh.n_elements() as f64 / f64::from(target);
        assert!(
            (0.75..=1.25).contains(&ratio),
            "target {target}: {} elements",
            mesh.n_elements()
        );
    }
}

#[test]
fn unreachable_target_is_refused() {
    // 17 polygons need at least 17 elements.
    let s = cornell_box(MeshSettings {
        elements: Some(5),
        ..Default::default()
    });
    match Mesh::from_scene(&s) {
        Err(Error::ElementTargetUnreachable { target: 5, nearest }) => assert!(nearest >= 17),
        other => panic!("expected an unreachable target, got {other:?}"),
    }
    let zero = cornell_box(MeshSettings {
        elements: Some(0),
        ..Default::default()
    });
    assert!(matches!(
        Mesh::from_scene(&zero),
        Err(Error::ZeroElementTarget)
    ));
}

#[test]
fn huge_requests_are_refused_before_allocating() {
    // A 5 m room at an element size of 1e-9 m: about 1.5e20 elements.
    let s = furnace_box(5.0, sizes(1e-9, 1e-9));
    let err = Mesh::from_scene(&s).expect_err("refused");
    match &err {
        Error::TooLarge {
            n_elements, bytes, ..
        } => {
            // (5 / 1e-9)² per face, six faces, less the 1e-6 slack of each division count.
            let want = 6.0 * (5.0f64 / f64::from(1e-9f32)).powi(2);
            assert!(
                (*n_elements as f64 / want - 1.0).abs() < 1e-5,
                "{n_elements}"
            );
            assert!(*bytes > 50 * *n_elements);
        }
        other => panic!("expected TooLarge, got {other:?}"),
    }
    let message = err.to_string();
    assert!(
        message.starts_with("meshing would create 1499997"),
        "{message}"
    );
    assert!(
        message.contains("bytes") && message.contains("32-bit ids"),
        "{message}"
    );

    // A mesh that fits ids but not a tight memory limit.
    let s = furnace_box(1.0, sizes(0.5, 0.01));
    let mesher = Mesher::new(&s, &s.mesh)
        .expect("welds")
        .with_memory_limit(1 << 20);
    let sizes = mesher.resolve_sizes().expect("sizes");
    assert!(matches!(
        mesher.build(&sizes),
        Err(Error::TooLarge {
            n_elements: 60_000,
            ..
        })
    ));
}

#[test]
fn invalid_settings_are_errors() {
    for bad in [0.0, -1.0, f32::NAN, f32::INFINITY] {
        let s = furnace_box(1.0, sizes(0.5, bad));
        assert!(matches!(
            Mesh::from_scene(&s),
            Err(Error::InvalidSize {
                name: "element_size",
                ..
            })
        ));
    }
    let s = furnace_box(
        1.0,
        MeshSettings {
            smooth_angle_deg: Some(-3.0),
            ..Default::default()
        },
    );
    assert!(matches!(
        Mesh::from_scene(&s),
        Err(Error::InvalidSmoothAngle { .. })
    ));
}

#[test]
fn tiny_and_huge_scales_mesh_alike() {
    let base = Mesh::from_scene(&cornell_box(MeshSettings::default())).expect("meshes");
    for factor in [1e-6f32, 1e6] {
        let s = scaled(cornell_box(MeshSettings::default()), factor);
        let mesh = meshed(&s);
        assert_area_conserved(&s, &mesh, "");
        // The default sizes follow the scene's area, so the counts do not change with scale.
        assert_eq!(mesh.n_elements(), base.n_elements(), "scale {factor}");
        assert_eq!(mesh.n_patches(), base.n_patches());
        assert_eq!(mesh.n_vertices(), base.n_vertices());
    }
}

fn slivers(width: f32, with_floor: bool) -> radiosity_scene::Scene {
    let mut polygons = vec![
        polygon(&[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.5, width, 0.0]], 0),
        polygon(
            &[
                [0.0, 0.0, 1.0],
                [1.0, 0.0, 1.0],
                [1.0, width, 1.0],
                [0.0, width, 1.0],
            ],
            0,
        ),
    ];
    if with_floor {
        polygons.push(polygon(
            &[
                [0.0, -1.0, 0.0],
                [1.0, -1.0, 0.0],
                [1.0, -1.0, 1.0],
                [0.0, -1.0, 1.0],
            ],
            0,
        ));
    }
    scene(
        vec![object("slivers", polygons)],
        vec![grey()],
        MeshSettings::default(),
    )
}

#[test]
fn thin_slivers_beside_a_floor_mesh_and_conserve_area() {
    for width in [1e-2f32, 1e-4, 1e-6] {
        let s = slivers(width, true);
        let mesh = Mesh::from_scene(&s).expect("meshes");
        // The quad sliver keeps one row of cells; the triangle is subdivided regularly.
        mesh.validate().expect("valid");
        assert_area_conserved(&s, &mesh, "");
    }
}

#[test]
fn sliver_only_scenes_do_not_panic() {
    // Alone, slivers have almost no area, so the default element size (from the area) is
    // tiny and the triangle's k² subdivision explodes: refused, or meshed, never a panic.
    for width in [1e-1f32, 1e-3, 1e-6] {
        let s = slivers(width, false);
        let mesher = Mesher::new(&s, &s.mesh)
            .expect("welds")
            .with_memory_limit(64 << 20);
        match mesher
            .resolve_sizes()
            .and_then(|sizes| mesher.build(&sizes))
        {
            Ok(mesh) => mesh.validate().expect("valid"),
            Err(Error::TooLarge { .. }) => {}
            Err(other) => panic!("width {width}: {other}"),
        }
    }
}

#[test]
fn meshing_is_deterministic() {
    let s = cornell_box(MeshSettings::default());
    let (a, b) = (
        Mesh::from_scene(&s).expect("meshes"),
        Mesh::from_scene(&s).expect("meshes"),
    );
    assert_eq!(a.positions(), b.positions());
    assert_eq!(a.element_vertex_ids(), b.element_vertex_ids());
    assert_eq!(a.element_areas(), b.element_areas());
    assert_eq!(a.display(), b.display());
}
