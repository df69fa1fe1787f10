//! A lightmapped `.glb` of an OBJ or JSON scene: its own polygons (one node per object, one
//! primitive per material, vertices split where lightmap charts meet), `TEXCOORD_1` into the
//! atlas, and the atlas as an 8-bit sRGB PNG (radiance × exposure) that every material shows
//! unlit through `TEXCOORD_1`.

use glam::Vec3;
use radiosity_scene::MaterialId;
use serde_json::{Value, json};

use crate::bake::{Exposure, srgb_u8};
use crate::error::Result;
use crate::glb::Packer;
use crate::lightmap::Lightmap;
use crate::onto_gltf::GltfBake;
use crate::solution::Solution;

impl Solution<'_> {
    /// `lightmap` (made by [`Solution::lightmap`] from this solution) as a glTF document.
    pub fn bake_lightmap(&self, lightmap: &Lightmap, exposure: Exposure) -> Result<GltfBake> {
        let scale = exposure.scale(|| self.auto_exposure());
        let mut packer = Packer {
            bin: Vec::new(),
            views: Vec::new(),
            accessors: Vec::new(),
        };
        let mut images = Vec::new();
        for (k, atlas) in lightmap.atlases.iter().enumerate() {
            let png = atlas_png(&atlas.image, scale);
            let view = packer.view(&png, None);
            images.push(json!({"bufferView": view, "mimeType": "image/png", "name": format!("lightmap{k}")}));
        }
        let textures: Vec<Value> = (0..images.len())
            .map(|k| json!({"source": k, "sampler": 0, "name": format!("lightmap{k}")}))
            .collect();
        let mut materials: Vec<((MaterialId, usize), Value)> = Vec::new();
        let (mut nodes, mut meshes) = (Vec::new(), Vec::new());
        for object in &lightmap.objects {
            let Some(atlas) = object.atlas else { continue };
            let mut primitives = Vec::new();
            for p in object.primitives.iter().filter(|p| !p.triangles.is_empty()) {
                let mut attributes =
                    packer.positions_and_normals(&p.positions, p.normals.as_deref());
                let lightmap_uvs = packer.vec2s(&p.lightmap_uvs);
                // glTF numbers texture coordinate sets from 0: without coordinates of its own,
                // the input's first set is the lightmap's too.
                attributes["TEXCOORD_0"] = match &p.uvs {
                    Some(uvs) => json!(packer.vec2s(uvs)),
                    None => json!(lightmap_uvs),
                };
                attributes["TEXCOORD_1"] = json!(lightmap_uvs);
                let indices = packer.indices(&p.triangles);
                let key = (p.material, atlas);
                let material = match materials.iter().position(|(m, _)| *m == key) {
                    Some(k) => k,
                    None => {
                        let m = self.scene().material(p.material);
                        materials.push((
                            key,
                            json!({
                                "name": m.name,
                                "pbrMetallicRoughness": {
                                    "baseColorFactor": [1.0, 1.0, 1.0, 1.0],
                                    "baseColorTexture": {"index": atlas, "texCoord": 1},
                                    "metallicFactor": 0.0,
                                    "roughnessFactor": 1.0
                                },
                                "doubleSided": m.two_sided,
                                "extensions": {"KHR_materials_unlit": {}}
                            }),
                        ));
                        materials.len() - 1
                    }
                };
                primitives.push(json!({
                    "attributes": attributes,
                    "indices": indices,
                    "material": material,
                    "mode": 4
                }));
            }
            if primitives.is_empty() {
                continue;
            }
            meshes.push(json!({"name": object.name, "primitives": primitives}));
            nodes.push(json!({"name": object.name, "mesh": meshes.len() - 1}));
        }
        packer.align();
        let mut document = crate::glb::our_document(nodes.len());
        let more = json!({
            "samplers": [{"magFilter": 9729, "minFilter": 9729, "wrapS": 33071, "wrapT": 33071}],
            "buffers": [{"byteLength": packer.bin.len()}],
            "extras": {"radiosity": {
                "exposure_scale": scale,
                "lightmap": "TEXCOORD_1 reads the atlas: linear outgoing radiance times exposure_scale, clamped to [0, 1], sRGB encoded",
                "texels_per_unit": lightmap.atlases.iter().map(|a| a.texels_per_unit).collect::<Vec<_>>(),
                "charts": lightmap.atlases.iter().map(|a| a.n_charts).collect::<Vec<_>>()
            }}
        });
        if let (Some(d), Value::Object(more)) = (document.as_object_mut(), more) {
            d.extend(more);
        }
        for (key, list) in [
            ("nodes", nodes),
            ("meshes", meshes),
            ("materials", materials.into_iter().map(|(_, m)| m).collect()),
            ("images", images),
            ("textures", textures),
            ("accessors", std::mem::take(&mut packer.accessors)),
            ("bufferViews", std::mem::take(&mut packer.views)),
        ] {
            if !list.is_empty() {
                document[key] = Value::Array(list);
            }
        }
        // A lightmap's accuracy is the atlas's, not a vertex representation's: no per-object
        // figures.
        Ok(GltfBake::new(document, packer.bin, Vec::new()))
    }
}

/// An atlas as an 8-bit sRGB PNG of radiance × `scale`, clamped to [0, 1].
pub(crate) fn atlas_png(image: &crate::image_io::Image, scale: f32) -> Vec<u8> {
    let bytes: Vec<u8> = image
        .pixels()
        .iter()
        .flat_map(|l| {
            (*l * scale)
                .clamp(Vec3::ZERO, Vec3::ONE)
                .to_array()
                .map(srgb_u8)
        })
        .collect();
    let mut png = Vec::new();
    ::image::ImageEncoder::write_image(
        ::image::codecs::png::PngEncoder::new(&mut png),
        &bytes,
        image.width(),
        image.height(),
        ::image::ExtendedColorType::Rgb8,
    )
    .expect("encoding a PNG in memory does not fail");
    png
}
