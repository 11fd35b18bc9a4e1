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
    /// A loss, gradient, weight or observation became NaN or infinite: training stops
    /// here, before anything of it is saved.
    #[error("{what} is not finite{}", if at.is_empty() { String::new() } else { format!(" ({at})") })]
    NonFinite {
        /// What, e.g. "the critic loss (NaN)".
        what: String,
        /// Where, e.g. "pass 2, minibatch 5"; empty when not known.
        at: String,
    },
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
    /// The error with `place` added to where it happened (for [`Error::NonFinite`]; other
    /// errors are returned as they are).
    pub fn at(self, place: &str) -> Self {
        match self {
            Self::NonFinite { what, at } => Self::NonFinite {
                what,
                at: if at.is_empty() {
                    place.to_owned()
                } else {
                    format!("{place}, {at}")
                },
            },
            other => other,
        }
    }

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
