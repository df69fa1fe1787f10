//! Scene loading: every loader path and every validation case, against hand-derived answers.

mod support;

use glam::Vec3;
use radiosity::scene::{Error, FormFactorMethod, LightKind, Scene, Warning};
use support::{LIT_MTL, lit_square_obj, scene_path, write_files};

fn load_err(path: &std::path::Path) -> Error {
    match Scene::load(path) {
        Ok(_) => panic!("{} should not load", path.display()),
        Err(e) => e,
    }
}

fn json_err(test: &str, json: &str) -> Error {
    let dir = write_files(
        test,
        &[
            ("scene.json", json.as_bytes()),
            ("lit.obj", lit_square_obj("").as_bytes()),
            ("lit.mtl", LIT_MTL.as_bytes()),
        ],
    );
    load_err(&dir.join("scene.json"))
}

fn obj_err(test: &str, obj: &str, mtl: &str) -> Error {
    let dir = write_files(
        test,
        &[("s.obj", obj.as_bytes()), ("lit.mtl", mtl.as_bytes())],
    );
    load_err(&dir.join("s.obj"))
}

// ---------------------------------------------------------------- shipped scenes

#[test]
fn cornell_box_matches_the_published_data() {
    let scene = Scene::load(scene_path("cornell_box.json")).unwrap();
    let names: Vec<&str> = scene.objects.iter().map(|o| o.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "floor",
            "ceiling",
            "back_wall",
            "green_wall",
            "red_wall",
            "light",
            "short_block",
            "tall_block"
        ]
    );
    assert!(scene.warnings.is_empty(), "{:?}", scene.warnings);
    let object = |name: &str| scene.objects.iter().find(|o| o.name == name).unwrap();
    // Floor: a trapezoid with parallel sides 552.8 and 549.6 mm, 559.2 mm apart.
    assert!((object("floor").area() - (552.8 + 549.6) / 2.0 * 559.2).abs() < 0.5);
    // Ceiling 556.0 × 559.2; light 130 × 105.
    assert!((object("ceiling").area() - 556.0 * 559.2).abs() < 0.5);
    assert!((object("light").area() - 130.0 * 105.0).abs() < 0.01);
    // The red wall is 0.8 mm out of plane in the data: it arrives as two planar triangles.
    assert_eq!(object("red_wall").polygons.len(), 2);
    assert_eq!(object("short_block").polygons.len(), 5);
    // Every wall faces the inside of the room; the light faces down.
    let centre = Vec3::new(278.0, 274.4, 279.6);
    for name in ["floor", "ceiling", "back_wall", "green_wall", "red_wall"] {
        for p in &object(name).polygons {
            assert!(
                p.normal().dot(centre - p.centroid()) > 0.0,
                "{name} faces away"
            );
        }
    }
    assert!(object("light").polygons[0].normal().y < -0.999);
    let light = scene.material(object("light").polygons[0].material);
    assert_eq!(light.emission, Vec3::new(17.0, 12.0, 4.0));
    assert_eq!(light.reflectance, Vec3::splat(0.78));
    let red = scene.material(object("red_wall").polygons[0].material);
    assert_eq!(red.reflectance, Vec3::new(0.63, 0.065, 0.05));
    // Emitted power Σ π·Le·A for the one-sided light.
    let power = scene.surface_emitted_power();
    let expected = std::f64::consts::PI * 130.0 * 105.0;
    assert!((power.x / (17.0 * expected) - 1.0).abs() < 1e-6);
    assert!((power.z / (4.0 * expected) - 1.0).abs() < 1e-6);
    let c = scene.camera;
    assert_eq!(c.position, Vec3::new(278.0, 273.0, -800.0));
    assert!((c.fov_y_deg - 39.3077).abs() < 1e-4);
    assert_eq!(scene.solver.form_factors, FormFactorMethod::Hemicube);
}

#[test]
fn furnace_is_a_closed_inward_facing_box() {
    let scene = Scene::load(scene_path("furnace.json")).unwrap();
    assert_eq!(scene.n_polygons(), 6);
    assert!((scene.total_area() - 6.0).abs() < 1e-6);
    for p in scene.polygons() {
        let m = scene.material(p.material);
        assert_eq!(m.reflectance, Vec3::splat(0.5));
        assert_eq!(m.emission, Vec3::ONE);
        assert!(p.normal().dot(Vec3::splat(0.5) - p.centroid()) > 0.0);
    }
}

#[test]
fn lamp_room_has_point_and_spot_lights() {
    let scene = Scene::load(scene_path("lamp_room.json")).unwrap();
    assert_eq!(scene.lights.len(), 2);
    assert!(
        matches!(scene.lights[0].kind, LightKind::Point { intensity, .. } if intensity == Vec3::new(12.0, 10.0, 7.0))
    );
    let LightKind::Spot {
        direction,
        inner_angle_deg,
        outer_angle_deg,
        ..
    } = scene.lights[1].kind
    else {
        panic!("second light is a spot");
    };
    assert!((direction.length() - 1.0).abs() < 1e-6);
    assert_eq!((inner_angle_deg, outer_angle_deg), (15.0, 25.0));
    assert!(scene.surface_emitted_power().max_element() == 0.0);
    // The room faces in, the table top faces out (its top up), the legs face out.
    let object = |name: &str| scene.objects.iter().find(|o| o.name == name).unwrap();
    let room_centre = Vec3::new(2.0, 1.4, 2.5);
    for name in ["floor", "ceiling", "walls"] {
        for p in &object(name).polygons {
            assert!(
                p.normal().dot(room_centre - p.centroid()) > 0.0,
                "{name} faces out"
            );
        }
    }
    let table_centre = Vec3::new(2.0, 0.74, 2.5);
    for p in &object("table_top").polygons {
        assert!(
            p.normal().dot(p.centroid() - table_centre) > 0.0,
            "table top faces in"
        );
    }
    assert_eq!(object("table_legs").polygons.len(), 16);
}

#[test]
fn an_obj_alone_gets_a_camera_that_frames_it() {
    let scene = Scene::load(scene_path("cornell_box.obj")).unwrap();
    assert_eq!(scene.objects.len(), 8);
    let (min, max) = scene.bounds();
    let c = scene.camera;
    assert_eq!(c.target, 0.5 * (min + max));
    // Every corner of the bounds projects inside the field of view.
    let forward = (c.target - c.position).normalize();
    let half = (c.fov_y_deg.to_radians() / 2.0).tan();
    for i in 0..8 {
        let corner = Vec3::new(
            if i & 1 == 0 { min.x } else { max.x },
            if i & 2 == 0 { min.y } else { max.y },
            if i & 4 == 0 { min.z } else { max.z },
        );
        let d = corner - c.position;
        let depth = d.dot(forward);
        assert!(depth > 0.0);
        let lateral = (d - depth * forward).length();
        assert!(
            lateral / depth <= half * 1.0001,
            "corner {i} outside the view"
        );
    }
}

// ---------------------------------------------------------------- OBJ paths

#[test]
fn bom_crlf_tabs_and_negative_indices_load_like_plain_obj() {
    let plain = lit_square_obj("");
    let odd = "\u{feff}mtllib lit.mtl\r\no\tsquare  \r\nusemtl lamp\r\nv 0 0 0\r\nv 1 0 0\r\nv\t1 1 0\r\nv 0 1 0 \r\nf -4 -3 -2 -1\r\n";
    let a = write_files(
        "obj_plain",
        &[("s.obj", plain.as_bytes()), ("lit.mtl", LIT_MTL.as_bytes())],
    );
    let b = write_files(
        "obj_odd",
        &[("s.obj", odd.as_bytes()), ("lit.mtl", LIT_MTL.as_bytes())],
    );
    let a = Scene::load(a.join("s.obj")).unwrap();
    let b = Scene::load(b.join("s.obj")).unwrap();
    let vertices = |s: &Scene| s.polygons().map(|p| p.vertices.clone()).collect::<Vec<_>>();
    assert_eq!(vertices(&a), vertices(&b));
    assert_eq!(a.materials[0].emission, b.materials[0].emission);
    assert_eq!(b.objects[0].name, "square");
    assert!((b.total_area() - 1.0).abs() < 1e-6);
}

#[test]
fn unnamed_groups_get_the_file_stem_and_an_index() {
    let obj = "mtllib lit.mtl\nusemtl lamp\nv 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 3\ng\nf 1 3 2\n";
    let dir = write_files(
        "unnamed",
        &[
            ("room.obj", obj.as_bytes()),
            ("lit.mtl", LIT_MTL.as_bytes()),
        ],
    );
    let scene = Scene::load(dir.join("room.obj")).unwrap();
    let names: Vec<&str> = scene.objects.iter().map(|o| o.name.as_str()).collect();
    assert_eq!(names, ["room_1", "room_2"]);
}

#[test]
fn concave_polygons_are_triangulated_and_keep_their_area() {
    // An L-shaped hexagon of area 3, and a convex pentagon that stays whole.
    let extra = "o shapes\nv 0 0 1\nv 2 0 1\nv 2 1 1\nv 1 1 1\nv 1 2 1\nv 0 2 1\nf 5 6 7 8 9 10\n\
                 v 0 0 2\nv 2 0 2\nv 3 1 2\nv 1 3 2\nv -1 1 2\nf 11 12 13 14 15\n";
    let dir = write_files(
        "concave",
        &[
            ("s.obj", lit_square_obj(extra).as_bytes()),
            ("lit.mtl", LIT_MTL.as_bytes()),
        ],
    );
    let scene = Scene::load(dir.join("s.obj")).unwrap();
    let shapes = &scene.objects[1];
    // 4 triangles for the L, 1 pentagon.
    assert_eq!(shapes.polygons.len(), 5);
    assert_eq!(shapes.polygons[4].vertices.len(), 5);
    let l_area: f32 = shapes.polygons[..4].iter().map(|p| p.area()).sum();
    assert!((l_area - 3.0).abs() < 1e-5);
    // Shoelace area of the pentagon (0,0) (2,0) (3,1) (1,3) (-1,1) = 7.
    assert!((shapes.polygons[4].area() - 7.0).abs() < 1e-5);
    for p in &shapes.polygons {
        assert!(p.normal().z > 0.999, "winding kept");
    }
    // Every polygon records its source line.
    assert_eq!(shapes.polygons[0].source.line, Some(16));
    assert_eq!(shapes.polygons[4].source.line, Some(22));
}

#[test]
fn zero_area_faces_are_dropped_with_one_warning_that_counts_them() {
    let extra = "v 2 0 0\nv 3 0 0\nf 1 5 6\nf 1 1 2\nf 2 5 6\n";
    let dir = write_files(
        "zero_area",
        &[
            ("s.obj", lit_square_obj(extra).as_bytes()),
            ("lit.mtl", LIT_MTL.as_bytes()),
        ],
    );
    let scene = Scene::load(dir.join("s.obj")).unwrap();
    assert_eq!(scene.n_polygons(), 1);
    assert_eq!(scene.warnings.len(), 1);
    match &scene.warnings[0] {
        Warning::ZeroAreaFaces { n_faces, first } => {
            assert_eq!(*n_faces, 3);
            assert_eq!(first.line, Some(11));
        }
        w => panic!("unexpected warning {w}"),
    }
    assert!(
        scene.warnings[0]
            .to_string()
            .contains("dropped 3 face(s) of zero area")
    );
}

#[test]
fn missing_mtl_and_missing_material_warn_once_and_use_grey() {
    let obj = "mtllib nowhere.mtl\nmtllib lit.mtl\nusemtl lamp\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3\n\
               usemtl ghost\nf 1 3 4\nf 2 4 1\n";
    let dir = write_files(
        "missing_mtl",
        &[("s.obj", obj.as_bytes()), ("lit.mtl", LIT_MTL.as_bytes())],
    );
    let scene = Scene::load(dir.join("s.obj")).unwrap();
    assert_eq!(scene.warnings.len(), 2, "{:?}", scene.warnings);
    assert!(matches!(&scene.warnings[0], Warning::MissingMtl { at, .. } if at.line == Some(1)));
    match &scene.warnings[1] {
        Warning::MissingMaterial {
            name,
            n_faces,
            first,
        } => {
            assert_eq!(
                (name.as_str(), *n_faces, first.line),
                ("ghost", 2, Some(10))
            );
        }
        w => panic!("unexpected warning {w}"),
    }
    let grey = scene.material(scene.objects[0].polygons[1].material);
    assert_eq!(grey.reflectance, Vec3::splat(0.5));
    assert_eq!(grey.emission, Vec3::ZERO);
}

#[test]
fn lines_and_points_are_ignored_with_a_warning() {
    let extra = "l 1 2\np 3\nf 1 2\n";
    let dir = write_files(
        "lines",
        &[
            ("s.obj", lit_square_obj(extra).as_bytes()),
            ("lit.mtl", LIT_MTL.as_bytes()),
        ],
    );
    let scene = Scene::load(dir.join("s.obj")).unwrap();
    assert_eq!(scene.n_polygons(), 1);
    assert!(
        matches!(&scene.warnings[..], [Warning::IgnoredLinesAndPoints { count: 3, first }] if first.line == Some(9))
    );
}

#[test]
fn smoothing_groups_and_vertex_normals_are_kept() {
    let obj = "mtllib lit.mtl\nusemtl lamp\nv 0 0 0\nv 1 0 0\nv 1 1 0\nvn 0 0 2\ns 3\nf 1//1 2//1 3//1\ns off\nf 1 3 2\n";
    let dir = write_files(
        "smooth",
        &[("s.obj", obj.as_bytes()), ("lit.mtl", LIT_MTL.as_bytes())],
    );
    let scene = Scene::load(dir.join("s.obj")).unwrap();
    let p = &scene.objects[0].polygons;
    assert_eq!(p[0].smoothing_group, 3);
    assert_eq!(p[0].normals.as_deref(), Some(&[Vec3::Z; 3][..]));
    assert_eq!(p[1].smoothing_group, 0);
    assert_eq!(p[1].normals, None);
}

// ---------------------------------------------------------------- JSON paths

#[test]
fn json_objects_transform_and_override_materials() {
    let json = r#"{
        "materials": {"white": {"reflectance": [0.8, 0.8, 0.8]}},
        "objects": [
            {"obj": "lit.obj", "transform": {"translate": [10, 0, 0], "rotate_deg": [0, 90, 0], "scale": 2},
             "materials": {"lamp": {"emission": [3, 2, 1], "two_sided": true}}},
            {"name": "mirrored", "material": "white", "transform": {"scale": [-1, 1, 1]},
             "polygons": [[[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]]]}
        ]
    }"#;
    let dir = write_files(
        "json_transform",
        &[
            ("scene.json", json.as_bytes()),
            ("lit.obj", lit_square_obj("").as_bytes()),
            ("lit.mtl", LIT_MTL.as_bytes()),
        ],
    );
    let scene = Scene::load(dir.join("scene.json")).unwrap();
    let square = &scene.objects[0].polygons[0];
    // Scaled by 2: area 4. Rotated 90° about y: +z turns to +x. Translated by 10 in x.
    assert!((square.area() - 4.0).abs() < 1e-5);
    assert!((square.normal() - Vec3::X).length() < 1e-6);
    assert!(square.vertices.iter().all(|v| (v.x - 10.0).abs() < 1e-5));
    let lamp = scene.material(square.material);
    assert_eq!(lamp.emission, Vec3::new(3.0, 2.0, 1.0));
    assert!(lamp.two_sided);
    assert_eq!(
        lamp.reflectance,
        Vec3::splat(0.5),
        "fields not overridden stay"
    );
    // A mirroring transform keeps the polygon front-facing the same way the mirror image does:
    // the normal stays +z (mirroring x does not flip a z-facing square's front).
    let mirrored = &scene.objects[1].polygons[0];
    assert!((mirrored.normal() - Vec3::Z).length() < 1e-6);
    assert!(mirrored.vertices.iter().all(|v| v.x <= 0.0));
}

#[test]
fn json_camera_mesh_and_solver_settings_are_read() {
    let json = r#"{"objects": [{"obj": "lit.obj"}],
        "camera": {"position": [0, 0, 5], "target": [0, 0, 0], "fov_y_deg": 30, "width": 64, "height": 32},
        "mesh": {"patch_size": 0.5, "element_size": 0.1, "smooth_angle_deg": 20},
        "solver": {"form_factors": "analytic", "quality": "high", "stop": 0.0001, "max_shots": 9, "seed": 7, "overshoot": false}}"#;
    let dir = write_files(
        "json_settings",
        &[
            ("scene.json", json.as_bytes()),
            ("lit.obj", lit_square_obj("").as_bytes()),
            ("lit.mtl", LIT_MTL.as_bytes()),
        ],
    );
    let scene = Scene::load(dir.join("scene.json")).unwrap();
    assert_eq!(
        (
            scene.camera.width,
            scene.camera.height,
            scene.camera.fov_y_deg
        ),
        (64, 32, 30.0)
    );
    assert_eq!(scene.mesh.patch_size, Some(0.5));
    assert_eq!(scene.mesh.element_size, Some(0.1));
    assert_eq!(scene.mesh.smooth_angle_deg, Some(20.0));
    assert_eq!(scene.solver.form_factors, FormFactorMethod::Analytic);
    assert_eq!(scene.solver.stop, 1e-4);
    assert_eq!(scene.solver.max_shots, Some(9));
    assert_eq!(scene.solver.seed, 7);
    assert!(!scene.solver.overshoot);
}

// ---------------------------------------------------------------- validation

#[test]
fn malformed_json_names_line_and_column() {
    let e = json_err(
        "malformed",
        "{\n  \"objects\": [\n    {\"obj\": \"lit.obj\",}\n  ]\n}",
    );
    match &e {
        Error::Json { line, column, .. } => assert_eq!((*line, *column), (3, 23)),
        e => panic!("unexpected {e}"),
    }
    assert!(e.to_string().contains("scene.json:3:23"), "{e}");
}

#[test]
fn unknown_keys_are_errors_everywhere() {
    for (json, key) in [
        (
            r#"{"objects": [{"obj": "lit.obj"}], "colour": 1}"#,
            "colour",
        ),
        (r#"{"objects": [{"obj": "lit.obj", "scale": 2}]}"#, "scale"),
        (
            r#"{"objects": [{"obj": "lit.obj"}], "camera": {"position": [0,0,1], "target": [0,0,0], "fov": 40}}"#,
            "fov",
        ),
        (
            r#"{"objects": [{"obj": "lit.obj"}], "lights": [{"type": "point", "position": [0,0,1], "intensity": [1,1,1], "radius": 1}]}"#,
            "radius",
        ),
        (
            r#"{"objects": [{"obj": "lit.obj"}], "solver": {"tolerance": 1}}"#,
            "tolerance",
        ),
        (
            r#"{"objects": [{"obj": "lit.obj"}], "materials": {"a": {"albedo": [0.5, 0.5, 0.5]}}}"#,
            "albedo",
        ),
    ] {
        let e = json_err("unknown_key", json);
        assert!(matches!(e, Error::Json { .. }), "{e}");
        assert!(
            e.to_string().contains(&format!("unknown field `{key}`")),
            "{e}"
        );
    }
}

#[test]
fn wrong_types_are_errors_with_position() {
    let e = json_err("wrong_type", r#"{"objects": [{"obj": 3}]}"#);
    assert!(matches!(e, Error::Json { line: 1, .. }), "{e}");
    assert!(
        e.to_string()
            .contains("invalid type: integer `3`, expected a string"),
        "{e}"
    );
    let e = json_err(
        "wrong_type_light",
        r#"{"objects": [{"obj": "lit.obj"}], "lights": [{"type": "laser"}]}"#,
    );
    assert!(e.to_string().contains("unknown variant `laser`"), "{e}");
}

#[test]
fn missing_files_name_their_path() {
    let e = load_err(&support::repo().join("scenes/no_such_scene.json"));
    assert!(matches!(e, Error::Io { .. }));
    assert!(e.to_string().contains("no_such_scene.json"), "{e}");
    let e = json_err(
        "missing_obj",
        r#"{"objects": [{"obj": "meshes/gone.obj"}]}"#,
    );
    assert!(
        matches!(&e, Error::Io { path, .. } if path.ends_with("meshes/gone.obj")),
        "{e}"
    );
}

#[test]
fn directories_unknown_formats_and_binary_files_are_refused() {
    let dir = write_files(
        "not_files",
        &[
            ("scene.json/inner", b"x"),
            ("scene.ply", b"ply"),
            ("bin.obj", b"v 0 0 0\n\x00\x01\x02"),
        ],
    );
    assert!(matches!(
        load_err(&dir.join("scene.json")),
        Error::NotAFile { .. }
    ));
    assert!(matches!(
        load_err(&dir.join("scene.ply")),
        Error::UnknownFormat { .. }
    ));
    let e = load_err(&dir.join("bin.obj"));
    assert!(
        matches!(&e, Error::NotText { at } if at.line == Some(2)),
        "{e}"
    );
    let dir = write_files("latin1", &[("l.obj", b"o caf\xe9\n")]);
    assert!(matches!(
        load_err(&dir.join("l.obj")),
        Error::NotText { .. }
    ));
}

#[test]
fn non_finite_and_overflowing_coordinates_name_object_and_face() {
    for (bad, shown) in [("nan", "NaN"), ("1e39", "inf"), ("-inf", "-inf")] {
        let extra = format!("o broken\nv 0 0 1\nv {bad} 0 1\nv 1 1 1\nf 1 2 3\nf 5 6 7\n");
        let e = obj_err("non_finite", &lit_square_obj(&extra), LIT_MTL);
        match &e {
            Error::NonFiniteCoordinate {
                at,
                object,
                face,
                value,
            } => {
                assert_eq!(
                    (object.as_str(), *face, at.line, value.as_str()),
                    ("broken", 1, Some(14), shown)
                );
            }
            e => panic!("unexpected {e}"),
        }
    }
    let e = json_err(
        "json_overflow",
        r#"{"materials": {"m": {}}, "objects": [{"obj": "lit.obj"}, {"name": "far", "material": "m", "polygons": [[[0,0,0],[1e39,0,0],[0,1,0]]]}]}"#,
    );
    assert!(
        matches!(&e, Error::NonFiniteCoordinate { object, face: 0, .. } if object == "far"),
        "{e}"
    );
    assert!(
        e.to_string().contains("objects[1].polygons[0][1][0]"),
        "{e}"
    );
    // Beyond f64, serde_json itself refuses the number, with its position.
    let e = json_err(
        "json_overflow_f64",
        r#"{"objects": [{"obj": "lit.obj"}], "camera": {"position": [0,0,1e400], "target": [0,0,0]}}"#,
    );
    assert!(matches!(e, Error::Json { .. }), "{e}");
}

#[test]
fn out_of_range_indices_name_the_line() {
    for (face, index, kind) in [
        ("f 1 2 9", 9, "vertex"),
        ("f 1 2 -7", -7, "vertex"),
        ("f 1//1 2//1 3//2", 1, "normal"),
        ("f 0 1 2", 0, "vertex"),
    ] {
        let e = obj_err(
            "index_range",
            &lit_square_obj(&format!("{face}\n")),
            LIT_MTL,
        );
        match &e {
            Error::IndexOutOfRange {
                at,
                index: i,
                kind: k,
                ..
            } => {
                assert_eq!((at.line, *i, *k), (Some(9), index, kind), "{face}");
            }
            e => panic!("unexpected {e}"),
        }
    }
}

#[test]
fn reflectance_outside_zero_one_names_material_and_value() {
    let e = obj_err(
        "rho_mtl",
        &lit_square_obj(""),
        "# lamp\n\nnewmtl lamp\nKd 0.5 1.5 0.5\nKe 1 1 1\n",
    );
    match &e {
        Error::InvalidValue {
            at, what, value, ..
        } => {
            assert!(at.file.ends_with("lit.mtl"));
            assert_eq!(at.line, Some(3));
            assert_eq!(what, "material 'lamp' reflectance (green)");
            assert_eq!(value, "1.5");
        }
        e => panic!("unexpected {e}"),
    }
    let e = json_err(
        "rho_json",
        r#"{"materials": {"hot": {"reflectance": [-0.1, 0, 0], "emission": [1,1,1]}}, "objects": [{"name": "x", "material": "hot", "polygons": [[[0,0,0],[1,0,0],[0,1,0]]]}]}"#,
    );
    assert!(
        e.to_string()
            .contains("material 'hot' reflectance (red) = -0.1"),
        "{e}"
    );
}

#[test]
fn negative_emission_is_an_error() {
    let e = obj_err(
        "neg_emission",
        &lit_square_obj(""),
        "newmtl lamp\nKd 0.5 0.5 0.5\nKe 1 -2 1\n",
    );
    assert!(
        matches!(&e, Error::InvalidValue { what, value, .. } if what == "material 'lamp' emission (green)" && value == "-2"),
        "{e}"
    );
}

#[test]
fn empty_scenes_are_errors() {
    let e = json_err("empty_json", r#"{"objects": []}"#);
    assert!(matches!(e, Error::EmptyScene { .. }), "{e}");
    for obj in [
        "",
        "# nothing\nv 0 0 0\n",
        "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n",
    ] {
        let e = obj_err("empty_obj", obj, "");
        assert!(matches!(e, Error::EmptyScene { .. }), "{obj:?}: {e}");
    }
}

#[test]
fn a_scene_where_nothing_emits_is_an_error() {
    let e = obj_err("dark", &lit_square_obj(""), "newmtl lamp\nKd 0.5 0.5 0.5\n");
    assert!(matches!(e, Error::NoEmitter { .. }), "{e}");
    assert!(e.to_string().contains("nothing emits light"));
    // A light of zero intensity does not count either.
    let e = json_err(
        "dark_light",
        r#"{"materials": {"m": {}}, "objects": [{"name": "x", "material": "m", "polygons": [[[0,0,0],[1,0,0],[0,1,0]]]}],
            "lights": [{"type": "point", "position": [0,0,1], "intensity": [0,0,0]}]}"#,
    );
    assert!(matches!(e, Error::NoEmitter { .. }), "{e}");
}

#[test]
fn cameras_that_cannot_see_are_errors() {
    for (camera, needle) in [
        (
            r#"{"position": [0,0,1], "target": [0,0,0], "fov_y_deg": 0}"#,
            "fov_y_deg = 0 must be in (0, 180)",
        ),
        (
            r#"{"position": [0,0,1], "target": [0,0,0], "fov_y_deg": 180}"#,
            "fov_y_deg = 180",
        ),
        (
            r#"{"position": [1,2,3], "target": [1,2,3]}"#,
            "equals position",
        ),
        (
            r#"{"position": [0,0,1], "target": [0,0,0], "up": [0,0,2]}"#,
            "parallel to the view direction",
        ),
        (
            r#"{"position": [0,0,1], "target": [0,0,0], "width": 0}"#,
            "image size 0×512",
        ),
    ] {
        let e = json_err(
            "camera",
            &format!(r#"{{"objects": [{{"obj": "lit.obj"}}], "camera": {camera}}}"#),
        );
        assert!(matches!(e, Error::Camera { .. }), "{camera}: {e}");
        assert!(e.to_string().contains(needle), "{camera}: {e}");
    }
}

#[test]
fn lights_and_settings_out_of_range_name_the_value() {
    for (extra, needle) in [
        (
            r#""lights": [{"type": "spot", "position": [0,0,1], "direction": [0,0,-1], "inner_angle_deg": 30, "outer_angle_deg": 20, "intensity": [1,1,1]}]"#,
            "lights[0].inner_angle_deg = 30",
        ),
        (
            r#""lights": [{"type": "spot", "position": [0,0,1], "direction": [0,0,0], "outer_angle_deg": 20, "intensity": [1,1,1]}]"#,
            "lights[0].direction",
        ),
        (
            r#""lights": [{"type": "point", "position": [0,0,1], "intensity": [1,-1,1]}]"#,
            "lights[0].intensity",
        ),
        (
            r#""lights": [{"type": "directional", "direction": [0,-1,0], "irradiance": [1,1,1]}, {"type": "spot", "position": [0,0,1], "direction": [0,0,-1], "outer_angle_deg": 180, "intensity": [1,1,1]}]"#,
            "lights[1].outer_angle_deg = 180",
        ),
        (r#""mesh": {"element_size": -1}"#, "mesh.element_size = -1"),
        (
            r#""mesh": {"patch_size": 1, "element_size": 2}"#,
            "must not exceed mesh.patch_size",
        ),
        (r#""solver": {"stop": 0}"#, "solver.stop = 0"),
        (
            r#""solver": {"form_factors": "radiance"}"#,
            "solver.form_factors = \"radiance\"",
        ),
        (
            r#""solver": {"quality": "ultra"}"#,
            "solver.quality = \"ultra\"",
        ),
    ] {
        let e = json_err(
            "ranges",
            &format!(r#"{{"objects": [{{"obj": "lit.obj"}}], {extra}}}"#),
        );
        assert!(e.to_string().contains(needle), "{extra}: {e}");
    }
}

#[test]
fn references_to_undefined_materials_are_errors() {
    let e = json_err(
        "undefined_inline",
        r#"{"materials": {"a": {}}, "objects": [{"name": "x", "material": "b", "polygons": [[[0,0,0],[1,0,0],[0,1,0]]]}]}"#,
    );
    assert!(
        e.to_string()
            .contains("material 'b' is not defined (known: a)"),
        "{e}"
    );
    let e = json_err(
        "undefined_override",
        r#"{"objects": [{"obj": "lit.obj", "materials": {"lmap": {"emission": [1,1,1]}}}]}"#,
    );
    assert!(matches!(e, Error::Undefined { .. }), "{e}");
    assert!(e.to_string().contains("lmap"), "{e}");
    let e = json_err(
        "both_kinds",
        r#"{"objects": [{"obj": "lit.obj", "polygons": []}]}"#,
    );
    assert!(e.to_string().contains("either \"obj\""), "{e}");
}

// ---------------------------------------------------------------- never a panic

/// Truncations and byte flips of the shipped scenes: each loads or fails with an error.
#[test]
fn the_loader_never_panics_on_mutated_input() {
    let obj = std::fs::read(scene_path("cornell_box.obj")).unwrap();
    let mtl = std::fs::read(scene_path("cornell_box.mtl")).unwrap();
    let json = std::fs::read(scene_path("lamp_room.json")).unwrap();
    let mut rng = support::Rng(0x5eed);
    let alphabet = b" \n\t/-.0123456789efvnlpsgo#e+\r\x00\xff";
    // RADIOSITY_MUTATION_ROUNDS raises the count for a longer local soak.
    let rounds = std::env::var("RADIOSITY_MUTATION_ROUNDS").map_or(300, |r| r.parse().unwrap());
    for round in 0..rounds {
        let mutate = |bytes: &[u8], rng: &mut support::Rng| -> Vec<u8> {
            let mut b = bytes.to_vec();
            match rng.below(3) {
                0 => b.truncate(rng.below(b.len() + 1)),
                1 => {
                    for _ in 0..1 + rng.below(8) {
                        let i = rng.below(b.len());
                        b[i] = alphabet[rng.below(alphabet.len())];
                    }
                }
                _ => {
                    let i = rng.below(b.len());
                    let j = rng.below(b.len());
                    let chunk = b[i.min(j)..i.max(j)].to_vec();
                    b.splice(i..i, chunk);
                }
            }
            b
        };
        let (o, m, j) = match round % 3 {
            0 => (mutate(&obj, &mut rng), mtl.clone(), json.clone()),
            1 => (obj.clone(), mutate(&mtl, &mut rng), json.clone()),
            _ => (obj.clone(), mtl.clone(), mutate(&json, &mut rng)),
        };
        let dir = write_files(
            "mutated",
            &[
                ("cornell_box.obj", &o),
                ("cornell_box.mtl", &m),
                ("lamp_room.json", &j),
            ],
        );
        let _ = Scene::load(dir.join("cornell_box.obj"));
        let _ = Scene::load(dir.join("lamp_room.json"));
    }
}
