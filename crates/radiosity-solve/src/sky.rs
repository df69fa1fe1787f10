//! The sky: light from every direction above the horizon that no surface blocks.
//!
//! An element receives E = ∫ L(ω)·V(ω)·cosθ dω over the directions ω above the horizon
//! (world y > 0), with V the visibility of the sky along ω and θ the angle from the element's
//! normal. The unoccluded value E_open has a closed form ([`open_irradiance`]); shadow rays
//! drawn with density cosθ/π estimate the visible share of it, E ≈ E_open·Σ L(ωᵢ)V(ωᵢ) / Σ
//! L(ωᵢ) over the directions drawn above the horizon (a ratio estimator: exact wherever every
//! ray sees the sky, or none does). The directions are stratified (an m × m grid of the unit
//! square mapped onto the cosine hemisphere by Shirley & Chiu's concentric map, one jittered
//! sample per stratum) and each ray leaves from its own point of the element, so the estimate
//! is the element's mean.
//!
//! A first pass of [`FIRST_SIDE`]² rays per element decides: where the rays of a patch's
//! other elements all see the sky, or none does, the element keeps its own first pass; where
//! they disagree, an edge of the visible sky (a window, an opening) lies within the patch's
//! view, and more rays refine the element: as many as the share of sky those other elements
//! saw calls for (fewer where most rays see the sky), at most [`MIXED_SIDE`]². Random numbers
//! come from a hash of the seed, the element and the ray, so the result is the same on any
//! thread count.

use glam::Vec3;
use radiosity_formfactor::Visibility;
use radiosity_formfactor::sampling::{GOLDEN_GAMMA, mix64};
use radiosity_geom::triangle_area;
use radiosity_mesh::{ElementId, Mesh};
use radiosity_scene::SkyDistribution;
use rayon::prelude::*;

/// Strata per side of the first pass (64 rays).
pub const FIRST_SIDE: usize = 8;

/// The most strata per side of the second pass, where the first pass saw both sky and
/// surfaces (at most 4,096 rays more).
pub const MIXED_SIDE: usize = 64;

/// Mean irradiance (W·m⁻² per channel) that a sky of `radiance` with `distribution` gives the
/// planar element with counter-clockwise `corners` (3 or 4) and unit normal `n`, shadows
/// included, and the shadow rays traced; rays are at most `ray_length` long and draw their
/// random numbers from `key` (see [`element_key`]). Alone, an element refines where its own
/// first-pass rays disagree; the solver decides per patch instead (see [`on_elements`]).
pub fn element_irradiance(
    radiance: Vec3,
    distribution: SkyDistribution,
    vis: &Visibility,
    corners: &[Vec3],
    n: Vec3,
    ray_length: f32,
    key: u64,
) -> (Vec3, u64) {
    let rays = SkyRays {
        radiance,
        distribution,
        vis,
        ray_length,
    };
    let mut sum = rays.pass(corners, n, key, FIRST_SIDE, 0);
    if sum.lit > 0 && sum.dark > 0 {
        sum.add(&rays.pass(corners, n, key, MIXED_SIDE, SECOND_STREAM));
    }
    (sum.irradiance(radiance, distribution, n), sum.rays)
}

/// The mean irradiance a sky gives each of `elements` of `mesh`, and the shadow rays traced.
/// Every element first traces [`FIRST_SIDE`]² rays; where the first passes of the other
/// elements of its patch saw both sky and surfaces, it traces more, as many as their share of
/// sky calls for (up to [`MIXED_SIDE`]²). Deciding by an element's own rays would bias it: one
/// whose few rays all missed a small window would keep the zero they found, and the room
/// would get too little light.
pub fn on_elements(
    sky: &SkyRays<'_>,
    mesh: &Mesh,
    elements: &[ElementId],
    seed: u64,
) -> (Vec<Vec3>, u64) {
    let (rays, radiance, distribution) = (sky, sky.radiance, sky.distribution);
    let corners = |e: ElementId| {
        let mut corners = [Vec3::ZERO; 4];
        let vertices = mesh.element_vertices(e);
        for (c, v) in corners.iter_mut().zip(vertices) {
            *c = mesh.positions()[v.index()];
        }
        (corners, vertices.len())
    };
    let normal = |e: ElementId| mesh.element_normals()[e.index()];
    let first: Vec<Pass> = elements
        .par_iter()
        .map(|&e| {
            let (c, k) = corners(e);
            rays.pass(&c[..k], normal(e), element_key(seed, e.0), FIRST_SIDE, 0)
        })
        .collect();
    // Per patch: how many of its elements' first passes saw the sky, how many saw
    // surfaces, and the rays of all of them that did each.
    let mut counts = vec![[0u64; 4]; mesh.n_patches()];
    for (e, pass) in elements.iter().zip(&first) {
        let c = &mut counts[mesh.element_patch()[e.index()].index()];
        c[0] += u64::from(pass.lit > 0);
        c[1] += u64::from(pass.dark > 0);
        c[2] += u64::from(pass.lit);
        c[3] += u64::from(pass.dark);
    }
    let results: Vec<(Vec3, u64)> = elements
        .par_iter()
        .zip(first)
        .map(|(&e, mut sum)| {
            let n = normal(e);
            // The other elements' rays decide, not the element's own: its estimate is then
            // unbiased (an element whose own rays all missed a small window is not left dark
            // for that reason).
            let c = counts[mesh.element_patch()[e.index()].index()];
            let others = [
                c[0] - u64::from(sum.lit > 0),
                c[1] - u64::from(sum.dark > 0),
            ];
            if others[0] > 0 && others[1] > 0 {
                let lit = c[2] - u64::from(sum.lit);
                let dark = c[3] - u64::from(sum.dark);
                let side = mixed_side(lit, dark);
                let (c, k) = corners(e);
                let key = element_key(seed, e.0);
                sum.add(&rays.pass(&c[..k], n, key, side, SECOND_STREAM));
            }
            (sum.irradiance(radiance, distribution, n), sum.rays)
        })
        .collect();
    let total = results.iter().map(|r| r.1).sum();
    (results.into_iter().map(|r| r.0).collect(), total)
}

/// Strata per side of the second pass of an element whose patch's other elements sent `lit`
/// first-pass rays that saw the sky and `dark` that did not. A ratio estimate of a sky share p
/// from N independent rays has a relative standard error of about √((1 − p)/(p·N)); the side
/// is chosen so that this is [`MIXED_ERROR`], between [`FIRST_SIDE`] and [`MIXED_SIDE`].
fn mixed_side(lit: u64, dark: u64) -> usize {
    let p = (lit as f64 / (lit + dark).max(1) as f64).max(1e-6);
    let n = (1.0 - p) / (p * MIXED_ERROR * MIXED_ERROR);
    (n.sqrt().ceil() as usize).clamp(FIRST_SIDE, MIXED_SIDE)
}

/// The relative standard error the second pass aims at (see [`mixed_side`]).
const MIXED_ERROR: f64 = 0.05;

/// What one pass of rays from an element found: the sky's radiance summed over the
/// directions drawn above the horizon (`all`) and over those of them that see the sky
/// (`seen`), with the counts of rays that did and did not.
#[derive(Clone, Copy, Debug, Default)]
struct Pass {
    all: Vec3,
    seen: Vec3,
    lit: u32,
    dark: u32,
    rays: u64,
}

impl Pass {
    fn add(&mut self, other: &Pass) {
        self.all += other.all;
        self.seen += other.seen;
        self.lit += other.lit;
        self.dark += other.dark;
        self.rays += other.rays;
    }

    /// The estimate: the open sky's irradiance times the share of it the rays saw.
    fn irradiance(&self, radiance: Vec3, distribution: SkyDistribution, n: Vec3) -> Vec3 {
        let share = Vec3::select(self.all.cmpgt(Vec3::ZERO), self.seen / self.all, Vec3::ZERO);
        open_irradiance(radiance, distribution, n) * share
    }
}

/// A sky and the scene its shadow rays are traced in.
#[derive(Clone, Copy, Debug)]
pub struct SkyRays<'a> {
    /// The sky's radiance (at the zenith for a CIE overcast sky), W·sr⁻¹·m⁻² per channel.
    pub radiance: Vec3,
    /// How the radiance varies with the angle from the zenith.
    pub distribution: SkyDistribution,
    /// What blocks the sky.
    pub vis: &'a Visibility,
    /// The longest ray, scene units.
    pub ray_length: f32,
}

impl SkyRays<'_> {
    /// One stratified pass of `side`² directions from the element with `corners` and normal
    /// `n`, its random numbers from `key` and `stream`.
    fn pass(&self, corners: &[Vec3], n: Vec3, key: u64, side: usize, stream: u64) -> Pass {
        let mut pass = Pass::default();
        if corners.len() < 3 || self.radiance.max_element() <= 0.0 {
            return pass;
        }
        let sampler = ElementSampler::new(corners, self.vis.epsilon());
        if sampler.total <= 0.0 {
            return pass;
        }
        let (t, b) = frame(n);
        let offset = n * self.vis.epsilon();
        for i in 0..side {
            for j in 0..side {
                let k = (i * side + j) as u64;
                let h = mix(key ^ stream, k);
                let (x, y) = concentric(
                    (i as f32 + unit(h)) / side as f32,
                    (j as f32 + unit(h >> 32)) / side as f32,
                );
                let z = (1.0 - x * x - y * y).max(0.0).sqrt();
                let w = (b * x + t * y + n * z).normalize_or_zero();
                if w.y <= 0.0 {
                    continue; // below the horizon: no sky there
                }
                let l = self.distribution.radiance(self.radiance, w);
                pass.all += l;
                let origin = sampler.point(mix(key ^ stream ^ POSITION_STREAM, k)) + offset;
                pass.rays += 1;
                if self.vis.is_occluded(origin, w, self.ray_length) {
                    pass.dark += 1;
                } else {
                    pass.lit += 1;
                    pass.seen += l;
                }
            }
        }
        pass
    }
}

/// The irradiance (W·m⁻² per channel) that an unoccluded sky gives a plane of unit normal `n`,
/// in closed form. With β the angle of `n` from the zenith, the plane sees the lune between
/// the horizon and its own tangent plane, over which ∫ cosθ dω = π(1 + cos β)/2 and
/// ∫ cosθ·cosθ_z dω = 2/3·((π − β) cos β + sin β) (θ from `n`, θ_z from the zenith).
pub fn open_irradiance(radiance: Vec3, distribution: SkyDistribution, n: Vec3) -> Vec3 {
    let pi = std::f64::consts::PI;
    let cos_beta = f64::from(n.y).clamp(-1.0, 1.0);
    let isotropic = pi * (1.0 + cos_beta) / 2.0;
    let factor = match distribution {
        SkyDistribution::Uniform => isotropic,
        SkyDistribution::CieOvercast => {
            let beta = cos_beta.acos();
            let zenith = 2.0 / 3.0 * ((pi - beta) * cos_beta + beta.sin());
            (isotropic + 2.0 * zenith) / 3.0
        }
    };
    radiance * factor as f32
}

/// The sky's random-number key of an element: a hash of the solver's seed and the element's
/// index, so every element has its own stream.
pub fn element_key(seed: u64, element: u32) -> u64 {
    mix(seed ^ 0x5359_4b59_5f4c_4947, u64::from(element))
}

/// Keeps the second pass's jitter apart from the first's.
const SECOND_STREAM: u64 = 0x2545_f491_4f6c_dd1d;

/// Keeps the rays' starting points apart from their directions.
const POSITION_STREAM: u64 = 0x9e6c_63d0_676a_9a99;

/// Tangent `t` (the world's up projected onto the element's plane, where it has one) and
/// bitangent `b` of the frame at normal `n`: with `t` uphill, the concentric map's y > 0 half
/// is the half of a vertical surface's hemisphere above the horizon.
fn frame(n: Vec3) -> (Vec3, Vec3) {
    let uphill = Vec3::Y - n * n.y;
    let t = if uphill.length_squared() > 1e-8 {
        uphill.normalize()
    } else {
        n.any_orthonormal_vector()
    };
    (t, n.cross(t))
}

/// Shirley & Chiu's concentric map of the unit square onto the unit disk: equal areas to
/// equal areas, strata kept compact; the square's halves v ≷ ½ map onto the disk's y ≷ 0.
fn concentric(u: f32, v: f32) -> (f32, f32) {
    let (a, b) = (2.0 * u - 1.0, 2.0 * v - 1.0);
    if a == 0.0 && b == 0.0 {
        return (0.0, 0.0);
    }
    let quarter = std::f32::consts::FRAC_PI_4;
    let (r, phi) = if a.abs() > b.abs() {
        (a, quarter * (b / a))
    } else {
        (b, 2.0 * quarter - quarter * (a / b))
    };
    (r * phi.cos(), r * phi.sin())
}

/// Points drawn uniformly by area over a convex polygon (its fan of triangles), pulled 1% of
/// the way towards its centroid, and at least enough to keep [`EDGE_MARGIN`] ray offsets from
/// every edge: rays from right beside a polygon's edge where it meets a wall grazed past the
/// wall's edge and out of a closed room (one in about 50,000 of a box's rays).
struct ElementSampler<'a> {
    corners: &'a [Vec3],
    /// The fan's triangle areas, cumulative.
    cumulative: [f32; 2],
    total: f32,
    centroid: Vec3,
    /// The fraction of the way to the centroid every point is moved.
    shrink: f32,
}

/// How many ray offsets ([`Visibility::epsilon`]) sample points keep from their polygon's
/// edges.
const EDGE_MARGIN: f32 = 4.0;

impl<'a> ElementSampler<'a> {
    fn new(corners: &'a [Vec3], epsilon: f32) -> Self {
        let c0 = corners[0];
        let first = triangle_area(c0, corners[1], corners[2]);
        let second = if corners.len() > 3 {
            triangle_area(c0, corners[2], corners[3])
        } else {
            0.0
        };
        let centroid = corners.iter().copied().sum::<Vec3>() / corners.len() as f32;
        let inner = (0..corners.len())
            .map(|k| {
                let (a, b) = (corners[k], corners[(k + 1) % corners.len()]);
                let edge = (b - a).normalize_or_zero();
                let d = centroid - a;
                (d - edge * d.dot(edge)).length()
            })
            .fold(f32::MAX, f32::min);
        Self {
            corners,
            cumulative: [first, first + second],
            total: first + second,
            centroid,
            shrink: (EDGE_MARGIN * epsilon / inner.max(f32::MIN_POSITIVE)).clamp(0.01, 0.5),
        }
    }

    /// The point of the polygon that the 64 random bits `h` pick.
    fn point(&self, h: u64) -> Vec3 {
        let pick = unit(h) * self.total;
        let t = usize::from(pick >= self.cumulative[0] && self.corners.len() > 3);
        let (a, b, c) = (self.corners[0], self.corners[t + 1], self.corners[t + 2]);
        let (mut s, mut r) = (unit(h >> 22), unit(h >> 43));
        if s + r > 1.0 {
            (s, r) = (1.0 - s, 1.0 - r);
        }
        let p = a + (b - a) * s + (c - a) * r;
        p + (self.centroid - p) * self.shrink
    }
}

/// The `index + 1`-th output of a SplitMix64 generator seeded with `key`: a well-scrambled
/// 64-bit value for every (key, index).
fn mix(key: u64, index: u64) -> u64 {
    mix64(key.wrapping_add(index.wrapping_add(1).wrapping_mul(GOLDEN_GAMMA)))
}

/// The low 21 bits of `h` as a number in [0, 1).
fn unit(h: u64) -> f32 {
    (h & 0x1f_ffff) as f32 * (1.0 / (1u64 << 21) as f32)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_concentric_map_splits_the_disk_at_the_square_s_middle() {
        for k in 0..1000 {
            let u = (k as f32 + 0.5) / 1000.0;
            for v in [0.01, 0.3, 0.49, 0.51, 0.7, 0.99] {
                let (x, y) = concentric(u, v);
                assert!(x * x + y * y <= 1.0 + 1e-6);
                assert_eq!(y > 0.0, v > 0.5, "{u} {v}");
            }
        }
    }

    #[test]
    fn open_irradiance_matches_quadrature_on_tilted_planes() {
        // Midpoint quadrature over the sphere in (θ_z, φ) of L(ω)·max(0, n·ω) above the
        // horizon.
        let (nt, np) = (800, 1600);
        for degrees in [0.0f32, 30.0, 90.0, 135.0, 180.0] {
            let beta = degrees.to_radians();
            let n = Vec3::new(beta.sin(), beta.cos(), 0.0);
            for distribution in SkyDistribution::ALL {
                let mut sum = 0.0f64;
                for i in 0..nt {
                    let theta = (i as f64 + 0.5) * std::f64::consts::FRAC_PI_2 / nt as f64;
                    for j in 0..np {
                        let phi = (j as f64 + 0.5) * std::f64::consts::TAU / np as f64;
                        let w = Vec3::new(
                            (theta.sin() * phi.cos()) as f32,
                            theta.cos() as f32,
                            (theta.sin() * phi.sin()) as f32,
                        );
                        let cos = f64::from(n.dot(w)).max(0.0);
                        let l = f64::from(distribution.radiance(Vec3::ONE, w).x);
                        sum += l * cos * theta.sin();
                    }
                }
                let quadrature = sum * std::f64::consts::FRAC_PI_2 / nt as f64
                    * std::f64::consts::TAU
                    / np as f64;
                let exact = f64::from(open_irradiance(Vec3::ONE, distribution, n).x);
                assert!(
                    (exact - quadrature).abs() < 1e-4,
                    "{degrees}° {distribution}: {exact} against {quadrature}"
                );
            }
        }
    }

    #[test]
    fn random_numbers_are_uniform() {
        let n = 100_000;
        let mean: f64 = (0..n)
            .map(|k| f64::from(unit(mix(7, k) >> 43)))
            .sum::<f64>()
            / n as f64;
        assert!((mean - 0.5).abs() < 0.005, "{mean}");
    }
}
