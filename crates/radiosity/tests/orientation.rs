//! Orientation as exporters write it: scenes wound inside out, in part or in one face, bake as
//! the shipped scenes do with `auto`; the published zdm2 level, wound clockwise from its
//! playable space, is turned to face its lights.

mod support;

use radiosity::glam::DVec3;
use radiosity::scene::{Orientation, Quality, Scene};
use radiosity::solve::{OrientationReport, Stop, orient};
use radiosity::{Session, SessionBuilder};

/// Per-object radiosity of `scene` on a coarse mesh, and what the orientation pass did.
fn bake(
    scene: Scene,
    set: impl FnOnce(SessionBuilder) -> SessionBuilder,
) -> (Vec<DVec3>, OrientationReport) {
    let builder = Session::builder(scene)
        .elements(1500)
        .quality(Quality::Draft)
        .stop(Stop::below(1e-3));
    let mut session = set(builder).build().unwrap();
    session.solve().unwrap();
    let radiosity = session
        .report()
        .objects
        .iter()
        .map(|o| o.radiosity)
        .collect();
    (radiosity, session.orientation().clone())
}

/// `scene` with every face of the objects that `reverse` names wound the other way.
fn reversed(mut scene: Scene, reverse: impl Fn(&str) -> bool) -> Scene {
    for object in &mut scene.objects {
        if reverse(&object.name) {
            for polygon in &mut object.polygons {
                polygon.vertices.reverse();
            }
        }
    }
    scene
}

fn assert_same(got: &[DVec3], want: &[DVec3], scene: &Scene, what: &str) {
    for ((g, w), o) in got.iter().zip(want).zip(&scene.objects) {
        let error = (*g - *w).abs().max_element() / w.max_element().max(1e-9);
        assert!(error <= 1e-3, "{what}: object '{}' {g} against {w}", o.name);
    }
}

#[test]
fn a_cornell_box_reversed_in_whole_or_in_part_bakes_as_the_shipped_one() {
    for file in ["cornell_box.json", "cornell_box_triangles.json"] {
        let shipped = Scene::load(support::scene_path(file)).unwrap();
        let (want, report) = bake(shipped.clone(), |b| b.orientation(Orientation::AsGiven));
        assert_eq!(report.faces_flipped(), 0);
        assert!(
            report.back_light.fraction < 0.01,
            "{file}: {:?}",
            report.back_light
        );

        let (got, report) = bake(shipped.clone(), |b| b);
        assert_eq!(
            report.faces_flipped(),
            0,
            "{file}: auto keeps a well-wound scene"
        );
        assert_same(&got, &want, &shipped, file);

        let all = reversed(shipped.clone(), |_| true);
        let (_, as_given) = bake(all.clone(), |b| b.orientation(Orientation::AsGiven));
        assert!(
            as_given.back_light.is_most(),
            "{file}: {:?}",
            as_given.back_light
        );
        let (got, report) = bake(all, |b| b);
        assert_eq!(report.faces_flipped(), shipped.n_polygons(), "{file}");
        assert!(
            report.back_light.fraction < 0.01,
            "{file}: {:?}",
            report.back_light
        );
        assert_same(
            &got,
            &want,
            &shipped,
            &format!("{file}, every face reversed"),
        );

        let some = reversed(shipped.clone(), |name| {
            name == "light" || name == "short_block"
        });
        let (got, report) = bake(some, |b| b);
        let flipped: Vec<&str> = report.flipped_objects().map(|o| o.name.as_str()).collect();
        assert_eq!(flipped, ["light", "short_block"], "{file}");
        assert_same(
            &got,
            &want,
            &shipped,
            &format!("{file}, light and block reversed"),
        );
    }
}

#[test]
fn one_face_wound_against_its_mesh_is_turned_to_agree() {
    let shipped = Scene::load(support::scene_path("cornell_box.json")).unwrap();
    let (want, _) = bake(shipped.clone(), |b| b.orientation(Orientation::AsGiven));
    let mut scene = shipped.clone();
    let block = scene
        .objects
        .iter_mut()
        .find(|o| o.name == "tall_block")
        .unwrap();
    block.polygons[2].vertices.reverse();
    let (got, report) = bake(scene, |b| b);
    assert_eq!(report.faces_flipped(), 1);
    let block = report
        .objects
        .iter()
        .find(|o| o.name == "tall_block")
        .unwrap();
    assert_eq!((block.faces_flipped, block.pieces_flipped), (1, 0));
    assert_same(&got, &want, &shipped, "one face of the tall block reversed");
}

#[test]
fn two_sided_makes_every_material_two_sided_and_the_mode_reads_from_json() {
    let mut scene = Scene::load(support::scene_path("cornell_box.json")).unwrap();
    scene.mesh.orientation = Orientation::TwoSided;
    let report = orient(&mut scene).unwrap();
    assert!(scene.materials.iter().all(|m| m.two_sided));
    assert_eq!(report.faces_flipped(), 0);
    assert_eq!(report.back_light.fraction, 0.0);

    let json = r#"{"objects": [{"polygons": [[[0, 0, 0], [1, 0, 0], [0, 1, 0]]],
        "material": "lamp"}], "materials": {"lamp": {"emission": [1, 1, 1]}},
        "mesh": {"orientation": "as-given"}}"#;
    let scene = Scene::from_json_str(json, "t.json").unwrap();
    assert_eq!(scene.mesh.orientation, Orientation::AsGiven);
    let e = Scene::from_json_str(&json.replace("as-given", "inside-out"), "t.json")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("mesh.orientation") && e.contains("inside-out") && e.contains("two-sided"),
        "{e}"
    );
}

/// zdm2 as published: the committed copy (`benchsuite/scenes/zdm2/`, every face reversed by
/// hand from the published file) reversed back, face by face.
#[test]
fn the_published_zdm2_is_turned_to_face_its_lights() {
    let path = support::repo().join("benchsuite/scenes/zdm2/zdm2.json");
    // The copy pins `as-given` for the benchmarks, which Mitsuba reads as it is.
    let mut committed = Scene::load(&path).unwrap();
    assert_eq!(committed.mesh.orientation, Orientation::AsGiven);
    committed.mesh.orientation = Orientation::Auto;
    let mut published = reversed(committed.clone(), |_| true);
    let mut as_given = published.clone();
    as_given.mesh.orientation = Orientation::AsGiven;
    let before = orient(&mut as_given).unwrap();
    assert!(before.back_light.fraction > 0.6, "{:?}", before.back_light);

    let report = orient(&mut published).unwrap();
    // What still lands on backs is lit from both sides (both sides of thin walls are lit),
    // as in the hand-reversed copy.
    let mut committed_as_given = committed.clone();
    committed_as_given.mesh.orientation = Orientation::AsGiven;
    let hand = orient(&mut committed_as_given).unwrap().back_light.fraction;
    assert!(
        report.back_light.fraction < hand + 0.01,
        "{:?} against {hand}",
        report.back_light
    );
    let mut auto_committed = committed.clone();
    orient(&mut auto_committed).unwrap();
    // Area on which the turned level is wound as the hand-reversed copy, and as that copy
    // after the same pass (the pass's result does not depend on the winding it was given).
    let (mut total, mut as_committed, mut as_auto_committed) = (0.0, 0.0, 0.0);
    for ((p, c), a) in published
        .polygons()
        .zip(committed.polygons())
        .zip(auto_committed.polygons())
    {
        let area = f64::from(p.area());
        total += area;
        if p.vertices == c.vertices {
            as_committed += area;
        }
        if p.vertices == a.vertices {
            as_auto_committed += area;
        }
    }
    assert!(as_committed / total > 0.9, "{}", as_committed / total);
    assert!(
        as_auto_committed / total > 0.99,
        "{}",
        as_auto_committed / total
    );
}
