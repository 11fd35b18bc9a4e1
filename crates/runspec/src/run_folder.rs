//! The run folder, `runs/<name>/`, as a type: every file the trainer writes there and the
//! viewer, `trainer eval` and `trainer plot` read. No other crate spells these names.
//!
//! - `config.toml`: the resolved configuration, paths stored so that the folder stays valid
//!   when moved ([`crate::paths::portable`]);
//! - `metrics.jsonl`: one [`crate::MetricsRow`] per iteration, each line written in one write;
//! - `checkpoints/`: `latest.safetensors`, `best.safetensors`, `iter_NNNNNN.safetensors`,
//!   `samples_N.safetensors` (policy checkpoints);
//! - `state/agent.pt` (everything `--resume` needs) and `state/trainer.json` (its trainer
//!   part again, for people and scripts).

use std::path::{Path, PathBuf};

/// A run folder.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RunFolder {
    /// The folder.
    pub root: PathBuf,
}

impl RunFolder {
    /// The run folder at `root`.
    pub fn new(root: impl Into<PathBuf>) -> Self {
        Self { root: root.into() }
    }

    /// `config.toml`.
    pub fn config(&self) -> PathBuf {
        self.root.join("config.toml")
    }

    /// `metrics.jsonl`.
    pub fn metrics(&self) -> PathBuf {
        self.root.join("metrics.jsonl")
    }

    /// `metrics.bad.jsonl`: the metrics lines a resume found unreadable (a torn last line
    /// of a killed write, a hand edit), moved aside so that no byte is lost.
    pub fn metrics_bad(&self) -> PathBuf {
        self.root.join("metrics.bad.jsonl")
    }

    /// `checkpoints/`.
    pub fn checkpoints(&self) -> PathBuf {
        self.root.join("checkpoints")
    }

    /// `checkpoints/<name>`.
    pub fn checkpoint(&self, name: &str) -> PathBuf {
        self.checkpoints().join(name)
    }

    /// The latest policy checkpoint, `checkpoints/latest.safetensors`.
    pub fn latest(&self) -> PathBuf {
        self.checkpoint(LATEST)
    }

    /// `state/`.
    pub fn state(&self) -> PathBuf {
        self.root.join("state")
    }

    /// `state/agent.pt`: the agent and the trainer's counters, what `--resume` reads.
    pub fn agent_state(&self) -> PathBuf {
        self.state().join("agent.pt")
    }

    /// `state/trainer.json`.
    pub fn trainer_state(&self) -> PathBuf {
        self.state().join("trainer.json")
    }

    /// Whether `path` looks like a run folder (it holds a config.toml).
    pub fn is_run_folder(path: &Path) -> bool {
        path.join("config.toml").is_file()
    }
}

/// The latest checkpoint's file name.
pub const LATEST: &str = "latest.safetensors";
/// The best (by test return) checkpoint's file name.
pub const BEST: &str = "best.safetensors";

/// The periodic checkpoint of `iteration`: `iter_NNNNNN.safetensors`.
pub fn iteration_checkpoint(iteration: u64) -> String {
    format!("iter_{iteration:06}.safetensors")
}

/// The checkpoint kept at the first iteration that reaches `samples`:
/// `samples_N.safetensors`.
pub fn samples_checkpoint(samples: u64) -> String {
    format!("samples_{samples}.safetensors")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_files_of_a_run_folder() {
        let r = RunFolder::new("runs/walk");
        assert_eq!(r.config(), Path::new("runs/walk/config.toml"));
        assert_eq!(r.metrics(), Path::new("runs/walk/metrics.jsonl"));
        assert_eq!(
            r.latest(),
            Path::new("runs/walk/checkpoints/latest.safetensors")
        );
        assert_eq!(r.agent_state(), Path::new("runs/walk/state/agent.pt"));
        assert_eq!(r.trainer_state(), Path::new("runs/walk/state/trainer.json"));
        assert_eq!(iteration_checkpoint(42), "iter_000042.safetensors");
        assert_eq!(samples_checkpoint(2_200_000), "samples_2200000.safetensors");
    }
}
