//! What both loaders share: turning raw polygons into checked [`Polygon`]s and a whole
//! [`Scene`], with the validation that does not depend on the file format.

use std::collections::HashSet;
use std::path::{Path, PathBuf};

use glam::{Affine3A, Vec3};

use crate::error::{Error, Result};
use crate::geometry::{self, Prepared};
use crate::warning::{Warning, WarningLog};
use crate::{
    Camera, Light, LightKind, Material, MaterialId, MeshSettings, Object, Polygon, Scene,
    SolverSettings, SourceLocation,
};

/// A polygon as a file gave it, before checks.
pub(crate) struct RawPolygon<'a> {
    pub(crate) vertices: &'a [Vec3],
    pub(crate) normals: Option<&'a [Vec3]>,
    pub(crate) material: MaterialId,
    pub(crate) smoothing_group: u32,
    pub(crate) source: SourceLocation,
    /// 0-based index of the face in its object, as written, for messages.
    pub(crate) face: usize,
}

/// Accumulates a scene while loaders run.
#[derive(Debug)]
pub(crate) struct SceneBuilder {
    pub(crate) path: PathBuf,
    pub(crate) objects: Vec<Object>,
    pub(crate) materials: Vec<Material>,
    pub(crate) log: WarningLog,
    default_material: Option<MaterialId>,
    /// Every polygon kept so far, as its vertices' bits from the smallest vertex on, so that
    /// exact repeats are found.
    seen: HashSet<Vec<[u32; 3]>>,
}

impl SceneBuilder {
    pub(crate) fn new(path: &Path) -> Self {
        Self {
            path: path.to_owned(),
            objects: Vec::new(),
            materials: Vec::new(),
            log: WarningLog::default(),
            default_material: None,
            seen: HashSet::new(),
        }
    }

    pub(crate) fn add_material(&mut self, material: Material) -> MaterialId {
        self.materials.push(material);
        MaterialId((self.materials.len() - 1) as u32)
    }

    /// The shared default grey material, created on first use.
    pub(crate) fn default_material(&mut self, source: &SourceLocation) -> MaterialId {
        if let Some(id) = self.default_material {
            return id;
        }
        let id = self.add_material(Material::default_grey(source.clone()));
        self.default_material = Some(id);
        id
    }

    /// The object with this name, created if new (objects of the same name merge).
    pub(crate) fn object(&mut self, name: &str) -> usize {
        if let Some(i) = self.objects.iter().rposition(|o| o.name == name) {
            return i;
        }
        self.objects.push(Object {
            name: name.to_owned(),
            polygons: Vec::new(),
        });
        self.objects.len() - 1
    }

    /// Checks a polygon, transforms it to world space, drops it if it has no area and
    /// triangulates it if it is concave or bent.
    pub(crate) fn add_polygon(
        &mut self,
        object: usize,
        raw: RawPolygon<'_>,
        world_from_object: &Affine3A,
    ) -> Result<()> {
        if let Some(bad) = raw
            .vertices
            .iter()
            .flat_map(|v| v.to_array())
            .find(|c| !c.is_finite())
        {
            return Err(Error::NonFiniteCoordinate {
                at: raw.source,
                object: self.objects[object].name.clone(),
                face: raw.face,
                value: format!("{bad}"),
            });
        }
        let mut vertices: Vec<Vec3> = raw
            .vertices
            .iter()
            .map(|&v| world_from_object.transform_point3(v))
            .collect();
        if let Some(bad) = vertices
            .iter()
            .flat_map(|v| v.to_array())
            .find(|c| !c.is_finite())
        {
            return Err(Error::NonFiniteCoordinate {
                at: raw.source,
                object: self.objects[object].name.clone(),
                face: raw.face,
                value: format!("{bad} (after the object's transform)"),
            });
        }
        let normal_from_object = world_from_object.matrix3.inverse().transpose();
        let mut normals: Option<Vec<Vec3>> = raw.normals.and_then(|ns| {
            let out: Vec<Vec3> = ns
                .iter()
                .map(|&n| {
                    (normal_from_object * glam::Vec3A::from(n))
                        .normalize_or_zero()
                        .into()
                })
                .collect();
            // Unusable normals (zero, NaN) are simply not used.
            out.iter()
                .all(|n| n.is_finite() && *n != Vec3::ZERO)
                .then_some(out)
        });
        // A mirroring transform turns counter-clockwise into clockwise: restore the winding.
        if world_from_object.matrix3.determinant() < 0.0 {
            vertices.reverse();
            if let Some(ns) = normals.as_mut() {
                ns.reverse();
            }
        }
        let make = |idx: &[usize]| Polygon {
            vertices: idx.iter().map(|&i| vertices[i]).collect(),
            normals: normals
                .as_ref()
                .map(|ns| idx.iter().map(|&i| ns[i]).collect()),
            material: raw.material,
            smoothing_group: raw.smoothing_group,
            source: raw.source.clone(),
        };
        match geometry::prepare(&vertices) {
            Prepared::Keep(idx) => {
                let p = make(&idx);
                self.push(object, p);
            }
            Prepared::Triangulated {
                triangles,
                n_dropped,
            } => {
                for t in &triangles {
                    let p = make(t);
                    self.push(object, p);
                }
                if n_dropped > 0 {
                    self.log.zero_area(&raw.source, n_dropped);
                }
            }
            Prepared::ZeroArea => self.log.zero_area(&raw.source, 1),
        }
        Ok(())
    }

    /// Keeps a polygon unless it repeats one already kept (same vertices, same winding).
    fn push(&mut self, object: usize, polygon: Polygon) {
        let bits: Vec<[u32; 3]> = polygon
            .vertices
            .iter()
            .map(|v| v.to_array().map(f32::to_bits))
            .collect();
        let start = (0..bits.len()).min_by_key(|&i| bits[i]).unwrap_or(0);
        let key: Vec<[u32; 3]> = (0..bits.len())
            .map(|i| bits[(start + i) % bits.len()])
            .collect();
        if self.seen.insert(key) {
            self.objects[object].polygons.push(polygon);
        } else {
            self.log.duplicate(&polygon.source);
        }
    }

    /// Validates and returns the scene. A `camera` of `None` frames the bounds.
    pub(crate) fn finish(
        mut self,
        lights: Vec<Light>,
        camera: Option<(Camera, SourceLocation)>,
        mesh: MeshSettings,
        solver: SolverSettings,
    ) -> Result<Scene> {
        self.objects.retain(|o| !o.polygons.is_empty());
        for m in &self.materials {
            validate_material(m)?;
        }
        if self.objects.is_empty() {
            return Err(Error::EmptyScene { path: self.path });
        }
        let surface_emits = self
            .objects
            .iter()
            .flat_map(|o| o.polygons.iter())
            .any(|p| self.materials[p.material.index()].is_emissive());
        let light_emits = lights.iter().any(|l| l.kind.is_emitting());
        if !surface_emits && !light_emits {
            return Err(Error::NoEmitter { path: self.path });
        }
        let scene_bounds = geometry::bounds(
            self.objects
                .iter()
                .flat_map(|o| o.polygons.iter())
                .flat_map(|p| p.vertices.iter().copied()),
        );
        let camera = match camera {
            Some((camera, at)) => {
                validate_camera(&camera, &at)?;
                camera
            }
            None => Camera::framing(scene_bounds.0, scene_bounds.1),
        };
        let warnings: Vec<Warning> = self.log.warnings;
        Ok(Scene {
            objects: self.objects,
            materials: self.materials,
            lights,
            camera,
            mesh,
            solver,
            warnings,
            source: self.path,
        })
    }
}

fn invalid(at: &SourceLocation, what: String, value: String, expected: &str) -> Error {
    Error::InvalidValue {
        at: at.clone(),
        what,
        value,
        expected: expected.to_owned(),
    }
}

const CHANNELS: [&str; 3] = ["red", "green", "blue"];

/// Reflectance in [0, 1) and emission finite and ≥ 0, per channel.
pub(crate) fn validate_material(m: &Material) -> Result<()> {
    for (c, (&rho, &le)) in m
        .reflectance
        .as_ref()
        .iter()
        .zip(m.emission.as_ref())
        .enumerate()
    {
        if !(0.0..1.0).contains(&rho) {
            return Err(invalid(
                &m.source,
                format!("material '{}' reflectance ({})", m.name, CHANNELS[c]),
                format!("{rho}"),
                "each channel must be in [0, 1) (a surface cannot reflect all the light it receives)",
            ));
        }
        if !(le >= 0.0 && le.is_finite()) {
            return Err(invalid(
                &m.source,
                format!("material '{}' emission ({})", m.name, CHANNELS[c]),
                format!("{le}"),
                "emitted radiance must be finite and ≥ 0",
            ));
        }
    }
    if let Some(s) = m.specular {
        if !s.color.is_finite() || s.color.min_element() < 0.0 || s.color.max_element() > 1.0 {
            return Err(invalid(
                &m.source,
                format!("material '{}' specular", m.name),
                format!("{:?}", s.color.to_array()),
                "each channel must be in [0, 1]",
            ));
        }
        if !(s.exponent >= 0.0 && s.exponent.is_finite()) {
            return Err(invalid(
                &m.source,
                format!("material '{}' shininess", m.name),
                format!("{}", s.exponent),
                "must be finite and ≥ 0",
            ));
        }
    }
    Ok(())
}

impl Camera {
    /// Refuses what cannot be rendered: a field of view outside (0, 180), no view direction,
    /// an up parallel to it, a size outside 1..=32768 each way. `at` names the camera's origin.
    pub fn validate(&self, at: &SourceLocation) -> Result<()> {
        validate_camera(self, at)
    }
}

/// Field of view in (0, 180), a view direction, an up not parallel to it, a positive size.
pub(crate) fn validate_camera(c: &Camera, at: &SourceLocation) -> Result<()> {
    let err = |message: String| Error::Camera {
        at: at.clone(),
        message,
    };
    if !c.position.is_finite() || !c.target.is_finite() || !c.up.is_finite() {
        return Err(err("position, target and up must be finite".to_owned()));
    }
    if !(c.fov_y_deg > 0.0 && c.fov_y_deg < 180.0) {
        return Err(err(format!(
            "fov_y_deg = {} must be in (0, 180)",
            c.fov_y_deg
        )));
    }
    let forward = c.target - c.position;
    if forward.length_squared() <= f32::MIN_POSITIVE
        || forward.length() <= 1e-6 * c.position.abs().max_element()
    {
        return Err(err(format!(
            "target {:?} equals position {:?}: there is no view direction",
            c.target.to_array(),
            c.position.to_array()
        )));
    }
    if c.up.cross(forward).length_squared()
        <= 1e-12 * forward.length_squared() * c.up.length_squared()
    {
        return Err(err(format!(
            "up {:?} is zero or parallel to the view direction",
            c.up.to_array()
        )));
    }
    if c.width == 0 || c.height == 0 || c.width > 1 << 15 || c.height > 1 << 15 {
        return Err(err(format!(
            "image size {}×{} must be between 1 and 32768 pixels each way",
            c.width, c.height
        )));
    }
    Ok(())
}

/// Spot angles ordered and in range, directions non-zero, intensities finite and ≥ 0.
pub(crate) fn validate_light(light: &Light, at: &SourceLocation, what: &str) -> Result<()> {
    let check = |ok: bool, field: &str, value: String, expected: &str| {
        if ok {
            Ok(())
        } else {
            Err(invalid(at, format!("{what}.{field}"), value, expected))
        }
    };
    let position = |v: Vec3| {
        check(
            v.is_finite(),
            "position",
            format!("{:?}", v.to_array()),
            "must be finite",
        )
    };
    let direction = |v: Vec3| {
        let ok = v.is_finite() && v != Vec3::ZERO;
        check(
            ok,
            "direction",
            format!("{:?}", v.to_array()),
            "must be a finite non-zero vector",
        )
    };
    let rgb = |field: &str, v: Vec3| {
        let ok = v.is_finite() && v.min_element() >= 0.0;
        check(
            ok,
            field,
            format!("{:?}", v.to_array()),
            "each channel must be finite and ≥ 0",
        )
    };
    match light.kind {
        LightKind::Point {
            position: p,
            intensity,
        } => {
            position(p)?;
            rgb("intensity", intensity)
        }
        LightKind::Spot {
            position: p,
            direction: d,
            inner_angle_deg: inner,
            outer_angle_deg: outer,
            intensity,
        } => {
            position(p)?;
            direction(d)?;
            check(
                outer > 0.0 && outer < 180.0,
                "outer_angle_deg",
                format!("{outer}"),
                "must be in (0, 180)",
            )?;
            check(
                inner >= 0.0 && inner <= outer,
                "inner_angle_deg",
                format!("{inner}"),
                "must be in [0, outer_angle_deg]",
            )?;
            rgb("intensity", intensity)
        }
        LightKind::Directional {
            direction: d,
            irradiance,
        } => {
            direction(d)?;
            rgb("irradiance", irradiance)
        }
    }
}
