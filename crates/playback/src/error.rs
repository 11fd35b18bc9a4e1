//! Errors of opening and playing a trained run.

use std::path::PathBuf;

/// What can go wrong opening a run, or playing or measuring its policy.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The path is not a run folder, or not a checkpoint inside one.
    #[error("{}: {msg}", path.display())]
    Target {
        /// The path given.
        path: PathBuf,
        /// What it lacks.
        msg: String,
    },
    /// The run's config.toml could not be read or does not make an environment.
    #[error(transparent)]
    Spec(#[from] runspec::Error),
    /// The checkpoint could not be read.
    #[error(transparent)]
    Policy(#[from] policy::Error),
    /// The checkpoint does not fit the run's environment (sizes, or another character).
    #[error("{}: {msg}", checkpoint.display())]
    Mismatch {
        /// The checkpoint.
        checkpoint: PathBuf,
        /// What differs.
        msg: String,
    },
    /// An environment could not be built or set up (`what` says which).
    #[error("{what}: {source}")]
    Env {
        /// Which environment, e.g. "building test environment 3".
        what: String,
        /// The simulation's error.
        source: sim::Error,
    },
    /// The clip could not be measured.
    #[error("{what}: {source}")]
    Motion {
        /// What was being measured.
        what: &'static str,
        /// The motion crate's error.
        source: motion::Error,
    },
    /// An argument is out of range; `arg` names it as the command line spells it.
    #[error("{arg}: {msg}")]
    Arg {
        /// The argument, e.g. `--push-phases`.
        arg: String,
        /// What was expected.
        msg: String,
    },
}

impl Error {
    /// An argument error for `arg`.
    pub fn arg(arg: impl Into<String>, msg: impl Into<String>) -> Self {
        Self::Arg {
            arg: arg.into(),
            msg: msg.into(),
        }
    }

    /// An environment error: `what` failed with `source`.
    pub fn env(what: impl Into<String>, source: sim::Error) -> Self {
        Self::Env {
            what: what.into(),
            source,
        }
    }
}

impl From<sim::Error> for Error {
    fn from(source: sim::Error) -> Self {
        Self::env("setting up the environment", source)
    }
}

/// Result with [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;
