//! Lights that are not surfaces: exact transfer to receivers with shadow rays.
//!
//! A point light of intensity I (W·sr⁻¹) at distance d gives irradiance E = I·cosθ/d² at a
//! point whose normal makes angle θ with the direction to the light; a spot light scales I by
//! its cone falloff; a directional light of irradiance E₀ gives E₀·cosθ. Each is multiplied
//! by the visibility of the light from the point.
//!
//! An element receives the mean of that over its area: for a point light the power it takes
//! is I·Ω, with Ω the element's solid angle seen from the light (Van Oosterom & Strackee
//! 1983), so a light close to a wall puts exactly its 4π·I into a closed room, where sampling
//! I·cosθ/d² at element centres does not. Each element is split into sub-triangles (2 per
//! edge, more where it subtends a large angle or a cone edge crosses it), each with its solid
//! angle, its falloff and its shadow ray; where those rays disagree, a shadow edge crosses the
//! element and it is sampled again at 4 per edge.

use glam::{DVec3, Vec3};
use radiosity_formfactor::Visibility;
use radiosity_geom::triangle_area;
use radiosity_mesh::{ElementId, Mesh};
use radiosity_scene::{Light, LightKind, PointSource};
use rayon::prelude::*;

use crate::sky;

/// The spot cone's falloff at angle `theta` (radians) from its axis: 1 inside the inner
/// half-angle, 0 beyond the outer, and a ramp linear in angle between them — the falloff
/// Mitsuba 3's `spot` emitter uses (`beam_width` inner, `cutoff_angle` outer), so the two
/// renderers agree on the same scene.
pub fn spot_falloff(theta: f32, inner_deg: f32, outer_deg: f32) -> f32 {
    let (inner, outer) = (inner_deg.to_radians(), outer_deg.to_radians());
    if theta <= inner {
        1.0
    } else if theta >= outer {
        0.0
    } else {
        (outer - theta) / (outer - inner)
    }
}

/// Radiant power a light emits, W per channel: 4π·I for a point light, 2π·I·∫ falloff(θ)
/// sinθ dθ for a spot (by 4096-interval midpoint quadrature). A directional light and a sky
/// have no finite power; `None`, and the solver counts what reaches the scene instead.
pub fn emitted_power(light: &LightKind) -> Option<DVec3> {
    match *light {
        LightKind::Point { intensity, .. } => {
            Some(intensity.as_dvec3() * 4.0 * std::f64::consts::PI)
        }
        LightKind::Spot {
            inner_angle_deg,
            outer_angle_deg,
            intensity,
            ..
        } => {
            let outer = f64::from(outer_angle_deg).to_radians();
            let n = 4096;
            let h = outer / f64::from(n);
            let integral: f64 = (0..n)
                .map(|k| {
                    let theta = (f64::from(k) + 0.5) * h;
                    f64::from(spot_falloff(theta as f32, inner_angle_deg, outer_angle_deg))
                        * theta.sin()
                        * h
                })
                .sum();
            Some(intensity.as_dvec3() * 2.0 * std::f64::consts::PI * integral)
        }
        LightKind::Directional { .. } | LightKind::Sky { .. } => None,
    }
}

/// Sub-triangles per element edge are chosen so that each subtends at most about this angle
/// (radians) from a point light.
const SUB_ANGLE: f32 = 0.1;

/// The most sub-triangles per edge of an element's triangle (16 sub-triangles each).
const MAX_SUB: usize = 4;

/// Mean irradiance (W·m⁻² per channel) that `light` delivers over the planar element with
/// counter-clockwise `corners` (3 or 4), unit normal `n` and `area`, shadows included; and the
/// shadow rays traced. `ray_length` bounds rays towards a directional light or the sky. A sky
/// is estimated by [`crate::sky::element_irradiance`] with random-number key 0 here; the
/// solver gives each element its own key.
pub fn element_irradiance(
    light: &LightKind,
    vis: &Visibility,
    corners: &[Vec3],
    n: Vec3,
    area: f32,
    ray_length: f32,
) -> (Vec3, u64) {
    if area <= 0.0 || corners.len() < 3 {
        return (Vec3::ZERO, 0);
    }
    if let LightKind::Sky {
        radiance,
        distribution,
    } = *light
    {
        return sky::element_irradiance(radiance, distribution, vis, corners, n, ray_length, 0);
    }
    let centre = corners.iter().copied().sum::<Vec3>() / corners.len() as f32;
    if let LightKind::Directional {
        direction,
        irradiance,
    } = *light
    {
        // Uniform over a planar element: only the shadow varies.
        let to_light = -direction;
        let cos = n.dot(to_light);
        if cos <= 0.0 {
            return (Vec3::ZERO, 0);
        }
        let (lit, rays) = adaptive(corners, 1, |a, b, c, weight| {
            let p = (a + b + c) / 3.0;
            let visible = !vis.is_occluded(p + n * vis.epsilon(), to_light, ray_length);
            Some((visible, weight))
        });
        return (irradiance * (cos * lit as f32), rays);
    }
    let Some(PointSource {
        position,
        intensity,
        cone: spot,
    }) = light.point_source()
    else {
        return (Vec3::ZERO, 0); // every other light is a point source
    };
    // One-sided and planar: the whole element faces the light, or none of it does.
    if (position - centre).dot(n) <= 0.0 {
        return (Vec3::ZERO, 0);
    }
    let d = position.distance(centre);
    let angle = area.sqrt() / d.max(f32::MIN_POSITIVE);
    let mut k = ((angle / SUB_ANGLE).ceil() as usize).clamp(1, MAX_SUB);
    if let Some((axis, inner, outer)) = spot {
        // Where a cone angle, at which the falloff bends, crosses the element: the finest.
        let theta = (centre - position)
            .normalize_or_zero()
            .dot(axis)
            .clamp(-1.0, 1.0)
            .acos();
        let spans = |edge: f32| (theta - edge.to_radians()).abs() <= angle;
        if spans(inner) || spans(outer) {
            k = MAX_SUB;
        }
    }
    let (sum, rays) = adaptive(corners, k, |a, b, c, _| {
        let p = (a + b + c) / 3.0;
        let falloff = match spot {
            None => 1.0,
            Some((axis, inner, outer)) => {
                let from_light = (p - position).normalize_or_zero();
                let theta = from_light.dot(axis).clamp(-1.0, 1.0).acos();
                spot_falloff(theta, inner, outer)
            }
        };
        if falloff <= 0.0 {
            return None;
        }
        let origin = p + n * vis.epsilon();
        let ray = position - origin;
        let length = ray.length();
        let visible =
            length <= 0.0 || !vis.is_occluded(origin, ray / length, length * (1.0 - 1e-6));
        Some((visible, f64::from(falloff) * solid_angle(position, a, b, c)))
    });
    (intensity * (sum / f64::from(area)) as f32, rays)
}

/// Sums `f`'s values over the sub-triangles (see [`for_each_triangle`]) where it reports the
/// light visible, at `k` (at least 2) sub-triangles per edge, and again at [`MAX_SUB`] where
/// the shadow rays disagree (a shadow edge crosses the element). `f` returns `None` where no
/// light arrives (no ray traced), else the visibility and the value. Returns the sum and the
/// rays traced.
fn adaptive(
    corners: &[Vec3],
    k: usize,
    mut f: impl FnMut(Vec3, Vec3, Vec3, f64) -> Option<(bool, f64)>,
) -> (f64, u64) {
    let mut pass = |k: usize, rays: &mut u64| {
        let (mut sum, mut lit, mut dark) = (0.0f64, 0u32, 0u32);
        for_each_triangle(corners, k, |a, b, c, weight| {
            if let Some((visible, value)) = f(a, b, c, weight) {
                *rays += 1;
                if visible {
                    lit += 1;
                    sum += value;
                } else {
                    dark += 1;
                }
            }
        });
        (sum, lit > 0 && dark > 0)
    };
    let mut rays = 0;
    let k = k.max(2);
    let (sum, mixed) = pass(k, &mut rays);
    if mixed && k < MAX_SUB {
        (pass(MAX_SUB, &mut rays).0, rays)
    } else {
        (sum, rays)
    }
}

/// Calls `f(a, b, c, weight)` for the k² sub-triangles of each triangle of the fan over
/// `corners` (a barycentric lattice), with `weight` the sub-triangle's share of the polygon's
/// area.
fn for_each_triangle(corners: &[Vec3], k: usize, mut f: impl FnMut(Vec3, Vec3, Vec3, f64)) {
    let c0 = corners[0];
    let n_fan = corners.len() - 2;
    let fan_area = |t: usize| f64::from(triangle_area(c0, corners[t + 1], corners[t + 2]));
    let total: f64 = (0..n_fan).map(fan_area).sum();
    if total <= 0.0 {
        return;
    }
    let inv = 1.0 / k as f32;
    for t in 0..n_fan {
        let (b, c) = (corners[t + 1], corners[t + 2]);
        let weight = fan_area(t) / total / (k * k) as f64;
        // Lattice point (i, j): c0 + (i·(b − c0) + j·(c − c0)) / k.
        let at =
            |i: usize, j: usize| c0 + (b - c0) * (i as f32 * inv) + (c - c0) * (j as f32 * inv);
        for i in 0..k {
            for j in 0..k - i {
                f(at(i, j), at(i + 1, j), at(i, j + 1), weight);
                if i + j + 1 < k {
                    f(at(i + 1, j), at(i + 1, j + 1), at(i, j + 1), weight);
                }
            }
        }
    }
}

/// The solid angle (sr) the triangle `a b c` subtends at `o` (Van Oosterom & Strackee 1983):
/// tan(Ω/2) = |a·(b×c)| / (abc + (a·b)c + (a·c)b + (b·c)a), vectors from `o`, in f64.
pub fn solid_angle(o: Vec3, a: Vec3, b: Vec3, c: Vec3) -> f64 {
    let (a, b, c) = ((a - o).as_dvec3(), (b - o).as_dvec3(), (c - o).as_dvec3());
    let (la, lb, lc) = (a.length(), b.length(), c.length());
    let numerator = a.dot(b.cross(c)).abs();
    let denominator = la * lb * lc + a.dot(b) * lc + a.dot(c) * lb + b.dot(c) * la;
    2.0 * numerator.atan2(denominator)
}

/// The power of `lights` that have yet to shoot, held unshot until they do (a directional
/// light's is counted when it reaches the scene).
pub(crate) fn pending_power(lights: &[Light]) -> DVec3 {
    lights.iter().filter_map(|l| emitted_power(&l.kind)).sum()
}

/// The mean irradiance `light` gives each of `elements` (see [`element_irradiance`]),
/// and the shadow rays traced, each ray at most `ray_length` long; a sky's rays draw their
/// random numbers from `seed` and the element.
pub(crate) fn light_on_elements(
    light: &LightKind,
    mesh: &Mesh,
    vis: &Visibility,
    elements: &[ElementId],
    ray_length: f32,
    seed: u64,
) -> (Vec<Vec3>, u64) {
    if let LightKind::Sky {
        radiance,
        distribution,
    } = *light
    {
        let sky = sky::SkyRays {
            radiance,
            distribution,
            vis,
            ray_length,
        };
        return sky::on_elements(&sky, mesh, elements, seed);
    }
    let results: Vec<(Vec3, u64)> = elements
        .par_iter()
        .map(|&e| {
            let mut corners = [Vec3::ZERO; 4];
            let vertices = mesh.element_vertices(e);
            for (c, v) in corners.iter_mut().zip(vertices) {
                *c = mesh.positions()[v.index()];
            }
            element_irradiance(
                light,
                vis,
                &corners[..vertices.len()],
                mesh.element_normals()[e.index()],
                mesh.element_areas()[e.index()],
                ray_length,
            )
        })
        .collect();
    let rays = results.iter().map(|r| r.1).sum();
    (results.into_iter().map(|r| r.0).collect(), rays)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn falloff_ramps_linearly_between_the_cone_angles() {
        assert_eq!(spot_falloff(0.0, 10.0, 20.0), 1.0);
        assert_eq!(spot_falloff(10f32.to_radians(), 10.0, 20.0), 1.0);
        assert!((spot_falloff(15f32.to_radians(), 10.0, 20.0) - 0.5).abs() < 1e-6);
        assert_eq!(spot_falloff(20f32.to_radians(), 10.0, 20.0), 0.0);
        assert_eq!(spot_falloff(1.0, 10.0, 20.0), 0.0);
    }

    #[test]
    fn solid_angles_match_closed_forms() {
        // A cube's face seen from its centre: 4π/6, as two triangles.
        let o = Vec3::ZERO;
        let [a, b, c, d] = [
            Vec3::new(-1.0, -1.0, 1.0),
            Vec3::new(1.0, -1.0, 1.0),
            Vec3::new(1.0, 1.0, 1.0),
            Vec3::new(-1.0, 1.0, 1.0),
        ];
        let face = solid_angle(o, a, b, c) + solid_angle(o, a, c, d);
        assert!(
            (face - 4.0 * std::f64::consts::PI / 6.0).abs() < 1e-6,
            "{face}"
        );
        // A small triangle far away: its area × cosθ / d².
        let (p, q, r) = (
            Vec3::new(10.0, 0.0, 0.0),
            Vec3::new(10.0, 0.01, 0.0),
            Vec3::new(10.0, 0.0, 0.01),
        );
        let far = solid_angle(o, p, q, r);
        assert!((far / (0.5e-4 / 100.0) - 1.0).abs() < 1e-3, "{far}");
        // A lattice of sub-triangles covers the polygon once: the sub-solid angles add up.
        let quad = [a, b, c, d];
        for k in 1..=4 {
            let mut sum = 0.0;
            let mut weights = 0.0;
            for_each_triangle(&quad, k, |a, b, c, w| {
                sum += solid_angle(o, a, b, c);
                weights += w;
            });
            assert!(
                (sum - face).abs() < 1e-5 && (weights - 1.0).abs() < 1e-12,
                "{k}"
            );
        }
    }

    #[test]
    fn spot_power_matches_the_closed_form_of_a_hard_cone() {
        // inner = outer: a hard cone of half-angle α emits 2π·I·(1 − cos α).
        let light = LightKind::Spot {
            position: Vec3::ZERO,
            direction: Vec3::NEG_Y,
            inner_angle_deg: 30.0,
            outer_angle_deg: 30.0,
            intensity: Vec3::ONE,
        };
        let p = emitted_power(&light).unwrap().x;
        let exact = 2.0 * std::f64::consts::PI * (1.0 - 30f64.to_radians().cos());
        assert!((p / exact - 1.0).abs() < 1e-3, "{p} vs {exact}");
        let point = LightKind::Point {
            position: Vec3::ZERO,
            intensity: Vec3::splat(2.0),
        };
        assert!((emitted_power(&point).unwrap().y - 8.0 * std::f64::consts::PI).abs() < 1e-9);
    }
}
