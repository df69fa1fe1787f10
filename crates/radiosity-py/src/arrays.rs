//! Between numpy and the library's types: array-likes in (checked shapes, finite values),
//! owned arrays out (the Rust buffer handed to numpy, not copied again).

use numpy::ndarray::{Array1, Array2};
use numpy::{AllowTypeChange, PyArray1, PyArray2, PyArrayLike1, PyArrayLike2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use radiosity::glam::{DVec3, Vec2, Vec3};

/// A `(n, 3)` array of `f32` rows, moved to numpy.
pub(crate) fn vec3s<'py>(py: Python<'py>, rows: &[Vec3]) -> Bound<'py, PyArray2<f32>> {
    let flat: Vec<f32> = rows.iter().flat_map(|v| v.to_array()).collect();
    owned2(py, flat, rows.len(), 3)
}

/// A `(n, 3)` array of `f64` rows, moved to numpy.
pub(crate) fn dvec3s<'py>(py: Python<'py>, rows: &[DVec3]) -> Bound<'py, PyArray2<f64>> {
    let flat: Vec<f64> = rows.iter().flat_map(|v| v.to_array()).collect();
    owned2(py, flat, rows.len(), 3)
}

/// A `(n, 3)` array of `u32` triangles, moved to numpy.
pub(crate) fn triangles<'py>(py: Python<'py>, rows: &[[u32; 3]]) -> Bound<'py, PyArray2<u32>> {
    let flat: Vec<u32> = rows.iter().flatten().copied().collect();
    owned2(py, flat, rows.len(), 3)
}

/// A `(n,)` array, moved to numpy.
pub(crate) fn owned1<T: numpy::Element>(py: Python<'_>, values: Vec<T>) -> Bound<'_, PyArray1<T>> {
    PyArray1::from_owned_array(py, Array1::from_vec(values))
}

/// `flat` as a `(rows, columns)` array, moved to numpy.
fn owned2<T: numpy::Element>(
    py: Python<'_>,
    flat: Vec<T>,
    rows: usize,
    columns: usize,
) -> Bound<'_, PyArray2<T>> {
    let array = Array2::from_shape_vec((rows, columns), flat)
        .expect("the rows were flattened from exactly rows × columns values");
    PyArray2::from_owned_array(py, array)
}

/// Rows of `columns` finite numbers from any array-like (`what` names it in errors).
fn rows_f64(value: &Bound<'_, PyAny>, columns: usize, what: &str) -> PyResult<Vec<Vec<f64>>> {
    let array: PyArrayLike2<'_, f64, AllowTypeChange> = value.extract().map_err(|_| {
        PyValueError::new_err(format!(
            "{what} must be an array of shape (n, {columns}) of numbers"
        ))
    })?;
    let view = array.as_array();
    if view.ncols() != columns {
        return Err(PyValueError::new_err(format!(
            "{what} must have shape (n, {columns}), not {:?}",
            view.shape()
        )));
    }
    let rows: Vec<Vec<f64>> = view.rows().into_iter().map(|r| r.to_vec()).collect();
    if let Some((i, _)) = rows
        .iter()
        .enumerate()
        .find(|(_, r)| r.iter().any(|c| !c.is_finite()))
    {
        return Err(PyValueError::new_err(format!(
            "{what}[{i}] is not finite: {:?}",
            rows[i]
        )));
    }
    Ok(rows)
}

/// An `(n, 3)` array-like as points or directions.
pub(crate) fn points(value: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<Vec3>> {
    Ok(rows_f64(value, 3, what)?
        .into_iter()
        .map(|r| Vec3::new(r[0] as f32, r[1] as f32, r[2] as f32))
        .collect())
}

/// An `(n, 2)` array-like as texture coordinates.
pub(crate) fn uvs(value: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<Vec2>> {
    Ok(rows_f64(value, 2, what)?
        .into_iter()
        .map(|r| Vec2::new(r[0] as f32, r[1] as f32))
        .collect())
}

/// Three finite numbers (a tuple, list or array).
pub(crate) fn vec3(value: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec3> {
    let array: PyArrayLike1<'_, f64, AllowTypeChange> = value
        .extract()
        .map_err(|_| PyValueError::new_err(format!("{what} must be three numbers")))?;
    let v = array.as_array();
    if v.len() != 3 || v.iter().any(|c| !c.is_finite()) {
        return Err(PyValueError::new_err(format!(
            "{what} must be three finite numbers, not {:?}",
            v.to_vec()
        )));
    }
    Ok(Vec3::new(v[0] as f32, v[1] as f32, v[2] as f32))
}

/// Polygons as index lists: an `(m, k)` integer array, or a sequence of index sequences.
pub(crate) fn faces(value: &Bound<'_, PyAny>, n_vertices: usize) -> PyResult<Vec<Vec<usize>>> {
    let lists: Vec<Vec<i64>> = match value.extract::<PyArrayLike2<'_, i64, AllowTypeChange>>() {
        Ok(array) => array
            .as_array()
            .rows()
            .into_iter()
            .map(|r| r.to_vec())
            .collect(),
        Err(_) => value.extract().map_err(|_| {
            PyValueError::new_err(
                "faces must be an (m, k) integer array or a list of lists of vertex indices",
            )
        })?,
    };
    lists
        .into_iter()
        .enumerate()
        .map(|(f, face)| {
            face.into_iter()
                .map(|i| {
                    usize::try_from(i)
                        .ok()
                        .filter(|&i| i < n_vertices)
                        .ok_or_else(|| {
                            PyValueError::new_err(format!(
                                "faces[{f}] names vertex {i}, but there are {n_vertices} vertices"
                            ))
                        })
                })
                .collect()
        })
        .collect()
}

/// Triangles as `(m, 3)` vertex indices below `n_vertices`.
pub(crate) fn triangle_indices(
    value: &Bound<'_, PyAny>,
    n_vertices: usize,
) -> PyResult<Vec<[u32; 3]>> {
    faces(value, n_vertices)?
        .into_iter()
        .enumerate()
        .map(|(t, f)| match f[..] {
            [a, b, c] => Ok([a as u32, b as u32, c as u32]),
            _ => Err(PyValueError::new_err(format!(
                "triangles[{t}] has {} indices; give 3",
                f.len()
            ))),
        })
        .collect()
}
