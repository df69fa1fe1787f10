//! `radiosity.load`, `radiosity.Scene` and `radiosity.SceneBuilder`.

use std::path::PathBuf;
use std::str::FromStr;
use std::sync::Arc;

use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use radiosity::Scene;
use radiosity::glam::Vec3;
use radiosity::scene::{
    Camera, Light, LightKind, MAX_REFLECTANCE, Material, MaterialId, SceneBuilder, SkyDistribution,
    Texture,
};

use crate::arrays;
use crate::to_py;

/// A checked scene, as loaded or built; any number of sessions may solve it.
#[pyclass(name = "Scene", module = "radiosity", frozen)]
#[derive(Debug)]
pub struct PyScene {
    /// The scene as given, before any session turns or meshes it (bakes onto the input read
    /// it).
    pub(crate) scene: Arc<Scene>,
    /// The file it was loaded from (`None` for a built scene), for bakes onto its glTF.
    pub(crate) loaded_from: Option<PathBuf>,
}

/// Loads a scene: a .json scene, an .obj file (with its .mtl) or a glTF 2.0 file.
#[pyfunction]
pub fn load(py: Python<'_>, path: PathBuf) -> PyResult<PyScene> {
    let scene = py
        .detach(|| Scene::load(&path))
        .map_err(|e| to_py(e.into()))?;
    // Bakes onto the file read it again: by its full path, whatever the working directory is
    // by then.
    crate::warn_scene(py, &scene)?;
    let loaded_from = std::fs::canonicalize(&path).unwrap_or(path);
    Ok(PyScene {
        scene: Arc::new(scene),
        loaded_from: Some(loaded_from),
    })
}

/// A name-keyed dict from `(key, value)` pairs.
fn dict<'py>(
    py: Python<'py>,
    items: Vec<(&str, Bound<'py, PyAny>)>,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (k, v) in items {
        d.set_item(k, v)?;
    }
    Ok(d)
}

/// A vector as a Python tuple.
fn tuple3(py: Python<'_>, v: Vec3) -> PyResult<Bound<'_, PyAny>> {
    Ok((v.x, v.y, v.z).into_pyobject(py)?.into_any())
}

#[pymethods]
impl PyScene {
    /// Loads a scene (as `radiosity.load`).
    #[staticmethod]
    #[pyo3(name = "load")]
    fn load_static(py: Python<'_>, path: PathBuf) -> PyResult<PyScene> {
        load(py, path)
    }

    /// The file it was loaded from, or the builder's name.
    #[getter]
    fn source(&self) -> String {
        self.scene.source.display().to_string()
    }

    /// What the loader accepted with a warning (odd but valid input).
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.scene
            .warnings
            .iter()
            .map(ToString::to_string)
            .collect()
    }

    /// The objects' names, in scene order.
    #[getter]
    fn object_names(&self) -> Vec<String> {
        self.scene.objects.iter().map(|o| o.name.clone()).collect()
    }

    /// The number of polygons over all objects.
    #[getter]
    fn n_polygons(&self) -> usize {
        self.scene.n_polygons()
    }

    /// The light groups a solve keeps as layers, in layer order (empty for fewer than two).
    #[getter]
    fn groups(&self) -> Vec<String> {
        self.scene.group_names()
    }

    /// Per material: name, reflectance, emission (radiance, W·sr⁻¹·m⁻²), two_sided, group.
    #[getter]
    fn materials<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        self.scene
            .materials
            .iter()
            .map(|m| {
                dict(
                    py,
                    vec![
                        ("name", m.name.clone().into_pyobject(py)?.into_any()),
                        ("reflectance", tuple3(py, m.reflectance)?),
                        ("emission", tuple3(py, m.emission)?),
                        (
                            "two_sided",
                            m.two_sided.into_pyobject(py)?.to_owned().into_any(),
                        ),
                        ("group", m.group.clone().into_pyobject(py)?.into_any()),
                    ],
                )
            })
            .collect()
    }

    /// Per light: name, kind ("point", "spot", "directional", "sky"), its parameters and
    /// group (None: its own, under its name).
    #[getter]
    fn lights<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        self.scene
            .lights
            .iter()
            .map(|l| {
                let name = ("name", l.name.clone().into_pyobject(py)?.into_any());
                let kind = |k: &str| -> PyResult<(&str, Bound<'py, PyAny>)> {
                    Ok(("kind", k.into_pyobject(py)?.into_any()))
                };
                let number =
                    |v: f32| -> PyResult<Bound<'py, PyAny>> { Ok(v.into_pyobject(py)?.into_any()) };
                let mut items = match l.kind {
                    LightKind::Point {
                        position,
                        intensity,
                    } => vec![
                        name,
                        kind("point")?,
                        ("position", tuple3(py, position)?),
                        ("intensity", tuple3(py, intensity)?),
                    ],
                    LightKind::Spot {
                        position,
                        direction,
                        inner_angle_deg,
                        outer_angle_deg,
                        intensity,
                    } => vec![
                        name,
                        kind("spot")?,
                        ("position", tuple3(py, position)?),
                        ("direction", tuple3(py, direction)?),
                        ("inner_angle", number(inner_angle_deg)?),
                        ("outer_angle", number(outer_angle_deg)?),
                        ("intensity", tuple3(py, intensity)?),
                    ],
                    LightKind::Directional {
                        direction,
                        irradiance,
                    } => vec![
                        name,
                        kind("directional")?,
                        ("direction", tuple3(py, direction)?),
                        ("irradiance", tuple3(py, irradiance)?),
                    ],
                    LightKind::Sky {
                        radiance,
                        distribution,
                    } => vec![
                        name,
                        kind("sky")?,
                        ("radiance", tuple3(py, radiance)?),
                        (
                            "distribution",
                            distribution.name().into_pyobject(py)?.into_any(),
                        ),
                    ],
                };
                let group = l.group.clone().into_pyobject(py)?.into_any();
                items.push(("group", group));
                dict(py, items)
            })
            .collect()
    }

    /// position, target, up, fov_y (degrees), width, height.
    #[getter]
    fn camera<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let c = &self.scene.camera;
        dict(
            py,
            vec![
                ("position", tuple3(py, c.position)?),
                ("target", tuple3(py, c.target)?),
                ("up", tuple3(py, c.up)?),
                ("fov_y", c.fov_y_deg.into_pyobject(py)?.into_any()),
                ("width", c.width.into_pyobject(py)?.into_any()),
                ("height", c.height.into_pyobject(py)?.into_any()),
            ],
        )
    }

    fn __repr__(&self) -> String {
        format!(
            "Scene({:?}, {} objects, {} polygons, {} materials, {} lights)",
            self.scene.source.display().to_string(),
            self.scene.objects.len(),
            self.scene.n_polygons(),
            self.scene.materials.len(),
            self.scene.lights.len()
        )
    }
}

/// Builds a scene in code, through the same checks as the file loaders.
#[pyclass(name = "SceneBuilder", module = "radiosity")]
#[derive(Debug)]
pub struct PySceneBuilder {
    /// `None` once built.
    builder: Option<SceneBuilder>,
}

impl PySceneBuilder {
    fn builder(&mut self) -> PyResult<&mut SceneBuilder> {
        self.builder
            .as_mut()
            .ok_or_else(|| PyRuntimeError::new_err("this SceneBuilder has been built already"))
    }

    fn material_id(&mut self, index: i64) -> PyResult<MaterialId> {
        let n = self.builder()?.n_materials();
        u32::try_from(index)
            .ok()
            .filter(|&i| (i as usize) < n)
            .map(MaterialId)
            .ok_or_else(|| {
                PyValueError::new_err(format!(
                    "material {index} has not been added (there are {n})"
                ))
            })
    }

    fn add_light(&mut self, mut light: Light, group: Option<&str>) -> PyResult<()> {
        light.group = group_name(group)?;
        self.builder()?.light(light).map_err(|e| to_py(e.into()))
    }
}

#[pymethods]
impl PySceneBuilder {
    #[new]
    #[pyo3(signature = (name = "scene"))]
    fn new(name: &str) -> Self {
        Self {
            builder: Some(SceneBuilder::new(name)),
        }
    }

    /// Adds a material; returns its index. Emission is radiance Le, W·sr⁻¹·m⁻². A texture
    /// (an image file's path, or an (h, w, 3 or 4) array: uint8 sRGB-encoded, float linear;
    /// row 0 at the top) multiplies the factor, read through the mesh's uvs.
    #[pyo3(signature = (
        name, reflectance = None, emission = None, two_sided = false,
        reflectance_texture = None, emission_texture = None, group = None
    ))]
    fn material(
        &mut self,
        name: &str,
        reflectance: Option<&Bound<'_, PyAny>>,
        emission: Option<&Bound<'_, PyAny>>,
        two_sided: bool,
        reflectance_texture: Option<&Bound<'_, PyAny>>,
        emission_texture: Option<&Bound<'_, PyAny>>,
        group: Option<&str>,
    ) -> PyResult<u32> {
        let reflectance = match reflectance {
            Some(r) => arrays::vec3(r, "reflectance")?,
            // A texture's own texels, as a glTF or MTL factor of 1 reads.
            None if reflectance_texture.is_some() => Vec3::splat(MAX_REFLECTANCE),
            None => Vec3::splat(0.5),
        };
        let mut material = Material::diffuse(name, reflectance);
        if let Some(e) = emission {
            material.emission = arrays::vec3(e, "emission")?;
        }
        material.two_sided = two_sided;
        material.group = group_name(group)?;
        material.reflectance_texture = reflectance_texture
            .map(|t| texture(t, &format!("{name} reflectance")))
            .transpose()?;
        material.emission_texture = emission_texture
            .map(|t| texture(t, &format!("{name} emission")))
            .transpose()?;
        Ok(self.builder()?.material(material).0)
    }

    /// Adds polygons to `object`: vertices (n, 3); faces (m, k) or a list of index lists;
    /// one material or one per face; optional per-vertex normals (n, 3) and uvs (n, 2).
    #[pyo3(signature = (object, vertices, faces, materials = None, normals = None, uvs = None))]
    fn mesh(
        &mut self,
        object: &str,
        vertices: &Bound<'_, PyAny>,
        faces: &Bound<'_, PyAny>,
        materials: Option<&Bound<'_, PyAny>>,
        normals: Option<&Bound<'_, PyAny>>,
        uvs: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let vertices = arrays::points(vertices, "vertices")?;
        let faces = arrays::faces(faces, vertices.len())?;
        let normals = normals.map(|n| arrays::points(n, "normals")).transpose()?;
        let uvs = uvs.map(|t| arrays::uvs(t, "uvs")).transpose()?;
        for (what, n) in [
            ("normals", normals.as_ref().map(Vec::len)),
            ("uvs", uvs.as_ref().map(Vec::len)),
        ] {
            if let Some(n) = n.filter(|&n| n != vertices.len()) {
                return Err(PyValueError::new_err(format!(
                    "{what} has {n} rows but vertices has {}; give one per vertex",
                    vertices.len()
                )));
            }
        }
        let per_face: Vec<MaterialId> = match materials {
            None => vec![self.material_id(0)?; faces.len()],
            Some(m) => match m.extract::<i64>() {
                Ok(one) => vec![self.material_id(one)?; faces.len()],
                Err(_) => {
                    let list: Vec<i64> = m
                        .extract::<numpy::PyArrayLike1<'_, i64, numpy::AllowTypeChange>>()
                        .map(|a| a.as_array().to_vec())
                        .map_err(|_| {
                            PyValueError::new_err(
                                "materials must be one material index or one per face",
                            )
                        })?;
                    if list.len() != faces.len() {
                        return Err(PyValueError::new_err(format!(
                            "materials has {} entries for {} faces",
                            list.len(),
                            faces.len()
                        )));
                    }
                    list.into_iter()
                        .map(|i| self.material_id(i))
                        .collect::<PyResult<_>>()?
                }
            },
        };
        let builder = self.builder()?;
        let (mut corners, mut corner_normals, mut corner_uvs) =
            (Vec::new(), Vec::new(), Vec::new());
        for (face, material) in faces.iter().zip(per_face) {
            corners.clear();
            corners.extend(face.iter().map(|&i| vertices[i]));
            if let Some(n) = &normals {
                corner_normals.clear();
                corner_normals.extend(face.iter().map(|&i| n[i]));
            }
            if let Some(t) = &uvs {
                corner_uvs.clear();
                corner_uvs.extend(face.iter().map(|&i| t[i]));
            }
            builder
                .polygon_with(
                    object,
                    &corners,
                    normals.is_some().then_some(&corner_normals[..]),
                    uvs.is_some().then_some(&corner_uvs[..]),
                    material,
                )
                .map_err(|e| to_py(e.into()))?;
        }
        Ok(())
    }

    /// Adds one polygon (k, 3), counter-clockwise seen from its front.
    #[pyo3(signature = (object, vertices, material = 0))]
    fn polygon(
        &mut self,
        object: &str,
        vertices: &Bound<'_, PyAny>,
        material: i64,
    ) -> PyResult<()> {
        let vertices = arrays::points(vertices, "vertices")?;
        let material = self.material_id(material)?;
        self.builder()?
            .polygon(object, &vertices, material)
            .map_err(|e| to_py(e.into()))
    }

    /// A point light of radiant intensity I, W·sr⁻¹ per channel.
    #[pyo3(signature = (name, position, intensity, group = None))]
    fn point_light(
        &mut self,
        name: &str,
        position: &Bound<'_, PyAny>,
        intensity: &Bound<'_, PyAny>,
        group: Option<&str>,
    ) -> PyResult<()> {
        let light = Light::point(
            name,
            arrays::vec3(position, "position")?,
            arrays::vec3(intensity, "intensity")?,
        );
        self.add_light(light, group)
    }

    /// A spot light: half-angles in degrees, intensity on the axis in W·sr⁻¹.
    #[pyo3(signature = (name, position, direction, intensity, inner_angle, outer_angle, group = None))]
    fn spot_light(
        &mut self,
        name: &str,
        position: &Bound<'_, PyAny>,
        direction: &Bound<'_, PyAny>,
        intensity: &Bound<'_, PyAny>,
        inner_angle: f32,
        outer_angle: f32,
        group: Option<&str>,
    ) -> PyResult<()> {
        let light = Light::spot(
            name,
            arrays::vec3(position, "position")?,
            arrays::vec3(direction, "direction")?,
            inner_angle,
            outer_angle,
            arrays::vec3(intensity, "intensity")?,
        );
        self.add_light(light, group)
    }

    /// Parallel light along `direction` (of travel), irradiance E in W·m⁻² facing it.
    #[pyo3(signature = (name, direction, irradiance, group = None))]
    fn directional_light(
        &mut self,
        name: &str,
        direction: &Bound<'_, PyAny>,
        irradiance: &Bound<'_, PyAny>,
        group: Option<&str>,
    ) -> PyResult<()> {
        let light = Light::directional(
            name,
            arrays::vec3(direction, "direction")?,
            arrays::vec3(irradiance, "irradiance")?,
        );
        self.add_light(light, group)
    }

    /// A sky of `radiance` (W·sr⁻¹·m⁻²; the zenith's for "cie-overcast").
    #[pyo3(signature = (name, radiance, distribution = "uniform", group = None))]
    fn sky(
        &mut self,
        name: &str,
        radiance: &Bound<'_, PyAny>,
        distribution: &str,
        group: Option<&str>,
    ) -> PyResult<()> {
        let distribution = parse::<SkyDistribution>(distribution)?;
        let light = Light::sky(name, arrays::vec3(radiance, "radiance")?, distribution);
        self.add_light(light, group)
    }

    /// The camera (default: one framing the scene).
    #[pyo3(signature = (position, target, up = None, fov_y = 45.0, width = 512, height = 512))]
    fn camera(
        &mut self,
        position: &Bound<'_, PyAny>,
        target: &Bound<'_, PyAny>,
        up: Option<&Bound<'_, PyAny>>,
        fov_y: f32,
        width: u32,
        height: u32,
    ) -> PyResult<()> {
        let camera = Camera {
            position: arrays::vec3(position, "position")?,
            target: arrays::vec3(target, "target")?,
            up: up
                .map(|u| arrays::vec3(u, "up"))
                .transpose()?
                .unwrap_or(Vec3::Y),
            fov_y_deg: fov_y,
            width,
            height,
        };
        self.builder()?.camera(camera);
        Ok(())
    }

    /// Checks the whole and returns the scene; the builder is spent.
    fn build(&mut self, py: Python<'_>) -> PyResult<PyScene> {
        let builder = self
            .builder
            .take()
            .ok_or_else(|| PyRuntimeError::new_err("this SceneBuilder has been built already"))?;
        let scene = py.detach(|| builder.build()).map_err(|e| to_py(e.into()))?;
        crate::warn_scene(py, &scene)?;
        Ok(PyScene {
            scene: Arc::new(scene),
            loaded_from: None,
        })
    }
}

/// A texture from a path (read by the library) or an (h, w, 3 or 4) array: uint8 as
/// sRGB-encoded, floats as linear; `name` names it in messages.
fn texture(value: &Bound<'_, PyAny>, name: &str) -> PyResult<Arc<Texture>> {
    if let Ok(path) = value.extract::<PathBuf>() {
        return Texture::read(&path)
            .map(Arc::new)
            .map_err(|e| to_py(e.into()));
    }
    let bad = || {
        PyValueError::new_err(format!(
            "the {name} texture must be an image file's path or an (h, w, 3 or 4) array"
        ))
    };
    let shape = |a: &[usize]| -> PyResult<(u32, u32, usize)> {
        match *a {
            [h, w, c] if (3..=4).contains(&c) && h > 0 && w > 0 => Ok((
                u32::try_from(w).map_err(|_| bad())?,
                u32::try_from(h).map_err(|_| bad())?,
                c,
            )),
            _ => Err(bad()),
        }
    };
    let made = if let Ok(bytes) = value.extract::<numpy::PyReadonlyArray3<'_, u8>>() {
        let (w, h, c) = shape(bytes.as_array().shape())?;
        let data: Vec<u8> = bytes.as_array().iter().copied().collect();
        Texture::from_srgb8(name, w, h, c, &data)
    } else {
        let array: numpy::PyArrayLike3<'_, f32, numpy::AllowTypeChange> =
            value.extract().map_err(|_| bad())?;
        let view = array.as_array();
        let (w, h, _) = shape(view.shape())?;
        let texels = view
            .outer_iter()
            .flat_map(|row| {
                row.outer_iter()
                    .map(|t| Vec3::new(t[0], t[1], t[2]))
                    .collect::<Vec<_>>()
            })
            .collect();
        Texture::from_linear(name, w, h, texels)
    };
    made.map(Arc::new).ok_or_else(|| {
        PyValueError::new_err(format!(
            "the {name} texture's texels must be finite and not negative"
        ))
    })
}

/// A library enum by its name, or a `ValueError` listing the names.
pub(crate) fn parse<T>(name: &str) -> PyResult<T>
where
    T: FromStr,
    T::Err: std::fmt::Display,
{
    name.parse::<T>()
        .map_err(|e| PyValueError::new_err(e.to_string()))
}

/// A light group's name as given: none, or not blank.
fn group_name(group: Option<&str>) -> PyResult<Option<String>> {
    match group {
        Some(g) if g.trim().is_empty() => Err(pyo3::exceptions::PyValueError::new_err(
            "group: a light group's name must not be empty",
        )),
        g => Ok(g.map(str::to_owned)),
    }
}
