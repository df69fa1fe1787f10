//! A scanline z-buffer renderer: near-plane clipping, perspective-correct interpolation, an
//! item buffer shaded afterwards in one of the classic shading models, and supersampling with
//! a box filter.

use glam::{Vec2, Vec3};
use radiosity_scene::Camera;
use rayon::prelude::*;

/// Linear RGB image of outgoing radiance, W·sr⁻¹·m⁻², row-major from the top-left pixel.
#[derive(Clone, Debug, PartialEq)]
pub struct Image {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `width × height` pixels.
    pub pixels: Vec<Vec3>,
}

impl Image {
    /// The pixel at column `x`, row `y` (row 0 at the top).
    pub fn pixel(&self, x: u32, y: u32) -> Vec3 {
        self.pixels[(y * self.width + x) as usize]
    }
}

/// How surfaces are coloured.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Shading {
    /// One colour per object: its area-weighted mean radiance.
    Constant,
    /// One colour per element: the element's radiance.
    Flat,
    /// Vertex radiance interpolated across triangles (Gouraud 1971). The default.
    #[default]
    Gouraud,
    /// Element edges in white over black surfaces, hidden lines removed by the z-buffer.
    Wireframe,
}

impl Shading {
    /// Every mode, in documentation order.
    pub const ALL: [Shading; 4] = [Self::Constant, Self::Flat, Self::Gouraud, Self::Wireframe];

    /// The name used on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Self::Constant => "constant",
            Self::Flat => "flat",
            Self::Gouraud => "gouraud",
            Self::Wireframe => "wireframe",
        }
    }
}

radiosity_scene::impl_names!(Shading, "shading mode");

/// Triangles to render, with what every shading mode needs.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RenderMesh {
    /// Vertex positions, world space.
    pub positions: Vec<Vec3>,
    /// Unit vertex normals (used by specular highlights).
    pub normals: Vec<Vec3>,
    /// Outgoing radiance at each vertex (Gouraud), W·sr⁻¹·m⁻².
    pub vertex_radiance: Vec<Vec3>,
    /// Triangles, counter-clockwise seen from the front.
    pub triangles: Vec<[u32; 3]>,
    /// Radiance of the element each triangle belongs to (flat shading).
    pub triangle_radiance: Vec<Vec3>,
    /// The element each triangle belongs to: wireframe draws the boundaries between elements.
    pub triangle_element: Vec<u32>,
    /// The object each triangle belongs to.
    pub triangle_object: Vec<u32>,
    /// Whether each triangle is one face of a two-sided polygon, whose other face lies back
    /// to back with it: seen from its back it is not drawn (the other face is). The backs of
    /// other triangles render black, as they reflect nothing.
    pub triangle_two_sided: Vec<bool>,
    /// Area-weighted mean radiance per object (constant shading).
    pub object_radiance: Vec<Vec3>,
}

/// A visible surface point handed to an extra shading term (Phong highlights).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fragment {
    /// The triangle.
    pub triangle: u32,
    /// World-space position.
    pub position: Vec3,
    /// Interpolated unit shading normal, flipped to face the viewer.
    pub normal: Vec3,
    /// Unit direction from the point towards the eye.
    pub to_eye: Vec3,
}

/// How to render.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderOptions {
    /// Shading model.
    pub shading: Shading,
    /// Samples per pixel along each axis (4 gives 4×4, matching a path tracer's box filter).
    pub supersampling: u32,
}

impl Default for RenderOptions {
    fn default() -> Self {
        Self {
            shading: Shading::Gouraud,
            supersampling: 4,
        }
    }
}

/// What the rasteriser records per sample: the nearest triangle and where on it.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Item {
    /// Triangle index, or `u32::MAX` for background.
    triangle: u32,
    /// Perspective-correct barycentric weights of vertices 1 and 2 of the original triangle.
    b: Vec2,
    /// Reciprocal view depth (greater is nearer).
    inv_depth: f32,
}

const EMPTY: Item = Item {
    triangle: u32::MAX,
    b: Vec2::ZERO,
    inv_depth: 0.0,
};

/// A triangle after clipping and projection: screen positions (samples), reciprocal depths,
/// and the original triangle's barycentrics at each corner.
#[derive(Clone, Copy, Debug)]
struct Projected {
    triangle: u32,
    screen: [Vec2; 3],
    inv_depth: [f32; 3],
    bary: [Vec3; 3],
    y_min: f32,
    y_max: f32,
}

/// The camera's frame: right, up and forward unit vectors and the projection scales.
#[derive(Clone, Copy, Debug)]
struct View {
    eye: Vec3,
    right: Vec3,
    up: Vec3,
    forward: Vec3,
    tan_half_y: f32,
    aspect: f32,
}

impl View {
    fn new(camera: &Camera) -> Self {
        let forward = (camera.target - camera.position).normalize();
        let right = forward.cross(camera.up).normalize();
        let up = right.cross(forward);
        Self {
            eye: camera.position,
            right,
            up,
            forward,
            tan_half_y: (camera.fov_y_deg.to_radians() * 0.5).tan(),
            aspect: camera.width as f32 / camera.height as f32,
        }
    }

    fn camera_from_world(&self, p: Vec3) -> Vec3 {
        let d = p - self.eye;
        Vec3::new(d.dot(self.right), d.dot(self.up), d.dot(self.forward))
    }
}

/// Renders `mesh` from `camera` to linear radiance. `extra` adds a term at each visible point
/// (Phong highlights); pass `|_| Vec3::ZERO` for none.
pub fn render(
    mesh: &RenderMesh,
    camera: &Camera,
    options: &RenderOptions,
    extra: &(dyn Fn(&Fragment) -> Vec3 + Sync),
) -> Image {
    let s = options.supersampling.max(1);
    let (w, h) = (camera.width * s, camera.height * s);
    let view = View::new(camera);
    let projected = project(mesh, &view, w, h);
    let items = rasterize(&projected, w, h);
    let samples = shade(mesh, &view, &items, w, h, options.shading, extra);
    // Box filter s×s samples into each pixel.
    let inv = 1.0 / (s * s) as f32;
    let pixels: Vec<Vec3> = (0..camera.width * camera.height)
        .into_par_iter()
        .map(|p| {
            let (px, py) = (p % camera.width, p / camera.width);
            let mut sum = Vec3::ZERO;
            for sy in 0..s {
                let row = ((py * s + sy) * w) as usize;
                for sx in 0..s {
                    sum += samples[row + (px * s + sx) as usize];
                }
            }
            sum * inv
        })
        .collect();
    Image {
        width: camera.width,
        height: camera.height,
        pixels,
    }
}

/// Clips every triangle to the near plane and projects it to sample coordinates.
fn project(mesh: &RenderMesh, view: &View, w: u32, h: u32) -> Vec<Projected> {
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
fn rasterize(projected: &[Projected], w: u32, h: u32) -> Vec<Item> {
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

/// Colours every sample from its item.
fn shade(
    mesh: &RenderMesh,
    view: &View,
    items: &[Item],
    w: u32,
    h: u32,
    shading: Shading,
    extra: &(dyn Fn(&Fragment) -> Vec3 + Sync),
) -> Vec<Vec3> {
    (0..w * h)
        .into_par_iter()
        .map(|i| {
            let item = items[i as usize];
            if item.triangle == u32::MAX {
                return Vec3::ZERO;
            }
            let t = item.triangle as usize;
            let [i0, i1, i2] = mesh.triangles[t].map(|v| v as usize);
            let weights = Vec3::new(1.0 - item.b.x - item.b.y, item.b.x, item.b.y);
            let (p0, p1, p2) = (mesh.positions[i0], mesh.positions[i1], mesh.positions[i2]);
            let position = p0 * weights.x + p1 * weights.y + p2 * weights.z;
            let geometric = (p1 - p0).cross(p2 - p0);
            let to_eye = (view.eye - position).normalize_or_zero();
            let front = geometric.dot(to_eye) >= 0.0;
            if shading == Shading::Wireframe {
                let (x, y) = (i % w, i / w);
                let element = mesh.triangle_element[t];
                let differs = |j: u32| {
                    let other = items[j as usize].triangle;
                    other == u32::MAX || mesh.triangle_element[other as usize] != element
                };
                let on_edge = (x + 1 < w && differs(i + 1)) || (y + 1 < h && differs(i + w));
                return if on_edge { Vec3::ONE } else { Vec3::ZERO };
            }
            if !front {
                // The back of a surface reflects and emits nothing.
                return Vec3::ZERO;
            }
            let base = match shading {
                Shading::Constant => mesh.object_radiance[mesh.triangle_object[t] as usize],
                Shading::Flat => mesh.triangle_radiance[t],
                _ => {
                    mesh.vertex_radiance[i0] * weights.x
                        + mesh.vertex_radiance[i1] * weights.y
                        + mesh.vertex_radiance[i2] * weights.z
                }
            };
            let n = (mesh.normals[i0] * weights.x
                + mesh.normals[i1] * weights.y
                + mesh.normals[i2] * weights.z)
                .normalize_or(geometric.normalize_or_zero());
            let normal = if n.dot(to_eye) < 0.0 { -n } else { n };
            base + extra(&Fragment {
                triangle: item.triangle,
                position,
                normal,
                to_eye,
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A square wall of side 2 at z = 0 facing +z, split into two triangles, seen from z = 1
    /// with a 90° field of view: it covers exactly the image.
    fn wall(radiance: [Vec3; 4]) -> RenderMesh {
        RenderMesh {
            positions: vec![
                Vec3::new(-1.0, -1.0, 0.0),
                Vec3::new(1.0, -1.0, 0.0),
                Vec3::new(1.0, 1.0, 0.0),
                Vec3::new(-1.0, 1.0, 0.0),
            ],
            normals: vec![Vec3::Z; 4],
            vertex_radiance: radiance.to_vec(),
            triangles: vec![[0, 1, 2], [0, 2, 3]],
            triangle_radiance: vec![Vec3::ONE; 2],
            triangle_element: vec![0, 1],
            triangle_object: vec![0, 0],
            triangle_two_sided: vec![false, false],
            object_radiance: vec![Vec3::splat(0.5)],
        }
    }

    fn camera(width: u32, height: u32) -> Camera {
        Camera {
            position: Vec3::new(0.0, 0.0, 1.0),
            target: Vec3::ZERO,
            up: Vec3::Y,
            fov_y_deg: 90.0,
            width,
            height,
        }
    }

    #[test]
    fn a_wall_filling_the_view_covers_every_sample() {
        let mesh = wall([Vec3::ONE; 4]);
        let img = render(&mesh, &camera(17, 17), &RenderOptions::default(), &|_| {
            Vec3::ZERO
        });
        // No gap along the shared diagonal or at the image border.
        for p in &img.pixels {
            assert!((*p - Vec3::ONE).abs().max_element() < 1e-6, "{p}");
        }
    }

    #[test]
    fn gouraud_is_perspective_correct_and_exact_for_linear_fields() {
        // Radiance varying linearly in x across a wall seen at an angle: perspective-correct
        // interpolation reproduces the linear field exactly at every sample's surface point.
        let f = |p: Vec3| Vec3::new(p.x + 2.0, 1.0, 3.0 - p.y);
        let mut mesh = wall([Vec3::ZERO; 4]);
        mesh.vertex_radiance = mesh.positions.iter().map(|&p| f(p)).collect();
        let cam = Camera {
            position: Vec3::new(1.5, 0.3, 1.2),
            target: Vec3::new(-0.2, 0.0, 0.0),
            up: Vec3::Y,
            fov_y_deg: 50.0,
            width: 40,
            height: 30,
        };
        let view = View::new(&cam);
        let opts = RenderOptions {
            shading: Shading::Gouraud,
            supersampling: 1,
        };
        let projected = project(&mesh, &view, 40, 30);
        let items = rasterize(&projected, 40, 30);
        let samples = shade(&mesh, &view, &items, 40, 30, opts.shading, &|_| Vec3::ZERO);
        let mut checked = 0;
        for (i, item) in items.iter().enumerate() {
            if item.triangle == u32::MAX {
                continue;
            }
            // Cast the sample's ray onto the plane z = 0 to find the true surface point.
            let (x, y) = ((i % 40) as f32 + 0.5, (i / 40) as f32 + 0.5);
            let ndc = Vec2::new(x / 40.0 * 2.0 - 1.0, 1.0 - y / 30.0 * 2.0);
            let dir = view.forward
                + view.right * ndc.x * view.tan_half_y * view.aspect
                + view.up * ndc.y * view.tan_half_y;
            let t = -view.eye.z / dir.z;
            let hit = view.eye + dir * t;
            assert!(
                (samples[i] - f(hit)).abs().max_element() < 1e-4,
                "sample {i}"
            );
            checked += 1;
        }
        assert!(checked > 300);
    }

    #[test]
    fn nearer_surfaces_hide_farther_ones_and_backs_are_black() {
        let mut mesh = wall([Vec3::splat(2.0); 4]);
        // A smaller, nearer square in front, radiance 5: at half the distance it covers the
        // middle half of the view.
        let base = mesh.positions.len() as u32;
        for p in [[-0.25, -0.25], [0.25, -0.25], [0.25, 0.25], [-0.25, 0.25]] {
            mesh.positions.push(Vec3::new(p[0], p[1], 0.5));
            mesh.normals.push(Vec3::Z);
            mesh.vertex_radiance.push(Vec3::splat(5.0));
        }
        mesh.triangles
            .extend([[base, base + 1, base + 2], [base, base + 2, base + 3]]);
        mesh.triangle_radiance.extend([Vec3::ONE; 2]);
        mesh.triangle_element.extend([2, 3]);
        mesh.triangle_object.extend([0, 0]);
        mesh.triangle_two_sided.extend([false, false]);
        let img = render(&mesh, &camera(16, 16), &RenderOptions::default(), &|_| {
            Vec3::ZERO
        });
        assert_eq!(img.pixel(8, 8), Vec3::splat(5.0));
        assert_eq!(img.pixel(0, 0), Vec3::splat(2.0));
        // From behind, the one-sided wall is black.
        let behind = Camera {
            position: Vec3::new(0.0, 0.0, -1.0),
            ..camera(16, 16)
        };
        let img = render(&mesh, &behind, &RenderOptions::default(), &|_| Vec3::ZERO);
        assert_eq!(img.pixel(8, 8), Vec3::ZERO);
    }

    #[test]
    fn each_face_of_a_two_sided_wall_shows_its_own_radiance() {
        // The wall (radiance 2, facing +z) and its back face (radiance 7, the same corners
        // wound the other way), coincident: from each side, that side's face.
        let mut mesh = wall([Vec3::splat(2.0); 4]);
        let base = mesh.positions.len() as u32;
        for k in 0..4 {
            mesh.positions.push(mesh.positions[k]);
            mesh.normals.push(Vec3::NEG_Z);
            mesh.vertex_radiance.push(Vec3::splat(7.0));
        }
        mesh.triangles
            .extend([[base, base + 2, base + 1], [base, base + 3, base + 2]]);
        mesh.triangle_radiance.extend([Vec3::ONE; 2]);
        mesh.triangle_element.extend([2, 3]);
        mesh.triangle_object.extend([0, 0]);
        mesh.triangle_two_sided = vec![true; 4];
        let behind = Camera {
            position: Vec3::new(0.0, 0.0, -1.0),
            ..camera(16, 16)
        };
        for (cam, expected) in [(camera(16, 16), 2.0), (behind, 7.0)] {
            let img = render(&mesh, &cam, &RenderOptions::default(), &|_| Vec3::ZERO);
            for p in &img.pixels {
                assert_eq!(*p, Vec3::splat(expected));
            }
        }
    }

    #[test]
    fn the_near_plane_clips_instead_of_dropping_triangles() {
        // The eye sits just above a huge floor: the triangles pass behind the camera, yet the
        // floor must fill the lower half of the view.
        let mesh = RenderMesh {
            positions: vec![
                Vec3::new(-100.0, 0.0, 100.0),
                Vec3::new(100.0, 0.0, 100.0),
                Vec3::new(100.0, 0.0, -100.0),
                Vec3::new(-100.0, 0.0, -100.0),
            ],
            normals: vec![Vec3::Y; 4],
            vertex_radiance: vec![Vec3::ONE; 4],
            triangles: vec![[0, 1, 2], [0, 2, 3]],
            triangle_radiance: vec![Vec3::ONE; 2],
            triangle_element: vec![0, 0],
            triangle_object: vec![0, 0],
            triangle_two_sided: vec![false, false],
            object_radiance: vec![Vec3::ONE],
        };
        let cam = Camera {
            position: Vec3::new(0.0, 0.1, 0.0),
            target: Vec3::new(0.0, 0.1, -1.0),
            up: Vec3::Y,
            fov_y_deg: 60.0,
            width: 20,
            height: 20,
        };
        let img = render(&mesh, &cam, &RenderOptions::default(), &|_| Vec3::ZERO);
        for x in 0..20 {
            assert_eq!(img.pixel(x, 19), Vec3::ONE, "bottom row is floor");
            assert_eq!(img.pixel(x, 0), Vec3::ZERO, "top row is sky");
        }
    }

    #[test]
    fn every_shading_mode_renders_what_it_promises() {
        let mesh = wall([Vec3::splat(0.25); 4]);
        let cam = camera(16, 16);
        let render_with = |shading| {
            let opts = RenderOptions {
                shading,
                supersampling: 2,
            };
            render(&mesh, &cam, &opts, &|_| Vec3::ZERO)
        };
        assert_eq!(render_with(Shading::Constant).pixel(3, 3), Vec3::splat(0.5));
        assert_eq!(render_with(Shading::Flat).pixel(3, 3), Vec3::ONE);
        assert_eq!(render_with(Shading::Gouraud).pixel(3, 3), Vec3::splat(0.25));
        let wire = render_with(Shading::Wireframe);
        // The diagonal between the two elements (x + y = 16 in pixels) is drawn on every row;
        // pixels away from it are not.
        for y in 1..15 {
            let lit = (14 - y..=17 - y).any(|x| wire.pixel(x, y).max_element() > 0.0);
            assert!(lit, "row {y}");
        }
        assert_eq!(wire.pixel(3, 3), Vec3::ZERO);
        assert_eq!(wire.pixel(12, 12), Vec3::ZERO);
    }

    #[test]
    fn results_do_not_depend_on_the_thread_count() {
        let mesh = wall([Vec3::X, Vec3::Y, Vec3::Z, Vec3::ONE]);
        let cam = camera(64, 48);
        let run = |threads| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| render(&mesh, &cam, &RenderOptions::default(), &|_| Vec3::ZERO))
        };
        assert_eq!(run(1), run(2));
    }
}
