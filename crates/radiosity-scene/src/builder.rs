//! The [`SceneBuilder`], which both loaders and scenes made in code go through: raw polygons
//! become checked [`Polygon`]s and the whole a checked [`Scene`].

use std::collections::HashSet;
use std::path::{Path, PathBuf};

use glam::{Affine3A, Vec2, Vec3};

use crate::error::Result;
use crate::geometry::{self, Prepared};
use crate::texture::{self, TextureCache};
use crate::validate;
use crate::warning::WarningLog;
use crate::{
    Camera, Light, Material, MaterialId, MeshSettings, Object, Polygon, Scene, SolverSettings,
    SourceLocation,
};

/// A polygon as a file gave it, before checks.
pub(crate) struct RawPolygon<'a> {
    pub(crate) vertices: &'a [Vec3],
    pub(crate) normals: Option<&'a [Vec3]>,
    /// Texture coordinates per vertex, in glTF's convention (see [`Polygon::uvs`]).
    pub(crate) uvs: Option<&'a [Vec2]>,
    pub(crate) material: MaterialId,
    pub(crate) smoothing_group: u32,
    pub(crate) source: SourceLocation,
    /// 0-based index of the face in its object, as written, for messages.
    pub(crate) face: usize,
}

/// Builds a checked [`Scene`] in code, the way the JSON and OBJ loaders do: materials,
/// polygons (concave and non-planar ones triangulated, zero-area and repeated ones dropped
/// with a [`Warning`](crate::Warning)), lights, a camera and settings; [`SceneBuilder::build`] checks the whole.
///
/// ```
/// use glam::Vec3;
/// use radiosity_scene::{Light, Material, SceneBuilder};
///
/// # fn main() -> Result<(), radiosity_scene::Error> {
/// let mut builder = SceneBuilder::new("floor");
/// let grey = builder.material(Material::diffuse("grey", Vec3::splat(0.5)));
/// let floor = [Vec3::ZERO, Vec3::Z, Vec3::new(1.0, 0.0, 1.0), Vec3::X];
/// builder.polygon("floor", &floor, grey)?;
/// builder.light(Light::point("bulb", Vec3::new(0.5, 1.0, 0.5), Vec3::ONE))?;
/// let scene = builder.build()?;
/// assert_eq!(scene.n_polygons(), 1);
/// # Ok(()) }
/// ```
#[derive(Debug)]
pub struct SceneBuilder {
    path: PathBuf,
    /// The name as a location, for messages about what has no line of its own.
    at: SourceLocation,
    pub(crate) objects: Vec<Object>,
    /// Faces given to each object through [`SceneBuilder::polygon`], for messages.
    faces: Vec<usize>,
    pub(crate) materials: Vec<Material>,
    lights: Vec<Light>,
    camera: Option<Camera>,
    mesh: MeshSettings,
    solver: SolverSettings,
    pub(crate) log: WarningLog,
    default_material: Option<MaterialId>,
    /// Every polygon kept so far, as its vertices' bits from the smallest vertex on, so that
    /// exact repeats are found.
    seen: HashSet<Vec<[u32; 3]>>,
    /// The texture files read so far, each decoded once.
    pub(crate) textures: TextureCache,
}

impl SceneBuilder {
    /// An empty scene. `name` is what messages and [`Scene::source`] name: the file a loader
    /// reads, or a name of the caller's choice for a scene made in code.
    pub fn new(name: impl AsRef<Path>) -> Self {
        let path = name.as_ref().to_owned();
        Self {
            at: SourceLocation::named(&path),
            path,
            objects: Vec::new(),
            faces: Vec::new(),
            materials: Vec::new(),
            lights: Vec::new(),
            camera: None,
            mesh: MeshSettings::default(),
            solver: SolverSettings::default(),
            log: WarningLog::default(),
            default_material: None,
            seen: HashSet::new(),
            textures: TextureCache::default(),
        }
    }

    /// Adds a material and returns its id. A material whose [`Material::source`] names no file
    /// (as [`Material::diffuse`] makes it) gets the builder's name. Checked by
    /// [`SceneBuilder::build`], so that loaders may still adjust it.
    pub fn material(&mut self, mut material: Material) -> MaterialId {
        if material.source.file.as_os_str().is_empty() {
            material.source = self.at.clone();
        }
        self.materials.push(material);
        MaterialId((self.materials.len() - 1) as u32)
    }

    /// The number of materials added so far (the next one's id).
    pub fn n_materials(&self) -> usize {
        self.materials.len()
    }

    /// Adds a polygon to the object named `object` (created on first use; objects of one name
    /// merge), its vertices counter-clockwise seen from its front. Refuses fewer than three
    /// vertices, a coordinate that is not finite and a material not added yet; triangulates a
    /// concave or non-planar polygon, and drops one of zero area or one that repeats a polygon
    /// already added, each with a [`Warning`](crate::Warning).
    pub fn polygon(&mut self, object: &str, vertices: &[Vec3], material: MaterialId) -> Result<()> {
        self.polygon_with(object, vertices, None, None, material)
    }

    /// [`SceneBuilder::polygon`] with optional per-corner `normals` (shading normals, kept for
    /// bakes onto the input) and texture coordinates `uvs` (glTF's convention, v down), each
    /// as many as `vertices`.
    pub fn polygon_with(
        &mut self,
        object: &str,
        vertices: &[Vec3],
        normals: Option<&[Vec3]>,
        uvs: Option<&[Vec2]>,
        material: MaterialId,
    ) -> Result<()> {
        let index = self.object(object);
        let face = self.faces[index];
        self.faces[index] += 1;
        if material.index() >= self.materials.len() {
            return Err(validate::unknown_material(
                &self.at,
                object,
                face,
                material,
                self.materials.len(),
            ));
        }
        if vertices.len() < 3 {
            return Err(validate::too_few_vertices(
                &self.at,
                object,
                face,
                vertices.len(),
            ));
        }
        for (what, n) in [
            ("normals", normals.map(<[_]>::len)),
            ("uvs", uvs.map(<[_]>::len)),
        ] {
            if n.is_some_and(|n| n != vertices.len()) {
                return Err(validate::corner_count_mismatch(
                    &self.at,
                    object,
                    face,
                    what,
                    n.unwrap_or(0),
                    vertices.len(),
                ));
            }
        }
        let raw = RawPolygon {
            vertices,
            normals,
            uvs,
            material,
            smoothing_group: 0,
            source: self.at.clone(),
            face,
        };
        self.add_polygon(index, raw, &Affine3A::IDENTITY)
    }

    /// Adds a point, spot or directional light, checked now (named `lights[k]` in messages,
    /// k counting from 0 in the order added).
    pub fn light(&mut self, light: Light) -> Result<()> {
        let what = format!("lights[{}]", self.lights.len());
        validate::validate_light(&light, &self.at, &what)?;
        self.lights.push(light);
        Ok(())
    }

    /// Sets the camera, checked by [`SceneBuilder::build`]. Without one the scene gets
    /// [`Camera::framing`] its bounds.
    pub fn camera(&mut self, camera: Camera) {
        self.camera = Some(camera);
    }

    /// Sets the mesher's settings (default: [`MeshSettings::default`]). The mesher checks them.
    pub fn mesh_settings(&mut self, settings: MeshSettings) {
        self.mesh = settings;
    }

    /// Sets the solver's settings (default: [`SolverSettings::default`]). The solver checks them.
    pub fn solver_settings(&mut self, settings: SolverSettings) {
        self.solver = settings;
    }

    /// The shared default grey material, created on first use.
    pub(crate) fn default_material(&mut self, source: &SourceLocation) -> MaterialId {
        if let Some(id) = self.default_material {
            return id;
        }
        let id = self.material(Material::default_grey(source.clone()));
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
        self.faces.push(0);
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
        let object_name = &self.objects[object].name;
        validate::validate_finite(raw.vertices, &raw.source, object_name, raw.face, "")?;
        let mut vertices: Vec<Vec3> = raw
            .vertices
            .iter()
            .map(|&v| world_from_object.transform_point3(v))
            .collect();
        let after = " (after the object's transform)";
        validate::validate_finite(&vertices, &raw.source, object_name, raw.face, after)?;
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
        let mut uvs: Option<Vec<Vec2>> = raw
            .uvs
            .filter(|uvs| uvs.len() == vertices.len() && uvs.iter().all(|t| t.is_finite()))
            .map(<[Vec2]>::to_vec);
        // A mirroring transform turns counter-clockwise into clockwise: restore the winding.
        if world_from_object.matrix3.determinant() < 0.0 {
            vertices.reverse();
            if let Some(ns) = normals.as_mut() {
                ns.reverse();
            }
            if let Some(ts) = uvs.as_mut() {
                ts.reverse();
            }
        }
        let make = |idx: &[usize]| Polygon {
            vertices: idx.iter().map(|&i| vertices[i]).collect(),
            normals: normals
                .as_ref()
                .map(|ns| idx.iter().map(|&i| ns[i]).collect()),
            uvs: uvs.as_ref().map(|ts| idx.iter().map(|&i| ts[i]).collect()),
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

    /// Checks and returns the scene: every material, at least one polygon with area,
    /// something that emits, the camera (or one framing the bounds). The scene's
    /// [`Scene::warnings`] list what was worked around.
    pub fn build(mut self) -> Result<Scene> {
        self.objects.retain(|o| !o.polygons.is_empty());
        self.textures.warn(&mut self.log);
        texture::warn_bright_textures(&self.materials, &mut self.log);
        for m in &self.materials {
            validate::validate_material(m)?;
        }
        validate::validate_light_count(self.lights.len(), &self.at)?;
        validate::validate_emits(
            &self.path,
            self.objects.iter().flat_map(|o| o.polygons.iter()),
            &self.materials,
            &self.lights,
        )?;
        let camera = match self.camera {
            Some(camera) => {
                validate::validate_camera(&camera, &self.at)?;
                camera
            }
            None => {
                let (min, max) = geometry::bounds(
                    self.objects
                        .iter()
                        .flat_map(|o| o.polygons.iter())
                        .flat_map(|p| p.vertices.iter().copied()),
                );
                Camera::framing(min, max)
            }
        };
        Ok(Scene {
            objects: self.objects,
            materials: self.materials,
            lights: self.lights,
            camera,
            mesh: self.mesh,
            solver: self.solver,
            warnings: self.log.warnings,
            source: self.path,
        })
    }
}
