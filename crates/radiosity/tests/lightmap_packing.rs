//! Lightmap atlases keep their charts apart: the texels each chart's triangles cover, found
//! from the lightmap coordinates written (not from the packer's own records), lie at least
//! `LIGHTMAP_PADDING` texels from any other chart's and from the atlas's border.

mod support;

use glam::{DVec2, Vec2};
use radiosity::Session;
use radiosity::display::{AtlasLayout, InputMesh, LIGHTMAP_PADDING, Lightmap};
use radiosity::scene::Scene;

/// Whether the triangle `t` overlaps the square `[x0, x1] × [y0, y1]` (separating axes).
fn overlaps(t: [DVec2; 3], x0: f64, y0: f64, x1: f64, y1: f64) -> bool {
    let corners = [
        DVec2::new(x0, y0),
        DVec2::new(x1, y0),
        DVec2::new(x1, y1),
        DVec2::new(x0, y1),
    ];
    let mut axes = vec![DVec2::X, DVec2::Y];
    for k in 0..3 {
        axes.push((t[(k + 1) % 3] - t[k]).perp());
    }
    axes.iter().all(|&a| {
        let (tl, th) = t
            .iter()
            .map(|p| p.dot(a))
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), d| {
                (l.min(d), h.max(d))
            });
        let (sl, sh) = corners
            .iter()
            .map(|p| p.dot(a))
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), d| {
                (l.min(d), h.max(d))
            });
        th > sl && sh > tl
    })
}

/// Per atlas, per texel, the charts covering it: charts being the triangles of one primitive
/// joined through shared vertices (the lightmap splits vertices where charts meet). A texel is
/// covered when a triangle overlaps it by more than the coordinates' f32 rounding (10⁻³ texel).
fn owners(lightmap: &Lightmap) -> Vec<(u32, Vec<Vec<u32>>)> {
    let mut grids: Vec<(u32, Vec<Vec<u32>>)> = lightmap
        .atlases
        .iter()
        .map(|a| {
            let n = a.image.width();
            assert_eq!(n, a.image.height());
            (n, vec![Vec::new(); (n * n) as usize])
        })
        .collect();
    let mut chart = 0u32;
    for object in &lightmap.objects {
        let Some(atlas) = object.atlas else { continue };
        let (n, grid) = &mut grids[atlas];
        for p in &object.primitives {
            let mut root: Vec<u32> = (0..p.positions.len() as u32).collect();
            fn find(root: &mut [u32], mut i: u32) -> u32 {
                while root[i as usize] != i {
                    root[i as usize] = root[root[i as usize] as usize];
                    i = root[i as usize];
                }
                i
            }
            for t in &p.triangles {
                let a = find(&mut root, t[0]);
                for &v in &t[1..] {
                    let b = find(&mut root, v);
                    root[b as usize] = a;
                }
            }
            let mut ids = std::collections::HashMap::new();
            for t in &p.triangles {
                let r = find(&mut root, t[0]);
                let id = *ids.entry(r).or_insert_with(|| {
                    chart += 1;
                    chart
                });
                let uv = t.map(|i| {
                    let Vec2 { x, y } = p.lightmap_uvs[i as usize];
                    DVec2::new(f64::from(x), f64::from(y)) * f64::from(*n)
                });
                let lo = uv[0].min(uv[1]).min(uv[2]).floor().max(DVec2::ZERO);
                let hi = uv[0]
                    .max(uv[1])
                    .max(uv[2])
                    .ceil()
                    .min(DVec2::splat(f64::from(*n)));
                let e = 1e-3;
                for y in lo.y as u32..hi.y as u32 {
                    for x in lo.x as u32..hi.x as u32 {
                        let (fx, fy) = (f64::from(x), f64::from(y));
                        if overlaps(uv, fx + e, fy + e, fx + 1.0 - e, fy + 1.0 - e) {
                            let cell = &mut grid[(y * *n + x) as usize];
                            if !cell.contains(&id) {
                                cell.push(id);
                            }
                        }
                    }
                }
            }
        }
    }
    grids
}

/// Asserts that every atlas of `lightmap` keeps its charts `LIGHTMAP_PADDING` texels apart
/// and from the border; returns the number of charts seen.
fn assert_charts_apart(what: &str, lightmap: &Lightmap) -> usize {
    let p = LIGHTMAP_PADDING as i64;
    let mut charts = std::collections::HashSet::new();
    for (a, (n, grid)) in owners(lightmap).iter().enumerate() {
        let n = i64::from(*n);
        for y in 0..n {
            for x in 0..n {
                let cell = &grid[(y * n + x) as usize];
                let Some(&id) = cell.first() else { continue };
                charts.insert(id);
                assert_eq!(
                    cell.len(),
                    1,
                    "{what}: atlas {a} texel ({x}, {y}) in charts {cell:?}"
                );
                assert!(
                    (p..n - p).contains(&x) && (p..n - p).contains(&y),
                    "{what}: atlas {a} texel ({x}, {y}) of chart {id} within {p} of the border"
                );
                for j in (y - p).max(0)..=(y + p).min(n - 1) {
                    for i in (x - p).max(0)..=(x + p).min(n - 1) {
                        for &other in &grid[(j * n + i) as usize] {
                            assert_eq!(
                                other, id,
                                "{what}: atlas {a} texels ({x}, {y}) and ({i}, {j}) of charts {id} and {other}, closer than {p} texels apart"
                            );
                        }
                    }
                }
            }
        }
    }
    charts.len()
}

/// Lays out `scene`'s lightmap in each of `layouts` and asserts its charts apart, every one
/// of the `charts` the atlases count seen.
fn assert_layouts_keep_padding(scene: Scene, layouts: [AtlasLayout; 3], charts: usize) {
    let input = InputMesh::from_scene(&scene);
    let session = Session::builder(scene).build().unwrap();
    for layout in layouts {
        let lightmap = session.solution().lightmap(&input, layout).unwrap();
        let counted: usize = lightmap.atlases.iter().map(|a| a.n_charts).sum();
        assert_eq!(counted, charts, "{layout:?}");
        assert_eq!(
            assert_charts_apart(&format!("{layout:?}"), &lightmap),
            charts,
            "{layout:?}"
        );
    }
}

#[test]
fn cornell_box_charts_keep_their_padding() {
    let scene = Scene::load(support::scene_path("cornell_box.json")).unwrap();
    let layouts = [
        AtlasLayout::Shared(64),
        AtlasLayout::Shared(256),
        AtlasLayout::PerObject(0.37),
    ];
    assert_layouts_keep_padding(scene, layouts, 17);
}

/// Many small separate quads, triangles and L shapes (two quads sharing an edge, one chart)
/// with sides from 0.025 to 2 units, turned in their plane at various angles.
fn many_small_charts() -> String {
    let mut obj = String::from("mtllib lit.mtl\no pieces\nusemtl lamp\n");
    let mut rng = support::Rng(22);
    let mut v = 0;
    for k in 0..300 {
        let (cx, cy) = ((k % 20) as f64 * 1.5, (k / 20) as f64 * 1.5);
        let s = 0.05 + (rng.below(1000) as f64 / 1000.0) * 0.95;
        let r = 0.5 + (rng.below(1000) as f64 / 1000.0) * 1.5;
        let angle = rng.below(360) as f64 * std::f64::consts::PI / 180.0;
        let (c, d) = (angle.cos(), angle.sin());
        let shape: &[(f64, f64)] = match k % 3 {
            0 => &[(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)],
            1 => &[(0.0, 0.0), (1.0, 0.0), (0.0, 1.0)],
            _ => &[
                (0.0, 0.0),
                (0.5, 0.0),
                (1.0, 0.0),
                (1.0, 0.5),
                (0.5, 0.5),
                (0.0, 0.5),
                (0.5, 1.0),
                (0.0, 1.0),
            ],
        };
        for &(x, y) in shape {
            let (x, y) = (x * s * r, y * s);
            obj += &format!("v {} {} 0\n", cx + c * x - d * y, cy + d * x + c * y);
        }
        match k % 3 {
            0 => obj += &format!("f {} {} {} {}\n", v + 1, v + 2, v + 3, v + 4),
            1 => obj += &format!("f {} {} {}\n", v + 1, v + 2, v + 3),
            _ => {
                obj += &format!("f {} {} {} {}\n", v + 1, v + 2, v + 5, v + 6);
                obj += &format!("f {} {} {} {}\n", v + 2, v + 3, v + 4, v + 5);
                obj += &format!("f {} {} {} {}\n", v + 6, v + 5, v + 7, v + 8);
            }
        }
        v += shape.len();
    }
    obj
}

#[test]
fn many_small_charts_keep_their_padding() {
    let dir = support::write_files(
        "lightmap_packing_small_charts",
        &[
            ("pieces.obj", many_small_charts().as_bytes()),
            ("lit.mtl", support::LIT_MTL.as_bytes()),
        ],
    );
    let scene = Scene::load(dir.join("pieces.obj")).unwrap();
    let layouts = [
        AtlasLayout::Shared(128),
        AtlasLayout::Shared(512),
        AtlasLayout::PerObject(9.7),
    ];
    assert_layouts_keep_padding(scene, layouts, 300);
}
