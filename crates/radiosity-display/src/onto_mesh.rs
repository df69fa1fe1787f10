//! The solution on the scene's own polygons (`bake --onto input` for OBJ and JSON scenes): a
//! `.glb` with one node per scene object and one primitive per material, whose vertices are
//! the input's own corners (a corner per distinct position, normal and texture coordinate, as
//! an OBJ file's `v/vt/vn` triples are), its polygons fanned into triangles in the input's
//! winding, its normals and UVs as the file gave them, and its materials unlit with their
//! base colour and texture where `COLOR_0` carries light.

use std::collections::HashMap;
use std::sync::Arc;

use glam::{Vec2, Vec3};
use radiosity_scene::{MaterialId, Scene, Texture, Wrap};
use serde_json::{Value, json};

use crate::bake::srgb_u8;
use crate::error::{Error, Result};
use crate::glb::Packer;
use crate::groups::group_keys;
use crate::onto::Quantity;
use crate::onto_gltf::{GltfBake, OntoOptions, Tally, put_layers};
use crate::solution::Solution;

/// A scene's polygons as the user's own mesh, taken before anything (orientation, meshing)
/// changes them.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct InputMesh {
    /// One per scene object, in scene order.
    pub objects: Vec<InputObject>,
}

/// One scene object's polygons, by material.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct InputObject {
    /// The object's name.
    pub name: String,
    /// One primitive per material, in order of first use.
    pub primitives: Vec<InputPrimitive>,
}

/// The polygons of one material in one object, their corners shared where the input shares
/// them.
#[derive(Clone, Debug, PartialEq)]
pub struct InputPrimitive {
    /// The material.
    pub material: MaterialId,
    /// Vertex positions, world space.
    pub positions: Vec<Vec3>,
    /// Vertex normals, where every polygon gave them.
    pub normals: Option<Vec<Vec3>>,
    /// Texture coordinates (glTF's convention, v down), where any polygon gave them (0 for
    /// the others).
    pub uvs: Option<Vec<Vec2>>,
    /// Each polygon fanned from its first corner, counter-clockwise seen from its front.
    pub triangles: Vec<[u32; 3]>,
}

/// What makes two corners one vertex: position, normal (or, without normals, the smoothing
/// group, and for faces in none the face's plane, so that flat faces stay flat) and UV bits.
type CornerKey = ([u32; 3], [u32; 3], [u32; 2], [i32; 3], u32);

impl InputMesh {
    /// The scene's polygons (before orientation), one primitive per object and material.
    pub fn from_scene(scene: &Scene) -> InputMesh {
        let objects = scene
            .objects
            .iter()
            .map(|object| {
                let mut order: Vec<MaterialId> = Vec::new();
                for p in &object.polygons {
                    if !order.contains(&p.material) {
                        order.push(p.material);
                    }
                }
                let primitives = order
                    .into_iter()
                    .map(|material| {
                        let polygons: Vec<_> = object
                            .polygons
                            .iter()
                            .filter(|p| p.material == material)
                            .collect();
                        let with_normals = polygons.iter().all(|p| p.normals.is_some());
                        let with_uvs = polygons.iter().any(|p| p.uvs.is_some());
                        let mut primitive = InputPrimitive {
                            material,
                            positions: Vec::new(),
                            normals: with_normals.then(Vec::new),
                            uvs: with_uvs.then(Vec::new),
                            triangles: Vec::new(),
                        };
                        let mut index: HashMap<CornerKey, u32> = HashMap::new();
                        for p in polygons {
                            let plane = if with_normals || p.smoothing_group != 0 {
                                [0; 3]
                            } else {
                                (p.normal() * 1e4).round().as_ivec3().to_array()
                            };
                            let corners: Vec<u32> = (0..p.vertices.len())
                                .map(|k| {
                                    let position = p.vertices[k];
                                    let normal = p.normals.as_ref().map_or(Vec3::ZERO, |n| n[k]);
                                    let uv = p.uvs.as_ref().map_or(Vec2::ZERO, |t| t[k]);
                                    let key = (
                                        position.to_array().map(f32::to_bits),
                                        normal.to_array().map(f32::to_bits),
                                        uv.to_array().map(f32::to_bits),
                                        plane,
                                        p.smoothing_group,
                                    );
                                    *index.entry(key).or_insert_with(|| {
                                        primitive.positions.push(position);
                                        if let Some(n) = &mut primitive.normals {
                                            n.push(normal);
                                        }
                                        if let Some(t) = &mut primitive.uvs {
                                            t.push(uv);
                                        }
                                        (primitive.positions.len() - 1) as u32
                                    })
                                })
                                .collect();
                            for k in 1..corners.len() - 1 {
                                primitive
                                    .triangles
                                    .push([corners[0], corners[k], corners[k + 1]]);
                            }
                        }
                        primitive
                    })
                    .collect();
                InputObject {
                    name: object.name.clone(),
                    primitives,
                }
            })
            .collect();
        InputMesh { objects }
    }
}

impl Solution<'_> {
    /// The solution put onto `input`, this scene's own polygons ([`InputMesh::from_scene`] of
    /// the scene as loaded), as a glTF document.
    pub fn bake_onto_mesh(&self, input: &InputMesh, options: &OntoOptions) -> Result<GltfBake> {
        let scene = self.scene();
        if input.objects.len() != scene.objects.len() {
            return Err(Error::Mismatch(format!(
                "the input mesh has {} objects, the scene {}: it is another scene's",
                input.objects.len(),
                scene.objects.len()
            )));
        }
        let exposure = options.exposure.scale(|| self.auto_exposure());
        let mut packer = Packer {
            bin: Vec::new(),
            views: Vec::new(),
            accessors: Vec::new(),
        };
        let mut materials = Materials::default();
        let keys = group_keys(self.values().group_names());
        let (mut nodes, mut meshes, mut objects) = (Vec::new(), Vec::new(), Vec::new());
        for (k, object) in input.objects.iter().enumerate() {
            if object.primitives.is_empty() {
                continue;
            }
            let onto = self.onto(k);
            let mut tally = Tally::default();
            let mut primitives = Vec::new();
            for p in &object.primitives {
                let material = scene.material(p.material);
                let quantity = options
                    .colours
                    .quantity(material.reflectance_texture.is_some());
                let transfer = onto.transfer(&p.positions, &p.triangles, quantity);
                let colours = tally.add(&transfer, p.positions.len(), p.triangles.len(), exposure);
                let mut attributes =
                    packer.positions_and_normals(&p.positions, p.normals.as_deref());
                if let Some(uvs) = &p.uvs {
                    attributes["TEXCOORD_0"] = json!(packer.vec2s(uvs));
                }
                attributes["COLOR_0"] = json!(packer.vec3s(&colours));
                attributes["_RADIANCE"] = json!(packer.vec3s(&transfer.radiance));
                let indices = packer.indices(&p.triangles);
                let material = materials.index(scene, p.material, quantity, &mut packer);
                let mut primitive = json!({
                    "attributes": attributes,
                    "indices": indices,
                    "material": material,
                    "mode": 4
                });
                put_layers(&mut primitive, &mut packer, &transfer, &keys);
                primitives.push(primitive);
            }
            meshes.push(json!({"name": object.name, "primitives": primitives}));
            nodes.push(json!({"name": object.name, "mesh": meshes.len() - 1}));
            objects.push(tally.finish(&object.name));
        }
        packer.align();
        let mut document = crate::glb::our_document(nodes.len());
        let more = json!({
            "extras": {"radiosity": {
                "exposure_scale": exposure,
                "COLOR_0": "base colour x COLOR_0 is the linear outgoing radiance times exposure_scale (clamped to [0, 1]) under KHR_materials_unlit",
                "_RADIANCE": "linear outgoing radiance L = B/pi, W sr^-1 m^-2"
            }}
        });
        if let (Some(d), Value::Object(more)) = (document.as_object_mut(), more) {
            d.extend(more);
        }
        self.put_groups(&mut document);
        for (key, list) in [
            ("nodes", nodes),
            ("meshes", meshes),
            ("materials", materials.list),
            ("textures", materials.textures),
            ("images", materials.images),
            ("samplers", materials.samplers),
            ("accessors", std::mem::take(&mut packer.accessors)),
            ("bufferViews", std::mem::take(&mut packer.views)),
        ] {
            if !list.is_empty() {
                document[key] = Value::Array(list);
            }
        }
        if materials.transformed {
            document["extensionsUsed"] = json!(["KHR_materials_unlit", "KHR_texture_transform"]);
        }
        if !packer.bin.is_empty() {
            document["buffers"] = json!([{"byteLength": packer.bin.len()}]);
        }
        Ok(GltfBake::new(document, packer.bin, objects))
    }
}

/// The output's materials, textures, images and samplers, each made once.
#[derive(Default)]
struct Materials {
    list: Vec<Value>,
    by_key: HashMap<(MaterialId, bool), usize>,
    textures: Vec<Value>,
    images: Vec<Value>,
    samplers: Vec<Value>,
    image_of: HashMap<*const Texture, usize>,
    transformed: bool,
}

impl Materials {
    /// The output material for scene material `id` with `COLOR_0` holding `quantity`.
    fn index(
        &mut self,
        scene: &Scene,
        id: MaterialId,
        quantity: Quantity,
        packer: &mut Packer,
    ) -> usize {
        let light = quantity == Quantity::Light;
        if let Some(&k) = self.by_key.get(&(id, light)) {
            return k;
        }
        let material = scene.material(id);
        let mut pbr = json!({"metallicFactor": 0.0, "roughnessFactor": 1.0});
        if light {
            let rho = material.reflectance;
            pbr["baseColorFactor"] = json!([rho.x, rho.y, rho.z, 1.0]);
            if let Some(texture) = &material.reflectance_texture {
                pbr["baseColorTexture"] = self.texture(texture, packer);
            }
        } else {
            pbr["baseColorFactor"] = json!([1.0, 1.0, 1.0, 1.0]);
        }
        self.list.push(json!({
            "name": material.name,
            "pbrMetallicRoughness": pbr,
            "doubleSided": material.two_sided,
            "extensions": {"KHR_materials_unlit": {}}
        }));
        let k = self.list.len() - 1;
        self.by_key.insert((id, light), k);
        k
    }

    /// A texture reference to `texture`, its texels written as an 8-bit sRGB PNG once however
    /// many materials read it.
    fn texture(&mut self, texture: &Arc<Texture>, packer: &mut Packer) -> Value {
        let image = match self.image_of.get(&Arc::as_ptr(texture)) {
            Some(&i) => i,
            None => {
                let bytes: Vec<u8> = texture
                    .texels
                    .iter()
                    .flat_map(|t| t.to_array().map(srgb_u8))
                    .collect();
                let mut png = Vec::new();
                let encoder = ::image::codecs::png::PngEncoder::new(&mut png);
                ::image::ImageEncoder::write_image(
                    encoder,
                    &bytes,
                    texture.width,
                    texture.height,
                    ::image::ExtendedColorType::Rgb8,
                )
                .expect("encoding a PNG in memory does not fail");
                let view = packer.view(&png, None);
                self.images
                    .push(json!({"bufferView": view, "mimeType": "image/png"}));
                self.image_of
                    .insert(Arc::as_ptr(texture), self.images.len() - 1);
                self.images.len() - 1
            }
        };
        let wrap = |w: Wrap| match w {
            Wrap::Repeat => 10497,
            Wrap::ClampToEdge => 33071,
            Wrap::MirroredRepeat => 33648,
        };
        self.samplers
            .push(json!({"wrapS": wrap(texture.wrap_u), "wrapT": wrap(texture.wrap_v)}));
        self.textures
            .push(json!({"source": image, "sampler": self.samplers.len() - 1}));
        let mut info = json!({"index": self.textures.len() - 1});
        if texture.offset != Vec2::ZERO || texture.scale != Vec2::ONE || texture.rotation != 0.0 {
            self.transformed = true;
            info["extensions"] = json!({"KHR_texture_transform": {
                "offset": texture.offset.to_array(),
                "scale": texture.scale.to_array(),
                "rotation": texture.rotation
            }});
        }
        info
    }
}
