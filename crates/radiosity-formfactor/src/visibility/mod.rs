//! Visibility between points: the tagged triangles the hemicube draws ([`triangles`]) and the
//! ray BVH over the occluders ([`bvh`]), with the ray offsets that keep surfaces from shadowing
//! themselves. Built in one go by [`VisibilityBuilder`].

mod bvh;
mod triangles;

use glam::Vec3;

pub use bvh::Hit;

use crate::chunks::Chunks;
use crate::error::check_length;
use crate::geometry::index_vertices;
use crate::{Error, Result};
use bvh::RayBvh;
use triangles::TaggedTriangles;

/// The element id that marks an occluder triangle which belongs to no receiving element.
pub const NO_ELEMENT: u32 = u32::MAX;

/// Default ray-offset scale: offsets are this fraction of the scene's bounding-box diagonal.
pub const DEFAULT_RELATIVE_EPSILON: f32 = 1e-5;

/// The scene for visibility: triangles tagged with the element they belong to (what the
/// hemicube draws), and the occluders that rays meet (the same triangles, or the same surfaces
/// in fewer, larger triangles) in a CWBVH.
///
/// Build it once per mesh with [`Visibility::builder`] (or [`VisibilityBuilder::from_triangles`]).
/// Triangles should be wound counter-clockwise about their element's front normal: the hemicube
/// uses the winding to tell which face it sees.
pub struct Visibility {
    draw: TaggedTriangles,
    rays: RayBvh,
    epsilon: f32,
    diagonal: f32,
}

impl std::fmt::Debug for Visibility {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Visibility")
            .field("n_triangles", &self.draw.len())
            .field("n_bvh_nodes", &self.rays.n_nodes())
            .field("epsilon", &self.epsilon)
            .field("diagonal", &self.diagonal)
            .finish()
    }
}

/// The one way to build a [`Visibility`]: the tagged triangles, then optionally their
/// back-to-back flags and coarser occluders for rays, then [`VisibilityBuilder::build`], which
/// checks everything and builds the BVH once.
#[derive(Debug)]
#[must_use]
pub struct VisibilityBuilder<'a> {
    source: Source<'a>,
    tags: &'a [u32],
    back_to_back: Option<&'a [bool]>,
    occluders: Option<(&'a [[Vec3; 3]], &'a [bool])>,
}

/// Where the drawn triangles come from.
#[derive(Debug)]
enum Source<'a> {
    /// Three corners each, indexed into distinct vertices at build.
    Triangles(&'a [[Vec3; 3]]),
    /// Indices into vertices, taken as they are.
    Indexed {
        positions: Vec<Vec3>,
        indices: Vec<[u32; 3]>,
    },
}

impl<'a> VisibilityBuilder<'a> {
    /// Triangles given by their corners, each tagged with `tags[k]` (an element id, or
    /// [`NO_ELEMENT`] for geometry that only occludes).
    pub fn from_triangles(triangles: &'a [[Vec3; 3]], tags: &'a [u32]) -> Self {
        Self {
            source: Source::Triangles(triangles),
            tags,
            back_to_back: None,
            occluders: None,
        }
    }

    /// Marks the triangles (in input order) that are one face of a two-sided polygon, whose
    /// other face lies back to back with them. Seen from its back such a triangle is the other
    /// face's front, so [`Visibility::closest_hit`] skips it and the hemicube does not draw it:
    /// of two coincident faces the one that faces the viewer is seen, whatever the rounding of
    /// their depths. With [`VisibilityBuilder::occluders`], rays use the occluders' own flags.
    pub fn back_to_back(mut self, flags: &'a [bool]) -> Self {
        self.back_to_back = Some(flags);
        self
    }

    /// Rays (occlusion and closest hit) meet `occluders` instead of the triangles, which the
    /// hemicube still draws: the same surfaces in fewer, larger triangles (a mesh's patches
    /// for its elements), which a ray crosses in far fewer BVH nodes. They must lie within the
    /// triangles' bounds (the offsets and the BVH's frame come from those).
    /// `back_to_back[k]` marks occluders with another face back to back.
    pub fn occluders(mut self, occluders: &'a [[Vec3; 3]], back_to_back: &'a [bool]) -> Self {
        self.occluders = Some((occluders, back_to_back));
        self
    }

    /// Checks the inputs (one tag and flag per triangle, one flag per occluder, vertex indices
    /// in range, finite coordinates, fewer triangles than 32-bit ids name) and builds the BVH.
    pub fn build(self) -> Result<Visibility> {
        let (positions, indices) = match self.source {
            Source::Triangles(triangles) => {
                check_triangles(triangles, self.tags.len(), "triangle element ids")?;
                let (mut positions, mut indices) = (Vec::new(), Vec::new());
                index_vertices(triangles, &mut positions, &mut indices);
                (positions, indices)
            }
            Source::Indexed { positions, indices } => {
                check_count(indices.len(), self.tags.len(), "triangle element ids")?;
                check_indices(&positions, &indices)?;
                (positions, indices)
            }
        };
        let back_to_back = match self.back_to_back {
            Some(flags) if flags.len() != indices.len() => {
                return Err(Error::LengthMismatch {
                    what: "back-to-back flags",
                    expected: indices.len(),
                    actual: flags.len(),
                });
            }
            Some(flags) if flags.contains(&true) => flags.to_vec(),
            _ => Vec::new(),
        };
        if let Some((occluders, flags)) = self.occluders {
            check_triangles(occluders, flags.len(), "occluder back-to-back flags")?;
        }
        let draw = TaggedTriangles::new(positions, indices, self.tags, back_to_back);
        let frame = draw.frame();
        let rays = match self.occluders {
            Some((occluders, flags)) => {
                let flags = if flags.contains(&true) {
                    flags.to_vec()
                } else {
                    Vec::new()
                };
                RayBvh::new(occluders.to_vec(), Vec::new(), flags, &frame)
            }
            // Rays meet the triangles themselves, with their tags and flags.
            None => RayBvh::new(
                (0..draw.len()).map(|k| draw.triangle(k)).collect(),
                draw.elements.clone(),
                draw.back_to_back.clone(),
                &frame,
            ),
        };
        Ok(Visibility {
            draw,
            rays,
            epsilon: frame.epsilon,
            diagonal: frame.diagonal,
        })
    }
}

impl Visibility {
    /// A builder for triangles given as indices into `positions` (a mesh's vertices and its
    /// triangles), each tagged with `tags[k]` (an element id, or [`NO_ELEMENT`] for geometry
    /// that only occludes), taken as they are: no copy of three positions per triangle is
    /// made, which at a solver's set-up is the peak of its memory.
    pub fn builder(
        positions: Vec<Vec3>,
        indices: Vec<[u32; 3]>,
        tags: &[u32],
    ) -> VisibilityBuilder<'_> {
        VisibilityBuilder {
            source: Source::Indexed { positions, indices },
            tags,
            back_to_back: None,
            occluders: None,
        }
    }

    /// A scene with nothing in it: nothing occludes, the hemicube draws nothing.
    pub fn empty() -> Self {
        let draw = TaggedTriangles::default();
        let frame = draw.frame();
        Self {
            rays: RayBvh::new(Vec::new(), Vec::new(), Vec::new(), &frame),
            draw,
            epsilon: frame.epsilon,
            diagonal: frame.diagonal,
        }
    }

    /// What rays meet: the occluders if set, else the triangles. [`Hit::occluder_idx`] indexes
    /// this.
    pub fn occluders(&self) -> &[[Vec3; 3]] {
        &self.rays.occluders
    }

    /// Whether triangle `k` (in input order) has a face back to back with it (see
    /// [`VisibilityBuilder::back_to_back`]).
    #[inline]
    pub fn is_back_to_back(&self, k: usize) -> bool {
        self.draw.is_back_to_back(k)
    }

    /// Number of triangles.
    pub fn n_triangles(&self) -> usize {
        self.draw.len()
    }

    /// Whether there is nothing to occlude.
    pub fn is_empty(&self) -> bool {
        self.draw.indices.is_empty()
    }

    /// Triangle `k` in input order.
    pub fn triangle(&self, k: usize) -> [Vec3; 3] {
        self.draw.triangle(k)
    }

    /// The triangles' distinct vertices.
    pub(crate) fn positions(&self) -> &[Vec3] {
        &self.draw.positions
    }

    /// The triangles in input order, as indices into [`Visibility::positions`].
    pub(crate) fn indices(&self) -> &[[u32; 3]] {
        &self.draw.indices
    }

    /// The element id of every triangle, in input order.
    pub fn elements(&self) -> &[u32] {
        &self.draw.elements
    }

    /// Per triangle, whether it and the next make one planar convex quad of one element.
    pub(crate) fn quad_with_next(&self) -> &[bool] {
        &self.draw.quad_with_next
    }

    /// The drawn triangles' runs and their boxes (see [`Chunks`]).
    pub(crate) fn chunks(&self) -> &Chunks {
        &self.draw.chunks
    }

    /// Length of the scene's bounding-box diagonal.
    pub fn diagonal(&self) -> f32 {
        self.diagonal
    }

    /// The ray offset (scene units): [`DEFAULT_RELATIVE_EPSILON`] times the diagonal.
    pub fn epsilon(&self) -> f32 {
        self.epsilon
    }

    /// The closest occluder along the unit `direction` from `origin` within `t_max`, passing
    /// through the backs of faces that have a face back to back with them.
    pub fn closest_hit(&self, origin: Vec3, direction: Vec3, t_max: f32) -> Option<Hit> {
        self.rays.closest_hit(origin, direction, t_max)
    }

    /// Whether anything lies on the segment from `origin` along the unit `direction` within
    /// `t_max` (any hit, stops at the first).
    #[inline]
    pub fn is_occluded(&self, origin: Vec3, direction: Vec3, t_max: f32) -> bool {
        self.rays
            .is_occluded(origin.into(), direction.into(), t_max)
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

    /// Checks the triangles' tags and flags against the triangles, and the BVH against its
    /// occluders; an error names what is inconsistent (nothing here asserts).
    pub fn validate(&self) -> Result<()> {
        let d = &self.draw;
        let n = d.len();
        check_indices(&d.positions, &d.indices)?;
        if d.elements.len() != n
            || d.quad_with_next.len() != n
            || !(d.back_to_back.is_empty() || d.back_to_back.len() == n)
        {
            return Err(Error::BadLinks {
                reason: "triangle tags or flags do not match the triangles",
            });
        }
        self.rays.validate()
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

/// Every vertex index of `indices` names a finite vertex of `positions`.
fn check_indices(positions: &[Vec3], indices: &[[u32; 3]]) -> Result<()> {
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
    Ok(())
}

/// One tag per triangle, and no more triangles than the BVH indexes.
fn check_count(n_triangles: usize, n_tags: usize, what: &'static str) -> Result<()> {
    check_length(what, n_triangles, n_tags)?;
    if n_triangles >= u32::MAX as usize {
        return Err(Error::TooManyTriangles { n_triangles });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::vec3;

    pub(super) fn unit_square(z: f32, id: u32) -> [([Vec3; 3], u32); 2] {
        let [a, b, c, d] = [
            vec3(0.0, 0.0, z),
            vec3(1.0, 0.0, z),
            vec3(1.0, 1.0, z),
            vec3(0.0, 1.0, z),
        ];
        [([a, b, c], id), ([a, c, d], id)]
    }

    pub(super) fn build(items: &[([Vec3; 3], u32)]) -> Visibility {
        let tris: Vec<_> = items.iter().map(|x| x.0).collect();
        let ids: Vec<_> = items.iter().map(|x| x.1).collect();
        let v = VisibilityBuilder::from_triangles(&tris, &ids)
            .build()
            .unwrap();
        v.validate().unwrap();
        v.rays.assert_valid();
        v
    }

    /// A random ray for checking one occlusion test against another: from a point of the
    /// rectangle [0, `width`) × [0, `height`) at z = 0, upwards (the direction's z at least
    /// `lift` before normalising against x and y within ±0.5), of length below `reach`.
    pub(super) fn random_ray(
        rng: &mut crate::sampling::Rng,
        (width, height): (f32, f32),
        lift: f32,
        reach: f32,
    ) -> (Vec3, Vec3, f32) {
        let o = vec3(rng.next_f32() * width, rng.next_f32() * height, 0.0);
        let d = vec3(
            rng.next_f32() - 0.5,
            rng.next_f32() - 0.5,
            lift + rng.next_f32(),
        )
        .normalize();
        (o, d, reach * rng.next_f32())
    }

    #[test]
    fn indexed_triangles_build_what_their_corners_build() {
        // Two floors of 4 × 4 cells; rays meet only the coarse occluder at height 1 (one square).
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
        let corners = VisibilityBuilder::from_triangles(&tris, &ids)
            .occluders(&occluders, &flags)
            .build()
            .unwrap();
        corners.validate().unwrap();
        corners.rays.assert_valid();
        assert_eq!(corners.occluders(), &occluders[..]);
        // The same triangles as indices into a vertex list (with a vertex no triangle uses,
        // far away, which must not widen the frame) give the same structure.
        let mut positions = corners.positions().to_vec();
        positions.push(vec3(100.0, 100.0, 100.0));
        let indexed = Visibility::builder(positions.clone(), corners.indices().to_vec(), &ids)
            .occluders(&occluders, &flags)
            .build()
            .unwrap();
        indexed.validate().unwrap();
        assert_eq!(indexed.indices(), corners.indices());
        assert_eq!(indexed.epsilon(), corners.epsilon());
        assert_eq!(indexed.diagonal(), corners.diagonal());
        assert_eq!(indexed.quad_with_next(), corners.quad_with_next());
        assert!(indexed.quad_with_next().contains(&true));
        let mut bad = corners.indices().to_vec();
        let n_vertices = positions.len();
        bad[3][1] = n_vertices as u32;
        assert!(matches!(
            Visibility::builder(positions, bad, &ids).occluders(&occluders, &flags).build(),
            Err(Error::VertexOutOfRange { triangle: 3, vertex, n_vertices: n })
                if vertex as usize == n_vertices && n == n_vertices
        ));
        for (x, y) in [(0.5, 0.5), (0.1, 0.9), (0.99, 0.01)] {
            let p = vec3(x, y, 0.0);
            let q = vec3(1.0 - x, y, 2.0);
            assert_eq!(
                corners.is_visible(p, Vec3::Z, q, -Vec3::Z),
                indexed.is_visible(p, Vec3::Z, q, -Vec3::Z)
            );
            assert!(!corners.is_visible(p, Vec3::Z, q, -Vec3::Z)); // the square at z = 1
            let hit = corners
                .closest_hit(p + 1e-3 * Vec3::Z, Vec3::Z, 10.0)
                .unwrap();
            assert!((hit.t - 1.0).abs() < 1e-2, "{}", hit.t);
        }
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
        let tris: Vec<_> = items.iter().map(|x| x.0).collect();
        let ids: Vec<_> = items.iter().map(|x| x.1).collect();
        let v = VisibilityBuilder::from_triangles(&tris, &ids)
            .back_to_back(&[true; 4])
            .build()
            .unwrap();
        v.validate().unwrap();
        let from_above = v
            .closest_hit(vec3(0.3, 0.6, 3.0), -Vec3::Z, f32::INFINITY)
            .unwrap();
        assert_eq!(from_above.element, 3);
        let from_below = v
            .closest_hit(vec3(0.3, 0.6, 0.0), Vec3::Z, f32::INFINITY)
            .unwrap();
        assert_eq!(from_below.element, 9);
        assert!(
            VisibilityBuilder::from_triangles(&tris, &ids)
                .back_to_back(&[true; 3])
                .build()
                .is_err()
        );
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
        let (tris, ids): (Vec<_>, Vec<_>) = fine.iter().copied().unzip();
        let flags = vec![false; coarse.len()];
        let v = VisibilityBuilder::from_triangles(&tris, &ids)
            .occluders(&coarse, &flags)
            .build()
            .unwrap();
        v.validate().unwrap();
        assert_eq!(v.occluders().len(), coarse.len());
        let mut rng = crate::sampling::Rng::new(5);
        for _ in 0..2000 {
            let (o, d, t_max) = random_ray(&mut rng, (3.2, 2.7), 0.3, 4.0);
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
        assert!(
            VisibilityBuilder::from_triangles(&tris, &ids)
                .occluders(&coarse, &[false])
                .build()
                .is_err()
        );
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
        let v = Visibility::empty();
        v.validate().unwrap();
        assert!(v.is_empty() && !v.is_occluded(Vec3::ZERO, Vec3::Z, 1.0));
        assert!(matches!(
            VisibilityBuilder::from_triangles(&[[Vec3::ZERO, Vec3::X, Vec3::Y]], &[]).build(),
            Err(Error::LengthMismatch { .. })
        ));
    }
}
