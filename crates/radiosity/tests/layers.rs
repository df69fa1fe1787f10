//! Light groups carried as layers in every output (issue 25), from layers given explicitly:
//! "Lamp A" is a quarter of the solution everywhere, "lamp-a" (whose key clashes, so
//! `LAMP_A_2`) three quarters of it on the first object only, and "rest" three quarters of it
//! elsewhere. Linearity makes each written layer a known fraction of the written total, so
//! every file read back (glb, PLY, EXR, the report, `--onto input`) is checked against those
//! fractions and against Σ layers = total.

mod support;

use std::path::Path;

use glam::{DVec3, Vec3};
use radiosity::Session;
use radiosity::display::{
    Bake, BakeOptions, Boundary, Colours, Exposure, InputMesh, OntoOptions, RenderOptions,
    Solution, SolutionValues, group_keys,
};
use radiosity::scene::{GltfAsset, Scene};

/// The three layers of a solved session's total: names and leaf radiosity.
fn layers_of(session: &Session) -> SolutionValues {
    let solution = session.solution();
    let mesh = session.solver().mesh();
    let total = solution.element_radiosity().to_vec();
    let first: Vec<bool> = mesh
        .leaves()
        .iter()
        .map(|e| mesh.element_object()[e.index()] == 0)
        .collect();
    let part = |f: &dyn Fn(bool) -> f64| -> Vec<DVec3> {
        total.iter().zip(&first).map(|(b, &o)| *b * f(o)).collect()
    };
    let layers = vec![
        ("Lamp A".to_owned(), part(&|_| 0.25)),
        ("lamp-a".to_owned(), part(&|o| if o { 0.75 } else { 0.0 })),
        ("rest".to_owned(), part(&|o| if o { 0.0 } else { 0.75 })),
    ];
    SolutionValues::from_leaf_layers(mesh, total, layers, Boundary::default()).unwrap()
}

/// The Cornell box solved, and its three layers.
fn cornell() -> (Session, SolutionValues) {
    let session = solved(Scene::load(support::scene_path("cornell_box.json")).unwrap());
    let values = layers_of(&session);
    (session, values)
}

/// Each layer's expected fraction of the total on object `object`.
fn fractions(object: usize) -> [f32; 3] {
    if object == 0 {
        [0.25, 0.75, 0.0]
    } else {
        [0.25, 0.0, 0.75]
    }
}

/// `a` within `tolerance` × (|b| + 1e-30) of `b`, per channel.
fn close(a: Vec3, b: Vec3, tolerance: f32) -> bool {
    (a - b).abs().cmple(b.abs() * tolerance + 1e-30).all()
}

/// A solved session of `scene` with few elements.
fn solved(scene: Scene) -> Session {
    let mut session = Session::builder(scene).elements(400).build().unwrap();
    session.solve().unwrap();
    session
}

/// The document's `extras.radiosity`.
fn extras(document: &gltf::Document) -> serde_json::Value {
    let extras = document.as_json().extras.as_ref().unwrap().get();
    serde_json::from_str::<serde_json::Value>(extras).unwrap()["radiosity"].clone()
}

/// Checks a written glb: per primitive of object `object_of(node name)`, each `_RADIANCE_<KEY>`
/// is its fraction of `_RADIANCE`, and the layers sum to it; where `light` says so, the same of
/// `_LIGHT_<KEY>` against COLOR_0 / `exposure` and the primitive's extras. Returns how many
/// primitives carried light.
fn check_glb(path: &Path, object_of: &dyn Fn(&str) -> usize, exposure: f32) -> usize {
    let (document, buffers, _) = gltf::import(path).unwrap();
    let keys = group_keys(&["Lamp A".into(), "lamp-a".into(), "rest".into()]);
    assert_eq!(keys, ["LAMP_A", "LAMP_A_2", "REST"]);
    let extras = extras(&document);
    let groups: Vec<(&str, &str)> = extras["groups"]
        .as_array()
        .unwrap()
        .iter()
        .map(|g| (g["name"].as_str().unwrap(), g["key"].as_str().unwrap()))
        .collect();
    assert_eq!(
        groups,
        [
            ("Lamp A", "LAMP_A"),
            ("lamp-a", "LAMP_A_2"),
            ("rest", "REST")
        ]
    );
    assert!(extras["objects"].as_array().is_some_and(|o| !o.is_empty()));
    let mut with_light = 0;
    for node in document.nodes() {
        let Some(mesh) = node.mesh() else { continue };
        let fraction = fractions(object_of(node.name().unwrap()));
        for primitive in mesh.primitives() {
            let Some(total) = support::vec3_attribute(&primitive, &buffers, "_RADIANCE") else {
                continue;
            };
            let layers: Vec<Vec<Vec3>> = keys
                .iter()
                .map(|k| {
                    support::vec3_attribute(&primitive, &buffers, &format!("_RADIANCE_{k}"))
                        .unwrap()
                })
                .collect();
            for (v, l) in total.iter().enumerate() {
                let sum: Vec3 = layers.iter().map(|layer| layer[v]).sum();
                assert!(close(sum, *l, 1e-6), "{sum} against {l}");
                for (layer, f) in layers.iter().zip(fraction) {
                    assert!(
                        close(layer[v], *l * f, 1e-5),
                        "{} against {l} × {f}",
                        layer[v]
                    );
                }
            }
            let light: Vec<Option<Vec<Vec3>>> = keys
                .iter()
                .map(|k| support::vec3_attribute(&primitive, &buffers, &format!("_LIGHT_{k}")))
                .collect();
            let colour_light = primitive
                .extras()
                .as_ref()
                .is_some_and(|e| e.get().contains(r#""colour":"light""#));
            assert_eq!(light.iter().all(Option::is_some), colour_light);
            if colour_light {
                with_light += 1;
                let colour = support::vec3_attribute(&primitive, &buffers, "COLOR_0").unwrap();
                for (v, c) in colour.iter().enumerate() {
                    let sum: Vec3 = light.iter().map(|l| l.as_ref().unwrap()[v]).sum();
                    assert!(
                        close(sum * exposure, *c, 1e-5),
                        "{sum} × {exposure} against {c}"
                    );
                }
            }
        }
    }
    with_light
}

#[test]
fn element_bakes_carry_each_layer_in_glb_and_ply() {
    let (session, values) = cornell();
    let solution = Solution::from_values(session.scene(), session.solver(), &values).unwrap();
    let bake = solution.bake();
    assert_eq!(bake.groups, ["Lamp A", "lamp-a", "rest"]);
    for (k, object) in bake.objects.iter().enumerate() {
        for (layer, f) in object.layers.iter().zip(fractions(k)) {
            for (l, total) in layer.iter().zip(&object.radiance) {
                assert!(
                    close(*l, *total * f, 1e-5),
                    "object {k}: {l} against {total} × {f}"
                );
            }
        }
    }
    let dir = support::write_files("layers_bakes", &[]);
    let glb = dir.join("bake.glb");
    bake.save(&glb).unwrap();
    let names: Vec<String> = session
        .scene()
        .objects
        .iter()
        .map(|o| o.name.clone())
        .collect();
    let object_of = |name: &str| names.iter().position(|n| n == name).unwrap();
    assert_eq!(check_glb(&glb, &object_of, 1.0), 0);
    for ascii in [false, true] {
        let ply = dir.join(format!("bake-{ascii}.ply"));
        bake.save_with(
            &ply,
            &BakeOptions {
                ascii,
                ..BakeOptions::default()
            },
        )
        .unwrap();
        check_ply(&std::fs::read(&ply).unwrap(), &bake);
    }
    if let Some(report) = support::gltf_validator(&[&glb]) {
        let line = format!("{}: 0 error(s), 0 warning(s)", glb.display());
        assert!(report.contains(&line), "{line} not in\n{report}");
    }
}

/// A PLY file's vertex rows as floats (the colour bytes as their values), its header, and
/// the property names in order.
fn check_ply(bytes: &[u8], bake: &Bake) {
    let end = String::from_utf8_lossy(bytes).find("end_header\n").unwrap() + 11;
    let header = std::str::from_utf8(&bytes[..end]).unwrap();
    let properties: Vec<(&str, &str)> = header
        .lines()
        .skip_while(|l| !l.starts_with("element vertex"))
        .skip(1)
        .take_while(|l| l.starts_with("property"))
        .map(|l| {
            let t: Vec<&str> = l.split(' ').collect();
            (t[1], t[2])
        })
        .collect();
    let names: Vec<&str> = properties.iter().map(|p| p.1).collect();
    assert_eq!(names[9..12], ["radiance_r", "radiance_g", "radiance_b"]);
    assert_eq!(
        names[12..],
        [
            "radiance_lamp_a_r",
            "radiance_lamp_a_g",
            "radiance_lamp_a_b",
            "radiance_lamp_a_2_r",
            "radiance_lamp_a_2_g",
            "radiance_lamp_a_2_b",
            "radiance_rest_r",
            "radiance_rest_g",
            "radiance_rest_b"
        ]
    );
    let layers = header
        .lines()
        .find_map(|l| l.strip_prefix("comment radiosity layers "))
        .unwrap();
    let layers: serde_json::Value = serde_json::from_str(layers).unwrap();
    assert_eq!(layers["groups"][1]["key"], "LAMP_A_2");
    assert_eq!(
        layers["objects"].as_array().unwrap().len(),
        bake.summaries.len()
    );
    let exposure: f32 = header
        .lines()
        .find_map(|l| l.strip_prefix("comment radiosity exposure_scale "))
        .unwrap()
        .parse()
        .unwrap();
    assert_eq!(exposure, bake.auto_exposure());
    let rows: Vec<Vec<f32>> = if header.contains("format ascii") {
        std::str::from_utf8(&bytes[end..])
            .unwrap()
            .lines()
            .take(bake.n_vertices())
            .map(|l| l.split(' ').map(|x| x.parse().unwrap()).collect())
            .collect()
    } else {
        let mut at = end;
        (0..bake.n_vertices())
            .map(|_| {
                properties
                    .iter()
                    .map(|(ty, _)| {
                        if *ty == "uchar" {
                            at += 1;
                            f32::from(bytes[at - 1])
                        } else {
                            at += 4;
                            f32::from_le_bytes(bytes[at - 4..at].try_into().unwrap())
                        }
                    })
                    .collect()
            })
            .collect()
    };
    let mut row = rows.iter();
    for object in &bake.objects {
        for v in 0..object.positions.len() {
            let r = row.next().unwrap();
            assert_eq!(r.len(), 21);
            assert_eq!(Vec3::new(r[9], r[10], r[11]), object.radiance[v]);
            for (g, layer) in object.layers.iter().enumerate() {
                let at = 12 + 3 * g;
                assert_eq!(Vec3::new(r[at], r[at + 1], r[at + 2]), layer[v]);
            }
        }
    }
}

#[test]
fn the_report_gives_each_group_its_means() {
    let (session, values) = cornell();
    let solution = Solution::from_values(session.scene(), session.solver(), &values).unwrap();
    let report = solution.report();
    let json = report.to_json();
    for (k, object) in report.objects.iter().enumerate() {
        let groups = &json["objects"][k]["groups"];
        let mut sum = DVec3::ZERO;
        for (name, f) in ["Lamp A", "lamp-a", "rest"].iter().zip(fractions(k)) {
            let radiance = DVec3::from_slice(
                &groups[name]["radiance"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|x| x.as_f64().unwrap())
                    .collect::<Vec<_>>(),
            );
            let expected = object.radiance * f64::from(f);
            assert!(
                (radiance - expected).abs().max_element()
                    <= 1e-12 * (1.0 + object.radiance.max_element())
            );
            sum += radiance;
        }
        assert!(
            (sum - object.radiance).abs().max_element() <= 1e-9 * object.radiance.max_element()
        );
    }
}

#[test]
fn exr_renders_carry_each_layer_beside_the_total() {
    let (session, values) = cornell();
    let solution = Solution::from_values(session.scene(), session.solver(), &values).unwrap();
    let mut camera = session.scene().camera;
    camera.width = 48;
    camera.height = 40;
    let image = solution.render(&RenderOptions::new(camera)).unwrap();
    let path = support::write_files("layers_exr", &[]).join("render.exr");
    image.save(&path).unwrap();
    let read = exr::prelude::read_all_flat_layers_from_file(&path).unwrap();
    let layer = &read.layer_data[0];
    let channel = |name: &str| -> Vec<f32> {
        let c = layer
            .channel_data
            .list
            .iter()
            .find(|c| c.name == *name)
            .unwrap_or_else(|| panic!("no channel {name}"));
        c.sample_data.values_as_f32().collect()
    };
    let mut lit = 0;
    for c in ["R", "G", "B"] {
        let total = channel(c);
        let a = channel(&format!("Lamp A.{c}"));
        let b = channel(&format!("lamp-a.{c}"));
        let r = channel(&format!("rest.{c}"));
        assert_eq!(total.len(), 48 * 40);
        for p in 0..total.len() {
            let sum = a[p] + b[p] + r[p];
            assert!(
                (sum - total[p]).abs() <= 1e-6 * total[p].abs() + 1e-30,
                "{sum} against {}",
                total[p]
            );
            assert!((a[p] - 0.25 * total[p]).abs() <= 1e-6 * total[p].abs() + 1e-30);
            lit += usize::from(b[p] > 0.0);
        }
    }
    assert!(lit > 0, "the first object is in view");
}

#[test]
fn onto_input_bakes_carry_each_layer() {
    // An OBJ scene onto its own polygons, COLOR_0 holding light on every material.
    let scene =
        Scene::load(support::repo().join("tests/data/textured_box/textured_box.json")).unwrap();
    let input = InputMesh::from_scene(&scene);
    let session = solved(scene);
    let values = layers_of(&session);
    let solution = Solution::from_values(session.scene(), session.solver(), &values).unwrap();
    let exposure = Exposure::Ev(-12.0);
    let options = OntoOptions {
        exposure,
        colours: Colours::Light,
    };
    let dir = support::write_files("layers_onto", &[]);
    let mesh_out = dir.join("mesh.glb");
    solution
        .bake_onto_mesh(&input, &options)
        .unwrap()
        .save(&mesh_out)
        .unwrap();
    let names: Vec<String> = input.objects.iter().map(|o| o.name.clone()).collect();
    let object_of = |name: &str| names.iter().position(|n| n == name).unwrap();
    assert!(check_glb(&mesh_out, &object_of, (-12.0f32).exp2()) > 0);
    // A glTF document onto itself, COLOR_0 holding radiance.
    let input = support::repo().join("tests/data/gltf/cornell_box_triangles.glb");
    let scene = Scene::load(&input).unwrap();
    let asset = GltfAsset::read(&input).unwrap();
    let names: Vec<String> = scene.objects.iter().map(|o| o.name.clone()).collect();
    let session = solved(scene);
    let values = layers_of(&session);
    let solution = Solution::from_values(session.scene(), session.solver(), &values).unwrap();
    let gltf_out = dir.join("gltf.glb");
    solution
        .bake_onto_gltf(&asset, &OntoOptions::default())
        .unwrap()
        .save(&gltf_out)
        .unwrap();
    let (document, _, _) = gltf::import(&gltf_out).unwrap();
    let node_object: Vec<(String, usize)> = asset
        .instances
        .iter()
        .map(|i| {
            let node = document.nodes().nth(i.node).unwrap();
            (
                node.name().unwrap_or_default().to_owned(),
                names.iter().position(|n| *n == i.object).unwrap(),
            )
        })
        .collect();
    let object_of = |name: &str| node_object.iter().find(|(n, _)| n == name).unwrap().1;
    assert_eq!(check_glb(&gltf_out, &object_of, 1.0), 0);
    let files = [mesh_out.as_path(), gltf_out.as_path()];
    if let Some(report) = support::gltf_validator(&files) {
        for file in files {
            let line = format!("{}: 0 error(s), 0 warning(s)", file.display());
            assert!(report.contains(&line), "{line} not in\n{report}");
        }
    }
}

/// The Cornell box lit by its ceiling lamp and two point lights, through a JSON scene: three
/// groups (the lights by name, the lamp's material as "emissive"), whose layers the solver
/// carries into every output, summing to the total.
#[test]
fn a_scene_of_two_lights_bakes_and_renders_its_groups_through_a_session() {
    let obj = support::scene_path("cornell_box.obj");
    let json = serde_json::json!({
        "objects": [{"obj": obj}],
        "lights": [
            {"type": "point", "name": "left lamp", "position": [150, 400, 250], "intensity": [3e4, 2e4, 1e4]},
            {"type": "point", "name": "right lamp", "position": [420, 300, 300], "intensity": [1e4, 2e4, 4e4]}
        ],
        "camera": {"position": [278, 273, -800], "target": [278, 273, 0], "fov_y_deg": 39.3,
                   "width": 40, "height": 40},
    });
    let dir = support::write_files(
        "layers_session",
        &[("two_lights.json", json.to_string().as_bytes())],
    );
    let mut session = Session::builder(Scene::load(dir.join("two_lights.json")).unwrap())
        .elements(600)
        .build()
        .unwrap();
    session.solve().unwrap();
    let names = ["left lamp", "right lamp", "emissive"];
    assert_eq!(session.solver().group_names(), names);
    let bake = session.bake();
    assert_eq!(bake.groups, names);
    let mut lit = [false; 3];
    for object in &bake.objects {
        assert_eq!(object.layers.len(), 3);
        for (v, total) in object.radiance.iter().enumerate() {
            let sum: Vec3 = object.layers.iter().map(|l| l[v]).sum();
            assert!(close(sum, *total, 1e-6), "{sum} against {total}");
            for (g, layer) in object.layers.iter().enumerate() {
                assert!(
                    layer[v].min_element() >= 0.0,
                    "a negative layer {}",
                    layer[v]
                );
                lit[g] |= layer[v].max_element() > 0.0;
            }
        }
    }
    assert_eq!(lit, [true; 3], "every group lights something");
    let report = session.report().to_json();
    assert_eq!(report["solver"]["groups"].as_array().unwrap().len(), 3);
    assert_eq!(report["solver"]["groups"][1]["name"], "right lamp");
    for object in report["objects"].as_array().unwrap() {
        let total = object["radiosity"].as_array().unwrap();
        for c in 0..3 {
            let sum: f64 = names
                .iter()
                .map(|n| object["groups"][n]["radiosity"][c].as_f64().unwrap())
                .sum();
            let total = total[c].as_f64().unwrap();
            assert!(
                (sum - total).abs() <= 1e-9 * total.abs(),
                "{sum} against {total}"
            );
        }
    }
    let glb = dir.join("bake.glb");
    session.save_bake(&glb, &BakeOptions::default()).unwrap();
    let (document, _, _) = gltf::import(&glb).unwrap();
    assert_eq!(extras(&document)["groups"][0]["key"], "LEFT_LAMP");
    let image = session
        .render(&RenderOptions::new(session.scene().camera))
        .unwrap();
    assert_eq!(image.layers().len(), 3);
    for (p, total) in image.pixels().iter().enumerate() {
        let sum: Vec3 = image.layers().iter().map(|(_, l)| l[p]).sum();
        assert!(close(sum, *total, 1e-5), "{sum} against {total}");
    }
}
