//! The hemicube (Cohen & Greenberg 1985): every element scan-converted from the shooter's centre
//! onto five z-buffered faces, each pixel weighted by its precomputed delta form factor, used as
//! the visibility oracle for exact point-to-polygon form factors (Baum, Rushmeier & Winget 1989).

use std::f32::consts::TAU;

use glam::{Vec2, Vec3};
use rayon::prelude::*;

use crate::analytic::{self, AnalyticParams, point_to_polygon};
use crate::geometry::{
    clip_convex, clip_to_half_space, distance_squared_to_triangle, index_vertices, mark_fan_quads,
};
use crate::sampling::{PolygonSampler, Rng, hash3};
use crate::visibility::Visibility;
use crate::{Error, Result};
use crate::{GroupLinks, MAX_SHOOTER_VERTICES, NO_ELEMENT, ReceiverLinks, Receivers, Shooter};

/// Settings of the hemicube estimator.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HemicubeParams {
    /// Pixels across the top face (even, at least 8); side faces are this wide and half as tall.
    pub resolution: u32,
    /// Seed of the random rotation about the shooter's normal, drawn anew for every patch, and of
    /// the near-field visibility rays.
    pub seed: u64,
    /// Receivers closer to the shooter's centre than this many shooter radii are in its near
    /// field: their visible fraction comes from stratified rays to the whole shooter instead of
    /// the z-buffer seen from its centre (point-source shadows are worst there). Every receiver
    /// gets the exact unoccluded point-to-polygon form factor whatever this is; 0 uses the
    /// z-buffer everywhere.
    pub near_field_radii: f32,
    /// Visibility rays per near-field receiver (rounded up to a square grid of strata on the
    /// shooter); 0 treats the near field as unoccluded.
    pub near_field_rays: u32,
    /// For receivers far from the shooter (5 shooter radii), take the classic hemicube value
    /// through reciprocity, F_ji = F_ij·A_i/A_j with F_ij the delta form factors of the pixels
    /// that show element j, instead of the exact point-to-polygon form factor times the
    /// fraction seen: no exact form factor and no ray for them, noisier per element, unbiased
    /// over the random rotations. Receivers no pixel shows take 0 this shot (their share of the
    /// pixels went to their neighbours), which keeps the shot's power whole; giving them the
    /// exact value instead mixes two estimates and costs a ray each (in the Cornell box twice
    /// the rays, no more accurate). The solver uses it for weak shots,
    /// whose noise averages out over many. Needs receivers at element centres (others take
    /// the exact value).
    pub reciprocity: bool,
    /// Hemicubes per side of the shooter. With `k` above 1 the shooter is cut into `k × k`
    /// parts along its first edge and the edge across it; each part renders its own hemicube
    /// from its centre, and a receiver's form factor is the sum of the parts' (the exact
    /// values add up over a partition). One eye sees shadows as a point light at the centre
    /// casts them: a light 0.2 across, 1 above the floor of a room with two boxes, puts 2.4%
    /// too much light on the floor; 2 × 2 eyes 0.9%, 3 × 3 0.03%. Each eye costs a rendering.
    /// 0 (the default) chooses: one hemicube from the centre, then, if the shooter's radius
    /// times the mean inverse distance of what it lights exceeds [`AUTO_EYE_ANGLE`], as many
    /// eyes as bring each part within it (at most [`AUTO_MAX_EYES`] per side). Shooters with a
    /// dark parts ([`Shooter::with_dark_parts`]) or an eye of their own ([`Shooter::with_eye`]),
    /// of more than 28 vertices, or shooting to receivers in groups use one eye. At most 8.
    pub eyes: u32,
}

impl HemicubeParams {
    /// 128 pixels across, one eye: aliasing of small, distant elements shows, and shadows are
    /// a point light's.
    pub const fn fast() -> Self {
        Self {
            resolution: 128,
            seed: 0x4e41_cbe5,
            near_field_radii: DEFAULT_NEAR_FIELD_RADII,
            near_field_rays: 4,
            reciprocity: false,
            eyes: 1,
        }
    }

    /// 512 pixels across, automatic eyes.
    pub const fn accurate() -> Self {
        Self {
            resolution: 512,
            seed: 0x4e41_cbe5,
            near_field_radii: DEFAULT_NEAR_FIELD_RADII,
            near_field_rays: 64,
            reciprocity: false,
            eyes: 0,
        }
    }

    /// Checks the settings' ranges.
    pub fn validate(&self) -> Result<()> {
        if !(self.near_field_radii >= 0.0 && self.near_field_radii <= 1e3) {
            return Err(Error::BadParameter {
                name: "hemicube near-field radii",
                value: self.near_field_radii as f64,
            });
        }
        if self.near_field_rays > 1 << 20 {
            return Err(Error::BadParameter {
                name: "hemicube near-field rays",
                value: self.near_field_rays as f64,
            });
        }
        if self.eyes > 8 {
            return Err(Error::BadParameter {
                name: "hemicube eyes",
                value: self.eyes as f64,
            });
        }
        if self.resolution < 8 || self.resolution % 2 != 0 || self.resolution > 8192 {
            return Err(Error::BadParameter {
                name: "hemicube resolution",
                value: self.resolution as f64,
            });
        }
        Ok(())
    }
}

impl Default for HemicubeParams {
    /// 256 pixels across the top face, automatic eyes.
    fn default() -> Self {
        Self {
            resolution: 256,
            seed: 0x4e41_cbe5,
            near_field_radii: DEFAULT_NEAR_FIELD_RADII,
            near_field_rays: 16,
            reciprocity: false,
            eyes: 0,
        }
    }
}

/// With automatic eyes ([`HemicubeParams::eyes`] 0), the most each eye's part may measure,
/// radius times the mean inverse distance of what it lights (the pixels' inverse depths
/// weighted by their delta form factors, which reads up to √3 high at a face's corner): a tenth
/// of a radian. One eye's error grows as the square of this: 2.4% on the floor at 0.25 (a light
/// 0.2 across, 1 above the floor, two boxes between), 0.9% at half that.
pub const AUTO_EYE_ANGLE: f32 = 0.1;

/// With automatic eyes, the most per side (16 renderings).
pub const AUTO_MAX_EYES: u32 = 4;

/// The default near field, in shooter radii (see [`HemicubeParams::near_field_radii`]). Within
/// 2 radii the shooter's bounding sphere spans more than 60° seen from a receiver, so visibility
/// from its centre stands poorly for visibility of the whole; beyond, the z-buffer is used. The
/// receivers within reach are few (on a surface through the shooter, a disc of about 2π shooter
/// areas), so the rays cost little next to the rendering.
pub const DEFAULT_NEAR_FIELD_RADII: f32 = 2.0;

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
enum FaceKind {
    Top,
    PosX,
    NegX,
    PosY,
    NegY,
}

impl FaceKind {
    #[inline(always)]
    fn face_from_local(self, v: Vec3) -> Vec3 {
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
    fn local_from_face(self, f: Vec3) -> Vec3 {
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
    fn pick<'a, T: ?Sized>(self, top: &'a T, side: &'a T) -> &'a T {
        if self == FaceKind::Top { top } else { side }
    }

    /// The face that the direction `v` (hemicube coordinates, z ≥ 0) passes through.
    #[inline]
    fn of_direction(v: Vec3) -> Self {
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
struct Face {
    kind: FaceKind,
    width: u32,
    height: u32,
    inv_depth: Vec<f32>,
    items: Vec<u32>,
    /// (element, Σ ΔF over the pixels its triangle covers before the depth test) per rendered
    /// receiving triangle: the denominator of the visible fraction.
    covered: Vec<(u32, f32)>,
}

/// The most vertices a quad has after clipping at the near plane and the horizon.
const MAX_CLIPPED: usize = 6;

/// With [`HemicubeParams::reciprocity`], receivers nearer the shooter's centre than this many
/// shooter radii take the exact value instead: the classic hemicube sees from the centre only,
/// which misjudges the form factor from the whole shooter to a receiver close by (the Cornell
/// box's points near the floor read 6% low with reciprocity from 2 radii, 4.5% from 5).
const RECIPROCITY_FAR_RADII: f32 = 5.0;

/// The same for grouped receivers ([`GroupLinks`]), whose shots are the weakest of a solve:
/// a group lying wholly beyond this many shooter radii takes the classic value. Within 5 radii
/// of a patch lies a quarter of a room's surface or more, whose exact values would cost as
/// much as the rest of the shot; the classic value's error there (a few percent low next to
/// the shooter) matters little in shots that carry a hundredth of the light or less. Nor is
/// the bound free to move: the classic values from the shooter's centre run low near it and
/// high beyond, summing right only together, so exact values out to 2.5 radii made a shot in
/// a closed cube hand on up to 1.3% more than its power (the Cornell box's worst point read
/// 0.3 points better).
const GROUP_FAR_RADII: f32 = 2.0;

/// The tag of a triangle the hemicube does not draw: one wholly behind the shooter's plane, or
/// the back of a face that has another face back to back with it (element ids are checked to
/// be below it).
const HIDDEN: u32 = NO_ELEMENT - 1;

impl Face {
    fn new(kind: FaceKind, res: u32) -> Self {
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

    /// Scan-converts every triangle (in hemicube coordinates) into this face; a triangle
    /// flagged in `quads` is drawn with the next as one quad (see
    /// [`crate::geometry::mark_fan_quads`]) when both have the same tag this shot.
    fn render(
        &mut self,
        local: &[Vec3],
        indices: &[[u32; 3]],
        tags: &[u32],
        quads: &[bool],
        near: f32,
        df: &[f32],
    ) {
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
        let mut k = 0;
        let vertex = |i: u32| local[i as usize];
        while k < indices.len() {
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
            // Outside one of the frustum's planes entirely (each a half-space through the eye).
            let out = |f: fn(Vec3, f32) -> bool| v.iter().all(|&p| f(p, near));
            if out(|p, near| p.z < near)
                || out(|p, _| p.x > p.z)
                || out(|p, _| p.x < -p.z)
                || out(|p, _| p.y > p.z)
                || (side && out(|p, _| p.y < 0.0))
                || (!side && out(|p, _| p.y < -p.z))
            {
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

    /// What the pixel that the hemicube-space point `p` (on a receiver with hemicube-space unit
    /// normal `n`) projects to shows: `Ok(())` when it shows `p`'s plane or something behind it
    /// (a shadow-map test against the receiver's own plane, so that it needs no depth bias),
    /// `Err(item)` with the nearer item it shows instead. `None` when the pixel's ray does not
    /// meet the plane from its front, or meets it farther than `reach` from `p`: at grazing
    /// angles a pixel's footprint on the plane runs long, and where it meets the plane may lie
    /// beyond an occluder that stands on the plane (a partition on a wall), so the plane seen
    /// there says nothing of `p`.
    fn sees(&self, p: Vec3, n: Vec3, reach: f32) -> Option<Result<(), u32>> {
        let f = self.kind.face_from_local(p);
        let half_w = 0.5 * self.width as f32;
        let across = ((f.x / f.z + 1.0) * half_w)
            .floor()
            .clamp(0.0, self.width as f32 - 1.0);
        let up = if self.kind == FaceKind::Top {
            (f.y / f.z + 1.0) * half_w
        } else {
            f.y / f.z * self.height as f32
        }
        .floor()
        .clamp(0.0, self.height as f32 - 1.0);
        let pixel_up = if self.kind == FaceKind::Top {
            (up + 0.5) / half_w - 1.0
        } else {
            (up + 0.5) / self.height as f32
        };
        let dir =
            self.kind
                .local_from_face(Vec3::new((across + 0.5) / half_w - 1.0, pixel_up, 1.0));
        let facing = dir.dot(n);
        if facing >= 0.0 {
            return None;
        }
        // The ray through the pixel centre meets the receiver's plane at depth w.
        let inv_w = facing / p.dot(n);
        if inv_w.is_nan() || inv_w <= 0.0 || (dir / inv_w).distance_squared(p) > reach * reach {
            return None;
        }
        let idx = up as usize * self.width as usize + across as usize;
        if self.inv_depth[idx] <= inv_w * (1.0 + 1e-3) {
            Some(Ok(()))
        } else {
            Some(Err(self.items[idx]))
        }
    }

    /// Edge-function rasterisation of the convex screen polygon `pts[..N]` (vertices in order,
    /// either way round): a pixel whose centre is inside (or on an edge) takes the tag if it is
    /// nearer than what the pixel holds. Returns the sum of the delta form factors `df` of the
    /// pixels inside, occluded or not.
    ///
    /// Not inlined: inlined into [`Face::render`], the pixel loop measured 10–20% slower
    /// (formfactor bench, 1k and 10k elements).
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
            // across is inside is unpredictable (this form measured 15% faster at 10k).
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

/// Whether the hemicube's eye `centre` lies behind the plane of a receiver at `pt` (normal
/// `nrm`) that faces the shooter: the receiver's plane then cuts the shooter, the z-buffer sees
/// only the receiver's back, yet the part of the shooter in front of the plane lights it (a
/// block's side over the floor patch beside it). Such receivers take rays.
#[inline]
fn eye_behind(centre: Vec3, pt: Vec3, nrm: Vec3) -> bool {
    (centre - pt).dot(nrm) <= 0.0
}

/// How far from receiver `j` a z-buffer look-up may meet its plane and still stand for it
/// ([`Face::sees`]): 0.4 of its element's size (of its largest element's, for a vertex),
/// inside a square element's inscribed circle, plus `pixel`, a pixel's width across the ray
/// at the receiver's distance. (A pixel's footprint on the plane is longer only at grazing
/// angles, where an occluder standing on the plane may hide the receiver from where the
/// pixel's ray meets the plane.)
fn lookup_reach(receivers: &Receivers<'_>, j: usize, pixel: f32) -> f32 {
    let areas = receivers.element_areas;
    let area = match receivers.links {
        ReceiverLinks::Vertices { offsets, elements } => (offsets[j]..offsets[j + 1])
            .filter_map(|e| elements.get(e as usize))
            .filter_map(|&e| areas.get(e as usize))
            .fold(0.0f32, |a, &b| a.max(b)),
        _ => areas.get(j).copied().unwrap_or(0.0),
    };
    0.4 * area.sqrt() + pixel
}

/// What the z-buffer of the last pass (`faces`, seen from `centre` with world-from-hemicube
/// axes `frame`) shows where the world point `pt` (normal `nrm`) projects: see
/// [`Face::sees`]; `None` also for two-sided shooters (their first pass is gone) and points
/// behind the hemicube. Also returns `pt` in hemicube coordinates.
fn look_up(
    faces: &[Face],
    frame: [Vec3; 3],
    centre: Vec3,
    pt: Vec3,
    nrm: Vec3,
    reach: f32,
    one_sided: bool,
) -> (Option<Result<(), u32>>, Vec3) {
    let [t, b, n] = frame;
    let d = pt - centre;
    let local = Vec3::new(d.dot(t), d.dot(b), d.dot(n));
    let n_local = Vec3::new(nrm.dot(t), nrm.dot(b), nrm.dot(n));
    let lookup = if one_sided && local.z > 0.0 {
        faces
            .iter()
            .find(|face| face.kind == FaceKind::of_direction(local))
            .and_then(|face| face.sees(local, n_local, reach))
    } else {
        None
    };
    (lookup, local)
}

/// The five faces of a hemicube `res` pixels across the top.
fn new_faces(res: u32) -> Vec<Face> {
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

/// The part of the convex `poly` where `dist(p) ≥ 0` ([`clip_convex`]); returns its vertex count.
#[inline]
fn clip(poly: &[Vec3], out: &mut [Vec3; MAX_CLIPPED], dist: impl Fn(Vec3) -> f32) -> usize {
    clip_convex(poly, out, dist, |d| d >= 0.0)
}

/// The hemicube's reusable buffers: five faces, the triangles in hemicube coordinates, and per
/// element the delta form factors its triangles cover and those that survive the z-buffer.
/// Allocated on the first shot and when the scene grows, never per shot otherwise.
#[derive(Debug)]
pub(crate) struct Hemicube {
    params: HemicubeParams,
    top_df: Vec<f32>,
    side_df: Vec<f32>,
    faces: Vec<Face>,
    /// The vertices drawn, in hemicube coordinates.
    local: Vec<Vec3>,
    tags: Vec<u32>,
    /// Σ ΔF over the pixels that show element e: the classic hemicube's F_i→e.
    seen: Vec<f32>,
    /// Σ ΔF over the pixels element e covers before the depth test: F_i→e unoccluded, as the
    /// same pixels measure it.
    covered: Vec<f32>,
    /// With grouped receivers: per group, whether all of it lies beyond
    /// [`GROUP_FAR_RADII`] (its elements take the classic value together, or none does).
    group_far: Vec<bool>,
    /// With grouped receivers: the receivers' values in the order of
    /// [`GroupLinks::members`] (see [`Hemicube::shoot_grouped`]).
    member_values: Vec<f32>,
    /// With grouped receivers: per group, the fraction of its pixels shown (-1: none covered).
    group_shown: Vec<f32>,
    /// With grouped receivers: per group triangle, whether it makes a quad with the next.
    group_quads: Vec<bool>,
    /// With grouped receivers: their triangles' distinct vertices, and the triangles as
    /// indices into them.
    group_positions: Vec<Vec3>,
    group_indices: Vec<[u32; 3]>,
    /// The grouped triangles and their groups these were made from.
    group_source: Vec<[Vec3; 3]>,
    group_source_tags: Vec<u32>,
    /// With [`HemicubeParams::eyes`]: the parts' values, summed into the shot's.
    part_out: Vec<f32>,
    /// World-from-hemicube axes (tangent, bitangent, normal) of the last pass rendered.
    frame: [Vec3; 3],
    /// Faces and delta form factors of other resolutions used before, kept for when the
    /// settings switch back (see [`Hemicube::set_params`]).
    parked: Vec<Parked>,
}

/// A resolution's faces and delta form factors, not in use.
#[derive(Debug)]
struct Parked {
    resolution: u32,
    top_df: Vec<f32>,
    side_df: Vec<f32>,
    faces: Vec<Face>,
}

impl Hemicube {
    /// New settings with the same buffers: the triangles in hemicube coordinates and the
    /// per-element sums, the larger part of the memory, are shared by every setting (the
    /// solver's tiers for weak shots); faces and delta form factors are built once per
    /// resolution and kept.
    pub(crate) fn set_params(&mut self, params: HemicubeParams) {
        if params.resolution != self.params.resolution {
            let found = self
                .parked
                .iter()
                .position(|p| p.resolution == params.resolution);
            let next = match found {
                Some(k) => self.parked.swap_remove(k),
                None => Parked {
                    resolution: params.resolution,
                    top_df: top_delta_form_factors(params.resolution),
                    side_df: side_delta_form_factors(params.resolution),
                    faces: new_faces(params.resolution),
                },
            };
            let previous = Parked {
                resolution: self.params.resolution,
                top_df: std::mem::replace(&mut self.top_df, next.top_df),
                side_df: std::mem::replace(&mut self.side_df, next.side_df),
                faces: std::mem::replace(&mut self.faces, next.faces),
            };
            self.parked.push(previous);
        }
        self.params = params;
    }

    pub(crate) fn new(params: HemicubeParams) -> Self {
        let res = params.resolution;
        Self {
            params,
            top_df: top_delta_form_factors(res),
            side_df: side_delta_form_factors(res),
            faces: new_faces(res),
            parked: Vec::new(),
            local: Vec::new(),
            tags: Vec::new(),
            seen: Vec::new(),
            covered: Vec::new(),
            group_far: Vec::new(),
            member_values: Vec::new(),
            group_shown: Vec::new(),
            group_quads: Vec::new(),
            group_positions: Vec::new(),
            group_indices: Vec::new(),
            group_source: Vec::new(),
            group_source_tags: Vec::new(),
            part_out: Vec::new(),
            frame: [Vec3::X, Vec3::Y, Vec3::Z],
        }
    }

    /// Renders every element from the shooter's centre and leaves, per element, the delta form
    /// factors seen and covered in `self.seen` and `self.covered`.
    /// With `groups`, the groups' triangles are drawn instead and the sums are per group.
    fn render(
        &mut self,
        vis: &Visibility,
        shooter: &Shooter<'_>,
        n_elements: usize,
        groups: Option<&GroupLinks<'_>>,
        part: u64,
    ) -> Result<()> {
        if let Some(g) = groups {
            // The groups' triangles as indices into their distinct vertices, and their
            // quads, kept from shot to shot while the groups stay the same (a solver's weak
            // shots draw the same patches thousands of times).
            let same = self.group_source.len() == g.triangles.len()
                && self.group_source_tags[..] == *g.triangle_groups
                && self.group_source[..] == *g.triangles;
            if !same {
                self.group_source.clear();
                self.group_source.extend_from_slice(g.triangles);
                self.group_source_tags.clear();
                self.group_source_tags.extend_from_slice(g.triangle_groups);
                mark_fan_quads(g.triangles, g.triangle_groups, &mut self.group_quads);
                index_vertices(
                    g.triangles,
                    &mut self.group_positions,
                    &mut self.group_indices,
                );
            }
        }
        let (positions, indices, elements, n_elements) = match groups {
            Some(g) => (
                &self.group_positions[..],
                &self.group_indices[..],
                g.triangle_groups,
                g.areas.len(),
            ),
            None => (vis.positions(), vis.indices(), vis.elements(), n_elements),
        };
        let quads = match groups {
            Some(_) => &self.group_quads,
            None => vis.quad_with_next(),
        };
        let back_to_back = |k: usize| match groups {
            Some(g) => g.back_to_back[k],
            None => vis.is_back_to_back(k),
        };
        if let Some(&e) = elements
            .iter()
            .find(|&&e| e != NO_ELEMENT && e as usize >= n_elements)
        {
            return Err(Error::ElementOutOfRange {
                element: e,
                n_elements,
            });
        }
        self.local.resize(positions.len(), Vec3::ZERO);
        self.tags.resize(indices.len(), NO_ELEMENT);
        self.seen.clear();
        self.seen.resize(n_elements, 0.0);
        self.covered.clear();
        self.covered.resize(n_elements, 0.0);
        let centre = shooter.eye();
        let near = vis.epsilon().max(1e-6 * shooter.area().sqrt());
        let mut rng = Rng::new(hash3(self.params.seed, shooter.patch_idx() as u64, part));
        let angle = TAU * rng.next_f32();
        let (t0, b0) = shooter.normal().any_orthonormal_pair();
        let (s, c) = angle.sin_cos();
        let t = t0 * c + b0 * s;
        let sides: &[f32] = if shooter.is_two_sided() {
            &[1.0, -1.0]
        } else {
            &[1.0]
        };
        for &sign in sides {
            let n = shooter.normal() * sign;
            let b = n.cross(t);
            self.frame = [t, b, n];
            let to_local = |p: Vec3| {
                let d = p - centre;
                Vec3::new(d.dot(t), d.dot(b), d.dot(n))
            };
            self.local
                .par_iter_mut()
                .zip(positions)
                .with_min_len(4096)
                .for_each(|(local, &p)| *local = to_local(p));
            let local = &self.local;
            self.tags
                .par_iter_mut()
                .zip(indices.par_iter().zip(elements))
                .enumerate()
                .with_min_len(4096)
                .for_each(|(k, (tag, (tri, &element)))| {
                    let v = tri.map(|i| local[i as usize]);
                    // Seen from its back, an element occludes but does not receive; where
                    // another face lies back to back with it, that face is seen instead.
                    let normal = (v[1] - v[0]).cross(v[2] - v[0]);
                    *tag = if v.iter().all(|v| v.z < near) {
                        HIDDEN // behind the shooter: on no face
                    } else if normal.dot(-v[0]) > 0.0 {
                        element
                    } else if back_to_back(k) {
                        HIDDEN
                    } else {
                        NO_ELEMENT
                    };
                });
            let (local, tags) = (&self.local, &self.tags);
            let (top_df, side_df) = (&self.top_df[..], &self.side_df[..]);
            self.faces.par_iter_mut().for_each(|face| {
                let df = face.kind.pick(top_df, side_df);
                face.render(local, indices, tags, quads, near, df)
            });
            for face in &self.faces {
                let df = face.kind.pick(&self.top_df[..], &self.side_df[..]);
                // Runs of one item summed in a register: adding every pixel straight into
                // `seen` waits on the previous pixel's store, as neighbours mostly show the
                // same element.
                let (mut run, mut sum) = (NO_ELEMENT, 0.0f32);
                for (&item, &d) in face.items.iter().zip(df) {
                    if item != run {
                        if let Some(f) = self.seen.get_mut(run as usize) {
                            *f += sum;
                        }
                        (run, sum) = (item, 0.0);
                    }
                    sum += d;
                }
                if let Some(f) = self.seen.get_mut(run as usize) {
                    *f += sum;
                }
                for &(e, d) in &face.covered {
                    self.covered[e as usize] += d;
                }
            }
        }
        Ok(())
    }

    /// The mean inverse depth of what the last pass's pixels show, weighted by their delta
    /// form factors: about the mean of 1/r over the light the shooter sends to the scene
    /// (depth along each face's axis is at most r, so this reads up to √3 high at a face's
    /// corner and about 1.2 on average).
    fn mean_inverse_depth(&self) -> f32 {
        let (mut seen, mut weighted) = (0.0f32, 0.0f32);
        for face in &self.faces {
            let df = face.kind.pick(&self.top_df[..], &self.side_df[..]);
            for (&inv_depth, &d) in face.inv_depth.iter().zip(df) {
                if inv_depth > 0.0 {
                    seen += d;
                    weighted += d * inv_depth;
                }
            }
        }
        if seen > 0.0 { weighted / seen } else { 0.0 }
    }

    /// One shot: for every receiver, the exact unoccluded point-to-polygon form factor F_j→i
    /// times the fraction of its element(s) the hemicube saw (Baum, Rushmeier & Winget 1989);
    /// in the near field, or where the element covers no pixel, the visible fraction comes from
    /// rays instead. Returns the rays traced.
    pub(crate) fn shoot(
        &mut self,
        vis: &Visibility,
        shooter: &Shooter<'_>,
        receivers: &Receivers<'_>,
        out: &mut [f32],
    ) -> Result<u64> {
        let areas = receivers.element_areas;
        match receivers.links {
            ReceiverLinks::Centres | ReceiverLinks::Groups(_) => {
                if areas.len() != out.len() {
                    return Err(Error::LengthMismatch {
                        what: "element areas (receivers at centres)",
                        expected: out.len(),
                        actual: areas.len(),
                    });
                }
            }
            ReceiverLinks::Vertices { offsets, .. } => {
                if offsets.len() != out.len() + 1 {
                    return Err(Error::LengthMismatch {
                        what: "vertex link offsets",
                        expected: out.len() + 1,
                        actual: offsets.len(),
                    });
                }
            }
        }
        let groups = match &receivers.links {
            ReceiverLinks::Groups(g) => {
                g.check_shape(out.len())?;
                Some(g)
            }
            _ => None,
        };
        let can_split = groups.is_none()
            && shooter.dark_parts().is_empty()
            && shooter.eye() == shooter.centroid()
            && shooter.vertices().len() + 4 <= MAX_SHOOTER_VERTICES;
        let near_field = self.params.near_field_radii * shooter.radius();
        match self.params.eyes {
            k if k > 1 && can_split => self.shoot_parts(vis, shooter, receivers, out, k),
            0 if can_split => {
                // As many eyes as the shooter's size against the distance to what it lights
                // asks for: render from the centre, then split if that was too far off.
                self.render(vis, shooter, areas.len(), None, 0)?;
                let angle = shooter.radius() * self.mean_inverse_depth();
                let k = ((angle / AUTO_EYE_ANGLE).ceil() as u32).clamp(1, AUTO_MAX_EYES);
                if k > 1 {
                    self.shoot_parts(vis, shooter, receivers, out, k)
                } else {
                    self.evaluate(vis, shooter, receivers, None, out, near_field)
                }
            }
            _ => {
                self.render(vis, shooter, areas.len(), groups, 0)?;
                self.evaluate(vis, shooter, receivers, groups, out, near_field)
            }
        }
    }

    /// [`Hemicube::shoot`] with `eyes × eyes` hemicubes, one per part of the shooter: cells of
    /// a grid along its first edge and across it, each clipped to the polygon. Parts too thin
    /// to be a shooter (slivers at the corners of a polygon that is not a rectangle) are left
    /// out: their share is of the order of their area.
    fn shoot_parts(
        &mut self,
        vis: &Visibility,
        shooter: &Shooter<'_>,
        receivers: &Receivers<'_>,
        out: &mut [f32],
        eyes: u32,
    ) -> Result<u64> {
        let poly = shooter.vertices();
        let k = eyes as usize;
        let n = shooter.normal();
        let t = (poly[1] - poly[0]).normalize();
        let b = n.cross(t);
        let o = poly[0];
        let (mut lo, mut hi) = (Vec2::splat(f32::INFINITY), Vec2::splat(f32::NEG_INFINITY));
        for &v in poly {
            let q = Vec2::new((v - o).dot(t), (v - o).dot(b));
            lo = lo.min(q);
            hi = hi.max(q);
        }
        let step = (hi - lo) / k as f32;
        let near_field = self.params.near_field_radii * shooter.radius();
        let mut part_out = std::mem::take(&mut self.part_out);
        part_out.resize(out.len(), 0.0);
        out.fill(0.0);
        let mut rays = 0;
        let mut result = Ok(());
        'cells: for cell in 0..k * k {
            let (a, c) = ((cell % k) as f32, (cell / k) as f32);
            // The cell's four sides as half-spaces of the shooter's plane.
            let sides = [
                (t, lo.x + a * step.x),
                (-t, -(lo.x + (a + 1.0) * step.x)),
                (b, lo.y + c * step.y),
                (-b, -(lo.y + (c + 1.0) * step.y)),
            ];
            let mut part = [Vec3::ZERO; MAX_SHOOTER_VERTICES + 1];
            let mut clipped = [Vec3::ZERO; MAX_SHOOTER_VERTICES + 1];
            part[..poly.len()].copy_from_slice(poly);
            let mut count = poly.len();
            for (axis, at) in sides {
                count = clip_to_half_space(&part[..count], o + axis * at, axis, &mut clipped);
                if count == 0 {
                    continue 'cells;
                }
                part[..count].copy_from_slice(&clipped[..count]);
            }
            let Ok(sub) =
                Shooter::try_new(shooter.patch_idx(), &part[..count], shooter.is_two_sided())
            else {
                continue;
            };
            // The whole shooter's near field, not the part's.
            let shot = self
                .render(vis, &sub, receivers.element_areas.len(), None, cell as u64)
                .and_then(|()| {
                    self.evaluate(vis, &sub, receivers, None, &mut part_out, near_field)
                });
            match shot {
                Ok(r) => rays += r,
                Err(e) => {
                    result = Err(e);
                    break;
                }
            }
            for (o, &f) in out.iter_mut().zip(&part_out) {
                *o += f;
            }
        }
        self.part_out = part_out;
        result.map(|()| rays)
    }

    /// The shot's values from the pass [`Hemicube::render`] just drew. Receivers within
    /// `near_field` (scene units) of the shooter's centroid take rays (see
    /// [`HemicubeParams::near_field_radii`]; grouped receivers use the parameter directly).
    fn evaluate(
        &mut self,
        vis: &Visibility,
        shooter: &Shooter<'_>,
        receivers: &Receivers<'_>,
        groups: Option<&GroupLinks<'_>>,
        out: &mut [f32],
        near_field: f32,
    ) -> Result<u64> {
        let areas = receivers.element_areas;
        if let Some(g) = groups {
            let rays = self.shoot_grouped(vis, shooter, receivers, g, out);
            self.remove_dark_parts(shooter, receivers, out);
            return Ok(rays);
        }
        let p = &self.params;
        let reach_squared = near_field * near_field;
        let centroid = shooter.centroid();
        let centre = shooter.eye();
        let near_field = AnalyticParams {
            visibility_rays: p.near_field_rays,
            seed: p.seed,
        };
        let sampler = PolygonSampler::new(shooter.vertices(), shooter.area());
        let (seen, covered) = (&self.seen, &self.covered);
        let links = receivers.links;
        let [t, b, n] = self.frame;
        let faces = &self.faces;
        let one_sided = !shooter.is_two_sided();
        let reciprocity = p.reciprocity && matches!(receivers.links, ReceiverLinks::Centres);
        let a_i = shooter.area();
        // Reciprocity needs a receiver far enough for the shooter's centre to stand for the
        // whole shooter.
        let far_squared = (RECIPROCITY_FAR_RADII * shooter.radius()).powi(2);
        // A pixel's width at unit distance, on the top face's finest part.
        let pixel_angle = 2.0 / p.resolution as f32;
        let rays = out
            .par_iter_mut()
            .zip(receivers.points.par_iter().zip(receivers.normals))
            .enumerate()
            .with_min_len(256)
            .map(|(j, (o, (&pt, &nrm)))| {
                *o = 0.0;
                let Some(n_i) = shooter.facing_normal(pt) else {
                    return 0;
                };
                // Near the shooter, and with the eye behind the receiver's plane, visibility
                // comes from rays.
                if pt.distance_squared(centroid) < reach_squared || eye_behind(centre, pt, nrm) {
                    let (f, rays) =
                        analytic::receiver(&near_field, vis, shooter, &sampler, j, pt, nrm);
                    *o = f;
                    return rays;
                }
                let (s, c) = match links {
                    // (Grouped receivers took `shoot_grouped` above.)
                    ReceiverLinks::Centres | ReceiverLinks::Groups(_) => (seen[j], covered[j]),
                    ReceiverLinks::Vertices { offsets, elements } => {
                        let range = offsets[j] as usize..offsets[j + 1] as usize;
                        let (mut s, mut c) = (0.0f32, 0.0f32);
                        for &e in elements.get(range).unwrap_or(&[]) {
                            s += seen.get(e as usize).copied().unwrap_or(0.0);
                            c += covered.get(e as usize).copied().unwrap_or(0.0);
                        }
                        (s, c)
                    }
                };
                if c > 0.0 && s == 0.0 {
                    return 0; // covered pixels, all hidden: no need for the exact value
                }
                if reciprocity && pt.distance_squared(centroid) >= far_squared {
                    if let Some(&a_j) = areas.get(j).filter(|&&a| a > 0.0) {
                        *o = s * a_i / a_j;
                        return 0;
                    }
                }
                let f = point_to_polygon(pt, nrm, shooter.vertices());
                if f == 0.0 {
                    return 0;
                }
                if c > 0.0 {
                    *o = f * (s / c).min(1.0);
                    return 0;
                }
                // Smaller than a pixel: look the receiver up in the z-buffer (one-sided
                // shooters, whose last pass is the only one), else ask one ray to where the
                // hemicube looks from.
                let reach = lookup_reach(receivers, j, pt.distance(centre) * pixel_angle);
                let (lookup, local) = look_up(faces, [t, b, n], centre, pt, nrm, reach, one_sided);
                // The z-buffer is trusted when it sees the receiver's plane. A pixel that shows
                // something nearer, well away from the receiver, is an occluder. Only what the
                // z-buffer cannot tell apart costs a ray: a neighbour close by, which may be
                // round a corner, and a coplanar one at grazing angles, which may lie beyond an
                // occluder standing on the plane between them (a partition on a wall).
                let far_from = |item: u32, depth: f32| {
                    matches!(links, ReceiverLinks::Centres)
                        && receivers.points.get(item as usize).is_some_and(|&q| {
                            let sizes = areas.get(item as usize).map_or(0.0, |a| a.sqrt())
                                + areas.get(j).map_or(0.0, |a| a.sqrt());
                            q.distance(pt) > 2.0 * (sizes + depth * pixel_angle)
                        })
                };
                match lookup {
                    Some(Ok(())) => {
                        *o = f;
                        0
                    }
                    // An occluder well away from the receiver (beyond both elements' sizes and
                    // the pixel's footprint there) hides it; one close by may be a neighbour
                    // round a corner that only the pixel's offset ray meets.
                    Some(Err(item)) if item != NO_ELEMENT && far_from(item, local.length()) => 0,
                    _ => {
                        if vis.is_visible(pt, nrm, centre, n_i) {
                            *o = f;
                        }
                        1
                    }
                }
            })
            .sum();
        self.remove_dark_parts(shooter, receivers, out);
        Ok(rays)
    }

    /// Parts of the shooter that emit nothing: their share out of the values beyond the near
    /// field, which count the whole polygon (the near field's rays already found them dark).
    fn remove_dark_parts(&self, shooter: &Shooter<'_>, receivers: &Receivers<'_>, out: &mut [f32]) {
        let dark = shooter.dark_parts();
        if dark.is_empty() {
            return;
        }
        let reach = self.params.near_field_radii * shooter.radius();
        let reach_squared = reach * reach;
        let centroid = shooter.centroid();
        out.par_iter_mut()
            .zip(receivers.points.par_iter().zip(receivers.normals))
            .with_min_len(1024)
            .for_each(|(f, (&pt, &nrm))| {
                if *f > 0.0 && pt.distance_squared(centroid) >= reach_squared {
                    let whole = analytic::point_to_shooter(pt, nrm, shooter);
                    if whole > 0.0 {
                        let dark: f32 = dark.iter().map(|d| point_to_polygon(pt, nrm, d)).sum();
                        *f *= (1.0 - dark / whole).max(0.0);
                    }
                }
            });
    }

    /// A shot to receivers in groups, after [`Hemicube::render`] drew the groups: a group
    /// hidden from the shooter's centre gets nothing; one in plain view gives its elements the
    /// classic value by reciprocity if it lies wholly beyond [`GROUP_FAR_RADII`] (with
    /// [`HemicubeParams::reciprocity`]), else their exact values; in a group partly hidden,
    /// each element looks its centre up in the z-buffer (shadow-map style, against its own
    /// plane), so that shadows stay as sharp as the elements, and the visible elements share
    /// the group's classic value, or take their exact values. Within the near field, rays.
    fn shoot_grouped(
        &mut self,
        vis: &Visibility,
        shooter: &Shooter<'_>,
        receivers: &Receivers<'_>,
        g: &GroupLinks<'_>,
        out: &mut [f32],
    ) -> u64 {
        let p = &self.params;
        let reach = p.near_field_radii * shooter.radius();
        let reach_squared = reach * reach;
        let centroid = shooter.centroid();
        let centre = shooter.eye();
        let a_i = shooter.area();
        // A group is far when all of its surface is: one that straddles the line would hand
        // its pixels' share to its far elements while the near ones take their (larger) exact
        // values, counting that part twice.
        let far_squared = (GROUP_FAR_RADII * shooter.radius())
            .powi(2)
            .max(reach_squared);
        self.group_far.clear();
        self.group_far.resize(g.areas.len(), true);
        for (t, &k) in g.triangles.iter().zip(g.triangle_groups) {
            if let Some(far) = self.group_far.get_mut(k as usize) {
                *far &= distance_squared_to_triangle(centroid, t) >= far_squared;
            }
        }
        let near_field = AnalyticParams {
            visibility_rays: p.near_field_rays,
            seed: p.seed,
        };
        let sampler = PolygonSampler::new(shooter.vertices(), shooter.area());
        // Whether a group's pixels were all shown (1), none (0) or some (in between); -1 for
        // a group that covers no pixel centre.
        self.group_shown.clear();
        self.group_shown.extend(
            self.seen.iter().zip(&self.covered).map(
                |(&s, &c)| {
                    if c > 0.0 { (s / c).min(1.0) } else { -1.0 }
                },
            ),
        );
        let (seen, group_far, group_shown) = (&self.seen, &self.group_far, &self.group_shown);
        let shown = |k: usize| group_shown[k];
        let [t, b, n] = self.frame;
        let faces = &self.faces;
        let one_sided = !shooter.is_two_sided();
        let reciprocity = p.reciprocity;
        let plane_tolerance = 4.0 * vis.epsilon();
        let partly = |f: f32| f > 0.0 && f < 1.0 - 1e-5;
        let pixel_angle = 2.0 / p.resolution as f32;
        // Groups that take the classic value: far, with an area, and shown at least in part.
        let classic = |k: usize| reciprocity && group_far[k] && g.areas[k] > 0.0 && shown(k) > 0.0;
        // Each receiver's value: for a far group taking the classic value, its weight, the
        // point kernel cosθi·cosθj/r² from the eye (0 for an element whose centre is
        // hidden), so that the group's share spreads over its elements the way the light
        // falls off across it; else its exact value, times what it sees of the shooter.
        let value = |j: usize, k: usize, pt: Vec3, nrm: Vec3| -> (f32, u64) {
            let far = group_far[k];
            let Some(n_i) = shooter.facing_normal(pt) else {
                return (0.0, 0);
            };
            // Near the shooter, and with the eye behind the receiver's plane, visibility
            // comes from rays. (Far groups seen only from behind are not drawn and get
            // nothing. Where such a group's plane cuts the shooter, its front part does
            // light it: one ray per element for those moved the Cornell box's block points
            // from 1.8% to 1.6% low on average, but at 100k elements the solve traced 9.0M
            // rays instead of 3.9M and took 26.4-28.6 s instead of 23.9-24.4: each block
            // side's plane, extended, cuts a row of patches across the floor, whose light
            // reaches the side at grazing angles.)
            if (!far && pt.distance_squared(centroid) < reach_squared)
                || eye_behind(centre, pt, nrm)
            {
                return analytic::receiver(&near_field, vis, shooter, &sampler, j, pt, nrm);
            }
            let fraction = shown(k);
            if fraction == 0.0 {
                return (0.0, 0); // the whole group is hidden
            }
            // A group that covers no pixel centre (seen edge-on) gets nothing by
            // reciprocity, as in the classic hemicube (its neighbours took its pixels'
            // share: far groups were skipped), nor one in the shooter's plane; other such
            // groups take exact values and rays.
            if fraction < 0.0 && (pt - centroid).dot(shooter.normal()) <= plane_tolerance {
                return (0.0, 0);
            }
            let classic = classic(k);
            let exact = if classic {
                // (n_i·d/r²)·(−n_j·d/r²) = cosθi·cosθj/r², with no root and in range at
                // any scene scale.
                let d = pt - centre;
                let inv = 1.0 / d.length_squared();
                (n_i.dot(d) * inv * -nrm.dot(d) * inv).max(0.0)
            } else {
                point_to_polygon(pt, nrm, shooter.vertices())
            };
            if classic && !partly(fraction) {
                return (exact, 0);
            }
            // Partly hidden or not drawn: this element's own visibility.
            if exact == 0.0 {
                return (0.0, 0); // in the shooter's plane, say
            }
            let (visible, rays) = if fraction > 0.0 {
                let reach = lookup_reach(receivers, j, pt.distance(centre) * pixel_angle);
                match look_up(faces, [t, b, n], centre, pt, nrm, reach, one_sided).0 {
                    Some(Ok(())) => (true, 0),
                    Some(Err(item)) if item as usize == k => (true, 0),
                    Some(Err(_)) => (false, 0),
                    None => (vis.is_visible(pt, nrm, centre, n_i), 1),
                }
            } else {
                (vis.is_visible(pt, nrm, centre, n_i), 1)
            };
            (if visible { exact } else { 0.0 }, rays)
        };
        // Group by group: a far group hidden or not drawn at all (behind the shooter, say)
        // gets nothing, decided before its receivers' data is read (at 100k elements, two
        // thirds of a weak shot's receivers); the others' values go to `member_values`, in
        // the order of `members`. A far group taking the classic value then shares F_ig·A_i
        // among its elements in proportion to weight × area (evenly by area, if no element's
        // centre is visible).
        let (offsets, members) = (g.member_offsets, g.members);
        let areas = receivers.element_areas;
        let row = |k: usize| {
            let (a, b) = (offsets[k] as usize, offsets[k + 1] as usize);
            a..b
        };
        self.member_values.clear();
        self.member_values.resize(members.len(), 0.0);
        let mut rows: Vec<(usize, &mut [f32])> = Vec::with_capacity(g.areas.len());
        let mut rest = &mut self.member_values[..];
        for k in 0..g.areas.len() {
            let (head, tail) = rest.split_at_mut(row(k).len());
            rows.push((k, head));
            rest = tail;
        }
        let skipped =
            |k: usize| group_far[k] && (shown(k) == 0.0 || (shown(k) < 0.0 && reciprocity));
        let rays = rows
            .into_par_iter()
            .with_min_len(16)
            .map(|(k, values)| {
                if skipped(k) {
                    return 0;
                }
                let mut rays = 0;
                let ids = &members[row(k)];
                for (v, &j) in values.iter_mut().zip(ids) {
                    // (Checked by `Receivers::validate`; out-of-range links get nothing.)
                    let j = j as usize;
                    if let (Some(&pt), Some(&nrm)) =
                        (receivers.points.get(j), receivers.normals.get(j))
                    {
                        let (f, r) = value(j, k, pt, nrm);
                        *v = f;
                        rays += r;
                    }
                }
                if classic(k) {
                    let sum: f32 = values
                        .iter()
                        .zip(ids)
                        .map(|(&w, &j)| w.max(0.0) * areas.get(j as usize).copied().unwrap_or(0.0))
                        .sum();
                    if sum > 0.0 {
                        let factor = seen[k] * a_i / sum;
                        values.iter_mut().for_each(|v| *v *= factor);
                    } else {
                        values.fill(seen[k] * a_i / g.areas[k]);
                    }
                }
                rays
            })
            .sum();
        out.fill(0.0);
        for k in (0..g.areas.len()).filter(|&k| !skipped(k)) {
            for (&j, &v) in members[row(k)].iter().zip(&self.member_values[row(k)]) {
                if let Some(o) = out.get_mut(j as usize) {
                    *o = v;
                }
            }
        }
        rays
    }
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
    fn bad_resolutions_are_refused() {
        assert!(
            HemicubeParams {
                resolution: 7,
                ..Default::default()
            }
            .validate()
            .is_err()
        );
        assert!(
            HemicubeParams {
                resolution: 0,
                ..Default::default()
            }
            .validate()
            .is_err()
        );
        HemicubeParams::default().validate().unwrap();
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
