//! Index newtypes for patches, elements and vertices, shared with the later pipeline crates.

use std::fmt;

macro_rules! id_type {
    ($(#[$doc:meta])* $name:ident, $label:literal) => {
        $(#[$doc])*
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
        pub struct $name(pub u32);

        impl $name {
            /// The index as a `usize`, for slicing the mesh's arrays.
            #[inline]
            pub fn index(self) -> usize {
                self.0 as usize
            }

            /// The id of index `index`. Panics if it does not fit 32 bits (the mesher never
            /// creates so many, see [`Error::TooLarge`](crate::Error::TooLarge)).
            #[inline]
            pub fn from_index(index: usize) -> Self {
                Self(u32::try_from(index).expect(concat!($label, " index beyond 32 bits")))
            }
        }

        impl fmt::Display for $name {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                write!(f, "{}", self.0)
            }
        }
    };
}

id_type!(
    /// Index of a patch (a shooter) in the mesh's patch arrays.
    PatchId,
    "patch"
);
id_type!(
    /// Index of an element (a receiver) in the mesh's element arrays. Ids are stable: refinement
    /// appends children and keeps the parent, so arrays indexed by `ElementId` only grow.
    ElementId,
    "element"
);
id_type!(
    /// Index of a vertex in [`Mesh::positions`](crate::Mesh::positions).
    VertexId,
    "vertex"
);

impl VertexId {
    /// Marks the unused fourth slot of a triangular element in
    /// [`Mesh::element_vertex_ids`](crate::Mesh::element_vertex_ids).
    pub const NONE: VertexId = VertexId(u32::MAX);
}

impl ElementId {
    /// "No element": the parent of a top-level element, the first child of a leaf (internal).
    pub(crate) const NONE: ElementId = ElementId(u32::MAX);
}
