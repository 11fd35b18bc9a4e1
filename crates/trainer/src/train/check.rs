//! `trainer --check run.toml`.

use std::path::Path;

use anyhow::{Context as _, Result};

use crate::config::RunConfig;

/// `trainer --check run.toml`: loads everything a run needs and prints a summary.
pub fn check(config_path: Option<&Path>, overrides: &[String]) -> Result<()> {
    let path = config_path.context("give a run.toml to check")?;
    let cfg = RunConfig::load_with(path, overrides)?;
    let ppo_cfg = cfg.ppo.resolve()?;
    let model = cfg.env_spec().build_model()?;
    println!(
        "{}: ok — run {} in {}: {} on {} ({} obs, {} actions), {} envs, {} Hz physics, ppo preset {} {:?}/{:?}, {} samples per iteration",
        path.display(),
        cfg.name(),
        cfg.train.runs_dir.display(),
        cfg.motion.file.display(),
        model.character.name,
        model.obs_dim(),
        model.act_dim(),
        cfg.train.num_envs,
        cfg.sim.sim_hz,
        ppo_cfg.preset,
        ppo_cfg.actor_hidden,
        ppo_cfg.critic_hidden,
        cfg.samples_per_rollout(&ppo_cfg)
    );
    Ok(())
}
