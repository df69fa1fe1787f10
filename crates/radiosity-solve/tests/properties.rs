//! Property tests: random small closed rooms (per-wall reflectance and emission, optionally a
//! block and a point light inside) keep the power books balanced at every step, lose no
//! light, keep B finite and ≥ 0, and random furnaces match π·Le/(1 − ρ); plus the scenes the
//! fuzzers found (tests/data/fuzz/), each asserted against the invariant it broke.
//!
//! Cases are few and seeded (`RngSeed::Fixed`, no failure files), so the file is deterministic
//! and quick under `cargo test --release`.

use std::f64::consts::PI;
use std::path::{Path, PathBuf};

use glam::{DVec3, Vec3};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};
use radiosity_formfactor::{Method, MethodKind};
use radiosity_mesh::Mesh;
use radiosity_scene::{Camera, Light, Material, MeshSettings, Scene, SceneBuilder};
use radiosity_solve::{Solver, SolverOptions};

/// Cases per property: bounded here, whatever `PROPTEST_CASES` says.
fn config(cases: u32, seed: u64) -> Config {
    Config {
        cases,
        rng_seed: RngSeed::Fixed(seed),
        failure_persistence: None,
        max_shrink_iters: 64,
        ..Config::default()
    }
}

/// A diffuse material of the generated scenes.
#[derive(Clone, Debug)]
struct Surface {
    reflectance: [f32; 3],
    emission: [f32; 3],
}

/// An axis-aligned room facing inwards, with an optional block (facing outwards) and an
/// optional point light above the block.
#[derive(Clone, Debug)]
struct Room {
    extent: [f32; 3],
    /// −y, +y, −x, +x, −z, +z.
    walls: [Surface; 6],
    /// Lower corner and size of the block as fractions of the room's extent (it ends below
    /// 0.55 of the height).
    block: Option<([f32; 3], [f32; 3], Surface)>,
    /// Position as fractions of the extent (above the block, at least a quarter of the
    /// extent from every wall), intensity W·sr⁻¹.
    light: Option<([f32; 3], [f32; 3])>,
    elements: u32,
    kind: MethodKind,
    overshoot: bool,
    seed: u64,
}

fn rgb(range: std::ops::Range<f32>) -> impl Strategy<Value = [f32; 3]> {
    [range.clone(), range.clone(), range]
}

fn surface() -> impl Strategy<Value = Surface> {
    (
        rgb(0.0..0.95),
        prop_oneof![2 => Just([0.0; 3]), 1 => rgb(0.0..2.0)],
    )
        .prop_map(|(reflectance, emission)| Surface {
            reflectance,
            emission,
        })
}

fn method() -> impl Strategy<Value = MethodKind> {
    prop_oneof![Just(MethodKind::Analytic), Just(MethodKind::Hemicube)]
}

fn room() -> impl Strategy<Value = Room> {
    (
        rgb(0.5..2.0),
        (
            surface(),
            // The ceiling always emits, so every room has a source besides the light.
            (rgb(0.0..0.95), rgb(0.1..2.0)).prop_map(|(reflectance, emission)| Surface {
                reflectance,
                emission,
            }),
            surface(),
            surface(),
            surface(),
            surface(),
        )
            .prop_map(|(a, b, c, d, e, f)| [a, b, c, d, e, f]),
        proptest::option::of((rgb(0.15..0.3), rgb(0.15..0.25), surface())),
        proptest::option::of(([0.3f32..0.7, 0.6..0.75, 0.3..0.7], rgb(0.0..1.0))),
        200u32..600,
        method(),
        any::<bool>(),
        0u64..1000,
    )
        .prop_map(
            |(extent, walls, block, light, elements, kind, overshoot, seed)| Room {
                extent,
                walls,
                block,
                light,
                elements,
                kind,
                overshoot,
                seed,
            },
        )
}

/// The six faces of the box `lo..hi`, wound counter-clockwise seen from inside (−y, +y, −x,
/// +x, −z, +z), or from outside when `outwards`.
fn box_faces(lo: Vec3, hi: Vec3, outwards: bool) -> Vec<Vec<Vec3>> {
    let c = |x: f32, y: f32, z: f32| lo + (hi - lo) * Vec3::new(x, y, z);
    let mut faces = vec![
        vec![c(0., 0., 0.), c(0., 0., 1.), c(1., 0., 1.), c(1., 0., 0.)],
        vec![c(0., 1., 0.), c(1., 1., 0.), c(1., 1., 1.), c(0., 1., 1.)],
        vec![c(0., 0., 0.), c(0., 1., 0.), c(0., 1., 1.), c(0., 0., 1.)],
        vec![c(1., 0., 0.), c(1., 0., 1.), c(1., 1., 1.), c(1., 1., 0.)],
        vec![c(0., 0., 0.), c(1., 0., 0.), c(1., 1., 0.), c(0., 1., 0.)],
        vec![c(0., 0., 1.), c(0., 1., 1.), c(1., 1., 1.), c(1., 0., 1.)],
    ];
    if outwards {
        for f in &mut faces {
            f.reverse();
        }
    }
    faces
}

impl Room {
    /// The room built in code, checked as a loaded scene is.
    fn to_scene(&self) -> Scene {
        let e = Vec3::from(self.extent);
        let mut builder = SceneBuilder::new("room");
        let mut add = |name: String, face: &[Vec3], s: &Surface| {
            let material = Material::diffuse(&name, Vec3::from(s.reflectance))
                .with_emission(Vec3::from(s.emission));
            let material = builder.material(material);
            builder.polygon(&name, face, material).unwrap();
        };
        for (f, face) in box_faces(Vec3::ZERO, e, false).iter().enumerate() {
            add(format!("wall{f}"), face, &self.walls[f]);
        }
        if let Some((lo, size, s)) = &self.block {
            let lo = Vec3::from(*lo) * e;
            let hi = lo + Vec3::from(*size) * e;
            for (f, face) in box_faces(lo, hi, true).iter().enumerate() {
                add(format!("block{f}"), face, s);
            }
        }
        if let Some((at, intensity)) = &self.light {
            let light = Light::point("light0", Vec3::from(*at) * e, Vec3::from(*intensity));
            builder.light(light).unwrap();
        }
        builder.camera(Camera::new(
            e * 0.5 + Vec3::new(0.0, 0.0, 0.4 * e.z),
            e * 0.5,
        ));
        builder
            .build()
            .unwrap_or_else(|err| panic!("{err}\n{self:?}"))
    }

    fn solver(&self) -> Solver {
        let scene = self.to_scene();
        let mesh = Mesh::from_scene_with(
            &scene,
            &MeshSettings {
                elements: Some(self.elements),
                ..MeshSettings::default()
            },
        )
        .unwrap();
        mesh.validate().unwrap();
        let mut options = SolverOptions::from_scene(&scene);
        options.method = Method::new(self.kind);
        options.overshoot = self.overshoot;
        options.seed = self.seed;
        Solver::new(&scene, mesh, options).unwrap()
    }
}

/// Emitted = absorbed + escaped + unshot within 1e-6; B finite and ≥ 0, and so is what is
/// displayed of an unfinished solution, B + ρ·ambient.
fn check_step(solver: &Solver, step: usize) -> Result<(), TestCaseError> {
    let energy = solver.energy();
    prop_assert!(
        energy.imbalance() < 1e-6,
        "step {step}: imbalance {:e}: {energy:?}",
        energy.imbalance()
    );
    for (k, b) in solver.radiosity().iter().enumerate() {
        prop_assert!(
            b.is_finite() && b.min_element() >= 0.0,
            "step {step}: leaf {k} B = {b}"
        );
    }
    for (k, b) in solver.radiosity_with_ambient().iter().enumerate() {
        prop_assert!(
            b.is_finite() && b.min_element() >= 0.0,
            "step {step}: leaf {k} B + ρ·ambient = {b} (ambient {})",
            solver.ambient()
        );
    }
    Ok(())
}

/// Escaped / emitted, the worst channel: in a closed room only form-factor error (rows that do
/// not sum to 1) and the point-sampled irradiance of a light let power escape, either way.
fn escaped_fraction(solver: &Solver) -> f64 {
    let e = solver.energy();
    (0..3)
        .filter(|&c| e.emitted[c] > 0.0)
        .map(|c| (e.escaped[c] / e.emitted[c]).abs())
        .fold(0.0, f64::max)
}

/// Escaped power allowed in a closed room after 40 shots, as a fraction of the emitted power:
/// form-factor error only (rows that do not sum to 1, either way). Measured over these cases:
/// analytic at most 0.28%, hemicube 1.3% (with a block inside; 0.2% without).
fn closed_room_escape(kind: MethodKind) -> f64 {
    match kind {
        MethodKind::Analytic => 0.005,
        _ => 0.02,
    }
}

/// Added with a point light inside, at least a quarter of the room from every wall (measured:
/// no more than without). Nearer walls, see
/// `a_point_light_near_a_wall_loses_power_to_centre_sampling`.
const LIGHT_ESCAPE: f64 = 0.005;

proptest! {
    #![proptest_config(config(24, 0x5eed_0001))]

    /// Forty shots of a random closed room: balanced books, no lost light, B ≥ 0 throughout.
    #[test]
    fn closed_rooms_conserve_energy_and_keep_radiosity_non_negative(room in room()) {
        let mut solver = room.solver();
        // Before any shot too: a light that has not shot holds its power unshot.
        check_step(&solver, 0)?;
        for step in 1..=40 {
            if solver.step().unwrap().is_none() {
                break;
            }
            check_step(&solver, step)?;
        }
        let escaped = escaped_fraction(&solver);
        let allowed = closed_room_escape(room.kind) + if room.light.is_some() { LIGHT_ESCAPE } else { 0.0 };
        prop_assert!(escaped < allowed, "escaped {escaped:e}: {:?}", solver.energy());
    }

    /// A random box (not a cube) of one material: B = π·Le / (1 − ρ) per channel everywhere,
    /// within 1%, once converged.
    #[test]
    fn random_furnaces_match_the_closed_form(
        extent in rgb(0.5..2.0),
        reflectance in rgb(0.0..0.9),
        emission in rgb(0.1..2.0),
        elements in 200u32..600,
        kind in method(),
        overshoot in any::<bool>(),
        seed in 0u64..1000,
    ) {
        let walls = std::array::from_fn(|_| Surface { reflectance, emission });
        let room = Room { extent, walls, block: None, light: None, elements, kind, overshoot, seed };
        let mut solver = room.solver();
        let mut shots = 0;
        while solver.unshot_fraction() > 1e-4 && shots < 5000 {
            if solver.step().unwrap().is_none() {
                break;
            }
            shots += 1;
        }
        check_step(&solver, shots)?;
        let exact = DVec3::from(emission.map(f64::from)) * PI
            / (DVec3::ONE - DVec3::from(reflectance.map(f64::from)));
        let mut worst: f64 = 0.0;
        for b in solver.radiosity() {
            for c in 0..3 {
                worst = worst.max((b[c] / exact[c] - 1.0).abs());
            }
        }
        prop_assert!(worst < 0.01, "worst element error {worst:.4} after {shots} shots, exact {exact}");
    }
}

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../tests/data/fuzz")
        .join(name)
}

/// Found by the `pipeline` fuzz target (tests/data/fuzz/two_sided_energy.pipeline.bin): a
/// closed room with two-sided walls. Each two-sided polygon is meshed as two one-sided faces,
/// so what arrives on one face is reflected by that face alone and the books balance (before
/// the fix a receiver's unshot power counted both faces: 0.22% off after one shot).
#[test]
fn two_sided_receivers_keep_the_books() {
    let scene = Scene::load(fixture("two_sided_energy.json")).unwrap();
    let mut solver = Solver::from_scene(&scene).unwrap();
    assert!(solver.energy().imbalance() < 1e-6);
    for _ in 0..20 {
        if solver.step().unwrap().is_none() {
            break;
        }
        let imbalance = solver.energy().imbalance();
        assert!(imbalance < 1e-6, "imbalance {imbalance:e}");
    }
}

/// Found by the `pipeline` fuzz target (tests/data/fuzz/negative_ambient.pipeline.bin): a
/// room whose walls reflect 99.6% of red, one of them two-sided, with overshooting. Before
/// two-sided polygons became two faces, the floor's unshot power counted both faces, the
/// overshoot came back as twice the negative residual and the ambient term turned negative
/// (B + ρ·ambient was −844 W·m⁻² on some leaves).
#[test]
fn a_two_sided_wall_keeps_the_ambient_term_non_negative() {
    let scene = Scene::load(fixture("negative_ambient.json")).unwrap();
    for two_sided in [true, false] {
        let mut scene = scene.clone();
        if !two_sided {
            for m in &mut scene.materials {
                m.two_sided = false;
            }
        }
        let mut solver = Solver::from_scene(&scene).unwrap();
        for _ in 0..8 {
            solver.step().unwrap().unwrap();
            assert!(solver.energy().imbalance() < 1e-6);
            for b in solver.radiosity_with_ambient() {
                assert!(
                    b.min_element() >= 0.0,
                    "two-sided {two_sided}: B + ρ·ambient = {b}"
                );
            }
        }
    }
}

/// A point light 5% of the room below the ceiling of a black room: its one shot must put all
/// 4π·I into the walls. Each element takes I·Ω, Ω its solid angle from the light; sampling
/// I·cosθ/d² at element centres (as before) lost 10% of 4π·I here (400 elements).
#[test]
fn a_point_light_near_a_wall_puts_all_its_power_into_the_room() {
    let black = Surface {
        reflectance: [0.0; 3],
        emission: [0.0; 3],
    };
    let room = Room {
        extent: [1.0; 3],
        walls: std::array::from_fn(|_| black.clone()),
        block: None,
        light: Some(([0.5, 0.95, 0.5], [1.0; 3])),
        elements: 400,
        kind: MethodKind::Analytic,
        overshoot: false,
        seed: 0,
    };
    let mut solver = room.solver();
    solver.step().unwrap().unwrap();
    let escaped = escaped_fraction(&solver);
    eprintln!("near light: escaped {escaped:e}");
    assert!(solver.energy().imbalance() < 1e-6);
    assert!(escaped.abs() < 1e-5, "escaped {escaped:e}");
}

/// Found by the `pipeline` fuzz target (tests/data/fuzz/overshoot_negative_radiosity.
/// pipeline.bin, here with every surface one-sided): a room reflecting 99.6% with
/// overshooting and refinement.
///
/// When a patch shoots back the negative residual of its overshoot, the form factors are
/// estimated afresh (a new hemicube rotation, a coarser estimator for weak shots), so some
/// receivers would lose a little more than the overshoot gave them: B dipped below zero by
/// 2.8e-9 of the largest B here. A negative shot now stops at zero, and the books still
/// balance.
#[test]
fn overshooting_keeps_radiosity_non_negative_up_to_rounding() {
    let scene = Scene::load(fixture("overshoot_negative_radiosity.json")).unwrap();
    for overshoot in [true, false] {
        let mesh = Mesh::from_scene_with(&scene, &scene.mesh).unwrap();
        let mut options = SolverOptions::from_scene(&scene);
        options.overshoot = overshoot;
        let mut solver = Solver::new(&scene, mesh, options).unwrap();
        let mut worst = f64::INFINITY;
        for _ in 0..8 {
            solver.step().unwrap().unwrap();
            assert!(solver.energy().imbalance() < 1e-6);
            let largest = solver
                .radiosity()
                .iter()
                .map(|b| b.max_element())
                .fold(0.0, f64::max);
            for b in solver.radiosity() {
                worst = worst.min(b.min_element() / largest);
            }
        }
        assert!(
            worst >= 0.0,
            "overshoot {overshoot}: min B / max B = {worst:e}"
        );
    }
}

/// Found by the `pipeline` fuzz target's fourth run (tests/data/fuzz/overshoot_run4_*.json,
/// with their `.pipeline.bin` inputs): rooms reflecting up to 99.6% with overshooting.
/// (1) The books were off by 1.2e-6: a patch's open area came from the mesh's f32 patch
/// area instead of the sum of its leaves, and overshooting at ρ = 0.996 multiplies the
/// overshoot by 1/(1 − ρ) = 250. (2) The total unshot power went negative where the overshoot
/// ran ahead of the light to come, and with it the ambient term: B + ρ·ambient < 0. Now the
/// books use the leaves' areas and the ambient term is never negative.
#[test]
fn overshooting_in_very_reflective_rooms_keeps_books_and_signs() {
    let mut ran_ahead = 0;
    for (k, shots) in [(1, 6), (2, 6), (3, 5), (4, 6), (5, 8), (6, 8)] {
        let scene = Scene::load(fixture(&format!("overshoot_run4_{k}.json"))).unwrap();
        let mut solver = Solver::from_scene(&scene).unwrap();
        for step in 1..=shots {
            if solver.step().unwrap().is_none() {
                break;
            }
            let imbalance = solver.energy().imbalance();
            assert!(
                imbalance < 1e-6,
                "{k}, step {step}: imbalance {imbalance:e}"
            );
            if solver.energy().unshot.min_element() < 0.0 {
                ran_ahead += 1;
            }
            assert!(solver.ambient().min_element() >= 0.0);
            for b in solver.radiosity_with_ambient() {
                assert!(
                    b.min_element() >= 0.0,
                    "{k}, step {step}: B + ρ·ambient = {b}"
                );
            }
        }
    }
    // The case the ambient term must handle does occur here.
    assert!(ran_ahead > 0);
}
