//! The hemicube (Cohen & Greenberg 1985): every element scan-converted from the shooter's centre
//! onto five z-buffered faces, each pixel weighted by its precomputed delta form factor, used as
//! the visibility oracle for exact point-to-polygon form factors (Baum, Rushmeier & Winget 1989).
//!
//! [`params`] holds the settings; [`face`] the delta form factors and the rasteriser; [`lookup`]
//! the z-buffer read as a shadow map; this file the render pass and the shot from one or several
//! eyes; [`evaluate`] the per-receiver values; [`grouped`] the shot to receivers in groups.

mod evaluate;
mod face;
mod grouped;
mod lookup;
mod params;

use std::f32::consts::TAU;

use glam::{Vec2, Vec3};
use rayon::prelude::*;

pub use face::{side_delta_form_factors, top_delta_form_factors};
use params::DARK_NEAR_FIELD;
pub use params::{AUTO_EYE_ANGLE, AUTO_MAX_EYES, DEFAULT_NEAR_FIELD_RADII, HemicubeParams};

use crate::error::check_length;
use crate::geometry::clip_to_half_space;
use crate::kernel::Shot;
use crate::sampling::{Rng, hash3};
use crate::{Error, MAX_SHOOTER_VERTICES, NO_ELEMENT, ReceiverLinks, Result, Shooter};
use face::{Drawn, Face, HIDDEN, new_faces};
use grouped::GroupCache;

/// The hemicube's reusable buffers: five faces, the triangles in hemicube coordinates, and per
/// element the delta form factors its triangles cover and those that survive the z-buffer.
/// Allocated on the first shot and when the scene grows, never per shot otherwise.
#[derive(Debug)]
pub(crate) struct Hemicube {
    params: HemicubeParams,
    top_df: Vec<f32>,
    side_df: Vec<f32>,
    faces: Vec<Face>,
    /// The vertices drawn, in hemicube coordinates.
    local: Vec<Vec3>,
    /// The corners of the drawn triangles' runs' boxes, in hemicube coordinates.
    chunk_corners: Vec<[Vec3; 8]>,
    tags: Vec<u32>,
    /// Σ ΔF over the pixels that show element e: the classic hemicube's F_i→e.
    seen: Vec<f32>,
    /// Σ ΔF over the pixels element e covers before the depth test: F_i→e unoccluded, as the
    /// same pixels measure it.
    covered: Vec<f32>,
    /// The buffers only shots to grouped receivers use.
    group: GroupCache,
    /// With [`crate::HemicubeParams::eyes`]: the parts' values, summed into the shot's.
    part_out: Vec<f32>,
    /// With eyes on a shooter with dark parts: those parts clipped to the current part.
    part_dark: Vec<Vec<Vec3>>,
    /// World-from-hemicube axes (tangent, bitangent, normal) of the last pass rendered.
    frame: [Vec3; 3],
    /// Faces and delta form factors of other resolutions used before, kept for when the
    /// settings switch back (see [`Hemicube::set_params`]).
    parked: Vec<Parked>,
}

/// A resolution's faces and delta form factors, not in use.
#[derive(Debug)]
struct Parked {
    resolution: u32,
    top_df: Vec<f32>,
    side_df: Vec<f32>,
    faces: Vec<Face>,
}

impl Hemicube {
    /// New settings with the same buffers: the triangles in hemicube coordinates and the
    /// per-element sums, the larger part of the memory, are shared by every setting (the
    /// solver's tiers for weak shots); faces and delta form factors are built once per
    /// resolution and kept.
    pub(crate) fn set_params(&mut self, params: HemicubeParams) {
        if params.resolution != self.params.resolution {
            let found = self
                .parked
                .iter()
                .position(|p| p.resolution == params.resolution);
            let next = match found {
                Some(k) => self.parked.swap_remove(k),
                None => Parked {
                    resolution: params.resolution,
                    top_df: top_delta_form_factors(params.resolution),
                    side_df: side_delta_form_factors(params.resolution),
                    faces: new_faces(params.resolution),
                },
            };
            let previous = Parked {
                resolution: self.params.resolution,
                top_df: std::mem::replace(&mut self.top_df, next.top_df),
                side_df: std::mem::replace(&mut self.side_df, next.side_df),
                faces: std::mem::replace(&mut self.faces, next.faces),
            };
            self.parked.push(previous);
        }
        self.params = params;
    }

    pub(crate) fn new(params: HemicubeParams) -> Self {
        let res = params.resolution;
        Self {
            params,
            top_df: top_delta_form_factors(res),
            side_df: side_delta_form_factors(res),
            faces: new_faces(res),
            parked: Vec::new(),
            local: Vec::new(),
            chunk_corners: Vec::new(),
            tags: Vec::new(),
            seen: Vec::new(),
            covered: Vec::new(),
            group: GroupCache::default(),
            part_out: Vec::new(),
            part_dark: Vec::new(),
            frame: [Vec3::X, Vec3::Y, Vec3::Z],
        }
    }

    /// Renders every element from the shooter's eye and leaves, per element, the delta form
    /// factors seen and covered in `self.seen` and `self.covered`.
    /// With [`Receivers::groups`], the groups' triangles are drawn instead and the sums are per
    /// group.
    /// `rotation_seed_index` picks the random rotation about the normal among the patch's
    /// (0 for the whole shooter, the cell's index for each of several eyes).
    fn render(&mut self, shot: Shot<'_>, rotation_seed_index: u64) -> Result<()> {
        let Shot {
            vis,
            shooter,
            receivers,
        } = shot;
        let groups = receivers.groups();
        if let Some(g) = groups {
            self.group.draw(g);
        }
        let (positions, indices, elements, n_elements) = match groups {
            Some(g) => (
                &self.group.positions[..],
                &self.group.indices[..],
                g.triangle_groups,
                g.n_groups(),
            ),
            None => (
                vis.positions(),
                vis.indices(),
                vis.elements(),
                receivers.element_areas.len(),
            ),
        };
        let (quads, chunks) = match groups {
            Some(_) => (&self.group.quads[..], &self.group.chunks),
            None => (vis.quad_with_next(), vis.chunks()),
        };
        let back_to_back = |k: usize| match groups {
            Some(g) => g.back_to_back[k],
            None => vis.is_back_to_back(k),
        };
        if let Some(&e) = elements
            .iter()
            .find(|&&e| e != NO_ELEMENT && e as usize >= n_elements)
        {
            return Err(Error::ElementOutOfRange {
                element: e,
                n_elements,
            });
        }
        self.local.resize(positions.len(), Vec3::ZERO);
        self.tags.resize(indices.len(), NO_ELEMENT);
        self.seen.clear();
        self.seen.resize(n_elements, 0.0);
        self.covered.clear();
        self.covered.resize(n_elements, 0.0);
        let centre = shooter.eye();
        let near = vis.epsilon().max(1e-6 * shooter.area().sqrt());
        let mut rng = Rng::new(hash3(
            self.params.seed,
            shooter.patch_idx() as u64,
            rotation_seed_index,
        ));
        let angle = TAU * rng.next_f32();
        let (t0, b0) = shooter.normal().any_orthonormal_pair();
        let (s, c) = angle.sin_cos();
        let t = t0 * c + b0 * s;
        let sides: &[f32] = if shooter.is_two_sided() {
            &[1.0, -1.0]
        } else {
            &[1.0]
        };
        for &sign in sides {
            let n = shooter.normal() * sign;
            let b = n.cross(t);
            self.frame = [t, b, n];
            let to_local = |p: Vec3| {
                let d = p - centre;
                Vec3::new(d.dot(t), d.dot(b), d.dot(n))
            };
            self.local
                .par_iter_mut()
                .zip(positions)
                .with_min_len(4096)
                .for_each(|(local, &p)| *local = to_local(p));
            self.chunk_corners.clear();
            self.chunk_corners
                .extend((0..chunks.len()).map(|c| chunks.corners(c, to_local)));
            let local = &self.local;
            self.tags
                .par_iter_mut()
                .zip(indices.par_iter().zip(elements))
                .enumerate()
                .with_min_len(4096)
                .for_each(|(k, (tag, (tri, &element)))| {
                    let v = tri.map(|i| local[i as usize]);
                    // Seen from its back, an element occludes but does not receive; where
                    // another face lies back to back with it, that face is seen instead.
                    let normal = (v[1] - v[0]).cross(v[2] - v[0]);
                    *tag = if v.iter().all(|v| v.z < near) {
                        HIDDEN // behind the shooter: on no face
                    } else if normal.dot(-v[0]) > 0.0 {
                        element
                    } else if back_to_back(k) {
                        HIDDEN
                    } else {
                        NO_ELEMENT
                    };
                });
            let drawn = Drawn {
                local: &self.local,
                indices,
                tags: &self.tags,
                quads,
                chunks,
                corners: &self.chunk_corners,
            };
            let (top_df, side_df) = (&self.top_df[..], &self.side_df[..]);
            self.faces.par_iter_mut().for_each(|face| {
                let df = face.kind.pick(top_df, side_df);
                face.render(drawn, near, df)
            });
            for face in &self.faces {
                let df = face.kind.pick(&self.top_df[..], &self.side_df[..]);
                // Runs of one item summed in a register: adding every pixel straight into
                // `seen` waits on the previous pixel's store, as neighbours mostly show the
                // same element.
                let (mut run, mut sum) = (NO_ELEMENT, 0.0f32);
                for (&item, &d) in face.items.iter().zip(df) {
                    if item != run {
                        if let Some(f) = self.seen.get_mut(run as usize) {
                            *f += sum;
                        }
                        (run, sum) = (item, 0.0);
                    }
                    sum += d;
                }
                if let Some(f) = self.seen.get_mut(run as usize) {
                    *f += sum;
                }
                for &(e, d) in &face.covered {
                    self.covered[e as usize] += d;
                }
            }
        }
        Ok(())
    }

    /// The mean inverse depth of what the last pass's pixels show, weighted by their delta
    /// form factors: about the mean of 1/r over the light the shooter sends to the scene
    /// (depth along each face's axis is at most r, so this reads up to √3 high at a face's
    /// corner and about 1.2 on average).
    fn mean_inverse_depth(&self) -> f32 {
        let (mut seen, mut weighted) = (0.0f32, 0.0f32);
        for face in &self.faces {
            let df = face.kind.pick(&self.top_df[..], &self.side_df[..]);
            for (&inv_depth, &d) in face.inv_depth.iter().zip(df) {
                if inv_depth > 0.0 {
                    seen += d;
                    weighted += d * inv_depth;
                }
            }
        }
        if seen > 0.0 { weighted / seen } else { 0.0 }
    }

    /// One shot: for every receiver, the exact unoccluded point-to-polygon form factor F_j→i
    /// times the fraction of its element(s) the hemicube saw (Baum, Rushmeier & Winget 1989);
    /// in the near field, or where the element covers no pixel, the visible fraction comes from
    /// rays instead. Returns the rays traced.
    pub(crate) fn shoot(&mut self, shot: Shot<'_>, out: &mut [f32]) -> Result<u64> {
        let Shot {
            shooter, receivers, ..
        } = shot;
        let areas = receivers.element_areas;
        match receivers.links {
            ReceiverLinks::Centres | ReceiverLinks::Groups(_) => {
                check_length(
                    "element areas (receivers at centres)",
                    out.len(),
                    areas.len(),
                )?;
            }
            ReceiverLinks::Vertices { offsets, .. } => {
                check_length("vertex link offsets", out.len() + 1, offsets.len())?;
            }
        }
        let groups = receivers.groups();
        if let Some(g) = groups {
            g.check_shape(out.len())?;
        }
        // Three ways to shoot: several eyes, one per part of the shooter (asked for, or chosen
        // after a first look from the centre); or one eye, for shooters that cannot be cut
        // into parts (grouped receivers, an eye of their own, too many vertices) and those
        // whose first look says one is enough.
        // A partly buried shooter (dark parts, its eye in the open part) is cut like any other:
        // its open part may wrap round the box standing on it, and one eye would see all of
        // that part's light leave from one side of the box; each part looks from its own
        // open part.
        let dark = shooter.dark_parts();
        let fits = |poly: &[Vec3]| poly.len() + 4 <= MAX_SHOOTER_VERTICES;
        let can_split = groups.is_none()
            && (!dark.is_empty() || shooter.eye() == shooter.centroid())
            && fits(shooter.vertices())
            && dark.iter().all(|d| fits(d));
        let near_field = self.near_field(shooter);
        match self.params.eyes {
            k if k > 1 && can_split => self.shoot_parts(shot, out, k),
            0 if can_split => {
                // As many eyes as the shooter's size against the distance to what it lights
                // asks for: render from the centre, then split if that was too far off.
                self.render(shot, 0)?;
                let angle = shooter.radius() * self.mean_inverse_depth();
                let k = ((angle / AUTO_EYE_ANGLE).ceil() as u32).clamp(1, AUTO_MAX_EYES);
                if k > 1 {
                    self.shoot_parts(shot, out, k)
                } else {
                    self.receiver_values(shot, out, near_field)
                }
            }
            _ => {
                self.render(shot, 0)?;
                self.receiver_values(shot, out, near_field)
            }
        }
    }

    /// How far from its centroid a shooter's receivers take rays
    /// ([`HemicubeParams::near_field_radii`]), in scene units: [`DARK_NEAR_FIELD`] times as far
    /// for a partly buried one.
    fn near_field(&self, shooter: &Shooter<'_>) -> f32 {
        let reach = self.params.near_field_radii * shooter.radius();
        if shooter.dark_parts().is_empty() {
            reach
        } else {
            DARK_NEAR_FIELD * reach
        }
    }

    /// [`Hemicube::shoot`] with `eyes × eyes` hemicubes, one per part of the shooter: cells of
    /// a grid along its first edge and across it, each clipped to the polygon. Parts too thin
    /// to be a shooter (slivers at the corners of a polygon that is not a rectangle) are left
    /// out: their share is of the order of their area.
    fn shoot_parts(&mut self, shot: Shot<'_>, out: &mut [f32], eyes: u32) -> Result<u64> {
        let shooter = shot.shooter;
        let poly = shooter.vertices();
        let k = eyes as usize;
        let n = shooter.normal();
        let t = (poly[1] - poly[0]).normalize();
        let b = n.cross(t);
        let o = poly[0];
        let (mut lo, mut hi) = (Vec2::splat(f32::INFINITY), Vec2::splat(f32::NEG_INFINITY));
        for &v in poly {
            let q = Vec2::new((v - o).dot(t), (v - o).dot(b));
            lo = lo.min(q);
            hi = hi.max(q);
        }
        let step = (hi - lo) / k as f32;
        let near_field = self.near_field(shooter);
        let mut part_out = std::mem::take(&mut self.part_out);
        part_out.resize(out.len(), 0.0);
        let mut part_dark = std::mem::take(&mut self.part_dark);
        let mut cell_part = Vec::with_capacity(MAX_SHOOTER_VERTICES + 4);
        out.fill(0.0);
        let mut rays = 0;
        let mut result = Ok(());
        for cell in 0..k * k {
            let (a, c) = ((cell % k) as f32, (cell / k) as f32);
            // The cell's four sides as half-spaces of the shooter's plane.
            let sides = [
                (t, lo.x + a * step.x),
                (-t, -(lo.x + (a + 1.0) * step.x)),
                (b, lo.y + c * step.y),
                (-b, -(lo.y + (c + 1.0) * step.y)),
            ];
            if !clip_to_cell(poly, o, &sides, &mut cell_part) {
                continue;
            }
            let Ok(sub) = Shooter::new(shooter.patch_idx(), &cell_part, shooter.is_two_sided())
            else {
                continue;
            };
            // The dark parts within the cell; its eye where the cell's light leaves from.
            let mut n_dark = 0;
            for d in shooter.dark_parts() {
                if n_dark == part_dark.len() {
                    part_dark.push(Vec::new());
                }
                if clip_to_cell(d, o, &sides, &mut part_dark[n_dark]) {
                    n_dark += 1;
                }
            }
            let cell_dark = &part_dark[..n_dark];
            let sub = if cell_dark.is_empty() {
                sub
            } else {
                match open_eye(&sub, cell_dark) {
                    Some(eye) => sub.with_eye(eye).with_dark_parts(cell_dark),
                    None => continue, // the whole cell is dark
                }
            };
            // The whole shooter's near field, not the part's.
            let part = Shot {
                shooter: &sub,
                ..shot
            };
            let values = self
                .render(part, cell as u64)
                .and_then(|()| self.receiver_values(part, &mut part_out, near_field));
            match values {
                Ok(r) => rays += r,
                Err(e) => {
                    result = Err(e);
                    break;
                }
            }
            for (o, &f) in out.iter_mut().zip(&part_out) {
                *o += f;
            }
        }
        self.part_out = part_out;
        self.part_dark = part_dark;
        result.map(|()| rays)
    }
}

/// The convex polygon `poly` (a part of a shooter or a dark part of one) clipped to a cell
/// given as half-spaces of the shooter's plane (axis, offset from `o`), into `out`; false if
/// less than a polygon is left. `poly` has at most [`MAX_SHOOTER_VERTICES`] vertices, and
/// each side adds at most one.
fn clip_to_cell(poly: &[Vec3], o: Vec3, sides: &[(Vec3, f32); 4], out: &mut Vec<Vec3>) -> bool {
    const CAP: usize = MAX_SHOOTER_VERTICES + 4;
    let mut part = [Vec3::ZERO; CAP];
    let mut clipped = [Vec3::ZERO; CAP];
    part[..poly.len()].copy_from_slice(poly);
    let mut count = poly.len();
    for &(axis, at) in sides {
        count = clip_to_half_space(&part[..count], o + axis * at, axis, &mut clipped);
        if count < 3 {
            return false;
        }
        part[..count].copy_from_slice(&clipped[..count]);
    }
    out.clear();
    out.extend_from_slice(&part[..count]);
    true
}

/// Where a part of a shooter whose `dark` parts emit nothing should look from: the centroid
/// of the rest, or, if that falls in a dark part (the rest wraps round it), the centroid of
/// the largest convex piece of the rest. `None` if (nearly) all of the part is dark.
/// (Dark parts are whole buried leaves, so the eye may still stand a little under a box that
/// cuts through a leaf counted open.)
fn open_eye(part: &Shooter<'_>, dark: &[Vec<Vec3>]) -> Option<Vec3> {
    // About the part's centroid, so that a small open part keeps its precision.
    let c = part.centroid();
    let area = f64::from(part.area());
    let (mut open, mut moment) = (area, glam::DVec3::ZERO);
    for d in dark {
        let newell = radiosity_geom::newell(d.iter().copied());
        let a = 0.5 * f64::from(newell.length());
        if a > 0.0 {
            open -= a;
            moment -= (radiosity_geom::planar_centroid(d, newell) - c).as_dvec3() * a;
        }
    }
    if open <= 1e-3 * area {
        return None;
    }
    let centroid = c + (moment / open).as_vec3();
    let n = part.normal();
    if !dark.iter().any(|d| inside_convex(d, centroid, n)) {
        return Some(centroid);
    }
    largest_open_piece(part.vertices(), dark, n).or(Some(centroid))
}

/// The centroid of the largest convex piece of the polygon `part` that lies outside every
/// convex polygon of `dark` (wound about `n`): the pieces outside one edge of a dark part and
/// inside the edges before it tile the part outside that dark part.
fn largest_open_piece(part: &[Vec3], dark: &[Vec<Vec3>], n: Vec3) -> Option<Vec3> {
    // A part and a dark part have at most MAX_SHOOTER_VERTICES and MAX_SHOOTER_VERTICES − 4
    // vertices, and every clip adds at most one.
    const CAP: usize = 2 * MAX_SHOOTER_VERTICES;
    let mut best: Option<(f32, Vec3)> = None;
    let (mut piece, mut next) = ([Vec3::ZERO; CAP], [Vec3::ZERO; CAP]);
    for (di, d) in dark.iter().enumerate() {
        let k = d.len();
        let outward = |j: usize| (d[(j + 1) % k] - d[j]).cross(n);
        for i in 0..k {
            piece[..part.len()].copy_from_slice(part);
            let mut count = part.len();
            let planes =
                std::iter::once((d[i], outward(i))).chain((0..i).map(|j| (d[j], -outward(j))));
            for (point, axis) in planes {
                count = clip_to_half_space(&piece[..count], point, axis, &mut next);
                if count < 3 {
                    break;
                }
                piece[..count].copy_from_slice(&next[..count]);
            }
            if count < 3 {
                continue;
            }
            let newell = radiosity_geom::newell(piece[..count].iter().copied());
            let area = 0.5 * newell.length();
            let centre = radiosity_geom::planar_centroid(&piece[..count], newell);
            let elsewhere = dark
                .iter()
                .enumerate()
                .any(|(e, other)| e != di && inside_convex(other, centre, n));
            if area > 0.0 && !elsewhere && best.is_none_or(|(a, _)| area > a) {
                best = Some((area, centre));
            }
        }
    }
    best.map(|(_, centre)| centre)
}

/// Whether `p` (in the plane) lies inside the convex polygon `poly` wound about `n`.
fn inside_convex(poly: &[Vec3], p: Vec3, n: Vec3) -> bool {
    let k = poly.len();
    k >= 3
        && (0..k).all(|i| {
            let (a, b) = (poly[i], poly[(i + 1) % k]);
            (b - a).cross(p - a).dot(n) > 0.0
        })
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::vec3;

    #[test]
    fn a_part_looks_from_where_its_light_leaves() {
        let square = [
            vec3(0.0, 0.0, 0.0),
            vec3(1.0, 0.0, 0.0),
            vec3(1.0, 1.0, 0.0),
            vec3(0.0, 1.0, 0.0),
        ];
        let part = Shooter::new(0, &square, false).unwrap();
        // A box on a corner of it: the open part is an L whose centroid, (0.68, 0.68), lies
        // under the box; the eye moves to a point of the L.
        let under = vec![vec![
            vec3(0.0, 0.0, 0.0),
            vec3(0.8, 0.0, 0.0),
            vec3(0.8, 0.8, 0.0),
            vec3(0.0, 0.8, 0.0),
        ]];
        let eye = open_eye(&part, &under).unwrap();
        assert!(eye.distance(vec3(0.9, 0.5, 0.0)) < 1e-5, "{eye}"); // the L's wider arm
        // A box over all but a thin L: no point between the centre and a corner is open.
        let most = vec![vec![
            vec3(0.0, 0.0, 0.0),
            vec3(0.9, 0.0, 0.0),
            vec3(0.9, 0.9, 0.0),
            vec3(0.0, 0.9, 0.0),
        ]];
        let eye = open_eye(&part, &most).unwrap();
        assert!(!inside_convex(&most[0], eye, Vec3::Z), "{eye}");
        assert!(inside_convex(&square, eye, Vec3::Z), "{eye}");
        // A box on one half: the open half's centroid.
        let half = vec![vec![
            vec3(0.0, 0.0, 0.0),
            vec3(0.5, 0.0, 0.0),
            vec3(0.5, 1.0, 0.0),
            vec3(0.0, 1.0, 0.0),
        ]];
        let eye = open_eye(&part, &half).unwrap();
        assert!(eye.distance(vec3(0.75, 0.5, 0.0)) < 1e-5, "{eye}");
        // Wholly under a box: no eye, the part sends nothing.
        assert!(open_eye(&part, &[square.to_vec()]).is_none());
        // The cell's share of a dark part: its clip to the cell.
        let sides = [
            (Vec3::X, 0.5),
            (-Vec3::X, -1.0),
            (Vec3::Y, 0.0),
            (-Vec3::Y, -1.0),
        ];
        let mut clipped = Vec::new();
        assert!(clip_to_cell(&under[0], Vec3::ZERO, &sides, &mut clipped));
        let area = 0.5 * radiosity_geom::newell(clipped.iter().copied()).length();
        assert!((area - 0.3 * 0.8).abs() < 1e-5, "{area}");
        // A dark part that only touches the cell along its edge leaves nothing in it.
        assert!(!clip_to_cell(&half[0], Vec3::ZERO, &sides, &mut clipped));
    }
}
