//! Shared by the reference tests (`cornell*.rs`) and the `validation` example: Mitsuba 3's
//! reference numbers from `tests/data/reference/` and our solution measured the same way.
//!
//! The reference is produced by `tools/reference/reference.py` (see its README); nothing here
//! runs Mitsuba. Per-object means are area-weighted over the leaves; a point's value is the
//! radiosity of the leaf that contains it.
#![allow(dead_code)]

use std::ops::ControlFlow;
use std::path::{Path, PathBuf};

use glam::{DVec3, Vec3};
use radiosity::mesh::Mesh;
use radiosity::scene::{FormFactorMethod, MeshSettings, Scene};
use radiosity::solve::{Solver, SolverOptions, StopReason};

use super::repo;

/// One object's area-averaged radiosity B = π·L (W·m⁻²) and its standard error.
#[derive(Clone, Debug)]
pub struct RefObject {
    pub name: String,
    pub radiosity: DVec3,
    pub standard_error: DVec3,
}

/// Outgoing radiance L (W·sr⁻¹·m⁻²) at a surface point, and its standard error.
#[derive(Clone, Debug)]
pub struct RefPoint {
    pub object: String,
    pub position: Vec3,
    pub normal: Vec3,
    pub radiance: DVec3,
    pub standard_error: DVec3,
}

/// A scene's reference: per-object means, fixed points and the render.
#[derive(Clone, Debug)]
pub struct Reference {
    pub dir: PathBuf,
    pub objects: Vec<RefObject>,
    pub points: Vec<RefPoint>,
    pub image: Image,
    /// The render's own noise, relative RMSE.
    pub image_noise: f64,
}

/// A linear RGB image, rows top to bottom.
#[derive(Clone, Debug)]
pub struct Image {
    pub width: u32,
    pub height: u32,
    pub pixels: Vec<Vec3>,
}

fn dvec3(v: &serde_json::Value) -> DVec3 {
    let a: Vec<f64> = v
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    DVec3::new(a[0], a[1], a[2])
}

fn read_json(path: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
    serde_json::from_str(&text).unwrap()
}

/// Reads `tests/data/reference/<name>/`.
pub fn reference(name: &str) -> Reference {
    let dir = repo().join("tests/data/reference").join(name);
    let objects = read_json(&dir.join("objects.json"))["objects"]
        .as_object()
        .unwrap()
        .iter()
        .map(|(name, o)| RefObject {
            name: name.clone(),
            radiosity: dvec3(&o["radiosity"]),
            standard_error: dvec3(&o["standard_error"]),
        })
        .collect();
    // Per-face references hold the objects only.
    let points_file = dir.join("points.json");
    let no_points = serde_json::json!({ "points": [] });
    let points_json = if points_file.exists() {
        read_json(&points_file)
    } else {
        no_points
    };
    let points = points_json["points"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| RefPoint {
            object: p["object"].as_str().unwrap().to_owned(),
            position: dvec3(&p["position"]).as_vec3(),
            normal: dvec3(&p["normal"]).as_vec3(),
            radiance: dvec3(&p["radiance"]),
            standard_error: dvec3(&p["standard_error"]),
        })
        .collect();
    let (image, image_noise) = if dir.join("image.exr").exists() {
        let render = read_json(&dir.join("render.json"));
        (
            read_exr(&dir.join("image.exr")),
            render["relative_rmse_noise"].as_f64().unwrap(),
        )
    } else {
        let empty = Image {
            width: 0,
            height: 0,
            pixels: Vec::new(),
        };
        (empty, f64::NAN)
    };
    Reference {
        dir,
        objects,
        points,
        image,
        image_noise,
    }
}

/// Reads a linear RGB(A) EXR.
pub fn read_exr(path: &Path) -> Image {
    let img = image::open(path)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()))
        .into_rgb32f();
    Image {
        width: img.width(),
        height: img.height(),
        pixels: img.pixels().map(|p| Vec3::from(p.0)).collect(),
    }
}

/// Relative RMSE of `ours` against `reference`: √(mean (a − b)²) / √(mean b²) over pixels and
/// channels (the definition the reference's noise level uses).
pub fn relative_rmse(ours: &Image, reference: &Image) -> f64 {
    assert_eq!(
        (ours.width, ours.height),
        (reference.width, reference.height)
    );
    let (mut num, mut den) = (0.0f64, 0.0f64);
    for (a, b) in ours.pixels.iter().zip(&reference.pixels) {
        let d = (*a - *b).as_dvec3();
        num += d.length_squared();
        den += b.as_dvec3().length_squared();
    }
    (num / den).sqrt()
}

/// Loads a shipped scene with `method`, and `elements` as the mesh's element target if given.
pub fn scene(path: &str, method: FormFactorMethod, elements: Option<u32>) -> Scene {
    let mut scene = Scene::load(repo().join(path)).unwrap();
    scene.solver.form_factors = method;
    if elements.is_some() {
        scene.mesh = MeshSettings {
            elements,
            ..scene.mesh
        };
    }
    scene
}

/// A solver for `scene` with its own settings, not yet run.
pub fn solver(scene: &Scene) -> Solver {
    let mesh = Mesh::from_scene_with(scene, &scene.mesh).unwrap();
    Solver::new(scene, mesh, SolverOptions::from_scene(scene)).unwrap()
}

/// Runs `solver` to its stop criterion.
pub fn run(solver: &mut Solver) {
    let reason = solver.run(|_| ControlFlow::Continue(())).unwrap();
    assert_eq!(reason, StopReason::Converged);
}

/// Area-weighted mean radiosity per scene object (W·m⁻²), in `scene.objects` order, of the
/// per-leaf values `radiosity` (in `solver.leaves()` order).
pub fn object_means(scene: &Scene, solver: &Solver, radiosity: &[DVec3]) -> Vec<DVec3> {
    let mesh = solver.mesh();
    let mut sum = vec![DVec3::ZERO; scene.objects.len()];
    let mut area = vec![0.0f64; scene.objects.len()];
    for (b, e) in radiosity.iter().zip(solver.leaves()) {
        let o = mesh.element_object()[e.index()] as usize;
        let a = f64::from(mesh.element_areas()[e.index()]);
        sum[o] += *b * a;
        area[o] += a;
    }
    sum.iter().zip(&area).map(|(s, a)| *s / *a).collect()
}

/// The index of the leaf (in `solver.leaves()` order) of object `object` that contains `p`:
/// in the element's plane (within 1e-4 of the scene's size) with a normal within 1° of `n`,
/// inside its edges; else the nearest such leaf centre.
pub fn leaf_at(solver: &Solver, object: u32, p: Vec3, n: Vec3) -> usize {
    let mesh = solver.mesh();
    let positions = mesh.positions();
    let tol = 1e-4 * solver.visibility().diagonal();
    let mut nearest = (f32::MAX, usize::MAX);
    for (k, e) in solver.leaves().iter().enumerate() {
        let i = e.index();
        if mesh.element_object()[i] != object {
            continue;
        }
        let normal = mesh.element_normals()[i];
        if normal.dot(n) < 0.9998 {
            continue;
        }
        let centre = mesh.element_centres()[i];
        if (p - centre).dot(normal).abs() > tol {
            continue;
        }
        let corners: Vec<Vec3> = mesh
            .element_vertices(*e)
            .iter()
            .map(|v| positions[v.index()])
            .collect();
        let inside = (0..corners.len()).all(|j| {
            let (a, b) = (corners[j], corners[(j + 1) % corners.len()]);
            (b - a).cross(p - a).dot(normal) >= -tol * (b - a).length()
        });
        if inside {
            return k;
        }
        let d = (p - centre).length_squared();
        if d < nearest.0 {
            nearest = (d, k);
        }
    }
    assert!(
        nearest.1 != usize::MAX,
        "no leaf of object {object} near {p}"
    );
    nearest.1
}

/// The index of the scene object named `name`.
pub fn object_index(scene: &Scene, name: &str) -> u32 {
    scene
        .objects
        .iter()
        .position(|o| o.name == name)
        .unwrap_or_else(|| panic!("the scene has no object '{name}'")) as u32
}

/// Per-object comparison: (name, reference, ours, relative error per channel, its standard
/// error per channel), in the reference's order.
pub fn compare_objects(
    scene: &Scene,
    solver: &Solver,
    reference: &Reference,
) -> Vec<(String, DVec3, DVec3, DVec3, DVec3)> {
    let means = object_means(scene, solver, solver.radiosity());
    reference
        .objects
        .iter()
        .map(|r| {
            let ours = means[object_index(scene, &r.name) as usize];
            (
                r.name.clone(),
                r.radiosity,
                ours,
                ours / r.radiosity - DVec3::ONE,
                r.standard_error / r.radiosity,
            )
        })
        .collect()
}

/// Per-point comparison: (reference L, ours L, relative error per channel).
pub fn compare_points(
    scene: &Scene,
    solver: &Solver,
    reference: &Reference,
) -> Vec<(DVec3, DVec3, DVec3)> {
    reference
        .points
        .iter()
        .map(|p| {
            let o = object_index(scene, &p.object);
            let k = leaf_at(solver, o, p.position, p.normal);
            let ours = solver.radiosity()[k] / std::f64::consts::PI;
            (p.radiance, ours, ours / p.radiance - DVec3::ONE)
        })
        .collect()
}

/// Our render of the solution at the reference image's size, from the scene's camera, as
/// `radiosity render` draws it (Gouraud, 4×4 samples per pixel, no highlights).
pub fn render(scene: &Scene, solver: &Solver, reference: &Reference) -> Image {
    use radiosity::display::{DisplayOptions, RenderOptions, Solution};
    let (width, height) = (reference.image.width, reference.image.height);
    let solution = Solution::new(scene, solver, &DisplayOptions::default()).unwrap();
    let mut camera = scene.camera;
    camera.width = width;
    camera.height = height;
    let image = solution.render(&RenderOptions::new(camera)).unwrap();
    Image {
        width,
        height,
        pixels: image.into_pixels(),
    }
}

/// A table of the worst errors, for assertion messages.
pub fn describe(rows: &[(String, DVec3, DVec3, DVec3, DVec3)]) -> String {
    rows.iter()
        .map(|(n, r, o, e, s)| {
            format!(
                "{n:12} ref ({:.4}, {:.4}, {:.4}) ours ({:.4}, {:.4}, {:.4}) err ({:+.2}%, {:+.2}%, {:+.2}%) se ({:.2}%, {:.2}%, {:.2}%)",
                r.x,
                r.y,
                r.z,
                o.x,
                o.y,
                o.z,
                e.x * 100.0,
                e.y * 100.0,
                e.z * 100.0,
                s.x * 100.0,
                s.y * 100.0,
                s.z * 100.0
            )
        })
        .collect::<Vec<_>>()
        .join("\n")
}
