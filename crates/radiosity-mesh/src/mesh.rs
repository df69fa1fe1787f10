//! The mesh: flat per-vertex, per-element and per-patch arrays (structure of arrays) for the
//! solver's hot loops, with the element hierarchy that refinement grows.

use std::collections::HashMap;
use std::mem::size_of;

use glam::Vec3;
use radiosity_scene::{MaterialId, Rgb};

use crate::ids::{ElementId, PatchId, VertexId};
use crate::sizes::MeshSizes;
use crate::texture::Texturing;

/// A scene meshed into patches (shooters) and elements (receivers).
///
/// Every array is indexed by [`ElementId`], [`PatchId`] or [`VertexId`]. Element ids are
/// stable: [`Mesh::refine`] appends four children per split element and keeps the parent,
/// which stops being a [leaf](Mesh::is_leaf). Receivers are the leaves ([`Mesh::leaves`],
/// [`Mesh::patch_elements`]); arrays sized by [`Mesh::n_elements`] also hold split parents,
/// whose values the solver may ignore.
///
/// Units are the scene's: lengths in scene units, areas in square scene units, reflectance in
/// [0, 1) per channel, emission as emitted radiance Le in W·sr⁻¹·m⁻² (the emitted radiosity is
/// π·Le). Normals are unit and face the front side; polygons wind counter-clockwise seen
/// from the front, and so do elements and patches.
#[derive(Clone, Debug)]
pub struct Mesh {
    pub(crate) sizes: MeshSizes,

    pub(crate) positions: Vec<Vec3>,
    pub(crate) vertex_normals: Vec<Vec3>,

    pub(crate) element_vertices: Vec<[VertexId; 4]>,
    pub(crate) element_centres: Vec<Vec3>,
    pub(crate) element_normals: Vec<Vec3>,
    pub(crate) element_areas: Vec<f32>,
    pub(crate) element_reflectance: Vec<Rgb>,
    pub(crate) element_emission: Vec<Rgb>,
    pub(crate) element_two_sided: Vec<bool>,
    pub(crate) element_patch: Vec<PatchId>,
    pub(crate) element_polygon: Vec<u32>,
    pub(crate) element_object: Vec<u32>,
    pub(crate) element_parent: Vec<ElementId>,
    pub(crate) element_first_child: Vec<ElementId>,
    pub(crate) element_level: Vec<u8>,

    pub(crate) patch_centres: Vec<Vec3>,
    pub(crate) patch_normals: Vec<Vec3>,
    pub(crate) patch_areas: Vec<f32>,
    pub(crate) patch_corners: Vec<[Vec3; 4]>,
    pub(crate) patch_n_corners: Vec<u8>,
    pub(crate) patch_reflectance: Vec<Rgb>,
    pub(crate) patch_emission: Vec<Rgb>,
    pub(crate) patch_material: Vec<MaterialId>,
    pub(crate) patch_polygon: Vec<u32>,
    pub(crate) patch_object: Vec<u32>,
    /// `leaves[patch_leaf_offsets[p]..patch_leaf_offsets[p + 1]]` are patch `p`'s leaves.
    pub(crate) patch_leaf_offsets: Vec<u32>,
    pub(crate) leaves: Vec<ElementId>,

    /// Per polygon: the input polygons it holds (the second `u32::MAX` for one).
    pub(crate) polygon_inputs: Vec<[u32; 2]>,
    pub(crate) polygon_object: Vec<u32>,
    pub(crate) polygon_material: Vec<MaterialId>,
    pub(crate) polygon_area: Vec<f64>,
    /// `polygon_corners[polygon_first_corner[i]..polygon_first_corner[i + 1]]`.
    pub(crate) polygon_first_corner: Vec<u32>,
    pub(crate) polygon_corners: Vec<Vec3>,
    /// Whether the polygon edge from that corner to the next is welded to a neighbour.
    pub(crate) polygon_edge_welded: Vec<bool>,

    /// Midpoint vertex of each split element edge, keyed by its endpoints (smaller id first):
    /// how a neighbour finds the vertices refinement put on its edges.
    pub(crate) midpoints: HashMap<u64, VertexId>,
    /// Per vertex: whether it ends some split edge. The display looks an edge up in
    /// `midpoints` only when both its ends are marked, which skips almost every lookup.
    pub(crate) split_endpoint: Vec<bool>,
    /// The textured polygons' factors, textures and uv maps (empty if none is textured).
    pub(crate) texturing: Texturing,
}

/// Heap bytes per element: the per-element arrays plus the leaf list.
pub(crate) const BYTES_PER_ELEMENT: usize = size_of::<[VertexId; 4]>()
    + 4 * size_of::<Vec3>()
    + size_of::<f32>()
    + 2 * size_of::<u32>()
    + size_of::<bool>()
    + size_of::<PatchId>()
    + 2 * size_of::<ElementId>()
    + size_of::<u8>()
    + size_of::<ElementId>();
/// Heap bytes per vertex: position and normal.
pub(crate) const BYTES_PER_VERTEX: usize = 2 * size_of::<Vec3>();
/// Heap bytes per patch.
pub(crate) const BYTES_PER_PATCH: usize = 4 * size_of::<Vec3>()
    + size_of::<f32>()
    + size_of::<[Vec3; 4]>()
    + size_of::<u8>()
    + size_of::<bool>()
    + size_of::<MaterialId>()
    + 3 * size_of::<u32>();

pub(crate) fn edge_key(a: VertexId, b: VertexId) -> u64 {
    let (lo, hi) = if a.0 < b.0 { (a.0, b.0) } else { (b.0, a.0) };
    (u64::from(lo) << 32) | u64::from(hi)
}

impl Mesh {
    /// The sizes the mesh was built with.
    pub fn sizes(&self) -> &MeshSizes {
        &self.sizes
    }

    /// Number of vertices.
    pub fn n_vertices(&self) -> usize {
        self.positions.len()
    }

    /// Number of elements, split parents included (the length of every per-element array).
    pub fn n_elements(&self) -> usize {
        self.element_areas.len()
    }

    /// Number of leaf elements: the receivers.
    pub fn n_leaves(&self) -> usize {
        self.leaves.len()
    }

    /// Number of patches.
    pub fn n_patches(&self) -> usize {
        self.patch_areas.len()
    }

    /// Number of polygons meshed: the scene's, object by object, with the back face of each
    /// two-sided polygon (its corners reversed) right after its front. Every face is one-sided.
    /// Two coplanar triangles of one object that make a convex quad (as exporters split every
    /// quad) are meshed as that quad, one polygon here; [`Mesh::polygon_inputs`] says which.
    pub fn n_polygons(&self) -> usize {
        self.polygon_area.len()
    }

    /// The input polygons meshed as polygon `p`, as indices into
    /// [`Scene::polygons`](radiosity_scene::Scene::polygons): one, or the two triangles of a
    /// merged quad (see [`Mesh::n_polygons`]). A two-sided polygon's front and back both name it.
    pub fn polygon_inputs(&self, p: usize) -> &[u32] {
        let inputs = &self.polygon_inputs[p];
        if inputs[1] == u32::MAX {
            &inputs[..1]
        } else {
            inputs
        }
    }

    /// Vertex positions, world space.
    pub fn positions(&self) -> &[Vec3] {
        &self.positions
    }

    /// Unit shading normals per vertex, for display: the face normal on flat surfaces, the
    /// interpolated or averaged normal on smooth ones.
    pub fn vertex_normals(&self) -> &[Vec3] {
        &self.vertex_normals
    }

    /// Corner vertices of every element, counter-clockwise; triangles have
    /// [`VertexId::NONE`] in the fourth slot. See also [`Mesh::element_vertices`].
    pub fn element_vertex_ids(&self) -> &[[VertexId; 4]] {
        &self.element_vertices
    }

    /// The 3 or 4 corner vertices of element `e`, counter-clockwise.
    pub fn element_vertices(&self, e: ElementId) -> &[VertexId] {
        let v = &self.element_vertices[e.index()];
        if v[3] == VertexId::NONE {
            &v[..3]
        } else {
            &v[..]
        }
    }

    /// Element area centroids, world space.
    pub fn element_centres(&self) -> &[Vec3] {
        &self.element_centres
    }

    /// Unit geometric normals of the elements (their polygon's plane normal).
    pub fn element_normals(&self) -> &[Vec3] {
        &self.element_normals
    }

    /// Element areas, square scene units (computed in f64).
    pub fn element_areas(&self) -> &[f32] {
        &self.element_areas
    }

    /// Diffuse reflectance ρ per element and channel, in [0, 1).
    pub fn element_reflectance(&self) -> &[Rgb] {
        &self.element_reflectance
    }

    /// Emitted radiance Le per element and channel, W·sr⁻¹·m⁻² (radiosity π·Le).
    pub fn element_emission(&self) -> &[Rgb] {
        &self.element_emission
    }

    /// Whether each element is one face of a two-sided polygon: its other face, meshed as a
    /// polygon of its own, lies back to back with it. Every element is one-sided; this says
    /// that a surface seen from its back here is the other face's front.
    pub fn element_two_sided(&self) -> &[bool] {
        &self.element_two_sided
    }

    /// The patch each element belongs to.
    pub fn element_patch(&self) -> &[PatchId] {
        &self.element_patch
    }

    /// The polygon each element lies in (see [`Mesh::n_polygons`]).
    pub fn element_polygon(&self) -> &[u32] {
        &self.element_polygon
    }

    /// The scene object (index into `Scene::objects`) of each element, for per-object reports.
    pub fn element_object(&self) -> &[u32] {
        &self.element_object
    }

    /// Refinement depth of each element: 0 for elements made by meshing.
    pub fn element_level(&self) -> &[u8] {
        &self.element_level
    }

    /// The element `e` was split from, if any.
    pub fn element_parent(&self, e: ElementId) -> Option<ElementId> {
        let p = self.element_parent[e.index()];
        (p != ElementId::NONE).then_some(p)
    }

    /// The four children of `e`, if it was split.
    pub fn element_children(&self, e: ElementId) -> Option<[ElementId; 4]> {
        let c = self.element_first_child[e.index()];
        (c != ElementId::NONE).then(|| std::array::from_fn(|k| ElementId(c.0 + k as u32)))
    }

    /// Whether `e` is a leaf (a receiver): it has not been split.
    pub fn is_leaf(&self, e: ElementId) -> bool {
        self.element_first_child[e.index()] == ElementId::NONE
    }

    /// All leaf elements, patch by patch (in patch order, then element id order).
    pub fn leaves(&self) -> &[ElementId] {
        &self.leaves
    }

    /// The leaf elements of patch `p`, in id order.
    pub fn patch_elements(&self, p: PatchId) -> &[ElementId] {
        let (a, b) = (
            self.patch_leaf_offsets[p.index()],
            self.patch_leaf_offsets[p.index() + 1],
        );
        &self.leaves[a as usize..b as usize]
    }

    /// Patch area centroids, world space.
    pub fn patch_centres(&self) -> &[Vec3] {
        &self.patch_centres
    }

    /// Unit normals of the patches.
    pub fn patch_normals(&self) -> &[Vec3] {
        &self.patch_normals
    }

    /// Patch areas, square scene units.
    pub fn patch_areas(&self) -> &[f32] {
        &self.patch_areas
    }

    /// The 3 or 4 corners of patch `p`, counter-clockwise seen from its front: the polygon the
    /// analytic and ray-cast form factors integrate over.
    pub fn patch_corners(&self, p: PatchId) -> &[Vec3] {
        &self.patch_corners[p.index()][..usize::from(self.patch_n_corners[p.index()])]
    }

    /// Diffuse reflectance per patch and channel.
    pub fn patch_reflectance(&self) -> &[Rgb] {
        &self.patch_reflectance
    }

    /// Emitted radiance Le per patch and channel, W·sr⁻¹·m⁻².
    pub fn patch_emission(&self) -> &[Rgb] {
        &self.patch_emission
    }

    /// The material of each patch.
    pub fn patch_material(&self) -> &[MaterialId] {
        &self.patch_material
    }

    /// The polygon of each patch (see [`Mesh::n_polygons`]).
    pub fn patch_polygon(&self) -> &[u32] {
        &self.patch_polygon
    }

    /// The scene object of each patch.
    pub fn patch_object(&self) -> &[u32] {
        &self.patch_object
    }

    /// The scene object of each input polygon.
    pub fn polygon_object(&self) -> &[u32] {
        &self.polygon_object
    }

    /// Area of each polygon as the scene gave it (a merged quad's the sum of its triangles'),
    /// square scene units (f64).
    pub fn polygon_areas(&self) -> &[f64] {
        &self.polygon_area
    }

    /// Heap bytes the mesh holds (capacities of its arrays and of its midpoint table).
    pub fn heap_bytes(&self) -> usize {
        fn b<T>(v: &Vec<T>) -> usize {
            v.capacity() * size_of::<T>()
        }
        b(&self.positions)
            + b(&self.vertex_normals)
            + b(&self.element_vertices)
            + b(&self.element_centres)
            + b(&self.element_normals)
            + b(&self.element_areas)
            + b(&self.element_reflectance)
            + b(&self.element_emission)
            + b(&self.element_two_sided)
            + b(&self.element_patch)
            + b(&self.element_polygon)
            + b(&self.element_object)
            + b(&self.element_parent)
            + b(&self.element_first_child)
            + b(&self.element_level)
            + b(&self.patch_centres)
            + b(&self.patch_normals)
            + b(&self.patch_areas)
            + b(&self.patch_corners)
            + b(&self.patch_n_corners)
            + b(&self.patch_reflectance)
            + b(&self.patch_emission)
            + b(&self.patch_material)
            + b(&self.patch_polygon)
            + b(&self.patch_object)
            + b(&self.patch_leaf_offsets)
            + b(&self.leaves)
            + b(&self.polygon_inputs)
            + b(&self.polygon_object)
            + b(&self.polygon_material)
            + b(&self.polygon_area)
            + b(&self.polygon_first_corner)
            + b(&self.polygon_corners)
            + b(&self.polygon_edge_welded)
            + b(&self.split_endpoint)
            + self.texturing.heap_bytes()
            // A hash table slot holds the key, the value and a control byte.
            + self.midpoints.capacity() * (size_of::<u64>() + size_of::<VertexId>() + 1)
    }
}
