//! Light groups as layers: radiosity is linear in the emitters, so each group's layer is the
//! solution for that group's emitters alone. Checked against the total: the layers sum to it
//! and each balances its own books, with and without refinement. (Against fresh solves of the
//! relit scene: `crates/radiosity/tests/groups.rs`.)

use std::ops::ControlFlow;
use std::path::Path;

use glam::DVec3;
use radiosity_scene::{Grouping, Scene};
use radiosity_solve::{Solver, StopReason};

fn repo(path: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(path)
}

fn solve(scene: &Scene) -> Solver {
    let mut solver = Solver::from_scene(scene).unwrap();
    let reason = solver.run(|_| ControlFlow::Continue(())).unwrap();
    assert_eq!(reason, StopReason::Converged);
    solver
}

/// Every group's layer summed, per leaf, with its share of the ambient term if `ambient`.
fn layer_sum(solver: &Solver, scales: &[f64], ambient: bool) -> Vec<DVec3> {
    let mut sum = vec![DVec3::ZERO; solver.leaves().len()];
    for (g, &s) in scales.iter().enumerate() {
        let layer = if ambient {
            solver.group_radiosity_with_ambient(g)
        } else {
            solver.group_radiosity(g)
        };
        for (t, b) in sum.iter_mut().zip(layer) {
            *t += b * s;
        }
    }
    sum
}

/// The layers sum to the total within rounding, leaf by leaf, and every group's books
/// balance and sum to the total's.
fn check_layers(solver: &Solver) {
    let n = solver.group_names().len();
    assert!(n >= 2, "groups {:?}", solver.group_names());
    let sum = layer_sum(solver, &vec![1.0; n], false);
    let scale = solver
        .radiosity()
        .iter()
        .map(|b| b.max_element())
        .fold(0.0, f64::max);
    for (k, (s, b)) in sum.iter().zip(solver.radiosity()).enumerate() {
        let d = (*s - *b).abs().max_element();
        assert!(
            d <= 1e-9 * scale,
            "leaf {k}: layers {s} against the total {b}"
        );
    }
    let total = solver.energy();
    let mut books = [DVec3::ZERO; 4];
    for g in 0..n {
        let e = solver.group_energy(g);
        assert!(
            e.imbalance() <= 1e-6,
            "group {} books off by {}",
            solver.group_names()[g],
            e.imbalance()
        );
        for (b, v) in books
            .iter_mut()
            .zip([e.emitted, e.absorbed, e.escaped, e.unshot])
        {
            *b += v;
        }
    }
    for (b, v) in books
        .iter()
        .zip([total.emitted, total.absorbed, total.escaped, total.unshot])
    {
        assert!((*b - v).abs().max_element() <= 1e-9 * total.emitted.max_element());
    }
    let ambient: DVec3 = (0..n).map(|g| solver.group_ambient(g)).sum();
    assert!(
        (ambient - solver.ambient()).abs().max_element()
            <= 1e-12 + 1e-9 * solver.ambient().max_element()
    );
}

#[test]
fn each_light_of_the_lamp_room_is_a_layer_and_the_layers_sum_to_the_total() {
    let mut scene = Scene::load(repo("scenes/lamp_room.json")).unwrap();
    // The file names no groups: none are kept unless asked for.
    assert!(scene.group_names().is_empty());
    scene.solver.groups = Grouping::Lights;
    assert_eq!(scene.group_names(), ["lamp", "reading_spot"]);
    let solver = solve(&scene);
    check_layers(&solver);
    // Grouping "all" carries no layers.
    let mut all = scene.clone();
    all.solver.groups = Grouping::All;
    assert!(all.group_names().is_empty());
    assert!(solve(&all).group_names().is_empty());
}

#[test]
fn layers_follow_refinement() {
    // Two lights, adaptive refinement on: children gather each group's light on their own.
    let mut scene = Scene::load(repo("scenes/spot_gallery.json")).unwrap();
    scene.solver.groups = Grouping::Lights;
    let solver = solve(&scene);
    assert!(solver.mesh().n_leaves() > solver.mesh().n_patches());
    check_layers(&solver);
}

#[test]
fn layers_are_the_same_bits_on_one_and_two_threads() {
    let mut scene = Scene::load(repo("scenes/lamp_room.json")).unwrap();
    scene.solver.groups = Grouping::Lights;
    scene.mesh.elements = Some(1500);
    scene.solver.stop = 1e-2;
    let run = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                let solver = solve(&scene);
                let layers: Vec<Vec<DVec3>> = (0..solver.group_names().len())
                    .map(|g| solver.group_radiosity(g))
                    .collect();
                (solver.radiosity().to_vec(), layers, solver.shots())
            })
    };
    assert_eq!(run(1), run(2));
}
