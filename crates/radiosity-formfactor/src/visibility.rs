//! Visibility between points: an obvhs compressed wide BVH (CWBVH) over element triangles, with
//! closest-hit and occlusion queries and the ray offsets that keep surfaces from shadowing
//! themselves.

use std::time::Duration;

use glam::{Vec3, Vec3A};
use obvhs::{
    BvhBuildParams,
    cwbvh::{CwBvh, builder::build_cwbvh_from_tris},
    ray::{Ray, RayHit},
    rt_triangle::RtTriangle,
    triangle::Triangle,
};

use crate::{Error, Result};

/// The element id that marks an occluder triangle which belongs to no receiving element.
pub const NO_ELEMENT: u32 = u32::MAX;

/// Default ray-offset scale: offsets are this fraction of the scene's bounding-box diagonal.
pub const DEFAULT_RELATIVE_EPSILON: f32 = 1e-5;

/// The closest surface a ray meets.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// Element id the hit triangle is tagged with ([`crate::NO_ELEMENT`] for pure occluders,
    /// and when rays meet [`Visibility::set_occluders`]' occluders).
    pub element: u32,
    /// Index of the hit triangle in [`Visibility::occluders`].
    pub triangle_idx: u32,
    /// Distance along the (unit) ray direction.
    pub t: f32,
}

/// The scene's occluders: triangles tagged with the element they belong to, in a CWBVH.
///
/// Build it once per mesh with [`Visibility::try_new`] and call [`Visibility::rebuild`] after
/// refinement (it reuses its buffers). Triangles should be wound counter-clockwise about their
/// element's front normal: the hemicube uses the winding to tell which face it sees.
pub struct Visibility {
    bvh: Option<CwBvh>,
    /// Triangles in BVH leaf order, so that traversal indexes them directly.
    bvh_triangles: Vec<RtTriangle>,
    /// Input index of each BVH-ordered triangle.
    bvh_sources: Vec<u32>,
    /// Triangles in input order (the hemicube scan-converts these) as indices into
    /// `positions`, the distinct vertices: a fifth of the memory of three positions each, and
    /// a fifth of the hemicube's vertex transforms.
    positions: Vec<Vec3>,
    indices: Vec<[u32; 3]>,
    elements: Vec<u32>,
    /// Per input triangle: whether it and the next make one planar convex quad (see
    /// [`crate::geometry::mark_fan_quads`]), which the hemicube draws as one polygon.
    quad_with_next: Vec<bool>,
    /// Per input triangle: one face of a two-sided polygon, with the other face back to back
    /// (empty: none is).
    back_to_back: Vec<bool>,
    /// What rays meet: the occluders set (see [`Visibility::set_occluders`]), with their
    /// back-to-back flags, or else a copy of the triangles.
    occluders: Vec<[Vec3; 3]>,
    occluder_back_to_back: Vec<bool>,
    /// Whether `occluders` is a copy of the triangles (no occluders were set), whose
    /// back-to-back flags are then the triangles'.
    occluders_are_triangles: bool,
    epsilon: f32,
    diagonal: f32,
    /// The BVH holds `(v − centre) · scale`: obvhs misses rays in scenes of about 1e-6 units,
    /// so it always sees a scene of diagonal 1 around the origin.
    centre: Vec3A,
    scale: f32,
}

impl std::fmt::Debug for Visibility {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Visibility")
            .field("n_triangles", &self.indices.len())
            .field(
                "n_bvh_nodes",
                &self.bvh.as_ref().map_or(0, |b| b.nodes.len()),
            )
            .field("epsilon", &self.epsilon)
            .field("diagonal", &self.diagonal)
            .finish()
    }
}

impl Visibility {
    /// Builds the BVH over `triangles`, each tagged with `elements[k]` (an element id, or
    /// [`crate::NO_ELEMENT`] for geometry that only occludes).
    pub fn try_new(triangles: &[[Vec3; 3]], elements: &[u32]) -> Result<Self> {
        let mut vis = Self {
            bvh: None,
            bvh_triangles: Vec::new(),
            bvh_sources: Vec::new(),
            positions: Vec::new(),
            indices: Vec::new(),
            elements: Vec::new(),
            quad_with_next: Vec::new(),
            back_to_back: Vec::new(),
            occluders: Vec::new(),
            occluder_back_to_back: Vec::new(),
            occluders_are_triangles: false,
            epsilon: 0.0,
            diagonal: 0.0,
            centre: Vec3A::ZERO,
            scale: 1.0,
        };
        vis.rebuild(triangles, elements)?;
        Ok(vis)
    }

    /// [`Visibility::try_new`] and [`Visibility::set_occluders`] in one, building the BVH once,
    /// over the occluders only (the peak memory of a solver's set-up is that build).
    pub fn with_occluders(
        triangles: &[[Vec3; 3]],
        elements: &[u32],
        occluders: &[[Vec3; 3]],
        occluder_back_to_back: &[bool],
    ) -> Result<Self> {
        let mut vis = Self::try_new(&[], &[])?;
        vis.set_geometry(triangles, elements)?;
        vis.set_occluders(occluders, occluder_back_to_back)?;
        Ok(vis)
    }

    /// [`Visibility::with_occluders`] for triangles given as indices into `positions` (a
    /// mesh's vertices and its triangles), taken as they are: no copy of three positions per
    /// triangle is made, which at a solver's set-up is the peak of its memory.
    pub fn with_occluders_indexed(
        positions: Vec<Vec3>,
        indices: Vec<[u32; 3]>,
        elements: &[u32],
        occluders: &[[Vec3; 3]],
        occluder_back_to_back: &[bool],
    ) -> Result<Self> {
        let mut vis = Self::try_new(&[], &[])?;
        check_count(indices.len(), elements.len(), "triangle element ids")?;
        for (k, t) in indices.iter().enumerate() {
            for &i in t {
                match positions.get(i as usize) {
                    None => {
                        return Err(Error::VertexOutOfRange {
                            triangle: k,
                            vertex: i,
                            n_vertices: positions.len(),
                        });
                    }
                    Some(v) if !v.is_finite() => {
                        return Err(Error::NonFinite {
                            what: "occluder triangle",
                            index: k,
                        });
                    }
                    Some(_) => {}
                }
            }
        }
        vis.positions = positions;
        vis.indices = indices;
        vis.set_frame_and_tags(elements);
        vis.set_occluders(occluders, occluder_back_to_back)?;
        Ok(vis)
    }

    /// Replaces the geometry and rebuilds the BVH, reusing the allocations.
    pub fn rebuild(&mut self, triangles: &[[Vec3; 3]], elements: &[u32]) -> Result<()> {
        self.set_geometry(triangles, elements)?;
        // Rays meet the triangles themselves.
        self.occluders.extend_from_slice(triangles);
        self.occluders_are_triangles = true;
        self.build_bvh();
        Ok(())
    }

    /// The triangles, their tags and the frame (diagonal, offsets) from them; no BVH.
    fn set_geometry(&mut self, triangles: &[[Vec3; 3]], elements: &[u32]) -> Result<()> {
        check_triangles(triangles, elements.len(), "triangle element ids")?;
        crate::geometry::index_vertices(triangles, &mut self.positions, &mut self.indices);
        self.set_frame_and_tags(elements);
        Ok(())
    }

    /// After `positions` and `indices` are set: the tags, the quads, and the frame (diagonal,
    /// offsets) from the triangles' vertices; no BVH.
    fn set_frame_and_tags(&mut self, elements: &[u32]) {
        self.elements.clear();
        self.elements.extend_from_slice(elements);
        let (positions, indices) = (&self.positions, &self.indices);
        let triangle = |k: usize| indices[k].map(|i| positions[i as usize]);
        crate::geometry::mark_fan_quads_by(
            indices.len(),
            triangle,
            elements,
            &mut self.quad_with_next,
        );
        self.back_to_back.clear();
        self.occluders.clear();
        self.occluders_are_triangles = false;
        self.occluder_back_to_back.clear();
        let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
        for v in indices.iter().flatten().map(|&i| positions[i as usize]) {
            lo = lo.min(v);
            hi = hi.max(v);
        }
        let empty = indices.is_empty();
        self.diagonal = if empty { 0.0 } else { (hi - lo).length() };
        self.epsilon = (DEFAULT_RELATIVE_EPSILON * self.diagonal).max(f32::MIN_POSITIVE);
        self.centre = if empty {
            Vec3A::ZERO
        } else {
            (0.5 * (lo + hi)).into()
        };
        self.scale = if self.diagonal > 0.0 {
            1.0 / self.diagonal
        } else {
            1.0
        };
    }

    /// Rays (occlusion and closest hit) meet `occluders` instead of the triangles, which the
    /// hemicube still draws: the same surfaces in fewer, larger triangles (a mesh's patches
    /// for its elements), which a ray crosses in far fewer BVH nodes. They must lie within the
    /// triangles' bounds (the offsets and the BVH's frame come from those).
    /// `back_to_back[k]` marks occluders with another face back to back (see
    /// [`Visibility::set_back_to_back`]). [`Visibility::rebuild`] undoes this.
    pub fn set_occluders(&mut self, occluders: &[[Vec3; 3]], back_to_back: &[bool]) -> Result<()> {
        check_triangles(occluders, back_to_back.len(), "occluder back-to-back flags")?;
        self.occluders.clear();
        self.occluders.extend_from_slice(occluders);
        self.occluders_are_triangles = false;
        self.occluder_back_to_back.clear();
        if back_to_back.contains(&true) {
            self.occluder_back_to_back.extend_from_slice(back_to_back);
        }
        self.build_bvh();
        Ok(())
    }

    /// What rays meet: the occluders if set, else the triangles. [`Hit::triangle_idx`] indexes
    /// this.
    pub fn occluders(&self) -> &[[Vec3; 3]] {
        &self.occluders
    }

    /// Whether occluder `k` has a face back to back with it.
    #[inline]
    fn is_occluder_back_to_back(&self, k: usize) -> bool {
        if self.occluders_are_triangles {
            self.is_back_to_back(k)
        } else {
            self.occluder_back_to_back.get(k).copied().unwrap_or(false)
        }
    }

    /// (Re)builds the BVH over [`Visibility::occluders`].
    fn build_bvh(&mut self) {
        self.bvh_triangles.clear();
        self.bvh_sources.clear();
        self.bvh = None;
        if self.occluders().is_empty() {
            return;
        }
        let tris = self.normalized_triangles();
        let bvh = build_cwbvh_from_tris(
            &tris,
            BvhBuildParams::medium_build(),
            &mut Duration::default(),
        );
        self.bvh_sources.extend_from_slice(&bvh.primitive_indices);
        self.bvh_triangles.extend(
            bvh.primitive_indices
                .iter()
                .map(|&k| RtTriangle::from(&tris[k as usize])),
        );
        self.bvh = Some(bvh);
    }

    /// Marks the triangles that are one face of a two-sided polygon, whose other face lies
    /// back to back with them (in input order; cleared by [`Visibility::rebuild`]). Seen from
    /// its back such a triangle is the other face's front, so [`Visibility::closest_hit`]
    /// skips it and the hemicube does not draw it: of two coincident faces the one that faces
    /// the viewer is seen, whatever the rounding of their depths.
    pub fn set_back_to_back(&mut self, flags: &[bool]) -> Result<()> {
        if flags.len() != self.indices.len() {
            return Err(Error::LengthMismatch {
                what: "back-to-back flags",
                expected: self.indices.len(),
                actual: flags.len(),
            });
        }
        self.back_to_back.clear();
        if flags.contains(&true) {
            self.back_to_back.extend_from_slice(flags);
        }
        Ok(())
    }

    /// Whether input triangle `k` has a face back to back with it (see
    /// [`Visibility::set_back_to_back`]).
    #[inline]
    pub fn is_back_to_back(&self, k: usize) -> bool {
        self.back_to_back.get(k).copied().unwrap_or(false)
    }

    /// The triangles as the BVH holds them: centred and scaled to a diagonal of 1.
    fn normalized_triangles(&self) -> Vec<Triangle> {
        let (c, s) = (Vec3::from(self.centre), self.scale);
        let normalized: Vec<[Vec3; 3]> = self
            .occluders()
            .iter()
            .map(|t| t.map(|v| (v - c) * s))
            .collect();
        to_obvhs(&normalized)
    }

    /// Number of triangles.
    pub fn n_triangles(&self) -> usize {
        self.indices.len()
    }

    /// Whether there is nothing to occlude.
    pub fn is_empty(&self) -> bool {
        self.indices.is_empty()
    }

    /// Triangle `k` in input order.
    pub fn triangle(&self, k: usize) -> [Vec3; 3] {
        self.indices[k].map(|i| self.positions[i as usize])
    }

    /// The triangles' distinct vertices.
    pub(crate) fn positions(&self) -> &[Vec3] {
        &self.positions
    }

    /// The triangles in input order, as indices into [`Visibility::positions`].
    pub(crate) fn indices(&self) -> &[[u32; 3]] {
        &self.indices
    }

    /// The element id of every triangle, in input order.
    pub fn elements(&self) -> &[u32] {
        &self.elements
    }

    /// Per triangle, whether it and the next make one planar convex quad of one element.
    pub(crate) fn quad_with_next(&self) -> &[bool] {
        &self.quad_with_next
    }

    /// Length of the scene's bounding-box diagonal.
    pub fn diagonal(&self) -> f32 {
        self.diagonal
    }

    /// The ray offset (scene units): [`DEFAULT_RELATIVE_EPSILON`] times the diagonal unless set.
    pub fn epsilon(&self) -> f32 {
        self.epsilon
    }

    /// Sets the ray offset. Larger hides more contact shadow; smaller risks self-shadowing.
    pub fn set_epsilon(&mut self, epsilon: f32) -> Result<()> {
        if !(epsilon > 0.0 && epsilon.is_finite()) {
            return Err(Error::BadParameter {
                name: "epsilon",
                value: epsilon as f64,
            });
        }
        self.epsilon = epsilon;
        Ok(())
    }

    /// The closest triangle along the unit `direction` from `origin` within `t_max`, passing
    /// through the backs of faces that have a face back to back with them.
    pub fn closest_hit(&self, origin: Vec3, direction: Vec3, t_max: f32) -> Option<Hit> {
        let bvh = self.bvh.as_ref()?;
        let ray = self.normalized_ray(origin.into(), direction.into(), t_max);
        let mut hit = RayHit::none();
        let intersect = |r: &Ray, k: usize| {
            let tri = &self.bvh_triangles[k];
            // `ng` is the negated counter-clockwise normal: `ng · d < 0` is a back face.
            if tri.ng.dot(r.direction) < 0.0
                && self.is_occluder_back_to_back(self.bvh_sources[k] as usize)
            {
                f32::INFINITY
            } else {
                intersect(tri, r)
            }
        };
        if bvh.ray_traverse(ray, &mut hit, intersect) {
            let source = self.bvh_sources[hit.primitive_id as usize];
            Some(Hit {
                element: if self.occluders_are_triangles {
                    self.elements[source as usize]
                } else {
                    NO_ELEMENT
                },
                triangle_idx: source,
                t: hit.t / self.scale,
            })
        } else {
            None
        }
    }

    /// Whether anything lies on the segment from `origin` along the unit `direction` within
    /// `t_max` (any hit, stops at the first).
    #[inline]
    pub fn is_occluded(&self, origin: Vec3, direction: Vec3, t_max: f32) -> bool {
        self.is_occluded_a(origin.into(), direction.into(), t_max)
    }

    #[inline]
    fn is_occluded_a(&self, origin: Vec3A, direction: Vec3A, t_max: f32) -> bool {
        match &self.bvh {
            None => false,
            Some(bvh) => !bvh
                .ray_traverse_miss(self.normalized_ray(origin, direction, t_max), |r, k| {
                    intersect(&self.bvh_triangles[k], r)
                }),
        }
    }

    /// Whether the point `p` on a surface with normal `n_p` sees the point `q` on a surface with
    /// normal `n_q`. Both ends are lifted by [`Visibility::epsilon`] along their normals (which
    /// must face each other's side), so that neither surface shadows itself, while surfaces that
    /// touch still block each other beyond the offset.
    #[inline]
    pub fn is_visible(&self, p: Vec3, n_p: Vec3, q: Vec3, n_q: Vec3) -> bool {
        let from = p + n_p * self.epsilon;
        let to = q + n_q * self.epsilon;
        let d = to - from;
        let len = d.length();
        if len.is_nan() || len <= self.epsilon {
            return true;
        }
        !self.is_occluded(from, d / len, len)
    }

    /// Checks the BVH against its triangles (obvhs' own validation) and the tags' consistency.
    pub fn validate(&self) -> Result<()> {
        if let Some(bvh) = &self.bvh {
            let tris = self.normalized_triangles();
            bvh.validate(&tris, false);
        }
        if self
            .bvh_sources
            .iter()
            .any(|&k| k as usize >= self.occluders.len())
        {
            return Err(Error::BadLinks {
                reason: "bvh primitive index out of range",
            });
        }
        Ok(())
    }
}

/// Refuses triangle lists that do not match their `n_tags` tags (`what` names them), hold a
/// non-finite coordinate, or have more triangles than 32-bit ids allow.
fn check_triangles(triangles: &[[Vec3; 3]], n_tags: usize, what: &'static str) -> Result<()> {
    check_count(triangles.len(), n_tags, what)?;
    if let Some(k) = triangles
        .iter()
        .position(|t| t.iter().any(|v| !v.is_finite()))
    {
        return Err(Error::NonFinite {
            what: "occluder triangle",
            index: k,
        });
    }
    Ok(())
}

/// One tag per triangle, and no more triangles than the BVH indexes.
fn check_count(n_triangles: usize, n_tags: usize, what: &'static str) -> Result<()> {
    if n_triangles != n_tags {
        return Err(Error::LengthMismatch {
            what,
            expected: n_triangles,
            actual: n_tags,
        });
    }
    if n_triangles >= u32::MAX as usize {
        return Err(Error::TooManyTriangles { n_triangles });
    }
    Ok(())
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

fn to_obvhs(triangles: &[[Vec3; 3]]) -> Vec<Triangle> {
    triangles
        .iter()
        .map(|t| Triangle {
            v0: t[0].into(),
            v1: t[1].into(),
            v2: t[2].into(),
        })
        .collect()
}

impl Visibility {
    /// A world-space ray in the BVH's normalized frame.
    #[inline(always)]
    fn normalized_ray(&self, origin: Vec3A, direction: Vec3A, t_max: f32) -> Ray {
        make_ray(
            (origin - self.centre) * self.scale,
            direction,
            t_max * self.scale,
        )
    }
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
    use super::*;
    use glam::vec3;

    fn unit_square(z: f32, id: u32) -> [([Vec3; 3], u32); 2] {
        let [a, b, c, d] = [
            vec3(0.0, 0.0, z),
            vec3(1.0, 0.0, z),
            vec3(1.0, 1.0, z),
            vec3(0.0, 1.0, z),
        ];
        [([a, b, c], id), ([a, c, d], id)]
    }

    fn build(items: &[([Vec3; 3], u32)]) -> Visibility {
        let tris: Vec<_> = items.iter().map(|x| x.0).collect();
        let ids: Vec<_> = items.iter().map(|x| x.1).collect();
        let v = Visibility::try_new(&tris, &ids).unwrap();
        v.validate().unwrap();
        v
    }

    #[test]
    fn occluders_given_at_construction_act_as_when_set_after() {
        // Two floors of 4 × 4 cells; rays meet only the coarse occluder at height 1 (one square),
        // whether it is given to `with_occluders` or set afterwards.
        let mut items = Vec::new();
        for z in [0.0, 2.0] {
            for i in 0..4 {
                for j in 0..4 {
                    let (x, y) = (i as f32 * 0.25, j as f32 * 0.25);
                    let [a, b, c, d] = [
                        vec3(x, y, z),
                        vec3(x + 0.25, y, z),
                        vec3(x + 0.25, y + 0.25, z),
                        vec3(x, y + 0.25, z),
                    ];
                    let id = items.len() as u32 / 2;
                    items.push(([a, b, c], id));
                    items.push(([a, c, d], id));
                }
            }
        }
        let tris: Vec<_> = items.iter().map(|x| x.0).collect();
        let ids: Vec<_> = items.iter().map(|x| x.1).collect();
        let occluders: Vec<_> = unit_square(1.0, 0).iter().map(|x| x.0).collect();
        let flags = [false; 2];
        let at_once = Visibility::with_occluders(&tris, &ids, &occluders, &flags).unwrap();
        let mut after = Visibility::try_new(&tris, &ids).unwrap();
        after.set_occluders(&occluders, &flags).unwrap();
        at_once.validate().unwrap();
        assert_eq!(at_once.positions(), after.positions());
        assert_eq!(at_once.indices(), after.indices());
        assert_eq!(at_once.occluders(), after.occluders());
        assert_eq!(at_once.epsilon(), after.epsilon());
        // The same triangles as indices into a vertex list (with a vertex no triangle uses,
        // far away, which must not widen the frame) give the same structure.
        let mut positions = at_once.positions().to_vec();
        positions.push(vec3(100.0, 100.0, 100.0));
        let indexed = Visibility::with_occluders_indexed(
            positions.clone(),
            at_once.indices().to_vec(),
            &ids,
            &occluders,
            &flags,
        )
        .unwrap();
        indexed.validate().unwrap();
        assert_eq!(indexed.indices(), at_once.indices());
        assert_eq!(indexed.epsilon(), at_once.epsilon());
        assert_eq!(indexed.diagonal(), at_once.diagonal());
        assert_eq!(indexed.quad_with_next(), at_once.quad_with_next());
        assert!(indexed.quad_with_next().contains(&true));
        let mut bad = at_once.indices().to_vec();
        let n_vertices = positions.len();
        bad[3][1] = n_vertices as u32;
        assert!(matches!(
            Visibility::with_occluders_indexed(positions, bad, &ids, &occluders, &flags),
            Err(Error::VertexOutOfRange { triangle: 3, vertex, n_vertices: n })
                if vertex as usize == n_vertices && n == n_vertices
        ));
        for (x, y) in [(0.5, 0.5), (0.1, 0.9), (0.99, 0.01)] {
            let p = vec3(x, y, 0.0);
            let q = vec3(1.0 - x, y, 2.0);
            assert_eq!(
                at_once.is_visible(p, Vec3::Z, q, -Vec3::Z),
                after.is_visible(p, Vec3::Z, q, -Vec3::Z)
            );
            assert_eq!(
                at_once.is_visible(p, Vec3::Z, q, -Vec3::Z),
                indexed.is_visible(p, Vec3::Z, q, -Vec3::Z)
            );
            assert!(!at_once.is_visible(p, Vec3::Z, q, -Vec3::Z)); // the square at z = 1
            let hit = at_once
                .closest_hit(p + 1e-3 * Vec3::Z, Vec3::Z, 10.0)
                .unwrap();
            assert!((hit.t - 1.0).abs() < 1e-2, "{}", hit.t);
        }
    }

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
    fn closest_hit_sees_the_face_that_faces_the_ray_of_two_back_to_back() {
        // A two-sided unit square: its front (facing +z) and its back (facing −z) coincide.
        let mut items = unit_square(1.0, 3).to_vec();
        items.extend(
            unit_square(1.0, 9)
                .iter()
                .map(|&([a, b, c], id)| ([a, c, b], id)),
        );
        let mut v = build(&items);
        v.set_back_to_back(&[true; 4]).unwrap();
        let from_above = v
            .closest_hit(vec3(0.3, 0.6, 3.0), -Vec3::Z, f32::INFINITY)
            .unwrap();
        assert_eq!(from_above.element, 3);
        let from_below = v
            .closest_hit(vec3(0.3, 0.6, 0.0), Vec3::Z, f32::INFINITY)
            .unwrap();
        assert_eq!(from_below.element, 9);
        assert!(v.set_back_to_back(&[true; 3]).is_err());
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
            let o = vec3(rng.next_f32() * 4.0, rng.next_f32() * 3.0, 0.0);
            let d = vec3(
                rng.next_f32() - 0.5,
                rng.next_f32() - 0.5,
                0.5 + rng.next_f32(),
            )
            .normalize();
            let t_max = 3.0 * rng.next_f32();
            let brute = items.iter().any(|(t, _)| {
                let tri = RtTriangle::new(t[0].into(), t[1].into(), t[2].into());
                tri.intersect(&Ray::new(o.into(), d.into(), 0.0, t_max)) < t_max
            });
            assert_eq!(v.is_occluded(o, d, t_max), brute);
        }
    }

    #[test]
    fn coarse_occluders_answer_rays_as_the_fine_triangles_do() {
        // Squares at several heights split into 8 × 8 cells (the fine triangles, as elements)
        // and the same squares as two triangles each (the occluders, as patches).
        let (mut fine, mut coarse) = (Vec::new(), Vec::new());
        for k in 0..12 {
            let o = vec3(
                (k % 4) as f32 * 0.8,
                (k / 4) as f32 * 0.9,
                0.5 + 0.15 * k as f32,
            );
            let at = |i: usize, j: usize| o + vec3(i as f32 / 8.0, j as f32 / 8.0, 0.0);
            for i in 0..8 {
                for j in 0..8 {
                    fine.push(([at(i, j), at(i + 1, j), at(i + 1, j + 1)], k));
                    fine.push(([at(i, j), at(i + 1, j + 1), at(i, j + 1)], k));
                }
            }
            coarse.push([at(0, 0), at(8, 0), at(8, 8)]);
            coarse.push([at(0, 0), at(8, 8), at(0, 8)]);
        }
        let reference = build(&fine);
        let mut v = build(&fine);
        v.set_occluders(&coarse, &vec![false; coarse.len()])
            .unwrap();
        assert_eq!(v.occluders().len(), coarse.len());
        let mut rng = crate::sampling::Rng::new(5);
        for _ in 0..2000 {
            let o = vec3(rng.next_f32() * 3.2, rng.next_f32() * 2.7, 0.0);
            let d = vec3(
                rng.next_f32() - 0.5,
                rng.next_f32() - 0.5,
                0.3 + rng.next_f32(),
            )
            .normalize();
            let t_max = 4.0 * rng.next_f32();
            assert_eq!(
                v.is_occluded(o, d, t_max),
                reference.is_occluded(o, d, t_max)
            );
            let (a, b) = (
                v.closest_hit(o, d, t_max),
                reference.closest_hit(o, d, t_max),
            );
            assert_eq!(a.is_some(), b.is_some());
            if let (Some(a), Some(b)) = (a, b) {
                assert!((a.t - b.t).abs() < 1e-5, "{} vs {}", a.t, b.t);
                assert_eq!(a.element, NO_ELEMENT);
            }
        }
        assert!(v.set_occluders(&coarse, &[false]).is_err());
    }

    #[test]
    fn offsets_keep_a_surface_from_shadowing_itself_and_touching_blocks_still_block() {
        let floor = unit_square(0.0, 0);
        // A wall standing on the floor at x = 0.5, from y = 0 to 1 and z = 0 to 1.
        let wall = [
            (
                [
                    vec3(0.5, 0.0, 0.0),
                    vec3(0.5, 1.0, 0.0),
                    vec3(0.5, 1.0, 1.0),
                ],
                1,
            ),
            (
                [
                    vec3(0.5, 0.0, 0.0),
                    vec3(0.5, 1.0, 1.0),
                    vec3(0.5, 0.0, 1.0),
                ],
                1,
            ),
        ];
        let mut items = floor.to_vec();
        items.extend(wall);
        let v = build(&items);
        // Two floor points on the same side see each other along the floor.
        assert!(v.is_visible(vec3(0.1, 0.5, 0.0), Vec3::Z, vec3(0.4, 0.5, 0.0), Vec3::Z));
        // Floor points on opposite sides of the wall do not, even right at its foot.
        assert!(!v.is_visible(vec3(0.49, 0.5, 0.0), Vec3::Z, vec3(0.51, 0.5, 0.0), Vec3::Z));
        assert!(!v.is_visible(vec3(0.2, 0.5, 0.0), Vec3::Z, vec3(0.9, 0.5, 0.5), Vec3::Z));
    }

    #[test]
    fn empty_scene_occludes_nothing_and_mismatched_tags_are_refused() {
        let v = Visibility::try_new(&[], &[]).unwrap();
        assert!(v.is_empty() && !v.is_occluded(Vec3::ZERO, Vec3::Z, 1.0));
        assert!(matches!(
            Visibility::try_new(&[[Vec3::ZERO, Vec3::X, Vec3::Y]], &[]),
            Err(Error::LengthMismatch { .. })
        ));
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
}
