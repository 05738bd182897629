//! The crate's error type.

/// Errors of this crate.
#[derive(Debug, thiserror::Error)]
pub enum OcpError {
    /// The problem cannot be posed (bad duration, start inside an obstacle, …).
    #[error("invalid problem: {0}")]
    Invalid(String),
    /// The solver could not be set up.
    #[error("solver setup failed: {0}")]
    Setup(String),
    /// [`crate::Transcription::update`] cannot keep the structure: rebuild.
    #[error("problem structure changed: {0}")]
    StructureChanged(String),
}
