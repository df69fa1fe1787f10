//! The progressive-refinement shooting loop (Cohen, Chen, Wallace & Greenberg 1988).

use std::ops::ControlFlow;
use std::time::{Duration, Instant};

use glam::{DVec3, Vec3};
use radiosity_formfactor::{FormFactors, Visibility};
use radiosity_mesh::{ElementId, Mesh, PatchId};
use radiosity_scene::{Light, Scene};
use rayon::prelude::*;

use crate::error::Result;
use crate::lights;

mod burial;
mod clusters;
mod layers;
mod near;
mod options;
pub mod refine;
mod report;
mod shoot;
mod shooting;

use layers::Layers;
use options::Tiers;
pub use options::{SolverOptions, Stop};
pub use report::{Energy, Shot, StepReport, StopReason};
use shoot::ShotTotals;
use shooting::ShootingState;

/// Receivers per chunk for the parallel passes: fixed, so sums reduce in the same order on
/// any number of threads.
const CHUNK: usize = 4096;

/// A progressive-refinement radiosity solution in progress: valid at every step.
///
/// State per leaf element: radiosity B and unshot radiosity ΔB (W·m⁻², f64 per channel);
/// per patch: its unshot power, the area-weighted sum of its leaves' ΔB. A step shoots the
/// patch with the most unshot power (the sum of its three channels, so that no channel is
/// favoured) to every leaf: `B_j += ρ_j · ΔB_i · F_ji`.
#[derive(Debug)]
pub struct Solver {
    mesh: Mesh,
    options: SolverOptions,
    /// The estimator at full accuracy and the two coarser tiers weak shots use.
    tiers: Tiers,
    /// The largest power any patch has shot so far, W (channel sum).
    max_shot_power: f64,
    lights: Vec<Light>,
    /// Lights shoot first, in order: the next to shoot.
    next_light: usize,
    solution: Solution,
    energy: Energy,
    stats: Stats,
    /// What only shooting needs, built from the mesh; `None` once
    /// [`Solver::release_shooting_buffers`] freed it, until a shot builds it again.
    shooting: Option<ShootingState>,
    /// What [`Solver::visibility`] shows while `shooting` is released.
    no_visibility: Visibility,
    /// Radiosity shot by each patch so far, summed over its shots.
    shot_totals: ShotTotals,
    /// What the surfaces' shots have sent and what of it other surfaces took, W per channel:
    /// the fraction the scene keeps, which sizes the ambient term.
    capture: Capture,
    refine_passes_done: u32,
    /// Each light group's share of the solution, when the scene has two or more groups.
    layers: Option<Layers>,
}

/// Power shot by surfaces (patches and clusters, positive shots only) and the part of it that
/// reached a receiver, W per channel.
#[derive(Clone, Copy, Debug, Default)]
struct Capture {
    shot: DVec3,
    received: DVec3,
}

impl Capture {
    /// Adds a shot of `power` of which `received` reached receivers (channels with positive
    /// power only: returning overshoot says nothing about the scene's openness).
    fn add(&mut self, power: DVec3, received: DVec3) {
        for c in 0..3 {
            if power[c] > 0.0 {
                self.shot[c] += power[c];
                self.received[c] += received[c].clamp(0.0, power[c]);
            }
        }
    }

    /// Per channel, the fraction of surface-shot power that stayed in the scene; 1 before
    /// any surface has shot (a closed scene until shown otherwise).
    fn kept(&self) -> DVec3 {
        let mut kept = DVec3::ONE;
        for c in 0..3 {
            if self.shot[c] > 0.0 {
                kept[c] = (self.received[c] / self.shot[c]).clamp(0.0, 1.0);
            }
        }
        kept
    }
}

/// The solution: per leaf element and per patch, what shooting changes and what reads it
/// after a release of the shooting state.
#[derive(Debug)]
struct Solution {
    /// The receivers: the leaf elements, in [`Mesh::leaves`] order.
    leaf_ids: Vec<ElementId>,
    /// Per leaf: reflectance ρ, in f32 as the mesh has it: less to read per receiver in the
    /// shooting update.
    reflectance: Vec<Vec3>,
    /// Per leaf: radiosity B, W·m⁻².
    radiosity: Vec<DVec3>,
    /// Per leaf: unshot radiosity ΔB, W·m⁻².
    unshot: Vec<DVec3>,
    /// Per leaf: irradiance received so far, W·m⁻² (B = π·Le + ρ·received): what refinement
    /// needs to keep the books exact when children replace a parent.
    received: Vec<DVec3>,
    /// Per patch: the area-weighted sum of its leaves' ΔB, W.
    patch_unshot_power: Vec<DVec3>,
    /// Per shooter cluster: the sum of its patches' unshot power, W.
    cluster_unshot_power: Vec<DVec3>,
    /// Per patch: reflectance ρ.
    patch_reflectance: Vec<DVec3>,
    /// The leaves' total area.
    total_area: f64,
    /// The leaves' area-weighted mean reflectance.
    mean_reflectance: DVec3,
}

/// What shoots: a patch, or a cluster of small patches.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Unit {
    Patch(usize),
    Cluster(usize),
}

/// What the steps so far cost.
#[derive(Clone, Copy, Debug, Default)]
struct Stats {
    /// Shots (lights included; refinement passes are not shots).
    shots: u64,
    /// Visibility rays traced.
    rays: u64,
    /// Time spent in steps.
    elapsed: Duration,
}

impl Solver {
    /// Meshes `scene` with its own settings and prepares a solve with its solver settings.
    pub fn from_scene(scene: &Scene) -> Result<Self> {
        let mesh = Mesh::from_scene(scene)?;
        Self::new(scene, mesh, SolverOptions::from_scene(scene))
    }

    /// Prepares a solve of `mesh` (built from `scene`) with `options`: emission becomes the
    /// initial radiosity and unshot radiosity; the scene's lights shoot first. The scene is
    /// checked first ([`Scene::validate`]), so one built in code cannot reach a panic.
    pub fn new(scene: &Scene, mesh: Mesh, options: SolverOptions) -> Result<Self> {
        scene.validate()?;
        options.stop.validate()?;
        let tiers = Tiers::new(options.method)?;
        let form_factors = FormFactors::new(tiers.full)?;
        let shooting = ShootingState::build(&mesh, form_factors)?;
        let mut solution = Solution::new(&mesh, &shooting.geometry.leaves.areas);
        let shot_totals = ShotTotals::new(mesh.n_patches());
        // Emission enclosed by back faces (a lamp's part under a box standing on it) never
        // leaves: it is booked as escaped, as light landing on backs is, and never shot.
        let (buried, areas) = (
            &shooting.geometry.burial.buried[..],
            &shooting.geometry.leaves.areas[..],
        );
        let enclosed = solution.enclose_buried(buried, areas);
        // Everything else is unshot at first: the surfaces' emission and the lights' power (a
        // directional light's power is counted when it reaches the scene).
        let unshot =
            solution.update_patch_power(&shooting, None) + lights::pending_power(&scene.lights);
        let mut layers = Layers::new(scene, &mesh, &solution.leaf_ids);
        if let Some(layers) = &mut layers {
            let enclosed = layers.enclose_buried(buried, areas);
            layers.update_patch_power(&shooting, None, &scene.lights, 0);
            layers.set_emitted(&enclosed);
        }
        let energy = Energy {
            emitted: unshot + enclosed,
            escaped: enclosed,
            unshot,
            ..Energy::default()
        };
        Ok(Self {
            mesh,
            options,
            tiers,
            max_shot_power: 0.0,
            lights: scene.lights.clone(),
            next_light: 0,
            solution,
            energy,
            stats: Stats::default(),
            shooting: Some(shooting),
            no_visibility: Visibility::empty(),
            shot_totals,
            capture: Capture::default(),
            refine_passes_done: 0,
            layers,
        })
    }

    /// The mesh being solved.
    pub fn mesh(&self) -> &Mesh {
        &self.mesh
    }

    /// The visibility structure over the current leaves (for shadow rays in display passes);
    /// empty after [`Solver::release_shooting_buffers`] until the next step.
    pub fn visibility(&self) -> &Visibility {
        self.shooting
            .as_ref()
            .map_or(&self.no_visibility, |s| &s.geometry.visibility)
    }

    /// Frees what only shooting needs: the visibility structure, the form-factor estimator and
    /// its buffers (the hemicube's triangles and faces), the per-shot factors and the
    /// receivers' geometry, about half the solver's memory (see
    /// `docs/performance.md#design-notes-radiosity-solve`). The solution, its bookkeeping and
    /// [`Solver::mesh`] stay; the next [`Solver::step`] rebuilds the rest, to the same bits.
    /// For exporting a finished solve with the least memory; shadow rays from
    /// [`Solver::visibility`] need it kept. Never fails.
    pub fn release_shooting_buffers(&mut self) -> Result<()> {
        self.shooting = None;
        Ok(())
    }

    /// The options in use.
    pub fn options(&self) -> &SolverOptions {
        &self.options
    }

    /// Leaf elements, in the order of [`Solver::radiosity`].
    pub fn leaves(&self) -> &[ElementId] {
        &self.solution.leaf_ids
    }

    /// Radiosity B of each leaf, W·m⁻² per channel, in [`Solver::leaves`] order.
    pub fn radiosity(&self) -> &[DVec3] {
        &self.solution.radiosity
    }

    /// Unshot radiosity ΔB of each leaf, W·m⁻² per channel.
    pub fn unshot(&self) -> &[DVec3] {
        &self.solution.unshot
    }

    /// The ambient term of Cohen et al. 1988, sized for scenes that let light out: the unshot
    /// power spread over the scene, times the fraction k of surface-shot power the scene has
    /// kept so far ([`Solver::kept_fraction`]), times the interreflection factor
    /// 1 / (1 − ρ̄·k) of the area-weighted mean reflectance ρ̄. In a closed scene (k = 1) this
    /// is the original term; in an open one it shrinks with what escapes, so that surfaces no
    /// light reaches do not read the light that leaves. Zero once everything is shot, and where
    /// overshooting has run ahead of the light still to come (a negative total unshot power)
    /// rather than negative.
    pub fn ambient(&self) -> DVec3 {
        ambient_of(
            self.energy.unshot,
            self.solution.total_area,
            self.solution.mean_reflectance,
            self.capture.kept(),
        )
    }

    /// Per channel, the fraction of the power surfaces have shot that reached another
    /// surface rather than leaving the scene (1 before any surface has shot).
    pub fn kept_fraction(&self) -> DVec3 {
        self.capture.kept()
    }

    /// Radiosity for display of an intermediate solution: B + ρ·ambient per leaf.
    pub fn radiosity_with_ambient(&self) -> Vec<DVec3> {
        let ambient = self.ambient();
        self.solution
            .radiosity
            .iter()
            .zip(&self.solution.reflectance)
            .map(|(b, r)| *b + r.as_dvec3() * ambient)
            .collect()
    }

    /// Power bookkeeping after the last step.
    pub fn energy(&self) -> Energy {
        self.energy
    }

    /// Unshot power / emitted power, summed over channels, counting overshoot (negative
    /// unshot) by its magnitude. 1 while nothing has been emitted yet but lights are still to
    /// shoot (a directional light or a sky counts its power only when it reaches the scene).
    pub fn unshot_fraction(&self) -> f64 {
        let emitted = self.energy.emitted.element_sum();
        if emitted <= 0.0 {
            return if self.next_light < self.lights.len() {
                1.0
            } else {
                0.0
            };
        }
        let pending: f64 = self.lights[self.next_light..]
            .iter()
            .filter_map(|l| lights::emitted_power(&l.kind))
            .map(|p| p.element_sum())
            .sum();
        let magnitude: f64 = match &self.layers {
            None => self
                .solution
                .patch_unshot_power
                .iter()
                .map(|p| p.abs().element_sum())
                .sum(),
            Some(layers) => layers.unshot_magnitude(),
        };
        (magnitude + pending) / emitted
    }

    /// Shots so far (lights included).
    pub fn shots(&self) -> u64 {
        self.stats.shots
    }

    /// Visibility rays traced so far.
    pub fn rays(&self) -> u64 {
        self.stats.rays
    }

    /// Time spent in steps so far.
    pub fn elapsed(&self) -> Duration {
        self.stats.elapsed
    }

    /// One shot: the next light that has not shot, or else the patch with the most unshot
    /// power. `None` when nothing is left to shoot.
    pub fn step(&mut self) -> Result<Option<StepReport>> {
        // On a worker of the thread pool, the step's many short parallel loops split there;
        // from another thread, each would be handed to the pool and back.
        rayon::scope(|_| self.step_on_worker())
    }

    fn step_on_worker(&mut self) -> Result<Option<StepReport>> {
        let start = Instant::now();
        // A released shooting state is built again first, so that an error leaves the solve
        // as it was.
        ShootingState::ensure(&mut self.shooting, &self.mesh, self.tiers.full)?;
        let (shot, rays) = if self.next_light < self.lights.len() {
            let light = self.next_light;
            self.next_light += 1;
            (Shot::Light { light }, self.shoot_light(light)?)
        } else if let Some(split) = self.due_refinement()? {
            split
        } else {
            match self.brightest() {
                None => return Ok(None),
                Some(Unit::Patch(p)) => {
                    let (radiosity, rays) = self.shoot_patch(p)?;
                    (
                        Shot::Patch {
                            patch: PatchId(p as u32),
                            radiosity,
                        },
                        rays,
                    )
                }
                Some(Unit::Cluster(c)) => self.shoot_cluster(c)?,
            }
        };
        if !matches!(shot, Shot::Refinement(_)) {
            self.stats.shots += 1;
        }
        self.stats.rays += rays;
        self.stats.elapsed += start.elapsed();
        Ok(Some(StepReport {
            shot,
            shots: self.stats.shots,
            unshot_fraction: self.unshot_fraction(),
            elapsed: self.stats.elapsed,
            rays,
        }))
    }

    /// Changes when [`Solver::run`] stops, for example to resume a solve to a lower fraction.
    pub fn set_stop(&mut self, stop: Stop) -> Result<()> {
        stop.validate()?;
        self.options.stop = stop;
        Ok(())
    }

    /// Steps until a stop criterion holds ([`Stop`]; the budgets count this call's steps). `progress` sees every step's report and may
    /// return `ControlFlow::Break(())` to cancel; the solution stays valid.
    pub fn run(
        &mut self,
        mut progress: impl FnMut(&StepReport) -> ControlFlow<()>,
    ) -> Result<StopReason> {
        let (started, shots_before) = (self.stats.elapsed, self.stats.shots);
        let stop = self.options.stop;
        loop {
            if self.unshot_fraction() < stop.unshot_fraction {
                return Ok(StopReason::Converged);
            }
            if stop
                .max_shots
                .is_some_and(|m| self.stats.shots - shots_before >= m)
            {
                return Ok(StopReason::MaxShots);
            }
            if stop
                .time_limit
                .is_some_and(|t| self.stats.elapsed - started >= t)
            {
                return Ok(StopReason::TimeLimit);
            }
            match self.step()? {
                None => return Ok(StopReason::NothingToShoot),
                Some(report) => {
                    if progress(&report).is_break() {
                        return Ok(StopReason::Cancelled);
                    }
                }
            }
        }
    }

    /// The patch with the most unshot power by the magnitude of its channel sum (negative
    /// where overshooting ran ahead, and then shot back), lowest index on ties; `None` when
    /// all is shot.
    fn brightest_patch(&self) -> Option<usize> {
        let mut best: Option<(usize, f64)> = None;
        for (p, power) in self.solution.patch_unshot_power.iter().enumerate() {
            let w = self.patch_weight(p, power);
            if w > 0.0 && best.is_none_or(|(_, b)| w > b) {
                best = Some((p, w));
            }
        }
        best.map(|(p, _)| p)
    }

    /// How much patch `p` (of unshot power `power`) has to shoot: the magnitude of its
    /// channel sum, or with light groups [`Layers::patch_strength`].
    fn patch_weight(&self, p: usize, power: &DVec3) -> f64 {
        match &self.layers {
            None => power.element_sum().abs(),
            Some(layers) => layers.patch_strength(p),
        }
    }

    /// What shoots next: the patch or weak cluster with the most unshot power (as
    /// [`Solver::brightest_patch`] weighs it; patches first on ties). A cluster whose power is
    /// not weak ([`clusters::WEAK`] of the strongest shot so far) is open: its patches compete
    /// on their own. `None` when all is shot.
    fn brightest(&self) -> Option<Unit> {
        let solution = &self.solution;
        let weak = clusters::WEAK * self.max_shot_power;
        let of_patch = self
            .shooting
            .as_ref()
            .filter(|_| self.options.clusters)
            .map(|s| &s.geometry.clusters.of_patch);
        // Positive and weak: a cluster with overshoot of its members to take back is open.
        let is_weak = |c: usize| {
            let w = solution.cluster_unshot_power[c].element_sum();
            w > 0.0 && w < weak
        };
        let mut best: Option<(Unit, f64)> = None;
        for (p, power) in solution.patch_unshot_power.iter().enumerate() {
            if let Some(c) = of_patch.map(|o| o[p]).filter(|&c| c != clusters::NONE)
                && is_weak(c as usize)
            {
                continue;
            }
            let w = self.patch_weight(p, power);
            if w > 0.0 && best.is_none_or(|(_, b)| w > b) {
                best = Some((Unit::Patch(p), w));
            }
        }
        if of_patch.is_some() {
            for (c, power) in solution.cluster_unshot_power.iter().enumerate() {
                let w = match &self.layers {
                    None => power.element_sum().abs(),
                    Some(layers) => layers.cluster_strength(c),
                };
                if w > 0.0 && is_weak(c) && best.is_none_or(|(_, b)| w > b) {
                    best = Some((Unit::Cluster(c), w));
                }
            }
        }
        best.map(|(unit, _)| unit)
    }
}

impl Solution {
    /// The solution before any shot: B = ΔB = π·Le on every leaf of `mesh`, whose areas are
    /// `areas`.
    fn new(mesh: &Mesh, areas: &[f32]) -> Self {
        let mut solution = Self {
            leaf_ids: Vec::new(),
            reflectance: Vec::new(),
            radiosity: Vec::new(),
            unshot: Vec::new(),
            received: Vec::new(),
            patch_unshot_power: Vec::new(),
            cluster_unshot_power: Vec::new(),
            patch_reflectance: Vec::new(),
            total_area: 0.0,
            mean_reflectance: DVec3::ZERO,
        };
        solution.set_leaves(mesh, areas);
        let emission: Vec<DVec3> = solution
            .leaf_ids
            .iter()
            .map(|&e| mesh.element_emission()[e.index()].as_dvec3() * std::f64::consts::PI)
            .collect();
        solution.radiosity.clone_from(&emission);
        solution.received = vec![DVec3::ZERO; emission.len()];
        solution.unshot = emission;
        solution
    }

    /// Takes the emission of the `buried` leaves (of `areas`) out of their unshot radiosity,
    /// and returns its power: no light leaves a leaf enclosed by back faces. Their radiosity
    /// keeps it, as a path tracer sees the floor under a box glow.
    fn enclose_buried(&mut self, buried: &[bool], areas: &[f32]) -> DVec3 {
        let mut enclosed = DVec3::ZERO;
        for ((u, &buried), &area) in self.unshot.iter_mut().zip(buried).zip(areas) {
            if buried && *u != DVec3::ZERO {
                enclosed += *u * f64::from(area);
                *u = DVec3::ZERO;
            }
        }
        enclosed
    }

    /// Takes `mesh`'s leaves (of `areas`) as the receivers: their ids and reflectance, the
    /// patches' reflectance and the scene's area and mean reflectance. The per-leaf values
    /// are the caller's to set; the patches' unshot power is zero until summed.
    fn set_leaves(&mut self, mesh: &Mesh, areas: &[f32]) {
        self.leaf_ids = mesh.leaves().to_vec();
        self.reflectance = shooting::per_leaf(&self.leaf_ids, mesh.element_reflectance());
        self.patch_reflectance = mesh
            .patch_reflectance()
            .iter()
            .map(|r| r.as_dvec3())
            .collect();
        self.patch_unshot_power = vec![DVec3::ZERO; mesh.n_patches()];
        self.total_area = areas.iter().map(|&a| f64::from(a)).sum();
        let weighted: DVec3 = chunked_sum(&self.reflectance, areas);
        self.mean_reflectance = if self.total_area > 0.0 {
            weighted / self.total_area
        } else {
            DVec3::ZERO
        };
    }

    /// Per patch, the area-weighted sum of its leaves' unshot radiosity, and per cluster the
    /// sum of its patches'; returns the total. After a shot from the patches `shooters`
    /// (ascending), only the patches with a leaf that received (a nonzero factor in
    /// `shooting`) or that shot are summed again, the others holding the same sum of the same
    /// values.
    fn update_patch_power(&mut self, shooting: &ShootingState, shooters: Option<&[u32]>) -> DVec3 {
        let (unshot, factors) = (&self.unshot, &shooting.factors);
        let (areas, rows) = (&shooting.geometry.leaves.areas, &shooting.geometry.rows);
        self.patch_unshot_power
            .par_iter_mut()
            .enumerate()
            .with_min_len(16)
            .for_each(|(p, power)| {
                let leaves = rows.of(p);
                if unchanged(p, leaves, shooters, factors) {
                    return;
                }
                let sum: DVec3 = leaves
                    .iter()
                    .map(|&k| unshot[k as usize] * f64::from(areas[k as usize]))
                    .sum();
                *power = sum;
            });
        let clusters = &shooting.geometry.clusters;
        let patch_power = &self.patch_unshot_power;
        self.cluster_unshot_power
            .resize(clusters.len(), DVec3::ZERO);
        self.cluster_unshot_power
            .par_iter_mut()
            .enumerate()
            .with_min_len(64)
            .for_each(|(c, power)| {
                *power = clusters
                    .members(c)
                    .iter()
                    .map(|&p| patch_power[p as usize])
                    .sum();
            });
        self.patch_unshot_power.iter().copied().sum::<DVec3>()
    }
}

/// Whether patch `p` (of receivers `leaves`) keeps its unshot power after a shot from the
/// patches `shooters` (ascending; `None`: every patch may have changed): it did not shoot and
/// none of its leaves received (a zero factor in `factors`).
fn unchanged(p: usize, leaves: &[u32], shooters: Option<&[u32]>, factors: &[f32]) -> bool {
    shooters.is_some_and(|s| s.binary_search(&(p as u32)).is_err())
        && leaves.iter().all(|&k| factors[k as usize] == 0.0)
}

/// Σ values·areas over fixed chunks, reduced in chunk order: the same bits on any thread count.
fn chunked_sum(values: &[Vec3], areas: &[f32]) -> DVec3 {
    let partials: Vec<DVec3> = values
        .par_chunks(CHUNK)
        .zip(areas.par_chunks(CHUNK))
        .map(|(v, a)| {
            v.iter()
                .zip(a)
                .map(|(v, &a)| v.as_dvec3() * f64::from(a))
                .sum()
        })
        .collect();
    partials.into_iter().sum()
}

/// The ambient radiosity (before each receiver's ρ) that `unshot` power, spread over `area`,
/// becomes when a fraction `kept` of every bounce stays in the scene and surfaces reflect
/// `mean_reflectance` on average: U·k / (A·(1 − ρ̄·k)).
fn ambient_of(unshot: DVec3, area: f64, mean_reflectance: DVec3, kept: DVec3) -> DVec3 {
    if area <= 0.0 {
        return DVec3::ZERO;
    }
    unshot.max(DVec3::ZERO) / area * kept / (DVec3::ONE - mean_reflectance * kept)
}
