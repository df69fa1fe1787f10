//! The solver against closed forms: the furnace, two facing plates solved exactly, lights by
//! the inverse-square law, energy bookkeeping, determinism.

use std::f64::consts::PI;
use std::ops::ControlFlow;
use std::path::Path;

use glam::{DVec3, Vec3};
use radiosity_formfactor::{Method, MethodKind};
use radiosity_mesh::Mesh;
use radiosity_scene::{FormFactorMethod, Light, Material, MeshSettings, Scene, SceneBuilder};
use radiosity_solve::{Shot, Solver, SolverOptions, StopReason};

fn scene(json: &str) -> Scene {
    Scene::from_json_str(json, Path::new("test.json")).unwrap()
}

fn cube(reflectance: [f32; 3], emission: [f32; 3]) -> Scene {
    let mut s =
        Scene::load(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/furnace.json"))
            .unwrap();
    s.materials[0].reflectance = Vec3::from(reflectance);
    s.materials[0].emission = Vec3::from(emission);
    s
}

fn options(scene: &Scene, kind: MethodKind, stop: f64) -> SolverOptions {
    let mut o = SolverOptions::from_scene(scene);
    o.method = Method::new(kind);
    o.stop.unshot_fraction = stop;
    o
}

fn solve(scene: &Scene, mesh_settings: MeshSettings, options: SolverOptions) -> Solver {
    let mesh = Mesh::from_scene_with(scene, &mesh_settings).unwrap();
    let mut solver = Solver::new(scene, mesh, options).unwrap();
    let reason = solver.run(|_| ControlFlow::Continue(())).unwrap();
    assert_eq!(reason, StopReason::Converged);
    solver
}

fn coarse(elements: u32) -> MeshSettings {
    MeshSettings {
        elements: Some(elements),
        ..MeshSettings::default()
    }
}

fn assert_furnace(solver: &Solver, exact: DVec3, tolerance: f64, what: &str) {
    let mut worst: f64 = 0.0;
    for b in solver.radiosity() {
        for c in 0..3 {
            worst = worst.max((b[c] / exact[c] - 1.0).abs());
        }
    }
    assert!(worst < tolerance, "{what}: worst element error {worst:.5}");
}

const FURNACE_METHODS: [MethodKind; 3] = MethodKind::ALL;

/// Worst element error allowed in the furnace (ρ = 0.5) and the tinted furnace (ρ up to 0.8,
/// which multiplies form-factor row-sum errors by ρ/(1 − ρ) = 4).
fn furnace_tolerance(kind: MethodKind, tinted: bool) -> f64 {
    match (kind, tinted) {
        // Achieved: analytic and hemicube well inside; ray-cast 0.15% and 0.46% tinted.
        (MethodKind::Analytic, _) => 0.005,
        (MethodKind::Raycast, _) => 0.005,
        (MethodKind::Hemicube, _) => 0.005,
    }
}

#[test]
fn the_furnace_is_uniform_at_pi_le_over_one_minus_rho() {
    let s = cube([0.5; 3], [1.0; 3]);
    for kind in FURNACE_METHODS {
        let solver = solve(&s, coarse(600), options(&s, kind, 1e-4));
        assert_furnace(
            &solver,
            DVec3::splat(2.0 * PI),
            furnace_tolerance(kind, false),
            kind.name(),
        );
    }
}

#[test]
fn a_tinted_furnace_is_exact_per_channel() {
    let (rho, le) = ([0.3, 0.5, 0.8], [1.0, 2.0, 0.5]);
    let s = cube(rho, le);
    let exact = Vec3::from(le).as_dvec3() * PI / (DVec3::ONE - Vec3::from(rho).as_dvec3());
    for kind in FURNACE_METHODS {
        let solver = solve(&s, coarse(600), options(&s, kind, 1e-5));
        assert_furnace(&solver, exact, furnace_tolerance(kind, true), kind.name());
    }
}

/// The furnace with a free-standing two-sided plate of the same material inside: each face of
/// the plate is a surface of the enclosure like the walls, so every element, on both faces,
/// must come out at π·Le/(1 − ρ) too; a plate with one radiosity for both faces, or that
/// received on one face only, would not.
#[test]
fn a_two_sided_plate_in_the_furnace_is_uniform_on_both_faces() {
    let mut s = cube([0.5; 3], [1.0; 3]);
    let mut plate = s.objects[0].clone();
    plate.name = "plate".into();
    plate.polygons.truncate(1);
    plate.polygons[0].vertices = vec![
        Vec3::new(0.5, 0.2, 0.2),
        Vec3::new(0.5, 0.8, 0.2),
        Vec3::new(0.5, 0.8, 0.8),
        Vec3::new(0.5, 0.2, 0.8),
    ];
    s.objects.push(plate);
    s.materials[0].two_sided = true;
    let mesh_settings = MeshSettings {
        patch_size: Some(0.25),
        element_size: Some(0.1),
        ..MeshSettings::default()
    };
    for kind in FURNACE_METHODS {
        let solver = solve(&s, mesh_settings, options(&s, kind, 1e-4));
        // The plate's leaves, on both faces.
        let mesh = solver.mesh();
        let faces: Vec<f32> = solver
            .leaves()
            .iter()
            .filter(|e| mesh.element_object()[e.index()] == 1)
            .map(|e| mesh.element_normals()[e.index()].x)
            .collect();
        assert!(faces.iter().any(|&x| x > 0.99) && faces.iter().any(|&x| x < -0.99));
        // The walls are two-sided as well: their outer faces see nothing and emit their π·Le
        // into the void, which leaves them at π·Le.
        let inner: Vec<usize> = (0..solver.leaves().len())
            .filter(|&k| {
                let e = solver.leaves()[k];
                let (c, n) = (
                    mesh.element_centres()[e.index()],
                    mesh.element_normals()[e.index()],
                );
                mesh.element_object()[e.index()] == 1 || n.dot(Vec3::splat(0.5) - c) > 0.0
            })
            .collect();
        let mut worst: f64 = 0.0;
        for &k in &inner {
            worst = worst.max((solver.radiosity()[k].x / (2.0 * PI) - 1.0).abs());
        }
        for k in (0..solver.leaves().len()).filter(|k| !inner.contains(k)) {
            assert!((solver.radiosity()[k].x / PI - 1.0).abs() < 1e-9);
        }
        // The hemicube sees the plate from each patch's centre only, which misjudges what the
        // plate hides from the rest of the patch: 1.6% here, 7% with patches twice as large.
        let tolerance = match kind {
            MethodKind::Hemicube => 0.02,
            _ => furnace_tolerance(kind, false) + 0.003,
        };
        assert!(
            worst < tolerance,
            "{}: worst inner element error {worst:.5}",
            kind.name()
        );
        assert!(solver.energy().imbalance() < 1e-6);
    }
}

const PARTITION: &str = r#"{"materials": {
              "wall": {"reflectance": [0.5, 0.5, 0.5]},
              "partition": {"reflectance": [0.8, 0.8, 0.8], "two_sided": true}},
            "objects": [
              {"name": "room", "material": "wall", "polygons": [
                [[0,0,1],[0.5,0,1],[0.5,0,0],[0,0,0]], [[0.5,0,1],[1,0,1],[1,0,0],[0.5,0,0]],
                [[0.5,1,0],[0.5,1,1],[0,1,1],[0,1,0]], [[1,1,0],[1,1,1],[0.5,1,1],[0.5,1,0]],
                [[0,1,0],[0,1,1],[0,0,1],[0,0,0]], [[1,0,1],[1,1,1],[1,1,0],[1,0,0]],
                [[0.5,0,0],[0.5,1,0],[0,1,0],[0,0,0]], [[1,0,0],[1,1,0],[0.5,1,0],[0.5,0,0]],
                [[0,1,1],[0.5,1,1],[0.5,0,1],[0,0,1]], [[0.5,1,1],[1,1,1],[1,0,1],[0.5,0,1]]]},
              {"name": "partition", "material": "partition", "polygons": [
                [[0.5,0,0],[0.5,1,0],[0.5,1,1],[0.5,0,1]]]}],
            "lights": [{"type": "point", "position": [0.25, 0.5, 0.5],
                        "intensity": [1, 1, 1]}]}"#;

/// A closed room split in two by a two-sided partition, lit by a lamp on one side only: the
/// other side, partition face included, stays dark, while the lit face reflects. (The walls
/// are modelled in halves that meet under the partition, as a room with a partition is.)
#[test]
fn a_two_sided_partition_keeps_the_dark_side_dark() {
    let s = scene(PARTITION);
    for kind in FURNACE_METHODS {
        let solver = solve(&s, coarse(1500), options(&s, kind, 1e-4));
        let mesh = solver.mesh();
        let (mut lit_face, mut dark) = (0.0f64, 0.0f64);
        for (k, e) in solver.leaves().iter().enumerate() {
            let (c, n) = (
                mesh.element_centres()[e.index()],
                mesh.element_normals()[e.index()],
            );
            let b = solver.radiosity()[k].x;
            let on_partition = mesh.element_object()[e.index()] == 1;
            if on_partition && n.x < 0.0 {
                lit_face = lit_face.max(b);
            } else if (on_partition && n.x > 0.0) || c.x > 0.5 + 1e-4 {
                dark = dark.max(b);
            }
        }
        // Unoccluded, the partition's centre gets I/d² = 16 W·m⁻² and reflects 0.8 of it.
        assert!(
            lit_face > 0.8 * 16.0,
            "{}: lit face {lit_face}",
            kind.name()
        );
        // The point methods leak nothing; the hemicube a few 1e-6 of the lit face where the
        // partition meets the walls (a pixel's footprint at the contact line).
        assert!(
            dark <= 1e-5 * lit_face,
            "{}: the dark side reads {dark} (lit face {lit_face})",
            kind.name()
        );
        assert!(solver.energy().imbalance() < 1e-6);
    }
}

/// Differential area below one corner of an a×b rectangle at distance c, parallel
/// (Howell's catalogue, in REFERENCE.md).
fn corner_ff(a: f64, b: f64, c: f64) -> f64 {
    let (x, y) = (a / c, b / c);
    let (sx, sy) = ((1.0 + x * x).sqrt(), (1.0 + y * y).sqrt());
    (x / sx * (y / sx).atan() + y / sy * (x / sy).atan()) / (2.0 * PI)
}

#[test]
fn two_facing_plates_match_the_exact_two_by_two_system() {
    // Unit squares one unit apart, each one patch and one element; the lower one emits.
    // Each receives F = the centre-to-square form factor (four corner pieces of ½ × ½).
    let s = scene(
        r#"{"materials": {"lamp": {"reflectance": [0.6, 0.6, 0.6], "emission": [1, 2, 3]},
                          "white": {"reflectance": [0.8, 0.4, 0.2]}},
            "objects": [
              {"name": "lamp", "material": "lamp", "polygons": [[[0,0,0],[1,0,0],[1,1,0],[0,1,0]]]},
              {"name": "plate", "material": "white", "polygons": [[[0,0,1],[0,1,1],[1,1,1],[1,0,1]]]}]}"#,
    );
    let f = 4.0 * corner_ff(0.5, 0.5, 1.0);
    let settings = MeshSettings {
        patch_size: Some(1.0),
        element_size: Some(1.0),
        ..MeshSettings::default()
    };
    let solver = solve(&s, settings, options(&s, MethodKind::Analytic, 1e-9));
    assert_eq!(solver.leaves().len(), 2);
    let (rho1, rho2) = (DVec3::splat(0.6), DVec3::new(0.8, 0.4, 0.2));
    let e1 = DVec3::new(1.0, 2.0, 3.0) * PI;
    // B1 = E1 + ρ1·F·B2, B2 = ρ2·F·B1  ⇒  B1 = E1 / (1 − ρ1·ρ2·F²).
    let b1 = e1 / (DVec3::ONE - rho1 * rho2 * f * f);
    let b2 = rho2 * f * b1;
    let got = solver.radiosity();
    for c in 0..3 {
        assert!(
            (got[0][c] / b1[c] - 1.0).abs() < 2e-3,
            "lamp {c}: {} vs {}",
            got[0][c],
            b1[c]
        );
        assert!(
            (got[1][c] / b2[c] - 1.0).abs() < 2e-3,
            "plate {c}: {} vs {}",
            got[1][c],
            b2[c]
        );
    }
    // An open scene: most light escapes, and the books still balance.
    let e = solver.energy();
    assert!(e.escaped.x > 0.5 * e.emitted.x);
    assert!(e.imbalance() < 1e-9);
}

#[test]
fn energy_balances_after_every_shot() {
    let s =
        Scene::load(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/cornell_box.json"))
            .unwrap();
    for overshoot in [false, true] {
        let mut o = options(&s, MethodKind::Hemicube, 1e-3);
        o.overshoot = overshoot;
        o.stop.max_shots = Some(150);
        let mesh = Mesh::from_scene_with(&s, &coarse(2000)).unwrap();
        let mut solver = Solver::new(&s, mesh, o).unwrap();
        let mut worst: f64 = 0.0;
        solver
            .run(|_| ControlFlow::Continue(()))
            .map(|_| ())
            .unwrap();
        for _ in 0..20 {
            solver.step().unwrap();
            worst = worst.max(solver.energy().imbalance());
        }
        assert!(worst < 1e-6, "imbalance {worst}");
        let e = solver.energy();
        assert!(e.absorbed.x > 0.0 && e.unshot.x.abs() < e.emitted.x);
    }
}

#[test]
fn overshooting_and_ambient_do_not_change_the_answer() {
    let s = cube([0.5; 3], [1.0; 3]);
    let run = |overshoot| {
        let mut o = options(&s, MethodKind::Analytic, 1e-5);
        o.overshoot = overshoot;
        solve(&s, coarse(600), o)
    };
    let (plain, over) = (run(false), run(true));
    assert!(
        over.shots() < plain.shots(),
        "{} vs {}",
        over.shots(),
        plain.shots()
    );
    for (a, b) in plain.radiosity().iter().zip(over.radiosity()) {
        assert!((*a - *b).abs().max_element() < 1e-3 * a.x, "{a} vs {b}");
    }
    // Converged: the ambient term is as small as what is left unshot.
    for solver in [&plain, &over] {
        let ambient = solver.ambient();
        assert!(ambient.abs().max_element() < 1e-4 * 2.0 * PI, "{ambient}");
    }
}

#[test]
fn the_ambient_term_estimates_the_missing_light_early() {
    let s = cube([0.5; 3], [1.0; 3]);
    let mut o = options(&s, MethodKind::Analytic, 1e-5);
    o.overshoot = false;
    let mesh = Mesh::from_scene_with(&s, &coarse(600)).unwrap();
    let mut solver = Solver::new(&s, mesh, o).unwrap();
    for _ in 0..5 {
        solver.step().unwrap();
    }
    let exact = 2.0 * PI;
    let mean = |v: &[DVec3]| v.iter().map(|b| b.x).sum::<f64>() / v.len() as f64;
    let without = mean(solver.radiosity());
    let with = mean(&solver.radiosity_with_ambient());
    assert!(
        (with - exact).abs() < 0.5 * (without - exact).abs(),
        "{with} vs {without}"
    );
}

#[test]
fn the_same_bits_on_one_and_two_threads() {
    let s =
        Scene::load(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/cornell_box.json"))
            .unwrap();
    for kind in MethodKind::ALL {
        let run = |threads| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| {
                    let mut o = options(&s, kind, 1e-3);
                    o.stop.max_shots = Some(8);
                    let mesh = Mesh::from_scene_with(&s, &coarse(1000)).unwrap();
                    let mut solver = Solver::new(&s, mesh, o).unwrap();
                    solver.run(|_| ControlFlow::Continue(())).unwrap();
                    (solver.radiosity().to_vec(), solver.energy())
                })
        };
        assert_eq!(run(1), run(2), "{}", kind.name());
    }
}

#[test]
fn releasing_the_shooting_buffers_midway_changes_no_bit() {
    // The Cornell box with adaptive refinement on, so that the rebuild after a release meets
    // a refined mesh too: stopped after 40 shots, released, resumed to convergence, against
    // one uninterrupted solve.
    let s =
        Scene::load(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/cornell_box.json"))
            .unwrap();
    let run = |release: bool| {
        let mut o = options(&s, MethodKind::Hemicube, 1e-2);
        o.refine = Some(radiosity_solve::RefineOptions {
            threshold: 0.3,
            ..Default::default()
        });
        let mesh = Mesh::from_scene_with(&s, &coarse(1500)).unwrap();
        let mut solver = Solver::new(&s, mesh, o).unwrap();
        for _ in 0..40 {
            solver.step().unwrap();
        }
        if release {
            let (unshot, energy) = (solver.unshot_fraction(), solver.energy());
            solver.release_shooting_buffers().unwrap();
            assert!(solver.visibility().is_empty());
            // What a report reads stays.
            assert_eq!(
                (unshot, energy),
                (solver.unshot_fraction(), solver.energy())
            );
        }
        let reason = solver.run(|_| ControlFlow::Continue(())).unwrap();
        assert_eq!(reason, StopReason::Converged);
        (
            solver.radiosity().to_vec(),
            solver.energy(),
            solver.shots(),
            solver.mesh().n_leaves(),
        )
    };
    let (kept, released) = (run(false), run(true));
    assert!(kept.3 > 1500, "refinement split nothing: {}", kept.3);
    assert_eq!(kept, released);
}

// ---------------------------------------------------------------- lights

/// A 4 × 4 floor (facing up, ρ = 0.5) meshed into 0.25 elements, with one light and no
/// other surface: after the light's shot, B = ρ·E at every element centre.
fn lit_floor(light: Light) -> (Scene, Solver) {
    let mut builder = SceneBuilder::new("test.json");
    let floor = builder.material(Material::diffuse("floor", Vec3::splat(0.5)));
    let corners = [
        [-2.0, 0.0, 2.0],
        [2.0, 0.0, 2.0],
        [2.0, 0.0, -2.0],
        [-2.0, 0.0, -2.0],
    ];
    builder
        .polygon("floor", &corners.map(Vec3::from), floor)
        .unwrap();
    builder.light(light).unwrap();
    let s = builder.build().unwrap();
    let settings = MeshSettings {
        patch_size: Some(1.0),
        element_size: Some(0.25),
        ..MeshSettings::default()
    };
    let mesh = Mesh::from_scene_with(&s, &settings).unwrap();
    let mut solver = Solver::new(&s, mesh, options(&s, MethodKind::Analytic, 1e-3)).unwrap();
    let report = solver.step().unwrap().unwrap();
    assert_eq!(report.shot, Shot::Light { light: 0 });
    (s, solver)
}

fn centres(solver: &Solver) -> Vec<Vec3> {
    solver
        .leaves()
        .iter()
        .map(|e| solver.mesh().element_centres()[e.index()])
        .collect()
}

/// The mean over the 0.25 × 0.25 floor element centred at `c` of `f(point)`, by 64 × 64
/// midpoint quadrature (independent of the solver's solid angles).
fn element_mean(c: Vec3, f: impl Fn(Vec3) -> f64) -> f64 {
    let n = 64;
    let h = 0.25 / n as f32;
    let mut sum = 0.0;
    for i in 0..n {
        for j in 0..n {
            let x = c.x - 0.125 + (i as f32 + 0.5) * h;
            let z = c.z - 0.125 + (j as f32 + 0.5) * h;
            sum += f(Vec3::new(x, 0.0, z));
        }
    }
    sum / (n * n) as f64
}

/// Irradiance I·cosθ/d² (per unit intensity) at floor point `p` from a light at `light`.
fn inverse_square(light: Vec3, p: Vec3) -> f64 {
    let d = (light - p).as_dvec3();
    d.normalize().y / d.length_squared()
}

#[test]
fn a_point_light_follows_the_inverse_square_law() {
    let (_, solver) = lit_floor(Light::point(
        "lamp",
        Vec3::new(0.3, 1.5, -0.2),
        Vec3::new(10.0, 20.0, 5.0),
    ));
    let light = Vec3::new(0.3, 1.5, -0.2);
    let mut worst_centre: f64 = 0.0;
    for (c, b) in centres(&solver).iter().zip(solver.radiosity()) {
        // Each element takes the mean of I·cosθ/d² over its area, which differs from the
        // value at its centre by up to 1% under the light.
        let e = DVec3::new(10.0, 20.0, 5.0) * element_mean(*c, |p| inverse_square(light, p));
        let expected = 0.5 * e;
        assert!(
            (*b - expected).abs().max_element() < 2e-5 * expected.max_element(),
            "{c}: {b} vs {expected}"
        );
        let centre = 0.5 * 20.0 * inverse_square(light, *c);
        worst_centre = worst_centre.max((b.y / centre - 1.0).abs());
    }
    assert!(worst_centre > 1e-3 && worst_centre < 0.02, "{worst_centre}");
    // The light's power: 4π·I emitted; the floor takes what its solid angle gets.
    let e = solver.energy();
    assert!((e.emitted.y - 4.0 * PI * 20.0).abs() < 1e-9);
    assert!(e.escaped.y > 0.0 && e.imbalance() < 1e-9);
}

#[test]
fn a_spot_light_is_full_inside_zero_outside_and_ramps_between() {
    let (_, solver) = lit_floor(Light::spot(
        "spot",
        Vec3::new(0.0, 2.0, 0.0),
        Vec3::NEG_Y,
        20.0,
        40.0,
        Vec3::splat(8.0),
    ));
    let light = Vec3::new(0.0, 2.0, 0.0);
    let falloff = |p: Vec3| {
        let theta = f64::from((p - light).normalize().dot(Vec3::NEG_Y))
            .clamp(-1.0, 1.0)
            .acos()
            .to_degrees();
        ((40.0 - theta) / 20.0).clamp(0.0, 1.0)
    };
    let (mut inside, mut outside, mut ramp) = (0, 0, 0);
    for (c, b) in centres(&solver).iter().zip(solver.radiosity()) {
        let theta = (*c - light)
            .normalize()
            .dot(Vec3::NEG_Y)
            .acos()
            .to_degrees();
        let full = 0.5 * 8.0 * element_mean(*c, |p| inverse_square(light, p));
        let expected = 0.5 * 8.0 * element_mean(*c, |p| falloff(p) * inverse_square(light, p));
        // Within the cone the element mean is exact; across the ramp the falloff is taken per
        // sub-triangle (measured: within 0.1% of the unattenuated value).
        let tolerance = if theta < 15.0 {
            inside += 1;
            2e-5
        } else if theta > 45.0 {
            outside += 1;
            0.0
        } else {
            ramp += 1;
            2e-3
        };
        assert!(
            (b.x - expected).abs() <= tolerance * full,
            "θ = {theta}: {} vs {expected}",
            b.x
        );
    }
    assert!(
        inside > 4 && outside > 4 && ramp > 4,
        "{inside} {outside} {ramp}"
    );
}

#[test]
fn a_directional_light_casts_a_box_shadow() {
    // A 1 × 1 × 1 box on the floor, light straight down: the floor under the box is dark,
    // everything else gets E·cosθ.
    let s = scene(
        r#"{"materials": {"floor": {"reflectance": [0.5, 0.5, 0.5]}, "box": {"reflectance": [0.2, 0.2, 0.2]}},
            "objects": [
              {"name": "floor", "material": "floor", "polygons": [[[-2,0,2],[2,0,2],[2,0,-2],[-2,0,-2]]]},
              {"name": "box", "material": "box", "polygons": [
                 [[-0.5,1,0.5],[0.5,1,0.5],[0.5,1,-0.5],[-0.5,1,-0.5]],
                 [[-0.5,0,0.5],[0.5,0,0.5],[0.5,1,0.5],[-0.5,1,0.5]],
                 [[0.5,0,-0.5],[-0.5,0,-0.5],[-0.5,1,-0.5],[0.5,1,-0.5]],
                 [[0.5,0,0.5],[0.5,0,-0.5],[0.5,1,-0.5],[0.5,1,0.5]],
                 [[-0.5,0,-0.5],[-0.5,0,0.5],[-0.5,1,0.5],[-0.5,1,-0.5]]]}],
            "lights": [{"type": "directional", "direction": [0, -1, 0], "irradiance": [3, 3, 3]}]}"#,
    );
    let settings = MeshSettings {
        patch_size: Some(1.0),
        element_size: Some(0.25),
        ..MeshSettings::default()
    };
    let mesh = Mesh::from_scene_with(&s, &settings).unwrap();
    let mut solver = Solver::new(&s, mesh, options(&s, MethodKind::Analytic, 1e-3)).unwrap();
    solver.step().unwrap();
    let objects = solver.mesh().element_object();
    let (mut shadowed, mut lit) = (0, 0);
    for ((e, c), b) in solver
        .leaves()
        .iter()
        .zip(centres(&solver))
        .zip(solver.radiosity())
    {
        if objects[e.index()] != 0 {
            continue;
        }
        if c.x.abs() < 0.5 && c.z.abs() < 0.5 {
            assert_eq!(b.x, 0.0, "under the box at {c}");
            shadowed += 1;
        } else {
            assert!((b.x - 1.5).abs() < 1e-6, "lit floor at {c}: {}", b.x);
            lit += 1;
        }
    }
    assert_eq!(shadowed, 16);
    assert_eq!(lit, 256 - 16);
}

#[test]
fn every_form_factor_method_is_selectable_from_the_scene() {
    let mut s = cube([0.5; 3], [1.0; 3]);
    for m in FormFactorMethod::ALL {
        s.solver.form_factors = m;
        let o = SolverOptions::from_scene(&s);
        assert_eq!(o.method.kind().name(), m.name());
    }
}

/// The five faces (no bottom) of a box over x0..x1, z0..z1 standing on y = 0, `h` tall,
/// wound counter-clockwise seen from outside.
fn box_faces(x0: f32, x1: f32, z0: f32, z1: f32, h: f32) -> [[Vec3; 4]; 5] {
    let v = Vec3::new;
    [
        [v(x0, h, z1), v(x1, h, z1), v(x1, h, z0), v(x0, h, z0)],
        [v(x0, 0.0, z1), v(x1, 0.0, z1), v(x1, h, z1), v(x0, h, z1)],
        [v(x1, 0.0, z0), v(x0, 0.0, z0), v(x0, h, z0), v(x1, h, z0)],
        [v(x1, 0.0, z1), v(x1, 0.0, z0), v(x1, h, z0), v(x1, h, z1)],
        [v(x0, 0.0, z0), v(x0, 0.0, z1), v(x0, h, z1), v(x0, h, z0)],
    ]
}

/// One glowing black floor patch with flat black boxes standing on it (`boxes`, given as
/// x0, x1, z0, z1) and a grey ceiling 2 above: the hemicube shoots the floor's open part only,
/// taking the buried parts' exact form factors out of the ceiling's values. Returns the
/// ceiling's mean against the analytic method's (whose rays find the buried parts dark),
/// less 1. The boxes are flat (0.005 tall) because the hemicube sees from one eye in the open
/// part: the sides of boxes 0.03 tall already hide from the ceiling 1.4% of the open floor
/// that it sees (L-shaped footprint below), a quarter tall 5%.
fn ceiling_under_boxes_against_analytic(boxes: &[[f32; 4]]) -> f64 {
    let mut builder = SceneBuilder::new("test.json");
    let glow = builder.material(Material::diffuse("glow", Vec3::ZERO).with_emission(Vec3::ONE));
    let grey = builder.material(Material::diffuse("grey", Vec3::splat(0.5)));
    let black = builder.material(Material::diffuse("black", Vec3::ZERO));
    let floor = [
        [-0.5, 0.0, 0.5],
        [0.5, 0.0, 0.5],
        [0.5, 0.0, -0.5],
        [-0.5, 0.0, -0.5],
    ];
    builder
        .polygon("floor", &floor.map(Vec3::from), glow)
        .unwrap();
    let ceiling = [
        [-2.0, 2.0, -2.0],
        [2.0, 2.0, -2.0],
        [2.0, 2.0, 2.0],
        [-2.0, 2.0, 2.0],
    ];
    builder
        .polygon("ceiling", &ceiling.map(Vec3::from), grey)
        .unwrap();
    for (k, b) in boxes.iter().enumerate() {
        for face in box_faces(b[0], b[1], b[2], b[3], 0.005) {
            builder.polygon(&format!("box{k}"), &face, black).unwrap();
        }
    }
    let s = builder.build().unwrap();
    let settings = MeshSettings {
        patch_size: Some(1.0),
        element_size: Some(0.125),
        ..MeshSettings::default()
    };
    let ceiling = |kind: MethodKind, accurate: bool| {
        let mesh = Mesh::from_scene_with(&s, &settings).unwrap();
        let mut o = options(&s, kind, 1e-3);
        if accurate {
            o.method = Method::high(kind);
        }
        let mut solver = Solver::new(&s, mesh, o).unwrap();
        solver.run(|_| ControlFlow::Continue(())).unwrap();
        let objects = solver.mesh().element_object();
        // Only the ceiling reflects: what it has is what the floor sent it.
        solver
            .leaves()
            .iter()
            .zip(solver.radiosity())
            .filter(|(e, _)| objects[e.index()] == 1)
            .map(|(_, b)| b.x)
            .sum::<f64>()
    };
    let exact = ceiling(MethodKind::Analytic, true);
    assert!(exact > 0.0);
    ceiling(MethodKind::Hemicube, false) / exact - 1.0
}

/// Two boxes on opposite corners of the patch, an eighth of it each: +0.11%. One convex hull
/// around both corners, 0.44 of the patch where 0.125 is buried: −36%.
#[test]
fn a_patch_under_two_boxes_shoots_from_what_lies_between_them() {
    let error =
        ceiling_under_boxes_against_analytic(&[[-0.5, -0.25, -0.5, -0.25], [0.25, 0.5, 0.25, 0.5]]);
    eprintln!(
        "two boxes: ceiling's mean against analytic {:+.2}%",
        100.0 * error
    );
    assert!(error.abs() < 0.005, "ceiling's mean off by {error}");
}

/// Two boxes that touch, an L over 0.44 of the patch: +0.22%. Their convex hull, which takes
/// in 0.28 of the patch that is open, for the buried part: −50%.
#[test]
fn a_patch_under_an_l_shaped_footprint_shoots_from_its_open_corner() {
    let error = ceiling_under_boxes_against_analytic(&[
        [-0.5, 0.5, -0.5, -0.25],
        [-0.5, -0.25, -0.25, 0.5],
    ]);
    eprintln!("L: ceiling's mean against analytic {:+.2}%", 100.0 * error);
    assert!(error.abs() < 0.005, "ceiling's mean off by {error}");
}
