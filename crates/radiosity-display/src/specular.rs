//! Phong highlights (Phong 1975) on top of the radiosity solution, for images only.
//!
//! The local illumination model is I = Ia + Id + Is. Radiosity computes the first two
//! globally: the interreflected diffuse light takes the place of the constant ambient term Ia
//! and the direct diffuse term Id. What it cannot represent is view-dependent, so the
//! highlight Is is added per visible point:
//!
//! L_s = Ks · max(0, R·V)^Ns · E / π
//!
//! with R the direction to the light mirrored about the shading normal, V the direction to the
//! eye, and E the irradiance the light delivers at the point (I·cosθ/d² for point and spot
//! lights, with the spot's falloff; E₀·cosθ for directional lights), shadowed by a ray through
//! the solver's [`Visibility`]. Emissive patches act as lights too: each patch is a point
//! source at its centre of intensity Le·A·cosθₑ (a Lambertian emitter seen at angle θₑ from its
//! normal). With Ns = 0 and Ks = 1 the term is a Lambertian reflection of the direct light,
//! which is how the 1/π is chosen. The highlight is not normalised for energy (classic Phong).

use glam::Vec3;
use radiosity_formfactor::Visibility;
use radiosity_mesh::PatchId;
use radiosity_scene::{LightKind, PointSource, Specular};
use radiosity_solve::lights::spot_falloff;

use crate::render::Fragment;
use crate::solution::Solution;

/// A source of highlights.
#[derive(Clone, Copy, Debug)]
enum Source {
    /// A point or spot light.
    Point(PointSource),
    /// Parallel light arriving from `to_light`.
    Directional { to_light: Vec3, irradiance: Vec3 },
    /// An emissive patch: intensity `le_area`·cosθₑ around `normal`.
    Patch {
        centre: Vec3,
        normal: Vec3,
        le_area: Vec3,
    },
}

/// The highlight term for [`crate::render`]'s `extra` closure: `&|f| highlights.at(f)`
/// ([`Solution::render`] adds it when asked).
#[derive(Debug)]
pub struct Highlights<'a> {
    visibility: &'a Visibility,
    sources: Vec<Source>,
    /// Per display triangle, its material's specular term.
    triangle_specular: Vec<Option<Specular>>,
    far: f32,
}

impl<'a> Highlights<'a> {
    /// The highlights of the scene's lights and emissive patches on the display triangles of
    /// `solution`, shadowed with the solver's visibility.
    pub fn new(solution: &Solution<'a>) -> Self {
        let (scene, solver) = (solution.scene(), solution.solver());
        let mesh = solver.mesh();
        let mut sources: Vec<Source> = scene
            .lights
            .iter()
            .filter_map(|l| match l.kind {
                LightKind::Directional {
                    direction,
                    irradiance,
                } => Some(Source::Directional {
                    to_light: -direction,
                    irradiance,
                }),
                _ => l.kind.point_source().map(Source::Point),
            })
            .collect();
        for p in 0..mesh.n_patches() {
            let le = mesh.patch_emission()[p];
            if le.max_element() > 0.0 {
                sources.push(Source::Patch {
                    centre: mesh.patch_centres()[p],
                    normal: mesh.patch_normals()[p],
                    le_area: le * mesh.patch_areas()[p],
                });
            }
        }
        let triangle_specular = solution
            .values()
            .display_mesh()
            .triangle_element
            .iter()
            .map(|e| {
                let patch: PatchId = mesh.element_patch()[e.index()];
                scene
                    .material(mesh.patch_material()[patch.index()])
                    .specular
                    .filter(|s| s.color.max_element() > 0.0)
            })
            .collect();
        let visibility = solver.visibility();
        Self {
            visibility,
            sources,
            triangle_specular,
            far: visibility.diagonal() * 4.0 + 1.0,
        }
    }

    /// Whether any triangle has a specular term (if not, [`Highlights::at`] is always zero).
    pub fn is_empty(&self) -> bool {
        self.sources.is_empty() || self.triangle_specular.iter().all(Option::is_none)
    }

    /// The highlight radiance at a visible point, W·sr⁻¹·m⁻² per channel.
    pub fn at(&self, f: &Fragment) -> Vec3 {
        let Some(spec) = self
            .triangle_specular
            .get(f.triangle as usize)
            .copied()
            .flatten()
        else {
            return Vec3::ZERO;
        };
        let (p, n, v) = (f.position, f.normal, f.to_eye);
        let vis = self.visibility;
        let origin = p + n * vis.epsilon();
        let mut total = Vec3::ZERO;
        for source in &self.sources {
            let (to_light, irradiance_normal, distance) = match *source {
                Source::Point(PointSource {
                    position,
                    intensity,
                    cone: spot,
                }) => {
                    let d = position - p;
                    let d2 = d.length_squared();
                    if d2 <= 0.0 {
                        continue;
                    }
                    let to_light = d / d2.sqrt();
                    let falloff = match spot {
                        None => 1.0,
                        Some((axis, inner, outer)) => {
                            let theta = (-to_light).dot(axis).clamp(-1.0, 1.0).acos();
                            spot_falloff(theta, inner, outer)
                        }
                    };
                    (to_light, intensity * falloff / d2, d2.sqrt())
                }
                Source::Directional {
                    to_light,
                    irradiance,
                } => (to_light, irradiance, self.far),
                Source::Patch {
                    centre,
                    normal,
                    le_area,
                } => {
                    let d = centre - p;
                    let d2 = d.length_squared();
                    if d2 <= 0.0 {
                        continue;
                    }
                    let to_light = d / d2.sqrt();
                    let cos_e = -to_light.dot(normal);
                    if cos_e <= 0.0 {
                        continue;
                    }
                    (to_light, le_area * cos_e / d2, d2.sqrt())
                }
            };
            let cos = n.dot(to_light);
            if cos <= 0.0 || irradiance_normal.max_element() <= 0.0 {
                continue;
            }
            let r = 2.0 * cos * n - to_light;
            let rv = r.dot(v);
            if rv <= 0.0 {
                continue;
            }
            let lobe = rv.powf(spec.exponent);
            if lobe <= 0.0 {
                continue;
            }
            // Shadow ray, stopping just short of the source (an emitter's own surface).
            let t_max = (distance - vis.epsilon() * 2.0).max(0.0) * (1.0 - 1e-4);
            if vis.is_occluded(origin, to_light, t_max) {
                continue;
            }
            total += spec.color * lobe * irradiance_normal * cos / std::f32::consts::PI;
        }
        total
    }
}
