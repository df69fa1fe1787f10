//! Texture files and glTF images: decoded once each through the `image` crate into linear RGB
//! [`Texture`]s, sampled bilinearly with their wrap modes, and the warnings about files that
//! could not be read and reflectance that a texture would push to 1.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::{Vec2, Vec3};

use crate::scene::srgb_to_linear;
use crate::warning::{Warning, WarningLog};
use crate::{MAX_REFLECTANCE, Material, SourceLocation, Texture, Wrap};

/// How a material reads its texture, as an MTL map's options give it: wrap (`-clamp on` clamps
/// both axes) and the transform `uv · scale + offset` in glTF's convention (see
/// [`Texture::scale`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Sampler {
    pub(crate) wrap: Wrap,
    pub(crate) offset: Vec2,
    pub(crate) scale: Vec2,
}

impl Default for Sampler {
    fn default() -> Self {
        Self {
            wrap: Wrap::Repeat,
            offset: Vec2::ZERO,
            scale: Vec2::ONE,
        }
    }
}

/// The textures of one scene load, each file decoded once however many materials name it,
/// and the files that could not be read, for one warning.
#[derive(Debug, Default)]
pub(crate) struct TextureCache {
    /// Decoded files (or why not), by path.
    decoded: HashMap<PathBuf, std::result::Result<Arc<Texture>, String>>,
    /// Files that could not be read, with the reason, in the order first named.
    unreadable: Vec<(PathBuf, String)>,
    /// The material that first named an unreadable file.
    first: Option<SourceLocation>,
}

impl TextureCache {
    /// The texture of the file at `path` read with `sampler`, or `None` (recorded for the
    /// warning) if the file cannot be read or decoded. `at` is the material naming it.
    pub(crate) fn load(
        &mut self,
        path: &Path,
        sampler: Sampler,
        at: &SourceLocation,
    ) -> Option<Arc<Texture>> {
        self.load_with(path, sampler, at, || decode_file(path))
    }

    /// The texture of an encoded image kept inside a scene file (a glTF data URI or buffer
    /// view), known as `name`, decoded as a file is; `bytes` gives its encoded bytes, or why it
    /// has none. `None` (recorded for the warning) if it cannot be had or decoded.
    pub(crate) fn load_encoded<B: AsRef<[u8]>>(
        &mut self,
        name: &Path,
        at: &SourceLocation,
        bytes: impl FnOnce() -> std::result::Result<B, String>,
    ) -> Option<Arc<Texture>> {
        self.load_with(name, Sampler::default(), at, || {
            decode_bytes(name, bytes()?.as_ref())
        })
    }

    /// The texture known as `path`, decoded by `decode` the first time it is asked for.
    fn load_with(
        &mut self,
        path: &Path,
        sampler: Sampler,
        at: &SourceLocation,
        decode: impl FnOnce() -> std::result::Result<Texture, String>,
    ) -> Option<Arc<Texture>> {
        let decoded = self
            .decoded
            .entry(path.to_owned())
            .or_insert_with(|| decode().map(Arc::new));
        match decoded {
            Ok(texture) if sampler == Sampler::default() => Some(texture.clone()),
            Ok(texture) => Some(Arc::new(Texture {
                wrap_u: sampler.wrap,
                wrap_v: sampler.wrap,
                offset: sampler.offset,
                scale: sampler.scale,
                ..Texture::clone(texture)
            })),
            Err(reason) => {
                if !self.unreadable.iter().any(|(p, _)| p == path) {
                    self.unreadable.push((path.to_owned(), reason.clone()));
                    self.first.get_or_insert_with(|| at.clone());
                }
                None
            }
        }
    }

    /// Pushes the one warning that lists the unreadable files, if any.
    pub(crate) fn warn(&mut self, log: &mut WarningLog) {
        if let Some(first) = self.first.take() {
            log.push(Warning::MissingTextures {
                files: std::mem::take(&mut self.unreadable),
                first,
            });
        }
    }
}

/// Decodes an image file into linear RGB (see [`to_texture`]).
impl Texture {
    /// Reads the image file at `path` (PNG, JPEG, EXR, … by its signature) as a repeating
    /// texture: 8- and 16-bit images as sRGB-encoded, float images as linear; alpha ignored.
    pub fn read(path: impl AsRef<Path>) -> crate::Result<Texture> {
        let path = path.as_ref();
        decode_file(path).map_err(|e| crate::Error::Invalid {
            at: SourceLocation::named(path),
            message: format!("cannot read the texture: {e}"),
        })
    }
}

fn decode_file(path: &Path) -> std::result::Result<Texture, String> {
    let image = image::ImageReader::open(path)
        .map_err(|e| e.to_string())?
        .with_guessed_format()
        .map_err(|e| e.to_string())?
        .decode()
        .map_err(|e| e.to_string())?;
    to_texture(path.display().to_string(), image)
}

/// Decodes an image's encoded bytes (PNG, JPEG, … by their signature) into linear RGB (see
/// [`to_texture`]); `name` names it.
fn decode_bytes(name: &Path, bytes: &[u8]) -> std::result::Result<Texture, String> {
    let image = image::ImageReader::new(std::io::Cursor::new(bytes))
        .with_guessed_format()
        .map_err(|e| e.to_string())?
        .decode()
        .map_err(|e| e.to_string())?;
    to_texture(name.display().to_string(), image)
}

/// A decoded image as linear RGB texels: 8- and 16-bit images as sRGB-encoded (16-bit at full
/// precision), float images (HDR, EXR) as linear; alpha is ignored.
fn to_texture(name: String, image: image::DynamicImage) -> std::result::Result<Texture, String> {
    let (width, height) = (image.width(), image.height());
    let texture = match image {
        image::DynamicImage::ImageLuma8(i) => Texture::from_srgb8(name, width, height, 1, &i),
        image::DynamicImage::ImageLumaA8(i) => Texture::from_srgb8(name, width, height, 2, &i),
        image::DynamicImage::ImageRgb8(i) => Texture::from_srgb8(name, width, height, 3, &i),
        image::DynamicImage::ImageRgba8(i) => Texture::from_srgb8(name, width, height, 4, &i),
        image::DynamicImage::ImageRgb32F(i) => {
            let texels = i.pixels().map(|p| Vec3::from(p.0)).collect();
            Texture::from_linear(name, width, height, texels)
        }
        image::DynamicImage::ImageRgba32F(i) => {
            let texels = i.pixels().map(|p| Vec3::new(p[0], p[1], p[2])).collect();
            Texture::from_linear(name, width, height, texels)
        }
        other => {
            // 16-bit (and any other integer) images: sRGB-encoded, decoded at full precision.
            let rgb = other.into_rgb16();
            let decode16 = |c: u16| srgb_to_linear(f64::from(c) / 65535.0);
            let texels = rgb
                .pixels()
                .map(|p| Vec3::new(decode16(p[0]), decode16(p[1]), decode16(p[2])))
                .collect();
            Texture::from_linear(name, width, height, texels)
        }
    };
    texture.ok_or_else(|| "the image holds no texels, or texels that are not finite and ≥ 0".into())
}

/// `a + (b − a)·t`: exactly `a` where `b = a`, so a uniform texture reads exactly its colour.
fn lerp(a: Vec3, b: Vec3, t: f32) -> Vec3 {
    a + (b - a) * t
}

/// The texel index `i` of an axis of `n` texels, wrapped.
fn wrap_index(i: i64, n: u32, wrap: Wrap) -> usize {
    let n = i64::from(n);
    let k = match wrap {
        Wrap::Repeat => i.rem_euclid(n),
        Wrap::ClampToEdge => i.clamp(0, n - 1),
        Wrap::MirroredRepeat => {
            let m = i.rem_euclid(2 * n);
            if m < n { m } else { 2 * n - 1 - m }
        }
    };
    k as usize
}

impl Texture {
    /// A texture from linear RGB texels (row 0 at the top), repeating. `None` if `texels` does
    /// not hold `width · height` texels, a size is zero, or a texel is not finite and ≥ 0.
    pub fn from_linear(
        name: impl Into<String>,
        width: u32,
        height: u32,
        texels: Vec<Vec3>,
    ) -> Option<Texture> {
        let n = (width as usize).checked_mul(height as usize)?;
        if n == 0
            || texels.len() != n
            || !texels
                .iter()
                .all(|t| t.is_finite() && t.min_element() >= 0.0)
        {
            return None;
        }
        Some(Texture {
            name: name.into(),
            width,
            height,
            texels,
            wrap_u: Wrap::Repeat,
            wrap_v: Wrap::Repeat,
            offset: Vec2::ZERO,
            scale: Vec2::ONE,
            rotation: 0.0,
        })
    }

    /// Texture coordinates after the texture's scale, rotation and offset.
    pub fn transform(&self, uv: Vec2) -> Vec2 {
        let scaled = uv * self.scale;
        let turned = if self.rotation == 0.0 {
            scaled
        } else {
            let (sin, cos) = self.rotation.sin_cos();
            Vec2::new(
                cos * scaled.x + sin * scaled.y,
                cos * scaled.y - sin * scaled.x,
            )
        };
        turned + self.offset
    }

    /// The texel at column `x`, row `y` (any integers: wrapped per axis).
    pub fn texel(&self, x: i64, y: i64) -> Vec3 {
        let i = wrap_index(x, self.width, self.wrap_u);
        let j = wrap_index(y, self.height, self.wrap_v);
        self.texels[j * self.width as usize + i]
    }

    /// The bilinearly filtered value at texture coordinates `uv` (glTF's convention, before
    /// [`Texture::scale`] and [`Texture::offset`] apply), texel centres at half-integers of
    /// `uv · size`, as OpenGL, glTF viewers and Mitsuba's `bitmap` filter them.
    pub fn sample(&self, uv: Vec2) -> Vec3 {
        let uv = self.transform(uv);
        let x = f64::from(uv.x) * f64::from(self.width) - 0.5;
        let y = f64::from(uv.y) * f64::from(self.height) - 0.5;
        // Far outside [0, 1] the integer part saturates; the fraction still interpolates.
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = ((x - x0) as f32, (y - y0) as f32);
        let (i, j) = (x0 as i64, y0 as i64);
        let (i1, j1) = (i.saturating_add(1), j.saturating_add(1));
        let top = lerp(self.texel(i, j), self.texel(i1, j), fx);
        let bottom = lerp(self.texel(i, j1), self.texel(i1, j1), fx);
        lerp(top, bottom, fy)
    }

    /// The largest value of each channel over the texels.
    pub fn max_texel(&self) -> Vec3 {
        self.texels.iter().fold(Vec3::ZERO, |m, &t| m.max(t))
    }
}

/// Warns once, naming them, about materials whose reflectance factor times their texture's
/// brightest texel reaches 1 in some channel: the mesher clamps those elements' reflectance to
/// [`MAX_REFLECTANCE`].
pub(crate) fn warn_bright_textures(materials: &[Material], log: &mut WarningLog) {
    let mut names: Vec<String> = Vec::new();
    let mut first = None;
    for m in materials {
        if let Some(t) = &m.reflectance_texture
            && (m.reflectance * t.max_texel()).max_element() > MAX_REFLECTANCE
        {
            names.push(m.name.clone());
            first.get_or_insert_with(|| m.source.clone());
        }
    }
    if let Some(first) = first {
        log.push(Warning::ReflectanceClamped {
            materials: names,
            first,
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn two_by_one(wrap: Wrap) -> Texture {
        let mut t = Texture::from_linear(
            "t",
            2,
            1,
            vec![Vec3::new(1.0, 0.0, 0.0), Vec3::new(0.0, 1.0, 0.0)],
        )
        .unwrap();
        t.wrap_u = wrap;
        t
    }

    #[test]
    fn wrap_modes_index_as_glsl_does() {
        let idx = |w| (-3..5).map(|i| wrap_index(i, 2, w)).collect::<Vec<_>>();
        assert_eq!(idx(Wrap::Repeat), [1, 0, 1, 0, 1, 0, 1, 0]);
        assert_eq!(idx(Wrap::ClampToEdge), [0, 0, 0, 0, 1, 1, 1, 1]);
        assert_eq!(idx(Wrap::MirroredRepeat), [1, 1, 0, 0, 1, 1, 0, 0]);
    }

    #[test]
    fn bilinear_samples_are_texels_at_centres_and_blend_between() {
        let (red, green) = (Vec3::new(1.0, 0.0, 0.0), Vec3::new(0.0, 1.0, 0.0));
        let t = two_by_one(Wrap::ClampToEdge);
        assert_eq!(t.sample(Vec2::new(0.25, 0.5)), red);
        assert_eq!(t.sample(Vec2::new(0.75, 0.5)), green);
        assert_eq!(t.sample(Vec2::new(0.5, 0.5)), 0.5 * (red + green));
        assert_eq!(t.sample(Vec2::new(-4.0, 0.5)), red);
        assert_eq!(t.sample(Vec2::new(9.0, 0.5)), green);
        // Repeating, the left edge blends with the right one.
        let r = two_by_one(Wrap::Repeat);
        assert_eq!(r.sample(Vec2::new(0.0, 0.5)), 0.5 * (red + green));
        assert_eq!(r.sample(Vec2::new(1.25, 0.5)), red);
        // Mirrored, the copy right of u = 1 reads green first.
        let m = two_by_one(Wrap::MirroredRepeat);
        assert_eq!(m.sample(Vec2::new(1.25, 0.5)), green);
        // Scale and offset move the lookup.
        let mut s = two_by_one(Wrap::ClampToEdge);
        s.offset = Vec2::new(0.5, 0.0);
        assert_eq!(s.sample(Vec2::new(0.25, 0.5)), green);
    }
}
