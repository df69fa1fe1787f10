//! The display crate's error type.

use std::path::PathBuf;

/// Why an output could not be written.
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
    #[error("{}: unknown output format (expected {expected})", path.display())]
    UnknownFormat {
        /// The output file.
        path: PathBuf,
        /// The extensions that are understood.
        expected: &'static str,
    },
    /// The data does not fit the format (for example more vertices than its indices address).
    #[error("{}: {message}", path.display())]
    TooLarge {
        /// The output file.
        path: PathBuf,
        /// What does not fit.
        message: String,
    },
}

/// The crate's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;
