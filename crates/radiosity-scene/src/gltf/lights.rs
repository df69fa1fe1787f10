//! KHR_lights_punctual lights and the first perspective camera, placed by their nodes' world
//! transforms (glTF lights and cameras look down their node's −z, up +y).
//!
//! glTF's photometric units become radiometric ones at [`LUMENS_PER_WATT`] lm/W, as Blender's
//! glTF importer reads them: a point or spot light's candela (lm/sr) over 683 is W·sr⁻¹, a
//! directional light's lux (lm/m²) over 683 is W·m⁻².

use glam::{Affine3A, Vec3};
use gltf::khr_lights_punctual::Kind;

use super::GltfFile;
use crate::builder::SceneBuilder;
use crate::error::Result;
use crate::warning::Warning;
use crate::{Camera, Light};

/// Luminous efficacy used to read glTF's lumens as watts: 683 lm/W (the efficacy of 555 nm
/// light), Blender's `PBR_WATTS_TO_LUMENS` in its glTF importer.
pub const LUMENS_PER_WATT: f32 = 683.0;

/// The lights and camera found while walking the nodes, added to the scene at the end.
#[derive(Default)]
pub(super) struct Lights {
    lights: Vec<Light>,
    /// A spot whose cone is inverted: (light index, inner, outer) in radians.
    bad_cone: Option<(usize, f32, f32)>,
    n_range: usize,
    camera: Option<Camera>,
    n_orthographic: usize,
}

impl Lights {
    /// A node's light, placed by `world_from_node`.
    pub(super) fn add(
        &mut self,
        light: &gltf::khr_lights_punctual::Light<'_>,
        node: &gltf::Node<'_>,
        world_from_node: &Affine3A,
    ) {
        let name = light
            .name()
            .or(node.name())
            .filter(|n| !n.is_empty())
            .map_or_else(|| format!("light{}", light.index()), str::to_owned);
        let position = world_from_node.transform_point3(Vec3::ZERO);
        let direction = world_from_node.transform_vector3(Vec3::NEG_Z);
        let power = Vec3::from(light.color()) * light.intensity() / LUMENS_PER_WATT;
        if light.range().is_some() {
            self.n_range += 1;
        }
        let light = match light.kind() {
            Kind::Point => Light::point(name, position, power),
            Kind::Directional => Light::directional(name, direction, power),
            Kind::Spot {
                inner_cone_angle,
                outer_cone_angle,
            } => {
                if !(inner_cone_angle >= 0.0 && inner_cone_angle <= outer_cone_angle) {
                    self.bad_cone.get_or_insert((
                        light.index(),
                        inner_cone_angle,
                        outer_cone_angle,
                    ));
                }
                Light::spot(
                    name,
                    position,
                    direction,
                    inner_cone_angle.to_degrees(),
                    outer_cone_angle.to_degrees(),
                    power,
                )
            }
        };
        self.lights.push(light);
    }

    /// A node's camera: the first perspective one is kept; orthographic ones are counted.
    pub(super) fn camera(&mut self, camera: &gltf::Camera<'_>, world_from_node: &Affine3A) {
        let perspective = match camera.projection() {
            gltf::camera::Projection::Perspective(p) => p,
            gltf::camera::Projection::Orthographic(_) => {
                self.n_orthographic += 1;
                return;
            }
        };
        if self.camera.is_some() {
            return;
        }
        let position = world_from_node.transform_point3(Vec3::ZERO);
        let forward = world_from_node
            .transform_vector3(Vec3::NEG_Z)
            .normalize_or_zero();
        // Far enough that the view direction survives rounding at the position's magnitude.
        let distance = position.abs().max_element().max(1.0);
        let width = Camera::DEFAULT_SIZE;
        let height = match perspective.aspect_ratio() {
            Some(aspect) if aspect > 0.0 && aspect.is_finite() => {
                ((width as f32 / aspect).round() as u32).clamp(1, 1 << 15)
            }
            _ => Camera::DEFAULT_SIZE,
        };
        self.camera = Some(Camera {
            position,
            target: position + forward * distance,
            up: world_from_node.transform_vector3(Vec3::Y),
            fov_y_deg: perspective.yfov().to_degrees(),
            width,
            height,
        });
    }

    /// Adds the lights and the camera to the scene, with their warnings.
    pub(super) fn finish(self, builder: &mut SceneBuilder, file: &GltfFile<'_>) -> Result<()> {
        if let Some((k, inner, outer)) = self.bad_cone {
            return Err(file.error(format!(
                "KHR_lights_punctual light {k}: innerConeAngle {inner} must be in [0, outerConeAngle = {outer}]"
            )));
        }
        for light in self.lights {
            builder.light(light)?;
        }
        if let Some(camera) = self.camera {
            builder.camera(camera);
        }
        let path = file.path.to_owned();
        if self.n_range > 0 {
            builder.log.push(Warning::GltfLightRangeIgnored {
                path: path.clone(),
                n_lights: self.n_range,
            });
        }
        if self.n_orthographic > 0 {
            builder.log.push(Warning::GltfOrthographicCameras {
                path,
                n_cameras: self.n_orthographic,
            });
        }
        Ok(())
    }
}
