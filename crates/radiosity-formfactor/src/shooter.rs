//! The shooting patch: a convex planar polygon that sends light, with its area, normal and centroid.

use glam::Vec3;

use crate::{Error, Result};

/// The most vertices a [`Shooter`] may have. Kernels clip the polygon into fixed-size stack
/// buffers, so that no shot allocates.
pub const MAX_SHOOTER_VERTICES: usize = 32;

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
    pub fn new(patch_idx: u32, vertices: &'a [Vec3], two_sided: bool) -> Result<Self> {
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
        let newell = radiosity_geom::newell(vertices.iter().copied());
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
        let centroid = radiosity_geom::planar_centroid(vertices, newell);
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

fn bounding_radius(vertices: &[Vec3], centre: Vec3) -> f32 {
    vertices
        .iter()
        .map(|v| v.distance(centre))
        .fold(0.0, f32::max)
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::vec3;

    #[test]
    fn a_small_shooter_far_from_the_origin_is_accepted_and_exact() {
        // A patch of the Cornell box's red wall at 100k elements (the wall leans by 0.33°):
        // refused as not planar when Newell's sums ran in absolute coordinates.
        let v = [
            vec3(555.33795, 435.25516, 327.80692),
            vec3(555.4483, 454.1793, 327.80692),
            vec3(555.33795, 435.25516, 308.52414),
        ];
        let s = Shooter::new(2908, &v, false).unwrap();
        let exact = (v[1] - v[0]).cross(v[2] - v[0]);
        assert!((s.area() - 0.5 * exact.length()).abs() < 1e-3 * s.area());
        assert!(s.normal().dot(exact.normalize()) > 1.0 - 1e-6);
    }

    #[test]
    fn square_shooter_has_area_normal_centroid() {
        let v = [Vec3::ZERO, 2.0 * Vec3::X, vec3(2.0, 1.0, 0.0), Vec3::Y];
        let s = Shooter::new(7, &v, false).unwrap();
        assert!((s.area() - 2.0).abs() < 1e-6);
        assert!((s.normal() - Vec3::Z).length() < 1e-6);
        assert!((s.centroid() - vec3(1.0, 0.5, 0.0)).length() < 1e-6);
        assert_eq!(s.patch_idx(), 7);
    }

    #[test]
    fn degenerate_and_nonconvex_shooters_are_refused() {
        let line = [Vec3::ZERO, Vec3::X, 2.0 * Vec3::X];
        assert!(matches!(
            Shooter::new(0, &line, false),
            Err(Error::DegenerateShooter { .. })
        ));
        let dart = [
            Vec3::ZERO,
            vec3(2.0, 0.0, 0.0),
            vec3(1.0, 0.2, 0.0),
            vec3(1.0, 2.0, 0.0),
        ];
        assert!(matches!(
            Shooter::new(0, &dart, false),
            Err(Error::NotConvexPlanar { vertex: 2, .. })
        ));
        assert!(matches!(
            Shooter::new(3, &[Vec3::ZERO; 2], false),
            Err(Error::ShooterVertexCount {
                patch_idx: 3,
                n_vertices: 2
            })
        ));
    }
}
