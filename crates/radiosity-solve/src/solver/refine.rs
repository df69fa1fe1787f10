//! Adaptive refinement (Cohen, Greenberg, Immel & Brock 1986; Cohen et al. 1988): split leaf
//! elements whose radiosity differs from a neighbour's by more than a threshold, and gather
//! for the new elements, exactly, from everything shot so far.
//!
//! Exactness: the solver keeps, per patch, the total radiosity it has shot, and the lights
//! shot so far. A child's received irradiance is gathered afresh from those with the analytic
//! point-to-polygon form factor (the most accurate estimator, and one that can evaluate any
//! subset of receivers). The child's unshot radiosity is its parent's plus the difference
//! between the child's and the parent's radiosity, so nothing is lost or double counted; the
//! change in received power moves between absorbed and escaped, so the books stay balanced.

use glam::DVec3;
use radiosity_formfactor::{FormFactors, Method, MethodKind, Receivers, Shooter};
use radiosity_geom::luminance;
use radiosity_mesh::{ElementId, PatchId};

use super::layers;
use super::shooting::ShootingState;
use super::{Shot, Solver};
use crate::error::Result;
use crate::lights::{self, light_on_elements};

/// When and how much to refine.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RefineOptions {
    /// Split a leaf when its relative luminance contrast with a neighbour,
    /// |a − b| / (a + b + a tenth of the scene's mean), exceeds this (in (0, 1)).
    pub threshold: f64,
    /// Refinement passes, run once the emitters have shot (where direct light, and so the
    /// shadow boundaries, are known).
    pub passes: u32,
}

impl Default for RefineOptions {
    fn default() -> Self {
        Self {
            threshold: 0.1,
            passes: 2,
        }
    }
}

/// What one refinement pass did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RefineReport {
    /// Elements split.
    pub split: usize,
    /// New leaf elements (four per split).
    pub new_elements: usize,
    /// Candidates left alone because their children would be below the minimum size.
    pub too_small: usize,
    /// Past shots (patches and lights) the new elements gathered from.
    pub gathered_from: usize,
    /// Visibility rays the gathering traced.
    pub rays: u64,
}

impl Solver {
    /// A refinement pass if one is due: refinement is on, passes remain, and every emitter has
    /// shot (the brightest unshot patch emits nothing).
    pub(super) fn due_refinement(&mut self) -> Result<Option<(Shot, u64)>> {
        let Some(options) = self.options.refine else {
            return Ok(None);
        };
        if self.refine_passes_done >= options.passes {
            return Ok(None);
        }
        let Some(p) = self.brightest_patch() else {
            return Ok(None);
        };
        if self.mesh.patch_emission()[p].max_element() > 0.0 {
            return Ok(None);
        }
        self.refine_passes_done += 1;
        let report = self.refine(options.threshold)?;
        if report.split == 0 {
            self.refine_passes_done = options.passes;
            return Ok(None);
        }
        Ok(Some((Shot::Refinement(report), report.rays)))
    }

    /// Leaves whose relative luminance contrast with a neighbour (a leaf sharing a corner
    /// vertex) exceeds `threshold` (see [`RefineOptions::threshold`]), strongest contrast
    /// first.
    pub fn refinement_candidates(&self, threshold: f64) -> Vec<ElementId> {
        let n = self.solution.leaf_ids.len();
        let emission = self.mesh.element_emission();
        let lum: Vec<f64> = self
            .solution
            .radiosity
            .iter()
            .map(|&b| luminance(b))
            .collect();
        let (mut sum, mut area) = (0.0, 0.0);
        for (k, e) in self.solution.leaf_ids.iter().enumerate() {
            if emission[e.index()].max_element() == 0.0 {
                let a = f64::from(self.mesh.element_areas()[e.index()]);
                sum += lum[k] * a;
                area += a;
            }
        }
        if !(area > 0.0 && sum > 0.0) {
            return Vec::new();
        }
        // Relative contrast, |a − b| / (a + b + floor): shadow boundaries stand out whatever
        // their brightness, smooth falloff does not, and the floor (a tenth of the mean) keeps
        // the darkest corners from splitting over noise.
        let floor = 0.1 * sum / area;
        let limit = threshold;
        // Leaves around each vertex, in compressed rows.
        let n_vertices = self.mesh.n_vertices();
        let mut counts = vec![0u32; n_vertices + 1];
        for &e in &self.solution.leaf_ids {
            for v in self.mesh.element_vertices(e) {
                counts[v.index() + 1] += 1;
            }
        }
        for i in 0..n_vertices {
            counts[i + 1] += counts[i];
        }
        let mut fill = counts.clone();
        let mut around = vec![0u32; counts[n_vertices] as usize];
        for (k, &e) in self.solution.leaf_ids.iter().enumerate() {
            for v in self.mesh.element_vertices(e) {
                around[fill[v.index()] as usize] = k as u32;
                fill[v.index()] += 1;
            }
        }
        let emits = |k: usize| emission[self.solution.leaf_ids[k].index()].max_element() > 0.0;
        let mut found: Vec<(f64, u32)> = (0..n)
            .filter(|&k| !emits(k))
            .filter_map(|k| {
                let e = self.solution.leaf_ids[k];
                let contrast = self
                    .mesh
                    .element_vertices(e)
                    .iter()
                    .flat_map(|v| {
                        &around[counts[v.index()] as usize..counts[v.index() + 1] as usize]
                    })
                    .filter(|&&j| !emits(j as usize))
                    .map(|&j| {
                        let (a, b) = (lum[k], lum[j as usize]);
                        (a - b).abs() / (a + b + floor)
                    })
                    .fold(0.0, f64::max);
                (contrast > limit).then_some((contrast, k as u32))
            })
            .collect();
        // Strongest contrast first, so a caller with an element budget splits where it pays.
        found.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
        found
            .into_iter()
            .map(|(_, k)| self.solution.leaf_ids[k as usize])
            .collect()
    }

    /// One refinement pass: splits the [candidates](Solver::refinement_candidates) and
    /// gathers for the new elements.
    pub fn refine(&mut self, threshold: f64) -> Result<RefineReport> {
        let candidates = self.refinement_candidates(threshold);
        self.refine_elements(&candidates)
    }

    /// Splits these leaves and gathers for their children from every patch and light shot so
    /// far; the solution stays valid and the power books balanced.
    pub fn refine_elements(&mut self, elements: &[ElementId]) -> Result<RefineReport> {
        // The state of every current leaf, by element id (parents keep theirs when split).
        let n_before = self.mesh.n_elements();
        let mut b_of = vec![DVec3::ZERO; n_before];
        let mut u_of = vec![DVec3::ZERO; n_before];
        let mut r_of = vec![DVec3::ZERO; n_before];
        let solution = &self.solution;
        for (k, e) in solution.leaf_ids.iter().enumerate() {
            b_of[e.index()] = solution.radiosity[k];
            u_of[e.index()] = solution.unshot[k];
            r_of[e.index()] = solution.received[k];
        }
        // The layers re-lay their per-leaf values from the old leaf order.
        let old_leaves = match self.layers {
            Some(_) => solution.leaf_ids.clone(),
            None => Vec::new(),
        };
        let refinement = self.mesh.refine(elements)?;
        let mut report = RefineReport {
            split: refinement.split.len(),
            new_elements: refinement.new_elements.len(),
            too_small: refinement.too_small.len(),
            ..RefineReport::default()
        };
        if refinement.split.is_empty() {
            return Ok(report);
        }
        let shooting = ShootingState::rebuild(&mut self.shooting, &self.mesh, self.tiers.full)?;
        let geometry = &shooting.geometry;
        self.solution.set_leaves(&self.mesh, &geometry.leaves.areas);

        // Gather for the children: lights, then every patch's total shot radiosity.
        let children = &refinement.new_elements;
        let mesh = &self.mesh;
        let centres: Vec<_> = children
            .iter()
            .map(|e| mesh.element_centres()[e.index()])
            .collect();
        let normals: Vec<_> = children
            .iter()
            .map(|e| mesh.element_normals()[e.index()])
            .collect();
        let areas: Vec<f32> = children
            .iter()
            .map(|e| mesh.element_areas()[e.index()])
            .collect();
        let mut received = vec![DVec3::ZERO; children.len()];
        let n_groups = self.layers.as_ref().map_or(0, |l| l.n());
        let mut group_received = vec![DVec3::ZERO; children.len() * n_groups];
        let (vis, ray_length) = (&geometry.visibility, geometry.ray_length);
        for (i, light) in self.lights[..self.next_light].iter().enumerate() {
            let (e, rays) = light_on_elements(
                &light.kind,
                mesh,
                vis,
                children,
                ray_length,
                self.options.seed,
            );
            if let Some(layers) = &self.layers {
                let g = layers.light_group[i];
                for (c, e) in e.iter().enumerate() {
                    group_received[c * n_groups + g] += e.as_dvec3();
                }
            }
            for (r, e) in received.iter_mut().zip(e) {
                *r += e.as_dvec3();
            }
            report.gathered_from += 1;
            report.rays += rays;
        }
        let mut method = Method::new(MethodKind::Analytic);
        if let Method::Analytic(p) = &mut method {
            p.seed = self.options.seed;
        }
        let mut gather = FormFactors::new(method)?;
        let receivers = Receivers::at_element_centres(&centres, &normals, &areas);
        let mut factors = vec![0.0f32; children.len()];
        for (patch, shot) in self.shot_totals.iter() {
            let corners = mesh.patch_corners(PatchId(patch));
            let shooter = Shooter::new(patch, corners, false)?;
            let r = gather.shoot(vis, &shooter, &receivers, &mut factors)?;
            for (k, (&f, c)) in factors.iter().zip(children).enumerate() {
                // A patch does not light its own elements.
                if f != 0.0 && mesh.element_patch()[c.index()].0 != patch {
                    received[k] += shot * f64::from(f);
                    if let Some(layers) = &self.layers {
                        let shots = &layers.shot_totals[patch as usize * n_groups..];
                        for g in 0..n_groups {
                            group_received[k * n_groups + g] += shots[g] * f64::from(f);
                        }
                    }
                }
            }
            report.gathered_from += 1;
            report.rays += r.n_rays;
        }

        // Children replace parents: B from the fresh gather, ΔB keeps the parent's unshot plus
        // the difference, and the change in received power moves between absorbed and escaped.
        let solution = &mut self.solution;
        let mut leaf_of = vec![u32::MAX; mesh.n_elements()];
        for (k, e) in solution.leaf_ids.iter().enumerate() {
            leaf_of[e.index()] = k as u32;
        }
        let n = solution.leaf_ids.len();
        solution.radiosity = vec![DVec3::ZERO; n];
        solution.unshot = vec![DVec3::ZERO; n];
        solution.received = vec![DVec3::ZERO; n];
        for (k, e) in solution.leaf_ids.iter().enumerate() {
            if e.index() < n_before {
                solution.radiosity[k] = b_of[e.index()];
                solution.unshot[k] = u_of[e.index()];
                solution.received[k] = r_of[e.index()];
            }
        }
        let mut delta_incident = DVec3::ZERO;
        let mut delta_absorbed = DVec3::ZERO;
        for (c, &child) in children.iter().enumerate() {
            let parent = mesh
                .element_parent(child)
                .expect("a new element has a parent");
            let k = leaf_of[child.index()] as usize;
            let rho = solution.reflectance[k].as_dvec3();
            let emitted = mesh.element_emission()[child.index()].as_dvec3() * std::f64::consts::PI;
            let b = emitted + rho * received[c];
            let p = parent.index();
            solution.radiosity[k] = b;
            solution.unshot[k] = u_of[p] + (b - b_of[p]);
            solution.received[k] = received[c];
            let area = f64::from(geometry.leaves.areas[k]);
            let d = (received[c] - r_of[p]) * area;
            delta_incident += d;
            delta_absorbed += (DVec3::ONE - rho) * d;
        }
        self.energy.absorbed += delta_absorbed;
        self.energy.escaped -= delta_incident;
        self.energy.unshot = solution.update_patch_power(shooting, None)
            + lights::pending_power(&self.lights[self.next_light..]);
        if let Some(layers) = &mut self.layers {
            let areas = &geometry.leaves.areas;
            let new = layers::Refined {
                old_leaves: &old_leaves,
                children,
                received: &group_received,
                reflectance: &solution.reflectance,
                areas,
            };
            layers.refine(mesh, &solution.leaf_ids, &new);
            layers.update_patch_power(shooting, None, &self.lights, self.next_light);
        }
        Ok(report)
    }
}
