//! Relighting layered bakes: files built here by hand in the formats of the layers contract
//! (docs/cli.md, "relight"), relit, read back and compared with Σ sᵍ·layerᵍ computed here.

use std::path::{Path, PathBuf};

use glam::Vec3;
use radiosity_display::{Error, Exposure, RelightOptions, Scales, relight, srgb_u8};
use serde_json::{Value, json};

fn out_dir(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../target/test-tmp")
        .join(format!("relight-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

const GROUPS: [&str; 2] = ["Lamp A", "sky"];
const KEYS: [&str; 2] = ["LAMP_A", "SKY"];
const EXPOSURE: f32 = 0.75;

/// Group g's value at vertex i of primitive p: varied, some bright enough to clip.
fn layer(p: usize, g: usize, i: usize) -> Vec3 {
    let x = (i * 7 + p * 3 + g * 5) as f32;
    Vec3::new(
        0.1 + (x * 0.37).sin().abs(),
        0.05 * x % 1.3,
        0.2 + g as f32 * 0.4,
    )
}

fn colour(v: Vec3, e: f32) -> Vec3 {
    (v * e).clamp(Vec3::ZERO, Vec3::ONE)
}

/// The objects of a report with per-group means.
fn objects() -> Value {
    json!([{"name": "floor", "material": "white", "area": 2.0, "n_elements": 8,
        "radiosity": [3.0, 3.0, 3.0], "radiance": [0.9549, 0.9549, 0.9549],
        "groups": {"Lamp A": {"radiosity": [1.0, 2.0, 0.5], "radiance": [0.3, 0.6, 0.15]},
                   "sky": {"radiosity": [2.0, 1.0, 2.5], "radiance": [0.6, 0.3, 0.75]}}}])
}

/// A layered `.glb`: primitive 0 has COLOR_0 from radiance, primitive 1 from light.
fn layered_glb(path: &Path, n: usize) {
    let mut bin: Vec<u8> = Vec::new();
    let mut views = Vec::new();
    let mut accessors = Vec::new();
    let mut add = |values: Vec<Vec3>| {
        views.push(json!({"buffer": 0, "byteOffset": bin.len(), "byteLength": values.len() * 12, "target": 34962}));
        for v in &values {
            for c in v.to_array() {
                bin.extend_from_slice(&c.to_le_bytes());
            }
        }
        accessors.push(json!({"bufferView": views.len() - 1, "componentType": 5126, "count": values.len(), "type": "VEC3"}));
        accessors.len() - 1
    };
    let mut primitives = Vec::new();
    let mut bounds = Vec::new();
    for p in 0..2 {
        let positions: Vec<Vec3> = (0..n)
            .map(|i| Vec3::new(i as f32, (i % 2) as f32, p as f32))
            .collect();
        let layers: Vec<Vec<Vec3>> = (0..2)
            .map(|g| (0..n).map(|i| layer(p, g, i)).collect())
            .collect();
        let total: Vec<Vec3> = (0..n).map(|i| layers[0][i] + layers[1][i]).collect();
        let light: Vec<Vec<Vec3>> = layers
            .iter()
            .map(|l| l.iter().map(|v| *v * 2.0).collect())
            .collect();
        let shown: Vec<Vec3> = if p == 1 {
            (0..n).map(|i| light[0][i] + light[1][i]).collect()
        } else {
            total.clone()
        };
        let mut attributes = json!({
            "POSITION": add(positions.clone()),
            "COLOR_0": add(shown.iter().map(|v| colour(*v, EXPOSURE)).collect()),
            "_RADIANCE": add(total),
        });
        let mut extras = json!({});
        for g in 0..2 {
            attributes[format!("_RADIANCE_{}", KEYS[g])] = json!(add(layers[g].clone()));
            if p == 1 {
                attributes[format!("_LIGHT_{}", KEYS[g])] = json!(add(light[g].clone()));
                extras = json!({"radiosity": {"colour": "light"}});
            }
        }
        let (lo, hi) = positions
            .iter()
            .fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(a, b), v| {
                (a.min(*v), b.max(*v))
            });
        bounds.push((attributes["POSITION"].as_u64().unwrap() as usize, lo, hi));
        primitives.push(json!({"attributes": attributes, "mode": 0, "extras": extras}));
    }
    for (position, lo, hi) in bounds {
        accessors[position]["min"] = json!(lo.to_array());
        accessors[position]["max"] = json!(hi.to_array());
    }
    let document = json!({
        "asset": {"version": "2.0", "generator": "relight test"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"name": "floor", "primitives": primitives}],
        "accessors": accessors,
        "bufferViews": views,
        "buffers": [{"byteLength": bin.len()}],
        "extras": {"radiosity": {
            "exposure_scale": EXPOSURE,
            "groups": [{"name": GROUPS[0], "key": KEYS[0]}, {"name": GROUPS[1], "key": KEYS[1]}],
            "objects": objects(),
        }}
    });
    let mut json_bytes = serde_json::to_vec(&document).unwrap();
    while !json_bytes.len().is_multiple_of(4) {
        json_bytes.push(b' ');
    }
    let mut file = Vec::new();
    file.extend_from_slice(b"glTF");
    file.extend_from_slice(&2u32.to_le_bytes());
    file.extend_from_slice(&((28 + json_bytes.len() + bin.len()) as u32).to_le_bytes());
    file.extend_from_slice(&(json_bytes.len() as u32).to_le_bytes());
    file.extend_from_slice(b"JSON");
    file.extend_from_slice(&json_bytes);
    file.extend_from_slice(&(bin.len() as u32).to_le_bytes());
    file.extend_from_slice(b"BIN\0");
    file.extend_from_slice(&bin);
    std::fs::write(path, file).unwrap();
}

/// A `.glb`'s document and, per attribute name of primitive `p`, its values.
fn read_glb(path: &Path, p: usize) -> (Value, std::collections::HashMap<String, Vec<Vec3>>) {
    let (document, buffers, _) = gltf::import(path).unwrap();
    let json: Value =
        serde_json::from_str(&document.as_json().to_string_pretty().unwrap()).unwrap();
    let mesh = document.meshes().next().unwrap();
    let primitive = mesh.primitives().nth(p).unwrap();
    let mut attributes = std::collections::HashMap::new();
    for (semantic, accessor) in primitive.attributes() {
        let view = accessor.view().unwrap();
        let data = &buffers[view.buffer().index()];
        let start = view.offset() + accessor.offset();
        let values = (0..accessor.count())
            .map(|i| {
                let f = |k: usize| {
                    let at = start + i * 12 + 4 * k;
                    f32::from_le_bytes(data[at..at + 4].try_into().unwrap())
                };
                Vec3::new(f(0), f(1), f(2))
            })
            .collect();
        attributes.insert(semantic.to_string(), values);
    }
    (json, attributes)
}

fn scales(settings: &[&str]) -> Scales {
    let mut s = Scales::new();
    for setting in settings {
        s.set_from_str(setting).unwrap();
    }
    s
}

#[test]
fn a_relit_glb_is_the_scaled_sum_of_its_layers() {
    let dir = out_dir("glb");
    let (input, output) = (dir.join("in.glb"), dir.join("out.glb"));
    layered_glb(&input, 50);
    let s = [Vec3::new(2.0, 0.5, 0.0), Vec3::ZERO];
    let report = relight(
        &input,
        &output,
        &scales(&["Lamp A=2,0.5,0", "sky=0"]),
        &RelightOptions::default(),
    )
    .unwrap();
    assert_eq!(report.groups, GROUPS);
    assert_eq!(report.vertices, 100);
    assert_eq!(report.exposure_scale, EXPOSURE);
    for p in 0..2 {
        let (_, before) = read_glb(&input, p);
        let (_, after) = read_glb(&output, p);
        for i in 0..50 {
            let expected = layer(p, 0, i) * s[0] + layer(p, 1, i) * s[1];
            let got = after["_RADIANCE"][i];
            assert!(
                (got - expected).abs().max_element() <= 1e-6 * expected.max_element().max(1.0),
                "{got} {expected}"
            );
            assert_eq!(
                after["_RADIANCE_LAMP_A"][i],
                before["_RADIANCE_LAMP_A"][i] * s[0]
            );
            assert_eq!(after["_RADIANCE_SKY"][i], Vec3::ZERO);
            let shown = if p == 1 {
                assert_eq!(after["_LIGHT_LAMP_A"][i], before["_LIGHT_LAMP_A"][i] * s[0]);
                (layer(p, 0, i) * 2.0) * s[0]
            } else {
                expected
            };
            let c = after["COLOR_0"][i];
            assert!(
                (c - colour(shown, EXPOSURE)).abs().max_element() <= 1e-6,
                "{c} {shown}"
            );
        }
        assert_eq!(after["POSITION"], before["POSITION"]);
    }
    let (document, _) = read_glb(&output, 0);
    let extras = &document["extras"]["radiosity"];
    assert_eq!(
        extras["relight"]["scales"]["Lamp A"],
        json!([2.0, 0.5, 0.0])
    );
    assert_eq!(extras["relight"]["scales"]["sky"], json!([0.0, 0.0, 0.0]));
    // Per-object means: Σ sᵍ·groupᵍ of the bake's.
    let floor = &report.objects[0];
    assert_eq!(floor["radiosity"], json!([2.0, 1.0, 0.0]));
    assert_eq!(
        floor["groups"]["Lamp A"]["radiance"],
        json!([0.6, 0.3, 0.0])
    );
    assert_eq!(extras["objects"][0], *floor);
    // A second relight composes with the first.
    let twice = dir.join("twice.glb");
    let second = relight(
        &output,
        &twice,
        &scales(&["Lamp A=0.25", "sky=3"]),
        &RelightOptions::default(),
    )
    .unwrap();
    let (document, after) = read_glb(&twice, 0);
    for (i, got) in after["_RADIANCE"].iter().enumerate() {
        let expected = layer(0, 0, i) * s[0] * 0.25;
        assert!((*got - expected).abs().max_element() <= 1e-6);
    }
    assert_eq!(
        document["extras"]["radiosity"]["relight"]["scales"]["Lamp A"],
        json!([0.5, 0.125, 0.0])
    );
    assert_eq!(second.objects[0]["radiosity"], json!([0.5, 0.25, 0.0]));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn scale_one_keeps_the_bytes_and_exposure_recolours() {
    let dir = out_dir("identity");
    let (input, output) = (dir.join("in.glb"), dir.join("out.glb"));
    layered_glb(&input, 20);
    relight(
        &input,
        &output,
        &scales(&["sky=1"]),
        &RelightOptions::default(),
    )
    .unwrap();
    for p in 0..2 {
        let (_, before) = read_glb(&input, p);
        let (_, after) = read_glb(&output, p);
        assert_eq!(before, after, "primitive {p}");
    }
    // Another exposure: the same radiance, COLOR_0 = clamp(value × 2^EV).
    let options = RelightOptions {
        exposure: Some(Exposure::Ev(1.0)),
    };
    let report = relight(&input, &output, &Scales::new(), &options).unwrap();
    assert_eq!(report.exposure_scale, 2.0);
    let (document, after) = read_glb(&output, 1);
    let (_, before) = read_glb(&input, 1);
    assert_eq!(after["_RADIANCE"], before["_RADIANCE"]);
    for i in 0..20 {
        let light = before["_LIGHT_LAMP_A"][i] + before["_LIGHT_SKY"][i];
        assert_eq!(after["COLOR_0"][i], colour(light, 2.0));
    }
    assert_eq!(
        document["extras"]["radiosity"]["exposure_scale"],
        json!(2.0)
    );
    // Automatic: the brightest unclipped vertex's relit radiance at 1.
    let options = RelightOptions {
        exposure: Some(Exposure::Auto),
    };
    let report = relight(&input, &output, &scales(&["sky=0"]), &options).unwrap();
    let brightest = (0..2)
        .flat_map(|p| (0..20).map(move |i| (p, i)))
        .filter(|&(p, i)| ((layer(p, 0, i) + layer(p, 1, i)) * EXPOSURE).max_element() <= 1.0)
        .map(|(p, i)| layer(p, 0, i).max_element())
        .fold(0.0f32, f32::max);
    assert_eq!(report.exposure_scale, 1.0 / brightest);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A layered `.ply` of `n` vertices and one triangle, ASCII or binary.
fn layered_ply(path: &Path, n: usize, ascii: bool) {
    let format = if ascii {
        "ascii"
    } else {
        "binary_little_endian"
    };
    let layers_json = json!({"groups": [{"name": GROUPS[0], "key": KEYS[0]}, {"name": GROUPS[1], "key": KEYS[1]}], "objects": objects()});
    let mut file = format!(
        "ply\nformat {format} 1.0\ncomment generated by radiosity test\n\
         comment red green blue: display colour (radiance x {EXPOSURE}, sRGB)\n\
         comment radiosity exposure_scale {EXPOSURE}\ncomment radiosity layers {layers_json}\n\
         element vertex {n}\nproperty float x\nproperty float y\nproperty float z\n\
         property uchar red\nproperty uchar green\nproperty uchar blue\n\
         property float radiance_r\nproperty float radiance_g\nproperty float radiance_b\n\
         property float radiance_lamp_a_r\nproperty float radiance_lamp_a_g\nproperty float radiance_lamp_a_b\n\
         property float radiance_sky_r\nproperty float radiance_sky_g\nproperty float radiance_sky_b\n\
         element face 1\nproperty list uchar int vertex_indices\nend_header\n"
    )
    .into_bytes();
    for i in 0..n {
        let (a, b) = (layer(0, 0, i), layer(0, 1, i));
        let l = a + b;
        let rgb = colour(l, EXPOSURE).to_array().map(srgb_u8);
        let floats = [i as f32, 0.0, 1.0];
        if ascii {
            let line = format!(
                "{} {} {} {} {} {} {} {} {} {} {} {} {} {} {}\n",
                floats[0],
                floats[1],
                floats[2],
                rgb[0],
                rgb[1],
                rgb[2],
                l.x,
                l.y,
                l.z,
                a.x,
                a.y,
                a.z,
                b.x,
                b.y,
                b.z
            );
            file.extend_from_slice(line.as_bytes());
        } else {
            floats
                .iter()
                .for_each(|f| file.extend_from_slice(&f.to_le_bytes()));
            file.extend_from_slice(&rgb);
            for v in [l, a, b] {
                v.to_array()
                    .iter()
                    .for_each(|f| file.extend_from_slice(&f.to_le_bytes()));
            }
        }
    }
    if ascii {
        file.extend_from_slice(b"3 0 1 2\n");
    } else {
        file.push(3);
        [0i32, 1, 2]
            .iter()
            .for_each(|i| file.extend_from_slice(&i.to_le_bytes()));
    }
    std::fs::write(path, file).unwrap();
}

/// A vertex of a layered PLY: its sRGB colour and radiance, layer a, layer b.
type PlyVertex = ([u8; 3], [Vec3; 3]);

/// A `.ply`'s header and per vertex (rgb, radiance, layer a, layer b); the faces' bytes.
fn read_ply(path: &Path, n: usize) -> (String, Vec<PlyVertex>, Vec<u8>) {
    let bytes = std::fs::read(path).unwrap();
    let end = bytes
        .windows(11)
        .position(|w| w == b"end_header\n")
        .unwrap()
        + 11;
    let header = String::from_utf8(bytes[..end].to_vec()).unwrap();
    let body = &bytes[end..];
    let v3 = |f: &[f32]| Vec3::new(f[0], f[1], f[2]);
    if header.contains("format ascii") {
        let text = std::str::from_utf8(body).unwrap();
        let mut lines = text.lines();
        let vertices = (0..n)
            .map(|_| {
                let words: Vec<&str> = lines.next().unwrap().split(' ').collect();
                let rgb = [3, 4, 5].map(|k| words[k].parse::<u8>().unwrap());
                let f: Vec<f32> = words[6..].iter().map(|w| w.parse().unwrap()).collect();
                (rgb, [v3(&f[0..3]), v3(&f[3..6]), v3(&f[6..9])])
            })
            .collect();
        let rest: Vec<&str> = lines.collect();
        (header, vertices, rest.join("\n").into_bytes())
    } else {
        let record = 12 + 3 + 36;
        let vertices = (0..n)
            .map(|i| {
                let r = &body[i * record..(i + 1) * record];
                let f: Vec<f32> = (0..9)
                    .map(|k| f32::from_le_bytes(r[15 + 4 * k..19 + 4 * k].try_into().unwrap()))
                    .collect();
                (
                    [r[12], r[13], r[14]],
                    [v3(&f[0..3]), v3(&f[3..6]), v3(&f[6..9])],
                )
            })
            .collect();
        (header, vertices, body[n * record..].to_vec())
    }
}

#[test]
fn a_relit_ply_is_the_scaled_sum_of_its_layers_binary_and_ascii() {
    let dir = out_dir("ply");
    for ascii in [false, true] {
        let (input, output) = (
            dir.join(format!("in{ascii}.ply")),
            dir.join(format!("out{ascii}.ply")),
        );
        layered_ply(&input, 30, ascii);
        let report = relight(
            &input,
            &output,
            &scales(&["Lamp A=3", "sky=0.5,1,0"]),
            &RelightOptions::default(),
        )
        .unwrap();
        assert_eq!(report.vertices, 30);
        let s = [Vec3::splat(3.0), Vec3::new(0.5, 1.0, 0.0)];
        let (header, before, faces_before) = read_ply(&input, 30);
        let (relit_header, after, faces_after) = read_ply(&output, 30);
        assert_eq!(faces_before, faces_after);
        for i in 0..30 {
            let expected = layer(0, 0, i) * s[0] + layer(0, 1, i) * s[1];
            let (rgb, [l, a, b]) = after[i];
            assert!(
                (l - expected).abs().max_element() <= 1e-6 * expected.max_element(),
                "{l} {expected}"
            );
            assert_eq!(a, before[i].1[1] * s[0]);
            assert_eq!(b, before[i].1[2] * s[1]);
            assert_eq!(rgb, colour(l, EXPOSURE).to_array().map(srgb_u8));
        }
        assert!(relit_header.contains("comment radiosity relight {\"scales\":{\"Lamp A\":[3.0,3.0,3.0],\"sky\":[0.5,1.0,0.0]}}\n"), "{relit_header}");
        assert!(relit_header.contains("comment radiosity exposure_scale 0.75\n"));
        // Scale 1 reproduces the file, bytes and all (bar the relight comment).
        relight(&input, &output, &Scales::new(), &RelightOptions::default()).unwrap();
        let (same_header, same, _) = read_ply(&output, 30);
        assert_eq!(same, before);
        let without: String = same_header
            .lines()
            .filter(|l| !l.starts_with("comment radiosity relight"))
            .map(|l| format!("{l}\n"))
            .collect();
        assert_eq!(without, header);
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_inputs_and_scales_are_refused_naming_them_and_write_nothing() {
    let dir = out_dir("errors");
    let (input, output) = (dir.join("in.glb"), dir.join("out.glb"));
    layered_glb(&input, 4);
    let err = relight(
        &input,
        &output,
        &scales(&["moon=2"]),
        &RelightOptions::default(),
    )
    .unwrap_err();
    assert!(matches!(err, Error::UnknownGroup { .. }), "{err}");
    let message = err.to_string();
    assert!(
        message.contains("\"moon\"") && message.contains("\"Lamp A\", \"sky\""),
        "{message}"
    );
    for bad in ["sky", "sky=-1", "sky=1,2", "sky=x", "=2", "sky=inf"] {
        let err = Scales::new().set_from_str(bad).unwrap_err();
        assert!(matches!(err, Error::BadScale { .. }), "{bad}: {err}");
        assert!(err.to_string().contains("--set"), "{err}");
    }
    let mut s = Scales::new();
    s.add_json(r#"{"sky": [1, 0.5, 0], "Lamp A": 2}"#, "s.json")
        .unwrap();
    assert_eq!(s.get("sky"), [1.0, 0.5, 0.0]);
    assert_eq!(s.get("Lamp A"), [2.0; 3]);
    for bad in [
        r#"{"sky": "bright"}"#,
        r#"[1]"#,
        r#"{"sky": [1, 2]}"#,
        "{",
        r#"{"sky": -2}"#,
    ] {
        let err = Scales::new().add_json(bad, "s.json").unwrap_err();
        assert!(err.to_string().contains("s.json"), "{bad}: {err}");
    }
    // A bake without layers, a file not ours, a file cut short, the wrong output format.
    let plain = dir.join("plain.ply");
    std::fs::write(
        &plain,
        "ply\nformat ascii 1.0\ncomment generated by radiosity 0.1\nelement vertex 0\nend_header\n",
    )
    .unwrap();
    let err = relight(
        &plain,
        &dir.join("o.ply"),
        &Scales::new(),
        &RelightOptions::default(),
    )
    .unwrap_err();
    assert!(matches!(err, Error::NoLayers { .. }), "{err}");
    let text = dir.join("text.glb");
    std::fs::write(&text, "hello").unwrap();
    let err = relight(&text, &output, &Scales::new(), &RelightOptions::default()).unwrap_err();
    assert!(
        matches!(err, Error::NotABake { .. }) && err.to_string().contains("text.glb"),
        "{err}"
    );
    let bytes = std::fs::read(&input).unwrap();
    let cut = dir.join("cut.glb");
    std::fs::write(&cut, &bytes[..bytes.len() - 20]).unwrap();
    let err = relight(&cut, &output, &Scales::new(), &RelightOptions::default()).unwrap_err();
    assert!(matches!(err, Error::NotABake { .. }), "{err}");
    let err = relight(
        &input,
        &dir.join("out.ply"),
        &Scales::new(),
        &RelightOptions::default(),
    )
    .unwrap_err();
    assert!(err.to_string().contains("out.ply"), "{err}");
    let err = relight(
        &dir.join("missing.glb"),
        &output,
        &Scales::new(),
        &RelightOptions::default(),
    )
    .unwrap_err();
    assert!(matches!(err, Error::Read { .. }), "{err}");
    let ply = dir.join("cut.ply");
    layered_ply(&ply, 5, false);
    let bytes = std::fs::read(&ply).unwrap();
    std::fs::write(&ply, &bytes[..bytes.len() - 60]).unwrap();
    let err = relight(
        &ply,
        &dir.join("o.ply"),
        &Scales::new(),
        &RelightOptions::default(),
    )
    .unwrap_err();
    assert!(matches!(err, Error::NotABake { .. }), "{err}");
    assert!(
        !output.exists() && !dir.join("o.ply").exists(),
        "no output after a failure"
    );
    let left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .filter(|n| n.to_string_lossy().ends_with(".tmp"))
        .collect();
    assert!(left.is_empty(), "{left:?}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The Khronos validator finds nothing wrong with a relit `.glb` (where it is installed).
#[test]
fn a_relit_glb_passes_the_khronos_gltf_validator() {
    let tool = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tools/gltf-validate");
    if !tool.join("node_modules/gltf-validator").exists() {
        eprintln!("gltf-validator not installed (npm ci --prefix tools/gltf-validate): not run");
        return;
    }
    let dir = out_dir("validator");
    let (input, output) = (dir.join("in.glb"), dir.join("out.glb"));
    layered_glb(&input, 10);
    relight(
        &input,
        &output,
        &scales(&["sky=0", "Lamp A=2"]),
        &RelightOptions::default(),
    )
    .unwrap();
    let (written, relit) = (dir.join("written.glb"), dir.join("relit.glb"));
    written_bake(64).save(&written).unwrap();
    relight(
        &written,
        &relit,
        &scales(&["sky=0.5"]),
        &RelightOptions::default(),
    )
    .unwrap();
    let Ok(out) = std::process::Command::new("node")
        .arg(tool.join("validate.mjs"))
        .arg(&output)
        .arg(&relit)
        .output()
    else {
        eprintln!("node not found: not run");
        return;
    };
    let report = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{report}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(report.contains("out.glb: 0 error(s)"), "{report}");
    assert!(
        report.contains("relit.glb: 0 error(s), 0 warning(s)"),
        "{report}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A bake with two groups written by this crate's own writer ([`Bake::save_with`]).
fn written_bake(n: usize) -> radiosity_display::Bake {
    use radiosity_display::{Bake, BakedObject};
    let layers: Vec<Vec<Vec3>> = (0..2)
        .map(|g| (0..n).map(|i| layer(0, g, i)).collect())
        .collect();
    Bake {
        objects: vec![BakedObject {
            name: "floor".into(),
            positions: (0..n)
                .map(|i| Vec3::new((i % 8) as f32, 0.0, (i / 8) as f32))
                .collect(),
            normals: vec![Vec3::Y; n],
            radiance: (0..n).map(|i| layers[0][i] + layers[1][i]).collect(),
            emissive: vec![false; n],
            triangles: (0..n as u32 - 9)
                .filter(|i| i % 8 != 7)
                .map(|i| [i, i + 8, i + 1])
                .collect(),
            layers,
        }],
        groups: GROUPS.map(String::from).to_vec(),
        summaries: Vec::new(),
    }
}

#[test]
fn bakes_from_the_crates_own_writer_relight_in_every_format() {
    use radiosity_display::BakeOptions;
    let dir = out_dir("writer");
    let bake = written_bake(64);
    let s = [Vec3::new(0.5, 2.0, 0.0), Vec3::splat(3.0)];
    let expected: Vec<Vec3> = (0..64)
        .map(|i| layer(0, 0, i) * s[0] + layer(0, 1, i) * s[1])
        .collect();
    for (name, ascii) in [
        ("bake.glb", false),
        ("bake.ply", false),
        ("ascii.ply", true),
    ] {
        let (input, output) = (dir.join(name), dir.join(format!("relit-{name}")));
        let options = BakeOptions {
            exposure: Exposure::Ev(-1.0),
            ascii,
        };
        bake.save_with(&input, &options).unwrap();
        let report = relight(
            &input,
            &output,
            &scales(&["Lamp A=0.5,2,0", "sky=3"]),
            &RelightOptions::default(),
        )
        .unwrap();
        assert_eq!(
            (report.vertices, report.exposure_scale),
            (64, 0.5),
            "{name}"
        );
        let relit: Vec<(Vec3, Vec3)> = if name.ends_with(".glb") {
            let (_, a) = read_glb(&output, 0);
            a["_RADIANCE"]
                .iter()
                .copied()
                .zip(a["COLOR_0"].iter().copied())
                .collect()
        } else {
            let text = std::fs::read(&output).unwrap();
            let end = text.windows(11).position(|w| w == b"end_header\n").unwrap() + 11;
            let header = std::str::from_utf8(&text[..end]).unwrap();
            let record = 24 + 3 + 36;
            (0..64)
                .map(|i| {
                    let (l, rgb) = if ascii {
                        let body = std::str::from_utf8(&text[end..]).unwrap();
                        let w: Vec<f32> = body
                            .lines()
                            .nth(i)
                            .unwrap()
                            .split(' ')
                            .map(|t| t.parse().unwrap())
                            .collect();
                        (Vec3::new(w[9], w[10], w[11]), [w[6], w[7], w[8]])
                    } else {
                        let r = &text[end + i * record..end + (i + 1) * record];
                        let f = |k: usize| {
                            f32::from_le_bytes(r[27 + 4 * k..31 + 4 * k].try_into().unwrap())
                        };
                        (
                            Vec3::new(f(0), f(1), f(2)),
                            [r[24], r[25], r[26]].map(f32::from),
                        )
                    };
                    let c = colour(l, 0.5).to_array().map(srgb_u8).map(f32::from);
                    assert_eq!(rgb, c, "{name} vertex {i}");
                    assert!(header.contains("comment radiosity relight"));
                    (l, colour(l, 0.5))
                })
                .collect()
        };
        for (i, (l, c)) in relit.iter().enumerate() {
            let e = expected[i];
            assert!(
                (*l - e).abs().max_element() <= 1e-6 * e.max_element(),
                "{name} {i}: {l} {e}"
            );
            assert!(
                (*c - colour(e, 0.5)).abs().max_element() <= 1e-6,
                "{name} {i}"
            );
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
