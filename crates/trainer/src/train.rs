//! `trainer run.toml`: the training loop, the run folder, checkpoints and resume.
//!
//! Run folder `runs/<name>/`:
//! - `config.toml`: the resolved configuration, written before the first step;
//! - `metrics.jsonl`: one JSON object per iteration (the first rollout only seeds the
//!   observation normaliser, so iteration 1 starts after one rollout's samples);
//! - `checkpoints/latest.safetensors`, `best.safetensors` (best test return) and
//!   `iter_NNNNNN.safetensors` every `checkpoint_every_iters`, and `samples_N.safetensors` at
//!   the first iteration that reaches each of `keep_at_samples`: policy checkpoints;
//! - `state/agent.pt`: what `--resume` needs (weights, optimiser moments, normaliser sums,
//!   learning rate, and the trainer's iteration, samples, clock), in one file;
//!   `state/trainer.json` repeats the trainer's part for people and scripts.
//!
//! Every file is written atomically (`atomic_write`), and a metrics line in one write, so a
//! hard kill loses at most [`STATE_SAVE_EVERY_ITERS`] iterations and leaves every file
//! readable. Ctrl-C, SIGTERM and SIGHUP stop after the current iteration, save, and print how
//! to resume.
//!
//! Exact resume: at every state save (each [`STATE_SAVE_EVERY_ITERS`]-th iteration) the
//! environments start over from random streams of (seed, iteration), and every other random
//! stream is derived from (seed, iteration) too, so the saved agent (weights, optimiser
//! moments, normaliser, adapted learning rate) and the trainer's counters are the whole state
//! of training there. A run resumed from such a save (after a hard kill) gives the same
//! weights, optimiser state and metrics rows, bit for bit, as the run that was never stopped
//! (`tests/exact_resume.rs`). A Ctrl-C stop saves the iteration it stopped at, between two
//! such points: its resume starts new episodes there and is not bitwise the same.

use std::collections::BTreeMap;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use anyhow::{Context as _, Result};
use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;
use serde::{Deserialize, Serialize};

use crate::adapter::{self, SimEnvs};
use crate::config::RunConfig;
use crate::evaluate::{self, EvalReport};

/// Where the trainer stands, saved beside the agent state.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct TrainerState {
    /// Iterations done.
    pub iteration: u64,
    /// Samples (control steps) trained on.
    pub samples: u64,
    /// Wall-clock seconds of training so far (over all sessions).
    pub wall_secs: f64,
    /// Best test return so far.
    pub best_test_return: Option<f64>,
    /// The latest test phase (metrics rows repeat it until the next one), so that a resumed
    /// run writes the rows the uninterrupted run writes.
    #[serde(default)]
    pub last_test: Option<EvalReport>,
}

/// Iterations between saves of the resumable state (`state/`) and `latest.safetensors`: a
/// hard kill loses at most this many iterations.
pub const STATE_SAVE_EVERY_ITERS: u64 = 10;

fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    policy::write_atomic(path, bytes).with_context(|| format!("writing {}", path.display()))
}

/// Files of a run folder.
pub struct RunDir {
    /// The folder.
    pub root: PathBuf,
}

impl RunDir {
    fn config(&self) -> PathBuf {
        self.root.join("config.toml")
    }
    fn metrics(&self) -> PathBuf {
        self.root.join("metrics.jsonl")
    }
    fn checkpoints(&self) -> PathBuf {
        self.root.join("checkpoints")
    }
    fn state(&self) -> PathBuf {
        self.root.join("state")
    }
    /// The latest policy checkpoint.
    pub fn latest(&self) -> PathBuf {
        self.checkpoints().join("latest.safetensors")
    }
}

fn iter_seed(seed: u64, iteration: u64, stream: u64) -> u64 {
    seed ^ (iteration.wrapping_add(1)).wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ stream.wrapping_mul(0xD1B5_4A32_D192_ED03)
}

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
        cfg.train.num_envs * ppo_cfg.steps_per_env
    );
    Ok(())
}

/// Trains as `config_path` says, or continues the run in `resume`.
pub fn run(config_path: Option<&Path>, resume: Option<&Path>, overrides: &[String]) -> Result<()> {
    let (cfg, dir, resuming) = match (config_path, resume) {
        (_, Some(run)) => {
            anyhow::ensure!(
                overrides.is_empty(),
                "--set cannot change a run being resumed (its config.toml is fixed)"
            );
            let dir = RunDir {
                root: run.to_path_buf(),
            };
            let cfg = RunConfig::load(&dir.config()).with_context(|| {
                format!(
                    "{} is not a run folder (no readable config.toml)",
                    run.display()
                )
            })?;
            anyhow::ensure!(
                dir.state().join("agent.pt").is_file(),
                "{}: no saved state to resume from (no state/agent.pt)",
                run.display()
            );
            (cfg, dir, true)
        }
        (Some(path), None) => {
            let cfg = RunConfig::load_with(path, overrides)?;
            let dir = RunDir {
                root: cfg.train.runs_dir.join(cfg.name()),
            };
            if dir.config().exists() {
                anyhow::bail!(
                    "{} already holds a run; continue it with `--resume {}` or set another [train] name",
                    dir.root.display(),
                    dir.root.display()
                );
            }
            (cfg, dir, false)
        }
        (None, None) => anyhow::bail!("give a run.toml, or --resume runs/<name>"),
    };
    let ppo_cfg = cfg.ppo.resolve()?;

    // The environment.
    let mut spec = cfg.env_spec();
    spec.episode.time_limit_secs = cfg.train.episode_secs;
    let model = Arc::new(spec.build_model()?);
    let test_model = evaluate::test_model(&model, cfg.train.test_episode_secs)?;
    let threads = if cfg.train.threads == 0 {
        std::thread::available_parallelism().map_or(1, |n| n.get())
    } else {
        cfg.train.threads
    };
    // The environments step in rayon's global pool; a second build (tests) keeps the first.
    let _ = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build_global();
    tch::set_num_threads(threads as i32);
    let seed = cfg.train.seed;

    // The agent, and for a resumed run its saved state (which also holds the trainer's: the
    // iteration that seeds the environments below).
    let new_agent = || {
        tch::manual_seed(seed as i64);
        ppo::Agent::new(ppo_cfg.clone(), adapter::spaces(&model))
    };
    let mut agent = new_agent()?;
    let mut state = TrainerState::default();
    if resuming {
        let extra = agent.load_state(&dir.state().join("agent.pt"))?;
        state = trainer_state(extra, &dir)?;
        if state.iteration == 0 {
            // Saved before its first iteration: nothing was learnt, start afresh.
            agent = new_agent()?;
        }
    }
    let resumed = state.iteration > 0;
    let mut envs = SimEnvs::new(
        model.clone(),
        cfg.train.num_envs,
        iter_seed(seed, state.iteration, 1),
    )?;
    let mut rollout = ppo::Rollout::new(
        ppo_cfg.steps_per_env,
        cfg.train.num_envs,
        model.obs_dim(),
        model.act_dim(),
    );

    // The run folder.
    std::fs::create_dir_all(dir.checkpoints())?;
    std::fs::create_dir_all(dir.state())?;
    if resumed {
        remove_stale_temporaries(&dir)?;
    }
    // What config.toml holds; the checkpoints' hash and clip name come from it, so that they
    // are the same in every session of a run, wherever it was started from.
    let stored = portable(&cfg, &dir.root);
    if !resumed {
        write_atomic(&dir.config(), config_text(&stored)?.as_bytes())?;
        write_atomic(&dir.metrics(), b"")?;
    } else {
        // Keep the metrics of the iterations the saved state covers.
        let text = std::fs::read_to_string(dir.metrics()).unwrap_or_default();
        let kept: String = text
            .lines()
            .filter(|l| {
                serde_json::from_str::<serde_json::Value>(l)
                    .ok()
                    .and_then(|v| v["iteration"].as_u64())
                    .is_some_and(|i| i <= state.iteration)
            })
            .map(|l| format!("{l}\n"))
            .collect();
        write_atomic(&dir.metrics(), kept.as_bytes())?;
    }
    let mut metrics = std::fs::OpenOptions::new()
        .append(true)
        .open(dir.metrics())
        .with_context(|| format!("opening {}", dir.metrics().display()))?;
    let hash = stored.hash()?;
    let meta = BTreeMap::from([
        ("character".to_string(), model.character.name.clone()),
        (
            "motion".to_string(),
            stored.motion.file.display().to_string(),
        ),
        ("sim_hz".to_string(), cfg.sim.sim_hz.to_string()),
        ("control_hz".to_string(), cfg.sim.control_hz.to_string()),
        (
            "action_mode".to_string(),
            format!("{:?}", cfg.sim.action_mode).to_lowercase(),
        ),
        ("run".to_string(), cfg.name()),
    ]);

    let stop = Arc::new(AtomicBool::new(false));
    {
        let stop = stop.clone();
        // A second handler registration (tests running several trainings) is harmless.
        let _ = ctrlc::set_handler(move || stop.store(true, Ordering::SeqCst));
    }

    let bar = indicatif::ProgressBar::new(cfg.train.max_samples);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{spinner} [{elapsed_precise}] {bar:30} {pos}/{len} samples  {msg}  ETA {eta}",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar.set_position(state.samples);
    println!(
        "trainer: {} run {} ({} envs, {} threads, {} Hz physics, ppo preset {}){}",
        if resumed { "resuming" } else { "starting" },
        dir.root.display(),
        cfg.train.num_envs,
        threads,
        cfg.sim.sim_hz,
        ppo_cfg.preset,
        if resumed {
            format!(
                " at iteration {}, {} samples",
                state.iteration, state.samples
            )
        } else {
            String::new()
        }
    );

    if !resumed {
        // Seed the observation normaliser with one rollout before the first update
        // (DeepMimic's initial samples), so that the first update does not see raw inputs.
        let mut rng = Pcg64Mcg::seed_from_u64(iter_seed(seed, 0, 4));
        rollout.collect(&agent, &mut envs, 1.0, &mut rng)?;
        agent.norm.update(rollout.observations(), rollout.len());
        agent.refresh_norm();
        state.samples += rollout.len() as u64;
        let _ = envs.take_stats();
    }
    let session_start = Instant::now();
    let wall_before = state.wall_secs;
    let mut last_test: Option<EvalReport> = state.last_test.clone();
    let save = |agent: &ppo::Agent, state: &TrainerState, name: &str| -> Result<()> {
        let ck = agent.to_checkpoint(state.iteration, state.samples, &hash, meta.clone())?;
        ck.save(&dir.checkpoints().join(name))
            .with_context(|| format!("saving {name}"))
    };
    while state.samples < cfg.train.max_samples {
        if stop.load(Ordering::SeqCst) {
            break;
        }
        if cfg.train.max_minutes > 0.0 && state.wall_secs >= cfg.train.max_minutes * 60.0 {
            break;
        }
        if state.iteration > 0 && state.iteration.is_multiple_of(STATE_SAVE_EVERY_ITERS) {
            // The state was saved after this iteration (or is where a resumed run starts):
            // every environment starts over from a stream of (seed, iteration), so that the
            // saved agent and counters are the whole state of training here, and a run
            // resumed from this save goes on bit for bit as this one does. The episodes in
            // progress are dropped (their steps so far are already learnt from).
            envs.venv.restart(iter_seed(seed, state.iteration, 1));
            rollout.restart();
        }
        let iter_start = Instant::now();
        let limit = cfg
            .train
            .curriculum
            .as_ref()
            .map_or(cfg.train.episode_secs, |c| c.limit_secs(state.samples));
        envs.venv.set_time_limit_secs(limit);
        let x = (state.samples as f64 / ppo_cfg.exploration_anneal_samples.max(1) as f64).min(1.0);
        let rate =
            ppo_cfg.exploration_start + (ppo_cfg.exploration_end - ppo_cfg.exploration_start) * x;
        let mut rng = Pcg64Mcg::seed_from_u64(iter_seed(seed, state.iteration, 2));
        let phys0 = envs.venv.counters().physics_nanos;
        rollout.collect(&agent, &mut envs, rate, &mut rng)?;
        let physics_cpu_secs = 1e-9 * (envs.venv.counters().physics_nanos - phys0) as f64;
        let rollout_secs = iter_start.elapsed().as_secs_f64();
        let batch = rollout.to_batch(ppo_cfg.gamma, ppo_cfg.lambda);
        let t_update = Instant::now();
        let upd = agent.update(&batch, |n| ppo::rollout::permutation(n, &mut rng));
        agent.norm.update(&batch.obs, batch.len());
        agent.refresh_norm();
        let update_secs = t_update.elapsed().as_secs_f64();
        state.iteration += 1;
        state.samples += rollout.len() as u64;
        let stats = envs.take_stats();
        // The episodes the batch learns from: an exploded (Invalid) episode's samples are
        // left out of the batch, so it is left out of these means too (and counted in
        // `invalid_episodes`). Null when no such episode ended in this iteration.
        let episodes: Vec<&ppo::rollout::Episode> = rollout
            .episodes
            .iter()
            .filter(|e| e.end != ppo::StepEnd::Discard)
            .collect();
        let mean_of = |f: fn(&ppo::rollout::Episode) -> f64| {
            (!episodes.is_empty())
                .then(|| episodes.iter().map(|e| f(e)).sum::<f64>() / episodes.len() as f64)
        };
        let train_return = mean_of(|e| e.ret);
        let ep_len = mean_of(|e| e.len as f64);
        let ends = (stats.falls + stats.time_limits + stats.successes + stats.invalid).max(1);

        // The budget check at the loop's top will stop after this iteration: test it too, so
        // that a run always ends with a fresh test of its final policy.
        state.wall_secs = wall_before + session_start.elapsed().as_secs_f64();
        let final_iteration = state.samples >= cfg.train.max_samples
            || (cfg.train.max_minutes > 0.0 && state.wall_secs >= cfg.train.max_minutes * 60.0);
        let mut test_secs = 0.0;
        if state.iteration == 1
            || state.iteration.is_multiple_of(cfg.train.test_every_iters)
            || final_iteration
        {
            let t0 = Instant::now();
            let report = test(
                &agent,
                &test_model,
                cfg.train.test_episodes,
                iter_seed(seed, state.iteration, 3),
            )?;
            test_secs = t0.elapsed().as_secs_f64();
            if state
                .best_test_return
                .is_none_or(|b| report.mean_return > b)
            {
                state.best_test_return = Some(report.mean_return);
                save(&agent, &state, "best.safetensors")?;
            }
            state.last_test = Some(report.clone());
            last_test = Some(report);
        }
        state.wall_secs = wall_before + session_start.elapsed().as_secs_f64();
        let iter_secs = iter_start.elapsed().as_secs_f64();
        let terms: Vec<f64> = stats
            .terms
            .iter()
            .map(|t| t / stats.steps.max(1) as f64)
            .collect();
        let line = serde_json::json!({
            "iteration": state.iteration,
            "samples": state.samples,
            "wall_secs": state.wall_secs,
            "samples_per_s": rollout.len() as f64 / iter_secs,
            "train_return": train_return,
            "test_return": last_test.as_ref().map(|t| t.mean_return),
            "normalized_return": last_test.as_ref().map(|t| t.normalized_return),
            "test_episode_len": last_test.as_ref().map(|t| t.episode_len_mean),
            "tested": test_secs > 0.0,
            "episode_len_mean": ep_len,
            "fall_rate": stats.falls as f64 / ends as f64,
            "invalid_episodes": stats.invalid,
            "reward_pose": terms[0], "reward_vel": terms[1], "reward_end_effector": terms[2],
            "reward_root": terms[3], "reward_com": terms[4],
            "actor_loss": upd.actor_loss, "critic_loss": upd.critic_loss, "bound_loss": upd.bound_loss,
            "approx_kl": upd.approx_kl, "clip_fraction": upd.clip_fraction,
            "minibatch_dropped_samples": upd.dropped_samples,
            "explained_variance": batch.explained_variance(),
            "actor_lr": upd.actor_lr, "exploration_rate": rate, "time_limit_secs": limit,
            "secs_rollout": rollout_secs, "secs_physics_cpu": physics_cpu_secs,
            "secs_inference": rollout.inference_secs, "secs_env": rollout.env_secs,
            "secs_update": update_secs, "secs_test": test_secs,
        });
        // One write of the whole line: a hard kill leaves the line complete or absent.
        metrics
            .write_all(format!("{line}\n").as_bytes())
            .and_then(|()| metrics.flush())
            .with_context(|| format!("writing {}", dir.metrics().display()))?;
        if state.iteration.is_multiple_of(STATE_SAVE_EVERY_ITERS) {
            save_state(&agent, &state, &dir)?;
            save(&agent, &state, "latest.safetensors")?;
        }
        // The samples before this iteration; iteration 1 also counts the normaliser's rollout,
        // so a count inside it is kept at iteration 1.
        let samples_before = if state.iteration == 1 {
            0
        } else {
            state.samples - rollout.len() as u64
        };
        for &at in &cfg.train.keep_at_samples {
            // The first iteration at or past `at` (a resumed run has kept the earlier ones).
            if state.samples >= at && samples_before < at {
                save(&agent, &state, &milestone_name(at))?;
            }
        }
        if state
            .iteration
            .is_multiple_of(cfg.train.checkpoint_every_iters)
        {
            save(
                &agent,
                &state,
                &format!("iter_{:06}.safetensors", state.iteration),
            )?;
        }
        bar.set_position(state.samples.min(cfg.train.max_samples));
        bar.set_message(format!(
            "it {}  {:.0} samples/s  NR {}  len {:.0}",
            state.iteration,
            rollout.len() as f64 / iter_secs,
            last_test
                .as_ref()
                .map_or("-".to_string(), |t| format!("{:.3}", t.normalized_return)),
            ep_len.unwrap_or(0.0)
        ));
    }
    bar.finish_and_clear();
    save_state(&agent, &state, &dir)?;
    save(&agent, &state, "latest.safetensors")?;
    let how = if stop.load(Ordering::SeqCst) {
        "interrupted"
    } else {
        "finished"
    };
    println!(
        "trainer: {how} at iteration {}, {} samples, {:.1} min; checkpoint {}{}",
        state.iteration,
        state.samples,
        state.wall_secs / 60.0,
        dir.latest().display(),
        last_test.map_or(String::new(), |t| format!(
            "; last test: normalized return {:.3}",
            t.normalized_return
        ))
    );
    if how == "interrupted" {
        println!(
            "trainer: continue with `trainer --resume {}`",
            dir.root.display()
        );
    }
    Ok(())
}

/// The checkpoint kept at the first iteration that reaches `samples` samples
/// (`[train] keep_at_samples`).
pub fn milestone_name(samples: u64) -> String {
    format!("samples_{samples}.safetensors")
}

/// The configuration as config.toml stores it: the character and clip paths written so that
/// the run folder stays valid when moved (see `runspec::paths::portable`).
fn portable(cfg: &RunConfig, run_dir: &Path) -> RunConfig {
    let mut spec = cfg.env_spec();
    spec.make_portable(run_dir);
    let mut out = cfg.clone();
    out.character = spec.character;
    out.motion = spec.motion;
    out
}

/// config.toml's text.
fn config_text(stored: &RunConfig) -> Result<String> {
    Ok(format!(
        "# The resolved configuration of this run, written by `trainer` before its first step.\n\
         # Relative paths: to this folder when the file is inside it, else to the deepmimic-rs\n\
         # repository root.\n{}",
        toml::to_string(stored)?
    ))
}

/// Saves the resumable state. The trainer's state travels inside `state/agent.pt` with the
/// agent's, so the two are always of the same iteration, whenever the process is killed;
/// `state/trainer.json` repeats it for people and scripts.
fn save_state(agent: &ppo::Agent, state: &TrainerState, dir: &RunDir) -> Result<()> {
    let json = serde_json::to_string_pretty(state)?;
    agent.save_state(&dir.state().join("agent.pt"), json.as_bytes())?;
    write_atomic(&dir.state().join("trainer.json"), json.as_bytes())
}

/// Removes the temporary files a killed run left behind (`.NAME.tmpPID`, see
/// `atomic_write`): their targets still hold the last complete contents.
fn remove_stale_temporaries(dir: &RunDir) -> Result<()> {
    for folder in [dir.root.clone(), dir.checkpoints(), dir.state()] {
        for entry in
            std::fs::read_dir(&folder).with_context(|| format!("reading {}", folder.display()))?
        {
            let path = entry?.path();
            let name = path.file_name().map(|n| n.to_string_lossy().into_owned());
            if name.is_some_and(|n| n.starts_with('.') && n.contains(".tmp")) && path.is_file() {
                std::fs::remove_file(&path)
                    .with_context(|| format!("removing {}", path.display()))?;
            }
        }
    }
    Ok(())
}

/// The trainer's state of a run folder: the `extra` bytes of `state/agent.pt` (see
/// [`save_state`]), or `state/trainer.json` for a state saved before it travelled with the
/// agent.
fn trainer_state(extra: Option<Vec<u8>>, dir: &RunDir) -> Result<TrainerState> {
    match extra {
        Some(bytes) => serde_json::from_slice(&bytes).context("state/agent.pt: trainer state"),
        None => {
            let path = dir.state().join("trainer.json");
            let text = std::fs::read_to_string(&path)
                .with_context(|| format!("reading {}", path.display()))?;
            serde_json::from_str(&text).context("state/trainer.json")
        }
    }
}

/// The test phase with the agent's deterministic policy.
fn test(
    agent: &ppo::Agent,
    model: &Arc<sim::EnvModel>,
    episodes: usize,
    seed: u64,
) -> Result<EvalReport> {
    let a = model.act_dim();
    let space = model.action_space.clone();
    let mut mean = Vec::new();
    let mut values = Vec::new();
    let mut act = |obs: &[f32], rows: usize, out: &mut [f32]| {
        mean.resize(rows * a, 0.0);
        values.resize(rows, 0.0);
        agent.act(obs, rows, &mut mean, &mut values);
        for (o, m) in out.chunks_mut(a).zip(mean.chunks(a)) {
            space.denormalize(m, o);
        }
    };
    evaluate::evaluate(model, episodes, seed, &mut act)
}
