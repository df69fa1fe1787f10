//! What the per-receiver kernels of a shot share: the receiver the shooter faces (the one place a
//! receiver behind a one-sided shooter or in its plane is turned away), the shooter's side of
//! the shot, and the parallel loop over receivers.

use glam::Vec3;
use rayon::prelude::*;

use crate::sampling::PolygonSampler;
use crate::visibility::Visibility;
use crate::{Receivers, Shooter};

/// One receiver of a shot that the shooter emits towards: receiver `j` (its index seeds its
/// random numbers) at `p`, with `n` the unit normal of its receiving side and `n_i` the
/// shooter's normal on the face that looks at `p`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct FacingReceiver {
    pub(crate) j: usize,
    pub(crate) p: Vec3,
    pub(crate) n: Vec3,
    pub(crate) n_i: Vec3,
}

impl FacingReceiver {
    /// Receiver `j` at `p` with normal `n`, or `None` if `p` is behind a one-sided `shooter` or
    /// in its plane (it receives nothing).
    pub(crate) fn new(shooter: &Shooter<'_>, j: usize, p: Vec3, n: Vec3) -> Option<Self> {
        shooter.facing_normal(p).map(|n_i| Self { j, p, n, n_i })
    }

    /// Receiver `j` of `receivers`, if it exists and `shooter` faces it.
    pub(crate) fn of(shooter: &Shooter<'_>, receivers: &Receivers<'_>, j: usize) -> Option<Self> {
        let (&p, &n) = receivers.points.get(j).zip(receivers.normals.get(j))?;
        Self::new(shooter, j, p, n)
    }
}

/// One shot's inputs, as [`crate::FormFactors::shoot`] takes them: the occluders, the shooter
/// and the receivers.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Shot<'a> {
    pub(crate) vis: &'a Visibility,
    pub(crate) shooter: &'a Shooter<'a>,
    pub(crate) receivers: &'a Receivers<'a>,
}

/// What a point kernel reads of one shot: the occluders, the shooter, and the sampler of its
/// polygon.
#[derive(Clone, Copy, Debug)]
pub(crate) struct PointShot<'a> {
    pub(crate) vis: &'a Visibility,
    pub(crate) shooter: &'a Shooter<'a>,
    pub(crate) sampler: PolygonSampler,
}

impl<'a> PointShot<'a> {
    pub(crate) fn new(vis: &'a Visibility, shooter: &'a Shooter<'a>) -> Self {
        Self {
            vis,
            shooter,
            sampler: PolygonSampler::new(shooter.vertices(), shooter.area()),
        }
    }
}

/// Runs `kernel` over every receiver that `shooter` faces, in parallel (at least `min_len`
/// receivers per task), writing its value to `out` (0 for the receivers it does not face), and
/// sums the rays it traced.
pub(crate) fn each_facing_receiver(
    shooter: &Shooter<'_>,
    receivers: &Receivers<'_>,
    out: &mut [f32],
    min_len: usize,
    kernel: impl Fn(FacingReceiver) -> (f32, u64) + Sync,
) -> u64 {
    out.par_iter_mut()
        .zip(receivers.points.par_iter().zip(receivers.normals))
        .enumerate()
        .with_min_len(min_len)
        .map(|(j, (o, (&p, &n)))| {
            let (f, rays) = FacingReceiver::new(shooter, j, p, n).map_or((0.0, 0), &kernel);
            *o = f;
            rays
        })
        .sum()
}
