//! Errors of run-file reading.

use std::path::PathBuf;

/// What can go wrong reading a run file or building its environment.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The file could not be read.
    #[error("{}: cannot read: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// The file is not a run file (TOML syntax, a wrong type, an unknown key).
    #[error("{}: {msg}", path.display())]
    Parse {
        /// The file.
        path: PathBuf,
        /// What is wrong, with the line and key as the TOML parser reports them.
        msg: String,
    },
    /// The character or clip could not be loaded.
    #[error("{what} {}: {source}", path.display())]
    Motion {
        /// "character" or "motion clip".
        what: &'static str,
        /// The file.
        path: PathBuf,
        /// The loader's error.
        source: motion::Error,
    },
    /// A section's value is out of range (`[sim]`, `[episode]`).
    #[error("{}: {source}", path.display())]
    Invalid {
        /// The file.
        path: PathBuf,
        /// What is wrong, naming the field.
        source: sim::Error,
    },
    /// The sections do not make an environment (bad values, a clip for another character).
    #[error(transparent)]
    Sim(#[from] sim::Error),
}

/// Result with [`Error`].
pub type Result<T> = std::result::Result<T, Error>;
