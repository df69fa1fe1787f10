//! Adaptive refinement: at the same element count, sharper shadows than a uniform mesh,
//! against an independent truth; and the books stay balanced.

use std::f64::consts::PI;
use std::path::Path;

use glam::{DVec3, Vec3};
use radiosity_formfactor::{FormFactors, Method, MethodKind, Receivers, Shooter};
use radiosity_mesh::Mesh;
use radiosity_scene::{MeshSettings, Scene};
use radiosity_solve::{RefineOptions, Shot, Solver, SolverOptions};

fn cornell() -> Scene {
    Scene::load(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/cornell_box.json"))
        .unwrap()
}

fn solver(scene: &Scene, elements: u32) -> Solver {
    let mesh = Mesh::from_scene_with(
        scene,
        &MeshSettings {
            elements: Some(elements),
            ..MeshSettings::default()
        },
    )
    .unwrap();
    let mut o = SolverOptions::from_scene(scene);
    o.method = Method::new(MethodKind::Analytic);
    Solver::new(scene, mesh, o).unwrap()
}

/// Shoots until every emitting patch has shot once: the direct light is in.
fn shoot_emitters(s: &mut Solver) {
    loop {
        let before = s.unshot().to_vec();
        let emitting =
            s.leaves().iter().zip(&before).any(|(e, u)| {
                s.mesh().element_emission()[e.index()].max_element() > 0.0 && u.x > 0.0
            });
        if !emitting {
            return;
        }
        let report = s.step().unwrap().unwrap();
        assert!(matches!(report.shot, Shot::Patch { .. }));
    }
}

/// Points on the floor, the truth there — the direct radiosity ρ·π·Le·F(point → light),
/// with F from Lambert's formula and 4096 visibility rays per point — and the fraction of the
/// light each point sees.
fn floor_truth(scene: &Scene, s: &Solver) -> Vec<(Vec3, f64, f64)> {
    let light = scene.objects.iter().find(|o| o.name == "light").unwrap();
    let corners = &light.polygons[0].vertices;
    let shooter = Shooter::new(0, corners, false).unwrap();
    let mut points = Vec::new();
    for i in 0..60 {
        for j in 0..60 {
            points.push(Vec3::new(
                40.0 + 8.0 * i as f32 + 0.37,
                0.0,
                20.0 + 8.0 * j as f32 + 0.51,
            ));
        }
    }
    let normals = vec![Vec3::Y; points.len()];
    let areas = vec![1.0f32; 1];
    let receivers = Receivers::at_element_centres(&points, &normals, &areas);
    let mut method = Method::high(MethodKind::Analytic);
    if let Method::Analytic(p) = &mut method {
        p.visibility_rays = 4096;
    }
    let mut ff = FormFactors::new(method).unwrap();
    let mut f = vec![0.0; points.len()];
    ff.shoot(s.visibility(), &shooter, &receivers, &mut f)
        .unwrap();
    let rho = 0.71; // the floor's green channel (white: 0.725, 0.71, 0.68)
    let le = 12.0; // the light's green channel
    points
        .into_iter()
        .zip(f)
        .map(|(p, f)| {
            let unoccluded = radiosity_formfactor::point_to_polygon(p, Vec3::Y, corners);
            let f = f64::from(f);
            (p, rho * PI * le * f, f / f64::from(unoccluded))
        })
        .collect()
}

/// The radiosity (green) of the floor leaf containing `p`.
fn value_at(s: &Solver, p: Vec3) -> f64 {
    let mesh = s.mesh();
    for (k, &e) in s.leaves().iter().enumerate() {
        if mesh.element_object()[e.index()] != 0 {
            continue; // the floor is object 0
        }
        let v: Vec<Vec3> = mesh
            .element_vertices(e)
            .iter()
            .map(|v| mesh.positions()[v.index()])
            .collect();
        let inside = (0..v.len()).all(|i| {
            let (a, b) = (v[i], v[(i + 1) % v.len()]);
            // Counter-clockwise seen from +y: p is left of every edge in the xz-plane.
            (b.x - a.x) * (p.z - a.z) - (b.z - a.z) * (p.x - a.x) <= 0.0
        });
        if inside {
            return s.radiosity()[k].y;
        }
    }
    panic!("no floor element contains {p}");
}

fn shadow_error(s: &Solver, truth: &[(Vec3, f64, f64)], lit: f64) -> f64 {
    // Shadow regions: umbra and penumbra, where a point sees less than 95% of the light.
    let mut sum = 0.0;
    let mut n = 0;
    for &(p, t, visible) in truth {
        if visible < 0.95 {
            let d = value_at(s, p) - t;
            sum += d * d;
            n += 1;
        }
    }
    assert!(n > 300, "{n} shadow points");
    (sum / n as f64).sqrt() / lit
}

#[test]
fn refinement_sharpens_shadows_at_the_same_element_count() {
    let scene = cornell();
    let mut uniform = solver(&scene, 6000);
    shoot_emitters(&mut uniform);
    let n_uniform = uniform.leaves().len();

    let mut refined = solver(&scene, 1500);
    shoot_emitters(&mut refined);
    let mut passes = 0;
    while refined.leaves().len() < n_uniform && passes < 8 {
        let mut candidates = refined.refinement_candidates(RefineOptions::default().threshold);
        // Split no more than keeps the count at the uniform mesh's.
        candidates.truncate((n_uniform - refined.leaves().len()) / 3);
        if candidates.is_empty() {
            break;
        }
        refined.refine_elements(&candidates).unwrap();
        passes += 1;
        assert!(
            refined.energy().imbalance() < 1e-6,
            "books after refinement"
        );
    }
    let n_refined = refined.leaves().len();
    assert!(
        n_refined <= n_uniform && n_refined * 10 >= n_uniform * 8,
        "{n_refined} vs {n_uniform}"
    );

    let truth = floor_truth(&scene, &uniform);
    let lit = truth.iter().map(|t| t.1).fold(0.0, f64::max);
    let (e_uniform, e_refined) = (
        shadow_error(&uniform, &truth, lit),
        shadow_error(&refined, &truth, lit),
    );
    eprintln!(
        "shadow RMS error: uniform {e_uniform:.4} ({n_uniform} leaves), refined {e_refined:.4} ({n_refined} leaves)"
    );
    assert!(
        e_refined < 0.8 * e_uniform,
        "refined {e_refined:.4} vs uniform {e_uniform:.4}"
    );
}

#[test]
fn the_solver_refines_by_itself_and_keeps_the_books() {
    let mut scene = cornell();
    scene.mesh.elements = Some(1500);
    scene.solver.refine_threshold = Some(RefineOptions::default().threshold);
    scene.solver.max_shots = Some(60);
    let mut s = Solver::from_scene(&scene).unwrap();
    let before = s.leaves().len();
    let mut refinements = 0;
    s.run(|r| {
        if matches!(r.shot, Shot::Refinement(_)) {
            refinements += 1;
        }
        std::ops::ControlFlow::Continue(())
    })
    .unwrap();
    assert!(refinements >= 1);
    assert!(s.leaves().len() > before);
    assert!(s.energy().imbalance() < 1e-6, "{}", s.energy().imbalance());
    s.mesh().validate().unwrap();
    // Every leaf is non-negative and finite.
    assert!(
        s.radiosity()
            .iter()
            .all(|b: &DVec3| b.is_finite() && b.min_element() >= 0.0)
    );
}
