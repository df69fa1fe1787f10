//! Every estimator and preset against closed-form form factors (Howell's catalogue), closure,
//! reciprocity and occlusion by a blocker.

mod support;

use glam::{Vec3, vec3};
use radiosity_formfactor::{Method, MethodKind};
use support::*;

/// Relative tolerance of a method and preset on unoccluded surface-to-surface values: the
/// accuracy targets (analytic 0.2%, ray-cast 1% at default samples, hemicube 2% at 256) for the
/// default and high presets, looser ones for the draft presets.
fn tolerance(method: &Method, preset: &str) -> f64 {
    match (method.kind(), preset) {
        (MethodKind::Analytic, _) => 0.002,
        (MethodKind::Raycast, "draft") => 0.03,
        (MethodKind::Raycast, _) => 0.01,
        (MethodKind::Hemicube, "draft") => 0.04,
        (MethodKind::Hemicube, _) => 0.02,
    }
}

fn check(name: &str, preset: &str, method: &Method, got: f64, want: f64) {
    let err = (got - want).abs() / want;
    let tol = tolerance(method, preset);
    eprintln!(
        "{name:<40} {:<9} {preset:<8} {got:.6} vs {want:.6}: {:.3}%",
        method.kind().name(),
        100.0 * err
    );
    assert!(
        err <= tol,
        "{name}, {} {preset}: {got} vs {want} ({:.3}% > {:.1}%)",
        method.kind(),
        100.0 * err,
        100.0 * tol
    );
}

#[test]
fn closed_forms_reproduce_the_reference_values() {
    // The formulas themselves, against the values tabulated in Howell's catalogue.
    let cases = [
        (parallel_rectangles(1.0, 1.0, 1.0), 0.199825),
        (parallel_rectangles(1.0, 1.0, 2.0), 0.068590),
        (parallel_rectangles(1.0, 1.0, 0.5), 0.415253),
        (parallel_rectangles(2.0, 1.0, 1.0), 0.285875),
        (perpendicular_rectangles(1.0, 1.0, 1.0), 0.200044),
        (perpendicular_rectangles(1.0, 1.0, 2.0), 0.232853),
        (perpendicular_rectangles(1.0, 2.0, 1.0), 0.116426),
        (perpendicular_rectangles(2.0, 1.0, 1.0), 0.240636),
        (coaxial_discs(1.0, 1.0, 1.0), 0.381966),
        (coaxial_discs(1.0, 2.0, 1.0), 0.763932),
        (corner(1.0, 1.0, 1.0), 0.138532),
        (4.0 * corner(1.0, 1.0, 1.0), 0.554126),
    ];
    for (k, (got, want)) in cases.into_iter().enumerate() {
        assert!((got - want).abs() < 2e-6, "case {k}: {got} vs {want}");
    }
}

#[test]
fn parallel_opposed_unit_squares() {
    // Howell: parallel, directly opposed unit squares at d = 1, 2, 0.5 → 0.199825, 0.068590,
    // 0.415253. Both squares 16 × 16 elements; the top one's elements shoot.
    for d in [1.0f32, 2.0, 0.5] {
        let (scene, bottom, top) = opposed_squares(d, 16);
        let want = parallel_rectangles(1.0, 1.0, d as f64);
        for (preset, method) in presets() {
            let got = scene.form_factor(method, bottom, top);
            check(
                &format!("parallel squares d = {d}"),
                preset,
                &method,
                got,
                want,
            );
        }
    }
}

#[test]
fn perpendicular_squares_with_a_common_edge() {
    // Howell, perpendicular rectangles with a common edge: unit squares → 0.200044.
    let (scene, one, two) = perpendicular(1.0, 1.0, 1.0, 16);
    for (preset, method) in presets() {
        let got = scene.form_factor(method, one, two);
        check("perpendicular unit squares", preset, &method, got, 0.200044);
    }
}

#[test]
fn perpendicular_rectangles_and_reciprocity() {
    // Howell: l = 1, w = 1, h = 2 → F₁₂ = 0.232853; l = 1, w = 2, h = 1 → F₂₁ = 0.116426.
    // Reciprocity: A₁F₁₂ = A₂F₂₁ within 1%, each direction computed on its own.
    let (scene, one, two) = perpendicular(1.0, 1.0, 2.0, 16);
    let (a1, a2) = (scene.surface_area(one), scene.surface_area(two));
    for (preset, method) in presets() {
        let f12 = scene.form_factor(method, one, two);
        let f21 = scene.form_factor(method, two, one);
        check(
            "perpendicular l=1 w=1 h=2, F12",
            preset,
            &method,
            f12,
            perpendicular_rectangles(1.0, 1.0, 2.0),
        );
        check(
            "perpendicular l=1 w=1 h=2, F21",
            preset,
            &method,
            f21,
            perpendicular_rectangles(1.0, 2.0, 1.0),
        );
        let asym = (a1 * f12 - a2 * f21).abs() / (a1 * f12);
        assert!(
            asym < 0.01,
            "{} {preset}: reciprocity off by {:.3}%",
            method.kind(),
            100.0 * asym
        );
    }
}

#[test]
fn coaxial_discs_of_radius_equal_to_distance() {
    // Howell, coaxial parallel discs: r₁ = r₂ = h → (3 − √5)/2 = 0.381966. The discs are regular
    // 64-gons: the closed form is taken at the radius of the disc of equal area, 0.11% below the
    // circumscribed disc's value (the change of shape at equal area is second order, O(1e-6)).
    let (sides, rings) = (64, 8);
    let mut scene = Scene::new();
    let bottom = scene.add_disc(Vec3::ZERO, Vec3::Z, 1.0, sides, rings);
    let top = scene.add_disc(Vec3::Z, -Vec3::Z, 1.0, sides, rings);
    let r_eq = (scene.surface_area(bottom) / std::f64::consts::PI).sqrt();
    let want = coaxial_discs(r_eq, r_eq, 1.0);
    assert!((coaxial_discs(1.0, 1.0, 1.0) - 0.381966).abs() < 1e-6);
    for (preset, method) in presets() {
        let got = scene.form_factor(method, bottom, top);
        check("coaxial discs r = h (64-gons)", preset, &method, got, want);
    }
}

#[test]
fn differential_area_below_the_corner_of_a_unit_square() {
    // Howell, differential area parallel to a unit square at distance 1 below one corner →
    // 0.138532. The receiver is a small square (side 0.1, 2 × 2 elements) centred below the
    // corner, so that the hemicube can see it; its exact value is the area mean of the point
    // formula (superposed corner rectangles) over it, within 1e-4 of 0.138532.
    let mut scene = Scene::new();
    let h = 0.05;
    let recv = scene.add_rect(vec3(-h, -h, 0.0), Vec3::X * 0.1, Vec3::Y * 0.1, 2, 2);
    let light = scene.add_rect(Vec3::Z, Vec3::Y, Vec3::X, 16, 16);
    let want = mean_over_square(-0.05, 0.05, -0.05, 0.05, |x, y| {
        point_to_rectangle(x, y, 0.0, 1.0, 0.0, 1.0, 1.0)
    });
    assert!((want - 0.138532).abs() < 1e-4, "{want}");
    for (preset, method) in presets() {
        let got = scene.form_factor(method, recv, light);
        check(
            "point below a corner (0.1 square)",
            preset,
            &method,
            got,
            want,
        );
    }
    // The point methods at the corner point itself.
    let mut point = Scene::new();
    let tiny = point.add_rect(
        vec3(-1e-4, -1e-4, 0.0),
        Vec3::X * 2e-4,
        Vec3::Y * 2e-4,
        1,
        1,
    );
    let light = point.add_rect(Vec3::Z, Vec3::Y, Vec3::X, 1, 1);
    for (preset, method) in presets()
        .into_iter()
        .filter(|(_, m)| m.kind() != MethodKind::Hemicube)
    {
        let got = point.form_factor(method, tiny, light);
        check("point below a corner", preset, &method, got, 0.138532);
    }
}

#[test]
fn closure_in_a_closed_cube() {
    // Σⱼ Fᵢⱼ = 1 in an enclosure. Each cube face is 8 × 8 elements; the shooters are 2 × 2-element
    // patches (a corner one and a central one of the floor), and Fᵢⱼ = Fⱼᵢ·Aⱼ/Aᵢ.
    let scene = closed_cube(std::env::var("CUBE_N").map_or(16, |v| v.parse().unwrap()));
    let vis = scene.visibility();
    let receivers = scene.receivers();
    let mut failures = Vec::new();
    for (preset, method) in presets() {
        let mut ff = radiosity_formfactor::FormFactors::new(method).unwrap();
        for origin in [vec3(0.0, 0.0, 0.0), vec3(0.375, 0.5, 0.0)] {
            let patch = [
                origin,
                origin + vec3(0.25, 0.0, 0.0),
                origin + vec3(0.25, 0.25, 0.0),
                origin + vec3(0.0, 0.25, 0.0),
            ];
            let shooter = radiosity_formfactor::Shooter::new(0, &patch, false).unwrap();
            let mut out = vec![0.0; receivers.len()];
            ff.shoot(&vis, &shooter, &receivers, &mut out).unwrap();
            let sum: f64 = out
                .iter()
                .zip(&scene.areas)
                .map(|(f, a)| (*f * *a) as f64)
                .sum::<f64>()
                / shooter.area() as f64;
            let err = (sum - 1.0).abs();
            eprintln!(
                "closure {:<9} {preset:<8} at {origin}: {sum:.5}",
                method.kind().name()
            );
            let tol = if preset == "draft" { 0.02 } else { 0.005 };
            if err >= tol {
                failures.push(format!(
                    "{} {preset} at {origin}: Σ F = {sum}",
                    method.kind()
                ));
            }
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

#[test]
fn a_blocker_hiding_half_the_shooter_halves_the_form_factor() {
    // Opposed unit squares at d = 1 and, halfway, an occluder over x < 0 (larger than both).
    // A receiver at x sees through the gap the shooter points s with s_x > −x; by the mirror
    // symmetry x → −x of the pair, exactly half of F remains.
    let (mut scene, bottom, top) = opposed_squares(1.0, 8);
    let open = scene.visibility();
    scene.add_blocker(vec3(-2.0, -2.0, 0.5), Vec3::Y * 4.0, Vec3::X * 2.0);
    let blocked = scene.visibility();
    for (preset, method) in presets() {
        let (f_open, _) = scene.gather_from(method, &open, top);
        let (f_blocked, _) = scene.gather_from(method, &blocked, top);
        let ratio = scene.area_mean(&f_blocked, bottom) / scene.area_mean(&f_open, bottom);
        eprintln!(
            "blocker {:<9} {preset:<8}: ratio {ratio:.5}",
            method.kind().name()
        );
        let tol = 2.0 * tolerance(&method, preset).max(0.005);
        assert!(
            (ratio - 0.5).abs() / 0.5 < tol,
            "{} {preset}: ratio {ratio}",
            method.kind()
        );
    }
}
