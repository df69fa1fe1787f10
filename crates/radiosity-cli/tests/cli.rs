//! End-to-end tests of the `radiosity` binary: every command, its help, and its error paths.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn radiosity(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_radiosity"))
        .args(args)
        .current_dir(repo())
        .output()
        .expect("the binary runs")
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn info_describes_every_shipped_scene() {
    for (scene, needles) in [
        (
            "scenes/cornell_box.json",
            &[
                "8 object(s), 17 polygon(s)",
                "tall_block",
                "emission (17.0000, 12.0000, 4.0000)",
                "warnings   0",
            ][..],
        ),
        ("scenes/cornell_box.obj", &["8 object(s)", "light"][..]),
        (
            "scenes/furnace.json",
            &["1 object(s), 6 polygon(s)", "total area 6.000000e0"][..],
        ),
        (
            "scenes/lamp_room.json",
            &[
                "lamp",
                "point at (2.0000, 1.6000, 2.5000)",
                "reading_spot",
                "spot at",
            ][..],
        ),
    ] {
        let o = radiosity(&["info", scene]);
        assert!(o.status.success(), "{scene}: {}", stderr(&o));
        let out = stdout(&o);
        for n in needles {
            assert!(out.contains(n), "{scene}: missing {n:?} in\n{out}");
        }
    }
}

#[test]
fn a_gltf_scene_is_described_and_baked_to_gltf() {
    let scene = "tests/data/gltf/cornell_box_triangles.glb";
    let o = radiosity(&["info", scene]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    for n in [
        "8 object(s), 32 polygon(s)",
        "tall_block",
        "emission (17.0000, 12.0000, 4.0000)",
        "warnings   0",
    ] {
        assert!(out.contains(n), "missing {n:?} in\n{out}");
    }
    let glb = out_dir("gltf_bake").join("cornell.glb");
    let o = radiosity(&["bake", scene, "-o", s(&glb), "--elements", "300", "--quiet"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (doc, _, _) = gltf::import(&glb).unwrap();
    let names: Vec<&str> = doc.meshes().filter_map(|m| m.name()).collect();
    assert!(names.contains(&"tall_block"), "{names:?}");
    // Onto the input: the file's own 8 nodes, 32 triangles, and the report says how the
    // meshes hold the light.
    let onto_dir = out_dir("gltf_onto");
    let (onto, report) = (onto_dir.join("onto.glb"), onto_dir.join("onto.json"));
    let o = radiosity(&[
        "bake",
        scene,
        "-o",
        s(&onto),
        "--onto",
        "input",
        "--elements",
        "300",
        "--report",
        s(&report),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("onto input: 8 objects"),
        "{}",
        stderr(&o)
    );
    let (doc, _, _) = gltf::import(&onto).unwrap();
    assert_eq!(doc.nodes().count(), 8);
    let triangles: usize = doc
        .meshes()
        .flat_map(|m| m.primitives())
        .map(|p| p.indices().unwrap().count() / 3)
        .sum();
    assert_eq!(triangles, 32);
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    assert_eq!(report["onto_input"]["objects"].as_array().unwrap().len(), 8);
    // A lightmap: the atlas beside the .glb, as EXR and on request PNG.
    let lit_dir = out_dir("gltf_lightmap");
    let lit = lit_dir.join("lit.glb");
    let o = radiosity(&[
        "bake",
        scene,
        "-o",
        s(&lit),
        "--lightmap",
        "256",
        "--lightmap-png",
        "--elements",
        "300",
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    for name in ["lit_lightmap.exr", "lit_lightmap.png"] {
        let atlas = image::open(lit_dir.join(name)).unwrap();
        assert_eq!((atlas.width(), atlas.height()), (256, 256), "{name}");
    }
    // One atlas per object at a density: the Cornell box's eight objects, eight atlases.
    let per = lit_dir.join("per.glb");
    let o = radiosity(&[
        "bake",
        scene,
        "-o",
        s(&per),
        "--lightmap-texel",
        "0.1",
        "--elements",
        "300",
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    for name in ["per_lightmap_floor.exr", "per_lightmap_tall_block.exr"] {
        assert!(lit_dir.join(name).exists(), "{name}");
    }
    let (per_doc, _, per_images) = gltf::import(&per).unwrap();
    assert_eq!((per_doc.nodes().count(), per_images.len()), (8, 8));
    let (doc, _, _) = gltf::import(&lit).unwrap();
    assert!(
        doc.meshes()
            .flat_map(|m| m.primitives())
            .all(|p| p.get(&gltf::Semantic::TexCoords(1)).is_some())
    );
}

#[test]
fn bad_input_exits_2_with_the_file_named() {
    let o = radiosity(&["info", "scenes/does_not_exist.json"]);
    assert_eq!(o.status.code(), Some(2));
    let err = stderr(&o);
    assert!(
        err.starts_with("error: cannot read scenes/does_not_exist.json"),
        "{err}"
    );
    let o = radiosity(&["info", "scenes"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("is a directory"), "{}", stderr(&o));
    let o = radiosity(&["info", "Cargo.toml"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("unknown scene format"));
}

#[test]
fn usage_errors_exit_2() {
    assert_eq!(radiosity(&[]).status.code(), Some(2));
    assert_eq!(radiosity(&["frobnicate"]).status.code(), Some(2));
    assert_eq!(radiosity(&["info"]).status.code(), Some(2));
}

#[test]
fn help_and_version_work_for_every_command() {
    let o = radiosity(&["--version"]);
    assert!(o.status.success());
    assert!(stdout(&o).starts_with(&format!("radiosity {}", env!("CARGO_PKG_VERSION"))));
    for args in [
        &["--help"][..],
        &["info", "--help"],
        &["schema", "--help"],
        &["help", "info"],
    ] {
        let o = radiosity(args);
        assert!(o.status.success(), "{args:?}");
        assert!(stdout(&o).contains("Usage: radiosity"), "{args:?}");
    }
}

#[test]
fn schema_prints_the_json_schema() {
    let o = radiosity(&["schema"]);
    assert!(o.status.success());
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("valid JSON");
    assert_eq!(v["title"], "radiosity scene");
    assert_eq!(v["$schema"], "https://json-schema.org/draft/2020-12/schema");
}

/// A fresh folder for one test's outputs, under the target directory.
fn out_dir(test: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(test);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Files in `dir` whose names mark them as temporaries of an atomic write.
fn temporaries(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".tmp"))
        .collect()
}

/// The furnace, quickly: analytic form factors on a coarse mesh, converged far.
const FURNACE: &[&str] = &[
    "scenes/furnace.json",
    "--form-factors",
    "analytic",
    "--elements",
    "96",
    "--stop",
    "1e-6",
];

fn with<'a>(base: &[&'a str], more: &[&'a str]) -> Vec<&'a str> {
    base.iter().chain(more).copied().collect()
}

#[test]
fn bake_writes_every_format_with_the_furnace_radiance_and_a_report() {
    let dir = out_dir("bake_formats");
    let glb = dir.join("furnace.glb");
    let report = dir.join("furnace.json");
    let mut args = vec!["bake"];
    args.extend(with(
        FURNACE,
        &["-o", s(&glb), "--report", s(&report), "--quiet"],
    ));
    let o = radiosity(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    // glTF: _RADIANCE is L = Le / (1 − ρ) = 2 at every vertex; COLOR_0 the exposed colour.
    let (doc, buffers, _) = gltf::import(&glb).unwrap();
    let mesh = doc.meshes().next().unwrap();
    assert_eq!(mesh.name(), Some("box"));
    let prim = mesh.primitives().next().unwrap();
    let radiance = prim
        .attributes()
        .find(|(s, _)| matches!(s, gltf::Semantic::Extras(n) if n == "RADIANCE"))
        .expect("_RADIANCE attribute")
        .1;
    let view = radiance.view().unwrap();
    let bytes = &buffers[view.buffer().index()][view.offset()..view.offset() + view.length()];
    assert_eq!(bytes.len(), radiance.count() * 12);
    for c in bytes.chunks(4) {
        let v = f32::from_le_bytes(c.try_into().unwrap());
        assert!((v / 2.0 - 1.0).abs() < 2e-3, "{v}");
    }
    let reader = prim.reader(|b| Some(&buffers[b.index()]));
    match reader.read_colors(0).unwrap() {
        gltf::mesh::util::ReadColors::RgbF32(it) => {
            // Every surface emits: auto exposure scales by 1, so colours clip at 1.
            for c in it {
                assert_eq!(c, [1.0, 1.0, 1.0]);
            }
        }
        _ => panic!("COLOR_0 is float RGB"),
    }
    // The report: per-object means and balanced power books.
    let r: serde_json::Value = serde_json::from_slice(&std::fs::read(&report).unwrap()).unwrap();
    let box_ = &r["objects"][0];
    assert_eq!(box_["name"], "box");
    assert_eq!(box_["material"], "grey");
    assert!((box_["area"].as_f64().unwrap() - 6.0).abs() < 1e-5);
    assert_eq!(box_["n_elements"], 96);
    for c in 0..3 {
        let l = box_["radiance"][c].as_f64().unwrap();
        let b = box_["radiosity"][c].as_f64().unwrap();
        assert!((l / 2.0 - 1.0).abs() < 1e-3, "{l}");
        assert!((b / l - std::f64::consts::PI).abs() < 1e-9);
    }
    let solver = &r["solver"];
    assert_eq!(solver["form_factors"], "analytic");
    assert_eq!(solver["n_elements"], 96);
    for key in ["shots", "n_patches", "rays", "seconds", "unshot_fraction"] {
        assert!(solver[key].is_number(), "{key}");
    }
    assert!(solver["unshot_fraction"].as_f64().unwrap() < 1e-6);
    for c in 0..3 {
        let emitted = solver["emitted_power"][c].as_f64().unwrap();
        let absorbed = solver["absorbed_power"][c].as_f64().unwrap();
        let escaped = solver["escaped_power"][c].as_f64().unwrap();
        // π·Le·A = 6π W emitted; a closed box absorbs nearly all of it.
        assert!((emitted / (6.0 * std::f64::consts::PI) - 1.0).abs() < 1e-5);
        assert!(((absorbed + escaped) / emitted - 1.0).abs() < 1e-5);
    }
    // PLY (binary and ASCII) and OBJ from the same command.
    for (name, extra) in [
        ("furnace.ply", &[][..]),
        ("furnace-ascii.ply", &["--ascii"][..]),
        ("furnace.obj", &[][..]),
    ] {
        let out = dir.join(name);
        let mut args = vec!["bake"];
        args.extend(with(FURNACE, &["-o", s(&out), "--quiet"]));
        args.extend(extra);
        let o = radiosity(&args);
        assert!(o.status.success(), "{name}: {}", stderr(&o));
        let bytes = std::fs::read(&out).unwrap();
        let text = String::from_utf8_lossy(&bytes);
        if name.ends_with(".ply") {
            assert!(text.starts_with("ply\nformat "), "{name}");
            assert_eq!(text.contains("format ascii"), !extra.is_empty(), "{name}");
        } else {
            // v x y z r g b, colours clipped at 1.
            let v: Vec<&str> = text.lines().filter(|l| l.starts_with("v ")).collect();
            assert!(!v.is_empty());
            assert!(v.iter().all(|l| l.ends_with(" 1 1 1")), "{}", v[0]);
            assert!(dir.join("furnace.mtl").exists());
        }
    }
    assert!(temporaries(&dir).is_empty());
}

#[test]
fn bake_exposure_scales_the_colours() {
    let dir = out_dir("bake_exposure");
    let out = dir.join("furnace.obj");
    let mut args = vec!["bake"];
    args.extend(with(
        FURNACE,
        &["-o", s(&out), "--quiet", "--exposure", "-2"],
    ));
    let o = radiosity(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    // L = 2, times 2^−2: 0.5.
    let text = std::fs::read_to_string(&out).unwrap();
    for l in text.lines().filter(|l| l.starts_with("v ")) {
        let c: Vec<f32> = l.split(' ').skip(4).map(|x| x.parse().unwrap()).collect();
        assert!(c.iter().all(|c| (c - 0.5).abs() < 1e-3), "{l}");
    }
}

#[test]
fn render_writes_exr_radiance_and_png_in_every_shading_mode() {
    let dir = out_dir("render_modes");
    let exr = dir.join("furnace.exr");
    let mut args = vec!["render"];
    args.extend(with(
        FURNACE,
        &["-o", s(&exr), "--width", "24", "--height", "16", "--quiet"],
    ));
    let o = radiosity(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let img = image::open(&exr).unwrap().into_rgb32f();
    assert_eq!(img.dimensions(), (24, 16));
    for p in img.pixels() {
        assert!(
            p.0.iter().all(|c| (c / 2.0 - 1.0).abs() < 2e-3),
            "{:?}",
            p.0
        );
    }
    for shading in ["constant", "flat", "gouraud", "wireframe"] {
        let png = dir.join(format!("{shading}.png"));
        let mut args = vec!["render"];
        args.extend(with(
            FURNACE,
            &[
                "-o",
                s(&png),
                "--width",
                "32",
                "--height",
                "32",
                "--shading",
                shading,
                "--tonemap",
                "reinhard",
                "--supersampling",
                "2",
                "--quiet",
                "--camera-position",
                "0.5,0.5,0.9",
                "--camera-target",
                "0.5,0.4,0",
                "--camera-up",
                "0,1,0",
                "--fov-y",
                "70",
                "--specular",
            ],
        ));
        let o = radiosity(&args);
        assert!(o.status.success(), "{shading}: {}", stderr(&o));
        let img = image::open(&png).unwrap().into_rgb8();
        assert_eq!(img.dimensions(), (32, 32));
        let lit = img.pixels().filter(|p| p.0[0] > 0).count();
        if shading == "wireframe" {
            assert!(lit > 0 && lit < 32 * 32 / 2, "{shading}: {lit}");
        } else {
            // Automatic exposure puts the uniform image at 1, Reinhard at 0.5: sRGB 188.
            assert!(img.pixels().all(|p| p.0 == [188, 188, 188]), "{shading}");
        }
    }
}

#[test]
fn specular_adds_highlights_on_shiny_surfaces_only() {
    // The lamp room's table is shiny (Ks 0.3, Ns 40) under a point lamp: look at the point
    // of the table top where the lamp's mirror image is.
    let dir = out_dir("render_specular");
    let render = |name: &str, specular: bool| {
        let out = dir.join(name);
        let mut args = vec![
            "render",
            "scenes/lamp_room.json",
            "-o",
            s(&out),
            "--width",
            "48",
            "--height",
            "36",
            "--elements",
            "600",
            "--form-factors",
            "analytic",
            "--quality",
            "draft",
            "--quiet",
            "--supersampling",
            "1",
            "--camera-position",
            "2,1.2,1.9",
            "--camera-target",
            "2,0.72,2.11",
        ];
        if specular {
            args.push("--specular");
        }
        let o = radiosity(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        image::open(&out).unwrap().into_rgb32f()
    };
    let plain = render("plain.exr", false);
    let shiny = render("shiny.exr", true);
    let mut brighter = 0;
    for (a, b) in plain.pixels().zip(shiny.pixels()) {
        for c in 0..3 {
            assert!(b.0[c] >= a.0[c], "highlights only add light");
        }
        if b.0[0] > a.0[0] * 1.01 {
            brighter += 1;
        }
    }
    assert!(brighter > 0, "some highlight is visible");
    assert!(brighter < 48 * 36 / 2, "{brighter}: highlights are local");
}

#[test]
fn bad_flags_exit_2_naming_the_value() {
    let dir = out_dir("bad_flags");
    let glb = dir.join("x.glb");
    // A flag's value refused by its parser: the error quotes it.
    let bake = |flag, value| {
        let args = vec!["bake", "scenes/furnace.json", "-o", s(&glb), flag, value];
        (args, format!("'{value}'"))
    };
    let render = |flag, value| {
        let args = vec!["render", "scenes/furnace.json", "-o", "x.png", flag, value];
        (args, format!("'{value}'"))
    };
    let mut cases = vec![
        bake("--stop", "1.5"),
        bake("--form-factors", "magic"),
        bake("--quality", "best"),
        bake("--elements", "0"),
        bake("--element-size", "-1"),
        bake("--patch-size", "nan"),
        bake("--time-limit", "0"),
        bake("--threads", "0"),
        bake("--max-shots", "many"),
        bake("--progress", "xml"),
        bake("--exposure", "inf"),
        render("--shading", "phong"),
        render("--tonemap", "filmic"),
        render("--width", "0"),
        render("--fov-y", "180"),
        render("--supersampling", "0"),
        render("--camera-up", "1,2"),
    ];
    for (args, needle) in [
        (vec!["bake", "scenes/furnace.json"], "--output"),
        (
            vec!["bake", "scenes/furnace.json", "-o", "out.xyz"],
            "out.xyz: unknown bake format",
        ),
        (
            vec!["render", "scenes/furnace.json", "-o", "out.glb"],
            "out.glb: unknown image format",
        ),
        (
            vec![
                "render",
                "scenes/furnace.json",
                "-o",
                "x.png",
                "--camera-target",
                "0.5,0.5,0.95",
            ],
            "equals position",
        ),
        (
            vec!["bake", "scenes/missing.json", "-o", s(&glb)],
            "scenes/missing.json",
        ),
        (
            vec![
                "bake",
                "scenes/furnace.json",
                "-o",
                "x.ply",
                "--onto",
                "input",
            ],
            "x.ply: --onto input writes a .glb",
        ),
        (
            vec![
                "bake",
                "scenes/furnace.json",
                "-o",
                s(&glb),
                "--colours",
                "light",
            ],
            "--colours applies to --onto input only",
        ),
        (
            vec![
                "bake",
                "scenes/furnace.json",
                "-o",
                s(&glb),
                "--onto",
                "mesh",
            ],
            "'mesh'",
        ),
        (
            vec![
                "bake",
                "scenes/furnace.json",
                "-o",
                "x.ply",
                "--lightmap",
                "64",
            ],
            "x.ply: --lightmap writes a .glb",
        ),
        (
            vec![
                "bake",
                "scenes/furnace.json",
                "-o",
                s(&glb),
                "--lightmap",
                "4",
            ],
            "'4'",
        ),
        (
            vec![
                "bake",
                "scenes/furnace.json",
                "-o",
                s(&glb),
                "--lightmap-png",
            ],
            "--lightmap-png and --lightmap-material need --lightmap or --lightmap-texel",
        ),
        (
            vec![
                "bake",
                "scenes/furnace.json",
                "-o",
                s(&glb),
                "--lightmap",
                "64",
                "--lightmap-material",
                "moz",
            ],
            "scenes/furnace.json: --lightmap-material moz keeps the author's glTF materials",
        ),
        (
            vec![
                "bake",
                "scenes/furnace.json",
                "-o",
                s(&glb),
                "--lightmap-texel",
                "-2",
            ],
            "'-2'",
        ),
    ] {
        cases.push((args, needle.to_owned()));
    }
    for (args, needle) in cases {
        let o = radiosity(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(
            stderr(&o).contains(&needle),
            "{args:?}: {needle} not in {}",
            stderr(&o)
        );
    }
    assert!(!glb.exists());
    assert!(
        std::fs::read_dir(&dir).unwrap().next().is_none(),
        "nothing written"
    );
}

#[test]
fn an_unwritable_output_exits_1_and_leaves_no_file() {
    let dir = out_dir("unwritable");
    // A folder that does not exist, and a path that is a folder.
    let missing = dir.join("no/such/folder/out.glb");
    std::fs::create_dir_all(dir.join("taken.ply")).unwrap();
    let taken = dir.join("taken.ply");
    for out in [&missing, &taken] {
        let mut args = vec!["bake"];
        args.extend(with(FURNACE, &["-o", s(out), "--quiet"]));
        let o = radiosity(&args);
        assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
        assert!(stderr(&o).contains("cannot write"), "{}", stderr(&o));
        assert!(stderr(&o).contains(s(out)), "{}", stderr(&o));
    }
    assert!(!missing.exists());
    assert!(taken.is_dir());
    assert!(temporaries(&dir).is_empty());
    let report_missing = dir.join("no/report.json");
    let mut args = vec!["render"];
    let png = dir.join("ok.png");
    args.extend(with(
        FURNACE,
        &[
            "-o",
            s(&png),
            "--width",
            "8",
            "--height",
            "8",
            "--report",
            s(&report_missing),
        ],
    ));
    let o = radiosity(&args);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("cannot write the report"));
}

#[test]
fn progress_json_prints_one_object_per_line() {
    let dir = out_dir("progress_json");
    let out = dir.join("f.ply");
    let mut args = vec!["bake"];
    args.extend(with(FURNACE, &["-o", s(&out), "--progress", "json"]));
    let o = radiosity(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let lines: Vec<serde_json::Value> = stderr(&o)
        .lines()
        .filter(|l| l.starts_with('{'))
        .map(|l| serde_json::from_str(l).expect("each line is JSON"))
        .collect();
    assert!(!lines.is_empty());
    let last = lines.last().unwrap();
    assert_eq!(last["done"], true);
    assert!(last["unshot_fraction"].as_f64().unwrap() < 1e-6);
    assert!(last["shots"].as_u64().unwrap() > 0);
    // Not a terminal: no bar, only the summary line besides the JSON.
    let o = radiosity(&with(&["bake"], &with(FURNACE, &["-o", s(&out)])));
    assert!(stderr(&o).starts_with("converged:"), "{}", stderr(&o));
    let o = radiosity(&with(
        &["bake"],
        &with(FURNACE, &["-o", s(&out), "--quiet"]),
    ));
    assert_eq!(stderr(&o), "");
}

#[test]
fn stop_flags_limit_the_solve() {
    let dir = out_dir("stop_flags");
    let report = dir.join("r.json");
    let out = dir.join("f.glb");
    for (flags, check) in [
        (&["--max-shots", "3"][..], "shots"),
        (&["--time-limit", "0.001", "--stop", "1e-12"][..], "time"),
        (&["--stop", "0.5"][..], "stop"),
    ] {
        let mut args = vec![
            "bake",
            "scenes/furnace.json",
            "--elements",
            "96",
            "--form-factors",
            "raycast",
            "--quality",
            "draft",
            "--seed",
            "7",
            "--patch-size",
            "0.5",
            "-o",
            s(&out),
            "--report",
            s(&report),
            "--quiet",
        ];
        args.extend(flags);
        let o = radiosity(&args);
        assert!(o.status.success(), "{flags:?}: {}", stderr(&o));
        let r: serde_json::Value =
            serde_json::from_slice(&std::fs::read(&report).unwrap()).unwrap();
        let shots = r["solver"]["shots"].as_u64().unwrap();
        let unshot = r["solver"]["unshot_fraction"].as_f64().unwrap();
        match check {
            "shots" => assert_eq!(shots, 3),
            "time" => assert!(shots >= 1 && unshot > 1e-12, "{shots}"),
            _ => assert!(unshot < 0.5 && unshot > 1e-3, "{unshot}"),
        }
        assert_eq!(r["solver"]["form_factors"], "raycast");
    }
}

#[test]
fn one_or_two_threads_give_the_same_bytes() {
    let dir = out_dir("threads");
    let bake = |threads: &str| {
        let out = dir.join(format!("cornell-{threads}.glb"));
        let o = radiosity(&[
            "bake",
            "scenes/cornell_box.json",
            "-o",
            s(&out),
            "--elements",
            "800",
            "--form-factors",
            "raycast",
            "--quality",
            "draft",
            "--seed",
            "3",
            "--threads",
            threads,
            "--quiet",
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        std::fs::read(&out).unwrap()
    };
    assert_eq!(bake("1"), bake("2"));
}

#[test]
fn ctrl_c_writes_the_solution_so_far_and_exits_130() {
    let dir = out_dir("interrupt");
    let out = dir.join("cornell.glb");
    let report = dir.join("report.json");
    let mut child = Command::new(env!("CARGO_BIN_EXE_radiosity"))
        .args([
            "bake",
            "scenes/cornell_box.json",
            "-o",
            s(&out),
            "--report",
            s(&report),
            "--stop",
            "1e-12",
            "--max-shots",
            "100000000",
            "--progress",
            "json",
        ])
        .current_dir(repo())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Wait until it is shooting (a progress line), then send a real SIGINT.
    let mut err = std::io::BufReader::new(child.stderr.take().unwrap());
    let mut line = String::new();
    loop {
        line.clear();
        let n = std::io::BufRead::read_line(&mut err, &mut line).unwrap();
        assert!(n > 0, "the bake ended before shooting");
        if line.starts_with('{') {
            break;
        }
    }
    let kill = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let mut rest = String::new();
    std::io::Read::read_to_string(&mut err, &mut rest).unwrap();
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(130), "{rest}");
    assert!(
        rest.contains("interrupted: wrote the solution so far to"),
        "{rest}"
    );
    // The file is complete and valid glTF with every object; no temporary remains.
    let (doc, _, _) = gltf::import(&out).expect("a complete .glb");
    assert_eq!(doc.meshes().count(), 8);
    let r: serde_json::Value = serde_json::from_slice(&std::fs::read(&report).unwrap()).unwrap();
    let shots = r["solver"]["shots"].as_u64().unwrap();
    assert!((1..100_000_000).contains(&shots));
    assert!(temporaries(&dir).is_empty());
}

#[test]
fn two_bakes_racing_for_one_path_leave_a_complete_file() {
    let dir = out_dir("race");
    let out = dir.join("furnace.ply");
    let spawn = |elements: &str| {
        Command::new(env!("CARGO_BIN_EXE_radiosity"))
            .args([
                "bake",
                "scenes/furnace.json",
                "-o",
                s(&out),
                "--form-factors",
                "analytic",
            ])
            .args(["--elements", elements, "--stop", "1e-4", "--quiet"])
            .current_dir(repo())
            .spawn()
            .unwrap()
    };
    for _ in 0..3 {
        let (mut a, mut b) = (spawn("96"), spawn("150"));
        assert!(a.wait().unwrap().success() && b.wait().unwrap().success());
        // Whichever finished last, the file is one whole PLY: its header's counts match the
        // bytes that follow (39 per vertex, 13 per triangle).
        let bytes = std::fs::read(&out).unwrap();
        let end = bytes
            .windows(11)
            .position(|w| w == b"end_header\n")
            .unwrap()
            + 11;
        let header = std::str::from_utf8(&bytes[..end]).unwrap();
        let count = |e: &str| -> usize {
            header
                .lines()
                .find_map(|l| l.strip_prefix(&format!("element {e} ")))
                .unwrap()
                .parse()
                .unwrap()
        };
        assert_eq!(bytes.len() - end, 39 * count("vertex") + 13 * count("face"));
        assert!(temporaries(&dir).is_empty());
    }
}

#[test]
fn requests_beyond_the_machine_are_refused_with_the_numbers() {
    let dir = out_dir("too_large");
    let out = dir.join("room.glb");
    let o = radiosity(&[
        "bake",
        "scenes/cornell_box.json",
        "-o",
        s(&out),
        "--element-size",
        "1e-6",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(err.contains("elements"), "{err}");
    assert!(err.chars().any(|c| c.is_ascii_digit()), "{err}");
    assert!(!out.exists());
    // A million lights are refused before any solving.
    let lights: Vec<String> = (0..1_000_000)
        .map(|i| {
            format!(
                r#"{{"type": "point", "position": [{}, 1, 0], "intensity": [1, 1, 1]}}"#,
                i % 7
            )
        })
        .collect();
    let scene = dir.join("lights.json");
    std::fs::write(
        &scene,
        format!(
            r#"{{"materials": {{"m": {{}}}}, "objects": [{{"name": "floor", "material": "m", "polygons": [[[0,0,0],[0,0,1],[1,0,1],[1,0,0]]]}}], "lights": [{}]}}"#,
            lights.join(",")
        ),
    )
    .unwrap();
    let o = radiosity(&["bake", s(&scene), "-o", s(&out)]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("1000000 lights is more than the 65536"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn images_beyond_the_machine_are_refused_at_once_with_the_numbers() {
    let dir = out_dir("image_too_large");
    let out = dir.join("big.png");
    // 4096² pixels at 16×16 samples each: 2³² samples, every value within the flags' ranges.
    let started = std::time::Instant::now();
    let o = radiosity(&[
        "render",
        "scenes/furnace.json",
        "-o",
        s(&out),
        "--width",
        "4096",
        "--height",
        "4096",
        "--supersampling",
        "16",
    ]);
    assert!(started.elapsed() < std::time::Duration::from_secs(1));
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(err.contains("4096×4096 pixels at 16×16 samples"), "{err}");
    assert!(err.contains("4294967296 samples"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    // A 16384×16384 camera in the scene file, at the default 4×4 samples: the same count.
    let text = std::fs::read_to_string(repo().join("scenes/furnace.json")).unwrap();
    let mut scene: serde_json::Value = serde_json::from_str(&text).unwrap();
    scene["camera"]["width"] = 16384.into();
    scene["camera"]["height"] = 16384.into();
    scene.as_object_mut().unwrap().remove("$schema");
    let path = dir.join("huge_camera.json");
    std::fs::write(&path, scene.to_string()).unwrap();
    let started = std::time::Instant::now();
    let o = radiosity(&["render", s(&path), "-o", s(&out)]);
    assert!(started.elapsed() < std::time::Duration::from_secs(1));
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(err.contains("16384×16384 pixels at 4×4 samples"), "{err}");
    assert!(!out.exists());
    assert!(temporaries(&dir).is_empty());
}

/// `relight`: a bake without layers and an unknown group exit 2 naming the file and the
/// groups; a PLY with layers is relit, its radiance the scaled sum of the layers.
#[test]
fn relight_scales_the_groups_and_refuses_bad_input_with_exit_2() {
    let dir = out_dir("relight");
    let plain = dir.join("plain.ply");
    let o = radiosity(&[
        "bake",
        "scenes/furnace.json",
        "-o",
        s(&plain),
        "--quiet",
        "--elements",
        "50",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = dir.join("out.ply");
    let o = radiosity(&["relight", s(&plain), "-o", s(&out), "--set", "a=2"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("plain.ply") && stderr(&o).contains("no light groups"),
        "{}",
        stderr(&o)
    );
    let layered = dir.join("layered.ply");
    let groups =
        r#"{"groups": [{"name": "a", "key": "A"}, {"name": "b c", "key": "B_C"}], "objects": []}"#;
    let mut text = format!(
        "ply\nformat ascii 1.0\ncomment generated by radiosity test\ncomment radiosity exposure_scale 1\n\
         comment radiosity layers {groups}\nelement vertex 2\nproperty uchar red\nproperty uchar green\n\
         property uchar blue\nproperty float radiance_r\nproperty float radiance_g\nproperty float radiance_b\n"
    );
    for key in ["a", "b_c"] {
        for c in ["r", "g", "b"] {
            text.push_str(&format!("property float radiance_{key}_{c}\n"));
        }
    }
    text.push_str("end_header\n0 0 0 0.5 0.5 0.5 0.25 0.25 0.25 0.25 0.25 0.25\n0 0 0 1 1 1 0.5 0.5 0.5 0.5 0.5 0.5\n");
    std::fs::write(&layered, text).unwrap();
    let o = radiosity(&["relight", s(&layered), "-o", s(&out), "--set", "moon=2"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains(r#"(its groups: "a", "b c")"#),
        "{}",
        stderr(&o)
    );
    let o = radiosity(&["relight", s(&layered), "-o", s(&out), "--set", "a=-1"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--set"), "{}", stderr(&o));
    let scales = dir.join("scales.json");
    std::fs::write(&scales, r#"{"b c": [0, 1, 2]}"#).unwrap();
    let report = dir.join("report.json");
    let o = radiosity(&[
        "relight",
        s(&layered),
        "-o",
        s(&out),
        "--scales",
        s(&scales),
        "--set",
        "a=3",
        "--report",
        s(&report),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&out).unwrap();
    let rows: Vec<&str> = text.split("end_header\n").nth(1).unwrap().lines().collect();
    // 3 × 0.25 + (0, 1, 2) × 0.25 and 3 × 0.5 + (0, 1, 2) × 0.5.
    assert_eq!(rows[0], "225 255 255 0.75 1 1.25 0.75 0.75 0.75 0 0.25 0.5");
    assert_eq!(rows[1], "255 255 255 1.5 2 2.5 1.5 1.5 1.5 0 0.5 1");
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    assert_eq!(
        report["relight"]["scales"]["b c"],
        serde_json::json!([0.0, 1.0, 2.0])
    );
    assert!(temporaries(&dir).is_empty());
}

/// Per object, the largest relative difference between two reports' radiosities, objects in
/// the same order.
fn report_difference(a: &serde_json::Value, b: &serde_json::Value) -> f64 {
    let (a, b) = (
        a["objects"].as_array().unwrap(),
        b["objects"].as_array().unwrap(),
    );
    assert_eq!(a.len(), b.len());
    let mut worst = 0.0f64;
    for (x, y) in a.iter().zip(b) {
        assert_eq!(x["name"], y["name"]);
        for c in 0..3 {
            let (p, q) = (
                x["radiosity"][c].as_f64().unwrap(),
                y["radiosity"][c].as_f64().unwrap(),
            );
            if p > 0.0 {
                worst = worst.max((q / p - 1.0).abs());
            }
        }
    }
    worst
}

/// The Cornell box with every face wound the other way, as some exporters write it, on disk:
/// `auto` (the default) turns all 17 faces back, and `info`, the bake's log and its report say
/// so, object by object; the bake then matches the box as published within 1e-3 per object.
/// `as-given` keeps them, measures all the direct light landing on backs and warns, naming
/// the way out; `two-sided` lights both sides on `render`.
#[test]
fn orientation_is_found_reported_and_chosen_on_every_command() {
    let dir = out_dir("orientation");
    let published = std::fs::read_to_string(repo().join("scenes/cornell_box.obj")).unwrap();
    let reversed: Vec<String> = published
        .lines()
        .map(|l| match l.strip_prefix("f ") {
            Some(corners) => {
                let corners: Vec<&str> = corners.split_whitespace().rev().collect();
                format!("f {}", corners.join(" "))
            }
            None => l.to_owned(),
        })
        .collect();
    let obj = dir.join("reversed.obj");
    std::fs::write(&obj, reversed.join("\n")).unwrap();
    std::fs::copy(
        repo().join("scenes/cornell_box.mtl"),
        dir.join("cornell_box.mtl"),
    )
    .unwrap();

    let o = radiosity(&["info", s(&obj)]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    for needle in [
        "orientation auto",
        "orientation auto: 4 piece(s), 17 face(s) turned, 0.0% of the direct light on backs",
        "tall_block                5 of 5 face(s) turned, 1 piece(s) turned round",
        "red_wall                  2 of 2 face(s) turned",
    ] {
        assert!(out.contains(needle), "missing {needle:?} in\n{out}");
    }
    let o = radiosity(&["info", s(&obj), "--orientation", "as-given"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let all = stdout(&o) + &stderr(&o);
    for needle in [
        "orientation as-given: 0 piece(s), 0 face(s) turned, 100.0% of the direct light on backs",
        "try --orientation auto or two-sided",
    ] {
        assert!(all.contains(needle), "missing {needle:?} in\n{all}");
    }

    // The bake turns the faces back, logs which and reports them.
    let (report, original) = (dir.join("auto.json"), dir.join("published.json"));
    let o = radiosity(&[
        "bake",
        s(&obj),
        "-o",
        s(&dir.join("auto.ply")),
        "--report",
        s(&report),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let log = stderr(&o);
    assert!(
        log.contains("orientation: short_block: 5 of 5 face(s) turned"),
        "{log}"
    );
    let r: serde_json::Value = serde_json::from_slice(&std::fs::read(&report).unwrap()).unwrap();
    let orientation = &r["orientation"];
    assert_eq!(orientation["mode"], "auto");
    assert_eq!(orientation["faces_flipped"], 17);
    assert_eq!(orientation["back_light_fraction"].as_f64(), Some(0.0));
    let objects = orientation["objects"].as_array().unwrap();
    assert_eq!(objects.len(), 8);
    for object in objects {
        assert_eq!(object["faces_flipped"], object["faces"], "{object}");
    }
    let o = radiosity(&[
        "bake",
        "scenes/cornell_box.obj",
        "-o",
        s(&dir.join("published.ply")),
        "--report",
        s(&original),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let p: serde_json::Value = serde_json::from_slice(&std::fs::read(&original).unwrap()).unwrap();
    // Nothing turned and no light on backs: the report has nothing to say of orientation.
    assert!(p["orientation"].is_null(), "{}", p["orientation"]);
    let difference = report_difference(&p, &r);
    assert!(
        difference < 1e-3,
        "reversed and published differ by {difference:e}"
    );

    // As given, the bake warns; two-sided, the render lights the floor from its (reversed)
    // back too.
    let o = radiosity(&[
        "bake",
        s(&obj),
        "-o",
        s(&dir.join("as_given.ply")),
        "--orientation",
        "as-given",
        "--elements",
        "1000",
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("100% of the direct light lands on the backs"),
        "{}",
        stderr(&o)
    );
    let rendered = dir.join("two_sided.json");
    let o = radiosity(&[
        "render",
        s(&obj),
        "-o",
        s(&dir.join("two_sided.png")),
        "--orientation",
        "two-sided",
        "--elements",
        "1000",
        "--width",
        "32",
        "--height",
        "32",
        "--report",
        s(&rendered),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(dir.join("two_sided.png").exists());
    let t: serde_json::Value = serde_json::from_slice(&std::fs::read(&rendered).unwrap()).unwrap();
    let floor = &t["objects"][0];
    assert_eq!(floor["name"], "floor");
    assert!(floor["radiosity"][0].as_f64().unwrap() > 0.1, "{floor}");
}
