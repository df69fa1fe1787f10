//! The display crate's error type.

use std::path::PathBuf;

/// Why an output could not be made or written.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// Writing a file failed; nothing was left at `path`.
    #[error("cannot write {}: {source}", path.display())]
    Io {
        /// The output file.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// Encoding an image failed; nothing was left at `path`.
    #[error("cannot encode {}: {message}", path.display())]
    Encode {
        /// The output file.
        path: PathBuf,
        /// The encoder's reason.
        message: String,
    },
    /// The output's extension names no format this crate writes.
    #[error("{}: unknown {what} format (expected {})", path.display(), dotted(expected))]
    UnknownFormat {
        /// The output file.
        path: PathBuf,
        /// What was to be written ("bake", "image").
        what: &'static str,
        /// The extensions that are understood, without their dots.
        expected: &'static [&'static str],
    },
    /// The data does not fit the format (for example more vertices than its indices address).
    #[error("{}: {message}", path.display())]
    TooLarge {
        /// The output file.
        path: PathBuf,
        /// What does not fit.
        message: String,
    },
    /// An image would need more memory than allowed (or more samples than 32-bit indices
    /// count); nothing was allocated.
    #[error(
        "rendering {width}×{height} pixels at {supersampling}×{supersampling} samples each \
         needs {samples} samples and about {bytes} bytes, more than the limit of {limit} \
         bytes{}; use a smaller image or less supersampling",
        if *samples > u128::from(u32::MAX) { " (and more than 32-bit indices count)" } else { "" }
    )]
    ImageTooLarge {
        /// Image width, pixels.
        width: u32,
        /// Image height, pixels.
        height: u32,
        /// Samples per pixel along each axis.
        supersampling: u32,
        /// Samples in all.
        samples: u128,
        /// Estimated bytes for the samples and the image.
        bytes: u128,
        /// The memory limit in force, bytes.
        limit: u64,
    },
    /// Lightmap atlases would need more memory than allowed; nothing was allocated.
    #[error(
        "lightmaps of {texels} texels in all need about {bytes} bytes while they are made, more \
         than the limit of {limit} bytes; use a smaller --lightmap or --lightmap-texel"
    )]
    LightmapTooLarge {
        /// Texels over every atlas.
        texels: u128,
        /// Estimated bytes.
        bytes: u128,
        /// The memory limit in force, bytes.
        limit: u64,
    },
    /// Values that do not belong together: pixels that do not fill an image's size, a
    /// radiosity per leaf of another mesh, a scene that is not the solver's.
    #[error("{0}")]
    Mismatch(String),
    /// Reading an input file failed.
    #[error("cannot read {}: {source}", path.display())]
    Read {
        /// The input file.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// A file to relight is not a `.glb` or `.ply` written by `bake`, or not one it can read.
    #[error("{}: not a bake radiosity can relight ({reason})", path.display())]
    NotABake {
        /// The input file.
        path: PathBuf,
        /// What is missing or wrong.
        reason: String,
    },
    /// A bake to relight has no light groups (layers exist only with two groups or more).
    #[error(
        "{}: the bake has no light groups to relight (layers are baked when the scene has two \
         or more groups: lights or emissive materials with different names or \"group\"s)",
        path.display()
    )]
    NoLayers {
        /// The input file.
        path: PathBuf,
    },
    /// A scale names a group the bake does not have.
    #[error("{}: no light group {group:?} in the bake (its groups: {})", path.display(), quoted(known))]
    UnknownGroup {
        /// The input file.
        path: PathBuf,
        /// The name asked for.
        group: String,
        /// The bake's groups, in layer order.
        known: Vec<String>,
    },
    /// A relight scale that is not a finite number ≥ 0 (or three of them).
    #[error("bad scale {value:?} in {origin}: {reason}")]
    BadScale {
        /// Where it came from: `--set` or the scales file.
        origin: String,
        /// The value as given.
        value: String,
        /// What is wrong with it.
        reason: &'static str,
    },
    /// The camera cannot form an image.
    #[error(transparent)]
    Scene(#[from] radiosity_scene::Error),
}

/// `["glb", "ply"]` as ".glb, .ply".
fn dotted(extensions: &[&str]) -> String {
    extensions
        .iter()
        .map(|e| format!(".{e}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// `["a", "b"]` as `"a", "b"`.
fn quoted(names: &[String]) -> String {
    names
        .iter()
        .map(|n| format!("{n:?}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The crate's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;
