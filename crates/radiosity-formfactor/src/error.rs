//! The crate's error: what can go wrong computing form factors, with the index and value at fault.

use crate::MAX_SHOOTER_VERTICES;

/// Everything that can go wrong computing form factors.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum Error {
    /// A shooter polygon has too few or too many vertices.
    #[error("shooter patch {patch_idx} has {n_vertices} vertices, expected 3 to {max}", max = MAX_SHOOTER_VERTICES)]
    ShooterVertexCount {
        /// The patch.
        patch_idx: u32,
        /// Its vertex count.
        n_vertices: usize,
    },
    /// A shooter polygon has no area.
    #[error("shooter patch {patch_idx} is degenerate (area {area})")]
    DegenerateShooter {
        /// The patch.
        patch_idx: u32,
        /// Its area.
        area: f32,
    },
    /// A shooter polygon is concave or not planar.
    #[error("shooter patch {patch_idx} is not convex and planar at vertex {vertex}")]
    NotConvexPlanar {
        /// The patch.
        patch_idx: u32,
        /// The first offending vertex.
        vertex: usize,
    },
    /// A coordinate is NaN or infinite.
    #[error("{what} {index} is not finite")]
    NonFinite {
        /// What kind of input.
        what: &'static str,
        /// Its index.
        index: usize,
    },
    /// Two inputs that must have equal lengths do not.
    #[error("{what}: expected {expected} entries, got {actual}")]
    LengthMismatch {
        /// Which input.
        what: &'static str,
        /// The length it must have.
        expected: usize,
        /// The length it has.
        actual: usize,
    },
    /// A receiver normal is not of unit length.
    #[error("receiver normal {index} has length {length}, expected 1")]
    NotUnitNormal {
        /// The receiver.
        index: usize,
        /// The normal's length.
        length: f32,
    },
    /// An element area is not positive and finite.
    #[error("element {element} has area {area}, expected a positive number")]
    BadElementArea {
        /// The element.
        element: usize,
        /// Its area.
        area: f32,
    },
    /// A triangle tag or vertex link names an element that has no area entry.
    #[error("element id {element} is out of range (there are {n_elements} elements)")]
    ElementOutOfRange {
        /// The element id.
        element: u32,
        /// The number of element areas given.
        n_elements: usize,
    },
    /// Compressed vertex links are malformed.
    #[error("bad receiver links: {reason}")]
    BadLinks {
        /// What is wrong.
        reason: &'static str,
    },
    /// A parameter is out of its range.
    #[error("parameter {name} = {value} is out of range")]
    BadParameter {
        /// The parameter.
        name: &'static str,
        /// Its value.
        value: f64,
    },
    /// A triangle given by vertex indices names a vertex that is not there.
    #[error("triangle {triangle} refers to vertex {vertex}, but there are {n_vertices}")]
    VertexOutOfRange {
        /// Triangle index.
        triangle: usize,
        /// The vertex index it gives.
        vertex: u32,
        /// Vertices given.
        n_vertices: usize,
    },
    /// More triangles than 32-bit indices can name.
    #[error("{n_triangles} triangles are more than the BVH can index")]
    TooManyTriangles {
        /// The count given.
        n_triangles: usize,
    },
    /// A method name that is not `raycast`, `hemicube` or `analytic`.
    #[error("unknown form-factor method {name:?}, expected raycast, hemicube or analytic")]
    UnknownMethod {
        /// The name given.
        name: String,
    },
}

/// The crate's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Refuses a setting outside its range: [`Error::BadParameter`] with its name and value unless
/// `in_range`. Every estimator's `validate` checks its settings through this.
pub(crate) fn check_parameter(
    name: &'static str,
    value: impl Into<f64>,
    in_range: bool,
) -> Result<()> {
    if in_range {
        Ok(())
    } else {
        Err(Error::BadParameter {
            name,
            value: value.into(),
        })
    }
}

/// Refuses a count above `max`.
pub(crate) fn check_at_most(name: &'static str, value: u32, max: u32) -> Result<()> {
    check_parameter(name, value, value <= max)
}

/// Refuses a negative, NaN or infinite number.
pub(crate) fn check_non_negative(name: &'static str, value: f32) -> Result<()> {
    check_parameter(name, value, value >= 0.0 && value.is_finite())
}

/// Refuses a slice of the wrong length: [`Error::LengthMismatch`] naming `what` unless
/// `actual` is `expected`.
pub(crate) fn check_length(what: &'static str, expected: usize, actual: usize) -> Result<()> {
    if actual == expected {
        Ok(())
    } else {
        Err(Error::LengthMismatch {
            what,
            expected,
            actual,
        })
    }
}
