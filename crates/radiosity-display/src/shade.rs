//! Shading: the colour of every sample from its item, in the chosen [`Shading`] model, plus
//! an extra term (Phong highlights) at each visible point.

use glam::Vec3;
use rayon::prelude::*;

use crate::raster::Item;
use crate::render::{Fragment, RenderMesh, Shading, View};

/// One light group's radiance for the shading models, beside a [`RenderMesh`]'s total: per
/// vertex (Gouraud), per triangle (flat) and per object (constant).
#[derive(Clone, Debug, Default)]
pub(crate) struct RenderLayer {
    pub(crate) name: String,
    pub(crate) vertex_radiance: Vec<Vec3>,
    pub(crate) triangle_radiance: Vec<Vec3>,
    pub(crate) object_radiance: Vec<Vec3>,
}

/// The radiance a shading model reads: a mesh's total or one of its layers.
#[derive(Clone, Copy)]
pub(crate) struct Radiance<'a> {
    pub(crate) vertex: &'a [Vec3],
    pub(crate) triangle: &'a [Vec3],
    pub(crate) object: &'a [Vec3],
}

impl<'a> Radiance<'a> {
    /// The mesh's own (total) radiance.
    pub(crate) fn of(mesh: &'a RenderMesh) -> Self {
        Self {
            vertex: &mesh.vertex_radiance,
            triangle: &mesh.triangle_radiance,
            object: &mesh.object_radiance,
        }
    }

    /// A layer's.
    pub(crate) fn of_layer(layer: &'a RenderLayer) -> Self {
        Self {
            vertex: &layer.vertex_radiance,
            triangle: &layer.triangle_radiance,
            object: &layer.object_radiance,
        }
    }
}

/// Colours every sample of the `w × h` grid from its item, with `radiance` for the mesh's
/// values.
pub(crate) fn shade(
    mesh: &RenderMesh,
    radiance: Radiance<'_>,
    view: &View,
    items: &[Item],
    (w, h): (u32, u32),
    shading: Shading,
    extra: &(dyn Fn(&Fragment) -> Vec3 + Sync),
) -> Vec<Vec3> {
    (0..w * h)
        .into_par_iter()
        .map(|i| {
            let item = items[i as usize];
            if item.triangle == u32::MAX {
                return Vec3::ZERO;
            }
            let t = item.triangle as usize;
            let [i0, i1, i2] = mesh.triangles[t].map(|v| v as usize);
            let weights = Vec3::new(1.0 - item.b.x - item.b.y, item.b.x, item.b.y);
            let (p0, p1, p2) = (mesh.positions[i0], mesh.positions[i1], mesh.positions[i2]);
            let position = p0 * weights.x + p1 * weights.y + p2 * weights.z;
            let geometric = (p1 - p0).cross(p2 - p0);
            let to_eye = (view.eye - position).normalize_or_zero();
            let front = geometric.dot(to_eye) >= 0.0;
            if shading == Shading::Wireframe {
                let (x, y) = (i % w, i / w);
                let element = mesh.triangle_element[t];
                let differs = |j: u32| {
                    let other = items[j as usize].triangle;
                    other == u32::MAX || mesh.triangle_element[other as usize] != element
                };
                let on_edge = (x + 1 < w && differs(i + 1)) || (y + 1 < h && differs(i + w));
                return if on_edge { Vec3::ONE } else { Vec3::ZERO };
            }
            if !front {
                // The back of a surface reflects and emits nothing.
                return Vec3::ZERO;
            }
            let base = match shading {
                Shading::Constant => radiance.object[mesh.triangle_object[t] as usize],
                Shading::Flat => radiance.triangle[t],
                _ => {
                    radiance.vertex[i0] * weights.x
                        + radiance.vertex[i1] * weights.y
                        + radiance.vertex[i2] * weights.z
                }
            };
            let n = (mesh.normals[i0] * weights.x
                + mesh.normals[i1] * weights.y
                + mesh.normals[i2] * weights.z)
                .normalize_or(geometric.normalize_or_zero());
            let normal = if n.dot(to_eye) < 0.0 { -n } else { n };
            base + extra(&Fragment {
                triangle: item.triangle,
                position,
                normal,
                to_eye,
            })
        })
        .collect()
}
