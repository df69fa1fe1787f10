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

/// The crate's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;
