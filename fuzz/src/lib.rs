//! Shared pieces of the fuzz targets: a scratch folder per process, splitting one input into
//! several files, the invariants every loaded scene and every solver step must keep, and the
//! tiny structured scenes of the `pipeline` target.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use arbitrary::Arbitrary;
use glam::Vec3;
use radiosity_scene::Scene;

/// Separates the OBJ text from the MTL text in one fuzz input (`obj_loader`, `json_loader`).
pub const MTL_SEPARATOR: &[u8] = b"\n%%MTL%%\n";
/// Separates the JSON text from the OBJ text in one `json_loader` input.
pub const OBJ_SEPARATOR: &[u8] = b"\n%%OBJ%%\n";

/// A folder of this process's own under the system temporary folder, created once. Each
/// target writes the same few file names into it on every run, so it never grows.
pub fn scratch(target: &str) -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir =
            std::env::temp_dir().join(format!("radiosity-fuzz-{target}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("create the scratch folder");
        dir
    })
}

/// `data` up to the first `separator`, and what follows it (if there is a separator).
pub fn split_once<'a>(data: &'a [u8], separator: &[u8]) -> (&'a [u8], Option<&'a [u8]>) {
    match data.windows(separator.len()).position(|w| w == separator) {
        Some(i) => (&data[..i], Some(&data[i + separator.len()..])),
        None => (data, None),
    }
}

/// Writes `contents` to `path`, or removes `path` when there are none, so that no file of an
/// earlier run is read by this one.
pub fn put(path: &Path, contents: Option<&[u8]>) {
    match contents {
        Some(bytes) => std::fs::write(path, bytes).expect("write a scratch file"),
        None => {
            let _ = std::fs::remove_file(path);
        }
    }
}

/// The invariants of a loaded [`Scene`], as [`Scene::validate`] checks them (at least three
/// finite vertices per polygon, planar, convex, positive area, valid material ids, materials,
/// lights and camera in range, something emits): whatever a loader accepts must pass.
pub fn check_scene(scene: &Scene) {
    if let Err(e) = scene.validate() {
        panic!("a loaded scene fails Scene::validate: {e}");
    }
}

/// The invariants of a solver after every step: the power books balance within 1e-6 of the
/// emitted power, and every radiosity is finite and ≥ 0. Returns what is wrong, so that the
/// caller can add the scene to the message.
pub fn check_solver(solver: &radiosity_solve::Solver) -> Result<(), String> {
    let energy = solver.energy();
    let imbalance = energy.imbalance();
    if imbalance.is_nan() || imbalance >= 1e-6 {
        return Err(format!("energy imbalance {imbalance:e}: {energy:?}"));
    }
    for (k, b) in solver.radiosity().iter().enumerate() {
        if !b.is_finite() {
            return Err(format!("leaf {k} radiosity {b}"));
        }
        if b.min_element() < 0.0 {
            return Err(format!("leaf {k} radiosity {b} < 0"));
        }
    }
    Ok(())
}

/// A tiny scene for the `pipeline` target, decoded from fuzz bytes with every number bounded:
/// an optional closed room, a few polygons, three materials, an optional light and the
/// settings of a short solve.
#[derive(Debug, Arbitrary)]
pub struct TinyScene {
    /// A closed box facing inwards, extents 1..=16 units (before `scale_exp`).
    pub room: Option<TinyRoom>,
    /// Up to six polygons of three to six corners, coordinates in [−16, 16).
    pub polygons: Vec<TinyPolygon>,
    /// Materials the room and polygons pick from.
    pub materials: [TinyMaterial; 3],
    /// One non-surface light.
    pub light: Option<TinyLight>,
    /// All lengths × 10^(scale_exp mod 7 − 3).
    pub scale_exp: u8,
    /// Form-factor method (mod 3) and quality preset (/ 3 mod 2: draft or default; `high`
    /// takes seconds per input and finds nothing the others do not).
    pub method: u8,
    /// Element target, 4 + elements mod 120.
    pub elements: u8,
    /// Steps to take, 1 + shots mod 8.
    pub shots: u8,
    /// Overshooting.
    pub overshoot: bool,
    /// Adaptive refinement threshold (n + 1) / 64, if any.
    pub refine: Option<u8>,
    /// Solver seed.
    pub seed: u8,
    /// Output format (glb, ply binary, ply ascii, obj), boundary rule and ambient term.
    pub output: u8,
    /// Camera position and target, coordinates as polygons'.
    pub camera: ([i8; 3], [i8; 3]),
}

/// A closed axis-aligned box.
#[derive(Debug, Arbitrary)]
pub struct TinyRoom {
    /// Extents, 1 + e mod 16 each.
    pub extent: [u8; 3],
    /// Material of each face.
    pub materials: [u8; 6],
}

/// A polygon of the tiny scene.
#[derive(Debug, Arbitrary)]
pub struct TinyPolygon {
    /// Corners, coordinate / 8.
    pub vertices: Vec<[i8; 3]>,
    /// Material index mod 3.
    pub material: u8,
}

/// A material of the tiny scene.
#[derive(Debug, Arbitrary)]
pub struct TinyMaterial {
    /// Reflectance r / 256 per channel, in [0, 1).
    pub reflectance: [u8; 3],
    /// Emitted radiance e / 16 per channel.
    pub emission: [u8; 3],
    /// Two-sided.
    pub two_sided: bool,
}

/// A light of the tiny scene.
#[derive(Debug, Arbitrary)]
pub enum TinyLight {
    /// A point light.
    Point {
        /// Position, coordinate / 8.
        position: [i8; 3],
        /// Intensity, value / 4.
        intensity: [u8; 3],
    },
    /// A spot light.
    Spot {
        /// Position, coordinate / 8.
        position: [i8; 3],
        /// Axis.
        direction: [i8; 3],
        /// Inner and outer half-angles, degrees.
        angles: (u8, u8),
        /// Intensity, value / 4.
        intensity: [u8; 3],
    },
    /// A directional light.
    Directional {
        /// Direction of travel.
        direction: [i8; 3],
        /// Irradiance, value / 4.
        irradiance: [u8; 3],
    },
}

fn vec3(v: Vec3) -> String {
    format!("[{:?}, {:?}, {:?}]", v.x, v.y, v.z)
}

fn point(p: [i8; 3], scale: f32) -> Vec3 {
    Vec3::new(f32::from(p[0]), f32::from(p[1]), f32::from(p[2])) / 8.0 * scale
}

fn colour(c: [u8; 3], divisor: f32) -> Vec3 {
    Vec3::new(f32::from(c[0]), f32::from(c[1]), f32::from(c[2])) / divisor
}

impl TinyScene {
    /// The scale factor of every length.
    pub fn scale(&self) -> f32 {
        10f32.powi(i32::from(self.scale_exp % 7) - 3)
    }

    /// The scene as JSON text, so that it passes the loader's validation like any user's file.
    pub fn to_json(&self) -> String {
        let s = self.scale();
        let mut json = String::from("{\n\"materials\": {");
        for (m, material) in self.materials.iter().enumerate() {
            let _ = write!(
                json,
                "{}\"m{m}\": {{\"reflectance\": {}, \"emission\": {}, \"two_sided\": {}}}",
                if m > 0 { ", " } else { "" },
                vec3(colour(material.reflectance, 256.0)),
                vec3(colour(material.emission, 16.0)),
                material.two_sided
            );
        }
        json.push_str("},\n\"objects\": [");
        let mut objects: Vec<String> = Vec::new();
        if let Some(room) = &self.room {
            let e = Vec3::new(
                f32::from(1 + room.extent[0] % 16),
                f32::from(1 + room.extent[1] % 16),
                f32::from(1 + room.extent[2] % 16),
            ) * s;
            // Faces wound counter-clockwise seen from inside: −y, +y, −x, +x, −z, +z.
            let c = |x: f32, y: f32, z: f32| Vec3::new(x * e.x, y * e.y, z * e.z);
            let faces = [
                [c(0., 0., 0.), c(0., 0., 1.), c(1., 0., 1.), c(1., 0., 0.)],
                [c(0., 1., 0.), c(1., 1., 0.), c(1., 1., 1.), c(0., 1., 1.)],
                [c(0., 0., 0.), c(0., 1., 0.), c(0., 1., 1.), c(0., 0., 1.)],
                [c(1., 0., 0.), c(1., 0., 1.), c(1., 1., 1.), c(1., 1., 0.)],
                [c(0., 0., 0.), c(1., 0., 0.), c(1., 1., 0.), c(0., 1., 0.)],
                [c(0., 0., 1.), c(0., 1., 1.), c(1., 1., 1.), c(1., 0., 1.)],
            ];
            for (f, face) in faces.iter().enumerate() {
                let corners: Vec<String> = face.iter().map(|p| vec3(*p)).collect();
                objects.push(format!(
                    "{{\"name\": \"wall{f}\", \"material\": \"m{}\", \"polygons\": [[{}]]}}",
                    room.materials[f] % 3,
                    corners.join(", ")
                ));
            }
        }
        for (k, polygon) in self.polygons.iter().take(6).enumerate() {
            let corners: Vec<String> = polygon
                .vertices
                .iter()
                .take(6)
                .map(|p| vec3(point(*p, s)))
                .collect();
            objects.push(format!(
                "{{\"name\": \"p{k}\", \"material\": \"m{}\", \"polygons\": [[{}]]}}",
                polygon.material % 3,
                corners.join(", ")
            ));
        }
        json.push_str(&objects.join(",\n"));
        json.push_str("],\n\"lights\": [");
        match &self.light {
            None => {}
            Some(TinyLight::Point {
                position,
                intensity,
            }) => {
                let _ = write!(
                    json,
                    "{{\"type\": \"point\", \"position\": {}, \"intensity\": {}}}",
                    vec3(point(*position, s)),
                    vec3(colour(*intensity, 4.0) * s * s)
                );
            }
            Some(TinyLight::Spot {
                position,
                direction,
                angles,
                intensity,
            }) => {
                let _ = write!(
                    json,
                    "{{\"type\": \"spot\", \"position\": {}, \"direction\": {}, \
                     \"inner_angle_deg\": {}, \"outer_angle_deg\": {}, \"intensity\": {}}}",
                    vec3(point(*position, s)),
                    vec3(point(*direction, 1.0)),
                    angles.0 % 181,
                    angles.1 % 181,
                    vec3(colour(*intensity, 4.0) * s * s)
                );
            }
            Some(TinyLight::Directional {
                direction,
                irradiance,
            }) => {
                let _ = write!(
                    json,
                    "{{\"type\": \"directional\", \"direction\": {}, \"irradiance\": {}}}",
                    vec3(point(*direction, 1.0)),
                    vec3(colour(*irradiance, 4.0))
                );
            }
        }
        let methods = ["raycast", "hemicube", "analytic"];
        let qualities = ["draft", "default"];
        let _ = write!(
            json,
            "],\n\"camera\": {{\"position\": {}, \"target\": {}, \"width\": 12, \"height\": 9}},\n\
             \"mesh\": {{\"elements\": {}}},\n\
             \"solver\": {{\"form_factors\": \"{}\", \"quality\": \"{}\", \"overshoot\": {}, \"seed\": {}{}}}\n}}\n",
            vec3(point(self.camera.0, s)),
            vec3(point(self.camera.1, s)),
            4 + u32::from(self.elements % 120),
            methods[usize::from(self.method % 3)],
            qualities[usize::from(self.method / 3 % 2)],
            self.overshoot,
            self.seed,
            match self.refine {
                Some(t) => format!(", \"refine_threshold\": {:?}", (f64::from(t) + 1.0) / 64.0),
                None => String::new(),
            }
        );
        json
    }
}
