//! Every planar face against Mitsuba 3 (issue 20): the Cornell box with each face of its
//! blocks as its own object, a furnished room (boxes on the floor and against walls, a table
//! on legs) and an open scene under a point light, with per-face references from
//! `tools/reference/reference.py` (`tests/data/reference/{cornell_faces,furnished_room,
//! open_scene}`).
//!
//! Per-object means hide the faces that only their neighbours light: the Cornell box's short
//! block averaged within 0.2% while its side facing −z read 17–29% bright at every element
//! count, because a patch shot its mean radiosity to the receivers beside it. The bounds
//! below are what the solver achieves with the hemicube at each scene's default mesh and
//! quality, with at least three of the reference's standard errors to spare; the issue's
//! targets (1% on the Cornell box, 2% in the room) are not met yet (see
//! docs/validation.md), and two furnaces of the Cornell box against their closed form, and
//! the box lit by its floor alone (`tests/data/cornell_floor_glow`). Together about 25 s in
//! release on two cores.

mod support;

use radiosity::scene::FormFactorMethod;
use support::reference as refs;

/// Solves `scene` at its defaults and checks every face with a nonzero reference against
/// `worst` (largest |relative error| over faces and channels); returns the rows.
fn check(scene: &str, reference: &str, worst: f64) -> Vec<(String, glam::DVec3, glam::DVec3)> {
    let reference = refs::reference(reference);
    let scene = refs::scene(scene, FormFactorMethod::Hemicube, None);
    let mut solver = refs::solver(&scene);
    refs::run(&mut solver);
    let means = refs::object_means(&scene, &solver, solver.radiosity());
    let mut table = String::new();
    let mut rows = Vec::new();
    let mut largest = (0.0f64, String::new());
    for r in &reference.objects {
        let ours = means[refs::object_index(&scene, &r.name) as usize];
        rows.push((r.name.clone(), r.radiosity, ours));
        if r.radiosity.min_element() <= 0.0 {
            continue;
        }
        let err = ours / r.radiosity - glam::DVec3::ONE;
        let se = r.standard_error / r.radiosity;
        assert!(
            worst >= 3.0 * se.max_element(),
            "{}: the bound is within 3 standard errors",
            r.name
        );
        table += &format!(
            "{:22} ref ({:.4}, {:.4}, {:.4}) err ({:+.2}%, {:+.2}%, {:+.2}%)\n",
            r.name,
            r.radiosity.x,
            r.radiosity.y,
            r.radiosity.z,
            err.x * 100.0,
            err.y * 100.0,
            err.z * 100.0
        );
        let e = err.abs().max_element();
        if e > largest.0 {
            largest = (e, r.name.clone());
        }
    }
    eprintln!(
        "{} leaves, worst face {} at {:.2}%:\n{table}",
        solver.leaves().len(),
        largest.1,
        largest.0 * 100.0
    );
    assert!(
        largest.0 <= worst,
        "{} off by {:.2}%, more than {}%:\n{table}",
        largest.1,
        largest.0 * 100.0,
        worst * 100.0
    );
    rows
}

#[test]
fn every_face_of_the_cornell_box_matches_the_path_tracer() {
    // The worst face is the short block's side facing −z, which no lamp reaches: it was
    // 17–29% bright before the near-field shots.
    check(
        "tests/data/cornell_faces/cornell_faces.json",
        "cornell_faces",
        0.03,
    );
}

#[test]
fn every_face_of_a_furnished_room_matches_the_path_tracer() {
    check(
        "tests/data/furnished_room/furnished_room.json",
        "furnished_room",
        0.065,
    );
}

#[test]
fn every_face_of_an_open_scene_matches_the_path_tracer_and_the_unlit_stay_dark() {
    let rows = check("tests/data/open_scene/open_scene.json", "open_scene", 0.07);
    // The pillar's top sees only the sky: nothing reaches it, in the path tracer exactly 0.
    let (_, r, ours) = rows.iter().find(|(n, _, _)| n == "pillar_top").unwrap();
    assert_eq!(r.max_element(), 0.0);
    assert_eq!(ours.max_element(), 0.0, "pillar_top reads {ours}");
}

/// A bake stopped early adds the ambient term for the light still unshot. In an open scene
/// most of that light leaves, so the term must shrink with the fraction the scene keeps, not
/// be sized as if a closed room held it all (Cohen et al. 1988's original): the pillar's top,
/// which nothing reaches, then stays near its true 0.
#[test]
fn an_open_scene_stopped_early_adds_only_the_light_it_keeps() {
    use radiosity::solve::Stop;
    let scene = refs::scene(
        "tests/data/open_scene/open_scene.json",
        FormFactorMethod::Hemicube,
        None,
    );
    let mut session = radiosity::Session::builder(scene)
        .stop(Stop::below(0.05))
        .build()
        .unwrap();
    session.solve().unwrap();
    let solver = session.solver();
    let energy = solver.energy();
    let mesh = solver.mesh();
    let (mut area, mut rho) = (0.0f64, glam::DVec3::ZERO);
    for e in mesh.leaves() {
        let a = f64::from(mesh.element_areas()[e.index()]);
        area += a;
        rho += mesh.element_reflectance()[e.index()].as_dvec3() * a;
    }
    let rho = rho / area;
    let closed = energy.unshot.max(glam::DVec3::ZERO) / area / (glam::DVec3::ONE - rho);
    let kept = solver.kept_fraction();
    let report = session.report();
    let ambient = report
        .solver
        .ambient
        .expect("a bake's report states its ambient term");
    // The scene keeps about a tenth of what its surfaces shoot (the ground's light mostly
    // leaves), measured from the shots themselves, and the term follows.
    assert!(kept.max_element() < 0.2, "kept {kept}");
    assert!(closed.min_element() > 0.0, "nothing left unshot: {closed}");
    let expected = closed * (glam::DVec3::ONE - rho) * kept / (glam::DVec3::ONE - rho * kept);
    assert!(
        (ambient - expected).abs().max_element() <= 1e-9 * closed.max_element(),
        "ambient {ambient}, expected {expected}"
    );
    assert!(ambient.max_element() <= 0.2 * closed.max_element());
    let top = report
        .objects
        .iter()
        .find(|o| o.name == "pillar_top")
        .unwrap();
    let reflectance = mesh.element_reflectance()[mesh
        .leaves()
        .iter()
        .find(|e| {
            session.scene().objects[mesh.element_object()[e.index()] as usize].name == "pillar_top"
        })
        .unwrap()
        .index()]
    .as_dvec3();
    assert!(
        (top.radiosity - reflectance * ambient).abs().max_element() <= 1e-12,
        "pillar_top reads {} with ambient {ambient}",
        top.radiosity
    );
}

/// Every face of `solver`'s solution against `reference`: within 0.5% plus three of the
/// reference's standard errors per channel, and exactly 0 where the reference is 0; prints
/// the faces under `what`.
fn within_half_a_percent(
    what: &str,
    scene: &radiosity::Scene,
    solver: &radiosity::solve::Solver,
    reference: &refs::Reference,
) {
    let means = refs::object_means(scene, solver, solver.radiosity());
    let (mut worst, mut table) = ((0.0f64, String::new()), String::new());
    for r in &reference.objects {
        let ours = means[refs::object_index(scene, &r.name) as usize];
        if r.radiosity.max_element() == 0.0 {
            assert_eq!(
                ours.max_element(),
                0.0,
                "{} is unlit but reads {ours}",
                r.name
            );
            continue;
        }
        let err = ours / r.radiosity - glam::DVec3::ONE;
        let se = (r.standard_error / r.radiosity).max_element();
        table += &format!(
            "{:18} err {:+.3}% (reference ±{:.3}%)\n",
            r.name,
            err.x * 100.0,
            se * 100.0
        );
        let bound = 0.005 + 3.0 * se;
        assert!(
            err.abs().max_element() <= bound,
            "{what}: {} off by {:.3}%, more than {:.3}%:\n{table}",
            r.name,
            err.abs().max_element() * 100.0,
            bound * 100.0
        );
        if err.abs().max_element() > worst.0 {
            worst = (err.abs().max_element(), r.name.clone());
        }
    }
    eprintln!(
        "{what}, worst face {} at {:.3}%:\n{table}",
        worst.1,
        worst.0 * 100.0
    );
}

/// The lamp's direct light alone, face by face, against the path tracer stopped after one
/// bounce (`tools/reference/reference.py --max-depth 2`, `tests/data/reference/
/// cornell_faces_direct`): the shots of the light's patches, without the overshoot, which
/// would add the ambient estimate to them. It separates the lamp's shots from the
/// interreflection: the faces' errors above come from the bounces, not from the light. The
/// bound is the default mesh's own error along the blocks' shadow edges (0.46% at most when
/// this was written) with three of the reference's standard errors to spare; faces the lamp
/// does not reach must get exactly nothing.
#[test]
fn every_face_takes_the_lamps_direct_light_as_the_path_tracer_does() {
    let reference = refs::reference("cornell_faces_direct");
    let mut scene = refs::scene(
        "tests/data/cornell_faces/cornell_faces.json",
        FormFactorMethod::Hemicube,
        None,
    );
    scene.solver.overshoot = false;
    let mut solver = refs::solver(&scene);
    let mesh = solver.mesh();
    let lamp_patches = mesh
        .patch_emission()
        .iter()
        .filter(|e| e.max_element() > 0.0)
        .count();
    assert!(lamp_patches > 0);
    // The lamp's patches are the strongest shooters by far, so they shoot first.
    for _ in 0..lamp_patches {
        let step = solver.step().unwrap().expect("a shot");
        match step.shot {
            radiosity::solve::Shot::Patch { patch, .. } => assert!(
                solver.mesh().patch_emission()[patch.0 as usize].max_element() > 0.0,
                "shot {} came from a patch that does not emit",
                step.shots
            ),
            other => panic!("shot {} was {other:?}, not the lamp's", step.shots),
        }
    }
    within_half_a_percent("direct light", &scene, &solver, &reference);
}

/// The Cornell box lit by its floor alone (`tests/data/cornell_floor_glow`: the floor emits
/// Le = 1 and reflects nothing, the blocks reflect 0.5, all else is black), solved in full and
/// set against Mitsuba's full paths. Every block face takes its light from the floor it stands
/// on and from the other block; two of them take much of theirs from the floor patches the
/// other block stands on, which shoot from beside that box. Before such patches were cut into
/// parts that each look from their own open part, with rays 2.5 times as deep, the short
/// block's side facing +x read 2.0% dark and the tall block's facing −z 2.9%. Every face must
/// be within 0.5% plus three standard errors, and what no light reaches must read 0.
#[test]
fn the_floor_alone_lights_every_block_face_as_the_path_tracer_does() {
    let reference = refs::reference("cornell_floor_glow");
    let scene = refs::scene(
        "tests/data/cornell_floor_glow/cornell_floor_glow.json",
        FormFactorMethod::Hemicube,
        None,
    );
    let mut solver = refs::solver(&scene);
    refs::run(&mut solver);
    within_half_a_percent("floor alone", &scene, &solver, &reference);
}

/// `tests/data/cornell_furnace/<file>` solved at 2,000 elements with the hemicube: the scene,
/// the solver and the per-object means.
fn furnace(file: &str) -> (radiosity::Scene, radiosity::solve::Solver, Vec<glam::DVec3>) {
    let scene = refs::scene(
        &format!("tests/data/cornell_furnace/{file}"),
        FormFactorMethod::Hemicube,
        Some(2000),
    );
    let mut solver = refs::solver(&scene);
    refs::run(&mut solver);
    let means = refs::object_means(&scene, &solver, solver.radiosity());
    (scene, solver, means)
}

/// The furnace (Cohen & Wallace 1993): a closed room whose every surface emits Le = 1 and
/// reflects 0.5 has B = π·Le/(1 − ρ) = 2π on every surface, whatever its shape, so any
/// face off it shows transport that makes or loses light. The Cornell box's walls closed by
/// a front wall (`tests/data/cornell_furnace`, with the published red wall's 0.8 mm warp and
/// the walls' uneven corners) at 2,000 elements: within 0.25% (the stop leaves 1e-3 of the
/// power unshot, which the interreflection doubles).
#[test]
fn the_cornell_walls_closed_into_a_furnace_read_two_pi_everywhere() {
    let (scene, solver, means) = furnace("cornell_furnace_empty.json");
    let exact = 2.0 * std::f64::consts::PI;
    assert_eq!(means.len(), 6);
    for (object, b) in scene.objects.iter().zip(&means) {
        let err = (*b / exact - glam::DVec3::ONE).abs().max_element();
        assert!(
            err <= 2.5e-3,
            "{} reads {b}, {:.3}% from 2π",
            object.name,
            err * 100.0
        );
    }
    let energy = solver.energy();
    let escaped = energy.escaped.max_element() / energy.emitted.max_element();
    assert!(
        escaped.abs() < 1e-4,
        "{escaped} of the light escaped a closed room"
    );
}

/// The furnace with the blocks standing on the floor (`tests/data/cornell_furnace/
/// cornell_furnace.json`): every face a ray reaches reads 2π, the blocks' sides beside their
/// contact lines included; the floor under the blocks, enclosed by their back faces, keeps its
/// emission π·Le and sends none of it out. Before that emission was kept from the shots, the
/// patches straddling the blocks' footprints shot it from their open part and every face read
/// up to 4.7% bright. Bound 0.5%: measured 0.39% at these 2,000 elements (0.22% at the default
/// mesh), the stop's 0.25% and the mesh's own error at the contact lines.
#[test]
fn the_cornell_furnace_with_its_blocks_reads_two_pi_on_every_face_a_ray_reaches() {
    let (scene, solver, means) = furnace("cornell_furnace.json");
    let pi = std::f64::consts::PI;
    let floor = refs::object_index(&scene, "floor") as usize;
    for (o, (object, b)) in scene.objects.iter().zip(&means).enumerate() {
        let err = (*b / (2.0 * pi) - glam::DVec3::ONE).abs().max_element();
        assert!(
            o == floor || err <= 5e-3,
            "{} reads {b}, {:.3}% from 2π",
            object.name,
            err * 100.0
        );
    }
    // The floor: 2π beside the blocks; under them (elements wholly within their footprints,
    // the tops' corners seen from above) only its own emission, π·Le. Elements across a
    // footprint's edge are part of both.
    let footprints = [
        [(130.0, 65.0), (82.0, 225.0), (240.0, 272.0), (290.0, 114.0)],
        [
            (423.0, 247.0),
            (265.0, 296.0),
            (314.0, 456.0),
            (472.0, 406.0),
        ],
    ];
    // The tops wind counter-clockwise seen from +y: a point is inside if it lies left of
    // every edge.
    let inside = |x: f64, z: f64, q: &[(f64, f64); 4]| {
        (0..4).all(|i| {
            let (a, b) = (q[i], q[(i + 1) % 4]);
            (b.0 - a.0) * (z - a.1) - (b.1 - a.1) * (x - a.0) <= 0.0
        })
    };
    let mesh = solver.mesh();
    let positions = mesh.positions();
    let (mut under, mut under_sum, mut open, mut open_sum) =
        (0.0f64, glam::DVec3::ZERO, 0.0f64, glam::DVec3::ZERO);
    for (b, e) in solver.radiosity().iter().zip(solver.leaves()) {
        if mesh.element_object()[e.index()] as usize != floor {
            continue;
        }
        let a = f64::from(mesh.element_areas()[e.index()]);
        let corners: Vec<glam::DVec3> = mesh
            .element_vertices(*e)
            .iter()
            .map(|v| positions[v.index()].as_dvec3())
            .collect();
        let within = |c: &glam::DVec3| footprints.iter().any(|q| inside(c.x, c.z, q));
        if corners.iter().all(within) {
            under += a;
            under_sum += *b * a;
        } else if !corners.iter().any(within) {
            open += a;
            open_sum += *b * a;
        }
    }
    let (under_mean, open_mean) = (under_sum / under, open_sum / open);
    eprintln!(
        "floor under the blocks {under:.0} mm² at {under_mean}, beside {open:.0} mm² at {open_mean}"
    );
    assert!(
        (open_mean / (2.0 * pi) - glam::DVec3::ONE)
            .abs()
            .max_element()
            <= 5e-3,
        "the floor beside the blocks reads {open_mean}"
    );
    assert!(
        (under_mean / pi - glam::DVec3::ONE).abs().max_element() <= 1e-6,
        "the floor under the blocks reads {under_mean}"
    );
    // What the floor under the blocks emits is what escapes: nothing else leaves a closed
    // room. The footprints as the blocks' tops measure them (27,633 and 27,627 mm²).
    let energy = solver.energy();
    let escaped = energy.escaped.max_element();
    let tolerance = 1e-3 * energy.emitted.max_element();
    assert!(
        escaped >= pi * under - tolerance && escaped <= pi * (27_633.0 + 27_627.0) + tolerance,
        "{escaped} escaped, the floor under the blocks emitting {}",
        pi * under
    );
}
