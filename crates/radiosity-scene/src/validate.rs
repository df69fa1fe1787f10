//! The scene's invariants, in one place: what [`SceneBuilder::build`](crate::SceneBuilder::build)
//! guarantees and [`Scene::validate`] checks for a scene made some other way.

use std::path::Path;

use glam::Vec3;

use crate::error::{Error, Result};
use crate::geometry::{self, Prepared};
use crate::{Camera, Light, LightKind, Material, Polygon, Scene, SourceLocation};

/// The most point, spot and directional lights a scene may have.
pub(crate) const MAX_LIGHTS: usize = 65_536;

impl Scene {
    /// Checks what the loaders and [`SceneBuilder`](crate::SceneBuilder) guarantee, for a scene
    /// built as a struct literal or changed after loading: every polygon has at least three
    /// finite vertices, is planar, convex and of positive area (as [`Polygon`] documents) and
    /// names a material that exists; materials, lights and the camera are in range; at least
    /// one polygon, and something emits. The mesher and the solver call it.
    ///
    /// The settings are not checked here: the mesher checks the [`MeshSettings`](crate::MeshSettings)
    /// and the solver the options it is given, which need not be the scene's own.
    pub fn validate(&self) -> Result<()> {
        let at = SourceLocation::named(&self.source);
        for object in &self.objects {
            for (face, polygon) in object.polygons.iter().enumerate() {
                validate_polygon(polygon, &object.name, face, self.materials.len())?;
            }
        }
        for m in &self.materials {
            validate_material(m)?;
        }
        validate_light_count(self.lights.len(), &at)?;
        for (k, light) in self.lights.iter().enumerate() {
            validate_light(light, &at, &format!("lights[{k}]"))?;
        }
        validate_camera(&self.camera, &at)?;
        validate_emits(&self.source, self.polygons(), &self.materials, &self.lights)
    }
}

/// At least one polygon, and a material with emission on one of them or a light that emits.
pub(crate) fn validate_emits<'a>(
    path: &Path,
    mut polygons: impl Iterator<Item = &'a Polygon>,
    materials: &[Material],
    lights: &[Light],
) -> Result<()> {
    let Some(first) = polygons.next() else {
        return Err(Error::EmptyScene {
            path: path.to_owned(),
        });
    };
    let surface_emits = std::iter::once(first).chain(polygons).any(|p| {
        materials
            .get(p.material.index())
            .is_some_and(Material::is_emissive)
    });
    let light_emits = lights.iter().any(|l| l.kind.is_emitting());
    if !surface_emits && !light_emits {
        return Err(Error::NoEmitter {
            path: path.to_owned(),
        });
    }
    Ok(())
}

/// Fewer than three vertices: no polygon.
pub(crate) fn too_few_vertices(at: &SourceLocation, object: &str, face: usize, n: usize) -> Error {
    Error::Invalid {
        at: at.clone(),
        message: format!(
            "object '{object}', face {face} has {n} vertices; a polygon needs at least 3"
        ),
    }
}

/// Refuses per-corner data (`what`: normals or uvs) of another length than the polygon's.
pub(crate) fn corner_count_mismatch(
    at: &SourceLocation,
    object: &str,
    face: usize,
    what: &str,
    n: usize,
    vertices: usize,
) -> Error {
    Error::Invalid {
        at: at.clone(),
        message: format!(
            "object '{object}', face {face} has {vertices} vertices but {n} {what}; give one per vertex"
        ),
    }
}

/// Refuses a coordinate that is not finite; `note` follows the value in the message.
pub(crate) fn validate_finite(
    vertices: &[Vec3],
    at: &SourceLocation,
    object: &str,
    face: usize,
    note: &str,
) -> Result<()> {
    match vertices
        .iter()
        .flat_map(|v| v.to_array())
        .find(|c| !c.is_finite())
    {
        Some(bad) => Err(Error::NonFiniteCoordinate {
            at: at.clone(),
            object: object.to_owned(),
            face,
            value: format!("{bad}{note}"),
        }),
        None => Ok(()),
    }
}

/// A material id past the end of the materials.
pub(crate) fn unknown_material(
    at: &SourceLocation,
    object: &str,
    face: usize,
    id: crate::MaterialId,
    n_materials: usize,
) -> Error {
    Error::UnknownMaterial {
        at: at.clone(),
        object: object.to_owned(),
        face,
        id: id.0,
        n_materials,
    }
}

/// What [`Polygon`] documents: three or more finite vertices, planar, convex, positive area,
/// a material in range, and shading normals (if any) one per vertex, finite and non-zero.
fn validate_polygon(p: &Polygon, object: &str, face: usize, n_materials: usize) -> Result<()> {
    let at = &p.source;
    if p.vertices.len() < 3 {
        return Err(too_few_vertices(at, object, face, p.vertices.len()));
    }
    validate_finite(&p.vertices, at, object, face, "")?;
    if p.material.index() >= n_materials {
        return Err(unknown_material(at, object, face, p.material, n_materials));
    }
    let invalid = |why: String| Error::Invalid {
        at: at.clone(),
        message: format!("object '{object}', face {face}: {why}"),
    };
    if let Some(normals) = &p.normals {
        if normals.len() != p.vertices.len() {
            return Err(invalid(format!(
                "{} normals for {} vertices",
                normals.len(),
                p.vertices.len()
            )));
        }
        if let Some(n) = normals.iter().find(|n| !n.is_finite() || **n == Vec3::ZERO) {
            return Err(invalid(format!(
                "normal {:?} is not a finite non-zero vector",
                n.to_array()
            )));
        }
    }
    let why = match geometry::prepare(&p.vertices) {
        Prepared::Keep(kept) if kept.len() == p.vertices.len() => return Ok(()),
        Prepared::Keep(_) => "it repeats a vertex",
        Prepared::Triangulated { .. } => "it is concave or not planar",
        Prepared::ZeroArea => "it has no area",
    };
    Err(invalid(format!(
        "{why}; a polygon must be planar and convex with positive area (SceneBuilder::polygon triangulates such input)"
    )))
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

/// At most [`MAX_LIGHTS`] lights: each shoots once to every element.
pub(crate) fn validate_light_count(n: usize, at: &SourceLocation) -> Result<()> {
    if n > MAX_LIGHTS {
        return Err(Error::Invalid {
            at: at.clone(),
            message: format!(
                "{n} lights is more than the {MAX_LIGHTS} this tool accepts: every light shoots once to every element (with 10,000 elements that is {:.1e} shadow rays); merge lights or make them emissive surfaces",
                n as f64 * 1e4
            ),
        });
    }
    Ok(())
}

/// Spot angles ordered and in range, directions unit vectors, intensities finite and ≥ 0.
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
        let value = || format!("{:?}", v.to_array());
        check(
            v.is_finite() && v != Vec3::ZERO,
            "direction",
            value(),
            "must be a finite non-zero vector",
        )?;
        // The solver takes it as a unit vector; the constructors and the loader normalize it.
        check(
            (v.length() - 1.0).abs() <= 1e-3,
            "direction",
            value(),
            "must be a unit vector (Light::spot and Light::directional normalize it)",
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
        LightKind::Sky { radiance, .. } => rgb("radiance", radiance),
    }
}
