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
//! hard kill loses at most [`STATE_SAVE_EVERY_ITERS`](state::STATE_SAVE_EVERY_ITERS) iterations and leaves every file
//! readable. Ctrl-C, SIGTERM and SIGHUP stop after the current iteration, save, and print how
//! to resume.
//!
//! Exact resume: at every state save (each [`STATE_SAVE_EVERY_ITERS`](state::STATE_SAVE_EVERY_ITERS)-th iteration) the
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
//! [`CHECKSUM_EVERY_ITERS`](state::CHECKSUM_EVERY_ITERS) iterations, and rank 0 alone writes the run folder. The saved
//! state is the same whatever the number of ranks, so a run resumes on any number of them.

mod check;
mod iteration;
mod metrics_row;
mod open;
mod progress;
mod run_files;
mod saving;
mod setup;
mod signals;
mod state;
mod test_phase;
mod threads;

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::time::Instant;

use anyhow::Result;

use crate::adapter::SimEnvs;
use crate::cluster;
use crate::config::RunConfig;
use crate::test_hooks;
use ppo::Collective;
use runspec::run_folder::RunFolder;

pub use check::check;
use open::open_run;
use progress::progress_bar;
use signals::stop_flag;
pub use state::TrainerState;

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
    // Rank 0 alone decides whether this is a resume (it looked at the folder): every rank
    // takes its answer, so that all of them restore the saved state or none does.
    let mut answer = vec![u8::from(resuming)];
    comm.broadcast_bytes(&mut answer);
    let resuming = answer.first() == Some(&1);
    let mut t = Trainer::new(cfg, dir, resuming, comm)?;
    let stop = stop_flag()?;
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
    started_at: Instant,
    wall_before: f64,
    /// libtorch's threads for the PPO update (the rollouts and tests run it on one).
    update_threads: usize,
    /// The environments' threads (`[train] threads`): the run's own rayon pool.
    pool: Arc<rayon::ThreadPool>,
}
