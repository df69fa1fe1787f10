//! The serde types of the JSON scene format (docs/scene-format.md), as the file spells it:
//! unknown keys are refused, and nothing here leaves the crate.

use std::collections::BTreeMap;

use serde::Deserialize;

pub(crate) type Vec3Spec = [f64; 3];

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct SceneFile {
    #[serde(rename = "$schema")]
    pub(crate) _schema: Option<String>,
    #[serde(default)]
    pub(crate) materials: BTreeMap<String, MaterialSpec>,
    pub(crate) objects: Vec<ObjectSpec>,
    #[serde(default)]
    pub(crate) lights: Vec<LightSpec>,
    pub(crate) camera: Option<CameraSpec>,
    #[serde(default)]
    pub(crate) mesh: MeshSpec,
    #[serde(default)]
    pub(crate) solver: SolverSpec,
}

/// A material, or (in an object's `materials`) overrides of an MTL material: absent fields
/// keep their value.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct MaterialSpec {
    pub(crate) reflectance: Option<Vec3Spec>,
    pub(crate) emission: Option<Vec3Spec>,
    pub(crate) two_sided: Option<bool>,
    pub(crate) specular: Option<Vec3Spec>,
    pub(crate) shininess: Option<f64>,
    pub(crate) texture: Option<String>,
    pub(crate) emission_texture: Option<String>,
    pub(crate) group: Option<String>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct ObjectSpec {
    pub(crate) obj: Option<String>,
    pub(crate) gltf: Option<String>,
    pub(crate) name: Option<String>,
    pub(crate) material: Option<String>,
    pub(crate) polygons: Option<Vec<Vec<Vec3Spec>>>,
    pub(crate) transform: Option<TransformSpec>,
    #[serde(default)]
    pub(crate) materials: BTreeMap<String, MaterialSpec>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct TransformSpec {
    pub(crate) translate: Option<Vec3Spec>,
    pub(crate) rotate_deg: Option<Vec3Spec>,
    pub(crate) scale: Option<ScaleSpec>,
}

#[derive(Debug, Deserialize)]
#[serde(untagged)]
pub(crate) enum ScaleSpec {
    Uniform(f64),
    PerAxis(Vec3Spec),
}

#[derive(Debug, Deserialize)]
#[serde(tag = "type", rename_all = "lowercase", deny_unknown_fields)]
pub(crate) enum LightSpec {
    Point {
        name: Option<String>,
        group: Option<String>,
        position: Vec3Spec,
        intensity: Vec3Spec,
    },
    Spot {
        name: Option<String>,
        group: Option<String>,
        position: Vec3Spec,
        direction: Vec3Spec,
        #[serde(default)]
        inner_angle_deg: f64,
        outer_angle_deg: f64,
        intensity: Vec3Spec,
    },
    Directional {
        name: Option<String>,
        group: Option<String>,
        direction: Vec3Spec,
        irradiance: Vec3Spec,
    },
    Sky {
        name: Option<String>,
        group: Option<String>,
        radiance: Vec3Spec,
        distribution: Option<String>,
    },
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct CameraSpec {
    pub(crate) position: Vec3Spec,
    pub(crate) target: Vec3Spec,
    pub(crate) up: Option<Vec3Spec>,
    pub(crate) fov_y_deg: Option<f64>,
    pub(crate) width: Option<u32>,
    pub(crate) height: Option<u32>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct MeshSpec {
    pub(crate) patch_size: Option<f64>,
    pub(crate) element_size: Option<f64>,
    pub(crate) elements: Option<u32>,
    pub(crate) smooth_angle_deg: Option<f64>,
    pub(crate) orientation: Option<String>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct SolverSpec {
    pub(crate) form_factors: Option<String>,
    pub(crate) quality: Option<String>,
    pub(crate) stop: Option<f64>,
    pub(crate) max_shots: Option<u64>,
    pub(crate) time_limit_s: Option<f64>,
    pub(crate) seed: Option<u64>,
    pub(crate) overshoot: Option<bool>,
    pub(crate) clusters: Option<bool>,
    pub(crate) refine_threshold: Option<f64>,
    pub(crate) refine_passes: Option<u32>,
    pub(crate) groups: Option<String>,
}
