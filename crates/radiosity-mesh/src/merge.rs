//! Coplanar triangle pairs meshed as the quads they were. Exporters write every quad as two
//! triangles; a triangle's lattice is divided along its longest edge, the diagonal, so the two
//! triangles of a rectangle need several times the elements and patches of the rectangle's own
//! lattice. Merging the pairs back makes the mesh (nearly) independent of how the input was
//! triangulated.
//!
//! Pairs are chosen greedily, best-shaped quad first: a triangle may border several coplanar
//! neighbours (a tiled floor), and the pairing that restores rectangles is the one whose quads
//! have the squarest corners. Ties go to the lower slot, so the choice is deterministic.

use glam::DVec3;
use radiosity_geom::newell;

use crate::topology::{COPLANAR_COS, NONE, PolygonInfo, Slots};

/// Every corner of a merged quad must turn by at least this sine (about 10°) and less than
/// 180°: the quad is convex and has neither a spike nor a near-straight corner, so its lattice
/// is as well shaped as the triangles' were.
const MIN_CORNER_SINE: f64 = 0.17;

/// Merges pairs of triangles of one object that share a welded edge, lie in one plane, form
/// a well-shaped convex quad and that `allowed` accepts (a textured pair: one uv map). Returns
/// the new slots (scene order: a quad stands where its first triangle stood) and the welded
/// partner of each new slot.
pub(crate) fn quads_from_triangle_pairs(
    slots: Slots,
    partner: Vec<u32>,
    allowed: &dyn Fn(&PolygonInfo, &PolygonInfo) -> bool,
) -> (Slots, Vec<u32>) {
    let mut candidates: Vec<(f64, u32)> = Vec::new();
    for (s, &t) in partner.iter().enumerate() {
        if t == NONE || (t as usize) < s {
            continue;
        }
        let (p, q) = (slots.polygon_of(s), slots.polygon_of(t as usize));
        // Welded edges already join only polygons of one material and one side.
        if p.n_corners != 3
            || q.n_corners != 3
            || p.object != q.object
            || p.normal.dot(q.normal) < COPLANAR_COS
            || !allowed(p, q)
        {
            continue;
        }
        let corners = quad_slots(&slots, s, t as usize).map(|k| slots.positions[k].as_dvec3());
        if let Some(score) = min_corner_sine(&corners, p.normal) {
            candidates.push((score, s as u32));
        }
    }
    if candidates.is_empty() {
        return (slots, partner);
    }
    candidates.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));

    // The diagonal slot (in the pair's first triangle) of each merged polygon.
    let mut diagonal = vec![NONE; slots.polygons.len()];
    for &(_, s) in &candidates {
        let t = partner[s as usize];
        let (ps, pt) = (slots.polygon[s as usize], slots.polygon[t as usize]);
        if diagonal[ps as usize] == NONE && diagonal[pt as usize] == NONE {
            diagonal[ps as usize] = s;
            diagonal[pt as usize] = s;
        }
    }

    let mut merged = Slots {
        polygons: Vec::with_capacity(slots.polygons.len()),
        positions: Vec::with_capacity(slots.len()),
        given_normals: Vec::with_capacity(slots.len()),
        polygon: Vec::with_capacity(slots.len()),
        smoothing: Vec::with_capacity(slots.polygons.len()),
        has_normals: Vec::with_capacity(slots.polygons.len()),
    };
    let mut new_slot = vec![NONE; slots.len()];
    let mut kept: Vec<usize> = Vec::with_capacity(slots.len());
    for (pi, p) in slots.polygons.iter().enumerate() {
        let first = p.first_slot as usize;
        let s = diagonal[pi];
        let (info, old_slots, has_normals) = if s == NONE {
            let old: Vec<usize> = (first..first + p.n_corners as usize).collect();
            (p.clone(), old, slots.has_normals[pi])
        } else if slots.polygon[s as usize] as usize == pi {
            let t = partner[s as usize] as usize;
            let q = slots.polygon_of(t);
            let quad = quad_slots(&slots, s as usize, t);
            let normal = newell(quad.iter().map(|&k| slots.positions[k].as_dvec3()));
            let info = PolygonInfo {
                inputs: [p.inputs[0], q.inputs[0]],
                normal: normal.normalize_or(p.normal),
                area: p.area + q.area,
                n_corners: 4,
                ..p.clone()
            };
            let has = slots.has_normals[pi] && slots.has_normals[slots.polygon[t] as usize];
            (info, quad.to_vec(), has)
        } else {
            continue; // The pair's second triangle, part of the quad already written.
        };
        let polygon = merged.polygons.len() as u32;
        merged.polygons.push(PolygonInfo {
            first_slot: merged.positions.len() as u32,
            ..info
        });
        merged.smoothing.push(slots.smoothing[pi]);
        merged.has_normals.push(has_normals);
        for k in old_slots {
            new_slot[k] = merged.positions.len() as u32;
            merged.positions.push(slots.positions[k]);
            merged.given_normals.push(slots.given_normals[k]);
            merged.polygon.push(polygon);
            kept.push(k);
        }
    }
    // A kept slot's partner is never a dropped diagonal: the diagonals partner each other.
    let partner = kept
        .iter()
        .map(|&k| match partner[k] {
            NONE => NONE,
            t => new_slot[t as usize],
        })
        .collect();
    (merged, partner)
}

/// The quad of triangles (A, B, C) and (B, A, D) whose shared edge runs from slot `s` (A → B)
/// and back from slot `t` (B → A): slots B, C, A, D, each the slot whose edge leaves that corner
/// along the quad's boundary, so the quad keeps the triangles' outer edges and their welds.
fn quad_slots(slots: &Slots, s: usize, t: usize) -> [usize; 4] {
    let b = slots.next(s);
    let a = slots.next(t);
    [b, slots.next(b), a, slots.next(a)]
}

/// The smallest corner sine of a quad that is convex seen along `normal` with every corner
/// sine at least [`MIN_CORNER_SINE`]; `None` otherwise.
fn min_corner_sine(corners: &[DVec3; 4], normal: DVec3) -> Option<f64> {
    let mut min = f64::INFINITY;
    for k in 0..4 {
        let here = corners[k];
        let to_next = corners[(k + 1) % 4] - here;
        let to_prev = corners[(k + 3) % 4] - here;
        let lengths = to_next.length() * to_prev.length();
        if lengths <= 0.0 {
            return None;
        }
        let sine = to_next.cross(to_prev).dot(normal) / lengths;
        if sine < MIN_CORNER_SINE {
            return None;
        }
        min = min.min(sine);
    }
    Some(min)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A quad in z = 0 from its corners' (x, y).
    fn quad(corners: [[f64; 2]; 4]) -> [DVec3; 4] {
        corners.map(|[x, y]| DVec3::new(x, y, 0.0))
    }

    #[test]
    fn corner_sines_of_a_unit_square_are_one() {
        let square = quad([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]);
        assert_eq!(min_corner_sine(&square, DVec3::Z), Some(1.0));
        // Seen from the back it winds clockwise: not a front-facing convex quad.
        assert_eq!(min_corner_sine(&square, -DVec3::Z), None);
    }

    #[test]
    fn concave_and_flat_quads_are_refused() {
        let dart = quad([[0.0, 0.0], [2.0, 1.0], [0.0, 2.0], [0.5, 1.0]]);
        assert_eq!(min_corner_sine(&dart, DVec3::Z), None);
        // A corner of 177.7°: the quad is a triangle with a vertex on its edge.
        let flat = quad([[0.0, 0.0], [1.0, 0.0], [2.0, 0.04], [0.0, 1.0]]);
        assert_eq!(min_corner_sine(&flat, DVec3::Z), None);
        // A spike of 5.7° at the origin.
        let spike = quad([[0.0, 0.0], [10.0, 0.0], [10.0, 0.1], [9.0, 0.9]]);
        assert_eq!(min_corner_sine(&spike, DVec3::Z), None);
        // A long trapezoid is well shaped.
        let trapezoid = quad([[0.0, 0.0], [10.0, 0.4], [10.0, 1.0], [0.0, 1.0]]);
        assert!(min_corner_sine(&trapezoid, DVec3::Z).unwrap() > 0.99);
    }
}
