//! Lightmaps put into the user's own glTF document, the node hierarchy, meshes, materials and
//! every vertex attribute kept: through the author's own `TEXCOORD_1`, or in charts made for
//! it (each baked primitive's vertices split where charts meet, every attribute and morph
//! target copied to the split vertices, `TEXCOORD_1` added). Each baked material shows its
//! atlas unlit, or keeps its own shading and reads the irradiance through `MOZ_lightmap`.

use std::collections::{HashMap, HashSet};

use radiosity_scene::{GltfAsset, GltfInstance, MaterialId};
use serde_json::{Value, json};

use crate::bake::Exposure;
use crate::error::Result;
use crate::glb::Packer;
use crate::image_io::Image;
use crate::lightmap::{Atlas, AtlasLayout, Lightmap};
use crate::lightmap_gltf::atlas_png;
use crate::onto::Quantity;
use crate::onto_gltf::{GltfBake, declare_extension, put_array, repack, unlit_materials};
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
        materials: LightmapMaterials,
    ) -> Result<GltfBake> {
        let (mut document, mut packer) = repack(asset);
        let object_index = self.object_index();
        // Per instance held by a node of its own, its object's lightmap, if it has an atlas.
        let baked_of = |instance: &GltfInstance| {
            let object = *object_index.get(instance.object.as_str())?;
            let baked = &lightmap.objects[object];
            Some((baked, baked.atlas?)).filter(|_| !instance.repeated_node)
        };
        let mut baked = HashSet::new();
        for instance in &asset.instances {
            if let Some((lightmapped, _)) = baked_of(instance) {
                for (p, split) in instance.primitives.iter().zip(&lightmapped.primitives) {
                    if !split.triangles.is_empty() {
                        baked.insert((instance.mesh, p.index));
                    }
                }
            }
        }
        let mut shows = Shows::new(&document, &baked);
        // Copies of a shared mesh are made from the mesh as written, before any is rewritten.
        let written = document["meshes"].clone();
        let mut mesh_taken = vec![false; document["meshes"].as_array().map_or(0, Vec::len)];
        for instance in &asset.instances {
            let Some((baked, atlas)) = baked_of(instance) else {
                continue;
            };
            let mesh = if std::mem::replace(&mut mesh_taken[instance.mesh], true) {
                let copy = written[instance.mesh].clone();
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
                target["material"] =
                    json!(shows.material(&mut document, primitive.material, atlas));
                document["meshes"][mesh]["primitives"][primitive.index] = target;
            }
        }
        let radiance: Vec<&Image> = lightmap.atlases.iter().map(|a| &a.image).collect();
        let irradiance = match materials {
            LightmapMaterials::Unlit => None,
            LightmapMaterials::MozLightmap => Some(self.irradiance_atlases(lightmap)?),
        };
        let about = json!({
            "texels_per_unit": lightmap.atlases.iter().map(|a| a.texels_per_unit).collect::<Vec<_>>(),
            "charts": lightmap.atlases.iter().map(|a| a.n_charts).collect::<Vec<_>>()
        });
        let scale = exposure.scale(|| self.auto_exposure());
        let atlases = Atlases {
            radiance: &radiance,
            irradiance: irradiance.as_deref(),
            scale,
        };
        Ok(finish(document, packer, &shows, &atlases, about))
    }

    /// `atlas` (made by [`Solution::lightmap_gltf`] from this solution) put into `asset`, the
    /// glTF file the scene was loaded from: the document as written (hierarchy, meshes,
    /// vertices, attributes), the atlas as one more image, and every baked primitive's
    /// material showing it through `TEXCOORD_1` as `materials` says (unlit, its base colour
    /// texture and lighting extensions moved to its extras; or lit, with `MOZ_lightmap`).
    pub fn bake_lightmap_onto_gltf(
        &self,
        asset: &GltfAsset,
        atlas: &Atlas,
        exposure: Exposure,
        materials: LightmapMaterials,
    ) -> Result<GltfBake> {
        let (mut document, packer) = repack(asset);
        let baked: HashSet<(usize, usize)> = asset
            .instances
            .iter()
            .flat_map(|i| {
                i.primitives
                    .iter()
                    .filter(|p| p.lightmap_uvs.is_some())
                    .map(|p| (i.mesh, p.index))
            })
            .collect();
        let mut shows = Shows::new(&document, &baked);
        for instance in &asset.instances {
            for p in instance
                .primitives
                .iter()
                .filter(|p| p.lightmap_uvs.is_some())
            {
                let material = shows.material(&mut document, p.material, 0);
                document["meshes"][instance.mesh]["primitives"][p.index]["material"] =
                    json!(material);
            }
        }
        let irradiance = match materials {
            LightmapMaterials::Unlit => None,
            LightmapMaterials::MozLightmap => {
                Some(vec![self.irradiance_gltf(asset, atlas.image.width())?])
            }
        };
        let scale = exposure.scale(|| self.auto_exposure());
        let atlases = Atlases {
            radiance: &[&atlas.image],
            irradiance: irradiance.as_deref(),
            scale,
        };
        let about = json!({"texels_per_unit": atlas.texels_per_unit});
        Ok(finish(document, packer, &shows, &atlases, about))
    }
}

/// What a lightmapped glTF document's materials show.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum LightmapMaterials {
    /// Unlit on a white base colour, the atlas of radiance as that base colour: every viewer
    /// shows the light as computed, and nothing else.
    #[default]
    Unlit,
    /// The author's own lit materials, kept, with the atlas of irradiance through the
    /// `MOZ_lightmap` extension (three.js's `lightMap`, as Mozilla Hubs reads it): a viewer
    /// that knows it lights each material's base colour from the atlas; one that does not
    /// shows the materials as written.
    MozLightmap,
}

/// How lightmaps are written: the exposure of the radiance atlas in a `.glb` (unlit), whether
/// tone-mapped PNGs go beside the linear EXRs, and what a glTF document's materials show.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LightmapOptions {
    /// From radiance to the 8-bit atlas an unlit `.glb` and the PNGs hold.
    pub exposure: Exposure,
    /// Also write each atlas tone mapped, as `.png`, beside its `.exr`.
    pub png: bool,
    /// What the materials of a glTF scene's own document show.
    pub materials: LightmapMaterials,
}

/// The atlases a document shows: radiance (× `scale` in the unlit PNGs), and irradiance for
/// `MOZ_lightmap`.
struct Atlases<'a> {
    radiance: &'a [&'a Image],
    irradiance: Option<&'a [Image]>,
    scale: f32,
}

/// Which material shows which atlas: per (the primitive's material, atlas), the document's
/// material for it (the primitive's own on its first atlas, a copy for each further one, a new
/// one for a primitive without material).
struct Shows {
    map: HashMap<(Option<usize>, usize), usize>,
    used: Vec<bool>,
}

impl Shows {
    /// No material shown yet; those of primitives outside `baked` (mesh, primitive: points,
    /// lines, primitives without area or whose object has no atlas) count as used, so that a
    /// baked primitive sharing one gets a copy and they keep theirs as written.
    fn new(document: &Value, baked: &HashSet<(usize, usize)>) -> Shows {
        let mut used = vec![false; document["materials"].as_array().map_or(0, Vec::len)];
        for (m, mesh) in document["meshes"]
            .as_array()
            .into_iter()
            .flatten()
            .enumerate()
        {
            for (k, p) in mesh["primitives"]
                .as_array()
                .into_iter()
                .flatten()
                .enumerate()
            {
                if let Some(material) = p["material"].as_u64()
                    && !baked.contains(&(m, k))
                    && let Some(flag) = used.get_mut(material as usize)
                {
                    *flag = true;
                }
            }
        }
        Shows {
            map: HashMap::new(),
            used,
        }
    }

    /// The material a primitive of `material` shows `atlas` with.
    fn material(&mut self, document: &mut Value, material: Option<usize>, atlas: usize) -> usize {
        let used = &mut self.used;
        *self
            .map
            .entry((material, atlas))
            .or_insert_with(|| match material {
                Some(m) if m < used.len() && !std::mem::replace(&mut used[m], true) => m,
                Some(m) if m < used.len() => {
                    let copy = document["materials"][m].clone();
                    push(document, "materials", copy)
                }
                _ => push(
                    document,
                    "materials",
                    json!({"name": "lightmap", "pbrMetallicRoughness": {"metallicFactor": 0.0}}),
                ),
            })
    }
}

/// The document with its atlases as images and textures and every material of `shows` showing
/// its atlas, unlit or through `MOZ_lightmap`; `about` (the atlases' figures) and how to read
/// them in the document's extras; ready to write.
fn finish(
    mut document: Value,
    mut packer: Packer,
    shows: &Shows,
    atlases: &Atlases<'_>,
    about: Value,
) -> GltfBake {
    let sampler = push(
        &mut document,
        "samplers",
        json!({"magFilter": 9729, "minFilter": 9729, "wrapS": 33071, "wrapT": 33071}),
    );
    // Per atlas: its texture, and the factor from a texel's value to the quantity it holds.
    let mut textures = Vec::new();
    for (k, radiance) in atlases.radiance.iter().enumerate() {
        let (png, intensity) = match atlases.irradiance {
            Some(irradiance) => {
                let image = &irradiance[k];
                let top = image
                    .pixels()
                    .iter()
                    .map(|e| e.max_element())
                    .fold(0.0f32, f32::max);
                let scale = if top > 0.0 { 1.0 / top } else { 1.0 };
                (atlas_png(image, scale), 1.0 / scale)
            }
            None => (atlas_png(radiance, atlases.scale), 1.0 / atlases.scale),
        };
        let view = packer.view(&png, None);
        let name = format!("lightmap{k}");
        let image = push(
            &mut document,
            "images",
            json!({"bufferView": view, "mimeType": "image/png", "name": name}),
        );
        let texture = push(
            &mut document,
            "textures",
            json!({"source": image, "sampler": sampler, "name": name}),
        );
        textures.push((texture, intensity));
    }
    let mut shown: Vec<(usize, usize)> = shows.map.iter().map(|(&(_, a), &m)| (m, a)).collect();
    shown.sort_unstable();
    let how = match atlases.irradiance {
        None => {
            // Unlit on a white base colour, as a bake of radiance; then the atlas as that base
            // colour, read through the lightmap coordinates.
            let quantity: HashMap<Option<usize>, Quantity> = shown
                .iter()
                .map(|&(m, _)| (Some(m), Quantity::Radiance))
                .collect();
            unlit_materials(&mut document, &quantity);
            for &(m, atlas) in &shown {
                document["materials"][m]["pbrMetallicRoughness"]["baseColorTexture"] =
                    json!({"index": textures[atlas].0, "texCoord": 1});
            }
            json!({
                "exposure_scale": atlases.scale,
                "lightmap": "TEXCOORD_1 reads the atlas: linear outgoing radiance times exposure_scale, clamped to [0, 1], sRGB encoded",
            })
        }
        Some(_) => {
            for &(m, atlas) in &shown {
                let (texture, intensity) = textures[atlas];
                document["materials"][m]["extensions"]["MOZ_lightmap"] =
                    json!({"index": texture, "texCoord": 1, "intensity": intensity});
            }
            declare_extension(&mut document, "MOZ_lightmap");
            json!({
                "lightmap": "MOZ_lightmap reads the atlas through TEXCOORD_1: irradiance E (W m^-2) = the texel's linear value (sRGB decoded) times intensity; the outgoing radiance is base colour x E / pi",
            })
        }
    };
    let mut extras = how;
    if let (Some(extras), Value::Object(about)) = (extras.as_object_mut(), about) {
        extras.extend(about);
    }
    document["extras"]["radiosity"] = extras;
    packer.align();
    put_array(
        &mut document,
        "accessors",
        std::mem::take(&mut packer.accessors),
    );
    put_array(
        &mut document,
        "bufferViews",
        std::mem::take(&mut packer.views),
    );
    document["buffers"] = json!([{"byteLength": packer.bin.len()}]);
    // A lightmap's accuracy is the atlas's, not a vertex representation's: no per-object
    // figures.
    GltfBake::new(document, packer.bin, Vec::new())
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
