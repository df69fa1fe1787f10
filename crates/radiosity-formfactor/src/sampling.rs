//! Deterministic random numbers and sampling: the project's one hash ([`mix64`], and [`hash3`]
//! built on it) and its conversion to a number in [0, 1) ([`unit_f32`]), shared by the form
//! factors, the sky and the orientation pass; and, inside this crate, stratified sample points
//! on a convex polygon.

use glam::Vec3;
use radiosity_geom::fan_areas;

use crate::MAX_SHOOTER_VERTICES;
use crate::geometry::clip_to_half_space;

/// SplitMix64's increment, the golden ratio's fraction in 64 bits: the `n`-th output of a
/// SplitMix64 generator seeded with `s` is [`mix64`]`(s + n · GOLDEN_GAMMA)`.
pub const GOLDEN_GAMMA: u64 = 0x9e37_79b9_7f4a_7c15;

/// SplitMix64's finaliser (Steele, Lea & Flood 2014, Stafford's variant 13): a bijection of
/// 64-bit values that scrambles every input bit into every output bit. Every random number in
/// the project is this of some combination of a seed and indices, so that each sample has its
/// own reproducible value whatever the thread count: [`hash3`] for the form factors, the
/// SplitMix64 sequence of an element's key for the sky, a weighted sum of (stream, sample,
/// coordinate) for the orientation pass.
///
/// ```
/// use radiosity_formfactor::sampling::mix64;
/// assert_eq!(mix64(0), 0);
/// assert_ne!(mix64(1), mix64(2));
/// ```
pub fn mix64(z: u64) -> u64 {
    let z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    let z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// Mixes a seed and two indices into one well-scrambled 64-bit value ([`mix64`]), so that
/// every shooter–receiver pair has its own reproducible stream whatever the thread count.
///
/// ```
/// use radiosity_formfactor::sampling::hash3;
/// assert_eq!(hash3(1, 2, 3), hash3(1, 2, 3));
/// assert_ne!(hash3(1, 2, 3), hash3(1, 3, 2));
/// ```
pub fn hash3(seed: u64, a: u64, b: u64) -> u64 {
    mix64(
        seed ^ a.wrapping_mul(GOLDEN_GAMMA) ^ b.wrapping_mul(0xc2b2_ae3d_27d4_eb4f).rotate_left(31),
    )
}

/// The top 24 bits of a hash as a number in [0, 1), every value exactly representable.
pub fn unit_f32(h: u64) -> f32 {
    (h >> 40) as f32 * (1.0 / (1u64 << 24) as f32)
}

/// A small counter-based generator (SplitMix64) for jitter inside strata.
#[derive(Clone, Debug)]
pub(crate) struct Rng(u64);

impl Rng {
    pub(crate) fn new(state: u64) -> Self {
        Self(state)
    }

    /// Uniform in [0, 1).
    pub(crate) fn next_f32(&mut self) -> f32 {
        self.0 = self.0.wrapping_add(GOLDEN_GAMMA);
        unit_f32(mix64(self.0))
    }
}

/// Stratified sampling of a convex polygon: `m × m` strata of equal parameter area.
///
/// Triangles use the area-preserving square-to-triangle warp, quads the bilinear map (weighted
/// by its Jacobian, exact for parallelograms), larger polygons a fan of triangles picked by
/// cumulative area. Every sample carries the area `ΔA` it stands for.
#[derive(Clone, Copy, Debug)]
pub(crate) struct PolygonSampler {
    kind: Kind,
    /// Room for a shooter clipped by a plane (one vertex more).
    v: [Vec3; MAX_SHOOTER_VERTICES + 1],
    n: usize,
    cumulative: [f32; MAX_SHOOTER_VERTICES + 1],
    area: f32,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Kind {
    Triangle,
    /// A parallelogram: the bilinear map is affine, its density the constant area.
    Parallelogram,
    Quad,
    Fan,
}

impl PolygonSampler {
    pub(crate) fn new(vertices: &[Vec3], area: f32) -> Self {
        let n = vertices.len();
        let mut v = [Vec3::ZERO; MAX_SHOOTER_VERTICES + 1];
        v[..n].copy_from_slice(vertices);
        let mut cumulative = [0.0; MAX_SHOOTER_VERTICES + 1];
        let mut total = 0.0;
        for (k, area) in fan_areas(&v[..n]).enumerate() {
            total += area;
            cumulative[k] = total;
        }
        let kind = match n {
            3 => Kind::Triangle,
            4 if ((v[0] + v[2]) - (v[1] + v[3])).length()
                <= 1e-6 * (v[2] - v[0]).length().max((v[3] - v[1]).length()) =>
            {
                Kind::Parallelogram
            }
            4 => Kind::Quad,
            _ => Kind::Fan,
        };
        Self {
            kind,
            v,
            n,
            cumulative,
            area,
        }
    }

    /// The sampler of the part of the polygon strictly above the plane through `p` with
    /// normal `n` (a receiver's tangent plane): `self` when all of it is above, `None` when
    /// nothing is. Where the plane cuts the polygon, samples of the whole would fall behind
    /// the receiver and count for nothing; these all land where light can come from.
    pub(crate) fn above(&self, p: Vec3, n: Vec3) -> Option<Self> {
        let poly = &self.v[..self.n];
        if poly.iter().all(|&v| (v - p).dot(n) > 0.0) {
            return Some(*self);
        }
        let mut clipped = [Vec3::ZERO; MAX_SHOOTER_VERTICES + 1];
        let count = clip_to_half_space(poly, p, n, &mut clipped);
        if count == 0 {
            return None;
        }
        let part = &clipped[..count];
        // A convex polygon's area: its fan's.
        let area: f32 = fan_areas(part).sum();
        (area > 0.0).then(|| Self::new(part, area))
    }

    /// The area sampled.
    pub(crate) fn area(&self) -> f32 {
        self.area
    }

    /// Sample `k` of `m × m`, jittered by `(xi1, xi2)` in [0, 1)²: the point and its area ΔA.
    #[inline]
    pub(crate) fn sample(&self, k: u32, m: u32, xi1: f32, xi2: f32) -> (Vec3, f32) {
        let inv_m = 1.0 / m as f32;
        let u = ((k % m) as f32 + xi1) * inv_m;
        let v = ((k / m) as f32 + xi2) * inv_m;
        let (p, density) = self.map(u, v);
        (p, density * inv_m * inv_m)
    }

    /// The point at parameters (u, v) ∈ [0, 1]² and the area density dA/(du dv) there.
    #[inline]
    pub(crate) fn map(&self, u: f32, v: f32) -> (Vec3, f32) {
        match self.kind {
            Kind::Triangle => (
                triangle_warp(self.v[0], self.v[1], self.v[2], u, v),
                self.area,
            ),
            Kind::Parallelogram => {
                let [a, b, d] = [self.v[0], self.v[1], self.v[3]];
                (a + (b - a) * u + (d - a) * v, self.area)
            }
            Kind::Quad => {
                let [a, b, c, d] = [self.v[0], self.v[1], self.v[2], self.v[3]];
                let p = a * ((1.0 - u) * (1.0 - v))
                    + b * (u * (1.0 - v))
                    + c * (u * v)
                    + d * ((1.0 - u) * v);
                let du = (b - a) * (1.0 - v) + (c - d) * v;
                let dv = (d - a) * (1.0 - u) + (c - b) * u;
                (p, du.cross(dv).length())
            }
            Kind::Fan => {
                // u picks a fan triangle by cumulative area and the position across it, v the
                // position along it: area-preserving, so the density is the polygon's area.
                let total = self.cumulative[self.n - 3];
                let x = u.min(1.0 - f32::EPSILON) * total;
                let mut t = 0;
                while t < self.n - 3 && self.cumulative[t] <= x {
                    t += 1;
                }
                let lo = if t == 0 { 0.0 } else { self.cumulative[t - 1] };
                let local = ((x - lo) / (self.cumulative[t] - lo)).clamp(0.0, 1.0);
                (
                    triangle_warp(self.v[0], self.v[t + 1], self.v[t + 2], local, v),
                    self.area,
                )
            }
        }
    }
}

/// Uniform map of the unit square onto a triangle (Shirley's square-to-triangle warp).
#[inline]
fn triangle_warp(a: Vec3, b: Vec3, c: Vec3, u: f32, v: f32) -> Vec3 {
    let su = u.sqrt();
    a * (1.0 - su) + b * (su * (1.0 - v)) + c * (su * v)
}

/// Side of the stratification grid for a wanted sample count: `ceil(sqrt(n))`, at least 1.
pub(crate) fn grid_side(n: f32) -> u32 {
    (n.max(1.0).sqrt().ceil() as u32).max(1)
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::vec3;

    fn check_moments(poly: &[Vec3], area: f32, centroid: Vec3) {
        let s = PolygonSampler::new(poly, area);
        let m = 16;
        let mut rng = Rng::new(5);
        let (mut sum_w, mut sum_p) = (0.0f64, Vec3::ZERO);
        for k in 0..m * m {
            let (p, w) = s.sample(k, m, rng.next_f32(), rng.next_f32());
            sum_w += w as f64;
            sum_p += p * w;
        }
        assert!(
            (sum_w as f32 - area).abs() < 2e-3 * area,
            "{sum_w} vs {area}"
        );
        let c = sum_p / sum_w as f32;
        assert!((c - centroid).length() < 1e-2, "{c} vs {centroid}");
    }

    #[test]
    fn samples_cover_triangles_quads_and_fans_with_the_right_area_and_centroid() {
        check_moments(
            &[Vec3::ZERO, Vec3::X, Vec3::Y],
            0.5,
            vec3(1.0 / 3.0, 1.0 / 3.0, 0.0),
        );
        // A trapezoid: the bilinear map is not area-preserving, so the Jacobian weights matter.
        let trap = [
            vec3(0.0, 0.0, 0.0),
            vec3(2.0, 0.0, 0.0),
            vec3(1.5, 1.0, 0.0),
            vec3(0.5, 1.0, 0.0),
        ];
        check_moments(&trap, 1.5, vec3(1.0, 4.0 / 9.0, 0.0));
        let hex: Vec<Vec3> = (0..6)
            .map(|k| {
                let a = k as f32 * std::f32::consts::TAU / 6.0;
                vec3(a.cos(), a.sin(), 0.0)
            })
            .collect();
        check_moments(&hex, 1.5 * 3f32.sqrt(), Vec3::ZERO);
    }

    #[test]
    fn random_numbers_are_uniform_and_reproducible() {
        let mut a = Rng::new(hash3(1, 2, 3));
        let mut b = Rng::new(hash3(1, 2, 3));
        let mean: f32 = (0..10_000).map(|_| a.next_f32()).sum::<f32>() / 10_000.0;
        assert!((mean - 0.5).abs() < 0.01);
        let mut c = Rng::new(hash3(1, 2, 3));
        assert_eq!(b.next_f32().to_bits(), c.next_f32().to_bits());
        assert_ne!(hash3(1, 2, 3), hash3(1, 3, 2));
    }
}
