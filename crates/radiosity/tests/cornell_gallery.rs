//! The second reference scene, `scenes/spot_gallery.json` (a closed room with an L-shaped
//! partition, a pedestal with a rotated cube on it, lit only by a point light and a spot
//! light), against Mitsuba 3 (`tests/data/reference/spot_gallery`): per-object radiosity,
//! surface points and the render, for each form-factor method at the scene's settings. It
//! checks what the Cornell box does not: non-surface lights with shadows, a spot cone and a
//! transformed object. The hemicube (14,484 leaves) solves in about 3 s here; the point
//! methods take 1.5 min (analytic) and 2 min (ray-cast) alone, 3 min side by side as the
//! test runner puts them on two cores.
//!
//! The scene sets its patches to 0.45 m (three element sizes; the default is five, 0.74 m
//! here), as a scene lit by a spot and a lamp close to the ceiling should: a patch shoots its
//! light evenly from all of it and, with the hemicube, sees from one eye, so where a spot's
//! pool or a shadow edge falls on part of a large patch its light leaves from the wrong
//! place. At the default size single points read up to 8.8% off (the ceiling over the
//! spot-lit pedestal 6–7% low) and the median 2.8%; at 0.45 m, 3.3% and 0.9%, for a solve
//! 2.7 times as long (3.2 s against 1.2 s).

mod support;

use radiosity::scene::FormFactorMethod;
use support::reference as refs;

/// Largest |relative error| per channel of every object, with three of the reference's
/// standard errors to spare (the largest is 0.14%). Achieved: 0.43% (hemicube, on the
/// sculpture), 0.31% (analytic), 0.48% (ray-cast, on the L-shaped wall); 1.29% with the
/// hemicube at the default patch size.
const OBJECTS: f64 = 0.008;
/// Median over the points of the worst channel's |relative error|: the 5%.
/// Achieved: 0.89% (hemicube), 0.85% (analytic), 0.82% (ray-cast).
const POINTS_MEDIAN: f64 = 0.05;
/// Every point's worst channel: the 5%. Achieved: 3.30% (hemicube), 3.38%
/// (analytic), 3.51% (ray-cast).
const POINTS_WORST: f64 = 0.05;
/// Relative RMSE of the render: the 5%. Achieved 2.72% with every method (the
/// reference's own noise is 1.67%): the scene refines its elements (`refine_threshold` 0.2), which sharpens
/// the point and spot lights' shadows and the lamp's hot spot on the ceiling; without
/// refinement the 0.16 m elements smear them to 7.3%.
const RENDER: f64 = 0.05;

#[test]
fn spot_gallery_hemicube_matches_path_tracer() {
    check(FormFactorMethod::Hemicube);
}

#[test]
fn spot_gallery_analytic_matches_path_tracer() {
    check(FormFactorMethod::Analytic);
}

#[test]
fn spot_gallery_raycast_matches_path_tracer() {
    check(FormFactorMethod::Raycast);
}

fn check(method: FormFactorMethod) {
    let reference = refs::reference("spot_gallery");
    let scene = refs::scene("scenes/spot_gallery.json", method, None);
    let mut solver = refs::solver(&scene);
    let start = std::time::Instant::now();
    refs::run(&mut solver);
    let solve = start.elapsed();
    let rows = refs::compare_objects(&scene, &solver, &reference);
    let table = refs::describe(&rows);
    eprintln!("{table}");
    for (name, _, _, err, se) in &rows {
        assert!(
            OBJECTS >= 3.0 * se.max_element(),
            "tolerance below 3 standard errors for {name}"
        );
        assert!(
            err.abs().max_element() <= OBJECTS,
            "{name} off by more than {}%:\n{table}",
            OBJECTS * 100.0
        );
    }

    let compared = refs::compare_points(&scene, &solver, &reference);
    let mut worst: Vec<f64> = compared
        .iter()
        .map(|(_, _, err)| err.abs().max_element())
        .collect();
    for ((r, ours, err), p) in compared.iter().zip(&reference.points) {
        assert!(
            err.abs().max_element() <= POINTS_WORST,
            "point on {} at {} has L = {ours:.4} against {r:.4}",
            p.object,
            p.position
        );
    }
    worst.sort_by(f64::total_cmp);
    let median = worst[worst.len() / 2];
    assert!(
        median <= POINTS_MEDIAN,
        "median point error {:.2}%",
        median * 100.0
    );

    let image = refs::render(&scene, &solver, &reference);
    let rmse = refs::relative_rmse(&image, &reference.image);
    eprintln!(
        "{} ({} leaves, solved in {:.1} s): points median {:.2}%, worst {:.2}%; render relative RMSE {:.2}%",
        method.name(),
        solver.leaves().len(),
        solve.as_secs_f64(),
        median * 100.0,
        worst[worst.len() - 1] * 100.0,
        rmse * 100.0
    );
    assert!(
        rmse <= RENDER,
        "render relative RMSE {:.2}% (reference noise {:.2}%)",
        rmse * 100.0,
        reference.image_noise * 100.0
    );
}
