//! The hemicube's per-receiver values after a pass: the exact point-to-polygon form factor times
//! the fraction of the receiver's element(s) the pass saw, rays where the z-buffer cannot tell.

use glam::Vec3;
use rayon::prelude::*;

use super::Hemicube;
use super::lookup::{Lookup, ZBuffer, eye_behind, look_up_reach, receiver_area};
use super::params::RECIPROCITY_FAR_RADII;
use crate::analytic::{self, AnalyticParams, near_field_density, point_to_polygon};
use crate::kernel::{FacingReceiver, PointShot, Shot, each_facing_receiver};
use crate::{NO_ELEMENT, ReceiverLinks, Result, Shooter};

impl Hemicube {
    /// The shot's values from the pass [`Hemicube::render`] just drew. Receivers within
    /// `near_field` (scene units) of the shooter's centroid take rays (see
    /// [`crate::HemicubeParams::near_field_radii`]; grouped receivers use the parameter directly).
    pub(super) fn receiver_values(
        &mut self,
        shot: Shot<'_>,
        out: &mut [f32],
        near_field: f32,
    ) -> Result<u64> {
        let Shot {
            vis,
            shooter,
            receivers,
        } = shot;
        let areas = receivers.element_areas;
        if let Some(g) = receivers.groups() {
            let rays = self.shoot_grouped(shot, g, out);
            self.remove_dark_parts(shot, out);
            return Ok(rays);
        }
        let p = &self.params;
        let reach_squared = near_field * near_field;
        let centroid = shooter.centroid();
        let centre = shooter.eye();
        let near_field = AnalyticParams {
            visibility_rays: p.near_field_rays,
            seed: p.seed,
        };
        let point = PointShot::new(vis, shooter);
        let (seen, covered) = (&self.seen, &self.covered);
        let links = receivers.links;
        let zbuf = ZBuffer {
            faces: &self.faces,
            frame: self.frame,
            centre,
            one_sided: !shooter.is_two_sided(),
        };
        let reciprocity = p.reciprocity && matches!(receivers.links, ReceiverLinks::Centres);
        let a_i = shooter.area();
        // Reciprocity needs a receiver far enough for the shooter's centre to stand for the
        // whole shooter.
        let far_squared = (RECIPROCITY_FAR_RADII * shooter.radius()).powi(2);
        // A pixel's width at unit distance, on the top face's finest part.
        let pixel_angle = 2.0 / p.resolution as f32;
        // Beyond the near field: the exact unoccluded value times what the z-buffer saw.
        let zbuffer_value = |at: FacingReceiver| -> (f32, u64) {
            let FacingReceiver {
                j,
                p: pt,
                n: nrm,
                n_i,
            } = at;
            let (s, c) = match links {
                // (Grouped receivers took `shoot_grouped` above.)
                ReceiverLinks::Centres | ReceiverLinks::Groups(_) => (seen[j], covered[j]),
                ReceiverLinks::Vertices { offsets, elements } => {
                    let range = offsets[j] as usize..offsets[j + 1] as usize;
                    let (mut s, mut c) = (0.0f32, 0.0f32);
                    for &e in elements.get(range).unwrap_or(&[]) {
                        s += seen.get(e as usize).copied().unwrap_or(0.0);
                        c += covered.get(e as usize).copied().unwrap_or(0.0);
                    }
                    (s, c)
                }
            };
            if c > 0.0 && s == 0.0 {
                return (0.0, 0); // covered pixels, all hidden: no need for the exact value
            }
            if reciprocity
                && pt.distance_squared(centroid) >= far_squared
                && let Some(&a_j) = areas.get(j).filter(|&&a| a > 0.0)
            {
                return (s * a_i / a_j, 0);
            }
            let f = point_to_polygon(pt, nrm, shooter.vertices());
            if f == 0.0 {
                return (0.0, 0);
            }
            if c > 0.0 {
                return (f * (s / c).min(1.0), 0);
            }
            // Smaller than a pixel: look the receiver up in the z-buffer (one-sided
            // shooters, whose last pass is the only one), else ask one ray to where the
            // hemicube looks from.
            let reach = look_up_reach(receivers, j, pt.distance(centre) * pixel_angle);
            let local = zbuf.to_local(pt);
            let lookup = zbuf.look_up(local, nrm, reach);
            // The z-buffer is trusted when it sees the receiver's plane. A pixel that shows
            // something nearer, well away from the receiver, is an occluder. Only what the
            // z-buffer cannot tell apart costs a ray: a neighbour close by, which may be
            // round a corner, and a coplanar one at grazing angles, which may lie beyond an
            // occluder standing on the plane between them (a partition on a wall).
            let far_from = |item: u32, depth: f32| {
                matches!(links, ReceiverLinks::Centres)
                    && receivers.points.get(item as usize).is_some_and(|&q| {
                        let sizes = areas.get(item as usize).map_or(0.0, |a| a.sqrt())
                            + areas.get(j).map_or(0.0, |a| a.sqrt());
                        q.distance(pt) > 2.0 * (sizes + depth * pixel_angle)
                    })
            };
            match lookup {
                Lookup::SeesPlane => (f, 0),
                // An occluder well away from the receiver (beyond both elements' sizes and
                // the pixel's footprint there) hides it; one close by may be a neighbour
                // round a corner that only the pixel's offset ray meets.
                Lookup::Nearer(item) if item != NO_ELEMENT && far_from(item, local.length()) => {
                    (0.0, 0)
                }
                _ => {
                    let visible = vis.is_visible(pt, nrm, centre, n_i);
                    (if visible { f } else { 0.0 }, 1)
                }
            }
        };
        let dark = shooter.dark_parts();
        let rays = each_facing_receiver(shooter, receivers, out, 256, |at| {
            let FacingReceiver { p: pt, n: nrm, .. } = at;
            // Near the shooter, and with the eye behind the receiver's plane, visibility
            // comes from rays, which find the dark parts dark.
            if pt.distance_squared(centroid) < reach_squared || eye_behind(centre, pt, nrm) {
                let density = near_field_density(receiver_area(receivers, at.j), a_i);
                return analytic::receiver(&near_field, &point, at, density);
            }
            let (f, rays) = zbuffer_value(at);
            // The z-buffer's values count the whole polygon: the dark parts' share goes.
            if f > 0.0 && !dark.is_empty() {
                return (f * open_share(pt, nrm, shooter), rays);
            }
            (f, rays)
        });
        Ok(rays)
    }

    /// Parts of the shooter that emit nothing: their share out of grouped receivers' values
    /// beyond the near field, which count the whole polygon (the near field's rays already
    /// found them dark). Receivers one by one take it in [`Hemicube::receiver_values`], where
    /// it is known which took rays.
    pub(super) fn remove_dark_parts(&self, shot: Shot<'_>, out: &mut [f32]) {
        let Shot {
            shooter, receivers, ..
        } = shot;
        let dark = shooter.dark_parts();
        if dark.is_empty() {
            return;
        }
        let reach = self.params.near_field_radii * shooter.radius();
        let reach_squared = reach * reach;
        let centroid = shooter.centroid();
        out.par_iter_mut()
            .zip(receivers.points.par_iter().zip(receivers.normals))
            .with_min_len(1024)
            .for_each(|(f, (&pt, &nrm))| {
                if *f > 0.0 && pt.distance_squared(centroid) >= reach_squared {
                    *f *= open_share(pt, nrm, shooter);
                }
            });
    }
}

/// The share of a shooter's exact form factor to a receiver at `pt` (normal `nrm`) that its
/// parts that emit light hold: 1 less its dark parts' share.
fn open_share(pt: Vec3, nrm: Vec3, shooter: &Shooter<'_>) -> f32 {
    let whole = analytic::point_to_shooter(pt, nrm, shooter);
    if whole <= 0.0 {
        return 1.0;
    }
    let dark: f32 = shooter
        .dark_parts()
        .iter()
        .map(|d| point_to_polygon(pt, nrm, d))
        .sum();
    (1.0 - dark / whole).max(0.0)
}
