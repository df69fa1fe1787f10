//! Runs of consecutive triangles with a bounding box each, so that the hemicube skips a whole
//! run that lies outside one of a face's frustum planes instead of testing its triangles one
//! by one (five faces, each testing every triangle, cost more than drawing the few each shows).

use glam::Vec3;

/// About how many triangles a run holds (a run ends only where no quad pairs across it).
const RUN: usize = 64;

/// The runs of a triangle list: run `c` is triangles `starts[c]..starts[c + 1]`, within the
/// box `boxes[c]`, widened by a slack that covers the rounding of the frustum tests.
#[derive(Clone, Debug, Default)]
pub(crate) struct Chunks {
    starts: Vec<u32>,
    boxes: Vec<[Vec3; 2]>,
}

impl Chunks {
    /// The runs of `indices` (into `positions`), cut only where `quad_with_next` does not pair
    /// a triangle with the next, so that a drawing loop that steps over quads lands on each
    /// run's first triangle.
    pub(crate) fn new(positions: &[Vec3], indices: &[[u32; 3]], quad_with_next: &[bool]) -> Self {
        let mut chunks = Self::default();
        // Rounding in a frustum test is a few units in the last place of the coordinates
        // involved (the eye's and the vertex's, both in the scene): a slack far above that
        // keeps every triangle of a skipped run strictly outside.
        let magnitude = positions
            .iter()
            .fold(0.0f32, |m, p| m.max(p.abs().max_element()));
        let slack = 1e-5 * magnitude + f32::MIN_POSITIVE;
        let mut start = 0;
        while start < indices.len() {
            let mut end = (start + RUN).min(indices.len());
            while end < indices.len() && quad_with_next.get(end - 1) == Some(&true) {
                end += 1;
            }
            let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
            for tri in &indices[start..end] {
                for &i in tri {
                    let p = positions[i as usize];
                    lo = lo.min(p);
                    hi = hi.max(p);
                }
            }
            chunks.starts.push(start as u32);
            chunks.boxes.push([lo - slack, hi + slack]);
            start = end;
        }
        chunks.starts.push(indices.len() as u32);
        chunks
    }

    /// Number of runs.
    pub(crate) fn len(&self) -> usize {
        self.boxes.len()
    }

    /// The first triangle of run `c` (`c == len()`: the number of triangles).
    #[inline]
    pub(crate) fn start(&self, c: usize) -> usize {
        self.starts[c] as usize
    }

    /// Squared distance from `p` to run `c`'s box (0 inside): at most that to any of its
    /// triangles, by more than the rounding of [`crate::geometry::distance_squared_to_triangle`]
    /// (the box is widened by the slack).
    pub(crate) fn distance_squared_to_box(&self, c: usize, p: Vec3) -> f32 {
        let [lo, hi] = self.boxes[c];
        (lo - p).max(p - hi).max(Vec3::ZERO).length_squared()
    }

    /// The eight corners of run `c`'s box under `map` (an affine map, so that a half-space
    /// holding all eight holds the whole box).
    pub(crate) fn corners(&self, c: usize, map: impl Fn(Vec3) -> Vec3) -> [Vec3; 8] {
        let [lo, hi] = self.boxes[c];
        std::array::from_fn(|k| {
            map(Vec3::new(
                if k & 1 == 0 { lo.x } else { hi.x },
                if k & 2 == 0 { lo.y } else { hi.y },
                if k & 4 == 0 { lo.z } else { hi.z },
            ))
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn runs_cover_every_triangle_once_and_never_split_a_quad() {
        // 300 quads (600 triangles) in a row, each pair marked, and a lone triangle.
        let mut positions = Vec::new();
        let mut indices = Vec::new();
        let mut quads = Vec::new();
        for q in 0..300u32 {
            let x = q as f32;
            let base = positions.len() as u32;
            positions.extend([
                Vec3::new(x, 0.0, 0.0),
                Vec3::new(x + 1.0, 0.0, 0.0),
                Vec3::new(x + 1.0, 1.0, 0.0),
                Vec3::new(x, 1.0, 0.0),
            ]);
            indices.push([base, base + 1, base + 2]);
            indices.push([base, base + 2, base + 3]);
            quads.extend([true, false]);
        }
        // Shift the pairs by one so that a cut at a multiple of RUN would split a quad.
        indices.insert(0, [0, 1, 3]);
        quads.insert(0, false);
        let chunks = Chunks::new(&positions, &indices, &quads);
        assert_eq!(chunks.start(0), 0);
        assert_eq!(chunks.start(chunks.len()), indices.len());
        for c in 0..chunks.len() {
            let (a, b) = (chunks.start(c), chunks.start(c + 1));
            assert!(a < b);
            assert!(!quads[b - 1], "run {c} ends inside a quad");
            let [lo, hi] = chunks.boxes[c];
            for &i in indices[a..b].iter().flatten() {
                let p = positions[i as usize];
                assert!(p.cmpgt(lo).all() && p.cmplt(hi).all());
            }
        }
    }
}
