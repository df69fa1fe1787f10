//! Every export read back gives the values written: glTF with the gltf crate, PLY and OBJ
//! with small readers written here from the formats' specifications.

use std::path::{Path, PathBuf};

use glam::Vec3;
use radiosity_display::{
    Bake, BakeOptions, BakedObject, Exposure, Image, ImageOptions, Tonemap, srgb_u8,
};

fn out_dir(test: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(test);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Two objects: a lit quad and an emitting triangle far brighter than it.
fn sample_bake() -> Bake {
    Bake {
        objects: vec![
            BakedObject {
                name: "floor".into(),
                positions: vec![
                    Vec3::ZERO,
                    Vec3::X,
                    Vec3::new(1.0, 0.0, -1.0),
                    Vec3::new(0.0, 0.0, -1.0),
                ],
                normals: vec![Vec3::Y; 4],
                radiance: vec![
                    Vec3::new(0.1, 0.2, 0.3),
                    Vec3::new(0.4, 0.5, 0.6),
                    Vec3::new(0.7, 0.8, 0.2),
                    Vec3::new(0.05, 0.0, 0.35),
                ],
                emissive: vec![false; 4],
                triangles: vec![[0, 1, 2], [0, 2, 3]],
                layers: Vec::new(),
            },
            BakedObject {
                name: "lamp shade".into(),
                positions: vec![
                    Vec3::new(0.0, 1.0, 0.0),
                    Vec3::new(0.0, 1.0, -1.0),
                    Vec3::new(1.0, 1.0, 0.0),
                ],
                normals: vec![Vec3::NEG_Y; 3],
                radiance: vec![Vec3::new(17.0, 12.0, 4.0); 3],
                emissive: vec![true; 3],
                triangles: vec![[0, 1, 2]],
                layers: Vec::new(),
            },
        ],
        ..Bake::default()
    }
}

#[test]
fn glb_reads_back_with_the_gltf_crate() {
    let bake = sample_bake();
    let scale = bake.auto_exposure();
    assert!(
        (scale - 1.0 / 0.8).abs() < 1e-6,
        "brightest non-emitting channel is 0.8"
    );
    let path = out_dir("glb").join("bake.glb");
    bake.save(&path).unwrap();
    let (doc, buffers, _) = gltf::import(&path).unwrap();
    let extras = doc.as_json().extras.as_ref().unwrap().get();
    let extras: serde_json::Value = serde_json::from_str(extras).unwrap();
    assert!(
        (extras["radiosity"]["exposure_scale"].as_f64().unwrap() - f64::from(scale)).abs() < 1e-6
    );
    let material = doc.materials().next().unwrap();
    assert!(material.unlit());
    assert_eq!(
        material.pbr_metallic_roughness().base_color_factor(),
        [1.0; 4]
    );
    let nodes: Vec<_> = doc.nodes().collect();
    assert_eq!(nodes.len(), 2);
    for (node, object) in nodes.iter().zip(&bake.objects) {
        assert_eq!(node.name(), Some(object.name.as_str()));
        let mesh = node.mesh().unwrap();
        assert_eq!(mesh.name(), Some(object.name.as_str()));
        let prim = mesh.primitives().next().unwrap();
        let reader = prim.reader(|b| Some(&buffers[b.index()]));
        let positions: Vec<Vec3> = reader.read_positions().unwrap().map(Vec3::from).collect();
        assert_eq!(positions, object.positions);
        let normals: Vec<Vec3> = reader.read_normals().unwrap().map(Vec3::from).collect();
        assert_eq!(normals, object.normals);
        let colours: Vec<Vec3> = reader
            .read_colors(0)
            .unwrap()
            .into_rgb_f32()
            .map(Vec3::from)
            .collect();
        for (c, l) in colours.iter().zip(&object.radiance) {
            assert!((*c - (*l * scale).min(Vec3::ONE)).abs().max_element() < 1e-6);
        }
        let indices: Vec<u32> = reader.read_indices().unwrap().into_u32().collect();
        assert_eq!(
            indices,
            object
                .triangles
                .iter()
                .flatten()
                .copied()
                .collect::<Vec<_>>()
        );
        // The raw radiance attribute.
        let (_, accessor) = prim
            .attributes()
            .find(|(s, _)| matches!(s, gltf::Semantic::Extras(n) if n == "RADIANCE"))
            .expect("a _RADIANCE attribute");
        let view = accessor.view().unwrap();
        let bytes = &buffers[view.buffer().index()][view.offset()..view.offset() + view.length()];
        let raw: Vec<f32> = bytes
            .chunks(4)
            .map(|c| f32::from_le_bytes(c.try_into().unwrap()))
            .collect();
        let expected: Vec<f32> = object.radiance.iter().flat_map(|l| l.to_array()).collect();
        assert_eq!(raw, expected);
    }
}

/// A PLY file's contents: position and normal, colour, radiance per vertex; faces.
type Ply = (Vec<[f32; 6]>, Vec<[u8; 3]>, Vec<[f32; 3]>, Vec<[i32; 3]>);

/// Parses a PLY file as this crate writes it (header, then vertices and faces).
fn read_ply(bytes: &[u8]) -> Ply {
    let end = bytes
        .windows(11)
        .position(|w| w == b"end_header\n")
        .unwrap()
        + 11;
    let header = std::str::from_utf8(&bytes[..end]).unwrap();
    let count = |element: &str| -> usize {
        header
            .lines()
            .find_map(|l| l.strip_prefix(&format!("element {element} ")))
            .unwrap()
            .parse()
            .unwrap()
    };
    let (nv, nf) = (count("vertex"), count("face"));
    let (mut geo, mut rgb, mut rad, mut faces) = (vec![], vec![], vec![], vec![]);
    if header.contains("format ascii 1.0") {
        let body = std::str::from_utf8(&bytes[end..]).unwrap();
        let mut lines = body.lines();
        for _ in 0..nv {
            let t: Vec<&str> = lines.next().unwrap().split(' ').collect();
            let f = |i: usize| t[i].parse::<f32>().unwrap();
            geo.push([f(0), f(1), f(2), f(3), f(4), f(5)]);
            rgb.push([6, 7, 8].map(|i| t[i].parse::<u8>().unwrap()));
            rad.push([f(9), f(10), f(11)]);
        }
        for _ in 0..nf {
            let t: Vec<i32> = lines
                .next()
                .unwrap()
                .split(' ')
                .map(|x| x.parse().unwrap())
                .collect();
            assert_eq!(t[0], 3);
            faces.push([t[1], t[2], t[3]]);
        }
    } else {
        assert!(header.contains("format binary_little_endian 1.0"));
        let mut at = end;
        let f32_at = |at: &mut usize| {
            let v = f32::from_le_bytes(bytes[*at..*at + 4].try_into().unwrap());
            *at += 4;
            v
        };
        for _ in 0..nv {
            let g = [0; 6].map(|_| f32_at(&mut at));
            let c = [bytes[at], bytes[at + 1], bytes[at + 2]];
            at += 3;
            let r = [0; 3].map(|_| f32_at(&mut at));
            geo.push(g);
            rgb.push(c);
            rad.push(r);
        }
        for _ in 0..nf {
            assert_eq!(bytes[at], 3);
            at += 1;
            let i = [0; 3].map(|_| {
                let v = i32::from_le_bytes(bytes[at..at + 4].try_into().unwrap());
                at += 4;
                v
            });
            faces.push(i);
        }
        assert_eq!(at, bytes.len(), "nothing after the faces");
    }
    (geo, rgb, rad, faces)
}

#[test]
fn ply_binary_and_ascii_read_back() {
    let bake = sample_bake();
    let scale = bake.auto_exposure();
    for ascii in [false, true] {
        let path = out_dir(if ascii { "ply_ascii" } else { "ply_binary" }).join("bake.ply");
        bake.save_with(
            &path,
            &BakeOptions {
                exposure: Exposure::Auto,
                ascii,
            },
        )
        .unwrap();
        let (geo, rgb, rad, faces) = read_ply(&std::fs::read(&path).unwrap());
        let all: Vec<(&BakedObject, usize)> = bake
            .objects
            .iter()
            .flat_map(|o| (0..o.positions.len()).map(move |i| (o, i)))
            .collect();
        assert_eq!(geo.len(), all.len());
        for (k, (o, i)) in all.iter().enumerate() {
            assert_eq!(geo[k][..3], o.positions[*i].to_array());
            assert_eq!(geo[k][3..], o.normals[*i].to_array());
            assert_eq!(rad[k], o.radiance[*i].to_array());
            let c = (o.radiance[*i] * scale).min(Vec3::ONE);
            assert_eq!(rgb[k], [srgb_u8(c.x), srgb_u8(c.y), srgb_u8(c.z)]);
        }
        assert_eq!(faces, vec![[0, 1, 2], [0, 2, 3], [4, 5, 6]]);
    }
}

#[test]
fn obj_reads_back_with_colours_and_objects() {
    let bake = sample_bake();
    let path = out_dir("obj").join("bake.obj");
    bake.save_with(
        &path,
        &BakeOptions {
            exposure: Exposure::Ev(-1.0),
            ascii: false,
        },
    )
    .unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(path.with_extension("mtl").exists());
    let objects: Vec<&str> = text.lines().filter_map(|l| l.strip_prefix("o ")).collect();
    assert_eq!(objects, ["floor", "lamp shade"]);
    let vs: Vec<Vec<f32>> = text
        .lines()
        .filter_map(|l| l.strip_prefix("v "))
        .map(|l| l.split(' ').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(vs.len(), 7);
    assert_eq!(vs[1], vec![1.0, 0.0, 0.0, 0.2, 0.25, 0.3]);
    assert_eq!(vs[4][3..], [1.0, 1.0, 1.0], "emitters clamp to white");
    let last_face = text.lines().rfind(|l| l.starts_with("f ")).unwrap();
    assert_eq!(last_face, "f 5//5 6//6 7//7");
}

#[test]
fn unknown_extensions_are_refused_and_leave_nothing() {
    let dir = out_dir("unknown_ext");
    let e = sample_bake()
        .save_with(
            dir.join("bake.fbx"),
            &BakeOptions {
                exposure: Exposure::Ev(0.0),
                ascii: false,
            },
        )
        .unwrap_err();
    assert!(
        e.to_string()
            .contains("bake.fbx: unknown bake format (expected .glb, .ply, .obj)"),
        "{e}"
    );
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0);
}

#[test]
fn a_missing_folder_is_an_error_naming_the_file() {
    let path = out_dir("missing_folder").join("no/such/dir/bake.glb");
    let e = sample_bake()
        .save_with(
            &path,
            &BakeOptions {
                exposure: Exposure::Ev(0.0),
                ascii: false,
            },
        )
        .unwrap_err();
    assert!(e.to_string().contains("bake.glb"), "{e}");
}

#[test]
fn exr_holds_linear_radiance_and_png_is_tone_mapped() {
    let dir = out_dir("images");
    let pixels: Vec<Vec3> = (0..12)
        .map(|i| Vec3::new(i as f32 * 0.1, 2.0, 1e-3))
        .collect();
    let img = Image::new(4, 3, pixels.clone()).unwrap();
    img.save(dir.join("a.exr")).unwrap();
    let back = image::open(dir.join("a.exr")).unwrap().into_rgb32f();
    assert_eq!((back.width(), back.height()), (4, 3));
    for (p, q) in back.pixels().zip(&pixels) {
        assert_eq!(p.0, q.to_array());
    }
    let options = ImageOptions {
        exposure: Exposure::Ev(-1.0),
        tonemap: Tonemap::Clamp,
    };
    img.save_with(dir.join("a.png"), &options).unwrap();
    let png = image::open(dir.join("a.png")).unwrap().into_rgb8();
    for (p, q) in png.pixels().zip(&pixels) {
        let e = (*q * 0.5).min(Vec3::ONE);
        assert_eq!(p.0, [srgb_u8(e.x), srgb_u8(e.y), srgb_u8(e.z)]);
    }
}

/// The Khronos glTF-Validator accepts our .glb with no errors (and, as measured, no warnings).
/// It runs where node and the validator are installed (`npm ci --prefix tools/gltf-validate`,
/// which `.ci/run` does); elsewhere the test says it could not run and passes.
#[test]
fn glb_passes_the_khronos_gltf_validator() {
    let tool = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tools/gltf-validate");
    if !tool.join("node_modules/gltf-validator").exists() {
        eprintln!("gltf-validator not installed (npm ci --prefix tools/gltf-validate): not run");
        return;
    }
    let dir = out_dir("glb_validator");
    let bake = sample_bake();
    let path = dir.join("bake.glb");
    bake.save(&path).unwrap();
    let empty = dir.join("empty.glb");
    Bake::default()
        .save_with(
            &empty,
            &BakeOptions {
                exposure: Exposure::Ev(0.0),
                ascii: false,
            },
        )
        .unwrap();
    let out = match std::process::Command::new("node")
        .arg(tool.join("validate.mjs"))
        .arg(&path)
        .arg(&empty)
        .output()
    {
        Ok(out) => out,
        Err(e) => {
            eprintln!("node not found ({e}): not run");
            return;
        }
    };
    let report = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "validator found errors:\n{report}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        report.contains("bake.glb: 0 error(s), 0 warning(s)"),
        "{report}"
    );
}
