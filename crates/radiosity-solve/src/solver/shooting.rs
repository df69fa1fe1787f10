//! What shooting needs besides the solution: the receivers' geometry, each patch's leaves, the
//! occluders' tags, the burial analysis, the visibility structure, and the form-factor
//! estimator with its buffers. All of it is built from the mesh, so it can be dropped to free
//! memory and built again to the same bits.

use glam::Vec3;
use radiosity_formfactor::{FormFactors, Method, Visibility};
use radiosity_mesh::{ElementId, Mesh, PatchId};

use super::burial::Burial;
use super::clusters::Clusters;
use super::near::NearField;
use crate::error::Result;

/// The shooting structures over the mesh's current leaves (see the module documentation).
#[derive(Debug)]
pub(super) struct ShootingState {
    /// What shots read.
    pub(super) geometry: Geometry,
    /// The estimator, set per shot to the tier the shot's strength calls for, with one set of
    /// buffers.
    pub(super) form_factors: FormFactors,
    /// Per receiver: the form factor to the shooter of the current shot (zero: receives
    /// nothing).
    pub(super) factors: Vec<f32>,
    /// Per receiver near the shooter of the current shot: the radiosity it receives.
    pub(super) near: NearField,
}

/// What shots read and do not change, from one build to the next.
#[derive(Debug)]
pub(super) struct Geometry {
    /// Per receiver: its geometry.
    pub(super) leaves: LeafGeometry,
    /// Per patch: its receivers.
    pub(super) rows: PatchRows,
    /// Per occluder (patch triangle): its patch and faces.
    pub(super) occluders: OccluderTags,
    /// Which receivers are buried, and what that leaves open of each patch.
    pub(super) burial: Burial,
    /// The small patches that may shoot together.
    pub(super) clusters: Clusters,
    /// The leaves' triangles for the hemicube, the patches' triangles for rays.
    pub(super) visibility: Visibility,
    /// Longer than any ray inside the scene.
    pub(super) ray_length: f32,
}

/// Per receiver (leaf element, in [`Mesh::leaves`] order): what the form-factor pass reads.
#[derive(Debug)]
pub(super) struct LeafGeometry {
    pub(super) centres: Vec<Vec3>,
    pub(super) normals: Vec<Vec3>,
    pub(super) areas: Vec<f32>,
    /// The leaf's patch.
    pub(super) patch: Vec<u32>,
}

/// The receiver indices of each patch's leaves, in compressed rows:
/// `list[offsets[p]..offsets[p + 1]]`.
#[derive(Debug)]
pub(super) struct PatchRows {
    pub(super) offsets: Vec<u32>,
    pub(super) list: Vec<u32>,
}

/// Per occluder, the patches' triangles that rays meet (see [`Visibility::occluders`]): its
/// patch and whether another face lies back to back with it. The weakest hemicube shots draw
/// these.
#[derive(Debug)]
pub(super) struct OccluderTags {
    pub(super) patch: Vec<u32>,
    pub(super) back_to_back: Vec<bool>,
}

impl ShootingState {
    /// The structures over `mesh`'s leaves, shooting with `form_factors` (whose buffers a
    /// rebuild after refinement keeps).
    pub(super) fn build(mesh: &Mesh, form_factors: FormFactors) -> Result<Self> {
        let mut leaf_of = vec![u32::MAX; mesh.n_elements()];
        for (k, e) in mesh.leaves().iter().enumerate() {
            leaf_of[e.index()] = k as u32;
        }
        let leaves = LeafGeometry::new(mesh);
        let rows = PatchRows::new(mesh, &leaf_of);
        let (triangles, occluders) = OccluderTags::new(mesh, &rows);
        let visibility = visibility(mesh, &leaf_of, &triangles, &occluders)?;
        let ray_length = visibility.diagonal() * 4.0 + 1.0;
        let burial = Burial::new(mesh, &leaves, &rows, &visibility, ray_length);
        let clusters = Clusters::new(mesh, &burial);
        Ok(Self {
            factors: vec![0.0; leaves.areas.len()],
            near: NearField::new(mesh, leaves.areas.len()),
            geometry: Geometry {
                leaves,
                rows,
                occluders,
                burial,
                clusters,
                visibility,
                ray_length,
            },
            form_factors,
        })
    }

    /// The state in `slot`, built from `mesh` with a new estimator for `method` if there is
    /// none.
    pub(super) fn ensure<'a>(
        slot: &'a mut Option<Self>,
        mesh: &Mesh,
        method: Method,
    ) -> Result<&'a mut Self> {
        match slot {
            Some(state) => Ok(state),
            None => Ok(slot.insert(Self::build(mesh, FormFactors::new(method)?)?)),
        }
    }

    /// The state in `slot` built afresh from `mesh` (after refinement), keeping the old
    /// state's estimator, or a new one for `method`. The old structures go first.
    pub(super) fn rebuild<'a>(
        slot: &'a mut Option<Self>,
        mesh: &Mesh,
        method: Method,
    ) -> Result<&'a mut Self> {
        let form_factors = match slot.take() {
            Some(old) => old.form_factors,
            None => FormFactors::new(method)?,
        };
        Ok(slot.insert(Self::build(mesh, form_factors)?))
    }
}

/// The one place the solver's visibility structure is made: the mesh's display triangles,
/// each tagged with its leaf's receiver index (`leaf_of`, by element id) and marked where a
/// face lies back to back with it, for the hemicube; for rays, the patches' `triangles`, the
/// same surfaces in far fewer triangles, so the BVH is built once, over those.
fn visibility(
    mesh: &Mesh,
    leaf_of: &[u32],
    triangles: &[[Vec3; 3]],
    occluders: &OccluderTags,
) -> Result<Visibility> {
    let display = mesh.display();
    let indices: Vec<[u32; 3]> = display
        .triangles
        .iter()
        .map(|t| t.map(|v| v.index() as u32))
        .collect();
    let tags: Vec<u32> = display
        .triangle_element
        .iter()
        .map(|e| leaf_of[e.index()])
        .collect();
    let back_to_back: Vec<bool> = display
        .triangle_element
        .iter()
        .map(|e| mesh.element_two_sided()[e.index()])
        .collect();
    Ok(
        Visibility::builder(mesh.positions().to_vec(), indices, &tags)
            .back_to_back(&back_to_back)
            .occluders(triangles, &occluders.back_to_back)
            .build()?,
    )
}

impl LeafGeometry {
    fn new(mesh: &Mesh) -> Self {
        let leaves = mesh.leaves();
        Self {
            centres: per_leaf(leaves, mesh.element_centres()),
            normals: per_leaf(leaves, mesh.element_normals()),
            areas: per_leaf(leaves, mesh.element_areas()),
            patch: leaves
                .iter()
                .map(|e| mesh.element_patch()[e.index()].0)
                .collect(),
        }
    }
}

/// Each of `leaves`' entry in `values`, a per-element array.
pub(super) fn per_leaf<T: Copy>(leaves: &[ElementId], values: &[T]) -> Vec<T> {
    leaves.iter().map(|e| values[e.index()]).collect()
}

impl PatchRows {
    fn new(mesh: &Mesh, leaf_of: &[u32]) -> Self {
        let mut offsets = Vec::with_capacity(mesh.n_patches() + 1);
        let mut list = Vec::with_capacity(mesh.n_leaves());
        offsets.push(0);
        for p in 0..mesh.n_patches() {
            let leaves = mesh.patch_elements(PatchId(p as u32));
            list.extend(leaves.iter().map(|e| leaf_of[e.index()]));
            offsets.push(list.len() as u32);
        }
        Self { offsets, list }
    }

    /// The receiver indices of patch `p`'s leaves.
    pub(super) fn of(&self, p: usize) -> &[u32] {
        &self.list[self.offsets[p] as usize..self.offsets[p + 1] as usize]
    }
}

impl OccluderTags {
    /// The patches' triangles (fans from their first corner) and their tags.
    fn new(mesh: &Mesh, rows: &PatchRows) -> (Vec<[Vec3; 3]>, Self) {
        let mut triangles = Vec::new();
        let mut tags = Self {
            patch: Vec::new(),
            back_to_back: Vec::new(),
        };
        for p in 0..mesh.n_patches() {
            let corners = mesh.patch_corners(PatchId(p as u32));
            let two_sided = rows
                .list
                .get(rows.offsets[p] as usize)
                .is_some_and(|&k| mesh.element_two_sided()[mesh.leaves()[k as usize].index()]);
            for k in 1..corners.len().saturating_sub(1) {
                triangles.push([corners[0], corners[k], corners[k + 1]]);
                tags.back_to_back.push(two_sided);
                tags.patch.push(p as u32);
            }
        }
        (triangles, tags)
    }
}
