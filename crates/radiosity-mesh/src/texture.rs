//! Textured reflectance and emission: each element gets its material's factor times the
//! texture's area average over the element, through its polygon's texture coordinates (the
//! method and why are in the crate docs).

use std::sync::Arc;

use glam::{DVec2, DVec3, Vec2, Vec3};
use radiosity_scene::{MAX_REFLECTANCE, Material, Polygon, Rgb, Scene, Texture};

use crate::topology::{NONE, PolygonInfo};

/// Fewest subdivisions per triangle edge (k² = 16 samples per triangle).
pub(crate) const MIN_DIVISIONS: u32 = 4;
/// Most subdivisions per triangle edge (k² = 1024 samples per triangle).
pub(crate) const MAX_DIVISIONS: u32 = 32;

/// One fan triangle of an input polygon: its plane coordinates and uvs.
#[derive(Clone, Copy, Debug)]
struct UvTriangle {
    origin: DVec3,
    e1: DVec3,
    e2: DVec3,
    /// The Gram matrix's entries over its determinant: (e2·e2, e1·e2, e1·e1) / det.
    inverse: [f64; 3],
    uv0: DVec2,
    du1: DVec2,
    du2: DVec2,
}

impl UvTriangle {
    fn new(p: [Vec3; 3], uv: [Vec2; 3]) -> Option<Self> {
        let origin = p[0].as_dvec3();
        let (e1, e2) = (p[1].as_dvec3() - origin, p[2].as_dvec3() - origin);
        let (d00, d01, d11) = (e1.dot(e1), e1.dot(e2), e2.dot(e2));
        let det = d00 * d11 - d01 * d01;
        (det > 1e-12 * d00 * d11).then(|| Self {
            origin,
            e1,
            e2,
            inverse: [d11 / det, d01 / det, d00 / det],
            uv0: uv[0].as_dvec2(),
            du1: (uv[1] - uv[0]).as_dvec2(),
            du2: (uv[2] - uv[0]).as_dvec2(),
        })
    }

    /// The barycentric coordinates (b1, b2) of `x`'s projection on the triangle's plane.
    fn barycentric(&self, x: DVec3) -> DVec2 {
        let v = x - self.origin;
        let (d20, d21) = (v.dot(self.e1), v.dot(self.e2));
        let [i00, i01, i11] = self.inverse;
        DVec2::new(i00 * d20 - i01 * d21, i11 * d21 - i01 * d20)
    }

    fn uv(&self, b: DVec2) -> DVec2 {
        self.uv0 + self.du1 * b.x + self.du2 * b.y
    }
}

/// What a textured polygon's elements are made of: the material's factors and textures and
/// the uv map of the input polygon(s) the mesh polygon holds.
#[derive(Clone, Debug)]
struct TexturedPolygon {
    reflectance: Rgb,
    reflectance_texture: Option<Arc<Texture>>,
    emission: Rgb,
    emission_texture: Option<Arc<Texture>>,
    map: Vec<UvTriangle>,
}

/// The textured polygons of a mesh, for meshing and refinement. Empty when nothing is
/// textured, so untextured scenes mesh exactly as without it.
#[derive(Clone, Debug, Default)]
pub(crate) struct Texturing {
    /// Per mesh polygon, its index in `polygons` or [`NONE`]; empty if none is textured.
    of_polygon: Vec<u32>,
    polygons: Vec<TexturedPolygon>,
}

/// Whether a material reads a texture.
fn is_textured(m: &Material) -> bool {
    m.reflectance_texture.is_some() || m.emission_texture.is_some()
}

/// The scene's input polygons in [`Scene::polygons`] order, if any material is textured.
pub(crate) fn textured_inputs(scene: &Scene) -> Option<Vec<&Polygon>> {
    scene
        .materials
        .iter()
        .any(is_textured)
        .then(|| scene.polygons().collect())
}

/// The fan triangles of `polygon` from vertex 0 with its uvs (none if it has no uvs).
fn fan(polygon: &Polygon) -> Vec<UvTriangle> {
    let Some(uvs) = &polygon.uvs else {
        return Vec::new();
    };
    let v = &polygon.vertices;
    (1..v.len() - 1)
        .filter_map(|k| UvTriangle::new([v[0], v[k], v[k + 1]], [uvs[0], uvs[k], uvs[k + 1]]))
        .collect()
}

/// Whether two triangles of `inputs` may be meshed as one quad: always unless their material
/// is textured, then only if one affine uv map fits both (no uv seam along their diagonal).
pub(crate) fn one_uv_map(
    scene: &Scene,
    inputs: Option<&[&Polygon]>,
    p: &PolygonInfo,
    q: &PolygonInfo,
) -> bool {
    let Some(inputs) = inputs else {
        return true;
    };
    if !is_textured(scene.material(p.material)) {
        return true;
    }
    let (a, b) = (inputs[p.inputs[0] as usize], inputs[q.inputs[0] as usize]);
    match (&a.uvs, &b.uvs) {
        (None, None) => true,
        (Some(_), Some(uvs)) => {
            let Some(map) = fan(a).first().copied() else {
                return false;
            };
            let extent = uvs
                .iter()
                .chain(a.uvs.iter().flatten())
                .fold(0.0f64, |m, t| m.max(t.abs().max_element().into()));
            let tolerance = 1e-5 * extent.max(1.0);
            b.vertices.iter().zip(uvs).all(|(x, t)| {
                let uv = map.uv(map.barycentric(x.as_dvec3()));
                (uv - t.as_dvec2()).abs().max_element() <= tolerance
            })
        }
        _ => false,
    }
}

impl Texturing {
    /// The textured polygons among the mesh's `polygons` (the mesher's, whose `inputs` index
    /// `inputs`). A textured material's polygon without uvs keeps the factors alone.
    pub(crate) fn new(
        scene: &Scene,
        inputs: Option<&[&Polygon]>,
        polygons: &[PolygonInfo],
    ) -> Self {
        let Some(inputs) = inputs else {
            return Self::default();
        };
        let mut texturing = Self {
            of_polygon: vec![NONE; polygons.len()],
            polygons: Vec::new(),
        };
        for (k, info) in polygons.iter().enumerate() {
            let m = scene.material(info.material);
            if !is_textured(m) {
                continue;
            }
            let map: Vec<UvTriangle> = info
                .inputs
                .iter()
                .filter(|&&i| i != NONE)
                .flat_map(|&i| fan(inputs[i as usize]))
                .collect();
            if map.is_empty() {
                continue;
            }
            texturing.of_polygon[k] = texturing.polygons.len() as u32;
            texturing.polygons.push(TexturedPolygon {
                reflectance: m.reflectance,
                reflectance_texture: m.reflectance_texture.clone(),
                emission: m.emission,
                emission_texture: m.emission_texture.clone(),
                map,
            });
        }
        texturing
    }

    /// Heap bytes of the uv maps and the polygon table (the textures are the scene's).
    pub(crate) fn heap_bytes(&self) -> usize {
        self.of_polygon.capacity() * std::mem::size_of::<u32>()
            + self.polygons.capacity() * std::mem::size_of::<TexturedPolygon>()
            + self
                .polygons
                .iter()
                .map(|t| t.map.capacity() * std::mem::size_of::<UvTriangle>())
                .sum::<usize>()
    }

    /// Whether mesh polygon `polygon` is textured.
    pub(crate) fn is_textured(&self, polygon: u32) -> bool {
        self.of_polygon
            .get(polygon as usize)
            .is_some_and(|&t| t != NONE)
    }

    /// The reflectance (clamped to [`MAX_REFLECTANCE`]) and emission of an element of `polygon` with these
    /// corners (3 or 4, a planar convex polygon), or `None` if the polygon is untextured.
    pub(crate) fn element_values(&self, polygon: u32, corners: &[Vec3]) -> Option<(Rgb, Rgb)> {
        let t = &self.polygons[*self.of_polygon.get(polygon as usize)? as usize];
        if t.map.is_empty() {
            return None;
        }
        let mut sums = [DVec3::ZERO; 2];
        let mut total_area = 0.0;
        for k in 1..corners.len() - 1 {
            let tri = [corners[0], corners[k], corners[k + 1]].map(Vec3::as_dvec3);
            let area = 0.5 * (tri[1] - tri[0]).cross(tri[2] - tri[0]).length();
            let means = t.triangle_means(tri);
            sums[0] += means[0] * area;
            sums[1] += means[1] * area;
            total_area += area;
        }
        if total_area <= 0.0 {
            // A degenerate element: read the texture at its first corner.
            let x = corners[0].as_dvec3();
            sums = t.texture_values(t.uv_at(x)).map(Vec3::as_dvec3);
            total_area = 1.0;
        }
        let [rho, le] = sums.map(|s| (s / total_area).as_vec3());
        Some(t.scaled(rho, le))
    }

    /// Scales children's values so that their area-weighted sum equals their parent's, per
    /// channel, keeping reflectance below 1: refinement moves the texture's detail between the
    /// children without changing what the parent reflects or emits in all.
    pub(crate) fn conserve(parent: (Rgb, Rgb), area: f64, children: &mut [(Rgb, Rgb, f64)]) {
        let rescale = |total: Rgb, sum: DVec3| -> DVec3 {
            let total = total.as_dvec3() * area;
            DVec3::select(sum.cmpgt(DVec3::ZERO), total / sum, DVec3::ONE)
        };
        let (mut rho, mut le) = (DVec3::ZERO, DVec3::ZERO);
        for (r, e, a) in children.iter() {
            rho += r.as_dvec3() * *a;
            le += e.as_dvec3() * *a;
        }
        let (fr, fe) = (rescale(parent.0, rho), rescale(parent.1, le));
        for (r, e, _) in children.iter_mut() {
            *r = (r.as_dvec3() * fr)
                .as_vec3()
                .min(Vec3::splat(MAX_REFLECTANCE));
            *e = (e.as_dvec3() * fe).as_vec3();
        }
    }
}

impl TexturedPolygon {
    /// The texture coordinates of point `x` of the polygon.
    fn uv_at(&self, x: DVec3) -> DVec2 {
        let mut best = (f64::NEG_INFINITY, DVec2::ZERO);
        for tri in &self.map {
            let b = tri.barycentric(x);
            let inside = b.x.min(b.y).min(1.0 - b.x - b.y);
            if inside > best.0 {
                best = (inside, tri.uv(b));
                if inside >= 0.0 {
                    break;
                }
            }
        }
        best.1
    }

    /// The reflectance and emission textures' values at `uv` (one where a texture is absent).
    fn texture_values(&self, uv: DVec2) -> [Vec3; 2] {
        let uv = uv.as_vec2();
        let read = |t: &Option<Arc<Texture>>| t.as_ref().map_or(Vec3::ONE, |t| t.sample(uv));
        [
            read(&self.reflectance_texture),
            read(&self.emission_texture),
        ]
    }

    /// The factors times the texture means, reflectance clamped to [`MAX_REFLECTANCE`].
    fn scaled(&self, rho: Vec3, le: Vec3) -> (Rgb, Rgb) {
        (
            (self.reflectance * rho).min(Vec3::splat(MAX_REFLECTANCE)),
            self.emission * le,
        )
    }

    /// The footprint of a triangle in texels: its uv area times the larger texture's size.
    fn texels(&self, uv: [DVec2; 3]) -> f64 {
        let area = 0.5 * (uv[1] - uv[0]).perp_dot(uv[2] - uv[0]).abs();
        let size = |t: &Option<Arc<Texture>>| {
            t.as_ref().map_or(0.0, |t| {
                f64::from(t.width) * f64::from(t.height) * f64::from(t.scale.x * t.scale.y).abs()
            })
        };
        area * size(&self.reflectance_texture).max(size(&self.emission_texture))
    }

    /// The mean texture values over a triangle: the midpoint rule on k² sub-triangles.
    fn triangle_means(&self, p: [DVec3; 3]) -> [DVec3; 2] {
        let footprint = self.texels(p.map(|x| self.uv_at(x)));
        let k = ((2.0 * footprint.sqrt()).ceil() as u32).clamp(MIN_DIVISIONS, MAX_DIVISIONS);
        let kf = f64::from(k);
        let (e1, e2) = (p[1] - p[0], p[2] - p[0]);
        let mut sums = [DVec3::ZERO; 2];
        let mut add = |s: f64, t: f64| {
            let values = self.texture_values(self.uv_at(p[0] + e1 * (s / kf) + e2 * (t / kf)));
            sums[0] += values[0].as_dvec3();
            sums[1] += values[1].as_dvec3();
        };
        for j in 0..k {
            for i in 0..k - j {
                let (i, j) = (f64::from(i), f64::from(j));
                add(i + 1.0 / 3.0, j + 1.0 / 3.0);
                if i + j + 2.0 <= kf {
                    add(i + 2.0 / 3.0, j + 2.0 / 3.0);
                }
            }
        }
        let n = f64::from(k * k);
        sums.map(|s| s / n)
    }
}
