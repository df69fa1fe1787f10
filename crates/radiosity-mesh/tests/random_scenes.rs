//! Seeded random sweeps: random convex polygons, random walls of welded quads and random
//! triangle fans, at random sizes and after random refinement, must all validate and conserve
//! area. Deterministic (fixed seeds, a small inline generator).

mod support;

use glam::{Quat, Vec3};
use radiosity_mesh::{ElementId, Mesh};
use radiosity_scene::{Polygon, Scene};
use support::*;

/// xorshift64*: enough randomness for geometry, and the same on every machine.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    fn unit(&mut self) -> f32 {
        (self.next() >> 40) as f32 / (1u64 << 24) as f32
    }
    fn range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.unit()
    }
}

fn random_rotation(rng: &mut Rng) -> Quat {
    let axis = Vec3::new(
        rng.range(-1.0, 1.0),
        rng.range(-1.0, 1.0),
        rng.range(-1.0, 1.0),
    );
    Quat::from_axis_angle(
        axis.try_normalize().unwrap_or(Vec3::Z),
        rng.range(0.0, std::f32::consts::TAU),
    )
}

/// A convex polygon: `n` points at sorted random angles on a random ellipse, turned and moved.
fn random_convex(rng: &mut Rng, offset: Vec3) -> Polygon {
    let n = 3 + (rng.next() % 5) as usize;
    let mut angles: Vec<f32> = (0..n)
        .map(|_| rng.range(0.0, std::f32::consts::TAU))
        .collect();
    angles.sort_by(f32::total_cmp);
    angles.dedup_by(|a, b| (*a - *b).abs() < 0.2);
    while angles.len() < 3 {
        angles = vec![0.0, 2.1, 4.2];
    }
    let (a, b) = (rng.range(0.2, 3.0), rng.range(0.2, 3.0));
    let turn = random_rotation(rng);
    let corners: Vec<[f32; 3]> = angles
        .iter()
        .map(|t| (offset + turn * Vec3::new(a * t.cos(), b * t.sin(), 0.0)).into())
        .collect();
    polygon(&corners, 0)
}

fn check(scene: &Scene, mesh: &Mesh, what: &str) {
    mesh.validate().unwrap_or_else(|e| panic!("{what}: {e}"));
    assert_area_conserved(scene, mesh, what);
}

fn refine_randomly(rng: &mut Rng, scene: &Scene, mesh: &mut Mesh, what: &str) {
    for round in 0..3 {
        let picks: Vec<ElementId> = mesh
            .leaves()
            .iter()
            .copied()
            .filter(|_| rng.next().is_multiple_of(5))
            .collect();
        mesh.refine(&picks).expect("refines");
        check(scene, mesh, &format!("{what}, refinement round {round}"));
    }
}

#[test]
fn random_convex_polygons() {
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    for case in 0..40 {
        let polygons = (0..3)
            .map(|k| random_convex(&mut rng, Vec3::new(10.0 * k as f32, 0.0, 0.0)))
            .collect();
        let element = rng.range(0.05, 1.0);
        let s = scene(
            vec![object("random", polygons)],
            vec![grey()],
            sizes(element * rng.range(1.0, 6.0), element),
        );
        let mut mesh = Mesh::from_scene(&s).expect("meshes");
        check(&s, &mesh, &format!("case {case}"));
        refine_randomly(&mut rng, &s, &mut mesh, &format!("case {case}"));
    }
}

#[test]
fn random_walls_of_welded_quads() {
    let mut rng = Rng(42);
    for case in 0..20 {
        // Columns and rows of random widths: every interior edge is shared by two quads.
        let cut = |rng: &mut Rng| -> Vec<f32> {
            let mut x = vec![0.0];
            for _ in 0..1 + rng.next() % 4 {
                let last = *x.last().expect("starts at 0");
                x.push(last + rng.range(0.1, 2.0));
            }
            x
        };
        let (xs, ys) = (cut(&mut rng), cut(&mut rng));
        let turn = random_rotation(&mut rng);
        let p = |x: f32, y: f32| -> [f32; 3] { (turn * Vec3::new(x, y, 0.0)).into() };
        let mut polygons = Vec::new();
        for j in 0..ys.len() - 1 {
            for i in 0..xs.len() - 1 {
                let (x0, x1, y0, y1) = (xs[i], xs[i + 1], ys[j], ys[j + 1]);
                polygons.push(polygon(&[p(x0, y0), p(x1, y0), p(x1, y1), p(x0, y1)], 0));
            }
        }
        let element = rng.range(0.05, 0.5);
        let s = scene(
            vec![object("wall", polygons)],
            vec![grey()],
            sizes(element * 3.0, element),
        );
        let mut mesh = Mesh::from_scene(&s).expect("meshes");
        check(&s, &mesh, &format!("wall {case}"));
        // Conforming divisions: the whole wall is one grid, (Σ columns + 1)(Σ rows + 1).
        let along = |cuts: &[f32]| -> usize {
            // Each column's count is the count of its class: all quads in that column.
            cuts.windows(2)
                .map(|w| {
                    let length = f64::from(w[1] - w[0]);
                    let patches = (length / f64::from(element * 3.0) * (1.0 - 1e-6))
                        .ceil()
                        .max(1.0);
                    let per_patch = (length / patches / f64::from(element) * (1.0 - 1e-6))
                        .ceil()
                        .max(1.0);
                    (patches * per_patch) as usize
                })
                .sum()
        };
        assert_eq!(
            mesh.n_vertices(),
            (along(&xs) + 1) * (along(&ys) + 1),
            "wall {case}"
        );
        refine_randomly(&mut rng, &s, &mut mesh, &format!("wall {case}"));
    }
}

#[test]
fn random_triangle_fans() {
    let mut rng = Rng(7);
    let mut merged_fans = 0;
    for case in 0..20 {
        // A disc of triangles around a shared centre: welded, one division class.
        let n = 3 + (rng.next() % 9) as usize;
        let mut angles: Vec<f32> = (0..n)
            .map(|k| (k as f32 + rng.range(0.0, 0.6)) * std::f32::consts::TAU / n as f32)
            .collect();
        angles.sort_by(f32::total_cmp);
        let radius = rng.range(0.5, 2.0);
        let rim: Vec<Vec3> = angles
            .iter()
            .map(|t| Vec3::new(t.cos(), t.sin(), 0.0) * radius)
            .collect();
        let polygons: Vec<Polygon> = (0..n)
            .map(|k| {
                polygon(
                    &[[0.0, 0.0, 0.0], rim[k].into(), rim[(k + 1) % n].into()],
                    0,
                )
            })
            .collect();
        let element = rng.range(0.1, 0.6);
        // As one object, neighbouring coplanar triangles merge into quads (kites): check
        // those meshes and their refinement too.
        let one = scene(
            vec![object("fan", polygons.clone())],
            vec![grey()],
            sizes(element * 2.0, element),
        );
        let mut mesh = Mesh::from_scene(&one).expect("meshes");
        merged_fans += usize::from(mesh.n_polygons() < n);
        check(&one, &mesh, &format!("merged fan {case}"));
        refine_randomly(&mut rng, &one, &mut mesh, &format!("merged fan {case}"));
        // One object per triangle: still welded (one material), never merged, so every
        // triangle keeps its own lattice.
        let objects = (0..n)
            .map(|k| object(&format!("slice {k}"), vec![polygons[k].clone()]))
            .collect();
        let s = scene(objects, vec![grey()], sizes(element * 2.0, element));
        let mut mesh = Mesh::from_scene(&s).expect("meshes");
        check(&s, &mesh, &format!("fan {case}"));
        // All triangles share one division count k: the disc has 1 + n·k + n·(k−1)k/2 vertices
        // (centre, k per spoke, each triangle's interior and rim-edge vertices).
        let k = (mesh.n_elements() / n) as f64;
        let k = k.sqrt().round() as usize;
        assert_eq!(mesh.n_elements(), n * k * k, "fan {case}");
        assert_eq!(
            mesh.n_vertices(),
            1 + n * k + n * (k - 1) * k / 2,
            "fan {case}"
        );
        refine_randomly(&mut rng, &s, &mut mesh, &format!("fan {case}"));
    }
    // Pairs merge where two neighbouring slices make a convex kite (not in fans of 3 or 4).
    assert!(
        merged_fans >= 10,
        "only {merged_fans} of 20 fans merged a pair"
    );
}
