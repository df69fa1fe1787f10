//! Shared test fixtures: the repository's paths, small scene files written on the fly, and
//! (in `reference`) Mitsuba 3's reference numbers with our solution measured the same way.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

pub mod reference;

/// The repository root.
/// A unit square floor at y = 0, counter-clockwise seen from above.
pub const UNIT_FLOOR: [[f32; 3]; 4] = [
    [0.0, 0.0, 0.0],
    [0.0, 0.0, 1.0],
    [1.0, 0.0, 1.0],
    [1.0, 0.0, 0.0],
];

/// A unit square lamp a unit above [`UNIT_FLOOR`], facing down.
pub const UNIT_LAMP: [[f32; 3]; 4] = [
    [0.0, 1.0, 0.0],
    [1.0, 1.0, 0.0],
    [1.0, 1.0, 1.0],
    [0.0, 1.0, 1.0],
];

/// Writes `document` as `{name}.gltf` with `bin` as its one buffer `{name}.bin` in the test's
/// directory (see [`write_files`]); the `.gltf`'s path.
pub fn write_gltf(test: &str, name: &str, mut document: serde_json::Value, bin: &[u8]) -> PathBuf {
    let buffer = format!("{name}.bin");
    document["buffers"] = serde_json::json!([{"uri": buffer, "byteLength": bin.len()}]);
    let json = serde_json::to_vec_pretty(&document).unwrap();
    let gltf = format!("{name}.gltf");
    write_files(test, &[(&gltf, &json), (&buffer, bin)]).join(gltf)
}

/// An 8-bit sRGB value decoded to linear.
pub fn srgb_decode(c: u8) -> f32 {
    let c = f32::from(c) / 255.0;
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

pub fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// A shipped scene, by file name.
pub fn scene_path(name: &str) -> PathBuf {
    repo().join("scenes").join(name)
}

/// Writes `files` (relative path, contents) into a fresh folder under the target directory
/// named after `test`, and returns the folder.
pub fn write_files(test: &str, files: &[(&str, &[u8])]) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(test);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    for (name, contents) in files {
        let path = dir.join(name);
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent).unwrap();
        }
        std::fs::write(path, contents).unwrap();
    }
    dir
}

/// A tiny deterministic generator (xorshift64*) for mutation tests.
pub struct Rng(pub u64);

impl Rng {
    pub fn next_u64(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }

    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }
}

/// An OBJ with one emissive unit square facing +z at z = 0 and a material library, for tests
/// that need a minimal valid scene; `extra` is appended to the OBJ.
pub fn lit_square_obj(extra: &str) -> String {
    format!(
        "mtllib lit.mtl\no square\nusemtl lamp\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n{extra}"
    )
}

/// A glTF of the same emissive unit square as [`lit_square_obj`] (node "square", material
/// "lamp"), its buffer a data URI.
pub const LIT_GLTF: &str = r#"{"asset": {"version": "2.0"}, "scenes": [{"nodes": [0]}],
 "nodes": [{"name": "square", "mesh": 0}],
 "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1, "material": 0}]}],
 "materials": [{"name": "lamp", "emissiveFactor": [1, 1, 1],
                "pbrMetallicRoughness": {"baseColorFactor": [0.5, 0.5, 0.5, 1]}}],
 "accessors": [
  {"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]},
  {"bufferView": 1, "componentType": 5123, "count": 6, "type": "SCALAR"}],
 "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 48}, {"buffer": 0, "byteOffset": 48, "byteLength": 12}],
 "buffers": [{"byteLength": 60, "uri": "data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAACAPwAAgD8AAAAAAAAAAAAAgD8AAAAAAAABAAIAAAACAAMA"}]}"#;

/// The material library [`lit_square_obj`] names.
pub const LIT_MTL: &str = "newmtl lamp\nKd 0.5 0.5 0.5\nKe 1 1 1\n";

/// The Khronos glTF-Validator's report on `files`, asserting that it found no error; `None`
/// (and a note) where node or the validator is not installed (`.ci/run` installs them).
pub fn gltf_validator(files: &[&Path]) -> Option<String> {
    let tool = repo().join("tools/gltf-validate");
    if !tool.join("node_modules/gltf-validator").exists() {
        eprintln!("gltf-validator not installed (npm ci --prefix tools/gltf-validate): not run");
        return None;
    }
    let out = match std::process::Command::new("node")
        .arg(tool.join("validate.mjs"))
        .args(files)
        .output()
    {
        Ok(out) => out,
        Err(e) => {
            eprintln!("node not found ({e}): not run");
            return None;
        }
    };
    let report = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(out.status.success(), "validator found errors:\n{report}");
    Some(report)
}

/// The float VEC3 attribute `name` of a glTF primitive, if it has it.
pub fn vec3_attribute(
    primitive: &gltf::Primitive<'_>,
    buffers: &[gltf::buffer::Data],
    name: &str,
) -> Option<Vec<glam::Vec3>> {
    let (_, accessor) = primitive
        .attributes()
        .find(|(s, _)| s.to_string() == name)?;
    let view = accessor.view()?;
    let data = &buffers[view.buffer().index()];
    let start = view.offset() + accessor.offset();
    Some(
        (0..accessor.count())
            .map(|i| {
                let f = |k: usize| {
                    let at = start + i * 12 + 4 * k;
                    f32::from_le_bytes(data[at..at + 4].try_into().unwrap())
                };
                glam::Vec3::new(f(0), f(1), f(2))
            })
            .collect(),
    )
}
