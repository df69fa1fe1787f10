//! The solver's error type.

/// Why a solve could not start or continue.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The scene is not valid ([`radiosity_scene::Scene::validate`]).
    #[error(transparent)]
    Scene(#[from] radiosity_scene::Error),
    /// Meshing the scene failed.
    #[error(transparent)]
    Mesh(#[from] radiosity_mesh::Error),
    /// The form-factor pass failed.
    #[error(transparent)]
    FormFactor(#[from] radiosity_formfactor::Error),
    /// The settings are inconsistent.
    #[error("invalid solver setting: {0}")]
    Settings(String),
}

/// The crate's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;
