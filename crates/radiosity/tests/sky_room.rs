//! A room lit by daylight through a window (`scenes/sky_room.json`: a CIE overcast sky and a
//! sun beside it) against an independent path tracer: Mitsuba 3's per-object radiosity and
//! radiance at 50 surface points (`tests/data/reference/sky_room`, made by
//! `tools/reference/reference.py`, which gives Mitsuba the same sky as an environment map
//! black below the horizon).
//!
//! One solve with the hemicube at 12,000 elements (at the scene's default 6,800, the block,
//! under the sun's shadow edges with 320 elements, reads 2.2% high in blue, the meshing of
//! those edges rather than the sky's noise). Objects are held to the 2% (and at
//! least three of the reference's standard errors), every point to 5%. The render is not
//! compared: the reference image's own noise is 4.1%.

mod support;

use radiosity::scene::FormFactorMethod;
use support::reference as refs;

#[test]
fn a_room_lit_through_a_window_matches_path_tracer() {
    let reference = refs::reference("sky_room");
    let scene = refs::scene(
        "scenes/sky_room.json",
        FormFactorMethod::Hemicube,
        Some(12_000),
    );
    let mut solver = refs::solver(&scene);
    refs::run(&mut solver);
    let what = format!("sky room with {} leaves", solver.leaves().len());

    let rows = refs::compare_objects(&scene, &solver, &reference);
    let table = refs::describe(&rows);
    eprintln!("{what}:\n{table}");
    const OBJECTS: f64 = 0.02;
    let noisiest = rows.iter().map(|r| r.4.max_element()).fold(0.0, f64::max);
    assert!(
        OBJECTS >= 3.0 * noisiest,
        "{what}: tolerance below 3 standard errors"
    );
    let worst = rows
        .iter()
        .map(|r| r.3.abs().max_element())
        .fold(0.0, f64::max);
    assert!(
        worst <= OBJECTS,
        "{what}: an object off by {:.2}%:\n{table}",
        worst * 100.0
    );

    let points = refs::compare_points(&scene, &solver, &reference);
    let worst = points
        .iter()
        .map(|(_, _, err)| err.abs().max_element())
        .fold(0.0, f64::max);
    eprintln!("{what}: points within {:.2}%", worst * 100.0);
    for ((r, ours, err), p) in points.iter().zip(&reference.points) {
        let se = (p.standard_error / p.radiance).max_element();
        assert!(
            err.abs().max_element() <= 0.05,
            "{what}: point on {} at {} has L = {ours:.4} against {r:.4} (± {:.2}%)",
            p.object,
            p.position,
            se * 100.0
        );
    }
}
