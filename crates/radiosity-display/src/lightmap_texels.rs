//! The texels of lightmap atlases: each texel the exact area mean of a linear field of the
//! solution (the radiance, or the irradiance) over the surface it covers, through generated
//! charts or the author's own `TEXCOORD_1`, and the gutters around the charts filled from their
//! neighbours so that bilinear filtering at a chart's edge reads the chart's own values.

use glam::{DVec2, DVec3, Vec3};
use radiosity_mesh::Mesher;
use radiosity_scene::GltfAsset;

use crate::error::{Error, Result};
use crate::image_io::Image;
use crate::lightmap::{Atlas, Lightmap, LightmappedObject, PADDING, check_texels};
use crate::onto::{Onto, Pieces};
use crate::solution::Solution;

impl Solution<'_> {
    /// The irradiance E (W·m⁻², [`Solution::vertex_irradiance`]) in `lightmap`'s atlases, laid
    /// out as its radiance is: what a viewer that lights a material's own base colour from a
    /// lightmap (`MOZ_lightmap`, three.js's `lightMap`) reads. One image per atlas.
    pub fn irradiance_atlases(&self, lightmap: &Lightmap) -> Result<Vec<Image>> {
        let irradiance = self.vertex_irradiance();
        let sizes: Vec<u32> = lightmap.atlases.iter().map(|a| a.image.width()).collect();
        let images = self.fill(&lightmap.objects, &sizes, |k| {
            self.onto_field(k, &irradiance, 1.0)
        })?;
        Ok(images.into_iter().map(|(image, _)| image).collect())
    }

    /// The atlases of `sizes` texels a side that `objects` map into, each texel the exact mean
    /// over the surface it covers of the linear field `onto(object)` gives, gutters filled;
    /// with each atlas's count of covered texels.
    pub(crate) fn fill(
        &self,
        objects: &[LightmappedObject],
        sizes: &[u32],
        onto: impl Fn(usize) -> Onto,
    ) -> Result<Vec<(Image, u64)>> {
        let mut buffers: Vec<(Vec<DVec3>, Vec<f64>)> = sizes
            .iter()
            .map(|&size| {
                let n = (size as usize).pow(2);
                (vec![DVec3::ZERO; n], vec![0.0f64; n])
            })
            .collect();
        let mut pieces = Pieces::default();
        for (k, object) in objects.iter().enumerate() {
            let Some(a) = object.atlas else { continue };
            let size = sizes[a];
            let (sum, weight) = &mut buffers[a];
            let onto = onto(k);
            for p in &object.primitives {
                for t in &p.triangles {
                    let world = t.map(|i| p.positions[i as usize].as_dvec3());
                    let texel = t.map(|i| p.lightmap_uvs[i as usize].as_dvec2() * f64::from(size));
                    if onto.pieces(world, &mut pieces) <= 0.0 {
                        continue;
                    }
                    splat(&onto, &pieces, world, texel, size, sum, weight);
                }
            }
        }
        sizes
            .iter()
            .zip(&buffers)
            .map(|(&size, (sum, weight))| {
                Ok((
                    Image::new(size, size, dilate(sum, weight, size))?,
                    covered(weight),
                ))
            })
            .collect()
    }
}

impl Solution<'_> {
    /// The solution in a `size × size` atlas through the author's own lightmap coordinates
    /// (`TEXCOORD_1`) of `asset`, the glTF file this scene was loaded from; refused unless
    /// [`GltfAsset::has_lightmap_uvs`]. Its density is the mean over the surface.
    pub fn lightmap_gltf(&self, asset: &GltfAsset, size: u32) -> Result<Atlas> {
        if !asset.has_lightmap_uvs() {
            return Err(Error::Mismatch(format!(
                "{}: not every triangle primitive has TEXCOORD_1, or a mesh is placed by several nodes",
                asset.path.display()
            )));
        }
        check_texels(u128::from(size).pow(2), Mesher::default_memory_limit())?;
        let (image, texels_per_unit, covered_texels) =
            self.fill_own(asset, size, |k| self.onto(k))?;
        Ok(Atlas {
            image,
            n_charts: 0,
            texels_per_unit,
            covered_texels,
        })
    }

    /// The irradiance E (W·m⁻², [`Solution::vertex_irradiance`]) in a `size × size` atlas
    /// through the author's own lightmap coordinates of `asset`, as [`Solution::lightmap_gltf`]
    /// lays out the radiance.
    pub fn irradiance_gltf(&self, asset: &GltfAsset, size: u32) -> Result<Image> {
        let irradiance = self.vertex_irradiance();
        let (image, _, _) = self.fill_own(asset, size, |k| self.onto_field(k, &irradiance, 1.0))?;
        Ok(image)
    }

    /// The atlas of `size` texels a side through `asset`'s own `TEXCOORD_1`, each texel the
    /// exact mean of the field `onto(object)` gives over the surface it covers, with its mean
    /// density (texels per unit) and its count of covered texels.
    fn fill_own(
        &self,
        asset: &GltfAsset,
        size: u32,
        onto: impl Fn(usize) -> Onto,
    ) -> Result<(Image, f64, u64)> {
        let object_index = self.object_index();
        let n = (size as usize).pow(2);
        let (mut sum, mut weight) = (vec![DVec3::ZERO; n], vec![0.0f64; n]);
        let (mut world_area, mut texel_area) = (0.0, 0.0);
        let mut pieces = Pieces::default();
        for instance in &asset.instances {
            let Some(&k) = object_index.get(instance.object.as_str()) else {
                continue;
            };
            let onto = onto(k);
            for p in &instance.primitives {
                let Some(uvs) = &p.lightmap_uvs else { continue };
                for t in &p.triangles {
                    let world = t.map(|i| p.positions[i as usize].as_dvec3());
                    let texel = t.map(|i| uvs[i as usize].as_dvec2() * f64::from(size));
                    let area = onto.pieces(world, &mut pieces);
                    if area <= 0.0 {
                        continue;
                    }
                    world_area += area;
                    texel_area += 0.5 * (texel[1] - texel[0]).perp_dot(texel[2] - texel[0]).abs();
                    splat(&onto, &pieces, world, texel, size, &mut sum, &mut weight);
                }
            }
        }
        let density = if world_area > 0.0 {
            (texel_area / world_area).sqrt()
        } else {
            0.0
        };
        Ok((
            Image::new(size, size, dilate(&sum, &weight, size))?,
            density,
            covered(&weight),
        ))
    }
}

/// Adds one triangle's pieces into the texels they cover: each piece mapped to texel space
/// (`texel`, the triangle's corners there), clipped to each texel's square, and the piece's
/// linear field integrated over each part (its area times the value at its centroid).
fn splat(
    onto: &Onto,
    pieces: &Pieces,
    world: [DVec3; 3],
    texel: [DVec2; 3],
    size: u32,
    sum: &mut [DVec3],
    weight: &mut [f64],
) {
    let doubled = (world[1] - world[0]).cross(world[2] - world[0]);
    let l2 = doubled.length_squared();
    let lambda = |x: DVec3| {
        let a = (world[2] - world[1]).cross(x - world[1]).dot(doubled) / l2;
        let b = (world[0] - world[2]).cross(x - world[2]).dot(doubled) / l2;
        [a, b, 1.0 - a - b]
    };
    // From texel space back to the world, through the triangle's barycentric coordinates.
    let (e1, e2) = (texel[1] - texel[0], texel[2] - texel[0]);
    let det = e1.perp_dot(e2);
    if det == 0.0 {
        return;
    }
    let to_world = |q: DVec2| {
        let d = q - texel[0];
        let (b, c) = (d.perp_dot(e2) / det, e1.perp_dot(d) / det);
        world[0] * (1.0 - b - c) + world[1] * b + world[2] * c
    };
    let mut square = [DVec3::ZERO; 24];
    let mut other = [DVec3::ZERO; 24];
    for (piece, source) in pieces.iter() {
        let q: Vec<DVec3> = piece
            .iter()
            .map(|&x| {
                let l = lambda(x);
                let p = texel[0] * l[0] + texel[1] * l[1] + texel[2] * l[2];
                DVec3::new(p.x, p.y, 0.0)
            })
            .collect();
        let (lo, hi) = q.iter().fold(
            (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
            |(lo, hi), &p| (lo.min(p), hi.max(p)),
        );
        let x0 = lo.x.floor().max(0.0) as u32;
        let y0 = lo.y.floor().max(0.0) as u32;
        let x1 = (hi.x.ceil().max(0.0) as u32).min(size);
        let y1 = (hi.y.ceil().max(0.0) as u32).min(size);
        for y in y0..y1 {
            for x in x0..x1 {
                let planes = [
                    (DVec3::X, f64::from(x)),
                    (-DVec3::X, -f64::from(x + 1)),
                    (DVec3::Y, f64::from(y)),
                    (-DVec3::Y, -f64::from(y + 1)),
                ];
                square[..q.len()].copy_from_slice(&q);
                let mut n = q.len();
                for (k, (axis, offset)) in planes.into_iter().enumerate() {
                    let (from, to) = if k % 2 == 0 {
                        (&square, &mut other)
                    } else {
                        (&other, &mut square)
                    };
                    if n == 0 || 2 * n > to.len() {
                        n = 0;
                        break;
                    }
                    n = radiosity_geom::clip_convex(
                        &from[..n],
                        &mut to[..],
                        |p| p.dot(axis) - offset,
                        |d| d >= 0.0,
                    );
                }
                // Four clips alternate square → other → square → other → square.
                if n == 0 {
                    continue;
                }
                let part = &square[..n];
                let area: f64 = radiosity_geom::fan_areas(part).sum();
                if area <= 0.0 {
                    continue;
                }
                let centre = radiosity_geom::area_centroid(part.iter().copied());
                let (radiance, _) = onto.value_at(source, to_world(DVec2::new(centre.x, centre.y)));
                let i = (y * size + x) as usize;
                sum[i] += radiance * area;
                weight[i] += area;
            }
        }
    }
}

/// The texels some surface covers: those with weight.
fn covered(weight: &[f64]) -> u64 {
    weight.iter().filter(|&&w| w > 0.0).count() as u64
}

/// Texel means, and texels no surface covers filled with the mean of their covered (or already
/// filled) neighbours, ring by ring, [`PADDING`] + 1 rings deep; the rest stay black.
fn dilate(sum: &[DVec3], weight: &[f64], size: u32) -> Vec<Vec3> {
    let n = size as usize;
    let mut value: Vec<Vec3> = sum
        .iter()
        .zip(weight)
        .map(|(&s, &w)| {
            if w > 0.0 {
                (s / w).as_vec3()
            } else {
                Vec3::ZERO
            }
        })
        .collect();
    let mut filled: Vec<bool> = weight.iter().map(|&w| w > 0.0).collect();
    let mut next = value.clone();
    let mut next_filled = filled.clone();
    for _ in 0..=PADDING {
        next.copy_from_slice(&value);
        next_filled.copy_from_slice(&filled);
        for y in 0..n {
            for x in 0..n {
                let i = y * n + x;
                if filled[i] {
                    continue;
                }
                let (mut s, mut k) = (Vec3::ZERO, 0u32);
                for (dx, dy) in [
                    (-1i64, -1i64),
                    (0, -1),
                    (1, -1),
                    (-1, 0),
                    (1, 0),
                    (-1, 1),
                    (0, 1),
                    (1, 1),
                ] {
                    let (xx, yy) = (x as i64 + dx, y as i64 + dy);
                    if xx < 0 || yy < 0 || xx >= n as i64 || yy >= n as i64 {
                        continue;
                    }
                    let j = yy as usize * n + xx as usize;
                    if filled[j] {
                        s += value[j];
                        k += 1;
                    }
                }
                if k > 0 {
                    next[i] = s / k as f32;
                    next_filled[i] = true;
                }
            }
        }
        std::mem::swap(&mut value, &mut next);
        std::mem::swap(&mut filled, &mut next_filled);
    }
    value
}
