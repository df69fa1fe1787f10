//! The solution as numpy arrays: per object the display mesh and its values, per element, and
//! carried onto a mesh of the caller's.

use numpy::PyArray2;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use radiosity::display::Quantity;
use radiosity::glam::{DVec3, Vec3};

use crate::arrays;
use crate::session::{PySession, on, value_error};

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
    /// Per light group (when the scene has two or more), its share of `radiance`: (n, 3)
    /// float32 arrays that sum to it, by group name in layer order.
    radiance_groups: Py<PyDict>,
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

/// Per scene object, its display mesh with radiance and radiosity at the vertices.
pub(crate) fn objects(this: &PySession, py: Python<'_>) -> PyResult<Vec<PyBakedObject>> {
    let session = &this.session;
    let bake = py.detach(|| on(this.pool.as_ref(), || session.bake()));
    let groups = bake.groups;
    bake.objects
        .into_iter()
        .map(|o| {
            let radiance_groups = PyDict::new(py);
            for (name, layer) in groups.iter().zip(&o.layers) {
                radiance_groups.set_item(name, arrays::vec3s(py, layer))?;
            }
            let radiosity: Vec<Vec3> = o
                .radiance
                .iter()
                .map(|l| *l * std::f32::consts::PI)
                .collect();
            Ok(PyBakedObject {
                vertices: arrays::vec3s(py, &o.positions).unbind(),
                normals: arrays::vec3s(py, &o.normals).unbind(),
                triangles: arrays::triangles(py, &o.triangles).unbind(),
                radiance: arrays::vec3s(py, &o.radiance).unbind(),
                radiosity: arrays::vec3s(py, &radiosity).unbind(),
                radiance_groups: radiance_groups.unbind(),
                name: o.name,
            })
        })
        .collect()
}

/// Per leaf element: object index, area, centroid, normal, reflectance, radiosity and
/// radiance, as arrays in one dict.
pub(crate) fn elements<'py>(this: &PySession, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
    let solution = this.session.solution();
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
pub(crate) fn onto(
    this: &PySession,
    py: Python<'_>,
    object: &Bound<'_, PyAny>,
    vertices: &Bound<'_, PyAny>,
    triangles: &Bound<'_, PyAny>,
    quantity: &str,
) -> PyResult<PyTransfer> {
    let names: Vec<&str> = this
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
    let session = &this.session;
    let transfer = py.detach(|| {
        on(this.pool.as_ref(), || {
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
