//! Normals, areas and centroids of polygons given by their vertices in order.

use crate::{Scalar, Vector};

/// Newell's vector of a polygon: its direction is the polygon's normal (right-hand rule), its
/// length twice the area. For a non-planar polygon it is the normal of the best-fitting plane.
///
/// The sum runs about the first vertex, `Σ (pᵢ − p₀) × (pᵢ₊₁ − p₀)` over every edge including
/// the closing one, so that coordinates far from the origin keep their precision. No points
/// give the zero vector.
pub fn newell<V: Vector>(points: impl IntoIterator<Item = V>) -> V {
    let mut points = points.into_iter();
    let Some(origin) = points.next() else {
        return V::ZERO;
    };
    // Every point relative to the first, the first included (zero for finite coordinates).
    let relative = |p: V| p - origin;
    let first = relative(origin);
    let mut n = V::ZERO;
    let mut a = first;
    for p in points {
        let b = relative(p);
        n += a.cross(b);
        a = b;
    }
    n += a.cross(first);
    n
}

/// A triangle's area: `½ |(b − a) × (c − a)|`.
#[inline]
pub fn triangle_area<V: Vector>(a: V, b: V, c: V) -> V::Scalar {
    V::Scalar::HALF * (b - a).cross(c - a).length()
}

/// The areas of a polygon's fan triangles `(p₀, pₖ, pₖ₊₁)`, k = 1 … n − 2, in order: their sum
/// is a convex polygon's area. Fewer than three points give none.
pub fn fan_areas<V: Vector>(points: &[V]) -> impl Iterator<Item = V::Scalar> + '_ {
    (1..points.len().saturating_sub(1)).map(|k| triangle_area(points[0], points[k], points[k + 1]))
}

/// Area centroid of a convex polygon: the centroids of its fan triangles weighted by their
/// [`triangle_area`]s. Where the fan has no area, the vertices' mean (NaN for no vertices).
///
/// For a non-convex polygon use [`planar_centroid`], which signs the fan's areas.
pub fn area_centroid<V: Vector>(points: impl Iterator<Item = V> + Clone) -> V {
    let mut fan = points.clone();
    let mut weighted = V::ZERO;
    let mut total = V::Scalar::ZERO;
    if let (Some(o), Some(mut b)) = (fan.next(), fan.next()) {
        for c in fan {
            let a = triangle_area(o, b, c);
            weighted += a * (o + b + c) / V::Scalar::THREE;
            total += a;
            b = c;
        }
    }
    if total > V::Scalar::ZERO {
        weighted / total
    } else {
        let count = points.clone().count();
        points.sum::<V>() / V::Scalar::from_count(count)
    }
}

/// Area centroid of a planar polygon, convex or not, from its [`newell`] vector: the fan
/// triangles' vertex sums weighted by their cross products along the unit normal (negative
/// where the polygon turns back), over three times the Newell length.
///
/// Not bit-identical to [`area_centroid`], whose weights are unsigned lengths: each caller keeps
/// the one its results were made with. A degenerate polygon (zero `newell`) gives NaN.
pub fn planar_centroid<V: Vector>(points: &[V], newell: V) -> V {
    let twice_area = newell.length();
    let normal = newell / twice_area;
    let mut weighted = V::ZERO;
    for k in 1..points.len().saturating_sub(1) {
        let a = (points[k] - points[0])
            .cross(points[k + 1] - points[0])
            .dot(normal);
        weighted += a * (points[0] + points[k] + points[k + 1]);
    }
    weighted / (V::Scalar::THREE * twice_area)
}

/// Sutherland–Hodgman clip of the convex polygon `poly` to the vertices whose signed distance
/// `dist` passes `keep` (`> 0`, or `>= 0` to keep what lies on the plane), written to `out`
/// (room for `poly.len() + 1` in exact arithmetic; rounding near collinear corners can make up
/// to `2 · poly.len()`, a kept corner and a crossing per edge); returns the vertex count, 0 when
/// fewer than 3 are left.
#[inline]
pub fn clip_convex<V: Vector>(
    poly: &[V],
    out: &mut [V],
    dist: impl Fn(V) -> V::Scalar,
    keep: impl Fn(V::Scalar) -> bool,
) -> usize {
    let n = poly.len();
    let mut count = 0;
    for k in 0..n {
        let a = poly[k];
        let b = poly[(k + 1) % n];
        let (ha, hb) = (dist(a), dist(b));
        if keep(ha) {
            out[count] = a;
            count += 1;
        }
        // (Where `keep` differs, `ha != hb`: the division is safe.)
        if keep(ha) != keep(hb) {
            out[count] = a + (b - a) * (ha / (ha - hb));
            count += 1;
        }
    }
    if count < 3 { 0 } else { count }
}

#[cfg(test)]
mod tests {
    use glam::{DVec3, Vec3, dvec3, vec3};

    use super::*;

    const FAR: DVec3 = dvec3(1e6, -1e6, 1e6);

    /// An L of area 3 about +z, far from the origin, starting next to its notch (so that its
    /// fan from the first vertex folds back).
    fn l_shape() -> Vec<DVec3> {
        let corners = [(2, 1), (1, 1), (1, 2), (0, 2), (0, 0), (2, 0)];
        corners
            .iter()
            .map(|&(x, y)| FAR + dvec3(f64::from(x), f64::from(y), 0.0))
            .collect()
    }

    #[test]
    fn newell_gives_normal_and_twice_the_area_in_both_precisions() {
        let l = l_shape();
        let n = newell(l.iter().copied());
        assert_eq!(n, dvec3(0.0, 0.0, 6.0));
        let local: Vec<Vec3> = l.iter().map(|&p| (p - l[0]).as_vec3()).collect();
        assert_eq!(newell(local.iter().copied()), vec3(0.0, 0.0, 6.0));
        let mut reversed = l.clone();
        reversed.reverse();
        assert_eq!(newell(reversed), dvec3(0.0, 0.0, -6.0));
        assert_eq!(newell(Vec::<Vec3>::new()), Vec3::ZERO);
    }

    #[test]
    fn newell_matches_the_sum_written_out() {
        // The L in f32, bent out of its plane so that every term rounds.
        let p: Vec<Vec3> = l_shape()
            .iter()
            .enumerate()
            .map(|(k, q)| q.as_vec3() + vec3(0.1, 0.3, 0.37) * k as f32)
            .collect();
        let mut expected = Vec3::ZERO;
        for k in 0..p.len() {
            expected += (p[k] - p[0]).cross(p[(k + 1) % p.len()] - p[0]);
        }
        assert_eq!(newell(p.iter().copied()), expected);
    }

    #[test]
    fn fan_areas_and_centroids_of_a_convex_polygon() {
        let square = [Vec3::ZERO, 2.0 * Vec3::X, vec3(2.0, 1.0, 0.0), Vec3::Y];
        assert_eq!(fan_areas(&square).collect::<Vec<_>>(), [1.0, 1.0]);
        assert_eq!(fan_areas(&square[..2]).count(), 0);
        let centre = vec3(1.0, 0.5, 0.0);
        assert!(area_centroid(square.into_iter()).distance(centre) < 1e-6);
        assert!(planar_centroid(&square, newell(square)).distance(centre) < 1e-6);
        assert_eq!(triangle_area(DVec3::ZERO, DVec3::X, DVec3::Y), 0.5);
    }

    #[test]
    fn only_the_planar_centroid_is_right_for_a_concave_polygon() {
        let l = l_shape();
        let centre = FAR + dvec3(5.0 / 6.0, 5.0 / 6.0, 0.0);
        let n = newell(l.iter().copied());
        assert!(planar_centroid(&l, n).distance(centre) < 1e-9);
        assert!(area_centroid(l.iter().copied()).distance(centre) > 1e-3);
    }

    #[test]
    fn a_fan_without_area_falls_back_to_the_mean() {
        let line = [DVec3::ZERO, DVec3::X, 2.0 * DVec3::X];
        assert_eq!(area_centroid(line.into_iter()), DVec3::X);
        assert_eq!(area_centroid([DVec3::Y].into_iter()), DVec3::Y);
    }
}
