//! Receiver placement (element centres against element vertices), determinism across thread
//! counts, and degenerate input, for every estimator.

mod support;

use glam::{Vec3, vec3};
use radiosity_formfactor::{
    Error, FormFactors, HemicubeParams, Method, MethodKind, Receivers, Shooter, Visibility,
};
use support::*;

/// Trapezoid-rule mean of F_j→top over the bottom square's (n + 1)² vertices, the vertices
/// linked to the elements around them.
fn vertex_form_factor(method: Method, scene: &Scene, n: usize, top: usize) -> f64 {
    let vis = scene.visibility();
    let m = n + 1;
    let mut points = Vec::new();
    let mut offsets = vec![0u32];
    let mut links = Vec::new();
    let mut weights = Vec::new();
    for b in 0..m {
        for a in 0..m {
            points.push(vec3(
                -0.5 + a as f32 / n as f32,
                -0.5 + b as f32 / n as f32,
                0.0,
            ));
            for j in b.saturating_sub(1)..b.min(n - 1) + 1 {
                for i in a.saturating_sub(1)..a.min(n - 1) + 1 {
                    links.push((j * n + i) as u32);
                }
            }
            offsets.push(links.len() as u32);
            let edge = |k: usize| if k == 0 || k == n { 0.5 } else { 1.0 };
            weights.push(edge(a) * edge(b) / (n * n) as f64);
        }
    }
    let normals = vec![Vec3::Z; points.len()];
    let receivers = Receivers::at_vertices(&points, &normals, &scene.areas, &offsets, &links);
    receivers.validate().unwrap();
    let mut ff = FormFactors::new(method).unwrap();
    let mut out = vec![0.0; points.len()];
    let mut total = 0.0;
    for i in scene.surfaces[top].clone() {
        let shooter = Shooter::new(i as u32, &scene.polys[i], false).unwrap();
        ff.shoot(&vis, &shooter, &receivers, &mut out).unwrap();
        total += out
            .iter()
            .zip(&weights)
            .map(|(f, w)| *f as f64 * w)
            .sum::<f64>();
    }
    total
}

#[test]
fn centres_are_more_accurate_than_vertices() {
    // Howell's parallel opposed unit squares at d = 1 (0.199825), receivers on an 8 × 8 grid:
    // element centres integrate by the midpoint rule, vertices by the trapezoidal rule.
    let n = 8;
    let (scene, bottom, top) = opposed_squares(1.0, n);
    let want = parallel_rectangles(1.0, 1.0, 1.0);
    for kind in MethodKind::ALL {
        let method = Method::new(kind);
        let centres = scene.form_factor(method, bottom, top);
        let vertices = vertex_form_factor(method, &scene, n, top);
        let (ec, ev) = (
            (centres - want).abs() / want,
            (vertices - want).abs() / want,
        );
        eprintln!(
            "{kind:<9} centres {centres:.6} ({:.3}%), vertices {vertices:.6} ({:.3}%)",
            100.0 * ec,
            100.0 * ev
        );
        if kind == MethodKind::Hemicube {
            // Vertex values are means of the adjacent elements' values: smoothed, not sampled.
            assert!(ev < 0.02, "{kind}: {vertices}");
        } else {
            assert!(ec < ev, "{kind}: centres {centres}, vertices {vertices}");
        }
    }
}

#[test]
fn shots_are_bit_identical_on_one_and_two_threads() {
    let scene = cornell_room(0.1);
    let vis = scene.visibility();
    let receivers = scene.receivers();
    let light = CEILING_LIGHT;
    let shooter = Shooter::new(3, &light, false).unwrap();
    for kind in MethodKind::ALL {
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| {
                let mut ff = FormFactors::new(Method::new(kind)).unwrap();
                let mut out = vec![0.0f32; receivers.len()];
                let report = ff.shoot(&vis, &shooter, &receivers, &mut out).unwrap();
                // A second shot through the same buffers gives the same bits.
                let mut again = vec![0.0f32; receivers.len()];
                ff.shoot(&vis, &shooter, &receivers, &mut again).unwrap();
                assert_eq!(out, again);
                (out.iter().map(|f| f.to_bits()).collect::<Vec<_>>(), report)
            })
        };
        let (one, r1) = run(1);
        let (two, r2) = run(2);
        assert_eq!(one, two, "{kind}");
        assert_eq!(r1, r2, "{kind}");
        assert!(
            one.iter().any(|&b| f32::from_bits(b) > 0.0),
            "{kind}: nothing lit"
        );
        if kind != MethodKind::Hemicube {
            assert!(r1.n_rays > 0, "{kind}: no rays counted");
        }
    }
}

#[test]
fn degenerate_input_is_refused_or_gives_zero() {
    let scene = closed_cube(2);
    let vis = scene.visibility();
    let receivers = scene.receivers();
    let floor = &scene.polys[0];
    for kind in MethodKind::ALL {
        for method in [Method::draft(kind), Method::new(kind), Method::high(kind)] {
            let mut ff = FormFactors::new(method).unwrap();
            let shooter = Shooter::new(0, floor, false).unwrap();
            // Wrong output length.
            let mut short = vec![0.0; receivers.len() - 1];
            assert!(matches!(
                ff.shoot(&vis, &shooter, &receivers, &mut short),
                Err(Error::LengthMismatch { .. })
            ));
            // No receivers at all.
            let none = Receivers::at_element_centres(&[], &[], &[]);
            let report = ff
                .shoot(&Visibility::empty(), &shooter, &none, &mut [])
                .unwrap();
            assert_eq!(report.n_receivers, 0);
            // Receivers behind a one-sided shooter, and in its plane, get nothing.
            let points = [vec3(0.25, 0.25, -1.0), vec3(0.75, 0.25, 0.0)];
            let normals = [Vec3::Z, Vec3::Z];
            let areas = [0.25, 0.25];
            let behind = Receivers::at_element_centres(&points, &normals, &areas);
            let empty = Visibility::empty();
            let mut out = [1.0; 2];
            ff.shoot(&empty, &shooter, &behind, &mut out).unwrap();
            assert_eq!(out, [0.0, 0.0], "{kind}");
        }
    }
    // Bad settings.
    let bad = radiosity_formfactor::HemicubeParams {
        resolution: 3,
        ..Default::default()
    };
    assert!(FormFactors::new(Method::Hemicube(bad)).is_err());
    assert!(matches!(
        "radiance".parse::<MethodKind>(),
        Err(Error::UnknownMethod { .. })
    ));
    for kind in MethodKind::ALL {
        assert_eq!(kind.name().parse::<MethodKind>().unwrap(), kind);
    }
}

#[test]
fn methods_agree_on_the_rows_of_a_cornell_room() {
    // One shot from a 0.2 × 0.2 light under the ceiling of a room with two boxes: the share of
    // the light's power reaching each surface, F_i→S = Σ_{j∈S} F_ji·A_j/A_i, from every method
    // against the analytic method's high preset (the oracle), on surfaces receiving > 2%.
    let scene = cornell_room(0.05);
    let vis = scene.visibility();
    let receivers = scene.receivers();
    let light = CEILING_LIGHT;
    let shooter = Shooter::new(0, &light, false).unwrap();
    let row = |method: Method| {
        let mut ff = FormFactors::new(method).unwrap();
        let mut out = vec![0.0f32; receivers.len()];
        ff.shoot(&vis, &shooter, &receivers, &mut out).unwrap();
        let per_surface: Vec<f64> = scene
            .surfaces
            .iter()
            .map(|r| {
                r.clone()
                    .map(|j| (out[j] * scene.areas[j]) as f64)
                    .sum::<f64>()
                    / shooter.area() as f64
            })
            .collect();
        per_surface
    };
    let oracle = row(Method::high(MethodKind::Analytic));
    let total: f64 = oracle.iter().sum();
    assert!((total - 1.0).abs() < 0.01, "closed room, row sum {total}");
    for kind in MethodKind::ALL {
        let got = row(Method::new(kind));
        let tol = match kind {
            // The accuracy targets (measured: analytic within 0.09% of its high
            // preset, ray-cast 0.16%).
            MethodKind::Analytic => 0.002,
            MethodKind::Raycast => 0.01,
            // One hemicube sees shadows as a point light at the light's centre casts them:
            // 2.4% too much light on the floor (`eyes: 1`, checked below). The default's
            // automatic eyes render 3 × 3 for this light (its radius times the mean inverse
            // distance of what it lights is 0.25): within 0.03%.
            MethodKind::Hemicube => 0.02,
        };
        for (s, (g, o)) in got.iter().zip(&oracle).enumerate() {
            if *o > 0.02 {
                let err = (g - o).abs() / o;
                eprintln!(
                    "{kind:<9} surface {s:2}: {g:.5} vs {o:.5} ({:.2}%)",
                    100.0 * err
                );
                assert!(err < tol, "{kind} surface {s}: {g} vs {o}");
            }
        }
    }
    // One eye: the floor, in the boxes' shadows as a point light casts them, reads high.
    let one_eye = row(Method::Hemicube(HemicubeParams {
        eyes: 1,
        ..Default::default()
    }));
    let floor = one_eye[0] / oracle[0] - 1.0;
    eprintln!("hemicube, one eye: floor {:+.2}%", 100.0 * floor);
    assert!(floor > 0.015, "one eye: floor {:+.2}%", 100.0 * floor);
}

/// A receiver whose plane cuts the shooter, with the shooter's centre behind that plane: the
/// side of a box that floats above a unit square, the box over the square's middle third
/// (x from 1/3 to 2/3). Its −x face sees the square's part x < 1/3, unoccluded, so each of
/// its elements takes the exact point-to-polygon value (Lambert's contour formula, which
/// clips the square to the element's plane). The hemicube's eye, at the square's centre,
/// sees only the box's underside there: a z-buffer alone gives these elements nothing.
#[test]
fn a_receiver_whose_plane_cuts_the_shooter_takes_the_part_in_front() {
    let mut scene = Scene::new();
    let floor = scene.add_rect(Vec3::ZERO, Vec3::X, Vec3::Y, 2, 2);
    let (x0, x1, y0, y1, z0, z1) = (1.0 / 3.0, 2.0 / 3.0, 0.3, 0.7, 1.5, 2.5);
    // The box's faces, fronts outwards: −x (the receivers), +x, −y, +y, bottom, top.
    let side = scene.add_rect(
        vec3(x0, y0, z0),
        vec3(0.0, 0.0, z1 - z0),
        vec3(0.0, y1 - y0, 0.0),
        4,
        8,
    );
    scene.add_rect(
        vec3(x1, y0, z0),
        vec3(0.0, y1 - y0, 0.0),
        vec3(0.0, 0.0, z1 - z0),
        2,
        2,
    );
    scene.add_rect(
        vec3(x0, y0, z0),
        vec3(x1 - x0, 0.0, 0.0),
        vec3(0.0, 0.0, z1 - z0),
        2,
        2,
    );
    scene.add_rect(
        vec3(x0, y1, z0),
        vec3(0.0, 0.0, z1 - z0),
        vec3(x1 - x0, 0.0, 0.0),
        2,
        2,
    );
    scene.add_rect(
        vec3(x0, y0, z0),
        vec3(0.0, y1 - y0, 0.0),
        vec3(x1 - x0, 0.0, 0.0),
        2,
        2,
    );
    scene.add_rect(
        vec3(x0, y0, z1),
        vec3(x1 - x0, 0.0, 0.0),
        vec3(0.0, y1 - y0, 0.0),
        2,
        2,
    );
    let vis = scene.visibility();
    let receivers = scene.receivers();
    let square = &scene.outlines[floor];
    for (name, method) in presets() {
        let mut ff = FormFactors::new(method).unwrap();
        let shooter = Shooter::new(0, square, false).unwrap();
        let mut out = vec![0.0; receivers.len()];
        ff.shoot(&vis, &shooter, &receivers, &mut out).unwrap();
        let (mut ours, mut truth) = (0.0f64, 0.0f64);
        for e in scene.surfaces[side].clone() {
            let (c, n) = (scene.centres[e], scene.normals[e]);
            let exact = radiosity_formfactor::point_to_polygon(c, n, square);
            assert!(exact > 0.0, "{c}: {exact}");
            ours += out[e] as f64;
            truth += exact as f64;
            let err = out[e] / exact - 1.0;
            // The accuracy targets: analytic 0.2%, hemicube 2%, per receiver. Ray-cast is a
            // Monte Carlo estimate per receiver (standard deviation over 200 seeds 1.0% at its
            // default samples here, 12% with `draft`; 1.8% and 23% when it sampled the whole
            // square; unbiased within 0.05% and 0.6%): its mean is checked below.
            let tolerance = match method.kind() {
                MethodKind::Analytic => 0.002,
                MethodKind::Hemicube => 0.02,
                MethodKind::Raycast => continue,
            };
            assert!(
                err.abs() <= tolerance,
                "{} {name}: element at {c} has F = {} against {exact} ({:+.2}%)",
                method.kind(),
                out[e],
                err * 100.0
            );
        }
        // The face's form factor to the square (its elements have equal areas): ray-cast
        // within 1% at its default samples (3% with `draft`, as for the closed forms).
        let err = ours / truth - 1.0;
        eprintln!(
            "{} {name}: the face's mean {:+.2}%",
            method.kind(),
            100.0 * err
        );
        let tolerance = match (method.kind(), name) {
            (MethodKind::Raycast, "draft") => 0.03,
            (MethodKind::Raycast, _) => 0.01,
            _ => 0.002,
        };
        assert!(
            err.abs() <= tolerance,
            "{} {name}: {:+.2}%",
            method.kind(),
            100.0 * err
        );
    }
}

/// A hemicube with `eyes × eyes` parts sums the parts' values: with nothing in the way, each
/// receiver's form factor is the whole shooter's exact one (Lambert's contour formula is
/// additive over a partition), so parts that overlap, leave gaps or drop more than slivers
/// show. A square, and a regular hexagon whose grid cells clip to irregular parts.
#[test]
fn hemicube_eyes_partition_the_shooter() {
    let (scene, bottom, _) = opposed_squares(1.0, 8);
    let vis = Visibility::empty();
    let receivers = scene.receivers();
    let square = [
        vec3(-0.5, -0.5, 1.0),
        vec3(-0.5, 0.5, 1.0),
        vec3(0.5, 0.5, 1.0),
        vec3(0.5, -0.5, 1.0),
    ];
    // Clockwise seen from above: facing down, at the receivers.
    let hexagon: Vec<Vec3> = (0..6)
        .map(|k| {
            let a = -(k as f32) * std::f32::consts::TAU / 6.0 + 0.3;
            vec3(0.6 * a.cos(), 0.6 * a.sin(), 1.0)
        })
        .collect();
    for (name, poly) in [("square", &square[..]), ("hexagon", &hexagon[..])] {
        let shooter = Shooter::new(0, poly, false).unwrap();
        for eyes in 1..=4 {
            let method = Method::Hemicube(HemicubeParams {
                eyes,
                ..Default::default()
            });
            let mut ff = FormFactors::new(method).unwrap();
            let mut out = vec![0.0; receivers.len()];
            ff.shoot(&vis, &shooter, &receivers, &mut out).unwrap();
            for e in scene.surfaces[bottom].clone() {
                let (c, n) = (scene.centres[e], scene.normals[e]);
                let exact = radiosity_formfactor::point_to_polygon(c, n, poly);
                let err = out[e] / exact - 1.0;
                assert!(
                    err.abs() < 2e-4,
                    "{name}, {eyes} eyes: at {c} F = {} against {exact} ({:+.4}%)",
                    out[e],
                    100.0 * err
                );
            }
        }
    }
}
