//! The mesher's error type: every variant carries the sizes, counts or ids a user needs.

use crate::ElementId;

/// Why a scene could not be meshed, refined or validated.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The scene breaks an invariant the mesher relies on
    /// ([`Scene::validate`](radiosity_scene::Scene::validate) says which).
    #[error(transparent)]
    Scene(#[from] radiosity_scene::Error),
    /// The scene has no polygons, so there is nothing to mesh and no size to derive defaults from.
    #[error("the scene has no polygons to mesh")]
    EmptyScene,
    /// A size setting is not a finite positive number.
    #[error("{name} must be a finite positive length in scene units, got {value}")]
    InvalidSize {
        /// Which setting (`patch_size`, `element_size`, `min_element_size`).
        name: &'static str,
        /// The value given.
        value: f32,
    },
    /// The smoothing angle is outside [0°, 180°].
    #[error("smooth_angle_deg must be between 0 and 180 degrees, got {value}")]
    InvalidSmoothAngle {
        /// The value given.
        value: f32,
    },
    /// `elements: Some(0)`.
    #[error("the target element count must be at least 1")]
    ZeroElementTarget,
    /// No element size gives a count within 25% of the target (the scene has too many polygons
    /// for so few elements, or the count jumps past the target).
    #[error(
        "cannot mesh into about {target} elements: the nearest count reachable is {nearest} \
         (every polygon needs at least one element)"
    )]
    ElementTargetUnreachable {
        /// The requested count.
        target: u32,
        /// The closest count any element size gives.
        nearest: u64,
    },
    /// The mesh would need more memory (or more ids) than allowed; nothing was allocated.
    #[error(
        "meshing would create {n_elements} elements and {n_vertices} vertices needing about \
         {bytes} bytes, more than the limit of {limit} bytes{}; use a larger element size",
        if *n_elements > u128::from(u32::MAX - 1) || *n_vertices > u128::from(u32::MAX - 1) {
            " (and more than 32-bit ids can count)"
        } else {
            ""
        }
    )]
    TooLarge {
        /// Elements the request would produce.
        n_elements: u128,
        /// Vertices the request would produce.
        n_vertices: u128,
        /// Estimated bytes for the finished mesh.
        bytes: u128,
        /// The memory limit in force, bytes.
        limit: u64,
    },
    /// An element id passed to [`Mesh::refine`](crate::Mesh::refine) does not exist.
    #[error("element {element} does not exist (the mesh has {n_elements})")]
    UnknownElement {
        /// The id given.
        element: ElementId,
        /// How many elements the mesh has.
        n_elements: usize,
    },
    /// [`Mesh::validate`](crate::Mesh::validate) found a broken invariant.
    #[error("invalid mesh: {check}: {detail}")]
    Invalid {
        /// The invariant that failed.
        check: &'static str,
        /// What was found, with ids and values.
        detail: String,
    },
}

/// `Result` with the mesher's [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;
