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
use std::path::Path;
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
use crate::metrics_row::Iteration;
use crate::run_files::{checkpoint_meta, prepare_folder, save_state, trainer_state};
use runspec::MetricsRow;
use runspec::run_folder::{self, RunFolder};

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

/// Trains as `config_path` says, or continues the run in `resume`: open the run, build the
/// trainer (environments, agent, run folder), seed the normaliser on a fresh run, then
/// iterate (restart at a save point, rollout and update, test, log, checkpoint) until the
/// sample or time budget is spent or a stop is asked for, and save.
pub fn run(config_path: Option<&Path>, resume: Option<&Path>, overrides: &[String]) -> Result<()> {
    let (cfg, dir, resuming) = open_run(config_path, resume, overrides)?;
    let mut t = Trainer::new(cfg, dir, resuming)?;
    let stop = stop_flag();
    let bar = progress_bar(&t);
    if !t.resumed() {
        t.seed_normaliser()?;
    }
    while !t.budget_spent() && !stop.load(Ordering::SeqCst) {
        t.restart_at_save_point();
        let it = t.rollout_and_update()?;
        let test_secs = t.test_phase()?;
        let row = t.metrics_row(&it, test_secs);
        t.log(&row)?;
        t.checkpoint(it.samples)?;
        bar.set_position(t.state.samples.min(t.cfg.train.max_samples));
        bar.set_message(format!(
            "it {}  {:.0} samples/s  NR {}  len {:.0}",
            row.iteration,
            row.samples_per_s,
            row.normalized_return
                .map_or("-".to_string(), |nr| format!("{nr:.3}")),
            row.episode_len_mean.unwrap_or(0.0)
        ));
    }
    bar.finish_and_clear();
    t.finish(stop.load(Ordering::SeqCst))
}

/// Opens the run: a run.toml to start (its folder must not hold a run yet), or a run folder
/// to resume (its config.toml and saved state). Returns the configuration, the folder and
/// whether it is a resume.
fn open_run(
    config_path: Option<&Path>,
    resume: Option<&Path>,
    overrides: &[String],
) -> Result<(RunConfig, RunFolder, bool)> {
    match (config_path, resume) {
        (_, Some(run)) => {
            anyhow::ensure!(
                overrides.is_empty(),
                "--set cannot change a run being resumed (its config.toml is fixed)"
            );
            let dir = RunFolder::new(run);
            let cfg = RunConfig::load(&dir.config()).with_context(|| {
                format!(
                    "{} is not a run folder (no readable config.toml)",
                    run.display()
                )
            })?;
            anyhow::ensure!(
                dir.agent_state().is_file(),
                "{}: no saved state to resume from (no {})",
                run.display(),
                dir.agent_state().display()
            );
            Ok((cfg, dir, true))
        }
        (Some(path), None) => {
            let cfg = RunConfig::load_with(path, overrides)?;
            let dir = RunFolder::new(cfg.train.runs_dir.join(cfg.name()));
            if dir.config().exists() {
                anyhow::bail!(
                    "{} already holds a run; continue it with `--resume {}` or set another [train] name",
                    dir.root.display(),
                    dir.root.display()
                );
            }
            Ok((cfg, dir, false))
        }
        (None, None) => anyhow::bail!("give a run.toml, or --resume runs/<name>"),
    }
}

/// Set by Ctrl-C, SIGTERM and SIGHUP: the loop stops after the current iteration.
fn stop_flag() -> Arc<AtomicBool> {
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    // A second handler registration (tests running several trainings) is harmless.
    let _ = ctrlc::set_handler(move || flag.store(true, Ordering::SeqCst));
    stop
}

/// The progress bar over the run's sample budget.
fn progress_bar(t: &Trainer) -> indicatif::ProgressBar {
    let bar = indicatif::ProgressBar::new(t.cfg.train.max_samples);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{spinner} [{elapsed_precise}] {bar:30} {pos}/{len} samples  {msg}  ETA {eta}",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar.set_position(t.state.samples);
    bar
}

/// Everything a training run holds between iterations.
struct Trainer {
    cfg: RunConfig,
    ppo_cfg: ppo::Resolved,
    dir: RunFolder,
    test_model: Arc<sim::EnvModel>,
    seed: u64,
    agent: ppo::Agent,
    state: TrainerState,
    envs: SimEnvs,
    rollout: ppo::Rollout,
    metrics: std::fs::File,
    hash: String,
    meta: BTreeMap<String, String>,
    session_start: Instant,
    wall_before: f64,
}

impl Trainer {
    /// Builds the environments, the agent (restoring its saved state on a resume), the
    /// vectorised environments seeded from (seed, iteration), and the run folder; prints the
    /// start line.
    fn new(cfg: RunConfig, dir: RunFolder, resuming: bool) -> Result<Self> {
        let ppo_cfg = cfg.ppo.resolve()?;
        let mut spec = cfg.env_spec();
        spec.episode.time_limit_secs = cfg.train.episode_secs;
        let model = Arc::new(spec.build_model()?);
        let test_model = evaluate::test_model(&model, cfg.train.test_episode_secs)?;
        let threads = set_threads(cfg.train.threads);
        let seed = cfg.train.seed;
        // The agent, and for a resumed run its saved state (which also holds the trainer's:
        // the iteration that seeds the environments below).
        let new_agent = || {
            tch::manual_seed(seed as i64);
            ppo::Agent::new(ppo_cfg.clone(), adapter::spaces(&model))
        };
        let mut agent = new_agent()?;
        let mut state = TrainerState::default();
        if resuming {
            let extra = agent.load_state(&dir.agent_state())?;
            state = trainer_state(extra, &dir)?;
            if state.iteration == 0 {
                // Saved before its first iteration: nothing was learnt, start afresh.
                agent = new_agent()?;
            }
        }
        let envs = SimEnvs::new(
            model.clone(),
            cfg.train.num_envs,
            iter_seed(seed, state.iteration, 1),
        )?;
        let rollout = ppo::Rollout::new(
            ppo_cfg.steps_per_env,
            cfg.train.num_envs,
            model.obs_dim(),
            model.act_dim(),
        );
        let (stored, metrics) = prepare_folder(&cfg, &dir, state.iteration)?;
        let hash = stored.hash()?;
        let meta = checkpoint_meta(&cfg, &stored, &model);
        let resumed = state.iteration > 0;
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
        let wall_before = state.wall_secs;
        Ok(Self {
            cfg,
            ppo_cfg,
            dir,
            test_model,
            seed,
            agent,
            state,
            envs,
            rollout,
            metrics,
            hash,
            meta,
            session_start: Instant::now(),
            wall_before,
        })
    }

    fn resumed(&self) -> bool {
        self.state.iteration > 0
    }

    /// Seeds the observation normaliser with one rollout before the first update
    /// (DeepMimic's initial samples), so that the first update does not see raw inputs.
    fn seed_normaliser(&mut self) -> Result<()> {
        let mut rng = Pcg64Mcg::seed_from_u64(iter_seed(self.seed, 0, 4));
        self.rollout
            .collect(&self.agent, &mut self.envs, 1.0, &mut rng)?;
        self.agent
            .norm
            .update(self.rollout.observations(), self.rollout.len());
        self.agent.refresh_norm();
        self.state.samples += self.rollout.len() as u64;
        let _ = self.envs.take_stats();
        // The clock starts here, as it always has.
        self.session_start = Instant::now();
        Ok(())
    }

    /// The sample budget, or the time budget when one is set, is spent.
    fn budget_spent(&self) -> bool {
        self.state.samples >= self.cfg.train.max_samples
            || (self.cfg.train.max_minutes > 0.0
                && self.state.wall_secs >= self.cfg.train.max_minutes * 60.0)
    }

    /// At a save point (every [`STATE_SAVE_EVERY_ITERS`] iterations, where a resumed run
    /// starts): every environment starts over from a stream of (seed, iteration), so that
    /// the saved agent and counters are the whole state of training here and a run resumed
    /// from this save goes on bit for bit as this one does. The episodes in progress are
    /// dropped (their steps so far are already learnt from).
    fn restart_at_save_point(&mut self) {
        if self.state.iteration > 0 && self.state.iteration.is_multiple_of(STATE_SAVE_EVERY_ITERS) {
            self.envs
                .venv
                .restart(iter_seed(self.seed, self.state.iteration, 1));
            self.rollout.restart();
        }
    }

    /// One rollout of every environment, then one PPO update on it and the normaliser's.
    fn rollout_and_update(&mut self) -> Result<Iteration> {
        let started = Instant::now();
        let (cfg, ppo_cfg) = (&self.cfg, &self.ppo_cfg);
        let samples = self.state.samples;
        let limit = cfg
            .train
            .curriculum
            .as_ref()
            .map_or(cfg.train.episode_secs, |c| c.limit_secs(samples));
        self.envs.venv.set_time_limit_secs(limit);
        let x = (samples as f64 / ppo_cfg.exploration_anneal_samples.max(1) as f64).min(1.0);
        let rate =
            ppo_cfg.exploration_start + (ppo_cfg.exploration_end - ppo_cfg.exploration_start) * x;
        let mut rng = Pcg64Mcg::seed_from_u64(iter_seed(self.seed, self.state.iteration, 2));
        let phys0 = self.envs.venv.counters().physics_nanos;
        self.rollout
            .collect(&self.agent, &mut self.envs, rate, &mut rng)?;
        let physics_cpu_secs = 1e-9 * (self.envs.venv.counters().physics_nanos - phys0) as f64;
        let rollout_secs = started.elapsed().as_secs_f64();
        let batch = self.rollout.to_batch(ppo_cfg.gamma, ppo_cfg.lambda);
        let t_update = Instant::now();
        let update = self
            .agent
            .update(&batch, |n| ppo::rollout::permutation(n, &mut rng));
        self.agent.norm.update(&batch.obs, batch.len());
        self.agent.refresh_norm();
        let update_secs = t_update.elapsed().as_secs_f64();
        self.state.iteration += 1;
        self.state.samples += self.rollout.len() as u64;
        // The episodes the batch learns from: an exploded (Invalid) episode's samples are
        // left out of the batch, so it is left out of these means too (and counted in
        // `invalid_episodes`). Null when no such episode ended in this iteration.
        let episodes: Vec<&ppo::rollout::Episode> = self
            .rollout
            .episodes
            .iter()
            .filter(|e| e.end != ppo::StepEnd::Discard)
            .collect();
        let mean_of = |f: fn(&ppo::rollout::Episode) -> f64| {
            (!episodes.is_empty())
                .then(|| episodes.iter().map(|e| f(e)).sum::<f64>() / episodes.len() as f64)
        };
        Ok(Iteration {
            samples,
            len: self.rollout.len(),
            stats: self.envs.take_stats(),
            train_return: mean_of(|e| e.ret),
            episode_len: mean_of(|e| e.len as f64),
            update,
            explained_variance: batch.explained_variance(),
            exploration_rate: rate,
            time_limit_secs: limit,
            started,
            rollout_secs,
            physics_cpu_secs,
            inference_secs: self.rollout.inference_secs,
            env_secs: self.rollout.env_secs,
            update_secs,
        })
    }

    fn clock(&mut self) {
        self.state.wall_secs = self.wall_before + self.session_start.elapsed().as_secs_f64();
    }

    /// The test phase, at iteration 1, every `test_every_iters` and at the last iteration
    /// (the budget check will stop after this one: a run always ends with a fresh test of
    /// its final policy). Keeps the best checkpoint. Returns its seconds (0: no test).
    fn test_phase(&mut self) -> Result<f64> {
        self.clock();
        let i = self.state.iteration;
        if !(i == 1 || i.is_multiple_of(self.cfg.train.test_every_iters) || self.budget_spent()) {
            return Ok(0.0);
        }
        let t0 = Instant::now();
        let report = test(
            &self.agent,
            &self.test_model,
            self.cfg.train.test_episodes,
            iter_seed(self.seed, i, 3),
        )?;
        let secs = t0.elapsed().as_secs_f64();
        if self
            .state
            .best_test_return
            .is_none_or(|b| report.mean_return > b)
        {
            self.state.best_test_return = Some(report.mean_return);
            self.save(run_folder::BEST)?;
        }
        self.state.last_test = Some(report);
        Ok(secs)
    }

    /// The iteration's metrics row.
    fn metrics_row(&mut self, it: &Iteration, test_secs: f64) -> MetricsRow {
        self.clock();
        crate::metrics_row::build(&self.state, it, test_secs)
    }

    /// Appends `row` to metrics.jsonl in one write (a hard kill leaves it complete or absent).
    fn log(&mut self, row: &MetricsRow) -> Result<()> {
        self.metrics
            .write_all(row.to_line().as_bytes())
            .and_then(|()| self.metrics.flush())
            .with_context(|| format!("writing {}", self.dir.metrics().display()))
    }

    /// The checkpoints of this iteration: the state and `latest` at a save point, those kept
    /// at sample counts first reached in it, and the periodic one. `samples_before` is the
    /// count before this iteration.
    fn checkpoint(&self, samples_before: u64) -> Result<()> {
        let state = &self.state;
        if state.iteration.is_multiple_of(STATE_SAVE_EVERY_ITERS) {
            save_state(&self.agent, state, &self.dir)?;
            self.save(run_folder::LATEST)?;
        }
        // Iteration 1 also counts the normaliser's rollout, so a count inside it is kept at
        // iteration 1.
        let before = if state.iteration == 1 {
            0
        } else {
            samples_before
        };
        for &at in &self.cfg.train.keep_at_samples {
            // The first iteration at or past `at` (a resumed run has kept the earlier ones).
            if state.samples >= at && before < at {
                self.save(&run_folder::samples_checkpoint(at))?;
            }
        }
        if state
            .iteration
            .is_multiple_of(self.cfg.train.checkpoint_every_iters)
        {
            self.save(&run_folder::iteration_checkpoint(state.iteration))?;
        }
        Ok(())
    }

    /// Writes the policy checkpoint `checkpoints/<name>`.
    fn save(&self, name: &str) -> Result<()> {
        let ck = self.agent.to_checkpoint(
            self.state.iteration,
            self.state.samples,
            &self.hash,
            self.meta.clone(),
        )?;
        ck.save(&self.dir.checkpoint(name))
            .with_context(|| format!("saving {name}"))
    }

    /// Saves the state and `latest`, and says how the run ended (and how to continue it).
    fn finish(&self, interrupted: bool) -> Result<()> {
        save_state(&self.agent, &self.state, &self.dir)?;
        self.save(run_folder::LATEST)?;
        let how = if interrupted {
            "interrupted"
        } else {
            "finished"
        };
        println!(
            "trainer: {how} at iteration {}, {} samples, {:.1} min; checkpoint {}{}",
            self.state.iteration,
            self.state.samples,
            self.state.wall_secs / 60.0,
            self.dir.latest().display(),
            self.state
                .last_test
                .as_ref()
                .map_or(String::new(), |t| format!(
                    "; last test: normalized return {:.3}",
                    t.normalized_return
                ))
        );
        if interrupted {
            println!(
                "trainer: continue with `trainer --resume {}`",
                self.dir.root.display()
            );
        }
        Ok(())
    }
}

/// Threads for the environments (rayon's global pool) and libtorch: `threads`, or one per
/// core when 0.
fn set_threads(threads: usize) -> usize {
    let threads = if threads == 0 {
        std::thread::available_parallelism().map_or(1, |n| n.get())
    } else {
        threads
    };
    // A second build (tests running several trainings) keeps the first.
    let _ = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build_global();
    tch::set_num_threads(threads as i32);
    threads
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
