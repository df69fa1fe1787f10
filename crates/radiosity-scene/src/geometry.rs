//! Polygon geometry the loaders need: normals, planarity, convexity and triangulation.

use glam::{DVec3, Vec3};
use radiosity_geom::{newell, triangle_area};

/// Newell's vector summed in f64: its direction is the polygon's normal, its length twice the area.
fn newell_f64(vertices: &[Vec3]) -> DVec3 {
    newell(vertices.iter().map(|v| v.as_dvec3()))
}

/// Newell's normal: [`newell_f64`] rounded to f32.
pub(crate) fn newell_normal(vertices: &[Vec3]) -> Vec3 {
    newell_f64(vertices).as_vec3()
}

/// Axis-aligned bounds of the points; `(0, 0)` when there are none.
pub(crate) fn bounds(points: impl Iterator<Item = Vec3>) -> (Vec3, Vec3) {
    let mut min = Vec3::splat(f32::INFINITY);
    let mut max = Vec3::splat(f32::NEG_INFINITY);
    for p in points {
        min = min.min(p);
        max = max.max(p);
    }
    if min.x > max.x {
        (Vec3::ZERO, Vec3::ZERO)
    } else {
        (min, max)
    }
}

/// Relative tolerance for planarity: a vertex farther than this times the polygon's diameter
/// from the polygon's plane makes it non-planar. f32 input carries about 1e-7 relative noise.
pub(crate) const PLANARITY_TOLERANCE: f64 = 1e-4;

/// A polygon's area below this times its squared diameter counts as zero.
pub(crate) const ZERO_AREA_TOLERANCE: f64 = 1e-10;

/// What to do with a polygon the file gave us.
#[derive(Debug, PartialEq)]
pub(crate) enum Prepared {
    /// Planar, convex, positive area: kept as it is (after removing repeated vertices).
    Keep(Vec<usize>),
    /// Concave or non-planar: these triangles (vertex indices into the input) replace it.
    /// Triangles of zero area are left out; `n_dropped` counts them.
    Triangulated {
        triangles: Vec<[usize; 3]>,
        n_dropped: usize,
    },
    /// No area at all.
    ZeroArea,
}

/// Classifies a polygon and triangulates it where it must be.
pub(crate) fn prepare(vertices: &[Vec3]) -> Prepared {
    // Drop repeated consecutive vertices (exporters write them).
    let mut keep: Vec<usize> = Vec::with_capacity(vertices.len());
    for i in 0..vertices.len() {
        if keep.last().is_none_or(|&j| vertices[j] != vertices[i]) {
            keep.push(i);
        }
    }
    while keep.len() > 1 && vertices[keep[0]] == vertices[keep[keep.len() - 1]] {
        keep.pop();
    }
    if keep.len() < 3 {
        return Prepared::ZeroArea;
    }
    let pts: Vec<DVec3> = keep.iter().map(|&i| vertices[i].as_dvec3()).collect();
    let size = diameter(&pts);
    let sub: Vec<Vec3> = keep.iter().map(|&i| vertices[i]).collect();
    let n = newell_f64(&sub);
    let area = 0.5 * n.length();
    if area.is_nan() || area <= ZERO_AREA_TOLERANCE * size * size {
        return Prepared::ZeroArea;
    }
    let normal = n / n.length();
    let centroid = pts.iter().copied().sum::<DVec3>() / pts.len() as f64;
    let planar = pts
        .iter()
        .all(|p| (p - centroid).dot(normal).abs() <= PLANARITY_TOLERANCE * size);
    if planar && pts.len() == 3 {
        return Prepared::Keep(keep);
    }
    if planar && is_convex(&pts, normal) {
        return Prepared::Keep(keep);
    }
    let local = if planar || pts.len() > 4 {
        ear_clip(&pts, normal)
    } else {
        // A non-planar quad: split along the shorter diagonal, which bends it least.
        if pts[0].distance_squared(pts[2]) <= pts[1].distance_squared(pts[3]) {
            vec![[0, 1, 2], [0, 2, 3]]
        } else {
            vec![[0, 1, 3], [1, 2, 3]]
        }
    };
    let mut triangles = Vec::with_capacity(local.len());
    let mut n_dropped = 0;
    for t in local {
        let tri = [pts[t[0]], pts[t[1]], pts[t[2]]];
        let d = diameter(&tri);
        let a = triangle_area(tri[0], tri[1], tri[2]);
        if a > ZERO_AREA_TOLERANCE * d * d {
            triangles.push([keep[t[0]], keep[t[1]], keep[t[2]]]);
        } else {
            n_dropped += 1;
        }
    }
    if triangles.is_empty() {
        return Prepared::ZeroArea;
    }
    Prepared::Triangulated {
        triangles,
        n_dropped,
    }
}

fn diameter(pts: &[DVec3]) -> f64 {
    let mut d2: f64 = 0.0;
    for (i, a) in pts.iter().enumerate() {
        for b in &pts[i + 1..] {
            d2 = d2.max(a.distance_squared(*b));
        }
    }
    d2.sqrt()
}

/// Convex (and not self-intersecting): every turn goes the same way as the normal, and the
/// turns add up to one revolution.
fn is_convex(pts: &[DVec3], normal: DVec3) -> bool {
    let n = pts.len();
    let mut total_angle = 0.0;
    for i in 0..n {
        let a = pts[i];
        let b = pts[(i + 1) % n];
        let c = pts[(i + 2) % n];
        let e0 = b - a;
        let e1 = c - b;
        let turn = e0.cross(e1).dot(normal);
        if turn < -1e-12 * e0.length() * e1.length() {
            return false;
        }
        total_angle += e0.angle_between(e1);
    }
    (total_angle - std::f64::consts::TAU).abs() < 1e-6
}

/// Ear clipping in the polygon's plane (projected along its dominant normal axis). Always
/// returns n − 2 triangles for a simple polygon; for a self-intersecting one it still returns a
/// fan of whatever remains, so the loader never fails here.
fn ear_clip(pts: &[DVec3], normal: DVec3) -> Vec<[usize; 3]> {
    // Build a 2D frame in the plane.
    let u = normal.any_orthonormal_vector();
    let v = normal.cross(u);
    let p2: Vec<(f64, f64)> = pts.iter().map(|p| (p.dot(u), p.dot(v))).collect();
    let cross = |a: usize, b: usize, c: usize| {
        let (ax, ay) = p2[a];
        let (bx, by) = p2[b];
        let (cx, cy) = p2[c];
        (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)
    };
    let mut remaining: Vec<usize> = (0..pts.len()).collect();
    let mut triangles = Vec::with_capacity(pts.len().saturating_sub(2));
    while remaining.len() > 3 {
        let m = remaining.len();
        let mut clipped = false;
        for k in 0..m {
            let (a, b, c) = (
                remaining[(k + m - 1) % m],
                remaining[k],
                remaining[(k + 1) % m],
            );
            if cross(a, b, c) <= 0.0 {
                continue; // reflex or degenerate corner
            }
            let inside = remaining.iter().any(|&q| {
                q != a
                    && q != b
                    && q != c
                    && cross(a, b, q) >= 0.0
                    && cross(b, c, q) >= 0.0
                    && cross(c, a, q) >= 0.0
            });
            if !inside {
                triangles.push([a, b, c]);
                remaining.remove(k);
                clipped = true;
                break;
            }
        }
        if !clipped {
            // Self-intersecting input: finish with a fan; zero-area pieces are dropped later.
            for k in 1..remaining.len() - 1 {
                triangles.push([remaining[0], remaining[k], remaining[k + 1]]);
            }
            return triangles;
        }
    }
    triangles.push([remaining[0], remaining[1], remaining[2]]);
    triangles
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: f32, y: f32, z: f32) -> Vec3 {
        Vec3::new(x, y, z)
    }

    /// A polygon in the plane z = 0 from its corners' (x, y).
    fn in_xy<const N: usize>(corners: [(i8, i8); N]) -> [Vec3; N] {
        corners.map(|(x, y)| v(x.into(), y.into(), 0.))
    }

    #[test]
    fn unit_square_keeps_and_has_area_one() {
        let sq = [v(0., 0., 0.), v(1., 0., 0.), v(1., 1., 0.), v(0., 1., 0.)];
        assert_eq!(prepare(&sq), Prepared::Keep(vec![0, 1, 2, 3]));
        let n = newell_normal(&sq);
        assert!((n - v(0., 0., 2.)).length() < 1e-6);
    }

    #[test]
    fn concave_l_shape_is_ear_clipped_with_area_preserved() {
        // An L of area 3, counter-clockwise about +z.
        let l = in_xy([(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)]);
        let Prepared::Triangulated {
            triangles,
            n_dropped,
        } = prepare(&l)
        else {
            panic!("an L is concave");
        };
        assert_eq!(n_dropped, 0);
        assert_eq!(triangles.len(), 4);
        let mut area = 0.0;
        for t in triangles {
            let n = (l[t[1]] - l[t[0]]).cross(l[t[2]] - l[t[0]]);
            assert!(n.z > 0.0, "triangles keep the winding");
            area += 0.5 * n.length();
        }
        assert!((area - 3.0).abs() < 1e-6);
    }

    #[test]
    fn non_planar_quad_splits_along_shorter_diagonal() {
        let q = [v(0., 0., 0.), v(1., 0., 0.), v(1., 1., 0.1), v(0., 1., 0.)];
        let Prepared::Triangulated { triangles, .. } = prepare(&q) else {
            panic!("bent quad must split");
        };
        assert_eq!(triangles.len(), 2);
    }

    #[test]
    fn degenerate_polygons_are_zero_area() {
        assert_eq!(
            prepare(&[v(0., 0., 0.), v(1., 0., 0.), v(2., 0., 0.)]),
            Prepared::ZeroArea
        );
        assert_eq!(
            prepare(&[v(0., 0., 0.), v(0., 0., 0.), v(1., 1., 1.)]),
            Prepared::ZeroArea
        );
        assert_eq!(prepare(&[v(0., 0., 0.), v(1., 0., 0.)]), Prepared::ZeroArea);
    }

    #[test]
    fn repeated_vertices_are_removed() {
        let sq = in_xy([(0, 0), (1, 0), (1, 0), (1, 1), (0, 1), (0, 0)]);
        assert_eq!(prepare(&sq), Prepared::Keep(vec![0, 1, 3, 4]));
    }

    #[test]
    fn convex_pentagon_stays_whole_far_from_origin() {
        let c = v(1e6, -1e6, 1e6);
        let pent: Vec<Vec3> = (0..5)
            .map(|k| {
                let a = k as f32 * std::f32::consts::TAU / 5.0;
                c + v(a.cos(), 0.0, -a.sin()) * 10.0
            })
            .collect();
        assert!(matches!(prepare(&pent), Prepared::Keep(ref k) if k.len() == 5));
    }
}
