//! Private polygon and triangle helpers of the estimators: vertex indexing, fan quads, distance to a
//! triangle and the one convex-polygon clipper.

use std::collections::HashMap;

use glam::Vec3;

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
/// quad with triangle `k + 1`: the same tag (an element or [`crate::NO_ELEMENT`]), the fan split of a quad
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
    let (bp, cp) = (p - b, p - c);
    let (d3, d4) = (ab.dot(bp), ac.dot(bp));
    let (d5, d6) = (ab.dot(cp), ac.dot(cp));
    let (vc, vb) = (d1 * d4 - d3 * d2, d5 * d2 - d1 * d6);
    // Vertex b, then the edge ab; vertex c, then the edge ac: the same tests with the two
    // edges from a swapped. Per vertex x: p − x, the edge a→x, the dot products of that
    // edge with p − a and p − x, the other edge's with p − x, and x's opposite barycentric
    // numerator.
    for (xp, ax, d_a, d_x, d_other, v) in [(bp, ab, d1, d3, d4, vc), (cp, ac, d2, d6, d5, vb)] {
        if d_x >= 0.0 && d_other <= d_x {
            return xp.length_squared();
        }
        if v <= 0.0 && d_a >= 0.0 && d_x <= 0.0 {
            return (ap - ax * (d_a / (d_a - d_x))).length_squared();
        }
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

/// Clips the convex polygon `poly` to the half-space `dot(plane_normal, x - plane_point) > 0`
/// and writes the result to `out`, returning its vertex count (0 when nothing is left).
/// `out` must hold `poly.len() + 1` vertices.
pub(crate) fn clip_to_half_space(
    poly: &[Vec3],
    plane_point: Vec3,
    plane_normal: Vec3,
    out: &mut [Vec3],
) -> usize {
    clip_convex(
        poly,
        out,
        |v| (v - plane_point).dot(plane_normal),
        |h| h > 0.0,
    )
}

/// The one clipper of the crate ([`radiosity_geom::clip_convex`]): the hemicube's near plane
/// and horizon, the receivers' tangent planes and the shooter's parts.
pub(crate) use radiosity_geom::clip_convex;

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
}
