//! Diffuse global illumination by progressive-refinement radiosity: one dependency that
//! re-exports the pipeline's crates and gives a short path through them.
//!
//! - [`scene`]: the scene description and its OBJ/MTL and JSON loaders ([`Scene`]).
//! - [`mesh`]: patches and elements (Cohen, Greenberg, Immel & Brock 1986).
//! - [`formfactor`]: ray-cast, hemicube and analytic form factors with visibility.
//! - [`solve`]: progressive-refinement shooting (Cohen, Chen, Wallace & Greenberg 1988).
//! - [`display`]: vertex radiosity, bakes (.glb, .ply, .obj), images (.exr, .png), reports.
//!
//! [`Session`] runs the whole pipeline: load → mesh → solve (with progress, cancellable) →
//! bake, render or report, all from the current solution, which is valid after every shot.
//!
//! ```
//! # fn main() -> Result<(), radiosity::Error> {
//! let mut scene = radiosity::Scene::load("../../scenes/furnace.json")?;
//! scene.mesh.elements = Some(96);
//! scene.solver.form_factors = radiosity::scene::FormFactorMethod::Analytic;
//! let mut session = radiosity::Session::new(scene)?;
//! session.solve(|_| std::ops::ControlFlow::Continue(()))?;
//! // The furnace: outgoing radiance Le / (1 − ρ) = 2 everywhere.
//! let report = session.report();
//! assert!((report.objects[0].radiance.x - 2.0).abs() < 0.01);
//! let bake = session.bake();
//! assert_eq!(bake.objects[0].name, "box");
//! # Ok(()) }
//! ```
#![deny(missing_docs)]

use std::ops::ControlFlow;
use std::path::Path;

pub use radiosity_display as display;
pub use radiosity_formfactor as formfactor;
pub use radiosity_mesh as mesh;
pub use radiosity_scene as scene;
pub use radiosity_scene::Scene;
pub use radiosity_solve as solve;

use display::{
    Bake, DisplayOptions, Highlights, Image, RenderMesh, RenderOptions, Report, Shaded,
    SolverSummary,
};
use scene::Camera;
use solve::{Solver, SolverOptions, StepReport, StopReason};

/// Why a session step failed: the stage's own error, with its context.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// Loading or validating the scene failed.
    #[error(transparent)]
    Scene(#[from] scene::Error),
    /// Meshing failed (bad sizes, or a mesh too large for the machine).
    #[error(transparent)]
    Mesh(#[from] mesh::Error),
    /// Setting up or running the solver failed.
    #[error(transparent)]
    Solve(#[from] solve::Error),
    /// Writing an output failed.
    #[error(transparent)]
    Display(#[from] display::Error),
}

/// The facade's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// A scene being solved, and everything that can be made from its current solution.
#[derive(Debug)]
pub struct Session {
    scene: Scene,
    solver: Solver,
    display: DisplayOptions,
}

impl Session {
    /// Meshes `scene` with its [`scene::MeshSettings`] and prepares a solve with its
    /// [`scene::SolverSettings`]. Change `scene.mesh` and `scene.solver` first to override.
    pub fn new(scene: Scene) -> Result<Self> {
        let mesh = mesh::Mesh::from_scene_with(&scene, &scene.mesh)?;
        let options = SolverOptions::from_scene(&scene);
        let solver = Solver::new(&scene, mesh, options)?;
        Ok(Self {
            scene,
            solver,
            display: DisplayOptions::default(),
        })
    }

    /// Loads the scene at `path` ([`Scene::load`]) and prepares it ([`Session::new`]).
    pub fn load(path: impl AsRef<Path>) -> Result<Self> {
        Self::new(Scene::load(path.as_ref())?)
    }

    /// The scene.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// The solver, for its numbers ([`Solver::energy`], [`Solver::shots`], ...).
    pub fn solver(&self) -> &Solver {
        &self.solver
    }

    /// The solver, to [`step`](Solver::step) it yourself.
    pub fn solver_mut(&mut self) -> &mut Solver {
        &mut self.solver
    }

    /// How solutions are displayed (boundary rule, ambient term).
    pub fn set_display_options(&mut self, options: DisplayOptions) {
        self.display = options;
    }

    /// Shoots until the scene's stop criteria hold; `progress` sees every shot and may
    /// return `ControlFlow::Break(())` to stop early (the solution stays valid).
    pub fn solve(
        &mut self,
        progress: impl FnMut(&StepReport) -> ControlFlow<()>,
    ) -> Result<StopReason> {
        Ok(self.solver.run(progress)?)
    }

    /// The current solution with radiosity at the vertices.
    pub fn shaded(&self) -> Shaded {
        Shaded::from_solver(&self.solver, &self.display)
    }

    /// One baked object per scene object, outgoing radiance at the vertices.
    pub fn bake(&self) -> Bake {
        self.shaded().to_bake(self.solver.mesh(), &self.scene)
    }

    /// Triangles for [`display::render`].
    pub fn render_mesh(&self) -> RenderMesh {
        self.shaded()
            .to_render_mesh(self.solver.mesh(), &self.scene)
    }

    /// Per-object means and the solver's numbers.
    pub fn report(&self) -> Report {
        Report {
            objects: self
                .shaded()
                .object_summaries(self.solver.mesh(), &self.scene),
            solver: SolverSummary::from_solver(&self.solver),
        }
    }

    /// Renders the current solution from `camera` (use `&session.scene().camera` for the
    /// scene's), with Phong highlights from the lights and emitters if `specular`.
    pub fn render(&self, camera: &Camera, options: &RenderOptions, specular: bool) -> Image {
        let shaded = self.shaded();
        let mesh = shaded.to_render_mesh(self.solver.mesh(), &self.scene);
        if specular {
            let highlights = Highlights::new(&self.scene, &self.solver, &shaded);
            display::render(&mesh, camera, options, &|f| highlights.at(f))
        } else {
            display::render(&mesh, camera, options, &|_| glam::Vec3::ZERO)
        }
    }
}
