//! Buried receivers: leaves enclosed by back faces (the floor under a box), and the buried
//! part of a patch as convex pieces in its plane.

use glam::{DVec3, Vec3};
use radiosity_formfactor::{Shooter, Visibility};
use radiosity_mesh::{ElementId, Mesh, PatchId};
use rayon::prelude::*;

use super::shooting::{LeafGeometry, PatchRows};

/// Where boxes stand on patches: the receivers enclosed by back faces, and per patch what
/// stays open. Light neither reaches nor leaves a buried receiver.
#[derive(Debug)]
pub(super) struct Burial {
    /// Per receiver: enclosed by back faces in every direction (the floor under a box).
    pub(super) buried: Vec<bool>,
    /// Per patch: the area of its leaves that are not buried.
    pub(super) open_area: Vec<f64>,
    /// Per patch partly buried: the area centroid of its open leaves.
    pub(super) open_centroid: Vec<Option<Vec3>>,
    /// Per patch partly buried: its buried leaves merged into convex pieces in its plane (see
    /// [`buried_parts`]), the parts no light leaves, whose form factors the hemicube's exact
    /// values must not count.
    pub(super) dark_parts: Vec<Vec<Vec<Vec3>>>,
}

impl Burial {
    /// Tests every receiver with rays of `ray_length` against `vis`, then sums each patch's
    /// open leaves.
    pub(super) fn new(
        mesh: &Mesh,
        leaves: &LeafGeometry,
        rows: &PatchRows,
        vis: &Visibility,
        ray_length: f32,
    ) -> Self {
        let buried: Vec<bool> = leaves
            .centres
            .par_iter()
            .zip(leaves.normals.par_iter())
            .map(|(&p, &n)| is_buried(vis, p, n, ray_length))
            .collect();
        let mut open_area = Vec::with_capacity(mesh.n_patches());
        let mut open_centroid = Vec::with_capacity(mesh.n_patches());
        let mut dark_parts = Vec::with_capacity(mesh.n_patches());
        for p in 0..mesh.n_patches() {
            let row = rows.of(p);
            let (mut open, mut total, mut weighted) = (0.0f64, 0.0f64, DVec3::ZERO);
            for &k in row {
                let area = f64::from(leaves.areas[k as usize]);
                total += area;
                if !buried[k as usize] {
                    open += area;
                    weighted += leaves.centres[k as usize].as_dvec3() * area;
                }
            }
            // The books need the open area exactly (its leaves keep the overshoot); the eye
            // moves only for a patch that is partly buried.
            open_area.push(open);
            let partly = open > 1e-6 * total && open < total * (1.0 - 1e-6);
            open_centroid.push(partly.then(|| (weighted / open).as_vec3()));
            let parts = if partly {
                let buried: Vec<ElementId> = row
                    .iter()
                    .filter(|&&k| buried[k as usize])
                    .map(|&k| mesh.leaves()[k as usize])
                    .collect();
                buried_parts(mesh, PatchId(p as u32), &buried)
            } else {
                Vec::new()
            };
            dark_parts.push(parts);
        }
        Self {
            buried,
            open_area,
            open_centroid,
            dark_parts,
        }
    }
}

/// The buried part of patch `patch` as convex polygons in its plane: exactly its leaves
/// `buried`, merged where two pieces make a convex one (the hull of both no larger than the
/// two), first along each row of leaves, then piece with piece. The dark parts are then what
/// the solver's books call buried, no more: a hull over more than that takes in open parts
/// that do shoot (see `docs/performance.md#design-notes-radiosity-solve`).
fn buried_parts(mesh: &Mesh, patch: PatchId, buried: &[ElementId]) -> Vec<Vec<Vec3>> {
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
        let fits = Shooter::new(patch.0, &hull, false)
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
        if let Some(last) = pieces.last_mut()
            && let Some(m) = merged(last, &leaf)
        {
            *last = m;
        } else {
            pieces.push(leaf);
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
fn is_buried(vis: &Visibility, p: Vec3, n: Vec3, ray_length: f32) -> bool {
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
        .all(|&d| match vis.closest_hit(origin, d, ray_length) {
            None => false,
            Some(hit) => {
                let [a, b, c] = vis.occluders()[hit.occluder_idx as usize];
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
