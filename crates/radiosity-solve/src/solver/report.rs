//! What a step and a run report: [`Shot`], [`StepReport`], [`StopReason`], and the power
//! books, [`Energy`].

use std::time::Duration;

use glam::DVec3;
use radiosity_mesh::PatchId;

#[cfg(doc)]
use super::Solver;
use super::refine;

/// What a step shot.
#[derive(Clone, Debug, PartialEq)]
pub enum Shot {
    /// A patch shot its unshot radiosity (plus the overshoot, if on).
    Patch {
        /// The patch.
        patch: PatchId,
        /// Radiosity shot, W·m⁻² per channel (unshot plus overshoot).
        radiosity: DVec3,
    },
    /// A cluster of small patches shot their unshot radiosity (plus their overshoot) as one,
    /// while it was weak (see [`crate::SolverOptions::clusters`]).
    Cluster {
        /// The cluster's patches, ascending.
        patches: Vec<PatchId>,
        /// Radiosity shot, W·m⁻² per channel, over the patches' summed area.
        radiosity: DVec3,
    },
    /// A point, spot or directional light shot (lights shoot first, once each).
    Light {
        /// Index into the scene's lights.
        light: usize,
    },
    /// Adaptive refinement split elements where radiosity changes fast and gathered for the
    /// new ones from everything shot so far (not a shot: it shoots nothing).
    Refinement(refine::RefineReport),
}

/// What one [`Solver::step`] did.
#[derive(Clone, Debug, PartialEq)]
pub struct StepReport {
    /// What was shot.
    pub shot: Shot,
    /// Shots so far, this one included.
    pub shots: u64,
    /// Unshot power / emitted power after the step.
    pub unshot_fraction: f64,
    /// Time spent in steps so far.
    pub elapsed: Duration,
    /// Visibility rays this step traced.
    pub rays: u64,
}

/// Why [`Solver::run`] returned.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StopReason {
    /// The unshot fraction fell below the stop threshold.
    Converged,
    /// The shot limit was reached.
    MaxShots,
    /// The time limit was reached.
    TimeLimit,
    /// The progress callback asked to stop.
    Cancelled,
    /// Nothing is left to shoot (every unshot value is zero).
    NothingToShoot,
}

/// Power bookkeeping, W per channel (with scene units of metres): at every step
/// `emitted = absorbed + escaped + unshot` (see [`Energy::imbalance`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Energy {
    /// Power emitted by emissive surfaces (π·Le·A) and lights (4π·I for a point light; for a
    /// directional light or a sky, what reaches the scene).
    pub emitted: DVec3,
    /// Power absorbed by surfaces, (1 − ρ) of what they received.
    pub absorbed: DVec3,
    /// Power shot that no receiver took: what leaves an open scene, plus form-factor error.
    pub escaped: DVec3,
    /// Power reflected or emitted but not yet shot (negative where overshooting ran ahead).
    pub unshot: DVec3,
}

impl Energy {
    /// |emitted − absorbed − escaped − unshot| / emitted, the largest over the channels.
    pub fn imbalance(&self) -> f64 {
        let residual = self.emitted - self.absorbed - self.escaped - self.unshot;
        let mut worst: f64 = 0.0;
        for c in 0..3 {
            if self.emitted[c] > 0.0 {
                worst = worst.max(residual[c].abs() / self.emitted[c]);
            }
        }
        worst
    }
}
