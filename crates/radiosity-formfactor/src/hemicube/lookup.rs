//! The last pass's z-buffer read as a shadow map: what the pixel a receiver projects to shows,
//! and how far from the receiver that answer may be taken.

use glam::Vec3;

use super::face::{Face, FaceKind};
use crate::{ReceiverLinks, Receivers};

/// What a z-buffer look-up ([`ZBuffer::look_up`]) says about a receiver.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Lookup {
    /// The z-buffer cannot tell: the pixel's ray misses the receiver's plane (or meets it too
    /// far away), the point is behind the hemicube, or the shooter is two-sided (the last pass
    /// shows only its back). A ray has to decide.
    Unknown,
    /// The pixel shows the receiver's plane or something behind it: the receiver is seen.
    SeesPlane,
    /// The pixel shows something nearer than the receiver's plane: this item (an element or
    /// group id, or [`crate::NO_ELEMENT`]), which may or may not hide the receiver.
    Nearer(u32),
}

/// The z-buffer of the last pass, seen from `centre` with world-from-hemicube axes `frame`.
pub(super) struct ZBuffer<'a> {
    pub(super) faces: &'a [Face],
    pub(super) frame: [Vec3; 3],
    pub(super) centre: Vec3,
    /// Whether the shooter is one-sided: a two-sided one's first pass is gone.
    pub(super) one_sided: bool,
}

impl ZBuffer<'_> {
    /// The world point `pt` in hemicube coordinates.
    #[inline]
    pub(super) fn to_local(&self, pt: Vec3) -> Vec3 {
        let [t, b, n] = self.frame;
        let d = pt - self.centre;
        Vec3::new(d.dot(t), d.dot(b), d.dot(n))
    }

    /// What the z-buffer shows where the point `local` (hemicube coordinates, from
    /// [`ZBuffer::to_local`]) on a receiver with world normal `nrm` projects: see
    /// [`Face::look_up`].
    pub(super) fn look_up(&self, local: Vec3, nrm: Vec3, reach: f32) -> Lookup {
        let [t, b, n] = self.frame;
        let n_local = Vec3::new(nrm.dot(t), nrm.dot(b), nrm.dot(n));
        if !(self.one_sided && local.z > 0.0) {
            return Lookup::Unknown;
        }
        self.faces
            .iter()
            .find(|face| face.kind == FaceKind::of_direction(local))
            .map_or(Lookup::Unknown, |face| face.look_up(local, n_local, reach))
    }
}

impl Face {
    /// What the pixel that the hemicube-space point `p` (on a receiver with hemicube-space unit
    /// normal `n`) projects to shows, tested against the receiver's own plane as a shadow map
    /// is, so that it needs no depth bias. [`Lookup::Unknown`] when the pixel's ray does not
    /// meet the plane from its front, or meets it farther than `reach` from `p`: at grazing
    /// angles a pixel's footprint on the plane runs long, and where it meets the plane may lie
    /// beyond an occluder that stands on the plane (a partition on a wall), so the plane seen
    /// there says nothing of `p`.
    pub(super) fn look_up(&self, p: Vec3, n: Vec3, reach: f32) -> Lookup {
        let f = self.kind.face_from_local(p);
        let half_w = 0.5 * self.width as f32;
        let across = ((f.x / f.z + 1.0) * half_w)
            .floor()
            .clamp(0.0, self.width as f32 - 1.0);
        let up = if self.kind == FaceKind::Top {
            (f.y / f.z + 1.0) * half_w
        } else {
            f.y / f.z * self.height as f32
        }
        .floor()
        .clamp(0.0, self.height as f32 - 1.0);
        let pixel_up = if self.kind == FaceKind::Top {
            (up + 0.5) / half_w - 1.0
        } else {
            (up + 0.5) / self.height as f32
        };
        let dir =
            self.kind
                .local_from_face(Vec3::new((across + 0.5) / half_w - 1.0, pixel_up, 1.0));
        let facing = dir.dot(n);
        if facing >= 0.0 {
            return Lookup::Unknown;
        }
        // The ray through the pixel centre meets the receiver's plane at depth w.
        let inv_w = facing / p.dot(n);
        if inv_w.is_nan() || inv_w <= 0.0 || (dir / inv_w).distance_squared(p) > reach * reach {
            return Lookup::Unknown;
        }
        let idx = up as usize * self.width as usize + across as usize;
        // A tenth of a per mille of the depth absorbs the f32 rounding of the z-buffer's
        // interpolated inverse depth, while a face just in front of the plane (the Cornell
        // box's light 0.1 mm under the ceiling, 1.8e-4 of the depth) still counts as nearer.
        if self.inv_depth[idx] <= inv_w * (1.0 + 1e-4) {
            Lookup::SeesPlane
        } else {
            Lookup::Nearer(self.items[idx])
        }
    }
}

/// Whether the hemicube's eye `centre` lies behind the plane of a receiver at `pt` (normal
/// `nrm`) that faces the shooter: the receiver's plane then cuts the shooter, the z-buffer sees
/// only the receiver's back, yet the part of the shooter in front of the plane lights it (a
/// block's side over the floor patch beside it). Such receivers take rays.
#[inline]
pub(super) fn eye_behind(centre: Vec3, pt: Vec3, nrm: Vec3) -> bool {
    (centre - pt).dot(nrm) <= 0.0
}

/// How far from receiver `j` a z-buffer look-up may meet its plane and still stand for it
/// ([`Face::look_up`]): 0.4 of its element's size (of its largest element's, for a vertex),
/// inside a square element's inscribed circle, plus `pixel`, a pixel's width across the ray
/// at the receiver's distance. (A pixel's footprint on the plane is longer only at grazing
/// angles, where an occluder standing on the plane may hide the receiver from where the
/// pixel's ray meets the plane.)
pub(super) fn look_up_reach(receivers: &Receivers<'_>, j: usize, pixel: f32) -> f32 {
    0.4 * receiver_area(receivers, j).sqrt() + pixel
}

/// Receiver `j`'s area: its element's, or for a vertex its largest element's.
pub(super) fn receiver_area(receivers: &Receivers<'_>, j: usize) -> f32 {
    let areas = receivers.element_areas;
    match receivers.links {
        ReceiverLinks::Vertices { offsets, elements } => (offsets[j]..offsets[j + 1])
            .filter_map(|e| elements.get(e as usize))
            .filter_map(|&e| areas.get(e as usize))
            .fold(0.0f32, |a, &b| a.max(b)),
        _ => areas.get(j).copied().unwrap_or(0.0),
    }
}
