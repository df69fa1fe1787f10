//! Receiver row sums in a closed cube: for every receiver j, Σ_i F_j→i over all shooting patches
//! is 1 (the invariant that makes a furnace enclosure uniform), for every method and preset, on
//! cubes meshed the way the mesher does it; and sub-pixel receivers of the hemicube.

mod support;

use glam::{Vec3, vec3};
use radiosity_formfactor::{
    FormFactors, HemicubeParams, Method, MethodKind, Receivers, Shooter, Visibility,
    VisibilityBuilder, point_to_shooter,
};
use support::*;

/// Largest allowed |Σ_i F_j→i − 1| over the receivers.
fn tolerance(method: &Method, preset: &str) -> f64 {
    match (method.kind(), preset) {
        // Exact unoccluded values, and in a convex room every visibility ray is clear.
        (MethodKind::Analytic, _) => 1e-3,
        // Exact unoccluded values times the fraction of each element the z-buffer kept.
        (MethodKind::Hemicube, _) => 5e-3,
        // The ray-cast reads low next to the edges the receiver's face shares with the
        // shooter's (the disc form ΔA/(πr² + ΔA) and few samples at grazing angles): worst
        // 0.19% at the default preset (cells split down to 0.1% of πr²), 10.8% at the draft
        // one, which splits little and is meant for previews (the 1% target is for the
        // default).
        (MethodKind::Raycast, "draft") => 0.12,
        (MethodKind::Raycast, "default") => 5e-3,
        (MethodKind::Raycast, _) => 5e-3,
    }
}

#[test]
fn every_receiver_in_a_closed_cube_sees_a_total_form_factor_of_one() {
    // Faces of 4 × 4 patches of 5 × 5 elements, and 2 × 2 patches of 10 × 10 elements: every
    // patch shoots once to every element centre. The hemicube's receivers are all elements; the
    // point methods', by the cube's symmetry, the floor's (every face is meshed alike).
    let mut failures = Vec::new();
    for (patches, elements) in [(4, 5), (2, 10)] {
        let (scene, polys) = patched_cube(patches, elements);
        let vis = scene.visibility();
        let all = scene.receivers();
        let n_floor = scene.surfaces[patches * patches - 1].end;
        let floor = Receivers::at_element_centres(
            &scene.centres[..n_floor],
            &scene.normals[..n_floor],
            &scene.areas[..n_floor],
        );
        for (preset, method) in presets() {
            let receivers = if method.kind() == MethodKind::Hemicube {
                &all
            } else {
                &floor
            };
            let sums = receiver_row_sums(method, &vis, &polys, receivers);
            let (worst_j, worst) = sums
                .iter()
                .map(|s| (s - 1.0).abs())
                .enumerate()
                .fold((0, 0.0), |a, b| if b.1 > a.1 { b } else { a });
            eprintln!(
                "{patches}×{patches} patches of {elements}×{elements}: {:<9} {preset:<8} worst \
                 |Σ F − 1| = {:.3}% at {}",
                method.kind().name(),
                100.0 * worst,
                scene.centres[worst_j]
            );
            if worst > tolerance(&method, preset) {
                failures.push(format!(
                    "{} {preset}, {patches}×{patches} patches: Σ F = {} at {}",
                    method.kind(),
                    sums[worst_j],
                    scene.centres[worst_j]
                ));
            }
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

#[test]
fn hemicube_receivers_smaller_than_a_pixel_keep_their_form_factor() {
    // A unit square light at height 1 and, below it, receivers far smaller than a pixel of the
    // hemicube (side 1e-4 at distance ≥ 1, against 2/res across): none covers a pixel centre, so
    // their visibility comes from the z-buffer lookup (or a ray, in the near field), and each
    // reads the exact point-to-polygon value.
    let light = [Vec3::Z, Vec3::Y + Vec3::Z, Vec3::ONE, Vec3::X + Vec3::Z];
    let h = 5e-5;
    let mut tris = Vec::new();
    let mut ids = Vec::new();
    let mut points = Vec::new();
    for k in 0..16u32 {
        let c = vec3(0.1 + 0.05 * k as f32, 0.3, 0.0);
        let [a, b, cc, d] = [
            c + vec3(-h, -h, 0.0),
            c + vec3(h, -h, 0.0),
            c + vec3(h, h, 0.0),
            c + vec3(-h, h, 0.0),
        ];
        tris.extend([[a, b, cc], [a, cc, d]]);
        ids.extend([k, k]);
        points.push(c);
    }
    let vis = VisibilityBuilder::from_triangles(&tris, &ids)
        .build()
        .unwrap();
    let normals = vec![Vec3::Z; points.len()];
    let areas = vec![4.0 * h * h; points.len()];
    let receivers = Receivers::at_element_centres(&points, &normals, &areas);
    let shooter = Shooter::new(0, &light, false).unwrap();
    let far = |p: HemicubeParams| {
        Method::Hemicube(HemicubeParams {
            near_field_radii: 0.0,
            ..p
        })
    };
    for method in [
        Method::draft(MethodKind::Hemicube),
        Method::new(MethodKind::Hemicube),
        Method::high(MethodKind::Hemicube),
        far(HemicubeParams::draft()),
        far(HemicubeParams::default()),
        far(HemicubeParams::high()),
    ] {
        let mut ff = FormFactors::new(method).unwrap();
        let mut out = vec![0.0; points.len()];
        ff.shoot(&vis, &shooter, &receivers, &mut out).unwrap();
        for (f, p) in out.iter().zip(&points) {
            let want = point_to_shooter(*p, Vec3::Z, &shooter);
            assert!((f - want).abs() < 1e-6 * want.max(1.0), "{f} vs {want}");
        }
    }
}

/// The hemicube's reciprocity mode (the solver's estimator for weak shots) against the exact
/// values: each shot delivers the shooter's power (Σ_j A_j F_j→i = A_i in a closed cube; the
/// classic values hand out the pixels' delta form factors, which sum to 1, and the near field's
/// exact values differ by a little from their pixels' share: within 1%), and, over
/// many random rotations, each far receiver's value averages to the analytic one (unbiased).
#[test]
fn reciprocity_conserves_each_shot_and_averages_to_the_exact_values() {
    let (scene, polys) = patched_cube(4, 5);
    let vis = scene.visibility();
    let receivers = scene.receivers();
    let shooter_idx = 5; // a floor patch off the centre
    let shooter = Shooter::new(shooter_idx as u32, &polys[shooter_idx], false).unwrap();
    let mut exact = vec![0.0f32; receivers.len()];
    FormFactors::new(Method::high(MethodKind::Analytic))
        .unwrap()
        .shoot(&vis, &shooter, &receivers, &mut exact)
        .unwrap();
    let mean = conserving_shots_mean(&vis, &shooter, &receivers, &scene.areas, 128);
    // Far receivers (the ceiling, 1 away; the shooter's radius is 0.18), averaged over 64
    // rotations: the ceiling as a whole within 1.5% of the exact value (+1.1%), elements within
    // 4% RMS (10 pixels each at 128 across: the classic hemicube's aliasing, which shrinks as
    // shots add up but, with rotations about the normal only, not to zero).
    let ceiling = scene.surfaces[16].start..scene.surfaces[31].end;
    let n = ceiling.len() as f64;
    let (mut squares, mut sum_mean, mut sum_exact) = (0.0f64, 0.0f64, 0.0f64);
    for j in ceiling {
        let e = f64::from(exact[j]);
        squares += (mean[j] / e - 1.0).powi(2);
        sum_mean += mean[j] * f64::from(scene.areas[j]);
        sum_exact += e * f64::from(scene.areas[j]);
    }
    let rms = (squares / n).sqrt();
    eprintln!(
        "reciprocity: ceiling {:+.2}%, elements {:.2}% RMS",
        (sum_mean / sum_exact - 1.0) * 100.0,
        rms * 100.0
    );
    assert!((sum_mean / sum_exact - 1.0).abs() < 0.015);
    assert!(rms < 0.04);
}

/// Grouped receivers (patches drawn instead of elements, as the solver's weakest shots do):
/// each shot still hands on the shooter's whole power (Σ_j A_j F_ji = A_i within 1%); in
/// every single shot, whatever the rotation, each patch in plain view takes its elements'
/// exact values (the pixels decide only what is shown, so no rotation's aliasing is carried
/// from shot to shot); and a patch hidden from the shooter's centre gets nothing while one in
/// plain view keeps its exact value.
#[test]
fn grouped_receivers_conserve_each_shot_and_average_to_the_exact_values() {
    let (scene, polys) = patched_cube(4, 5);
    let vis = scene.visibility();
    let groups = scene.groups();
    let receivers = Receivers::at_element_centres_in_groups(
        &scene.centres,
        &scene.normals,
        &scene.areas,
        groups.links(),
    );
    receivers.validate().unwrap();
    let shooter_idx = 5;
    let shooter = Shooter::new(shooter_idx as u32, &polys[shooter_idx], false).unwrap();
    let mut exact = vec![0.0f32; receivers.len()];
    FormFactors::new(Method::high(MethodKind::Analytic))
        .unwrap()
        .shoot(&vis, &shooter, &scene.receivers(), &mut exact)
        .unwrap();
    let mean = conserving_shots_mean(&vis, &shooter, &receivers, &scene.areas, 64);
    // The ceiling's patches (1 away, beyond 2 shooter radii of 0.18), in each of 16 single
    // shots: every patch's elements read their exact values within 0.1%, and so does their
    // mean over the 64 rotations. (Spreading each patch's sum of delta form factors over its
    // elements instead, as this estimator did until session 21, put them up to 4.3% off in
    // single shots and 1.4% off on average: a patch covers about 40 pixels at 64 across.)
    let mut out = vec![0.0f32; receivers.len()];
    let mut worst_shot = 0.0f64;
    for seed in 0..16 {
        let params = HemicubeParams {
            resolution: 64,
            reciprocity: true,
            seed,
            ..HemicubeParams::default()
        };
        FormFactors::new(Method::Hemicube(params))
            .unwrap()
            .shoot(&vis, &shooter, &receivers, &mut out)
            .unwrap();
        for j in scene.surfaces[16].start..scene.surfaces[31].end {
            worst_shot = worst_shot.max((f64::from(out[j]) / f64::from(exact[j]) - 1.0).abs());
        }
    }
    let (mut worst, mut squares, mut n) = (0.0f64, 0.0f64, 0.0f64);
    for k in 16..32 {
        let range = scene.surfaces[k].clone();
        let (mut got, mut want) = (0.0f64, 0.0f64);
        for j in range.clone() {
            let a = f64::from(scene.areas[j]);
            got += mean[j] * a;
            want += f64::from(exact[j]) * a;
        }
        worst = worst.max((got / want - 1.0).abs());
        for j in range {
            squares += (mean[j] / f64::from(exact[j]) - 1.0).powi(2);
            n += 1.0;
        }
    }
    let rms = (squares / n).sqrt();
    eprintln!(
        "grouped: ceiling elements within {:.3}% in every shot; patches' means within {:.3}%, elements' {:.3}% RMS",
        worst_shot * 100.0,
        worst * 100.0,
        rms * 100.0
    );
    assert!(worst_shot < 1e-3, "{worst_shot}");
    assert!(worst < 1e-3 && rms < 1e-3, "{worst} {rms}");

    // A plate at half height hides the ceiling patch right above the shooter (x, y in [0.25,
    // 0.5]) from the shooter's centre (0.375, 0.375, 0): that patch gets nothing, a ceiling
    // patch in plain view (x, y in [0.75, 1]) its exact value within 3% as before.
    let mut blocked = patched_cube(4, 5).0;
    blocked.add_blocker(
        vec3(0.3, 0.3, 0.5),
        vec3(0.15, 0.0, 0.0),
        vec3(0.0, 0.15, 0.0),
    );
    let vis = blocked.visibility();
    let groups = blocked.groups();
    let receivers = Receivers::at_element_centres_in_groups(
        &blocked.centres,
        &blocked.normals,
        &blocked.areas,
        groups.links(),
    );
    receivers.validate().unwrap();
    let mut ff = FormFactors::new(Method::Hemicube(HemicubeParams {
        resolution: 64,
        reciprocity: true,
        ..HemicubeParams::default()
    }))
    .unwrap();
    let mut out = vec![0.0f32; receivers.len()];
    ff.shoot(&vis, &shooter, &receivers, &mut out).unwrap();
    let above = blocked
        .surfaces
        .iter()
        .position(|r| {
            let c = blocked.centres[r.start];
            c.z > 0.99 && (0.25..0.5).contains(&c.x) && (0.25..0.5).contains(&c.y)
        })
        .unwrap();
    assert!(
        out[blocked.surfaces[above].clone()]
            .iter()
            .all(|&f| f == 0.0)
    );
    let clear = blocked
        .surfaces
        .iter()
        .position(|r| {
            let c = blocked.centres[r.start];
            c.z > 0.99 && c.x > 0.75 && c.y > 0.75
        })
        .unwrap();
    let range = blocked.surfaces[clear].clone();
    let got: f64 = range.clone().map(|j| f64::from(out[j])).sum();
    let want: f64 = range.map(|j| f64::from(exact[j])).sum();
    assert!((got / want - 1.0).abs() < 0.03, "{got} vs {want}");
}

/// 64 classic-hemicube shots (reciprocity, `resolution` across) from `shooter` with seeds 0 to
/// 63, each of which must hand on the shooter's whole power (Σ_j A_j F_ji = A_i within 1%);
/// returns each receiver's mean value.
fn conserving_shots_mean(
    vis: &Visibility,
    shooter: &Shooter<'_>,
    receivers: &Receivers<'_>,
    areas: &[f32],
    resolution: u32,
) -> Vec<f64> {
    let a_i = f64::from(shooter.area());
    let mut mean = vec![0.0f64; receivers.len()];
    let mut out = vec![0.0f32; receivers.len()];
    let seeds = 64;
    for seed in 0..seeds {
        let params = HemicubeParams {
            resolution,
            reciprocity: true,
            seed,
            ..HemicubeParams::default()
        };
        FormFactors::new(Method::Hemicube(params))
            .unwrap()
            .shoot(vis, shooter, receivers, &mut out)
            .unwrap();
        let power: f64 = out
            .iter()
            .zip(areas)
            .map(|(&f, &a)| f64::from(f) * f64::from(a))
            .sum();
        assert!(
            (power / a_i - 1.0).abs() < 1e-2,
            "seed {seed}: Σ A_j F_ji / A_i = {}",
            power / a_i
        );
        for (m, &f) in mean.iter_mut().zip(&out) {
            *m += f64::from(f) / f64::from(seeds as u32);
        }
    }
    mean
}

/// One estimator switched between settings (as the solver's tiers share one) gives the same
/// bits as a fresh estimator for each setting, back and forth, and refuses bad settings.
#[test]
fn switching_settings_keeps_buffers_and_gives_the_same_bits() {
    let (scene, polys) = patched_cube(2, 5);
    let vis = scene.visibility();
    let receivers = scene.receivers();
    let shooter = Shooter::new(1, &polys[1], false).unwrap();
    let full = Method::new(MethodKind::Hemicube);
    let weak = Method::Hemicube(HemicubeParams {
        resolution: 128,
        reciprocity: true,
        ..HemicubeParams::default()
    });
    let fresh = |m: Method| {
        let mut out = vec![0.0f32; receivers.len()];
        FormFactors::new(m)
            .unwrap()
            .shoot(&vis, &shooter, &receivers, &mut out)
            .unwrap();
        out
    };
    let (want_full, want_weak) = (fresh(full), fresh(weak));
    let mut ff = FormFactors::new(full).unwrap();
    let mut out = vec![0.0f32; receivers.len()];
    for (m, want) in [
        (full, &want_full),
        (weak, &want_weak),
        (full, &want_full),
        (
            Method::new(MethodKind::Analytic),
            &fresh(Method::new(MethodKind::Analytic)),
        ),
        (weak, &want_weak),
    ] {
        ff.set_method(m).unwrap();
        ff.shoot(&vis, &shooter, &receivers, &mut out).unwrap();
        assert!(out == *want, "{m:?}");
    }
    let bad = Method::Hemicube(HemicubeParams {
        resolution: 7,
        ..HemicubeParams::default()
    });
    assert!(ff.set_method(bad).is_err());
    assert_eq!(*ff.method(), weak);
}

/// A shooter with two dark parts (boxes standing on its two ends, half of it in all): the
/// hemicube, its eye in the strip between them that emits, gives receivers 2 away what that
/// strip alone gives them exactly.
#[test]
fn dark_parts_of_the_shooter_give_nothing() {
    let (scene, _bottom, top) = support::opposed_squares(2.0, 10);
    let vis = scene.visibility();
    let receivers = scene.receivers();
    let square = [
        vec3(-0.5, -0.5, 0.0),
        vec3(0.5, -0.5, 0.0),
        vec3(0.5, 0.5, 0.0),
        vec3(-0.5, 0.5, 0.0),
    ];
    let strip = |x0: f32, x1: f32| {
        vec![
            vec3(x0, -0.5, 0.0),
            vec3(x1, -0.5, 0.0),
            vec3(x1, 0.5, 0.0),
            vec3(x0, 0.5, 0.0),
        ]
    };
    let (open, dark) = (strip(-0.25, 0.25), [strip(-0.5, -0.25), strip(0.25, 0.5)]);
    let whole = Shooter::new(0, &square, false).unwrap();
    let shooter = whole.with_eye(vec3(0.0, 0.0, 0.0)).with_dark_parts(&dark);
    let mut out = vec![0.0f32; receivers.len()];
    FormFactors::new(Method::new(MethodKind::Hemicube))
        .unwrap()
        .shoot(&vis, &shooter, &receivers, &mut out)
        .unwrap();
    let mut exact = vec![0.0f32; receivers.len()];
    FormFactors::new(Method::high(MethodKind::Analytic))
        .unwrap()
        .shoot(
            &vis,
            &Shooter::new(0, &open, false).unwrap(),
            &receivers,
            &mut exact,
        )
        .unwrap();
    let ours = scene.area_mean(&out.iter().map(|&f| f64::from(f)).collect::<Vec<_>>(), top);
    let want = scene.area_mean(
        &exact.iter().map(|&f| f64::from(f)).collect::<Vec<_>>(),
        top,
    );
    assert!((ours / want - 1.0).abs() < 0.02, "{ours} vs {want}");
    // Without the dark parts the whole square's light would arrive: about twice as much.
    let mut all = vec![0.0f32; receivers.len()];
    FormFactors::new(Method::new(MethodKind::Hemicube))
        .unwrap()
        .shoot(&vis, &whole, &receivers, &mut all)
        .unwrap();
    let all = scene.area_mean(&all.iter().map(|&f| f64::from(f)).collect::<Vec<_>>(), top);
    assert!(all > 1.8 * want, "{all} vs {want}");
}
