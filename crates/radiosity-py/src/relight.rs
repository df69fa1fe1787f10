//! `radiosity.relight`: a layered bake's light groups scaled and recombined, without solving.

use std::path::PathBuf;

use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use radiosity::display::{Exposure, RelightOptions, Scales};

/// Relights `baked` (a `.glb` or `.ply` written by `bake` with light groups) into `out`, as
/// `radiosity relight` does; returns the report (`--report`'s JSON) as a dict.
#[pyfunction]
#[pyo3(signature = (baked, out, scales, report=None, exposure=None))]
pub fn relight<'py>(
    py: Python<'py>,
    baked: PathBuf,
    out: PathBuf,
    scales: &Bound<'py, PyDict>,
    report: Option<PathBuf>,
    exposure: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let mut parsed = Scales::new();
    for (group, scale) in scales.iter() {
        let group: String = group
            .extract()
            .map_err(|_| PyTypeError::new_err("scales: the keys are group names (str)"))?;
        let scale = match scale.extract::<f32>() {
            Ok(s) => [s; 3],
            Err(_) => scale
                .extract::<(f32, f32, f32)>()
                .map(|(r, g, b)| [r, g, b])
                .map_err(|_| {
                    PyTypeError::new_err(format!(
                        "scales[{group:?}]: a scale is a float or a tuple of three floats"
                    ))
                })?,
        };
        parsed
            .set(&group, scale, "scales")
            .map_err(|e| PyValueError::new_err(crate::chain(&e)))?;
    }
    let exposure = match exposure {
        None => None,
        Some(e) => match e.extract::<String>().ok().as_deref() {
            Some("baked") => None,
            Some("auto") => Some(Exposure::Auto),
            Some(other) => {
                return Err(PyValueError::new_err(format!(
                    "exposure {other:?}: expected an EV (float), \"auto\" or \"baked\""
                )));
            }
            None => match e.extract::<f32>() {
                Ok(ev) if ev.is_finite() => Some(Exposure::Ev(ev)),
                _ => {
                    return Err(PyValueError::new_err(
                        "exposure: expected a finite EV, \"auto\" or \"baked\"",
                    ));
                }
            },
        },
    };
    let options = RelightOptions { exposure };
    let text = py
        .detach(|| {
            let relit = radiosity::relight(&baked, &out, &parsed, &options)?;
            if let Some(path) = &report {
                relit.save(path)?;
            }
            Ok::<_, radiosity::display::Error>(relit.to_json().to_string())
        })
        .map_err(|e| crate::to_py(radiosity::Error::Display(e)))?;
    py.import("json")?.call_method1("loads", (text,))
}
