//! Errors of the sim crate.

/// Anything that can go wrong while building a simulated character or an environment.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A configuration value is out of range or inconsistent; `field` names the key.
    #[error("invalid sim configuration: `{field}`: {message}")]
    Config {
        /// The offending key, as written in run.toml (for example `sim.sim_hz`).
        field: String,
        /// What was expected.
        message: String,
    },
    /// The character and the clip (or a body override) do not fit together.
    #[error("{0}")]
    Mismatch(String),
    /// An error of the motion crate (character or clip).
    #[error(transparent)]
    Motion(#[from] motion::Error),
}

impl Error {
    /// A configuration error for `field`.
    pub fn config(field: impl Into<String>, message: impl Into<String>) -> Self {
        Self::Config {
            field: field.into(),
            message: message.into(),
        }
    }
}

/// Result with [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;
