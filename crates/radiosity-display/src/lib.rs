//! The display pass of radiosity: what users see and keep. Baked meshes ([`Bake`]) become
//! glTF 2.0 binary, PLY and OBJ files with vertex colours; a scanline z-buffer renderer
//! ([`render`]) draws [`RenderMesh`]es with constant, flat, Gouraud (Gouraud 1971) or wireframe
//! shading, with an extra term for Phong highlights (Phong 1975); images are written as linear
//! OpenEXR or tone-mapped PNG.
//!
//! From a solved [`radiosity_solve::Solver`], [`Shaded`] gives radiosity at the vertices (the
//! area-weighted mean of the elements around each vertex within one smooth surface,
//! extrapolated at a surface's boundary, see [`Boundary`]) and builds the [`Bake`], the
//! [`RenderMesh`] and the per-object means of a [`Report`]. [`Highlights`] adds the
//! view-dependent Phong term Is on top of the radiosity, which computes Ia + Id globally.
//!
//! Every file is written under a temporary name and renamed when complete, so a failed or
//! interrupted run leaves no partial file.
//!
//! Units: radiance values are outgoing radiance L = B/π in W·sr⁻¹·m⁻², linear RGB; display
//! colours are radiance × an exposure scale ([`Exposure`]).
//!
//! ```
//! use glam::Vec3;
//! use radiosity_display::{Bake, BakedObject, ExportOptions, write_bake};
//!
//! let bake = Bake {
//!     objects: vec![BakedObject {
//!         name: "floor".into(),
//!         positions: vec![Vec3::ZERO, Vec3::X, Vec3::Z],
//!         normals: vec![Vec3::Y; 3],
//!         radiance: vec![Vec3::splat(0.5); 3],
//!         emissive: vec![false; 3],
//!         triangles: vec![[0, 2, 1]],
//!     }],
//! };
//! let path = std::path::Path::new("../../target/radiosity-doc-floor.ply");
//! # std::fs::create_dir_all("../../target").ok();
//! write_bake(path, &bake, &ExportOptions { exposure_scale: bake.auto_exposure(), ascii: true })?;
//! # std::fs::remove_file(path).ok();
//! # Ok::<(), radiosity_display::Error>(())
//! ```
#![deny(missing_docs)]

mod atomic;
mod bake;
mod error;
mod export;
mod image_io;
mod raster;
mod report;
mod specular;
mod vertex;

pub use atomic::{temporary_path, write_atomically};
pub use bake::{Bake, BakedObject, Exposure, srgb_encode, srgb_u8};
pub use error::{Error, Result};
pub use export::{BAKE_EXTENSIONS, ExportOptions, write_bake, write_glb, write_obj, write_ply};
pub use image_io::{Tonemap, auto_exposure, luminance, write_exr, write_png};
pub use raster::{Fragment, Image, RenderMesh, RenderOptions, Shading, render};
pub use report::{Report, SolverSummary, write_report};
pub use specular::Highlights;
pub use vertex::{Boundary, DisplayOptions, ObjectSummary, Shaded, vertex_radiosity};
