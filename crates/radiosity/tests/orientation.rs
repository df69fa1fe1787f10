//! Orientation as exporters write it: scenes wound inside out, in part or in one face, bake as
//! the shipped scenes do with `auto`; the published zdm2 level, wound clockwise from its
//! playable space, is turned to face its lights; and `auto` ends with the same fronts, to the
//! bit, whichever way a scene's faces are wound, pieces without clear evidence included.

mod support;

use radiosity::glam::{DVec3, Vec3, vec3};
use radiosity::scene::{Light, Material, Orientation, Quality, Scene, SceneBuilder};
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
    eprintln!(
        "zdm2: {:.4} of the area wound as the hand-reversed copy, {:.4} as that copy after auto",
        as_committed / total,
        as_auto_committed / total
    );
    assert!(as_committed / total > 0.9, "{}", as_committed / total);
    assert!(
        as_auto_committed / total > 0.99,
        "{}",
        as_auto_committed / total
    );
}

/// A square of side `size` at `at` spanned by `u` and `v`, counter-clockwise about u × v.
fn square(at: Vec3, u: Vec3, v: Vec3, size: f32) -> [Vec3; 4] {
    [at, at + u * size, at + (u + v) * size, at + v * size]
}

/// A closed room of side 4 (fronts inside) lit by a point light, with two pieces no evidence
/// decides clearly: a plate across the middle of the room in the light's plane (no direct
/// light on either side, the room's fronts alike on both), and a plate outside the room, in
/// the dark, that sees only the room's backs.
fn ambiguous_room() -> Scene {
    let mut b = SceneBuilder::new("ambiguous");
    let grey = b.material(Material::diffuse("grey", Vec3::splat(0.5)));
    for axis in 0..3 {
        let (u, v) = (Vec3::AXES[(axis + 1) % 3], Vec3::AXES[(axis + 2) % 3]);
        let near = square(Vec3::ZERO, u, v, 4.0);
        b.polygon("room", &near, grey).unwrap();
        let mut far = square(Vec3::AXES[axis] * 4.0, u, v, 4.0);
        far.reverse();
        b.polygon("room", &far, grey).unwrap();
    }
    let plate = square(vec3(2.0, 1.0, 1.0), Vec3::Y, Vec3::Z, 1.5);
    b.polygon("plate", &plate, grey).unwrap();
    let outside = square(vec3(6.0, 1.0, 1.0), Vec3::Y, Vec3::Z, 1.0);
    b.polygon("outside", &outside, grey).unwrap();
    b.light(Light::point("bulb", vec3(2.0, 3.5, 2.0), Vec3::splat(4.0)))
        .unwrap();
    b.build().unwrap()
}

/// A lone plate lit only edge-on: every piece of evidence is exactly the same on both sides
/// (no light, nothing to meet, its centre the centre of the scene's bounds).
fn symmetric_plate() -> Scene {
    let mut b = SceneBuilder::new("symmetric");
    let grey = b.material(Material::diffuse("grey", Vec3::splat(0.5)));
    b.polygon("plate", &square(Vec3::ZERO, Vec3::X, Vec3::Y, 1.0), grey)
        .unwrap();
    b.light(Light::point("bulb", vec3(3.0, 0.5, 0.0), Vec3::ONE))
        .unwrap();
    b.build().unwrap()
}

/// `auto` on `scene` and on its copy with every face reversed turns them to the same faces,
/// corner for corner; when `bake_too`, both bake to the same per-object radiosity, bit for
/// bit. Returns the faces `auto` turned in `scene`.
fn assert_winding_independent(scene: &Scene, bake_too: bool, what: &str) -> usize {
    let copy = reversed(scene.clone(), |_| true);
    let (mut a, mut b) = (scene.clone(), copy.clone());
    let turned = orient(&mut a).unwrap().faces_flipped();
    let turned_copy = orient(&mut b).unwrap().faces_flipped();
    assert_eq!(turned + turned_copy, scene.n_polygons(), "{what}");
    for (object, (x, y)) in a.objects.iter().zip(&b.objects).enumerate() {
        for (k, (p, q)) in x.polygons.iter().zip(&y.polygons).enumerate() {
            assert_eq!(
                p.vertices, q.vertices,
                "{what}: object '{}' face {k} ({object}) ends wound differently",
                x.name
            );
        }
    }
    if bake_too {
        let (want, _) = bake(scene.clone(), |b| b);
        let (got, _) = bake(copy, |b| b);
        assert_eq!(got, want, "{what}: per-object radiosity");
    }
    turned
}

#[test]
fn auto_gives_the_same_fronts_whichever_way_a_scene_is_wound() {
    let room = ambiguous_room();
    assert_winding_independent(&room, true, "room with ambiguous plates");
    assert_winding_independent(&symmetric_plate(), false, "a plate lit edge-on");
    let cornell = Scene::load(support::scene_path("cornell_box.json")).unwrap();
    let turned = assert_winding_independent(&cornell, true, "Cornell box");
    assert_eq!(turned, 0, "the shipped Cornell box keeps its winding");
}

/// Where the file gives vertex normals, they decide a piece no light decides: the plate lit
/// edge-on, wound either way, ends facing its normals, +z or −z (without them, both windings
/// end the same, so one of the four cases would fail).
#[test]
fn vertex_normals_decide_a_plate_no_light_decides() {
    for normal in [Vec3::Z, -Vec3::Z] {
        for reverse in [false, true] {
            let mut scene = reversed(symmetric_plate(), |_| reverse);
            scene.objects[0].polygons[0].normals = Some(vec![normal; 4]);
            let report = orient(&mut scene).unwrap();
            let v = &scene.objects[0].polygons[0].vertices;
            let front = (v[1] - v[0]).cross(v[2] - v[0]).normalize();
            let what = format!("normals {normal}, reversed {reverse}");
            assert!(front.dot(normal) > 0.99, "{what}: front {front}");
            // Turned exactly when the given winding faced away from the normals.
            assert_eq!(
                report.faces_flipped(),
                usize::from(reverse != (normal == -Vec3::Z)),
                "{what}"
            );
        }
    }
}

/// zdm2 as published and the hand-reversed copy, every face reversed from it: `auto` leaves
/// both with the same fronts, its thousands of small pieces without clear evidence included.
#[test]
fn the_published_zdm2_and_its_reverse_get_the_same_fronts() {
    let path = support::repo().join("benchsuite/scenes/zdm2/zdm2.json");
    let mut committed = Scene::load(&path).unwrap();
    committed.mesh.orientation = Orientation::Auto;
    assert_winding_independent(&committed, false, "zdm2");
}

/// `scenes/sky_room.json` (a closed room lit by a CIE overcast sky and the sun through a
/// window, wound with its fronts inside) and copies lit by the sky alone and by the sun alone.
/// The room's outside catches far more of the sky and sun than its inside, but sees nothing of
/// the scene: `auto` keeps every front inside, turns a copy with every face reversed back to
/// the shipped winding, and `as-given` warns of light on backs only for that copy.
#[test]
fn a_room_lit_through_its_window_keeps_its_fronts_inside() {
    let shipped = Scene::load(support::scene_path("sky_room.json")).unwrap();
    let (want, as_given) = bake(shipped.clone(), |b| b.orientation(Orientation::AsGiven));
    assert!(
        as_given.back_light.fraction < 0.01,
        "{:?}",
        as_given.back_light
    );
    let (got, report) = bake(shipped.clone(), |b| b);
    assert_eq!(report.faces_flipped(), 0, "{report:?}");
    assert_eq!(got, want, "auto bakes the room as as-given does");

    let lights = shipped.lights.clone();
    for (what, keep) in [
        (
            "sky and sun",
            &(|_: &Light| true) as &dyn Fn(&Light) -> bool,
        ),
        ("sky alone", &|l: &Light| l.name == "sky"),
        ("sun alone", &|l: &Light| l.name == "sun"),
    ] {
        let mut scene = shipped.clone();
        scene.lights = lights.iter().filter(|l| keep(l)).cloned().collect();
        let mut auto = scene.clone();
        let report = orient(&mut auto).unwrap();
        assert_eq!(report.faces_flipped(), 0, "{what}: {report:?}");
        let mut given = scene.clone();
        given.mesh.orientation = Orientation::AsGiven;
        let report = orient(&mut given).unwrap();
        assert!(report.back_light.fraction < 0.01, "{what}: {report:?}");

        let inside_out = reversed(scene.clone(), |_| true);
        let mut given = inside_out.clone();
        given.mesh.orientation = Orientation::AsGiven;
        let report = orient(&mut given).unwrap();
        assert!(report.back_light.is_most(), "{what}: {report:?}");
        let mut auto = inside_out;
        let report = orient(&mut auto).unwrap();
        assert_eq!(report.faces_flipped(), scene.n_polygons(), "{what}");
        assert_eq!(auto.objects, scene.objects, "{what}: turned back");
        assert!(report.back_light.fraction < 0.01, "{what}: {report:?}");
    }
}
