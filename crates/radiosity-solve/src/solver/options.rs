//! How to solve: [`SolverOptions`], [`Stop`], and the coarser estimators weak shots use.

use std::time::Duration;

use radiosity_formfactor::{Method, MethodKind};
use radiosity_scene::{FormFactorMethod, Quality, Scene};

#[cfg(doc)]
use super::Solver;
use super::refine;
use crate::error::{Error, Result};

/// How to solve: the form-factor method, stopping, overshooting and the seed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SolverOptions {
    /// The form-factor estimator and its parameters.
    pub method: Method,
    /// When [`Solver::run`] stops.
    pub stop: Stop,
    /// Overshooting (Feda & Purgathofer 1992): each patch also shoots the ambient estimate of
    /// the light it has yet to receive, so fewer shots reach the same stop.
    pub overshoot: bool,
    /// Adaptive refinement, or `None` for the uniform mesh.
    pub refine: Option<refine::RefineOptions>,
    /// Shooter clusters: small touching patches (of polygons much smaller than a patch) on
    /// one flat or convex surface shoot their unshot power as one while it is weak, so that a
    /// scene of many small polygons takes fewer shots. On by default (the scene's
    /// `solver.clusters`): the zdm2 level solves in about half the time (docs/performance.md).
    pub clusters: bool,
    /// Seed for every random choice of the form-factor pass.
    pub seed: u64,
}

impl SolverOptions {
    /// The options a scene's [`radiosity_scene::SolverSettings`] describe.
    pub fn from_scene(scene: &Scene) -> Self {
        let s = &scene.solver;
        let kind = match s.form_factors {
            FormFactorMethod::Raycast => MethodKind::Raycast,
            FormFactorMethod::Hemicube => MethodKind::Hemicube,
            FormFactorMethod::Analytic => MethodKind::Analytic,
        };
        let mut method = match s.quality {
            Quality::Draft => Method::draft(kind),
            Quality::Default => Method::new(kind),
            Quality::High => Method::high(kind),
        };
        set_seed(&mut method, s.seed);
        Self {
            method,
            stop: Stop {
                unshot_fraction: s.stop,
                max_shots: s.max_shots,
                time_limit: s.time_limit_s.map(Duration::from_secs_f64),
            },
            overshoot: s.overshoot,
            refine: s.refine_threshold.map(|threshold| refine::RefineOptions {
                threshold,
                passes: s.refine_passes,
            }),
            seed: s.seed,
            clusters: s.clusters,
        }
    }
}

/// When [`Solver::run`] stops shooting. The shot and time budgets count what one call of
/// `run` does, so a resumed solve gets them afresh; the unshot fraction is the solution's.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stop {
    /// Stop when the unshot power is below this fraction of the emitted power, in (0, 1).
    pub unshot_fraction: f64,
    /// Stop after this many shots (lights included) in one call.
    pub max_shots: Option<u64>,
    /// Stop after this much shooting time in one call.
    pub time_limit: Option<Duration>,
}

impl Stop {
    /// Stop when the unshot power is below `fraction` of the emitted power, with no budget.
    pub fn below(fraction: f64) -> Self {
        Self {
            unshot_fraction: fraction,
            max_shots: None,
            time_limit: None,
        }
    }

    /// The same, and also after `shots` shots in one call.
    pub fn max_shots(self, shots: u64) -> Self {
        Self {
            max_shots: Some(shots),
            ..self
        }
    }

    /// The same, and also after `limit` of shooting in one call.
    pub fn time_limit(self, limit: Duration) -> Self {
        Self {
            time_limit: Some(limit),
            ..self
        }
    }

    /// Refuses a fraction outside (0, 1).
    pub fn validate(&self) -> Result<()> {
        if !(self.unshot_fraction > 0.0 && self.unshot_fraction < 1.0) {
            return Err(Error::Settings(format!(
                "stop = {} must be in (0, 1)",
                self.unshot_fraction
            )));
        }
        Ok(())
    }
}

impl Default for Stop {
    /// [`SolverSettings::DEFAULT_STOP`](radiosity_scene::SolverSettings::DEFAULT_STOP), no budget.
    fn default() -> Self {
        Self::below(radiosity_scene::SolverSettings::DEFAULT_STOP)
    }
}

/// How accurate a shot's estimator is: weak shots carry little of the answer, and most of a
/// converging solve's shots are weak (see `docs/performance.md#design-notes-radiosity-solve`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Tier {
    /// At least a tenth of the strongest shot's power: the method as given.
    Full,
    /// Down to a hundredth: half the resolution or samples.
    Half,
    /// Weaker still: a quarter, and for the hemicube the patches drawn in groups, far ones
    /// trusted with their elements' visibility (see `Solver::shoot_patch`).
    Quarter,
}

impl Tier {
    /// The tier of a shot of `strength` (W, channel sum) when the strongest so far had
    /// `strongest`.
    pub(super) fn of(strength: f64, strongest: f64) -> Self {
        if strength >= 0.1 * strongest {
            Self::Full
        } else if strength >= 0.01 * strongest {
            Self::Half
        } else {
            Self::Quarter
        }
    }
}

/// The method at each [`Tier`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Tiers {
    pub(super) full: Method,
    half: Method,
    quarter: Method,
}

impl Tiers {
    /// `method` and its coarser tiers, after checking each.
    pub(super) fn new(method: Method) -> Result<Self> {
        let tiers = Self {
            full: coarsened(method, 0),
            half: coarsened(method, 1),
            quarter: coarsened(method, 2),
        };
        for tier in [tiers.full, tiers.half, tiers.quarter] {
            tier.validate()?;
        }
        Ok(tiers)
    }

    /// The method at `tier`.
    pub(super) fn method(&self, tier: Tier) -> Method {
        match tier {
            Tier::Full => self.full,
            Tier::Half => self.half,
            Tier::Quarter => self.quarter,
        }
    }
}

/// `method` with its resolution or sample counts divided by 2^`level` (down to the smallest
/// that still works), and for the hemicube at level 2 reciprocity's far bounds: the
/// estimator for weak shots.
fn coarsened(method: Method, level: u32) -> Method {
    let f = 1u32 << level;
    match method {
        Method::Hemicube(mut p) => {
            p.near_field_rays = (p.near_field_rays / f).max(4);
            // The weakest shots, most of a solve's, draw patches, which a quarter of the
            // resolution shows well enough, and trust far patches with their elements'
            // visibility (see docs/performance.md#design-notes-radiosity-solve).
            p.reciprocity = level >= 2;
            p.resolution = (p.resolution / f).max(32) & !1;
            // Weaker shots see from one eye.
            if level >= 1 {
                p.eyes = 1;
            }
            Method::Hemicube(p)
        }
        Method::Raycast(mut p) => {
            p.samples_per_steradian /= f as f32;
            p.max_samples = (p.max_samples / f).max(p.min_samples.max(1));
            Method::Raycast(p)
        }
        Method::Analytic(mut p) => {
            p.visibility_rays = (p.visibility_rays / f).max(4);
            Method::Analytic(p)
        }
    }
}

fn set_seed(method: &mut Method, seed: u64) {
    match method {
        Method::Raycast(p) => p.seed = seed,
        Method::Hemicube(p) => p.seed = seed,
        Method::Analytic(p) => p.seed = seed,
    }
}
