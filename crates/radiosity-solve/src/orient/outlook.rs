//! What one side of a point on a surface looks out on: how much of its view the scene fills,
//! and the sky's light through the rest.
//!
//! The side of a shell that faces away from everything (the outside of a closed room, of a
//! level) sees no geometry: whatever light falls there leaves the scene at its first bounce
//! and lights nothing else. Both the choice of sides ([`super::sides`]) and the measure of
//! light on backs ([`super::backs`]) weigh light by the share of the scene its side sees, so
//! that the sun and sky on a room's outside do not outvote the light through its window.

use glam::Vec3;
use radiosity_formfactor::Visibility;
use radiosity_geom::luminance;
use radiosity_scene::{Rgb, Scene, SkyDistribution};

use super::{cosine_direction, unit_random};

/// The scene's skies: radiance and distribution of each.
#[derive(Default)]
pub(crate) struct Skies(Vec<(Rgb, SkyDistribution)>);

impl Skies {
    /// Every sky light of `scene`.
    pub(crate) fn of(scene: &Scene) -> Self {
        Self(scene.lights.iter().filter_map(|l| l.kind.sky()).collect())
    }

    /// Whether the scene has no sky.
    pub(crate) fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// The skies' summed luminance towards unit direction `d` (zero below the horizon).
    pub(crate) fn luminance(&self, d: Vec3) -> f64 {
        self.0
            .iter()
            .map(|&(radiance, distribution)| {
                f64::from(luminance(distribution.radiance(radiance, d)))
            })
            .sum()
    }
}

/// What one side of a point sees.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Outlook {
    /// Share (cosine-weighted) of the side's view that meets geometry, in [0, 1].
    pub(crate) seen: f64,
    /// The skies' luminance-weighted irradiance through the rest.
    pub(crate) sky: f64,
}

/// Rays that measure outlooks: against `visibility`'s faces, at most `reach` long, seeing
/// `skies` where they escape.
pub(crate) struct Looker<'a> {
    pub(crate) visibility: &'a Visibility,
    pub(crate) skies: Skies,
    pub(crate) reach: f32,
}

impl Looker<'_> {
    /// The outlook of the side of unit normal `n` at `from` (already lifted off the surface),
    /// by `n_rays` cosine-distributed rays drawn from the hash streams `(stream + k, key)`;
    /// counts the rays in `rays`.
    pub(crate) fn outlook(
        &self,
        from: Vec3,
        n: Vec3,
        n_rays: usize,
        (stream, key): (u64, u64),
        rays: &mut u64,
    ) -> Outlook {
        let (mut hits, mut sky) = (0usize, 0.0f64);
        for k in 0..n_rays {
            let s = stream + k as u64;
            let dir = cosine_direction(n, unit_random(s, key, 0), unit_random(s, key, 1));
            *rays += 1;
            if self.visibility.is_occluded(from, dir, self.reach) {
                hits += 1;
            } else if !self.skies.is_empty() {
                sky += self.skies.luminance(dir);
            }
        }
        let n_rays = n_rays.max(1) as f64;
        Outlook {
            seen: hits as f64 / n_rays,
            sky: std::f64::consts::PI * sky / n_rays,
        }
    }
}
