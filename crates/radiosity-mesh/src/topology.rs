//! Welding and conforming subdivision classes: which polygon corners and edges share vertices,
//! and which edges must be divided alike, computed once per scene and independent of sizes.
//!
//! Welding works on the input polygons, before any subdivision, so that it is exact afterwards:
//! corners are matched by quantized position, an edge shared by two polygons is *welded* when
//! both sides belong to one surface, and a welded edge owns one run of vertices that both
//! polygons use. Conformity follows from divisions: every edge in a *class* (the edges that
//! must be divided alike: both sides of a welded edge, opposite sides of a quad, the three sides
//! of a triangle) gets the same number of divisions, so vertices along welded edges coincide.

use std::collections::HashMap;

use glam::{DVec3, Vec3};
use radiosity_geom::{area_centroid, newell};
use radiosity_scene::{MaterialId, Scene};

use crate::error::{Error, Result};
use crate::merge;
use crate::texture;
use radiosity_geom::UnionFind;

/// Corner welding tolerance, relative to the diagonal of the scene's bounding box. Corners of
/// different polygons closer than this are one point. 1e-6 is about 16 f32 ulps at the
/// scene's extent: it absorbs the rounding of exported and transformed coordinates and is far
/// below any feature a radiosity mesh resolves. Corners of one polygon are never merged.
pub const WELD_TOLERANCE: f64 = 1e-6;

/// Polygons whose unit normals differ by less than about 1 mrad (0.06°) are coplanar. The
/// loaders accept polygons planar within 1e-4 of their diameter, so normals of one flat wall
/// agree far better than this, while the gentlest curved tessellation bends far more.
pub(crate) const COPLANAR_COS: f64 = 1.0 - 5e-7;

/// Vertex normals closer than about 1.4° count as the same normal when deciding whether an
/// edge is smooth (exporters write normals with 4–6 decimals).
const SAME_NORMAL_COS: f64 = 1.0 - 3e-4;

/// "No index" in the `u32` tables below.
pub(crate) const NONE: u32 = u32::MAX;

/// A quad or triangle that is subdivided as a regular lattice.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Piece {
    /// Index into `Topology::polygons` (scene order, a two-sided polygon's back after its front).
    pub(crate) polygon: u32,
    /// 3 or 4.
    pub(crate) n_corners: u8,
    /// Corner vertices, counter-clockwise seen from the front.
    pub(crate) corners: [u32; 4],
    /// Edge groups; edge `k` runs from corner `k` to corner `k + 1`.
    pub(crate) edges: [u32; 4],
}

/// An edge that owns one run of vertices: a welded pair of polygon edges, a free polygon edge,
/// or an internal spoke of a fan-triangulated polygon.
#[derive(Clone, Copy, Debug)]
pub(crate) struct EdgeGroup {
    /// Endpoint corner vertices, `a < b`: the run is laid out from `a` to `b`.
    pub(crate) a: u32,
    /// See `a`.
    pub(crate) b: u32,
    /// The division class.
    pub(crate) class: u32,
}

/// What the mesher keeps about each input polygon.
#[derive(Clone, Debug)]
pub(crate) struct PolygonInfo {
    /// The input polygons this face is made of, as indices into
    /// [`Scene::polygons`](radiosity_scene::Scene::polygons): one, or two for a pair of
    /// coplanar triangles merged into a quad (the second [`NONE`] otherwise).
    pub(crate) inputs: [u32; 2],
    pub(crate) object: u32,
    pub(crate) material: MaterialId,
    /// Unit geometric normal (Newell), f64.
    pub(crate) normal: DVec3,
    /// Area from the input vertices, f64.
    pub(crate) area: f64,
    /// Range into `Topology::slot_positions` and `slot_welded`.
    pub(crate) first_slot: u32,
    pub(crate) n_corners: u32,
    /// The back face of a two-sided polygon: the polygon reversed, meshed as a surface of its
    /// own (it welds only to other back faces).
    pub(crate) back: bool,
}

/// The size-independent structure of a scene's mesh.
#[derive(Clone, Debug)]
pub(crate) struct Topology {
    pub(crate) polygons: Vec<PolygonInfo>,
    /// Input corner positions, one per polygon corner ("slot").
    pub(crate) slot_positions: Vec<Vec3>,
    /// Whether the edge from slot `k` to the next corner is welded to a neighbour.
    pub(crate) slot_welded: Vec<bool>,
    /// Position and shading normal of each corner vertex (welded corners, then fan centres).
    pub(crate) corner_positions: Vec<Vec3>,
    pub(crate) corner_normals: Vec<Vec3>,
    pub(crate) edges: Vec<EdgeGroup>,
    pub(crate) pieces: Vec<Piece>,
    /// Longest edge of each division class, which fixes the class's divisions.
    pub(crate) class_max_length: Vec<f64>,
    pub(crate) total_area: f64,
}

impl Topology {
    /// Welds the scene's polygons and finds the division classes, in six steps: corner
    /// points, welded edges, corner vertices, edge groups, pieces, division classes.
    pub(crate) fn new(scene: &Scene, smooth_angle_deg: f32) -> Result<Self> {
        if scene.n_polygons() == 0 {
            return Err(Error::EmptyScene);
        }
        let smooth_cos = f64::from(smooth_angle_deg).to_radians().cos();
        let slots = Slots::new(scene);
        let total_area = slots.polygons.iter().map(|p| p.area).sum();
        let slot_point = match_points(scene, &slots);
        let partner = pair_edges(&slots, &slot_point, smooth_cos);
        let inputs = texture::textured_inputs(scene);
        let allowed =
            |p: &PolygonInfo, q: &PolygonInfo| texture::one_uv_map(scene, inputs.as_deref(), p, q);
        let (slots, partner) = merge::quads_from_triangle_pairs(slots, partner, &allowed);
        let mut corners = join_corners(&slots, &partner);
        let (mut edges, slot_edge) = edge_groups(&slots, &partner, &corners.slot_vertex);
        let pieces = pieces(&slots, &mut corners, &mut edges, &slot_edge);
        let class_max_length = division_classes(&pieces, &mut edges, &corners.positions);
        Ok(Self {
            polygons: slots.polygons,
            slot_positions: slots.positions,
            slot_welded: partner.iter().map(|&p| p != NONE).collect(),
            corner_positions: corners.positions,
            corner_normals: corners.normals,
            edges,
            pieces,
            class_max_length,
            total_area,
        })
    }
}

/// The polygons and their corner slots, in scene order, with what each slot was given.
pub(crate) struct Slots {
    pub(crate) polygons: Vec<PolygonInfo>,
    /// Position of each slot.
    pub(crate) positions: Vec<Vec3>,
    /// The shading normal the file gave each slot, if any.
    pub(crate) given_normals: Vec<Option<Vec3>>,
    /// The polygon each slot belongs to.
    pub(crate) polygon: Vec<u32>,
    /// Smoothing group of each polygon.
    pub(crate) smoothing: Vec<u32>,
    /// Whether each polygon came with shading normals.
    pub(crate) has_normals: Vec<bool>,
}

impl Slots {
    fn new(scene: &Scene) -> Self {
        let mut slots = Slots {
            polygons: Vec::with_capacity(scene.n_polygons()),
            positions: Vec::new(),
            given_normals: Vec::new(),
            polygon: Vec::new(),
            smoothing: Vec::with_capacity(scene.n_polygons()),
            has_normals: Vec::with_capacity(scene.n_polygons()),
        };
        // A two-sided polygon is two one-sided faces back to back, each with its own elements
        // and radiosity: light that reaches one face is reflected by that face alone.
        let mut input = 0u32;
        for (object_idx, object) in scene.objects.iter().enumerate() {
            for polygon in &object.polygons {
                let sides: &[bool] = if scene.material(polygon.material).two_sided {
                    &[false, true]
                } else {
                    &[false]
                };
                for &back in sides {
                    let first_slot = slots.positions.len() as u32;
                    let n_corners = polygon.vertices.len();
                    let corner = |k: usize| if back { n_corners - 1 - k } else { k };
                    let n = newell((0..n_corners).map(|k| polygon.vertices[corner(k)].as_dvec3()));
                    slots.polygons.push(PolygonInfo {
                        inputs: [input, NONE],
                        object: object_idx as u32,
                        material: polygon.material,
                        normal: n.normalize_or_zero(),
                        area: 0.5 * n.length(),
                        first_slot,
                        n_corners: n_corners as u32,
                        back,
                    });
                    slots.smoothing.push(polygon.smoothing_group);
                    slots.has_normals.push(polygon.normals.is_some());
                    for k in 0..n_corners {
                        slots.positions.push(polygon.vertices[corner(k)]);
                        slots.given_normals.push(
                            polygon.normals.as_ref().and_then(|ns| {
                                ns.get(corner(k)).map(|&n| if back { -n } else { n })
                            }),
                        );
                        slots.polygon.push((slots.polygons.len() - 1) as u32);
                    }
                }
                input += 1;
            }
        }
        slots
    }

    pub(crate) fn len(&self) -> usize {
        self.positions.len()
    }

    /// The polygon slot `s` belongs to.
    pub(crate) fn polygon_of(&self, s: usize) -> &PolygonInfo {
        &self.polygons[self.polygon[s] as usize]
    }

    /// The slot after `s` round its polygon.
    pub(crate) fn next(&self, s: usize) -> usize {
        let p = self.polygon_of(s);
        let k = s as u32 - p.first_slot;
        (p.first_slot + (k + 1) % p.n_corners) as usize
    }
}

/// 1. Points: corners matched by quantized position on a grid of cell size eps, searching the
///    27 neighbouring cells so that points straddling a cell boundary match. Returns each
///    slot's point.
fn match_points(scene: &Scene, slots: &Slots) -> Vec<u32> {
    let (lo, hi) = scene.bounds();
    let diagonal = (hi - lo).as_dvec3().length();
    let eps = (WELD_TOLERANCE * diagonal).max(f64::MIN_POSITIVE);
    let cell_of = |p: Vec3| -> [i64; 3] {
        let q = (p.as_dvec3() - lo.as_dvec3()) / eps;
        [q.x.floor() as i64, q.y.floor() as i64, q.z.floor() as i64]
    };
    let mut grid: HashMap<[i64; 3], Vec<u32>> = HashMap::new();
    let mut point_positions: Vec<DVec3> = Vec::new();
    let mut slot_point = vec![NONE; slots.len()];
    for s in 0..slots.len() {
        let p = slots.positions[s].as_dvec3();
        let c = cell_of(slots.positions[s]);
        let own = slots.polygon_of(s);
        let own_points = &slot_point[own.first_slot as usize..s];
        let mut best = NONE;
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    let key = [c[0] + dx, c[1] + dy, c[2] + dz];
                    for &q in grid.get(&key).map(Vec::as_slice).unwrap_or(&[]) {
                        if q < best
                            && point_positions[q as usize].distance_squared(p) <= eps * eps
                            && !own_points.contains(&q)
                        {
                            best = q;
                        }
                    }
                }
            }
        }
        if best == NONE {
            best = point_positions.len() as u32;
            point_positions.push(p);
            grid.entry(c).or_default().push(best);
        }
        slot_point[s] = best;
    }
    slot_point
}

/// 2. Edges: polygon edges with the same two points on the same side (front faces, or the
///    back faces of two-sided polygons), found by sorting (deterministic). Returns each slot's
///    welded partner slot, or [`NONE`].
fn pair_edges(slots: &Slots, slot_point: &[u32], smooth_cos: f64) -> Vec<u32> {
    let n_slots = slots.len();
    let mut edge_keys: Vec<((u64, bool), u32)> = (0..n_slots)
        .map(|s| {
            let (a, b) = (slot_point[s], slot_point[slots.next(s)]);
            let (lo, hi) = if a < b { (a, b) } else { (b, a) };
            let back = slots.polygon_of(s).back;
            (((u64::from(lo) << 32) | u64::from(hi), back), s as u32)
        })
        .collect();
    edge_keys.sort_unstable();
    let mut partner = vec![NONE; n_slots];
    let mut i = 0;
    while i < edge_keys.len() {
        let mut j = i + 1;
        while j < edge_keys.len() && edge_keys[j].0 == edge_keys[i].0 {
            j += 1;
        }
        // Exactly two uses: a manifold edge. Three or more (fins, stacked walls) never weld,
        // so that every welded edge has exactly two sides.
        if j - i == 2 {
            let (s, t) = (edge_keys[i].1 as usize, edge_keys[i + 1].1 as usize);
            let weld = {
                let (ps, pt) = (slots.polygon[s] as usize, slots.polygon[t] as usize);
                let opposite = slot_point[s] == slot_point[slots.next(t)]
                    && slot_point[t] == slot_point[slots.next(s)];
                let (polygons, normals) = (&slots.polygons, &slots.given_normals);
                ps != pt
                    && opposite
                    && polygons[ps].material == polygons[pt].material
                    && is_smooth_edge(
                        &polygons[ps],
                        &polygons[pt],
                        [slots.smoothing[ps], slots.smoothing[pt]],
                        [slots.has_normals[ps], slots.has_normals[pt]],
                        // Normals at the shared corners, from both sides.
                        [
                            (normals[s], normals[slots.next(t)]),
                            (normals[slots.next(s)], normals[t]),
                        ],
                        smooth_cos,
                    )
            };
            if weld {
                partner[s] = t as u32;
                partner[t] = s as u32;
            }
        }
        i = j;
    }
    partner
}

/// The corner vertices: each slot's vertex, and each vertex's position and shading normal.
struct Corners {
    slot_vertex: Vec<u32>,
    positions: Vec<Vec3>,
    normals: Vec<Vec3>,
}

/// 3. Corner vertices: corner slots joined across welded edges. A corner shared by a crease
///    and a smooth edge is shared only on the smooth side.
fn join_corners(slots: &Slots, partner: &[u32]) -> Corners {
    let n_slots = slots.len();
    let mut corners_uf = UnionFind::new(n_slots);
    for (s, &t) in partner.iter().enumerate() {
        let t = t as usize;
        if t != NONE as usize && s < t {
            corners_uf.union(s as u32, slots.next(t) as u32);
            corners_uf.union(slots.next(s) as u32, t as u32);
        }
    }
    let mut root_vertex = vec![NONE; n_slots];
    let mut slot_vertex = vec![NONE; n_slots];
    let mut positions = Vec::new();
    let mut normal_sums: Vec<DVec3> = Vec::new();
    for (s, vertex) in slot_vertex.iter_mut().enumerate() {
        let r = corners_uf.find(s as u32) as usize;
        if root_vertex[r] == NONE {
            root_vertex[r] = positions.len() as u32;
            // The first slot's position: welded corners agree within the tolerance.
            positions.push(slots.positions[s]);
            normal_sums.push(DVec3::ZERO);
        }
        let v = root_vertex[r];
        *vertex = v;
        // Given normals as they are; otherwise the face normal weighted by the corner angle,
        // so that a vertex normal does not depend on how a face was split.
        let contribution = match slots.given_normals[s] {
            Some(n) => n.as_dvec3(),
            None => {
                let p = slots.polygon_of(s);
                let k = s as u32 - p.first_slot;
                let prev = (p.first_slot + (k + p.n_corners - 1) % p.n_corners) as usize;
                let here = slots.positions[s].as_dvec3();
                let e1 = slots.positions[prev].as_dvec3() - here;
                let e2 = slots.positions[slots.next(s)].as_dvec3() - here;
                p.normal * e1.angle_between(e2).max(1e-12)
            }
        };
        normal_sums[v as usize] += contribution;
    }
    let normals: Vec<Vec3> = normal_sums
        .iter()
        .enumerate()
        .map(|(v, n)| {
            let n = n.normalize_or_zero();
            if n == DVec3::ZERO {
                // Opposite normals cancelled (cannot happen across welded edges, which bend
                // less than 180°): fall back to the first slot's face normal.
                let s = slot_vertex.iter().position(|&x| x == v as u32).unwrap_or(0);
                slots.polygon_of(s).normal.as_vec3()
            } else {
                n.as_vec3()
            }
        })
        .collect();
    Corners {
        slot_vertex,
        positions,
        normals,
    }
}

/// A new edge group from vertex `a` to vertex `b` (stored with `a < b`); its id.
fn new_edge(edges: &mut Vec<EdgeGroup>, a: u32, b: u32) -> u32 {
    let (a, b) = if a < b { (a, b) } else { (b, a) };
    edges.push(EdgeGroup { a, b, class: NONE });
    (edges.len() - 1) as u32
}

/// 4. Edge groups for polygon edges: a welded pair shares the group of its first slot.
///    Returns the groups and each slot's group.
fn edge_groups(slots: &Slots, partner: &[u32], slot_vertex: &[u32]) -> (Vec<EdgeGroup>, Vec<u32>) {
    let n_slots = slots.len();
    let mut edges: Vec<EdgeGroup> = Vec::with_capacity(n_slots);
    let mut slot_edge = vec![NONE; n_slots];
    for s in 0..n_slots {
        let t = partner[s];
        slot_edge[s] = if t != NONE && (t as usize) < s {
            slot_edge[t as usize]
        } else {
            new_edge(&mut edges, slot_vertex[s], slot_vertex[slots.next(s)])
        };
    }
    (edges, slot_edge)
}

/// 5. Pieces: triangles and quads as they are, larger convex polygons as a fan around their
///    area centroid, whose spokes are internal edges shared by two triangles (the centres
///    join the corner vertices, the spokes the edge groups). A centroid fan keeps regular
///    polygons (tessellated discs) free of the slivers a fan from one corner makes.
fn pieces(
    slots: &Slots,
    corners: &mut Corners,
    edges: &mut Vec<EdgeGroup>,
    slot_edge: &[u32],
) -> Vec<Piece> {
    let mut pieces = Vec::with_capacity(slots.polygons.len());
    for (pi, p) in slots.polygons.iter().enumerate() {
        let first = p.first_slot as usize;
        let n = p.n_corners as usize;
        let vertex = |k: usize| corners.slot_vertex[first + k % n];
        let edge = |k: usize| slot_edge[first + k % n];
        if n <= 4 {
            let mut piece_corners = [NONE; 4];
            let mut piece_edges = [NONE; 4];
            for k in 0..n {
                piece_corners[k] = vertex(k);
                piece_edges[k] = edge(k);
            }
            pieces.push(Piece {
                polygon: pi as u32,
                n_corners: n as u8,
                corners: piece_corners,
                edges: piece_edges,
            });
            continue;
        }
        let centre = area_centroid((0..n).map(|k| slots.positions[first + k].as_dvec3()));
        let centre_normal = (0..n)
            .map(|k| corners.normals[vertex(k) as usize].as_dvec3())
            .sum::<DVec3>()
            .normalize_or(p.normal);
        let c = corners.positions.len() as u32;
        corners.positions.push(centre.as_vec3());
        corners.normals.push(centre_normal.as_vec3());
        let spokes: Vec<u32> = (0..n).map(|k| new_edge(edges, c, vertex(k))).collect();
        for k in 0..n {
            pieces.push(Piece {
                polygon: pi as u32,
                n_corners: 3,
                corners: [c, vertex(k), vertex(k + 1), NONE],
                edges: [spokes[k], edge(k), spokes[(k + 1) % n], NONE],
            });
        }
    }
    pieces
}

/// 6. Division classes: the edges that must be divided alike (opposite sides of a quad, the
///    sides of a triangle, and through the groups both sides of a welded edge). Sets each
///    group's class and returns each class's longest edge.
fn division_classes(
    pieces: &[Piece],
    edges: &mut [EdgeGroup],
    corner_positions: &[Vec3],
) -> Vec<f64> {
    let mut classes = UnionFind::new(edges.len());
    for piece in pieces {
        let e = piece.edges;
        if piece.n_corners == 4 {
            classes.union(e[0], e[2]);
            classes.union(e[1], e[3]);
        } else {
            classes.union(e[0], e[1]);
            classes.union(e[1], e[2]);
        }
    }
    let mut root_class = vec![NONE; edges.len()];
    let mut class_max_length: Vec<f64> = Vec::new();
    for (e, edge) in edges.iter_mut().enumerate() {
        let r = classes.find(e as u32) as usize;
        if root_class[r] == NONE {
            root_class[r] = class_max_length.len() as u32;
            class_max_length.push(0.0);
        }
        let class = root_class[r];
        edge.class = class;
        let (a, b) = (edge.a as usize, edge.b as usize);
        let length = corner_positions[a]
            .as_dvec3()
            .distance(corner_positions[b].as_dvec3());
        let max = &mut class_max_length[class as usize];
        *max = max.max(length);
    }
    class_max_length
}

/// Whether two same-material polygons sharing an edge are one surface there.
fn is_smooth_edge(
    p: &PolygonInfo,
    q: &PolygonInfo,
    smoothing: [u32; 2],
    has_normals: [bool; 2],
    shared_normals: [(Option<Vec3>, Option<Vec3>); 2],
    smooth_cos: f64,
) -> bool {
    let cos = p.normal.dot(q.normal);
    if cos >= COPLANAR_COS {
        // A flat surface built from several polygons is always one surface.
        return true;
    }
    if has_normals[0] && has_normals[1] {
        // The file said how it shades: smooth exactly where both sides give the same normal.
        return shared_normals.iter().all(|&(a, b)| match (a, b) {
            (Some(a), Some(b)) => a.as_dvec3().dot(b.as_dvec3()) >= SAME_NORMAL_COS,
            _ => false,
        });
    }
    if smoothing[0] != 0 && smoothing[1] != 0 {
        return smoothing[0] == smoothing[1];
    }
    cos > smooth_cos
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn area_centroid_of_a_square_is_its_centre() {
        let pts = [DVec3::ZERO, DVec3::X, DVec3::new(1.0, 1.0, 0.0), DVec3::Y];
        assert!(area_centroid(pts.into_iter()).distance(DVec3::new(0.5, 0.5, 0.0)) < 1e-12);
        assert!((0.5 * newell(pts.iter().copied()).length() - 1.0).abs() < 1e-12);
    }
}
