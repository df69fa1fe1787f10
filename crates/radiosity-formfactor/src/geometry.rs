//! The plain geometry a shot needs: the shooting polygon and the receivers, as slices.

use std::collections::HashMap;

use glam::Vec3;

use crate::{Error, Result};

/// The most vertices a [`Shooter`] may have. Kernels clip the polygon into fixed-size stack
/// buffers, so that no shot allocates.
pub const MAX_SHOOTER_VERTICES: usize = 32;

/// The element id that marks an occluder triangle which belongs to no receiving element.
pub const NO_ELEMENT: u32 = u32::MAX;

/// A shooting patch: a convex planar polygon that sends light.
///
/// Vertices are listed counter-clockwise seen from the front, so that the right-hand rule gives
/// the front normal. A one-sided shooter emits only into the half-space its normal points to; a
/// two-sided one emits from both faces.
#[derive(Clone, Copy, Debug)]
pub struct Shooter<'a> {
    patch_idx: u32,
    vertices: &'a [Vec3],
    normal: Vec3,
    centroid: Vec3,
    eye: Vec3,
    area: f32,
    radius: f32,
    two_sided: bool,
    /// Disjoint convex parts of the polygon that emit nothing (see
    /// [`Shooter::with_dark_parts`]).
    dark: &'a [Vec<Vec3>],
}

impl<'a> Shooter<'a> {
    /// A shooter from its polygon. `patch_idx` names it in errors and seeds its random numbers
    /// (the same patch index always gives the same samples and hemicube rotation).
    ///
    /// Fails if the polygon has fewer than 3 or more than [`MAX_SHOOTER_VERTICES`] vertices,
    /// non-finite coordinates, no area, or is not convex and planar (within 1e-3 of its size).
    pub fn try_new(patch_idx: u32, vertices: &'a [Vec3], two_sided: bool) -> Result<Self> {
        let n = vertices.len();
        if !(3..=MAX_SHOOTER_VERTICES).contains(&n) {
            return Err(Error::ShooterVertexCount {
                patch_idx,
                n_vertices: n,
            });
        }
        if vertices.iter().any(|v| !v.is_finite()) {
            return Err(Error::NonFinite {
                what: "shooter vertex",
                index: patch_idx as usize,
            });
        }
        // Newell's method: robust normal and area for any planar polygon, about its first
        // vertex (in absolute coordinates, f32 cancellation tilts the normal of a small
        // polygon far from the origin by up to a degree).
        let origin = vertices[0];
        let mut newell = Vec3::ZERO;
        for k in 0..n {
            newell += (vertices[k] - origin).cross(vertices[(k + 1) % n] - origin);
        }
        let twice_area = newell.length();
        let size = bounding_radius(vertices, vertices[0]).max(f32::MIN_POSITIVE);
        if twice_area.is_nan() || twice_area <= 1e-12 * size * size {
            return Err(Error::DegenerateShooter {
                patch_idx,
                area: 0.5 * twice_area,
            });
        }
        let normal = newell / twice_area;
        let area = 0.5 * twice_area;
        // Area-weighted centroid of the fan triangles.
        let mut centroid = Vec3::ZERO;
        for k in 1..n - 1 {
            let a = (vertices[k] - vertices[0])
                .cross(vertices[k + 1] - vertices[0])
                .dot(normal);
            centroid += a * (vertices[0] + vertices[k] + vertices[k + 1]);
        }
        let centroid = centroid / (3.0 * twice_area);
        let tolerance = 1e-3 * size;
        for (k, v) in vertices.iter().enumerate() {
            let off_plane = (*v - centroid).dot(normal).abs();
            let a = vertices[(k + n - 1) % n];
            let b = vertices[(k + 1) % n];
            let turn = (*v - a).cross(b - *v).dot(normal);
            if off_plane > tolerance || turn < -tolerance * size {
                return Err(Error::NotConvexPlanar {
                    patch_idx,
                    vertex: k,
                });
            }
        }
        Ok(Self {
            patch_idx,
            vertices,
            normal,
            centroid,
            eye: centroid,
            area,
            radius: bounding_radius(vertices, centroid),
            two_sided,
            dark: &[],
        })
    }

    /// The same shooter with the hemicube placed at `eye` (a point of the polygon) instead of
    /// the centroid: where part of a patch is buried (under a box standing on it), the solver
    /// places it in the part whose light can get out.
    pub fn with_eye(mut self, eye: Vec3) -> Self {
        let on_plane = eye - self.normal * (eye - self.centroid).dot(self.normal);
        if on_plane.is_finite() {
            self.eye = on_plane;
        }
        self
    }

    /// The same shooter with parts of its polygon that emit nothing, `dark`: disjoint convex
    /// polygons in its plane, as where boxes stand on a patch, the parts under them. The
    /// hemicube, whose exact values count the whole polygon, takes those parts' exact form
    /// factors out of each receiver's beyond the near field (the near field's rays, like the
    /// point methods', find the parts dark). Put the eye in the part that emits
    /// ([`Shooter::with_eye`]).
    pub fn with_dark_parts(mut self, dark: &'a [Vec<Vec3>]) -> Self {
        self.dark = dark;
        self
    }

    /// The parts that emit nothing, none unless [`Shooter::with_dark_parts`] set some.
    pub fn dark_parts(&self) -> &'a [Vec<Vec3>] {
        self.dark
    }

    /// Where the hemicube looks from: the centroid unless [`Shooter::with_eye`] moved it.
    pub fn eye(&self) -> Vec3 {
        self.eye
    }

    /// The patch index given at construction.
    pub fn patch_idx(&self) -> u32 {
        self.patch_idx
    }

    /// The polygon's vertices, counter-clockwise about [`Shooter::normal`].
    pub fn vertices(&self) -> &'a [Vec3] {
        self.vertices
    }

    /// Unit front normal.
    pub fn normal(&self) -> Vec3 {
        self.normal
    }

    /// Area centroid, where the hemicube is placed.
    pub fn centroid(&self) -> Vec3 {
        self.centroid
    }

    /// Area (scene units squared) of one face.
    pub fn area(&self) -> f32 {
        self.area
    }

    /// Largest distance from the centroid to a vertex.
    pub fn radius(&self) -> f32 {
        self.radius
    }

    /// Whether the shooter emits from both faces.
    pub fn is_two_sided(&self) -> bool {
        self.two_sided
    }

    /// The normal of the face that looks at `p`, or `None` if `p` is behind a one-sided shooter
    /// or in its plane.
    pub(crate) fn facing_normal(&self, p: Vec3) -> Option<Vec3> {
        let h = (p - self.centroid).dot(self.normal);
        if h > 0.0 {
            Some(self.normal)
        } else if h < 0.0 && self.two_sided {
            Some(-self.normal)
        } else {
            None
        }
    }
}

/// The triangles as indices into their distinct vertices (equal bits, equal vertex), in
/// first-seen order: `positions` and `indices` are replaced.
pub(crate) fn index_vertices(
    triangles: &[[Vec3; 3]],
    positions: &mut Vec<Vec3>,
    indices: &mut Vec<[u32; 3]>,
) {
    positions.clear();
    indices.clear();
    let mut index: HashMap<[u32; 3], u32> = HashMap::with_capacity(triangles.len());
    for t in triangles {
        let tri = t.map(|v| {
            *index
                .entry(v.to_array().map(f32::to_bits))
                .or_insert_with(|| {
                    positions.push(v);
                    (positions.len() - 1) as u32
                })
        });
        indices.push(tri);
    }
}

/// Marks, in `out` (one flag per triangle), each triangle `k` that makes one planar convex
/// quad with triangle `k + 1`: the same tag (an element or [`NO_ELEMENT`]), the fan split of a quad
/// `[a, b, c]`, `[a, c, d]` (as meshers and OBJ loaders split quads), `d` in the plane of
/// `[a, b, c]` (within 1e-4 of the quad's size) and convex corners at `a` and `c`. Triangles
/// already paired are read left to right: after a pair `(k, k + 1)`, triangle `k + 1`'s own
/// flag is ignored. The hemicube draws such a quad as one polygon: half the set-ups and about
/// half the pixels tested against edges of a triangle pair.
pub(crate) fn mark_fan_quads(triangles: &[[Vec3; 3]], tags: &[u32], out: &mut Vec<bool>) {
    mark_fan_quads_by(triangles.len(), |k| triangles[k], tags, out);
}

/// [`mark_fan_quads`] over `n` triangles given by `triangle(k)`.
pub(crate) fn mark_fan_quads_by(
    n: usize,
    triangle: impl Fn(usize) -> [Vec3; 3],
    tags: &[u32],
    out: &mut Vec<bool>,
) {
    out.clear();
    out.extend((0..n).map(|k| {
        let Some(&tag) = tags.get(k) else {
            return false;
        };
        if k + 1 >= n || tags.get(k + 1) != Some(&tag) {
            return false;
        }
        let next = triangle(k + 1);
        let [a, b, c] = triangle(k);
        if next[0] != a || next[1] != c {
            return false;
        }
        let d = next[2];
        let n = (b - a).cross(c - a);
        let size = (c - a).length().max((d - b).length());
        let planar = n.dot(d - a).abs() <= 1e-4 * n.length() * size;
        let convex = (b - a).cross(d - a).dot(n) > 0.0 && (d - c).cross(b - c).dot(n) > 0.0;
        planar && convex && n.dot((c - a).cross(d - a)) > 0.0
    }));
}

/// Squared distance from `p` to the triangle `t` (its closest point by the Voronoi regions of
/// its vertices, edges and face: Ericson, *Real-Time Collision Detection*, 5.1.5).
pub(crate) fn distance_squared_to_triangle(p: Vec3, t: &[Vec3; 3]) -> f32 {
    let [a, b, c] = *t;
    let (ab, ac, ap) = (b - a, c - a, p - a);
    let (d1, d2) = (ab.dot(ap), ac.dot(ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return ap.length_squared();
    }
    let bp = p - b;
    let (d3, d4) = (ab.dot(bp), ac.dot(bp));
    if d3 >= 0.0 && d4 <= d3 {
        return bp.length_squared();
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return (ap - ab * v).length_squared();
    }
    let cp = p - c;
    let (d5, d6) = (ab.dot(cp), ac.dot(cp));
    if d6 >= 0.0 && d5 <= d6 {
        return cp.length_squared();
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return (ap - ac * w).length_squared();
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && d4 - d3 >= 0.0 && d5 - d6 >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return (bp - (c - b) * w).length_squared();
    }
    let denom = va + vb + vc;
    if denom == 0.0 || denom.is_nan() {
        // Degenerate: the nearest of its vertices.
        return ap
            .length_squared()
            .min(bp.length_squared())
            .min(cp.length_squared());
    }
    let (v, w) = (vb / denom, vc / denom);
    (ap - ab * v - ac * w).length_squared()
}

fn bounding_radius(vertices: &[Vec3], centre: Vec3) -> f32 {
    vertices
        .iter()
        .map(|v| v.distance(centre))
        .fold(0.0, f32::max)
}

/// Which element (or elements) each receiver point stands for: the hemicube computes one value
/// per element and needs this link; the point methods ignore it.
#[derive(Clone, Copy, Debug)]
pub enum ReceiverLinks<'a> {
    /// Receiver `j` is element `j`'s centre: `points.len() == element_areas.len()`.
    Centres,
    /// Receiver `j` is a mesh vertex shared by the elements
    /// `elements[offsets[j]..offsets[j + 1]]` (compressed rows, `offsets.len() == n + 1`).
    Vertices {
        /// Row starts into `elements`, one more than there are receivers.
        offsets: &'a [u32],
        /// Element ids adjacent to each vertex, row after row.
        elements: &'a [u32],
    },
    /// Receiver `j` is element `j`'s centre, and the elements gather into groups (a solver's
    /// patches) that the hemicube draws instead of the elements: the cheapest shots, for the
    /// weakest shooters, whose light is smooth at the groups' scale (see [`GroupLinks`]).
    Groups(GroupLinks<'a>),
}

/// Elements gathered into groups for the hemicube, with the groups' own surfaces to draw: a
/// few hundred patches instead of ten thousand elements make a shot several times cheaper.
/// Visibility is then decided per group (a group wholly shown or wholly hidden stands for
/// its elements), and per element only in a group partly hidden (a z-buffer lookup at the
/// element's centre). With [`crate::HemicubeParams::reciprocity`], a group lying wholly far
/// from the shooter shares its classic value `F_ij · A_i` among its visible elements in
/// proportion to the point kernel cosθi·cosθj/r² from the shooter's centre times their area.
/// The point methods ignore the grouping.
#[derive(Clone, Copy, Debug)]
pub struct GroupLinks<'a> {
    /// Per receiver (element): its group, below `areas.len()`.
    pub element_groups: &'a [u32],
    /// The receivers of each group in compressed rows: group `k`'s are
    /// `members[member_offsets[k]..member_offsets[k + 1]]` (`areas.len() + 1` offsets, rising
    /// from 0 to `members.len()`), each receiver in the row of its group in `element_groups`.
    /// A grouped hemicube shot goes row by row: a receiver in no row gets nothing.
    pub member_offsets: &'a [u32],
    /// Receiver indices, group after group.
    pub members: &'a [u32],
    /// The groups' surfaces as triangles (world space).
    pub triangles: &'a [[Vec3; 3]],
    /// Per triangle: its group (or [`NO_ELEMENT`] for an occluder that receives nothing).
    pub triangle_groups: &'a [u32],
    /// Per triangle: whether another triangle lies back to back with it (see
    /// [`crate::Visibility::set_back_to_back`]).
    pub back_to_back: &'a [bool],
    /// Per group: the area its pixels stand for, over which reciprocity spreads what they
    /// saw evenly when none of its elements' centres is visible. Elements that this area
    /// leaves out (a solver's buried elements) may still take a share, and the caller clears
    /// them. An area of 0 gives the group's receivers the exact value instead.
    pub areas: &'a [f32],
}

impl GroupLinks<'_> {
    /// Lengths and group ids for `n` receivers: what a shot needs to index safely.
    pub(crate) fn check_shape(&self, n: usize) -> Result<()> {
        if self.element_groups.len() != n {
            return Err(Error::LengthMismatch {
                what: "receiver groups",
                expected: n,
                actual: self.element_groups.len(),
            });
        }
        let m = self.triangles.len();
        if self.triangle_groups.len() != m || self.back_to_back.len() != m {
            return Err(Error::LengthMismatch {
                what: "group triangle tags and back-to-back flags",
                expected: m,
                actual: self.triangle_groups.len().min(self.back_to_back.len()),
            });
        }
        let n_groups = self.areas.len();
        let offsets = self.member_offsets;
        if offsets.len() != n_groups + 1
            || offsets.first() != Some(&0)
            || offsets.windows(2).any(|w| w[0] > w[1])
            || offsets
                .last()
                .is_some_and(|&o| o as usize != self.members.len())
        {
            return Err(Error::BadLinks {
                reason: "group member offsets must rise from 0 to members.len()",
            });
        }
        if let Some(&e) = self
            .element_groups
            .iter()
            .chain(self.triangle_groups.iter().filter(|&&t| t != NO_ELEMENT))
            .find(|&&e| e as usize >= n_groups)
        {
            return Err(Error::ElementOutOfRange {
                element: e,
                n_elements: n_groups,
            });
        }
        Ok(())
    }
}

/// The points that receive a shot: positions, unit normals (the receiving side), and the areas of
/// the elements the [`crate::Visibility`] triangles are tagged with.
///
/// Receivers may be element centres ([`Receivers::at_element_centres`]) or element vertices
/// ([`Receivers::at_vertices`]); centres are the more accurate (see the crate documentation).
#[derive(Clone, Copy, Debug)]
pub struct Receivers<'a> {
    /// Receiver positions.
    pub points: &'a [Vec3],
    /// Unit normals; a receiver gathers only from the half-space its normal points to.
    pub normals: &'a [Vec3],
    /// Area of every element, indexed by the element id of the visibility triangles.
    pub element_areas: &'a [f32],
    /// How receivers map to elements.
    pub links: ReceiverLinks<'a>,
}

impl<'a> Receivers<'a> {
    /// Receivers at element centres: receiver `j` is element `j`.
    pub fn at_element_centres(
        centres: &'a [Vec3],
        normals: &'a [Vec3],
        element_areas: &'a [f32],
    ) -> Self {
        Self {
            points: centres,
            normals,
            element_areas,
            links: ReceiverLinks::Centres,
        }
    }

    /// Receivers at mesh vertices, with the elements around each vertex in compressed rows.
    pub fn at_vertices(
        points: &'a [Vec3],
        normals: &'a [Vec3],
        element_areas: &'a [f32],
        offsets: &'a [u32],
        elements: &'a [u32],
    ) -> Self {
        Self {
            points,
            normals,
            element_areas,
            links: ReceiverLinks::Vertices { offsets, elements },
        }
    }

    /// Receivers at element centres, drawn by the hemicube as the groups of `groups`.
    pub fn at_element_centres_in_groups(
        centres: &'a [Vec3],
        normals: &'a [Vec3],
        element_areas: &'a [f32],
        groups: GroupLinks<'a>,
    ) -> Self {
        Self {
            points: centres,
            normals,
            element_areas,
            links: ReceiverLinks::Groups(groups),
        }
    }

    /// Number of receivers.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// Whether there are no receivers.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// Checks that the slices agree in length, normals are unit, areas positive and links in range.
    pub fn validate(&self) -> Result<()> {
        let n = self.points.len();
        if self.normals.len() != n {
            return Err(Error::LengthMismatch {
                what: "receiver normals",
                expected: n,
                actual: self.normals.len(),
            });
        }
        for (j, (p, nrm)) in self.points.iter().zip(self.normals).enumerate() {
            if !p.is_finite() {
                return Err(Error::NonFinite {
                    what: "receiver point",
                    index: j,
                });
            }
            if nrm.is_nan() || (nrm.length_squared() - 1.0).abs() >= 1e-3 {
                return Err(Error::NotUnitNormal {
                    index: j,
                    length: nrm.length(),
                });
            }
        }
        for (e, a) in self.element_areas.iter().enumerate() {
            if !(*a > 0.0 && a.is_finite()) {
                return Err(Error::BadElementArea {
                    element: e,
                    area: *a,
                });
            }
        }
        let n_elements = self.element_areas.len();
        match self.links {
            ReceiverLinks::Groups(g) => {
                if n_elements != n {
                    return Err(Error::LengthMismatch {
                        what: "element areas (receivers at centres)",
                        expected: n,
                        actual: n_elements,
                    });
                }
                g.check_shape(n)?;
                let n_groups = g.areas.len();
                if let Some((e, &a)) = g
                    .areas
                    .iter()
                    .enumerate()
                    .find(|(_, a)| !(**a >= 0.0 && a.is_finite()))
                {
                    return Err(Error::BadElementArea {
                        element: e,
                        area: a,
                    });
                }
                // (`check_shape` checked the offsets.)
                if g.members.len() != n {
                    return Err(Error::BadLinks {
                        reason: "every receiver must be a member of one group",
                    });
                }
                for k in 0..n_groups {
                    let row = g.member_offsets[k] as usize..g.member_offsets[k + 1] as usize;
                    if g.members[row]
                        .iter()
                        .any(|&j| g.element_groups.get(j as usize) != Some(&(k as u32)))
                    {
                        return Err(Error::BadLinks {
                            reason: "a group's members must be the receivers of that group",
                        });
                    }
                }
                if let Some(k) = g
                    .triangles
                    .iter()
                    .position(|t| !t.iter().all(|v| v.is_finite()))
                {
                    return Err(Error::NonFinite {
                        what: "group triangle",
                        index: k,
                    });
                }
            }
            ReceiverLinks::Centres => {
                if n_elements != n {
                    return Err(Error::LengthMismatch {
                        what: "element areas (receivers at centres)",
                        expected: n,
                        actual: n_elements,
                    });
                }
            }
            ReceiverLinks::Vertices { offsets, elements } => {
                if offsets.len() != n + 1 {
                    return Err(Error::LengthMismatch {
                        what: "vertex link offsets",
                        expected: n + 1,
                        actual: offsets.len(),
                    });
                }
                if offsets.windows(2).any(|w| w[0] > w[1])
                    || offsets
                        .last()
                        .is_some_and(|&o| o as usize != elements.len())
                {
                    return Err(Error::BadLinks {
                        reason: "offsets must rise to elements.len()",
                    });
                }
                if let Some(&e) = elements.iter().find(|&&e| e as usize >= n_elements) {
                    return Err(Error::ElementOutOfRange {
                        element: e,
                        n_elements,
                    });
                }
            }
        }
        Ok(())
    }
}

/// Clips the convex polygon `poly` to the half-space `dot(plane_normal, x - plane_point) > 0`
/// and writes the result to `out`, returning its vertex count (0 when nothing is left).
/// `out` must hold `poly.len() + 1` vertices.
pub(crate) fn clip_to_half_space(
    poly: &[Vec3],
    plane_point: Vec3,
    plane_normal: Vec3,
    out: &mut [Vec3],
) -> usize {
    let n = poly.len();
    let mut count = 0;
    for k in 0..n {
        let a = poly[k];
        let b = poly[(k + 1) % n];
        let ha = (a - plane_point).dot(plane_normal);
        let hb = (b - plane_point).dot(plane_normal);
        if ha > 0.0 {
            out[count] = a;
            count += 1;
        }
        if (ha > 0.0) != (hb > 0.0) && ha != hb {
            let t = ha / (ha - hb);
            out[count] = a + (b - a) * t;
            count += 1;
        }
    }
    if count < 3 { 0 } else { count }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::vec3;

    #[test]
    fn fan_split_planar_convex_quads_pair_and_nothing_else_does() {
        let (a, b, c, d) = (Vec3::ZERO, Vec3::X, vec3(1.0, 1.0, 0.0), Vec3::Y);
        let mut out = Vec::new();
        // A square split from a, then a lone triangle of another element.
        mark_fan_quads(&[[a, b, c], [a, c, d], [a, b, d]], &[0, 0, 1], &mut out);
        assert_eq!(out, [true, false, false]);
        // Different elements, or a split that is not the fan from a.
        mark_fan_quads(&[[a, b, c], [a, c, d]], &[0, 1], &mut out);
        assert_eq!(out, [false, false]);
        mark_fan_quads(&[[a, b, c], [c, d, a]], &[0, 0], &mut out);
        assert_eq!(out, [false, false]);
        // d lifted out of the plane by a hundredth of the size.
        let lifted = vec3(0.0, 1.0, 0.01);
        mark_fan_quads(&[[a, b, c], [a, c, lifted]], &[0, 0], &mut out);
        assert_eq!(out, [false, false]);
        // A dart: the corner at a is reflex (the two triangles make more than 180° there).
        let reflex = vec3(-1.0, -0.5, 0.0);
        mark_fan_quads(&[[a, b, c], [a, c, reflex]], &[0, 0], &mut out);
        assert_eq!(out, [false, false]);
        // A fan of three (a pentagon): the first two pair, the third stays alone, and every
        // flag says only whether its triangle pairs with the next.
        let e = vec3(-0.5, 0.5, 0.0);
        mark_fan_quads(&[[a, b, c], [a, c, d], [a, d, e]], &[0, 0, 0], &mut out);
        assert_eq!(out, [true, true, false]);
    }

    #[test]
    fn a_small_shooter_far_from_the_origin_is_accepted_and_exact() {
        // A patch of the Cornell box's red wall at 100k elements (the wall leans by 0.33°):
        // refused as not planar when Newell's sums ran in absolute coordinates.
        let v = [
            vec3(555.33795, 435.25516, 327.80692),
            vec3(555.4483, 454.1793, 327.80692),
            vec3(555.33795, 435.25516, 308.52414),
        ];
        let s = Shooter::try_new(2908, &v, false).unwrap();
        let exact = (v[1] - v[0]).cross(v[2] - v[0]);
        assert!((s.area() - 0.5 * exact.length()).abs() < 1e-3 * s.area());
        assert!(s.normal().dot(exact.normalize()) > 1.0 - 1e-6);
    }

    #[test]
    fn square_shooter_has_area_normal_centroid() {
        let v = [
            vec3(0.0, 0.0, 0.0),
            vec3(2.0, 0.0, 0.0),
            vec3(2.0, 1.0, 0.0),
            vec3(0.0, 1.0, 0.0),
        ];
        let s = Shooter::try_new(7, &v, false).unwrap();
        assert!((s.area() - 2.0).abs() < 1e-6);
        assert!((s.normal() - Vec3::Z).length() < 1e-6);
        assert!((s.centroid() - vec3(1.0, 0.5, 0.0)).length() < 1e-6);
        assert_eq!(s.patch_idx(), 7);
    }

    #[test]
    fn degenerate_and_nonconvex_shooters_are_refused() {
        let line = [Vec3::ZERO, Vec3::X, 2.0 * Vec3::X];
        assert!(matches!(
            Shooter::try_new(0, &line, false),
            Err(Error::DegenerateShooter { .. })
        ));
        let dart = [
            Vec3::ZERO,
            vec3(2.0, 0.0, 0.0),
            vec3(1.0, 0.2, 0.0),
            vec3(1.0, 2.0, 0.0),
        ];
        assert!(matches!(
            Shooter::try_new(0, &dart, false),
            Err(Error::NotConvexPlanar { vertex: 2, .. })
        ));
        assert!(matches!(
            Shooter::try_new(3, &[Vec3::ZERO; 2], false),
            Err(Error::ShooterVertexCount {
                patch_idx: 3,
                n_vertices: 2
            })
        ));
    }

    #[test]
    fn clipping_keeps_the_positive_side() {
        let sq = [
            vec3(-1.0, -1.0, 0.0),
            vec3(1.0, -1.0, 0.0),
            vec3(1.0, 1.0, 0.0),
            vec3(-1.0, 1.0, 0.0),
        ];
        let mut out = [Vec3::ZERO; 5];
        let n = clip_to_half_space(&sq, Vec3::ZERO, Vec3::X, &mut out);
        assert_eq!(n, 4);
        assert!(out[..n].iter().all(|v| v.x >= 0.0));
        assert_eq!(clip_to_half_space(&sq, Vec3::ZERO, Vec3::Z, &mut out), 0);
    }

    #[test]
    fn grouped_receivers_validate_their_links() {
        let p = [Vec3::ZERO; 3];
        let n = [Vec3::Z; 3];
        let a = [1.0; 3];
        let tri = [[Vec3::ZERO, Vec3::X, Vec3::Y]];
        let links =
            |groups: &'static [u32], offsets: &'static [u32], members: &'static [u32]| GroupLinks {
                element_groups: groups,
                member_offsets: offsets,
                members,
                triangles: &tri,
                triangle_groups: &[0],
                back_to_back: &[false],
                areas: &[2.0, 1.0],
            };
        let ok = links(&[0, 0, 1], &[0, 2, 3], &[0, 1, 2]);
        Receivers::at_element_centres_in_groups(&p, &n, &a, ok)
            .validate()
            .unwrap();
        for bad in [
            links(&[0, 0, 1], &[0, 1, 3], &[0, 1, 2]), // receiver 1 in group 1's row
            links(&[0, 0, 1], &[0, 2], &[0, 1, 2]),    // one offset short
            links(&[0, 0, 1], &[0, 3, 2], &[0, 1, 2]), // offsets falling
            links(&[0, 0, 1], &[1, 2, 3], &[0, 1, 2]), // offsets not from 0
            links(&[0, 0, 1], &[0, 2, 3], &[0, 1]),    // a receiver in no row
        ] {
            assert!(matches!(
                Receivers::at_element_centres_in_groups(&p, &n, &a, bad).validate(),
                Err(Error::BadLinks { .. })
            ));
        }
        assert!(matches!(
            Receivers::at_element_centres_in_groups(
                &p,
                &n,
                &a,
                links(&[0, 0, 2], &[0, 2, 3], &[0, 1, 2])
            )
            .validate(),
            Err(Error::ElementOutOfRange { element: 2, .. })
        ));
    }

    #[test]
    fn distance_to_a_triangle_by_region() {
        let t = [Vec3::ZERO, Vec3::X, Vec3::Y];
        let d = |p: Vec3| distance_squared_to_triangle(p, &t).sqrt();
        assert!((d(vec3(0.25, 0.25, 2.0)) - 2.0).abs() < 1e-6); // face
        assert!((d(vec3(-3.0, -4.0, 0.0)) - 5.0).abs() < 1e-6); // vertex a
        assert!((d(vec3(2.0, 0.0, 0.0)) - 1.0).abs() < 1e-6); // vertex b
        assert!((d(vec3(0.0, 3.0, 4.0)) - (4.0f32 + 16.0).sqrt()).abs() < 1e-6); // vertex c
        assert!((d(vec3(0.5, -1.0, 0.0)) - 1.0).abs() < 1e-6); // edge ab
        assert!((d(vec3(-1.0, 0.5, 0.0)) - 1.0).abs() < 1e-6); // edge ac
        assert!((d(vec3(1.0, 1.0, 0.0)) - 0.5f32.sqrt()).abs() < 1e-6); // edge bc
    }

    #[test]
    fn receivers_validate_lengths_and_links() {
        let p = [Vec3::ZERO; 2];
        let n = [Vec3::Z; 2];
        let a = [1.0; 2];
        Receivers::at_element_centres(&p, &n, &a)
            .validate()
            .unwrap();
        assert!(
            Receivers::at_element_centres(&p, &n[..1], &a)
                .validate()
                .is_err()
        );
        let off = [0, 1, 3];
        Receivers::at_vertices(&p, &n, &a, &off, &[0, 0, 1])
            .validate()
            .unwrap();
        assert!(matches!(
            Receivers::at_vertices(&p, &n, &a, &off, &[0, 0, 5]).validate(),
            Err(Error::ElementOutOfRange {
                element: 5,
                n_elements: 2
            })
        ));
    }
}
