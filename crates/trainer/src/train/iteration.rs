//! One iteration: the budget, the save-point restart, the starts' weights, the rollout and
//! the PPO update, the ranks' clock and checksums.

use std::time::Instant;

use anyhow::{Context as _, Result};
use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;

use crate::adapter;
use crate::cluster;
use crate::test_hooks;

use super::Trainer;
use super::metrics_row::Iteration;
use super::state::{CHECKSUM_EVERY_ITERS, STATE_SAVE_EVERY_ITERS, iter_seed};

impl Trainer<'_> {
    /// Samples of one rollout of every rank.
    pub(super) fn samples_per_iteration(&self) -> u64 {
        self.cfg.samples_per_rollout(&self.ppo_cfg)
    }

    /// The samples a run ends at on its sample budget: the last whole iteration within
    /// `max_samples`, so that no checkpoint records more samples than the budget.
    pub(super) fn sample_budget(&self) -> u64 {
        let per_iteration = self.samples_per_iteration().max(1);
        self.cfg.train.max_samples / per_iteration * per_iteration
    }

    /// The sample budget (the next iteration would pass `max_samples`), or the time
    /// budget when one is set, is spent.
    pub(super) fn budget_spent(&self) -> bool {
        self.state.samples >= self.sample_budget()
            || (self.cfg.train.max_minutes > 0.0
                && self.state.wall_secs >= self.cfg.train.max_minutes * 60.0)
    }

    /// At a save point (every [`STATE_SAVE_EVERY_ITERS`] iterations, where a resumed run
    /// starts): every environment starts over from a stream of (seed, iteration), so that
    /// the saved agent and counters are the whole state of training here and a run resumed
    /// from this save goes on bit for bit as this one does. The episodes in progress are
    /// dropped (their steps so far are already learnt from).
    pub(super) fn restart_at_save_point(&mut self) {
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
    pub(super) fn set_start_weights(&mut self) {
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
    pub(super) fn update_start_rates(&mut self) {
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
    pub(super) fn rollout_and_update(&mut self) -> Result<Iteration> {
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
        test_hooks::poison_observations(self.comm, iteration + 1, &mut self.envs);
        self.rollout
            .collect(
                &self.agent,
                &mut self.envs,
                rate,
                iter_seed(self.seed, iteration, 2),
            )
            .with_context(|| {
                format!(
                    "the rollout of iteration {}: training stops; the last checkpoint and \
                     saved state are from before it (continue with --resume after fixing the \
                     cause)",
                    iteration + 1
                )
            })?;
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
        let update = self
            .agent
            .update(
                &batch,
                |n| ppo::rollout::permutation(n, &mut rng),
                self.comm,
            )
            .with_context(|| {
                format!(
                    "the PPO update of iteration {iteration}: training stops; the last \
                     checkpoint and saved state are from before it (continue with --resume \
                     after fixing the cause)"
                )
            })?;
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
    pub(super) fn sync_clock(&mut self, stop: bool) -> bool {
        self.state.wall_secs = self.wall_before + self.started_at.elapsed().as_secs_f64();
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
    pub(super) fn check_ranks_agree(&mut self) -> Result<()> {
        let i = self.state.iteration;
        if !self.comm.is_parallel() || !i.is_multiple_of(CHECKSUM_EVERY_ITERS) {
            return Ok(());
        }
        test_hooks::perturb(self.comm, i, &mut self.agent);
        cluster::check_same_state(self.comm, self.agent.checksum(), i)
    }
}
