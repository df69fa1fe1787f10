//! glTF materials as ours: baseColorFactor as diffuse reflectance, emissiveFactor times
//! KHR_materials_emissive_strength as emitted radiance, doubleSided as two-sided, and the base
//! colour and emissive textures decoded (sRGB) with their samplers' wrap modes.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::Vec3;
use gltf::texture::WrappingMode;

use super::{GltfFile, relative_file};
use crate::builder::SceneBuilder;
use crate::warning::Warning;
use crate::{MAX_REFLECTANCE, Material, MaterialId, SourceLocation, Texture, Wrap};

/// The file's materials as they are first used, their textures, and what to warn about.
pub(super) struct Materials {
    ids: HashMap<usize, MaterialId>,
    names: Vec<(String, MaterialId)>,
    /// Decoded textures by (image, sampler); `None` for an image that could not be read.
    textures: HashMap<(usize, Option<usize>), Option<Arc<Texture>>>,
    n_clamped: usize,
    first_clamped: Option<String>,
    n_unlit: usize,
    /// Images that could not be read: their URI, name or index, and why.
    missing: Vec<(PathBuf, String)>,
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
            missing: Vec::new(),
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
        let m = self.convert(file, material, index);
        let name = m.name.clone();
        let id = builder.material(m);
        self.ids.insert(index, id);
        self.names.push((name, id));
        id
    }

    fn convert(
        &mut self,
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
            .and_then(|info| self.texture(file, &info.texture()));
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
            .and_then(|info| self.texture(file, &info.texture()));
        Material {
            reflectance,
            emission,
            two_sided: material.double_sided(),
            reflectance_texture,
            emission_texture,
            source: file.at.clone(),
            ..Material::diffuse(name, Vec3::ZERO)
        }
    }

    /// A texture's decoded image with its sampler's wrapping, shared by every material that
    /// uses the same pair; `None` (and a warning) if its image cannot be read.
    fn texture(
        &mut self,
        file: &GltfFile<'_>,
        texture: &gltf::Texture<'_>,
    ) -> Option<Arc<Texture>> {
        let image = texture.source();
        let sampler = texture.sampler();
        let key = (image.index(), sampler.index());
        if let Some(t) = self.textures.get(&key) {
            return t.clone();
        }
        let decoded = match decode(file, &image) {
            Ok(mut t) => {
                t.wrap_u = wrap(sampler.wrap_s());
                t.wrap_v = wrap(sampler.wrap_t());
                Some(Arc::new(t))
            }
            Err((name, reason)) => {
                self.missing.push((PathBuf::from(name), reason));
                None
            }
        };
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
        if !self.missing.is_empty() {
            builder.log.push(Warning::MissingTextures {
                files: self.missing,
                first: SourceLocation::named(path),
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

/// An image decoded as a texture (8- or 16-bit sRGB), or its name and why it could not be.
fn decode(file: &GltfFile<'_>, image: &gltf::Image<'_>) -> Result<Texture, (String, String)> {
    let dir = file.path.parent().unwrap_or(Path::new(""));
    let (name, checked) = match image.source() {
        gltf::image::Source::Uri { uri, .. } => {
            let name = if uri.starts_with("data:") {
                image.name().map_or_else(
                    || format!("image {} (a data URI)", image.index()),
                    str::to_owned,
                )
            } else {
                uri.to_owned()
            };
            let checked = if uri.starts_with("data:") {
                Ok(())
            } else {
                relative_file(dir, uri).and_then(|p| {
                    if p.is_file() {
                        Ok(())
                    } else {
                        Err(format!("{} does not exist", p.display()))
                    }
                })
            };
            (name, checked)
        }
        gltf::image::Source::View { view, .. } => {
            let name = image
                .name()
                .map_or_else(|| format!("image {}", image.index()), str::to_owned);
            let buffer_len = file
                .buffers
                .get(view.buffer().index())
                .map_or(0, |b| b.0.len());
            let fits = view
                .offset()
                .checked_add(view.length())
                .is_some_and(|end| end <= buffer_len);
            let checked = if fits {
                Ok(())
            } else {
                Err(format!(
                    "buffer view {} runs past the end of its buffer",
                    view.index()
                ))
            };
            (name, checked)
        }
    };
    checked.map_err(|why| (name.clone(), why))?;
    let data = gltf::image::Data::from_source(image.source(), Some(dir), &file.buffers)
        .map_err(|e| (name.clone(), e.to_string()))?;
    to_texture(&name, &data).ok_or_else(|| {
        (
            name.clone(),
            format!("pixel format {:?} is not supported", data.format),
        )
    })
}

/// The gltf crate's decoded pixels as linear texels: 8-bit channels as they are, 16-bit ones
/// by their high byte; alpha dropped.
fn to_texture(name: &str, data: &gltf::image::Data) -> Option<Texture> {
    use gltf::image::Format;
    let (channels, wide) = match data.format {
        Format::R8 => (1, false),
        Format::R8G8 => (2, false),
        Format::R8G8B8 => (3, false),
        Format::R8G8B8A8 => (4, false),
        Format::R16 => (1, true),
        Format::R16G16 => (2, true),
        Format::R16G16B16 => (3, true),
        Format::R16G16B16A16 => (4, true),
        _ => return None,
    };
    if wide {
        let bytes: Vec<u8> = data
            .pixels
            .chunks_exact(2)
            .map(|c| (u16::from_ne_bytes([c[0], c[1]]) >> 8) as u8)
            .collect();
        Texture::from_srgb8(name, data.width, data.height, channels, &bytes)
    } else {
        Texture::from_srgb8(name, data.width, data.height, channels, &data.pixels)
    }
}
