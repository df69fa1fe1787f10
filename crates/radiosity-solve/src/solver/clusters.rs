//! Shooter clusters: small touching patches on one flat or convex surface shoot their weak
//! unshot power as one. A real scene's many small polygons (trims, tiles, railings) each make
//! a patch far smaller than the patch size; each would take shots of its own, and a solve takes
//! about as many shots as it has patches with light worth shooting. Clustered, their light
//! leaves in one shot from a proxy shooter that bounds them.
//!
//! A face cluster in the sense of Willmott, Heckbert & Garland (1999, "Face cluster
//! radiosity"), one level deep, shot without links as in Stamminger et al. (1998). Members
//! touch (share a corner), lie in one cell of a grid of half the patch size, face within about
//! 10° of each other and do not see each other (flat or convex), so none of their exchange is
//! lost when the cluster shoots past its own members. The oracle is the shot's strength: a
//! cluster shoots as one only while its unshot power is positive and below [`WEAK`] of the
//! strongest shot so far, where the weakest tier's estimator serves (grouped receivers, one
//! eye); otherwise it is open and its members shoot as patches. On by default
//! ([`crate::SolverOptions::clusters`]); docs/performance.md measures what they save and
//! change.

use std::collections::HashMap;
use std::collections::hash_map::Entry;

use glam::{DVec3, Vec3};
use radiosity_geom::UnionFind;
use radiosity_mesh::{Mesh, PatchId};

use super::burial::Burial;

/// A cluster shoots as one while its power is below this fraction of the strongest shot so far
/// (the weakest tier, [`super::options::Tier::Quarter`]).
pub(super) const WEAK: f64 = 0.01;

/// Patches smaller than this fraction of a full patch (the patch size squared) may join a
/// cluster: a patch of a polygon much smaller than a patch. The lattices of larger polygons
/// make patches of at least about a quarter of the full size, so they never join.
const SMALL: f32 = 1.0 / 8.0;

/// Touching patches join one cluster only if their normals are within about 10°.
const MIN_COS: f32 = 0.985;

/// A cell of the clustering grid and a direction cone.
type CellCone = ([i64; 3], [i8; 3]);

/// "No cluster" in [`Clusters::of_patch`].
pub(super) const NONE: u32 = u32::MAX;

/// The clusters of a mesh's small patches (see the module documentation).
#[derive(Debug, Default)]
pub(super) struct Clusters {
    /// Per patch: its cluster, or [`NONE`].
    pub(super) of_patch: Vec<u32>,
    /// `members[offsets[c]..offsets[c + 1]]` are cluster `c`'s patches, ascending.
    offsets: Vec<u32>,
    members: Vec<u32>,
    /// Per cluster: the proxy shooter, the rectangle that bounds its members (see [`proxy`]),
    /// counter-clockwise seen from its front.
    pub(super) proxies: Vec<[Vec3; 4]>,
}

impl Clusters {
    /// Groups the small patches of `mesh` that touch (share a corner, directly or through
    /// others) where they neither see each other nor differ in normal by more than about 10°,
    /// and lie in one cell of a grid of half the patch size and one of 26 direction cones; a
    /// group of one stays a patch. Touching keeps a cluster on one surface:
    /// patches of one cell on two sides of a wall, or on a stair's steps, stay apart. Patches
    /// partly or wholly buried are left alone (their light leaves from their open part, which
    /// a proxy cannot place). Deterministic: patches are taken in index order.
    pub(super) fn new(mesh: &Mesh, burial: &Burial) -> Self {
        let n_patches = mesh.n_patches();
        let size = mesh.sizes().patch_size;
        let small = SMALL * size * size;
        // Corners are matched on a grid far finer than any patch: welded and coincident
        // corners of neighbouring polygons fall in one cell.
        let quantum = f64::from(size) * 1e-5;
        let mut candidate = vec![false; n_patches];
        let mut by_corner: HashMap<([i64; 3], CellCone), u32> = HashMap::new();
        let mut union = UnionFind::new(n_patches);
        for (p, is_candidate) in candidate.iter_mut().enumerate() {
            let area = mesh.patch_areas()[p];
            if !(area < small && burial.open_centroid[p].is_none() && burial.open_area[p] > 0.0) {
                continue;
            }
            let c = mesh.patch_centres()[p] / (0.5 * size);
            let key: CellCone = (
                [c.x, c.y, c.z].map(|x| x.floor() as i64),
                direction_cone(mesh.patch_normals()[p]),
            );
            *is_candidate = true;
            for v in mesh.patch_corners(PatchId(p as u32)) {
                let q = (v.as_dvec3() / quantum).round();
                let corner = [q.x as i64, q.y as i64, q.z as i64];
                match by_corner.entry((corner, key)) {
                    Entry::Occupied(first) if sees_not(mesh, *first.get(), p as u32, size) => {
                        union.union(*first.get(), p as u32)
                    }
                    Entry::Occupied(_) => {}
                    Entry::Vacant(slot) => {
                        slot.insert(p as u32);
                    }
                }
            }
        }
        // Components in order of their smallest patch; members ascending.
        let mut component_members: HashMap<u32, Vec<u32>> = HashMap::new();
        let mut roots: Vec<u32> = Vec::new();
        for p in (0..n_patches).filter(|&p| candidate[p]) {
            let root = union.find(p as u32);
            let members = component_members.entry(root).or_default();
            if members.is_empty() {
                roots.push(root);
            }
            members.push(p as u32);
        }
        let mut clusters = Self {
            of_patch: vec![NONE; n_patches],
            offsets: vec![0],
            ..Self::default()
        };
        for root in roots {
            let members = &component_members[&root];
            if members.len() < 2 {
                continue;
            }
            let c = clusters.proxies.len() as u32;
            for &p in members {
                clusters.of_patch[p as usize] = c;
            }
            clusters.members.extend_from_slice(members);
            clusters.offsets.push(clusters.members.len() as u32);
            clusters.proxies.push(proxy(mesh, members));
        }
        clusters
    }

    /// Number of clusters.
    pub(super) fn len(&self) -> usize {
        self.proxies.len()
    }

    /// Cluster `c`'s patches, ascending.
    pub(super) fn members(&self, c: usize) -> &[u32] {
        &self.members[self.offsets[c] as usize..self.offsets[c + 1] as usize]
    }
}

/// Whether patches `p` and `q` (touching) cannot see each other: each lies on or behind the
/// other's plane, as on a flat or convex surface. Patches of a concave fold exchange light,
/// which a cluster, shooting past its own members, would lose.
fn sees_not(mesh: &Mesh, p: u32, q: u32, size: f32) -> bool {
    let (cp, cq) = (
        mesh.patch_centres()[p as usize],
        mesh.patch_centres()[q as usize],
    );
    let (np, nq) = (
        mesh.patch_normals()[p as usize],
        mesh.patch_normals()[q as usize],
    );
    let tolerance = 1e-4 * size;
    np.dot(nq) >= MIN_COS && (cq - cp).dot(np) <= tolerance && (cp - cq).dot(nq) <= tolerance
}

/// The cone of 26 (the directions to a cube's faces, edges and corners) that `n` falls in:
/// each component rounded to −1, 0 or 1 at ±sin 22.5°.
fn direction_cone(n: Vec3) -> [i8; 3] {
    let t = 22.5f32.to_radians().sin();
    [n.x, n.y, n.z].map(|x| {
        if x > t {
            1
        } else if x < -t {
            -1
        } else {
            0
        }
    })
}

/// The proxy shooter of `members`: the rectangle that bounds their
/// corners in the plane through their area centroid facing their area-weighted normal, along
/// the principal axes of those corners, raised along the normal in front of every member's
/// corner so that the hemicube at its centre sees none of them. Bounding the members (instead
/// of a square of their area) keeps the proxy off the surfaces they stand on: the proxy of a
/// strip of trim along a floor does not reach below the floor.
fn proxy(mesh: &Mesh, members: &[u32]) -> [Vec3; 4] {
    let (mut area, mut centre, mut normal) = (0.0f64, DVec3::ZERO, DVec3::ZERO);
    for &p in members {
        let a = f64::from(mesh.patch_areas()[p as usize]);
        area += a;
        centre += mesh.patch_centres()[p as usize].as_dvec3() * a;
        normal += mesh.patch_normals()[p as usize].as_dvec3() * a;
    }
    centre /= area;
    let normal = normal.normalize_or(mesh.patch_normals()[members[0] as usize].as_dvec3());
    let t0 = normal.any_orthogonal_vector().normalize();
    let b0 = normal.cross(t0);
    let corners = || {
        members
            .iter()
            .flat_map(|&p| mesh.patch_corners(PatchId(p)))
            .map(|v| v.as_dvec3() - centre)
    };
    // Principal axes of the corners in the plane: the angle that diagonalises their 2 × 2
    // second moments.
    let (mut sxx, mut syy, mut sxy) = (0.0f64, 0.0f64, 0.0f64);
    for d in corners() {
        let (x, y) = (d.dot(t0), d.dot(b0));
        sxx += x * x;
        syy += y * y;
        sxy += x * y;
    }
    let angle = 0.5 * (2.0 * sxy).atan2(sxx - syy);
    let t = t0 * angle.cos() + b0 * angle.sin();
    let b = normal.cross(t);
    let (mut lo, mut hi, mut lift) = (DVec3::splat(f64::MAX), DVec3::splat(f64::MIN), 0.0f64);
    for d in corners() {
        let q = DVec3::new(d.dot(t), d.dot(b), 0.0);
        lo = lo.min(q);
        hi = hi.max(q);
        lift = lift.max(d.dot(normal));
    }
    // A margin of a thousandth of the rectangle's diagonal keeps members at the lift behind
    // the eye.
    let lift = lift + 1e-3 * (hi - lo).length();
    let at = |x: f64, y: f64| (centre + normal * lift + t * x + b * y).as_vec3();
    [
        at(lo.x, lo.y),
        at(hi.x, lo.y),
        at(hi.x, hi.y),
        at(lo.x, hi.y),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_unit_vector_falls_in_a_cone_round_it() {
        for i in 0..500 {
            let (a, z) = (i as f32 * 2.399, (i as f32 / 250.0) - 1.0);
            let r = (1.0 - z * z).max(0.0).sqrt();
            let n = Vec3::new(r * a.cos(), r * a.sin(), z);
            let cone = direction_cone(n);
            assert_ne!(cone, [0, 0, 0], "{n}");
            let axis = Vec3::new(cone[0].into(), cone[1].into(), cone[2].into()).normalize();
            // The widest cone, round a corner direction, spans about 41°.
            assert!(n.dot(axis) > 41f32.to_radians().cos(), "{n} in {cone:?}");
        }
    }
}
