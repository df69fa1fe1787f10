//! Near-field shots: a receiver close to the shooting patch is lit by the leaves of the patch
//! it sees best, not by the patch's mean radiosity.
//!
//! A patch shoots the mean of its leaves' unshot radiosity, as if it were uniform over the
//! polygon. Far away that is exact enough: every leaf subtends about its share of the area.
//! Close by it is not, and the error does not shrink with the elements: where a block stands
//! on the floor, the floor patch at its foot is dark at the contact line and bright a patch's
//! width away, and the block face's lowest elements see mostly the dark part. Shooting the
//! mean there lit the shadowed sides of the Cornell box's short block 17–29% too bright at
//! every element count. So, when a patch's leaves differ:
//!
//! - receivers within [`NEAR_FIELD_RADII`] patch radii take the mean of the shooter's open
//!   leaves weighted by their exact unoccluded form factor to each (the point-to-polygon form
//!   factor; the point-to-point kernel for leaves a few widths away);
//! - farther receivers take it to first order in the shooter's size: the mean plus the
//!   radiosity's dipole over the patch along the gradient of the log of the kernel;
//! - the far receivers' share is scaled so that the shot delivers the power the uniform shot
//!   would: the weighting moves light between receivers, and the near receivers' centre-point
//!   weights alone would lose a little of it.
//!
//! The shot's visibility stays the estimator's.

use glam::{DVec3, Vec3};
use radiosity_formfactor::point_to_polygon;
use radiosity_mesh::{ElementId, Mesh, PatchId};
use rayon::prelude::*;

use super::CHUNK;
use super::shooting::{Geometry, LeafGeometry};

/// Receivers whose centres lie within this many of the shooting patch's bounding radii of
/// its centroid (beyond the receiving patch's own radius) take the near-field weighting.
pub(super) const NEAR_FIELD_RADII: f32 = 2.0;

/// Leaves whose shot radiosity differs from the patch mean by less than this fraction of its
/// largest channel count as uniform: a uniform patch needs no weighting.
const UNIFORM: f64 = 1e-3;

/// Where the first-order term exceeds this fraction of the mean, the expansion is not
/// trusted and the receiver takes the exact weighting.
const TRUST: f64 = 0.5;

/// Beyond this many shooter radii a receiver the expansion does not suit takes the mean: it
/// sees the shooter at a grazing angle, which makes its share of the shot small.
const UNTRUSTED_RADII: f32 = 6.0;

/// A shooter leaf farther from the receiver than the square root of this many times its area
/// is weighted by the point-to-point kernel instead of the exact polygon form factor.
const POINT_KERNEL_AREAS: f32 = 9.0;

/// Per patch its bounding radius; for the current shot the shooter's spread and, per
/// receiver near it, its exactly weighted shot radiosity.
#[derive(Debug)]
pub(super) struct NearField {
    /// Per patch: the largest distance of a corner from its centroid.
    radii: Vec<f32>,
    /// Per receiver: its shot radiosity, for receivers in `touched`; stale elsewhere.
    shot: Vec<DVec3>,
    /// Per receiver: whether `shot` holds its value for the current shot.
    set: Vec<bool>,
    /// The receivers set by the current shot.
    touched: Vec<u32>,
    /// The current shooter's leaves, if their radiosity is not uniform.
    spread: Option<Spread>,
    /// The factor on the far receivers' values ([`NearField::settle`]).
    far_scale: DVec3,
    /// With light groups (see [`super::layers`]): their number and, per receiver and group
    /// (receiver-major), each group's share of `shot`, where `shot` is set.
    groups: usize,
    group_shot: Vec<DVec3>,
}

/// One open leaf of the shooter: its polygon and its shot radiosity.
#[derive(Debug)]
struct Source {
    corners: [Vec3; 4],
    n_corners: usize,
    centre: Vec3,
    area: f64,
    shot: DVec3,
    /// Where the groups' shots start in [`Spread::group_shots`].
    first: usize,
}

impl NearField {
    /// Nothing set, for `mesh`'s patches and `n_receivers` leaves.
    pub(super) fn new(mesh: &Mesh, n_receivers: usize) -> Self {
        let radii = (0..mesh.n_patches()).map(|p| radius_of(mesh, p)).collect();
        Self {
            radii,
            shot: vec![DVec3::ZERO; n_receivers],
            set: vec![false; n_receivers],
            touched: Vec::new(),
            spread: None,
            far_scale: DVec3::ONE,
            groups: 0,
            group_shot: Vec::new(),
        }
    }

    /// The radiosity a receiver (centre `c`, normal `n`, not one of the near receivers that
    /// [`NearField::prepare`] weighed exactly) takes from the current shot before the far
    /// receivers' scaling: `uniform` unless the shooter's leaves differ, else the first-order
    /// weighting, or the exact one where that fails close by.
    /// With light groups, `out` takes each group's share, the groups' shots of the uniform
    /// case being `uniform_groups`; both are empty without groups.
    fn unscaled(
        &self,
        c: Vec3,
        n: Vec3,
        uniform: DVec3,
        uniform_groups: &[DVec3],
        out: &mut [DVec3],
    ) -> DVec3 {
        let Some(spread) = &self.spread else {
            out.copy_from_slice(uniform_groups);
            return uniform;
        };
        if let Some(v) = spread.first_order(c, n, out) {
            return v;
        }
        // Where the expansion fails (the shooter's centre behind the receiver's plane, or a
        // steep kernel), weigh exactly if the shooter is close enough for it to matter.
        let far = UNTRUSTED_RADII * spread.radius;
        if c.distance_squared(spread.centroid) < far * far
            && let Some(v) = spread.weighted(c, n, out)
        {
            return v;
        }
        out.copy_from_slice(uniform_groups);
        uniform
    }

    /// The radiosity receiver `k` takes from the current shot, once [`NearField::settle`]
    /// has run: `uniform` where the shooter's leaves agree.
    pub(super) fn shot_for(&self, k: usize, uniform: DVec3) -> DVec3 {
        match (&self.spread, self.set[k]) {
            (None, _) => uniform,
            (Some(_), true) => self.shot[k],
            (Some(_), false) => self.shot[k] * self.far_scale,
        }
    }

    /// Group `g`'s share of [`NearField::shot_for`], `uniform` being the group's shot where
    /// the shooter's leaves agree.
    pub(super) fn group_shot_for(&self, k: usize, g: usize, uniform: DVec3) -> DVec3 {
        let value = || self.group_shot[k * self.groups + g];
        match (&self.spread, self.set[k]) {
            (None, _) => uniform,
            (Some(_), true) => value(),
            (Some(_), false) => value() * self.far_scale,
        }
    }

    /// Fills in every receiving leaf's value (`factors` nonzero) and the factor on the far
    /// receivers' values that makes the shot deliver the power the uniform shot `uniform`
    /// would over the same form factors: the near field moves a patch's light between its
    /// receivers, it does not make or lose any (in a closed scene every leaf of a patch sends
    /// all its light somewhere, whatever its neighbours). Does nothing where the leaves agree.
    /// With light groups, each group's share of every receiving leaf's value is filled in too,
    /// `uniform_groups` being the groups' uniform shots.
    pub(super) fn settle(
        &mut self,
        factors: &[f32],
        leaves: &LeafGeometry,
        uniform: DVec3,
        uniform_groups: &[DVec3],
    ) {
        self.far_scale = DVec3::ONE;
        if self.spread.is_none() {
            return;
        }
        let mut values = std::mem::take(&mut self.shot);
        let this = &*self;
        let groups = uniform_groups.len();
        let parts: Vec<_> = values
            .par_chunks_mut(CHUNK)
            .zip(factors.par_chunks(CHUNK))
            .enumerate()
            .map(|(c, (values, chunk))| {
                let (mut flat, mut near, mut far) = (0.0f64, DVec3::ZERO, DVec3::ZERO);
                let mut shares = vec![DVec3::ZERO; values.len() * groups];
                for (i, (value, &f)) in values.iter_mut().zip(chunk).enumerate() {
                    if f != 0.0 {
                        let k = c * CHUNK + i;
                        let fa = f64::from(f) * f64::from(leaves.areas[k]);
                        flat += fa;
                        let exact = this.set[k];
                        let out = &mut shares[i * groups..(i + 1) * groups];
                        let v = if exact {
                            out.copy_from_slice(&this.group_shot[k * groups..(k + 1) * groups]);
                            *value
                        } else {
                            this.unscaled(
                                leaves.centres[k],
                                leaves.normals[k],
                                uniform,
                                uniform_groups,
                                out,
                            )
                        };
                        *value = v;
                        if exact {
                            near += v * fa;
                        } else {
                            far += v * fa;
                        }
                    }
                }
                ((flat, near, far), shares)
            })
            .collect();
        let mut sums = (0.0, DVec3::ZERO, DVec3::ZERO);
        for (c, ((flat, near, far), shares)) in parts.into_iter().enumerate() {
            sums = (sums.0 + flat, sums.1 + near, sums.2 + far);
            if groups > 0 {
                let start = c * CHUNK * groups;
                self.group_shot[start..start + shares.len()].copy_from_slice(&shares);
            }
        }
        let (flat, near, far) = sums;
        self.shot = values;
        let target = uniform * flat - near;
        for c in 0..3 {
            if far[c] > 0.0 && target[c] > 0.0 {
                self.far_scale[c] = target[c] / far[c];
            }
        }
    }

    /// Forgets the last shot's values.
    pub(super) fn clear(&mut self) {
        for &k in &self.touched {
            self.set[k as usize] = false;
        }
        self.touched.clear();
        self.spread = None;
    }

    /// Prepares the shot of patch `p` from its open leaves' radiosity `shot_of(k)` (receiver
    /// index k): nothing where those leaves are uniform; else the exact weighting of every
    /// receiving leaf (`factors` nonzero) within [`NEAR_FIELD_RADII`] of it.
    pub(super) fn prepare(
        &mut self,
        mesh: &Mesh,
        geometry: &Geometry,
        p: usize,
        shot_of: impl Fn(usize) -> DVec3,
        groups: Option<(&[DVec3], &[DVec3])>,
        factors: &[f32],
    ) {
        self.clear();
        let leaf_ids = mesh.leaves();
        let Some(spread) = Spread::of(mesh, leaf_ids, geometry, p, shot_of, groups) else {
            return;
        };
        self.groups = spread.groups;
        self.group_shot
            .resize(self.shot.len() * self.groups, DVec3::ZERO);
        let centroid = mesh.patch_centres()[p];
        let reach = NEAR_FIELD_RADII * self.radii[p];
        for q in 0..mesh.n_patches() {
            let limit = reach + self.radii[q];
            if q == p || mesh.patch_centres()[q].distance_squared(centroid) > limit * limit {
                continue;
            }
            for &k in geometry.rows.of(q) {
                let centre = geometry.leaves.centres[k as usize];
                if factors[k as usize] != 0.0 && centre.distance_squared(centroid) < reach * reach {
                    self.touched.push(k);
                }
            }
        }
        let leaves = &geometry.leaves;
        let n = self.groups;
        let values: Vec<(Option<DVec3>, Vec<DVec3>)> = self
            .touched
            .par_iter()
            .with_min_len(64)
            .map(|&k| {
                let mut shares = vec![DVec3::ZERO; n];
                let (c, normal) = (leaves.centres[k as usize], leaves.normals[k as usize]);
                (spread.weighted(c, normal, &mut shares), shares)
            })
            .collect();
        for (&k, (v, shares)) in self.touched.iter().zip(values) {
            if let Some(v) = v {
                let k = k as usize;
                self.shot[k] = v;
                self.set[k] = true;
                self.group_shot[k * n..(k + 1) * n].copy_from_slice(&shares);
            }
        }
        self.spread = Some(spread);
    }
}

/// A shooter's open leaves and the moments of their radiosity: its mean, its first moment
/// about the open centroid, and its range.
#[derive(Debug)]
struct Spread {
    sources: Vec<Source>,
    normal: Vec3,
    centroid: Vec3,
    /// The patch's bounding radius.
    radius: f32,
    mean: DVec3,
    /// Per channel: Σ aₑ (Bₑ − B̄) (xₑ − x̄) / A, the radiosity's dipole over the patch.
    dipole: [Vec3; 3],
    lo: DVec3,
    hi: DVec3,
    /// With light groups: their number, and per source and group (source-major) the group's
    /// share of the source's shot, per group its mean and dipole.
    groups: usize,
    group_shots: Vec<DVec3>,
    group_mean: Vec<DVec3>,
    group_dipole: Vec<[Vec3; 3]>,
}

impl Spread {
    /// Patch `p`'s open leaves, or `None` if their radiosity is uniform.
    fn of(
        mesh: &Mesh,
        leaf_ids: &[ElementId],
        geometry: &Geometry,
        p: usize,
        shot_of: impl Fn(usize) -> DVec3,
        groups: Option<(&[DVec3], &[DVec3])>,
    ) -> Option<Self> {
        let sources = sources(mesh, leaf_ids, geometry, p, shot_of);
        let area: f64 = sources.iter().map(|s| s.area).sum();
        if area <= 0.0 {
            return None;
        }
        let mean = sources.iter().map(|s| s.shot * s.area).sum::<DVec3>() / area;
        let centroid = (sources
            .iter()
            .map(|s| s.centre.as_dvec3() * s.area)
            .sum::<DVec3>()
            / area)
            .as_vec3();
        let scale = mean.abs().max_element();
        let (mut lo, mut hi) = (mean, mean);
        let mut dipole = [glam::DVec3::ZERO; 3];
        for s in &sources {
            lo = lo.min(s.shot);
            hi = hi.max(s.shot);
            let offset = (s.centre - centroid).as_dvec3() * s.area / area;
            for (c, d) in dipole.iter_mut().enumerate() {
                *d += offset * (s.shot[c] - mean[c]);
            }
        }
        if scale == 0.0 || (hi - lo).max_element() <= UNIFORM * scale {
            return None;
        }
        let (n, group_shots, group_mean, group_dipole) = match groups {
            None => (0, Vec::new(), Vec::new(), Vec::new()),
            Some((unshot, overshoot)) => {
                let n = overshoot.len();
                let rows = geometry.rows.of(p).iter();
                let open = rows.filter(|&&k| !geometry.burial.buried[k as usize]);
                let shots: Vec<DVec3> = open
                    .flat_map(|&k| (0..n).map(move |g| unshot[k as usize * n + g] + overshoot[g]))
                    .collect();
                let mut means = vec![DVec3::ZERO; n];
                for (s, source) in sources.iter().enumerate() {
                    for g in 0..n {
                        means[g] += shots[s * n + g] * source.area;
                    }
                }
                let means: Vec<DVec3> = means.into_iter().map(|m| m / area).collect();
                let mut dipoles = vec![[glam::DVec3::ZERO; 3]; n];
                for (s, source) in sources.iter().enumerate() {
                    let offset = (source.centre - centroid).as_dvec3() * source.area / area;
                    for g in 0..n {
                        for (c, d) in dipoles[g].iter_mut().enumerate() {
                            *d += offset * (shots[s * n + g][c] - means[g][c]);
                        }
                    }
                }
                let dipoles = dipoles
                    .into_iter()
                    .map(|d| d.map(|d| d.as_vec3()))
                    .collect();
                (n, shots, means, dipoles)
            }
        };
        let mut sources = sources;
        for (s, source) in sources.iter_mut().enumerate() {
            source.first = s * n;
        }
        Some(Self {
            sources,
            normal: mesh.patch_normals()[p],
            centroid,
            radius: radius_of(mesh, p),
            mean,
            dipole: dipole.map(|d| d.as_vec3()),
            lo,
            hi,
            groups: n,
            group_shots,
            group_mean,
            group_dipole,
        })
    }

    /// The receiver's weighted mean to first order in the shooter's size: the mean plus the
    /// dipole along the gradient of the log of the point-to-point kernel over the shooter;
    /// `None` where that term is too large to trust.
    /// With light groups, `out` takes each group's mean plus its own first-order term, scaled
    /// per channel as the clamp scaled the total's.
    fn first_order(&self, c: Vec3, n: Vec3, out: &mut [DVec3]) -> Option<DVec3> {
        let r = self.centroid - c;
        let facing = n.dot(r);
        if facing <= 0.0 {
            return None;
        }
        let g = n / facing - 4.0 * r / r.length_squared();
        let g = g - self.normal * self.normal.dot(g);
        let along = |dipole: &[Vec3; 3]| {
            DVec3::new(
                f64::from(dipole[0].dot(g)),
                f64::from(dipole[1].dot(g)),
                f64::from(dipole[2].dot(g)),
            )
        };
        let correction = along(&self.dipole);
        let scale = self.mean.abs().max_element();
        if correction.abs().max_element() > TRUST * scale {
            return None;
        }
        let value = (self.mean + correction).clamp(self.lo, self.hi);
        if !out.is_empty() {
            let kept = DVec3::select(
                correction.cmpeq(DVec3::ZERO),
                DVec3::ZERO,
                (value - self.mean) / correction,
            );
            for ((o, mean), dipole) in out.iter_mut().zip(&self.group_mean).zip(&self.group_dipole)
            {
                *o = *mean + along(dipole) * kept;
            }
        }
        Some(value)
    }

    /// The sources' radiosity weighted by the exact unoccluded form factor from a receiver at
    /// `c` with normal `n` to each; `None` if it sees none of them.
    /// With light groups, `out` takes each group's share weighted alike.
    fn weighted(&self, c: Vec3, n: Vec3, out: &mut [DVec3]) -> Option<DVec3> {
        let (mut sum, mut total) = (DVec3::ZERO, 0.0f64);
        out.fill(DVec3::ZERO);
        for s in &self.sources {
            let to = s.centre - c;
            let d2 = to.length_squared();
            // Beyond a few leaf widths the point-to-point kernel is as good and much cheaper.
            let f = if d2 > POINT_KERNEL_AREAS * s.area as f32 {
                let cos_j = n.dot(to).max(0.0);
                let cos_i = (-self.normal.dot(to)).max(0.0);
                f64::from(cos_i * cos_j / (d2 * d2)) * s.area
            } else {
                f64::from(point_to_polygon(c, n, &s.corners[..s.n_corners])) * std::f64::consts::PI
            };
            sum += s.shot * f;
            total += f;
            let shares = &self.group_shots[s.first..s.first + self.groups];
            for (o, &share) in out.iter_mut().zip(shares) {
                *o += share * f;
            }
        }
        if total > 0.0 {
            for o in out.iter_mut() {
                *o /= total;
            }
        }
        (total > 0.0).then(|| sum / total)
    }
}

/// Patch `p`'s bounding radius: the largest distance of a corner from its centroid.
fn radius_of(mesh: &Mesh, p: usize) -> f32 {
    let c = mesh.patch_centres()[p];
    mesh.patch_corners(PatchId(p as u32))
        .iter()
        .map(|v| v.distance(c))
        .fold(0.0f32, f32::max)
}

/// Patch `p`'s open leaves with the radiosity each shoots.
fn sources(
    mesh: &Mesh,
    leaf_ids: &[ElementId],
    geometry: &Geometry,
    p: usize,
    shot_of: impl Fn(usize) -> DVec3,
) -> Vec<Source> {
    let positions = mesh.positions();
    geometry
        .rows
        .of(p)
        .iter()
        .filter(|&&k| !geometry.burial.buried[k as usize])
        .map(|&k| {
            let vertices = mesh.element_vertices(leaf_ids[k as usize]);
            let mut corners = [Vec3::ZERO; 4];
            for (c, v) in corners.iter_mut().zip(vertices) {
                *c = positions[v.index()];
            }
            Source {
                corners,
                n_corners: vertices.len().min(4),
                centre: geometry.leaves.centres[k as usize],
                area: f64::from(geometry.leaves.areas[k as usize]),
                shot: shot_of(k as usize),
                first: 0,
            }
        })
        .collect()
}
