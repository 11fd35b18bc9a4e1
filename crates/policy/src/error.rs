//! Errors of the policy crate.

use std::path::PathBuf;

/// Anything that can go wrong reading or writing a checkpoint.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The file could not be written (atomically: the old contents are left as they were).
    #[error(transparent)]
    Write(#[from] atomic_write::Error),
    /// The file is not a valid safetensors file.
    #[error("{path}: not a safetensors checkpoint: {message}")]
    Format {
        /// The file.
        path: PathBuf,
        /// What the safetensors reader said.
        message: String,
    },
    /// A tensor or metadata entry is missing or has the wrong shape or type.
    #[error("{path}: `{field}`: {message}")]
    Invalid {
        /// The file.
        path: PathBuf,
        /// The tensor or metadata key.
        field: String,
        /// What was expected.
        message: String,
    },
}

/// Result with [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;
