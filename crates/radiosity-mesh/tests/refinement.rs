//! Adaptive refinement: counts after splits, the hierarchy, and the conforming display
//! triangulation (no T-vertex) for quads and triangles, inside a polygon and across welds.

mod support;

use glam::Vec3;
use radiosity_mesh::{ElementId, Mesh, PatchId};
use support::*;

/// The unit square at element size 1/n (one patch): an n × n grid.
fn square(n: usize) -> Mesh {
    let s = unit_square(sizes(1.0, 1.0 / n as f32));
    Mesh::from_scene(&s).expect("meshes")
}

/// The element whose centre is nearest `p`.
fn element_at(mesh: &Mesh, p: Vec3) -> ElementId {
    let (i, _) = mesh
        .leaves()
        .iter()
        .map(|&e| (e, mesh.element_centres()[e.index()].distance(p)))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .expect("elements");
    i
}

/// Interior edges of a planar region used by exactly two triangles, and no others used other
/// than once: counted directly, independent of `validate`.
fn edge_uses(mesh: &Mesh) -> std::collections::HashMap<(u32, u32), usize> {
    let mut uses = std::collections::HashMap::new();
    for t in &mesh.display().triangles {
        for k in 0..3 {
            let (a, b) = (t[k].0, t[(k + 1) % 3].0);
            *uses.entry((a.min(b), a.max(b))).or_insert(0) += 1;
        }
    }
    uses
}

fn on_square_boundary(mesh: &Mesh, (a, b): (u32, u32)) -> bool {
    let (p, q) = (mesh.positions()[a as usize], mesh.positions()[b as usize]);
    let on = |f: fn(Vec3) -> f32, c: f32| (f(p) - c).abs() < 1e-6 && (f(q) - c).abs() < 1e-6;
    on(|v| v.x, 0.0) || on(|v| v.x, 1.0) || on(|v| v.y, 0.0) || on(|v| v.y, 1.0)
}

#[test]
fn refining_one_quad_keeps_the_display_conforming() {
    let n = 6;
    let mut mesh = square(n);
    let e = element_at(
        &mesh,
        Vec3::new(0.5 + 0.5 / n as f32, 0.5 + 0.5 / n as f32, 0.0),
    );
    let report = mesh.refine(&[e]).expect("refines");
    mesh.validate().expect("valid");
    assert_eq!(report.split, vec![e]);
    assert_eq!(report.new_elements.len(), 4);
    // Closed forms: 4 children replace 1 leaf; 4 edge midpoints and a centre are new; the 4
    // unsplit neighbours each take 3 triangles (one hanging vertex), the children 2 each.
    assert_eq!(mesh.n_leaves(), n * n + 3);
    assert_eq!(mesh.n_elements(), n * n + 4);
    assert_eq!(mesh.n_vertices(), (n + 1) * (n + 1) + 5);
    assert_eq!(
        mesh.display().triangles.len(),
        2 * (n * n - 5) + 4 * 3 + 4 * 2
    );
    for (edge, count) in edge_uses(&mesh) {
        let want = if on_square_boundary(&mesh, edge) {
            1
        } else {
            2
        };
        assert_eq!(count, want, "edge {edge:?}");
    }
    // The hierarchy.
    let children = mesh.element_children(e).expect("split");
    for c in children {
        assert_eq!(mesh.element_parent(c), Some(e));
        assert!(mesh.is_leaf(c));
        assert_eq!(mesh.element_level()[c.index()], 1);
        assert_eq!(
            mesh.element_patch()[c.index()],
            mesh.element_patch()[e.index()]
        );
    }
    assert!(!mesh.is_leaf(e));
    let children_area: f32 = children
        .iter()
        .map(|c| mesh.element_areas()[c.index()])
        .sum();
    assert!((children_area - mesh.element_areas()[e.index()]).abs() < 1e-7);
    assert!(!mesh.patch_elements(PatchId(0)).contains(&e));
}

#[test]
fn refining_one_triangle_keeps_the_display_conforming() {
    // Right triangle, legs 1, element size 0.3 → ⌈√2/0.3⌉ = 5 divisions: 25 sub-triangles.
    let s = unit_triangle(sizes(2.0, 0.3));
    let mut mesh = Mesh::from_scene(&s).expect("meshes");
    assert_eq!(mesh.n_elements(), 25);
    // An interior "down" triangle: its three neighbours are all inside the polygon.
    let e = element_at(&mesh, Vec3::new(0.4 + 2.0 / 15.0, 0.2 + 2.0 / 15.0, 0.0));
    mesh.refine(&[e]).expect("refines");
    mesh.validate().expect("valid");
    // 3 new midpoints; 3 neighbours get 2 triangles each; 4 children one each.
    assert_eq!(mesh.n_vertices(), 21 + 3);
    assert_eq!(mesh.display().triangles.len(), 25 - 1 - 3 + 3 * 2 + 4);
    let boundary = |mesh: &Mesh, (a, b): (u32, u32)| {
        let (p, q) = (mesh.positions()[a as usize], mesh.positions()[b as usize]);
        let on = |f: &dyn Fn(Vec3) -> f32| f(p).abs() < 1e-6 && f(q).abs() < 1e-6;
        on(&|v| v.x) || on(&|v| v.y) || on(&|v| v.x + v.y - 1.0)
    };
    for (edge, count) in edge_uses(&mesh) {
        assert_eq!(
            count,
            if boundary(&mesh, edge) { 1 } else { 2 },
            "edge {edge:?}"
        );
    }
}

#[test]
fn deep_refinement_next_to_a_coarse_neighbour_stays_conforming() {
    // Split an element, then the child on its left edge twice more: its unsplit neighbour's
    // edge carries 1 + 2 + 4 hanging vertices in the end, and is triangulated to use them all.
    let mut mesh = square(4);
    mesh.set_min_element_size(1e-3).expect("size");
    let mut target = element_at(&mesh, Vec3::new(0.375, 0.375, 0.0));
    for _ in 0..3 {
        let report = mesh.refine(&[target]).expect("refines");
        assert_eq!(report.split.len(), 1);
        // The child at the lower-left corner touches the left neighbour's edge.
        target = report.new_elements[0];
        mesh.validate().expect("valid");
    }
    for (edge, count) in edge_uses(&mesh) {
        assert_eq!(
            count,
            if on_square_boundary(&mesh, edge) {
                1
            } else {
                2
            },
            "edge {edge:?}"
        );
    }
}

#[test]
fn refinement_across_a_welded_edge_shares_the_midpoint() {
    // Two welded unit quads, one element each; split the left one, then the right one: the
    // midpoint of the shared edge is one vertex.
    let polygons = vec![
        polygon(
            &[
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [1.0, 1.0, 0.0],
                [0.0, 1.0, 0.0],
            ],
            0,
        ),
        polygon(
            &[
                [1.0, 0.0, 0.0],
                [2.0, 0.0, 0.0],
                [2.0, 1.0, 0.0],
                [1.0, 1.0, 0.0],
            ],
            0,
        ),
    ];
    let s = scene(
        vec![object("wall", polygons)],
        vec![grey()],
        sizes(1.0, 1.0),
    );
    let mut mesh = Mesh::from_scene(&s).expect("meshes");
    assert_eq!(mesh.n_vertices(), 6);
    mesh.refine(&[ElementId(0)]).expect("refines");
    mesh.validate().expect("valid");
    // The right quad now has a hanging vertex: 3 triangles.
    assert_eq!(mesh.display().triangles.len(), 4 * 2 + 3);
    mesh.refine(&[ElementId(1)]).expect("refines");
    mesh.validate().expect("valid");
    // 6 corners + 7 midpoints (the shared one once) + 2 centres.
    assert_eq!(mesh.n_vertices(), 6 + 7 + 2);
    assert_eq!(mesh.display().triangles.len(), 8 * 2);
}

#[test]
fn refinement_stops_at_the_minimum_size_and_reports_skips() {
    let mut mesh = square(2);
    mesh.set_min_element_size(0.2).expect("size");
    // Element edge 0.5: children 0.25 ≥ 0.2, allowed; grandchildren 0.125 are not.
    let first = mesh.refine(&[ElementId(0), ElementId(0)]).expect("refines");
    assert_eq!(first.split, vec![ElementId(0)]);
    assert_eq!(first.not_leaf, vec![ElementId(0)]);
    let second = mesh.refine(&first.new_elements).expect("refines");
    assert!(second.split.is_empty());
    assert_eq!(second.too_small, first.new_elements);
    assert!(mesh.refine(&[ElementId(99)]).is_err());
    assert!(mesh.set_min_element_size(-1.0).is_err());
    mesh.validate().expect("valid");
}

#[test]
fn refining_many_elements_of_the_cornell_box_stays_valid() {
    let s = cornell_box(radiosity_scene::MeshSettings::default());
    let mut mesh = Mesh::from_scene(&s).expect("meshes");
    // Every seventh leaf, then every fifth of the new ones: neighbours at several levels.
    let picks: Vec<ElementId> = mesh.leaves().iter().copied().step_by(7).collect();
    let report = mesh.refine(&picks).expect("refines");
    assert_eq!(report.split.len(), picks.len());
    let again: Vec<ElementId> = report.new_elements.iter().copied().step_by(5).collect();
    mesh.refine(&again).expect("refines");
    mesh.validate().expect("valid");
    let total: f64 = mesh
        .leaves()
        .iter()
        .map(|e| f64::from(mesh.element_areas()[e.index()]))
        .sum();
    let want: f64 = s.polygons().map(polygon_area).sum();
    assert!((total - want).abs() < 1e-6 * want);
}
