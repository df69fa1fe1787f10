//! A baked mesh: per-object vertices with outgoing radiance, ready to export or render, and
//! the exposure that turns radiance into display colours.

use std::path::Path;

use glam::Vec3;

use crate::error::{Error, Result};
use crate::export::{write_glb, write_obj, write_ply};
use crate::solution::ObjectSummary;

/// One scene object's display mesh: welded within smooth surfaces, duplicated across creases
/// and material boundaries.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BakedObject {
    /// The scene object's name.
    pub name: String,
    /// Vertex positions, world space.
    pub positions: Vec<Vec3>,
    /// Unit vertex normals.
    pub normals: Vec<Vec3>,
    /// Outgoing radiance L = B/π at each vertex, W·sr⁻¹·m⁻², linear RGB.
    pub radiance: Vec<Vec3>,
    /// Whether each vertex belongs to an emitting surface (left out of automatic exposure).
    pub emissive: Vec<bool>,
    /// Triangles, counter-clockwise seen from the front, indexing this object's vertices.
    pub triangles: Vec<[u32; 3]>,
    /// Per light group of [`Bake::groups`] (in its order), the group's outgoing radiance at
    /// each vertex, W·sr⁻¹·m⁻²; they sum to `radiance`. Empty without layers.
    pub layers: Vec<Vec<Vec3>>,
}

/// A whole baked scene.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Bake {
    /// The objects, in scene order.
    pub objects: Vec<BakedObject>,
    /// The names of the light groups each object carries as layers, in layer order (empty
    /// with fewer than two groups); their keys are [`group_keys`](crate::group_keys).
    pub groups: Vec<String>,
    /// With layers, the per-object means that [`Report`](crate::Report) writes, kept in the
    /// files' extras so that relighting can give exact per-object means.
    pub summaries: Vec<ObjectSummary>,
}

impl Bake {
    /// Number of vertices over all objects.
    pub fn n_vertices(&self) -> usize {
        self.objects.iter().map(|o| o.positions.len()).sum()
    }

    /// Number of triangles over all objects.
    pub fn n_triangles(&self) -> usize {
        self.objects.iter().map(|o| o.triangles.len()).sum()
    }

    /// The exposure scale that puts the brightest channel of the brightest non-emitting vertex
    /// at 1 (1 when nothing non-emitting is lit).
    pub fn auto_exposure(&self) -> f32 {
        exposure_for(
            self.objects
                .iter()
                .flat_map(|o| o.radiance.iter().zip(&o.emissive))
                .filter(|(_, e)| !**e)
                .map(|(l, _)| *l),
        )
    }
}

/// The exposure scale that puts the brightest channel of `radiance` (non-emitting vertices') at
/// 1, or 1 when none is lit.
pub(crate) fn exposure_for(radiance: impl Iterator<Item = Vec3>) -> f32 {
    let brightest = radiance.map(|l| l.max_element()).fold(0.0f32, f32::max);
    if brightest > 0.0 && brightest.is_finite() {
        1.0 / brightest
    } else {
        1.0
    }
}

/// How display colours are scaled from radiance, for bakes and images alike.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum Exposure {
    /// Chosen from the data: the brightest non-emitting vertex at 1 for a bake
    /// ([`Bake::auto_exposure`]), the 99th percentile of luminance at 1 for an image
    /// ([`Image::auto_exposure`](crate::Image::auto_exposure)).
    #[default]
    Auto,
    /// Photographic exposure value: colours are radiance × 2^EV.
    Ev(f32),
}

impl Exposure {
    /// The linear scale from radiance to display colour, with `auto` for [`Exposure::Auto`].
    pub(crate) fn scale(self, auto: impl FnOnce() -> f32) -> f32 {
        match self {
            Exposure::Auto => auto(),
            Exposure::Ev(ev) => ev.exp2(),
        }
    }
}

/// The file formats a [`Bake`] is written in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum BakeFormat {
    /// glTF 2.0 binary (`.glb`): one node and mesh per object, vertex colours and radiance.
    Glb,
    /// PLY (`.ply`), binary little-endian or ASCII: all objects in one vertex list.
    Ply,
    /// Wavefront OBJ (`.obj`) with vertex colours, and a white material library beside it.
    Obj,
}

impl BakeFormat {
    /// Every format, in the order of [`BakeFormat::EXTENSIONS`].
    pub const ALL: [BakeFormat; 3] = [Self::Glb, Self::Ply, Self::Obj];
    /// The extensions understood, without dots, lower case (any case is accepted).
    pub const EXTENSIONS: &'static [&'static str] = &["glb", "ply", "obj"];

    /// The format `path`'s extension names (like `image::ImageFormat::from_path`).
    pub fn from_path(path: impl AsRef<Path>) -> Result<Self> {
        format_from_path(path.as_ref(), "bake", Self::EXTENSIONS, &Self::ALL)
    }
}

/// The entry of `values` whose extension in `extensions` (same order) `path` has, ignoring
/// case; refused naming `what` and the extensions otherwise.
pub(crate) fn format_from_path<T: Copy>(
    path: &Path,
    what: &'static str,
    extensions: &'static [&'static str],
    values: &[T],
) -> Result<T> {
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase());
    ext.and_then(|ext| extensions.iter().position(|e| *e == ext))
        .and_then(|k| values.get(k).copied())
        .ok_or_else(|| Error::UnknownFormat {
            path: path.to_owned(),
            what,
            expected: extensions,
        })
}

/// How to write a bake.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BakeOptions {
    /// From radiance to display colour.
    pub exposure: Exposure,
    /// PLY only: ASCII instead of binary little-endian.
    pub ascii: bool,
}

impl Bake {
    /// Writes the bake to `path` in the format its extension names ([`BakeFormat::from_path`]),
    /// with automatic exposure; whole or not at all.
    pub fn save(&self, path: impl AsRef<Path>) -> Result<()> {
        self.save_with(path, &BakeOptions::default())
    }

    /// Writes the bake to `path` in the format its extension names, with `options`.
    pub fn save_with(&self, path: impl AsRef<Path>, options: &BakeOptions) -> Result<()> {
        let path = path.as_ref();
        let format = BakeFormat::from_path(path)?;
        let scale = options.exposure.scale(|| self.auto_exposure());
        match format {
            BakeFormat::Glb => write_glb(path, self, scale),
            BakeFormat::Ply => write_ply(path, self, scale, options.ascii),
            BakeFormat::Obj => write_obj(path, self, scale),
        }
    }
}

/// The sRGB transfer function (IEC 61966-2-1) of a linear value in [0, 1].
pub fn srgb_encode(linear: f32) -> f32 {
    let x = linear.clamp(0.0, 1.0);
    if x <= 0.003_130_8 {
        12.92 * x
    } else {
        1.055 * x.powf(1.0 / 2.4) - 0.055
    }
}

/// A linear value in [0, 1] as an 8-bit sRGB code.
pub fn srgb_u8(linear: f32) -> u8 {
    (srgb_encode(linear) * 255.0 + 0.5) as u8
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn srgb_matches_the_standard_at_known_points() {
        assert_eq!(srgb_u8(0.0), 0);
        assert_eq!(srgb_u8(1.0), 255);
        // 18% grey encodes to about 118 (0.4614 · 255).
        assert_eq!(srgb_u8(0.18), 118);
        // Continuity at the knee.
        let below = 12.92 * 0.003_130_8;
        let above = 1.055 * 0.003_130_8f32.powf(1.0 / 2.4) - 0.055;
        assert!((below - above).abs() < 1e-4);
    }

    #[test]
    fn auto_exposure_ignores_emitters() {
        let bake = Bake {
            objects: vec![BakedObject {
                radiance: vec![Vec3::new(0.5, 2.0, 0.1), Vec3::splat(100.0)],
                emissive: vec![false, true],
                ..BakedObject::default()
            }],
            ..Bake::default()
        };
        assert_eq!(bake.auto_exposure(), 0.5);
        assert_eq!(Exposure::Ev(-1.0).scale(|| bake.auto_exposure()), 0.5);
        assert_eq!(Exposure::Auto.scale(|| bake.auto_exposure()), 0.5);
    }
}
