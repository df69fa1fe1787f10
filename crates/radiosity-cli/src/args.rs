//! The flags of `bake` and `render`, their value parsers, and how they configure a session
//! ([`SolveArgs::configure`]) and a camera ([`RenderArgs::camera`]).

use std::path::PathBuf;
use std::str::FromStr;
use std::time::Duration;

use clap::builder::{PossibleValuesParser, TypedValueParser};
use clap::{Args, ValueEnum};
use glam::Vec3;
use radiosity::SessionBuilder;
use radiosity::display::{
    BakeOptions, Colours, Exposure, ImageOptions, LightmapMaterials, LightmapOptions, OntoOptions,
    Shading, Tonemap,
};
use radiosity::scene::{Camera, FormFactorMethod, Quality};
use radiosity::scene::{Grouping, Orientation};

#[derive(Debug, Args)]
pub struct BakeArgs {
    /// A .json scene, an .obj file or a glTF 2.0 file (.gltf, .glb).
    pub scene: PathBuf,
    /// Output file; the format follows the extension: .glb, .ply or .obj (+ .mtl).
    #[arg(short, long, value_name = "OUT")]
    pub output: PathBuf,
    /// Display colours are radiance × 2^EV (default: brightest non-emitting surface at 1).
    #[arg(long, value_name = "EV", value_parser = finite_f32, allow_negative_numbers = true)]
    pub exposure: Option<f32>,
    /// PLY only: ASCII instead of binary little-endian.
    #[arg(long)]
    pub ascii: bool,
    /// Which mesh carries the light: the solver's elements (.glb, .ply, .obj), or the input's
    /// own vertices, written as .glb (a glTF scene keeps its node hierarchy, vertex order,
    /// normals, UVs and materials; OBJ and JSON scenes get one node per object).
    #[arg(long, value_enum, default_value_t = Onto::Elements)]
    pub onto: Onto,
    /// With `--onto input`: what COLOR_0 holds. `auto`: light (radiance over reflectance)
    /// on textured materials, which keep their textures, radiance on white elsewhere.
    #[arg(long, value_enum, default_value_t = ColoursArg::Auto)]
    pub colours: ColoursArg,
    /// Also bake a lightmap: one atlas of SIZE × SIZE texels over the input's own polygons,
    /// written as OUT's stem + `_lightmap.exr` (linear radiance), with OUT a .glb of the
    /// polygons that shows it through TEXCOORD_1.
    #[arg(long, value_name = "SIZE", value_parser = clap::value_parser!(u32).range(8..=16384))]
    pub lightmap: Option<u32>,
    /// Or one lightmap per object at L texels per scene unit, each atlas as small as holds
    /// it: OUT's stem + `_lightmap_` + the object's name + `.exr`.
    #[arg(long, value_name = "L", value_parser = positive_f64, conflicts_with = "lightmap")]
    pub lightmap_texel: Option<f64>,
    /// With --lightmap or --lightmap-texel: also write each atlas tone mapped, as .png.
    #[arg(long)]
    pub lightmap_png: bool,
    /// With a lightmap of a glTF scene: what its materials show. `unlit`: the atlas of
    /// radiance on unlit materials (every viewer shows the light as computed). `moz`: the
    /// author's own materials kept, lit, and an atlas of irradiance through MOZ_lightmap
    /// (three.js and Hubs multiply it by the base colour).
    #[arg(long, value_enum, default_value_t = LightmapMaterialArg::Unlit)]
    pub lightmap_material: LightmapMaterialArg,
    #[command(flatten)]
    pub solve: SolveArgs,
}

/// `bake --onto`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Onto {
    /// The solver's display mesh.
    Elements,
    /// The input's own mesh.
    Input,
}

/// `bake --lightmap-material`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum LightmapMaterialArg {
    /// Unlit materials showing the radiance.
    Unlit,
    /// The author's materials, with the irradiance through MOZ_lightmap.
    Moz,
}

/// `bake --colours`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum ColoursArg {
    /// Light where the base colour is textured, radiance elsewhere.
    Auto,
    /// Radiance on a white base colour.
    Radiance,
    /// Light times the material's own base colour.
    Light,
}

#[derive(Debug, Args)]
pub struct RenderArgs {
    /// A .json scene, an .obj file or a glTF 2.0 file (.gltf, .glb).
    pub scene: PathBuf,
    /// Output image: .exr (linear radiance) or .png (tone mapped sRGB).
    #[arg(short, long, value_name = "IMAGE")]
    pub output: PathBuf,
    /// Image width in pixels (default: the scene camera's).
    #[arg(long, value_name = "W", value_parser = clap::value_parser!(u32).range(1..=16384))]
    pub width: Option<u32>,
    /// Image height in pixels (default: the scene camera's).
    #[arg(long, value_name = "H", value_parser = clap::value_parser!(u32).range(1..=16384))]
    pub height: Option<u32>,
    /// Eye position.
    #[arg(long, value_name = "X,Y,Z", value_parser = vec3, allow_negative_numbers = true)]
    pub camera_position: Option<Vec3>,
    /// Point looked at.
    #[arg(long, value_name = "X,Y,Z", value_parser = vec3, allow_negative_numbers = true)]
    pub camera_target: Option<Vec3>,
    /// Up direction.
    #[arg(long, value_name = "X,Y,Z", value_parser = vec3, allow_negative_numbers = true)]
    pub camera_up: Option<Vec3>,
    /// Vertical field of view, degrees in (0, 180).
    #[arg(long, value_name = "DEG", value_parser = fov)]
    pub fov_y: Option<f32>,
    /// Shading model.
    #[arg(long, default_value_t = Shading::Gouraud, value_parser = names::<Shading>(Shading::ALL.map(Shading::name)))]
    pub shading: Shading,
    /// Add Phong highlights from lights and emitters (materials with a specular term).
    #[arg(long)]
    pub specular: bool,
    /// PNG only: pixels are radiance × 2^EV (default: automatic from the image).
    #[arg(long, value_name = "EV", value_parser = finite_f32, allow_negative_numbers = true)]
    pub exposure: Option<f32>,
    /// PNG only: tone curve.
    #[arg(long, default_value_t = Tonemap::Clamp, value_parser = names::<Tonemap>(Tonemap::ALL.map(Tonemap::name)))]
    pub tonemap: Tonemap,
    /// Samples per pixel along each axis (box filter).
    #[arg(long, value_name = "N", default_value_t = 4, value_parser = clap::value_parser!(u32).range(1..=16))]
    pub supersampling: u32,
    #[command(flatten)]
    pub solve: SolveArgs,
}

/// Mesh, solver, report and progress flags shared by `bake` and `render`.
#[derive(Debug, Args)]
pub struct SolveArgs {
    /// Also write per-object means and the solver's numbers as JSON.
    #[arg(long, value_name = "FILE.json")]
    pub report: Option<PathBuf>,
    /// Form-factor estimator (default: the scene's, else hemicube).
    #[arg(long, value_parser = names::<FormFactorMethod>(FormFactorMethod::ALL.map(FormFactorMethod::name)))]
    pub form_factors: Option<FormFactorMethod>,
    /// Quality preset (default: the scene's, else default).
    #[arg(long, value_parser = names::<Quality>(Quality::ALL.map(Quality::name)))]
    pub quality: Option<Quality>,
    /// Stop when unshot power / emitted power is below F, in (0, 1).
    #[arg(long, value_name = "F", value_parser = stop_fraction)]
    pub stop: Option<f64>,
    /// Stop after N shots.
    #[arg(long, value_name = "N")]
    pub max_shots: Option<u64>,
    /// Stop after S seconds of shooting.
    #[arg(long, value_name = "S", value_parser = positive_f64)]
    pub time_limit: Option<f64>,
    /// Largest patch edge, scene units.
    #[arg(long, value_name = "L", value_parser = positive_f32)]
    pub patch_size: Option<f32>,
    /// Largest element edge, scene units.
    #[arg(long, value_name = "L", value_parser = positive_f32)]
    pub element_size: Option<f32>,
    /// Target number of elements (sets both sizes when they are not given).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..))]
    pub elements: Option<u32>,
    /// Worker threads (default: all cores). Results are the same bits on any number.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=1024))]
    pub threads: Option<u32>,
    /// Seed for every random choice.
    #[arg(long, value_name = "N")]
    pub seed: Option<u64>,
    /// No progress display.
    #[arg(long)]
    pub quiet: bool,
    /// Progress as one JSON object per line on stderr instead of a bar.
    #[arg(long, value_enum, value_name = "FORMAT")]
    pub progress: Option<ProgressArg>,
    /// Which side of each surface is its front (default: the scene's, else auto).
    #[arg(long, value_parser = orientation_names())]
    pub orientation: Option<Orientation>,
    /// Light groups kept as layers: one per light and one for the emissive surfaces, or as
    /// the scene names them (`lights`); none (`all`); or `lights` if the scene names any
    /// group (`auto`). Default: the scene's, else auto.
    #[arg(long, value_parser = grouping_names())]
    pub groups: Option<Grouping>,
}

/// The parser of `--groups`: auto, lights or all.
pub fn grouping_names() -> impl TypedValueParser<Value = Grouping> {
    names::<Grouping>(Grouping::ALL.map(Grouping::name))
}

/// The parser of `--orientation` (`bake`, `render` and `info`): auto, as-given or two-sided.
pub fn orientation_names() -> impl TypedValueParser<Value = Orientation> {
    names::<Orientation>(Orientation::ALL.map(Orientation::name))
}

pub fn finite_f32(s: &str) -> Result<f32, String> {
    match s.parse::<f32>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(format!("'{s}' is not a finite number")),
    }
}

pub fn positive_f32(s: &str) -> Result<f32, String> {
    match s.parse::<f32>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!("'{s}' is not a positive number")),
    }
}

pub fn positive_f64(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!("'{s}' is not a positive number")),
    }
}

pub fn stop_fraction(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v > 0.0 && v < 1.0 => Ok(v),
        _ => Err(format!("'{s}' must be a number in (0, 1)")),
    }
}

pub fn fov(s: &str) -> Result<f32, String> {
    match s.parse::<f32>() {
        Ok(v) if v > 0.0 && v < 180.0 => Ok(v),
        _ => Err(format!("'{s}' must be a number of degrees in (0, 180)")),
    }
}

pub fn vec3(s: &str) -> Result<Vec3, String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    let values: Option<Vec<f32>> = parts
        .iter()
        .map(|p| p.parse::<f32>().ok().filter(|v| v.is_finite()))
        .collect();
    match values {
        Some(v) if v.len() == 3 => Ok(Vec3::new(v[0], v[1], v[2])),
        _ => Err(format!("'{s}' is not three finite numbers X,Y,Z")),
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ProgressArg {
    Json,
}

/// A parser for a library enum by its names (`FromStr`), listing them in `--help` and in the
/// error for an unknown one.
fn names<T>(names: impl IntoIterator<Item = &'static str>) -> impl TypedValueParser<Value = T>
where
    T: FromStr + Clone + Send + Sync + 'static,
    T::Err: std::error::Error + Send + Sync + 'static,
{
    PossibleValuesParser::new(names).try_map(|name| name.parse::<T>())
}

impl SolveArgs {
    /// Applies the mesh and solver flags to `session` (`stop` is the scene's, which the stop
    /// flags amend one by one).
    pub fn configure(&self, session: SessionBuilder) -> SessionBuilder {
        // The first size replaces the scene's sizes as a whole, so that --elements is not
        // overridden by a size the scene file gives.
        let session = given(session, self.patch_size, SessionBuilder::patch_size);
        let session = given(session, self.element_size, SessionBuilder::element_size);
        let session = given(session, self.elements, SessionBuilder::elements);
        let session = given(session, self.form_factors, SessionBuilder::form_factors);
        let session = given(session, self.quality, SessionBuilder::quality);
        let session = given(session, self.seed, SessionBuilder::seed);
        let session = given(session, self.orientation, SessionBuilder::orientation);
        let session = given(session, self.groups, SessionBuilder::groups);
        session.amend_stop(
            self.stop,
            self.max_shots,
            self.time_limit.map(Duration::from_secs_f64),
        )
    }
}

impl BakeArgs {
    /// How the bake is written: `--exposure` and `--ascii`.
    pub fn options(&self) -> BakeOptions {
        BakeOptions {
            exposure: exposure(self.exposure),
            ascii: self.ascii,
        }
    }

    /// How lightmaps are written: `--exposure`, `--lightmap-png`, `--lightmap-material`.
    pub fn lightmap_options(&self) -> LightmapOptions {
        LightmapOptions {
            exposure: exposure(self.exposure),
            png: self.lightmap_png,
            materials: match self.lightmap_material {
                LightmapMaterialArg::Unlit => LightmapMaterials::Unlit,
                LightmapMaterialArg::Moz => LightmapMaterials::MozLightmap,
            },
        }
    }

    /// The options of a bake onto the input.
    pub fn onto_options(&self) -> OntoOptions {
        OntoOptions {
            exposure: exposure(self.exposure),
            colours: match self.colours {
                ColoursArg::Auto => Colours::Auto,
                ColoursArg::Radiance => Colours::Radiance,
                ColoursArg::Light => Colours::Light,
            },
        }
    }
}

impl RenderArgs {
    /// The scene's camera with the camera flags applied.
    pub fn camera(&self, scene: &Camera) -> Camera {
        Camera {
            position: self.camera_position.unwrap_or(scene.position),
            target: self.camera_target.unwrap_or(scene.target),
            up: self.camera_up.unwrap_or(scene.up),
            fov_y_deg: self.fov_y.unwrap_or(scene.fov_y_deg),
            width: self.width.unwrap_or(scene.width),
            height: self.height.unwrap_or(scene.height),
        }
    }

    /// How the image is written: `--exposure` and `--tonemap`.
    pub fn image_options(&self) -> ImageOptions {
        ImageOptions {
            exposure: exposure(self.exposure),
            tonemap: self.tonemap,
        }
    }
}

/// `session` with `set` applied to a flag's value if the flag is given.
fn given<T>(
    session: SessionBuilder,
    value: Option<T>,
    set: fn(SessionBuilder, T) -> SessionBuilder,
) -> SessionBuilder {
    match value {
        Some(value) => set(session, value),
        None => session,
    }
}

/// `--exposure`: the EV given, else automatic.
fn exposure(ev: Option<f32>) -> Exposure {
    ev.map_or(Exposure::Auto, Exposure::Ev)
}

/// `radiosity relight`: recombine a layered bake's light groups without solving again.
#[derive(Debug, Args)]
pub struct RelightArgs {
    /// A .glb or .ply written by `bake` from a scene with two or more light groups.
    pub baked: PathBuf,
    /// Output file, in the format of BAKED (it may be BAKED itself).
    #[arg(short, long, value_name = "OUT")]
    pub output: PathBuf,
    /// A group's scale: one factor, or one per channel (0 switches the group off). Repeat
    /// for more groups; groups not set keep scale 1. Applied after --scales.
    #[arg(
        long = "set",
        value_name = "GROUP=S|GROUP=R,G,B",
        allow_negative_numbers = true
    )]
    pub set: Vec<String>,
    /// Scales from a JSON object: {"group": S, "other": [R, G, B]}.
    #[arg(long, value_name = "FILE.json")]
    pub scales: Option<PathBuf>,
    /// Also write the relit per-object means (as `bake --report` writes them) as JSON.
    #[arg(long, value_name = "FILE.json")]
    pub report: Option<PathBuf>,
    /// Display colours: `baked` keeps the bake's exposure (a light scaled by 2 looks twice
    /// as bright), `auto` puts the brightest relit surface at 1, a number is an EV
    /// (radiance × 2^EV).
    #[arg(long, value_name = "EV|auto|baked", value_parser = relight_exposure, allow_negative_numbers = true)]
    pub exposure: Option<RelightExposure>,
}

/// `relight --exposure`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RelightExposure(pub Option<Exposure>);

fn relight_exposure(s: &str) -> Result<RelightExposure, String> {
    match s {
        "baked" => Ok(RelightExposure(None)),
        "auto" => Ok(RelightExposure(Some(Exposure::Auto))),
        _ => finite_f32(s)
            .map(|ev| RelightExposure(Some(Exposure::Ev(ev))))
            .map_err(|e| format!("{e} (expected an EV, auto or baked)")),
    }
}
