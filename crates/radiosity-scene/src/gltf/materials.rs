//! glTF materials as ours: baseColorFactor as diffuse reflectance, emissiveFactor times
//! KHR_materials_emissive_strength as emitted radiance, doubleSided as two-sided, and the base
//! colour and emissive textures decoded (sRGB) as texture files are, with their samplers' wrap
//! modes.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::{Vec2, Vec3};
use gltf::texture::WrappingMode;

use super::{GltfFile, relative_file};
use crate::builder::SceneBuilder;
use crate::texture::Sampler;
use crate::warning::Warning;
use crate::{MAX_REFLECTANCE, Material, MaterialId, Texture, Wrap};

/// The file's materials as they are first used, their textures, and what to warn about.
pub(super) struct Materials {
    ids: HashMap<usize, MaterialId>,
    names: Vec<(String, MaterialId)>,
    /// Decoded textures by (image, sampler); `None` for an image that could not be read.
    textures: HashMap<(usize, Option<usize>), Option<Arc<Texture>>>,
    n_clamped: usize,
    first_clamped: Option<String>,
    n_unlit: usize,
}

impl Materials {
    pub(super) fn new() -> Self {
        Self {
            ids: HashMap::new(),
            names: Vec::new(),
            textures: HashMap::new(),
            n_clamped: 0,
            first_clamped: None,
            n_unlit: 0,
        }
    }

    /// The id of a primitive's material, added on first use; a primitive without one gets
    /// the default grey, as OBJ faces without a material do.
    pub(super) fn id(
        &mut self,
        builder: &mut SceneBuilder,
        file: &GltfFile<'_>,
        material: &gltf::Material<'_>,
    ) -> MaterialId {
        let Some(index) = material.index() else {
            return builder.default_material(&file.at);
        };
        if let Some(&id) = self.ids.get(&index) {
            return id;
        }
        let m = self.convert(builder, file, material, index);
        let name = m.name.clone();
        let id = builder.material(m);
        self.ids.insert(index, id);
        self.names.push((name, id));
        id
    }

    fn convert(
        &mut self,
        builder: &mut SceneBuilder,
        file: &GltfFile<'_>,
        material: &gltf::Material<'_>,
        index: usize,
    ) -> Material {
        let name = material
            .name()
            .filter(|n| !n.is_empty())
            .map_or_else(|| format!("material{index}"), str::to_owned);
        let pbr = material.pbr_metallic_roughness();
        let [r, g, b, _] = pbr.base_color_factor();
        let base = Vec3::new(r, g, b);
        let reflectance_texture = pbr
            .base_color_texture()
            .and_then(|info| self.texture_info(builder, file, &info));
        if base.max_element() >= 1.0 {
            // With a texture the factor 1 is the format's default, a multiplier: no warning.
            if pbr.base_color_texture().is_none() {
                self.n_clamped += 1;
                self.first_clamped.get_or_insert_with(|| name.clone());
            }
        }
        let reflectance = Vec3::from(base.to_array().map(|c| c.min(MAX_REFLECTANCE)));
        if material.unlit() {
            self.n_unlit += 1;
        }
        let strength = material.emissive_strength().unwrap_or(1.0);
        let emission = Vec3::from(material.emissive_factor()) * strength;
        let emission_texture = material
            .emissive_texture()
            .and_then(|info| self.texture_info(builder, file, &info));
        Material {
            reflectance,
            emission,
            two_sided: material.double_sided(),
            reflectance_texture,
            emission_texture,
            // glTF names its emissive materials: each is a light group of its own.
            group: Some(name.clone()),
            source: file.at.clone(),
            ..Material::diffuse(name, Vec3::ZERO)
        }
    }

    /// The texture a material's texture reference reads, with its KHR_texture_transform (a
    /// copy of the shared texture where there is one).
    fn texture_info(
        &mut self,
        builder: &mut SceneBuilder,
        file: &GltfFile<'_>,
        info: &gltf::texture::Info<'_>,
    ) -> Option<Arc<Texture>> {
        let texture = self.texture(builder, file, &info.texture())?;
        let Some(transform) = info.texture_transform() else {
            return Some(texture);
        };
        Some(Arc::new(Texture {
            offset: Vec2::from(transform.offset()),
            scale: Vec2::from(transform.scale()),
            rotation: transform.rotation(),
            ..Texture::clone(&texture)
        }))
    }

    /// A texture's decoded image with its sampler's wrapping, shared by every material that
    /// uses the same pair; `None` (and a warning) if its image cannot be read.
    fn texture(
        &mut self,
        builder: &mut SceneBuilder,
        file: &GltfFile<'_>,
        texture: &gltf::Texture<'_>,
    ) -> Option<Arc<Texture>> {
        let sampler = texture.sampler();
        let key = (texture.source().index(), sampler.index());
        if let Some(t) = self.textures.get(&key) {
            return t.clone();
        }
        let decoded = image_texture(builder, file, &texture.source()).map(|t| {
            let (wrap_u, wrap_v) = (wrap(sampler.wrap_s()), wrap(sampler.wrap_t()));
            if (t.wrap_u, t.wrap_v) == (wrap_u, wrap_v) {
                t
            } else {
                Arc::new(Texture {
                    wrap_u,
                    wrap_v,
                    ..Texture::clone(&t)
                })
            }
        });
        self.textures.insert(key, decoded.clone());
        decoded
    }

    /// Pushes the warnings and returns the materials' ids by name.
    pub(super) fn finish(
        self,
        builder: &mut SceneBuilder,
        path: &Path,
    ) -> Vec<(String, MaterialId)> {
        if let Some(first) = self.first_clamped {
            builder.log.push(Warning::GltfReflectanceClamped {
                path: path.to_owned(),
                n_materials: self.n_clamped,
                first,
            });
        }
        if self.n_unlit > 0 {
            builder.log.push(Warning::GltfUnlitAsDiffuse {
                path: path.to_owned(),
                n_materials: self.n_unlit,
            });
        }
        self.names
    }
}

fn wrap(mode: WrappingMode) -> Wrap {
    match mode {
        WrappingMode::ClampToEdge => Wrap::ClampToEdge,
        WrappingMode::MirroredRepeat => Wrap::MirroredRepeat,
        WrappingMode::Repeat => Wrap::Repeat,
    }
}

/// A glTF image's texture, decoded by the scene's texture cache as texture files are (each
/// image once, 16-bit images at full precision): a file beside the glTF by its resolved path,
/// an image inside it (a data URI or a buffer view) by the file's path, `#` and its name.
/// `None`, recorded for the scene's one warning about textures, if it cannot be read or
/// decoded.
fn image_texture(
    builder: &mut SceneBuilder,
    file: &GltfFile<'_>,
    image: &gltf::Image<'_>,
) -> Option<Arc<Texture>> {
    let dir = file.path.parent().unwrap_or(Path::new(""));
    let inside = |what: &str| {
        let name = image
            .name()
            .map_or_else(|| format!("image {}", image.index()), str::to_owned);
        PathBuf::from(format!("{}#{name}{what}", file.path.display()))
    };
    let textures = &mut builder.textures;
    match image.source() {
        gltf::image::Source::Uri { uri, .. } if uri.starts_with("data:") => {
            textures.load_encoded(&inside(" (a data URI)"), &file.at, || {
                gltf::buffer::Data::from_source(gltf::buffer::Source::Uri(uri), None)
                    .map(|d| d.0)
                    .map_err(|e| format!("cannot decode its data URI: {e}"))
            })
        }
        gltf::image::Source::Uri { uri, .. } => match relative_file(dir, uri) {
            Ok(path) => textures.load(&path, Sampler::default(), &file.at),
            Err(why) => textures.load_encoded(Path::new(uri), &file.at, || Err::<Vec<u8>, _>(why)),
        },
        gltf::image::Source::View { view, .. } => {
            textures.load_encoded(&inside(""), &file.at, || {
                let buffer = file.buffers.get(view.buffer().index()).map(|b| &b.0[..]);
                let end = view.offset().checked_add(view.length());
                buffer
                    .zip(end)
                    .and_then(|(bytes, end)| bytes.get(view.offset()..end))
                    .ok_or_else(|| {
                        format!(
                            "buffer view {} runs past the end of its buffer",
                            view.index()
                        )
                    })
            })
        }
    }
}
