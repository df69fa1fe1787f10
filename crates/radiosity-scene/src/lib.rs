//! The scene description for radiosity, and its loaders: Wavefront OBJ/MTL (through tobj),
//! glTF 2.0 (through gltf) and the JSON scene format (through serde_json), with validation that
//! names the file, line or value at fault.
//!
//! A [`Scene`] is a plain description, like pbrt-v4's scene description: [`Object`]s made of
//! world-space [`Polygon`]s, [`Material`]s (diffuse reflectance, emitted radiance), [`Light`]s
//! that are not surfaces (point, spot, directional), a [`Camera`], and the [`MeshSettings`] and
//! [`SolverSettings`] later stages read. Every polygon carries its [`SourceLocation`]. Later
//! crates build their working structures from it; serde types never leave this crate.
//!
//! Both loaders build through [`SceneBuilder`], which is public: a scene made in code gets the
//! same checks, triangulation and warnings. A scene made otherwise (a struct literal, or one
//! changed after loading) is checked by [`Scene::validate`], which the mesher calls.
//!
//! Units: emission is emitted radiance Le in W·sr⁻¹·m⁻², as path tracers read MTL `Ke`;
//! reflectance per channel is in [0, 1). Right-handed, y up; faces wind counter-clockwise seen
//! from their front.
//!
//! ```
//! # fn main() -> Result<(), radiosity_scene::Error> {
//! let scene = radiosity_scene::Scene::load("../../scenes/cornell_box.json")?;
//! assert_eq!(scene.objects.len(), 8);
//! for warning in &scene.warnings {
//!     eprintln!("warning: {warning}");
//! }
//! # Ok(()) }
//! ```
#![deny(missing_docs)]

mod builder;
mod error;
mod geometry;
mod gltf;
mod json;
mod json_spec;
mod mtl;
mod names;
mod obj;
mod scene;
mod texture;
mod validate;
mod warning;

use std::path::Path;

pub use builder::SceneBuilder;
pub use error::{Error, Result};
pub use gltf::LUMENS_PER_WATT as GLTF_LUMENS_PER_WATT;
pub use gltf::{GltfAsset, GltfInstance, GltfPrimitive};
pub use names::UnknownName;
pub use scene::MAX_REFLECTANCE;
pub use scene::Orientation;
pub use scene::SkyDistribution;
pub use scene::{
    Camera, FormFactorMethod, Light, LightKind, Material, MaterialId, MeshSettings, Object,
    PointSource, Polygon, Quality, Rgb, Scene, SolverSettings, SourceLocation, Specular, Texture,
    Wrap,
};
pub use scene::{EMISSIVE_GROUP, Grouping};
pub use warning::Warning;

impl Scene {
    /// Loads a `.json` scene, an `.obj` file (whose camera then frames its bounds, see
    /// [`Camera::framing`]) or a glTF 2.0 `.gltf`/`.glb` file (its first perspective camera,
    /// else one framing its bounds).
    pub fn load(path: impl AsRef<Path>) -> Result<Scene> {
        let path = path.as_ref();
        let extension = path
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase());
        match extension.as_deref() {
            Some("json") => json::load_json(path),
            Some("obj") => {
                let mut builder = SceneBuilder::new(path);
                obj::load_obj(&mut builder, path, &glam::Affine3A::IDENTITY)?;
                builder.build()
            }
            Some("gltf" | "glb") => gltf::load_gltf_scene(path),
            _ if path.is_dir() => Err(Error::NotAFile {
                path: path.to_owned(),
            }),
            _ => Err(Error::UnknownFormat {
                path: path.to_owned(),
            }),
        }
    }

    /// Parses JSON scene text. `path` names the file in messages and anchors the relative
    /// paths inside it (OBJ files, textures).
    pub fn from_json_str(text: &str, path: impl AsRef<Path>) -> Result<Scene> {
        json::load_json_str(text, path.as_ref())
    }
}

/// The JSON Schema (draft 2020-12) of the scene format, for editors and validators. The
/// `radiosity schema` command prints it; docs/scene-format.md describes every key.
pub const JSON_SCHEMA: &str = include_str!("../scene.schema.json");
