//! The `radiosity` Python package's compiled module (`radiosity._radiosity`): scenes loaded or
//! built from numpy arrays, sessions that solve with the GIL released, and the solution as
//! numpy arrays, reports, bakes and images, as the `radiosity` command writes them.
//!
//! The typed interface is `python/radiosity/_radiosity.pyi`; the Python package re-exports it.
#![deny(missing_docs)]

mod arrays;
mod outputs;
mod relight;
mod results;
mod scene;
mod session;

use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;

create_exception!(
    _radiosity,
    RadiosityError,
    PyException,
    "A stage of the pipeline failed; the message is the library's (file, line, value)."
);
create_exception!(
    _radiosity,
    RadiosityWarning,
    pyo3::exceptions::PyUserWarning,
    "Odd but valid input the library accepted (a texture it could not read, faces of zero area, ...)."
);
create_exception!(
    _radiosity,
    SceneError,
    RadiosityError,
    "The scene is bad input: a file that cannot be read or parsed, or a value out of range."
);

/// The library's error as a Python exception: [`SceneError`] for bad input, else
/// [`RadiosityError`], with the whole chain of causes in the message.
pub(crate) fn to_py(error: radiosity::Error) -> PyErr {
    let message = chain(&error);
    match error {
        radiosity::Error::Scene(_) => SceneError::new_err(message),
        _ => RadiosityError::new_err(message),
    }
}

/// Issues each of `scene`'s warnings as a Python [`RadiosityWarning`] (shown once per message
/// by Python's default filter, and catchable with the `warnings` module).
pub(crate) fn warn_scene(py: Python<'_>, scene: &radiosity::Scene) -> PyResult<()> {
    let category = py.get_type::<RadiosityWarning>();
    for warning in &scene.warnings {
        let message = std::ffi::CString::new(warning.to_string().replace('\0', " "))
            .expect("no NUL is left in the message");
        PyErr::warn(py, &category, &message, 1)?;
    }
    Ok(())
}

/// `error` and its sources, joined by `: ` (as the command line prints them), each cause once.
pub(crate) fn chain(error: &dyn std::error::Error) -> String {
    let mut message = error.to_string();
    let mut source = error.source();
    while let Some(cause) = source {
        let text = cause.to_string();
        if !message.contains(&text) {
            message.push_str(": ");
            message.push_str(&text);
        }
        source = cause.source();
    }
    message
}

#[pymodule]
fn _radiosity(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("RadiosityError", py.get_type::<RadiosityError>())?;
    m.add("SceneError", py.get_type::<SceneError>())?;
    m.add("RadiosityWarning", py.get_type::<RadiosityWarning>())?;
    m.add_function(wrap_pyfunction!(scene::load, m)?)?;
    m.add_function(wrap_pyfunction!(relight::relight, m)?)?;
    m.add_class::<scene::PyScene>()?;
    m.add_class::<scene::PySceneBuilder>()?;
    m.add_class::<session::PySession>()?;
    m.add_class::<session::PyStep>()?;
    m.add_class::<results::PyBakedObject>()?;
    m.add_class::<results::PyTransfer>()?;
    Ok(())
}
