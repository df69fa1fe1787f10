//! The tagged triangle list the hemicube draws: distinct vertices, triangles as indices into them,
//! each with its element, whether it pairs with the next into a quad, and whether another face
//! lies back to back with it.

use glam::{Vec3, Vec3A};

use super::DEFAULT_RELATIVE_EPSILON;
use crate::chunks::Chunks;
use crate::geometry::mark_fan_quads_by;

/// The triangles in input order as indices into `positions`, the distinct vertices: a fifth of
/// the memory of three positions each, and a fifth of the hemicube's vertex transforms.
#[derive(Debug, Default)]
pub(super) struct TaggedTriangles {
    pub(super) positions: Vec<Vec3>,
    pub(super) indices: Vec<[u32; 3]>,
    /// Per triangle: its element id, or [`crate::NO_ELEMENT`] for one that only occludes.
    pub(super) elements: Vec<u32>,
    /// Per triangle: whether it and the next make one planar convex quad (see
    /// [`crate::geometry::mark_fan_quads`]), which the hemicube draws as one polygon.
    pub(super) quad_with_next: Vec<bool>,
    /// Per triangle: one face of a two-sided polygon, with the other face back to back (empty:
    /// none is).
    pub(super) back_to_back: Vec<bool>,
    /// Runs of consecutive triangles with their bounding boxes, for the hemicube's culling.
    pub(super) chunks: Chunks,
}

/// Where the scene lies, from the drawn triangles' vertices: the ray offsets and the BVH's
/// normalised frame are set by it.
#[derive(Clone, Copy, Debug)]
pub(super) struct Frame {
    /// Length of the bounding box's diagonal (0 for no triangles).
    pub(super) diagonal: f32,
    /// The ray offset, [`DEFAULT_RELATIVE_EPSILON`] times the diagonal.
    pub(super) epsilon: f32,
    /// The bounding box's centre, and the scale that brings its diagonal to 1.
    pub(super) centre: Vec3A,
    pub(super) scale: f32,
}

impl TaggedTriangles {
    /// The list from checked vertices and indices (every index below `positions.len()`), with
    /// its quads marked. `back_to_back` is empty or has one flag per triangle.
    pub(super) fn new(
        positions: Vec<Vec3>,
        indices: Vec<[u32; 3]>,
        elements: &[u32],
        back_to_back: Vec<bool>,
    ) -> Self {
        let mut quad_with_next = Vec::new();
        let triangle = |k: usize| indices[k].map(|i| positions[i as usize]);
        mark_fan_quads_by(indices.len(), triangle, elements, &mut quad_with_next);
        let chunks = Chunks::new(&positions, &indices, &quad_with_next);
        Self {
            positions,
            indices,
            elements: elements.to_vec(),
            quad_with_next,
            back_to_back,
            chunks,
        }
    }

    /// Number of triangles.
    pub(super) fn len(&self) -> usize {
        self.indices.len()
    }

    /// Triangle `k`'s corners.
    pub(super) fn triangle(&self, k: usize) -> [Vec3; 3] {
        self.indices[k].map(|i| self.positions[i as usize])
    }

    /// Whether triangle `k` has a face back to back with it.
    #[inline]
    pub(super) fn is_back_to_back(&self, k: usize) -> bool {
        self.back_to_back.get(k).copied().unwrap_or(false)
    }

    /// The frame of the vertices the triangles use (a vertex no triangle names does not widen
    /// it).
    pub(super) fn frame(&self) -> Frame {
        let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
        for v in self
            .indices
            .iter()
            .flatten()
            .map(|&i| self.positions[i as usize])
        {
            lo = lo.min(v);
            hi = hi.max(v);
        }
        let empty = self.indices.is_empty();
        let diagonal = if empty { 0.0 } else { (hi - lo).length() };
        Frame {
            diagonal,
            epsilon: (DEFAULT_RELATIVE_EPSILON * diagonal).max(f32::MIN_POSITIVE),
            centre: if empty {
                Vec3A::ZERO
            } else {
                (0.5 * (lo + hi)).into()
            },
            scale: if diagonal > 0.0 { 1.0 / diagonal } else { 1.0 },
        }
    }
}
