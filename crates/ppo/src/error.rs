//! Errors of the ppo crate.

/// Anything that can go wrong in training.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A configuration value is out of range; `field` names the key.
    #[error("invalid ppo configuration: `{field}`: {message}")]
    Config {
        /// The key, as in run.toml (e.g. `ppo.minibatch`).
        field: String,
        /// What was expected.
        message: String,
    },
    /// libtorch reported an error.
    #[error("libtorch: {0}")]
    Torch(#[from] tch::TchError),
    /// The device asked for is not available.
    #[error("{0}")]
    Device(String),
    /// A checkpoint or training state could not be read or written.
    #[error(transparent)]
    Policy(#[from] policy::Error),
    /// A training-state file does not fit this agent.
    #[error("{path}: {message}")]
    State {
        /// The file.
        path: String,
        /// What does not fit.
        message: String,
    },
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
