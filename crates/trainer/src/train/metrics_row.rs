//! The metrics row of an iteration (`runspec::MetricsRow`, one line of metrics.jsonl), built
//! from what the iteration's phases produced.

use std::time::Instant;

use runspec::MetricsRow;

use super::TrainerState;
use crate::adapter;

/// What one iteration's rollout and update produced, for the metrics row.
pub struct Iteration {
    /// Samples before this iteration (for the checkpoints kept at sample counts).
    pub samples: u64,
    /// The rollout's length over all ranks.
    pub len: usize,
    /// Reward terms and episode ends summed over the rollout.
    pub stats: adapter::StepStats,
    /// Mean return of the episodes that ended (none: null).
    pub train_return: Option<f64>,
    /// Mean length of those episodes.
    pub episode_len: Option<f64>,
    /// The PPO update's losses, KL, clip fraction and learning rate.
    pub update: ppo::UpdateStats,
    /// The critic's explained variance on the batch.
    pub explained_variance: f64,
    /// Exploration rate of the rollout.
    pub exploration_rate: f64,
    /// Training episode time limit (s).
    pub time_limit_secs: f64,
    /// When the iteration started (its row measures samples/s from here).
    pub started: Instant,
    /// Wall seconds of the rollout, of rapier's step (CPU, all threads), of inference, of
    /// environment stepping, and of the update.
    pub rollout_secs: f64,
    pub physics_cpu_secs: f64,
    pub inference_secs: f64,
    pub env_secs: f64,
    pub update_secs: f64,
}

/// The ranks' share of an iteration, for the metrics row.
#[derive(Clone, Copy, Debug, Default)]
pub struct Traffic {
    /// Ranks.
    pub ranks: usize,
    /// Seconds in collectives.
    pub secs: f64,
    /// Bytes handed to collectives.
    pub bytes: u64,
}

/// The row of the iteration `it` that brought the trainer to `state`, whose test phase (if
/// any) took `test_secs`. Test fields repeat the latest test; reward terms are means per step.
pub fn build(state: &TrainerState, it: &Iteration, test_secs: f64, traffic: Traffic) -> MetricsRow {
    let iter_secs = it.started.elapsed().as_secs_f64();
    let stats = &it.stats;
    let ends = (stats.falls + stats.time_limits + stats.successes + stats.invalid).max(1);
    let term = |k: usize| stats.terms[k] / stats.steps.max(1) as f64;
    let test = state.last_test.as_ref();
    let upd = &it.update;
    MetricsRow {
        iteration: state.iteration,
        samples: state.samples,
        wall_secs: state.wall_secs,
        samples_per_s: it.len as f64 / iter_secs,
        train_return: it.train_return,
        test_return: test.map(|t| t.mean_return),
        normalized_return: test.map(|t| t.normalized_return),
        test_episode_len: test.map(|t| t.episode_len_mean),
        tested: test_secs > 0.0,
        episode_len_mean: it.episode_len,
        fall_rate: stats.falls as f64 / ends as f64,
        pose_termination_rate: Some(stats.pose_terminations as f64 / ends as f64),
        invalid_episodes: stats.invalid,
        reward_pose: term(0),
        reward_vel: term(1),
        reward_end_effector: term(2),
        reward_root: term(3),
        reward_com: term(4),
        actor_loss: upd.actor_loss,
        critic_loss: upd.critic_loss,
        bound_loss: upd.bound_loss,
        approx_kl: upd.approx_kl,
        clip_fraction: upd.clip_fraction,
        minibatch_dropped_samples: upd.dropped_samples as u64,
        explained_variance: it.explained_variance,
        actor_lr: upd.actor_lr,
        exploration_rate: it.exploration_rate,
        time_limit_secs: it.time_limit_secs,
        secs_rollout: it.rollout_secs,
        secs_physics_cpu: it.physics_cpu_secs,
        secs_inference: it.inference_secs,
        secs_env: it.env_secs,
        secs_update: it.update_secs,
        secs_test: test_secs,
        ranks: traffic.ranks as u64,
        secs_allreduce: traffic.secs,
        allreduce_bytes: traffic.bytes,
    }
}
