//! Scenes for the mesher's tests: the shipped Cornell box and, built in code, a furnace box,
//! tessellated spheres, walls and creases; and closed-form area helpers.
#![allow(dead_code)]

use std::path::Path;
use std::sync::Arc;

use glam::{DVec3, Vec3};
use radiosity_scene::{
    Camera, Material, MaterialId, MeshSettings, Object, Polygon, Scene, SolverSettings,
    SourceLocation,
};

pub fn at() -> SourceLocation {
    SourceLocation::new(Arc::from(Path::new("test.json")), None)
}

pub fn material(name: &str, reflectance: Vec3, emission: Vec3) -> Material {
    let mut m = Material::default_grey(at());
    m.name = name.to_owned();
    m.reflectance = reflectance;
    m.emission = emission;
    m
}

pub fn polygon(vertices: &[[f32; 3]], material: u32) -> Polygon {
    Polygon {
        vertices: vertices.iter().map(|&v| Vec3::from(v)).collect(),
        normals: None,
        uvs: None,
        material: MaterialId(material),
        smoothing_group: 0,
        source: at(),
    }
}

/// A grey (ρ = 0.5), emitting (Le = 1) material.
pub fn grey() -> Material {
    material("grey", Vec3::splat(0.5), Vec3::ONE)
}

/// The unit square in z = 0, facing +z, in the grey material.
pub fn unit_square(mesh: MeshSettings) -> Scene {
    let corners = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [1.0, 1.0, 0.0],
        [0.0, 1.0, 0.0],
    ];
    scene(
        vec![object("square", vec![polygon(&corners, 0)])],
        vec![grey()],
        mesh,
    )
}

/// The right triangle with unit legs in z = 0, facing +z, in the grey material.
pub fn unit_triangle(mesh: MeshSettings) -> Scene {
    let corners = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    scene(
        vec![object("triangle", vec![polygon(&corners, 0)])],
        vec![grey()],
        mesh,
    )
}

/// A scene from objects and materials with the given mesh settings.
pub fn scene(objects: Vec<Object>, materials: Vec<Material>, mesh: MeshSettings) -> Scene {
    let mut scene = Scene {
        objects,
        materials,
        lights: Vec::new(),
        camera: Camera::framing(Vec3::ZERO, Vec3::ONE),
        mesh,
        solver: SolverSettings::default(),
        warnings: Vec::new(),
        source: "test.json".into(),
    };
    let (lo, hi) = scene.bounds();
    scene.camera = Camera::framing(lo, hi);
    scene
}

pub fn object(name: &str, polygons: Vec<Polygon>) -> Object {
    Object {
        name: name.to_owned(),
        polygons,
    }
}

/// Sizes only (no target, default smoothing).
pub fn sizes(patch: f32, element: f32) -> MeshSettings {
    MeshSettings {
        patch_size: Some(patch),
        element_size: Some(element),
        ..Default::default()
    }
}

/// The Cornell box as shipped (`scenes/cornell_box.obj`, from Cornell University Program of
/// Computer Graphics, "Cornell Box Data"), in mm: white floor, ceiling and back wall, red and
/// green walls, the light lowered to y = 548.7 and the two blocks. The red wall of the
/// published data is not planar (3 mm out), so the loader delivers it as two triangles.
pub fn cornell_box(mesh: MeshSettings) -> Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/cornell_box.obj");
    let mut scene = Scene::load(path).expect("the shipped Cornell box loads");
    scene.mesh = mesh;
    scene
}

/// A closed cube `[0, side]³` whose six faces look inwards, all of one emitting, reflecting
/// material: the furnace.
pub fn furnace_box(side: f32, mesh: MeshSettings) -> Scene {
    let s = side;
    let faces = [
        [[0.0, 0.0, 0.0], [s, 0.0, 0.0], [s, 0.0, s], [0.0, 0.0, s]], // floor, +y
        [[0.0, s, 0.0], [0.0, s, s], [s, s, s], [s, s, 0.0]],         // ceiling, −y
        [[0.0, 0.0, 0.0], [0.0, 0.0, s], [0.0, s, s], [0.0, s, 0.0]], // x = 0, +x
        [[s, 0.0, 0.0], [s, s, 0.0], [s, s, s], [s, 0.0, s]],         // x = s, −x
        [[0.0, 0.0, 0.0], [0.0, s, 0.0], [s, s, 0.0], [s, 0.0, 0.0]], // z = 0, +z
        [[0.0, 0.0, s], [s, 0.0, s], [s, s, s], [0.0, s, s]],         // z = s, −z
    ];
    let polygons = faces.iter().map(|f| polygon(f, 0)).collect();
    scene(
        vec![object("furnace", polygons)],
        vec![material("furnace", Vec3::splat(0.5), Vec3::ONE)],
        mesh,
    )
}

/// A UV sphere of radius `r` with `n_lon` segments and `n_lat` stacks: quads, and triangles
/// at the poles, wound outwards; with `normals`, each vertex carries its exact normal.
pub fn uv_sphere(r: f32, n_lon: usize, n_lat: usize, normals: bool, mesh: MeshSettings) -> Scene {
    let point = |i: usize, j: usize| -> Vec3 {
        let theta = std::f64::consts::PI * i as f64 / n_lat as f64;
        let phi = 2.0 * std::f64::consts::PI * (j % n_lon) as f64 / n_lon as f64;
        let (st, ct) = theta.sin_cos();
        let (sp, cp) = phi.sin_cos();
        // Exact poles, so that every pole triangle names the same point.
        if i == 0 {
            return Vec3::new(0.0, r, 0.0);
        }
        if i == n_lat {
            return Vec3::new(0.0, -r, 0.0);
        }
        (DVec3::new(st * cp, ct, st * sp) * f64::from(r)).as_vec3()
    };
    let mut polygons = Vec::new();
    for i in 0..n_lat {
        for j in 0..n_lon {
            let mut v = vec![
                point(i, j),
                point(i, j + 1),
                point(i + 1, j + 1),
                point(i + 1, j),
            ];
            if i == 0 {
                v.remove(0); // (0, j) and (0, j + 1) are both the north pole
            } else if i == n_lat - 1 {
                v.remove(2); // (n, j) and (n, j + 1) are both the south pole
            }
            polygons.push(Polygon {
                normals: normals.then(|| v.iter().map(|p| p.normalize()).collect()),
                uvs: None,
                vertices: v,
                material: MaterialId(0),
                smoothing_group: 0,
                source: at(),
            });
        }
    }
    scene(
        vec![object("sphere", polygons)],
        vec![material("sphere", Vec3::splat(0.5), Vec3::ONE)],
        mesh,
    )
}

/// Every vertex of every polygon scaled by `factor` about the origin.
pub fn scaled(mut scene: Scene, factor: f32) -> Scene {
    for o in &mut scene.objects {
        for p in &mut o.polygons {
            for v in &mut p.vertices {
                *v *= factor;
            }
        }
    }
    let (lo, hi) = scene.bounds();
    scene.camera = Camera::framing(lo, hi);
    scene
}

/// Area of a planar polygon from its vertices, in f64 (Newell's method): the reference the
/// mesh is checked against.
pub fn polygon_area(p: &Polygon) -> f64 {
    let o = p.vertices[0].as_dvec3();
    let mut n = DVec3::ZERO;
    for k in 0..p.vertices.len() {
        let a = p.vertices[k].as_dvec3() - o;
        let b = p.vertices[(k + 1) % p.vertices.len()].as_dvec3() - o;
        n += a.cross(b);
    }
    0.5 * n.length()
}

/// `scene` meshed, with the mesh's invariants checked.
pub fn meshed(scene: &Scene) -> radiosity_mesh::Mesh {
    let mesh = radiosity_mesh::Mesh::from_scene(scene).expect("meshes");
    mesh.validate().expect("valid");
    mesh
}

/// Checks that `mesh`'s leaf elements tile each of its polygons with the area of the input
/// polygons it holds (within 1e-6, f64), that every input polygon is meshed (once, or twice
/// for a two-sided one's front and back) and that the total is the scene's.
pub fn assert_area_conserved(scene: &Scene, mesh: &radiosity_mesh::Mesh, what: &str) {
    let inputs: Vec<&Polygon> = scene.polygons().collect();
    let mut sums = vec![0.0f64; mesh.n_polygons()];
    for &e in mesh.leaves() {
        sums[mesh.element_polygon()[e.index()] as usize] +=
            f64::from(mesh.element_areas()[e.index()]);
    }
    let mut uses = vec![0u32; inputs.len()];
    let mut total_want = 0.0;
    for (p, &sum) in sums.iter().enumerate() {
        let mut want = 0.0;
        for &i in mesh.polygon_inputs(p) {
            want += polygon_area(inputs[i as usize]);
            uses[i as usize] += 1;
        }
        total_want += want;
        let rel = (sum - want).abs() / want;
        assert!(
            rel <= 1e-6,
            "{what}: polygon {p} (inputs {:?}): elements {sum} vs {want} (relative {rel:.2e})",
            mesh.polygon_inputs(p)
        );
    }
    for (i, &n) in uses.iter().enumerate() {
        let sides = if scene.material(inputs[i].material).two_sided {
            2
        } else {
            1
        };
        assert_eq!(n, sides, "{what}: input polygon {i} meshed {n} times");
    }
    let total: f64 = sums.iter().sum();
    assert!(
        (total - total_want).abs() <= 1e-6 * total_want,
        "{what}: total {total} vs {total_want}"
    );
}
