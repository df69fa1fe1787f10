//! Form factors for progressive radiosity: from one shooting patch to every receiver, visibility
//! included, by ray casting, the hemicube or the analytic point-to-polygon formula.
//!
//! # Main types
//! - [`Visibility`]: the element triangles, each tagged with its element id, that the hemicube
//!   draws, and an obvhs CWBVH over the occluders that rays meet; closest-hit and occlusion
//!   queries with offsets against self-shadowing. Built by [`VisibilityBuilder`].
//! - [`Shooter`]: the shooting patch, a convex planar polygon.
//! - [`Receivers`]: receiver points (element centres or element vertices), their normals and the
//!   element areas, all plain slices of the mesher's structure of arrays.
//! - [`Method`]: the estimator, by name ([`MethodKind`]: `raycast`, `hemicube`, `analytic`) with
//!   presets [`Method::draft`], [`Method::high`] and a default.
//! - [`FormFactors`]: the estimator with its reusable buffers; [`FormFactors::shoot`] fills one
//!   shot and returns a [`ShotReport`].
//!
//! # Direction convention
//! `F_ij` is the fraction of the power leaving patch i (diffusely) that arrives at j. A shot
//! from shooter `i` writes, for every receiver `j`, **`F_ji`: the form factor from the receiver
//! to the shooter** — the factor in the shooting update `B_j += ρ_j · ΔB_i · F_ji`. For a point
//! receiver it is the differential-area-to-polygon form factor `F_dAj→Ai`, for every method.
//!
//! # The hemicube and its near field
//! The classic hemicube reads `F_ij` per element from the shooter's centre and converts it by
//! reciprocity, `F_ji = F_ij · A_i / A_j`. That is the point kernel at the shooter's centre times
//! `A_i` — the midpoint rule over the shooter — and it fails next to the shooter: in a closed
//! cube of 4 × 4 patches of 5 × 5 elements per face, the per-receiver sums Σ_i F_ji, which must be
//! 1, ranged from 0.48 to 1.24 (receivers across the shooter's edges and corners), and a furnace
//! came out ±25% non-uniform. Following Baum, Rushmeier & Winget (1989), the hemicube here only
//! decides visibility: every receiver gets the exact point-to-polygon form factor times the
//! fraction of its element's pixels that survive the z-buffer (the same pixels measure the
//! element occluded and unoccluded, so aliasing cancels and an unoccluded element reads exactly
//! 1). Within [`HemicubeParams::near_field_radii`] shooter radii of the centre, where the view
//! from the centre says little about what a receiver sees of the whole shooter, the visible
//! fraction comes from stratified rays instead; an element too small to cover a pixel centre
//! asks one ray towards the shooter's centre. The per-receiver sums are then 1 within 0.04% (the
//! test `every_receiver_in_a_closed_cube_sees_a_total_form_factor_of_one`).
//!
//! Seen from one eye, shadows are a point light's. A shooter large against the distance of
//! what it lights renders several hemicubes instead, one per part of a grid over it
//! ([`HemicubeParams::eyes`], chosen per shot by default): from a light 0.2 across, 1 above
//! the floor of a room with two boxes, one eye puts 2.4% too much light on the floor and the
//! default's 3 × 3 eyes 0.03% (`methods_agree_on_the_rows_of_a_cornell_room`).
//!
//! A shooter with dark parts ([`Shooter::with_dark_parts`]: a floor patch a box stands on) is
//! cut into eyes the same way, each part looking from the centroid of its own open part, and
//! its near field reaches 2.5 times as far (for receivers one by one; grouped receivers keep
//! the setting): its light leaves from beside the box, and one eye
//! there read the faces that see it past another box up to 2.9% dark on the Cornell box lit
//! by its floor (`tests/data/cornell_floor_glow`; 0.42% now).
//!
//! # Receivers: centres or vertices
//! Both are supported. As quadrature points for a surface's mean form factor, element centres
//! are the midpoint rule and vertices the trapezoidal rule; on the parallel unit squares at
//! distance 1 with 8 × 8 elements and the analytic method, centres err by 0.24% and vertices by
//! 0.47% (ray-cast: 0.16% and 0.58%; the test `centres_are_more_accurate_than_vertices`
//! measures this), so centres are the default and the
//! more accurate choice, while vertex values suit Gouraud display without resampling.
//!
//! # Determinism and parallelism
//! Point methods run in parallel over receivers, the hemicube over its five faces. Every random
//! number comes from a hash of (seed, patch index, receiver index), so results are bit-identical
//! for any thread count. No shot allocates once the buffers have grown to the scene.
//!
//! # Example
//! ```
//! use glam::vec3;
//! use radiosity_formfactor::{FormFactors, Method, MethodKind, Receivers, Shooter, VisibilityBuilder};
//!
//! // A unit square light at height 1, facing down, and one receiver right below its corner.
//! let light = [vec3(0.0, 0.0, 1.0), vec3(0.0, 1.0, 1.0), vec3(1.0, 1.0, 1.0), vec3(1.0, 0.0, 1.0)];
//! let shooter = Shooter::new(0, &light, false)?;
//! let triangles = [[light[0], light[1], light[2]], [light[0], light[2], light[3]]];
//! let vis = VisibilityBuilder::from_triangles(&triangles, &[1, 1]).build()?;
//! let (points, normals, areas) = ([vec3(0.0, 0.0, 0.0)], [vec3(0.0, 0.0, 1.0)], [1e-4]);
//! let receivers = Receivers::at_element_centres(&points, &normals, &areas);
//!
//! let mut ff = FormFactors::new(Method::new(MethodKind::Analytic))?;
//! let mut f = [0.0];
//! let report = ff.shoot(&vis, &shooter, &receivers, &mut f)?;
//! assert!((f[0] - 0.138532).abs() < 1e-5); // Howell's corner formula
//! assert!(report.n_rays > 0);
//! # Ok::<(), radiosity_formfactor::Error>(())
//! ```
//!
//! # References
//! - M. F. Cohen, D. P. Greenberg, "The Hemi-Cube: a radiosity solution for complex
//!   environments", SIGGRAPH 1985.
//! - J. R. Wallace, K. A. Elmquist, E. A. Haines, "A ray tracing algorithm for progressive
//!   radiosity", SIGGRAPH 1989.
//! - D. R. Baum, H. E. Rushmeier, J. M. Winget, "Improving radiosity solutions through the use
//!   of analytically determined form-factors", SIGGRAPH 1989.
//! - M. F. Cohen, S. E. Chen, J. R. Wallace, D. P. Greenberg, "A progressive refinement approach
//!   to fast radiosity image generation", SIGGRAPH 1988.
//! - J. R. Howell, "A catalog of radiation heat transfer configuration factors" (test values).
#![deny(missing_docs)]

mod analytic;
mod chunks;
mod error;
mod geometry;
mod hemicube;
mod kernel;
mod method;
mod raycast;
mod receivers;
pub mod sampling;
mod shooter;
mod visibility;

pub use analytic::{AnalyticParams, point_to_polygon, point_to_shooter};
pub use error::{Error, Result};
pub use hemicube::{
    AUTO_EYE_ANGLE, AUTO_MAX_EYES, DEFAULT_NEAR_FIELD_RADII, HemicubeParams,
    side_delta_form_factors, top_delta_form_factors,
};
pub use method::{Method, MethodKind};
pub use raycast::RaycastParams;
pub use receivers::{GroupLinks, ReceiverLinks, Receivers};
pub use shooter::{MAX_SHOOTER_VERTICES, Shooter};
pub use visibility::{DEFAULT_RELATIVE_EPSILON, Hit, NO_ELEMENT, Visibility, VisibilityBuilder};

use error::check_length;
use hemicube::Hemicube;
use kernel::{PointShot, Shot, each_facing_receiver};

/// What one shot cost.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ShotReport {
    /// Visibility rays traced (for the hemicube: its near field and sub-pixel elements only).
    pub n_rays: u64,
    /// Receivers written.
    pub n_receivers: usize,
}

/// A form-factor estimator and its reusable buffers (one per solver; shots take `&mut self`).
#[derive(Debug)]
pub struct FormFactors {
    method: Method,
    hemicube: Option<Hemicube>,
}

impl FormFactors {
    /// An estimator for `method`, after checking its settings.
    pub fn new(method: Method) -> Result<Self> {
        method.validate()?;
        let hemicube = match method {
            Method::Hemicube(p) => Some(Hemicube::new(p)),
            _ => None,
        };
        Ok(Self { method, hemicube })
    }

    /// The method in use.
    pub fn method(&self) -> &Method {
        &self.method
    }

    /// Switches to `method`, after checking its settings, keeping the buffers: a hemicube at
    /// another resolution or setting reuses the triangles and per-element sums of the last
    /// (faces are built once per resolution). The solver's weak-shot tiers share one estimator
    /// this way instead of three copies of its buffers.
    pub fn set_method(&mut self, method: Method) -> Result<()> {
        method.validate()?;
        match (method, &mut self.hemicube) {
            (Method::Hemicube(p), Some(h)) => h.set_params(p),
            (Method::Hemicube(p), slot @ None) => *slot = Some(Hemicube::new(p)),
            _ => self.hemicube = None,
        }
        self.method = method;
        Ok(())
    }

    /// One shot from `shooter`: writes `out[j] = F_ji`, the form factor from receiver `j` to the
    /// shooter, visibility included (see the crate documentation for the convention).
    ///
    /// `out` must have one entry per receiver; the hemicube also needs the triangles of `vis`
    /// tagged with ids below `receivers.element_areas.len()` (or [`NO_ELEMENT`]). Call
    /// [`Receivers::validate`] once per mesh to check the receivers' contents.
    pub fn shoot(
        &mut self,
        vis: &Visibility,
        shooter: &Shooter<'_>,
        receivers: &Receivers<'_>,
        out: &mut [f32],
    ) -> Result<ShotReport> {
        let n = receivers.points.len();
        check_length("receiver normals", n, receivers.normals.len())?;
        check_length("output", n, out.len())?;
        let shot = Shot {
            vis,
            shooter,
            receivers,
        };
        let n_rays = match (&self.method, &mut self.hemicube) {
            (Method::Hemicube(_), Some(hemicube)) => hemicube.shoot(shot, out)?,
            (Method::Raycast(p), _) => {
                let point = PointShot::new(vis, shooter);
                each_facing_receiver(shooter, receivers, out, 64, |at| {
                    raycast::receiver(p, &point, at)
                })
            }
            (Method::Analytic(p), _) => {
                let point = PointShot::new(vis, shooter);
                each_facing_receiver(shooter, receivers, out, 64, |at| {
                    analytic::receiver(p, &point, at, 1.0)
                })
            }
            (Method::Hemicube(p), slot @ None) => {
                slot.insert(Hemicube::new(*p)).shoot(shot, out)?
            }
        };
        Ok(ShotReport {
            n_rays,
            n_receivers: n,
        })
    }
}
