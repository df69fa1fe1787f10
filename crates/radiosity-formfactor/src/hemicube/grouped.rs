//! The hemicube's shot to receivers in groups: the groups' surfaces drawn instead of the
//! elements, visibility decided per group and, in groups partly hidden, per element.

use glam::Vec3;
use rayon::prelude::*;

use super::Hemicube;
use super::lookup::{Lookup, ZBuffer, eye_behind, look_up_reach, receiver_area};
use super::params::GROUP_FAR_RADII;
use crate::analytic::{self, AnalyticParams, near_field_density, point_to_polygon};
use crate::chunks::Chunks;
use crate::geometry::{distance_squared_to_triangle, index_vertices, mark_fan_quads};
use crate::kernel::{FacingReceiver, PointShot, Shot};
use crate::{GroupLinks, Receivers};

/// The buffers of shots to grouped receivers ([`GroupLinks`]): the groups' triangles as the
/// hemicube draws them, kept from shot to shot while the groups stay the same, and the per-group
/// and per-member values of the last shot.
#[derive(Debug, Default)]
pub(super) struct GroupCache {
    /// The groups' triangles and their groups that the drawn list was made from.
    source: Vec<[Vec3; 3]>,
    source_tags: Vec<u32>,
    /// The triangles' distinct vertices, and the triangles as indices into them.
    pub(super) positions: Vec<Vec3>,
    pub(super) indices: Vec<[u32; 3]>,
    /// Per triangle: whether it makes a quad with the next.
    pub(super) quads: Vec<bool>,
    /// Runs of the triangles with their boxes, for the faces' culling.
    pub(super) chunks: Chunks,
    /// Per group, whether all of it lies beyond [`GROUP_FAR_RADII`] (its elements take the
    /// classic value together, or none does).
    far: Vec<bool>,
    /// Per group, the fraction of its pixels shown (-1: it covers none).
    shown: Vec<f32>,
    /// The receivers' values in the order of [`GroupLinks::members`].
    member_values: Vec<f32>,
}

impl GroupCache {
    /// The groups' triangles as indices into their distinct vertices, and their quads, remade
    /// only when the groups change (a solver's weak shots draw the same patches thousands of
    /// times).
    pub(super) fn draw(&mut self, g: &GroupLinks<'_>) {
        let same = self.source.len() == g.triangles.len()
            && self.source_tags[..] == *g.triangle_groups
            && self.source[..] == *g.triangles;
        if !same {
            self.source.clear();
            self.source.extend_from_slice(g.triangles);
            self.source_tags.clear();
            self.source_tags.extend_from_slice(g.triangle_groups);
            mark_fan_quads(g.triangles, g.triangle_groups, &mut self.quads);
            index_vertices(g.triangles, &mut self.positions, &mut self.indices);
            self.chunks = Chunks::new(&self.positions, &self.indices, &self.quads);
        }
    }
}

impl Hemicube {
    /// A shot to receivers in groups, after [`Hemicube::render`] drew the groups: a group
    /// hidden from the shooter's centre gets nothing; one in plain view gives its elements
    /// their exact values, and in a group partly hidden each element looks its centre up in
    /// the z-buffer (shadow-map style, against its own plane), so that shadows stay as sharp
    /// as the elements. Only the fraction of a group's pixels shown is read from the pixels,
    /// never their delta form factors' sum: at the weak shots' resolution that sum errs by
    /// several per cent per patch in a pattern fixed by the shooter's rotation, which the
    /// solve then carries in amounts that depend on its order of shots (the relit bake's
    /// layers against fresh solves, `docs/performance.md#design-notes-radiosity-formfactor`).
    /// With [`crate::HemicubeParams::reciprocity`], a group lying wholly beyond
    /// [`GROUP_FAR_RADII`] that covers no pixel centre gets nothing, as in the classic
    /// hemicube, instead of a ray per element. Within the near field, rays.
    pub(super) fn shoot_grouped(
        &mut self,
        shot: Shot<'_>,
        g: &GroupLinks<'_>,
        out: &mut [f32],
    ) -> u64 {
        let Shot {
            vis,
            shooter,
            receivers,
        } = shot;
        let p = &self.params;
        let reach = p.near_field_radii * shooter.radius();
        let reach_squared = reach * reach;
        let centroid = shooter.centroid();
        let centre = shooter.eye();
        let a_i = shooter.area();
        // A group is far when all of its surface is: one that straddles the line would hand
        // its pixels' share to its far elements while the near ones take their (larger) exact
        // values, counting that part twice.
        let far_squared = (GROUP_FAR_RADII * shooter.radius())
            .powi(2)
            .max(reach_squared);
        self.group.far.clear();
        self.group.far.resize(g.n_groups(), true);
        // Run by run: a run whose box is far leaves its groups as they are.
        let chunks = &self.group.chunks;
        for c in 0..chunks.len() {
            if chunks.distance_squared_to_box(c, centroid) >= far_squared {
                continue;
            }
            let run = chunks.start(c)..chunks.start(c + 1);
            for (t, &k) in g.triangles[run.clone()].iter().zip(&g.triangle_groups[run]) {
                if let Some(far) = self.group.far.get_mut(k as usize) {
                    *far &= distance_squared_to_triangle(centroid, t) >= far_squared;
                }
            }
        }
        // Whether a group's pixels were all shown (1), none (0) or some (in between); -1 for
        // a group that covers no pixel centre.
        self.group.shown.clear();
        self.group.shown.extend(
            self.seen.iter().zip(&self.covered).map(
                |(&s, &c)| {
                    if c > 0.0 { (s / c).min(1.0) } else { -1.0 }
                },
            ),
        );
        let shot = GroupedShot {
            receivers,
            far: &self.group.far,
            shown: &self.group.shown,
            zbuf: ZBuffer {
                faces: &self.faces,
                frame: self.frame,
                centre,
                one_sided: !shooter.is_two_sided(),
            },
            near_field: AnalyticParams {
                visibility_rays: p.near_field_rays,
                seed: p.seed,
            },
            point: PointShot::new(vis, shooter),
            centroid,
            centre,
            a_i,
            reach_squared,
            plane_tolerance: 4.0 * vis.epsilon(),
            pixel_angle: 2.0 / p.resolution as f32,
            reciprocity: p.reciprocity,
        };
        let (group_far, reciprocity) = (shot.far, shot.reciprocity);
        let shown = |k: usize| shot.shown[k];
        // Group by group: a far group hidden or not drawn at all (behind the shooter, say)
        // gets nothing, decided before its receivers' data is read (at 100k elements, two
        // thirds of a weak shot's receivers); the others' values go to `member_values`, in
        // the order of `members`.
        let (offsets, members) = (g.member_offsets, g.members);
        let row = |k: usize| {
            let (a, b) = (offsets[k] as usize, offsets[k + 1] as usize);
            a..b
        };
        self.group.member_values.clear();
        self.group.member_values.resize(members.len(), 0.0);
        let mut rows: Vec<(usize, &mut [f32])> = Vec::with_capacity(g.n_groups());
        let mut rest = &mut self.group.member_values[..];
        for k in 0..g.n_groups() {
            let (head, tail) = rest.split_at_mut(row(k).len());
            rows.push((k, head));
            rest = tail;
        }
        let skipped =
            |k: usize| group_far[k] && (shown(k) == 0.0 || (shown(k) < 0.0 && reciprocity));
        let rays = rows
            .into_par_iter()
            .with_min_len(16)
            .map(|(k, values)| {
                if skipped(k) {
                    return 0;
                }
                let mut rays = 0;
                let ids = &members[row(k)];
                for (v, &j) in values.iter_mut().zip(ids) {
                    // (Checked by `Receivers::validate`; out-of-range links get nothing.)
                    if let Some(at) = FacingReceiver::of(shooter, receivers, j as usize) {
                        let (f, r) = shot.value(at, k);
                        *v = f;
                        rays += r;
                    }
                }
                rays
            })
            .sum();
        out.fill(0.0);
        for k in (0..g.n_groups()).filter(|&k| !skipped(k)) {
            for (&j, &v) in members[row(k)]
                .iter()
                .zip(&self.group.member_values[row(k)])
            {
                if let Some(o) = out.get_mut(j as usize) {
                    *o = v;
                }
            }
        }
        rays
    }
}

/// What every receiver of one grouped shot reads: the shooter, the groups' state after the
/// pass, the z-buffer and the near field's settings.
struct GroupedShot<'a> {
    receivers: &'a Receivers<'a>,
    /// Per group: whether it lies wholly beyond [`GROUP_FAR_RADII`].
    far: &'a [bool],
    /// Per group: the fraction of its pixels shown (-1: it covers none).
    shown: &'a [f32],
    zbuf: ZBuffer<'a>,
    near_field: AnalyticParams,
    /// The occluders, the shooter and its sampler, for the near field's rays and the rest.
    point: PointShot<'a>,
    centroid: Vec3,
    centre: Vec3,
    /// The shooter's area.
    a_i: f32,
    reach_squared: f32,
    /// How far in front of the shooter's plane a receiver still counts as in it.
    plane_tolerance: f32,
    /// A pixel's width at unit distance, on the top face's finest part.
    pixel_angle: f32,
    reciprocity: bool,
}

impl GroupedShot<'_> {
    /// Whether group `k` stands for its elements' visibility: far, and shown wholly or in
    /// part.
    fn trusted(&self, k: usize) -> bool {
        self.reciprocity && self.far[k] && self.shown[k] > 0.0
    }

    /// The value of receiver `at` (in group `k`) and the rays it traced: its exact value,
    /// times what it sees of the shooter (for a far group shown whole, all of it).
    fn value(&self, at: FacingReceiver, k: usize) -> (f32, u64) {
        let partly = |f: f32| f > 0.0 && f < 1.0 - 1e-5;
        let far = self.far[k];
        let FacingReceiver {
            j,
            p: pt,
            n: nrm,
            n_i,
        } = at;
        // Near the shooter, and with the eye behind the receiver's plane, visibility
        // comes from rays. (Far groups seen only from behind are not drawn and get
        // nothing, though where such a group's plane cuts the shooter its front part does
        // light it: a ray per element for those costs far more than it corrects, see
        // `docs/performance.md#design-notes-radiosity-formfactor`.)
        if (!far && pt.distance_squared(self.centroid) < self.reach_squared)
            || eye_behind(self.centre, pt, nrm)
        {
            let density = near_field_density(receiver_area(self.receivers, j), self.a_i);
            return analytic::receiver(&self.near_field, &self.point, at, density);
        }
        let fraction = self.shown[k];
        if fraction == 0.0 {
            return (0.0, 0); // the whole group is hidden
        }
        // A group that covers no pixel centre (seen edge-on, or smaller than a pixel):
        // with reciprocity a far one was skipped above and gets nothing; one in the
        // shooter's plane gets nothing either; the others take exact values and rays.
        if fraction < 0.0
            && (pt - self.centroid).dot(self.point.shooter.normal()) <= self.plane_tolerance
        {
            return (0.0, 0);
        }
        let exact = point_to_polygon(pt, nrm, self.point.shooter.vertices());
        if self.trusted(k) && !partly(fraction) {
            return (exact, 0);
        }
        // Partly hidden or not drawn: this element's own visibility.
        if exact == 0.0 {
            return (0.0, 0); // in the shooter's plane, say
        }
        let (visible, rays) = if fraction > 0.0 {
            let reach = look_up_reach(
                self.receivers,
                j,
                pt.distance(self.centre) * self.pixel_angle,
            );
            match self.zbuf.look_up(self.zbuf.to_local(pt), nrm, reach) {
                Lookup::SeesPlane => (true, 0),
                Lookup::Nearer(item) if item as usize == k => (true, 0),
                Lookup::Nearer(_) => (false, 0),
                Lookup::Unknown => (self.point.vis.is_visible(pt, nrm, self.centre, n_i), 1),
            }
        } else {
            (self.point.vis.is_visible(pt, nrm, self.centre, n_i), 1)
        };
        (if visible { exact } else { 0.0 }, rays)
    }
}
