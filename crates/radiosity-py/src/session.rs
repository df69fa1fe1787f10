//! `radiosity.Session`: configure, solve (GIL released, progress, Ctrl-C), and the solution
//! as numpy arrays, the report, bakes and images, as the `radiosity` command writes them.

use std::ops::ControlFlow;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Duration;

use numpy::ndarray::Array3;
use numpy::{PyArray2, PyArray3};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use radiosity::display::{
    AtlasLayout, BakeFormat, BakeOptions, Colours, Exposure, ImageFormat, ImageOptions, InputMesh,
    LightmapMaterials, LightmapOptions, OntoOptions, Quantity, RenderOptions, Shading, Tonemap,
};
use radiosity::glam::{DVec3, Vec3};
use radiosity::scene::{FormFactorMethod, GltfAsset, Orientation, Quality, Scene};
use radiosity::solve::{StepReport, Stop, StopReason};
use radiosity::{Session, SessionBuilder};

use crate::arrays;
use crate::scene::{PyScene, parse};
use crate::to_py;

/// A scene being solved. Settings default to the scene's own.
#[pyclass(name = "Session", module = "radiosity")]
#[derive(Debug)]
pub struct PySession {
    session: Session,
    /// The scene as given, for bakes onto the input.
    input: Arc<Scene>,
    /// The file the scene was loaded from, for bakes onto a glTF document.
    loaded_from: Option<PathBuf>,
    /// `threads` workers, else rayon's global pool.
    pool: Option<rayon::ThreadPool>,
}

/// One shot, as the progress callback sees it.
#[pyclass(name = "Step", module = "radiosity", frozen, get_all)]
#[derive(Clone, Debug)]
pub struct PyStep {
    /// Shots so far, this one included.
    shots: u64,
    /// Unshot power over emitted power after the shot.
    unshot_fraction: f64,
    /// Seconds spent shooting so far.
    elapsed: f64,
    /// Visibility rays the shot traced.
    rays: u64,
}

impl From<&StepReport> for PyStep {
    fn from(step: &StepReport) -> Self {
        Self {
            shots: step.shots,
            unshot_fraction: step.unshot_fraction,
            elapsed: step.elapsed.as_secs_f64(),
            rays: step.rays,
        }
    }
}

#[pymethods]
impl PyStep {
    fn __repr__(&self) -> String {
        format!(
            "Step(shots={}, unshot_fraction={:.6}, elapsed={:.3}, rays={})",
            self.shots, self.unshot_fraction, self.elapsed, self.rays
        )
    }
}

/// One scene object's display mesh with the solution at its vertices.
#[pyclass(name = "BakedObject", module = "radiosity", frozen, get_all)]
#[derive(Debug)]
pub struct PyBakedObject {
    /// The scene object's name.
    name: String,
    /// (n, 3) float32, world space.
    vertices: Py<PyArray2<f32>>,
    /// (n, 3) float32 unit normals.
    normals: Py<PyArray2<f32>>,
    /// (m, 3) uint32, counter-clockwise seen from the front.
    triangles: Py<PyArray2<u32>>,
    /// (n, 3) float32 outgoing radiance L = B/π, linear.
    radiance: Py<PyArray2<f32>>,
    /// (n, 3) float32 radiosity B = π·L, W·m⁻².
    radiosity: Py<PyArray2<f32>>,
}

#[pymethods]
impl PyBakedObject {
    fn __repr__(&self, py: Python<'_>) -> String {
        use numpy::PyUntypedArrayMethods as _;
        format!(
            "BakedObject({:?}, {} vertices, {} triangles)",
            self.name,
            self.vertices.bind(py).shape()[0],
            self.triangles.bind(py).shape()[0]
        )
    }
}

/// The solution carried onto a mesh of the caller's ([`PySession::onto`]).
#[pyclass(name = "Transfer", module = "radiosity", frozen, get_all)]
#[derive(Debug)]
pub struct PyTransfer {
    /// (n, 3) float32, the quantity asked for at each vertex.
    values: Py<PyArray2<f32>>,
    /// (n, 3) float32 outgoing radiance at each vertex.
    radiance: Py<PyArray2<f32>>,
    /// √(∫(V − L)² / ∫L²) over the mesh: how far the vertex values are from the solution.
    relative_rms: f64,
    /// The share of the mesh's area that the object's solution covers.
    coverage: f64,
}

/// The name Python sees for a stop reason.
fn reason_name(reason: StopReason) -> &'static str {
    match reason {
        StopReason::Converged => "converged",
        StopReason::MaxShots => "max-shots",
        StopReason::TimeLimit => "time-limit",
        StopReason::Cancelled => "cancelled",
        StopReason::NothingToShoot => "nothing-to-shoot",
    }
}

/// `f` on `pool` if given, else on the caller's thread (rayon's global pool).
fn on<T: Send>(pool: Option<&rayon::ThreadPool>, f: impl FnOnce() -> T + Send) -> T {
    match pool {
        Some(pool) => pool.install(f),
        None => f(),
    }
}

/// `--exposure`'s meaning: the EV given, else automatic.
fn exposure(ev: Option<f32>) -> Exposure {
    ev.map_or(Exposure::Auto, Exposure::Ev)
}

/// A `ValueError` with `message`.
fn value_error(message: impl Into<String>) -> PyErr {
    PyValueError::new_err(message.into())
}

/// The settings of a new session, as `radiosity bake`'s flags set them.
#[derive(Debug, Default)]
struct Settings {
    method: Option<String>,
    quality: Option<String>,
    elements: Option<u32>,
    patch_size: Option<f32>,
    element_size: Option<f32>,
    stop: Option<f64>,
    max_shots: Option<u64>,
    time_limit: Option<f64>,
    seed: Option<u64>,
    orientation: Option<String>,
}

impl Settings {
    /// `builder` with the settings given applied, as the command line applies its flags.
    fn configure(&self, mut builder: SessionBuilder) -> PyResult<SessionBuilder> {
        let positive = |v: Option<f32>, what: &str| -> PyResult<()> {
            match v {
                Some(v) if !(v.is_finite() && v > 0.0) => Err(value_error(format!(
                    "{what} must be a positive number, not {v}"
                ))),
                _ => Ok(()),
            }
        };
        positive(self.patch_size, "patch_size")?;
        positive(self.element_size, "element_size")?;
        if let Some(v) = self.patch_size {
            builder = builder.patch_size(v);
        }
        if let Some(v) = self.element_size {
            builder = builder.element_size(v);
        }
        if let Some(n) = self.elements {
            if n == 0 {
                return Err(value_error("elements must be at least 1"));
            }
            builder = builder.elements(n);
        }
        if let Some(m) = &self.method {
            builder = builder.form_factors(parse::<FormFactorMethod>(m)?);
        }
        if let Some(q) = &self.quality {
            builder = builder.quality(parse::<Quality>(q)?);
        }
        if let Some(s) = self.seed {
            builder = builder.seed(s);
        }
        if let Some(o) = &self.orientation {
            builder = builder.orientation(parse::<Orientation>(o)?);
        }
        if let Some(f) = self.stop.filter(|f| !(*f > 0.0 && *f < 1.0)) {
            return Err(value_error(format!(
                "stop must be a number in (0, 1), not {f}"
            )));
        }
        if let Some(t) = self.time_limit.filter(|t| !(t.is_finite() && *t > 0.0)) {
            return Err(value_error(format!(
                "time_limit must be a positive number of seconds, not {t}"
            )));
        }
        let scene = builder.current_stop();
        let stop = Stop {
            unshot_fraction: self.stop.unwrap_or(scene.unshot_fraction),
            max_shots: self.max_shots.or(scene.max_shots),
            time_limit: self
                .time_limit
                .map(Duration::from_secs_f64)
                .or(scene.time_limit),
        };
        Ok(builder.stop(stop))
    }
}

impl PySession {
    /// Shoots until a stop criterion holds or `progress` breaks, with the GIL released; each
    /// shot re-takes it to look for Ctrl-C and to call `callback`. A Python error (Ctrl-C's
    /// `KeyboardInterrupt`, or the callback's own) stops the solve and is returned.
    fn run(
        &mut self,
        py: Python<'_>,
        callback: Option<&Py<PyAny>>,
        once: bool,
    ) -> PyResult<(StopReason, Option<PyStep>)> {
        let mut failure: Option<PyErr> = None;
        let mut last: Option<PyStep> = None;
        let Self { session, pool, .. } = self;
        let result = py.detach(|| {
            on(pool.as_ref(), || {
                session.solve_with(|step| {
                    let seen = PyStep::from(step);
                    let flow = Python::attach(|py| -> PyResult<bool> {
                        py.check_signals()?;
                        match callback {
                            Some(callback) => {
                                let answer = callback.call1(py, (seen.clone(),))?;
                                let answer = answer.bind(py);
                                Ok(answer.is_none() || answer.is_truthy()?)
                            }
                            None => Ok(true),
                        }
                    });
                    last = Some(seen);
                    match flow {
                        Ok(true) if !once => ControlFlow::Continue(()),
                        Ok(_) => ControlFlow::Break(()),
                        Err(e) => {
                            failure = Some(e);
                            ControlFlow::Break(())
                        }
                    }
                })
            })
        });
        if let Some(e) = failure {
            return Err(e);
        }
        let reason = result.map_err(to_py)?;
        Ok((reason, last))
    }
}

#[pymethods]
impl PySession {
    #[new]
    #[pyo3(signature = (
        scene, *, method = None, quality = None, elements = None, patch_size = None,
        element_size = None, stop = None, max_shots = None, time_limit = None, seed = None,
        orientation = None, threads = None
    ))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        scene: &Bound<'_, PyAny>,
        method: Option<String>,
        quality: Option<String>,
        elements: Option<u32>,
        patch_size: Option<f32>,
        element_size: Option<f32>,
        stop: Option<f64>,
        max_shots: Option<u64>,
        time_limit: Option<f64>,
        seed: Option<u64>,
        orientation: Option<String>,
        threads: Option<usize>,
    ) -> PyResult<Self> {
        let (input, loaded_from) = match scene.cast::<PyScene>() {
            Ok(s) => {
                let s = s.get();
                (s.scene.clone(), s.loaded_from.clone())
            }
            Err(_) => {
                let path: PathBuf = scene.extract().map_err(|_| {
                    value_error("scene must be a radiosity.Scene or the path of a scene file")
                })?;
                let loaded = crate::scene::load(py, path.clone())?;
                (loaded.scene, Some(path))
            }
        };
        let settings = Settings {
            method,
            quality,
            elements,
            patch_size,
            element_size,
            stop,
            max_shots,
            time_limit,
            seed,
            orientation,
        };
        let builder = settings.configure(Session::builder((*input).clone()))?;
        let pool = match threads {
            Some(0) => return Err(value_error("threads must be at least 1")),
            Some(n) => Some(
                rayon::ThreadPoolBuilder::new()
                    .num_threads(n)
                    .build()
                    .map_err(|e| value_error(format!("cannot start {n} worker threads: {e}")))?,
            ),
            None => None,
        };
        let session = py
            .detach(|| on(pool.as_ref(), || builder.build()))
            .map_err(to_py)?;
        Ok(Self {
            session,
            input,
            loaded_from,
            pool,
        })
    }

    /// Shoots until a stop criterion holds, `progress` returns False, or Ctrl-C (which
    /// raises KeyboardInterrupt; the solution so far stays valid). Returns why it stopped.
    #[pyo3(signature = (progress = None))]
    fn solve(&mut self, py: Python<'_>, progress: Option<Py<PyAny>>) -> PyResult<&'static str> {
        if progress.as_ref().is_some_and(|p| !p.bind(py).is_callable()) {
            return Err(value_error("progress must be callable"));
        }
        let (reason, _) = self.run(py, progress.as_ref(), false)?;
        Ok(reason_name(reason))
    }

    /// One shot; None when the stop already holds or nothing is left to shoot.
    fn step(&mut self, py: Python<'_>) -> PyResult<Option<PyStep>> {
        let (reason, step) = self.run(py, None, true)?;
        Ok(step.filter(|_| reason == StopReason::Cancelled))
    }

    /// The scene as given to the session.
    #[getter]
    fn scene(&self) -> PyScene {
        PyScene {
            scene: self.input.clone(),
            loaded_from: self.loaded_from.clone(),
        }
    }

    /// Shots so far.
    #[getter]
    fn shots(&self) -> u64 {
        self.session.solver().shots()
    }

    /// Unshot power over emitted power.
    #[getter]
    fn unshot_fraction(&self) -> f64 {
        self.session.solver().unshot_fraction()
    }

    /// Leaf elements of the mesh.
    #[getter]
    fn n_elements(&self) -> usize {
        self.session.solver().mesh().n_leaves()
    }

    /// Patches (shooters) of the mesh.
    #[getter]
    fn n_patches(&self) -> usize {
        self.session.solver().mesh().n_patches()
    }

    /// The report `radiosity bake --report` writes, as a dict.
    fn report<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let text = {
            let session = &self.session;
            py.detach(|| {
                on(self.pool.as_ref(), || {
                    session.report().to_json().to_string()
                })
            })
        };
        py.import("json")?.call_method1("loads", (text,))
    }

    /// Per scene object, its display mesh with radiance and radiosity at the vertices.
    fn objects(&self, py: Python<'_>) -> PyResult<Vec<PyBakedObject>> {
        let session = &self.session;
        let bake = py.detach(|| on(self.pool.as_ref(), || session.bake()));
        Ok(bake
            .objects
            .into_iter()
            .map(|o| {
                let radiosity: Vec<Vec3> = o
                    .radiance
                    .iter()
                    .map(|l| *l * std::f32::consts::PI)
                    .collect();
                PyBakedObject {
                    vertices: arrays::vec3s(py, &o.positions).unbind(),
                    normals: arrays::vec3s(py, &o.normals).unbind(),
                    triangles: arrays::triangles(py, &o.triangles).unbind(),
                    radiance: arrays::vec3s(py, &o.radiance).unbind(),
                    radiosity: arrays::vec3s(py, &radiosity).unbind(),
                    name: o.name,
                }
            })
            .collect())
    }

    /// Per leaf element: object index, area, centroid, normal, reflectance, radiosity and
    /// radiance, as arrays in one dict.
    fn elements<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let solution = self.session.solution();
        let mesh = solution.mesh();
        let leaves = mesh.leaves();
        let pick = |of: &[Vec3]| -> Vec<Vec3> { leaves.iter().map(|e| of[e.index()]).collect() };
        let radiosity = solution.element_radiosity();
        let radiance: Vec<DVec3> = radiosity
            .iter()
            .map(|b| *b / std::f64::consts::PI)
            .collect();
        let d = PyDict::new(py);
        d.set_item(
            "object",
            arrays::owned1(
                py,
                leaves
                    .iter()
                    .map(|e| mesh.element_object()[e.index()])
                    .collect(),
            ),
        )?;
        d.set_item(
            "area",
            arrays::owned1(
                py,
                leaves
                    .iter()
                    .map(|e| f64::from(mesh.element_areas()[e.index()]))
                    .collect(),
            ),
        )?;
        d.set_item("centroid", arrays::vec3s(py, &pick(mesh.element_centres())))?;
        d.set_item("normal", arrays::vec3s(py, &pick(mesh.element_normals())))?;
        d.set_item(
            "reflectance",
            arrays::vec3s(py, &pick(mesh.element_reflectance())),
        )?;
        d.set_item("radiosity", arrays::dvec3s(py, radiosity))?;
        d.set_item("radiance", arrays::dvec3s(py, &radiance))?;
        Ok(d)
    }

    /// The solution on a mesh of the caller's lying on scene object `object` (name or index):
    /// each vertex the hat-function-weighted mean over its triangles, as `bake --onto input`.
    #[pyo3(signature = (object, vertices, triangles, quantity = "radiance"))]
    fn onto(
        &self,
        py: Python<'_>,
        object: &Bound<'_, PyAny>,
        vertices: &Bound<'_, PyAny>,
        triangles: &Bound<'_, PyAny>,
        quantity: &str,
    ) -> PyResult<PyTransfer> {
        let names: Vec<&str> = self
            .session
            .scene()
            .objects
            .iter()
            .map(|o| o.name.as_str())
            .collect();
        let index = match object.extract::<usize>() {
            Ok(i) if i < names.len() => i,
            Ok(i) => {
                return Err(value_error(format!(
                    "object {i} does not exist (the scene has {})",
                    names.len()
                )));
            }
            Err(_) => {
                let name: String = object
                    .extract()
                    .map_err(|_| value_error("object must be a name or an index"))?;
                names
                    .iter()
                    .position(|n| *n == name)
                    .ok_or_else(|| value_error(format!("the scene has no object named '{name}'")))?
            }
        };
        let quantity = match quantity {
            "radiance" => Quantity::Radiance,
            "light" => Quantity::Light,
            other => {
                return Err(value_error(format!(
                    "quantity must be 'radiance' or 'light', not '{other}'"
                )));
            }
        };
        let positions = arrays::points(vertices, "vertices")?;
        let triangles = arrays::triangle_indices(triangles, positions.len())?;
        let session = &self.session;
        let transfer = py.detach(|| {
            on(self.pool.as_ref(), || {
                session
                    .solution()
                    .onto(index)
                    .transfer(&positions, &triangles, quantity)
            })
        });
        Ok(PyTransfer {
            values: arrays::vec3s(py, &transfer.values).unbind(),
            radiance: arrays::vec3s(py, &transfer.radiance).unbind(),
            relative_rms: transfer.relative_rms(),
            coverage: if transfer.area > 0.0 {
                transfer.covered_area / transfer.area
            } else {
                0.0
            },
        })
    }

    /// Writes the bake as `radiosity bake` does (format from the extension); returns the
    /// files written.
    #[pyo3(signature = (
        path, *, onto = "elements", colours = "auto", exposure = None, ascii = false,
        lightmap = None, lightmap_texel = None, lightmap_png = false, lightmap_material = "unlit"
    ))]
    #[allow(clippy::too_many_arguments)]
    fn bake(
        &mut self,
        py: Python<'_>,
        path: PathBuf,
        onto: &str,
        colours: &str,
        exposure: Option<f32>,
        ascii: bool,
        lightmap: Option<u32>,
        lightmap_texel: Option<f64>,
        lightmap_png: bool,
        lightmap_material: &str,
    ) -> PyResult<Vec<String>> {
        let format = BakeFormat::from_path(&path).map_err(|e| to_py(e.into()))?;
        let input_onto = match onto {
            "elements" => false,
            "input" => true,
            other => {
                return Err(value_error(format!(
                    "onto must be 'elements' or 'input', not '{other}'"
                )));
            }
        };
        let materials = match lightmap_material {
            "unlit" => LightmapMaterials::Unlit,
            "moz" => LightmapMaterials::MozLightmap,
            other => {
                return Err(value_error(format!(
                    "lightmap_material must be 'unlit' or 'moz', not '{other}'"
                )));
            }
        };
        let colours = match colours {
            "auto" => Colours::Auto,
            "radiance" => Colours::Radiance,
            "light" => Colours::Light,
            other => {
                return Err(value_error(format!(
                    "colours must be 'auto', 'radiance' or 'light', not '{other}'"
                )));
            }
        };
        if colours != Colours::Auto && !input_onto {
            return Err(value_error("colours applies to onto='input' only"));
        }
        let layout = match (lightmap, lightmap_texel) {
            (Some(_), Some(_)) => {
                return Err(value_error("give lightmap or lightmap_texel, not both"));
            }
            (Some(size), None) => Some(AtlasLayout::Shared(size)),
            (None, Some(density)) => Some(AtlasLayout::PerObject(density)),
            (None, None) if lightmap_png || materials != LightmapMaterials::Unlit => {
                return Err(value_error(
                    "lightmap_png and lightmap_material need lightmap or lightmap_texel",
                ));
            }
            (None, None) => None,
        };
        if (layout.is_some() || input_onto) && format != BakeFormat::Glb {
            return Err(value_error(format!(
                "{}: bakes onto the input and lightmaps are written as .glb",
                path.display()
            )));
        }
        if let Some(layout) = layout {
            layout.validate().map_err(|e| to_py(e.into()))?;
        }
        let (session, input, pool) = (&mut self.session, &self.input, self.pool.as_ref());
        let loaded_from = self.loaded_from.as_deref();
        let written: radiosity::Result<Vec<PathBuf>> = py.detach(|| {
            on(pool, || {
                // The user's own glTF document, read once, where the bake goes onto it.
                let asset = match loaded_from {
                    Some(file) if layout.is_some() || input_onto => GltfAsset::of_scene_file(file)?,
                    _ => None,
                };
                let onto_options = OntoOptions {
                    exposure: self::exposure(exposure),
                    colours,
                };
                let lightmap_options = LightmapOptions {
                    exposure: self::exposure(exposure),
                    png: lightmap_png,
                    materials,
                };
                let mut files = vec![path.clone()];
                match (layout, asset) {
                    (Some(AtlasLayout::Shared(size)), Some(asset)) if asset.has_lightmap_uvs() => {
                        let (_, written) = session.save_lightmap_onto_gltf(
                            &path,
                            &asset,
                            size,
                            &lightmap_options,
                        )?;
                        files.extend(written);
                    }
                    (Some(layout), Some(asset)) => {
                        let (_, written) = session.save_lightmap_into_gltf(
                            &path,
                            &asset,
                            layout,
                            &lightmap_options,
                        )?;
                        files.extend(written);
                    }
                    (Some(layout), None) => {
                        let mesh = InputMesh::from_scene(input);
                        let (_, written) =
                            session.save_lightmap(&path, &mesh, layout, &lightmap_options)?;
                        files.extend(written);
                    }
                    (None, Some(asset)) => {
                        session.save_bake_onto_gltf(&path, &asset, &onto_options)?;
                    }
                    (None, None) if input_onto => {
                        let mesh = InputMesh::from_scene(input);
                        session.save_bake_onto_mesh(&path, &mesh, &onto_options)?;
                    }
                    (None, None) => {
                        let options = BakeOptions {
                            exposure: self::exposure(exposure),
                            ascii,
                        };
                        session.save_bake(&path, &options)?;
                        if format == BakeFormat::Obj {
                            files.push(path.with_extension("mtl"));
                        }
                    }
                }
                Ok(files)
            })
        });
        Ok(written
            .map_err(to_py)?
            .into_iter()
            .map(|p| p.display().to_string())
            .collect())
    }

    /// Renders from the scene's camera with the changes given (as `radiosity render`); writes
    /// `path` (.exr or .png) if given; returns the linear radiance image (height, width, 3).
    #[pyo3(signature = (
        path = None, *, width = None, height = None, camera_position = None,
        camera_target = None, camera_up = None, fov_y = None, shading = "gouraud",
        supersampling = 4, specular = false, exposure = None, tonemap = "clamp"
    ))]
    #[allow(clippy::too_many_arguments)]
    fn render<'py>(
        &self,
        py: Python<'py>,
        path: Option<PathBuf>,
        width: Option<u32>,
        height: Option<u32>,
        camera_position: Option<&Bound<'_, PyAny>>,
        camera_target: Option<&Bound<'_, PyAny>>,
        camera_up: Option<&Bound<'_, PyAny>>,
        fov_y: Option<f32>,
        shading: &str,
        supersampling: u32,
        specular: bool,
        exposure: Option<f32>,
        tonemap: &str,
    ) -> PyResult<Bound<'py, PyArray3<f32>>> {
        if let Some(path) = &path {
            ImageFormat::from_path(path).map_err(|e| to_py(e.into()))?;
        }
        let mut camera = self.session.scene().camera;
        if let Some(p) = camera_position {
            camera.position = arrays::vec3(p, "camera_position")?;
        }
        if let Some(t) = camera_target {
            camera.target = arrays::vec3(t, "camera_target")?;
        }
        if let Some(u) = camera_up {
            camera.up = arrays::vec3(u, "camera_up")?;
        }
        if let Some(f) = fov_y {
            camera.fov_y_deg = f;
        }
        camera.width = width.unwrap_or(camera.width);
        camera.height = height.unwrap_or(camera.height);
        if !(1..=16).contains(&supersampling) {
            return Err(value_error(format!(
                "supersampling must be in 1..=16, not {supersampling}"
            )));
        }
        let options = RenderOptions {
            camera,
            shading: parse::<Shading>(shading)?,
            supersampling,
            specular,
        };
        options.validate().map_err(|e| to_py(e.into()))?;
        let image_options = ImageOptions {
            exposure: self::exposure(exposure),
            tonemap: parse::<Tonemap>(tonemap)?,
        };
        let session = &self.session;
        let image = py
            .detach(|| {
                on(self.pool.as_ref(), || -> radiosity::Result<_> {
                    let image = session.render(&options)?;
                    if let Some(path) = &path {
                        image.save_with(path, &image_options)?;
                    }
                    Ok(image)
                })
            })
            .map_err(to_py)?;
        let (w, h) = (image.width() as usize, image.height() as usize);
        let flat: Vec<f32> = image
            .into_pixels()
            .into_iter()
            .flat_map(|p| p.to_array())
            .collect();
        let array =
            Array3::from_shape_vec((h, w, 3), flat).expect("an image holds width × height pixels");
        Ok(PyArray3::from_owned_array(py, array))
    }

    fn __repr__(&self) -> String {
        format!(
            "Session({:?}, {} elements, {} patches, {} shots, {:.4}% unshot)",
            self.input.source.display().to_string(),
            self.n_elements(),
            self.n_patches(),
            self.shots(),
            100.0 * self.unshot_fraction()
        )
    }
}
