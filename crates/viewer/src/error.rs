//! The viewer's errors: every one names the file and what was expected, and the app shows
//! it as a message instead of crashing.

use std::path::PathBuf;

/// What can go wrong opening runs, checkpoints and clips, or drawing.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The run file or its environment (character, clip, settings).
    #[error(transparent)]
    Run(#[from] runspec::Error),
    /// A checkpoint that is missing or malformed.
    #[error(transparent)]
    Policy(#[from] policy::Error),
    /// The environment could not be built.
    #[error(transparent)]
    Sim(#[from] sim::Error),
    /// A run folder or checkpoint that cannot be opened, or a checkpoint and an environment
    /// that do not belong together.
    #[error(transparent)]
    Playback(#[from] playback::Error),
    /// A path that is neither what was asked for nor readable.
    #[error("{}: {msg}", path.display())]
    Path {
        /// The path.
        path: PathBuf,
        /// What was expected.
        msg: String,
    },
    /// Writing an output file.
    #[error("{}: cannot write: {msg}", path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// The reason.
        msg: String,
    },
    /// The GPU side.
    #[error(transparent)]
    Gpu(#[from] crate::gpu::GpuError),
}

/// Result with [`Error`].
pub type Result<T> = std::result::Result<T, Error>;
