//! Relighting a `.glb`: the JSON chunk is parsed and amended, the accessors of the relit
//! attributes are rewritten in place in the binary chunk (same sizes), the rest is copied.

use std::collections::HashMap;
use std::path::Path;

use glam::Vec3;
use rayon::prelude::*;
use serde_json::Value;

use crate::error::Result;
use crate::export::write_glb_chunks;
use crate::relight::{
    Layers, RelightOptions, RelightReport, Scales, colour, exposure_scale, not_ours, unclipped,
};

/// A float VEC3 accessor's bytes in the binary chunk: tightly packed from `offset`.
#[derive(Clone, Copy)]
struct Attribute {
    accessor: usize,
    offset: usize,
    count: usize,
}

impl Attribute {
    fn bytes<'b>(&self, bin: &'b [u8]) -> &'b [u8] {
        &bin[self.offset..self.offset + self.count * 12]
    }

    fn read(&self, bin: &[u8]) -> Vec<Vec3> {
        self.bytes(bin)
            .par_chunks_exact(12)
            .map(|c| {
                let f = |k: usize| f32::from_le_bytes([c[k], c[k + 1], c[k + 2], c[k + 3]]);
                Vec3::new(f(0), f(4), f(8))
            })
            .collect()
    }

    fn write(&self, bin: &mut [u8], values: &[Vec3]) {
        bin[self.offset..self.offset + self.count * 12]
            .par_chunks_exact_mut(12)
            .zip(values)
            .for_each(|(c, v)| {
                for (k, x) in v.to_array().into_iter().enumerate() {
                    c[4 * k..4 * k + 4].copy_from_slice(&x.to_le_bytes());
                }
            });
    }
}

/// One relit primitive: its total, display colour, radiance layers and (where its colour is
/// light) light layers.
struct Primitive {
    radiance: Attribute,
    colour: Option<Attribute>,
    layers: Vec<Attribute>,
    light: Option<Vec<Attribute>>,
}

impl Primitive {
    fn attributes(&self) -> impl Iterator<Item = &Attribute> {
        std::iter::once(&self.radiance)
            .chain(&self.colour)
            .chain(&self.layers)
            .chain(self.light.iter().flatten())
    }
}

/// The binary chunk and JSON document of a `.glb`.
fn chunks(path: &Path, mut bytes: Vec<u8>) -> Result<(Value, Vec<u8>)> {
    let word = |b: &[u8], at: usize| {
        b.get(at..at + 4)
            .map(|w| u32::from_le_bytes([w[0], w[1], w[2], w[3]]) as usize)
    };
    if word(&bytes, 4) != Some(2) {
        return Err(not_ours(path, "not a glTF 2.0 binary"));
    }
    let json_len = word(&bytes, 12).filter(|_| bytes.get(16..20) == Some(b"JSON"));
    let json_end = json_len
        .map(|n| 20 + n)
        .filter(|&end| end <= bytes.len())
        .ok_or_else(|| not_ours(path, "its JSON chunk is missing or cut short"))?;
    let document: Value = serde_json::from_slice(&bytes[20..json_end])
        .map_err(|e| not_ours(path, format!("its JSON chunk does not parse: {e}")))?;
    let bin = match word(&bytes, json_end) {
        Some(n) if bytes.get(json_end + 4..json_end + 8) == Some(b"BIN\0") => {
            if json_end + 8 + n > bytes.len() {
                return Err(not_ours(path, "its binary chunk is cut short"));
            }
            let mut bin = bytes.split_off(json_end + 8);
            bin.truncate(n);
            bin
        }
        _ => Vec::new(),
    };
    Ok((document, bin))
}

/// Accessor `index` as a tightly packed float VEC3 attribute inside `bin`, else refused.
fn attribute(path: &Path, document: &Value, bin: &[u8], index: &Value) -> Result<Attribute> {
    let bad = |why: &str| not_ours(path, format!("accessor {index} {why}"));
    let accessor = index.as_u64().map(|a| a as usize);
    let a = accessor
        .and_then(|a| document["accessors"].get(a))
        .ok_or_else(|| bad("does not exist"))?;
    if a["componentType"] != 5126 || a["type"] != "VEC3" || a.get("sparse").is_some() {
        return Err(bad("is not a dense float VEC3"));
    }
    let count = a["count"].as_u64().ok_or_else(|| bad("has no count"))? as usize;
    let view = a["bufferView"]
        .as_u64()
        .and_then(|v| document["bufferViews"].get(v as usize))
        .ok_or_else(|| bad("has no buffer view"))?;
    if view["buffer"].as_u64().unwrap_or(0) != 0
        || view["byteStride"].as_u64().is_some_and(|s| s != 12)
    {
        return Err(bad("is not tightly packed in the binary chunk"));
    }
    let start = view["byteOffset"].as_u64().unwrap_or(0) as usize;
    let length = view["byteLength"].as_u64().unwrap_or(0) as usize;
    let offset = start + a["byteOffset"].as_u64().unwrap_or(0) as usize;
    let fits = count
        .checked_mul(12)
        .and_then(|n| n.checked_add(offset))
        .is_some_and(|end| end <= start + length && start + length <= bin.len());
    if !fits {
        return Err(bad("runs past its buffer view or the binary chunk"));
    }
    Ok(Attribute {
        accessor: accessor.unwrap_or(0),
        offset,
        count,
    })
}

/// Every primitive with `_RADIANCE`, with its layers (each accessor relit once).
fn primitives(
    path: &Path,
    document: &Value,
    bin: &[u8],
    keys: &[String],
) -> Result<Vec<Primitive>> {
    let mut found = Vec::new();
    let mut owner: HashMap<usize, (usize, usize)> = HashMap::new();
    for (m, mesh) in document["meshes"]
        .as_array()
        .into_iter()
        .flatten()
        .enumerate()
    {
        for (p, primitive) in mesh["primitives"]
            .as_array()
            .into_iter()
            .flatten()
            .enumerate()
        {
            let attributes = &primitive["attributes"];
            if attributes.get("_RADIANCE").is_none() {
                continue;
            }
            let named = |name: String| -> Result<Attribute> {
                match attributes.get(&name) {
                    Some(a) => attribute(path, document, bin, a),
                    None => Err(not_ours(
                        path,
                        format!("primitive {p} of mesh {m} has _RADIANCE but no {name}"),
                    )),
                }
            };
            let layers = |prefix: &str| -> Result<Vec<Attribute>> {
                keys.iter().map(|k| named(format!("{prefix}{k}"))).collect()
            };
            let light = primitive["extras"]["radiosity"]["colour"] == "light";
            let found_primitive = Primitive {
                radiance: named("_RADIANCE".to_owned())?,
                colour: match attributes.get("COLOR_0") {
                    Some(a) => Some(attribute(path, document, bin, a)?),
                    None => None,
                },
                layers: layers("_RADIANCE_")?,
                light: if light {
                    Some(layers("_LIGHT_")?)
                } else {
                    None
                },
            };
            let count = found_primitive.radiance.count;
            let mut shared = 0;
            for a in found_primitive.attributes() {
                if a.count != count {
                    return Err(not_ours(
                        path,
                        format!(
                            "primitive {p} of mesh {m}: accessor {} has {} elements, _RADIANCE {count}",
                            a.accessor, a.count
                        ),
                    ));
                }
                match owner.insert(a.accessor, (m, p)) {
                    Some(first) if first != (m, p) => shared += 1,
                    _ => {}
                }
            }
            // A primitive whose accessors all belong to an earlier one is the same data.
            match shared {
                0 => found.push(found_primitive),
                n if n == found_primitive.attributes().count() => {}
                _ => {
                    return Err(not_ours(
                        path,
                        format!(
                            "primitive {p} of mesh {m} shares some of its relit accessors with another primitive"
                        ),
                    ));
                }
            }
        }
    }
    Ok(found)
}

/// Relights a `.glb` (`bytes`, read from `input`) into `output`.
pub(crate) fn relight_glb(
    input: &Path,
    output: &Path,
    bytes: Vec<u8>,
    scales: &Scales,
    options: &RelightOptions,
) -> Result<RelightReport> {
    let (mut document, mut bin) = chunks(input, bytes)?;
    let radiosity = document["extras"]
        .get("radiosity")
        .filter(|r| r.is_object())
        .ok_or_else(|| not_ours(input, "no extras.radiosity: not written by radiosity bake"))?;
    let baked = radiosity["exposure_scale"]
        .as_f64()
        .ok_or_else(|| not_ours(input, "extras.radiosity has no exposure_scale"))?
        as f32;
    let layers = Layers::new(input, radiosity, scales)?;
    let primitives = primitives(input, &document, &bin, &layers.keys)?;
    let identity = layers.identity();
    let recolour = !identity || options.exposure.is_some();
    let mut brightest = 0.0f32;
    let mut sources = Vec::with_capacity(primitives.len());
    for p in &primitives {
        let layer_values: Vec<Vec<Vec3>> = p.layers.iter().map(|a| a.read(&bin)).collect();
        let old = p.radiance.read(&bin);
        let radiance: Vec<Vec3> = if identity {
            old.clone()
        } else {
            (0..p.radiance.count)
                .into_par_iter()
                .map(|i| layers.combine(|g| layer_values[g][i]))
                .collect()
        };
        brightest = old
            .par_iter()
            .zip(&radiance)
            .filter(|(o, _)| unclipped(**o, baked))
            .map(|(_, l)| l.max_element())
            .reduce(|| brightest, f32::max);
        if !identity {
            p.radiance.write(&mut bin, &radiance);
            scale_layers(&mut bin, &p.layers, &layer_values, &layers.scales);
        }
        let source = match &p.light {
            Some(light) if recolour => {
                let values: Vec<Vec<Vec3>> = light.iter().map(|a| a.read(&bin)).collect();
                if !identity {
                    scale_layers(&mut bin, light, &values, &layers.scales);
                }
                (0..p.radiance.count)
                    .into_par_iter()
                    .map(|i| layers.combine(|g| values[g][i]))
                    .collect()
            }
            _ => radiance,
        };
        sources.push(source);
    }
    let exposure = exposure_scale(options, baked, brightest);
    let recolour = !identity || exposure.to_bits() != baked.to_bits();
    for (p, source) in primitives.iter().zip(&sources) {
        if let Some(c) = p.colour.filter(|_| recolour) {
            let colours: Vec<Vec3> = source.par_iter().map(|&v| colour(v, exposure)).collect();
            c.write(&mut bin, &colours);
        }
    }
    // Bounds of rewritten accessors would be stale; glTF needs none on these attributes.
    for a in primitives.iter().flat_map(Primitive::attributes) {
        if let Some(accessor) = document["accessors"][a.accessor].as_object_mut() {
            accessor.remove("min");
            accessor.remove("max");
        }
    }
    layers.relit_extras(&mut document["extras"]["radiosity"], exposure);
    let objects = document["extras"]["radiosity"]["objects"]
        .as_array()
        .cloned()
        .unwrap_or_default();
    write_glb_chunks(output, &document, &bin)?;
    Ok(RelightReport {
        vertices: primitives.iter().map(|p| p.radiance.count).sum(),
        groups: layers.names,
        scales: layers.scales.iter().map(|s| s.to_array()).collect(),
        exposure_scale: exposure,
        objects,
    })
}

/// Each layer stored × its group's scale.
fn scale_layers(bin: &mut [u8], attributes: &[Attribute], values: &[Vec<Vec3>], scales: &[Vec3]) {
    for ((a, v), &s) in attributes.iter().zip(values).zip(scales) {
        if s != Vec3::ONE {
            let scaled: Vec<Vec3> = v.par_iter().map(|&x| x * s).collect();
            a.write(bin, &scaled);
        }
    }
}
