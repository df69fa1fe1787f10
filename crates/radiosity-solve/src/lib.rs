//! Progressive-refinement radiosity (Cohen, Chen, Wallace & Greenberg 1988): an anytime
//! solver that shoots light from the patch with the most unshot power until the unshot
//! energy is below a threshold, giving a valid solution after every step in O(n) memory.
//!
//! - [`Solver`] holds per-leaf radiosity B and unshot radiosity ΔB (W·m⁻², f64 per channel)
//!   and per-patch unshot power; [`Solver::step`] shoots once and returns a [`StepReport`];
//!   [`Solver::run`] steps until a [`StopReason`] with a progress callback that may cancel.
//! - Point, spot and directional lights ([`lights`]) shoot first, with exact
//!   inverse-square transfer, cosine at the receiver and a shadow ray; so does a sky
//!   ([`sky`]), by stratified shadow rays over the sky's directions.
//! - The ambient term ([`Solver::ambient`], Cohen et al. 1988) shows intermediate solutions;
//!   overshooting ([`SolverOptions::overshoot`], Feda & Purgathofer 1992) reaches the stop in
//!   fewer shots.
//! - [`Energy`] keeps the books: emitted = absorbed + escaped + unshot after every shot.
//!
//! The shooting update is `B_j += ρ_j · ΔB_i · F_ji`, with `F_ji` the form factor from
//! receiver j to shooter i ([`radiosity_formfactor`]). Results are the same bits on any number
//! of threads.
//!
//! ```
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let mut scene = radiosity_scene::Scene::load("../../scenes/furnace.json")?;
//! scene.mesh.elements = Some(600);
//! scene.solver.form_factors = radiosity_scene::FormFactorMethod::Analytic;
//! let mut solver = radiosity_solve::Solver::from_scene(&scene)?;
//! solver.run(|_| std::ops::ControlFlow::Continue(()))?;
//! // The furnace: B = π·Le / (1 − ρ) = 2π everywhere.
//! let b = solver.radiosity()[0].x;
//! assert!((b / (2.0 * std::f64::consts::PI) - 1.0).abs() < 0.01, "{b}");
//! # Ok(()) }
//! ```
#![deny(missing_docs)]

mod error;
pub mod lights;
pub mod orient;
pub mod sky;
mod solver;

pub use error::{Error, Result};
pub use orient::{BackLight, ObjectFlips, OrientationReport, orient};
pub use solver::refine::{RefineOptions, RefineReport};
pub use solver::{Energy, Shot, Solver, SolverOptions, StepReport, Stop, StopReason};
