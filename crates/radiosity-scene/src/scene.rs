//! The plain scene description: objects, materials, lights, camera and settings.

use std::fmt;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::{Vec2, Vec3};

use crate::geometry;
use crate::warning::Warning;

/// A linear RGB triple. What it measures (reflectance, radiance, intensity) is said where it is used.
pub type Rgb = Vec3;

/// Where a piece of the scene came from, for messages: a file and, where known, a line.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct SourceLocation {
    /// The file, as the user named it (relative paths are kept relative).
    pub file: Arc<Path>,
    /// The 1-based line, where the format has lines that matter (OBJ); `None` for JSON values,
    /// whose messages name the JSON path instead.
    pub line: Option<u32>,
}

impl SourceLocation {
    /// A location in `file` at 1-based `line`.
    pub fn new(file: Arc<Path>, line: Option<u32>) -> Self {
        Self { file, line }
    }

    /// `file` with no line, for values that do not come from a file's lines (a JSON value, a
    /// command-line flag, a scene built in code under a name of the caller's choice).
    pub fn named(file: impl AsRef<Path>) -> Self {
        Self::new(Arc::from(file.as_ref()), None)
    }
}

impl fmt::Display for SourceLocation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.line {
            Some(line) => write!(f, "{}:{line}", self.file.display()),
            None => write!(f, "{}", self.file.display()),
        }
    }
}

/// Index of a [`Material`] in [`Scene::materials`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct MaterialId(pub u32);

impl MaterialId {
    /// The index as a `usize`, for slicing.
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// The largest reflectance a channel is given where a file or a texture asks for 1 or more: a
/// glTF baseColorFactor of 1 or more, an MTL `Kd` of exactly 1, and an element's factor times
/// texture that reaches 1 all read as this, since a surface that reflected all the light it
/// receives would make a closed scene's solution diverge.
pub const MAX_REFLECTANCE: f32 = 0.999;

/// A diffuse material with optional emission and a specular term for display only.
#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    /// The name given in the MTL or JSON file.
    pub name: String,
    /// Diffuse reflectance ρ per channel, each in [0, 1) (MTL `Kd`).
    pub reflectance: Rgb,
    /// Emitted radiance Le in W·sr⁻¹·m⁻² per channel, ≥ 0 (MTL `Ke`), as path tracers read it.
    /// The solver's emitted radiosity is π·Le.
    pub emission: Rgb,
    /// Phong highlight for images only; the radiosity solution ignores it.
    pub specular: Option<Specular>,
    /// Whether the back face reflects and emits like the front. One-sided surfaces still block
    /// light from behind.
    pub two_sided: bool,
    /// The reflectance's texture: an element's reflectance is `reflectance` times the texture's
    /// mean over the element (through its polygon's [`Polygon::uvs`]).
    pub reflectance_texture: Option<Arc<Texture>>,
    /// The emission's texture: an element's emitted radiance is `emission` times the texture's
    /// mean over the element.
    pub emission_texture: Option<Arc<Texture>>,
    /// The light group its emission belongs to ([`Scene::group_names`]); `None` for the
    /// default, the group [`EMISSIVE_GROUP`] of every such surface.
    pub group: Option<String>,
    /// Where the material was defined.
    pub source: SourceLocation,
}

impl Material {
    /// A one-sided diffuse material of reflectance ρ (each channel in [0, 1)) that does not
    /// emit. Its [`Material::source`] names no file; [`SceneBuilder::material`](crate::SceneBuilder::material)
    /// gives it the builder's name.
    pub fn diffuse(name: impl Into<String>, reflectance: Rgb) -> Self {
        Self {
            name: name.into(),
            reflectance,
            emission: Vec3::ZERO,
            specular: None,
            two_sided: false,
            reflectance_texture: None,
            emission_texture: None,
            group: None,
            source: SourceLocation::named(""),
        }
    }

    /// The material emitting radiance Le (W·sr⁻¹·m⁻² per channel, ≥ 0): an area light. It still
    /// reflects with its reflectance.
    pub fn with_emission(mut self, emission: Rgb) -> Self {
        self.emission = emission;
        self
    }

    /// The material reflecting and emitting from both faces (`true`) or the front only.
    pub fn with_two_sided(mut self, two_sided: bool) -> Self {
        self.two_sided = two_sided;
        self
    }

    /// The material with a Phong highlight for images (colour in [0, 1], exponent ≥ 0).
    pub fn with_specular(mut self, color: Rgb, exponent: f32) -> Self {
        self.specular = Some(Specular { color, exponent });
        self
    }

    /// The grey (ρ = 0.5) material given to faces whose material is missing.
    pub fn default_grey(source: SourceLocation) -> Self {
        Self {
            source,
            ..Self::diffuse("default", Vec3::splat(0.5))
        }
    }

    /// Whether any channel emits.
    pub fn is_emissive(&self) -> bool {
        self.emission.max_element() > 0.0
    }
}

/// How texture coordinates outside [0, 1] read a texture along one axis (glTF's sampler wrap
/// modes; OBJ maps repeat unless `-clamp on`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Wrap {
    /// The image tiles the plane.
    #[default]
    Repeat,
    /// Coordinates are clamped to the edge texels.
    ClampToEdge,
    /// The image tiles the plane, every other copy mirrored.
    MirroredRepeat,
}

/// A decoded texture: linear RGB texels (sRGB decoded where the file is sRGB), row-major with
/// row 0 the image's top (v = 0), and how it wraps.
#[derive(Clone, Debug, PartialEq)]
pub struct Texture {
    /// What the texture came from, for messages: a file path, or a glTF image's name or index.
    pub name: String,
    /// Width in texels, ≥ 1.
    pub width: u32,
    /// Height in texels, ≥ 1.
    pub height: u32,
    /// `width · height` linear RGB texels, each channel ≥ 0, row 0 at the top.
    pub texels: Vec<Vec3>,
    /// Wrapping along u.
    pub wrap_u: Wrap,
    /// Wrapping along v.
    pub wrap_v: Wrap,
    /// Added to the scaled (and rotated) texture coordinates: the texture is read at
    /// `R(rotation) · (uv · scale) + offset` (glTF's KHR_texture_transform; an MTL map's `-o`).
    /// Default 0.
    pub offset: Vec2,
    /// Multiplies the texture coordinates (an MTL map's `-s`). Default 1.
    pub scale: Vec2,
    /// Turns the scaled coordinates by this many radians, counter-clockwise in the image (v
    /// down), as KHR_texture_transform defines it: `u' = cos·u + sin·v`, `v' = −sin·u + cos·v`.
    /// Default 0.
    pub rotation: f32,
}

impl Texture {
    /// A texture from 8-bit sRGB-encoded texels with `channels` (1 to 4) bytes each, row 0 at
    /// the top; alpha, if any, is ignored. `None` if `data` does not hold `width · height`
    /// texels or a size is zero.
    pub fn from_srgb8(
        name: impl Into<String>,
        width: u32,
        height: u32,
        channels: usize,
        data: &[u8],
    ) -> Option<Texture> {
        let n = (width as usize).checked_mul(height as usize)?;
        if n == 0 || !(1..=4).contains(&channels) || data.len() != n.checked_mul(channels)? {
            return None;
        }
        let lut: Vec<f32> = (0..=255u8)
            .map(|v| srgb_to_linear(f64::from(v) / 255.0))
            .collect();
        let texels = data
            .chunks_exact(channels)
            .map(|t| match channels {
                1 | 2 => Vec3::splat(lut[t[0] as usize]),
                _ => Vec3::new(lut[t[0] as usize], lut[t[1] as usize], lut[t[2] as usize]),
            })
            .collect();
        Texture::from_linear(name, width, height, texels)
    }
}

/// The sRGB transfer function's inverse (IEC 61966-2-1) for one encoded value in [0, 1].
pub(crate) fn srgb_to_linear(c: f64) -> f32 {
    let linear = if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    };
    linear as f32
}

/// A Phong specular term, `Ks · (R·V)^Ns`, used only when rendering images.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Specular {
    /// Specular colour `Ks`, each channel in [0, 1].
    pub color: Rgb,
    /// Phong exponent `Ns`, ≥ 0.
    pub exponent: f32,
}

/// A planar polygon in world space, wound counter-clockwise seen from its front.
///
/// Loaders guarantee: at least three vertices, all finite, planar within 1e-4 of its diameter,
/// convex, and of positive area. Concave and non-planar input polygons arrive triangulated.
#[derive(Clone, Debug, PartialEq)]
pub struct Polygon {
    /// Vertex positions in world space.
    pub vertices: Vec<Vec3>,
    /// Per-vertex shading normals (OBJ `vn`), unit length, if the file gave them.
    pub normals: Option<Vec<Vec3>>,
    /// Per-vertex texture coordinates, if the file gave them, in glTF's convention: u to the
    /// right and v down from the top row of the image (an OBJ `vt` of v reads as 1 − v).
    pub uvs: Option<Vec<Vec2>>,
    /// The polygon's material.
    pub material: MaterialId,
    /// OBJ smoothing group (`s N`); 0 means none.
    pub smoothing_group: u32,
    /// Where the polygon was defined.
    pub source: SourceLocation,
}

impl Polygon {
    /// Unit geometric normal (Newell's method), the side the polygon faces.
    pub fn normal(&self) -> Vec3 {
        geometry::newell_normal(&self.vertices).normalize_or_zero()
    }

    /// Area in square scene units.
    pub fn area(&self) -> f32 {
        0.5 * geometry::newell_normal(&self.vertices).length()
    }

    /// Mean of the vertices.
    pub fn centroid(&self) -> Vec3 {
        self.vertices.iter().copied().sum::<Vec3>() / self.vertices.len() as f32
    }
}

/// A named group of polygons (an OBJ `o`/`g`, or a JSON object).
#[derive(Clone, Debug, PartialEq)]
pub struct Object {
    /// Name from the file; unnamed OBJ groups get the file stem and an index.
    pub name: String,
    /// The object's polygons, in world space.
    pub polygons: Vec<Polygon>,
}

impl Object {
    /// Total area of the object's polygons.
    pub fn area(&self) -> f64 {
        self.polygons.iter().map(|p| f64::from(p.area())).sum()
    }
}

/// A light that is not a surface.
#[derive(Clone, Debug, PartialEq)]
pub struct Light {
    /// Name from the scene file, or `light{index}`.
    pub name: String,
    /// What kind of light, with its parameters.
    pub kind: LightKind,
    /// The light group it belongs to, whose light is kept as a layer of its own
    /// ([`Scene::group_names`]); `None` for the default, a group of its own under its name.
    pub group: Option<String>,
}

impl Light {
    /// A point light at `position` of radiant intensity I (W·sr⁻¹ per channel).
    pub fn point(name: impl Into<String>, position: Vec3, intensity: Rgb) -> Self {
        Self {
            name: name.into(),
            group: None,
            kind: LightKind::Point {
                position,
                intensity,
            },
        }
    }

    /// A spot light at `position` shining along `direction` (normalized here), at full
    /// intensity I (W·sr⁻¹ per channel) within `inner_angle_deg` of its axis and none beyond
    /// `outer_angle_deg` (see [`LightKind::Spot`]).
    pub fn spot(
        name: impl Into<String>,
        position: Vec3,
        direction: Vec3,
        inner_angle_deg: f32,
        outer_angle_deg: f32,
        intensity: Rgb,
    ) -> Self {
        Self {
            name: name.into(),
            group: None,
            kind: LightKind::Spot {
                position,
                direction: direction.normalize_or_zero(),
                inner_angle_deg,
                outer_angle_deg,
                intensity,
            },
        }
    }

    /// Parallel light travelling along `direction` (normalized here) with irradiance E
    /// (W·m⁻² per channel) on a surface facing it.
    pub fn directional(name: impl Into<String>, direction: Vec3, irradiance: Rgb) -> Self {
        Self {
            name: name.into(),
            group: None,
            kind: LightKind::Directional {
                direction: direction.normalize_or_zero(),
                irradiance,
            },
        }
    }

    /// A sky of `radiance` (W·sr⁻¹·m⁻² per channel; the zenith's for a CIE overcast sky)
    /// from every direction above the horizon (see [`LightKind::Sky`]).
    pub fn sky(name: impl Into<String>, radiance: Rgb, distribution: SkyDistribution) -> Self {
        Self {
            name: name.into(),
            group: None,
            kind: LightKind::Sky {
                radiance,
                distribution,
            },
        }
    }
}

/// The kinds of non-surface light.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LightKind {
    /// Emits `intensity` (W/sr per channel) equally in all directions; irradiance at distance d
    /// is I·cosθ/d².
    Point {
        /// Position in world space.
        position: Vec3,
        /// Radiant intensity, W·sr⁻¹, per channel.
        intensity: Rgb,
    },
    /// A point light limited to a cone around `direction`, full intensity inside
    /// `inner_angle_deg` and falling smoothly to zero at `outer_angle_deg` (both half-angles from
    /// the axis, as Mitsuba's `beam_width` and `cutoff_angle`).
    Spot {
        /// Position in world space.
        position: Vec3,
        /// Unit axis of the cone.
        direction: Vec3,
        /// Half-angle of full intensity, degrees, in [0, outer].
        inner_angle_deg: f32,
        /// Half-angle beyond which nothing is emitted, degrees, in (0, 180).
        outer_angle_deg: f32,
        /// Radiant intensity on the axis, W·sr⁻¹, per channel.
        intensity: Rgb,
    },
    /// Parallel light travelling along `direction`, like the sun.
    Directional {
        /// Unit direction the light travels in (from the light towards the scene).
        direction: Vec3,
        /// Irradiance on a surface facing the light, W·m⁻², per channel.
        irradiance: Rgb,
    },
    /// Light from every direction above the horizon (world y > 0) that no surface blocks,
    /// as from a sky dome at infinity; nothing comes from below the horizon (model a ground
    /// as geometry).
    Sky {
        /// Radiance, W·sr⁻¹·m⁻² per channel: everywhere for a uniform sky, at the zenith for
        /// a CIE overcast one.
        radiance: Rgb,
        /// How the radiance varies with the angle from the zenith.
        distribution: SkyDistribution,
    },
}

/// How a sky's radiance varies with the angle θ of a direction from the zenith.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum SkyDistribution {
    /// The same radiance L in every direction above the horizon: a horizontal surface under
    /// an open sky receives E = π·L.
    #[default]
    Uniform,
    /// The CIE standard overcast sky (Moon & Spencer 1942, CIE S 011): L(θ) = L_z·(1 + 2 cos θ)/3
    /// with L_z the zenith radiance; a horizontal surface under an open sky receives
    /// E = 7π·L_z/9.
    CieOvercast,
}

impl SkyDistribution {
    /// Every distribution, in documentation order.
    pub const ALL: [SkyDistribution; 2] = [Self::Uniform, Self::CieOvercast];

    /// The name used in scene files.
    pub fn name(self) -> &'static str {
        match self {
            Self::Uniform => "uniform",
            Self::CieOvercast => "cie-overcast",
        }
    }

    /// The radiance towards unit direction `d` of a sky whose `radiance` is given, or zero
    /// below the horizon.
    pub fn radiance(self, radiance: Rgb, d: Vec3) -> Rgb {
        if d.y <= 0.0 {
            return Rgb::ZERO;
        }
        match self {
            Self::Uniform => radiance,
            Self::CieOvercast => radiance * ((1.0 + 2.0 * d.y) / 3.0),
        }
    }
}

crate::impl_names!(SkyDistribution, "sky distribution");

impl LightKind {
    /// Whether the light emits anything.
    pub fn is_emitting(&self) -> bool {
        match *self {
            LightKind::Point { intensity, .. } | LightKind::Spot { intensity, .. } => {
                intensity.max_element() > 0.0
            }
            LightKind::Directional { irradiance, .. } => irradiance.max_element() > 0.0,
            LightKind::Sky { radiance, .. } => radiance.max_element() > 0.0,
        }
    }

    /// A point or spot light as a point source: position, intensity and, for a spot, its cone
    /// (axis, inner and outer half-angles in degrees). `None` for a directional light or a sky.
    pub fn point_source(&self) -> Option<PointSource> {
        match *self {
            LightKind::Point {
                position,
                intensity,
            } => Some(PointSource {
                position,
                intensity,
                cone: None,
            }),
            LightKind::Spot {
                position,
                direction,
                inner_angle_deg,
                outer_angle_deg,
                intensity,
            } => Some(PointSource {
                position,
                intensity,
                cone: Some((direction, inner_angle_deg, outer_angle_deg)),
            }),
            LightKind::Directional { .. } | LightKind::Sky { .. } => None,
        }
    }

    /// A sky's radiance and distribution, or `None` for any other light.
    pub fn sky(&self) -> Option<(Rgb, SkyDistribution)> {
        match *self {
            LightKind::Sky {
                radiance,
                distribution,
            } => Some((radiance, distribution)),
            _ => None,
        }
    }
}

/// A point or spot light seen as a point source (see [`LightKind::point_source`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointSource {
    /// Position in world space.
    pub position: Vec3,
    /// Radiant intensity, W·sr⁻¹ per channel (on the axis, for a spot).
    pub intensity: Vec3,
    /// A spot's unit axis and inner and outer half-angles in degrees.
    pub cone: Option<(Vec3, f32, f32)>,
}

/// A pinhole perspective camera.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// Eye position in world space.
    pub position: Vec3,
    /// Point looked at.
    pub target: Vec3,
    /// Up direction (need not be orthogonal to the view direction, only not parallel to it).
    pub up: Vec3,
    /// Vertical field of view in degrees, in (0, 180).
    pub fov_y_deg: f32,
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
}

impl Camera {
    /// Default image width and height in pixels.
    pub const DEFAULT_SIZE: u32 = 512;
    /// Default vertical field of view in degrees for framed cameras.
    pub const DEFAULT_FOV_Y_DEG: f32 = 45.0;

    /// A camera at `position` looking at `target`, up +y, with a 45° vertical field of view,
    /// at 512×512.
    pub fn new(position: Vec3, target: Vec3) -> Self {
        Self {
            position,
            target,
            up: Vec3::Y,
            fov_y_deg: Self::DEFAULT_FOV_Y_DEG,
            width: Self::DEFAULT_SIZE,
            height: Self::DEFAULT_SIZE,
        }
    }

    /// A camera that frames the axis-aligned box `min..max`: it looks along −z at the box's
    /// centre from the +z side, up +y, with a 45° vertical field of view, far enough that the
    /// box's bounding sphere fits the narrower field of view, at 512×512.
    pub fn framing(min: Vec3, max: Vec3) -> Self {
        let centre = 0.5 * (min + max);
        let radius = (0.5 * (max - min).length()).max(f32::MIN_POSITIVE.sqrt());
        let half_fov = (Self::DEFAULT_FOV_Y_DEG.to_radians()) * 0.5;
        let distance = radius / half_fov.sin();
        Self::new(centre + Vec3::Z * distance, centre)
    }
}

/// How to split surfaces into patches and elements. `None` sizes are derived by the mesher
/// from the scene's size.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct MeshSettings {
    /// Largest patch (shooter) edge, scene units. Default: derived from the scene's area.
    pub patch_size: Option<f32>,
    /// Largest element (receiver) edge, scene units. Default: derived from the scene's area.
    pub element_size: Option<f32>,
    /// Target total element count; sets both sizes when they are not given: the element size
    /// to reach the count, the patch size to five elements but never below the default patch,
    /// so that a finer mesh resolves more without multiplying the shooters.
    pub elements: Option<u32>,
    /// Faces meeting at a dihedral angle below this many degrees shade smoothly across their
    /// shared edge (OBJ smoothing groups and vertex normals also count). Default: 30°.
    pub smooth_angle_deg: Option<f32>,
    /// Which side of each surface is its front. Default: [`Orientation::Auto`].
    pub orientation: Orientation,
}

impl MeshSettings {
    /// Default for [`MeshSettings::smooth_angle_deg`].
    pub const DEFAULT_SMOOTH_ANGLE_DEG: f32 = 30.0;
}

/// The group of the emissive surfaces whose material names none.
pub const EMISSIVE_GROUP: &str = "emissive";

/// How a scene's emitters form light groups: radiosity is linear in the emitters, so one solve
/// keeps each group's share of the light as a layer that can be scaled afterwards.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum Grouping {
    /// Each light and each emissive material in the group it names; a light that names none is
    /// a group of its own (under its name), and emissive surfaces that name none share
    /// [`EMISSIVE_GROUP`].
    #[default]
    Lights,
    /// Every emitter in one group: no layers.
    All,
}

impl Grouping {
    /// Every mode, in documentation order.
    pub const ALL: [Grouping; 2] = [Self::Lights, Self::All];

    /// The name used in scene files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Self::Lights => "lights",
            Self::All => "all",
        }
    }
}

crate::impl_names!(Grouping, "light grouping");

/// Which side of each surface is its front, for files whose exporters wind faces either way.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum Orientation {
    /// Faces wound against their neighbours are turned to agree, and each connected piece
    /// takes the side that faces the lights and the rest of the scene, whichever way the file
    /// wound it (a scene and its copy with every face reversed end with the same fronts).
    #[default]
    Auto,
    /// Every face as the file winds it: counter-clockwise seen from its front.
    AsGiven,
    /// Every material two-sided: both sides of every surface receive and reflect light.
    TwoSided,
}

impl Orientation {
    /// Every mode, in documentation order.
    pub const ALL: [Orientation; 3] = [Self::Auto, Self::AsGiven, Self::TwoSided];

    /// The name used in scene files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Self::Auto => "auto",
            Self::AsGiven => "as-given",
            Self::TwoSided => "two-sided",
        }
    }
}

crate::impl_names!(Orientation, "orientation");

/// The form-factor estimator, by name.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum FormFactorMethod {
    /// Ray-cast from receivers to shooter samples (Wallace, Elmquist & Haines 1989).
    Raycast,
    /// Hemicube at the shooter (Cohen & Greenberg 1985). The default: visibility by rasterising.
    #[default]
    Hemicube,
    /// Exact point-to-polygon form factor with ray-cast visibility (Baum, Rushmeier & Winget 1989).
    Analytic,
}

impl FormFactorMethod {
    /// Every method, in documentation order.
    pub const ALL: [FormFactorMethod; 3] = [Self::Raycast, Self::Hemicube, Self::Analytic];

    /// The name used in scene files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Self::Raycast => "raycast",
            Self::Hemicube => "hemicube",
            Self::Analytic => "analytic",
        }
    }
}

crate::impl_names!(FormFactorMethod, "form-factor method");

/// A named quality preset for the solver and form factors.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum Quality {
    /// Quick previews.
    Draft,
    /// The balance the project tunes for: about 1% error on the Cornell box.
    #[default]
    Default,
    /// Reference-grade results.
    High,
}

impl Quality {
    /// Every preset, in documentation order.
    pub const ALL: [Quality; 3] = [Self::Draft, Self::Default, Self::High];

    /// The name used in scene files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Self::Draft => "draft",
            Self::Default => "default",
            Self::High => "high",
        }
    }
}

crate::impl_names!(Quality, "quality preset");

/// How to solve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SolverSettings {
    /// Form-factor estimator. Default: hemicube.
    pub form_factors: FormFactorMethod,
    /// Quality preset. Default: `default`.
    pub quality: Quality,
    /// Stop when unshot power / emitted power falls below this. Default: 1e-3.
    pub stop: f64,
    /// Stop after this many shots. Default: no limit.
    pub max_shots: Option<u64>,
    /// Stop after this many seconds of shooting. Default: no limit.
    pub time_limit_s: Option<f64>,
    /// Seed for every random choice (sample jitter, hemicube rotation). Default: 0.
    pub seed: u64,
    /// Overshooting (Feda & Purgathofer 1992). Default: on.
    pub overshoot: bool,
    /// Shooter clusters: small touching patches on one flat or convex surface shoot their
    /// weak unshot power as one, so that a scene of many small polygons does not multiply the
    /// shots. Default: on.
    pub clusters: bool,
    /// Adaptive refinement: split elements whose luminance differs from a neighbour's by more
    /// than this fraction of the scene's mean reflected luminance. Default: off (`None`).
    pub refine_threshold: Option<f64>,
    /// Refinement passes when refinement is on. Default: 2.
    pub refine_passes: u32,
    /// How emitters form light groups, each kept as a layer of the solution. Default:
    /// [`Grouping::Lights`].
    pub groups: Grouping,
}

impl SolverSettings {
    /// Default for [`SolverSettings::stop`].
    pub const DEFAULT_STOP: f64 = 1e-3;
    /// Default for [`SolverSettings::refine_passes`].
    pub const DEFAULT_REFINE_PASSES: u32 = 2;
}

impl Default for SolverSettings {
    fn default() -> Self {
        Self {
            form_factors: FormFactorMethod::default(),
            quality: Quality::default(),
            stop: Self::DEFAULT_STOP,
            max_shots: None,
            time_limit_s: None,
            seed: 0,
            overshoot: true,
            clusters: true,
            refine_threshold: None,
            refine_passes: Self::DEFAULT_REFINE_PASSES,
            groups: Grouping::default(),
        }
    }
}

/// A whole scene, as loaded and validated: the input of the mesher. Build one with
/// [`SceneBuilder`](crate::SceneBuilder) or a loader; one made otherwise should pass
/// [`Scene::validate`].
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    /// The scene's objects; every polygon is in world space.
    pub objects: Vec<Object>,
    /// Materials, indexed by [`MaterialId`].
    pub materials: Vec<Material>,
    /// Lights that are not surfaces.
    pub lights: Vec<Light>,
    /// The camera from the file, or one that frames the scene's bounds.
    pub camera: Camera,
    /// Mesher settings.
    pub mesh: MeshSettings,
    /// Solver settings.
    pub solver: SolverSettings,
    /// What the loader noticed but could work around, each kind once with a count.
    pub warnings: Vec<Warning>,
    /// The file the scene was loaded from, or the name given to [`SceneBuilder::new`](crate::SceneBuilder::new).
    pub source: PathBuf,
}

impl Scene {
    /// The material with this id. Panics if there is none, which [`Scene::validate`] refuses.
    pub fn material(&self, id: MaterialId) -> &Material {
        &self.materials[id.index()]
    }

    /// All polygons of all objects.
    pub fn polygons(&self) -> impl Iterator<Item = &Polygon> + '_ {
        self.objects.iter().flat_map(|o| o.polygons.iter())
    }

    /// Number of polygons over all objects.
    pub fn n_polygons(&self) -> usize {
        self.objects.iter().map(|o| o.polygons.len()).sum()
    }

    /// Total surface area, square scene units.
    pub fn total_area(&self) -> f64 {
        self.objects.iter().map(Object::area).sum()
    }

    /// Axis-aligned bounds `(min, max)` of all polygon vertices.
    pub fn bounds(&self) -> (Vec3, Vec3) {
        geometry::bounds(self.polygons().flat_map(|p| p.vertices.iter().copied()))
    }

    /// Power emitted by emissive surfaces, W per channel: Σ π·Le·A (one-sided; two-sided
    /// surfaces emit from both faces).
    pub fn surface_emitted_power(&self) -> glam::DVec3 {
        self.polygons()
            .map(|p| {
                let m = self.material(p.material);
                let sides = if m.two_sided { 2.0 } else { 1.0 };
                m.emission.as_dvec3() * std::f64::consts::PI * f64::from(p.area()) * sides
            })
            .sum()
    }

    /// The light group of `light` under the scene's [`Grouping`]: the one it names, else its
    /// own name.
    pub fn light_group<'a>(&self, light: &'a Light) -> &'a str {
        light.group.as_deref().unwrap_or(&light.name)
    }

    /// The light group of material `id`'s emission: the one it names, else
    /// [`EMISSIVE_GROUP`].
    pub fn material_group(&self, id: MaterialId) -> &str {
        self.material(id).group.as_deref().unwrap_or(EMISSIVE_GROUP)
    }

    /// The light groups the solution keeps as layers, in layer order: those of the lights in
    /// scene order, then those of the emissive materials some polygon uses, in material order,
    /// each name once. Empty under [`Grouping::All`] and when the emitters form fewer than two
    /// groups (one layer would only repeat the whole).
    pub fn group_names(&self) -> Vec<String> {
        if self.solver.groups == Grouping::All {
            return Vec::new();
        }
        let mut used = vec![false; self.materials.len()];
        for p in self.polygons() {
            if let Some(u) = used.get_mut(p.material.index()) {
                *u = true;
            }
        }
        let emissive = (0..self.materials.len()).filter(|&m| {
            let material = &self.materials[m];
            used[m] && material.emission.max_element() > 0.0
        });
        let mut names: Vec<String> = Vec::new();
        let lights = self.lights.iter().map(|l| self.light_group(l));
        let materials = emissive.map(|m| self.material_group(MaterialId(m as u32)));
        for name in lights.chain(materials) {
            if !names.iter().any(|n| n == name) {
                names.push(name.to_owned());
            }
        }
        if names.len() < 2 {
            names.clear();
        }
        names
    }
}
