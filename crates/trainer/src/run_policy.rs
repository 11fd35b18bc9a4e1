//! A trained run opened to play its policy: its configuration, its environment model and
//! the deterministic plain-Rust policy of one checkpoint (`trainer eval`, `export` and the
//! push test).

use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::{Context as _, Result};
use runspec::RunFolder;
use sim::EnvModel;

use crate::config::RunConfig;

/// A run folder's configuration and environment with one of its checkpoints.
pub struct RunPolicy {
    /// The run's configuration (its config.toml).
    pub cfg: RunConfig,
    /// That config.toml.
    pub config: PathBuf,
    /// The run's own environment model (training episodes).
    pub model: Arc<EnvModel>,
    /// The checkpoint's policy (deterministic: the Gaussian's mean).
    pub policy: policy::Policy,
    /// The checkpoint file.
    pub checkpoint: PathBuf,
}

/// The config.toml and checkpoint that `target` names: a run folder (its latest checkpoint)
/// or a checkpoint file inside `<run>/checkpoints/`.
fn locate(target: &Path) -> Result<(PathBuf, PathBuf)> {
    if target.is_dir() {
        let run = RunFolder::new(target);
        let ck = run.latest();
        anyhow::ensure!(
            ck.is_file(),
            "{}: no {} in this run folder",
            target.display(),
            ck.display()
        );
        return Ok((run.config(), ck));
    }
    anyhow::ensure!(
        target.is_file(),
        "{}: no such run folder or checkpoint",
        target.display()
    );
    let run = target
        .parent()
        .and_then(Path::parent)
        .context("a checkpoint must sit in <run>/checkpoints/")?;
    Ok((RunFolder::new(run).config(), target.to_path_buf()))
}

impl RunPolicy {
    /// Opens `target` (a run folder or a checkpoint in one) and checks that the policy fits
    /// the run's environment.
    pub fn open(target: &Path) -> Result<Self> {
        let (config, checkpoint) = locate(target)?;
        let cfg = RunConfig::load(&config)
            .with_context(|| format!("reading the run's {}", config.display()))?;
        let model = cfg.env_spec().build_model()?;
        let policy = policy::Policy::load(&checkpoint)?;
        anyhow::ensure!(
            policy.obs_dim() == model.obs_dim() && policy.act_dim() == model.act_dim(),
            "{}: a policy for {} observations and {} actions; this run's environment has {} and {}",
            checkpoint.display(),
            policy.obs_dim(),
            policy.act_dim(),
            model.obs_dim(),
            model.act_dim()
        );
        Ok(Self {
            cfg,
            config,
            model: Arc::new(model),
            policy,
            checkpoint,
        })
    }

    /// The run's model with `episode` in place of its training episodes.
    pub fn model_with(&self, episode: sim::EpisodeConfig) -> Result<Arc<EnvModel>> {
        Ok(Arc::new(self.model.with_episode(episode)?))
    }

    /// Actions for `rows` observations (`obs` row after row) into `out`, row after row.
    pub fn act_rows(&mut self, obs: &[f32], rows: usize, out: &mut [f32]) {
        let (d, a) = (self.policy.obs_dim(), self.policy.act_dim());
        for r in 0..rows {
            self.policy
                .act(&obs[r * d..(r + 1) * d], &mut out[r * a..(r + 1) * a]);
        }
    }
}
