//! A glTF file of the user's with the solution in it (`bake --onto input`): the document as
//! written (node hierarchy, meshes, vertex order, normals, UVs, materials, textures, extras),
//! every buffer and external image packed into one binary chunk, and per baked primitive a
//! `COLOR_0` and a `_RADIANCE` accessor; each baked material becomes unlit so that viewers show
//! base colour × `COLOR_0`, the baked light.

use std::collections::HashMap;
use std::path::Path;

use radiosity_scene::GltfAsset;
use serde_json::{Value, json};

use crate::bake::Exposure;
use crate::error::Result;
use crate::export::write_glb_chunks;
use crate::glb::Packer;
use crate::groups::{group_keys, groups_json};
use crate::onto::{Quantity, Transfer, relative_rms};
use crate::report::objects_json;
use crate::solution::Solution;

/// What `COLOR_0` holds in a bake onto the input.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Colours {
    /// Light (radiance over reflectance) where the material's base colour has a texture, so
    /// that the texture × `COLOR_0` is the radiance; radiance on a white base colour elsewhere.
    #[default]
    Auto,
    /// Radiance, on a white base colour without texture (the textures stay in the file).
    Radiance,
    /// Light: the materials keep their base colours and textures.
    Light,
}

impl Colours {
    /// What `COLOR_0` holds on a material with or without a base colour texture.
    pub fn quantity(self, textured: bool) -> Quantity {
        match self {
            Colours::Light => Quantity::Light,
            Colours::Radiance => Quantity::Radiance,
            Colours::Auto if textured => Quantity::Light,
            Colours::Auto => Quantity::Radiance,
        }
    }
}

/// One object's sums over its primitives, for its [`OntoObject`].
#[derive(Default)]
pub(crate) struct Tally {
    error: f64,
    solution: f64,
    area: f64,
    covered: f64,
    vertices: usize,
    triangles: usize,
}

impl Tally {
    /// Adds a primitive of `vertices` and `triangles` and its transfer; returns the transfer's
    /// `COLOR_0`: values × `exposure`, clamped to [0, 1].
    pub(crate) fn add(
        &mut self,
        transfer: &Transfer,
        vertices: usize,
        triangles: usize,
        exposure: f32,
    ) -> Vec<glam::Vec3> {
        self.error += transfer.squared_error;
        self.solution += transfer.squared_solution;
        self.area += transfer.area;
        self.covered += transfer.covered_area;
        self.vertices += vertices;
        self.triangles += triangles;
        transfer
            .values
            .iter()
            .map(|&v| (v * exposure).clamp(glam::Vec3::ZERO, glam::Vec3::ONE))
            .collect()
    }

    /// The object's figures.
    pub(crate) fn finish(self, name: &str) -> OntoObject {
        OntoObject {
            name: name.to_owned(),
            vertices: self.vertices,
            triangles: self.triangles,
            relative_rms: relative_rms(self.error, self.solution),
            coverage: if self.area > 0.0 {
                self.covered / self.area
            } else {
                0.0
            },
        }
    }
}

/// How to bake onto the input.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct OntoOptions {
    /// From radiance to display colour (`COLOR_0` is clamped to [0, 1] after it).
    pub exposure: Exposure,
    /// What `COLOR_0` holds.
    pub colours: Colours,
}

/// How well one object's own mesh holds its solution.
#[derive(Clone, Debug, PartialEq)]
pub struct OntoObject {
    /// The scene object's name.
    pub name: String,
    /// Its vertices and triangles in the input (over its triangle primitives).
    pub vertices: usize,
    /// Triangles.
    pub triangles: usize,
    /// √(∫(V − L)² / ∫L²): the vertex representation V against the solution L.
    pub relative_rms: f64,
    /// The fraction of the input's area the solution covers (1 unless some of the input's
    /// triangles are not in the scene, such as degenerate ones).
    pub coverage: f64,
}

/// A bake onto a glTF file, ready to write.
#[derive(Clone, Debug)]
pub struct GltfBake {
    document: Value,
    bin: Vec<u8>,
    /// Per baked object, how well its vertices hold the solution (empty for lightmaps).
    pub objects: Vec<OntoObject>,
}

impl GltfBake {
    pub(crate) fn new(document: Value, bin: Vec<u8>, objects: Vec<OntoObject>) -> GltfBake {
        GltfBake {
            document,
            bin,
            objects,
        }
    }

    /// Writes the `.glb`, whole or not at all.
    pub fn save(&self, path: impl AsRef<Path>) -> Result<()> {
        write_glb_chunks(path.as_ref(), &self.document, &self.bin)
    }

    /// The document's JSON.
    pub fn document(&self) -> &Value {
        &self.document
    }
}

impl Solution<'_> {
    /// Each scene object's index, by name.
    pub(crate) fn object_index(&self) -> HashMap<&str, usize> {
        self.scene()
            .objects
            .iter()
            .enumerate()
            .map(|(k, o)| (o.name.as_str(), k))
            .collect()
    }

    /// The solution put onto `asset`, the glTF file this scene was loaded from: every mesh
    /// instance of its default scene gets its object's solution at its own vertices
    /// ([`Solution::onto`]). A mesh that several nodes share is copied for each further node,
    /// as each place gets its own light.
    pub fn bake_onto_gltf(&self, asset: &GltfAsset, options: &OntoOptions) -> Result<GltfBake> {
        let (mut document, mut packer) = repack(asset);
        let exposure = options.exposure.scale(|| self.auto_exposure());
        let textured: Vec<bool> = document["materials"]
            .as_array()
            .into_iter()
            .flatten()
            .map(|m| !m["pbrMetallicRoughness"]["baseColorTexture"].is_null())
            .collect();
        let textured = |material: Option<usize>| material.is_some_and(|m| textured[m]);
        let object_index = self.object_index();
        let keys = group_keys(self.values().group_names());
        let mut mesh_taken = vec![false; document["meshes"].as_array().map_or(0, Vec::len)];
        let mut material_quantity: HashMap<Option<usize>, Quantity> = HashMap::new();
        let mut objects = Vec::new();
        for instance in asset.instances.iter().filter(|i| !i.repeated_node) {
            let Some(&object) = object_index.get(instance.object.as_str()) else {
                continue;
            };
            let onto = self.onto(object);
            let mesh = if std::mem::replace(&mut mesh_taken[instance.mesh], true) {
                let copy = document["meshes"][instance.mesh].clone();
                let meshes = document["meshes"].as_array_mut().expect("meshes exist");
                meshes.push(copy);
                let copied = meshes.len() - 1;
                document["nodes"][instance.node]["mesh"] = json!(copied);
                copied
            } else {
                instance.mesh
            };
            let mut tally = Tally::default();
            for primitive in &instance.primitives {
                let quantity = options.colours.quantity(textured(primitive.material));
                let transfer = onto.transfer(&primitive.positions, &primitive.triangles, quantity);
                let colours = tally.add(
                    &transfer,
                    primitive.positions.len(),
                    primitive.triangles.len(),
                    exposure,
                );
                let colour = packer.vec3s(&colours);
                let radiance = packer.vec3s(&transfer.radiance);
                let target = &mut document["meshes"][mesh]["primitives"][primitive.index];
                target["attributes"]["COLOR_0"] = json!(colour);
                target["attributes"]["_RADIANCE"] = json!(radiance);
                put_layers(target, &mut packer, &transfer, &keys);
                material_quantity
                    .entry(primitive.material)
                    .or_insert(quantity);
            }
            objects.push(tally.finish(&instance.object));
        }
        unlit_materials(&mut document, &material_quantity);
        packer.align();
        put_array(&mut document, "accessors", packer.accessors);
        put_array(&mut document, "bufferViews", packer.views);
        if packer.bin.is_empty() {
            document.as_object_mut().map(|d| d.remove("buffers"));
        } else {
            document["buffers"] = json!([{"byteLength": packer.bin.len()}]);
        }
        document["extras"]["radiosity"] = json!({
            "exposure_scale": exposure,
            "COLOR_0": "base colour x COLOR_0 is the linear outgoing radiance times exposure_scale (clamped to [0, 1]) under KHR_materials_unlit",
            "_RADIANCE": "linear outgoing radiance L = B/pi, W sr^-1 m^-2"
        });
        self.put_groups(&mut document);
        Ok(GltfBake {
            document,
            bin: packer.bin,
            objects,
        })
    }
}

impl Solution<'_> {
    /// With layers, the document's `extras.radiosity` gains the `groups` and the report's
    /// `objects`.
    pub(crate) fn put_groups(&self, document: &mut Value) {
        let groups = self.values().group_names();
        if !groups.is_empty() {
            document["extras"]["radiosity"]["groups"] = groups_json(groups);
            document["extras"]["radiosity"]["objects"] = objects_json(&self.object_summaries());
        }
    }
}

/// A primitive's layers: `_RADIANCE_<KEY>` per group and, where `COLOR_0` holds light,
/// `_LIGHT_<KEY>` and `"extras": {"radiosity": {"colour": "light"}}`.
pub(crate) fn put_layers(
    primitive: &mut Value,
    packer: &mut Packer,
    transfer: &Transfer,
    keys: &[String],
) {
    for (key, layer) in keys.iter().zip(&transfer.layer_radiance) {
        primitive["attributes"][format!("_RADIANCE_{key}")] = json!(packer.vec3s(layer));
    }
    if keys.is_empty() || transfer.layer_light.is_empty() {
        return;
    }
    for (key, layer) in keys.iter().zip(&transfer.layer_light) {
        primitive["attributes"][format!("_LIGHT_{key}")] = json!(packer.vec3s(layer));
    }
    if !primitive["extras"].is_object() {
        primitive["extras"] = json!({});
    }
    primitive["extras"]["radiosity"] = json!({"colour": "light"});
}

/// Every baked material made unlit: base colour white without texture where `COLOR_0` holds
/// radiance, kept where it holds light; primitives without a material get a white one.
pub(crate) fn unlit_materials(document: &mut Value, quantity: &HashMap<Option<usize>, Quantity>) {
    let mut keys: Vec<&Option<usize>> = quantity.keys().collect();
    keys.sort();
    let mut white = None;
    for &key in keys {
        let material = match key {
            Some(m) => &mut document["materials"][m],
            None => {
                let materials = document
                    .as_object_mut()
                    .expect("a glTF document is an object")
                    .entry("materials")
                    .or_insert_with(|| json!([]));
                let list = materials.as_array_mut().expect("materials is an array");
                list.push(json!({"name": "baked light (unlit)"}));
                let last = list.len() - 1;
                white = Some(last);
                &mut list[last]
            }
        };
        if quantity[&key] == Quantity::Radiance {
            let alpha = material["pbrMetallicRoughness"]["baseColorFactor"][3]
                .as_f64()
                .unwrap_or(1.0);
            material["pbrMetallicRoughness"]["baseColorFactor"] = json!([1.0, 1.0, 1.0, alpha]);
            // The texture stays in the file, out of the way, in the material's extras.
            let texture = material["pbrMetallicRoughness"]
                .as_object_mut()
                .and_then(|pbr| pbr.remove("baseColorTexture"));
            if let Some(texture) = texture {
                material["extras"]["radiosity_base_color_texture"] = texture;
            }
        }
        // Lighting extensions mean nothing to an unlit material (and the validator warns of
        // the mix): they move to the material's extras, kept but out of the way.
        if let Some(Value::Object(lit)) = material
            .as_object_mut()
            .and_then(|m| m.remove("extensions"))
            && !lit.is_empty()
        {
            material["extras"]["radiosity_lit_extensions"] = Value::Object(lit);
        }
        material["extensions"] = json!({"KHR_materials_unlit": {}});
    }
    if let Some(white) = white {
        for mesh in document["meshes"].as_array_mut().into_iter().flatten() {
            for primitive in mesh["primitives"].as_array_mut().into_iter().flatten() {
                if primitive.get("material").is_none()
                    && !primitive["attributes"]["COLOR_0"].is_null()
                {
                    primitive["material"] = json!(white);
                }
            }
        }
    }
    if !quantity.is_empty() {
        let mut names = Vec::new();
        extension_names(document, &mut names);
        let required = document
            .get("extensionsRequired")
            .cloned()
            .unwrap_or(Value::Null);
        if let Some(list) = document
            .get_mut("extensionsUsed")
            .and_then(Value::as_array_mut)
        {
            list.retain(|e| {
                names.iter().any(|n| e == n) || required.as_array().is_some_and(|r| r.contains(e))
            });
        }
        declare_extension(document, "KHR_materials_unlit");
    }
}

/// Adds `name` to the document's `extensionsUsed` (made if absent) unless it is there.
pub(crate) fn declare_extension(document: &mut Value, name: &str) {
    let used = document
        .as_object_mut()
        .expect("a glTF document is an object")
        .entry("extensionsUsed")
        .or_insert_with(|| json!([]));
    if let Some(list) = used.as_array_mut()
        && !list.iter().any(|e| e == name)
    {
        list.push(json!(name));
    }
}

/// The names of the extensions the document uses: every key of every `extensions` object
/// outside `extras`.
fn extension_names(value: &Value, names: &mut Vec<String>) {
    match value {
        Value::Object(map) => {
            for (key, child) in map {
                if key == "extras" {
                    continue;
                }
                if key == "extensions"
                    && let Value::Object(extensions) = child
                {
                    names.extend(extensions.keys().cloned());
                }
                extension_names(child, names);
            }
        }
        Value::Array(list) => list.iter().for_each(|v| extension_names(v, names)),
        _ => {}
    }
}

/// The asset's document and one binary chunk holding all its buffers (their views moved with
/// them) and its external images, so that the file stands alone.
pub(crate) fn repack(asset: &GltfAsset) -> (Value, Packer) {
    let mut document = asset.json.clone();
    let mut packer = Packer {
        bin: Vec::new(),
        views: Vec::new(),
        accessors: take_array(&mut document, "accessors"),
    };
    // The input's buffers, one after the other; their views move with them.
    let mut base = Vec::with_capacity(asset.buffers.len());
    for buffer in &asset.buffers {
        packer.align();
        base.push(packer.bin.len());
        packer.bin.extend_from_slice(buffer);
    }
    for mut view in take_array(&mut document, "bufferViews") {
        let buffer = view["buffer"].as_u64().unwrap_or(0) as usize;
        let offset = view["byteOffset"].as_u64().unwrap_or(0) as usize;
        view["buffer"] = json!(0);
        view["byteOffset"] = json!(base.get(buffer).copied().unwrap_or(0) + offset);
        packer.views.push(view);
    }
    // External images go into the binary chunk, so the file stands alone.
    if let Some(images) = document.get_mut("images").and_then(Value::as_array_mut) {
        for (image, file) in images.iter_mut().zip(&asset.image_files) {
            if let Some((bytes, mime)) = file {
                let view = packer.view(bytes, None);
                if let Some(image) = image.as_object_mut() {
                    image.remove("uri");
                    image.insert("bufferView".into(), json!(view));
                    image.insert("mimeType".into(), json!(mime));
                }
            }
        }
    }
    (document, packer)
}

/// The document's array `key`, removed (empty if absent).
pub(crate) fn take_array(document: &mut Value, key: &str) -> Vec<Value> {
    match document.as_object_mut().and_then(|d| d.remove(key)) {
        Some(Value::Array(list)) => list,
        _ => Vec::new(),
    }
}

/// Puts `list` back as the document's `key`, leaving it out when empty (glTF forbids empty
/// arrays).
pub(crate) fn put_array(document: &mut Value, key: &str, list: Vec<Value>) {
    if !list.is_empty() {
        document[key] = Value::Array(list);
    }
}
