//! The display pass of radiosity: what users see and keep. Baked meshes ([`Bake`]) become
//! glTF 2.0 binary, PLY and OBJ files with vertex colours; a scanline z-buffer renderer
//! ([`render`]) draws [`RenderMesh`]es with constant, flat, Gouraud (Gouraud 1971) or wireframe
//! shading, with an extra term for Phong highlights (Phong 1975); images are written as linear
//! OpenEXR or tone-mapped PNG.
//!
//! From a solved [`radiosity_solve::Solver`], a [`Solution`] gives radiosity at the vertices
//! (the area-weighted mean of the elements around each vertex within one smooth surface,
//! extrapolated at a surface's boundary, see [`Boundary`]) and builds the [`Bake`], the
//! [`RenderMesh`] and image ([`Solution::render`]) and the per-object means of a [`Report`].
//! [`Highlights`] adds the view-dependent Phong term Is on top of the radiosity, which
//! computes Ia + Id globally.
//!
//! Outputs are saved like the `image` crate's: [`Bake::save`], [`Image::save`] and
//! [`Report::save`] choose the format from the extension ([`BakeFormat::from_path`],
//! [`ImageFormat::from_path`]); `save_with` takes [`BakeOptions`] or [`ImageOptions`], both
//! with one [`Exposure`]. Every file is written under a temporary name and renamed when
//! complete, so a failed or interrupted run leaves no partial file.
//!
//! Sizes are checked before allocating: [`render`] refuses an image the machine cannot hold
//! ([`Error::ImageTooLarge`]). Work runs on rayon's global pool; run inside a rayon
//! `pool.install(..)` to choose threads (results are the same bits on any number).
//!
//! Units: radiance values are outgoing radiance L = B/π in W·sr⁻¹·m⁻², linear RGB; display
//! colours are radiance × an exposure scale ([`Exposure`]).
//!
//! ```
//! use glam::Vec3;
//! use radiosity_display::{Bake, BakeOptions, BakedObject};
//!
//! let bake = Bake {
//!     objects: vec![BakedObject {
//!         name: "floor".into(),
//!         positions: vec![Vec3::ZERO, Vec3::X, Vec3::Z],
//!         normals: vec![Vec3::Y; 3],
//!         radiance: vec![Vec3::splat(0.5); 3],
//!         emissive: vec![false; 3],
//!         triangles: vec![[0, 2, 1]],
//!         layers: Vec::new(),
//!     }],
//!     ..Bake::default()
//! };
//! let path = std::path::Path::new("../../target/radiosity-doc-floor.ply");
//! # std::fs::create_dir_all("../../target").ok();
//! bake.save_with(path, &BakeOptions { ascii: true, ..BakeOptions::default() })?;
//! # std::fs::remove_file(path).ok();
//! # Ok::<(), radiosity_display::Error>(())
//! ```
#![deny(missing_docs)]

mod atomic;
mod bake;
mod error;
mod export;
mod gather;
mod glb;
mod groups;
mod image_io;
mod lightmap;
mod lightmap_document;
mod lightmap_gltf;
mod lightmap_pack;
mod lightmap_texels;
mod onto;
mod onto_gltf;
mod onto_grid;
mod onto_mesh;
mod progress;
mod raster;
mod relight;
mod relight_glb;
mod relight_ply;
mod render;
mod report;
mod shade;
mod solution;
mod specular;
mod values;
mod vertex;

pub use atomic::{remove_unfinished, write_atomically};
pub use bake::{Bake, BakeFormat, BakeOptions, BakedObject, Exposure, srgb_encode, srgb_u8};
pub use error::{Error, Result};
pub use groups::{GroupBooks, GroupMean, group_keys};
pub use image_io::{Image, ImageFormat, ImageOptions, Tonemap, luminance};
pub use lightmap::{
    Atlas, AtlasLayout, Lightmap, LightmappedObject, LightmappedPrimitive,
    PADDING as LIGHTMAP_PADDING,
};
pub use lightmap_document::{LightmapMaterials, LightmapOptions};
pub use onto::{Onto, Quantity, Transfer, relative_rms};
pub use onto_gltf::{Colours, GltfBake, OntoObject, OntoOptions};
pub use onto_mesh::{InputMesh, InputObject, InputPrimitive};
pub use progress::{shots_per_second, step_json_line};
pub use relight::{RelightOptions, RelightReport, Scales, relight};
pub use render::{Fragment, RenderMesh, RenderOptions, Shading, render};
pub use report::{Report, SolverSummary};
pub use solution::{ObjectSummary, Solution};
pub use specular::Highlights;
pub use values::{DisplayOptions, SolutionValues};
pub use vertex::{Boundary, vertex_radiosity};
