//! The JSON scene format (docs/scene-format.md): serde types at the edge, converted to the
//! plain description with every value checked and named by its JSON path.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::str::FromStr;
use std::sync::Arc;

use glam::{Affine3A, EulerRot, Quat, Vec3};

use crate::SkyDistribution;
use crate::builder::{RawPolygon, SceneBuilder};
use crate::error::{Error, Result};
use crate::json_spec::{
    CameraSpec, LightSpec, MaterialSpec, MeshSpec, ObjectSpec, ScaleSpec, SceneFile, SolverSpec,
    TransformSpec, Vec3Spec,
};
use crate::texture::{Sampler, TextureCache};
use crate::validate;
use crate::{
    Camera, Light, Material, MaterialId, MeshSettings, SolverSettings, SourceLocation, Specular,
    UnknownName,
};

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

    /// A positive finite number, kept in double precision.
    fn positive_f64(&self, what: &str, x: f64) -> Result<f64> {
        if !(x > 0.0 && x.is_finite()) {
            return Err(self.invalid(what, x, "must be > 0"));
        }
        Ok(x)
    }

    /// One of an enum's named values (`"raycast"`), or `default` where the key is absent.
    fn named<T: FromStr<Err = UnknownName>>(
        &self,
        what: &str,
        name: Option<&str>,
        default: T,
    ) -> Result<T> {
        let Some(n) = name else {
            return Ok(default);
        };
        n.parse().map_err(|e: UnknownName| {
            let quoted: Vec<String> = e.expected.iter().map(|v| format!("\"{v}\"")).collect();
            self.invalid(
                what,
                format!("\"{n}\""),
                &format!("one of {}", quoted.join(", ")),
            )
        })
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
    let input = Input {
        check: Checker {
            at: SourceLocation::new(Arc::from(path), None),
        },
        dir: path.parent().unwrap_or(Path::new("")).to_owned(),
    };
    let mut builder = SceneBuilder::new(path);
    let named = add_materials(&mut builder, &file.materials, &input)?;
    for (k, object) in file.objects.iter().enumerate() {
        add_object(&mut builder, k, object, &named, &input)?;
    }
    add_lights(&mut builder, &file.lights, &input.check)?;
    if let Some(camera) = camera(file.camera.as_ref(), &input.check)? {
        builder.camera(camera);
    }
    builder.mesh_settings(mesh_settings(&file.mesh, &input.check)?);
    builder.solver_settings(solver_settings(&file.solver, &input.check)?);
    builder.build()
}

/// The one glTF file whose geometry a JSON scene is, and where the scene places it: `Some`
/// when the scene's `objects` are a single `"gltf"` object (lights, camera and material
/// overrides may be added), `None` otherwise. For baking onto the user's own glTF document.
pub(crate) fn single_gltf(path: &Path) -> Result<Option<(std::path::PathBuf, Affine3A)>> {
    let text = crate::obj::read_text(path)?;
    let file: SceneFile = serde_json::from_str(&text).map_err(|e| Error::Json {
        path: path.to_owned(),
        line: e.line(),
        column: e.column(),
        message: strip_position(&e.to_string()),
    })?;
    let [object] = file.objects.as_slice() else {
        return Ok(None);
    };
    let Some(gltf) = &object.gltf else {
        return Ok(None);
    };
    let check = Checker {
        at: SourceLocation::new(Arc::from(path), None),
    };
    let world_from_file = transform(object.transform.as_ref(), &check, "objects[0]")?;
    let dir = path.parent().unwrap_or(Path::new(""));
    Ok(Some((resolve(dir, gltf), world_from_file)))
}

/// What every step of the conversion needs: the checker (which names the file) and the
/// folder relative paths start from.
struct Input {
    check: Checker,
    dir: PathBuf,
}

impl Input {
    fn at(&self) -> SourceLocation {
        self.check.at.clone()
    }

    fn invalid(&self, message: String) -> Error {
        Error::Invalid {
            at: self.at(),
            message,
        }
    }
}

/// The named materials, for inline objects.
fn add_materials(
    builder: &mut SceneBuilder,
    specs: &BTreeMap<String, MaterialSpec>,
    input: &Input,
) -> Result<BTreeMap<String, MaterialId>> {
    let mut named = BTreeMap::new();
    for (name, spec) in specs {
        let mut m = Material::default_grey(input.at());
        m.name = name.clone();
        apply(
            &mut m,
            spec,
            &input.check,
            &format!("materials.{name}"),
            &input.dir,
            &mut builder.textures,
        )?;
        named.insert(name.clone(), builder.material(m));
    }
    Ok(named)
}

/// `objects[k]`: an OBJ file or inline polygons.
fn add_object(
    builder: &mut SceneBuilder,
    k: usize,
    object: &ObjectSpec,
    named: &BTreeMap<String, MaterialId>,
    input: &Input,
) -> Result<()> {
    let what = format!("objects[{k}]");
    let world_from_object = transform(object.transform.as_ref(), &input.check, &what)?;
    match (&object.obj, &object.gltf, &object.polygons) {
        (Some(obj), None, None) => add_file_object(
            builder,
            &what,
            obj,
            false,
            object,
            &world_from_object,
            input,
        ),
        (None, Some(gltf), None) => add_file_object(
            builder,
            &what,
            gltf,
            true,
            object,
            &world_from_object,
            input,
        ),
        (None, None, Some(polygons)) => add_inline_object(
            builder,
            k,
            polygons,
            object,
            named,
            &world_from_object,
            input,
        ),
        _ => Err(input.invalid(format!(
            "{what}: give either \"obj\" or \"gltf\" (a file) or \"polygons\" (inline), exactly one"
        ))),
    }
}

/// An `"obj"` or (`gltf`) a `"gltf"` object: the file's geometry and materials (and a glTF's
/// lights and camera, the JSON scene's own camera winning), then the overrides of its materials.
fn add_file_object(
    builder: &mut SceneBuilder,
    what: &str,
    obj: &str,
    gltf: bool,
    object: &ObjectSpec,
    world_from_object: &Affine3A,
    input: &Input,
) -> Result<()> {
    let (key, format) = if gltf {
        ("a \"gltf\"", "glTF")
    } else {
        ("an \"obj\"", "OBJ")
    };
    if object.name.is_some() || object.material.is_some() {
        return Err(input.invalid(format!(
            "{what}: {key} object takes its names and materials from the {format} file; use \"materials\" to override them"
        )));
    }
    let path = resolve(&input.dir, obj);
    let ids = if gltf {
        crate::gltf::load_gltf(builder, &path, world_from_object)?
    } else {
        crate::obj::load_obj(builder, &path, world_from_object)?
    };
    for (name, spec) in &object.materials {
        let matching: Vec<MaterialId> = ids
            .iter()
            .filter(|(n, _)| n == name)
            .map(|(_, id)| *id)
            .collect();
        if matching.is_empty() {
            return Err(Error::Undefined {
                at: input.at(),
                what: "material override",
                name: format!("{what}.materials.{name}"),
                hint: format!(" in {obj}{}", known(ids.iter().map(|(n, _)| n.as_str()))),
            });
        }
        for id in matching {
            let m = &mut builder.materials[id.index()];
            let field = format!("{what}.materials.{name}");
            apply(
                m,
                spec,
                &input.check,
                &field,
                &input.dir,
                &mut builder.textures,
            )?;
            m.source = input.at();
        }
    }
    Ok(())
}

/// `objects[k]`, of inline `"polygons"` in one named material.
fn add_inline_object(
    builder: &mut SceneBuilder,
    k: usize,
    polygons: &[Vec<Vec3Spec>],
    object: &ObjectSpec,
    named: &BTreeMap<String, MaterialId>,
    world_from_object: &Affine3A,
    input: &Input,
) -> Result<()> {
    let what = format!("objects[{k}]");
    if !object.materials.is_empty() {
        return Err(input.invalid(format!(
            "{what}: \"materials\" overrides apply to \"obj\" objects; inline objects name one \"material\""
        )));
    }
    let name = object.name.clone().unwrap_or_else(|| format!("object{k}"));
    let Some(material_name) = &object.material else {
        return Err(input.invalid(format!(
            "{what} ('{name}'): inline polygons need a \"material\""
        )));
    };
    let Some(&material) = named.get(material_name) else {
        return Err(Error::Undefined {
            at: input.at(),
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
            .map(|(i, &v)| input.check.vec3(&format!("{what}.polygons[{f}][{i}]"), v))
            .collect::<Result<Vec<Vec3>>>()
            .map_err(|e| match e {
                Error::InvalidValue { value, what, .. } => Error::NonFiniteCoordinate {
                    at: input.at(),
                    object: name.clone(),
                    face: f,
                    value: format!("{value} at {what}"),
                },
                e => e,
            })?;
        if vertices.len() < 3 {
            return Err(input.invalid(format!(
                "{what}.polygons[{f}] has {} vertices; a polygon needs at least 3",
                vertices.len()
            )));
        }
        let raw = RawPolygon {
            vertices: &vertices,
            normals: None,
            uvs: None,
            material,
            smoothing_group: 0,
            source: input.at(),
            face: f,
        };
        builder.add_polygon(index, raw, world_from_object)?;
    }
    Ok(())
}

/// The point, spot and directional lights, `lights[k]` in messages.
fn add_lights(builder: &mut SceneBuilder, specs: &[LightSpec], check: &Checker) -> Result<()> {
    validate::validate_light_count(specs.len(), &check.at)?;
    for (k, spec) in specs.iter().enumerate() {
        builder.light(light(spec, check, &format!("lights[{k}]"), k)?)?;
    }
    Ok(())
}

fn camera(spec: Option<&CameraSpec>, check: &Checker) -> Result<Option<Camera>> {
    let Some(c) = spec else {
        return Ok(None);
    };
    Ok(Some(Camera {
        position: check.vec3("camera.position", c.position)?,
        target: check.vec3("camera.target", c.target)?,
        up: check.vec3("camera.up", c.up.unwrap_or([0.0, 1.0, 0.0]))?,
        fov_y_deg: check.f32(
            "camera.fov_y_deg",
            c.fov_y_deg.unwrap_or(f64::from(Camera::DEFAULT_FOV_Y_DEG)),
        )?,
        width: c.width.unwrap_or(Camera::DEFAULT_SIZE),
        height: c.height.unwrap_or(Camera::DEFAULT_SIZE),
    }))
}

fn mesh_settings(spec: &MeshSpec, check: &Checker) -> Result<MeshSettings> {
    let mesh = MeshSettings {
        patch_size: spec
            .patch_size
            .map(|x| check.positive("mesh.patch_size", x))
            .transpose()?,
        element_size: spec
            .element_size
            .map(|x| check.positive("mesh.element_size", x))
            .transpose()?,
        elements: match spec.elements {
            Some(0) => return Err(check.invalid("mesh.elements", 0, "must be ≥ 1")),
            n => n,
        },
        smooth_angle_deg: match spec.smooth_angle_deg {
            Some(a) if !(0.0..=180.0).contains(&a) => {
                return Err(check.invalid("mesh.smooth_angle_deg", a, "must be in [0, 180]"));
            }
            a => a.map(|a| a as f32),
        },
        orientation: check.named(
            "mesh.orientation",
            spec.orientation.as_deref(),
            crate::Orientation::default(),
        )?,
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
    Ok(mesh)
}

fn solver_settings(s: &SolverSpec, check: &Checker) -> Result<SolverSettings> {
    let defaults = SolverSettings::default();
    Ok(SolverSettings {
        form_factors: check.named(
            "solver.form_factors",
            s.form_factors.as_deref(),
            defaults.form_factors,
        )?,
        quality: check.named("solver.quality", s.quality.as_deref(), defaults.quality)?,
        stop: match s.stop {
            None => defaults.stop,
            Some(x) if x > 0.0 && x < 1.0 => x,
            Some(x) => return Err(check.invalid("solver.stop", x, "must be in (0, 1)")),
        },
        max_shots: s.max_shots,
        time_limit_s: s
            .time_limit_s
            .map(|t| check.positive_f64("solver.time_limit_s", t))
            .transpose()?,
        seed: s.seed.unwrap_or(defaults.seed),
        overshoot: s.overshoot.unwrap_or(defaults.overshoot),
        clusters: s.clusters.unwrap_or(defaults.clusters),
        refine_threshold: s
            .refine_threshold
            .map(|t| check.positive_f64("solver.refine_threshold", t))
            .transpose()?,
        refine_passes: s.refine_passes.unwrap_or(defaults.refine_passes),
        groups: check.named("solver.groups", s.groups.as_deref(), defaults.groups)?,
    })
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
    textures: &mut TextureCache,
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
    if let Some(g) = group_name(check, &format!("{what}.group"), spec.group.as_deref())? {
        m.group = Some(g);
    }
    apply_textures(m, spec, check, dir, textures);
    Ok(())
}

/// The material's `"texture"` (its reflectance's) and `"emission_texture"`, read with the
/// default sampling (repeat, no transform); a file that cannot be read leaves the factor alone.
fn apply_textures(
    m: &mut Material,
    spec: &MaterialSpec,
    check: &Checker,
    dir: &Path,
    textures: &mut TextureCache,
) {
    if let Some(t) = &spec.texture {
        m.reflectance_texture = textures.load(&resolve(dir, t), Sampler::default(), &check.at);
    }
    if let Some(t) = &spec.emission_texture {
        m.emission_texture = textures.load(&resolve(dir, t), Sampler::default(), &check.at);
    }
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
    // Each variant, its constructor and its fields in the constructor's order, with the
    // check of each: a field's path in messages is its name.
    macro_rules! lights {
        ($($variant:ident => $new:ident($($field:ident: $check:ident),*),)*) => {
            match spec {
                $(LightSpec::$variant { name: n, group, $($field),* } => (Light::$new(
                    name(n),
                    $(check.$check(&format!("{what}.{}", stringify!($field)), *$field)?),*
                ), group),)*
                LightSpec::Sky { name: n, group, radiance, distribution } => {
                    (sky(check, what, name(n), *radiance, distribution.as_deref())?, group)
                }
            }
        };
    }
    let (mut light, group) = lights! {
        Point => point(position: vec3, intensity: vec3),
        Spot => spot(
            position: vec3,
            direction: vec3,
            inner_angle_deg: f32,
            outer_angle_deg: f32,
            intensity: vec3
        ),
        Directional => directional(direction: vec3, irradiance: vec3),
    };
    light.group = group_name(check, &format!("{what}.group"), group.as_deref())?;
    Ok(light)
}

/// A light group's name as the file gives it: absent, or not empty.
fn group_name(check: &Checker, what: &str, name: Option<&str>) -> Result<Option<String>> {
    match name {
        Some(n) if n.trim().is_empty() => Err(check.invalid(what, "\"\"", "must not be empty")),
        n => Ok(n.map(str::to_owned)),
    }
}

/// A sky light: its radiance and its distribution's name (uniform if absent).
fn sky(
    check: &Checker,
    what: &str,
    name: String,
    radiance: Vec3Spec,
    distribution: Option<&str>,
) -> Result<Light> {
    Ok(Light::sky(
        name,
        check.vec3(&format!("{what}.radiance"), radiance)?,
        check.named(
            &format!("{what}.distribution"),
            distribution,
            SkyDistribution::Uniform,
        )?,
    ))
}
