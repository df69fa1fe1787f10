//! Ray-cast form factors (Wallace, Elmquist & Haines 1989): stratified samples on the shooter,
//! each a small disc seen from the receiver, times its visibility ray.

use std::f32::consts::{PI, TAU};

use crate::Result;
use crate::error::{check_at_most, check_non_negative, check_parameter};
use crate::kernel::{FacingReceiver, PointShot};
use crate::sampling::{PolygonSampler, Rng, grid_side, hash3};
use crate::visibility::Visibility;

/// Settings of the ray-cast estimator.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RaycastParams {
    /// Samples per steradian of the solid angle the shooter subtends (estimated from its area and
    /// its nearest possible distance), before clamping and rounding up to a square grid.
    pub samples_per_steradian: f32,
    /// Fewest samples per receiver.
    pub min_samples: u32,
    /// Most samples per receiver.
    pub max_samples: u32,
    /// A sample's cell is split into 2 × 2 while its area ΔA exceeds this fraction of π r²
    /// (the disc form's relative bias is about ΔA/(π r²), so this bounds the near-field bias).
    pub split_ratio: f32,
    /// Most times a cell is split (each split traces up to 4 rays for 1).
    pub max_splits: u32,
    /// Seed of the stratified jitter; a shooter–receiver pair always draws the same samples.
    pub seed: u64,
}

impl RaycastParams {
    /// Few rays: visible noise in penumbrae, about 1% bias next to shared edges.
    pub const fn draft() -> Self {
        Self {
            samples_per_steradian: 16.0,
            min_samples: 1,
            max_samples: 64,
            split_ratio: 0.05,
            max_splits: 2,
            seed: 0x5eed_ca57,
        }
    }

    /// Many rays: the reference setting.
    pub const fn high() -> Self {
        Self {
            samples_per_steradian: 256.0,
            min_samples: 16,
            max_samples: 1024,
            split_ratio: 0.001,
            max_splits: 6,
            seed: 0x5eed_ca57,
        }
    }
}

impl RaycastParams {
    /// Checks the settings' ranges.
    pub fn validate(&self) -> Result<()> {
        check_non_negative("samples per steradian", self.samples_per_steradian)?;
        let (min, max) = (self.min_samples, self.max_samples);
        let in_range = (1..=1 << 20).contains(&max) && min <= max;
        check_parameter("max samples", max, in_range)?;
        check_at_most("max splits", self.max_splits, 8)?;
        check_non_negative("split ratio", self.split_ratio)
    }
}

impl Default for RaycastParams {
    /// 64 samples per steradian, between 4 and 256 per receiver, cells split down to 0.1% of
    /// π r², five times at most: fine splits, because the disc form reads low next to the
    /// shooter's edges (`docs/performance.md#design-notes-radiosity-formfactor`).
    fn default() -> Self {
        Self {
            samples_per_steradian: 64.0,
            min_samples: 4,
            max_samples: 256,
            split_ratio: 0.001,
            max_splits: 5,
            seed: 0x5eed_ca57,
        }
    }
}

/// One receiver: Σₖ Vₖ·ΔAₖ·cosθᵢ·cosθⱼ / (π r² + ΔAₖ), the disc form of Wallace et al., which
/// stays finite as r → 0. Returns (F_j→i, rays traced).
pub(crate) fn receiver(
    params: &RaycastParams,
    shot: &PointShot<'_>,
    at: FacingReceiver,
) -> (f32, u64) {
    // Only the part of the shooter above the receiver's tangent plane sends light: sample
    // that (nothing above: nothing arrives).
    let Some(part) = shot.sampler.above(at.p, at.n) else {
        return (0.0, 0);
    };
    let (vis, shooter) = (shot.vis, shot.shooter);
    // Solid angle bound from the nearest point of the shooter's bounding sphere.
    let near = (at.p.distance(shooter.centroid()) - shooter.radius()).max(1e-6 * shooter.radius());
    // (Of the part above the tangent plane.)
    let omega = (part.area() / (near * near)).min(TAU);
    let wanted = (params.samples_per_steradian * omega).clamp(
        params.min_samples.max(1) as f32,
        params.max_samples.max(1) as f32,
    );
    let m = grid_side(wanted);
    let mut cx = Cell {
        params,
        vis,
        sampler: &part,
        at,
        rng: Rng::new(hash3(params.seed, shooter.patch_idx() as u64, at.j as u64)),
        check_visibility: !vis.is_empty(),
        f: 0.0,
        rays: 0,
    };
    let size = 1.0 / m as f32;
    for k in 0..m * m {
        cx.cell((k % m) as f32 * size, (k / m) as f32 * size, size, 0);
    }
    (cx.f.min(1.0), cx.rays)
}

/// The state of one receiver's adaptive sampling of the shooter's parameter square.
struct Cell<'a> {
    params: &'a RaycastParams,
    vis: &'a Visibility,
    sampler: &'a PolygonSampler,
    at: FacingReceiver,
    rng: Rng,
    check_visibility: bool,
    f: f32,
    rays: u64,
}

impl Cell<'_> {
    /// One jittered sample in the cell [u0, u0 + size] × [v0, v0 + size], split into four where
    /// the sample's disc is large against its distance (Wallace et al.'s near-field subdivision).
    fn cell(&mut self, u0: f32, v0: f32, size: f32, depth: u32) {
        let (s, density) = self.sampler.map(
            u0 + self.rng.next_f32() * size,
            v0 + self.rng.next_f32() * size,
        );
        let da = density * size * size;
        let d = s - self.at.p;
        let r2 = d.length_squared();
        if depth < self.params.max_splits && da > self.params.split_ratio * PI * r2 {
            let half = 0.5 * size;
            for (du, dv) in [(0.0, 0.0), (half, 0.0), (0.0, half), (half, half)] {
                self.cell(u0 + du, v0 + dv, half, depth + 1);
            }
            return;
        }
        let cos_j = self.at.n.dot(d);
        let cos_i = -self.at.n_i.dot(d);
        if cos_j <= 0.0 || cos_i <= 0.0 {
            return;
        }
        if self.check_visibility {
            self.rays += 1;
            if !self.vis.is_visible(self.at.p, self.at.n, s, self.at.n_i) {
                return;
            }
        }
        // cosθᵢ·cosθⱼ = (d·nᵢ)(d·nⱼ)/r², taken before ΔA so that tiny scenes (1e-6 units)
        // do not underflow f32: the raw product ΔA·(d·nᵢ)·(d·nⱼ) is about length⁶.
        let cos_cos = cos_i * cos_j / r2;
        self.f += da * cos_cos / (PI * r2 + da);
    }
}
