//! Adaptive refinement: splitting leaf elements into four children, sharing the new edge
//! midpoints with the neighbours across each edge.

use glam::Vec3;
use radiosity_scene::Rgb;

use crate::build::polygon_geometry;
use crate::error::{Error, Result};
use crate::ids::{ElementId, VertexId};
use crate::mesh::{Mesh, edge_key};
use crate::texture::Texturing;

/// What one call to [`Mesh::refine`] did.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Refinement {
    /// Elements that were split, in request order; their children are
    /// [`Mesh::element_children`].
    pub split: Vec<ElementId>,
    /// The new leaf elements, four per split element, in id order. The solver gathers for
    /// these from the patches already shot.
    pub new_elements: Vec<ElementId>,
    /// Requested elements left alone because their children would have a longest edge below
    /// [`Mesh::min_element_size`].
    pub too_small: Vec<ElementId>,
    /// Requested elements that were already split (or listed twice).
    pub not_leaf: Vec<ElementId>,
}

impl Mesh {
    /// The smallest longest-edge refinement may produce, scene units.
    pub fn min_element_size(&self) -> f32 {
        self.sizes.min_element_size
    }

    /// Sets the smallest longest-edge refinement may produce.
    pub fn set_min_element_size(&mut self, size: f32) -> Result<()> {
        if !(size.is_finite() && size > 0.0) {
            return Err(Error::InvalidSize {
                name: "min_element_size",
                value: size,
            });
        }
        self.sizes.min_element_size = size;
        Ok(())
    }

    /// Longest edge of element `e`, scene units.
    pub fn element_longest_edge(&self, e: ElementId) -> f32 {
        let v = self.element_vertices(e);
        (0..v.len())
            .map(|k| {
                self.positions[v[k].index()].distance(self.positions[v[(k + 1) % v.len()].index()])
            })
            .fold(0.0, f32::max)
    }

    /// Splits each listed leaf into four: a quad at its edge midpoints and centre, a triangle
    /// at its edge midpoints. Midpoints are shared with the neighbour across each edge (the
    /// same vertex when the neighbour splits later), and the [display](Mesh::display)
    /// triangulation includes them in unsplit neighbours, so the mesh stays conforming.
    /// Parents keep their ids and data; children are appended. Elements whose children would
    /// be smaller than [`Mesh::min_element_size`] and elements already split are skipped and
    /// reported. An unknown id is an error, and then nothing is changed.
    pub fn refine(&mut self, elements: &[ElementId]) -> Result<Refinement> {
        if let Some(&bad) = elements.iter().find(|e| e.index() >= self.n_elements()) {
            return Err(Error::UnknownElement {
                element: bad,
                n_elements: self.n_elements(),
            });
        }
        let limit = u128::from(u32::MAX - 1);
        let n_elements = self.n_elements() as u128 + 4 * elements.len() as u128;
        let n_vertices = self.n_vertices() as u128 + 5 * elements.len() as u128;
        if n_elements > limit || n_vertices > limit {
            return Err(Error::TooLarge {
                n_elements,
                n_vertices,
                bytes: n_elements * crate::mesh::BYTES_PER_ELEMENT as u128
                    + n_vertices * crate::mesh::BYTES_PER_VERTEX as u128,
                limit: u64::MAX,
            });
        }
        let mut report = Refinement::default();
        let min = self.sizes.min_element_size * (1.0 - 1e-6);
        for &e in elements {
            if !self.is_leaf(e) {
                report.not_leaf.push(e);
            } else if 0.5 * self.element_longest_edge(e) < min
                || self.element_level[e.index()] == u8::MAX
            {
                report.too_small.push(e);
            } else {
                let first = self.split_element(e);
                report.split.push(e);
                report
                    .new_elements
                    .extend((0..4).map(|k| ElementId(first.0 + k)));
            }
        }
        if !report.split.is_empty() {
            self.rebuild_leaves();
        }
        Ok(report)
    }

    fn add_vertex(&mut self, position: Vec3, normal: Vec3) -> VertexId {
        self.positions.push(position);
        self.vertex_normals.push(normal);
        VertexId((self.positions.len() - 1) as u32)
    }

    /// The shared midpoint of edge `a`–`b`, created on first use.
    fn midpoint(&mut self, a: VertexId, b: VertexId) -> VertexId {
        let key = edge_key(a, b);
        if let Some(&m) = self.midpoints.get(&key) {
            return m;
        }
        let (pa, pb) = (self.positions[a.index()], self.positions[b.index()]);
        let (na, nb) = (
            self.vertex_normals[a.index()],
            self.vertex_normals[b.index()],
        );
        let m = self.add_vertex(pa.midpoint(pb), (na + nb).try_normalize().unwrap_or(na));
        self.midpoints.insert(key, m);
        if self.split_endpoint.len() < self.positions.len() {
            self.split_endpoint.resize(self.positions.len(), false);
        }
        for v in [a, b] {
            self.split_endpoint[v.index()] = true;
        }
        m
    }

    /// Splits leaf `e`, returning its first child.
    fn split_element(&mut self, e: ElementId) -> ElementId {
        let v = self.element_vertices[e.index()];
        let children: [[VertexId; 4]; 4] = if v[3] == VertexId::NONE {
            let [a, b, c, _] = v;
            let (ab, bc, ca) = (
                self.midpoint(a, b),
                self.midpoint(b, c),
                self.midpoint(c, a),
            );
            let none = VertexId::NONE;
            [
                [a, ab, ca, none],
                [ab, b, bc, none],
                [ca, bc, c, none],
                [ab, bc, ca, none],
            ]
        } else {
            let [a, b, c, d] = v;
            let (ab, bc, cd, da) = (
                self.midpoint(a, b),
                self.midpoint(b, c),
                self.midpoint(c, d),
                self.midpoint(d, a),
            );
            // The bilinear centre of a planar quad is the mean of its corners.
            let p = |x: VertexId| self.positions[x.index()];
            let n = |x: VertexId| self.vertex_normals[x.index()];
            let centre = 0.25 * (p(a) + p(b) + p(c) + p(d));
            let normal = (n(a) + n(b) + n(c) + n(d)).try_normalize().unwrap_or(n(a));
            let m = self.add_vertex(centre, normal);
            [
                [a, ab, m, da],
                [ab, b, bc, m],
                [m, bc, c, cd],
                [da, m, cd, d],
            ]
        };
        let first = ElementId(self.n_elements() as u32);
        let i = e.index();
        // Children's areas from their f32 corners, scaled to add up to the parent's area
        // exactly (see `conserve_area`: the rounded midpoints lie slightly off the edges).
        let raw: [f64; 4] = children.map(|child| {
            let n = if child[3] == VertexId::NONE { 3 } else { 4 };
            let pts: Vec<Vec3> = child[..n]
                .iter()
                .map(|v| self.positions[v.index()])
                .collect();
            polygon_geometry(&pts).1
        });
        let sum: f64 = raw.iter().sum();
        let parent_area = f64::from(self.element_areas[i]);
        for (child, raw_area) in children.into_iter().zip(raw) {
            let n = if child[3] == VertexId::NONE { 3 } else { 4 };
            let mut pts = [Vec3::ZERO; 4];
            for k in 0..n {
                pts[k] = self.positions[child[k].index()];
            }
            let (centre, _) = polygon_geometry(&pts[..n]);
            let area = if sum > 0.0 {
                raw_area * parent_area / sum
            } else {
                0.25 * parent_area
            };
            self.element_vertices.push(child);
            self.element_centres.push(centre);
            self.element_areas.push(area as f32);
            self.element_normals.push(self.element_normals[i]);
            self.element_reflectance.push(self.element_reflectance[i]);
            self.element_emission.push(self.element_emission[i]);
            self.element_two_sided.push(self.element_two_sided[i]);
            self.element_patch.push(self.element_patch[i]);
            self.element_polygon.push(self.element_polygon[i]);
            self.element_object.push(self.element_object[i]);
            self.element_parent.push(e);
            self.element_first_child.push(ElementId::NONE);
            self.element_level.push(self.element_level[i] + 1);
        }
        self.element_first_child[i] = first;
        if self.texturing.is_textured(self.element_polygon[i]) {
            self.texture_children(e, first);
        }
        first
    }

    /// Gives the four children of `parent` from `first` on their own texture averages, scaled
    /// to add up to the parent's.
    fn texture_children(&mut self, parent: ElementId, first: ElementId) {
        let polygon = self.element_polygon[parent.index()];
        let mut children: [(Rgb, Rgb, f64); 4] = [(Vec3::ZERO, Vec3::ZERO, 0.0); 4];
        for (k, child) in children.iter_mut().enumerate() {
            let c = ElementId(first.0 + k as u32);
            let corners: Vec<Vec3> = self
                .element_vertices(c)
                .iter()
                .map(|v| self.positions[v.index()])
                .collect();
            let area = f64::from(self.element_areas[c.index()]);
            *child = match self.texturing.element_values(polygon, &corners) {
                Some((rho, le)) => (rho, le, area),
                None => return,
            };
        }
        let p = parent.index();
        let values = (self.element_reflectance[p], self.element_emission[p]);
        Texturing::conserve(values, f64::from(self.element_areas[p]), &mut children);
        for (k, (rho, le, _)) in children.into_iter().enumerate() {
            self.element_reflectance[first.index() + k] = rho;
            self.element_emission[first.index() + k] = le;
        }
    }

    /// Rebuilds the patch → leaves table (a counting sort by patch, ids ascending).
    fn rebuild_leaves(&mut self) {
        let n_patches = self.n_patches();
        let mut offsets = vec![0u32; n_patches + 1];
        for e in 0..self.n_elements() {
            if self.element_first_child[e] == ElementId::NONE {
                offsets[self.element_patch[e].index() + 1] += 1;
            }
        }
        for p in 0..n_patches {
            offsets[p + 1] += offsets[p];
        }
        let mut next = offsets.clone();
        let mut leaves = vec![ElementId(0); offsets[n_patches] as usize];
        for e in 0..self.n_elements() {
            if self.element_first_child[e] == ElementId::NONE {
                let slot = &mut next[self.element_patch[e].index()];
                leaves[*slot as usize] = ElementId(e as u32);
                *slot += 1;
            }
        }
        self.patch_leaf_offsets = offsets;
        self.leaves = leaves;
    }
}
