//! The scene crate's error type: every variant names the file, line, object or value at fault.

use std::path::PathBuf;

use crate::SourceLocation;

/// Why a scene could not be loaded.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A file could not be read.
    #[error("cannot read {}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// A directory was given where a file is needed.
    #[error("{} is a directory, not a scene file", path.display())]
    NotAFile {
        /// The path.
        path: PathBuf,
    },
    /// The scene's extension is none of `.json`, `.obj`, `.gltf` and `.glb`.
    #[error("{}: unknown scene format (expected a .json scene, an .obj file or a .gltf/.glb file)", path.display())]
    UnknownFormat {
        /// The path.
        path: PathBuf,
    },
    /// The file is not text (a NUL byte or invalid UTF-8).
    #[error("{at}: not a text file (binary data or invalid UTF-8)")]
    NotText {
        /// The first offending line.
        at: SourceLocation,
    },
    /// The JSON is malformed or does not fit the scene format (unknown key, wrong type).
    #[error("{}:{line}:{column}: {message}", path.display())]
    Json {
        /// The JSON file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What serde_json found.
        message: String,
    },
    /// An OBJ or MTL line could not be parsed.
    #[error("{at}: {message}")]
    Syntax {
        /// The line.
        at: SourceLocation,
        /// What is wrong with it.
        message: String,
    },
    /// A face refers to a vertex or normal that does not exist.
    #[error("{at}: {kind} index {index} is out of range (the file has {count} so far)")]
    IndexOutOfRange {
        /// The face's line.
        at: SourceLocation,
        /// `vertex`, `texture coordinate` or `normal`.
        kind: &'static str,
        /// The index as written.
        index: i64,
        /// How many of that kind were defined before the face.
        count: usize,
    },
    /// A coordinate is NaN, infinite, or too large for single precision.
    #[error("{at}: object '{object}', face {face}: coordinate {value} is not a finite number")]
    NonFiniteCoordinate {
        /// The face's location.
        at: SourceLocation,
        /// The object's name.
        object: String,
        /// 0-based face index in the object, as written in the file.
        face: usize,
        /// The offending value.
        value: String,
    },
    /// A value is outside its allowed range.
    #[error("{at}: {what} = {value} is invalid: {expected}")]
    InvalidValue {
        /// Where the value was given.
        at: SourceLocation,
        /// What the value is: a JSON path (`materials.red.reflectance[0]`) or a material field.
        what: String,
        /// The value as given.
        value: String,
        /// The allowed range or form.
        expected: String,
    },
    /// A name refers to something the scene does not define.
    #[error("{at}: {what} '{name}' is not defined{hint}")]
    Undefined {
        /// Where the reference is.
        at: SourceLocation,
        /// What kind of thing (`material`).
        what: &'static str,
        /// The name.
        name: String,
        /// Known names, as `" (known: a, b)"`, or empty.
        hint: String,
    },
    /// A polygon names a material id the scene does not have.
    #[error(
        "{at}: object '{object}', face {face}: material id {id} is out of range (the scene has {n_materials} materials)"
    )]
    UnknownMaterial {
        /// The polygon's location.
        at: SourceLocation,
        /// The object's name.
        object: String,
        /// 0-based face index in the object.
        face: usize,
        /// The id given.
        id: u32,
        /// How many materials there are.
        n_materials: usize,
    },
    /// The scene file is well formed but describes something inconsistent.
    #[error("{at}: {message}")]
    Invalid {
        /// Where.
        at: SourceLocation,
        /// What is wrong.
        message: String,
    },
    /// No polygon with area remains.
    #[error("{}: the scene is empty (no polygon with area)", path.display())]
    EmptyScene {
        /// The scene file.
        path: PathBuf,
    },
    /// No surface emits and there is no light: the solution would be black.
    #[error(
        "{}: nothing emits light (no material with emission on any face, and no point, spot or directional light)",
        path.display()
    )]
    NoEmitter {
        /// The scene file.
        path: PathBuf,
    },
    /// The camera cannot form an image.
    #[error("{at}: camera: {message}")]
    Camera {
        /// Where the camera is defined.
        at: SourceLocation,
        /// What is wrong.
        message: String,
    },
    /// A glTF file is malformed: not glTF, truncated, a buffer missing, an accessor that does
    /// not fit its buffer or does not hold what its attribute needs, an index out of range.
    #[error("{}: {message}", path.display())]
    Gltf {
        /// The glTF file.
        path: PathBuf,
        /// What is wrong, naming the mesh, primitive, accessor or buffer by index.
        message: String,
    },
    /// A glTF file requires an extension this loader does not read (compressed geometry such
    /// as `KHR_draco_mesh_compression`, `EXT_meshopt_compression`, ...).
    #[error(
        "{}: requires the glTF extension {extension}, which this loader does not support{hint}",
        path.display()
    )]
    UnsupportedGltfExtension {
        /// The glTF file.
        path: PathBuf,
        /// The extension's name, as `extensionsRequired` gives it.
        extension: String,
        /// What to do instead, as `" (…)"`, or empty.
        hint: String,
    },
}

/// The crate's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;
