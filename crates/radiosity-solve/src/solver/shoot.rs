//! Shooting (Cohen et al. 1988): a patch's unshot radiosity, plus the overshoot (Feda &
//! Purgathofer 1992), or a light's power, to every receiver.

use glam::DVec3;
use radiosity_formfactor::{FormFactors, GroupLinks, Method, Receivers, Shooter};
use radiosity_mesh::{Mesh, PatchId};
use rayon::prelude::*;

use super::burial::Burial;
use super::layers::Layers;
use super::options::Tier;
use super::shooting::{Geometry, ShootingState};
use super::{CHUNK, Shot, Solution, Solver};
use crate::error::Result;
use crate::lights::{self, light_on_elements};

/// Radiosity shot by each patch so far, summed over its shots: with the lights shot, enough
/// to gather exactly for elements that refinement creates.
#[derive(Debug)]
pub(super) struct ShotTotals {
    /// Per patch: the sum, or `None` before its first shot.
    by_patch: Vec<Option<DVec3>>,
    /// The patches in the order of their first shots, the order refinement gathers in.
    order: Vec<u32>,
}

impl ShotTotals {
    /// No shots yet, of `n_patches` patches.
    pub(super) fn new(n_patches: usize) -> Self {
        Self {
            by_patch: vec![None; n_patches],
            order: Vec::new(),
        }
    }

    /// Adds a shot of radiosity `shot` from patch `p`.
    fn add(&mut self, p: usize, shot: DVec3) {
        match &mut self.by_patch[p] {
            Some(total) => *total += shot,
            None => {
                self.by_patch[p] = Some(shot);
                self.order.push(p as u32);
            }
        }
    }

    /// Every patch shot so far with its total, in the order of their first shots.
    pub(super) fn iter(&self) -> impl Iterator<Item = (u32, DVec3)> + '_ {
        self.order
            .iter()
            .filter_map(|&p| self.by_patch[p as usize].map(|total| (p, total)))
    }
}

impl Solver {
    /// Shoots patch `p`'s unshot power (plus the overshoot) to every receiver. Returns the
    /// radiosity shot and the rays traced.
    pub(super) fn shoot_patch(&mut self, p: usize) -> Result<(DVec3, u64)> {
        let overshoot = self.overshoot(p);
        let shooting = ShootingState::ensure(&mut self.shooting, &self.mesh, self.tiers.full)?;
        // Where a box stands on a patch, the buried part holds no light (its leaves keep no
        // overshoot) and none can leave from it.
        let open = shooting.geometry.burial.open_area[p];
        let power = self.solution.patch_unshot_power[p] + overshoot * open;
        // A partly buried patch's light leaves from its open part, with that part's
        // radiosity: the hemicube shoots it over the polygon's exact form factors less the
        // buried part's, the point methods over the sample points their rays find open.
        let divisor = if shooting.geometry.burial.open_centroid[p].is_some() {
            open
        } else {
            f64::from(self.mesh.patch_areas()[p])
        };
        let shot = power / divisor;
        if let Some(layers) = &mut self.layers {
            layers.begin_patch_shot(p, overshoot, open, divisor, &self.solution);
        }
        let hemicube = matches!(self.options.method, Method::Hemicube(_));
        let mut rays = 0;
        let passes = self.passes(power);
        let mut incident = Incident::of(&passes);
        for pass in passes {
            rays += self.estimate(pass.tier, Source::Patch { p, hemicube })?;
            let shooting = ShootingState::ensure(&mut self.shooting, &self.mesh, self.tiers.full)?;
            let geometry = &shooting.geometry;
            let unshot = &self.solution.unshot;
            let groups = self
                .layers
                .as_ref()
                .map(|l| (&l.unshot[..], &l.overshoot[..]));
            shooting.near.prepare(
                &self.mesh,
                geometry,
                p,
                |k| unshot[k] + overshoot,
                groups,
                &shooting.factors,
            );
            exclude_from_factors(geometry, p, &mut shooting.factors);
            self.deliver(shot, pass.groups.as_deref(), &mut incident)?;
        }
        let shooting = ShootingState::ensure(&mut self.shooting, &self.mesh, self.tiers.full)?;
        exclude_shooter(
            &shooting.geometry,
            p,
            overshoot,
            &mut self.solution.unshot,
            self.layers.as_mut(),
        );
        self.finish(power, &incident, &[p as u32])?;
        self.shot_totals.add(p, shot);
        if let Some(layers) = &mut self.layers {
            layers.add_shot_totals(p, None);
        }
        Ok((shot, rays))
    }

    /// Shoots cluster `c`'s unshot power as one, from its proxy with the weak tiers'
    /// estimators: see [`super::clusters`]. Returns the shot and the rays traced.
    pub(super) fn shoot_cluster(&mut self, c: usize) -> Result<(Shot, u64)> {
        // No overshoot: a cluster shoots only positive power, so it never takes light back
        // from receivers its members lit on their own.
        let power = self.solution.cluster_unshot_power[c];
        let shooting = ShootingState::ensure(&mut self.shooting, &self.mesh, self.tiers.full)?;
        // Named after the patches, past the last: its own seeds.
        let id = (self.mesh.n_patches() + c) as u32;
        let area = Shooter::new(id, &shooting.geometry.clusters.proxies[c], false)?.area();
        if let Some(layers) = &mut self.layers {
            layers.begin_cluster_shot(c, f64::from(area));
        }
        let geometry = &shooting.geometry;
        let members = geometry.clusters.members(c).to_vec();
        // What each member would have shot on its own, for refinement's gathers: its power
        // over its own area (the proxy spreads the sum over its larger area).
        let own: Vec<DVec3> = members
            .iter()
            .map(|&p| {
                let p = p as usize;
                self.solution.patch_unshot_power[p] / f64::from(self.mesh.patch_areas()[p])
            })
            .collect();
        // The proxy's radiosity, over its own area, carries the members' power.
        let shot = power / f64::from(area);
        if let Some(layers) = &mut self.layers {
            for &p in &members {
                let area = f64::from(self.mesh.patch_areas()[p as usize]);
                layers.add_shot_totals(p as usize, Some(area));
            }
        }
        let mut rays = 0;
        let passes = self.passes(power);
        let mut incident = Incident::of(&passes);
        for pass in passes {
            rays += self.estimate(pass.tier, Source::Cluster { id, c })?;
            let shooting = ShootingState::ensure(&mut self.shooting, &self.mesh, self.tiers.full)?;
            for &p in &members {
                exclude_from_factors(&shooting.geometry, p as usize, &mut shooting.factors);
            }
            self.deliver(shot, pass.groups.as_deref(), &mut incident)?;
        }
        let shooting = ShootingState::ensure(&mut self.shooting, &self.mesh, self.tiers.full)?;
        for &p in &members {
            exclude_shooter(
                &shooting.geometry,
                p as usize,
                DVec3::ZERO,
                &mut self.solution.unshot,
                self.layers.as_mut(),
            );
        }
        self.finish(power, &incident, &members)?;
        for (&p, &own) in members.iter().zip(&own) {
            self.shot_totals.add(p as usize, own);
        }
        let patches = members.iter().map(|&p| PatchId(p)).collect();
        Ok((
            Shot::Cluster {
                patches,
                radiosity: shot,
            },
            rays,
        ))
    }

    /// The form-factor passes a shot of `power` takes, the strongest so far included: one, at
    /// the tier its strength calls for; with light groups, one per tier the groups' parts call
    /// for against each group's strongest shot ([`Layers::passes`]), so that each group's
    /// light is shot as it would be in a solve of its own.
    fn passes(&mut self, power: DVec3) -> Vec<Pass> {
        let strength = power.element_sum().abs();
        self.max_shot_power = self.max_shot_power.max(strength);
        match &mut self.layers {
            None => vec![Pass {
                tier: Tier::of(strength, self.max_shot_power),
                groups: None,
            }],
            Some(layers) => layers.passes(),
        }
    }

    /// One estimator pass at `tier`: every receiver's form factor to `source` into the
    /// shooting state's factors. Returns the rays traced.
    fn estimate(&mut self, tier: Tier, source: Source) -> Result<u64> {
        let grouped = self.use_tier(tier)?;
        let shooting = ShootingState::ensure(&mut self.shooting, &self.mesh, self.tiers.full)?;
        let geometry = &shooting.geometry;
        let shooter = match source {
            Source::Patch { p, hemicube } => shooter(&self.mesh, &geometry.burial, p, hemicube)?,
            Source::Cluster { id, c } => Shooter::new(id, &geometry.clusters.proxies[c], false)?,
        };
        let (form_factors, factors) = (&mut shooting.form_factors, &mut shooting.factors);
        form_factors_of(form_factors, geometry, &shooter, grouped, factors)
    }

    /// Sets the estimator to `tier`'s; returns whether its receivers go in groups (the
    /// weakest hemicube shots).
    fn use_tier(&mut self, tier: Tier) -> Result<bool> {
        let method = self.tiers.method(tier);
        let shooting = ShootingState::ensure(&mut self.shooting, &self.mesh, self.tiers.full)?;
        if *shooting.form_factors.method() != method {
            shooting.form_factors.set_method(method)?;
        }
        Ok(tier == Tier::Quarter && matches!(method, Method::Hemicube(_)))
    }

    /// Delivers one pass of a shot of radiosity `shot` over the form factors the estimator
    /// left, to the groups `groups` (all without layers), adding what the receivers took to
    /// `incident`.
    fn deliver(
        &mut self,
        shot: DVec3,
        groups: Option<&[bool]>,
        incident: &mut Incident,
    ) -> Result<()> {
        let shooting = ShootingState::ensure(&mut self.shooting, &self.mesh, self.tiers.full)?;
        let leaves = &shooting.geometry.leaves;
        let uniform = self.layers.as_ref().map_or(&[][..], |l| &l.shot[..]);
        shooting
            .near
            .settle(&shooting.factors, leaves, shot, uniform);
        let near = &shooting.near;
        match (&mut self.layers, groups) {
            (Some(layers), Some(mask)) => {
                let shots = layers.shot.clone();
                let (total, groups) = self.solution.receive_layered(
                    layers,
                    &shooting.factors,
                    &leaves.areas,
                    &mut self.energy.absorbed,
                    mask,
                    |k, f, g| near.group_shot_for(k, g, shots[g]) * f64::from(f),
                );
                incident.total += total;
                incident.groups.resize(groups.len(), DVec3::ZERO);
                for (sum, g) in incident.groups.iter_mut().zip(groups) {
                    *sum += g;
                }
            }
            _ => {
                incident.total += self.solution.receive(
                    &shooting.factors,
                    &leaves.areas,
                    &mut self.energy.absorbed,
                    |k, f| near.shot_for(k, shot) * f64::from(f),
                );
            }
        }
        shooting.near.clear();
        Ok(())
    }

    /// Books a shot of `power` from the patches `shooters` (ascending) whose passes' receivers
    /// took `incident`: the energy books and the patches' unshot power (every patch's after
    /// several passes, the factors holding only the last pass's receivers).
    fn finish(&mut self, power: DVec3, incident: &Incident, shooters: &[u32]) -> Result<()> {
        let shooting = ShootingState::ensure(&mut self.shooting, &self.mesh, self.tiers.full)?;
        let shooters = (incident.passes <= 1).then_some(shooters);
        self.capture.add(power, incident.total);
        self.energy.escaped += power - incident.total;
        self.energy.unshot = self.solution.update_patch_power(shooting, shooters)
            + lights::pending_power(&self.lights[self.next_light..]);
        if let Some(layers) = &mut self.layers {
            layers.book_shot(&incident.groups);
            layers.update_patch_power(shooting, shooters, &self.lights, self.next_light);
        }
        Ok(())
    }

    /// The overshoot of patch `p` if on and the patch has light to shoot: the light it will
    /// still receive, by the ambient estimate, reflected, W·m⁻². Shooting it now saves
    /// shooting it later (Feda & Purgathofer 1992).
    fn overshoot(&self, p: usize) -> DVec3 {
        let solution = &self.solution;
        if self.options.overshoot && solution.patch_unshot_power[p].element_sum() > 0.0 {
            (solution.patch_reflectance[p] * self.ambient_excluding(p)).max(DVec3::ZERO)
        } else {
            DVec3::ZERO
        }
    }

    /// The ambient estimate without the patch's own unshot power (it is being shot), as if
    /// the scene kept all of it: overshooting only moves light ahead (what it overdoes comes
    /// back as negative unshot), and the larger estimate converges in fewer shots than the
    /// one [`Solver::ambient`] displays.
    fn ambient_excluding(&self, p: usize) -> DVec3 {
        let solution = &self.solution;
        super::ambient_of(
            self.energy.unshot - solution.patch_unshot_power[p],
            solution.total_area,
            solution.mean_reflectance,
            DVec3::ONE,
        )
    }

    /// Shoots light `index` of the scene to every receiver. Returns the shadow rays traced.
    pub(super) fn shoot_light(&mut self, index: usize) -> Result<u64> {
        let kind = self.lights[index].kind;
        let shooting = ShootingState::ensure(&mut self.shooting, &self.mesh, self.tiers.full)?;
        let geometry = &shooting.geometry;
        let (irradiance, rays) = light_on_elements(
            &kind,
            &self.mesh,
            &geometry.visibility,
            &self.solution.leaf_ids,
            geometry.ray_length,
            self.options.seed,
        );
        // Factors mark who receives; the irradiance itself is read by index.
        for (f, e) in shooting.factors.iter_mut().zip(&irradiance) {
            *f = if e.max_element() > 0.0 { 1.0 } else { 0.0 };
        }
        let light_irradiance = |k: usize, _| irradiance[k].as_dvec3();
        let incident = match &mut self.layers {
            None => self.solution.receive(
                &shooting.factors,
                &geometry.leaves.areas,
                &mut self.energy.absorbed,
                light_irradiance,
            ),
            Some(layers) => {
                let own = layers.light_group[index];
                let mask: Vec<bool> = (0..layers.n()).map(|g| g == own).collect();
                let (incident, groups) = self.solution.receive_layered(
                    layers,
                    &shooting.factors,
                    &geometry.leaves.areas,
                    &mut self.energy.absorbed,
                    &mask,
                    |k, f, _| light_irradiance(k, f),
                );
                layers.book_light(index, &self.lights[index], &groups);
                incident
            }
        };
        match lights::emitted_power(&kind) {
            Some(p) => self.energy.escaped += p - incident,
            // A directional light's or a sky's power is what reaches the scene.
            None => self.energy.emitted += incident,
        }
        self.energy.unshot = self.solution.update_patch_power(shooting, None)
            + lights::pending_power(&self.lights[self.next_light..]);
        if let Some(layers) = &mut self.layers {
            layers.update_patch_power(shooting, None, &self.lights, self.next_light);
        }
        Ok(rays)
    }
}

/// Patch `p` as a shooter. The hemicube multiplies the whole polygon's exact form factor by
/// what it sees from its eye, so on a partly buried patch the eye goes where light can leave,
/// the open part, and the buried parts are dark; the point methods sample the whole polygon
/// with visibility.
fn shooter<'a>(
    mesh: &'a Mesh,
    burial: &'a Burial,
    p: usize,
    hemicube: bool,
) -> Result<Shooter<'a>> {
    // Every mesh face is one-sided: a two-sided polygon is meshed as two faces.
    let shooter = Shooter::new(p as u32, mesh.patch_corners(PatchId(p as u32)), false)?;
    Ok(match burial.open_centroid[p] {
        Some(eye) if hemicube => shooter.with_eye(eye).with_dark_parts(&burial.dark_parts[p]),
        _ => shooter,
    })
}

/// The receivers at the leaves' centres; `grouped`, also in their patches, for the weakest
/// hemicube shots, which draw the patches instead of the elements (visibility per patch, and
/// per element only in patches partly hidden), each visible element taking its exact value.
fn receivers(geometry: &Geometry, grouped: bool) -> Receivers<'_> {
    let leaves = &geometry.leaves;
    if grouped {
        Receivers::at_element_centres_in_groups(
            &leaves.centres,
            &leaves.normals,
            &leaves.areas,
            GroupLinks {
                element_groups: &leaves.patch,
                member_offsets: &geometry.rows.offsets,
                members: &geometry.rows.list,
                triangles: geometry.visibility.occluders(),
                triangle_groups: &geometry.occluders.patch,
                back_to_back: &geometry.occluders.back_to_back,
            },
        )
    } else {
        Receivers::at_element_centres(&leaves.centres, &leaves.normals, &leaves.areas)
    }
}

/// Every receiver's form factor to `shooter` into `factors`, by `form_factors` (in groups if
/// `grouped`); returns the rays traced. In a grouped shot a patch's share goes to its open
/// leaves (its open area): the buried take none.
fn form_factors_of(
    form_factors: &mut FormFactors,
    geometry: &Geometry,
    shooter: &Shooter<'_>,
    grouped: bool,
    factors: &mut [f32],
) -> Result<u64> {
    let receivers = receivers(geometry, grouped);
    let report = form_factors.shoot(&geometry.visibility, shooter, &receivers, factors)?;
    if grouped {
        factors
            .par_iter_mut()
            .zip(geometry.burial.buried.par_iter())
            .with_min_len(CHUNK)
            .for_each(|(f, &buried)| {
                if buried {
                    *f = 0.0;
                }
            });
    }
    Ok(report.n_rays)
}

/// The shooter's own leaves receive nothing from it (a planar patch does not see itself).
fn exclude_from_factors(geometry: &Geometry, p: usize, factors: &mut [f32]) {
    for &k in geometry.rows.of(p) {
        factors[k as usize] = 0.0;
    }
}

/// Once shot, patch `p`'s leaves keep only the `overshoot` they have shot ahead, as negative
/// unshot (none where buried), and so does each group's part.
fn exclude_shooter(
    geometry: &Geometry,
    p: usize,
    overshoot: DVec3,
    unshot: &mut [DVec3],
    mut layers: Option<&mut Layers>,
) {
    for &k in geometry.rows.of(p) {
        let k = k as usize;
        let buried = geometry.burial.buried[k];
        unshot[k] = if buried { DVec3::ZERO } else { -overshoot };
        if let Some(layers) = layers.as_deref_mut() {
            layers.exclude(k, buried);
        }
    }
}

/// What one shot's passes delivered: the power the receivers took, in total and per group.
#[derive(Debug, Default)]
struct Incident {
    total: DVec3,
    groups: Vec<DVec3>,
    /// The shot's form-factor passes.
    passes: usize,
}

impl Incident {
    /// Nothing delivered yet by a shot of `passes`.
    fn of(passes: &[Pass]) -> Self {
        Self {
            passes: passes.len(),
            ..Self::default()
        }
    }
}

/// What a shot's estimator passes shoot from: patch `p` (its eye where the hemicube needs
/// one), or cluster `c`'s proxy under its own seed `id`.
#[derive(Clone, Copy, Debug)]
enum Source {
    Patch { p: usize, hemicube: bool },
    Cluster { id: u32, c: usize },
}

/// One form-factor pass of a shot: its estimator tier and, with light groups, which groups'
/// parts it delivers.
#[derive(Debug)]
pub(super) struct Pass {
    pub(super) tier: Tier,
    pub(super) groups: Option<Vec<bool>>,
}

impl Solution {
    /// Adds irradiance `irradiance(k, factors[k])` (W·m⁻²) to every receiver k with a nonzero
    /// factor: B and ΔB grow by ρ·E, and `absorbed` by (1 − ρ)·E·A with A from `areas`.
    /// Returns the incident power Σ E·A.
    fn receive(
        &mut self,
        factors: &[f32],
        areas: &[f32],
        absorbed: &mut DVec3,
        irradiance: impl Fn(usize, f32) -> DVec3 + Sync,
    ) -> DVec3 {
        let reflectance = &self.reflectance;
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
                    let rho = reflectance[k].as_dvec3();
                    let a = f64::from(areas[k]);
                    let taken = take(&mut b[i], &mut u[i], &mut r[i], irradiance(k, f), rho, a);
                    incident += taken.incident;
                    absorbed += taken.absorbed;
                }
                (incident, absorbed)
            })
            .collect();
        let mut incident = DVec3::ZERO;
        for (i, a) in partials {
            incident += i;
            *absorbed += a;
        }
        incident
    }
}

/// What a receiver took of a shot: the irradiance E (after the clamp of [`taken`]) and its
/// incident and absorbed power over the receiver's area.
pub(super) struct Taken {
    pub(super) irradiance: DVec3,
    pub(super) incident: DVec3,
    pub(super) absorbed: DVec3,
}

/// A receiver of reflectance `rho`, area `a` and radiosity `b`, unshot radiosity `u` and
/// received irradiance `r` takes irradiance `asked` ([`taken`]): B and ΔB grow by ρ·E, the
/// received by E.
pub(super) fn take(
    b: &mut DVec3,
    u: &mut DVec3,
    r: &mut DVec3,
    asked: DVec3,
    rho: DVec3,
    a: f64,
) -> Taken {
    let (e, reflected) = taken(asked, rho, *b);
    *b += reflected;
    *u += reflected;
    *r += e;
    Taken {
        irradiance: e,
        incident: e * a,
        absorbed: (e - reflected) * a,
    }
}

/// What a receiver of reflectance `rho` and radiosity `b` takes of irradiance `e`: the
/// irradiance and the radiosity it reflects. A negative shot returns overshoot, through form
/// factors estimated afresh, so it may take back a little more than the overshoot gave: it
/// never takes a receiver below zero, and what it did not take back is booked as escaped, like
/// every other form-factor error.
pub(super) fn taken(mut e: DVec3, rho: DVec3, b: DVec3) -> (DVec3, DVec3) {
    let mut reflected = rho * e;
    if reflected.min_element() < 0.0 {
        for c in 0..3 {
            if rho[c] > 0.0 && b[c] + reflected[c] < 0.0 {
                reflected[c] = -b[c];
                e[c] = reflected[c] / rho[c];
            }
        }
    }
    (e, reflected)
}
