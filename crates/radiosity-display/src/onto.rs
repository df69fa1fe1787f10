//! The solution put onto a triangle mesh of the user's own (`bake --onto input`): each of its
//! vertices gets the mean of the solution over the vertex's neighbourhood, weighted by the
//! vertex's hat function (1 at the vertex, falling linearly to 0 at the far edges of the
//! triangles around it), which is the L² projection with a lumped mass matrix. Point samples
//! would alias where the user's triangles are larger than the solution's shadows; this
//! average keeps the mean of the displayed (Gouraud) solution over every object instead.
//!
//! The solution is the display mesh's Gouraud field (linear on each display triangle, as
//! `--onto elements` shows it). Each user triangle is clipped against the display triangles of
//! its object that lie in its plane (found through a uniform grid), and the products of linear
//! functions are integrated exactly by the edge-midpoint rule, as is the squared difference
//! between the vertex representation and the solution (from the same samples, in one pass),
//! whose relative RMS tells a user when
//! their mesh is too coarse to hold the shadows.

use glam::{DVec3, Vec3};
use rayon::prelude::*;

use crate::onto_grid::{Grid, bounds};
use crate::solution::Solution;
use crate::vertex::leaf_index;

/// The cosine between a user triangle's normal and a display triangle's above which the two
/// may lie in one plane (2.6°: exporters' planar quads split in two stay within it).
const COPLANAR_COS: f64 = 0.999;

/// How far from a user triangle's plane a display triangle may lie, relative to the smaller
/// of the two triangles' diameters.
const PLANE_TOLERANCE: f64 = 1e-3;

/// What a vertex carries.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Quantity {
    /// Outgoing radiance L = B/π.
    Radiance,
    /// Outgoing radiance over reflectance per channel (irradiance/π plus emission over
    /// reflectance; 0 where a channel reflects nothing): what a material's base colour
    /// multiplies to give the radiance, for textured materials.
    Light,
}

/// One object's solution, ready to be put onto meshes of the user's.
#[derive(Debug)]
pub struct Onto {
    sources: Vec<Source>,
    grid: Grid,
    /// The number of light-group layers (0 without).
    layers: usize,
    /// Per source and layer (`source × layers + g`), the layer's radiance at its corners.
    layer_radiance: Vec<[DVec3; 3]>,
    /// Per source and layer, the layer's light (constant over the source).
    layer_light: Vec<DVec3>,
}

/// A display triangle of the object, with its values at its corners.
#[derive(Clone, Copy, Debug)]
struct Source {
    corners: [DVec3; 3],
    /// The leaf element and the mesh vertices at its corners, for the layers.
    element: u32,
    vertices: [u32; 3],
    /// Unit normal, and the twice-area normal for barycentric coordinates.
    normal: DVec3,
    doubled: DVec3,
    diameter: f64,
    radiance: [DVec3; 3],
    light: [DVec3; 3],
}

/// The solution on one user triangle mesh.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Transfer {
    /// Per vertex: the quantity asked for, linear.
    pub values: Vec<Vec3>,
    /// Per vertex: outgoing radiance L = B/π (the same as `values` for
    /// [`Quantity::Radiance`]).
    pub radiance: Vec<Vec3>,
    /// ∫ (V − L)² over the mesh, summed over channels: the vertex representation V against the
    /// solution L.
    pub squared_error: f64,
    /// ∫ L² over the mesh, summed over channels.
    pub squared_solution: f64,
    /// Area of the mesh's triangles.
    pub area: f64,
    /// Area of the mesh the solution covers (less than `area` where the user's triangles are
    /// not in the scene: degenerate ones, or ones another file replaced).
    pub covered_area: f64,
    /// Vertices no covered triangle reaches (they get zero).
    pub unreached_vertices: usize,
    /// Per light-group layer, each vertex's outgoing radiance from that group (the same
    /// transfer as `radiance`; they sum to it). Empty without layers.
    pub layer_radiance: Vec<Vec<Vec3>>,
    /// Per layer, each vertex's light (for [`Quantity::Light`]; empty otherwise): the layers
    /// of `values`.
    pub layer_light: Vec<Vec<Vec3>>,
}

impl Transfer {
    /// The relative RMS of the vertex representation against the solution over the surface:
    /// √(∫(V − L)² / ∫L²), 0 for a surface without light.
    pub fn relative_rms(&self) -> f64 {
        relative_rms(self.squared_error, self.squared_solution)
    }
}

/// √(error / solution), 0 when the solution is 0.
pub fn relative_rms(squared_error: f64, squared_solution: f64) -> f64 {
    if squared_solution > 0.0 {
        (squared_error / squared_solution).sqrt()
    } else {
        0.0
    }
}

impl Solution<'_> {
    /// Scene object `object`'s solution (its display triangles, indexed for lookup), for
    /// [`Onto::transfer`].
    pub fn onto(&self, object: usize) -> Onto {
        let values = self.values();
        let mut onto = self.onto_field(object, values.vertex_radiosity(), std::f64::consts::PI);
        let layers = values.group_names().len();
        if layers == 0 {
            return onto;
        }
        let mesh = self.mesh();
        let leaf = leaf_index(mesh);
        onto.layers = layers;
        onto.layer_radiance.reserve(onto.sources.len() * layers);
        onto.layer_light.reserve(onto.sources.len() * layers);
        for source in &onto.sources {
            let e = source.element as usize;
            let rho = mesh.element_reflectance()[e].as_dvec3();
            for g in 0..layers {
                let vertex = values.group_vertex_radiosity(g);
                onto.layer_radiance.push(
                    source
                        .vertices
                        .map(|v| vertex[v as usize] / std::f64::consts::PI),
                );
                let leaf_radiance =
                    values.group_leaf_radiosity(g)[leaf[e] as usize] / std::f64::consts::PI;
                onto.layer_light.push(light_of(leaf_radiance, rho));
            }
        }
        onto
    }

    /// [`Solution::onto`] with `field / divisor` (per mesh vertex) as the linear field in
    /// place of the radiance (B / π): the irradiance (divisor 1), for lightmaps that hold it.
    pub(crate) fn onto_field(&self, object: usize, field: &[DVec3], divisor: f64) -> Onto {
        let mesh = self.mesh();
        let values = self.values();
        let leaf = leaf_index(mesh);
        let display = values.display_mesh();
        let leaf_radiosity = values.leaf_radiosity();
        let sources: Vec<Source> = display
            .triangles
            .iter()
            .zip(&display.triangle_element)
            .filter(|(_, e)| mesh.element_object()[e.index()] as usize == object)
            .filter_map(|(t, e)| {
                let corners = t.map(|v| mesh.positions()[v.index()].as_dvec3());
                let doubled = (corners[1] - corners[0]).cross(corners[2] - corners[0]);
                let length = doubled.length();
                if length <= 0.0 || !length.is_finite() {
                    return None;
                }
                let rho = mesh.element_reflectance()[e.index()].as_dvec3();
                let radiance = t.map(|v| field[v.index()] / divisor);
                // Light from the leaf's own radiance: vertex values average neighbours of
                // other reflectances (a texture's dark and bright texels), which a division by
                // this leaf's reflectance would turn into a bias.
                let leaf_radiance = leaf_radiosity[leaf[e.index()] as usize] / std::f64::consts::PI;
                let light = [light_of(leaf_radiance, rho); 3];
                let diameter = (corners[1] - corners[0])
                    .length()
                    .max((corners[2] - corners[1]).length())
                    .max((corners[0] - corners[2]).length());
                Some(Source {
                    corners,
                    element: e.0,
                    vertices: t.map(|v| v.0),
                    normal: doubled / length,
                    doubled,
                    diameter,
                    radiance,
                    light,
                })
            })
            .collect();
        let grid = Grid::new(&sources, |s| s.corners);
        Onto {
            sources,
            grid,
            layers: 0,
            layer_radiance: Vec::new(),
            layer_light: Vec::new(),
        }
    }
}

/// Radiance over reflectance per channel, 0 in a channel that reflects nothing.
fn light_of(radiance: DVec3, rho: DVec3) -> DVec3 {
    DVec3::select(
        rho.cmpgt(DVec3::ZERO),
        radiance / rho.max(DVec3::splat(f64::MIN_POSITIVE)),
        DVec3::ZERO,
    )
}

/// One quadrature point of a user triangle: its barycentric coordinates there, the solution's
/// values, and its weight (area).
#[derive(Clone, Copy, Debug)]
struct Sample {
    lambda: [f64; 3],
    radiance: DVec3,
    light: DVec3,
    weight: f64,
    /// The display triangle it lies on and its barycentric coordinates there, for the layers.
    source: u32,
    at: [f64; 3],
}

/// What one user triangle gives its three vertices.
#[derive(Clone, Debug, Default)]
struct Shares {
    value: [DVec3; 3],
    radiance: [DVec3; 3],
    weight: [f64; 3],
    /// ∫ λᵢ λⱼ over the covered part: with `radiance` and `solution`, the representation's
    /// error once the vertex values are known, without clipping again.
    mass: [[f64; 3]; 3],
    /// ∫ L² (summed over channels) over the covered part.
    solution: f64,
    area: f64,
    covered: f64,
    /// Per layer, as `radiance` and `value` (the latter for [`Quantity::Light`] only).
    layer_radiance: Vec<[DVec3; 3]>,
    layer_light: Vec<[DVec3; 3]>,
}

impl Onto {
    /// The solution on the mesh of `positions` (world space) and `triangles`, each vertex the
    /// hat-weighted mean of `quantity` over its triangles; with the representation's error.
    pub fn transfer(
        &self,
        positions: &[Vec3],
        triangles: &[[u32; 3]],
        quantity: Quantity,
    ) -> Transfer {
        let corners = |t: &[u32; 3]| t.map(|i| positions[i as usize].as_dvec3());
        let shares: Vec<Shares> = triangles
            .par_iter()
            .map_init(Vec::new, |samples, t| {
                let corners = corners(t);
                let area = self.samples(corners, samples);
                let mut shares = Shares {
                    area,
                    ..Shares::default()
                };
                let light_layers = if quantity == Quantity::Light {
                    self.layers
                } else {
                    0
                };
                shares.layer_radiance = vec![[DVec3::ZERO; 3]; self.layers];
                shares.layer_light = vec![[DVec3::ZERO; 3]; light_layers];
                for s in samples.iter() {
                    shares.covered += s.weight;
                    let value = match quantity {
                        Quantity::Radiance => s.radiance,
                        Quantity::Light => s.light,
                    };
                    shares.solution += s.weight * s.radiance.length_squared();
                    for k in 0..3 {
                        let w = s.weight * s.lambda[k];
                        shares.value[k] += value * w;
                        shares.radiance[k] += s.radiance * w;
                        shares.weight[k] += w;
                        for j in 0..3 {
                            shares.mass[k][j] += w * s.lambda[j];
                        }
                    }
                    let base = s.source as usize * self.layers;
                    for g in 0..self.layers {
                        let radiance = at(&self.layer_radiance[base + g], s.at);
                        for k in 0..3 {
                            shares.layer_radiance[g][k] += radiance * (s.weight * s.lambda[k]);
                        }
                    }
                    for g in 0..light_layers {
                        let light = self.layer_light[base + g];
                        for k in 0..3 {
                            shares.layer_light[g][k] += light * (s.weight * s.lambda[k]);
                        }
                    }
                }
                shares
            })
            .collect();
        let n = positions.len();
        let mut value = vec![DVec3::ZERO; n];
        let mut radiance = vec![DVec3::ZERO; n];
        let mut weight = vec![0.0f64; n];
        let (mut area, mut covered) = (0.0, 0.0);
        for (t, s) in triangles.iter().zip(&shares) {
            area += s.area;
            covered += s.covered;
            for (k, &i) in t.iter().enumerate() {
                let i = i as usize;
                value[i] += s.value[k];
                radiance[i] += s.radiance[k];
                weight[i] += s.weight[k];
            }
        }
        let mean = |sum: &[DVec3]| -> Vec<DVec3> {
            sum.iter()
                .zip(&weight)
                .map(|(&v, &w)| if w > 0.0 { v / w } else { DVec3::ZERO })
                .collect()
        };
        let radiance = mean(&radiance);
        let layer_mean = |layers: usize, of: fn(&Shares) -> &[[DVec3; 3]]| -> Vec<Vec<Vec3>> {
            (0..layers)
                .map(|g| {
                    let mut sum = vec![DVec3::ZERO; n];
                    for (t, s) in triangles.iter().zip(&shares) {
                        for (k, &i) in t.iter().enumerate() {
                            sum[i as usize] += of(s)[g][k];
                        }
                    }
                    mean(&sum).iter().map(|v| v.as_vec3()).collect()
                })
                .collect()
        };
        let layer_radiance = layer_mean(self.layers, |s| &s.layer_radiance);
        let layer_light = match quantity {
            Quantity::Light => layer_mean(self.layers, |s| &s.layer_light),
            Quantity::Radiance => Vec::new(),
        };
        // ∫ (V − L)² = ∫ V² − 2 ∫ V L + ∫ L², with V = Σ vᵢ λᵢ on each triangle: exact, as the
        // samples integrate these quadratics exactly (rounding may leave a tiny negative sum).
        let (mut squared_error, mut squared_solution) = (0.0, 0.0);
        for (t, s) in triangles.iter().zip(&shares) {
            let v = t.map(|i| radiance[i as usize]);
            for k in 0..3 {
                squared_error -= 2.0 * v[k].dot(s.radiance[k]);
                for j in 0..3 {
                    squared_error += s.mass[k][j] * v[k].dot(v[j]);
                }
            }
            squared_error += s.solution;
            squared_solution += s.solution;
        }
        let squared_error = f64::max(squared_error, 0.0);
        let values = match quantity {
            Quantity::Radiance => radiance.clone(),
            Quantity::Light => mean(&value),
        };
        Transfer {
            values: values.iter().map(|v| v.as_vec3()).collect(),
            radiance: radiance.iter().map(|v| v.as_vec3()).collect(),
            squared_error,
            squared_solution,
            area,
            covered_area: covered,
            unreached_vertices: {
                let mut used = vec![false; n];
                triangles
                    .iter()
                    .flatten()
                    .for_each(|&i| used[i as usize] = true);
                (0..n).filter(|&i| used[i] && weight[i] <= 0.0).count()
            },
            layer_radiance,
            layer_light,
        }
    }

    /// The quadrature points of user triangle `t` (into `out`, cleared first): three edge
    /// midpoints per fan triangle of each of its [`Onto::pieces`], exact for products of two
    /// linear functions. Returns the triangle's area.
    fn samples(&self, t: [DVec3; 3], out: &mut Vec<Sample>) -> f64 {
        out.clear();
        let mut pieces = Pieces::default();
        let area = self.pieces(t, &mut pieces);
        if area <= 0.0 {
            return area;
        }
        let doubled = (t[1] - t[0]).cross(t[2] - t[0]);
        let length_squared = doubled.length_squared();
        let lambda = |x: DVec3| {
            let a = (t[2] - t[1]).cross(x - t[1]).dot(doubled) / length_squared;
            let b = (t[0] - t[2]).cross(x - t[2]).dot(doubled) / length_squared;
            [a, b, 1.0 - a - b]
        };
        for (piece, source) in pieces.iter() {
            for k in 1..piece.len() - 1 {
                let (p0, p1, p2) = (piece[0], piece[k], piece[k + 1]);
                let area = 0.5 * (p1 - p0).cross(p2 - p0).length();
                if area <= 0.0 {
                    continue;
                }
                for m in [(p0 + p1) * 0.5, (p1 + p2) * 0.5, (p2 + p0) * 0.5] {
                    let at = self.barycentric(source, m);
                    let (radiance, light) = self.value_from(source, at);
                    out.push(Sample {
                        lambda: lambda(m),
                        radiance,
                        light,
                        weight: area / 3.0,
                        source,
                        at,
                    });
                }
            }
        }
        area
    }

    /// The solution's outgoing radiance at `x` on this object's surface facing `normal` (the
    /// display mesh's linear field there), or `None` where no display triangle of the object
    /// in that plane holds `x`.
    pub fn radiance_at(&self, x: Vec3, normal: Vec3) -> Option<Vec3> {
        let (x, normal) = (x.as_dvec3(), normal.as_dvec3().normalize_or_zero());
        let reach = DVec3::splat(1e-9 + 1e-6 * x.abs().max_element());
        self.grid
            .candidates(x - reach, x + reach)
            .into_iter()
            .find(|&s| {
                let source = &self.sources[s as usize];
                let c = &source.corners;
                source.normal.dot(normal).abs() >= COPLANAR_COS
                    && (x - c[0]).dot(source.normal).abs() <= PLANE_TOLERANCE * source.diameter
                    && (0..3).all(|k| {
                        (c[(k + 1) % 3] - c[k]).cross(x - c[k]).dot(source.doubled)
                            >= -1e-9 * source.doubled.length_squared()
                    })
            })
            .map(|s| self.value_at(s, x).0.as_vec3())
    }

    /// The solution's radiance and light at `x` on display triangle `source` (linear over it).
    pub(crate) fn value_at(&self, source: u32, x: DVec3) -> (DVec3, DVec3) {
        self.value_from(source, self.barycentric(source, x))
    }

    /// The barycentric coordinates of `x` in display triangle `source`.
    fn barycentric(&self, source: u32, x: DVec3) -> [f64; 3] {
        let source = &self.sources[source as usize];
        let c = &source.corners;
        let d = source.doubled;
        let l2 = d.length_squared();
        let u = (c[2] - c[1]).cross(x - c[1]).dot(d) / l2;
        let v = (c[0] - c[2]).cross(x - c[2]).dot(d) / l2;
        [u, v, 1.0 - u - v]
    }

    /// The radiance and light at barycentric coordinates `at` of display triangle `source`.
    fn value_from(&self, source: u32, at: [f64; 3]) -> (DVec3, DVec3) {
        let source = &self.sources[source as usize];
        (self::at(&source.radiance, at), self::at(&source.light, at))
    }

    /// The pieces of user triangle `t` (into `out`, cleared first): the solution's display
    /// triangles in its plane clipped to it. Of the display triangles facing the user
    /// triangle's way and those facing the other (a surface `auto` orientation turned), the
    /// side covering more of it. Returns the triangle's area.
    pub(crate) fn pieces(&self, t: [DVec3; 3], out: &mut Pieces) -> f64 {
        out.corners.clear();
        out.spans.clear();
        let doubled = (t[1] - t[0]).cross(t[2] - t[0]);
        let length_squared = doubled.length_squared();
        if length_squared <= 0.0 || !length_squared.is_finite() {
            return 0.0;
        }
        let normal = doubled / length_squared.sqrt();
        let diameter = (t[1] - t[0])
            .length()
            .max((t[2] - t[1]).length())
            .max((t[0] - t[2]).length());
        let edges = [0, 1, 2].map(|k| (t[k], doubled.cross(t[(k + 1) % 3] - t[k])));
        let tolerance = PLANE_TOLERANCE * diameter;
        let mut sides: [Pieces; 2] = [Pieces::default(), Pieces::default()];
        let mut cover = [0.0f64; 2];
        let (lo, hi) = bounds(&t);
        // Room for what noise on near-collinear corners can make of three clips (each at most
        // doubles the count), not only the n + 1 per clip of exact arithmetic.
        let mut a = [DVec3::ZERO; 24];
        let mut b = [DVec3::ZERO; 24];
        for s in self.grid.candidates(lo - tolerance, hi + tolerance) {
            let source = &self.sources[s as usize];
            let cos = source.normal.dot(normal);
            if cos.abs() < COPLANAR_COS {
                continue;
            }
            let reach = PLANE_TOLERANCE * diameter.min(source.diameter);
            if source
                .corners
                .iter()
                .any(|&c| (c - t[0]).dot(normal).abs() > reach)
            {
                continue;
            }
            a[..3].copy_from_slice(&source.corners);
            let mut n = 3;
            for (k, &(origin, inward)) in edges.iter().enumerate() {
                let (from, to) = if k % 2 == 0 {
                    (&a, &mut b)
                } else {
                    (&b, &mut a)
                };
                n = radiosity_geom::clip_convex(
                    &from[..n],
                    &mut to[..],
                    |x| (x - origin).dot(inward),
                    |d| d >= 0.0,
                );
                if n == 0 {
                    break;
                }
            }
            if n == 0 {
                continue;
            }
            // Three clips alternate a → b → a → b: the piece is in `b`.
            let piece = &b[..n];
            let side = usize::from(cos < 0.0);
            let area: f64 = radiosity_geom::fan_areas(piece).sum();
            if area <= 0.0 {
                continue;
            }
            cover[side] += area;
            sides[side].push(piece, s);
        }
        let side = usize::from(cover[1] > cover[0]);
        std::mem::swap(out, &mut sides[side]);
        0.5 * length_squared.sqrt()
    }
}

/// The linear function of corner values `values` at barycentric coordinates `at`.
fn at(values: &[DVec3; 3], at: [f64; 3]) -> DVec3 {
    values[0] * at[0] + values[1] * at[1] + values[2] * at[2]
}

/// Clipped polygons, each with the display triangle it came from.
#[derive(Clone, Debug, Default)]
pub(crate) struct Pieces {
    corners: Vec<DVec3>,
    spans: Vec<(u32, u32, u32)>,
}

impl Pieces {
    fn push(&mut self, piece: &[DVec3], source: u32) {
        self.spans
            .push((self.corners.len() as u32, piece.len() as u32, source));
        self.corners.extend_from_slice(piece);
    }

    /// Each piece's corners and its display triangle.
    pub(crate) fn iter(&self) -> impl Iterator<Item = (&[DVec3], u32)> {
        self.spans
            .iter()
            .map(|&(start, n, s)| (&self.corners[start as usize..(start + n) as usize], s))
    }
}
