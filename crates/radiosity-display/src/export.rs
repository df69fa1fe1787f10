//! Baked meshes to files: glTF 2.0 binary (`.glb`), PLY (`.ply`) and OBJ + MTL (`.obj`), each
//! written whole or not at all.

use std::io::Write;
use std::path::Path;

use glam::Vec3;
use serde_json::json;

use crate::atomic::write_atomically;
use crate::bake::{Bake, srgb_u8};
use crate::error::{Error, Result};
use crate::groups::{group_keys, groups_json};
use crate::report::objects_json;

/// Refuses a bake whose objects do not carry one layer per group, each a value per vertex.
fn check_layers(path: &Path, bake: &Bake) -> Result<()> {
    for o in &bake.objects {
        if o.layers.len() != bake.groups.len()
            || o.layers.iter().any(|l| l.len() != o.positions.len())
        {
            return Err(Error::Mismatch(format!(
                "{}: object {:?} has {} layers for {} groups (each needs one value per vertex)",
                path.display(),
                o.name,
                o.layers.len(),
                bake.groups.len()
            )));
        }
    }
    Ok(())
}

/// The document a PLY header's `comment radiosity layers` carries: the groups and the
/// per-object means.
fn layers_json(bake: &Bake) -> serde_json::Value {
    json!({"groups": groups_json(&bake.groups), "objects": objects_json(&bake.summaries)})
}

fn display_colour(radiance: Vec3, scale: f32) -> Vec3 {
    (radiance * scale).clamp(Vec3::ZERO, Vec3::ONE)
}

pub(crate) fn push_vec3s(bin: &mut Vec<u8>, values: impl Iterator<Item = Vec3>) {
    for v in values {
        for c in v.to_array() {
            bin.extend_from_slice(&c.to_le_bytes());
        }
    }
}

/// glTF 2.0 binary: one node and mesh per object, POSITION, NORMAL, COLOR_0 (linear radiance
/// × exposure, clamped to [0, 1]), `_RADIANCE` (linear radiance), u32 indices, and an unlit
/// white material so viewers show the baked light as it is.
pub(crate) fn write_glb(path: &Path, bake: &Bake, exposure_scale: f32) -> Result<()> {
    check_layers(path, bake)?;
    let keys = group_keys(&bake.groups);
    let mut bin: Vec<u8> = Vec::new();
    let mut views = Vec::new();
    let mut accessors = Vec::new();
    let mut meshes = Vec::new();
    let mut nodes = Vec::new();
    let mut view = |bin: &mut Vec<u8>, bytes: Vec<u8>, target: u32| {
        let offset = bin.len();
        bin.extend_from_slice(&bytes);
        while !bin.len().is_multiple_of(4) {
            bin.push(0);
        }
        views.push(
            json!({"buffer": 0, "byteOffset": offset, "byteLength": bytes.len(), "target": target}),
        );
        views.len() - 1
    };
    for object in bake.objects.iter().filter(|o| !o.triangles.is_empty()) {
        let n = object.positions.len();
        let mut attribute =
            |bin: &mut Vec<u8>, values: &mut dyn Iterator<Item = Vec3>, bounds: bool| {
                let mut bytes = Vec::with_capacity(n * 12);
                let mut min = Vec3::splat(f32::INFINITY);
                let mut max = Vec3::splat(f32::NEG_INFINITY);
                for v in values {
                    min = min.min(v);
                    max = max.max(v);
                    push_vec3s(&mut bytes, std::iter::once(v));
                }
                let v = view(bin, bytes, 34962);
                let mut accessor =
                    json!({"bufferView": v, "componentType": 5126, "count": n, "type": "VEC3"});
                if bounds {
                    accessor["min"] = json!(min.to_array());
                    accessor["max"] = json!(max.to_array());
                }
                accessors.push(accessor);
                accessors.len() - 1
            };
        let position = attribute(&mut bin, &mut object.positions.iter().copied(), true);
        let normal = attribute(
            &mut bin,
            &mut object.normals.iter().map(|n| n.normalize_or(Vec3::Y)),
            false,
        );
        let colour = attribute(
            &mut bin,
            &mut object
                .radiance
                .iter()
                .map(|&l| display_colour(l, exposure_scale)),
            false,
        );
        let radiance = attribute(&mut bin, &mut object.radiance.iter().copied(), false);
        let layers: Vec<(String, usize)> = keys
            .iter()
            .zip(&object.layers)
            .map(|(key, layer)| {
                let accessor = attribute(&mut bin, &mut layer.iter().copied(), false);
                (format!("_RADIANCE_{key}"), accessor)
            })
            .collect();
        let mut index_bytes = Vec::with_capacity(object.triangles.len() * 12);
        for t in &object.triangles {
            for i in t {
                index_bytes.extend_from_slice(&i.to_le_bytes());
            }
        }
        let v = view(&mut bin, index_bytes, 34963);
        accessors.push(json!({"bufferView": v, "componentType": 5125, "count": object.triangles.len() * 3, "type": "SCALAR"}));
        let indices = accessors.len() - 1;
        let mut attributes = json!({"POSITION": position, "NORMAL": normal, "COLOR_0": colour, "_RADIANCE": radiance});
        for (name, accessor) in layers {
            attributes[name] = json!(accessor);
        }
        meshes.push(json!({
            "name": object.name,
            "primitives": [{
                "attributes": attributes,
                "indices": indices,
                "material": 0,
                "mode": 4
            }]
        }));
        nodes.push(json!({"name": object.name, "mesh": meshes.len() - 1}));
    }
    let node_indices: Vec<usize> = (0..nodes.len()).collect();
    let mut document = json!({
        "asset": {"version": "2.0", "generator": concat!("radiosity ", env!("CARGO_PKG_VERSION"))},
        "extensionsUsed": ["KHR_materials_unlit"],
        "scene": 0,
        "scenes": [{"name": "bake", "nodes": node_indices}],
        "nodes": nodes,
        "meshes": meshes,
        "materials": [{
            "name": "baked light (unlit)",
            "pbrMetallicRoughness": {"baseColorFactor": [1.0, 1.0, 1.0, 1.0], "metallicFactor": 0.0, "roughnessFactor": 1.0},
            "extensions": {"KHR_materials_unlit": {}}
        }],
        "accessors": accessors,
        "bufferViews": views,
        "buffers": [{"byteLength": bin.len()}],
        "extras": {"radiosity": {
            "exposure_scale": exposure_scale,
            "COLOR_0": "linear outgoing radiance times exposure_scale, clamped to [0, 1]",
            "_RADIANCE": "linear outgoing radiance L = B/pi, W sr^-1 m^-2"
        }}
    });
    if !bake.groups.is_empty() {
        document["extras"]["radiosity"]["groups"] = groups_json(&bake.groups);
        document["extras"]["radiosity"]["objects"] = objects_json(&bake.summaries);
    }
    if bake.objects.iter().all(|o| o.triangles.is_empty()) {
        // glTF forbids empty arrays: a bake with no triangles is a scene with no nodes.
        for key in ["nodes", "meshes", "accessors", "bufferViews", "buffers"] {
            document.as_object_mut().map(|d| d.remove(key));
        }
        document["scenes"] = json!([{"name": "bake"}]);
    }
    write_glb_chunks(path, &document, &bin)
}

/// A `.glb` of the JSON `document` and the binary chunk `bin` (left out when empty), written
/// whole or not at all.
pub(crate) fn write_glb_chunks(
    path: &Path,
    document: &serde_json::Value,
    bin: &[u8],
) -> Result<()> {
    let mut json_bytes = serde_json::to_vec(document).expect("a JSON value serialises");
    while !json_bytes.len().is_multiple_of(4) {
        json_bytes.push(b' ');
    }
    let has_bin = !bin.is_empty();
    let total = 12 + 8 + json_bytes.len() + if has_bin { 8 + bin.len() } else { 0 };
    let total = u32::try_from(total).map_err(|_| Error::TooLarge {
        path: path.to_owned(),
        message: format!("{total} bytes exceed the 4 GiB a .glb file can hold"),
    })?;
    write_atomically(path, |w| {
        w.write_all(b"glTF")?;
        w.write_all(&2u32.to_le_bytes())?;
        w.write_all(&total.to_le_bytes())?;
        w.write_all(&(json_bytes.len() as u32).to_le_bytes())?;
        w.write_all(b"JSON")?;
        w.write_all(&json_bytes)?;
        if has_bin {
            w.write_all(&(bin.len() as u32).to_le_bytes())?;
            w.write_all(b"BIN\0")?;
            w.write_all(bin)?;
        }
        Ok(())
    })
}

/// PLY: per vertex `float x y z`, `float nx ny nz`, `uchar red green blue` (exposure, then
/// sRGB), `float radiance_r radiance_g radiance_b` (linear L = B/π); faces as
/// `list uchar int vertex_indices`. All objects in one file.
pub(crate) fn write_ply(path: &Path, bake: &Bake, exposure_scale: f32, ascii: bool) -> Result<()> {
    check_layers(path, bake)?;
    let n_vertices = bake.n_vertices();
    if i32::try_from(n_vertices).is_err() {
        return Err(Error::TooLarge {
            path: path.to_owned(),
            message: format!("{n_vertices} vertices exceed what PLY int indices address"),
        });
    }
    let format = if ascii {
        "ascii"
    } else {
        "binary_little_endian"
    };
    let (mut layer_comments, mut layer_properties) = (String::new(), String::new());
    if !bake.groups.is_empty() {
        layer_comments = format!(
            "comment radiance_<group>_r _g _b: each light group's share of the radiance\n\
             comment radiosity exposure_scale {exposure_scale}\n\
             comment radiosity layers {}\n",
            layers_json(bake)
        );
        for key in group_keys(&bake.groups) {
            let key = key.to_lowercase();
            for c in ["r", "g", "b"] {
                layer_properties.push_str(&format!("property float radiance_{key}_{c}\n"));
            }
        }
    }
    let header = format!(
        "ply\nformat {format} 1.0\ncomment generated by radiosity {}\n\
         comment red green blue: display colour (radiance x {exposure_scale}, sRGB)\n\
         comment radiance_r radiance_g radiance_b: linear outgoing radiance L = B/pi, W sr^-1 m^-2\n\
         {layer_comments}\
         element vertex {n_vertices}\nproperty float x\nproperty float y\nproperty float z\n\
         property float nx\nproperty float ny\nproperty float nz\n\
         property uchar red\nproperty uchar green\nproperty uchar blue\n\
         property float radiance_r\nproperty float radiance_g\nproperty float radiance_b\n\
         {layer_properties}\
         element face {}\nproperty list uchar int vertex_indices\nend_header\n",
        env!("CARGO_PKG_VERSION"),
        bake.n_triangles()
    );
    write_atomically(path, |w| {
        w.write_all(header.as_bytes())?;
        for o in &bake.objects {
            for i in 0..o.positions.len() {
                let (p, n, l) = (o.positions[i], o.normals[i], o.radiance[i]);
                let c = display_colour(l, exposure_scale);
                let rgb = [srgb_u8(c.x), srgb_u8(c.y), srgb_u8(c.z)];
                if ascii {
                    write!(
                        w,
                        "{} {} {} {} {} {} {} {} {} {} {} {}",
                        p.x, p.y, p.z, n.x, n.y, n.z, rgb[0], rgb[1], rgb[2], l.x, l.y, l.z
                    )?;
                    for layer in &o.layers {
                        let l = layer[i];
                        write!(w, " {} {} {}", l.x, l.y, l.z)?;
                    }
                    writeln!(w)?;
                } else {
                    for f in [p.x, p.y, p.z, n.x, n.y, n.z] {
                        w.write_all(&f.to_le_bytes())?;
                    }
                    w.write_all(&rgb)?;
                    for f in [l.x, l.y, l.z] {
                        w.write_all(&f.to_le_bytes())?;
                    }
                    for layer in &o.layers {
                        for f in layer[i].to_array() {
                            w.write_all(&f.to_le_bytes())?;
                        }
                    }
                }
            }
        }
        let mut base = 0i32;
        for o in &bake.objects {
            for t in &o.triangles {
                let idx = t.map(|i| base + i as i32);
                if ascii {
                    writeln!(w, "3 {} {} {}", idx[0], idx[1], idx[2])?;
                } else {
                    w.write_all(&[3u8])?;
                    for i in idx {
                        w.write_all(&i.to_le_bytes())?;
                    }
                }
            }
            base += o.positions.len() as i32;
        }
        Ok(())
    })
}

/// OBJ + MTL: `v x y z r g b` with linear colours after exposure (clamped to [0, 1]), `vn`,
/// one `o` per object, and a white material library beside it.
pub(crate) fn write_obj(path: &Path, bake: &Bake, exposure_scale: f32) -> Result<()> {
    let mtl_path = path.with_extension("mtl");
    let mtl_name = mtl_path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "baked.mtl".to_owned());
    write_atomically(&mtl_path, |w| {
        writeln!(
            w,
            "# generated by radiosity {}: the light is in the vertex colours",
            env!("CARGO_PKG_VERSION")
        )?;
        writeln!(w, "newmtl baked\nKa 0 0 0\nKd 1 1 1\nKs 0 0 0\nillum 1")
    })?;
    write_atomically(path, |w| {
        writeln!(w, "# generated by radiosity {}", env!("CARGO_PKG_VERSION"))?;
        writeln!(
            w,
            "# v x y z r g b: r g b are linear outgoing radiance x {exposure_scale}, clamped to [0, 1]"
        )?;
        writeln!(w, "mtllib {mtl_name}")?;
        let mut base = 1usize;
        for o in &bake.objects {
            writeln!(w, "o {}\nusemtl baked", o.name)?;
            for (p, l) in o.positions.iter().zip(&o.radiance) {
                let c = display_colour(*l, exposure_scale);
                writeln!(w, "v {} {} {} {} {} {}", p.x, p.y, p.z, c.x, c.y, c.z)?;
            }
            for n in &o.normals {
                writeln!(w, "vn {} {} {}", n.x, n.y, n.z)?;
            }
            for t in &o.triangles {
                let [a, b, c] = t.map(|i| base + i as usize);
                writeln!(w, "f {a}//{a} {b}//{b} {c}//{c}")?;
            }
            base += o.positions.len();
        }
        Ok(())
    })
}
