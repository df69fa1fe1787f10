//! How much of the lights' direct power lands on the backs of one-sided faces, where the
//! solver neither reflects nor absorbs it: a scene wound inside out sends most of its light
//! there, and a bake should say so.
//!
//! Rays leave every light by its emission (point lights uniformly, spots by their falloff,
//! directional lights over a disc that covers the scene, emitting faces cosine-distributed
//! from their fronts, both sides for two-sided ones), each carrying its share of the power;
//! where a ray first meets a one-sided face from behind, that power lands on a back.

use std::collections::BTreeSet;

use glam::Vec3;
use radiosity_formfactor::Visibility;
use radiosity_geom::luminance;
use radiosity_scene::{LightKind, Scene};

use super::{Faces, cosine_direction, point_in_face, unit_random};
use crate::lights::spot_falloff;

/// Rays per point, spot or directional light, and over all emitting faces together.
const RAYS_PER_SOURCE: usize = 4096;

/// Direct light on the backs of one-sided faces.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct BackLight {
    /// Luminous power landing on backs over the lights' luminous power (a directional light
    /// counts what reaches the scene), in [0, 1].
    pub fraction: f64,
    /// One-sided faces lit from behind.
    pub n_faces: usize,
    /// Rays cast to measure it.
    pub rays: u64,
}

impl BackLight {
    /// Whether most of the light lands on backs: a bake warns then.
    pub fn is_most(&self) -> bool {
        self.fraction > 0.5
    }
}

/// One ray of a source: origin, unit direction, power it carries (luminance).
type Ray = (Vec3, Vec3, f64);

/// Measures [`BackLight`] for `scene` as it is now (after any turning), with `faces` its
/// polygons and `visibility` their triangles.
pub(crate) fn measure(scene: &Scene, faces: &Faces, visibility: &Visibility) -> BackLight {
    let normals: Vec<Vec3> = (0..faces.len())
        .map(|f| faces.polygon(scene, f).normal())
        .collect();
    let rays = source_rays(scene, faces, visibility);
    let (mut total, mut back) = (0.0f64, 0.0f64);
    let mut lit_backs = BTreeSet::new();
    let reach = 4.0 * visibility.diagonal();
    for &(origin, dir, power) in &rays {
        // A directional light's rays (negative) count only where they reach the scene.
        let (directional, power) = (power < 0.0, power.abs());
        let hit = visibility.closest_hit(origin, dir, reach);
        if !directional || hit.is_some() {
            total += power;
        }
        if let Some(hit) = hit {
            let f = hit.element as usize;
            if !faces.two_sided[f] && dir.dot(normals[f]) > 0.0 {
                back += power;
                lit_backs.insert(f);
            }
        }
    }
    BackLight {
        fraction: if total > 0.0 { back / total } else { 0.0 },
        n_faces: lit_backs.len(),
        rays: rays.len() as u64,
    }
}

/// Every source's rays. A directional light's rays carry negative power until they hit (see
/// [`measure`]): only what reaches the scene counts.
fn source_rays(scene: &Scene, faces: &Faces, visibility: &Visibility) -> Vec<Ray> {
    let n = RAYS_PER_SOURCE;
    let mut rays = Vec::new();
    let (lo, hi) = scene.bounds();
    let (centre, radius) = ((lo + hi) * 0.5, 0.5 * (hi - lo).length().max(1e-30));
    let eps = visibility.epsilon();
    for (l, light) in scene.lights.iter().enumerate() {
        for i in 0..n {
            let (u, v) = (
                (i as f32 + unit_random(20, l as u64, i as u64)) / n as f32,
                unit_random(21, l as u64, i as u64),
            );
            match light.kind {
                LightKind::Directional {
                    direction,
                    irradiance,
                } => {
                    let (a, b) = direction.any_orthonormal_pair();
                    let (r, phi) = (radius * u.sqrt(), std::f32::consts::TAU * v);
                    let origin =
                        centre - direction * (2.0 * radius) + (a * phi.cos() + b * phi.sin()) * r;
                    let power = f64::from(luminance(irradiance))
                        * std::f64::consts::PI
                        * f64::from(radius * radius)
                        / n as f64;
                    rays.push((origin, direction, -power));
                }
                _ => {
                    let Some(source) = light.kind.point_source() else {
                        continue;
                    };
                    let z = 1.0 - 2.0 * u;
                    let s = (1.0 - z * z).max(0.0).sqrt();
                    let phi = std::f32::consts::TAU * v;
                    let dir = Vec3::new(s * phi.cos(), s * phi.sin(), z);
                    let mut power =
                        f64::from(luminance(source.intensity)) * 4.0 * std::f64::consts::PI
                            / n as f64;
                    if let Some((axis, inner, outer)) = source.cone {
                        let theta = axis.dot(dir).clamp(-1.0, 1.0).acos();
                        power *= f64::from(spot_falloff(theta, inner, outer));
                    }
                    if power > 0.0 {
                        rays.push((source.position, dir, power));
                    }
                }
            }
        }
    }
    // Emitting faces, by area times luminance.
    let mut cdf = Vec::new();
    let mut ids = Vec::new();
    let mut total = 0.0f64;
    for f in 0..faces.len() {
        let emission = scene.material(faces.polygon(scene, f).material).emission;
        let power = f64::from(luminance(emission)) * f64::from(faces.areas[f]);
        if power > 0.0 {
            let sides = if faces.two_sided[f] { 2.0 } else { 1.0 };
            total += power * std::f64::consts::PI * sides;
            cdf.push(total);
            ids.push(f);
        }
    }
    for i in 0..if ids.is_empty() { 0 } else { n } {
        let u = (i as f64 + f64::from(unit_random(22, i as u64, 0))) / n as f64;
        let k = cdf.partition_point(|&c| c < u * total).min(ids.len() - 1);
        let f = ids[k];
        let q = point_in_face(faces, f, 22, i as u64);
        let mut normal = faces.polygon(scene, f).normal();
        if faces.two_sided[f] && unit_random(23, i as u64, 4) < 0.5 {
            normal = -normal;
        }
        let dir = cosine_direction(
            normal,
            unit_random(23, i as u64, 5),
            unit_random(23, i as u64, 6),
        );
        rays.push((q + normal * eps, dir, total / n as f64));
    }
    rays
}
