//! Diffuse global illumination by progressive-refinement radiosity: one dependency that
//! re-exports the pipeline's crates and gives a short path through them.
//!
//! - [`scene`]: the scene description and its OBJ/MTL and JSON loaders ([`Scene`]).
//! - [`mesh`]: patches and elements (Cohen, Greenberg, Immel & Brock 1986).
//! - [`formfactor`]: ray-cast, hemicube and analytic form factors with visibility.
//! - [`solve`]: progressive-refinement shooting (Cohen, Chen, Wallace & Greenberg 1988).
//! - [`display`]: vertex radiosity, bakes (.glb, .ply, .obj), images (.exr, .png), reports.
//!
//! [`Session`] runs the whole pipeline: configure with [`Session::builder`] (or
//! [`Session::load`] a scene as it is) → [`solve`](Session::solve) (or
//! [`solve_with`](Session::solve_with) progress, cancellable) → the [`Solution`]
//! (cached until the next shot) → bake, render or report. The solution is valid after
//! every shot, and a solve resumes where it stopped ([`Session::set_stop`]).
//!
//! Threads: the work runs on rayon's global pool; run inside a rayon `pool.install(..)` to
//! choose threads. Results are the same bits on any number of threads.
//!
//! ```
//! use radiosity::scene::FormFactorMethod;
//! use radiosity::{Scene, Session};
//!
//! # fn main() -> Result<(), radiosity::Error> {
//! let scene = Scene::load("../../scenes/furnace.json")?;
//! let mut session = Session::builder(scene)
//!     .elements(96)
//!     .form_factors(FormFactorMethod::Analytic)
//!     .build()?;
//! session.solve()?;
//! // The furnace: outgoing radiance Le / (1 − ρ) = 2 everywhere.
//! let solution = session.solution();
//! assert!((solution.report().objects[0].radiance.x - 2.0).abs() < 0.01);
//! assert_eq!(solution.bake().objects[0].name, "box");
//! # std::fs::create_dir_all("../../target").ok();
//! session.save_bake("../../target/radiosity-doc-furnace.glb", &Default::default())?;
//! # Ok(()) }
//! ```
#![deny(missing_docs)]

// The README's examples run as doctests, so the README cannot drift from the API.
#[doc = include_str!("../../../README.md")]
#[cfg(doctest)]
pub struct ReadmeDoctests;

use std::ops::ControlFlow;
use std::path::Path;
use std::sync::OnceLock;

pub use glam;
pub use radiosity_display as display;
pub use radiosity_formfactor as formfactor;
pub use radiosity_mesh as mesh;
pub use radiosity_scene as scene;
pub use radiosity_scene::Scene;
pub use radiosity_solve as solve;

pub use display::Solution;
use display::{Bake, BakeFormat, BakeOptions, DisplayOptions, Image, RenderOptions, Report};
pub use display::{RelightOptions, RelightReport, Scales, relight};
use formfactor::Method;
use scene::{FormFactorMethod, Grouping, Orientation, Quality};
use solve::{OrientationReport, Solver, SolverOptions, StepReport, Stop, StopReason};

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
    /// Rendering or writing an output failed.
    #[error(transparent)]
    Display(#[from] display::Error),
}

/// The facade's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// How to set up a [`Session`]: the scene's own settings, overridden by what is set here.
/// Made by [`Session::builder`]; [`build`](SessionBuilder::build) meshes the scene and
/// prepares the solver.
#[derive(Debug)]
#[must_use]
pub struct SessionBuilder {
    scene: Scene,
    sizes_set: bool,
    stop: Option<Stop>,
    method: Option<Method>,
    display: DisplayOptions,
}

/// Builder setters from a table: each stores its value the way its closure says and returns
/// the builder.
macro_rules! setters {
    ($($(#[$doc:meta])* $name:ident($value:ident: $ty:ty) $set:expr;)*) => {
        $($(#[$doc])* pub fn $name(self, $value: $ty) -> Self {
            self.with($set)
        })*
    };
}

impl SessionBuilder {
    setters! {
        /// The form-factor estimator (instead of the scene's).
        form_factors(method: FormFactorMethod) |b| b.scene.solver.form_factors = method;

        /// The quality preset (instead of the scene's).
        quality(quality: Quality) |b| b.scene.solver.quality = quality;

        /// The seed for every random choice (instead of the scene's).
        seed(seed: u64) |b| b.scene.solver.seed = seed;

        /// Overshooting on or off (instead of the scene's).
        overshoot(on: bool) |b| b.scene.solver.overshoot = on;

        /// Shooter clusters on or off (instead of the scene's).
        clusters(on: bool) |b| b.scene.solver.clusters = on;

        /// The target number of elements. The first of the three mesh sizes set here replaces
        /// the scene's three as a whole, so that a patch or element size from the scene file
        /// does not override this count.
        elements(n: u32) |b| b.own_sizes().elements = Some(n);

        /// The largest patch edge, scene units (see [`SessionBuilder::elements`] on the
        /// scene's sizes).
        patch_size(size: f32) |b| b.own_sizes().patch_size = Some(size);

        /// The largest element edge, scene units (see [`SessionBuilder::elements`] on the
        /// scene's sizes).
        element_size(size: f32) |b| b.own_sizes().element_size = Some(size);

        /// When [`Session::solve`] stops (instead of the scene's stop, shot and time limits).
        stop(stop: Stop) |b| b.stop = Some(stop);

        /// The form-factor method with all its parameters, seed included: the escape hatch
        /// beyond [`form_factors`](Self::form_factors) and [`quality`](Self::quality), which it
        /// replaces.
        method(method: Method) |b| b.method = Some(method);

        /// How the solution is displayed (boundary rule, ambient term).
        display(options: DisplayOptions) |b| b.display = options;

        /// Which side of each surface is its front (instead of the scene's): `Auto` turns
        /// faces wound against their neighbours and pieces wound inside out
        /// ([`solve::orient`]).
        orientation(mode: Orientation) |b| b.scene.mesh.orientation = mode;

        /// How emitters form light groups, each kept as a layer of the solution (instead of
        /// the scene's): [`Grouping::All`] for one, with no layers.
        groups(grouping: Grouping) |b| b.scene.solver.groups = grouping;
    }

    /// The stop the session will use with each criterion given replacing that one alone
    /// (the others stay the scene's, or what [`stop`](Self::stop) set): how the command line's
    /// `--stop`, `--max-shots` and `--time-limit` amend a scene file's settings.
    pub fn amend_stop(
        self,
        unshot_fraction: Option<f64>,
        max_shots: Option<u64>,
        time_limit: Option<std::time::Duration>,
    ) -> Self {
        let current = self.current_stop();
        self.stop(Stop {
            unshot_fraction: unshot_fraction.unwrap_or(current.unshot_fraction),
            max_shots: max_shots.or(current.max_shots),
            time_limit: time_limit.or(current.time_limit),
        })
    }

    /// The stop the session will use: the one set here, else the scene's.
    pub fn current_stop(&self) -> Stop {
        self.stop
            .unwrap_or_else(|| SolverOptions::from_scene(&self.scene).stop)
    }

    /// Meshes the scene and prepares the solver.
    pub fn build(mut self) -> Result<Session> {
        let orientation = solve::orient(&mut self.scene)?;
        let mesh = mesh::Mesh::from_scene_with(&self.scene, &self.scene.mesh)?;
        let mut options = SolverOptions::from_scene(&self.scene);
        if let Some(stop) = self.stop {
            options.stop = stop;
        }
        if let Some(method) = self.method {
            options.method = method;
        }
        let solver = Solver::new(&self.scene, mesh, options)?;
        Ok(Session {
            scene: self.scene,
            orientation,
            solver,
            display: self.display,
            solution: OnceLock::new(),
            onto_input: None,
        })
    }

    /// The builder after `set`: what every setter does.
    fn with(mut self, set: impl FnOnce(&mut Self)) -> Self {
        set(&mut self);
        self
    }

    fn own_sizes(&mut self) -> &mut scene::MeshSettings {
        let m = &mut self.scene.mesh;
        if !self.sizes_set {
            self.sizes_set = true;
            m.patch_size = None;
            m.element_size = None;
            m.elements = None;
        }
        m
    }
}

/// A scene being solved, and everything that can be made from its current solution.
#[derive(Debug)]
pub struct Session {
    scene: Scene,
    orientation: OrientationReport,
    solver: Solver,
    display: DisplayOptions,
    /// The current solution's values, until the next shot.
    solution: OnceLock<display::SolutionValues>,
    /// What the last bake onto the input measured, for the report.
    onto_input: Option<Vec<display::OntoObject>>,
}

impl Session {
    /// A builder for a session on `scene`, with the scene's settings until overridden.
    pub fn builder(scene: Scene) -> SessionBuilder {
        SessionBuilder {
            scene,
            sizes_set: false,
            stop: None,
            method: None,
            display: DisplayOptions::default(),
        }
    }

    /// A session on `scene` with its own settings (`Session::builder(scene).build()`).
    pub fn new(scene: Scene) -> Result<Self> {
        Self::builder(scene).build()
    }

    /// Loads the scene at `path` ([`Scene::load`]) and prepares it with its own settings.
    pub fn load(path: impl AsRef<Path>) -> Result<Self> {
        Self::new(Scene::load(path.as_ref())?)
    }

    /// The scene.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// What the orientation pass did to the scene before meshing (see
    /// [`SessionBuilder::orientation`]).
    pub fn orientation(&self) -> &OrientationReport {
        &self.orientation
    }

    /// The solver, for its numbers ([`Solver::energy`], [`Solver::shots`], ...).
    pub fn solver(&self) -> &Solver {
        &self.solver
    }

    /// Changes when the next [`solve`](Session::solve) stops, for example to resume to a lower
    /// fraction; its shot and time budgets count that call afresh.
    pub fn set_stop(&mut self, stop: Stop) -> Result<()> {
        Ok(self.solver.set_stop(stop)?)
    }

    /// Shoots until a stop criterion holds.
    pub fn solve(&mut self) -> Result<StopReason> {
        self.solve_with(|_| ControlFlow::Continue(()))
    }

    /// Shoots until a stop criterion holds; `progress` sees every shot and may return
    /// `ControlFlow::Break(())` to stop early (the solution stays valid).
    pub fn solve_with(
        &mut self,
        progress: impl FnMut(&StepReport) -> ControlFlow<()>,
    ) -> Result<StopReason> {
        self.solution.take();
        Ok(self.solver.run(progress)?)
    }

    /// The current solution, computed on first use and kept until the next shot.
    pub fn solution(&self) -> Solution<'_> {
        let values = self
            .solution
            .get_or_init(|| display::SolutionValues::new(&self.solver, &self.display));
        Solution::from_values(&self.scene, &self.solver, values)
            .expect("a session's scene, solver and cached solution belong together")
    }

    /// One baked object per scene object, outgoing radiance at the vertices.
    pub fn bake(&self) -> Bake {
        self.solution().bake()
    }

    /// Per-object means and the solver's numbers.
    pub fn report(&self) -> Report {
        let mut report = self.solution().report();
        report.orientation =
            Some(self.orientation.clone()).filter(|o| !o.is_unchanged() || o.back_light.is_most());
        report.onto_input.clone_from(&self.onto_input);
        report
    }

    /// Renders the current solution ([`Solution::render`]); use
    /// `RenderOptions::new(session.scene().camera)` for the scene's camera.
    pub fn render(&self, options: &RenderOptions) -> Result<Image> {
        Ok(self.solution().render(options)?)
    }

    /// Writes the bake of the current solution to `path` (format from the extension) with the
    /// least memory: it frees the solver's shooting buffers first (the next shot rebuilds
    /// them, to the same bits) and exports on a worker of the rayon pool, whose allocator
    /// arena then holds the freed memory. For the least peak, build and solve the session on
    /// that pool too (inside `rayon::scope` or `pool.install`).
    pub fn save_bake(&mut self, path: impl AsRef<Path>, options: &BakeOptions) -> Result<()> {
        let path = path.as_ref();
        BakeFormat::from_path(path)?;
        self.solver.release_shooting_buffers()?;
        let this = &*self;
        rayon::scope(|_| {
            // The values live only until the bake is made, unless already cached.
            let bake = match this.solution.get() {
                Some(values) => Solution::from_values(&this.scene, &this.solver, values)?.bake(),
                None => Solution::new(&this.scene, &this.solver, &this.display)?.bake(),
            };
            Ok(bake.save_with(path, options)?)
        })
    }

    /// Writes the current solution onto `asset`, the glTF file the scene was loaded from, as a
    /// `.glb` at `path` ([`Solution::bake_onto_gltf`]): the user's own meshes, vertex order,
    /// normals, UVs, materials and node hierarchy, with the light in `COLOR_0`. Returns, per
    /// object, how well its mesh holds the solution (also in [`Session::report`] from then on).
    pub fn save_bake_onto_gltf(
        &mut self,
        path: impl AsRef<Path>,
        asset: &scene::GltfAsset,
        options: &display::OntoOptions,
    ) -> Result<Vec<display::OntoObject>> {
        self.save_onto(path.as_ref(), |solution| {
            solution.bake_onto_gltf(asset, options)
        })
    }

    /// Writes the current solution onto `input`, the scene's own polygons as loaded
    /// ([`display::InputMesh::from_scene`], taken before the session turned or meshed them),
    /// as a `.glb` at `path` ([`Solution::bake_onto_mesh`]). Returns what
    /// [`Session::save_bake_onto_gltf`] returns.
    pub fn save_bake_onto_mesh(
        &mut self,
        path: impl AsRef<Path>,
        input: &display::InputMesh,
        options: &display::OntoOptions,
    ) -> Result<Vec<display::OntoObject>> {
        self.save_onto(path.as_ref(), |solution| {
            solution.bake_onto_mesh(input, options)
        })
    }

    /// Writes the current solution as lightmaps laid out by `layout` over `input` (the
    /// scene's own polygons, [`display::InputMesh::from_scene`]): each atlas as a linear EXR
    /// beside `glb` (`{stem}_lightmap.exr` for a shared atlas, `{stem}_lightmap_{object}.exr`
    /// per object; also tone-mapped `.png` with the exposure if `options.png`), and at `glb`
    /// the polygons with `TEXCOORD_1` into them and the atlases as their unlit textures
    /// (`MOZ_lightmap` needs the author's glTF materials: refused). Returns the lightmap and
    /// the atlas files written.
    pub fn save_lightmap(
        &mut self,
        glb: impl AsRef<Path>,
        input: &display::InputMesh,
        layout: display::AtlasLayout,
        options: &display::LightmapOptions,
    ) -> Result<(display::Lightmap, Vec<std::path::PathBuf>)> {
        if options.materials != display::LightmapMaterials::Unlit {
            return Err(display::Error::Mismatch(
                "MOZ_lightmap keeps the author's own materials: it needs a glTF scene".into(),
            )
            .into());
        }
        self.save_lightmapped(
            glb.as_ref(),
            (layout, options),
            |solution| solution.lightmap(input, layout),
            |solution, lightmap| solution.bake_lightmap(lightmap, options.exposure),
        )
    }

    /// Writes the current solution as lightmaps laid out by `layout` over `asset`, the glTF
    /// file the scene was loaded from, in charts made for it: the atlases as
    /// [`Session::save_lightmap`] writes them, and at `glb` the user's own document with its
    /// hierarchy, materials and attributes, vertices split where charts meet and
    /// `TEXCOORD_1` into the atlases, its materials showing them as `options.materials` says
    /// ([`Solution::bake_lightmap_into_gltf`]). Returns the lightmap and the atlas files
    /// written.
    pub fn save_lightmap_into_gltf(
        &mut self,
        glb: impl AsRef<Path>,
        asset: &scene::GltfAsset,
        layout: display::AtlasLayout,
        options: &display::LightmapOptions,
    ) -> Result<(display::Lightmap, Vec<std::path::PathBuf>)> {
        self.save_lightmapped(
            glb.as_ref(),
            (layout, options),
            |solution| solution.lightmap_asset(asset, layout),
            |solution, lightmap| {
                solution.bake_lightmap_into_gltf(
                    asset,
                    lightmap,
                    options.exposure,
                    options.materials,
                )
            },
        )
    }

    /// The lightmap `make` lays out, its atlases written beside `glb` (laid out and written as
    /// the pair says) and the `.glb` that `bake` makes of it at `glb`, with the least memory
    /// (as [`Session::save_bake`]).
    fn save_lightmapped(
        &mut self,
        glb: &Path,
        (layout, options): (display::AtlasLayout, &display::LightmapOptions),
        make: impl FnOnce(&Solution<'_>) -> display::Result<display::Lightmap> + Send,
        bake: impl FnOnce(&Solution<'_>, &display::Lightmap) -> display::Result<display::GltfBake>
        + Send,
    ) -> Result<(display::Lightmap, Vec<std::path::PathBuf>)> {
        require_glb(glb, "lightmapped bake")?;
        self.on_pool(|solution| {
            let lightmap = make(solution)?;
            let written = write_atlases(glb, &lightmap, layout, options.exposure, options.png)?;
            bake(solution, &lightmap)?.save(glb)?;
            Ok((lightmap, written))
        })
    }

    /// Writes the current solution as a lightmap of `size × size` texels through the
    /// author's own lightmap coordinates of `asset` (`TEXCOORD_1`, see
    /// [`scene::GltfAsset::has_lightmap_uvs`]): the atlas beside `glb` as
    /// `{stem}_lightmap.exr` (and `.png` if `options.png`), and at `glb` the user's own
    /// document ([`Solution::bake_lightmap_onto_gltf`]). Returns the atlas and the files
    /// written.
    pub fn save_lightmap_onto_gltf(
        &mut self,
        glb: impl AsRef<Path>,
        asset: &scene::GltfAsset,
        size: u32,
        options: &display::LightmapOptions,
    ) -> Result<(display::Atlas, Vec<std::path::PathBuf>)> {
        let glb = glb.as_ref();
        require_glb(glb, "lightmapped bake")?;
        self.on_pool(|solution| {
            let atlas = solution.lightmap_gltf(asset, size)?;
            let stem = glb
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default();
            let mut written = Vec::new();
            let name = glb.with_file_name(format!("{stem}_lightmap"));
            write_atlas(
                &atlas.image,
                &name,
                options.exposure,
                options.png,
                &mut written,
            )?;
            solution
                .bake_lightmap_onto_gltf(asset, &atlas, options.exposure, options.materials)?
                .save(glb)?;
            Ok((atlas, written))
        })
    }

    /// `f` of the current solution with the least memory (as [`Session::save_bake`]): the
    /// shooting buffers freed, on a worker of the rayon pool.
    fn on_pool<T: Send>(&mut self, f: impl FnOnce(&Solution<'_>) -> Result<T> + Send) -> Result<T> {
        self.solver.release_shooting_buffers()?;
        let this = &*self;
        rayon::scope(|_| {
            let solution = match this.solution.get() {
                Some(values) => Solution::from_values(&this.scene, &this.solver, values)?,
                None => Solution::new(&this.scene, &this.solver, &this.display)?,
            };
            f(&solution)
        })
    }

    /// A bake onto the input made by `bake` from the current solution, written to the `.glb`
    /// `path` with the least memory (as [`Session::save_bake`]).
    fn save_onto(
        &mut self,
        path: &Path,
        bake: impl FnOnce(&Solution<'_>) -> display::Result<display::GltfBake> + Send,
    ) -> Result<Vec<display::OntoObject>> {
        require_glb(path, "bake onto the input")?;
        let objects = self.on_pool(|solution| {
            let bake = bake(solution)?;
            bake.save(path)?;
            Ok(bake.objects)
        })?;
        self.onto_input = Some(objects.clone());
        Ok(objects)
    }
}

/// Refuses `path` unless it names a `.glb`, which `what` writes.
fn require_glb(path: &Path, what: &'static str) -> Result<()> {
    if BakeFormat::from_path(path)? != BakeFormat::Glb {
        return Err(display::Error::UnknownFormat {
            path: path.to_owned(),
            what,
            expected: &["glb"],
        }
        .into());
    }
    Ok(())
}

/// Writes an atlas at `name` as `.exr` and, if `png`, as `.png` tone-mapped with `exposure`,
/// adding the paths to `written`.
fn write_atlas(
    image: &Image,
    name: &Path,
    exposure: display::Exposure,
    png: bool,
    written: &mut Vec<std::path::PathBuf>,
) -> Result<()> {
    let extensions: &[&str] = if png { &["exr", "png"] } else { &["exr"] };
    for extension in extensions {
        let path = name.with_extension(extension);
        let options = display::ImageOptions {
            exposure,
            ..Default::default()
        };
        image.save_with(&path, &options)?;
        written.push(path);
    }
    Ok(())
}

/// Writes every atlas of `lightmap` beside `glb` under [`atlas_names`] (see [`write_atlas`]);
/// the paths written.
fn write_atlases(
    glb: &Path,
    lightmap: &display::Lightmap,
    layout: display::AtlasLayout,
    exposure: display::Exposure,
    png: bool,
) -> Result<Vec<std::path::PathBuf>> {
    let mut written = Vec::new();
    for (atlas, name) in lightmap
        .atlases
        .iter()
        .zip(atlas_names(glb, lightmap, layout))
    {
        write_atlas(&atlas.image, &name, exposure, png, &mut written)?;
    }
    Ok(written)
}

/// The atlas files' paths without extension, beside `glb`: `{stem}_lightmap`, or per object
/// `{stem}_lightmap_{object}` (characters other than letters, digits, `-` and `_` as `_`; a
/// repeated name gets its atlas's index).
fn atlas_names(
    glb: &Path,
    lightmap: &display::Lightmap,
    layout: display::AtlasLayout,
) -> Vec<std::path::PathBuf> {
    let stem = glb
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let mut used = std::collections::HashSet::new();
    (0..lightmap.atlases.len())
        .map(|k| {
            let name = match layout {
                display::AtlasLayout::Shared(_) => format!("{stem}_lightmap"),
                display::AtlasLayout::PerObject(_) => {
                    let object = lightmap
                        .objects
                        .iter()
                        .find(|o| o.atlas == Some(k))
                        .map_or("", |o| o.name.as_str());
                    let clean: String = object
                        .chars()
                        .map(|c| {
                            if c.is_alphanumeric() || c == '-' || c == '_' {
                                c
                            } else {
                                '_'
                            }
                        })
                        .collect();
                    let name = format!("{stem}_lightmap_{clean}");
                    if used.insert(name.clone()) {
                        name
                    } else {
                        format!("{name}_{k}")
                    }
                }
            };
            glb.with_file_name(name)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn furnace(stop: Stop) -> Session {
        let scene = Scene::load(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../scenes/furnace.json"
        ))
        .unwrap();
        Session::builder(scene)
            .elements(96)
            .form_factors(FormFactorMethod::Analytic)
            .stop(stop)
            .build()
            .unwrap()
    }

    #[test]
    fn the_solution_is_kept_until_the_next_shot_and_a_resumed_solve_has_its_own_budget() {
        let mut session = furnace(Stop::below(1e-6).max_shots(5));
        assert_eq!(session.solve().unwrap(), StopReason::MaxShots);
        assert_eq!(session.solver().shots(), 5);
        let first = session.solution().vertex_radiosity().as_ptr();
        assert_eq!(session.solution().vertex_radiosity().as_ptr(), first);
        let before = session.solution().element_radiosity().to_vec();
        assert_eq!(session.solve().unwrap(), StopReason::MaxShots);
        assert_eq!(session.solver().shots(), 10);
        assert_ne!(session.solution().element_radiosity(), &before[..]);
        session.set_stop(Stop::below(1e-6)).unwrap();
        assert_eq!(session.solve().unwrap(), StopReason::Converged);
        assert!(session.set_stop(Stop::below(2.0)).is_err());
    }

    #[test]
    fn a_solution_saves_as_the_extension_says_and_names_the_ones_it_knows() {
        let mut session = furnace(Stop::below(1e-3));
        session.solve().unwrap();
        let dir = std::env::temp_dir().join(format!("radiosity-save-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let solution = session.solution();
        for name in ["f.glb", "f.ply", "f.obj", "f.exr", "f.png", "f.json"] {
            solution.save(dir.join(name)).unwrap();
        }
        let png = std::fs::read(dir.join("f.png")).unwrap();
        assert_eq!(&png[1..4], b"PNG");
        let ply = std::fs::read(dir.join("f.ply")).unwrap();
        assert!(ply.starts_with(b"ply\n"));
        let report = std::fs::read_to_string(dir.join("f.json")).unwrap();
        assert!(report.contains("\"objects\""), "{report}");
        let e = solution.save(dir.join("f.txt")).unwrap_err().to_string();
        assert!(
            e.contains("f.txt") && e.contains("glb") && e.contains("json"),
            "{e}"
        );
        assert!(!dir.join("f.txt").exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn the_first_mesh_size_set_replaces_the_scene_sizes_as_a_whole() {
        let session = furnace(Stop::default());
        assert_eq!(session.scene().mesh.elements, Some(96));
        assert_eq!(session.scene().mesh.patch_size, None);
        assert_eq!(session.scene().mesh.element_size, None);
        assert_eq!(
            session.solver().options().method.kind().name(),
            FormFactorMethod::Analytic.name()
        );
    }
}
