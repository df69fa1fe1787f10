//! Patch and element sizes: the defaults derived from the scene's area, the search that meets
//! a target element count, and the exact counts and memory a size choice produces.

use radiosity_scene::MeshSettings;

use crate::error::{Error, Result};
use crate::mesh::{BYTES_PER_ELEMENT, BYTES_PER_PATCH, BYTES_PER_VERTEX};
use crate::topology::{Piece, Topology};

/// Patch and element sizes, resolved from [`MeshSettings`] by [`Mesher::resolve_sizes`]
/// (or [`MeshSizes::resolve`]).
///
/// [`Mesher::resolve_sizes`]: crate::Mesher::resolve_sizes
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeshSizes {
    /// Largest patch (shooter) edge, scene units.
    pub patch_size: f32,
    /// Largest element (receiver) edge, scene units. Taken as at most `patch_size`.
    pub element_size: f32,
    /// [`Mesh::refine`](crate::Mesh::refine) does not make elements with a longest edge below
    /// this, scene units.
    pub min_element_size: f32,
}

impl MeshSizes {
    /// The default patch size in element sizes (so about 25 elements per patch).
    pub const ELEMENTS_PER_PATCH_EDGE: f32 = 5.0;
    /// The default element size is [`DEFAULT_SIZE_FACTOR`](Self::DEFAULT_SIZE_FACTOR) times
    /// the edge of a square of 1/this of the scene's total area.
    pub const DEFAULT_ELEMENTS: f64 = 10_000.0;
    /// Lengthens the default element size to absorb the rounding up of divisions (a wall 556
    /// long at 13.9 gets 41 elements, not 40; a block face 165 wide 12, not 11.9), calibrated
    /// on the Cornell box: 418 patches and 10,398 elements.
    pub const DEFAULT_SIZE_FACTOR: f64 = 1.3;
    /// Refinement goes at most this many halvings below the element size by default.
    pub const DEFAULT_REFINE_LEVELS: u32 = 3;

    /// Resolves `settings` for `scene`. Builds the scene's welding once; to also mesh, call
    /// [`Mesher::resolve_sizes`](crate::Mesher::resolve_sizes) and reuse the [`Mesher`](crate::Mesher).
    pub fn resolve(scene: &radiosity_scene::Scene, settings: &MeshSettings) -> Result<Self> {
        crate::Mesher::new(scene, settings)?.resolve_sizes()
    }

    /// Checks that every size is a finite positive number.
    pub fn validate(&self) -> Result<()> {
        for (name, value) in [
            ("patch_size", self.patch_size),
            ("element_size", self.element_size),
            ("min_element_size", self.min_element_size),
        ] {
            check_size(name, value)?;
        }
        Ok(())
    }
}

fn check_size(name: &'static str, value: f32) -> Result<()> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(Error::InvalidSize { name, value })
    }
}

/// What meshing with given sizes produces, computed exactly before anything is allocated.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MeshEstimate {
    /// Patches.
    pub n_patches: u128,
    /// Elements.
    pub n_elements: u128,
    /// Vertices.
    pub n_vertices: u128,
    /// Heap bytes of the finished [`Mesh`](crate::Mesh).
    pub bytes: u128,
}

/// Divisions of one class: patches along it and elements along each patch.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Divisions {
    pub(crate) patches: u128,
    pub(crate) elements_per_patch: u128,
}

impl Divisions {
    pub(crate) fn elements(self) -> u128 {
        self.patches.saturating_mul(self.elements_per_patch)
    }
}

/// Divisions of a length into pieces no longer than `size`, at least 1. The tiny slack keeps
/// a size that divides the length exactly (0.25 on 1.0) from gaining a division to f32
/// rounding; the pieces may then exceed the size by one part in 10⁶.
/// Capped at 10¹⁵ so that products of counts stay far inside `u128`.
fn divisions(length: f64, size: f64) -> u128 {
    let x = length / size;
    if x.is_nan() {
        return 1;
    }
    (x * (1.0 - 1e-6)).ceil().clamp(1.0, 1e15) as u128
}

impl Topology {
    /// Divisions of every class for these sizes.
    pub(crate) fn class_divisions(&self, sizes: &MeshSizes) -> Vec<Divisions> {
        let ps = f64::from(sizes.patch_size);
        let es = f64::from(sizes.element_size.min(sizes.patch_size));
        self.class_max_length
            .iter()
            .map(|&length| {
                let patches = divisions(length, ps);
                let elements_per_patch = divisions(length / patches as f64, es);
                Divisions {
                    patches,
                    elements_per_patch,
                }
            })
            .collect()
    }

    /// Exact counts (and bytes) of the mesh these sizes give.
    pub(crate) fn estimate(&self, sizes: &MeshSizes) -> MeshEstimate {
        let div = self.class_divisions(sizes);
        let mut n_patches = 0u128;
        let mut n_elements = 0u128;
        // Corner vertices, then the inner vertices of each edge run, then piece interiors.
        let mut n_vertices = self.corner_positions.len() as u128;
        for edge in &self.edges {
            n_vertices = n_vertices.saturating_add(div[edge.class as usize].elements() - 1);
        }
        for piece in &self.pieces {
            let c = piece_counts(piece, self, &div);
            n_patches = n_patches.saturating_add(c.patches);
            n_elements = n_elements.saturating_add(c.elements);
            n_vertices = n_vertices.saturating_add(c.interior_vertices);
        }
        let bytes = n_elements
            .saturating_mul(BYTES_PER_ELEMENT as u128)
            .saturating_add(n_vertices.saturating_mul(BYTES_PER_VERTEX as u128))
            .saturating_add(n_patches.saturating_mul(BYTES_PER_PATCH as u128));
        MeshEstimate {
            n_patches,
            n_elements,
            n_vertices,
            bytes,
        }
    }

    /// The sizes `settings` ask for: explicit sizes win, then a target element count, then
    /// the defaults derived from the scene's total area.
    pub(crate) fn resolve(&self, settings: &MeshSettings) -> Result<MeshSizes> {
        if let Some(size) = settings.patch_size {
            check_size("patch_size", size)?;
        }
        if let Some(size) = settings.element_size {
            check_size("element_size", size)?;
        }
        let default_element = self.default_element_size();
        let default_patch = default_element * MeshSizes::ELEMENTS_PER_PATCH_EDGE;
        let with_min = |patch_size: f32, element_size: f32| {
            let element_size = element_size.min(patch_size);
            let sizes = MeshSizes {
                patch_size,
                element_size,
                min_element_size: element_size / (1u32 << MeshSizes::DEFAULT_REFINE_LEVELS) as f32,
            };
            sizes.validate().map(|()| sizes)
        };
        match (
            settings.patch_size,
            settings.element_size,
            settings.elements,
        ) {
            (patch, Some(element), _) => {
                with_min(patch.unwrap_or(default_patch.max(element)), element)
            }
            (patch, None, Some(target)) => {
                let element = self.search_element_size(target, patch, default_patch)?;
                with_min(
                    patch.unwrap_or(target_patch_size(element, default_patch)),
                    element,
                )
            }
            (Some(patch), None, None) => with_min(patch, default_element.min(patch)),
            (None, None, None) => with_min(default_patch, default_element),
        }
    }

    /// The default element size, `1.3·sqrt(area / 10,000)`.
    fn default_element_size(&self) -> f32 {
        (MeshSizes::DEFAULT_SIZE_FACTOR * (self.total_area / MeshSizes::DEFAULT_ELEMENTS).sqrt())
            as f32
    }

    /// The element size whose count is nearest `target`, by bisection on a log scale (the count
    /// falls as the size grows). Fails when the nearest count is not within 25%.
    fn search_element_size(
        &self,
        target: u32,
        patch: Option<f32>,
        default_patch: f32,
    ) -> Result<f32> {
        if target == 0 {
            return Err(Error::ZeroElementTarget);
        }
        let count = |element: f64| -> u128 {
            let element = element as f32;
            let sizes = MeshSizes {
                patch_size: patch.unwrap_or(target_patch_size(element, default_patch)),
                element_size: element,
                min_element_size: element,
            };
            self.estimate(&sizes).n_elements
        };
        let target_f = f64::from(target);
        let mut best: Option<(f64, f64, u128)> = None; // (|log ratio|, size, count)
        let mut consider = |size: f64, n: u128| {
            let miss = (n.max(1) as f64 / target_f).ln().abs();
            if best.is_none_or(|(m, _, _)| miss < m) {
                best = Some((miss, size, n));
            }
        };
        // Bracket: `small` gives at least the target, `large` at most.
        let mut small = (self.total_area / target_f).sqrt().max(f64::MIN_POSITIVE);
        let mut large = small;
        let longest = self.class_max_length.iter().copied().fold(0.0, f64::max);
        for _ in 0..200 {
            let n = count(small);
            consider(small, n);
            if n >= u128::from(target) || small < 1e-30 {
                break;
            }
            small *= 0.5;
        }
        for _ in 0..200 {
            let n = count(large);
            consider(large, n);
            if n <= u128::from(target) || large > 4.0 * longest {
                break;
            }
            large *= 2.0;
        }
        for _ in 0..60 {
            let mid = (small * large).sqrt();
            let n = count(mid);
            consider(mid, n);
            if n > u128::from(target) {
                small = mid;
            } else {
                large = mid;
            }
            if large / small < 1.0 + 1e-7 {
                break;
            }
        }
        let (miss, size, nearest) = best.unwrap_or((f64::INFINITY, small, 0));
        if miss > (1.25f64).ln() || (nearest as f64) < 0.75 * target_f {
            return Err(Error::ElementTargetUnreachable {
                target,
                nearest: u64::try_from(nearest).unwrap_or(u64::MAX),
            });
        }
        Ok(size as f32)
    }
}

/// Counts of one piece for the given class divisions.
#[derive(Clone, Copy, Debug)]
pub(crate) struct PieceCounts {
    pub(crate) patches: u128,
    pub(crate) elements: u128,
    pub(crate) interior_vertices: u128,
}

pub(crate) fn piece_counts(piece: &Piece, topo: &Topology, div: &[Divisions]) -> PieceCounts {
    let d = |k: usize| div[topo.edges[piece.edges[k] as usize].class as usize];
    if piece.n_corners == 4 {
        let (u, v) = (d(0), d(1));
        let (nu, nv) = (u.elements(), v.elements());
        PieceCounts {
            patches: u.patches.saturating_mul(v.patches),
            elements: nu.saturating_mul(nv),
            interior_vertices: (nu - 1).saturating_mul(nv - 1),
        }
    } else {
        let t = d(0);
        let n = t.elements();
        PieceCounts {
            patches: t.patches.saturating_mul(t.patches),
            elements: n.saturating_mul(n),
            interior_vertices: (n.saturating_sub(1)).saturating_mul(n.saturating_sub(2)) / 2,
        }
    }
}

/// The patch size for an element count target: [`MeshSizes::ELEMENTS_PER_PATCH_EDGE`] elements,
/// but never smaller than the default patch. Finer elements then resolve more detail while the
/// shooters stay as many as at the default size: a solve's shots grow with its patches and
/// each shot's work with its elements, so the time grows as the element count, not its square.
/// A strong shot from a patch large against its distance to what it lights still splits into
/// several eyes (`HemicubeParams::eyes`), so direct shadows keep their shape.
fn target_patch_size(element: f32, default_patch: f32) -> f32 {
    (element * MeshSizes::ELEMENTS_PER_PATCH_EDGE).max(default_patch)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_multiples_do_not_gain_a_division() {
        assert_eq!(divisions(1.0, 0.25), 4);
        assert_eq!(divisions(f64::from(0.3f32 * 10.0), f64::from(0.1f32)), 30);
        assert_eq!(divisions(1.0, 0.2499), 5);
        assert_eq!(divisions(1e-9, 1.0), 1);
        assert_eq!(divisions(f64::NAN, 1.0), 1);
        assert_eq!(divisions(1.0, 0.0), 1_000_000_000_000_000);
    }
}
