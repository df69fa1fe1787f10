//! glTF 2.0 input: a Khronos sample, and small files written here that each exercise one part
//! of the format (node transforms, primitive modes, materials and textures, lights, cameras,
//! required extensions) or one way a file can be broken, against what the specification says
//! they contain.

use std::path::{Path, PathBuf};

use glam::{Vec2, Vec3};
use radiosity_scene::{Error, LightKind, Scene, Warning, Wrap};
use serde_json::{Value, json};

/// A fresh folder for one test's files.
fn dir(test: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("gltf")
        .join(test);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// A binary buffer under construction, with its buffer views and accessors.
#[derive(Default)]
struct Bin {
    bytes: Vec<u8>,
    views: Vec<Value>,
    accessors: Vec<Value>,
}

impl Bin {
    /// Appends `data` as a buffer view of its own; returns the view's index.
    fn view(&mut self, data: &[u8]) -> usize {
        while !self.bytes.len().is_multiple_of(4) {
            self.bytes.push(0);
        }
        self.views
            .push(json!({"buffer": 0, "byteOffset": self.bytes.len(), "byteLength": data.len()}));
        self.bytes.extend_from_slice(data);
        self.views.len() - 1
    }

    fn push(&mut self, data: &[u8], accessor: Value) -> usize {
        let view = self.view(data);
        let mut accessor = accessor;
        accessor["bufferView"] = json!(view);
        self.accessors.push(accessor);
        self.accessors.len() - 1
    }

    fn vec3(&mut self, v: &[[f32; 3]]) -> usize {
        let data: Vec<u8> = v.iter().flatten().flat_map(|x| x.to_le_bytes()).collect();
        // POSITION accessors must give their bounds (f32::min and max skip a NaN).
        let bound = |f: fn(f32, f32) -> f32| -> Vec<f32> {
            (0..3)
                .map(|c| v.iter().map(|p| p[c]).reduce(f).unwrap())
                .collect()
        };
        let (min, max) = (bound(f32::min), bound(f32::max));
        self.push(
            &data,
            json!({"componentType": 5126, "count": v.len(), "type": "VEC3", "min": min, "max": max}),
        )
    }

    fn indices(&mut self, i: &[u16]) -> usize {
        let data: Vec<u8> = i.iter().flat_map(|x| x.to_le_bytes()).collect();
        self.push(
            &data,
            json!({"componentType": 5123, "count": i.len(), "type": "SCALAR"}),
        )
    }

    /// Writes `doc` (given its meshes, nodes … ) with this buffer as `name.bin` beside it.
    fn write(self, dir: &Path, name: &str, mut doc: Value) -> PathBuf {
        doc["asset"] = json!({"version": "2.0"});
        doc["buffers"] = json!([{"byteLength": self.bytes.len(), "uri": format!("{name}.bin")}]);
        doc["bufferViews"] = json!(self.views);
        doc["accessors"] = json!(self.accessors);
        std::fs::write(dir.join(format!("{name}.bin")), &self.bytes).unwrap();
        let path = dir.join(format!("{name}.gltf"));
        std::fs::write(&path, doc.to_string()).unwrap();
        path
    }
}

/// An emissive material, so that a file with nothing else loads.
fn lamp() -> Value {
    json!({"name": "lamp", "emissiveFactor": [1, 1, 1],
           "pbrMetallicRoughness": {"baseColorFactor": [0.5, 0.5, 0.5, 1]}})
}

/// A unit square in the xy plane facing +z: positions and two triangles.
fn square(bin: &mut Bin) -> (usize, usize) {
    let p = bin.vec3(&[
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [1.0, 1.0, 0.0],
        [0.0, 1.0, 0.0],
    ]);
    let i = bin.indices(&[0, 1, 2, 0, 2, 3]);
    (p, i)
}

fn load_err(path: &Path) -> String {
    match Scene::load(path) {
        Ok(_) => panic!("{} should not load", path.display()),
        Err(e) => e.to_string(),
    }
}

/// A Khronos sample of `tests/data/gltf/khronos`, which has no light: a JSON scene names it, as
/// it names OBJ files, and adds a point light at `light`. Returns the scene and the sample's path.
fn khronos_sample(name: &str, light: [f32; 3]) -> (Scene, PathBuf) {
    let sample = repo().join(format!("tests/data/gltf/khronos/{name}.gltf"));
    let d = dir(&format!("khronos_{name}"));
    let scene_json = json!({
        "objects": [{"gltf": sample.to_str().unwrap()}],
        "lights": [{"type": "point", "position": light, "intensity": [1, 1, 1]}]
    });
    std::fs::write(d.join("scene.json"), scene_json.to_string()).unwrap();
    (Scene::load(d.join("scene.json")).unwrap(), sample)
}

#[test]
fn khronos_box_is_twelve_outward_triangles_of_its_red() {
    let (scene, _) = khronos_sample("Box", [0.0, 3.0, 0.0]);
    assert!(scene.warnings.is_empty(), "{:?}", scene.warnings);
    assert_eq!(scene.objects.len(), 1);
    // The nodes have no names: the object is named after the mesh.
    let object = &scene.objects[0];
    assert_eq!(object.name, "Mesh");
    assert_eq!(object.polygons.len(), 12);
    assert!((object.area() - 6.0).abs() < 1e-5);
    for p in &object.polygons {
        // The parent node turns the box (−90° about x); every face still faces outwards, and
        // the file's normals agree with the winding.
        assert!(p.normal().dot(p.centroid()) > 0.0);
        let n = p.normals.as_ref().unwrap();
        assert!(n.iter().all(|n| n.dot(p.normal()) > 0.999));
        assert!(
            p.vertices
                .iter()
                .all(|v| v.abs().max_element() <= 0.5 + 1e-6)
        );
    }
    let red = scene.material(object.polygons[0].material);
    assert_eq!(red.reflectance, Vec3::new(0.8, 0.0, 0.0));
    assert!(!red.two_sided);
}

#[test]
fn khronos_mesh_primitive_modes_give_its_documented_triangles() {
    // Seven meshes over one regular hexagon (circumradius 1), one per mode: the triangle list
    // has 6 triangles, the strip [2, 3, 1, 4, 6, 5] 4, the fan [0, 1, …, 6, 1] 6, each
    // covering the hexagon; points, lines, line loop and line strip have no area.
    let (scene, modes) = khronos_sample("MeshPrimitiveModes", [0.0, 0.0, 3.0]);
    let counts: Vec<(&str, usize)> = scene
        .objects
        .iter()
        .map(|o| (o.name.as_str(), o.polygons.len()))
        .collect();
    assert_eq!(
        counts,
        [
            ("mesh with TRIANGLES", 6),
            ("mesh with GL_TRIANGLE_STRIP", 4),
            ("mesh with GL_TRIANGLE_FAN", 6)
        ]
    );
    let hexagon = 6.0 * 0.5 * 0.866 * 1.0;
    for o in &scene.objects {
        assert!(
            (o.area() - hexagon).abs() < 1e-5,
            "{}: {}",
            o.name,
            o.area()
        );
        assert!(
            o.polygons.iter().all(|p| p.normal().z > 0.999),
            "{}",
            o.name
        );
    }
    assert_eq!(
        scene.warnings,
        [Warning::GltfIgnoredPrimitives {
            path: modes,
            count: 4
        }]
    );
}

#[test]
fn strips_and_fans_give_the_triangles_the_specification_defines() {
    let d = dir("modes");
    let mut bin = Bin::default();
    // A strip of 6 vertices along x (4 triangles) and a fan of 6 around the origin (4
    // triangles), all in the plane z = 0 and wound to face +z, and 3 plain triangles' worth
    // of vertices without indices.
    let strip = bin.vec3(&[
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 0.0],
        [1.0, 1.0, 0.0],
        [1.0, 0.0, 0.0],
        [2.0, 1.0, 0.0],
        [2.0, 0.0, 0.0],
    ]);
    let strip = json!({"attributes": {"POSITION": strip}, "mode": 5, "material": 0});
    let fan_positions: Vec<[f32; 3]> = std::iter::once([0.0, 0.0, 0.0])
        .chain((0..5).map(|k| {
            let a = (k as f32) * 0.5;
            [a.cos(), a.sin(), 0.0]
        }))
        .collect();
    let fan = bin.vec3(&fan_positions);
    let fan_indices = bin.indices(&[0, 1, 2, 3, 4, 5]);
    let fan =
        json!({"attributes": {"POSITION": fan}, "indices": fan_indices, "mode": 6, "material": 0});
    let tris = bin.vec3(&[
        [5.0, 0.0, 0.0],
        [6.0, 0.0, 0.0],
        [5.0, 1.0, 0.0],
        [7.0, 0.0, 0.0],
        [8.0, 0.0, 0.0],
        [7.0, 1.0, 0.0],
    ]);
    let tris = json!({"attributes": {"POSITION": tris}, "material": 0});
    let points = json!({"attributes": {"POSITION": 0}, "mode": 0});
    let lines = json!({"attributes": {"POSITION": 0}, "mode": 1});
    let line_strip = json!({"attributes": {"POSITION": 0}, "mode": 3});
    let path = bin.write(
        &d,
        "modes",
        json!({
            "scenes": [{"nodes": [0]}],
            "nodes": [{"name": "modes", "mesh": 0}],
            "meshes": [{"primitives": [strip, fan, tris, points, lines, line_strip]}],
            "materials": [lamp()],
        }),
    );
    let scene = Scene::load(&path).unwrap();
    let object = &scene.objects[0];
    assert_eq!(object.polygons.len(), 4 + 4 + 2);
    for p in &object.polygons {
        assert!(p.normal().z > 0.999, "{:?}", p.vertices);
    }
    let fan_area: f64 = (0..4).map(|_| 0.5 * 0.5f64.sin()).sum();
    assert!((object.area() - (2.0 + fan_area + 1.0)).abs() < 1e-5);
    assert_eq!(
        scene.warnings,
        [Warning::GltfIgnoredPrimitives {
            path: path.clone(),
            count: 3
        }]
    );
}

#[test]
fn nodes_compose_down_the_tree_and_each_instance_is_an_object() {
    let d = dir("nodes");
    let mut bin = Bin::default();
    let (p, i) = square(&mut bin);
    let half_turn_about_y = [0.0, 1.0, 0.0, 0.0];
    let path = bin.write(
        &d,
        "nodes",
        json!({
            "scene": 1,
            "scenes": [{"nodes": [3]}, {"nodes": [0, 2, 4]}],
            "nodes": [
                {"name": "parent", "translation": [10, 0, 0], "scale": [2, 2, 2], "children": [1]},
                {"name": "tile", "mesh": 0, "translation": [0, 0, 1], "rotation": half_turn_about_y},
                {"name": "tile", "mesh": 0,
                 "matrix": [-1, 0, 0, 0,  0, 1, 0, 0,  0, 0, 1, 0,  0, 0, 0, 1]},
                {"name": "not in the default scene", "mesh": 0},
                {"mesh": 0, "translation": [0, 5, 0]}
            ],
            "meshes": [{"name": "square", "primitives": [{"attributes": {"POSITION": p}, "indices": i, "material": 0}]}],
            "materials": [lamp()],
        }),
    );
    let scene = Scene::load(&path).unwrap();
    let names: Vec<&str> = scene.objects.iter().map(|o| o.name.as_str()).collect();
    // Instances are objects of their own; a repeated name gets a suffix; an unnamed node
    // takes its mesh's name.
    assert_eq!(names, ["tile", "tile.1", "square"]);
    let object = |k: usize| &scene.objects[k];
    // parent · tile: scaled by 2, turned half about y, moved 1 along z then 10 along x.
    assert!((object(0).area() - 4.0).abs() < 1e-5);
    for p in &object(0).polygons {
        assert!(p.normal().z < -0.999);
        for v in &p.vertices {
            assert!((v.z - 2.0).abs() < 1e-5 && v.x <= 10.0 + 1e-5 && v.x >= 8.0 - 1e-5);
        }
    }
    // Mirrored in x: still facing +z (the winding is restored), on the negative side.
    for p in &object(1).polygons {
        assert!(p.normal().z > 0.999);
        assert!(p.vertices.iter().all(|v| v.x <= 0.0));
    }
    assert!(object(2).polygons[0].vertices.iter().all(|v| v.y >= 5.0));
}

/// A 2×2 sRGB PNG: red, green on the top row; blue, white below.
const PNG_2X2: &str = "data:image/png;base64,iVBORw0KGgoAAAANSUhEUgAAAAIAAAACCAIAAAD91JpzAAAAEklEQVR4nGP4z8DAAMIM/4EAAB/uBfsL2WiLAAAAAElFTkSuQmCC";

#[test]
fn materials_read_factors_strength_sides_textures_and_the_default() {
    let d = dir("materials");
    let mut bin = Bin::default();
    let (p, i) = square(&mut bin);
    // Normalized unsigned-byte texture coordinates: 255 reads as 1.
    let uv = bin.push(
        &[0, 0, 255, 0, 255, 255, 0, 255],
        json!({"componentType": 5121, "normalized": true, "count": 4, "type": "VEC2"}),
    );
    let prim = |m: Option<usize>| {
        let mut v = json!({"attributes": {"POSITION": p, "TEXCOORD_0": uv}, "indices": i});
        if let Some(m) = m {
            v["material"] = json!(m);
        }
        v
    };
    let mesh = |m: Option<usize>| json!({"primitives": [prim(m)]});
    let path = bin.write(
        &d,
        "materials",
        json!({
            "extensionsUsed": ["KHR_materials_emissive_strength", "KHR_materials_unlit"],
            "scenes": [{"nodes": [0, 1, 2, 3, 4]}],
            "nodes": [
                {"name": "lamp", "mesh": 0},
                {"name": "white", "mesh": 1, "translation": [2, 0, 0]},
                {"name": "textured", "mesh": 2, "translation": [4, 0, 0]},
                {"name": "plain", "mesh": 3, "translation": [6, 0, 0]},
                {"name": "missing", "mesh": 4, "translation": [8, 0, 0]}
            ],
            "meshes": [mesh(Some(0)), mesh(Some(1)), mesh(Some(2)), mesh(None), mesh(Some(3))],
            "materials": [
                {"name": "lamp", "emissiveFactor": [1, 0.5, 0.25], "doubleSided": true,
                 "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": 4}},
                 "pbrMetallicRoughness": {"baseColorFactor": [0.2, 0.3, 0.4, 1]}},
                {"name": "white", "extensions": {"KHR_materials_unlit": {}}},
                {"name": "textured", "pbrMetallicRoughness": {"baseColorTexture": {"index": 0}},
                 "emissiveTexture": {"index": 1}, "emissiveFactor": [0, 0, 0]},
                {"name": "missing", "pbrMetallicRoughness": {"baseColorFactor": [0.5, 0.5, 0.5, 1],
                 "baseColorTexture": {"index": 2}}}
            ],
            "textures": [{"source": 0, "sampler": 0}, {"source": 0}, {"source": 1}],
            "samplers": [{"wrapS": 33071, "wrapT": 33648}],
            "images": [{"uri": PNG_2X2}, {"uri": "no%20such.png"}]
        }),
    );
    let scene = Scene::load(&path).unwrap();
    let material = |object: &str| {
        let o = scene.objects.iter().find(|o| o.name == object).unwrap();
        scene.material(o.polygons[0].material)
    };
    let lamp = material("lamp");
    assert_eq!(lamp.emission, Vec3::new(4.0, 2.0, 1.0));
    assert_eq!(lamp.reflectance, Vec3::new(0.2, 0.3, 0.4));
    assert!(lamp.two_sided);
    // The default baseColorFactor, 1, without a texture: just below 1, with a warning.
    let white = material("white");
    assert_eq!(
        white.reflectance,
        Vec3::splat(radiosity_scene::MAX_REFLECTANCE)
    );
    let textured = material("textured");
    let texture = textured.reflectance_texture.as_ref().unwrap();
    assert_eq!((texture.width, texture.height), (2, 2));
    assert_eq!(texture.texels[0], Vec3::new(1.0, 0.0, 0.0));
    assert_eq!(texture.texels[2], Vec3::new(0.0, 0.0, 1.0));
    assert_eq!(texture.texels[3], Vec3::ONE);
    assert_eq!(
        (texture.wrap_u, texture.wrap_v),
        (Wrap::ClampToEdge, Wrap::MirroredRepeat)
    );
    let emission = textured.emission_texture.as_ref().unwrap();
    assert_eq!(
        (emission.wrap_u, emission.wrap_v),
        (Wrap::Repeat, Wrap::Repeat)
    );
    // With a texture, the factor 1 is the format's default multiplier: no warning for it.
    assert_eq!(
        textured.reflectance,
        Vec3::splat(radiosity_scene::MAX_REFLECTANCE)
    );
    let o = scene.objects.iter().find(|o| o.name == "textured").unwrap();
    let uvs = o.polygons[0].uvs.as_ref().unwrap();
    assert_eq!(uvs.as_slice(), [Vec2::ZERO, Vec2::X, Vec2::ONE]);
    // No material: the default grey, as OBJ faces without one get.
    assert_eq!(material("plain").name, "default");
    assert_eq!(material("plain").reflectance, Vec3::splat(0.5));
    // The missing image: the factor alone.
    let missing = material("missing");
    assert!(missing.reflectance_texture.is_none());
    assert_eq!(missing.reflectance, Vec3::splat(0.5));
    let kinds: Vec<String> = scene.warnings.iter().map(|w| w.to_string()).collect();
    assert_eq!(scene.warnings.len(), 3, "{kinds:?}");
    assert!(scene.warnings.iter().any(|w| matches!(w,
        Warning::GltfReflectanceClamped { n_materials: 1, first, .. } if first == "white")));
    assert!(
        scene
            .warnings
            .iter()
            .any(|w| matches!(w, Warning::GltfUnlitAsDiffuse { n_materials: 1, .. }))
    );
    assert!(scene.warnings.iter().any(|w| matches!(w,
        Warning::MissingTextures { files, first }
            if files.len() == 1 && files[0].0 == d.join("no such.png")
                && first.file.ends_with("materials.gltf"))));
}

/// The sRGB transfer function's inverse (IEC 61966-2-1) of a 16-bit value, in f64.
fn srgb16_to_linear(v: u16) -> f64 {
    let c = f64::from(v) / 65535.0;
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// Standard base64 with padding (RFC 4648), for a data URI.
fn base64(bytes: &[u8]) -> String {
    const ALPHABET: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::new();
    for chunk in bytes.chunks(3) {
        let b = [
            chunk[0],
            *chunk.get(1).unwrap_or(&0),
            *chunk.get(2).unwrap_or(&0),
        ];
        let n = u32::from(b[0]) << 16 | u32::from(b[1]) << 8 | u32::from(b[2]);
        for k in 0..4 {
            if k <= chunk.len() {
                out.push(ALPHABET[(n >> (18 - 6 * k) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

#[test]
fn sixteen_bit_images_decode_at_full_precision_wherever_the_file_keeps_them() {
    let d = dir("sixteen_bit");
    // 2 × 1 RGB texels whose low bytes matter: read by the high byte alone, 0x00ff would be 0
    // and 0x1234 0.7% darker.
    let values: [u16; 6] = [0x1234, 0x00ff, 0x8001, 0xfedc, 0x0000, 0xffff];
    let mut png = Vec::new();
    image::ImageBuffer::<image::Rgb<u16>, _>::from_raw(2, 1, values.to_vec())
        .unwrap()
        .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
        .unwrap();
    std::fs::write(d.join("sixteen bit.png"), &png).unwrap();
    let mut bin = Bin::default();
    let (p, i) = square(&mut bin);
    let uv = bin.push(
        &[0, 0, 255, 0, 255, 255, 0, 255],
        json!({"componentType": 5121, "normalized": true, "count": 4, "type": "VEC2"}),
    );
    let view = bin.view(&png);
    let prim = |m: usize| {
        json!({"primitives": [{"attributes": {"POSITION": p, "TEXCOORD_0": uv}, "indices": i,
                               "material": m}]})
    };
    let path = bin.write(
        &d,
        "sixteen_bit",
        json!({
            "scenes": [{"nodes": [0, 1, 2]}],
            "nodes": [
                {"name": "file", "mesh": 0},
                {"name": "data", "mesh": 1, "translation": [2, 0, 0]},
                {"name": "view", "mesh": 2, "translation": [4, 0, 0]}
            ],
            "meshes": [prim(0), prim(1), prim(2)],
            "materials": [
                {"name": "file", "pbrMetallicRoughness": {"baseColorTexture": {"index": 0}},
                 "emissiveTexture": {"index": 0}, "emissiveFactor": [1, 1, 1]},
                {"name": "data", "pbrMetallicRoughness": {"baseColorTexture": {"index": 1}}},
                {"name": "view", "pbrMetallicRoughness": {"baseColorTexture": {"index": 2}}}
            ],
            "textures": [{"source": 0}, {"source": 1}, {"source": 2}],
            "images": [
                {"uri": "sixteen%20bit.png"},
                {"uri": format!("data:image/png;base64,{}", base64(&png))},
                {"bufferView": view, "mimeType": "image/png"}
            ]
        }),
    );
    let scene = Scene::load(&path).unwrap();
    assert!(
        !scene
            .warnings
            .iter()
            .any(|w| matches!(w, Warning::MissingTextures { .. })),
        "{:?}",
        scene.warnings
    );
    let exact: Vec<f64> = values.iter().map(|&v| srgb16_to_linear(v)).collect();
    for name in ["file", "data", "view"] {
        let m = scene.materials.iter().find(|m| m.name == name).unwrap();
        let t = m.reflectance_texture.as_ref().unwrap();
        assert_eq!((t.width, t.height), (2, 1));
        for (k, &e) in exact.iter().enumerate() {
            let got = f64::from(t.texels[k / 3][k % 3]);
            assert!(
                (got - e).abs() <= 1e-7 + 1e-6 * e,
                "{name} {k}: {got} against {e}"
            );
        }
    }
    // The emissive texture decodes as sRGB too, and the one image is decoded once.
    let file = scene.materials.iter().find(|m| m.name == "file").unwrap();
    let (base, emissive) = (
        file.reflectance_texture.as_ref().unwrap(),
        file.emission_texture.as_ref().unwrap(),
    );
    assert!(std::sync::Arc::ptr_eq(base, emissive));
}

#[test]
fn lights_and_camera_come_from_their_nodes_in_radiometric_units() {
    let d = dir("lights");
    let mut bin = Bin::default();
    let (p, i) = square(&mut bin);
    // A quarter turn about x takes −z to −y: pointing down.
    let s = std::f32::consts::FRAC_1_SQRT_2;
    let down = [-s, 0.0, 0.0, s];
    let path = bin.write(
        &d,
        "lights",
        json!({
            "extensionsUsed": ["KHR_lights_punctual"],
            "extensionsRequired": ["KHR_lights_punctual"],
            "extensions": {"KHR_lights_punctual": {"lights": [
                {"type": "point", "name": "bulb", "color": [1, 0.5, 0], "intensity": 683, "range": 10},
                {"type": "spot", "intensity": 1366,
                 "spot": {"innerConeAngle": 0.25, "outerConeAngle": 0.5}},
                {"type": "directional", "intensity": 6830}
            ]}},
            "scenes": [{"nodes": [0, 1, 2, 3, 4, 5, 6]}],
            "nodes": [
                {"name": "floor", "mesh": 0},
                {"translation": [1, 2, 3], "extensions": {"KHR_lights_punctual": {"light": 0}}},
                {"name": "spot node", "translation": [0, 4, 0], "rotation": down,
                 "extensions": {"KHR_lights_punctual": {"light": 1}}},
                {"rotation": down, "extensions": {"KHR_lights_punctual": {"light": 2}}},
                {"camera": 0},
                {"camera": 1, "translation": [0, 1, 5]},
                {"camera": 2}
            ],
            "cameras": [
                {"type": "orthographic", "orthographic": {"xmag": 1, "ymag": 1, "zfar": 10, "znear": 0.1}},
                {"type": "perspective", "perspective": {"yfov": 0.5, "aspectRatio": 2, "znear": 0.1}},
                {"type": "perspective", "perspective": {"yfov": 1.0, "znear": 0.1}}
            ],
            "meshes": [{"primitives": [{"attributes": {"POSITION": p}, "indices": i}]}],
        }),
    );
    let scene = Scene::load(&path).unwrap();
    assert_eq!(scene.lights.len(), 3);
    assert_eq!(scene.lights[0].name, "bulb");
    assert_eq!(
        scene.lights[0].kind,
        LightKind::Point {
            position: Vec3::new(1.0, 2.0, 3.0),
            intensity: Vec3::new(1.0, 0.5, 0.0)
        }
    );
    assert_eq!(scene.lights[1].name, "spot node");
    let LightKind::Spot {
        position,
        direction,
        inner_angle_deg,
        outer_angle_deg,
        intensity,
    } = scene.lights[1].kind
    else {
        panic!("{:?}", scene.lights[1]);
    };
    assert_eq!(position, Vec3::new(0.0, 4.0, 0.0));
    assert!((direction - Vec3::NEG_Y).length() < 1e-6);
    assert!((inner_angle_deg - 0.25f32.to_degrees()).abs() < 1e-4);
    assert!((outer_angle_deg - 0.5f32.to_degrees()).abs() < 1e-4);
    assert_eq!(intensity, Vec3::splat(2.0));
    let LightKind::Directional {
        direction,
        irradiance,
    } = scene.lights[2].kind
    else {
        panic!("{:?}", scene.lights[2]);
    };
    assert!((direction - Vec3::NEG_Y).length() < 1e-6);
    assert_eq!(irradiance, Vec3::splat(10.0));
    // The first perspective camera; the orthographic one before it is skipped.
    let c = scene.camera;
    assert_eq!(c.position, Vec3::new(0.0, 1.0, 5.0));
    assert!(
        (c.target - c.position)
            .normalize()
            .abs_diff_eq(Vec3::NEG_Z, 1e-6)
    );
    assert_eq!(c.up, Vec3::Y);
    assert!((c.fov_y_deg - 0.5f32.to_degrees()).abs() < 1e-4);
    assert_eq!((c.width, c.height), (512, 256));
    assert_eq!(scene.warnings.len(), 2, "{:?}", scene.warnings);
    assert!(
        scene
            .warnings
            .iter()
            .any(|w| matches!(w, Warning::GltfLightRangeIgnored { n_lights: 1, .. }))
    );
    assert!(
        scene
            .warnings
            .iter()
            .any(|w| matches!(w, Warning::GltfOrthographicCameras { n_cameras: 1, .. }))
    );
}

#[test]
fn lights_and_emissive_materials_are_light_groups_under_their_names() {
    let d = dir("groups");
    let mut bin = Bin::default();
    let (p, i) = square(&mut bin);
    let path = bin.write(
        &d,
        "groups",
        json!({
            "extensionsUsed": ["KHR_lights_punctual"],
            "extensions": {"KHR_lights_punctual": {"lights": [
                {"type": "point", "name": "bulb", "intensity": 683}
            ]}},
            "scenes": [{"nodes": [0, 1, 2]}],
            "nodes": [
                {"name": "panel", "mesh": 0},
                {"name": "strip", "mesh": 1, "translation": [0, 0, 1]},
                {"translation": [0.5, 0.5, 2], "extensions": {"KHR_lights_punctual": {"light": 0}}}
            ],
            "materials": [lamp(), {"name": "glow", "emissiveFactor": [0.5, 0.5, 0.5]}],
            "meshes": [
                {"primitives": [{"attributes": {"POSITION": p}, "indices": i, "material": 0}]},
                {"primitives": [{"attributes": {"POSITION": p}, "indices": i, "material": 1}]}
            ],
        }),
    );
    let mut scene = Scene::load(&path).unwrap();
    // The file names no group: none are kept unless asked for.
    assert!(scene.group_names().is_empty());
    scene.solver.groups = radiosity_scene::Grouping::Lights;
    assert_eq!(scene.group_names(), ["bulb", "lamp", "glow"]);
}

#[test]
fn required_extensions_we_do_not_read_are_refused_by_name() {
    let d = dir("extensions");
    for extension in [
        "KHR_draco_mesh_compression",
        "EXT_meshopt_compression",
        "KHR_mesh_quantization",
        "EXT_made_up",
    ] {
        let mut bin = Bin::default();
        let (p, i) = square(&mut bin);
        let path = bin.write(
            &d,
            extension,
            json!({
                "extensionsUsed": [extension],
                "extensionsRequired": [extension],
                "scenes": [{"nodes": [0]}],
                "nodes": [{"mesh": 0}],
                "meshes": [{"primitives": [{"attributes": {"POSITION": p}, "indices": i, "material": 0}]}],
                "materials": [lamp()],
            }),
        );
        let err = Scene::load(&path).unwrap_err();
        assert!(
            matches!(&err, Error::UnsupportedGltfExtension { extension: e, .. } if e == extension),
            "{err}"
        );
        let message = err.to_string();
        assert!(
            message.contains(extension) && message.contains(&*path.to_string_lossy()),
            "{message}"
        );
    }
}

#[test]
fn broken_files_are_errors_naming_the_file_and_the_part() {
    let d = dir("broken");
    let doc = |bin: &mut Bin, x: f32, indices: &[u16]| {
        let p = bin.vec3(&[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [x, 1.0, 0.0]]);
        let i = bin.indices(indices);
        json!({
            "scenes": [{"nodes": [0]}],
            "nodes": [{"mesh": 0}],
            "meshes": [{"primitives": [{"attributes": {"POSITION": p}, "indices": i, "material": 0}]}],
            "materials": [lamp()],
        })
    };
    // An index past the vertices.
    let mut bin = Bin::default();
    let json = doc(&mut bin, 0.0, &[0, 1, 7]);
    let path = bin.write(&d, "index", json);
    let message = load_err(&path);
    assert!(
        message.contains("index.gltf") && message.contains("mesh 0, primitive 0"),
        "{message}"
    );
    assert!(
        message.contains("accessor 1 (indices): index 7"),
        "{message}"
    );
    // A NaN coordinate.
    let mut bin = Bin::default();
    let json = doc(&mut bin, f32::NAN, &[0, 1, 2]);
    let path = bin.write(&d, "nan", json);
    let message = load_err(&path);
    assert!(
        message.contains("nan.gltf") && message.contains("accessor 0 (POSITION): vertex 2"),
        "{message}"
    );
    // The .bin missing.
    std::fs::remove_file(d.join("nan.bin")).unwrap();
    let message = load_err(&path);
    assert!(
        message.contains("nan.gltf") && message.contains("buffer 0") && message.contains("nan.bin"),
        "{message}"
    );
    // The valid file changed in one place each: an accessor that runs past its buffer view, a
    // view past its buffer, a dangling index (the gltf crate's validation finds it), a node
    // that is its own ancestor.
    let mut bin = Bin::default();
    let json = doc(&mut bin, 0.0, &[0, 1, 2]);
    let valid = bin.write(&d, "valid", json);
    Scene::load(&valid).unwrap();
    let text = std::fs::read_to_string(&valid).unwrap();
    let cases: [(&str, &str, Value, [&str; 2]); 4] = [
        (
            "long",
            "/accessors/0/count",
            json!(1000),
            ["accessor 0", "buffer view 0"],
        ),
        (
            "view",
            "/bufferViews/1/byteLength",
            json!(1 << 20),
            ["buffer view 1", "runs past"],
        ),
        (
            "dangling",
            "/meshes/0/primitives/0/indices",
            json!(9),
            ["indices", "invalid glTF"],
        ),
        (
            "cycle",
            "/nodes",
            json!([{"children": [1]}, {"mesh": 0, "children": [0]}]),
            ["node 0", "cycle"],
        ),
    ];
    for (name, pointer, value, needles) in cases {
        let mut v: Value = serde_json::from_str(&text).unwrap();
        *v.pointer_mut(pointer).unwrap() = value;
        let path = d.join(format!("{name}.gltf"));
        std::fs::write(&path, v.to_string()).unwrap();
        let message = load_err(&path);
        assert!(message.contains(&format!("{name}.gltf")), "{message}");
        for needle in needles {
            assert!(message.contains(needle), "{name}: {message}");
        }
    }
    // Not glTF at all.
    std::fs::write(d.join("text.glb"), "hello").unwrap();
    assert!(load_err(&d.join("text.glb")).contains("text.glb"));
}

#[test]
fn truncated_and_mutated_glb_files_are_errors_not_panics() {
    let d = dir("truncated");
    let bytes = std::fs::read(repo().join("tests/data/gltf/cornell_box_triangles.glb")).unwrap();
    for len in [0, 4, 12, 19, 20, 100, bytes.len() / 2, bytes.len() - 1] {
        let path = d.join(format!("cut{len}.glb"));
        std::fs::write(&path, &bytes[..len]).unwrap();
        let message = load_err(&path);
        assert!(message.contains(&format!("cut{len}.glb")), "{message}");
    }
    // Random byte changes: each loads or is refused, none panics.
    let mut state = 0x9e37_79b9_7f4a_7c15u64;
    let mut next = move || {
        state ^= state >> 12;
        state ^= state << 25;
        state ^= state >> 27;
        state.wrapping_mul(0x2545_f491_4f6c_dd1d)
    };
    let path = d.join("mutated.glb");
    for _ in 0..300 {
        let mut m = bytes.clone();
        for _ in 0..1 + next() % 4 {
            let at = (next() % m.len() as u64) as usize;
            m[at] = next() as u8;
        }
        std::fs::write(&path, &m).unwrap();
        let _ = Scene::load(&path);
    }
}

#[test]
fn a_json_scene_places_a_gltf_overrides_its_materials_and_keeps_its_own_camera() {
    let d = dir("json");
    let mut bin = Bin::default();
    let (p, i) = square(&mut bin);
    bin.write(
        &d,
        "lit",
        json!({
            "scenes": [{"nodes": [0, 1]}],
            "nodes": [{"name": "square", "mesh": 0}, {"camera": 0, "translation": [0, 0, 3]}],
            "cameras": [{"type": "perspective", "perspective": {"yfov": 0.7, "znear": 0.1}}],
            "meshes": [{"primitives": [{"attributes": {"POSITION": p}, "indices": i, "material": 0}]}],
            "materials": [lamp()],
        }),
    );
    // A byte-order mark before the JSON, as some Windows tools write, is read past.
    let mut bom = b"\xEF\xBB\xBF".to_vec();
    bom.extend(std::fs::read(d.join("lit.gltf")).unwrap());
    std::fs::write(d.join("bom.gltf"), bom).unwrap();
    assert_eq!(Scene::load(d.join("bom.gltf")).unwrap().n_polygons(), 2);
    let write = |name: &str, v: Value| {
        std::fs::write(d.join(name), v.to_string()).unwrap();
        d.join(name)
    };
    let moved = write(
        "moved.json",
        json!({"objects": [{"gltf": "lit.gltf", "transform": {"translate": [0, 0, -1]},
                            "materials": {"lamp": {"emission": [2, 2, 2]}}}]}),
    );
    let scene = Scene::load(&moved).unwrap();
    assert!(
        scene.objects[0].polygons[0]
            .vertices
            .iter()
            .all(|v| v.z == -1.0)
    );
    assert_eq!(scene.materials[0].emission, Vec3::splat(2.0));
    // The glTF's camera, placed by the object's transform, when the JSON scene has none.
    assert_eq!(scene.camera.position, Vec3::new(0.0, 0.0, 2.0));
    let own = write(
        "own.json",
        json!({"objects": [{"gltf": "lit.gltf"}],
               "camera": {"position": [0, 0, 9], "target": [0, 0, 0]}}),
    );
    assert_eq!(
        Scene::load(&own).unwrap().camera.position,
        Vec3::new(0.0, 0.0, 9.0)
    );
    let unknown = write(
        "unknown.json",
        json!({"objects": [{"gltf": "lit.gltf", "materials": {"nothing": {"emission": [1, 1, 1]}}}]}),
    );
    assert!(load_err(&unknown).contains("nothing"));
    let both = write(
        "both.json",
        json!({"objects": [{"gltf": "lit.gltf", "obj": "lit.obj"}]}),
    );
    assert!(load_err(&both).contains("either \"obj\" or \"gltf\""));
}

/// KHR_texture_transform (which Blender's exporter marks required wherever a material maps
/// its texture): read, and applied as the extension's own example defines it: offset [0, 1],
/// a quarter turn and scale ½ put the unit square on the image's lower-left quadrant, turned.
#[test]
fn texture_transforms_are_read_as_the_extension_defines_them() {
    let d = dir("texture_transform");
    let mut bin = Bin::default();
    let (p, i) = square(&mut bin);
    let uv = bin.push(
        &[0, 0, 255, 0, 255, 255, 0, 255],
        json!({"componentType": 5121, "normalized": true, "count": 4, "type": "VEC2"}),
    );
    let path = bin.write(
        &d,
        "texture_transform",
        json!({
            "extensionsUsed": ["KHR_texture_transform"],
            "extensionsRequired": ["KHR_texture_transform"],
            "scenes": [{"nodes": [0, 1]}],
            "nodes": [{"name": "lamp", "mesh": 0}, {"name": "turned", "mesh": 1, "translation": [2, 0, 0]}],
            "meshes": [
                {"primitives": [{"attributes": {"POSITION": p}, "indices": i, "material": 0}]},
                {"primitives": [{"attributes": {"POSITION": p, "TEXCOORD_0": uv}, "indices": i, "material": 1}]}
            ],
            "materials": [
                {"name": "lamp", "emissiveFactor": [1, 1, 1]},
                {"name": "turned", "pbrMetallicRoughness": {"baseColorTexture": {"index": 0,
                 "extensions": {"KHR_texture_transform": {"offset": [0, 1], "rotation": std::f32::consts::FRAC_PI_2, "scale": [0.5, 0.5]}}}}}
            ],
            "textures": [{"source": 0, "sampler": 0}],
            "samplers": [{"wrapS": 33071, "wrapT": 33071}],
            "images": [{"uri": PNG_2X2}]
        }),
    );
    let scene = Scene::load(&path).unwrap();
    let o = scene.objects.iter().find(|o| o.name == "turned").unwrap();
    let texture = scene
        .material(o.polygons[0].material)
        .reflectance_texture
        .clone()
        .unwrap();
    assert_eq!(
        (texture.offset, texture.scale),
        (Vec2::new(0.0, 1.0), Vec2::splat(0.5))
    );
    assert_eq!(texture.rotation, std::f32::consts::FRAC_PI_2);
    let close = |a: Vec2, b: Vec2| (a - b).abs().max_element() < 1e-6;
    // The square's corners land on the quadrant's, turned a quarter (v down: the image's
    // bottom-left corner is (0, 1)).
    for (uv, expected) in [
        (Vec2::ZERO, Vec2::new(0.0, 1.0)),
        (Vec2::X, Vec2::new(0.0, 0.5)),
        (Vec2::ONE, Vec2::new(0.5, 0.5)),
        (Vec2::Y, Vec2::new(0.5, 1.0)),
    ] {
        assert!(
            close(texture.transform(uv), expected),
            "{uv} -> {}",
            texture.transform(uv)
        );
    }
    // The square's centre reads the quadrant's centre: the bottom-left texel, blue.
    let centre = texture.sample(Vec2::splat(0.5));
    assert!(
        (centre - Vec3::new(0.0, 0.0, 1.0)).abs().max_element() < 1e-6,
        "{centre}"
    );
}
