//! `trainer eval runs/<name>|checkpoint`: the test protocol with the plain-Rust policy.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::{Context as _, Result};
use runspec::RunFolder;

use crate::config::RunConfig;
use crate::evaluate;

/// Arguments of `trainer eval`.
#[derive(clap::Args)]
pub struct Args {
    /// A run folder (its latest checkpoint) or a checkpoint file inside a run folder.
    pub target: PathBuf,
    /// Test episodes. Default: the run's `test_episodes` (32).
    #[arg(long)]
    pub episodes: Option<usize>,
    /// Print the report as JSON (keys normalized_return, success_rate, mpjpe_mm,
    /// episode_len_mean, ...).
    #[arg(long)]
    pub json: bool,
    /// Seed of the episodes' start times. Default 12345.
    #[arg(long, default_value_t = 12345)]
    pub seed: u64,
}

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

/// Runs `trainer eval`.
pub fn run(args: &Args) -> Result<()> {
    let (config, ck_path) = locate(&args.target)?;
    let cfg = RunConfig::load(&config)
        .with_context(|| format!("reading the run's {}", config.display()))?;
    let model = cfg.env_spec().build_model()?;
    let model = evaluate::test_model(&model, cfg.train.test_episode_secs)?;
    let policy = policy::Policy::load(&ck_path)?;
    anyhow::ensure!(
        policy.obs_dim() == model.obs_dim() && policy.act_dim() == model.act_dim(),
        "{}: a policy for {} observations and {} actions; this run's environment has {} and {}",
        ck_path.display(),
        policy.obs_dim(),
        policy.act_dim(),
        model.obs_dim(),
        model.act_dim()
    );
    let (d, a) = (model.obs_dim(), model.act_dim());
    let mut pol = policy;
    let mut act = |obs: &[f32], rows: usize, out: &mut [f32]| {
        for r in 0..rows {
            pol.act(&obs[r * d..(r + 1) * d], &mut out[r * a..(r + 1) * a]);
        }
    };
    let episodes = args.episodes.unwrap_or(cfg.train.test_episodes).max(1);
    let report = evaluate::evaluate(&Arc::clone(&model), episodes, args.seed, &mut act)?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        println!("checkpoint         {}", ck_path.display());
        println!("episodes           {}", report.episodes);
        println!(
            "normalized return  {:.4}  (mean return {:.1} of {:.0})",
            report.normalized_return,
            report.mean_return,
            cfg.train.test_episode_secs * cfg.sim.control_hz
        );
        println!(
            "episode length     {:.1} control steps",
            report.episode_len_mean
        );
        println!(
            "falls              {}  ({} of them invalid: the simulation blew up)",
            report.falls, report.invalid_episodes
        );
        println!(
            "success rate       {:.3}  (no fall, mean body distance <= 0.5 m throughout)",
            report.success_rate
        );
        println!(
            "MPJPE              {:.1} mm global, {:.1} mm root-relative",
            report.mpjpe_mm, report.mpjpe_local_mm
        );
        println!(
            "airborne per cycle {:.3} s  (clip {:.3} s; no body within {} mm of the ground)",
            report.airborne_secs_per_cycle,
            report.clip_airborne_secs_per_cycle,
            1000.0 * motion::airborne::AIRBORNE_CLEARANCE_M
        );
        println!(
            "peak root height   {:.3} m above standing  (clip {:.3} m)",
            report.peak_root_height_m, report.clip_peak_root_height_m
        );
        println!(
            "COM lateral offset {:+.4} m mean, {:.4} m RMS  (from the reference's; + = right)",
            report.com_lateral_offset_m, report.com_lateral_rms_m
        );
    }
    Ok(())
}
