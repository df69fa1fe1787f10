//! Shooter clusters against the same mesh solved patch by patch: the Cornell box with its floor
//! laid as 40 × 40 tiles, each tile a polygon smaller than a patch, so that clusters form.

mod support;

use std::ops::ControlFlow;
use std::path::Path;

use glam::{DVec3, Vec3};
use radiosity_mesh::Mesh;
use radiosity_scene::{Polygon, Scene};
use radiosity_solve::{Shot, Solver, SolverOptions, StopReason};

/// The shipped Cornell box with the floor replaced by `n` × `n` tiles of its material.
fn tiled_cornell(n: usize) -> Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/cornell_box.json");
    let mut scene = Scene::load(path).unwrap();
    let floor = scene
        .objects
        .iter_mut()
        .find(|o| o.name == "floor")
        .unwrap();
    let template = floor.polygons[0].clone();
    let (w, d) = (549.6f32, 559.2f32);
    let at = |i: usize, j: usize| Vec3::new(w * i as f32 / n as f32, 0.0, d * j as f32 / n as f32);
    floor.polygons = (0..n * n)
        .map(|k| {
            let (i, j) = (k % n, k / n);
            Polygon {
                // Counter-clockwise seen from above (+y).
                vertices: vec![at(i, j), at(i, j + 1), at(i + 1, j + 1), at(i + 1, j)],
                ..template.clone()
            }
        })
        .collect();
    scene.validate().unwrap();
    scene
}

struct Run {
    means: Vec<DVec3>,
    shots: u64,
    cluster_shots: u64,
    radiosity: Vec<DVec3>,
    imbalance: f64,
}

fn run(scene: &Scene, clusters: bool) -> Run {
    let mesh = Mesh::from_scene(scene).unwrap();
    let mut options = SolverOptions::from_scene(scene);
    options.clusters = clusters;
    let mut solver = Solver::new(scene, mesh, options).unwrap();
    let mut cluster_shots = 0;
    let reason = solver
        .run(|report| {
            if let Shot::Cluster { patches, .. } = &report.shot {
                assert!(patches.len() >= 2 && patches.is_sorted());
                cluster_shots += 1;
            }
            ControlFlow::Continue(())
        })
        .unwrap();
    assert_eq!(reason, StopReason::Converged);
    Run {
        means: support::object_means(scene, &solver),
        shots: solver.shots(),
        cluster_shots,
        radiosity: solver.radiosity().to_vec(),
        imbalance: solver.energy().imbalance(),
    }
}

/// Clusters halve the shots of the tiled box and keep every object's mean within 1% of the
/// patch-by-patch solve (measured: 0.4%; both within 0.4% of Mitsuba's untiled box), with the
/// energy books balanced.
#[test]
fn clusters_cut_the_shots_and_keep_the_solution() {
    let scene = tiled_cornell(40);
    let (on, off) = (run(&scene, true), run(&scene, false));
    assert_eq!(off.cluster_shots, 0);
    assert!(on.cluster_shots > 0);
    assert!(
        (on.shots as f64) < 0.7 * off.shots as f64,
        "{} shots with clusters, {} without",
        on.shots,
        off.shots
    );
    for run in [&on, &off] {
        assert!(run.imbalance < 1e-6, "imbalance {}", run.imbalance);
    }
    for (o, (a, b)) in scene.objects.iter().zip(on.means.iter().zip(&off.means)) {
        let err = ((*a - *b).abs() / b.max(DVec3::splat(1e-9))).max_element();
        eprintln!("{}: {a:.4} vs {b:.4} ({:+.2}%)", o.name, err * 100.0);
        assert!(err < 0.01, "{}: {a} with clusters, {b} without", o.name);
    }
}

#[test]
fn clustered_solves_keep_their_bits_on_one_and_two_threads() {
    let scene = tiled_cornell(24);
    let solve = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| run(&scene, true))
    };
    let (one, two) = (solve(1), solve(2));
    assert!(one.cluster_shots > 0);
    assert_eq!(one.radiosity, two.radiosity);
    assert_eq!(one.shots, two.shots);
}
