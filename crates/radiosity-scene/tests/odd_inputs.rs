//! The odd-input corpus (tests/data/odd/): what exporters and users really write. Each file
//! has its expected outcome — a load, a load with a specific warning, or a specific error —
//! and none panics.

use std::path::{Path, PathBuf};

use glam::Vec3;
use radiosity_scene::{Error, Scene, Warning};

fn odd(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../tests/data/odd")
        .join(name)
}

fn load(name: &str) -> Scene {
    Scene::load(odd(name)).unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn error(name: &str) -> Error {
    match Scene::load(odd(name)) {
        Ok(_) => panic!("{name} should not load"),
        Err(e) => e,
    }
}

fn vertices(s: &Scene) -> Vec<Vec<Vec3>> {
    s.polygons().map(|p| p.vertices.clone()).collect()
}

#[test]
fn encodings_and_whitespace_load_like_the_plain_file() {
    let plain = vertices(&load("negative_indices.obj"));
    for name in ["bom.obj", "crlf.obj", "crlf_mtl.obj", "tabs_trailing.obj"] {
        let s = load(name);
        assert_eq!(vertices(&s), plain, "{name}");
        assert_eq!(s.objects[0].name, "square", "{name}");
        assert!(s.warnings.is_empty(), "{name}: {:?}", s.warnings);
        assert_eq!(
            s.material(s.objects[0].polygons[0].material).emission,
            Vec3::ONE,
            "{name}"
        );
    }
}

#[test]
fn polygons_of_every_shape() {
    let s = load("ngon.obj");
    assert_eq!(s.n_polygons(), 1);
    assert_eq!(s.objects[0].polygons[0].vertices.len(), 6);
    // A regular hexagon of circumradius 1 has area 3√3/2.
    assert!((s.total_area() - 1.5 * 3f64.sqrt()).abs() < 1e-5);
    let s = load("concave.obj");
    assert_eq!(
        s.n_polygons(),
        4,
        "an L of six corners becomes four triangles"
    );
    assert!((s.total_area() - 3.0).abs() < 1e-5);
    let s = load("positions_only.obj");
    assert_eq!(s.n_polygons(), 2);
    assert_eq!(s.objects[0].name, "positions_only_1");
}

#[test]
fn w_coordinates_divide_positions() {
    let s = load("w_coords.obj");
    assert!(
        (s.total_area() - 1.0).abs() < 1e-6,
        "2 × 2 divided by w = 2"
    );
}

#[test]
fn lines_and_points_are_ignored_with_one_warning() {
    let s = load("lines_points.obj");
    assert_eq!(s.n_polygons(), 1);
    assert!(
        matches!(
            &s.warnings[..],
            [Warning::IgnoredLinesAndPoints { count: 4, .. }]
        ),
        "{:?}",
        s.warnings
    );
}

#[test]
fn smoothing_groups_are_recorded() {
    let s = load("smoothing.obj");
    let groups: Vec<u32> = s.polygons().map(|p| p.smoothing_group).collect();
    assert_eq!(groups, [1, 1, 0]);
}

#[test]
fn several_material_libraries_and_names_with_spaces() {
    let s = load("multi_mtllib.obj");
    let blue = s.material(s.objects[1].polygons[0].material);
    assert_eq!(
        (blue.name.as_str(), blue.reflectance),
        ("blue", Vec3::new(0.1, 0.2, 0.7))
    );
    let s = load("spaces in names.obj");
    assert_eq!(s.objects[0].name, "my square object");
    let m = s.material(s.objects[0].polygons[0].material);
    assert_eq!(
        (m.name.as_str(), m.emission),
        ("my glowing material", Vec3::splat(2.0))
    );
}

#[test]
fn missing_libraries_and_materials_warn_once_each() {
    let s = load("missing_mtl.obj");
    assert_eq!(s.warnings.len(), 2, "{:?}", s.warnings);
    assert!(
        matches!(&s.warnings[0], Warning::MissingMtl { path, .. } if path.ends_with("nowhere.mtl"))
    );
    assert!(
        matches!(&s.warnings[1], Warning::MissingMaterial { name, n_faces: 1, .. } if name == "unknown")
    );
    let s = load("missing_material.obj");
    assert!(
        matches!(&s.warnings[..], [Warning::MissingMaterial { name, n_faces: 2, .. }] if name == "ghost")
    );
    assert_eq!(
        s.material(s.objects[1].polygons[0].material).reflectance,
        Vec3::splat(0.5)
    );
}

#[test]
fn unreferenced_vertices_even_broken_ones_are_ignored() {
    let s = load("unreferenced.obj");
    assert_eq!(s.n_polygons(), 1);
    assert!((s.total_area() - 1.0).abs() < 1e-6);
    assert!(s.warnings.is_empty());
}

#[test]
fn exact_duplicate_faces_are_dropped_but_back_to_back_faces_are_kept() {
    let s = load("duplicate_faces.obj");
    // The square, its rotated repeat (dropped), and its reverse (a back face, kept).
    assert_eq!(s.n_polygons(), 2);
    assert!(
        matches!(&s.warnings[..], [Warning::DuplicateFaces { n_faces: 2, first }] if first.line == Some(9)),
        "{:?}",
        s.warnings
    );
    let normals: Vec<f32> = s.polygons().map(|p| p.normal().z).collect();
    assert_eq!(normals, [1.0, -1.0]);
}

#[test]
fn faces_wound_away_from_the_light_load_as_written() {
    let s = load("wound_away.obj");
    let z: Vec<f32> = s.objects.iter().map(|o| o.polygons[0].normal().z).collect();
    // The lamp faces +z; the plane behind it faces it but sees only its back, the plane in
    // front of it turns its back to it: both receive nothing from it, as written.
    assert_eq!(z, [1.0, 1.0, 1.0]);
}

#[test]
fn an_mtllib_outside_the_scene_folder_warns_and_loads() {
    let s = load("sub/outside_mtllib.obj");
    assert!(
        matches!(&s.warnings[..], [Warning::MtlOutsideSceneFolder { .. }]),
        "{:?}",
        s.warnings
    );
    assert_eq!(
        s.material(s.objects[0].polygons[0].material).emission,
        Vec3::ONE
    );
}

#[test]
fn a_one_number_colour_is_grey_and_a_two_number_colour_is_an_error() {
    let s = load("short_colour.obj");
    assert_eq!(
        s.material(s.objects[0].polygons[0].material).reflectance,
        Vec3::splat(0.5)
    );
    let e = error("bad_colour.obj");
    assert!(
        matches!(&e, Error::Syntax { at, .. } if at.line == Some(2) && at.file.ends_with("bad_colour.mtl")),
        "{e}"
    );
}

#[test]
fn published_mtl_statements_and_comments_read_as_their_tools_mean_them() {
    // Trailing comments on OBJ and MTL lines, `Ka`, `Ni`, `d -halo`, `Tr`, `illum`, and a
    // texture map's options before a file name with a space and a `#` in it.
    let s = load("trailing_comments.obj");
    // The map's file does not exist: one warning naming it, and the factor alone.
    assert!(
        matches!(&s.warnings[..], [Warning::MissingTextures { files, first }]
            if files.len() == 1 && files[0].0.ends_with("red tiles#2.png")
                && first.file.ends_with("trailing_comments.mtl")),
        "{:?}",
        s.warnings
    );
    assert_eq!(s.objects[0].name, "square");
    assert_eq!(s.n_polygons(), 2);
    assert!((s.total_area() - 2.0).abs() < 1e-6);
    let m = s.material(s.objects[0].polygons[0].material);
    assert_eq!(m.name, "red");
    let light = s.material(s.objects[1].polygons[0].material);
    assert_eq!(
        (light.name.as_str(), light.emission),
        ("light", Vec3::new(17.0, 12.0, 4.0))
    );
    assert_eq!(m.reflectance, Vec3::new(0.63, 0.065, 0.05));
    assert!(m.specular.is_none());
    assert!(m.reflectance_texture.is_none());

    // An exporter's absolute path to an MTL that sits beside the OBJ: read, with a warning.
    let s = load("elsewhere.obj");
    assert!(
        matches!(&s.warnings[..], [Warning::MtlFoundBeside { named, path, at }]
            if named.starts_with("C:\\Users") && path.ends_with("lit.mtl") && at.line == Some(2)),
        "{:?}",
        s.warnings
    );
    assert_eq!(
        s.material(s.objects[0].polygons[0].material).emission,
        Vec3::ONE
    );

    // Several libraries on one `mtllib` line, as the format allows.
    let s = load("one_line_mtllibs.obj");
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    let blue = s.material(s.objects[1].polygons[0].material);
    assert_eq!(blue.reflectance, Vec3::new(0.1, 0.2, 0.7));

    // What cannot mean anything is still refused, with its file and line.
    let e = error("bad_illum.obj");
    assert!(
        matches!(&e, Error::Syntax { at, message } if at.line == Some(3)
            && at.file.ends_with("bad_illum.mtl") && message.contains("illum")),
        "{e}"
    );
    let e = error("bad_map.obj");
    assert!(
        matches!(&e, Error::Syntax { at, message } if at.line == Some(3)
            && at.file.ends_with("bad_map.mtl") && message.contains("no file name")),
        "{e}"
    );
}

#[test]
fn broken_numbers_and_indices_are_errors_with_lines() {
    let e = error("nan.obj");
    assert!(
        matches!(&e, Error::NonFiniteCoordinate { object, at, .. } if object == "broken" && at.line == Some(13)),
        "{e}"
    );
    let e = error("overflow.obj");
    assert!(
        matches!(&e, Error::NonFiniteCoordinate { object, .. } if object == "huge"),
        "{e}"
    );
    let e = error("bad_number.obj");
    assert!(
        matches!(&e, Error::Syntax { at, .. } if at.line == Some(9)),
        "{e}"
    );
    assert!(e.to_string().contains("'1.0.0' is not a number"), "{e}");
    let e = error("out_of_range.obj");
    assert!(
        matches!(
            &e,
            Error::IndexOutOfRange {
                index: 17,
                count: 4,
                ..
            }
        ),
        "{e}"
    );
}

#[test]
fn empty_binary_and_misnamed_inputs_are_errors() {
    assert!(matches!(error("empty.obj"), Error::EmptyScene { .. }));
    assert!(matches!(
        error("comments_only.obj"),
        Error::EmptyScene { .. }
    ));
    assert!(matches!(error("binary.obj"), Error::NotText { .. }));
    assert!(matches!(error("latin1.obj"), Error::NotText { .. }));
    assert!(matches!(error("folder.obj"), Error::NotAFile { .. }));
    assert!(matches!(error("no_such_file.obj"), Error::Io { .. }));
}

#[test]
fn one_scene_at_three_scales_loads_with_scaled_areas() {
    let unit = load("scale_unit.json").total_area();
    for (name, scale) in [("scale_tiny.json", 1e-6), ("scale_huge.json", 1e6)] {
        let area = load(name).total_area();
        assert!(
            (area / (unit * scale * scale) - 1.0).abs() < 1e-5,
            "{name}: {area}"
        );
    }
}

#[test]
fn every_file_in_the_corpus_has_an_outcome_here() {
    // A new file in the corpus must get a test above: list them all.
    let covered = [
        "bad_colour.mtl",
        "bad_colour.obj",
        "bad_illum.mtl",
        "bad_illum.obj",
        "bad_map.mtl",
        "bad_map.obj",
        "bad_number.obj",
        "binary.obj",
        "bom.obj",
        "comments_only.obj",
        "concave.obj",
        "crlf.mtl",
        "crlf.obj",
        "crlf_mtl.obj",
        "duplicate_faces.obj",
        "elsewhere.obj",
        "empty.obj",
        "folder.obj",
        "kd_one.mtl",
        "kd_one.obj",
        "latin1.obj",
        "lines_points.obj",
        "lit.mtl",
        "missing_material.obj",
        "missing_mtl.obj",
        "multi_mtllib.obj",
        "nan.obj",
        "negative_indices.obj",
        "ngon.obj",
        "one_line_mtllibs.obj",
        "out_of_range.obj",
        "outside.mtl",
        "overflow.obj",
        "positions_only.obj",
        "second.mtl",
        "short_colour.mtl",
        "short_colour.obj",
        "smoothing.obj",
        "spaces in names.obj",
        "spaces.mtl",
        "sub",
        "tabs_trailing.obj",
        "trailing_comments.mtl",
        "trailing_comments.obj",
        "unreferenced.obj",
        "w_coords.obj",
        "wound_away.obj",
        "scale_tiny.json",
        "scale_huge.json",
        "scale_unit.json",
    ];
    let mut found: Vec<String> = std::fs::read_dir(odd(""))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    found.sort();
    for f in &found {
        assert!(covered.contains(&f.as_str()), "{f} has no test");
    }
}

#[test]
fn a_kd_of_one_reads_just_below_one_with_one_warning() {
    let s = load("kd_one.obj");
    let by_name = |n: &str| s.materials.iter().find(|m| m.name == n).unwrap();
    let below = radiosity_scene::MAX_REFLECTANCE;
    assert!(below < 1.0);
    assert_eq!(by_name("white").reflectance, Vec3::splat(below));
    assert_eq!(by_name("half").reflectance, Vec3::new(0.5, below, 0.25));
    assert_eq!(by_name("lamp").reflectance, Vec3::splat(0.5));
    let warned: Vec<&Vec<String>> = s
        .warnings
        .iter()
        .filter_map(|w| match w {
            Warning::MtlReflectanceOfOne { materials, first } => {
                assert!(first.file.ends_with("kd_one.mtl"));
                assert_eq!(first.line, Some(2));
                Some(materials)
            }
            _ => None,
        })
        .collect();
    assert_eq!(warned, [&vec!["white".to_owned(), "half".to_owned()]]);
    // Kd 1.000000 under a missing map_Kd: the texture's own warning too, and the factor alone.
    assert!(by_name("white").reflectance_texture.is_none());
    assert!(
        s.warnings
            .iter()
            .any(|w| matches!(w, Warning::MissingTextures { .. }))
    );
}
