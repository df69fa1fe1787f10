//! One face of the hemicube: its delta form factors, and the scan conversion of the scene's
//! triangles into its z-buffer and item buffer.

use glam::{Vec2, Vec3};

use crate::NO_ELEMENT;
use crate::chunks::Chunks;
use crate::geometry::clip_convex;

/// Delta form factors of the top face, `res × res` cells over [-1, 1]² at height 1 (row-major):
/// ΔA / (π (x² + y² + 1)²) at each cell centre.
pub fn top_delta_form_factors(res: u32) -> Vec<f32> {
    let h = 2.0 / res as f64;
    let mut out = Vec::with_capacity((res * res) as usize);
    for py in 0..res {
        let y = -1.0 + (py as f64 + 0.5) * h;
        for px in 0..res {
            let x = -1.0 + (px as f64 + 0.5) * h;
            let q = x * x + y * y + 1.0;
            out.push((h * h / (std::f64::consts::PI * q * q)) as f32);
        }
    }
    out
}

/// Delta form factors of one side face, `res` cells wide (y over [-1, 1]) and `res / 2` tall
/// (z over [0, 1]), row-major from the base: z·ΔA / (π (y² + z² + 1)²) at each cell centre.
pub fn side_delta_form_factors(res: u32) -> Vec<f32> {
    let h = 2.0 / res as f64;
    let mut out = Vec::with_capacity((res * res / 2) as usize);
    for pz in 0..res / 2 {
        let z = (pz as f64 + 0.5) * h;
        for py in 0..res {
            let y = -1.0 + (py as f64 + 0.5) * h;
            let q = y * y + z * z + 1.0;
            out.push((z * h * h / (std::f64::consts::PI * q * q)) as f32);
        }
    }
    out
}

/// Which face of the hemicube, and how local (x, y, z) maps to its (across, up, depth).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum FaceKind {
    Top,
    PosX,
    NegX,
    PosY,
    NegY,
}

impl FaceKind {
    #[inline(always)]
    pub(super) fn face_from_local(self, v: Vec3) -> Vec3 {
        match self {
            FaceKind::Top => v,
            FaceKind::PosX => Vec3::new(v.y, v.z, v.x),
            FaceKind::NegX => Vec3::new(-v.y, v.z, -v.x),
            FaceKind::PosY => Vec3::new(-v.x, v.z, v.y),
            FaceKind::NegY => Vec3::new(v.x, v.z, -v.y),
        }
    }

    /// The inverse of [`FaceKind::face_from_local`].
    #[inline(always)]
    pub(super) fn local_from_face(self, f: Vec3) -> Vec3 {
        match self {
            FaceKind::Top => f,
            FaceKind::PosX => Vec3::new(f.z, f.x, f.y),
            FaceKind::NegX => Vec3::new(-f.z, -f.x, f.y),
            FaceKind::PosY => Vec3::new(-f.x, f.z, f.y),
            FaceKind::NegY => Vec3::new(f.x, -f.z, f.y),
        }
    }

    /// `top` for the top face, `side` for the others (their delta form factors, say).
    #[inline]
    pub(super) fn pick<'a, T: ?Sized>(self, top: &'a T, side: &'a T) -> &'a T {
        if self == FaceKind::Top { top } else { side }
    }

    /// The face that the direction `v` (hemicube coordinates, z ≥ 0) passes through.
    #[inline]
    pub(super) fn of_direction(v: Vec3) -> Self {
        let (ax, ay) = (v.x.abs(), v.y.abs());
        if v.z >= ax && v.z >= ay {
            FaceKind::Top
        } else if ax >= ay {
            if v.x > 0.0 {
                FaceKind::PosX
            } else {
                FaceKind::NegX
            }
        } else if v.y > 0.0 {
            FaceKind::PosY
        } else {
            FaceKind::NegY
        }
    }
}

/// One face's z-buffer (1/depth, larger is nearer) and item buffer (element ids).
#[derive(Debug)]
pub(super) struct Face {
    pub(super) kind: FaceKind,
    pub(super) width: u32,
    pub(super) height: u32,
    pub(super) inv_depth: Vec<f32>,
    pub(super) items: Vec<u32>,
    /// (element, Σ ΔF over the pixels its triangle covers before the depth test) per rendered
    /// receiving triangle: the denominator of the visible fraction.
    pub(super) covered: Vec<(u32, f32)>,
}

/// What one pass draws: the vertices in hemicube coordinates, the triangles as indices into
/// them with their tags this pass and their quads (see [`crate::geometry::mark_fan_quads`]),
/// and the triangles' runs (see [`Chunks`]) with their boxes' corners in hemicube coordinates.
#[derive(Clone, Copy)]
pub(super) struct Drawn<'a> {
    pub(super) local: &'a [Vec3],
    pub(super) indices: &'a [[u32; 3]],
    pub(super) tags: &'a [u32],
    pub(super) quads: &'a [bool],
    pub(super) chunks: &'a Chunks,
    pub(super) corners: &'a [[Vec3; 8]],
}

/// The most vertices a quad has after clipping at the near plane and the horizon.
pub(super) const MAX_CLIPPED: usize = 6;

/// The tag of a triangle the hemicube does not draw: one wholly behind the shooter's plane, or
/// the back of a face that has another face back to back with it (element ids are checked to
/// be below it).
pub(super) const HIDDEN: u32 = NO_ELEMENT - 1;

impl Face {
    pub(super) fn new(kind: FaceKind, res: u32) -> Self {
        let height = if kind == FaceKind::Top { res } else { res / 2 };
        let n = (res * height) as usize;
        Self {
            kind,
            width: res,
            height,
            inv_depth: vec![0.0; n],
            items: vec![NO_ELEMENT; n],
            covered: Vec::new(),
        }
    }

    /// Scan-converts every triangle of `drawn` into this face, skipping runs whose box lies
    /// outside its frustum; a triangle flagged in `quads` is drawn with the next as one quad
    /// (see [`crate::geometry::mark_fan_quads`]) when both have the same tag this shot.
    pub(super) fn render(&mut self, drawn: Drawn<'_>, near: f32, df: &[f32]) {
        let Drawn {
            local,
            indices,
            tags,
            quads,
            chunks,
            corners,
        } = drawn;
        self.inv_depth.fill(0.0);
        self.items.fill(NO_ELEMENT);
        self.covered.clear();
        let side = self.kind != FaceKind::Top;
        let half_w = 0.5 * self.width as f32;
        // Side faces map z/depth in [0, 1] onto their height; the top maps [-1, 1].
        let (y_scale, y_offset) = if side {
            (self.height as f32, 0.0)
        } else {
            (half_w, 1.0)
        };
        // Outside one of the frustum's planes entirely (each a half-space through the eye).
        let outside = |v: &[Vec3]| {
            let out = |f: fn(Vec3, f32) -> bool| v.iter().all(|&p| f(p, near));
            out(|p, near| p.z < near)
                || out(|p, _| p.x > p.z)
                || out(|p, _| p.x < -p.z)
                || out(|p, _| p.y > p.z)
                || (side && out(|p, _| p.y < 0.0))
                || (!side && out(|p, _| p.y < -p.z))
        };
        let mut k = 0;
        let mut run = 0;
        let vertex = |i: u32| local[i as usize];
        while k < indices.len() {
            // A run whose box lies outside is skipped whole (runs start where no quad pairs
            // across, so the loop lands on each run's first triangle).
            if run < corners.len() && k == chunks.start(run) {
                let box_corners = corners[run].map(|p| self.kind.face_from_local(p));
                run += 1;
                if outside(&box_corners) {
                    k = chunks.start(run);
                    continue;
                }
            }
            let (first, tag) = (k, tags[k]);
            let count = if quads.get(k) == Some(&true) && tags.get(k + 1) == Some(&tag) {
                4
            } else {
                3
            };
            k += count - 2;
            if tag == HIDDEN {
                continue;
            }
            let tri = indices[first];
            let mut v = [Vec3::ZERO; 4];
            for (corner, &i) in v.iter_mut().zip(&tri) {
                *corner = self.kind.face_from_local(vertex(i));
            }
            if count == 4 {
                v[3] = self.kind.face_from_local(vertex(indices[first + 1][2]));
            }
            let v = &v[..count];
            if outside(v) {
                continue;
            }
            // Clip at the near plane (keeping what is just in front of the eye: the nearest
            // neighbours matter most) and, on side faces, at the horizon.
            let mut a = [Vec3::ZERO; MAX_CLIPPED];
            let mut b = [Vec3::ZERO; MAX_CLIPPED];
            let mut n = if v.iter().all(|p| p.z >= near) {
                a[..count].copy_from_slice(v);
                count
            } else {
                clip(v, &mut a, |p| p.z - near)
            };
            if side && n > 0 && a[..n].iter().any(|p| p.y < 0.0) {
                n = clip(&a[..n], &mut b, |p| p.y);
                a[..n].copy_from_slice(&b[..n]);
            }
            if n < 3 {
                continue;
            }
            let mut screen = [(Vec2::ZERO, 0.0f32); MAX_CLIPPED];
            for k in 0..n {
                let inv_w = 1.0 / a[k].z;
                let x = (a[k].x * inv_w + 1.0) * half_w;
                let y = (a[k].y * inv_w + y_offset) * y_scale;
                screen[k] = (Vec2::new(x, y), inv_w);
            }
            let n = drop_near_duplicates(&mut screen[..n]);
            if n < 3 {
                continue;
            }
            let covered = match n {
                3 => self.raster_convex::<3>(&screen, tag, df),
                4 => self.raster_convex::<4>(&screen, tag, df),
                5 => self.raster_convex::<5>(&screen, tag, df),
                _ => self.raster_convex::<6>(&screen, tag, df),
            };
            if tag != NO_ELEMENT && covered > 0.0 {
                self.covered.push((tag, covered));
            }
        }
    }

    /// Edge-function rasterisation of the convex screen polygon `pts[..N]` (vertices in order,
    /// either way round): a pixel whose centre is inside (or on an edge) takes the tag if it is
    /// nearer than what the pixel holds. Returns the sum of the delta form factors `df` of the
    /// pixels inside, occluded or not.
    ///
    /// Not inlined: inlined into [`Face::render`], the pixel loop runs slower
    /// (`docs/performance.md#design-notes-radiosity-formfactor`).
    #[inline(never)]
    fn raster_convex<const N: usize>(
        &mut self,
        pts: &[(Vec2, f32); MAX_CLIPPED],
        tag: u32,
        df: &[f32],
    ) -> f32 {
        let mut p = [(Vec2::ZERO, 0.0f32); N];
        p.copy_from_slice(&pts[..N]);
        // Twice the signed area (shoelace); counter-clockwise from here on.
        let mut area = 0.0;
        for k in 0..N {
            area += p[k].0.perp_dot(p[(k + 1) % N].0);
        }
        if area < 0.0 {
            p.reverse();
            area = -area;
        }
        if area.is_nan() || area <= 1e-12 {
            return 0.0;
        }
        let (mut lo, mut hi) = (p[0].0, p[0].0);
        for q in &p[1..] {
            lo = lo.min(q.0);
            hi = hi.max(q.0);
        }
        let x0 = ceil_non_negative((lo.x - 0.5).max(0.0));
        let y0 = ceil_non_negative((lo.y - 0.5).max(0.0));
        let x1 = floor_small((hi.x - 0.5).min(self.width as f32 - 1.0));
        let y1 = floor_small((hi.y - 0.5).min(self.height as f32 - 1.0));
        if x0 > x1 || y0 > y1 {
            return 0.0;
        }
        let (x0, y0, x1, y1) = (x0 as u32, y0 as u32, x1 as u32, y1 as u32);
        // Edge k runs from vertex k to vertex k + 1; e_k(q) = (to - from) ⟂· (q - from) ≥ 0
        // inside.
        let start = Vec2::new(x0 as f32 + 0.5, y0 as f32 + 0.5);
        let mut e_row = [0.0f32; N];
        let mut dx = [0.0f32; N];
        let mut dy = [0.0f32; N];
        for k in 0..N {
            let (from, to) = (p[k].0, p[(k + 1) % N].0);
            let d = to - from;
            e_row[k] = d.perp_dot(start - from);
            dx[k] = -d.y;
            dy[k] = d.x;
        }
        // 1/w is affine in screen space over a planar polygon: its plane through vertex 0 and
        // the two others that span the widest triangle with it.
        let mut apex = 1;
        let mut widest = 0.0f32;
        for k in 1..N - 1 {
            let w = (p[k].0 - p[0].0).perp_dot(p[k + 1].0 - p[0].0);
            if w > widest {
                widest = w;
                apex = k;
            }
        }
        let (d1, dz1) = (p[apex].0 - p[0].0, p[apex].1 - p[0].1);
        let (d2, dz2) = (p[apex + 1].0 - p[0].0, p[apex + 1].1 - p[0].1);
        let inv_det = 1.0 / widest;
        let dzdx = (dz1 * d2.y - dz2 * d1.y) * inv_det;
        let dzdy = (dz2 * d1.x - dz1 * d2.x) * inv_det;
        let mut z_row = p[0].1 + dzdx * (start.x - p[0].0.x) + dzdy * (start.y - p[0].0.y);
        let width = self.width as usize;
        let mut covered = 0.0f32;
        for y in y0..=y1 {
            let mut e = e_row;
            let mut zz = z_row;
            let row = y as usize * width;
            let span = row + x0 as usize..row + x1 as usize + 1;
            let pixels = self.inv_depth[span.clone()]
                .iter_mut()
                .zip(&mut self.items[span.clone()])
                .zip(&df[span]);
            // Selects rather than nested branches: whether a pixel of a polygon a few pixels
            // across is inside is unpredictable, so branches mispredict.
            for ((depth, item), &d) in pixels {
                let inside = e.iter().all(|&v| v >= 0.0);
                covered += if inside { d } else { 0.0 };
                let take = inside & (zz > *depth);
                *depth = if take { zz } else { *depth };
                *item = if take { tag } else { *item };
                for k in 0..N {
                    e[k] += dx[k];
                }
                zz += dzdx;
            }
            for k in 0..N {
                e_row[k] += dy[k];
            }
            z_row += dzdy;
        }
        covered
    }
}

/// The five faces of a hemicube `res` pixels across the top.
pub(super) fn new_faces(res: u32) -> Vec<Face> {
    [
        FaceKind::Top,
        FaceKind::PosX,
        FaceKind::NegX,
        FaceKind::PosY,
        FaceKind::NegY,
    ]
    .into_iter()
    .map(|k| Face::new(k, res))
    .collect()
}

/// ⌈v⌉ for 0 ≤ v < 2³¹ (or +∞, read as 2³¹), without a libm call (x86-64's baseline has no
/// rounding instruction): the pixel bounds of every triangle need four of these.
#[inline(always)]
fn ceil_non_negative(v: f32) -> f32 {
    let t = v as i32 as f32;
    if t < v { t + 1.0 } else { t }
}

/// ⌊v⌋ for |v| < 2³¹ (saturating beyond, and −∞ for −∞), without a libm call.
#[inline(always)]
fn floor_small(v: f32) -> f32 {
    if v == f32::NEG_INFINITY {
        return v;
    }
    let t = v as i32 as f32;
    if t > v { t - 1.0 } else { t }
}

/// Screen vertices closer to the previous one kept than this many pixels are dropped before
/// rasterising: far above f32 rounding at a face's size (about 1e-5 px), far below what moves
/// a pixel centre in or out.
const DUPLICATE_PX: f32 = 1e-3;

/// Drops the vertices of the screen polygon `pts` that lie within [`DUPLICATE_PX`] of the
/// previous one kept (and, last, of the first), moving the rest to the front; returns how many
/// are left. Clipping at the near plane and then at the horizon can leave a vertex on the
/// horizon and its crossing a rounding apart; the edge between them then points any way,
/// backwards as often as not, and an edge function that runs backwards rejects every pixel
/// (a patch of a wall touching the shooter's plane vanished from its hemicube).
fn drop_near_duplicates(pts: &mut [(Vec2, f32)]) -> usize {
    let mut n = 0;
    for k in 0..pts.len() {
        if n == 0 || pts[k].0.distance_squared(pts[n - 1].0) > DUPLICATE_PX * DUPLICATE_PX {
            pts[n] = pts[k];
            n += 1;
        }
    }
    while n > 1 && pts[n - 1].0.distance_squared(pts[0].0) <= DUPLICATE_PX * DUPLICATE_PX {
        n -= 1;
    }
    n
}

/// The part of the convex `poly` where `dist(p) ≥ 0` ([`clip_convex`]); returns its vertex count.
#[inline]
fn clip(poly: &[Vec3], out: &mut [Vec3; MAX_CLIPPED], dist: impl Fn(Vec3) -> f32) -> usize {
    clip_convex(poly, out, dist, |d| d >= 0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn delta_form_factors_sum_to_one() {
        // Cohen & Greenberg 1985: the delta form factors of the whole hemicube sum to 1 (the
        // unit hemisphere's projected solid angle over π); midpoint cells err by O(1/res²).
        for res in [64, 256] {
            let top: f64 = top_delta_form_factors(res).iter().map(|&d| d as f64).sum();
            let side: f64 = side_delta_form_factors(res).iter().map(|&d| d as f64).sum();
            let total = top + 4.0 * side;
            let tol = if res == 256 { 1e-4 } else { 2e-3 };
            assert!((total - 1.0).abs() < tol, "res {res}: {total}");
        }
        // The top face alone is 4 × the corner form factor of a unit square at distance 1.
        let top: f64 = top_delta_form_factors(256).iter().map(|&d| d as f64).sum();
        assert!((top - 4.0 * 0.138532).abs() < 1e-4, "{top}");
    }

    #[test]
    fn pixel_bounds_round_like_libm() {
        for v in [0.0f32, 0.25, 0.5, 1.0, 1.5, 7.999, 8.0, 255.5, 1e8] {
            assert_eq!(ceil_non_negative(v), v.ceil(), "{v}");
        }
        for v in [-3.5f32, -1.0, -0.25, 0.0, 0.25, 1.0, 1.75, 255.5, -1e8, 1e8] {
            assert_eq!(floor_small(v), v.floor(), "{v}");
        }
        assert_eq!(floor_small(f32::NEG_INFINITY), f32::NEG_INFINITY);
    }

    #[test]
    fn a_polygon_with_a_vertex_doubled_by_rounding_is_still_drawn() {
        // The screen polygon of a wall patch touching the shooter's plane, as the near-plane
        // and horizon clips left it: two vertices on the horizon 2e-6 px apart, their edge
        // running against the polygon's. Before the duplicate was dropped, no pixel passed.
        let mut face = Face::new(FaceKind::NegY, 64);
        let df = side_delta_form_factors(64);
        let corners = [
            (27.370228, 20.172848),
            (42.643826, 15.6465645),
            (42.643826, 0.0),
            (27.370224, 0.0),
            (27.370226, 0.0),
        ];
        let mut screen = [(Vec2::ZERO, 0.0f32); MAX_CLIPPED];
        for (s, &(x, y)) in screen.iter_mut().zip(&corners) {
            *s = (Vec2::new(x, y), 0.003);
        }
        assert_eq!(
            face.raster_convex::<5>(&screen, 7, &df),
            0.0,
            "the old failure"
        );
        let n = drop_near_duplicates(&mut screen[..5]);
        assert_eq!(n, 4);
        let covered = face.raster_convex::<4>(&screen, 7, &df);
        assert!(covered > 0.0);
        // About 15 × 18 pixels of the face's lowest rows.
        let pixels = face.items.iter().filter(|&&t| t == 7).count();
        assert!((230..=300).contains(&pixels), "{pixels}");
    }

    #[test]
    fn clipping_at_the_near_plane_keeps_the_front_part() {
        let tri = [
            Vec3::new(0.0, 0.0, -1.0),
            Vec3::new(1.0, 0.0, 1.0),
            Vec3::new(0.0, 1.0, 1.0),
        ];
        let mut out = [Vec3::ZERO; MAX_CLIPPED];
        let n = clip(&tri, &mut out, |p| p.z - 0.5);
        assert_eq!(n, 4);
        assert!(out[..n].iter().all(|p| p.z >= 0.5 - 1e-6));
    }
}
