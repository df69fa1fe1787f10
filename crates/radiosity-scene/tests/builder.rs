//! Scenes built in code: `SceneBuilder` gives what the JSON loader gives for the same scene,
//! refuses what the loaders refuse, and `Scene::validate` refuses struct-literal scenes that
//! break an invariant instead of letting a later stage panic.

use std::path::Path;

use glam::Vec3;
use radiosity_scene::{
    Camera, Error, Light, LightKind, Material, MaterialId, Scene, SceneBuilder, Warning,
};

/// A unit floor facing up and a lamp above it, as JSON.
const ROOM: &str = r#"{
  "materials": {"grey": {"reflectance": [0.5, 0.5, 0.5]},
                "lamp": {"reflectance": [0.2, 0.2, 0.2], "emission": [4, 4, 4], "two_sided": true}},
  "objects": [
    {"name": "floor", "material": "grey", "polygons": [[[0,0,0],[0,0,1],[1,0,1],[1,0,0]]]},
    {"name": "lamp", "material": "lamp", "polygons": [[[0.4,1,0.4],[0.6,1,0.4],[0.6,1,0.6],[0.4,1,0.6]]]}],
  "lights": [{"type": "spot", "position": [0.5, 2, 0.5], "direction": [0, -2, 0],
              "inner_angle_deg": 10, "outer_angle_deg": 30, "intensity": [1, 2, 3]}]
}"#;

fn v(x: f32, y: f32, z: f32) -> Vec3 {
    Vec3::new(x, y, z)
}

#[test]
fn a_scene_built_in_code_equals_the_same_scene_loaded_from_json() {
    let loaded = Scene::from_json_str(ROOM, "room.json").unwrap();
    // The JSON loader adds named materials in name order.
    let mut builder = SceneBuilder::new("room.json");
    let grey = builder.material(Material::diffuse("grey", Vec3::splat(0.5)));
    let lamp = builder.material(
        Material::diffuse("lamp", Vec3::splat(0.2))
            .with_emission(Vec3::splat(4.0))
            .with_two_sided(true),
    );
    let floor = [v(0., 0., 0.), v(0., 0., 1.), v(1., 0., 1.), v(1., 0., 0.)];
    builder.polygon("floor", &floor, grey).unwrap();
    let square = [
        v(0.4, 1., 0.4),
        v(0.6, 1., 0.4),
        v(0.6, 1., 0.6),
        v(0.4, 1., 0.6),
    ];
    builder.polygon("lamp", &square, lamp).unwrap();
    let spot = Light::spot(
        "light0",
        v(0.5, 2., 0.5),
        v(0., -2., 0.),
        10.,
        30.,
        v(1., 2., 3.),
    );
    builder.light(spot).unwrap();
    let built = builder.build().unwrap();
    assert_eq!(built, loaded);
    built.validate().unwrap();
}

#[test]
fn every_shipped_scene_passes_validate() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes");
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "json" || e == "obj") {
            let scene = Scene::load(&path).unwrap();
            scene
                .validate()
                .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        }
    }
}

#[test]
fn concave_and_bent_polygons_are_triangulated_and_degenerate_ones_dropped() {
    let mut builder = SceneBuilder::new("shapes");
    let lit = builder.material(Material::diffuse("lit", Vec3::splat(0.5)).with_emission(Vec3::ONE));
    // A dart: the corner at (1, 0.5) is reflex.
    let dart = [v(0., 0., 0.), v(2., 0., 0.), v(1., 0.5, 0.), v(0., 2., 0.)];
    builder.polygon("dart", &dart, lit).unwrap();
    let bent = [v(0., 0., 1.), v(1., 0., 1.), v(1., 1., 1.2), v(0., 1., 1.)];
    builder.polygon("bent", &bent, lit).unwrap();
    let line = [v(0., 0., 3.), v(1., 0., 3.), v(2., 0., 3.)];
    builder.polygon("line", &line, lit).unwrap();
    builder.polygon("bent", &bent, lit).unwrap();
    let scene = builder.build().unwrap();
    assert_eq!(scene.objects.len(), 2, "the zero-area object is dropped");
    assert_eq!(scene.objects[0].polygons.len(), 2);
    assert_eq!(scene.objects[1].polygons.len(), 2);
    assert!((scene.objects[0].area() - 1.5).abs() < 1e-6);
    assert!(scene.warnings.iter().any(|w| matches!(
        w,
        Warning::ZeroAreaFaces { n_faces: 1, first } if first.to_string() == "shapes"
    )));
    assert!(
        scene
            .warnings
            .iter()
            .any(|w| matches!(w, Warning::DuplicateFaces { n_faces: 2, .. })),
        "{:?}",
        scene.warnings
    );
    scene.validate().unwrap();
}

#[test]
fn the_builder_refuses_what_the_loaders_refuse() {
    let square = [v(0., 0., 0.), v(1., 0., 0.), v(1., 1., 0.), v(0., 1., 0.)];
    let mut builder = SceneBuilder::new("code");
    let grey = builder.material(Material::diffuse("grey", Vec3::splat(0.5)));
    let e = builder.polygon("wall", &square, MaterialId(1)).unwrap_err();
    assert!(
        matches!(
            e,
            Error::UnknownMaterial {
                id: 1,
                n_materials: 1,
                ..
            }
        ),
        "{e}"
    );
    let e = builder.polygon("wall", &square[..2], grey).unwrap_err();
    assert_eq!(
        e.to_string(),
        "code: object 'wall', face 1 has 2 vertices; a polygon needs at least 3"
    );
    let e = builder
        .polygon(
            "wall",
            &[v(0., 0., 0.), v(f32::NAN, 0., 0.), v(0., 1., 0.)],
            grey,
        )
        .unwrap_err();
    assert!(
        matches!(e, Error::NonFiniteCoordinate { face: 2, .. }),
        "{e}"
    );
    let e = builder
        .light(Light::spot(
            "spot",
            Vec3::Y,
            Vec3::NEG_Y,
            50.0,
            40.0,
            Vec3::ONE,
        ))
        .unwrap_err();
    assert_eq!(
        e.to_string(),
        "code: lights[0].inner_angle_deg = 50 is invalid: must be in [0, outer_angle_deg]"
    );

    builder.polygon("wall", &square, grey).unwrap();
    let e = SceneBuilder::new("code").build().unwrap_err();
    assert!(matches!(e, Error::EmptyScene { .. }), "{e}");
    let mut dark = SceneBuilder::new("code");
    let grey = dark.material(Material::diffuse("grey", Vec3::splat(0.5)));
    dark.polygon("wall", &square, grey).unwrap();
    let e = dark.build().unwrap_err();
    assert!(matches!(e, Error::NoEmitter { .. }), "{e}");

    let mut bad = SceneBuilder::new("code");
    let white = bad.material(Material::diffuse("white", Vec3::ONE).with_emission(Vec3::ONE));
    bad.polygon("wall", &square, white).unwrap();
    let e = bad.build().unwrap_err();
    assert!(
        e.to_string()
            .starts_with("code: material 'white' reflectance (red) = 1 is invalid"),
        "{e}"
    );

    builder.camera(Camera::new(Vec3::ZERO, Vec3::ZERO));
    builder
        .light(Light::point("bulb", Vec3::Z, Vec3::ONE))
        .unwrap();
    let e = builder.build().unwrap_err();
    assert!(matches!(e, Error::Camera { .. }), "{e}");
}

/// A scene as a struct literal, as code that does not use the builder makes one.
fn literal() -> Scene {
    let mut builder = SceneBuilder::new("literal");
    let lit = builder.material(Material::diffuse("lit", Vec3::splat(0.5)).with_emission(Vec3::ONE));
    let square = [v(0., 0., 0.), v(1., 0., 0.), v(1., 1., 0.), v(0., 1., 0.)];
    builder.polygon("wall", &square, lit).unwrap();
    builder.build().unwrap()
}

#[test]
fn validate_refuses_broken_scenes_instead_of_panicking_later() {
    literal().validate().unwrap();

    let mut s = literal();
    s.objects[0].polygons[0].material = MaterialId(7);
    let e = s.validate().unwrap_err();
    assert_eq!(
        e.to_string(),
        "literal: object 'wall', face 0: material id 7 is out of range (the scene has 1 materials)"
    );

    let mut s = literal();
    s.objects[0].polygons[0].vertices[2] = v(0.2, 0.2, 0.);
    let e = s.validate().unwrap_err();
    assert!(e.to_string().contains("it is concave or not planar"), "{e}");

    let mut s = literal();
    s.objects[0].polygons[0].vertices[2].z = 0.5;
    assert!(s.validate().unwrap_err().to_string().contains("not planar"));

    let mut s = literal();
    s.objects[0].polygons[0].vertices.truncate(2);
    assert!(
        s.validate()
            .unwrap_err()
            .to_string()
            .contains("has 2 vertices")
    );

    let mut s = literal();
    s.objects[0].polygons[0].vertices[1] = v(0., 0., 0.);
    assert!(
        s.validate()
            .unwrap_err()
            .to_string()
            .contains("repeats a vertex")
    );

    let mut s = literal();
    s.objects[0].polygons[0].normals = Some(vec![Vec3::Z; 3]);
    assert!(
        s.validate()
            .unwrap_err()
            .to_string()
            .contains("3 normals for 4 vertices")
    );

    let mut s = literal();
    s.materials[0].emission = Vec3::ZERO;
    assert!(matches!(s.validate(), Err(Error::NoEmitter { .. })));

    let mut s = literal();
    s.objects.clear();
    assert!(matches!(s.validate(), Err(Error::EmptyScene { .. })));

    let mut s = literal();
    s.lights.push(Light {
        name: "sun".into(),
        kind: LightKind::Directional {
            direction: v(0., -2., 0.),
            irradiance: Vec3::ONE,
        },
        group: None,
    });
    let e = s.validate().unwrap_err();
    assert!(e.to_string().contains("lights[0].direction"), "{e}");

    let mut s = literal();
    s.camera.fov_y_deg = 180.0;
    assert!(matches!(s.validate(), Err(Error::Camera { .. })));
}
