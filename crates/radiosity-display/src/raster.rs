//! Scan conversion: near-plane clipping, projection to sample coordinates, and an item
//! buffer filled with a z-buffer, in bands of rows that do not depend on the thread count.

use glam::{Vec2, Vec3};
use rayon::prelude::*;

use crate::render::{RenderMesh, View};

/// What the rasteriser records per sample: the nearest triangle and where on it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Item {
    /// Triangle index, or `u32::MAX` for background.
    pub(crate) triangle: u32,
    /// Perspective-correct barycentric weights of vertices 1 and 2 of the original triangle.
    pub(crate) b: Vec2,
    /// Reciprocal view depth (greater is nearer).
    pub(crate) inv_depth: f32,
}

const EMPTY: Item = Item {
    triangle: u32::MAX,
    b: Vec2::ZERO,
    inv_depth: 0.0,
};

/// A triangle after clipping and projection: screen positions (samples), reciprocal depths,
/// and the original triangle's barycentrics at each corner.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Projected {
    triangle: u32,
    screen: [Vec2; 3],
    inv_depth: [f32; 3],
    bary: [Vec3; 3],
    y_min: f32,
    y_max: f32,
}

/// Clips every triangle to the near plane and projects it to sample coordinates.
pub(crate) fn project(mesh: &RenderMesh, view: &View, w: u32, h: u32) -> Vec<Projected> {
    // The near plane sits a tiny fraction of the scene's extent in front of the eye, so
    // nothing a camera can sensibly see is cut away.
    let extent = mesh
        .positions
        .iter()
        .map(|p| (*p - view.eye).abs().max_element())
        .fold(0.0f32, f32::max);
    let near = (extent * 1e-6).max(f32::MIN_POSITIVE);
    let to_screen = |c: Vec3| {
        let x = c.x / c.z / (view.tan_half_y * view.aspect);
        let y = c.y / c.z / view.tan_half_y;
        Vec2::new((x * 0.5 + 0.5) * w as f32, (0.5 - y * 0.5) * h as f32)
    };
    let mut out = Vec::with_capacity(mesh.triangles.len());
    let corner_bary = [Vec3::X, Vec3::Y, Vec3::Z];
    for (t, tri) in mesh.triangles.iter().enumerate() {
        let world = tri.map(|i| mesh.positions[i as usize]);
        let facing = (world[1] - world[0])
            .cross(world[2] - world[0])
            .dot(view.eye - world[0]);
        if facing < 0.0 && mesh.triangle_two_sided[t] {
            continue;
        }
        let cam = world.map(|p| view.camera_from_world(p));
        // Sutherland–Hodgman against z ≥ near, carrying barycentrics of the original.
        let mut poly: [(Vec3, Vec3); 4] = [(Vec3::ZERO, Vec3::ZERO); 4];
        let mut n = 0;
        for k in 0..3 {
            let (a, ba) = (cam[k], corner_bary[k]);
            let (b, bb) = (cam[(k + 1) % 3], corner_bary[(k + 1) % 3]);
            let (ina, inb) = (a.z >= near, b.z >= near);
            if ina {
                poly[n] = (a, ba);
                n += 1;
            }
            if ina != inb {
                let t = (near - a.z) / (b.z - a.z);
                poly[n] = (a.lerp(b, t), ba.lerp(bb, t));
                n += 1;
            }
        }
        for k in 1..n.saturating_sub(1) {
            let corners = [poly[0], poly[k], poly[k + 1]];
            let screen = corners.map(|(c, _)| to_screen(c));
            let inv_depth = corners.map(|(c, _)| 1.0 / c.z);
            if screen.iter().any(|s| !s.is_finite()) {
                continue;
            }
            let y_min = screen.iter().map(|s| s.y).fold(f32::INFINITY, f32::min);
            let y_max = screen.iter().map(|s| s.y).fold(f32::NEG_INFINITY, f32::max);
            if y_max < 0.0 || y_min > h as f32 {
                continue;
            }
            out.push(Projected {
                triangle: t as u32,
                screen,
                inv_depth,
                bary: corners.map(|(_, b)| b),
                y_min,
                y_max,
            });
        }
    }
    out
}

/// Scan-converts the projected triangles into an item buffer with a z-buffer. Bands of rows
/// are independent, and within a band triangles are drawn in order with a strict depth test,
/// so the result does not depend on the number of threads.
pub(crate) fn rasterize(projected: &[Projected], w: u32, h: u32) -> Vec<Item> {
    let mut items = vec![EMPTY; (w * h) as usize];
    const BAND: u32 = 16;
    items
        .par_chunks_mut((w * BAND) as usize)
        .enumerate()
        .for_each(|(band, rows)| {
            let y0 = band as u32 * BAND;
            let y1 = (y0 + BAND).min(h);
            for p in projected {
                if p.y_max < y0 as f32 || p.y_min > y1 as f32 {
                    continue;
                }
                scan_triangle(p, rows, w, y0, y1);
            }
        });
    items
}

fn edge(a: Vec2, b: Vec2, p: Vec2) -> f32 {
    (b.x - a.x) * (p.y - a.y) - (b.y - a.y) * (p.x - a.x)
}

/// Fills the samples of rows `y0..y1` that the triangle covers, one scanline at a time: the
/// span on each row comes from the edges, and samples within it are tested by edge functions.
///
/// A sample exactly on an edge that two triangles share must not be lost to rounding: the
/// two triangles' edge functions and span ends are computed from different corners and need
/// not agree to the last bit, so a strict top-left rule left holes where mesh vertices fell on
/// sample centres (the furnace image showed one). Instead both triangles accept samples
/// within a relative 1e-6 of their edges, and the depth test picks one of the two (the first
/// drawn on a tie), which leaves no hole.
fn scan_triangle(p: &Projected, rows: &mut [Item], w: u32, y0: u32, y1: u32) {
    let [a, mut b, mut c] = p.screen;
    let mut order = [0usize, 1, 2];
    let area = edge(a, b, c);
    if area == 0.0 || !area.is_finite() {
        return;
    }
    // Work with a consistently oriented triangle (screen y points down).
    if area < 0.0 {
        std::mem::swap(&mut b, &mut c);
        order.swap(1, 2);
    }
    let area = area.abs();
    let inv_area = 1.0 / area;
    let edges = [(b, c), (c, a), (a, b)];
    let tolerance = -1e-6 * area;
    let row_lo = (p.y_min.floor().max(y0 as f32)) as u32;
    let row_hi = ((p.y_max.ceil()) as u32).min(y1);
    let inv_depth = order.map(|k| p.inv_depth[k]);
    let bary = order.map(|k| p.bary[k]);
    for y in row_lo..row_hi {
        let sy = y as f32 + 0.5;
        // The span: where the horizontal line crosses the triangle's edges.
        let mut x_lo = f32::INFINITY;
        let mut x_hi = f32::NEG_INFINITY;
        for (f, t) in edges {
            if (f.y <= sy && t.y >= sy) || (t.y <= sy && f.y >= sy) {
                if f.y == t.y {
                    x_lo = x_lo.min(f.x.min(t.x));
                    x_hi = x_hi.max(f.x.max(t.x));
                } else {
                    let x = f.x + (sy - f.y) / (t.y - f.y) * (t.x - f.x);
                    x_lo = x_lo.min(x);
                    x_hi = x_hi.max(x);
                }
            }
        }
        if x_lo > x_hi {
            continue;
        }
        // Widened by a little: the edge functions below decide.
        let first = (x_lo - 0.5 - 1e-3).ceil().max(0.0) as u32;
        let last = ((x_hi - 0.5 + 1e-3).floor()).min(w as f32 - 1.0);
        if last < 0.0 {
            continue;
        }
        let row = &mut rows[((y - y0) * w) as usize..((y - y0 + 1) * w) as usize];
        for x in first..=last as u32 {
            let s = Vec2::new(x as f32 + 0.5, sy);
            let l = [edge(b, c, s), edge(c, a, s), edge(a, b, s)];
            if l[0] < tolerance || l[1] < tolerance || l[2] < tolerance {
                continue;
            }
            let l = Vec3::new(l[0], l[1], l[2]) * inv_area;
            let z = l.x * inv_depth[0] + l.y * inv_depth[1] + l.z * inv_depth[2];
            let item = &mut row[x as usize];
            if z <= item.inv_depth {
                continue;
            }
            // Perspective-correct weights of the clipped corners, then of the original triangle.
            let pw = Vec3::new(l.x * inv_depth[0], l.y * inv_depth[1], l.z * inv_depth[2]) / z;
            let ob = bary[0] * pw.x + bary[1] * pw.y + bary[2] * pw.z;
            *item = Item {
                triangle: p.triangle,
                b: Vec2::new(ob.y, ob.z),
                inv_depth: z,
            };
        }
    }
}
