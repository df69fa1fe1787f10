//! The radiosity mesher: turns a scene's polygons into the patches that shoot and the elements
//! that receive, welded, conforming and adaptively refinable, laid out as flat arrays for the
//! solver's hot loops.
//!
//! Two-level substructuring (Cohen, Greenberg, Immel & Brock 1986, "An efficient radiosity
//! approach for realistic image synthesis"): every polygon is split into patches no larger than
//! the patch size, every patch into elements no larger than the element size. Two coplanar
//! triangles of one object that make a convex quad are meshed as that quad, so a scene meshes
//! alike whether its quads were exported whole or split in two. Quads become
//! grids of quads aligned with the quad, triangles regular subdivisions of k² triangles, other
//! convex polygons a fan of triangles around their centroid first. Elements of one surface
//! share vertices, also across adjacent coplanar polygons of one material and across the smooth
//! edges of curved tessellations, never across a crease or a material boundary (see
//! [`WELD_TOLERANCE`]). Adaptive refinement splits elements into four on request, in the manner
//! of Cohen et al. 1986 and of the adaptive subdivision of Cohen, Chen, Wallace & Greenberg
//! 1988, and keeps the display triangulation free of T-vertices (Baum, Mann, Smith & Winget
//! 1991, "Making radiosity usable").
//!
//! Textured materials ([`Material::reflectance_texture`](radiosity_scene::Material::reflectance_texture)
//! and `emission_texture`) give each element the material's factor times the texture's area
//! average over the element, reflectance clamped to 0.999
//! ([`MAX_REFLECTANCE`](radiosity_scene::MAX_REFLECTANCE)), and each patch the area-weighted
//! mean of its elements'. A point's texture coordinates are its polygon's per-vertex uvs
//! interpolated barycentrically over the fan of triangles from vertex 0 (the triangles the
//! display draws). The average is the midpoint rule over a regular subdivision of each of the
//! element's triangles into k² equal sub-triangles, the texture filtered bilinearly at their
//! centroids, with k growing with the triangle's footprint in texels (about four samples per
//! texel, k from 4 to 32): this integrates the piecewise-bilinear texture to well under a
//! percent for the footprints radiosity elements have, in time proportional to the texels
//! covered, and stays a stratified estimate of the mean beyond the cap (over about 256 texels per
//! triangle). A summed-area table would be exact at any footprint for box-filtered texels, but
//! not for the bilinear filtering glTF viewers and path tracers apply. Refined children take
//! their own averages, scaled so that they add up to their parent's (the energy books stay
//! exact); two triangles of a textured material are merged into a quad only when one affine uv
//! map fits both. Untextured materials mesh exactly as before.
//!
//! Main types:
//! - [`Mesher`] welds a [`Scene`](radiosity_scene::Scene) once, resolves [`MeshSizes`] from
//!   its [`MeshSettings`](radiosity_scene::MeshSettings), [estimates](Mesher::estimate) the
//!   counts and memory, and [builds](Mesher::build) a [`Mesh`].
//! - [`Mesh`] holds per-vertex, per-element and per-patch arrays indexed by [`VertexId`],
//!   [`ElementId`] and [`PatchId`]; [`Mesh::refine`] splits elements and reports a
//!   [`Refinement`]; [`Mesh::display`] gives the conforming [`DisplayMesh`];
//!   [`Mesh::validate`] checks every invariant.
//! - [`Error`] says why meshing was refused: a scene that fails
//!   [`Scene::validate`](radiosity_scene::Scene::validate) ([`Error::Scene`]), bad sizes, an
//!   unreachable element target, or a mesh too large for the machine ([`Error::TooLarge`],
//!   checked before allocating).
//!
//! The solver shoots from patches ([`Mesh::patch_corners`], [`Mesh::patch_centres`],
//! [`Mesh::patch_areas`]) to leaf elements ([`Mesh::leaves`], [`Mesh::patch_elements`],
//! [`Mesh::element_centres`], ...), and after refinement gathers for
//! [`Refinement::new_elements`]. Meshing is deterministic: the same scene and sizes give the
//! same arrays.
//!
//! Invariants ([`Mesh::validate`] checks them): leaf areas add up to each polygon's area
//! within 1e-6 (in f64; element areas are scaled by at most a few parts in 10⁶ to absorb the
//! rounding of f32 vertices), every leaf lies in its patch, and the display mesh has no T-vertex
//! inside a welded surface. Elements know nothing about light: no radiosity lives here.
//!
//! Known limits: polygons that meet in a T-junction (one polygon's edge spans two of its
//! neighbours') are not welded there, so that seam stays a boundary; an edge shared by three or
//! more polygons never welds; OBJ smoothing groups are honoured as given, so a cube in one
//! smoothing group shades smoothly round its corners.
//!
//! ```
//! use glam::Vec3;
//! use radiosity_mesh::{ElementId, Mesh};
//! use radiosity_scene::{Material, MeshSettings, SceneBuilder};
//!
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! // A 2 × 1 emitting wall built from two unit quads of one material.
//! let mut builder = SceneBuilder::new("wall");
//! let lit = builder.material(Material::diffuse("lit", Vec3::splat(0.5)).with_emission(Vec3::ONE));
//! for x in [0.0, 1.0] {
//!     let quad = [
//!         Vec3::new(x, 0.0, 0.0), Vec3::new(x + 1.0, 0.0, 0.0),
//!         Vec3::new(x + 1.0, 1.0, 0.0), Vec3::new(x, 1.0, 0.0),
//!     ];
//!     builder.polygon("wall", &quad, lit)?;
//! }
//! builder.mesh_settings(MeshSettings {
//!     patch_size: Some(0.5), element_size: Some(0.25), ..Default::default()
//! });
//! let scene = builder.build()?;
//!
//! let mut mesh = Mesh::from_scene(&scene)?;
//! assert_eq!(mesh.n_patches(), 2 * 2 * 2);
//! assert_eq!(mesh.n_elements(), 8 * 4);
//! // One welded 8 × 4 grid: (8 + 1) × (4 + 1) vertices, the shared edge's counted once.
//! assert_eq!(mesh.n_vertices(), 9 * 5);
//!
//! let refinement = mesh.refine(&[ElementId(5)])?;
//! assert_eq!(refinement.new_elements.len(), 4);
//! mesh.validate()?; // still conforming: the neighbours include the new midpoints
//! # Ok(()) }
//! ```
#![deny(missing_docs)]

mod build;
mod display;
mod error;
mod ids;
mod merge;
mod mesh;
mod refine;
mod sizes;
mod texture;
mod topology;
mod validate;

pub use build::Mesher;
pub use display::DisplayMesh;
pub use error::{Error, Result};
pub use ids::{ElementId, PatchId, VertexId};
pub use mesh::Mesh;
pub use refine::Refinement;
pub use sizes::{MeshEstimate, MeshSizes};
pub use topology::WELD_TOLERANCE;
pub use validate::AREA_TOLERANCE;
