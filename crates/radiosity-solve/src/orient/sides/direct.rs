//! Direct light on each side of a sample point: from point, spot and directional lights,
//! and from points over the emitting surfaces.

use glam::Vec3;
use radiosity_geom::luminance;
use radiosity_scene::{LightKind, Scene};

use super::super::{Faces, point_in_face, unit_random};
use super::{Context, EMITTER_PICKS, EMITTER_POOL, Sample};
use crate::lights::spot_falloff;

/// A point on an emitting surface: position, unit front normal (as the piece stands), the
/// face it lies on, whether that face is two-sided, and its share of the emitters' luminous
/// power (radiance × area).
#[derive(Clone, Copy, Debug)]
pub(super) struct EmitterPoint {
    pub(super) q: Vec3,
    pub(super) n: Vec3,
    pub(super) face: u32,
    pub(super) two_sided: bool,
    pub(super) weight: f32,
}

/// Whether face `f` emits.
pub(super) fn is_emitter(scene: &Scene, faces: &Faces, f: usize) -> bool {
    let polygon = faces.polygon(scene, f);
    scene.material(polygon.material).emission.max_element() > 0.0
}

/// Points over every emitting face, by area times luminance of its emission, stratified.
pub(super) fn emitter_pool(ctx: &Context<'_>) -> Vec<EmitterPoint> {
    let (scene, faces) = (ctx.scene, ctx.faces);
    let mut cdf = Vec::new();
    let mut ids = Vec::new();
    let mut total = 0.0f64;
    for f in 0..faces.len() {
        if is_emitter(scene, faces, f) {
            let l = luminance(scene.material(faces.polygon(scene, f).material).emission);
            total += f64::from(l) * f64::from(faces.areas[f]);
            cdf.push(total);
            ids.push(f);
        }
    }
    if ids.is_empty() || total <= 0.0 {
        return Vec::new();
    }
    let weight = (total / EMITTER_POOL as f64) as f32;
    (0..EMITTER_POOL)
        .map(|i| {
            let u = (i as f64 + f64::from(unit_random(1, i as u64, 0))) / EMITTER_POOL as f64;
            let k = cdf.partition_point(|&c| c < u * total).min(ids.len() - 1);
            let f = ids[k];
            EmitterPoint {
                q: point_in_face(faces, f, 2, i as u64),
                n: ctx.normals[f],
                face: f as u32,
                two_sided: faces.two_sided[f],
                weight,
            }
        })
        .collect()
}

impl Context<'_> {
    /// Luminance-weighted irradiance on the front and the back of sample `s` on piece `p`.
    pub(super) fn light(
        &self,
        p: usize,
        s: &Sample,
        i: u64,
        other_emitters: bool,
        rays: &mut u64,
    ) -> [f64; 2] {
        let n = self.normals[s.face];
        let mut sides = [0.0f64; 2];
        for light in &self.scene.lights {
            let (from_light, e) = match light.kind {
                LightKind::Directional {
                    direction,
                    irradiance,
                } => (-direction, luminance(irradiance)),
                _ => {
                    let Some(source) = light.kind.point_source() else {
                        continue;
                    };
                    let d = source.position - s.p;
                    let d2 = d.length_squared();
                    let mut e = luminance(source.intensity) / d2.max(f32::MIN_POSITIVE);
                    if let Some((axis, inner, outer)) = source.cone {
                        let theta = axis.dot(-d / d2.sqrt()).clamp(-1.0, 1.0).acos();
                        e *= spot_falloff(theta, inner, outer);
                    }
                    (d / d2.sqrt(), e)
                }
            };
            let cos = from_light.dot(n);
            if e <= 0.0 || cos == 0.0 || !from_light.is_finite() {
                continue;
            }
            let side_n = if cos > 0.0 { n } else { -n };
            let from = s.p + side_n * self.epsilon;
            let t_max = match light.kind {
                LightKind::Directional { .. } => self.reach,
                _ => light
                    .kind
                    .point_source()
                    .map_or(0.0, |src| (src.position - from).length()),
            };
            *rays += 1;
            if !self.visibility.is_occluded(from, from_light, t_max) {
                sides[usize::from(cos < 0.0)] += f64::from(e * cos.abs());
            }
        }
        if self.emitters.is_empty() {
            return sides;
        }
        let scale = self.emitters.len() as f32 / EMITTER_PICKS as f32;
        for k in 0..EMITTER_PICKS {
            let pick = unit_random(5, (p as u64) << 8 | i, k as u64);
            let e =
                &self.emitters[(pick * self.emitters.len() as f32) as usize % self.emitters.len()];
            if e.face as usize == s.face {
                continue;
            }
            let own = self.pieces.piece_of[e.face as usize] == p as u32;
            if !own && !other_emitters && !e.two_sided {
                continue;
            }
            let d = e.q - s.p;
            let d2 = d.length_squared();
            let (cos_p, cos_q) = (d.dot(n), -d.dot(e.n));
            if cos_p == 0.0 || cos_q == 0.0 || d2 <= 0.0 {
                continue;
            }
            // The emitter's front must face the point: as it stands, or, in the point's own
            // piece, as it would stand were the piece turned (the point's back).
            let faces_point = e.two_sided
                || if own {
                    (cos_q > 0.0) == (cos_p > 0.0)
                } else {
                    cos_q > 0.0
                };
            if !faces_point {
                continue;
            }
            let side_n = if cos_p > 0.0 { n } else { -n };
            let side_q = if cos_q > 0.0 { e.n } else { -e.n };
            *rays += 1;
            if self.visibility.is_visible(s.p, side_n, e.q, side_q) {
                let g = cos_p.abs() * cos_q.abs() / (d2 * d2);
                sides[usize::from(cos_p < 0.0)] += f64::from(e.weight * scale * g);
            }
        }
        sides
    }
}
