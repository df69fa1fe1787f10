//! The progressive-refinement shooting loop (Cohen, Chen, Wallace & Greenberg 1988).

use std::ops::ControlFlow;
use std::time::{Duration, Instant};

use glam::{DVec3, Vec3};
use radiosity_formfactor::{FormFactors, GroupLinks, Method, Receivers, Shooter, Visibility};
use radiosity_mesh::{ElementId, Mesh, PatchId};
use radiosity_scene::{Light, LightKind, Scene};
use rayon::prelude::*;

use crate::error::Result;
use crate::lights::{self, light_on_elements};

mod burial;
mod options;
pub mod refine;
mod report;

use burial::{buried_parts, is_buried};
use options::coarsened;
pub use options::{SolverOptions, Stop};
pub use report::{Energy, Shot, StepReport, StopReason};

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
        let form_factors = FormFactors::try_new(tiers[0])?;
        let mut solver = Self {
            mesh,
            options,
            form_factors,
            tiers,
            max_shot_power: 0.0,
            visibility: Visibility::try_new(&[], &[])?,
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
        self.visibility = Visibility::try_new(&[], &[])?;
        self.visibility = Visibility::with_occluders_indexed(
            mesh.positions().to_vec(),
            indices,
            &tags,
            &occluders,
            &occluder_back_to_back,
        )?;
        let back_to_back: Vec<bool> = display
            .triangle_element
            .iter()
            .map(|e| mesh.element_two_sided()[e.index()])
            .collect();
        self.visibility.set_back_to_back(&back_to_back)?;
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
        self.form_factors = FormFactors::try_new(self.tiers[0])?;
        self.visibility = Visibility::try_new(&[], &[])?;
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
        let mut shooter = Shooter::try_new(p as u32, corners, false)?;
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
