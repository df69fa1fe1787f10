//! Diffuse global illumination by progressive-refinement radiosity: one dependency that
//! re-exports the pipeline's crates for users who call radiosity from Rust.
//!
//! - [`scene`]: the scene description and its OBJ/MTL and JSON loaders ([`Scene`]).
//!
//! ```
//! # fn main() -> Result<(), radiosity::scene::Error> {
//! let scene = radiosity::Scene::load("../../scenes/furnace.json")?;
//! println!("{} polygons, {:.1} m² of surface", scene.n_polygons(), scene.total_area());
//! # Ok(()) }
//! ```
#![deny(missing_docs)]

pub use radiosity_scene as scene;
pub use radiosity_scene::Scene;
