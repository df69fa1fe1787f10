//! A solution ready to display: radiosity per leaf element and per vertex over the display
//! triangulation, with the scene and solver it belongs to, and what is made from it (a
//! [`Bake`], a [`RenderMesh`] and images, per-object means and a [`Report`]).

use glam::{DVec3, Vec3};
use radiosity_mesh::{ElementId, Mesh};
use radiosity_scene::Scene;
use radiosity_scene::{LightKind, SkyDistribution};
use radiosity_solve::Solver;

use std::path::Path;

use crate::bake::{Bake, BakeFormat, BakedObject};
use crate::error::{Error, Result};
use crate::groups::GroupMean;
use crate::image_io::{Image, ImageFormat};
use crate::render::{Background, RenderMesh, RenderOptions, render_layers};
use crate::report::{Report, SolverSummary};
use crate::shade::RenderLayer;
use crate::specular::Highlights;
use crate::values::{DisplayOptions, SolutionValues};
use crate::vertex::{Boundary, leaf_index};

/// Area-weighted means over one scene object.
#[derive(Clone, Debug, PartialEq)]
pub struct ObjectSummary {
    /// The object's name.
    pub name: String,
    /// Its materials' names, in order of first use.
    pub materials: Vec<String>,
    /// Area, square scene units.
    pub area: f64,
    /// Number of leaf elements.
    pub n_elements: usize,
    /// Area-weighted mean radiosity, W·m⁻².
    pub radiosity: DVec3,
    /// Area-weighted mean outgoing radiance L = B/π, W·sr⁻¹·m⁻².
    pub radiance: DVec3,
    /// The same means of each light group's layer, in layer order (empty without layers).
    pub groups: Vec<GroupMean>,
}

/// Values owned by a solution, or borrowed from a cache.
#[derive(Debug)]
enum Values<'a> {
    Owned(Box<SolutionValues>),
    Borrowed(&'a SolutionValues),
}

/// A solver's solution ready to display, holding the scene and solver it belongs to, so that
/// what it makes cannot mix one solution with another scene's mesh.
#[derive(Debug)]
pub struct Solution<'a> {
    scene: &'a Scene,
    solver: &'a Solver,
    values: Values<'a>,
}

impl<'a> Solution<'a> {
    /// The current solution of `solver`, which was built for `scene`.
    pub fn new(scene: &'a Scene, solver: &'a Solver, options: &DisplayOptions) -> Result<Self> {
        check_scene(scene, solver.mesh())?;
        Ok(Self {
            scene,
            solver,
            values: Values::Owned(Box::new(SolutionValues::new(solver, options))),
        })
    }

    /// A solution from `values` computed earlier for `solver` (refused when the solver has
    /// shot since, or `values` are for another mesh) and `scene`.
    pub fn from_values(
        scene: &'a Scene,
        solver: &'a Solver,
        values: &'a SolutionValues,
    ) -> Result<Self> {
        check_scene(scene, solver.mesh())?;
        let leaves = solver.mesh().n_leaves();
        if values.leaf_radiosity.len() != leaves
            || values.vertex_radiosity.len() != solver.mesh().n_vertices()
        {
            return Err(Error::Mismatch(format!(
                "the values are for {} leaf elements, the solver's mesh has {leaves}",
                values.leaf_radiosity.len()
            )));
        }
        if values.shots.is_some_and(|s| s != solver.shots()) {
            return Err(Error::Mismatch(format!(
                "the values are of shot {}, the solver has made {}",
                values.shots.unwrap_or_default(),
                solver.shots()
            )));
        }
        Ok(Self {
            scene,
            solver,
            values: Values::Borrowed(values),
        })
    }

    /// The scene.
    pub fn scene(&self) -> &'a Scene {
        self.scene
    }

    /// The solver.
    pub fn solver(&self) -> &'a Solver {
        self.solver
    }

    /// The solver's mesh.
    pub fn mesh(&self) -> &'a Mesh {
        self.solver.mesh()
    }

    /// The per-leaf and per-vertex values.
    pub fn values(&self) -> &SolutionValues {
        match &self.values {
            Values::Owned(v) => v,
            Values::Borrowed(v) => v,
        }
    }

    /// Irradiance E at each mesh vertex, W·m⁻² per channel (what a surface receives, before
    /// its reflectance and without its emission): each leaf's (B − π·Le)/ρ (0 in a channel it
    /// does not reflect), made a vertex field as the radiosity is (the default boundary
    /// rule). Vertices are never shared across a material boundary, and the irradiance does
    /// not depend on a texel's reflectance, so the average has no texture's bias.
    pub fn vertex_irradiance(&self) -> Vec<DVec3> {
        let mesh = self.mesh();
        let reflectance = mesh.element_reflectance();
        let emission = mesh.element_emission();
        let irradiance: Vec<DVec3> = mesh
            .leaves()
            .iter()
            .zip(self.element_radiosity())
            .map(|(e, b)| {
                let rho = reflectance[e.index()].as_dvec3();
                let reflected = *b - emission[e.index()].as_dvec3() * std::f64::consts::PI;
                DVec3::select(
                    rho.cmpgt(DVec3::ZERO),
                    (reflected / rho.max(DVec3::splat(f64::MIN_POSITIVE))).max(DVec3::ZERO),
                    DVec3::ZERO,
                )
            })
            .collect();
        crate::vertex::vertex_radiosity(
            mesh,
            self.values().display_mesh(),
            &irradiance,
            Boundary::default(),
        )
    }

    /// Radiosity B of each leaf element, W·m⁻², in [`Mesh::leaves`] order.
    pub fn element_radiosity(&self) -> &[DVec3] {
        &self.values().leaf_radiosity
    }

    /// Radiosity at each mesh vertex, W·m⁻², indexed by [`radiosity_mesh::VertexId`].
    pub fn vertex_radiosity(&self) -> &[DVec3] {
        &self.values().vertex_radiosity
    }

    /// Per scene object: area, element count and area-weighted mean radiosity and radiance.
    pub fn object_summaries(&self) -> Vec<ObjectSummary> {
        let (mesh, scene) = (self.mesh(), self.scene);
        let values = self.values();
        let n = scene.objects.len();
        let mut area = vec![0.0f64; n];
        let mut count = vec![0usize; n];
        let mut sum = vec![DVec3::ZERO; n];
        let layers = values.layers.len();
        let mut group_sum = vec![DVec3::ZERO; n * layers];
        for (k, e) in mesh.leaves().iter().enumerate() {
            let o = mesh.element_object()[e.index()] as usize;
            let a = f64::from(mesh.element_areas()[e.index()]);
            area[o] += a;
            count[o] += 1;
            sum[o] += values.leaf_radiosity[k] * a;
            for (g, layer) in values.layers.iter().enumerate() {
                group_sum[o * layers + g] += layer.leaf_radiosity[k] * a;
            }
        }
        let mean = |sum: DVec3, area: f64| if area > 0.0 { sum / area } else { DVec3::ZERO };
        scene
            .objects
            .iter()
            .enumerate()
            .map(|(o, object)| {
                let mut materials: Vec<String> = Vec::new();
                for p in &object.polygons {
                    let name = &scene.material(p.material).name;
                    if !materials.contains(name) {
                        materials.push(name.clone());
                    }
                }
                let radiosity = mean(sum[o], area[o]);
                let groups = values
                    .groups
                    .iter()
                    .enumerate()
                    .map(|(g, name)| {
                        let radiosity = mean(group_sum[o * layers + g], area[o]);
                        GroupMean {
                            name: name.clone(),
                            radiosity,
                            radiance: radiosity / std::f64::consts::PI,
                        }
                    })
                    .collect();
                ObjectSummary {
                    name: object.name.clone(),
                    materials,
                    area: area[o],
                    n_elements: count[o],
                    radiosity,
                    radiance: radiosity / std::f64::consts::PI,
                    groups,
                }
            })
            .collect()
    }

    /// Per-object means and the solver's numbers.
    pub fn report(&self) -> Report {
        Report {
            objects: self.object_summaries(),
            solver: SolverSummary {
                ambient: self.values().ambient(),
                ..SolverSummary::from_solver(self.solver)
            },
            orientation: None,
            onto_input: None,
        }
    }

    /// One [`BakedObject`] per scene object (objects without elements are empty), with
    /// outgoing radiance L = B/π at the vertices.
    pub fn bake(&self) -> Bake {
        let (mesh, scene) = (self.mesh(), self.scene);
        let values = self.values();
        let mut objects: Vec<BakedObject> = scene
            .objects
            .iter()
            .map(|o| BakedObject {
                name: o.name.clone(),
                layers: vec![Vec::new(); values.layers.len()],
                ..BakedObject::default()
            })
            .collect();
        // Per object, mesh vertex → local index, filled as triangles reach the vertex.
        let mut local = vec![u32::MAX; mesh.n_vertices()];
        let mut local_owner = vec![u32::MAX; mesh.n_vertices()];
        for (t, &e) in values
            .display
            .triangles
            .iter()
            .zip(&values.display.triangle_element)
        {
            let o = mesh.element_object()[e.index()];
            let emits = mesh.element_emission()[e.index()].max_element() > 0.0;
            let object = &mut objects[o as usize];
            let tri = t.map(|v| {
                let i = v.index();
                if local_owner[i] != o {
                    local_owner[i] = o;
                    local[i] = object.positions.len() as u32;
                    object.positions.push(mesh.positions()[i]);
                    object.normals.push(mesh.vertex_normals()[i]);
                    object.radiance.push(radiance(values.vertex_radiosity[i]));
                    for (layer, values) in object.layers.iter_mut().zip(&values.layers) {
                        layer.push(radiance(values.vertex_radiosity[i]));
                    }
                    object.emissive.push(false);
                }
                let l = local[i];
                object.emissive[l as usize] |= emits;
                l
            });
            object.triangles.push(tri);
        }
        let (groups, summaries) = if values.groups.is_empty() {
            (Vec::new(), Vec::new())
        } else {
            (values.groups.clone(), self.object_summaries())
        };
        Bake {
            objects,
            groups,
            summaries,
        }
    }

    /// [`Bake::auto_exposure`] of [`Solution::bake`], without making the bake: the brightest
    /// channel of any vertex of an object that no emitting element of that object touches.
    pub fn auto_exposure(&self) -> f32 {
        let (mesh, values) = (self.mesh(), self.values());
        let display = &values.display;
        let object = |e: ElementId| mesh.element_object()[e.index()];
        let emitting: std::collections::HashSet<(u32, u32)> = display
            .triangles
            .iter()
            .zip(&display.triangle_element)
            .filter(|(_, e)| mesh.element_emission()[e.index()].max_element() > 0.0)
            .flat_map(|(t, &e)| t.map(|v| (object(e), v.0)))
            .collect();
        crate::bake::exposure_for(
            display
                .triangles
                .iter()
                .zip(&display.triangle_element)
                .flat_map(|(t, &e)| t.map(|v| (object(e), v)))
                .filter(|(o, v)| !emitting.contains(&(*o, v.0)))
                .map(|(_, v)| radiance(values.vertex_radiosity[v.index()])),
        )
    }

    /// Triangles for [`crate::render`]: vertex radiance for Gouraud, element radiance for flat,
    /// object means for constant shading.
    pub fn render_mesh(&self) -> RenderMesh {
        let mesh = self.mesh();
        let values = self.values();
        let leaf_index = leaf_index(mesh);
        let elements = &values.display.triangle_element;
        RenderMesh {
            positions: mesh.positions().to_vec(),
            normals: mesh.vertex_normals().to_vec(),
            vertex_radiance: values
                .vertex_radiosity
                .iter()
                .map(|&b| radiance(b))
                .collect(),
            triangles: values
                .display
                .triangles
                .iter()
                .map(|t| t.map(|v| v.0))
                .collect(),
            triangle_radiance: elements
                .iter()
                .map(|e| radiance(values.leaf_radiosity[leaf_index[e.index()] as usize]))
                .collect(),
            triangle_element: elements.iter().map(|e| e.0).collect(),
            triangle_object: elements
                .iter()
                .map(|e| mesh.element_object()[e.index()])
                .collect(),
            triangle_two_sided: elements
                .iter()
                .map(|e| mesh.element_two_sided()[e.index()])
                .collect(),
            object_radiance: self
                .object_summaries()
                .iter()
                .map(|s| s.radiance.as_vec3())
                .collect(),
        }
    }

    /// Each light group's radiance for [`Solution::render`], as [`Solution::render_mesh`]
    /// has the total's (none without layers).
    fn render_layers(&self) -> Vec<RenderLayer> {
        let values = self.values();
        if values.groups.is_empty() {
            return Vec::new();
        }
        let leaf_index = leaf_index(self.mesh());
        let summaries = self.object_summaries();
        let elements = &values.display.triangle_element;
        (values.groups.iter().zip(&values.layers).enumerate())
            .map(|(g, (name, layer))| RenderLayer {
                name: name.clone(),
                vertex_radiance: layer
                    .vertex_radiosity
                    .iter()
                    .map(|&b| radiance(b))
                    .collect(),
                triangle_radiance: elements
                    .iter()
                    .map(|e| radiance(layer.leaf_radiosity[leaf_index[e.index()] as usize]))
                    .collect(),
                object_radiance: summaries
                    .iter()
                    .map(|s| s.groups[g].radiance.as_vec3())
                    .collect(),
            })
            .collect()
    }

    /// Renders the solution with `options`, with Phong highlights from the lights and
    /// emitters if `options.specular`, and the scene's sky where no surface is. Refuses what [`RenderOptions::validate`] refuses, before
    /// building anything.
    pub fn render(&self, options: &RenderOptions) -> Result<Image> {
        options.validate()?;
        let mesh = self.render_mesh();
        let skies: Vec<(Vec3, SkyDistribution)> = self
            .scene()
            .lights
            .iter()
            .filter_map(|l| match l.kind {
                LightKind::Sky {
                    radiance,
                    distribution,
                } => Some((radiance, distribution)),
                _ => None,
            })
            .collect();
        let sky = |d: Vec3| skies.iter().map(|(l, s)| s.radiance(*l, d)).sum::<Vec3>();
        let background = (!skies.is_empty()).then_some(&sky as Background<'_>);
        let layers = self.render_layers();
        if options.specular {
            let highlights = Highlights::new(self);
            render_layers(&mesh, &layers, options, &|f| highlights.at(f), background)
        } else {
            render_layers(&mesh, &layers, options, &|_| Vec3::ZERO, background)
        }
    }

    /// Saves the solution in the format `path`'s extension names, with default options: a
    /// bake (`.glb`, `.ply`, `.obj`), an image from the scene's camera (`.exr`, `.png`), or
    /// the report (`.json`). For options, use [`Bake::save_with`], [`Solution::render`] and
    /// [`Image::save_with`].
    pub fn save(&self, path: impl AsRef<Path>) -> Result<()> {
        let path = path.as_ref();
        if BakeFormat::from_path(path).is_ok() {
            self.bake().save(path)
        } else if ImageFormat::from_path(path).is_ok() {
            self.render(&RenderOptions::new(self.scene.camera))?
                .save(path)
        } else if path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("json"))
        {
            self.report().save(path)
        } else {
            Err(Error::UnknownFormat {
                path: path.to_owned(),
                what: "solution",
                expected: &SOLUTION_EXTENSIONS,
            })
        }
    }
}

/// What [`Solution::save`] writes, by extension: bakes, images, the report.
const SOLUTION_EXTENSIONS: [&str; 6] = ["glb", "ply", "obj", "exr", "png", "json"];

/// Refuses a scene whose objects or materials do not cover `mesh`'s.
fn check_scene(scene: &Scene, mesh: &Mesh) -> Result<()> {
    let objects = mesh
        .element_object()
        .iter()
        .max()
        .map_or(0, |&o| o as usize + 1);
    let materials = mesh
        .patch_material()
        .iter()
        .map(|m| m.index() + 1)
        .max()
        .unwrap_or(0);
    if objects > scene.objects.len() || materials > scene.materials.len() {
        return Err(Error::Mismatch(format!(
            "the mesh has {objects} objects and {materials} materials, the scene {} and {}: \
             it is another scene's",
            scene.objects.len(),
            scene.materials.len()
        )));
    }
    Ok(())
}

/// Outgoing radiance L = B/π of a Lambertian surface of radiosity B.
fn radiance(b: DVec3) -> Vec3 {
    (b / std::f64::consts::PI).as_vec3()
}
