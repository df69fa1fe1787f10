//! How much of the lights' direct power lands on the backs of one-sided faces, where the
//! solver neither reflects nor absorbs it: a scene wound inside out sends most of its light
//! there, and a bake should say so.
//!
//! Rays leave every light by its emission (point lights uniformly, spots by their falloff,
//! directional lights and skies over a disc that covers the scene, emitting faces
//! cosine-distributed from their fronts, both sides for two-sided ones), each carrying its
//! share of the power; where a ray first meets a one-sided face from behind, that power lands
//! on a back. Each landing counts in proportion to the share of the scene the lit side sees
//! (its [`Outlook`]): the sun and sky on the outside of a closed room, wound correctly, land
//! on backs that face nothing, and the light that matters is what comes in through its
//! windows. Where no light lands on a side that sees the scene (an object alone in the open),
//! every landing counts alike.

use std::collections::BTreeSet;

use glam::Vec3;
use radiosity_formfactor::Visibility;
use radiosity_geom::luminance;
use radiosity_scene::{LightKind, Scene};

use super::outlook::{Looker, Outlook, Skies};
use super::{Faces, cosine_direction, point_in_face, unit_random};
use crate::lights::spot_falloff;

/// Rays per point, spot or directional light or sky, and over all emitting faces together.
const RAYS_PER_SOURCE: usize = 4096;
/// Rays per landing that measure how much of the scene its lit side sees.
const OUTLOOK_RAYS: usize = 8;

/// Direct light on the backs of one-sided faces.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct BackLight {
    /// Luminous power landing on backs over the power landing on faces, each landing weighted
    /// by the share of the scene its lit side sees (every landing alike where none sees any),
    /// in [0, 1].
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
    let reach = 4.0 * visibility.diagonal();
    let looker = Looker {
        visibility,
        skies: Skies::default(),
        reach,
    };
    let mut n_rays = rays.len() as u64;
    // Power landing on faces and on backs, as it is and weighted by the scene seen, and the
    // faces lit from behind, all of them and those whose lit back sees the scene.
    let (mut all, mut weighted) = ([0.0f64; 2], [0.0f64; 2]);
    let (mut lit_backs, mut seen_backs) = (BTreeSet::new(), BTreeSet::new());
    for (r, &(origin, dir, power)) in rays.iter().enumerate() {
        let Some(hit) = visibility.closest_hit(origin, dir, reach) else {
            continue;
        };
        let f = hit.element as usize;
        let n = normals[f];
        let from_behind = dir.dot(n) > 0.0;
        let lit_n = if from_behind { -n } else { n };
        let at = origin + dir * hit.t + lit_n * visibility.epsilon();
        let Outlook { seen, .. } =
            looker.outlook(at, lit_n, OUTLOOK_RAYS, (40, r as u64), &mut n_rays);
        all[0] += power;
        weighted[0] += power * seen;
        if !faces.two_sided[f] && from_behind {
            all[1] += power;
            weighted[1] += power * seen;
            lit_backs.insert(f);
            if seen > 0.0 {
                seen_backs.insert(f);
            }
        }
    }
    let ([total, back], backs) = if weighted[0] > 0.0 {
        (weighted, seen_backs)
    } else {
        (all, lit_backs)
    };
    BackLight {
        fraction: if total > 0.0 { back / total } else { 0.0 },
        n_faces: backs.len(),
        rays: n_rays,
    }
}

/// Every source's rays.
fn source_rays(scene: &Scene, faces: &Faces, visibility: &Visibility) -> Vec<Ray> {
    let n = RAYS_PER_SOURCE;
    let mut rays = Vec::new();
    let (lo, hi) = scene.bounds();
    let (centre, radius) = ((lo + hi) * 0.5, 0.5 * (hi - lo).length().max(1e-30));
    let disc = Disc { centre, radius };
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
                    let power = f64::from(luminance(irradiance))
                        * std::f64::consts::PI
                        * f64::from(radius * radius)
                        / n as f64;
                    rays.push((disc.origin(direction, u, v), direction, power));
                }
                LightKind::Sky {
                    radiance,
                    distribution,
                } => {
                    // Towards the sky uniformly over the upper hemisphere (y = u), through a
                    // disc that covers the scene: radiance × disc area × solid angle per ray.
                    let (s, phi) = ((1.0 - u * u).max(0.0).sqrt(), std::f32::consts::TAU * v);
                    let up = Vec3::new(s * phi.cos(), u, s * phi.sin());
                    let power = f64::from(luminance(distribution.radiance(radiance, up)))
                        * std::f64::consts::PI
                        * f64::from(radius * radius)
                        * std::f64::consts::TAU
                        / n as f64;
                    if power > 0.0 {
                        let (du, dv) = (
                            unit_random(24, l as u64, i as u64),
                            unit_random(25, l as u64, i as u64),
                        );
                        rays.push((disc.origin(-up, du, dv), -up, power));
                    }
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

/// The scene's bounding sphere, seen as a disc across any direction.
struct Disc {
    centre: Vec3,
    radius: f32,
}

impl Disc {
    /// Where a ray travelling along unit `direction` starts, outside the scene, uniformly
    /// over the disc across that direction from two numbers in [0, 1).
    fn origin(&self, direction: Vec3, u: f32, v: f32) -> Vec3 {
        let (a, b) = direction.any_orthonormal_pair();
        let (r, phi) = (self.radius * u.sqrt(), std::f32::consts::TAU * v);
        self.centre - direction * (2.0 * self.radius) + (a * phi.cos() + b * phi.sin()) * r
    }
}
