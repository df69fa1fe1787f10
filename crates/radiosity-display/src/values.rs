//! The values a [`crate::Solution`] displays, apart from the solver so that they can be kept:
//! radiosity per leaf and per vertex, and each light group's layer of them.

use glam::DVec3;
use radiosity_mesh::{DisplayMesh, Mesh};
use radiosity_solve::Solver;

use crate::error::{Error, Result};
use crate::vertex::{Boundary, vertex_layers, vertex_radiosity};

/// What to display of a solver's state.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct DisplayOptions {
    /// The boundary rule for vertex radiosity.
    pub boundary: Boundary,
    /// Add the ambient term of Cohen et al. 1988 (ρ × the unshot power spread over the
    /// scene), so that an unfinished solution looks like the converged one. Zero once
    /// converged.
    pub ambient: bool,
}

impl Default for DisplayOptions {
    fn default() -> Self {
        Self {
            boundary: Boundary::Extrapolate,
            ambient: true,
        }
    }
}

/// Radiosity per leaf and per vertex over a mesh's display triangulation, W·m⁻²: what a
/// [`Solution`] computes from a solver, apart from it so that it can be kept (a session caches
/// it until the next shot) and tested on its own.
#[derive(Clone, Debug)]
pub struct SolutionValues {
    pub(crate) leaf_radiosity: Vec<DVec3>,
    pub(crate) vertex_radiosity: Vec<DVec3>,
    pub(crate) display: DisplayMesh,
    /// The solver's shot count when made from a solver, to refuse a stale use.
    pub(crate) shots: Option<u64>,
    /// The ambient radiosity added (before each leaf's reflectance), when it was.
    pub(crate) ambient: Option<DVec3>,
    /// The light groups carried as layers (none with fewer than two groups).
    pub(crate) groups: Vec<String>,
    /// Per group, its layer (the same order as `groups`).
    pub(crate) layers: Vec<Layer>,
}

/// One light group's share of the solution, W·m⁻²: per leaf and per vertex, as the total.
#[derive(Clone, Debug)]
pub(crate) struct Layer {
    pub(crate) leaf_radiosity: Vec<DVec3>,
    pub(crate) vertex_radiosity: Vec<DVec3>,
}

impl SolutionValues {
    /// The solver's current solution (with the ambient term if `options.ambient`).
    pub fn new(solver: &Solver, options: &DisplayOptions) -> Self {
        let (leaf_radiosity, ambient) = if options.ambient {
            (solver.radiosity_with_ambient(), Some(solver.ambient()))
        } else {
            (solver.radiosity().to_vec(), None)
        };
        let mesh = solver.mesh();
        let display = mesh.display();
        let groups = solver_group_names(solver);
        let layer_leaves: Vec<Vec<DVec3>> = (0..groups.len())
            .map(|g| solver_group_radiosity(solver, g, options.ambient))
            .collect();
        let (vertex_radiosity, layers) = layered(
            mesh,
            &display,
            &leaf_radiosity,
            layer_leaves,
            options.boundary,
        );
        Self {
            leaf_radiosity,
            vertex_radiosity,
            display,
            shots: Some(solver.shots()),
            ambient,
            groups,
            layers,
        }
    }

    /// Vertex radiosity for `leaf_radiosity` (in [`Mesh::leaves`] order) on `mesh`; refuses a
    /// length other than the mesh's leaf count.
    pub fn from_leaf_radiosity(
        mesh: &Mesh,
        leaf_radiosity: Vec<DVec3>,
        boundary: Boundary,
    ) -> Result<Self> {
        if leaf_radiosity.len() != mesh.n_leaves() {
            return Err(Error::Mismatch(format!(
                "{} radiosity values for a mesh of {} leaf elements",
                leaf_radiosity.len(),
                mesh.n_leaves()
            )));
        }
        let display = mesh.display();
        let vertex_radiosity = vertex_radiosity(mesh, &display, &leaf_radiosity, boundary);
        Ok(Self {
            leaf_radiosity,
            vertex_radiosity,
            display,
            shots: None,
            ambient: None,
            groups: Vec::new(),
            layers: Vec::new(),
        })
    }

    /// [`SolutionValues::from_leaf_radiosity`] with explicit light-group layers: `layers`
    /// holds each group's name and leaf radiosity (in [`Mesh::leaves`] order), made vertex
    /// fields as the total is. Refuses a single layer (layers exist only for two groups or
    /// more), a repeated name, or a length other than the mesh's leaf count.
    pub fn from_leaf_layers(
        mesh: &Mesh,
        leaf_radiosity: Vec<DVec3>,
        layers: Vec<(String, Vec<DVec3>)>,
        boundary: Boundary,
    ) -> Result<Self> {
        if layers.len() == 1 {
            return Err(Error::Mismatch(
                "one layer: light groups are carried as layers only when there are two or more"
                    .into(),
            ));
        }
        for (k, (name, values)) in layers.iter().enumerate() {
            if layers[..k].iter().any(|(other, _)| other == name) {
                return Err(Error::Mismatch(format!(
                    "the layer {name:?} is given twice"
                )));
            }
            if values.len() != mesh.n_leaves() {
                return Err(Error::Mismatch(format!(
                    "{} radiosity values in layer {name:?} for a mesh of {} leaf elements",
                    values.len(),
                    mesh.n_leaves()
                )));
            }
        }
        let mut values = Self::from_leaf_radiosity(mesh, leaf_radiosity, boundary)?;
        let (names, leaves): (Vec<String>, Vec<Vec<DVec3>>) = layers.into_iter().unzip();
        let (vertex_radiosity, layers) = layered(
            mesh,
            &values.display,
            &values.leaf_radiosity,
            leaves,
            boundary,
        );
        values.vertex_radiosity = vertex_radiosity;
        values.groups = names;
        values.layers = layers;
        Ok(values)
    }

    /// The names of the light groups carried as layers, in layer order (empty with fewer than
    /// two groups).
    pub fn group_names(&self) -> &[String] {
        &self.groups
    }

    /// Group `g`'s radiosity B of each leaf element, W·m⁻², in [`Mesh::leaves`] order (with
    /// its share of the ambient term when the total has it). Panics unless
    /// `g < group_names().len()`.
    pub fn group_leaf_radiosity(&self, g: usize) -> &[DVec3] {
        &self.layers[g].leaf_radiosity
    }

    /// Group `g`'s radiosity at each mesh vertex, W·m⁻², as [`SolutionValues::vertex_radiosity`]
    /// (at a surface's boundary, each element's extrapolation of the groups is clamped at 0
    /// and rescaled to the total's, so the groups' vertex values sum to the total's).
    /// Panics unless `g < group_names().len()`.
    pub fn group_vertex_radiosity(&self, g: usize) -> &[DVec3] {
        &self.layers[g].vertex_radiosity
    }

    /// The ambient radiosity these values include (W·m⁻², before each leaf's reflectance;
    /// see [`Solver::ambient`]), or `None` if they leave it out.
    pub fn ambient(&self) -> Option<DVec3> {
        self.ambient
    }

    /// Radiosity B of each leaf element, W·m⁻², in [`Mesh::leaves`] order.
    pub fn leaf_radiosity(&self) -> &[DVec3] {
        &self.leaf_radiosity
    }

    /// Radiosity at each mesh vertex, W·m⁻², indexed by [`radiosity_mesh::VertexId`]
    /// (vertices no leaf touches get zero).
    pub fn vertex_radiosity(&self) -> &[DVec3] {
        &self.vertex_radiosity
    }

    /// The conforming triangulation of the leaves that the vertex values shade.
    pub fn display_mesh(&self) -> &DisplayMesh {
        &self.display
    }
}

/// The total's vertex radiosity and each layer of `layer_leaves` (leaf radiosity) with its
/// vertex radiosity, in one pass ([`vertex_layers`]).
fn layered(
    mesh: &Mesh,
    display: &DisplayMesh,
    leaf_radiosity: &[DVec3],
    layer_leaves: Vec<Vec<DVec3>>,
    boundary: Boundary,
) -> (Vec<DVec3>, Vec<Layer>) {
    let (vertex_radiosity, layer_vertices) =
        vertex_layers(mesh, display, leaf_radiosity, &layer_leaves, boundary);
    let layers = layer_leaves
        .into_iter()
        .zip(layer_vertices)
        .map(|(leaf_radiosity, vertex_radiosity)| Layer {
            leaf_radiosity,
            vertex_radiosity,
        })
        .collect();
    (vertex_radiosity, layers)
}

/// The light groups `solver` carries as layers.
fn solver_group_names(solver: &Solver) -> Vec<String> {
    solver.group_names().to_vec()
}

/// Group `g`'s leaf radiosity, with its share of the ambient term if `ambient` (as the total).
fn solver_group_radiosity(solver: &Solver, g: usize, ambient: bool) -> Vec<DVec3> {
    if ambient {
        solver.group_radiosity_with_ambient(g)
    } else {
        solver.group_radiosity(g)
    }
}
