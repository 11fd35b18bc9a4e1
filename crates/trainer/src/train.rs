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
//!
//! Several ranks (`mpirun -n N trainer run.toml`, see `cluster`): rank `r` steps its share
//! of the run's environments (environment `i` of the run is seeded by `i` wherever it runs)
//! and all ranks take the same update steps (`ppo::agent::update`); they agree on when to
//! test and stop (rank 0's clock and anyone's stop request, reduced every iteration), split
//! each test's episodes, compare a checksum of their training state every
//! [`CHECKSUM_EVERY_ITERS`] iterations, and rank 0 alone writes the run folder. The saved
//! state is the same whatever the number of ranks, so a run resumes on any number of them.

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
use crate::cluster;
use crate::config::RunConfig;
use crate::evaluate::{self, EvalReport};
use crate::metrics_row::{Iteration, Traffic};
use crate::run_files::{checkpoint_meta, portable, prepare_folder, save_state, trainer_state};
use crate::test_hooks;
use ppo::Collective;
use runspec::MetricsRow;
use runspec::run_folder::{self, RunFolder};

/// Where the trainer stands, saved beside the agent state.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct TrainerState {
    /// Iterations done.
    pub iteration: u64,
    /// Samples (control steps) trained on.
    pub samples: u64,
    /// Wall-clock seconds of training so far (summed over every start and resume).
    pub wall_secs: f64,
    /// Best test return so far.
    pub best_test_return: Option<f64>,
    /// The latest test phase (metrics rows repeat it until the next one), so that a resumed
    /// run writes the rows the uninterrupted run writes.
    #[serde(default)]
    pub last_test: Option<EvalReport>,
    /// Fall-weighted starts (`[episode] start_fall_boost > 0`): the decayed per-bin counts
    /// the start weights come from, so that a resumed run draws the starts this one would.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start_fall_rates: Option<sim::StartCounts>,
}

/// Iterations between saves of the resumable state (`state/`) and `latest.safetensors`: a
/// hard kill loses at most this many iterations.
pub const STATE_SAVE_EVERY_ITERS: u64 = 10;

/// Iterations between the ranks' comparisons of their training state's checksum.
pub const CHECKSUM_EVERY_ITERS: u64 = 10;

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
        cfg.samples_per_rollout(&ppo_cfg)
    );
    Ok(())
}

/// Trains as `config_path` says, or continues the run in `resume`: open the run, build the
/// trainer (environments, agent, run folder), seed the normaliser on a fresh run, then
/// iterate (restart at a save point, rollout and update, test, log, checkpoint) until the
/// sample or time budget is spent or a stop is asked for, and save.
pub fn run(config_path: Option<&Path>, resume: Option<&Path>, overrides: &[String]) -> Result<()> {
    let comm = cluster::init()?;
    let result = run_on(&*comm, config_path, resume, overrides);
    if let Err(err) = &result {
        cluster::abort_on_error(&*comm, err);
    }
    result
}

/// [`run`] on the ranks `comm`.
fn run_on(
    comm: &dyn Collective,
    config_path: Option<&Path>,
    resume: Option<&Path>,
    overrides: &[String],
) -> Result<()> {
    let (cfg, dir, resuming) = open_run(config_path, resume, overrides, comm.is_root())?;
    let mut t = Trainer::new(cfg, dir, resuming, comm)?;
    let stop = stop_flag();
    let bar = progress_bar(&t);
    if !t.resumed() {
        t.seed_normaliser()?;
    }
    let mut stopping = false;
    while !t.budget_spent() && !stopping {
        test_hooks::fault(comm, t.state.iteration + 1)?;
        t.set_start_weights();
        t.restart_at_save_point();
        let it = t.rollout_and_update()?;
        let test_secs = t.test_phase()?;
        t.check_ranks_agree()?;
        stopping = t.sync_clock(stop.load(Ordering::SeqCst));
        let row = t.metrics_row(&it, test_secs);
        t.log(&row)?;
        t.checkpoint(it.samples)?;
        bar.set_position(t.state.samples.min(t.sample_budget()));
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
    t.finish(stopping)
}

/// Opens the run: a run.toml to start (its folder must not hold a run yet), or a run folder
/// to resume (its config.toml and saved state). Returns the configuration, the folder and
/// whether it is a resume. Only the rank that writes the folder (`root`) checks what it
/// holds; the others read the configuration only.
fn open_run(
    config_path: Option<&Path>,
    resume: Option<&Path>,
    overrides: &[String],
    root: bool,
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
                !root || dir.agent_state().is_file(),
                "{}: no saved state to resume from (no {})",
                run.display(),
                dir.agent_state().display()
            );
            Ok((cfg, dir, true))
        }
        (Some(path), None) => {
            let cfg = RunConfig::load_with(path, overrides)?;
            let dir = RunFolder::new(cfg.train.runs_dir.join(cfg.name()));
            if root && dir.config().exists() {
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

/// The progress bar over the run's sample budget (rank 0's; the other ranks draw none).
fn progress_bar(t: &Trainer<'_>) -> indicatif::ProgressBar {
    if !t.comm.is_root() {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new(t.sample_budget());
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
struct Trainer<'c> {
    comm: &'c dyn Collective,
    cfg: RunConfig,
    ppo_cfg: ppo::Resolved,
    dir: RunFolder,
    test_model: Arc<sim::EnvModel>,
    seed: u64,
    agent: ppo::Agent,
    state: TrainerState,
    envs: SimEnvs,
    rollout: ppo::Rollout,
    /// Rank 0's metrics.jsonl (the other ranks write nothing).
    metrics: Option<std::fs::File>,
    hash: String,
    meta: BTreeMap<String, String>,
    session_start: Instant,
    wall_before: f64,
    /// libtorch's threads for the PPO update (the rollouts and tests run it on one).
    update_threads: usize,
}

impl<'c> Trainer<'c> {
    /// Builds the environments (this rank's share), the agent (restoring its saved state on
    /// a resume: rank 0 reads it and every rank gets rank 0's), the vectorised environments
    /// seeded from (seed, iteration), and the run folder (rank 0); checks that the ranks
    /// agree on the configuration; prints the start line.
    fn new(
        cfg: RunConfig,
        dir: RunFolder,
        resuming: bool,
        comm: &'c dyn Collective,
    ) -> Result<Self> {
        let ppo_cfg = cfg.ppo.resolve()?;
        let stored = portable(&cfg, &dir.root)?;
        let hash = stored.hash()?;
        cluster::check_same_config(comm, &hash)?;
        let mut spec = cfg.env_spec();
        spec.episode.time_limit_secs = cfg.train.episode_secs;
        let model = Arc::new(spec.build_model()?);
        let test_model = evaluate::test_model(&model, cfg.train.test_episode_secs)?;
        let threads = set_threads(cfg.train.threads, comm.local_ranks());
        let seed = cfg.train.seed;
        anyhow::ensure!(
            cfg.train.num_envs >= comm.size(),
            "[train] num_envs = {} for {} ranks: every rank needs at least one environment",
            cfg.train.num_envs,
            comm.size()
        );
        let (first_env, envs_here) = cluster::share(cfg.train.num_envs, comm);
        let (mut agent, state) =
            Self::agent_and_state(&cfg, &ppo_cfg, &model, &dir, resuming, comm)?;
        agent.broadcast_from_root(comm);
        let envs = SimEnvs::new(
            model.clone(),
            first_env,
            envs_here,
            iter_seed(seed, state.iteration, 1),
        )?;
        let rollout = ppo::Rollout::new(
            ppo_cfg.steps_per_env,
            envs_here,
            model.obs_dim(),
            model.act_dim(),
        )
        .with_first_env(first_env);
        let metrics = if comm.is_root() {
            Some(prepare_folder(&cfg, &dir, state.iteration)?)
        } else {
            None
        };
        let meta = checkpoint_meta(&cfg, &stored, &model);
        let resumed = state.iteration > 0;
        if comm.is_root() {
            println!(
                "trainer: {} run {} ({} envs, {}{} threads, {} Hz physics, ppo preset {}){}",
                if resumed { "resuming" } else { "starting" },
                dir.root.display(),
                cfg.train.num_envs,
                if comm.is_parallel() {
                    format!("{} ranks × ", comm.size())
                } else {
                    String::new()
                },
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
        }
        let wall_before = state.wall_secs;
        Ok(Self {
            comm,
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
            update_threads: threads,
        })
    }

    /// A fresh agent, or on a resume rank 0's saved one and the trainer's state (sent to
    /// every rank; the agent's weights follow in [`ppo::Agent::broadcast_from_root`]).
    fn agent_and_state(
        cfg: &RunConfig,
        ppo_cfg: &ppo::Resolved,
        model: &sim::EnvModel,
        dir: &RunFolder,
        resuming: bool,
        comm: &dyn Collective,
    ) -> Result<(ppo::Agent, TrainerState)> {
        let seed = cfg.train.seed;
        let new_agent = || {
            tch::manual_seed(seed as i64);
            ppo::Agent::new(ppo_cfg.clone(), adapter::spaces(model))
        };
        let mut agent = new_agent()?;
        let mut state = TrainerState::default();
        if resuming {
            let mut bytes = Vec::new();
            if comm.is_root() {
                let extra = agent.load_state(&dir.agent_state())?;
                state = trainer_state(extra, dir)?;
                bytes = serde_json::to_vec(&state)?;
            }
            comm.broadcast_bytes(&mut bytes);
            state = serde_json::from_slice(&bytes).context("rank 0's trainer state")?;
            if state.iteration == 0 {
                // Saved before its first iteration: nothing was learnt, start afresh.
                agent = new_agent()?;
            }
        }
        Ok((agent, state))
    }

    fn resumed(&self) -> bool {
        self.state.iteration > 0
    }

    /// Seeds the observation normaliser with one rollout before the first update
    /// (DeepMimic's initial samples), so that the first update does not see raw inputs.
    fn seed_normaliser(&mut self) -> Result<()> {
        self.rollout
            .collect(&self.agent, &mut self.envs, 1.0, iter_seed(self.seed, 0, 4))?;
        self.agent
            .norm
            .update_all(self.rollout.observations(), self.rollout.len(), self.comm);
        self.agent.refresh_norm();
        self.state.samples += self.samples_per_iteration();
        let _ = self.envs.take_stats();
        let _ = self.envs.venv.take_start_outcomes();
        // The clock starts here, as it always has.
        self.session_start = Instant::now();
        Ok(())
    }

    /// Samples of one rollout of every rank.
    fn samples_per_iteration(&self) -> u64 {
        self.cfg.samples_per_rollout(&self.ppo_cfg)
    }

    /// The samples a run ends at on its sample budget: the last whole iteration within
    /// `max_samples`, so that no checkpoint records more samples than the budget.
    fn sample_budget(&self) -> u64 {
        let per_iteration = self.samples_per_iteration().max(1);
        self.cfg.train.max_samples / per_iteration * per_iteration
    }

    /// The sample budget (the next iteration would pass `max_samples`), or the time
    /// budget when one is set, is spent.
    fn budget_spent(&self) -> bool {
        self.state.samples >= self.sample_budget()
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

    /// Fall-weighted starts (`[episode] start_fall_boost > 0`): the environments draw the
    /// next starts by the fall rates so far (uniform before any outcome). Set before the
    /// save point's restart, so that a resumed run's first episodes are drawn as this
    /// run's are.
    fn set_start_weights(&mut self) {
        let episode = &self.cfg.episode;
        if episode.start_fall_boost <= 0.0 {
            return;
        }
        let bins = episode.start_bins;
        let rates = self
            .state
            .start_fall_rates
            .get_or_insert_with(|| sim::StartCounts::new(bins));
        if rates.bins() != bins {
            *rates = sim::StartCounts::new(bins);
        }
        self.envs
            .venv
            .set_start_weights(rates.weights(episode.start_fall_boost));
    }

    /// Adds this iteration's start outcomes (every rank's) to the fall rates.
    fn update_start_rates(&mut self) {
        if self.cfg.episode.start_fall_boost <= 0.0 {
            return;
        }
        let mut sums = self.envs.venv.take_start_outcomes().to_sums();
        self.comm.sum_f64(&mut sums);
        if let Some(rates) = self.state.start_fall_rates.as_mut() {
            rates.add_iteration(&sums);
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
        let rate = ppo_cfg.exploration_rate(samples);
        let iteration = self.state.iteration;
        let phys0 = self.envs.venv.counters().physics_nanos;
        self.rollout.collect(
            &self.agent,
            &mut self.envs,
            rate,
            iter_seed(self.seed, iteration, 2),
        )?;
        let physics_cpu_secs = 1e-9 * (self.envs.venv.counters().physics_nanos - phys0) as f64;
        let rollout_secs = started.elapsed().as_secs_f64();
        let batch = self.rollout.to_batch(ppo_cfg.gamma, ppo_cfg.lambda);
        test_hooks::dump_batch(self.comm, iteration + 1, &batch)?;
        let t_update = Instant::now();
        tch::set_num_threads(self.update_threads as i32);
        // The same permutation of the whole batch on every rank.
        let mut rng = Pcg64Mcg::seed_from_u64(iter_seed(self.seed, iteration, 5));
        self.agent
            .set_actor_lr_factor(ppo_cfg.actor_lr_factor(samples));
        let update = self.agent.update(
            &batch,
            |n| ppo::rollout::permutation(n, &mut rng),
            self.comm,
        );
        self.agent
            .norm
            .update_all(&batch.obs, batch.len(), self.comm);
        self.agent.refresh_norm();
        tch::set_num_threads(1);
        let update_secs = t_update.elapsed().as_secs_f64();
        self.update_start_rates();
        self.state.iteration += 1;
        self.state.samples += self.samples_per_iteration();
        // The episodes the batch learns from: an exploded (Invalid) episode's samples are
        // left out of the batch, so it is left out of these means too (and counted in
        // `invalid_episodes`). Null when no such episode ended in this iteration.
        let mut sums = [0.0f64; 3];
        for e in self
            .rollout
            .episodes
            .iter()
            .filter(|e| e.end != ppo::StepEnd::Discard)
        {
            sums[0] += 1.0;
            sums[1] += e.ret;
            sums[2] += e.len as f64;
        }
        self.comm.sum_f64(&mut sums);
        let mean_of = |k: usize| (sums[0] > 0.0).then(|| sums[k] / sums[0]);
        let mut stats = self.envs.take_stats().to_sums();
        self.comm.sum_f64(&mut stats);
        Ok(Iteration {
            samples,
            len: self.samples_per_iteration() as usize,
            stats: adapter::StepStats::from_sums(stats),
            train_return: mean_of(1),
            episode_len: mean_of(2),
            update,
            explained_variance: batch.explained_variance(self.comm),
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

    /// Brings the clock up to date: rank 0's, on every rank, so that all ranks agree on
    /// the time budget. Returns whether any rank was asked to stop (`stop` is this rank's).
    fn sync_clock(&mut self, stop: bool) -> bool {
        self.state.wall_secs = self.wall_before + self.session_start.elapsed().as_secs_f64();
        if !self.comm.is_parallel() {
            return stop;
        }
        let mut wall = vec![
            if self.comm.is_root() {
                self.state.wall_secs
            } else {
                f64::NEG_INFINITY
            },
            f64::from(u8::from(stop)),
        ];
        self.comm.max_f64(&mut wall);
        self.state.wall_secs = wall[0];
        wall[1] > 0.0
    }

    /// Every [`CHECKSUM_EVERY_ITERS`] iterations the ranks compare their training state's
    /// checksum: a difference (a rank that drifted) stops the run with an error.
    fn check_ranks_agree(&mut self) -> Result<()> {
        let i = self.state.iteration;
        if !self.comm.is_parallel() || !i.is_multiple_of(CHECKSUM_EVERY_ITERS) {
            return Ok(());
        }
        test_hooks::perturb(self.comm, i, &mut self.agent);
        cluster::check_same_state(self.comm, self.agent.checksum(), i)
    }

    /// The test phase, at iteration 1, every `test_every_iters` and at the last iteration
    /// (the budget check will stop after this one: a run always ends with a fresh test of
    /// its final policy). Keeps the best checkpoint. Returns its seconds (0: no test).
    fn test_phase(&mut self) -> Result<f64> {
        self.sync_clock(false);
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
            self.comm,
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

    /// The iteration's metrics row (the clock as [`Trainer::sync_clock`] left it).
    fn metrics_row(&mut self, it: &Iteration, test_secs: f64) -> MetricsRow {
        let (secs, bytes) = self.comm.take_traffic();
        let traffic = Traffic {
            ranks: self.comm.size(),
            secs,
            bytes,
        };
        crate::metrics_row::build(&self.state, it, test_secs, traffic)
    }

    /// Appends `row` to metrics.jsonl in one write (a hard kill leaves it complete or absent);
    /// rank 0 only.
    fn log(&mut self, row: &MetricsRow) -> Result<()> {
        let Some(metrics) = self.metrics.as_mut() else {
            return Ok(());
        };
        metrics
            .write_all(row.to_line().as_bytes())
            .and_then(|()| metrics.flush())
            .with_context(|| format!("writing {}", self.dir.metrics().display()))
    }

    /// The checkpoints of this iteration: the state and `latest` at a save point, those kept
    /// at sample counts first reached in it, and the periodic one. `samples_before` is the
    /// count before this iteration. Rank 0 only.
    fn checkpoint(&self, samples_before: u64) -> Result<()> {
        if !self.comm.is_root() {
            return Ok(());
        }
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

    /// Writes the policy checkpoint `checkpoints/<name>` (rank 0; a no-op on the others).
    fn save(&self, name: &str) -> Result<()> {
        if !self.comm.is_root() {
            return Ok(());
        }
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
        if !self.comm.is_root() {
            return Ok(());
        }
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

/// Threads for the environments (rayon's global pool) and the PPO update (libtorch):
/// `threads`, or when 0 one per core this process may use, shared among the `local_ranks`
/// ranks on this machine.
///
/// libtorch runs on one thread outside the update (`Trainer::rollout_and_update` raises it for
/// the update only): its OpenMP workers spin-wait for a while after every parallel region,
/// and during a rollout, with a policy inference every control step, that spinning takes the
/// cores from the environments' threads (docs/PERFORMANCE.md, "Training throughput").
fn set_threads(threads: usize, local_ranks: usize) -> usize {
    let threads = if threads == 0 {
        cluster::default_threads(local_ranks)
    } else {
        threads
    };
    // A second build (tests running several trainings) keeps the first.
    let _ = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build_global();
    tch::set_num_threads(1);
    threads
}

/// The test phase with the agent's deterministic policy; each rank runs its share of the
/// episodes, and their sums make the report.
fn test(
    agent: &ppo::Agent,
    model: &Arc<sim::EnvModel>,
    episodes: usize,
    seed: u64,
    comm: &dyn Collective,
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
    let (first, count) = cluster::share(episodes, comm);
    let part = evaluate::evaluate_part(model, first..first + count, seed, &mut act)?;
    let mut sums = part.to_vec();
    comm.sum_f64(&mut sums);
    evaluate::EvalSums::from_vec(&sums).report(model)
}
