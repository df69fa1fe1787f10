//! `radiosity.Session`: configure, solve (GIL released, progress, Ctrl-C), and the solution
//! as numpy arrays, the report, bakes and images, as the `radiosity` command writes them.

use std::ops::ControlFlow;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, RecvTimeoutError};
use std::time::Duration;

use numpy::PyArray3;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use radiosity::display::Exposure;
use radiosity::scene::{FormFactorMethod, Orientation, Quality, Scene};
use radiosity::solve::{StepReport, StopReason};
use radiosity::{Session, SessionBuilder};

use crate::results::{PyBakedObject, PyTransfer};
use crate::scene::{PyScene, parse};
use crate::to_py;

/// A scene being solved. Settings default to the scene's own.
#[pyclass(name = "Session", module = "radiosity")]
#[derive(Debug)]
pub struct PySession {
    pub(crate) session: Session,
    /// The scene as given, for bakes onto the input.
    pub(crate) input: Arc<Scene>,
    /// The file the scene was loaded from, for bakes onto a glTF document.
    pub(crate) loaded_from: Option<PathBuf>,
    /// `threads` workers, else rayon's global pool.
    pub(crate) pool: Option<rayon::ThreadPool>,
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
pub(crate) fn on<T: Send>(pool: Option<&rayon::ThreadPool>, f: impl FnOnce() -> T + Send) -> T {
    match pool {
        Some(pool) => pool.install(f),
        None => f(),
    }
}

/// `--exposure`'s meaning: the EV given, else automatic.
pub(crate) fn exposure(ev: Option<f32>) -> Exposure {
    ev.map_or(Exposure::Auto, Exposure::Ev)
}

/// A `ValueError` with `message`.
pub(crate) fn value_error(message: impl Into<String>) -> PyErr {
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
    groups: Option<String>,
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
        if let Some(g) = &self.groups {
            builder = builder.groups(parse::<radiosity::scene::Grouping>(g)?);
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
        Ok(builder.amend_stop(
            self.stop,
            self.max_shots,
            self.time_limit.map(Duration::from_secs_f64),
        ))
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
        let Self { session, pool, .. } = self;
        let pool = pool.as_ref();
        // The solve runs on a thread of its own (a worker of `pool`, if given); this thread,
        // which Python delivers signals to, calls the progress callback at each shot and looks
        // for Ctrl-C meanwhile, so both work whatever thread does the shooting.
        let (to_caller, from_solver) = mpsc::channel::<Message>();
        let (to_solver, from_caller) = mpsc::channel::<bool>();
        let stop = AtomicBool::new(false);
        let mut failure: Option<PyErr> = None;
        let mut last: Option<PyStep> = None;
        let (stop, failure_at, last_at) = (&stop, &mut failure, &mut last);
        let result = py.detach(move || {
            std::thread::scope(move |scope| {
                let solver = scope.spawn(move || {
                    on(pool, move || {
                        let result = session.solve_with(|step| {
                            let go_on = !stop.load(Ordering::Relaxed)
                                && to_caller.send(Message::Step(PyStep::from(step))).is_ok()
                                && from_caller.recv().unwrap_or(false);
                            if go_on && !once {
                                ControlFlow::Continue(())
                            } else {
                                ControlFlow::Break(())
                            }
                        });
                        // The caller waits for this message; if it has gone, nobody listens.
                        let _ = to_caller.send(Message::Done);
                        result
                    })
                });
                loop {
                    match from_solver.recv_timeout(SIGNAL_POLL) {
                        Ok(Message::Step(step)) => {
                            let answer = Python::attach(|py| -> PyResult<bool> {
                                py.check_signals()?;
                                match callback {
                                    Some(callback) => {
                                        let answer = callback.call1(py, (step.clone(),))?;
                                        let answer = answer.bind(py);
                                        Ok(answer.is_none() || answer.is_truthy()?)
                                    }
                                    None => Ok(true),
                                }
                            });
                            *last_at = Some(step);
                            let go_on = match answer {
                                Ok(go_on) => go_on,
                                Err(e) => {
                                    *failure_at = Some(e);
                                    false
                                }
                            };
                            // The solver waits for the answer; it has stopped if it is gone.
                            let _ = to_solver.send(go_on);
                        }
                        Ok(Message::Done) | Err(RecvTimeoutError::Disconnected) => break,
                        Err(RecvTimeoutError::Timeout) => {
                            if let Err(e) = Python::attach(|py| py.check_signals()) {
                                *failure_at = Some(e);
                                stop.store(true, Ordering::Relaxed);
                            }
                        }
                    }
                }
                solver
                    .join()
                    .expect("the solve does not panic: it returns errors")
            })
        });
        if let Some(e) = failure {
            return Err(e);
        }
        let reason = result.map_err(to_py)?;
        Ok((reason, last))
    }
}

/// What the solving thread tells the caller's.
enum Message {
    /// A shot was made; the solver waits for whether to go on.
    Step(PyStep),
    /// The solve has returned.
    Done,
}

/// How often the caller's thread looks for Ctrl-C while a shot takes long.
const SIGNAL_POLL: Duration = Duration::from_millis(50);

#[pymethods]
impl PySession {
    #[new]
    #[pyo3(signature = (
        scene, *, method = None, quality = None, elements = None, patch_size = None,
        element_size = None, stop = None, max_shots = None, time_limit = None, seed = None,
        orientation = None, threads = None, groups = None
    ))]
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
        groups: Option<String>,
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
            groups,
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
        crate::results::objects(self, py)
    }

    /// Per leaf element: object index, area, centroid, normal, reflectance, radiosity and
    /// radiance, as arrays in one dict.
    fn elements<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        crate::results::elements(self, py)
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
        crate::results::onto(self, py, object, vertices, triangles, quantity)
    }

    /// Writes the bake as `radiosity bake` does (format from the extension); returns the
    /// files written.
    #[pyo3(signature = (
        path, *, onto = "elements", colours = "auto", exposure = None, ascii = false,
        lightmap = None, lightmap_texel = None, lightmap_png = false, lightmap_material = "unlit"
    ))]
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
        crate::outputs::bake(
            self,
            py,
            path,
            onto,
            colours,
            exposure,
            ascii,
            lightmap,
            lightmap_texel,
            lightmap_png,
            lightmap_material,
        )
    }

    /// Renders from the scene's camera with the changes given (as `radiosity render`); writes
    /// `path` (.exr or .png) if given; returns the linear radiance image (height, width, 3).
    #[pyo3(signature = (
        path = None, *, width = None, height = None, camera_position = None,
        camera_target = None, camera_up = None, fov_y = None, shading = "gouraud",
        supersampling = 4, specular = false, exposure = None, tonemap = "clamp"
    ))]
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
        crate::outputs::render(
            self,
            py,
            path,
            width,
            height,
            camera_position,
            camera_target,
            camera_up,
            fov_y,
            shading,
            supersampling,
            specular,
            exposure,
            tonemap,
        )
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
