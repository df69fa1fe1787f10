//! Buried receivers: leaves enclosed by back faces (the floor under a box), and the buried
//! part of a patch as convex pieces in its plane.

use glam::Vec3;
use radiosity_formfactor::{Shooter, Visibility};
use radiosity_mesh::{ElementId, Mesh, PatchId};

/// The buried part of patch `patch` as convex polygons in its plane: exactly its leaves
/// `buried`, merged where two pieces make a convex one (the
/// hull of both no larger than the two), first along each row of leaves, then piece with
/// piece. The dark parts are then what the solver's books call buried, no more: one convex
/// hull over all of them, where two boxes stand on one patch, took in the open part between
/// them (the Cornell box's floor patch under both blocks' corners lit the short block's side
/// facing the tall one 43% short); one hull per set of leaves that touch took in the open
/// corners of the staircase of leaves along a slanted edge (the blocks' points 1.5% low on
/// average and 4.9% at worst, against 1.2% and 4.1%).
pub(super) fn buried_parts(mesh: &Mesh, patch: PatchId, buried: &[ElementId]) -> Vec<Vec<Vec3>> {
    // Rows of leaves along the patch's first edge.
    let normal = mesh.patch_normals()[patch.index()];
    let corners = mesh.patch_corners(patch);
    let along = (corners[1] - corners[0]).normalize();
    let across = normal.cross(along);
    let mut order: Vec<(f32, f32, ElementId)> = buried
        .iter()
        .map(|&e| {
            let c = mesh.element_centres()[e.index()];
            (c.dot(across), c.dot(along), e)
        })
        .collect();
    order.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    // A piece: its convex polygon and its area. Two merge when the hull of both is a
    // shooter's polygon (few enough vertices) no larger than the two.
    let merged = |a: &(Vec<Vec3>, f32), b: &(Vec<Vec3>, f32)| {
        let both: Vec<Vec3> = a.0.iter().chain(&b.0).copied().collect();
        let hull = convex_hull_in_plane(&both, normal);
        let area = a.1 + b.1;
        let fits = Shooter::try_new(patch.0, &hull, false)
            .is_ok_and(|hull| hull.area() <= area * (1.0 + 1e-4));
        fits.then_some((hull, area))
    };
    let mut pieces: Vec<(Vec<Vec3>, f32)> = Vec::new();
    for &(_, _, e) in &order {
        let leaf = (
            mesh.element_vertices(e)
                .iter()
                .map(|v| mesh.positions()[v.index()])
                .collect(),
            mesh.element_areas()[e.index()],
        );
        match pieces.last().and_then(|last| merged(last, &leaf)) {
            Some(m) => *pieces.last_mut().unwrap() = m,
            None => pieces.push(leaf),
        }
    }
    // The rows' runs, merged piece with piece while any two make a convex one.
    'merging: loop {
        for i in 0..pieces.len() {
            for j in i + 1..pieces.len() {
                if let Some(m) = merged(&pieces[i], &pieces[j]) {
                    pieces[i] = m;
                    pieces.swap_remove(j);
                    continue 'merging;
                }
            }
        }
        break;
    }
    pieces.into_iter().map(|(polygon, _)| polygon).collect()
}

/// The convex hull of points lying in a plane with unit `normal` (Andrew's monotone chain in
/// the plane's coordinates), in order around it.
fn convex_hull_in_plane(points: &[Vec3], normal: Vec3) -> Vec<Vec3> {
    if points.len() < 3 {
        return Vec::new();
    }
    let (t, b) = normal.any_orthonormal_pair();
    let mut pts: Vec<(f32, f32, Vec3)> = points.iter().map(|&p| (p.dot(t), p.dot(b), p)).collect();
    pts.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    pts.dedup_by(|a, b| a.0 == b.0 && a.1 == b.1);
    let cross = |o: &(f32, f32, Vec3), a: &(f32, f32, Vec3), b: &(f32, f32, Vec3)| {
        (a.0 - o.0) * (b.1 - o.1) - (a.1 - o.1) * (b.0 - o.0)
    };
    let mut hull: Vec<(f32, f32, Vec3)> = Vec::with_capacity(2 * pts.len());
    // The lower chain left to right, then the upper one right to left, each without its last
    // point (the next chain's first).
    let mut chain = |points: &mut dyn Iterator<Item = &(f32, f32, Vec3)>| {
        let start = hull.len();
        for p in points {
            while hull.len() >= start + 2
                && cross(&hull[hull.len() - 2], &hull[hull.len() - 1], p) <= 0.0
            {
                hull.pop();
            }
            hull.push(*p);
        }
        hull.pop();
    };
    chain(&mut pts.iter());
    chain(&mut pts.iter().rev());
    if hull.len() < 3 {
        return Vec::new();
    }
    hull.into_iter().map(|p| p.2).collect()
}

/// Whether a receiver is enclosed: rays along its normal and at 60° around it all meet the
/// back of a surface (the floor under a box standing on it). Light neither reaches nor leaves
/// such a point.
pub(super) fn is_buried(vis: &Visibility, p: Vec3, n: Vec3, far: f32) -> bool {
    let origin = p + n * vis.epsilon();
    let (t, b) = n.any_orthonormal_pair();
    let (sin, cos) = (60f32.to_radians().sin(), 60f32.to_radians().cos());
    let directions = [
        n,
        n * cos + t * sin,
        n * cos - t * sin,
        n * cos + b * sin,
        n * cos - b * sin,
    ];
    directions
        .iter()
        .all(|&d| match vis.closest_hit(origin, d, far) {
            None => false,
            Some(hit) => {
                let [a, b, c] = vis.occluders()[hit.triangle_idx as usize];
                (b - a).cross(c - a).dot(d) > 0.0
            }
        })
}

#[cfg(test)]
mod tests {
    use super::*;
    use radiosity_formfactor::point_to_polygon;

    #[test]
    fn the_hull_of_a_lattice_block_is_its_outline() {
        // A 3 × 2 block of unit cells in the plane y = 1 (normal +y), corners repeated as the
        // cells share them, plus an inner point: the hull is the 3 × 2 rectangle.
        let mut points = Vec::new();
        for i in 0..3 {
            for j in 0..2 {
                for (di, dj) in [(0, 0), (1, 0), (1, 1), (0, 1)] {
                    points.push(Vec3::new((i + di) as f32, 1.0, (j + dj) as f32));
                }
            }
        }
        points.push(Vec3::new(1.5, 1.0, 0.5));
        let hull = convex_hull_in_plane(&points, Vec3::Y);
        assert_eq!(hull.len(), 4, "{hull:?}");
        for corner in [(0.0, 0.0), (3.0, 0.0), (3.0, 2.0), (0.0, 2.0)] {
            assert!(
                hull.contains(&Vec3::new(corner.0, 1.0, corner.1)),
                "{hull:?}"
            );
        }
        // Its exact form factor from a point above its middle equals the rectangle's.
        let p = Vec3::new(1.5, 2.0, 1.0);
        let rectangle = [
            Vec3::new(0.0, 1.0, 0.0),
            Vec3::new(3.0, 1.0, 0.0),
            Vec3::new(3.0, 1.0, 2.0),
            Vec3::new(0.0, 1.0, 2.0),
        ];
        let (a, b) = (
            point_to_polygon(p, Vec3::NEG_Y, &hull),
            point_to_polygon(p, Vec3::NEG_Y, &rectangle),
        );
        assert!((a - b).abs() < 1e-6, "{a} vs {b}");
        assert!(convex_hull_in_plane(&points[..2], Vec3::Y).is_empty());
    }
}
