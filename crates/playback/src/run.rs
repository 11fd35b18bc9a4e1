//! A trained run opened to play its policy: its environment sections and test protocol (from
//! its config.toml), its environment model and the deterministic plain-Rust policy of one
//! checkpoint.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use runspec::{EnvSpec, TestProtocol};
use sim::EnvModel;

use crate::error::{Error, Result};
use crate::target::RunTarget;

/// A run folder's environment and test protocol with one of its checkpoints.
pub struct TrainedRun {
    /// Where it is: the run folder, its config.toml and the checkpoint.
    pub target: RunTarget,
    /// The run's environment sections (paths resolved).
    pub spec: EnvSpec,
    /// The run's test protocol (`[train] test_episodes`, `test_episode_secs`).
    pub test: TestProtocol,
    /// The run's own environment model (training episodes).
    pub model: Arc<EnvModel>,
    /// The checkpoint's policy (deterministic: the Gaussian's mean).
    pub policy: policy::Policy,
}

impl TrainedRun {
    /// Opens `path` (a run folder or a checkpoint in one, as [`RunTarget::locate`]) and
    /// checks that the policy fits the run's environment.
    pub fn open(path: &Path) -> Result<Self> {
        let target = RunTarget::locate(path)?;
        let spec = EnvSpec::load_run_file(&target.config)?;
        let test = TestProtocol::load_run_file(&target.config)?;
        let model = spec.build_model()?;
        let policy = policy::Policy::load(&target.checkpoint)?;
        check_fits(&policy, &model, &target.checkpoint)?;
        Ok(Self {
            target,
            spec,
            test,
            model: Arc::new(model),
            policy,
        })
    }

    /// The checkpoint file.
    pub fn checkpoint(&self) -> &Path {
        &self.target.checkpoint
    }

    /// The run's config.toml.
    pub fn config(&self) -> &PathBuf {
        &self.target.config
    }

    /// The run's model with `episode` in place of its training episodes.
    pub fn model_with(&self, episode: sim::EpisodeConfig) -> Result<Arc<EnvModel>> {
        Ok(Arc::new(self.model.with_episode(episode)?))
    }

    /// Actions for `rows` observations (`obs` row after row) into `out`, row after row.
    pub fn act_rows(&mut self, obs: &[f32], rows: usize, out: &mut [f32]) {
        act_rows(&mut self.policy, obs, rows, out);
    }
}

/// Actions of `policy` for `rows` observations (`obs` row after row) into `out`.
pub fn act_rows(policy: &mut policy::Policy, obs: &[f32], rows: usize, out: &mut [f32]) {
    let (d, a) = (policy.obs_dim(), policy.act_dim());
    for r in 0..rows {
        policy.act(&obs[r * d..(r + 1) * d], &mut out[r * a..(r + 1) * a]);
    }
}

/// Whether `policy` was trained for `model`: the same observation and action sizes and, when
/// the checkpoint records it, the same character. The error names `checkpoint`.
pub fn check_fits(policy: &policy::Policy, model: &EnvModel, checkpoint: &Path) -> Result<()> {
    let mismatch = |msg: String| Error::Mismatch {
        checkpoint: checkpoint.to_owned(),
        msg,
    };
    if policy.obs_dim() != model.obs_dim() || policy.act_dim() != model.act_dim() {
        return Err(mismatch(format!(
            "a policy for {} observations and {} actions; the run's character {} has {} and {}",
            policy.obs_dim(),
            policy.act_dim(),
            model.character.name,
            model.obs_dim(),
            model.act_dim()
        )));
    }
    if let Some(name) = policy.checkpoint.meta("character")
        && name != model.character.name
    {
        return Err(mismatch(format!(
            "a checkpoint for the character {name}; this run's character is {}",
            model.character.name
        )));
    }
    Ok(())
}
