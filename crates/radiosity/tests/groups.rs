//! Light groups against fresh solves: radiosity is linear in the emitters, so a group's layer
//! scaled by k is the solve with that group's emitters scaled by k, and the layers without a
//! group are the solve without its emitters. Compared as closely as two converged solves can
//! be: every object's mean within 0.2% per channel, 99% of the display vertices within 1%.
//! What is left comes from the choices each solve makes from its own total (shot order,
//! overshoot, the near field's weights), not from the layers.

use std::ops::ControlFlow;

use glam::{DVec3, Vec3};
use radiosity::display::{Boundary, SolutionValues};
use radiosity::scene::{Grouping, Light, Scene};
use radiosity::solve::{Solver, StopReason};

mod support;

fn solve(scene: &Scene) -> Solver {
    let mut solver = Solver::from_scene(scene).unwrap();
    let reason = solver.run(|_| ControlFlow::Continue(())).unwrap();
    assert_eq!(reason, StopReason::Converged);
    solver
}

/// The Cornell box (its ceiling lamp the group "emissive"), with a point light "bulb" of
/// `bulb` times its intensity if any, the lamp's emission times `lamp`.
fn cornell(bulb: Option<f32>, lamp: f32) -> Scene {
    let mut scene = Scene::load(support::scene_path("cornell_box.json")).unwrap();
    if let Some(k) = bulb {
        scene.lights.push(Light::point(
            "bulb",
            Vec3::new(150.0, 400.0, 200.0),
            Vec3::new(5e4, 4e4, 3e4) * k,
        ));
    }
    scene.solver.groups = Grouping::Lights;
    for m in &mut scene.materials {
        m.emission *= lamp;
    }
    scene
}

/// The layers with `scales`. Without the ambient term: each solve sizes it from what it has
/// left unshot where it stopped (a ten-thousandth of the mean here), which is all that the
/// vertices hidden under the blocks and behind the lamp show.
fn relit(solver: &Solver, scales: &[f64]) -> Vec<DVec3> {
    let mut sum = vec![DVec3::ZERO; solver.leaves().len()];
    for (g, &s) in scales.iter().enumerate() {
        for (t, b) in sum.iter_mut().zip(solver.group_radiosity(g)) {
            *t += b * s;
        }
    }
    sum
}

/// Area-weighted mean radiosity per object.
fn object_means(solver: &Solver, values: &[DVec3], n_objects: usize) -> Vec<DVec3> {
    let mesh = solver.mesh();
    let mut sums = vec![(0.0, DVec3::ZERO); n_objects];
    for (e, b) in solver.leaves().iter().zip(values) {
        let a = f64::from(mesh.element_areas()[e.index()]);
        let s = &mut sums[mesh.element_object()[e.index()] as usize];
        s.0 += a;
        s.1 += *b * a;
    }
    sums.into_iter().map(|(a, b)| b / a).collect()
}

/// Relit leaf values against the fresh solve of the same mesh: per-object means and vertices.
fn compare(relit: Vec<DVec3>, fresh: &Solver, n_objects: usize, what: &str) {
    let ours_objects = object_means(fresh, &relit, n_objects);
    let theirs = fresh.radiosity().to_vec();
    let theirs_objects = object_means(fresh, &theirs, n_objects);
    let mut worst: f64 = 0.0;
    for (o, (a, b)) in ours_objects.iter().zip(&theirs_objects).enumerate() {
        for c in 0..3 {
            let e = (a[c] - b[c]).abs() / b[c];
            worst = worst.max(e);
            assert!(
                e <= 2e-3,
                "{what}: object {o} channel {c}: {a} against {b} ({e:.2e})"
            );
        }
    }
    eprintln!("{what}: worst object {worst:.2e}");
    let mesh = fresh.mesh();
    let ours = SolutionValues::from_leaf_radiosity(mesh, relit, Boundary::Extrapolate).unwrap();
    let theirs = SolutionValues::from_leaf_radiosity(mesh, theirs, Boundary::Extrapolate).unwrap();
    let y = |b: &DVec3| 0.2126 * b.x + 0.7152 * b.y + 0.0722 * b.z;
    let (ours, theirs) = (ours.vertex_radiosity(), theirs.vertex_radiosity());
    let mean = theirs.iter().map(y).sum::<f64>() / theirs.len() as f64;
    // Relative to the vertex's own luminance, or to a thousandth of the mean for black ones.
    let mut errors: Vec<f64> = ours
        .iter()
        .zip(theirs)
        .map(|(a, b)| (y(a) - y(b)).abs() / y(b).max(1e-3 * mean))
        .collect();
    errors.sort_by(f64::total_cmp);
    let p99 = errors[errors.len() * 99 / 100];
    eprintln!(
        "{what}: vertices p50 {:.4} p99 {p99:.4}",
        errors[errors.len() / 2]
    );
    assert!(p99 <= 0.01, "{what}: 99th percentile vertex error {p99:.4}");
}

#[test]
fn a_layer_scaled_or_switched_off_is_the_fresh_solve_of_its_emitters_scaled() {
    let scene = cornell(Some(1.0), 1.0);
    assert_eq!(scene.group_names(), ["bulb", "emissive"]);
    let n = scene.objects.len();
    let solver = solve(&scene);

    let fresh = solve(&cornell(Some(3.0), 1.0));
    compare(relit(&solver, &[3.0, 1.0]), &fresh, n, "bulb × 3");

    // The bulb switched off: the Cornell box as shipped, on the same mesh.
    let fresh = solve(&cornell(None, 1.0));
    assert_eq!(fresh.leaves(), solver.leaves());
    compare(relit(&solver, &[0.0, 1.0]), &fresh, n, "bulb off");

    // The lamp switched off: its emission scaled to nothing that matters keeps the mesh.
    let fresh = solve(&cornell(Some(1.0), 1e-9));
    compare(relit(&solver, &[1.0, 1e-9]), &fresh, n, "lamp off");
}
