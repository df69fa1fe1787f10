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
//! docs/validation.md). Together about 6 s in release on two cores.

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
    let means = refs::object_means(&scene, &solver, solver.radiosity());
    let (mut worst, mut table) = ((0.0f64, String::new()), String::new());
    for r in &reference.objects {
        let ours = means[refs::object_index(&scene, &r.name) as usize];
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
            "{} off by {:.3}%, more than {:.3}%:\n{table}",
            r.name,
            err.abs().max_element() * 100.0,
            bound * 100.0
        );
        if err.abs().max_element() > worst.0 {
            worst = (err.abs().max_element(), r.name.clone());
        }
    }
    eprintln!(
        "direct light, worst face {} at {:.3}%:\n{table}",
        worst.1,
        worst.0 * 100.0
    );
}
