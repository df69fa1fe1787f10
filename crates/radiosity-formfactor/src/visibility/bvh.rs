//! The rays' side of visibility: an obvhs compressed wide BVH (CWBVH) over the occluders, in a
//! normalised frame, with closest-hit and occlusion queries.

use std::time::Duration;

use glam::{Vec3, Vec3A};
use obvhs::{
    BvhBuildParams,
    cwbvh::{CwBvh, builder::build_cwbvh_from_tris},
    ray::{Ray, RayHit},
    rt_triangle::RtTriangle,
    triangle::Triangle,
};

use super::triangles::Frame;
use crate::{Error, NO_ELEMENT, Result};

/// The closest surface a ray meets.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// Element id the hit occluder is tagged with: the drawn triangle's when the occluders are
    /// the drawn triangles, else [`crate::NO_ELEMENT`].
    pub element: u32,
    /// Index of the hit occluder in [`crate::Visibility::occluders`].
    pub occluder_idx: u32,
    /// Distance along the (unit) ray direction.
    pub t: f32,
}

/// What rays meet: the occluder triangles in a CWBVH that holds them as `(v − centre) · scale`
/// (obvhs misses rays in scenes of about 1e-6 units, so it always sees a scene of diagonal 1
/// around the origin).
#[derive(Default)]
pub(super) struct RayBvh {
    bvh: Option<CwBvh>,
    /// Occluders in BVH leaf order, so that traversal indexes them directly.
    bvh_triangles: Vec<RtTriangle>,
    /// Index in `occluders` of each BVH-ordered triangle.
    bvh_sources: Vec<u32>,
    pub(super) occluders: Vec<[Vec3; 3]>,
    /// Per occluder: its element (empty: [`crate::NO_ELEMENT`] for all).
    elements: Vec<u32>,
    /// Per occluder: whether another face lies back to back with it (empty: none does).
    back_to_back: Vec<bool>,
    centre: Vec3A,
    scale: f32,
}

impl RayBvh {
    /// The BVH over `occluders` (finite, at most `u32::MAX - 1`) in `frame`'s normalised frame.
    /// `elements` and `back_to_back` are empty or have one entry per occluder.
    pub(super) fn new(
        occluders: Vec<[Vec3; 3]>,
        elements: Vec<u32>,
        back_to_back: Vec<bool>,
        frame: &Frame,
    ) -> Self {
        let mut rays = Self {
            bvh: None,
            bvh_triangles: Vec::new(),
            bvh_sources: Vec::new(),
            occluders,
            elements,
            back_to_back,
            centre: frame.centre,
            scale: frame.scale,
        };
        if rays.occluders.is_empty() {
            return rays;
        }
        let tris = rays.normalized_triangles();
        let bvh = build_cwbvh_from_tris(
            &tris,
            BvhBuildParams::medium_build(),
            &mut Duration::default(),
        );
        rays.bvh_sources.extend_from_slice(&bvh.primitive_indices);
        rays.bvh_triangles.extend(
            bvh.primitive_indices
                .iter()
                .map(|&k| RtTriangle::from(&tris[k as usize])),
        );
        rays.bvh = Some(bvh);
        rays
    }

    /// Number of BVH nodes.
    pub(super) fn n_nodes(&self) -> usize {
        self.bvh.as_ref().map_or(0, |b| b.nodes.len())
    }

    /// Whether occluder `k` has a face back to back with it.
    #[inline]
    fn is_back_to_back(&self, k: usize) -> bool {
        self.back_to_back.get(k).copied().unwrap_or(false)
    }

    /// The occluders as the BVH holds them: centred and scaled to a diagonal of 1.
    fn normalized_triangles(&self) -> Vec<Triangle> {
        let (c, s) = (Vec3::from(self.centre), self.scale);
        self.occluders
            .iter()
            .map(|t| t.map(|v| (v - c) * s))
            .map(|t| Triangle {
                v0: t[0].into(),
                v1: t[1].into(),
                v2: t[2].into(),
            })
            .collect()
    }

    /// See [`crate::Visibility::closest_hit`].
    pub(super) fn closest_hit(&self, origin: Vec3, direction: Vec3, t_max: f32) -> Option<Hit> {
        let bvh = self.bvh.as_ref()?;
        let ray = self.normalized_ray(origin.into(), direction.into(), t_max);
        let mut hit = RayHit::none();
        let intersect = |r: &Ray, k: usize| {
            let tri = &self.bvh_triangles[k];
            // `ng` is the negated counter-clockwise normal: `ng · d < 0` is a back face.
            if tri.ng.dot(r.direction) < 0.0 && self.is_back_to_back(self.bvh_sources[k] as usize) {
                f32::INFINITY
            } else {
                intersect(tri, r)
            }
        };
        if bvh.ray_traverse(ray, &mut hit, intersect) {
            let source = self.bvh_sources[hit.primitive_id as usize];
            Some(Hit {
                element: self
                    .elements
                    .get(source as usize)
                    .copied()
                    .unwrap_or(NO_ELEMENT),
                occluder_idx: source,
                t: hit.t / self.scale,
            })
        } else {
            None
        }
    }

    /// See [`crate::Visibility::is_occluded`].
    #[inline]
    pub(super) fn is_occluded(&self, origin: Vec3A, direction: Vec3A, t_max: f32) -> bool {
        match &self.bvh {
            None => false,
            Some(bvh) => !bvh
                .ray_traverse_miss(self.normalized_ray(origin, direction, t_max), |r, k| {
                    intersect(&self.bvh_triangles[k], r)
                }),
        }
    }

    /// A world-space ray in the BVH's normalized frame.
    #[inline(always)]
    fn normalized_ray(&self, origin: Vec3A, direction: Vec3A, t_max: f32) -> Ray {
        make_ray(
            (origin - self.centre) * self.scale,
            direction,
            t_max * self.scale,
        )
    }

    /// Checks, returning an error rather than asserting, that the BVH holds every occluder once,
    /// in leaf order, as the normalised triangle it was built from, within its bounds.
    pub(super) fn validate(&self) -> Result<()> {
        let bad = |reason| Err(Error::BadLinks { reason });
        let Some(bvh) = &self.bvh else {
            return if self.occluders.is_empty() {
                Ok(())
            } else {
                bad("occluders without a bvh")
            };
        };
        let n = self.occluders.len();
        if self.bvh_sources != bvh.primitive_indices
            || self.bvh_sources.len() != n
            || self.bvh_triangles.len() != n
            || bvh.nodes.is_empty()
        {
            return bad("bvh primitives do not match the occluders");
        }
        let mut seen = vec![false; n];
        for &k in &self.bvh_sources {
            match seen.get_mut(k as usize) {
                Some(s) if !*s => *s = true,
                _ => return bad("bvh primitive index out of range or repeated"),
            }
        }
        let tris = self.normalized_triangles();
        for (tri, &k) in self.bvh_triangles.iter().zip(&self.bvh_sources) {
            let source = &tris[k as usize];
            if *tri != RtTriangle::from(source) {
                return bad("bvh triangle differs from its occluder");
            }
            let slack = 1e-5 * (bvh.total_aabb.max - bvh.total_aabb.min).length();
            let (lo, hi) = (
                bvh.total_aabb.min - Vec3A::splat(slack),
                bvh.total_aabb.max + Vec3A::splat(slack),
            );
            if [source.v0, source.v1, source.v2]
                .iter()
                .any(|&v| v.cmplt(lo).any() || v.cmpgt(hi).any())
            {
                return bad("occluder outside the bvh's bounds");
            }
        }
        if !(self.elements.is_empty() || self.elements.len() == n)
            || !(self.back_to_back.is_empty() || self.back_to_back.len() == n)
        {
            return bad("occluder tags or back-to-back flags do not match the occluders");
        }
        Ok(())
    }

    /// obvhs's own validation, which asserts: for tests only.
    #[cfg(test)]
    pub(super) fn assert_valid(&self) {
        if let Some(bvh) = &self.bvh {
            bvh.validate(&self.normalized_triangles(), false);
        }
    }
}

/// Barycentric slack of [`intersect`]: triangles are this much (relative to their size)
/// larger than they are, so that a ray through a shared edge or vertex meets one of the
/// triangles there instead of slipping between them.
const EDGE_SLACK: f32 = 1e-5;

/// Möller–Trumbore (as obvhs's `RtTriangle::intersect`, in its edge layout) with edges that
/// are inclusive by [`EDGE_SLACK`]: the distance along the ray, or infinity for a miss.
/// obvhs's own test is exclusive at −0.0 and lets rays that pass exactly through the lattice
/// of a mesh's vertices (which sample points on other lattices often do) through.
#[inline(always)]
fn intersect(tri: &RtTriangle, ray: &Ray) -> f32 {
    let c = tri.v0 - ray.origin;
    let r = ray.direction.cross(c);
    let det = tri.ng.dot(ray.direction);
    if det == 0.0 {
        return f32::INFINITY;
    }
    let inv_det = 1.0 / det;
    let u = r.dot(tri.e2) * inv_det;
    let v = r.dot(tri.e1) * inv_det;
    let w = 1.0 - u - v;
    if u >= -EDGE_SLACK && v >= -EDGE_SLACK && w >= -EDGE_SLACK {
        let t = tri.ng.dot(c) * inv_det;
        if t >= ray.tmin && t <= ray.tmax {
            return t;
        }
    }
    f32::INFINITY
}

/// A ray for obvhs, with no direction component near zero (see the comment inside).
#[inline(always)]
fn make_ray(origin: Vec3A, direction: Vec3A, t_max: f32) -> Ray {
    // obvhs 0.4 misses along rays with a zero (or denormal-small) direction component:
    // axis-aligned shadow rays, such as a directional light straight down, went through
    // boxes. Tilting such components to ±1e-6 (an angle of 1e-6 rad) avoids it.
    const MIN_COMPONENT: f32 = 1e-6;
    let nudge = |c: f32| {
        if c.abs() < MIN_COMPONENT {
            MIN_COMPONENT.copysign(c)
        } else {
            c
        }
    };
    let d = Vec3A::new(nudge(direction.x), nudge(direction.y), nudge(direction.z));
    Ray::new(origin, d, 0.0, t_max)
}

#[cfg(test)]
mod tests {
    use super::super::tests::{build, random_ray, unit_square};
    use super::*;
    use glam::vec3;

    #[test]
    fn rays_through_shared_edges_and_vertices_do_not_slip_through() {
        // A 4 × 4 lattice of unit squares, each split on its diagonal; rays from many points
        // through every lattice vertex, edge midpoint and diagonal point, at many angles.
        let mut items = Vec::new();
        for i in 0..4 {
            for j in 0..4 {
                let (x, y) = (i as f32, j as f32);
                let [a, b, c, d] = [
                    vec3(x, y, 0.0),
                    vec3(x + 1.0, y, 0.0),
                    vec3(x + 1.0, y + 1.0, 0.0),
                    vec3(x, y + 1.0, 0.0),
                ];
                items.push(([a, b, c], 0));
                items.push(([a, c, d], 0));
            }
        }
        let v = build(&items);
        let mut missed = 0;
        for i in 1..8 {
            for j in 1..8 {
                let target = vec3(i as f32 * 0.5, j as f32 * 0.5, 0.0);
                for (k, from) in [
                    vec3(0.3, 0.7, 2.0),
                    vec3(-1.0, 2.0, 0.5),
                    vec3(1.0 / 3.0, 2.0 / 3.0, 1.5),
                    target + Vec3::Z,
                ]
                .into_iter()
                .enumerate()
                {
                    let d = (target - from).normalize();
                    let through = from + d * (2.0 * (target - from).length());
                    let length = through.distance(from);
                    if !v.is_occluded(from, d, length) {
                        missed += 1;
                        eprintln!("missed {target} from {from} ({k})");
                    }
                }
            }
        }
        assert_eq!(missed, 0);
    }

    #[test]
    fn closest_hit_finds_the_nearer_square_and_its_element() {
        let mut items = unit_square(1.0, 3).to_vec();
        items.extend(unit_square(2.0, 9));
        let v = build(&items);
        let hit = v
            .closest_hit(vec3(0.3, 0.6, 0.0), Vec3::Z, f32::INFINITY)
            .unwrap();
        assert_eq!(hit.element, 3);
        assert!((hit.t - 1.0).abs() < 1e-5);
        let hit = v
            .closest_hit(vec3(0.3, 0.6, 3.0), -Vec3::Z, f32::INFINITY)
            .unwrap();
        assert_eq!(hit.element, 9);
        assert!(
            v.closest_hit(vec3(2.0, 2.0, 0.0), Vec3::Z, f32::INFINITY)
                .is_none()
        );
    }

    #[test]
    fn brute_force_agrees_with_the_bvh_on_occlusion() {
        // A small grid of squares at several heights, rays in many directions.
        let mut items = Vec::new();
        for k in 0..20 {
            let mut sq = unit_square(0.5 + 0.1 * k as f32, k);
            for (t, _) in &mut sq {
                for p in t.iter_mut() {
                    *p += vec3((k % 5) as f32 * 0.7, (k / 5) as f32 * 0.6, 0.0);
                }
            }
            items.extend(sq);
        }
        let v = build(&items);
        let mut rng = crate::sampling::Rng::new(11);
        for _ in 0..500 {
            let (o, d, t_max) = random_ray(&mut rng, (4.0, 3.0), 0.5, 3.0);
            let brute = items.iter().any(|(t, _)| {
                let tri = RtTriangle::new(t[0].into(), t[1].into(), t[2].into());
                tri.intersect(&Ray::new(o.into(), d.into(), 0.0, t_max)) < t_max
            });
            assert_eq!(v.is_occluded(o, d, t_max), brute);
        }
    }

    #[test]
    fn occlusion_and_hit_distance_do_not_depend_on_the_unit() {
        // A roof over a floor, seen from below at 1e-6 to 1e6 units: obvhs alone misses the
        // roof at 1e-6.
        for scale in [1e-6f32, 1e-3, 1.0, 1e3, 1e6] {
            let t = |x: f32, y: f32, z: f32| vec3(x, y, z) * scale;
            let v = build(&[
                ([t(-0.5, 1.0, 0.5), t(0.5, 1.0, 0.5), t(0.5, 1.0, -0.5)], 0),
                (
                    [t(-0.5, 1.0, 0.5), t(0.5, 1.0, -0.5), t(-0.5, 1.0, -0.5)],
                    0,
                ),
                ([t(-2.0, 0.0, 2.0), t(2.0, 0.0, 2.0), t(2.0, 0.0, -2.0)], 1),
            ]);
            let (o, d) = (t(-0.1, 0.01, 0.1), vec3(0.05, 1.0, 0.02).normalize());
            assert!(v.is_occluded(o, d, 10.0 * scale), "scale {scale}");
            let hit = v.closest_hit(o, d, 10.0 * scale).unwrap();
            assert!(
                (hit.t / scale - 0.99 / d.y).abs() < 1e-4,
                "scale {scale}: {}",
                hit.t / scale
            );
        }
    }

    #[test]
    fn validate_finds_a_bvh_that_does_not_match_its_occluders() {
        let mut items = unit_square(1.0, 3).to_vec();
        items.extend(unit_square(2.0, 9));
        let mut v = build(&items);
        // The occluders swapped behind the BVH's back: its triangles no longer match them.
        v.rays.occluders.swap(0, 3);
        assert!(matches!(v.validate(), Err(Error::BadLinks { .. })));
    }
}
