//! The progressive-refinement shooting loop (Cohen, Chen, Wallace & Greenberg 1988).

use std::ops::ControlFlow;
use std::time::{Duration, Instant};

use glam::{DVec3, Vec3};
use radiosity_formfactor::{
    FormFactors, GroupLinks, Method, MethodKind, Receivers, Shooter, Visibility,
};
use radiosity_mesh::{ElementId, Mesh, PatchId};
use radiosity_scene::{FormFactorMethod, Light, LightKind, Quality, Scene};
use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::lights;

pub mod refine;

/// Receivers per chunk for the parallel passes: fixed, so sums reduce in the same order on
/// any number of threads.
const CHUNK: usize = 4096;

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

/// `method` with its resolution or sample counts divided by 2^`level` (down to the smallest
/// that still works), and for the hemicube at level 2 the classic reciprocity values: the
/// estimator for weak shots.
fn coarsened(method: Method, level: u32) -> Method {
    let f = 1u32 << level;
    match method {
        Method::Hemicube(mut p) => {
            p.near_field_rays = (p.near_field_rays / f).max(4);
            // The weakest shots (nine in ten of a solve's) draw patches instead of elements
            // (see `Solver::shoot_patch`) and take the classic hemicube's values for far
            // receivers: no exact form factor and no ray for most receivers, and the aliasing
            // averages out over the many shots. A quarter of the resolution shows a patch
            // well enough.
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
    /// directional light, what reaches the scene).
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
    /// The estimator, set per shot to full accuracy or one of two coarser tiers for weak
    /// shots (`tiers`), with one set of buffers.
    form_factors: FormFactors,
    tiers: [Method; 3],
    /// The largest power any patch has shot so far, W (channel sum).
    max_shot_power: f64,
    visibility: Visibility,
    lights: Vec<Light>,
    next_light: usize,
    far: f32,

    // Per receiver (leaf element, in `mesh.leaves()` order).
    leaf_ids: Vec<ElementId>,
    centres: Vec<Vec3>,
    normals: Vec<Vec3>,
    areas: Vec<f32>,
    reflectance: Vec<Vec3>,
    leaf_patch: Vec<u32>,
    radiosity: Vec<DVec3>,
    unshot: Vec<DVec3>,
    /// Irradiance received so far, W·m⁻² (B = π·Le + ρ·received): what refinement needs to
    /// keep the books exact when children replace a parent.
    received: Vec<DVec3>,

    // Per patch.
    /// `patch_leaf_list[patch_leaf_offsets[p]..patch_leaf_offsets[p + 1]]`: receiver indices.
    patch_leaf_offsets: Vec<u32>,
    patch_leaf_list: Vec<u32>,
    /// Area of each patch's leaves that are not buried; their area centroid where the patch
    /// is partly buried.
    patch_open_area: Vec<f64>,
    patch_open_centroid: Vec<Option<Vec3>>,
    /// For a patch partly buried, its buried leaves merged into convex pieces in its plane
    /// (see [`buried_parts`]): the parts no light leaves, whose form factors the hemicube's
    /// exact values must not count.
    patch_buried_parts: Vec<Vec<Vec<Vec3>>>,
    /// Per receiver: enclosed by back faces in every direction (the floor under a box).
    buried: Vec<bool>,
    /// The patches' triangles (the visibility's occluders): their patch and whether another
    /// face lies back to back with them. The weakest hemicube shots draw these.
    occluder_patch: Vec<u32>,
    occluder_back_to_back: Vec<bool>,
    /// `patch_open_area` in f32, the area over which a grouped shot spreads a patch's share.
    patch_open_area_f32: Vec<f32>,
    patch_unshot_power: Vec<DVec3>,
    patch_reflectance: Vec<DVec3>,

    factors: Vec<f32>,
    /// Radiosity shot by each patch so far, summed over its shots, and the lights shot:
    /// enough to gather exactly for elements that refinement creates.
    pub(crate) history: Vec<(u32, DVec3)>,
    refine_passes_done: u32,
    /// Whether [`Solver::release_shooting_buffers`] freed the shooting structures.
    released: bool,
    energy: Energy,
    shots: u64,
    rays: u64,
    elapsed: Duration,
    mean_reflectance: DVec3,
    total_area: f64,
}

impl Solver {
    /// Meshes `scene` with its own settings and prepares a solve with its solver settings.
    pub fn from_scene(scene: &Scene) -> Result<Self> {
        let mesh = Mesh::from_scene(scene)?;
        Self::new(scene, mesh, SolverOptions::from_scene(scene))
    }

    /// Prepares a solve of `mesh` (built from `scene`) with `options`: emission becomes the
    /// initial radiosity and unshot radiosity; the scene's lights shoot first.
    pub fn new(scene: &Scene, mesh: Mesh, options: SolverOptions) -> Result<Self> {
        options.stop.validate()?;
        let tiers = [
            coarsened(options.method, 0),
            coarsened(options.method, 1),
            coarsened(options.method, 2),
        ];
        for tier in &tiers {
            tier.validate()?;
        }
        let form_factors = FormFactors::new(tiers[0])?;
        let mut solver = Self {
            mesh,
            options,
            form_factors,
            tiers,
            max_shot_power: 0.0,
            visibility: Visibility::empty(),
            lights: scene.lights.clone(),
            next_light: 0,
            far: 1.0,
            leaf_ids: Vec::new(),
            centres: Vec::new(),
            normals: Vec::new(),
            areas: Vec::new(),
            reflectance: Vec::new(),
            leaf_patch: Vec::new(),
            radiosity: Vec::new(),
            unshot: Vec::new(),
            received: Vec::new(),
            history: Vec::new(),
            refine_passes_done: 0,
            released: false,
            patch_leaf_offsets: Vec::new(),
            patch_leaf_list: Vec::new(),
            occluder_patch: Vec::new(),
            occluder_back_to_back: Vec::new(),
            patch_open_area_f32: Vec::new(),
            patch_open_area: Vec::new(),
            patch_open_centroid: Vec::new(),
            patch_buried_parts: Vec::new(),
            buried: Vec::new(),
            patch_unshot_power: Vec::new(),
            patch_reflectance: Vec::new(),
            factors: Vec::new(),
            energy: Energy::default(),
            shots: 0,
            rays: 0,
            elapsed: Duration::ZERO,
            mean_reflectance: DVec3::ZERO,
            total_area: 0.0,
        };
        solver.rebuild_receivers()?;
        // Emission: B = ΔB = π·Le on every leaf.
        let emission: Vec<DVec3> = solver
            .leaf_ids
            .iter()
            .map(|&e| solver.mesh.element_emission()[e.index()].as_dvec3() * std::f64::consts::PI)
            .collect();
        solver.radiosity.clone_from(&emission);
        solver.received = vec![DVec3::ZERO; emission.len()];
        solver.unshot = emission;
        solver.update_patch_power(None);
        // Everything is unshot at first: the surfaces' emission and the lights' power (a
        // directional light's power is counted when it reaches the scene).
        solver.energy.emitted = solver.energy.unshot;
        Ok(solver)
    }

    /// Rebuilds the receiver arrays and the visibility structure from the mesh's leaves.
    fn rebuild_receivers(&mut self) -> Result<()> {
        let mesh = &self.mesh;
        self.leaf_ids = mesh.leaves().to_vec();
        let n = self.leaf_ids.len();
        let mut leaf_of = vec![u32::MAX; mesh.n_elements()];
        for (k, e) in self.leaf_ids.iter().enumerate() {
            leaf_of[e.index()] = k as u32;
        }
        self.centres = self
            .leaf_ids
            .iter()
            .map(|e| mesh.element_centres()[e.index()])
            .collect();
        self.normals = self
            .leaf_ids
            .iter()
            .map(|e| mesh.element_normals()[e.index()])
            .collect();
        self.areas = self
            .leaf_ids
            .iter()
            .map(|e| mesh.element_areas()[e.index()])
            .collect();
        self.reflectance = self
            .leaf_ids
            .iter()
            .map(|e| mesh.element_reflectance()[e.index()])
            .collect();
        self.leaf_patch = self
            .leaf_ids
            .iter()
            .map(|e| mesh.element_patch()[e.index()].0)
            .collect();
        // Patches: the receiver indices of each patch's leaves, in compressed rows.
        self.patch_leaf_offsets = Vec::with_capacity(mesh.n_patches() + 1);
        self.patch_leaf_list = Vec::with_capacity(n);
        self.patch_leaf_offsets.push(0);
        for p in 0..mesh.n_patches() {
            let leaves = mesh.patch_elements(PatchId(p as u32));
            self.patch_leaf_list
                .extend(leaves.iter().map(|e| leaf_of[e.index()]));
            self.patch_leaf_offsets
                .push(self.patch_leaf_list.len() as u32);
        }
        self.patch_reflectance = mesh
            .patch_reflectance()
            .iter()
            .map(|r| r.as_dvec3())
            .collect();
        self.patch_unshot_power = vec![DVec3::ZERO; mesh.n_patches()];
        // Visibility: the display triangles, tagged with their leaf's receiver index.
        let display = mesh.display();
        let indices: Vec<[u32; 3]> = display
            .triangles
            .iter()
            .map(|t| t.map(|v| v.index() as u32))
            .collect();
        let tags: Vec<u32> = display
            .triangle_element
            .iter()
            .map(|e| leaf_of[e.index()])
            .collect();
        // Rays meet the patches, the same surfaces as the leaves in far fewer triangles.
        let (mut occluders, mut occluder_back_to_back) = (Vec::new(), Vec::new());
        self.occluder_patch.clear();
        for p in 0..mesh.n_patches() {
            let corners = mesh.patch_corners(PatchId(p as u32));
            let two_sided = self
                .patch_leaf_list
                .get(self.patch_leaf_offsets[p] as usize)
                .is_some_and(|&k| mesh.element_two_sided()[self.leaf_ids[k as usize].index()]);
            for k in 1..corners.len().saturating_sub(1) {
                occluders.push([corners[0], corners[k], corners[k + 1]]);
                occluder_back_to_back.push(two_sided);
                self.occluder_patch.push(p as u32);
            }
        }
        // The old structure goes first (after refinement), and the BVH is built once, over
        // the patches.
        self.visibility = Visibility::empty();
        let back_to_back: Vec<bool> = display
            .triangle_element
            .iter()
            .map(|e| mesh.element_two_sided()[e.index()])
            .collect();
        self.visibility = Visibility::builder(mesh.positions().to_vec(), indices, &tags)
            .back_to_back(&back_to_back)
            .occluders(&occluders, &occluder_back_to_back)
            .build()?;
        self.occluder_back_to_back = occluder_back_to_back;
        self.far = self.visibility.diagonal() * 4.0 + 1.0;
        let (vis, far) = (&self.visibility, self.far);
        self.buried = self
            .centres
            .par_iter()
            .zip(self.normals.par_iter())
            .map(|(&p, &n)| is_buried(vis, p, n, far))
            .collect();
        self.patch_open_area = Vec::with_capacity(mesh.n_patches());
        self.patch_open_centroid = Vec::with_capacity(mesh.n_patches());
        self.patch_buried_parts = Vec::with_capacity(mesh.n_patches());
        for p in 0..mesh.n_patches() {
            let (a, b) = (
                self.patch_leaf_offsets[p] as usize,
                self.patch_leaf_offsets[p + 1] as usize,
            );
            let (mut open, mut total, mut weighted) = (0.0f64, 0.0f64, DVec3::ZERO);
            for &k in &self.patch_leaf_list[a..b] {
                let area = f64::from(self.areas[k as usize]);
                total += area;
                if !self.buried[k as usize] {
                    open += area;
                    weighted += self.centres[k as usize].as_dvec3() * area;
                }
            }
            // The books need the open area exactly (its leaves keep the overshoot); the eye
            // moves only for a patch that is partly buried.
            self.patch_open_area.push(open);
            let partly = open > 1e-6 * total && open < total * (1.0 - 1e-6);
            self.patch_open_centroid
                .push(partly.then(|| (weighted / open).as_vec3()));
            let parts = if partly {
                let buried: Vec<ElementId> = self.patch_leaf_list[a..b]
                    .iter()
                    .filter(|&&k| self.buried[k as usize])
                    .map(|&k| self.leaf_ids[k as usize])
                    .collect();
                buried_parts(mesh, PatchId(p as u32), &buried)
            } else {
                Vec::new()
            };
            self.patch_buried_parts.push(parts);
        }
        self.patch_open_area_f32 = self.patch_open_area.iter().map(|&a| a as f32).collect();
        self.factors = vec![0.0; n];
        self.total_area = self.areas.iter().map(|&a| f64::from(a)).sum();
        let weighted: DVec3 = chunked_sum(&self.reflectance, &self.areas);
        self.mean_reflectance = if self.total_area > 0.0 {
            weighted / self.total_area
        } else {
            DVec3::ZERO
        };
        Ok(())
    }

    /// The receiver indices of patch `p`'s leaves.
    fn patch_receivers(&self, p: usize) -> &[u32] {
        let (a, b) = (self.patch_leaf_offsets[p], self.patch_leaf_offsets[p + 1]);
        &self.patch_leaf_list[a as usize..b as usize]
    }

    /// Per patch, the area-weighted sum of its leaves' unshot radiosity; and the total. After a
    /// shot from patch `shooter`, only the patches with a leaf that received (a nonzero
    /// factor) or that shot are summed again, the others holding the same sum of the same
    /// values (at 100k elements a weak shot reaches a third of the patches).
    fn update_patch_power(&mut self, shooter: Option<usize>) {
        let (unshot, areas, factors) = (&self.unshot, &self.areas, &self.factors);
        let (offsets, list) = (&self.patch_leaf_offsets, &self.patch_leaf_list);
        self.patch_unshot_power
            .par_iter_mut()
            .enumerate()
            .with_min_len(16)
            .for_each(|(p, power)| {
                let leaves = &list[offsets[p] as usize..offsets[p + 1] as usize];
                if shooter.is_some_and(|s| s != p)
                    && leaves.iter().all(|&k| factors[k as usize] == 0.0)
                {
                    return;
                }
                let sum: DVec3 = leaves
                    .iter()
                    .map(|&k| unshot[k as usize] * f64::from(areas[k as usize]))
                    .sum();
                *power = sum;
            });
        // Lights that have not shot yet hold their power unshot too.
        let pending: DVec3 = self.lights[self.next_light..]
            .iter()
            .filter_map(|l| lights::emitted_power(&l.kind))
            .sum();
        self.energy.unshot = self.patch_unshot_power.iter().copied().sum::<DVec3>() + pending;
    }

    /// The mesh being solved.
    pub fn mesh(&self) -> &Mesh {
        &self.mesh
    }

    /// The visibility structure over the current leaves (for shadow rays in display passes);
    /// empty after [`Solver::release_shooting_buffers`] until the next step.
    pub fn visibility(&self) -> &Visibility {
        &self.visibility
    }

    /// Frees what only shooting needs: the visibility structure, the form-factor estimator's
    /// buffers (the hemicube's triangles and faces), the per-shot factors and the receivers'
    /// geometry, about half the solver's memory (at 100k elements some 200 of its 380 bytes
    /// per element). The solution, its bookkeeping and [`Solver::mesh`] stay; the next
    /// [`Solver::step`] rebuilds the rest, to the same bits. For exporting a finished solve
    /// with the least memory; shadow rays from [`Solver::visibility`] need it kept.
    pub fn release_shooting_buffers(&mut self) -> Result<()> {
        self.form_factors = FormFactors::new(self.tiers[0])?;
        self.visibility = Visibility::empty();
        self.factors = Vec::new();
        // The receivers' geometry and the patches' lists, rebuilt from the mesh.
        self.centres = Vec::new();
        self.normals = Vec::new();
        self.areas = Vec::new();
        self.leaf_patch = Vec::new();
        self.patch_leaf_offsets = Vec::new();
        self.patch_leaf_list = Vec::new();
        self.buried = Vec::new();
        self.occluder_patch = Vec::new();
        self.occluder_back_to_back = Vec::new();
        self.patch_open_area = Vec::new();
        self.patch_open_area_f32 = Vec::new();
        self.patch_open_centroid = Vec::new();
        self.patch_buried_parts = Vec::new();
        // (The patches' unshot power stays: `unshot_fraction` reads it.)
        self.released = true;
        Ok(())
    }

    /// The options in use.
    pub fn options(&self) -> &SolverOptions {
        &self.options
    }

    /// Leaf elements, in the order of [`Solver::radiosity`].
    pub fn leaves(&self) -> &[ElementId] {
        &self.leaf_ids
    }

    /// Radiosity B of each leaf, W·m⁻² per channel, in [`Solver::leaves`] order.
    pub fn radiosity(&self) -> &[DVec3] {
        &self.radiosity
    }

    /// Unshot radiosity ΔB of each leaf, W·m⁻² per channel.
    pub fn unshot(&self) -> &[DVec3] {
        &self.unshot
    }

    /// The ambient term of Cohen et al. 1988: the unshot power spread over the scene and
    /// multiplied by the interreflection factor 1 / (1 − ρ̄) of the area-weighted mean
    /// reflectance. Zero once converged, and where overshooting has run ahead of the light
    /// still to come (a negative total unshot power) rather than negative.
    pub fn ambient(&self) -> DVec3 {
        if self.total_area <= 0.0 {
            return DVec3::ZERO;
        }
        let unshot = self.energy.unshot.max(DVec3::ZERO) / self.total_area;
        unshot / (DVec3::ONE - self.mean_reflectance)
    }

    /// Radiosity for display of an intermediate solution: B + ρ·ambient per leaf.
    pub fn radiosity_with_ambient(&self) -> Vec<DVec3> {
        let ambient = self.ambient();
        self.radiosity
            .iter()
            .zip(&self.reflectance)
            .map(|(b, r)| *b + r.as_dvec3() * ambient)
            .collect()
    }

    /// Power bookkeeping after the last step.
    pub fn energy(&self) -> Energy {
        self.energy
    }

    /// Unshot power / emitted power, summed over channels, counting overshoot (negative
    /// unshot) by its magnitude.
    pub fn unshot_fraction(&self) -> f64 {
        let emitted = self.energy.emitted.element_sum();
        if emitted <= 0.0 {
            return 0.0;
        }
        let pending: f64 = self.lights[self.next_light..]
            .iter()
            .filter_map(|l| lights::emitted_power(&l.kind))
            .map(|p| p.element_sum())
            .sum();
        let magnitude: f64 = self
            .patch_unshot_power
            .iter()
            .map(|p| p.abs().element_sum())
            .sum();
        (magnitude + pending) / emitted
    }

    /// Shots so far (lights included).
    pub fn shots(&self) -> u64 {
        self.shots
    }

    /// Visibility rays traced so far.
    pub fn rays(&self) -> u64 {
        self.rays
    }

    /// Time spent in steps so far.
    pub fn elapsed(&self) -> Duration {
        self.elapsed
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
        if self.released {
            // The patches' unshot power is summed afresh from the leaves', as it was.
            self.rebuild_receivers()?;
            self.update_patch_power(None);
            self.released = false;
        }
        let (shot, rays) = if self.next_light < self.lights.len() {
            let light = self.next_light;
            self.next_light += 1;
            (Shot::Light { light }, self.shoot_light(light))
        } else if let Some(split) = self.due_refinement()? {
            split
        } else {
            match self.brightest_patch() {
                None => return Ok(None),
                Some(p) => {
                    let (radiosity, rays) = self.shoot_patch(p)?;
                    (
                        Shot::Patch {
                            patch: PatchId(p as u32),
                            radiosity,
                        },
                        rays,
                    )
                }
            }
        };
        if !matches!(shot, Shot::Refinement(_)) {
            self.shots += 1;
        }
        self.rays += rays;
        self.elapsed += start.elapsed();
        Ok(Some(StepReport {
            shot,
            shots: self.shots,
            unshot_fraction: self.unshot_fraction(),
            elapsed: self.elapsed,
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
        let (started, shots_before) = (self.elapsed, self.shots);
        let stop = self.options.stop;
        loop {
            if self.unshot_fraction() < stop.unshot_fraction {
                return Ok(StopReason::Converged);
            }
            if stop
                .max_shots
                .is_some_and(|m| self.shots - shots_before >= m)
            {
                return Ok(StopReason::MaxShots);
            }
            if stop.time_limit.is_some_and(|t| self.elapsed - started >= t) {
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
        for (p, power) in self.patch_unshot_power.iter().enumerate() {
            let w = power.element_sum().abs();
            if w > 0.0 && best.is_none_or(|(_, b)| w > b) {
                best = Some((p, w));
            }
        }
        best.map(|(p, _)| p)
    }

    fn shoot_patch(&mut self, p: usize) -> Result<(DVec3, u64)> {
        let area = f64::from(self.mesh.patch_areas()[p]);
        // Where a box stands on a patch, the buried part holds no light (its leaves keep no
        // overshoot) and none can leave from it.
        let open = self.patch_open_area[p];
        let overshoot = if self.options.overshoot && self.patch_unshot_power[p].element_sum() > 0.0
        {
            // The light this patch will still receive, by the ambient estimate, reflected:
            // shooting it now saves shooting it later (Feda & Purgathofer 1992).
            (self.patch_reflectance[p] * self.ambient_excluding(p)).max(DVec3::ZERO)
        } else {
            DVec3::ZERO
        };
        let power = self.patch_unshot_power[p] + overshoot * open;
        let corners = self.mesh.patch_corners(PatchId(p as u32));
        // Every mesh face is one-sided: a two-sided polygon is meshed as two faces.
        let mut shooter = Shooter::new(p as u32, corners, false)?;
        // The hemicube multiplies the whole polygon's exact form factor by what it sees from
        // its eye, so the eye must be where light can leave: in the open part. (The point
        // methods sample the whole polygon with visibility.)
        let hemicube = matches!(self.options.method, Method::Hemicube(_));
        if let Some(eye) = self.patch_open_centroid[p]
            && hemicube
        {
            shooter = shooter
                .with_eye(eye)
                .with_dark_parts(&self.patch_buried_parts[p]);
        }
        // A partly buried patch's light leaves from its open part, with that part's
        // radiosity: the hemicube shoots it over the polygon's exact form factors less the
        // buried part's (see below), the point methods over the sample points their rays find
        // open. (Shooting the patch's mean instead, as the point methods did, starved the
        // Cornell box's blocks, lit mostly by the floor's open part beside them: −4.2% with
        // analytic, −6.7% with ray-cast.)
        let shot = if self.patch_open_centroid[p].is_some() {
            power / open
        } else {
            power / area
        };
        // Weak shots carry little of the answer: they use a coarser estimator (a tenth of the
        // strongest shot's power or less: half the resolution or samples; a hundredth: a
        // quarter), which is where most of the shots of a converging solve are.
        let strength = power.element_sum().abs();
        self.max_shot_power = self.max_shot_power.max(strength);
        let tier = if strength >= 0.1 * self.max_shot_power {
            0
        } else if strength >= 0.01 * self.max_shot_power {
            1
        } else {
            2
        };
        if *self.form_factors.method() != self.tiers[tier] {
            self.form_factors.set_method(self.tiers[tier])?;
        }
        // The weak hemicube shots (a hundredth of the strongest or less: in the Cornell box
        // at 10k elements 1,156 shots of 1,285, 18% of the power shot) draw the patches
        // instead of the elements: visibility per patch, and per element only in patches
        // partly hidden; a patch's classic value spread over its elements by the point
        // kernel from the shooter's centre. A shot costs a third of one that draws the
        // elements, and the 10k bake's per-vertex error against Mitsuba is as low (median
        // 0.90% against 0.92%, p90 4.3% against 4.6%). Spreading the classic value evenly
        // instead put the median at 1.1% already with the patches drawn from 3e-3 on.
        let grouped = tier == 2 && hemicube;
        let receivers = if grouped {
            Receivers::at_element_centres_in_groups(
                &self.centres,
                &self.normals,
                &self.areas,
                GroupLinks {
                    element_groups: &self.leaf_patch,
                    member_offsets: &self.patch_leaf_offsets,
                    members: &self.patch_leaf_list,
                    triangles: self.visibility.occluders(),
                    triangle_groups: &self.occluder_patch,
                    back_to_back: &self.occluder_back_to_back,
                    areas: &self.patch_open_area_f32,
                },
            )
        } else {
            Receivers::at_element_centres(&self.centres, &self.normals, &self.areas)
        };
        let report =
            self.form_factors
                .shoot(&self.visibility, &shooter, &receivers, &mut self.factors)?;
        if grouped {
            // A patch's share went to its open leaves (its open area); the buried take none.
            self.factors
                .par_iter_mut()
                .zip(self.buried.par_iter())
                .with_min_len(CHUNK)
                .for_each(|(f, &buried)| {
                    if buried {
                        *f = 0.0;
                    }
                });
        }
        // The shooter's own leaves receive nothing from it (a planar patch does not see itself)
        // and keep only the overshoot they have shot ahead, as negative unshot.
        for i in 0..self.patch_receivers(p).len() {
            let k = self.patch_receivers(p)[i] as usize;
            self.factors[k] = 0.0;
            self.unshot[k] = if self.buried[k] {
                DVec3::ZERO
            } else {
                -overshoot
            };
        }
        let incident = self.receive(|_, f| shot * f64::from(f));
        self.energy.escaped += power - incident;
        self.update_patch_power(Some(p));
        match self.history.iter_mut().find(|(q, _)| *q == p as u32) {
            Some((_, total)) => *total += shot,
            None => self.history.push((p as u32, shot)),
        }
        Ok((shot, report.n_rays))
    }

    /// The ambient estimate without the patch's own unshot power (it is being shot).
    fn ambient_excluding(&self, p: usize) -> DVec3 {
        if self.total_area <= 0.0 {
            return DVec3::ZERO;
        }
        let unshot = (self.energy.unshot - self.patch_unshot_power[p]).max(DVec3::ZERO);
        unshot / self.total_area / (DVec3::ONE - self.mean_reflectance)
    }

    /// Adds irradiance `irradiance(k, factor_k)` (W·m⁻²) to every receiver k: B and ΔB grow
    /// by ρ·E; the absorbed power by (1 − ρ)·E·A. Returns the incident power Σ E·A.
    fn receive(&mut self, irradiance: impl Fn(usize, f32) -> DVec3 + Sync) -> DVec3 {
        let factors = &self.factors;
        let (areas, reflectance) = (&self.areas, &self.reflectance);
        let partials: Vec<(DVec3, DVec3)> = self
            .radiosity
            .par_chunks_mut(CHUNK)
            .zip(self.unshot.par_chunks_mut(CHUNK))
            .zip(self.received.par_chunks_mut(CHUNK))
            .enumerate()
            .map(|(c, ((b, u), r))| {
                let mut incident = DVec3::ZERO;
                let mut absorbed = DVec3::ZERO;
                for i in 0..b.len() {
                    let k = c * CHUNK + i;
                    let f = factors[k];
                    if f == 0.0 {
                        continue;
                    }
                    let mut e = irradiance(k, f);
                    // (Kept in f32, as the mesh has it: an eighth less to read per receiver.)
                    let rho = reflectance[k].as_dvec3();
                    let mut reflected = rho * e;
                    // A negative shot returns overshoot, through form factors estimated
                    // afresh, so it may take back a little more than the overshoot gave:
                    // it never takes a receiver below zero, and what it did not take back
                    // is booked as escaped, like every other form-factor error.
                    if reflected.min_element() < 0.0 {
                        for c in 0..3 {
                            if rho[c] > 0.0 && b[i][c] + reflected[c] < 0.0 {
                                reflected[c] = -b[i][c];
                                e[c] = reflected[c] / rho[c];
                            }
                        }
                    }
                    b[i] += reflected;
                    u[i] += reflected;
                    r[i] += e;
                    let a = f64::from(areas[k]);
                    incident += e * a;
                    absorbed += (e - reflected) * a;
                }
                (incident, absorbed)
            })
            .collect();
        let mut incident = DVec3::ZERO;
        for (i, a) in partials {
            incident += i;
            self.energy.absorbed += a;
        }
        incident
    }

    fn shoot_light(&mut self, index: usize) -> u64 {
        let kind: LightKind = self.lights[index].kind;
        let (irradiance, rays) = light_on_elements(
            &kind,
            &self.mesh,
            &self.visibility,
            &self.leaf_ids,
            self.far,
        );
        // Factors mark who receives; the irradiance itself is read by index.
        for (f, e) in self.factors.iter_mut().zip(&irradiance) {
            *f = if e.max_element() > 0.0 { 1.0 } else { 0.0 };
        }
        let incident = self.receive(|k, _| irradiance[k].as_dvec3());
        match lights::emitted_power(&kind) {
            Some(p) => self.energy.escaped += p - incident,
            // A directional light's power is what reaches the scene.
            None => self.energy.emitted += incident,
        }
        self.update_patch_power(None);
        rays
    }
}

/// The mean irradiance `light` gives each of `elements` (see [`lights::element_irradiance`]),
/// and the shadow rays traced.
pub(crate) fn light_on_elements(
    light: &LightKind,
    mesh: &Mesh,
    vis: &Visibility,
    elements: &[ElementId],
    far: f32,
) -> (Vec<Vec3>, u64) {
    let results: Vec<(Vec3, u64)> = elements
        .par_iter()
        .map(|&e| {
            let mut corners = [Vec3::ZERO; 4];
            let vertices = mesh.element_vertices(e);
            for (c, v) in corners.iter_mut().zip(vertices) {
                *c = mesh.positions()[v.index()];
            }
            lights::element_irradiance(
                light,
                vis,
                &corners[..vertices.len()],
                mesh.element_normals()[e.index()],
                mesh.element_areas()[e.index()],
                far,
            )
        })
        .collect();
    let rays = results.iter().map(|r| r.1).sum();
    (results.into_iter().map(|r| r.0).collect(), rays)
}

/// The buried part of patch `patch` as convex polygons in its plane: exactly its leaves
/// `buried`, merged where two pieces make a convex one (the
/// hull of both no larger than the two), first along each row of leaves, then piece with
/// piece. The dark parts are then what the solver's books call buried, no more: one convex
/// hull over all of them, where two boxes stand on one patch, took in the open part between
/// them (the Cornell box's floor patch under both blocks' corners lit the short block's side
/// facing the tall one 43% short); one hull per set of leaves that touch took in the open
/// corners of the staircase of leaves along a slanted edge (the blocks' points 1.5% low on
/// average and 4.9% at worst, against 1.2% and 4.1%).
fn buried_parts(mesh: &Mesh, patch: PatchId, buried: &[ElementId]) -> Vec<Vec<Vec3>> {
    // Rows of leaves along the patch's first edge.
    let normal = mesh.patch_normals()[patch.index()];
    let corners = mesh.patch_corners(patch);
    let along = (corners[1] - corners[0]).normalize();
    let across = normal.cross(along);
    let mut order: Vec<(f32, f32, ElementId)> = buried
        .iter()
        .map(|&e| {
            let c = mesh.element_centres()[e.index()];
            (c.dot(across), c.dot(along), e)
        })
        .collect();
    order.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    // A piece: its convex polygon and its area. Two merge when the hull of both is a
    // shooter's polygon (few enough vertices) no larger than the two.
    let merged = |a: &(Vec<Vec3>, f32), b: &(Vec<Vec3>, f32)| {
        let both: Vec<Vec3> = a.0.iter().chain(&b.0).copied().collect();
        let hull = convex_hull_in_plane(&both, normal);
        let area = a.1 + b.1;
        let fits = Shooter::new(patch.0, &hull, false)
            .is_ok_and(|hull| hull.area() <= area * (1.0 + 1e-4));
        fits.then_some((hull, area))
    };
    let mut pieces: Vec<(Vec<Vec3>, f32)> = Vec::new();
    for &(_, _, e) in &order {
        let leaf = (
            mesh.element_vertices(e)
                .iter()
                .map(|v| mesh.positions()[v.index()])
                .collect(),
            mesh.element_areas()[e.index()],
        );
        match pieces.last().and_then(|last| merged(last, &leaf)) {
            Some(m) => *pieces.last_mut().unwrap() = m,
            None => pieces.push(leaf),
        }
    }
    // The rows' runs, merged piece with piece while any two make a convex one.
    'merging: loop {
        for i in 0..pieces.len() {
            for j in i + 1..pieces.len() {
                if let Some(m) = merged(&pieces[i], &pieces[j]) {
                    pieces[i] = m;
                    pieces.swap_remove(j);
                    continue 'merging;
                }
            }
        }
        break;
    }
    pieces.into_iter().map(|(polygon, _)| polygon).collect()
}

/// The convex hull of points lying in a plane with unit `normal` (Andrew's monotone chain in
/// the plane's coordinates), in order around it.
fn convex_hull_in_plane(points: &[Vec3], normal: Vec3) -> Vec<Vec3> {
    if points.len() < 3 {
        return Vec::new();
    }
    let (t, b) = normal.any_orthonormal_pair();
    let mut pts: Vec<(f32, f32, Vec3)> = points.iter().map(|&p| (p.dot(t), p.dot(b), p)).collect();
    pts.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    pts.dedup_by(|a, b| a.0 == b.0 && a.1 == b.1);
    let cross = |o: &(f32, f32, Vec3), a: &(f32, f32, Vec3), b: &(f32, f32, Vec3)| {
        (a.0 - o.0) * (b.1 - o.1) - (a.1 - o.1) * (b.0 - o.0)
    };
    let mut hull: Vec<(f32, f32, Vec3)> = Vec::with_capacity(2 * pts.len());
    // The lower chain left to right, then the upper one right to left, each without its last
    // point (the next chain's first).
    let mut chain = |points: &mut dyn Iterator<Item = &(f32, f32, Vec3)>| {
        let start = hull.len();
        for p in points {
            while hull.len() >= start + 2
                && cross(&hull[hull.len() - 2], &hull[hull.len() - 1], p) <= 0.0
            {
                hull.pop();
            }
            hull.push(*p);
        }
        hull.pop();
    };
    chain(&mut pts.iter());
    chain(&mut pts.iter().rev());
    if hull.len() < 3 {
        return Vec::new();
    }
    hull.into_iter().map(|p| p.2).collect()
}

/// Whether a receiver is enclosed: rays along its normal and at 60° around it all meet the
/// back of a surface (the floor under a box standing on it). Light neither reaches nor leaves
/// such a point.
fn is_buried(vis: &Visibility, p: Vec3, n: Vec3, far: f32) -> bool {
    let origin = p + n * vis.epsilon();
    let (t, b) = n.any_orthonormal_pair();
    let (sin, cos) = (60f32.to_radians().sin(), 60f32.to_radians().cos());
    let directions = [
        n,
        n * cos + t * sin,
        n * cos - t * sin,
        n * cos + b * sin,
        n * cos - b * sin,
    ];
    directions
        .iter()
        .all(|&d| match vis.closest_hit(origin, d, far) {
            None => false,
            Some(hit) => {
                let [a, b, c] = vis.occluders()[hit.occluder_idx as usize];
                (b - a).cross(c - a).dot(d) > 0.0
            }
        })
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

#[cfg(test)]
mod tests {
    use super::*;
    use radiosity_formfactor::point_to_polygon;

    #[test]
    fn the_hull_of_a_lattice_block_is_its_outline() {
        // A 3 × 2 block of unit cells in the plane y = 1 (normal +y), corners repeated as the
        // cells share them, plus an inner point: the hull is the 3 × 2 rectangle.
        let mut points = Vec::new();
        for i in 0..3 {
            for j in 0..2 {
                for (di, dj) in [(0, 0), (1, 0), (1, 1), (0, 1)] {
                    points.push(Vec3::new((i + di) as f32, 1.0, (j + dj) as f32));
                }
            }
        }
        points.push(Vec3::new(1.5, 1.0, 0.5));
        let hull = convex_hull_in_plane(&points, Vec3::Y);
        assert_eq!(hull.len(), 4, "{hull:?}");
        for corner in [(0.0, 0.0), (3.0, 0.0), (3.0, 2.0), (0.0, 2.0)] {
            assert!(
                hull.contains(&Vec3::new(corner.0, 1.0, corner.1)),
                "{hull:?}"
            );
        }
        // Its exact form factor from a point above its middle equals the rectangle's.
        let p = Vec3::new(1.5, 2.0, 1.0);
        let rectangle = [
            Vec3::new(0.0, 1.0, 0.0),
            Vec3::new(3.0, 1.0, 0.0),
            Vec3::new(3.0, 1.0, 2.0),
            Vec3::new(0.0, 1.0, 2.0),
        ];
        let (a, b) = (
            point_to_polygon(p, Vec3::NEG_Y, &hull),
            point_to_polygon(p, Vec3::NEG_Y, &rectangle),
        );
        assert!((a - b).abs() < 1e-6, "{a} vs {b}");
        assert!(convex_hull_in_plane(&points[..2], Vec3::Y).is_empty());
    }
}
