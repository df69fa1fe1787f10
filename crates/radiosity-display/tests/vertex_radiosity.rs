//! Vertex radiosity against closed forms: uniform and linear fields, and a floor under a point
//! light, whose exact radiosity is B(x) = ρ·I·h/d³. Elements take the exact value at their
//! centres (what the solver's light shot gives on a lone floor); the vertices are compared
//! with B at the vertices, and the boundary rules against each other.

use std::sync::Arc;

use glam::{DVec3, Vec3};
use radiosity_display::{Boundary, Solution, SolutionValues};
use radiosity_mesh::Mesh;
use radiosity_scene::{
    Camera, Material, MaterialId, MeshSettings, Object, Polygon, Scene, SolverSettings,
    SourceLocation,
};
use radiosity_solve::{Solver, SolverOptions};

/// Vertex values for per-leaf radiosity `b` on `mesh`.
fn shade(mesh: &Mesh, b: Vec<DVec3>, boundary: Boundary) -> SolutionValues {
    SolutionValues::from_leaf_radiosity(mesh, b, boundary).unwrap()
}

/// A unit square floor (y = 0, facing +y), emitting, meshed into an n × n grid.
fn floor(n: u32) -> (Scene, Mesh) {
    let at = SourceLocation::new(Arc::from(std::path::Path::new("floor.json")), None);
    let mut material = Material::default_grey(at.clone());
    material.emission = Vec3::ONE;
    let scene = Scene {
        objects: vec![Object {
            name: "floor".into(),
            polygons: vec![Polygon {
                vertices: vec![
                    Vec3::new(0.0, 0.0, 0.0),
                    Vec3::new(0.0, 0.0, 1.0),
                    Vec3::new(1.0, 0.0, 1.0),
                    Vec3::new(1.0, 0.0, 0.0),
                ],
                normals: None,
                uvs: None,
                material: MaterialId(0),
                smoothing_group: 0,
                source: at.clone(),
            }],
        }],
        materials: vec![material],
        lights: vec![],
        camera: Camera::framing(Vec3::ZERO, Vec3::ONE),
        mesh: MeshSettings {
            patch_size: Some(1.0),
            element_size: Some(1.0 / n as f32),
            ..Default::default()
        },
        solver: SolverSettings::default(),
        warnings: vec![],
        source: "floor.json".into(),
    };
    let mesh = Mesh::from_scene(&scene).unwrap();
    assert_eq!(mesh.n_leaves(), (n * n) as usize);
    (scene, mesh)
}

fn on_edge(p: Vec3) -> bool {
    p.x == 0.0 || p.x == 1.0 || p.z == 0.0 || p.z == 1.0
}

fn at_centres(mesh: &Mesh, f: impl Fn(Vec3) -> DVec3) -> Vec<DVec3> {
    mesh.leaves()
        .iter()
        .map(|e| f(mesh.element_centres()[e.index()]))
        .collect()
}

#[test]
fn a_uniform_field_interpolates_exactly_with_either_rule() {
    let (_, mesh) = floor(5);
    let b = vec![DVec3::new(1.0, 2.0, 3.0); mesh.n_leaves()];
    for boundary in [Boundary::Mean, Boundary::Extrapolate] {
        let s = shade(&mesh, b.clone(), boundary);
        assert_eq!(s.vertex_radiosity().len(), 36);
        for v in s.vertex_radiosity() {
            assert!((*v - DVec3::new(1.0, 2.0, 3.0)).abs().max_element() < 1e-12);
        }
    }
}

#[test]
fn a_linear_field_is_reproduced_inside_and_by_extrapolation_also_at_the_boundary() {
    let (_, mesh) = floor(6);
    let f = |p: Vec3| DVec3::new(1.0 + 2.0 * p.x as f64, 3.0 - p.z as f64, 2.0);
    let b = at_centres(&mesh, f);
    for boundary in [Boundary::Mean, Boundary::Extrapolate] {
        let v = shade(&mesh, b.clone(), boundary)
            .vertex_radiosity()
            .to_vec();
        let mut checked = 0;
        for (i, p) in mesh.positions().iter().enumerate() {
            if !on_edge(*p) || boundary == Boundary::Extrapolate {
                let err = (v[i] - f(*p)).abs().max_element();
                assert!(err < 1e-5, "{boundary:?} vertex {i} at {p}: {err}");
                checked += 1;
            }
        }
        assert!(checked >= 25);
    }
    // The mean is biased at the boundary: the corner (0, 0) sees only its one element.
    let v = shade(&mesh, b, Boundary::Mean).vertex_radiosity().to_vec();
    let corner = mesh
        .positions()
        .iter()
        .position(|p| *p == Vec3::ZERO)
        .unwrap();
    assert!((v[corner] - f(Vec3::ZERO)).abs().max_element() > 0.1);
}

#[test]
fn bakes_reports_and_render_meshes_carry_radiance_and_emitters() {
    let (scene, mesh) = floor(2);
    let pi = std::f64::consts::PI;
    assert!(
        SolutionValues::from_leaf_radiosity(&mesh, vec![DVec3::ONE; 3], Boundary::Mean).is_err()
    );
    let solver = Solver::new(&scene, mesh, SolverOptions::from_scene(&scene)).unwrap();
    let values = shade(
        solver.mesh(),
        vec![DVec3::splat(pi); 4],
        Boundary::Extrapolate,
    );
    let s = Solution::from_values(&scene, &solver, &values).unwrap();
    let bake = s.bake();
    assert_eq!(bake.objects.len(), 1);
    assert_eq!(bake.objects[0].name, "floor");
    assert_eq!(bake.objects[0].positions.len(), 9);
    assert_eq!(bake.n_triangles(), 8);
    assert!(bake.objects[0].emissive.iter().all(|e| *e));
    for l in &bake.objects[0].radiance {
        assert!((*l - Vec3::ONE).abs().max_element() < 1e-6, "L = B/π");
    }
    let r = s.render_mesh();
    assert_eq!(r.triangles.len(), 8);
    assert!((r.object_radiance[0] - Vec3::ONE).abs().max_element() < 1e-6);
    assert!(
        r.triangle_radiance
            .iter()
            .all(|l| (*l - Vec3::ONE).abs().max_element() < 1e-6)
    );
    let summary = &s.object_summaries()[0];
    assert_eq!(summary.n_elements, 4);
    assert_eq!(summary.materials, ["default"]);
    assert!((summary.area - 1.0).abs() < 1e-6);
    assert!((summary.radiance - DVec3::ONE).abs().max_element() < 1e-12);
}

/// RMS relative error over boundary and interior vertices for one rule.
fn errors(mesh: &Mesh, light: Vec3, boundary: Boundary) -> (f64, f64) {
    let exact = |p: Vec3| {
        let d = light.as_dvec3() - p.as_dvec3();
        0.5 * light.y as f64 / d.length().powi(3)
    };
    let b: Vec<DVec3> = mesh
        .leaves()
        .iter()
        .map(|e| DVec3::splat(exact(mesh.element_centres()[e.index()])))
        .collect();
    let shaded = shade(mesh, b, boundary);
    let (mut edge, mut inner) = ((0.0, 0usize), (0.0, 0usize));
    for (i, p) in mesh.positions().iter().enumerate() {
        let rel = shaded.vertex_radiosity()[i].x / exact(*p) - 1.0;
        let acc = if on_edge(*p) { &mut edge } else { &mut inner };
        acc.0 += rel * rel;
        acc.1 += 1;
    }
    (
        (edge.0 / edge.1 as f64).sqrt(),
        (inner.0 / inner.1 as f64).sqrt(),
    )
}

#[test]
fn extrapolation_is_closer_to_the_closed_form_at_the_boundary() {
    for (n, height) in [(8, 0.5f32), (16, 0.5), (16, 0.25), (32, 0.25)] {
        let (_, mesh) = floor(n);
        let light = Vec3::new(0.3, height, 0.4);
        let (mean_edge, mean_inner) = errors(&mesh, light, Boundary::Mean);
        let (ex_edge, ex_inner) = errors(&mesh, light, Boundary::Extrapolate);
        eprintln!(
            "{n}x{n} light height {height}: boundary RMS relative error mean {mean_edge:.4} \
             extrapolate {ex_edge:.4}; interior {mean_inner:.4} (both rules)"
        );
        assert_eq!(
            mean_inner, ex_inner,
            "the interior does not depend on the rule"
        );
        assert!(
            ex_edge < 0.5 * mean_edge,
            "{n}: extrapolation {ex_edge} vs mean {mean_edge}"
        );
        // Both converge inside as the mesh is refined (second order for a smooth field).
        assert!(mean_inner < 0.05, "{n}: interior {mean_inner}");
    }
}
