//! Radiosity at the vertices of a mesh's display triangulation, from the radiosity of its leaf
//! elements (for Gouraud shading and vertex-colour bakes).
//!
//! A vertex takes the area-weighted mean radiosity of the leaf elements around it. The mesher
//! never shares a vertex across a crease or a material boundary, so the mean stays within one
//! smooth surface. At a surface's boundary the mean is biased towards the interior (all the
//! elements lie on one side), so by default boundary vertices are extrapolated instead, in
//! the manner of 2·B_element − B_interior clamped at 0 (Cohen & Wallace 1993): from each
//! element around the vertex along a least-squares gradient of its neighbourhood, which is
//! that rule on a regular grid and stays defined on any mesh. On a regular grid both rules
//! reproduce a linear field exactly inside; only the extrapolation does at the boundary.
//! Against the closed form of a floor under a point light (`tests/vertex_radiosity.rs` of
//! this crate), extrapolation is the closer of the two.

use glam::DVec3;
use radiosity_mesh::{DisplayMesh, ElementId, Mesh, VertexId};

/// How vertices on a surface's boundary get their radiosity.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Boundary {
    /// The area-weighted mean of the elements around the vertex, as inside.
    Mean,
    /// Linear extrapolation from each element around the vertex, B_e + ∇B·(x_v − c_e), clamped
    /// at 0 and averaged by area, with ∇B the least-squares gradient over the elements that
    /// share a vertex with e. On a regular grid this is 2·B_element − B_interior with
    /// B_interior the value at the corner opposite the vertex. The default (measured closer).
    #[default]
    Extrapolate,
}

/// Vertex radiosity over a mesh's display triangulation, W·m⁻² per channel, indexed by
/// [`VertexId`]. `leaf_radiosity` is in [`Mesh::leaves`] order. Vertices no leaf touches
/// get zero.
pub fn vertex_radiosity(
    mesh: &Mesh,
    display: &DisplayMesh,
    leaf_radiosity: &[DVec3],
    boundary: Boundary,
) -> Vec<DVec3> {
    vertex_layers(mesh, display, leaf_radiosity, &[], boundary).0
}

/// [`vertex_radiosity`] of the total `leaf_radiosity` and, in the same pass, of each of
/// `layers` (leaf fields summing to the total, such as light groups'): the mean inside is
/// linear, and at the boundary each element's extrapolation of the layers is clamped at 0 and
/// rescaled to sum to the total's (clamped) extrapolation, so that the layers' vertex values
/// are never negative and sum to the total's.
pub(crate) fn vertex_layers(
    mesh: &Mesh,
    display: &DisplayMesh,
    leaf_radiosity: &[DVec3],
    layers: &[Vec<DVec3>],
    boundary: Boundary,
) -> (Vec<DVec3>, Vec<Vec<DVec3>>) {
    let n = mesh.n_vertices();
    let rings = element_rings(mesh, display);
    let leaf_index = leaf_index(mesh);
    let areas = mesh.element_areas();
    // The area-weighted mean of the elements around each vertex, summed into the array it is
    // returned in (and the boundary's values are written over it below), as each such array
    // counts in a bake's peak memory (docs/performance.md#design-notes-radiosity-display).
    let mut mean = vec![DVec3::ZERO; n];
    let mut layer_mean = vec![vec![DVec3::ZERO; n]; layers.len()];
    let mut weight = vec![0.0f64; n];
    for (e, ring) in rings.iter() {
        let a = f64::from(areas[e.index()]);
        let leaf = leaf_index[e.index()] as usize;
        let b = leaf_radiosity[leaf];
        for v in ring {
            mean[v.index()] += b * a;
            weight[v.index()] += a;
            for (m, layer) in layer_mean.iter_mut().zip(layers) {
                m[v.index()] += layer[leaf] * a;
            }
        }
    }
    for field in std::iter::once(&mut mean).chain(layer_mean.iter_mut()) {
        for (s, &w) in field.iter_mut().zip(&weight) {
            *s = if w > 0.0 { *s / w } else { DVec3::ZERO };
        }
    }
    if boundary == Boundary::Mean {
        return (mean, layer_mean);
    }
    let on_boundary = boundary_vertices(n, display);
    // Elements around each vertex, to find an element's neighbours (those sharing a vertex).
    let around = Rows::from_pairs(
        n,
        rings
            .iter()
            .enumerate()
            .flat_map(|(r, (_, ring))| ring.iter().map(move |v| (v.index(), r as u32))),
    );
    let centres = mesh.element_centres();
    let normals = mesh.element_normals();
    let mut sum = vec![DVec3::ZERO; n];
    let mut layer_sum = vec![vec![DVec3::ZERO; n]; layers.len()];
    let (mut layer_b, mut layer_rhs) = (vec![DVec3::ZERO; layers.len()], Vec::new());
    let mut layer_value = vec![DVec3::ZERO; layers.len()];
    weight.fill(0.0);
    let mut neighbours: Vec<u32> = Vec::new();
    for (r, (e, ring)) in rings.iter().enumerate() {
        if !ring.iter().any(|v| on_boundary[v.index()]) {
            continue;
        }
        neighbours.clear();
        for v in ring {
            neighbours.extend(around.row(v.index()));
        }
        neighbours.sort_unstable();
        neighbours.dedup();
        let c = centres[e.index()].as_dvec3();
        let b = leaf_radiosity[leaf_index[e.index()] as usize];
        for (lb, layer) in layer_b.iter_mut().zip(layers) {
            *lb = layer[leaf_index[e.index()] as usize];
        }
        layer_rhs.clear();
        layer_rhs.resize(layers.len(), [DVec3::ZERO; 2]);
        let (t1, t2) = normals[e.index()].as_dvec3().any_orthonormal_pair();
        // Weighted least squares for the gradient g in the element's plane:
        // min Σ A_k (B_k − B_e − g·d_k)², d_k the tangent offset of neighbour k's centre.
        let (mut m, mut rhs) = ([[0.0f64; 2]; 2], [DVec3::ZERO; 2]);
        for &k in neighbours.iter().filter(|&&k| k as usize != r) {
            let ek = rings.element(k as usize);
            let d = centres[ek.index()].as_dvec3() - c;
            let d = [d.dot(t1), d.dot(t2)];
            let w = f64::from(areas[ek.index()]);
            let k_leaf = leaf_index[ek.index()] as usize;
            let db = leaf_radiosity[k_leaf] - b;
            for i in 0..2 {
                for j in 0..2 {
                    m[i][j] += w * d[i] * d[j];
                }
                rhs[i] += db * (w * d[i]);
                for ((r, layer), lb) in layer_rhs.iter_mut().zip(layers).zip(&layer_b) {
                    r[i] += (layer[k_leaf] - *lb) * (w * d[i]);
                }
            }
        }
        // A small ridge keeps one-element-wide strips (collinear centres) solvable: the
        // gradient across the strip is then zero.
        let ridge = 1e-9 * (m[0][0] + m[1][1]) + f64::MIN_POSITIVE;
        m[0][0] += ridge;
        m[1][1] += ridge;
        let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
        let gradient = |rhs: &[DVec3; 2]| {
            [
                (rhs[0] * m[1][1] - rhs[1] * m[0][1]) / det,
                (rhs[1] * m[0][0] - rhs[0] * m[1][0]) / det,
            ]
        };
        let g = gradient(&rhs);
        let layer_g: Vec<[DVec3; 2]> = layer_rhs.iter().map(gradient).collect();
        let a = f64::from(areas[e.index()]);
        for v in ring.iter().filter(|v| on_boundary[v.index()]) {
            let d = mesh.positions()[v.index()].as_dvec3() - c;
            let extrapolated = (b + g[0] * d.dot(t1) + g[1] * d.dot(t2)).max(DVec3::ZERO);
            sum[v.index()] += extrapolated * a;
            weight[v.index()] += a;
            if layers.is_empty() {
                continue;
            }
            let mut positive = DVec3::ZERO;
            for ((value, lb), lg) in layer_value.iter_mut().zip(&layer_b).zip(&layer_g) {
                *value = (*lb + lg[0] * d.dot(t1) + lg[1] * d.dot(t2)).max(DVec3::ZERO);
                positive += *value;
            }
            let scale = DVec3::select(
                positive.cmpgt(DVec3::ZERO),
                extrapolated / positive.max(DVec3::splat(f64::MIN_POSITIVE)),
                DVec3::ZERO,
            );
            for (s, value) in layer_sum.iter_mut().zip(&layer_value) {
                s[v.index()] += *value * scale * a;
            }
        }
    }
    for v in 0..n {
        if on_boundary[v] && weight[v] > 0.0 {
            mean[v] = sum[v] / weight[v];
            for (m, s) in layer_mean.iter_mut().zip(&layer_sum) {
                m[v] = s[v] / weight[v];
            }
        }
    }
    (mean, layer_mean)
}

/// Position of every leaf in [`Mesh::leaves`], by element id (`u32::MAX` for split parents).
pub(crate) fn leaf_index(mesh: &Mesh) -> Vec<u32> {
    let mut index = vec![u32::MAX; mesh.n_elements()];
    for (k, e) in mesh.leaves().iter().enumerate() {
        index[e.index()] = k as u32;
    }
    index
}

/// Each leaf with the vertices of its display triangles (its corners and the vertices its
/// neighbours' refinement put on its edges), each once: in compressed rows, as a Vec per leaf
/// costs more than its vertices (docs/performance.md#design-notes-radiosity-display).
struct Rings {
    elements: Vec<ElementId>,
    vertices: Rows<VertexId>,
}

impl Rings {
    fn element(&self, r: usize) -> ElementId {
        self.elements[r]
    }

    fn iter(&self) -> impl Iterator<Item = (ElementId, &[VertexId])> + Clone {
        self.elements
            .iter()
            .enumerate()
            .map(|(r, &e)| (e, self.vertices.row(r)))
    }
}

fn element_rings(mesh: &Mesh, display: &DisplayMesh) -> Rings {
    let mut rings = Rings {
        elements: Vec::with_capacity(mesh.n_leaves()),
        vertices: Rows::with_capacity(mesh.n_leaves(), 4 * mesh.n_leaves()),
    };
    for (t, &e) in display.triangles.iter().zip(&display.triangle_element) {
        if rings.elements.last() != Some(&e) {
            rings.vertices.start_row();
            rings.elements.push(e);
        }
        for v in t {
            rings.vertices.push_new(*v);
        }
    }
    rings
}

/// Lists per index in compressed rows: `row(k)` is `items[offsets[k]..offsets[k + 1]]`.
struct Rows<T> {
    offsets: Vec<u32>,
    items: Vec<T>,
}

impl<T: Copy + PartialEq> Rows<T> {
    /// No rows yet, with room for `rows` rows of `items` items in all.
    fn with_capacity(rows: usize, items: usize) -> Self {
        let mut offsets = Vec::with_capacity(rows + 1);
        offsets.push(0);
        Self {
            offsets,
            items: Vec::with_capacity(items),
        }
    }

    /// Starts a new, empty last row.
    fn start_row(&mut self) {
        self.offsets.push(self.items.len() as u32);
    }

    /// Adds `item` to the last row unless it is in it already.
    fn push_new(&mut self, item: T) {
        let start = self.offsets[self.offsets.len() - 2] as usize;
        if !self.items[start..].contains(&item) {
            self.items.push(item);
            *self.offsets.last_mut().expect("a row was started") += 1;
        }
    }

    fn row(&self, k: usize) -> &[T] {
        &self.items[self.offsets[k] as usize..self.offsets[k + 1] as usize]
    }
}

impl Rows<u32> {
    /// Rows `0..n` from (row, item) pairs, each row's items in the pairs' order.
    fn from_pairs<I: Iterator<Item = (usize, u32)> + Clone>(n: usize, pairs: I) -> Self {
        let mut offsets = vec![0u32; n + 1];
        for (row, _) in pairs.clone() {
            offsets[row + 1] += 1;
        }
        for k in 0..n {
            offsets[k + 1] += offsets[k];
        }
        let mut fill = offsets.clone();
        let mut items = vec![0u32; offsets[n] as usize];
        for (row, item) in pairs {
            items[fill[row] as usize] = item;
            fill[row] += 1;
        }
        Self { offsets, items }
    }
}

/// Whether each vertex lies on a surface boundary: on an edge that only one display triangle
/// uses. The display mesh is conforming, so inside a welded surface every edge has two.
fn boundary_vertices(n_vertices: usize, display: &DisplayMesh) -> Vec<bool> {
    // The triangles around each vertex, in compressed rows (less memory than a sorted list of
    // every triangle's edges, see docs/performance.md#design-notes-radiosity-display): an edge
    // (a, b) is used by the triangles in both a's and b's rows.
    let around = Rows::from_pairs(
        n_vertices,
        display
            .triangles
            .iter()
            .enumerate()
            .flat_map(|(t, tri)| tri.iter().map(move |v| (v.index(), t as u32))),
    );
    let mut on_boundary = vec![false; n_vertices];
    for tri in &display.triangles {
        for k in 0..3 {
            let (a, b) = (tri[k], tri[(k + 1) % 3]);
            let users = around
                .row(a.index())
                .iter()
                .filter(|&&t| display.triangles[t as usize].contains(&b))
                .count();
            if users == 1 {
                on_boundary[a.index()] = true;
                on_boundary[b.index()] = true;
            }
        }
    }
    on_boundary
}
