//! Lights that are not surfaces: exact point-to-receiver transfer with a shadow ray.
//!
//! A point light of intensity I (W·sr⁻¹) at distance d gives irradiance E = I·cosθ/d² on a
//! receiver whose normal makes angle θ with the direction to the light; a spot light scales I
//! by its cone falloff; a directional light of irradiance E₀ gives E₀·cosθ. Each is multiplied
//! by the visibility of the light from the receiver.

use glam::{DVec3, Vec3};
use radiosity_formfactor::Visibility;
use radiosity_scene::LightKind;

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
/// sinθ dθ for a spot (by 4096-interval midpoint quadrature). A directional light has no
/// finite power; `None`, and the solver counts what reaches the scene instead.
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
        LightKind::Directional { .. } => None,
    }
}

/// Irradiance (W·m⁻² per channel) that `light` delivers at point `p` with unit normal `n`,
/// shadows included. `far` bounds rays towards a directional light (beyond the scene).
pub fn irradiance(light: &LightKind, vis: &Visibility, p: Vec3, n: Vec3, far: f32) -> Vec3 {
    match *light {
        LightKind::Point {
            position,
            intensity,
        } => point_irradiance(vis, p, n, position, intensity, 1.0),
        LightKind::Spot {
            position,
            direction,
            inner_angle_deg,
            outer_angle_deg,
            intensity,
        } => {
            let from_light = (p - position).normalize_or_zero();
            let theta = from_light.dot(direction).clamp(-1.0, 1.0).acos();
            let falloff = spot_falloff(theta, inner_angle_deg, outer_angle_deg);
            if falloff <= 0.0 {
                return Vec3::ZERO;
            }
            point_irradiance(vis, p, n, position, intensity, falloff)
        }
        LightKind::Directional {
            direction,
            irradiance,
        } => {
            let to_light = -direction;
            let cos = n.dot(to_light);
            if cos <= 0.0 || vis.is_occluded(p + n * vis.epsilon(), to_light, far) {
                Vec3::ZERO
            } else {
                irradiance * cos
            }
        }
    }
}

/// I·falloff·cosθ/d² at the surface point `p`; the shadow ray starts lifted off the surface
/// and stops just short of the light.
fn point_irradiance(
    vis: &Visibility,
    p: Vec3,
    n: Vec3,
    position: Vec3,
    intensity: Vec3,
    falloff: f32,
) -> Vec3 {
    let d = position - p;
    let d2 = d.length_squared();
    if d2 <= 0.0 {
        return Vec3::ZERO;
    }
    let to_light = d / d2.sqrt();
    let cos = n.dot(to_light);
    if cos <= 0.0 {
        return Vec3::ZERO;
    }
    let origin = p + n * vis.epsilon();
    let ray = position - origin;
    let length = ray.length();
    if length > 0.0 && vis.is_occluded(origin, ray / length, length * (1.0 - 1e-6)) {
        return Vec3::ZERO;
    }
    intensity * (falloff * cos / d2)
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
