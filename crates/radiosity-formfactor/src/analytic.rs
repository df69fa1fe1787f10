//! Analytic point-to-polygon form factors (Lambert's contour integral, Baum, Rushmeier & Winget
//! 1989) times a ray-estimated visible fraction: the oracle the other estimators are checked by.

use glam::{Vec3, Vec4};

use crate::Result;
use crate::error::check_at_most;
use crate::geometry::clip_to_half_space;
use crate::kernel::{FacingReceiver, PointShot};
use crate::sampling::{Rng, grid_side, hash3};
use crate::{MAX_SHOOTER_VERTICES, Shooter};

/// Settings of the analytic estimator.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AnalyticParams {
    /// Rays per receiver that estimate the visible fraction (rounded up to a square grid of strata
    /// on the shooter). 0 treats everything as visible.
    pub visibility_rays: u32,
    /// Seed of the stratified jitter.
    pub seed: u64,
}

impl AnalyticParams {
    /// Few visibility rays: exact where nothing occludes, noisy in penumbrae.
    pub const fn draft() -> Self {
        Self {
            visibility_rays: 4,
            seed: 0x0a7a_1e71,
        }
    }

    /// Many visibility rays: the reference setting.
    pub const fn high() -> Self {
        Self {
            visibility_rays: 64,
            seed: 0x0a7a_1e71,
        }
    }
}

impl AnalyticParams {
    /// Checks the settings' ranges.
    pub fn validate(&self) -> Result<()> {
        check_at_most("visibility rays", self.visibility_rays, 1 << 20)
    }
}

impl Default for AnalyticParams {
    /// 25 visibility rays per receiver (a 5×5 grid of strata): fewer leave single elements in
    /// penumbrae visibly off (`docs/performance.md#design-notes-radiosity-formfactor`).
    fn default() -> Self {
        Self {
            visibility_rays: 25,
            seed: 0x0a7a_1e71,
        }
    }
}

/// The exact unoccluded form factor from a differential area at `p` with unit normal `n` to the
/// polygon `polygon` (any orientation, convex, at most [`MAX_SHOOTER_VERTICES`] vertices):
///
/// F = (1/2π) |Σₖ βₖ (n · Γₖ)|, βₖ the angle that edge k subtends at `p` and Γₖ the unit normal
/// of the triangle (p, vₖ, vₖ₊₁), over the part of the polygon above the tangent plane of `p`.
///
/// This ignores which side of the polygon faces `p`; [`point_to_shooter`] applies that.
pub fn point_to_polygon(p: Vec3, n: Vec3, polygon: &[Vec3]) -> f32 {
    debug_assert!(polygon.len() <= MAX_SHOOTER_VERTICES);
    // Clip only where the polygon crosses the tangent plane (the common case is wholly above).
    let mut clipped = [Vec3::ZERO; MAX_SHOOTER_VERTICES + 1];
    let above = polygon.iter().all(|&v| (v - p).dot(n) > 0.0);
    let vertices = if above {
        polygon
    } else {
        let count = clip_to_half_space(polygon, p, n, &mut clipped);
        if count == 0 {
            return 0.0;
        }
        &clipped[..count]
    };
    if let [v0, v1, v2, v3] = *vertices {
        return (quad_sum(p, n, [v0, v1, v2, v3]).abs() * (0.5 * std::f32::consts::FRAC_1_PI))
            .min(1.0);
    }
    let mut sum = 0.0f32;
    let mut a = vertices[vertices.len() - 1] - p;
    for &v in vertices {
        let b = v - p;
        let c = a.cross(b);
        let len = c.length();
        if len > 0.0 {
            let beta = atan2_positive(len, a.dot(b));
            sum += beta * n.dot(c) / len;
        }
        a = b;
    }
    (sum.abs() * (0.5 * std::f32::consts::FRAC_1_PI)).min(1.0)
}

/// Σₖ βₖ (n · Γₖ) over a quad's four edges at once, one per SIMD lane: the common case
/// (shooters are mostly quads), a third of the scalar loop's time.
#[inline]
fn quad_sum(p: Vec3, n: Vec3, v: [Vec3; 4]) -> f32 {
    // Edge k runs from vertex k − 1 (a) to vertex k (b), relative to p, one lane per edge.
    let b = v.map(|v| v - p);
    let a = [b[3], b[0], b[1], b[2]];
    let lanes = |w: [Vec3; 4]| {
        (
            Vec4::new(w[0].x, w[1].x, w[2].x, w[3].x),
            Vec4::new(w[0].y, w[1].y, w[2].y, w[3].y),
            Vec4::new(w[0].z, w[1].z, w[2].z, w[3].z),
        )
    };
    let ((ax, ay, az), (bx, by, bz)) = (lanes(a), lanes(b));
    let (cx, cy, cz) = (ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx);
    let len = (cx * cx + cy * cy + cz * cz).sqrt();
    let beta = atan2_positive4(len, ax * bx + ay * by + az * bz);
    let along = cx * n.x + cy * n.y + cz * n.z;
    let terms = Vec4::select(len.cmpgt(Vec4::ZERO), beta * along / len, Vec4::ZERO);
    terms.element_sum()
}

/// [`atan2_positive`] on four lanes.
#[inline(always)]
fn atan2_positive4(y: Vec4, x: Vec4) -> Vec4 {
    let ax = x.abs();
    let swap = ax.cmplt(y);
    let num = Vec4::select(swap, ax, y);
    let den = Vec4::select(swap, y, ax);
    let t = num / den;
    let t2 = t * t;
    let mut r = ATAN_OVER_T[1..]
        .iter()
        .fold(Vec4::splat(ATAN_OVER_T[0]), |r, &c| r * t2 + c)
        * t;
    r = Vec4::select(swap, Vec4::splat(std::f32::consts::FRAC_PI_2) - r, r);
    r = Vec4::select(
        x.cmplt(Vec4::ZERO),
        Vec4::splat(std::f32::consts::PI) - r,
        r,
    );
    Vec4::select(den.cmpeq(Vec4::ZERO), Vec4::ZERO, r)
}

/// atan(t)/t on [0, 1] as a polynomial in t², highest power first (Horner's rule), for
/// [`atan2_positive`] and [`atan2_positive4`].
const ATAN_OVER_T: [f32; 8] = [
    -0.004_831_17,
    0.024_756_78,
    -0.060_219_13,
    0.099_679_24,
    -0.140_401_4,
    0.199_736_8,
    -0.333_323_03,
    0.999_999_96,
];

/// atan2(y, x) for y ≥ 0, in [0, π], several times cheaper than libm's: atan(t)/t on [0, 1]
/// as a degree-14 even polynomial (a least-squares fit on Chebyshev nodes, relative error
/// below 1e-7, about an f32 ulp), folded over the octants.
#[inline(always)]
fn atan2_positive(y: f32, x: f32) -> f32 {
    let ax = x.abs();
    let (num, den, swap) = if ax >= y {
        (y, ax, false)
    } else {
        (ax, y, true)
    };
    if den == 0.0 {
        return 0.0;
    }
    let t = num / den;
    let t2 = t * t;
    let mut r = ATAN_OVER_T[1..]
        .iter()
        .fold(ATAN_OVER_T[0], |r, &c| r * t2 + c)
        * t;
    if swap {
        r = std::f32::consts::FRAC_PI_2 - r;
    }
    if x < 0.0 { std::f32::consts::PI - r } else { r }
}

/// The share of the near field's rays a receiver of area `a_j` takes from a shooter of area
/// `a_i`: all of them down to 1/64 of the shooter (a default patch holds about 25 elements),
/// in proportion below, so that the rays per unit area stay about those of a default mesh
/// where receivers are far smaller (a fine mesh, a scanned statue's facets).
pub(crate) fn near_field_density(a_j: f32, a_i: f32) -> f32 {
    if a_i > 0.0 {
        (64.0 * a_j / a_i).clamp(f32::MIN_POSITIVE, 1.0)
    } else {
        1.0
    }
}

/// [`point_to_polygon`] for a shooter: zero when `p` is behind a one-sided shooter or in its
/// plane.
pub fn point_to_shooter(p: Vec3, n: Vec3, shooter: &Shooter<'_>) -> f32 {
    if shooter.facing_normal(p).is_none() {
        return 0.0;
    }
    point_to_polygon(p, n, shooter.vertices())
}

/// One receiver: the exact unoccluded value times the visible fraction, weighted by the point
/// kernel cosθᵢ·cosθⱼ/r² of every stratified sample. `density` in (0, 1] scales the rays (one
/// at least) for receivers much smaller than the shooter, whose neighbours sample the same
/// shooter a little apart (see [`near_field_density`]). Returns (F_j→i, rays traced).
pub(crate) fn receiver(
    params: &AnalyticParams,
    shot: &PointShot<'_>,
    at: FacingReceiver,
    density: f32,
) -> (f32, u64) {
    let &PointShot {
        vis,
        shooter,
        ref sampler,
    } = shot;
    let FacingReceiver { j, p, n, n_i } = at;
    let f = point_to_polygon(p, n, shooter.vertices());
    if f == 0.0 || params.visibility_rays == 0 || vis.is_empty() {
        return (f, 0);
    }
    // The visible fraction of the part above the receiver's tangent plane, the only part in
    // the exact value (f > 0: something is above).
    let Some(part) = sampler.above(p, n) else {
        return (0.0, 0);
    };
    // Rays in proportion to the part's share of the shooter (what sampling the whole
    // traced), four at least.
    let share = (part.area() / sampler.area()).min(1.0);
    let wanted = ((params.visibility_rays as f32 * share)
        .max(params.visibility_rays.min(4) as f32)
        * density)
        .max(1.0);
    let m = grid_side(wanted);
    let mut rng = Rng::new(hash3(params.seed, shooter.patch_idx() as u64, j as u64));
    let (mut total, mut visible, mut rays) = (0.0f32, 0.0f32, 0u64);
    for k in 0..m * m {
        let (s, da) = part.sample(k, m, rng.next_f32(), rng.next_f32());
        let d = s - p;
        let r2 = d.length_squared();
        let cos_j = n.dot(d);
        let cos_i = -n_i.dot(d);
        if cos_j <= 0.0 || cos_i <= 0.0 || r2 == 0.0 {
            continue;
        }
        let w = da * cos_i * cos_j / (r2 * r2);
        total += w;
        rays += 1;
        if vis.is_visible(p, n, s, n_i) {
            visible += w;
        }
    }
    if total > 0.0 {
        return (f * (visible / total), rays);
    }
    // Every sample fell below the tangent plane though a sliver is above: ask about its centre.
    let mut clipped = [Vec3::ZERO; MAX_SHOOTER_VERTICES + 1];
    let count = clip_to_half_space(shooter.vertices(), p, n, &mut clipped);
    let centre = clipped[..count].iter().copied().sum::<Vec3>() / count.max(1) as f32;
    let seen = vis.is_visible(p, n, centre, n_i);
    (if seen { f } else { 0.0 }, rays + 1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quads_on_four_lanes_agree_with_the_edge_loop() {
        // The same quad with a vertex added halfway along an edge takes the scalar loop (the
        // extra edge's pair adds up to the one it splits); quads of every shape and
        // orientation, seen from points all around.
        let mut rng = crate::sampling::Rng::new(7);
        let mut r = || 2.0 * rng.next_f32() - 1.0;
        let mut worst = 0.0f32;
        for _ in 0..2000 {
            let (c, u, v) = (
                Vec3::new(r(), r(), r()) * 2.0,
                Vec3::new(r(), r(), r()),
                Vec3::new(r(), r(), r()),
            );
            let (s, t) = (0.5 + 0.5 * r().abs(), 0.5 + 0.5 * r().abs());
            let quad = [c - u - v * s, c + u * t - v, c + u + v, c - u * s + v * t];
            let p = Vec3::new(r(), r(), r()) * 3.0;
            let n = Vec3::new(r(), r(), r()).normalize_or(Vec3::Z);
            let split = [
                quad[0],
                quad[1],
                quad[2],
                quad[3],
                0.5 * (quad[3] + quad[0]),
            ];
            let (four, five) = (
                point_to_polygon(p, n, &quad),
                point_to_polygon(p, n, &split),
            );
            worst = worst.max((four - five).abs() / five.max(1e-3));
        }
        assert!(worst < 1e-4, "{worst}");
    }

    #[test]
    fn near_field_rays_follow_the_receivers_area_below_a_64th_of_the_shooter() {
        assert_eq!(near_field_density(1.0 / 25.0, 1.0), 1.0); // a default element
        assert_eq!(near_field_density(1.0 / 64.0, 1.0), 1.0);
        assert!((near_field_density(1.0 / 256.0, 1.0) - 0.25).abs() < 1e-6);
        assert!(near_field_density(0.0, 1.0) > 0.0);
        assert_eq!(near_field_density(1.0, 0.0), 1.0);
    }

    #[test]
    fn the_fast_atan2_agrees_with_libm() {
        let mut worst: f64 = 0.0;
        for i in 0..=2000 {
            let angle = std::f64::consts::PI * f64::from(i) / 2000.0;
            for r in [1e-6f64, 1.0, 1e6] {
                let (y, x) = ((angle.sin() * r) as f32, (angle.cos() * r) as f32);
                let exact = f64::from(y).atan2(f64::from(x));
                worst = worst.max((f64::from(atan2_positive(y, x)) - exact).abs());
            }
        }
        assert!(worst < 5e-7, "{worst:e}");
        assert_eq!(atan2_positive(0.0, 0.0), 0.0);
    }
    use glam::vec3;

    /// Differential area parallel to an a×b rectangle at distance c below one corner
    /// (Howell's catalogue): F = (1/2π)[A/√(1+A²)·atan(B/√(1+A²)) + B/√(1+B²)·atan(A/√(1+B²))].
    fn corner(a: f64, b: f64, c: f64) -> f64 {
        let (x, y) = (a / c, b / c);
        let sx = (1.0 + x * x).sqrt();
        let sy = (1.0 + y * y).sqrt();
        (x / sx * (y / sx).atan() + y / sy * (x / sy).atan()) / (2.0 * std::f64::consts::PI)
    }

    #[test]
    fn corner_of_unit_square_matches_the_closed_form_and_ignores_orientation() {
        let ccw = [Vec3::Z, Vec3::X + Vec3::Z, Vec3::ONE, Vec3::Y + Vec3::Z];
        let f = point_to_polygon(Vec3::ZERO, Vec3::Z, &ccw) as f64;
        assert!(
            (f - 0.138532).abs() < 1e-6 && (f - corner(1.0, 1.0, 1.0)).abs() < 1e-6,
            "{f}"
        );
        let mut cw = ccw;
        cw.reverse();
        assert_eq!(point_to_polygon(Vec3::ZERO, Vec3::Z, &cw), f as f32);
    }

    #[test]
    fn polygon_below_or_in_the_tangent_plane_gives_zero_and_straddling_is_clipped() {
        let sq = |z: f32| {
            [
                vec3(-1.0, -1.0, z),
                vec3(1.0, -1.0, z),
                vec3(1.0, 1.0, z),
                vec3(-1.0, 1.0, z),
            ]
        };
        assert_eq!(point_to_polygon(Vec3::ZERO, Vec3::Z, &sq(-1.0)), 0.0);
        assert_eq!(point_to_polygon(Vec3::ZERO, Vec3::Z, &sq(0.0)), 0.0);
        // A vertical square straddling the tangent plane: only its upper half counts.
        let wall = [
            vec3(-1.0, 1.0, -1.0),
            vec3(1.0, 1.0, -1.0),
            vec3(1.0, 1.0, 1.0),
            vec3(-1.0, 1.0, 1.0),
        ];
        let upper = [
            vec3(-1.0, 1.0, 0.0),
            vec3(1.0, 1.0, 0.0),
            vec3(1.0, 1.0, 1.0),
            vec3(-1.0, 1.0, 1.0),
        ];
        let a = point_to_polygon(Vec3::ZERO, Vec3::Z, &wall);
        let b = point_to_polygon(Vec3::ZERO, Vec3::Z, &upper);
        assert!(a > 0.0 && (a - b).abs() < 1e-6);
    }

    #[test]
    fn one_sided_shooters_do_not_light_their_back() {
        let v = [Vec3::Z, Vec3::Y + Vec3::Z, Vec3::ONE, Vec3::X + Vec3::Z];
        let down = Shooter::new(0, &v, false).unwrap();
        assert!(down.normal().z < 0.0);
        assert!(point_to_shooter(Vec3::ZERO, Vec3::Z, &down) > 0.13);
        assert_eq!(point_to_shooter(vec3(0.0, 0.0, 2.0), -Vec3::Z, &down), 0.0);
        let both = Shooter::new(0, &v, true).unwrap();
        assert!(point_to_shooter(vec3(0.0, 0.0, 2.0), -Vec3::Z, &both) > 0.13);
    }
}
