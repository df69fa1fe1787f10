//! Problems the loader worked around: each kind reported once, with a count.

use std::fmt;
use std::path::PathBuf;

use crate::SourceLocation;

/// Something the loader noticed and worked around. Each kind appears once per file with a
/// count and its first location, never once per face.
#[derive(Clone, Debug, PartialEq)]
pub enum Warning {
    /// An `mtllib` file could not be read; its materials became the default grey.
    MissingMtl {
        /// The MTL path as resolved.
        path: PathBuf,
        /// The `mtllib` line.
        at: SourceLocation,
        /// Why it could not be read.
        reason: String,
    },
    /// An `mtllib` names a file outside the scene's folder. It is read all the same.
    MtlOutsideSceneFolder {
        /// The MTL path as resolved.
        path: PathBuf,
        /// The `mtllib` line.
        at: SourceLocation,
    },
    /// An `mtllib` names a path that does not exist (an exporter's absolute or other folder's
    /// path); an MTL of that file name beside the OBJ was read instead.
    MtlFoundBeside {
        /// The path as the `mtllib` line gives it.
        named: String,
        /// The file read instead.
        path: PathBuf,
        /// The `mtllib` line.
        at: SourceLocation,
    },
    /// Faces used a material no MTL file defines; they got the default grey (ρ = 0.5).
    MissingMaterial {
        /// The material name after `usemtl`.
        name: String,
        /// How many faces used it.
        n_faces: usize,
        /// The first such face.
        first: SourceLocation,
    },
    /// Faces of zero area (collinear or repeated vertices) were dropped.
    ZeroAreaFaces {
        /// How many.
        n_faces: usize,
        /// The first one.
        first: SourceLocation,
    },
    /// Faces that repeat another face exactly (same vertices, same winding) were dropped: a
    /// duplicate would count its area and light twice.
    DuplicateFaces {
        /// How many.
        n_faces: usize,
        /// The first one.
        first: SourceLocation,
    },
    /// OBJ lines (`l`), points (`p`) and faces of fewer than three vertices have no area and
    /// were ignored.
    IgnoredLinesAndPoints {
        /// How many elements were ignored.
        count: usize,
        /// The first one.
        first: SourceLocation,
    },
    /// glTF primitives of points or lines have no area and were ignored.
    GltfIgnoredPrimitives {
        /// The glTF file.
        path: PathBuf,
        /// How many primitives.
        count: usize,
    },
    /// glTF materials whose baseColorFactor reaches 1 in some channel (exporters write 1, the
    /// format's default): that channel was read as [`MAX_REFLECTANCE`](crate::MAX_REFLECTANCE).
    GltfReflectanceClamped {
        /// The glTF file.
        path: PathBuf,
        /// How many materials.
        n_materials: usize,
        /// The first one's name.
        first: String,
    },
    /// glTF materials marked KHR_materials_unlit: their base colour was read as diffuse
    /// reflectance, as if they were lit.
    GltfUnlitAsDiffuse {
        /// The glTF file.
        path: PathBuf,
        /// How many materials.
        n_materials: usize,
    },
    /// KHR_lights_punctual lights with a `range`: it was ignored (the light falls off as 1/d²
    /// everywhere).
    GltfLightRangeIgnored {
        /// The glTF file.
        path: PathBuf,
        /// How many lights.
        n_lights: usize,
    },
    /// glTF cameras that were not used: orthographic ones (only perspective cameras are read).
    GltfOrthographicCameras {
        /// The glTF file.
        path: PathBuf,
        /// How many cameras.
        n_cameras: usize,
    },
    /// Textures (`map_Kd`, `map_Ke`, a JSON material's textures, a glTF file's images) that
    /// could not be read or decoded; their materials use the factor alone (`Kd`, `Ke`,
    /// baseColorFactor, emissiveFactor) as if untextured.
    MissingTextures {
        /// Each file as resolved, with why it could not be used. An image inside a glTF file (a
        /// data URI or a buffer view) is named by the file's path, `#` and the image's name or
        /// `image N`.
        files: Vec<(PathBuf, String)>,
        /// The material that named the first of them.
        first: SourceLocation,
    },
    /// MTL materials with a `Kd` channel of exactly 1 (exporters write `Kd 1 1 1` under a
    /// `map_Kd`, or for white): that channel was read as
    /// [`MAX_REFLECTANCE`](crate::MAX_REFLECTANCE).
    MtlReflectanceOfOne {
        /// The materials' names.
        materials: Vec<String>,
        /// The first one's definition.
        first: SourceLocation,
    },
    /// Materials whose reflectance times their texture's brightest texel reaches 1 in some
    /// channel: where it does, an element's reflectance is clamped to
    /// [`MAX_REFLECTANCE`](crate::MAX_REFLECTANCE).
    ReflectanceClamped {
        /// The materials' names.
        materials: Vec<String>,
        /// The first one's definition.
        first: SourceLocation,
    },
}

impl fmt::Display for Warning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Warning::MissingMtl { path, at, reason } => write!(
                f,
                "{at}: material library {} could not be read ({reason}); its faces use the default grey material",
                path.display()
            ),
            Warning::MtlOutsideSceneFolder { path, at } => write!(
                f,
                "{at}: material library {} is outside the scene's folder",
                path.display()
            ),
            Warning::MtlFoundBeside { named, path, at } => write!(
                f,
                "{at}: material library '{named}' does not exist; read {} beside the OBJ instead",
                path.display()
            ),
            Warning::MissingMaterial {
                name,
                n_faces,
                first,
            } => write!(
                f,
                "{first}: material '{name}' is not defined; {n_faces} face(s) use the default grey material"
            ),
            Warning::ZeroAreaFaces { n_faces, first } => write!(
                f,
                "{first}: dropped {n_faces} face(s) of zero area (first here)"
            ),
            Warning::DuplicateFaces { n_faces, first } => write!(
                f,
                "{first}: dropped {n_faces} face(s) that repeat another face exactly (first here)"
            ),
            Warning::IgnoredLinesAndPoints { count, first } => write!(
                f,
                "{first}: ignored {count} line(s), point(s) or face(s) with fewer than 3 vertices (first here)"
            ),
            Warning::GltfIgnoredPrimitives { path, count } => write!(
                f,
                "{}: ignored {count} primitive(s) of points or lines (they have no area)",
                path.display()
            ),
            Warning::GltfReflectanceClamped {
                path,
                n_materials,
                first,
            } => write!(
                f,
                "{}: {n_materials} material(s) (first '{first}') have a baseColorFactor of 1 or more; read as {} (a surface cannot reflect all the light it receives)",
                path.display(),
                crate::MAX_REFLECTANCE
            ),
            Warning::GltfUnlitAsDiffuse { path, n_materials } => write!(
                f,
                "{}: {n_materials} unlit material(s) (KHR_materials_unlit) read as diffuse reflectors of their base colour",
                path.display()
            ),
            Warning::GltfLightRangeIgnored { path, n_lights } => write!(
                f,
                "{}: ignored the range of {n_lights} light(s); they fall off as 1/d² at every distance",
                path.display()
            ),
            Warning::GltfOrthographicCameras { path, n_cameras } => write!(
                f,
                "{}: skipped {n_cameras} orthographic camera(s); only perspective cameras are read",
                path.display()
            ),
            Warning::MissingTextures { files, first } => {
                // A level exported without its textures names hundreds: the first few say enough.
                const SHOWN: usize = 5;
                let mut list: Vec<String> = files
                    .iter()
                    .take(SHOWN)
                    .map(|(path, reason)| format!("{} ({reason})", path.display()))
                    .collect();
                if files.len() > SHOWN {
                    list.push(format!("and {} more", files.len() - SHOWN));
                }
                write!(
                    f,
                    "{first}: {} texture(s) could not be read; their materials use the factor alone: {}",
                    files.len(),
                    list.join(", ")
                )
            }
            Warning::MtlReflectanceOfOne { materials, first } => write!(
                f,
                "{first}: Kd of 1 in material(s) {} read as {} (a surface cannot reflect all the light it receives)",
                quoted(materials),
                crate::MAX_REFLECTANCE
            ),
            Warning::ReflectanceClamped { materials, first } => write!(
                f,
                "{first}: reflectance times texture reaches 1 in material(s) {}; clamped to {} where it does",
                quoted(materials),
                crate::MAX_REFLECTANCE
            ),
        }
    }
}

/// Collects warnings by kind, so each kind is reported once with a count.
#[derive(Debug, Default)]
pub(crate) struct WarningLog {
    pub(crate) warnings: Vec<Warning>,
}

impl WarningLog {
    pub(crate) fn push(&mut self, w: Warning) {
        self.warnings.push(w);
    }

    pub(crate) fn zero_area(&mut self, at: &SourceLocation, n: usize) {
        for w in &mut self.warnings {
            if let Warning::ZeroAreaFaces { n_faces, first } = w
                && first.file == at.file
            {
                *n_faces += n;
                return;
            }
        }
        self.warnings.push(Warning::ZeroAreaFaces {
            n_faces: n,
            first: at.clone(),
        });
    }

    pub(crate) fn duplicate(&mut self, at: &SourceLocation) {
        for w in &mut self.warnings {
            if let Warning::DuplicateFaces { n_faces, first } = w
                && first.file == at.file
            {
                *n_faces += 1;
                return;
            }
        }
        self.warnings.push(Warning::DuplicateFaces {
            n_faces: 1,
            first: at.clone(),
        });
    }

    pub(crate) fn missing_material(&mut self, name: &str, at: &SourceLocation) {
        for w in &mut self.warnings {
            if let Warning::MissingMaterial {
                name: existing,
                n_faces,
                ..
            } = w
                && existing == name
            {
                *n_faces += 1;
                return;
            }
        }
        self.warnings.push(Warning::MissingMaterial {
            name: name.to_owned(),
            n_faces: 1,
            first: at.clone(),
        });
    }
}

/// `names` quoted and joined by commas: `'a', 'b'`.
fn quoted(names: &[String]) -> String {
    names
        .iter()
        .map(|m| format!("'{m}'"))
        .collect::<Vec<_>>()
        .join(", ")
}
