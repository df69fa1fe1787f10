//! Light groups kept as layers. Radiosity is linear in the emitters: the solution of a scene
//! is the sum of the solutions for each group of emitters alone. So one solve keeps, beside the
//! total, each group's radiosity and unshot radiosity, and every shot moves each group's share
//! of the shooter's unshot power with the total, over the same form factors and the same
//! near-field weights.
//!
//! The total is computed exactly as without layers (the same bits) and chooses everything a
//! shot decides: the shooting order (by the total's unshot power), the estimator's tier, the
//! near-field branch, the overshoot and the clamp that keeps a receiver from going negative.
//! Each group then takes its share of what the total took: where a choice scales the total
//! (the overshoot, the ambient term, the clamp, the near field's first-order term and far
//! scaling), the groups are scaled alike, so that they always sum to the total. A relit
//! result differs from a fresh solve of the relit scene only by those choices, which a solve of
//! that scene would make from its own total.

use glam::DVec3;
use radiosity_mesh::{ElementId, Mesh};
use radiosity_scene::{Light, MaterialId, Scene};
use rayon::prelude::*;

use super::options::Tier;
use super::report::Energy;
use super::shoot::Pass;
use super::shooting::ShootingState;
use super::{CHUNK, Solution, Solver};
use crate::lights;

impl Solver {
    /// Names of the light groups kept as layers, in layer order ([`Scene::group_names`]);
    /// empty when the scene's emitters form fewer than two groups.
    pub fn group_names(&self) -> &[String] {
        self.layers.as_ref().map_or(&[], |l| &l.names)
    }

    /// Radiosity B of each leaf for group `g` (in [`Solver::leaves`] order), W·m⁻²: the
    /// groups' values sum to [`Solver::radiosity`]. Panics if `g` is not a group.
    pub fn group_radiosity(&self, g: usize) -> Vec<DVec3> {
        self.layers().radiosity_of(g)
    }

    /// Group `g`'s share of [`Solver::ambient`]: the groups' shares sum to it.
    pub fn group_ambient(&self, g: usize) -> DVec3 {
        self.layers()
            .ambient_shares(self.ambient(), &self.solution, self.capture.kept())[g]
    }

    /// [`Solver::group_radiosity`] plus ρ times [`Solver::group_ambient`]: the groups' values
    /// sum to [`Solver::radiosity_with_ambient`].
    pub fn group_radiosity_with_ambient(&self, g: usize) -> Vec<DVec3> {
        let ambient = self.group_ambient(g);
        let mut values = self.group_radiosity(g);
        for (b, r) in values.iter_mut().zip(&self.solution.reflectance) {
            *b += r.as_dvec3() * ambient;
        }
        values
    }

    /// Group `g`'s power books: emitted = absorbed + escaped + unshot for each group, and the
    /// groups' books sum to [`Solver::energy`].
    pub fn group_energy(&self, g: usize) -> Energy {
        self.layers().energy[g]
    }

    /// The layers; panics without any, as the group accessors document.
    fn layers(&self) -> &Layers {
        self.layers
            .as_ref()
            .expect("a group index, and the scene has no light groups")
    }
}

/// Per light group: its share of the solution.
#[derive(Debug)]
pub(super) struct Layers {
    /// The groups' names, in layer order.
    pub(super) names: Vec<String>,
    /// Per scene light: its group.
    pub(super) light_group: Vec<usize>,
    /// Per material: its group (`usize::MAX` where the material is in none of the layers:
    /// it emits nothing).
    material_group: Vec<usize>,
    /// Per leaf and group, leaf-major (`k · n + g`): radiosity B, W·m⁻².
    pub(super) radiosity: Vec<DVec3>,
    /// Per leaf and group: unshot radiosity ΔB, W·m⁻².
    pub(super) unshot: Vec<DVec3>,
    /// Per leaf and group: irradiance received so far, W·m⁻².
    pub(super) received: Vec<DVec3>,
    /// Per patch and group: the area-weighted sum of its leaves' ΔB, W.
    pub(super) patch_unshot_power: Vec<DVec3>,
    /// Per shooter cluster and group: the sum of its patches' unshot power, W.
    pub(super) cluster_unshot_power: Vec<DVec3>,
    /// Per patch and group: the radiosity it has shot so far (refinement's gathers).
    pub(super) shot_totals: Vec<DVec3>,
    /// Per group: the power books.
    pub(super) energy: Vec<Energy>,
    /// Per group: the current shot's power (W) and radiosity (W·m⁻²) and the overshoot
    /// it carries (W·m⁻²).
    pub(super) power: Vec<DVec3>,
    pub(super) shot: Vec<DVec3>,
    pub(super) overshoot: Vec<DVec3>,
    /// Per group: the strongest part of a shot so far (W, channel sum).
    strongest: Vec<f64>,
}

impl Layers {
    /// The layers of `scene`'s groups over `mesh`'s leaves `leaf_ids`, each leaf's emission in
    /// its material's group; `None` when the scene has fewer than two groups.
    pub(super) fn new(scene: &Scene, mesh: &Mesh, leaf_ids: &[ElementId]) -> Option<Self> {
        let names = scene.group_names();
        if names.is_empty() {
            return None;
        }
        let index = |name: &str| names.iter().position(|n| n == name).unwrap_or(usize::MAX);
        let light_group = scene
            .lights
            .iter()
            .map(|l| index(scene.light_group(l)))
            .collect();
        let material_group = (0..scene.materials.len())
            .map(|m| index(scene.material_group(MaterialId(m as u32))))
            .collect();
        let n = names.len();
        let mut layers = Self {
            light_group,
            material_group,
            radiosity: vec![DVec3::ZERO; leaf_ids.len() * n],
            unshot: Vec::new(),
            received: vec![DVec3::ZERO; leaf_ids.len() * n],
            patch_unshot_power: vec![DVec3::ZERO; mesh.n_patches() * n],
            cluster_unshot_power: Vec::new(),
            shot_totals: vec![DVec3::ZERO; mesh.n_patches() * n],
            energy: vec![Energy::default(); n],
            power: vec![DVec3::ZERO; n],
            shot: vec![DVec3::ZERO; n],
            overshoot: vec![DVec3::ZERO; n],
            strongest: vec![0.0; n],
            names,
        };
        for (k, &e) in leaf_ids.iter().enumerate() {
            let emitted = mesh.element_emission()[e.index()].as_dvec3() * std::f64::consts::PI;
            if let Some(g) = layers
                .element_group(mesh, e)
                .filter(|_| emitted != DVec3::ZERO)
            {
                layers.radiosity[k * n + g] = emitted;
            }
        }
        layers.unshot.clone_from(&layers.radiosity);
        Some(layers)
    }

    /// The number of groups.
    pub(super) fn n(&self) -> usize {
        self.names.len()
    }

    /// How strong a shot or an unshot store of the groups' `powers` is: the sum over the
    /// groups of each one's channel sum's magnitude. Overshooting leaves a patch owing one
    /// group what another will pay back, a total near zero that still has to be shot for
    /// each layer to converge; so with groups this, not the total's magnitude, orders the
    /// shots and measures what is left.
    pub(super) fn strength(&self, powers: &[DVec3]) -> f64 {
        powers.iter().map(|p| p.element_sum().abs()).sum()
    }

    /// The form-factor passes of the current shot: per tier, the groups whose part calls for
    /// it against the strongest part of that group so far (this one included), finest first.
    pub(super) fn passes(&mut self) -> Vec<Pass> {
        let tiers: Vec<Option<Tier>> = self
            .power
            .iter()
            .zip(&mut self.strongest)
            .map(|(power, strongest)| {
                let strength = power.element_sum().abs();
                *strongest = strongest.max(strength);
                (*power != DVec3::ZERO).then(|| Tier::of(strength, *strongest))
            })
            .collect();
        let passes: Vec<Pass> = [Tier::Full, Tier::Half, Tier::Quarter]
            .into_iter()
            .filter_map(|tier| {
                let groups: Vec<bool> = tiers.iter().map(|t| *t == Some(tier)).collect();
                groups.contains(&true).then_some(Pass {
                    tier,
                    groups: Some(groups),
                })
            })
            .collect();
        if passes.is_empty() {
            // Nothing in any group: one pass that delivers nothing.
            return vec![Pass {
                tier: Tier::Quarter,
                groups: Some(vec![false; self.n()]),
            }];
        }
        passes
    }

    /// [`Layers::strength`] of patch `p`'s unshot power.
    pub(super) fn patch_strength(&self, p: usize) -> f64 {
        let n = self.n();
        self.strength(&self.patch_unshot_power[p * n..(p + 1) * n])
    }

    /// [`Layers::strength`] of cluster `c`'s unshot power.
    pub(super) fn cluster_strength(&self, c: usize) -> f64 {
        let n = self.n();
        self.strength(&self.cluster_unshot_power[c * n..(c + 1) * n])
    }

    /// The magnitude of the unshot power over patches and groups, each channel's counted by
    /// its magnitude: what [`super::Solver::unshot_fraction`] measures with groups.
    pub(super) fn unshot_magnitude(&self) -> f64 {
        self.patch_unshot_power
            .iter()
            .map(|p| p.abs().element_sum())
            .sum()
    }

    /// The group of element `e`'s emission, if its material emits.
    pub(super) fn element_group(&self, mesh: &Mesh, e: ElementId) -> Option<usize> {
        let patch = mesh.element_patch()[e.index()];
        let material = mesh.patch_material()[patch.index()];
        Some(self.material_group[material.index()]).filter(|&g| g != usize::MAX)
    }

    /// Group `g`'s radiosity per leaf.
    pub(super) fn radiosity_of(&self, g: usize) -> Vec<DVec3> {
        let n = self.n();
        assert!(g < n, "group {g} of {n}");
        self.radiosity.iter().skip(g).step_by(n).copied().collect()
    }

    /// Each group's share of the ambient term `total` of [`super::Solver::ambient`]: the
    /// term each group's own unshot power would give, scaled per channel to sum to `total`.
    pub(super) fn ambient_shares(
        &self,
        total: DVec3,
        solution: &Solution,
        kept: DVec3,
    ) -> Vec<DVec3> {
        let mut shares: Vec<DVec3> = self
            .energy
            .iter()
            .map(|e| {
                super::ambient_of(
                    e.unshot,
                    solution.total_area,
                    solution.mean_reflectance,
                    kept,
                )
            })
            .collect();
        split(total, &mut shares);
        shares
    }

    /// Sets each group's part of the current shot of patch `p`: its overshoot (the total
    /// `overshoot` split as the groups' own ambient estimates without the patch would split
    /// it), its power with that overshoot over the `open` area, and its radiosity over
    /// `divisor`.
    pub(super) fn begin_patch_shot(
        &mut self,
        p: usize,
        overshoot: DVec3,
        open: f64,
        divisor: f64,
        solution: &Solution,
    ) {
        let n = self.n();
        let rho = solution.patch_reflectance[p];
        for g in 0..n {
            let own = super::ambient_of(
                self.energy[g].unshot - self.patch_unshot_power[p * n + g],
                solution.total_area,
                solution.mean_reflectance,
                DVec3::ONE,
            );
            self.overshoot[g] = (rho * own).max(DVec3::ZERO);
        }
        split(overshoot, &mut self.overshoot);
        for g in 0..n {
            self.power[g] = self.patch_unshot_power[p * n + g] + self.overshoot[g] * open;
            self.shot[g] = self.power[g] / divisor;
        }
    }

    /// Sets each group's part of cluster `c`'s shot of radiosity over `area`.
    pub(super) fn begin_cluster_shot(&mut self, c: usize, area: f64) {
        let n = self.n();
        for g in 0..n {
            self.overshoot[g] = DVec3::ZERO;
            self.power[g] = self.cluster_unshot_power[c * n + g];
            self.shot[g] = self.power[g] / area;
        }
    }

    /// Adds each group's radiosity shot by patch `p` (its power over `area`) to its totals.
    pub(super) fn add_shot_totals(&mut self, p: usize, area: Option<f64>) {
        let n = self.n();
        for g in 0..n {
            self.shot_totals[p * n + g] += match area {
                Some(a) => self.patch_unshot_power[p * n + g] / a,
                None => self.shot[g],
            };
        }
    }

    /// A shooter's leaf `k` keeps only each group's overshoot, negated (nothing if buried).
    pub(super) fn exclude(&mut self, k: usize, buried: bool) {
        let n = self.n();
        for g in 0..n {
            self.unshot[k * n + g] = if buried {
                DVec3::ZERO
            } else {
                -self.overshoot[g]
            };
        }
    }

    /// After a shot from the patches `shooters`: each group's patch and cluster sums (as
    /// [`Solution::update_patch_power`] does for the total) and its books' unshot power, with
    /// the lights from `pending` on still to shoot.
    pub(super) fn update_patch_power(
        &mut self,
        shooting: &ShootingState,
        shooters: Option<&[u32]>,
        lights: &[Light],
        pending: usize,
    ) {
        let n = self.n();
        let (unshot, factors) = (&self.unshot, &shooting.factors);
        let (areas, rows) = (&shooting.geometry.leaves.areas, &shooting.geometry.rows);
        self.patch_unshot_power
            .par_chunks_mut(n)
            .enumerate()
            .with_min_len(16)
            .for_each(|(p, power)| {
                let leaves = rows.of(p);
                if super::unchanged(p, leaves, shooters, factors) {
                    return;
                }
                for (g, power) in power.iter_mut().enumerate() {
                    *power = leaves
                        .iter()
                        .map(|&k| unshot[k as usize * n + g] * f64::from(areas[k as usize]))
                        .sum();
                }
            });
        let clusters = &shooting.geometry.clusters;
        let patch_power = &self.patch_unshot_power;
        self.cluster_unshot_power
            .resize(clusters.len() * n, DVec3::ZERO);
        self.cluster_unshot_power
            .par_chunks_mut(n)
            .enumerate()
            .with_min_len(64)
            .for_each(|(c, power)| {
                for (g, power) in power.iter_mut().enumerate() {
                    *power = clusters
                        .members(c)
                        .iter()
                        .map(|&p| patch_power[p as usize * n + g])
                        .sum();
                }
            });
        for g in 0..n {
            self.energy[g].unshot = self.patch_unshot_power[g..]
                .iter()
                .step_by(n)
                .copied()
                .sum::<DVec3>();
        }
        for (i, light) in lights.iter().enumerate().skip(pending) {
            if let Some(p) = lights::emitted_power(&light.kind) {
                self.energy[self.light_group[i]].unshot += p;
            }
        }
    }

    /// Books each group's part of a surface shot whose receivers took `incident` (per group,
    /// W): what they did not take escaped.
    pub(super) fn book_shot(&mut self, incident: &[DVec3]) {
        for (g, &i) in incident.iter().enumerate() {
            self.energy[g].escaped += self.power[g] - i;
        }
    }

    /// Books the shot of light `index` (of group [`Layers::light_group`]), of which receivers
    /// took `incident` (per group; only the light's own group takes any).
    pub(super) fn book_light(&mut self, index: usize, light: &Light, incident: &[DVec3]) {
        let g = self.light_group[index];
        match lights::emitted_power(&light.kind) {
            Some(p) => self.energy[g].escaped += p - incident[g],
            // A directional light's or a sky's power is what reaches the scene.
            None => self.energy[g].emitted += incident[g],
        }
    }

    /// Sets each group's emitted power from the books before any shot: its surfaces' unshot
    /// power and its lights' power, plus `enclosed` ([`Layers::enclose_buried`]), which is
    /// booked as escaped.
    pub(super) fn set_emitted(&mut self, enclosed: &[DVec3]) {
        for (e, &enclosed) in self.energy.iter_mut().zip(enclosed) {
            e.emitted = e.unshot + enclosed;
            e.escaped += enclosed;
        }
    }

    /// As [`super::Solution`]'s: takes each group's emission of the `buried` leaves (of
    /// `areas`) out of its unshot radiosity, and returns the power per group.
    pub(super) fn enclose_buried(&mut self, buried: &[bool], areas: &[f32]) -> Vec<DVec3> {
        let n = self.n();
        let mut enclosed = vec![DVec3::ZERO; n];
        for (k, (&buried, &area)) in buried.iter().zip(areas).enumerate() {
            if buried {
                for (g, enclosed) in enclosed.iter_mut().enumerate() {
                    let u = &mut self.unshot[k * n + g];
                    *enclosed += *u * f64::from(area);
                    *u = DVec3::ZERO;
                }
            }
        }
        enclosed
    }
}

/// What refinement hands the layers: the leaves before the split, the new elements and what
/// the gather gave each per group, and the new leaves' reflectance and areas.
pub(super) struct Refined<'a> {
    pub(super) old_leaves: &'a [ElementId],
    pub(super) children: &'a [ElementId],
    /// Per child and group (child-major): the irradiance gathered.
    pub(super) received: &'a [DVec3],
    pub(super) reflectance: &'a [glam::Vec3],
    pub(super) areas: &'a [f32],
}

impl Layers {
    /// The layers over `mesh`'s new leaves `leaf_ids` after refinement: as
    /// [`super::Solver::refine_elements`] does for the total, per group, children take B from
    /// their own gather and ΔB from their parent plus the difference, and the change in what
    /// they receive moves between each group's absorbed and escaped power.
    pub(super) fn refine(&mut self, mesh: &Mesh, leaf_ids: &[ElementId], new: &Refined<'_>) {
        let n = self.n();
        let mut old_of = vec![u32::MAX; mesh.n_elements()];
        for (k, e) in new.old_leaves.iter().enumerate() {
            old_of[e.index()] = k as u32;
        }
        let mut child_of = vec![u32::MAX; mesh.n_elements()];
        for (c, e) in new.children.iter().enumerate() {
            child_of[e.index()] = c as u32;
        }
        let mut radiosity = vec![DVec3::ZERO; leaf_ids.len() * n];
        let mut unshot = vec![DVec3::ZERO; leaf_ids.len() * n];
        let mut received = vec![DVec3::ZERO; leaf_ids.len() * n];
        for (k, &e) in leaf_ids.iter().enumerate() {
            let new_slot = k * n..(k + 1) * n;
            if let Some(&old) = old_of.get(e.index()).filter(|&&o| o != u32::MAX) {
                let old_slot = old as usize * n..(old as usize + 1) * n;
                radiosity[new_slot.clone()].copy_from_slice(&self.radiosity[old_slot.clone()]);
                unshot[new_slot.clone()].copy_from_slice(&self.unshot[old_slot.clone()]);
                received[new_slot].copy_from_slice(&self.received[old_slot]);
                continue;
            }
            let c = child_of[e.index()] as usize;
            let parent = mesh.element_parent(e).expect("a new element has a parent");
            let p = old_of[parent.index()] as usize;
            let rho = new.reflectance[k].as_dvec3();
            let emitted = mesh.element_emission()[e.index()].as_dvec3() * std::f64::consts::PI;
            let own = self.element_group(mesh, e);
            let area = f64::from(new.areas[k]);
            for g in 0..n {
                let gathered = new.received[c * n + g];
                let emits = if own == Some(g) { emitted } else { DVec3::ZERO };
                let b = emits + rho * gathered;
                radiosity[k * n + g] = b;
                unshot[k * n + g] = self.unshot[p * n + g] + (b - self.radiosity[p * n + g]);
                received[k * n + g] = gathered;
                let d = (gathered - self.received[p * n + g]) * area;
                self.energy[g].absorbed += (DVec3::ONE - rho) * d;
                self.energy[g].escaped -= d;
            }
        }
        self.radiosity = radiosity;
        self.unshot = unshot;
        self.received = received;
    }
}

/// Groups up to this many keep a receiver's parts on the stack.
const MAX_INLINE: usize = 16;

/// Scales `parts` per channel so that they sum to `total`; where they sum to zero, `total` is
/// shared equally.
fn split(total: DVec3, parts: &mut [DVec3]) {
    let sum: DVec3 = parts.iter().copied().sum();
    let n = parts.len() as f64;
    for c in 0..3 {
        for part in parts.iter_mut() {
            part[c] = if sum[c] != 0.0 {
                part[c] * (total[c] / sum[c])
            } else {
                total[c] / n
            };
        }
    }
}

impl Solution {
    /// [`Solution::receive`] for the groups `mask` of `layers`: group g takes
    /// `group_irradiance(k, f, g)` at receiver k, the total their sum, and each group is
    /// scaled per channel as the total's clamp scaled the total. Returns the total's and each
    /// group's incident power.
    pub(super) fn receive_layered(
        &mut self,
        layers: &mut Layers,
        factors: &[f32],
        areas: &[f32],
        absorbed: &mut DVec3,
        mask: &[bool],
        group_irradiance: impl Fn(usize, f32, usize) -> DVec3 + Sync,
    ) -> (DVec3, Vec<DVec3>) {
        let n = layers.n();
        let reflectance = &self.reflectance;
        let partials: Vec<(DVec3, DVec3, Vec<DVec3>)> = self
            .radiosity
            .par_chunks_mut(CHUNK)
            .zip(self.unshot.par_chunks_mut(CHUNK))
            .zip(self.received.par_chunks_mut(CHUNK))
            .zip(layers.radiosity.par_chunks_mut(CHUNK * n))
            .zip(layers.unshot.par_chunks_mut(CHUNK * n))
            .zip(layers.received.par_chunks_mut(CHUNK * n))
            .enumerate()
            .map(|(c, (((((b, u), r), lb), lu), lr))| {
                let mut incident = DVec3::ZERO;
                let mut absorbed = DVec3::ZERO;
                // Per group: incident, then absorbed.
                let mut groups = vec![DVec3::ZERO; 2 * n];
                for i in 0..b.len() {
                    let k = c * CHUNK + i;
                    let f = factors[k];
                    if f == 0.0 {
                        continue;
                    }
                    let mut parts = [DVec3::ZERO; MAX_INLINE];
                    let mut heap = Vec::new();
                    let parts = if n <= MAX_INLINE {
                        &mut parts[..n]
                    } else {
                        heap.resize(n, DVec3::ZERO);
                        &mut heap[..]
                    };
                    let mut asked = DVec3::ZERO;
                    for (g, part) in parts.iter_mut().enumerate() {
                        if mask[g] {
                            *part = group_irradiance(k, f, g);
                            asked += *part;
                        }
                    }
                    let rho = reflectance[k].as_dvec3();
                    let a = f64::from(areas[k]);
                    let taken = super::shoot::take(&mut b[i], &mut u[i], &mut r[i], asked, rho, a);
                    incident += taken.incident;
                    absorbed += taken.absorbed;
                    let e = taken.irradiance;
                    let clamp = DVec3::select(asked.cmpeq(e), DVec3::ONE, e / asked);
                    for (g, &part) in parts.iter().enumerate() {
                        if !mask[g] {
                            continue;
                        }
                        let e = part * clamp;
                        let reflected = rho * e;
                        let j = i * n + g;
                        lb[j] += reflected;
                        lu[j] += reflected;
                        lr[j] += e;
                        groups[g] += e * a;
                        groups[n + g] += (e - reflected) * a;
                    }
                }
                (incident, absorbed, groups)
            })
            .collect();
        let mut incident = DVec3::ZERO;
        let mut group_incident = vec![DVec3::ZERO; n];
        for (i, a, groups) in partials {
            incident += i;
            *absorbed += a;
            for g in 0..n {
                group_incident[g] += groups[g];
                layers.energy[g].absorbed += groups[n + g];
            }
        }
        (incident, group_incident)
    }
}
