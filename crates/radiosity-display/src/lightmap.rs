//! Lightmaps (`bake --lightmap SIZE`, or `--lightmap-texel L` for one atlas per object): the
//! solution written into texture atlases over the scene's own polygons.
//!
//! Charts follow creases: triangles of one primitive that share an edge and face within 30°
//! of each other grow one chart, projected onto its mean plane (a triangle the projection would
//! fold, or that turns more than 60° from that plane, is a chart of its own). Charts are packed
//! by their outlines (`lightmap_pack`), with [`PADDING`] texels around each, at the largest
//! scale that fits the atlas (found by bisection). Vertices on a chart's boundary are split,
//! one copy per chart. Each texel is the area average of the solution over the part of the surface it
//! covers: the solution's pieces on each triangle (as [`Onto`] clips them) are clipped again
//! to the texel's square, and the linear field integrated exactly over each part. Texels no
//! surface covers are then filled from their neighbours, so that bilinear filtering at a
//! chart's edge reads the chart's own values.

use std::collections::HashMap;

use glam::{DVec2, DVec3, Vec2, Vec3};
use radiosity_geom::UnionFind;
use radiosity_mesh::Mesher;
use radiosity_scene::MaterialId;

use crate::error::{Error, Result};
use crate::image_io::Image;
use crate::lightmap_pack::{MAX_ATLAS, fit, pack};
use crate::onto_mesh::InputMesh;
use crate::solution::Solution;

/// Texels between charts and around the atlas's border, against bilinear bleeding.
pub const PADDING: u32 = 2;

/// Triangles sharing an edge stay in one chart when their normals are within 30°.
const CHART_COS: f64 = 0.866;

/// A triangle stays in its chart when its normal is within 60° of the chart's mean normal and
/// its projection keeps its winding.
const FOLD_COS: f64 = 0.5;

/// How the atlases are sized.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum AtlasLayout {
    /// One atlas of this many texels per side for the whole scene, at the largest density
    /// that fits.
    Shared(u32),
    /// One atlas per object at this many texels per scene unit, each as small as fits.
    PerObject(f64),
}

/// The scene's polygons with a lightmap: the atlases and the meshes that read them.
#[derive(Clone, Debug)]
pub struct Lightmap {
    /// The atlases: one, or one per object with surfaces.
    pub atlases: Vec<Atlas>,
    /// One per object of the input mesh, in order.
    pub objects: Vec<LightmappedObject>,
}

/// One atlas.
#[derive(Clone, Debug, PartialEq)]
pub struct Atlas {
    /// Outgoing radiance L = B/π per texel, linear, the gutters filled.
    pub image: Image,
    /// How many charts it holds (0 for the author's own coordinates).
    pub n_charts: usize,
    /// Texels per scene unit.
    pub texels_per_unit: f64,
    /// How many texels the surface covers (with positive area), the rest being gutter or
    /// unused: over the image's texel count, the atlas's utilization.
    pub covered_texels: u64,
}

/// One object's primitives with lightmap coordinates.
#[derive(Clone, Debug)]
pub struct LightmappedObject {
    /// The object's name.
    pub name: String,
    /// The atlas its coordinates read (`None` for an object without surfaces).
    pub atlas: Option<usize>,
    /// One per primitive of the input object.
    pub primitives: Vec<LightmappedPrimitive>,
}

/// A primitive whose vertices are split where charts meet.
#[derive(Clone, Debug)]
pub struct LightmappedPrimitive {
    /// The material.
    pub material: MaterialId,
    /// Per vertex, the input primitive's vertex it copies.
    pub original: Vec<u32>,
    /// Positions, world space.
    pub positions: Vec<Vec3>,
    /// Normals, if the input has them.
    pub normals: Option<Vec<Vec3>>,
    /// The input's texture coordinates, if any.
    pub uvs: Option<Vec<Vec2>>,
    /// Coordinates in the atlas, glTF's convention (v down from the top row).
    pub lightmap_uvs: Vec<Vec2>,
    /// Triangles, in the input's order and winding.
    pub triangles: Vec<[u32; 3]>,
}

/// A chart: some triangles of one primitive and their projection.
pub(crate) struct Chart {
    object: usize,
    primitive: usize,
    triangles: Vec<u32>,
    /// The projection's axes (world units).
    pub(crate) u: DVec3,
    pub(crate) v: DVec3,
    /// The projection's bounds on those axes.
    pub(crate) lo: DVec2,
    pub(crate) hi: DVec2,
    /// The triangles' corners projected, three per triangle.
    pub(crate) points: Vec<DVec2>,
    /// Where it lands in the atlas: its lower corner, texels.
    pub(crate) at: DVec2,
}

impl Solution<'_> {
    /// The solution in atlases laid out by `layout` over `input`, this scene's own polygons.
    /// Refused when a shared atlas cannot hold the charts with their padding, or an object's
    /// would exceed 16,384 texels a side.
    pub fn lightmap(&self, input: &InputMesh, layout: AtlasLayout) -> Result<Lightmap> {
        if input.objects.len() != self.scene().objects.len() {
            return Err(Error::Mismatch(format!(
                "the input mesh has {} objects, the scene {}: it is another scene's",
                input.objects.len(),
                self.scene().objects.len()
            )));
        }
        let charts = make_charts(input);
        let mut groups: Vec<Group> = Vec::new();
        match layout {
            AtlasLayout::Shared(size) => {
                let mut group = Group {
                    charts,
                    scale: 1.0,
                    size,
                };
                group.scale = pack(&mut group.charts, size)?;
                groups.push(group);
            }
            AtlasLayout::PerObject(density) => {
                let mut by_object: Vec<Vec<Chart>> = Vec::new();
                for chart in charts {
                    match by_object.last_mut() {
                        Some(last) if last[0].object == chart.object => last.push(chart),
                        _ => by_object.push(vec![chart]),
                    }
                }
                for mut charts in by_object {
                    let name = &input.objects[charts[0].object].name;
                    let size = fit(&mut charts, density, name)?;
                    groups.push(Group {
                        charts,
                        scale: density,
                        size,
                    });
                }
            }
        }
        check_memory(&groups, Mesher::default_memory_limit())?;
        let objects = split_vertices(input, &groups);
        let sizes: Vec<u32> = groups.iter().map(|g| g.size).collect();
        let images = self.fill(&objects, &sizes, |k| self.onto(k))?;
        let atlases = groups
            .iter()
            .zip(images)
            .map(|(g, (image, covered_texels))| Atlas {
                image,
                n_charts: g.charts.len(),
                texels_per_unit: g.scale,
                covered_texels,
            })
            .collect();
        Ok(Lightmap { atlases, objects })
    }
}

/// Bytes per texel while atlases are made: the f64 sums and weights, the f32 values and their
/// next ring, the coverage flags, and the image.
const BYTES_PER_TEXEL: u128 = 24 + 8 + 12 + 12 + 2 + 12;

/// Refuses atlases whose making would need more than `limit` bytes, before allocating them.
fn check_memory(groups: &[Group], limit: u64) -> Result<()> {
    let texels: u128 = groups.iter().map(|g| u128::from(g.size).pow(2)).sum();
    check_texels(texels, limit)
}

impl AtlasLayout {
    /// Refuses, before anything is solved or allocated, a shared atlas of fewer than 8 or
    /// more than 16,384 texels a side or whose making would need more memory than the machine
    /// has to spare ([`Mesher::default_memory_limit`]), and a density per object that is not
    /// a positive finite number. Atlases per object are checked for memory when their sizes
    /// are known.
    pub fn validate(&self) -> Result<()> {
        match *self {
            AtlasLayout::Shared(size) if !(8..=MAX_ATLAS).contains(&size) => Err(Error::Mismatch(
                format!("a lightmap of {size} texels a side: give 8 to {MAX_ATLAS}"),
            )),
            AtlasLayout::Shared(size) => {
                check_texels(u128::from(size).pow(2), Mesher::default_memory_limit())
            }
            AtlasLayout::PerObject(density) if !(density.is_finite() && density > 0.0) => {
                Err(Error::Mismatch(format!(
                    "a lightmap density of {density} texels per unit: give a positive number"
                )))
            }
            AtlasLayout::PerObject(_) => Ok(()),
        }
    }
}

/// Refuses `texels` whose making would need more than `limit` bytes.
pub(crate) fn check_texels(texels: u128, limit: u64) -> Result<()> {
    let bytes = texels * BYTES_PER_TEXEL;
    if bytes > u128::from(limit) {
        return Err(Error::LightmapTooLarge {
            texels,
            bytes,
            limit,
        });
    }
    Ok(())
}

/// The charts of one atlas, its density and its size.
struct Group {
    charts: Vec<Chart>,
    scale: f64,
    size: u32,
}

/// The charts of every primitive, in input order.
fn make_charts(input: &InputMesh) -> Vec<Chart> {
    let mut charts = Vec::new();
    for (o, object) in input.objects.iter().enumerate() {
        for (p, primitive) in object.primitives.iter().enumerate() {
            let normals: Vec<(DVec3, f64)> = primitive
                .triangles
                .iter()
                .map(|t| {
                    let [a, b, c] = t.map(|i| primitive.positions[i as usize].as_dvec3());
                    let n = (b - a).cross(c - a);
                    (n.normalize_or_zero(), 0.5 * n.length())
                })
                .collect();
            let mut sets = UnionFind::new(primitive.triangles.len());
            let mut edges: HashMap<(u32, u32), u32> = HashMap::new();
            for (k, t) in primitive.triangles.iter().enumerate() {
                for e in 0..3 {
                    let (a, b) = (t[e], t[(e + 1) % 3]);
                    match edges.entry((a.min(b), a.max(b))) {
                        std::collections::hash_map::Entry::Occupied(other) => {
                            let j = *other.get() as usize;
                            if normals[j].0.dot(normals[k].0) > CHART_COS {
                                sets.union(j as u32, k as u32);
                            }
                        }
                        std::collections::hash_map::Entry::Vacant(slot) => {
                            slot.insert(k as u32);
                        }
                    }
                }
            }
            let mut groups: Vec<Vec<u32>> = Vec::new();
            let mut group_of: HashMap<u32, usize> = HashMap::new();
            for k in 0..primitive.triangles.len() as u32 {
                if normals[k as usize].1 <= 0.0 {
                    continue;
                }
                let root = sets.find(k);
                let g = *group_of.entry(root).or_insert_with(|| {
                    groups.push(Vec::new());
                    groups.len() - 1
                });
                groups[g].push(k);
            }
            for group in groups {
                let mean: DVec3 = group
                    .iter()
                    .map(|&k| normals[k as usize].0 * normals[k as usize].1)
                    .sum::<DVec3>()
                    .normalize_or_zero();
                let (kept, alone): (Vec<u32>, Vec<u32>) = group
                    .into_iter()
                    .partition(|&k| normals[k as usize].0.dot(mean) > FOLD_COS);
                if !kept.is_empty() {
                    charts.push(chart(o, p, primitive, kept, mean));
                }
                for k in alone {
                    charts.push(chart(o, p, primitive, vec![k], normals[k as usize].0));
                }
            }
        }
    }
    charts
}

/// A chart of `triangles` projected on the plane of `normal`.
fn chart(
    object: usize,
    primitive: usize,
    input: &crate::onto_mesh::InputPrimitive,
    triangles: Vec<u32>,
    normal: DVec3,
) -> Chart {
    // Axes along the edge direction (of the 16 longest edges) whose bounding box is the
    // smallest, so that rectangles and most polygons lie square in the atlas.
    let corners: Vec<DVec3> = triangles
        .iter()
        .flat_map(|&t| input.triangles[t as usize])
        .map(|i| input.positions[i as usize].as_dvec3())
        .collect();
    let mut edges: Vec<DVec3> = corners
        .chunks_exact(3)
        .flat_map(|c| [c[1] - c[0], c[2] - c[1], c[0] - c[2]])
        .map(|e| e - normal * e.dot(normal))
        .filter(|e| e.length_squared() > 0.0)
        .collect();
    edges.sort_by(|a, b| b.length_squared().total_cmp(&a.length_squared()));
    let box_area = |u: DVec3, v: DVec3| {
        let (lo, hi) = corners.iter().fold(
            (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY)),
            |(lo, hi), p| {
                let q = DVec2::new(p.dot(u), p.dot(v));
                (lo.min(q), hi.max(q))
            },
        );
        (hi - lo).x * (hi - lo).y
    };
    let (u, v) = edges
        .iter()
        .take(16)
        .map(|e| {
            let u = e.normalize();
            (u, normal.cross(u))
        })
        .min_by(|a, b| box_area(a.0, a.1).total_cmp(&box_area(b.0, b.1)))
        .unwrap_or_else(|| normal.any_orthonormal_pair());
    let (mut lo, mut hi) = (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY));
    let mut points = Vec::with_capacity(3 * triangles.len());
    for &t in &triangles {
        for i in input.triangles[t as usize] {
            let p = input.positions[i as usize].as_dvec3();
            let q = DVec2::new(p.dot(u), p.dot(v));
            lo = lo.min(q);
            hi = hi.max(q);
            points.push(q);
        }
    }
    Chart {
        object,
        primitive,
        triangles,
        u,
        v,
        lo,
        hi,
        points,
        at: DVec2::ZERO,
    }
}

/// The input's primitives with one vertex per (input vertex, chart) and its atlas coordinates.
fn split_vertices(input: &InputMesh, groups: &[Group]) -> Vec<LightmappedObject> {
    let mut objects: Vec<LightmappedObject> = input
        .objects
        .iter()
        .map(|o| LightmappedObject {
            name: o.name.clone(),
            atlas: None,
            primitives: o
                .primitives
                .iter()
                .map(|p| LightmappedPrimitive {
                    material: p.material,
                    original: Vec::new(),
                    positions: Vec::new(),
                    normals: p.normals.as_ref().map(|_| Vec::new()),
                    uvs: p.uvs.as_ref().map(|_| Vec::new()),
                    lightmap_uvs: Vec::new(),
                    triangles: vec![[0; 3]; p.triangles.len()],
                })
                .collect(),
        })
        .collect();
    let mut copies: HashMap<(usize, usize, u32, usize, usize), u32> = HashMap::new();
    let charts = groups.iter().enumerate().flat_map(|(g, group)| {
        group
            .charts
            .iter()
            .enumerate()
            .map(move |(c, chart)| (g, c, chart, group.scale, group.size))
    });
    for (g, c, chart, scale, size) in charts {
        objects[chart.object].atlas = Some(g);
        let source = &input.objects[chart.object].primitives[chart.primitive];
        let target = &mut objects[chart.object].primitives[chart.primitive];
        for &t in &chart.triangles {
            let corners = source.triangles[t as usize].map(|i| {
                *copies
                    .entry((chart.object, chart.primitive, i, g, c))
                    .or_insert_with(|| {
                        let p = source.positions[i as usize];
                        let q = DVec2::new(p.as_dvec3().dot(chart.u), p.as_dvec3().dot(chart.v));
                        let texel = chart.at + (q - chart.lo) * scale;
                        target.original.push(i);
                        target.positions.push(p);
                        if let (Some(n), Some(from)) = (&mut target.normals, &source.normals) {
                            n.push(from[i as usize]);
                        }
                        if let (Some(uv), Some(from)) = (&mut target.uvs, &source.uvs) {
                            uv.push(from[i as usize]);
                        }
                        target
                            .lightmap_uvs
                            .push((texel / f64::from(size)).as_vec2());
                        (target.positions.len() - 1) as u32
                    })
            });
            target.triangles[t as usize] = corners;
        }
    }
    // Degenerate triangles have no chart: they keep no area and are dropped.
    for (object, input) in objects.iter_mut().zip(&input.objects) {
        for (p, source) in object.primitives.iter_mut().zip(&input.primitives) {
            let keep: Vec<[u32; 3]> = p
                .triangles
                .iter()
                .zip(&source.triangles)
                .filter(|(_, s)| {
                    let [a, b, c] = s.map(|i| source.positions[i as usize].as_dvec3());
                    (b - a).cross(c - a).length() > 0.0
                })
                .map(|(t, _)| *t)
                .collect();
            p.triangles = keep;
        }
    }
    objects
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn atlases_beyond_the_memory_limit_are_refused_before_allocating() {
        let e = check_texels(1 << 20, 1000).unwrap_err();
        assert!(
            matches!(e, Error::LightmapTooLarge { texels, limit: 1000, .. } if texels == 1 << 20)
        );
        assert!(e.to_string().contains("use a smaller --lightmap"), "{e}");
        assert!(check_texels(16, 1 << 20).is_ok());
    }
}
