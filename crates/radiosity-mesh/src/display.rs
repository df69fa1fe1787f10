//! The display triangulation: every leaf element as triangles that include the vertices its
//! neighbours' refinement put on its edges, so that the mesh has no T-vertex and Gouraud
//! interpolation is continuous.

use glam::DVec3;
use radiosity_geom::triangle_area;

use crate::ids::{ElementId, VertexId};
use crate::mesh::{Mesh, edge_key};

/// Triangles for display (and for ray casting), each tagged with the leaf element it covers.
///
/// Conforming: two triangles that share an edge share both its vertices, inside every welded
/// surface, before and after refinement. Triangles wind counter-clockwise seen from the front.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct DisplayMesh {
    /// Vertex ids into [`Mesh::positions`] and [`Mesh::vertex_normals`].
    pub triangles: Vec<[VertexId; 3]>,
    /// The leaf element each triangle belongs to.
    pub triangle_element: Vec<ElementId>,
}

/// A vertex of an element's boundary ring; `straight` when it lies inside one of the
/// element's edges (put there by a neighbour's split), so that no triangle may have it as the
/// apex of a zero-area corner.
#[derive(Clone, Copy, Debug)]
struct RingVertex {
    id: VertexId,
    straight: bool,
}

impl Mesh {
    /// The conforming display triangulation of the current leaves, in [`Mesh::leaves`] order.
    /// An unrefined quad gives two triangles, a triangle one; an element with `k` vertices
    /// from neighbours on its edges gives `k` more.
    pub fn display(&self) -> DisplayMesh {
        let mut out = DisplayMesh {
            triangles: Vec::with_capacity(2 * self.leaves.len()),
            triangle_element: Vec::with_capacity(2 * self.leaves.len()),
        };
        let mut ring = Vec::with_capacity(16);
        for &e in &self.leaves {
            self.element_ring(e, &mut ring);
            let before = out.triangles.len();
            triangulate_ring(&self.positions, &mut ring, &mut out.triangles);
            out.triangle_element
                .extend(std::iter::repeat_n(e, out.triangles.len() - before));
        }
        out
    }

    /// The element's corners with the hanging vertices of its edges, counter-clockwise.
    fn element_ring(&self, e: ElementId, ring: &mut Vec<RingVertex>) {
        ring.clear();
        let v = self.element_vertices(e);
        for k in 0..v.len() {
            ring.push(RingVertex {
                id: v[k],
                straight: false,
            });
            if !self.midpoints.is_empty() {
                self.push_hanging(v[k], v[(k + 1) % v.len()], ring);
            }
        }
    }

    /// Pushes the vertices strictly inside edge `a`→`b`, in order from `a`.
    fn push_hanging(&self, a: VertexId, b: VertexId, ring: &mut Vec<RingVertex>) {
        let marked = |v: VertexId| self.split_endpoint.get(v.index()).copied().unwrap_or(false);
        if !(marked(a) && marked(b)) {
            return;
        }
        if let Some(&m) = self.midpoints.get(&edge_key(a, b)) {
            self.push_hanging(a, m, ring);
            ring.push(RingVertex {
                id: m,
                straight: true,
            });
            self.push_hanging(m, b, ring);
        }
    }
}

/// Triangle quality: 4√3·area / Σ side², 1 for equilateral, 0 for degenerate.
fn quality(a: DVec3, b: DVec3, c: DVec3) -> f64 {
    let area = triangle_area(a, b, c);
    let sum = (b - a).length_squared() + (c - b).length_squared() + (a - c).length_squared();
    if sum > 0.0 {
        4.0 * 3f64.sqrt() * area / sum
    } else {
        0.0
    }
}

/// Triangulates a convex ring without new vertices and without zero-area triangles.
///
/// Ear clipping restricted to corners: a straight vertex is never an ear tip. While straight
/// vertices remain, only a corner next to one is clipped; its straight neighbour then becomes
/// a corner, so at least three corners always remain and the last triangle is proper. Among
/// the allowed ears the best-shaped is clipped (ties to the lowest ring position).
fn triangulate_ring(
    positions: &[glam::Vec3],
    ring: &mut Vec<RingVertex>,
    out: &mut Vec<[VertexId; 3]>,
) {
    let p = |v: RingVertex| positions[v.id.index()].as_dvec3();
    if ring.len() == 4 && ring.iter().all(|v| !v.straight) {
        // The common case, an unsplit quad: the diagonal whose smaller triangle is larger
        // (so a quad with a 180° corner still gives two proper triangles), then the shorter.
        let [a, b, c, d] = [ring[0], ring[1], ring[2], ring[3]];
        let area = |x, y, z| triangle_area(p(x), p(y), p(z));
        let score02 = area(a, b, c).min(area(a, c, d));
        let score13 = area(b, c, d).min(area(b, d, a));
        let longer02 = p(a).distance_squared(p(c)) > p(b).distance_squared(p(d));
        if score13 > score02 * (1.0 + 1e-9) || (score13 >= score02 * (1.0 - 1e-9) && longer02) {
            out.push([b.id, c.id, d.id]);
            out.push([b.id, d.id, a.id]);
        } else {
            out.push([a.id, b.id, c.id]);
            out.push([a.id, c.id, d.id]);
        }
        return;
    }
    while ring.len() > 3 {
        let n = ring.len();
        let any_straight = ring.iter().any(|v| v.straight);
        let mut best: Option<(f64, usize)> = None;
        for k in 0..n {
            let (prev, here, next) = (ring[(k + n - 1) % n], ring[k], ring[(k + 1) % n]);
            if here.straight || (any_straight && !prev.straight && !next.straight) {
                continue;
            }
            let q = quality(p(prev), p(here), p(next));
            if best.is_none_or(|(bq, _)| q > bq) {
                best = Some((q, k));
            }
        }
        // A convex ring with at least three corners always has an allowed ear.
        let Some((_, k)) = best else { break };
        let (kp, kn) = ((k + n - 1) % n, (k + 1) % n);
        out.push([ring[kp].id, ring[k].id, ring[kn].id]);
        ring[kp].straight = false;
        ring[kn].straight = false;
        ring.remove(k);
    }
    if ring.len() == 3 {
        out.push([ring[0].id, ring[1].id, ring[2].id]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    fn ring(ids: &[(u32, bool)]) -> Vec<RingVertex> {
        ids.iter()
            .map(|&(i, straight)| RingVertex {
                id: VertexId(i),
                straight,
            })
            .collect()
    }

    fn signed_areas(positions: &[Vec3], tris: &[[VertexId; 3]]) -> Vec<f32> {
        tris.iter()
            .map(|t| {
                let [a, b, c] = t.map(|v| positions[v.index()]);
                0.5 * (b - a).cross(c - a).z
            })
            .collect()
    }

    #[test]
    fn a_triangle_with_a_vertex_on_every_edge_gives_four_proper_triangles() {
        // Corners 0, 2, 4; midpoints 1, 3, 5. A fan from any corner would make a zero-area
        // triangle; the restricted ear clipping must not.
        let positions = [
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(0.5, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(0.5, 0.5, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
            Vec3::new(0.0, 0.5, 0.0),
        ];
        let mut r = ring(&[
            (0, false),
            (1, true),
            (2, false),
            (3, true),
            (4, false),
            (5, true),
        ]);
        let mut out = Vec::new();
        triangulate_ring(&positions, &mut r, &mut out);
        assert_eq!(out.len(), 4);
        let areas = signed_areas(&positions, &out);
        assert!(areas.iter().all(|&a| a > 0.0), "{areas:?}");
        assert!((areas.iter().sum::<f32>() - 0.5).abs() < 1e-6);
    }

    #[test]
    fn a_quad_with_many_hanging_vertices_on_one_edge_is_fanned_without_slivers_of_zero_area() {
        // Unit square with 7 vertices on its bottom edge (three levels of neighbour splits).
        let mut positions = vec![Vec3::ZERO];
        let mut ids = vec![(0, false)];
        for k in 1..8 {
            positions.push(Vec3::new(k as f32 / 8.0, 0.0, 0.0));
            ids.push((k, true));
        }
        for p in [
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(1.0, 1.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
        ] {
            ids.push((positions.len() as u32, false));
            positions.push(p);
        }
        let mut r = ring(&ids);
        let mut out = Vec::new();
        triangulate_ring(&positions, &mut r, &mut out);
        assert_eq!(out.len(), ids.len() - 2);
        let areas = signed_areas(&positions, &out);
        assert!(areas.iter().all(|&a| a > 1e-4), "{areas:?}");
        assert!((areas.iter().sum::<f32>() - 1.0).abs() < 1e-6);
    }
}
