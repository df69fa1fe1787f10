//! The uniform grid that finds an object's display triangles near a user triangle.

use std::collections::HashMap;

use glam::DVec3;

/// Smallest and largest corner coordinates.
pub(crate) fn bounds(points: &[DVec3]) -> (DVec3, DVec3) {
    points.iter().fold(
        (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
        |(lo, hi), &p| (lo.min(p), hi.max(p)),
    )
}

/// A uniform grid over the display triangles' bounding boxes: each cell lists the triangles
/// whose box meets it.
#[derive(Debug, Default)]
pub(crate) struct Grid {
    origin: DVec3,
    cell: f64,
    cells: HashMap<[i64; 3], Vec<u32>>,
}

impl Grid {
    /// Cells about twice a typical triangle's size, so that most triangles sit in a few cells.
    pub(crate) fn new<T>(sources: &[T], corners: impl Fn(&T) -> [DVec3; 3]) -> Grid {
        if sources.is_empty() {
            return Grid::default();
        }
        let area: f64 = sources
            .iter()
            .map(|s| {
                let c = corners(s);
                0.5 * (c[1] - c[0]).cross(c[2] - c[0]).length()
            })
            .sum();
        let (lo, hi) = sources.iter().map(|s| bounds(&corners(s))).fold(
            (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
            |(a, b), (l, h)| (a.min(l), b.max(h)),
        );
        let extent = (hi - lo).max_element().max(f64::MIN_POSITIVE);
        // No coarser than 1/4096 of the extent per cell and no finer than the typical triangle.
        let cell = (2.0 * (area / sources.len() as f64).sqrt()).max(extent / 4096.0);
        let mut grid = Grid {
            origin: lo,
            cell,
            cells: HashMap::new(),
        };
        for (k, s) in sources.iter().enumerate() {
            let (l, h) = bounds(&corners(s));
            let (l, h) = (grid.key(l), grid.key(h));
            for x in l[0]..=h[0] {
                for y in l[1]..=h[1] {
                    for z in l[2]..=h[2] {
                        grid.cells.entry([x, y, z]).or_default().push(k as u32);
                    }
                }
            }
        }
        grid
    }

    fn key(&self, p: DVec3) -> [i64; 3] {
        ((p - self.origin) / self.cell)
            .floor()
            .as_i64vec3()
            .to_array()
    }

    /// The triangles whose boxes may meet the box `lo..hi`, each once, in ascending order.
    pub(crate) fn candidates(&self, lo: DVec3, hi: DVec3) -> Vec<u32> {
        if self.cells.is_empty() {
            return Vec::new();
        }
        let (l, h) = (self.key(lo), self.key(hi));
        let span = (0..3).map(|k| (h[k] - l[k] + 1) as u128).product::<u128>();
        let mut out: Vec<u32> = if span > self.cells.len() as u128 {
            self.cells
                .iter()
                .filter(|(key, _)| (0..3).all(|k| (l[k]..=h[k]).contains(&key[k])))
                .flat_map(|(_, v)| v.iter().copied())
                .collect()
        } else {
            let mut out = Vec::new();
            for x in l[0]..=h[0] {
                for y in l[1]..=h[1] {
                    for z in l[2]..=h[2] {
                        if let Some(v) = self.cells.get(&[x, y, z]) {
                            out.extend_from_slice(v);
                        }
                    }
                }
            }
            out
        };
        out.sort_unstable();
        out.dedup();
        out
    }
}
