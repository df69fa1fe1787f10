//! Meshing proper: the [`Mesher`] that welds a scene once, and the subdivision of its pieces
//! into patch-major lattices of elements with shared vertices.

use glam::{DVec3, Vec3};
use radiosity_geom::{area_centroid, newell};
use radiosity_scene::{MeshSettings, Scene};

use crate::error::{Error, Result};
use crate::ids::{ElementId, PatchId, VertexId};
use crate::mesh::Mesh;
use crate::sizes::{Divisions, MeshEstimate, MeshSizes, piece_counts};
use crate::texture::{self, Texturing};
use crate::topology::{NONE, Piece, Topology};

/// Welds a scene's polygons once, then resolves sizes, estimates and builds meshes from it.
///
/// ```
/// # use radiosity_mesh::Mesher;
/// # fn demo(scene: &radiosity_scene::Scene) -> Result<(), radiosity_mesh::Error> {
/// let mesher = Mesher::new(scene, &scene.mesh)?;
/// let sizes = mesher.resolve_sizes()?;
/// println!("{} elements", mesher.estimate(&sizes).n_elements);
/// let mesh = mesher.build(&sizes)?;
/// # Ok(()) }
/// ```
#[derive(Debug)]
pub struct Mesher<'s> {
    scene: &'s Scene,
    settings: MeshSettings,
    topology: Topology,
    memory_limit: u64,
}

/// Element ids, vertex ids and patch ids are 32-bit; this many is the most a mesh may hold.
const MAX_IDS: u128 = u32::MAX as u128 - 1;

impl<'s> Mesher<'s> {
    /// Welds `scene` with `settings.smooth_angle_deg` (default
    /// [`MeshSettings::DEFAULT_SMOOTH_ANGLE_DEG`]); the sizes in `settings` are used by
    /// [`Mesher::resolve_sizes`]. The memory limit defaults to
    /// [`Mesher::default_memory_limit`]. Refuses a scene that fails [`Scene::validate`]
    /// ([`Error::Scene`]).
    pub fn new(scene: &'s Scene, settings: &MeshSettings) -> Result<Self> {
        scene.validate()?;
        let angle = settings
            .smooth_angle_deg
            .unwrap_or(MeshSettings::DEFAULT_SMOOTH_ANGLE_DEG);
        if !(0.0..=180.0).contains(&angle) {
            return Err(Error::InvalidSmoothAngle { value: angle });
        }
        Ok(Self {
            scene,
            settings: *settings,
            topology: Topology::new(scene, angle)?,
            memory_limit: Self::default_memory_limit(),
        })
    }

    /// Half the memory the operating system reports available (`MemAvailable` in
    /// `/proc/meminfo`), or 8 GiB where that cannot be read.
    pub fn default_memory_limit() -> u64 {
        std::fs::read_to_string("/proc/meminfo")
            .ok()
            .and_then(|text| {
                let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
                let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
                Some(kib.saturating_mul(1024) / 2)
            })
            .unwrap_or(8 << 30)
    }

    /// Refuse meshes whose estimated size exceeds `bytes`.
    pub fn with_memory_limit(mut self, bytes: u64) -> Self {
        self.memory_limit = bytes;
        self
    }

    /// The memory limit in force, bytes.
    pub fn memory_limit(&self) -> u64 {
        self.memory_limit
    }

    /// The scene's total polygon area, square scene units (what the default sizes derive from).
    pub fn total_area(&self) -> f64 {
        self.topology.total_area
    }

    /// The sizes the settings ask for. Explicit sizes win; otherwise `elements: Some(N)` sets
    /// the element size so that the count is the nearest reachable to N (an error if not within
    /// 25%) and the patch size to [`MeshSizes::ELEMENTS_PER_PATCH_EDGE`] elements but no smaller
    /// than the default patch (finer elements do not multiply the shooters); otherwise the
    /// element size is `1.12·sqrt(A / 10,000)` for total area A (the Cornell box gets about
    /// 10,000 elements) and the patch size 4 element sizes. A given patch size with no element
    /// size keeps the default element size, capped at the patch size; a given element size
    /// with no patch size keeps the default patch size, raised to the element size.
    pub fn resolve_sizes(&self) -> Result<MeshSizes> {
        self.topology.resolve(&self.settings)
    }

    /// Exact counts and bytes of the mesh `sizes` would give, computed without meshing.
    pub fn estimate(&self, sizes: &MeshSizes) -> MeshEstimate {
        self.topology.estimate(sizes)
    }

    /// Meshes the scene. Refuses with [`Error::TooLarge`] before allocating when the mesh
    /// would exceed the memory limit or 32-bit ids.
    pub fn build(&self, sizes: &MeshSizes) -> Result<Mesh> {
        sizes.validate()?;
        let estimate = self.estimate(sizes);
        if estimate.bytes > u128::from(self.memory_limit)
            || estimate.n_elements > MAX_IDS
            || estimate.n_vertices > MAX_IDS
        {
            return Err(Error::TooLarge {
                n_elements: estimate.n_elements,
                n_vertices: estimate.n_vertices,
                bytes: estimate.bytes,
                limit: self.memory_limit,
            });
        }
        Ok(build(self.scene, &self.topology, sizes, &estimate))
    }
}

impl Mesh {
    /// Meshes `scene` with its own [`MeshSettings`]: [`Mesher::new`], [`Mesher::resolve_sizes`],
    /// [`Mesher::build`].
    pub fn from_scene(scene: &Scene) -> Result<Mesh> {
        Self::from_scene_with(scene, &scene.mesh)
    }

    /// Meshes `scene` with `settings` instead of the scene's own (the CLI's overrides).
    pub fn from_scene_with(scene: &Scene, settings: &MeshSettings) -> Result<Mesh> {
        let mesher = Mesher::new(scene, settings)?;
        let sizes = mesher.resolve_sizes()?;
        mesher.build(&sizes)
    }
}

/// Area centroid and area (f64) of a convex element or patch from its corners.
///
/// The area is the vector area's length (half Newell's): equal to the fan's for a planar convex
/// polygon, and exact for the lattice, whose element areas then telescope to the polygon's area.
pub(crate) fn polygon_geometry(corners: &[Vec3]) -> (Vec3, f64) {
    let points = corners.iter().map(|c| c.as_dvec3());
    (
        area_centroid(points.clone()).as_vec3(),
        0.5 * newell(points).length(),
    )
}

/// Where a piece's lattice vertices live: its corners, the runs of its edges, its interior.
struct Lattice {
    corners: [u32; 4],
    /// Per edge: first vertex of the run, whether it runs along the piece's edge direction.
    runs: [(u32, bool); 4],
    /// Divisions along u (edges 0, 2) and v (edges 1, 3); triangles use `nu` on all edges.
    nu: u32,
    nv: u32,
    interior: u32,
    triangle: bool,
}

impl Lattice {
    #[inline]
    fn edge(&self, k: usize, n: u32, t: u32) -> u32 {
        let (start, forward) = self.runs[k];
        if forward {
            start + t - 1
        } else {
            start + (n - t) - 1
        }
    }

    /// Vertex at lattice point `(i, j)`: `i` along corner 0→1, `j` along 0→3 (quad) or 0→2
    /// (triangle, `i + j ≤ n`).
    #[inline]
    fn vertex(&self, i: u32, j: u32) -> VertexId {
        let (nu, nv) = (self.nu, self.nv);
        let c = &self.corners;
        VertexId(if self.triangle {
            let n = nu;
            if j == 0 {
                match i {
                    0 => c[0],
                    _ if i == n => c[1],
                    _ => self.edge(0, n, i),
                }
            } else if i == 0 {
                if j == n { c[2] } else { self.edge(2, n, n - j) }
            } else if i + j == n {
                self.edge(1, n, j)
            } else {
                let row = (j - 1) * (n - 1) - (j - 1) * j / 2;
                self.interior + row + (i - 1)
            }
        } else if j == 0 {
            match i {
                0 => c[0],
                _ if i == nu => c[1],
                _ => self.edge(0, nu, i),
            }
        } else if j == nv {
            match i {
                0 => c[3],
                _ if i == nu => c[2],
                _ => self.edge(2, nu, nu - i),
            }
        } else if i == 0 {
            self.edge(3, nv, nv - j)
        } else if i == nu {
            self.edge(1, nv, j)
        } else {
            self.interior + (j - 1) * (nu - 1) + (i - 1)
        })
    }
}

fn normalize_or(n: Vec3, fallback: Vec3) -> Vec3 {
    let n = n.normalize_or_zero();
    if n == Vec3::ZERO { fallback } else { n }
}

/// Builds the mesh; the estimate has already checked counts fit 32 bits and memory.
fn build(scene: &Scene, topo: &Topology, sizes: &MeshSizes, estimate: &MeshEstimate) -> Mesh {
    let div = topo.class_divisions(sizes);
    let n_elements = estimate.n_elements as usize;
    let n_patches = estimate.n_patches as usize;
    let n_vertices = estimate.n_vertices as usize;
    let edge_n = |e: u32| div[topo.edges[e as usize].class as usize].elements() as u32;

    // Vertices: corners, edge runs, then piece interiors (exact capacity: nothing reallocates).
    let mut positions: Vec<Vec3> = Vec::with_capacity(n_vertices);
    let mut normals: Vec<Vec3> = Vec::with_capacity(n_vertices);
    positions.extend_from_slice(&topo.corner_positions);
    normals.extend_from_slice(&topo.corner_normals);
    let mut run_start = Vec::with_capacity(topo.edges.len());
    for (e, edge) in topo.edges.iter().enumerate() {
        run_start.push(positions.len() as u32);
        let n = edge_n(e as u32);
        let (pa, pb) = (
            topo.corner_positions[edge.a as usize].as_dvec3(),
            topo.corner_positions[edge.b as usize].as_dvec3(),
        );
        let (na, nb) = (
            topo.corner_normals[edge.a as usize],
            topo.corner_normals[edge.b as usize],
        );
        for t in 1..n {
            let s = f64::from(t) / f64::from(n);
            positions.push(pa.lerp(pb, s).as_vec3());
            normals.push(normalize_or(na.lerp(nb, s as f32), na));
        }
    }

    let mut mesh = Mesh {
        sizes: *sizes,
        positions,
        vertex_normals: normals,
        element_vertices: Vec::with_capacity(n_elements),
        element_centres: Vec::with_capacity(n_elements),
        element_normals: Vec::with_capacity(n_elements),
        element_areas: Vec::with_capacity(n_elements),
        element_reflectance: Vec::with_capacity(n_elements),
        element_emission: Vec::with_capacity(n_elements),
        element_two_sided: Vec::with_capacity(n_elements),
        element_patch: Vec::with_capacity(n_elements),
        element_polygon: Vec::with_capacity(n_elements),
        element_object: Vec::with_capacity(n_elements),
        element_parent: vec![ElementId::NONE; n_elements],
        element_first_child: vec![ElementId::NONE; n_elements],
        element_level: vec![0; n_elements],
        patch_centres: Vec::with_capacity(n_patches),
        patch_normals: Vec::with_capacity(n_patches),
        patch_areas: Vec::with_capacity(n_patches),
        patch_corners: Vec::with_capacity(n_patches),
        patch_n_corners: Vec::with_capacity(n_patches),
        patch_reflectance: Vec::with_capacity(n_patches),
        patch_emission: Vec::with_capacity(n_patches),
        patch_material: Vec::with_capacity(n_patches),
        patch_polygon: Vec::with_capacity(n_patches),
        patch_object: Vec::with_capacity(n_patches),
        patch_leaf_offsets: Vec::with_capacity(n_patches + 1),
        leaves: (0..n_elements as u32).map(ElementId).collect(),
        polygon_inputs: topo.polygons.iter().map(|p| p.inputs).collect(),
        polygon_object: topo.polygons.iter().map(|p| p.object).collect(),
        polygon_material: topo.polygons.iter().map(|p| p.material).collect(),
        polygon_area: topo.polygons.iter().map(|p| p.area).collect(),
        polygon_first_corner: topo
            .polygons
            .iter()
            .map(|p| p.first_slot)
            .chain(std::iter::once(topo.slot_positions.len() as u32))
            .collect(),
        polygon_corners: topo.slot_positions.clone(),
        polygon_edge_welded: topo.slot_welded.clone(),
        midpoints: Default::default(),
        split_endpoint: Vec::new(),
        texturing: Texturing::new(
            scene,
            texture::textured_inputs(scene).as_deref(),
            &topo.polygons,
        ),
    };
    mesh.patch_leaf_offsets.push(0);

    for piece in &topo.pieces {
        let counts = piece_counts(piece, topo, &div);
        let lattice = piece_lattice(piece, topo, &div, &run_start, &edge_n, &mut mesh);
        debug_assert_eq!(
            mesh.positions.len() as u128,
            u128::from(lattice.interior) + counts.interior_vertices
        );
        let (first_element, first_patch) = (mesh.element_areas.len(), mesh.patch_areas.len());
        emit_elements(scene, topo, piece, &lattice, &div, &mut mesh);
        let corners: Vec<Vec3> = piece.corners[..usize::from(piece.n_corners)]
            .iter()
            .map(|&c| topo.corner_positions[c as usize])
            .collect();
        conserve_area(
            &mut mesh,
            first_element,
            first_patch,
            polygon_geometry(&corners).1,
        );
        if mesh.texturing.is_textured(piece.polygon) {
            texture_elements(&mut mesh, first_element, first_patch);
        }
    }
    debug_assert_eq!(mesh.element_areas.len(), n_elements);
    debug_assert_eq!(mesh.positions.len(), n_vertices);
    mesh
}

/// Scales the areas of the elements from `first_element` on so that they add up to `area`,
/// and sets the patches from `first_patch` on to the sum of their elements.
///
/// Element areas come from f32 vertex positions, and a rounded vertex on a polygon's edge lies
/// off it by up to half an ulp of its coordinates, which on a small polygon far from the origin
/// is a relative area error above 1e-6. The lattice tiles the piece exactly, so its ideal
/// element areas add up to the piece's area (computed in f64 from its own corners): the
/// scaling, a few parts in 10⁶ at most, restores that, and the solver's energy bookkeeping sees
/// exactly the scene's areas.
pub(crate) fn conserve_area(mesh: &mut Mesh, first_element: usize, first_patch: usize, area: f64) {
    let areas = &mut mesh.element_areas[first_element..];
    let sum: f64 = areas.iter().map(|&a| f64::from(a)).sum();
    if sum > 0.0 && area > 0.0 {
        let factor = area / sum;
        for a in areas.iter_mut() {
            *a = (f64::from(*a) * factor) as f32;
        }
    }
    for p in first_patch..mesh.patch_areas.len() {
        let (a, b) = (
            mesh.patch_leaf_offsets[p] as usize,
            mesh.patch_leaf_offsets[p + 1] as usize,
        );
        mesh.patch_areas[p] = mesh.element_areas[a..b]
            .iter()
            .map(|&x| f64::from(x))
            .sum::<f64>() as f32;
    }
}

/// Sets the textured reflectance and emission of the elements from `first_element` on, and of
/// the patches from `first_patch` on to their elements' area-weighted means.
fn texture_elements(mesh: &mut Mesh, first_element: usize, first_patch: usize) {
    for e in first_element..mesh.element_areas.len() {
        let v = mesh.element_vertices(ElementId(e as u32));
        let corners: Vec<Vec3> = v.iter().map(|x| mesh.positions[x.index()]).collect();
        if let Some((rho, le)) = mesh
            .texturing
            .element_values(mesh.element_polygon[e], &corners)
        {
            mesh.element_reflectance[e] = rho;
            mesh.element_emission[e] = le;
        }
    }
    for p in first_patch..mesh.patch_areas.len() {
        let range = mesh.patch_leaf_offsets[p] as usize..mesh.patch_leaf_offsets[p + 1] as usize;
        let (mut rho, mut le, mut area) = (DVec3::ZERO, DVec3::ZERO, 0.0);
        for e in range {
            let a = f64::from(mesh.element_areas[e]);
            rho += mesh.element_reflectance[e].as_dvec3() * a;
            le += mesh.element_emission[e].as_dvec3() * a;
            area += a;
        }
        if area > 0.0 {
            mesh.patch_reflectance[p] = (rho / area).as_vec3();
            mesh.patch_emission[p] = (le / area).as_vec3();
        }
    }
}

/// Creates the piece's interior vertices and returns where its lattice vertices are.
fn piece_lattice(
    piece: &Piece,
    topo: &Topology,
    div: &[Divisions],
    run_start: &[u32],
    edge_n: &impl Fn(u32) -> u32,
    mesh: &mut Mesh,
) -> Lattice {
    let triangle = piece.n_corners == 3;
    let n_corners = usize::from(piece.n_corners);
    let mut runs = [(NONE, true); 4];
    for (k, run) in runs.iter_mut().enumerate().take(n_corners) {
        let e = piece.edges[k];
        *run = (
            run_start[e as usize],
            topo.edges[e as usize].a == piece.corners[k],
        );
    }
    let d = |k: usize| div[topo.edges[piece.edges[k] as usize].class as usize].elements() as u32;
    let (nu, nv) = if triangle { (d(0), d(0)) } else { (d(0), d(1)) };
    debug_assert!(
        (0..n_corners)
            .all(|k| edge_n(piece.edges[k]) == if k % 2 == 0 || triangle { nu } else { nv })
    );
    let lattice = Lattice {
        corners: piece.corners,
        runs,
        nu,
        nv,
        interior: mesh.positions.len() as u32,
        triangle,
    };
    let p: Vec<DVec3> = (0..n_corners)
        .map(|k| topo.corner_positions[piece.corners[k] as usize].as_dvec3())
        .collect();
    let n: Vec<Vec3> = (0..n_corners)
        .map(|k| topo.corner_normals[piece.corners[k] as usize])
        .collect();
    let face = topo.polygons[piece.polygon as usize].normal.as_vec3();
    if triangle {
        let n_div = nu;
        for j in 1..n_div.saturating_sub(1) {
            for i in 1..n_div - j {
                let (s, t) = (
                    f64::from(i) / f64::from(n_div),
                    f64::from(j) / f64::from(n_div),
                );
                mesh.positions
                    .push((p[0] + (p[1] - p[0]) * s + (p[2] - p[0]) * t).as_vec3());
                let (s, t) = (s as f32, t as f32);
                mesh.vertex_normals.push(normalize_or(
                    n[0] * (1.0 - s - t) + n[1] * s + n[2] * t,
                    face,
                ));
            }
        }
    } else {
        for j in 1..nv {
            for i in 1..nu {
                let (s, t) = (f64::from(i) / f64::from(nu), f64::from(j) / f64::from(nv));
                // Bilinear: on a planar convex quad every lattice line is straight, so the
                // lattice cells are planar convex quads.
                let bottom = p[0].lerp(p[1], s);
                let top = p[3].lerp(p[2], s);
                mesh.positions.push(bottom.lerp(top, t).as_vec3());
                let (s, t) = (s as f32, t as f32);
                let nb = n[0].lerp(n[1], s);
                let nt = n[3].lerp(n[2], s);
                mesh.vertex_normals.push(normalize_or(nb.lerp(nt, t), face));
            }
        }
    }
    lattice
}

/// Appends the piece's patches and their elements, patch-major so that each patch's elements
/// are one contiguous range.
fn emit_elements(
    scene: &Scene,
    topo: &Topology,
    piece: &Piece,
    lattice: &Lattice,
    div: &[Divisions],
    mesh: &mut Mesh,
) {
    let info = &topo.polygons[piece.polygon as usize];
    let material = scene.material(info.material);
    let normal = info.normal.as_vec3();
    let polygon = piece.polygon;
    let object = info.object;

    let add_patch =
        |mesh: &mut Mesh, corners: &[(u32, u32)], elements: &mut dyn FnMut(&mut Mesh)| {
            let mut pts = [Vec3::ZERO; 4];
            for (k, &(i, j)) in corners.iter().enumerate() {
                pts[k] = mesh.positions[lattice.vertex(i, j).index()];
            }
            let (centre, area) = polygon_geometry(&pts[..corners.len()]);
            mesh.patch_centres.push(centre);
            mesh.patch_normals.push(normal);
            mesh.patch_areas.push(area as f32);
            mesh.patch_corners.push(pts);
            mesh.patch_n_corners.push(corners.len() as u8);
            mesh.patch_reflectance.push(material.reflectance);
            mesh.patch_emission.push(material.emission);
            mesh.patch_material.push(info.material);
            mesh.patch_polygon.push(polygon);
            mesh.patch_object.push(object);
            elements(mesh);
            mesh.patch_leaf_offsets
                .push(mesh.element_areas.len() as u32);
        };
    let add_element = |mesh: &mut Mesh, patch: PatchId, v: [VertexId; 4]| {
        let n = if v[3] == VertexId::NONE { 3 } else { 4 };
        let mut pts = [Vec3::ZERO; 4];
        for k in 0..n {
            pts[k] = mesh.positions[v[k].index()];
        }
        let (centre, area) = polygon_geometry(&pts[..n]);
        mesh.element_vertices.push(v);
        mesh.element_centres.push(centre);
        mesh.element_normals.push(normal);
        mesh.element_areas.push(area as f32);
        mesh.element_reflectance.push(material.reflectance);
        mesh.element_emission.push(material.emission);
        mesh.element_two_sided.push(material.two_sided);
        mesh.element_patch.push(patch);
        mesh.element_polygon.push(polygon);
        mesh.element_object.push(object);
    };
    let d = |k: usize| div[topo.edges[piece.edges[k] as usize].class as usize];
    let vx = |i: u32, j: u32| lattice.vertex(i, j);

    if !lattice.triangle {
        let (u, v) = (d(0), d(1));
        let (eu, ev) = (u.elements_per_patch as u32, v.elements_per_patch as u32);
        for pj in 0..v.patches as u32 {
            for pi in 0..u.patches as u32 {
                let (i0, j0) = (pi * eu, pj * ev);
                let corners = [(i0, j0), (i0 + eu, j0), (i0 + eu, j0 + ev), (i0, j0 + ev)];
                let patch_id = PatchId(mesh.patch_areas.len() as u32);
                add_patch(mesh, &corners, &mut |mesh| {
                    for b in 0..ev {
                        for a in 0..eu {
                            let (i, j) = (i0 + a, j0 + b);
                            let quad = [vx(i, j), vx(i + 1, j), vx(i + 1, j + 1), vx(i, j + 1)];
                            add_element(mesh, patch_id, quad);
                        }
                    }
                });
            }
        }
        return;
    }

    // Triangles: a regular subdivision with P patches per edge, each an "up" or "down"
    // triangle of the coarse lattice holding E² elements of the fine lattice (N = P·E).
    let t = d(0);
    let (np, e) = (t.patches as u32, t.elements_per_patch as u32);
    let up = |i: u32, j: u32| [vx(i, j), vx(i + 1, j), vx(i, j + 1), VertexId::NONE];
    let down = |i: u32, j: u32| [vx(i + 1, j), vx(i + 1, j + 1), vx(i, j + 1), VertexId::NONE];
    for pj in 0..np {
        for pi in 0..np - pj {
            let (x0, y0) = (pi * e, pj * e);
            let patch_id = PatchId(mesh.patch_areas.len() as u32);
            add_patch(mesh, &[(x0, y0), (x0 + e, y0), (x0, y0 + e)], &mut |mesh| {
                for b in 0..e {
                    for a in 0..e - b {
                        add_element(mesh, patch_id, up(x0 + a, y0 + b));
                        if a + b + 2 <= e {
                            add_element(mesh, patch_id, down(x0 + a, y0 + b));
                        }
                    }
                }
            });
            if pi + pj + 2 <= np {
                // The down patch between up patches (pi, pj), (pi + 1, pj) and (pi, pj + 1),
                // with corners ((pi+1)E, pjE), ((pi+1)E, (pj+1)E), (piE, (pj+1)E). In its local
                // lattice, measured back from ((pi+1)E, (pj+1)E), fine up triangles are local
                // down ones and the other way round.
                let (x1, y1) = (x0 + e, y0 + e);
                let patch_id = PatchId(mesh.patch_areas.len() as u32);
                add_patch(mesh, &[(x1, y0), (x1, y1), (x0, y1)], &mut |mesh| {
                    for b in 0..e {
                        for a in 0..e - b {
                            add_element(mesh, patch_id, down(x1 - a - 1, y1 - b - 1));
                            if a + b + 2 <= e {
                                add_element(mesh, patch_id, up(x1 - a - 1, y1 - b - 1));
                            }
                        }
                    }
                });
            }
        }
    }
}
