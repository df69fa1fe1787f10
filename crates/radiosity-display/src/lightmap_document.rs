//! Lightmaps of generated charts put into the user's own glTF document: the node hierarchy,
//! meshes, materials and every vertex attribute kept, each baked primitive's vertices split
//! where charts meet (every attribute and morph target copied to the split vertices), a
//! `TEXCOORD_1` into the atlas, and its material unlit, showing the atlas.

use std::collections::HashMap;

use radiosity_scene::{GltfAsset, MaterialId};
use serde_json::{Value, json};

use crate::bake::Exposure;
use crate::error::Result;
use crate::lightmap::{AtlasLayout, Lightmap};
use crate::lightmap_gltf::{atlas_png, finish_lightmapped};
use crate::onto::Quantity;
use crate::onto_gltf::{GltfBake, repack, unlit_materials};
use crate::onto_mesh::{InputMesh, InputObject, InputPrimitive};
use crate::solution::Solution;

impl Solution<'_> {
    /// The solution in atlases laid out by `layout` over the triangle primitives of `asset`,
    /// the glTF file this scene was loaded from, charts made for them
    /// ([`Solution::lightmap`]): one lightmapped object per scene object, its primitives the
    /// asset's, in order (empty for an object no node of its own holds).
    pub fn lightmap_asset(&self, asset: &GltfAsset, layout: AtlasLayout) -> Result<Lightmap> {
        self.lightmap(&asset_mesh(self, asset), layout)
    }

    /// `lightmap` (made by [`Solution::lightmap_asset`] from this solution and `asset`) put
    /// into the asset's own document ([`GltfBake`]): hierarchy, names, materials and
    /// attributes kept, vertices split where charts meet, `TEXCOORD_1` added (and
    /// `TEXCOORD_0` where the primitive had none, as glTF requires), zero-area triangles left
    /// out, and each baked material unlit showing its atlas (a material whose primitives lie
    /// in several atlases is copied for each further one). A mesh several nodes share is
    /// copied for each further node.
    pub fn bake_lightmap_into_gltf(
        &self,
        asset: &GltfAsset,
        lightmap: &Lightmap,
        exposure: Exposure,
    ) -> Result<GltfBake> {
        let scale = exposure.scale(|| self.auto_exposure());
        let (mut document, mut packer) = repack(asset);
        let sampler = push(
            &mut document,
            "samplers",
            json!({"magFilter": 9729, "minFilter": 9729, "wrapS": 33071, "wrapT": 33071}),
        );
        let mut textures = Vec::new();
        for (k, atlas) in lightmap.atlases.iter().enumerate() {
            let view = packer.view(&atlas_png(&atlas.image, scale), None);
            let name = format!("lightmap{k}");
            let image = push(
                &mut document,
                "images",
                json!({"bufferView": view, "mimeType": "image/png", "name": name}),
            );
            textures.push(push(
                &mut document,
                "textures",
                json!({"source": image, "sampler": sampler, "name": name}),
            ));
        }
        let object_index = self.object_index();
        let mut mesh_taken = vec![false; document["meshes"].as_array().map_or(0, Vec::len)];
        // Per (the primitive's material, atlas): the material that shows that atlas.
        let mut shows: HashMap<(Option<usize>, usize), usize> = HashMap::new();
        let mut material_used = vec![false; document["materials"].as_array().map_or(0, Vec::len)];
        for instance in asset.instances.iter().filter(|i| !i.repeated_node) {
            let Some(&object) = object_index.get(instance.object.as_str()) else {
                continue;
            };
            let baked = &lightmap.objects[object];
            let Some(atlas) = baked.atlas else { continue };
            let mesh = if std::mem::replace(&mut mesh_taken[instance.mesh], true) {
                let copy = document["meshes"][instance.mesh].clone();
                let copied = push(&mut document, "meshes", copy);
                document["nodes"][instance.node]["mesh"] = json!(copied);
                copied
            } else {
                instance.mesh
            };
            for (primitive, split) in instance.primitives.iter().zip(&baked.primitives) {
                if split.triangles.is_empty() {
                    // Nothing of it has area: it stays as written.
                    continue;
                }
                let mut target = document["meshes"][mesh]["primitives"][primitive.index].take();
                let mut attributes = serde_json::Map::new();
                for (name, accessor) in target["attributes"].as_object().into_iter().flatten() {
                    let Some(accessor) = accessor.as_u64() else {
                        continue;
                    };
                    let gathered =
                        packer.gathered(accessor as usize, &split.original, name == "POSITION")?;
                    attributes.insert(name.clone(), json!(gathered));
                }
                let lightmap_uvs = packer.vec2s(&split.lightmap_uvs);
                attributes.insert("TEXCOORD_1".into(), json!(lightmap_uvs));
                attributes
                    .entry("TEXCOORD_0")
                    .or_insert_with(|| json!(lightmap_uvs));
                target["attributes"] = Value::Object(attributes);
                if let Some(targets) = target.get_mut("targets").and_then(Value::as_array_mut) {
                    for morph in targets {
                        for (name, accessor) in morph.as_object_mut().into_iter().flatten() {
                            if let Some(a) = accessor.as_u64() {
                                *accessor = json!(packer.gathered(
                                    a as usize,
                                    &split.original,
                                    name == "POSITION"
                                )?);
                            }
                        }
                    }
                }
                target["indices"] = json!(packer.indices(&split.triangles));
                target["mode"] = json!(4);
                let material = *shows.entry((primitive.material, atlas)).or_insert_with(|| {
                    match primitive.material {
                        Some(m) if !std::mem::replace(&mut material_used[m], true) => m,
                        Some(m) => {
                            let copy = document["materials"][m].clone();
                            push(&mut document, "materials", copy)
                        }
                        None => push(&mut document, "materials", json!({"name": "lightmap"})),
                    }
                });
                target["material"] = json!(material);
                document["meshes"][mesh]["primitives"][primitive.index] = target;
            }
        }
        // Unlit on a white base colour, as a bake of radiance; then the atlas as that base
        // colour, read through the lightmap coordinates.
        let quantity: HashMap<Option<usize>, Quantity> = shows
            .values()
            .map(|&m| (Some(m), Quantity::Radiance))
            .collect();
        unlit_materials(&mut document, &quantity);
        for (&(_, atlas), &m) in &shows {
            document["materials"][m]["pbrMetallicRoughness"]["baseColorTexture"] =
                json!({"index": textures[atlas], "texCoord": 1});
        }
        let about = json!({
            "texels_per_unit": lightmap.atlases.iter().map(|a| a.texels_per_unit).collect::<Vec<_>>(),
            "charts": lightmap.atlases.iter().map(|a| a.n_charts).collect::<Vec<_>>()
        });
        Ok(finish_lightmapped(document, packer, scale, about))
    }
}

/// The asset's triangle primitives as the scene's input mesh, in the scene's object order:
/// each object the primitives of the node that holds it (none for an object whose node
/// another instance already holds, or that no node holds). The primitives keep the file's
/// vertices, so that a split vertex names the file's vertex it copies.
fn asset_mesh(solution: &Solution<'_>, asset: &GltfAsset) -> InputMesh {
    let mut objects: Vec<InputObject> = solution
        .scene()
        .objects
        .iter()
        .map(|o| InputObject {
            name: o.name.clone(),
            primitives: Vec::new(),
        })
        .collect();
    let object_index = solution.object_index();
    for instance in asset.instances.iter().filter(|i| !i.repeated_node) {
        let Some(&k) = object_index.get(instance.object.as_str()) else {
            continue;
        };
        objects[k].primitives = instance
            .primitives
            .iter()
            .map(|p| InputPrimitive {
                // The glTF material's index; only carried, never looked up in the scene.
                material: MaterialId(p.material.map_or(u32::MAX, |m| m as u32)),
                positions: p.positions.clone(),
                normals: None,
                uvs: None,
                triangles: p.triangles.clone(),
            })
            .collect();
    }
    InputMesh { objects }
}

/// Appends `value` to the document's list `key` (made if absent); its index.
pub(crate) fn push(document: &mut Value, key: &str, value: Value) -> usize {
    let list = document
        .as_object_mut()
        .expect("a glTF document is an object")
        .entry(key)
        .or_insert_with(|| json!([]));
    let list = list.as_array_mut().expect("a glTF list is an array");
    list.push(value);
    list.len() - 1
}
