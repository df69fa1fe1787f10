//! The sky against closed forms: an open horizontal plane gets E = π·L (7π·L_z/9 under a CIE
//! overcast sky), a vertical wall with no ground π·L/2, the floor of a square shaft πL times
//! its view factor to the opening; and the energy books balance.

use std::f64::consts::PI;
use std::ops::ControlFlow;
use std::path::Path;

use glam::DVec3;
use radiosity_scene::Scene;
use radiosity_solve::{Solver, StopReason};

/// Reflectance of the lit surfaces.
const RHO: f64 = 0.5;

/// A scene of `objects` (JSON) under a sky of radiance (1, 2, 3) with `distribution`.
fn scene(objects: &str, distribution: &str) -> Scene {
    let json = format!(
        r#"{{
  "materials": {{"grey": {{"reflectance": [{RHO}, {RHO}, {RHO}]}},
                 "black": {{"reflectance": [0, 0, 0]}}}},
  "objects": [{objects}],
  "lights": [{{"type": "sky", "radiance": [1, 2, 3]{distribution}}}],
  "mesh": {{"elements": 1600}}
}}"#
    );
    Scene::from_json_str(&json, Path::new("sky.json")).unwrap()
}

fn solve(scene: &Scene) -> Solver {
    let mut solver = Solver::from_scene(scene).unwrap();
    let reason = solver.run(|_| ControlFlow::Continue(())).unwrap();
    assert_eq!(reason, StopReason::Converged);
    let imbalance = solver.energy().imbalance();
    assert!(imbalance <= 1e-9, "energy imbalance {imbalance}");
    solver
}

/// Per leaf of object `object`: (area, radiosity).
fn leaves(solver: &Solver, object: u32) -> Vec<(f64, DVec3)> {
    let mesh = solver.mesh();
    solver
        .leaves()
        .iter()
        .zip(solver.radiosity())
        .filter(|(e, _)| mesh.element_object()[e.index()] == object)
        .map(|(e, b)| (f64::from(mesh.element_areas()[e.index()]), *b))
        .collect()
}

fn mean(leaves: &[(f64, DVec3)]) -> DVec3 {
    let area: f64 = leaves.iter().map(|l| l.0).sum();
    leaves.iter().map(|(a, b)| *b * *a).sum::<DVec3>() / area
}

const RADIANCE: DVec3 = DVec3::new(1.0, 2.0, 3.0);

const FLOOR: &str = r#"{"name": "floor", "material": "grey",
    "polygons": [[[0, 0, 0], [0, 0, 1], [1, 0, 1], [1, 0, 0]]]}"#;

/// Every leaf's largest relative error per channel against `exact`.
fn worst(leaves: &[(f64, DVec3)], exact: DVec3) -> f64 {
    leaves
        .iter()
        .map(|(_, b)| (*b / exact - DVec3::ONE).abs().max_element())
        .fold(0.0, f64::max)
}

#[test]
fn an_open_floor_gets_pi_l() {
    let solver = solve(&scene(FLOOR, ""));
    let exact = RADIANCE * PI * RHO;
    let floor = leaves(&solver, 0);
    let err = worst(&floor, exact);
    assert!(err < 1e-5, "worst leaf off by {err}");
    // What the sky delivers is its emitted power: the plane's area times E.
    let delivered = solver.energy().emitted;
    assert!(
        (delivered / (RADIANCE * PI) - DVec3::ONE)
            .abs()
            .max_element()
            < 1e-5
    );
}

#[test]
fn an_open_floor_under_an_overcast_sky_gets_seven_ninths_pi_l_zenith() {
    let solver = solve(&scene(FLOOR, r#", "distribution": "cie-overcast""#));
    let exact = RADIANCE * (7.0 * PI / 9.0) * RHO;
    let floor = leaves(&solver, 0);
    let m = (mean(&floor) / exact - DVec3::ONE).abs().max_element();
    let err = worst(&floor, exact);
    assert!(
        m < 1e-3 && err < 5e-3,
        "mean off by {m}, worst leaf by {err}"
    );
}

#[test]
fn a_wall_with_no_ground_gets_half_pi_l() {
    let wall = r#"{"name": "wall", "material": "grey",
        "polygons": [[[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]]]}"#;
    let solver = solve(&scene(wall, ""));
    let err = worst(&leaves(&solver, 0), RADIANCE * (PI / 2.0) * RHO);
    assert!(err < 1e-5, "worst leaf off by {err}");
}

/// F between parallel, directly opposed equal squares of side a at distance c (Howell's
/// catalogue, C-11).
fn opposed_squares(a: f64, c: f64) -> f64 {
    let (x, y) = (a / c, a / c);
    let (x2, y2) = (x * x, y * y);
    2.0 / (PI * x * y)
        * (((1.0 + x2) * (1.0 + y2) / (1.0 + x2 + y2)).sqrt().ln()
            + x * (1.0 + y2).sqrt() * (x / (1.0 + y2).sqrt()).atan()
            + y * (1.0 + x2).sqrt() * (y / (1.0 + x2).sqrt()).atan()
            - x * x.atan()
            - y * y.atan())
}

#[test]
fn a_shaft_floor_sees_the_sky_through_its_opening() {
    // A unit floor at the bottom of a black square shaft of depth 1, open at the top.
    let walls = r#"{"name": "walls", "material": "black", "polygons": [
        [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]],
        [[1, 0, 1], [0, 0, 1], [0, 1, 1], [1, 1, 1]],
        [[0, 0, 1], [0, 0, 0], [0, 1, 0], [0, 1, 1]],
        [[1, 0, 0], [1, 0, 1], [1, 1, 1], [1, 1, 0]]]}"#;
    let solver = solve(&scene(&format!("{FLOOR}, {walls}"), ""));
    let f = opposed_squares(1.0, 1.0);
    assert!((f - 0.199825).abs() < 1e-6);
    let exact = RADIANCE * PI * RHO * f;
    let floor = leaves(&solver, 0);
    let m = (mean(&floor) / exact - DVec3::ONE).abs().max_element();
    assert!(m < 5e-3, "floor mean off by {m}");
    // All that enters the opening lands inside: π·L times its unit area.
    let delivered = solver.energy().emitted / (RADIANCE * PI) - DVec3::ONE;
    assert!(
        delivered.abs().max_element() < 5e-3,
        "delivered {delivered}"
    );
    // Each leaf against the view factor from its centre to the opening (four rectangles from
    // the point below their common corner), within what its 4,160 rays resolve.
    let mesh = solver.mesh();
    let corner = |a: f64, b: f64| {
        let (a2, b2) = ((1.0 + a * a).sqrt(), (1.0 + b * b).sqrt());
        (a / a2 * (b / a2).atan() + b / b2 * (a / b2).atan()) / (2.0 * PI)
    };
    let mut errors: Vec<f64> = Vec::new();
    for (e, b) in solver.leaves().iter().zip(solver.radiosity()) {
        if mesh.element_object()[e.index()] != 0 {
            continue;
        }
        let c = mesh.element_centres()[e.index()].as_dvec3();
        let f = corner(c.x, c.z)
            + corner(1.0 - c.x, c.z)
            + corner(c.x, 1.0 - c.z)
            + corner(1.0 - c.x, 1.0 - c.z);
        errors.push((b.x / (RADIANCE.x * PI * RHO * f) - 1.0).abs());
    }
    errors.sort_by(f64::total_cmp);
    let (median, top) = (errors[errors.len() / 2], errors[errors.len() - 1]);
    assert!(
        median < 0.03 && top < 0.1,
        "shaft floor leaves: median error {median:.4}, worst {top:.4}"
    );
}

/// A closed box room, 2 wide, 2 high and `depth` deep (along +z), with a square window of
/// side `side` centred in its wall at z = 0: the wall as four pieces around the opening.
fn room_with_window(depth: f64, side: f64) -> String {
    let (a, b) = (1.0 - side / 2.0, 1.0 + side / 2.0);
    let d = depth;
    format!(
        r#"{{"name": "room", "material": "grey", "polygons": [
        [[0, 0, 0], [0, 0, {d}], [2, 0, {d}], [2, 0, 0]],
        [[0, 2, 0], [2, 2, 0], [2, 2, {d}], [0, 2, {d}]],
        [[0, 2, {d}], [2, 2, {d}], [2, 0, {d}], [0, 0, {d}]],
        [[0, 2, 0], [0, 2, {d}], [0, 0, {d}], [0, 0, 0]],
        [[2, 0, 0], [2, 0, {d}], [2, 2, {d}], [2, 2, 0]],
        [[0, 0, 0], [2, 0, 0], [2, {a}, 0], [0, {a}, 0]],
        [[0, {b}, 0], [2, {b}, 0], [2, 2, 0], [0, 2, 0]],
        [[0, {a}, 0], [{a}, {a}, 0], [{a}, {b}, 0], [0, {b}, 0]],
        [[{b}, {a}, 0], [2, {a}, 0], [2, {b}, 0], [{b}, {b}, 0]]]}}"#
    )
}

#[test]
fn all_the_sky_a_small_window_lets_in_lands_in_the_room() {
    // Through a vertical window of area A, an overcast sky sends in A·L_z·(π/6 + 4/9): the
    // uniform third over the half-hemisphere above the horizon, π/2, plus twice the zenith
    // term's (2/3)·1, all over 3. The room is deep, so most elements see the window small,
    // and most of their first passes miss it. (Deciding whether to refine by each element's
    // own rays instead of its patch's other elements', 2.5% low; with a 0.2 m window, 16%.)
    let side = 0.4;
    let solver = solve(&scene(
        &room_with_window(8.0, side),
        r#", "distribution": "cie-overcast""#,
    ));
    let exact = RADIANCE * (side * side) * (PI / 6.0 + 4.0 / 9.0);
    let delivered = solver.energy().emitted / exact - DVec3::ONE;
    assert!(
        delivered.abs().max_element() < 0.01,
        "delivered {delivered}"
    );
}
