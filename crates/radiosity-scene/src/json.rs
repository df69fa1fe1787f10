//! The JSON scene format (docs/scene-format.md): serde types at the edge, converted to the
//! plain description with every value checked and named by its JSON path.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::{Affine3A, EulerRot, Quat, Vec3};
use serde::Deserialize;

use crate::builder::{self, RawPolygon, SceneBuilder};
use crate::error::{Error, Result};
use crate::{
    Camera, FormFactorMethod, Light, LightKind, Material, MaterialId, MeshSettings, Quality,
    SolverSettings, SourceLocation, Specular,
};

type Vec3Spec = [f64; 3];

/// The most point, spot and directional lights a scene may have.
pub(crate) const MAX_LIGHTS: usize = 65_536;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SceneFile {
    #[serde(rename = "$schema")]
    _schema: Option<String>,
    #[serde(default)]
    materials: BTreeMap<String, MaterialSpec>,
    objects: Vec<ObjectSpec>,
    #[serde(default)]
    lights: Vec<LightSpec>,
    camera: Option<CameraSpec>,
    #[serde(default)]
    mesh: MeshSpec,
    #[serde(default)]
    solver: SolverSpec,
}

/// A material, or (in an object's `materials`) overrides of an MTL material: absent fields
/// keep their value.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct MaterialSpec {
    reflectance: Option<Vec3Spec>,
    emission: Option<Vec3Spec>,
    two_sided: Option<bool>,
    specular: Option<Vec3Spec>,
    shininess: Option<f64>,
    texture: Option<String>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ObjectSpec {
    obj: Option<String>,
    name: Option<String>,
    material: Option<String>,
    polygons: Option<Vec<Vec<Vec3Spec>>>,
    transform: Option<TransformSpec>,
    #[serde(default)]
    materials: BTreeMap<String, MaterialSpec>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct TransformSpec {
    translate: Option<Vec3Spec>,
    rotate_deg: Option<Vec3Spec>,
    scale: Option<ScaleSpec>,
}

#[derive(Debug, Deserialize)]
#[serde(untagged)]
enum ScaleSpec {
    Uniform(f64),
    PerAxis(Vec3Spec),
}

#[derive(Debug, Deserialize)]
#[serde(tag = "type", rename_all = "lowercase", deny_unknown_fields)]
enum LightSpec {
    Point {
        name: Option<String>,
        position: Vec3Spec,
        intensity: Vec3Spec,
    },
    Spot {
        name: Option<String>,
        position: Vec3Spec,
        direction: Vec3Spec,
        #[serde(default)]
        inner_angle_deg: f64,
        outer_angle_deg: f64,
        intensity: Vec3Spec,
    },
    Directional {
        name: Option<String>,
        direction: Vec3Spec,
        irradiance: Vec3Spec,
    },
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct CameraSpec {
    position: Vec3Spec,
    target: Vec3Spec,
    up: Option<Vec3Spec>,
    fov_y_deg: Option<f64>,
    width: Option<u32>,
    height: Option<u32>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct MeshSpec {
    patch_size: Option<f64>,
    element_size: Option<f64>,
    elements: Option<u32>,
    smooth_angle_deg: Option<f64>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct SolverSpec {
    form_factors: Option<String>,
    quality: Option<String>,
    stop: Option<f64>,
    max_shots: Option<u64>,
    time_limit_s: Option<f64>,
    seed: Option<u64>,
    overshoot: Option<bool>,
    refine_threshold: Option<f64>,
    refine_passes: Option<u32>,
}

/// Checks the JSON numbers one value at a time, naming each by its path.
struct Checker {
    at: SourceLocation,
}

impl Checker {
    fn invalid(&self, what: &str, value: impl std::fmt::Display, expected: &str) -> Error {
        Error::InvalidValue {
            at: self.at.clone(),
            what: what.to_owned(),
            value: value.to_string(),
            expected: expected.to_owned(),
        }
    }

    /// A finite number that fits in single precision.
    fn f32(&self, what: &str, x: f64) -> Result<f32> {
        let y = x as f32;
        if !y.is_finite() {
            return Err(self.invalid(what, x, "must be a finite number within ±3.4e38"));
        }
        Ok(y)
    }

    fn vec3(&self, what: &str, v: Vec3Spec) -> Result<Vec3> {
        Ok(Vec3::new(
            self.f32(&format!("{what}[0]"), v[0])?,
            self.f32(&format!("{what}[1]"), v[1])?,
            self.f32(&format!("{what}[2]"), v[2])?,
        ))
    }

    fn positive(&self, what: &str, x: f64) -> Result<f32> {
        let y = self.f32(what, x)?;
        if y <= 0.0 {
            return Err(self.invalid(what, x, "must be > 0"));
        }
        Ok(y)
    }
}

/// Loads a JSON scene from `path`.
pub(crate) fn load_json(path: &Path) -> Result<crate::Scene> {
    let text = crate::obj::read_text(path)?;
    load_json_str(&text, path)
}

/// Parses JSON scene text; `path` names the file in messages and anchors relative paths.
pub(crate) fn load_json_str(text: &str, path: &Path) -> Result<crate::Scene> {
    let file: SceneFile = serde_json::from_str(text).map_err(|e| Error::Json {
        path: path.to_owned(),
        line: e.line(),
        column: e.column(),
        message: strip_position(&e.to_string()),
    })?;
    let at = SourceLocation::new(Arc::from(path), None);
    let check = Checker { at: at.clone() };
    let dir = path.parent().unwrap_or(Path::new("")).to_owned();
    let mut builder = SceneBuilder::new(path);

    // Named materials, for inline objects.
    let mut named: BTreeMap<String, MaterialId> = BTreeMap::new();
    for (name, spec) in &file.materials {
        let mut m = Material::default_grey(at.clone());
        m.name = name.clone();
        apply(&mut m, spec, &check, &format!("materials.{name}"), &dir)?;
        named.insert(name.clone(), builder.add_material(m));
    }

    for (k, object) in file.objects.iter().enumerate() {
        let what = format!("objects[{k}]");
        let world_from_object = transform(object.transform.as_ref(), &check, &what)?;
        match (&object.obj, &object.polygons) {
            (Some(obj), None) => {
                if object.name.is_some() || object.material.is_some() {
                    return Err(Error::Invalid {
                        at: at.clone(),
                        message: format!(
                            "{what}: an \"obj\" object takes its names and materials from the OBJ file; use \"materials\" to override them"
                        ),
                    });
                }
                let obj_path = resolve(&dir, obj);
                let ids = crate::obj::load_obj(&mut builder, &obj_path, &world_from_object)?;
                for (name, spec) in &object.materials {
                    let matching: Vec<MaterialId> = ids
                        .iter()
                        .filter(|(n, _)| n == name)
                        .map(|(_, id)| *id)
                        .collect();
                    if matching.is_empty() {
                        return Err(Error::Undefined {
                            at: at.clone(),
                            what: "material override",
                            name: format!("{what}.materials.{name}"),
                            hint: format!(
                                " in {obj}{}",
                                known(ids.iter().map(|(n, _)| n.as_str()))
                            ),
                        });
                    }
                    for id in matching {
                        let m = &mut builder.materials[id.index()];
                        apply(m, spec, &check, &format!("{what}.materials.{name}"), &dir)?;
                        m.source = at.clone();
                    }
                }
            }
            (None, Some(polygons)) => {
                if !object.materials.is_empty() {
                    return Err(Error::Invalid {
                        at: at.clone(),
                        message: format!(
                            "{what}: \"materials\" overrides apply to \"obj\" objects; inline objects name one \"material\""
                        ),
                    });
                }
                let name = object.name.clone().unwrap_or_else(|| format!("object{k}"));
                let Some(material_name) = &object.material else {
                    return Err(Error::Invalid {
                        at: at.clone(),
                        message: format!("{what} ('{name}'): inline polygons need a \"material\""),
                    });
                };
                let Some(&material) = named.get(material_name) else {
                    return Err(Error::Undefined {
                        at: at.clone(),
                        what: "material",
                        name: material_name.clone(),
                        hint: known(named.keys().map(String::as_str)),
                    });
                };
                let index = builder.object(&name);
                for (f, polygon) in polygons.iter().enumerate() {
                    let vertices = polygon
                        .iter()
                        .enumerate()
                        .map(|(i, &v)| check.vec3(&format!("{what}.polygons[{f}][{i}]"), v))
                        .collect::<Result<Vec<Vec3>>>()
                        .map_err(|e| match e {
                            Error::InvalidValue { value, what, .. } => Error::NonFiniteCoordinate {
                                at: at.clone(),
                                object: name.clone(),
                                face: f,
                                value: format!("{value} at {what}"),
                            },
                            e => e,
                        })?;
                    if vertices.len() < 3 {
                        return Err(Error::Invalid {
                            at: at.clone(),
                            message: format!(
                                "{what}.polygons[{f}] has {} vertices; a polygon needs at least 3",
                                vertices.len()
                            ),
                        });
                    }
                    let raw = RawPolygon {
                        vertices: &vertices,
                        normals: None,
                        material,
                        smoothing_group: 0,
                        source: at.clone(),
                        face: f,
                    };
                    builder.add_polygon(index, raw, &world_from_object)?;
                }
            }
            _ => {
                return Err(Error::Invalid {
                    at: at.clone(),
                    message: format!(
                        "{what}: give either \"obj\" (a file) or \"polygons\" (inline), not both or neither"
                    ),
                });
            }
        }
    }

    if file.lights.len() > MAX_LIGHTS {
        return Err(Error::Invalid {
            at: at.clone(),
            message: format!(
                "{} lights is more than the {MAX_LIGHTS} this tool accepts: every light shoots once to every element (with 10,000 elements that is {:.1e} shadow rays); merge lights or make them emissive surfaces",
                file.lights.len(),
                file.lights.len() as f64 * 1e4
            ),
        });
    }
    let mut lights = Vec::with_capacity(file.lights.len());
    for (k, spec) in file.lights.iter().enumerate() {
        let what = format!("lights[{k}]");
        let light = light(spec, &check, &what, k)?;
        builder::validate_light(&light, &at, &what)?;
        lights.push(light);
    }

    let camera = match &file.camera {
        Some(c) => Some((
            Camera {
                position: check.vec3("camera.position", c.position)?,
                target: check.vec3("camera.target", c.target)?,
                up: check.vec3("camera.up", c.up.unwrap_or([0.0, 1.0, 0.0]))?,
                fov_y_deg: check.f32(
                    "camera.fov_y_deg",
                    c.fov_y_deg.unwrap_or(f64::from(Camera::DEFAULT_FOV_Y_DEG)),
                )?,
                width: c.width.unwrap_or(Camera::DEFAULT_SIZE),
                height: c.height.unwrap_or(Camera::DEFAULT_SIZE),
            },
            at.clone(),
        )),
        None => None,
    };

    let mesh = MeshSettings {
        patch_size: file
            .mesh
            .patch_size
            .map(|x| check.positive("mesh.patch_size", x))
            .transpose()?,
        element_size: file
            .mesh
            .element_size
            .map(|x| check.positive("mesh.element_size", x))
            .transpose()?,
        elements: match file.mesh.elements {
            Some(0) => return Err(check.invalid("mesh.elements", 0, "must be ≥ 1")),
            n => n,
        },
        smooth_angle_deg: match file.mesh.smooth_angle_deg {
            Some(a) if !(0.0..=180.0).contains(&a) => {
                return Err(check.invalid("mesh.smooth_angle_deg", a, "must be in [0, 180]"));
            }
            a => a.map(|a| a as f32),
        },
    };
    if let (Some(p), Some(e)) = (mesh.patch_size, mesh.element_size)
        && e > p
    {
        return Err(check.invalid(
            "mesh.element_size",
            e,
            &format!("must not exceed mesh.patch_size = {p} (elements subdivide patches)"),
        ));
    }

    let defaults = SolverSettings::default();
    let s = &file.solver;
    let solver = SolverSettings {
        form_factors: match &s.form_factors {
            None => defaults.form_factors,
            Some(n) => n.parse::<FormFactorMethod>().map_err(|_| {
                check.invalid(
                    "solver.form_factors",
                    format!("\"{n}\""),
                    "one of \"raycast\", \"hemicube\", \"analytic\"",
                )
            })?,
        },
        quality: match &s.quality {
            None => defaults.quality,
            Some(n) => n.parse::<Quality>().map_err(|_| {
                check.invalid(
                    "solver.quality",
                    format!("\"{n}\""),
                    "one of \"draft\", \"default\", \"high\"",
                )
            })?,
        },
        stop: match s.stop {
            None => defaults.stop,
            Some(x) if x > 0.0 && x < 1.0 => x,
            Some(x) => return Err(check.invalid("solver.stop", x, "must be in (0, 1)")),
        },
        max_shots: s.max_shots,
        time_limit_s: match s.time_limit_s {
            Some(t) if !(t > 0.0 && t.is_finite()) => {
                return Err(check.invalid("solver.time_limit_s", t, "must be > 0"));
            }
            t => t,
        },
        seed: s.seed.unwrap_or(defaults.seed),
        overshoot: s.overshoot.unwrap_or(defaults.overshoot),
        refine_threshold: match s.refine_threshold {
            Some(t) if !(t > 0.0 && t.is_finite()) => {
                return Err(check.invalid("solver.refine_threshold", t, "must be > 0"));
            }
            t => t,
        },
        refine_passes: s.refine_passes.unwrap_or(defaults.refine_passes),
    };

    builder.finish(lights, camera, mesh, solver)
}

/// serde_json appends " at line L column C"; the error already carries both.
fn strip_position(message: &str) -> String {
    match message.rfind(" at line ") {
        Some(i) => message[..i].to_owned(),
        None => message.to_owned(),
    }
}

fn known<'a>(names: impl Iterator<Item = &'a str>) -> String {
    let names: Vec<&str> = names.collect();
    if names.is_empty() {
        String::new()
    } else {
        format!(" (known: {})", names.join(", "))
    }
}

fn resolve(dir: &Path, relative: &str) -> PathBuf {
    dir.join(relative)
}

fn apply(
    m: &mut Material,
    spec: &MaterialSpec,
    check: &Checker,
    what: &str,
    dir: &Path,
) -> Result<()> {
    if let Some(r) = spec.reflectance {
        m.reflectance = check.vec3(&format!("{what}.reflectance"), r)?;
    }
    if let Some(e) = spec.emission {
        m.emission = check.vec3(&format!("{what}.emission"), e)?;
    }
    if let Some(t) = spec.two_sided {
        m.two_sided = t;
    }
    if spec.specular.is_some() || spec.shininess.is_some() {
        let old = m.specular.unwrap_or(Specular {
            color: Vec3::ZERO,
            exponent: 1.0,
        });
        m.specular = Some(Specular {
            color: match spec.specular {
                Some(s) => check.vec3(&format!("{what}.specular"), s)?,
                None => old.color,
            },
            exponent: match spec.shininess {
                Some(n) => check.f32(&format!("{what}.shininess"), n)?,
                None => old.exponent,
            },
        });
    }
    if let Some(t) = &spec.texture {
        m.texture = Some(resolve(dir, t));
    }
    Ok(())
}

fn transform(spec: Option<&TransformSpec>, check: &Checker, what: &str) -> Result<Affine3A> {
    let Some(t) = spec else {
        return Ok(Affine3A::IDENTITY);
    };
    let translate = check.vec3(
        &format!("{what}.transform.translate"),
        t.translate.unwrap_or([0.0; 3]),
    )?;
    let r = check.vec3(
        &format!("{what}.transform.rotate_deg"),
        t.rotate_deg.unwrap_or([0.0; 3]),
    )?;
    let scale = match t.scale {
        None => Vec3::ONE,
        Some(ScaleSpec::Uniform(s)) => {
            Vec3::splat(check.f32(&format!("{what}.transform.scale"), s)?)
        }
        Some(ScaleSpec::PerAxis(s)) => check.vec3(&format!("{what}.transform.scale"), s)?,
    };
    if scale.x == 0.0 || scale.y == 0.0 || scale.z == 0.0 {
        return Err(check.invalid(
            &format!("{what}.transform.scale"),
            format!("{:?}", scale.to_array()),
            "no axis may be scaled by 0",
        ));
    }
    // Scale, then rotate about x, then y, then z, then translate.
    let rotation = Quat::from_euler(
        EulerRot::ZYX,
        r.z.to_radians(),
        r.y.to_radians(),
        r.x.to_radians(),
    );
    Ok(Affine3A::from_scale_rotation_translation(
        scale, rotation, translate,
    ))
}

fn light(spec: &LightSpec, check: &Checker, what: &str, k: usize) -> Result<Light> {
    let name = |n: &Option<String>| n.clone().unwrap_or_else(|| format!("light{k}"));
    let f = |field: &str| format!("{what}.{field}");
    Ok(match spec {
        LightSpec::Point {
            name: n,
            position,
            intensity,
        } => Light {
            name: name(n),
            kind: LightKind::Point {
                position: check.vec3(&f("position"), *position)?,
                intensity: check.vec3(&f("intensity"), *intensity)?,
            },
        },
        LightSpec::Spot {
            name: n,
            position,
            direction,
            inner_angle_deg,
            outer_angle_deg,
            intensity,
        } => Light {
            name: name(n),
            kind: LightKind::Spot {
                position: check.vec3(&f("position"), *position)?,
                direction: check.vec3(&f("direction"), *direction)?.normalize_or_zero(),
                inner_angle_deg: check.f32(&f("inner_angle_deg"), *inner_angle_deg)?,
                outer_angle_deg: check.f32(&f("outer_angle_deg"), *outer_angle_deg)?,
                intensity: check.vec3(&f("intensity"), *intensity)?,
            },
        },
        LightSpec::Directional {
            name: n,
            direction,
            irradiance,
        } => Light {
            name: name(n),
            kind: LightKind::Directional {
                direction: check.vec3(&f("direction"), *direction)?.normalize_or_zero(),
                irradiance: check.vec3(&f("irradiance"), *irradiance)?,
            },
        },
    })
}
