//! Consistent winding within connected pieces: one-sided faces that share an edge run along it
//! in opposite directions, as the faces of one oriented surface do.
//!
//! Corners are joined by exact position (exporters index shared vertices, and a transform maps
//! equal positions to equal positions). An edge used by exactly two faces links them; an edge
//! of three or more faces (fins, stacked walls) links none. Faces linked by edges they run
//! along in opposite directions agree and form a component. A component whose links to
//! another run the same direction along at least half of its boundary (a face wound against
//! the mesh around it) is wound against it and joins it, turned; one that touches another
//! along a little of its boundary only (a correct surface meeting a stray edge) stays a piece
//! of its own, for [`super::sides`] to judge. Within a piece, the part with the smaller area
//! is the one turned, so that a piece keeps the winding most of it was given. Every corner and
//! edge is read in each face's canonical order, so that a copy of the scene with every face
//! reversed finds the same pieces and turns the same faces within them.

use std::collections::HashMap;

use glam::Vec3;
use radiosity_geom::UnionFind;
use radiosity_scene::Scene;

use super::Faces;

/// "No piece": a two-sided face.
pub(crate) const NONE: u32 = u32::MAX;

/// The connected pieces of a scene's one-sided faces.
#[derive(Debug)]
pub(crate) struct Pieces {
    /// Per face: its piece, or [`NONE`] for a two-sided face.
    pub(crate) piece_of: Vec<u32>,
    /// Per face: whether it must be reversed to agree with the rest of its piece.
    pub(crate) against: Vec<bool>,
    /// The faces of each piece: `members[offsets[p]..offsets[p + 1]]`.
    pub(crate) offsets: Vec<u32>,
    pub(crate) members: Vec<u32>,
}

impl Pieces {
    /// The pieces of `faces`, which are `scene`'s polygons.
    pub(crate) fn new(scene: &Scene, faces: &Faces) -> Self {
        let n = faces.len();
        let links = links(scene, faces);
        // Components: faces joined by agreeing edges.
        let mut agree = UnionFind::new(n);
        for l in links.iter().filter(|l| !l.same_direction) {
            agree.union(l.a, l.b);
        }
        let component: Vec<u32> = (0..n as u32).map(|f| agree.find(f)).collect();
        let mut boundary = vec![0.0f64; n];
        for (f, &perimeter) in links.perimeters.iter().enumerate() {
            boundary[component[f] as usize] += perimeter;
        }
        for l in links.iter().filter(|l| !l.same_direction) {
            boundary[component[l.a as usize] as usize] -= 2.0 * l.length;
        }
        // Disagreeing edges between components, summed per pair.
        let mut between: Vec<((u32, u32), f64)> = links
            .iter()
            .filter(|l| l.same_direction)
            .map(|l| {
                let (a, b) = (component[l.a as usize], component[l.b as usize]);
                ((a.min(b), a.max(b)), l.length)
            })
            .filter(|((a, b), _)| a != b)
            .collect();
        between.sort_unstable_by_key(|x| x.0);
        let mut pairs: Vec<((u32, u32), f64)> = Vec::new();
        for (key, length) in between {
            match pairs.last_mut() {
                Some((k, total)) if *k == key => *total += length,
                _ => pairs.push((key, length)),
            }
        }
        pairs.sort_by(|x, y| y.1.total_cmp(&x.1).then(x.0.cmp(&y.0)));
        let mut turned = ParityUnionFind::new(n);
        for ((a, b), length) in pairs {
            let smaller = boundary[a as usize].min(boundary[b as usize]);
            if length >= JOIN_BOUNDARY * smaller {
                turned.union(a, b);
            }
        }
        // Pieces in the order of their first faces; each face's parity to its piece's root.
        let mut piece_of = vec![NONE; n];
        let mut against = vec![false; n];
        let mut root_piece: HashMap<u32, u32> = HashMap::new();
        let mut sizes: Vec<u32> = Vec::new();
        let mut areas: Vec<[f64; 2]> = Vec::new();
        for f in 0..n {
            if faces.two_sided[f] {
                continue;
            }
            let (root, parity) = turned.find(component[f]);
            let p = *root_piece.entry(root).or_insert_with(|| {
                sizes.push(0);
                areas.push([0.0; 2]);
                (sizes.len() - 1) as u32
            });
            piece_of[f] = p;
            against[f] = parity;
            sizes[p as usize] += 1;
            areas[p as usize][usize::from(parity)] += f64::from(faces.areas[f]);
        }
        let mut offsets = vec![0u32];
        for &size in &sizes {
            offsets.push(offsets.last().copied().unwrap_or(0) + size);
        }
        let mut fill = offsets.clone();
        let mut members = vec![0u32; offsets.last().copied().unwrap_or(0) as usize];
        for f in 0..n {
            let p = piece_of[f];
            if p != NONE {
                // The smaller part (by area) is the one reversed.
                let [kept, other] = areas[p as usize];
                if other > kept {
                    against[f] = !against[f];
                }
                members[fill[p as usize] as usize] = f as u32;
                fill[p as usize] += 1;
            }
        }
        Self {
            piece_of,
            against,
            offsets,
            members,
        }
    }

    /// Number of pieces.
    pub(crate) fn len(&self) -> usize {
        self.offsets.len() - 1
    }

    /// The faces of piece `p`.
    pub(crate) fn faces_of(&self, p: usize) -> &[u32] {
        &self.members[self.offsets[p] as usize..self.offsets[p + 1] as usize]
    }
}

/// A component joins a neighbour wound against it when their shared edges make up at least
/// this fraction of the boundary of the one with less boundary.
const JOIN_BOUNDARY: f64 = 0.5;

/// Union-find that keeps, for every id, whether it is turned relative to its root.
struct ParityUnionFind {
    parent: Vec<u32>,
    parity: Vec<bool>,
}

impl ParityUnionFind {
    fn new(n: usize) -> Self {
        Self {
            parent: (0..n as u32).collect(),
            parity: vec![false; n],
        }
    }

    /// The root of `x` and whether `x` is turned relative to it.
    fn find(&mut self, x: u32) -> (u32, bool) {
        let (mut root, mut parity) = (x, false);
        while self.parent[root as usize] != root {
            parity ^= self.parity[root as usize];
            root = self.parent[root as usize];
        }
        (root, parity)
    }

    /// Joins `a` and `b`, `b` turned relative to `a`; nothing if they are joined already.
    fn union(&mut self, a: u32, b: u32) {
        let ((ra, pa), (rb, pb)) = (self.find(a), self.find(b));
        if ra != rb {
            let (root, child) = (ra.min(rb), ra.max(rb));
            self.parent[child as usize] = root;
            self.parity[child as usize] = pa ^ pb ^ true;
        }
    }
}

/// Two faces linked by an edge only they use: its length, and whether they run along it in
/// the same direction (so that one of the two is wound against the other).
struct Link {
    a: u32,
    b: u32,
    same_direction: bool,
    length: f64,
}

/// Every link, and each face's perimeter.
struct Links {
    list: Vec<Link>,
    perimeters: Vec<f64>,
}

impl Links {
    fn iter(&self) -> impl Iterator<Item = &Link> + '_ {
        self.list.iter()
    }
}

/// A position's bits, with −0 read as +0, for joining corners by exact position.
fn key(v: Vec3) -> [u32; 3] {
    (v + Vec3::ZERO).to_array().map(f32::to_bits)
}

fn links(scene: &Scene, faces: &Faces) -> Links {
    let n = faces.len();
    let mut point_ids: HashMap<[u32; 3], u32> = HashMap::new();
    let mut perimeters = vec![0.0f64; n];
    // (lower point, higher point, face, whether the face runs from lower to higher, length).
    let mut edges: Vec<(u32, u32, u32, bool, f64)> = Vec::new();
    for (f, perimeter) in perimeters.iter_mut().enumerate() {
        if faces.two_sided[f] {
            continue;
        }
        // Corners in canonical order, so that the points' ids, the edges' order and every
        // sum are the same whichever way the scene is wound.
        let vertices = faces.canonical_vertices(scene, f);
        let ids: Vec<u32> = vertices
            .iter()
            .map(|&v| {
                let next = point_ids.len() as u32;
                *point_ids.entry(key(v)).or_insert(next)
            })
            .collect();
        for k in 0..ids.len() {
            let next = (k + 1) % ids.len();
            let (a, b) = (ids[k], ids[next]);
            let length = f64::from(vertices[k].distance(vertices[next]));
            *perimeter += length;
            if a != b {
                let low_to_high = (a < b) == faces.canonical[f];
                edges.push((a.min(b), a.max(b), f as u32, low_to_high, length));
            }
        }
    }
    edges.sort_unstable_by_key(|x| (x.0, x.1, x.2));
    let mut list = Vec::new();
    let mut i = 0;
    while i < edges.len() {
        let mut j = i + 1;
        while j < edges.len() && (edges[j].0, edges[j].1) == (edges[i].0, edges[i].1) {
            j += 1;
        }
        if j - i == 2 && edges[i].2 != edges[i + 1].2 {
            let (e, g) = (edges[i], edges[i + 1]);
            list.push(Link {
                a: e.2,
                b: g.2,
                same_direction: e.3 == g.3,
                length: e.4,
            });
        }
        i = j;
    }
    Links { list, perimeters }
}
