//! [`VecEnv`]: N environments stepped side by side in rayon threads, with flat preallocated
//! buffers. Environment `i` owns its world and its random stream (seeded from the base seed
//! and `i`), so the results do not depend on the number of threads. A `VecEnv` may hold a
//! slice `first..first + N` of a run's environments (one rank's share): environment
//! `first + i` is seeded by its index in the run, so the ranks' slices together are the
//! environments one process would hold.
//!
//! The environments step in the rayon pool the `VecEnv` is given
//! ([`VecEnv::new_slice_in`]; the trainer's is the run's own, of `[train] threads`), or
//! else in rayon's global pool.
//!
//! An environment whose episode ends is reset within the same step: `obs` then holds the new
//! episode's first observation and `final_obs` the observation the episode ended on (needed
//! to bootstrap the value after a time limit).

use std::sync::Arc;

use rayon::prelude::*;

use crate::env::{EnvCounters, EnvModel, ImitationEnv, StepInfo};
use crate::error::Result;
use crate::start_sampler::{StartCounts, StartWeights};
use crate::termination::Done;

/// The seed of environment `index` from the run's base `seed` (MimicKit: seed + 41 · rank).
pub fn env_seed(seed: u64, index: usize) -> u64 {
    seed.wrapping_add(41u64.wrapping_mul(index as u64))
}

/// N imitation environments.
pub struct VecEnv {
    envs: Vec<ImitationEnv>,
    /// The run's index of environment 0 here.
    first: usize,
    obs_dim: usize,
    act_dim: usize,
    obs: Vec<f32>,
    final_obs: Vec<f32>,
    infos: Vec<StepInfo>,
    /// The pool the environments step in; `None`: rayon's global pool.
    pool: Option<Arc<rayon::ThreadPool>>,
}

/// Runs `f` in `pool` (its parallel iterators then use the pool's threads), or here, with
/// rayon's global pool, without one.
pub fn in_pool<R: Send>(pool: Option<&rayon::ThreadPool>, f: impl FnOnce() -> R + Send) -> R {
    match pool {
        Some(p) => p.install(f),
        None => f(),
    }
}

impl VecEnv {
    /// `num_envs` environments of `model`, seeded from `seed`, each reset once.
    pub fn new(model: Arc<EnvModel>, num_envs: usize, seed: u64) -> Result<Self> {
        Self::new_slice(model, 0, num_envs, seed)
    }

    /// Environments `first..first + num_envs` of a run of `model` seeded from `seed`
    /// (environment `first + i` gets `env_seed(seed, first + i)`), each reset once.
    pub fn new_slice(
        model: Arc<EnvModel>,
        first: usize,
        num_envs: usize,
        seed: u64,
    ) -> Result<Self> {
        Self::new_slice_in(None, model, first, num_envs, seed)
    }

    /// [`VecEnv::new_slice`] stepping (and resetting) in `pool` (`None`: rayon's global pool).
    pub fn new_slice_in(
        pool: Option<Arc<rayon::ThreadPool>>,
        model: Arc<EnvModel>,
        first: usize,
        num_envs: usize,
        seed: u64,
    ) -> Result<Self> {
        let obs_dim = model.obs_dim();
        let act_dim = model.act_dim();
        let envs = (first..first + num_envs)
            .map(|i| ImitationEnv::new(Arc::clone(&model), env_seed(seed, i)))
            .collect::<Result<Vec<_>>>()?;
        let mut v = Self {
            envs,
            first,
            obs_dim,
            act_dim,
            obs: vec![0.0; num_envs * obs_dim],
            final_obs: vec![0.0; num_envs * obs_dim],
            infos: vec![StepInfo::default(); num_envs],
            pool,
        };
        v.reset_all();
        Ok(v)
    }

    /// Starts over as [`VecEnv::new_slice`] with `seed` would, without rebuilding the
    /// worlds: environment `first + i` gets the random stream `env_seed(seed, first + i)`
    /// and a new episode. The
    /// episodes in progress are dropped. The trainer does this at every state save, so that
    /// a run resumed from that save continues exactly as the uninterrupted run does.
    pub fn restart(&mut self, seed: u64) {
        let mut obs = std::mem::take(&mut self.obs);
        self.restart_into(seed, &mut obs);
        self.obs = obs;
    }

    /// [`VecEnv::restart`] writing the first observations into `obs`, as
    /// [`VecEnv::reset_all_into`].
    ///
    /// # Panics
    /// When `obs` has the wrong length.
    pub fn restart_into(&mut self, seed: u64, obs: &mut [f32]) {
        for (i, env) in self.envs.iter_mut().enumerate() {
            env.reseed(env_seed(seed, self.first + i));
        }
        self.final_obs.fill(0.0);
        self.infos.fill(StepInfo::default());
        self.reset_all_into(obs);
    }

    /// Resets every environment.
    pub fn reset_all(&mut self) {
        let mut obs = std::mem::take(&mut self.obs);
        self.reset_all_into(&mut obs);
        self.obs = obs;
    }

    /// [`VecEnv::reset_all`] writing the first observations into `obs` (`num_envs ×
    /// obs_dim`), a buffer the caller owns, instead of [`VecEnv::obs`] (which keeps what was
    /// last written into it). The Python package writes into a NumPy array this way.
    ///
    /// # Panics
    /// When `obs` has the wrong length.
    pub fn reset_all_into(&mut self, obs: &mut [f32]) {
        let d = self.obs_dim;
        assert_eq!(
            obs.len(),
            self.envs.len() * d,
            "observations of the wrong size"
        );
        let envs = &mut self.envs;
        in_pool(self.pool.as_deref(), || {
            envs.par_iter_mut()
                .zip(obs.par_chunks_mut(d))
                .for_each(|(env, obs)| env.reset(obs));
        });
    }

    /// Steps every environment with its slice of `actions` (physical units, `num_envs ×
    /// act_dim`), resetting those that end.
    ///
    /// # Panics
    /// When `actions` has the wrong length.
    pub fn step(&mut self, actions: &[f32]) {
        let mut obs = std::mem::take(&mut self.obs);
        self.step_into(actions, &mut obs);
        self.obs = obs;
    }

    /// [`VecEnv::step`] writing the new observations into `obs` (`num_envs × obs_dim`), a
    /// buffer the caller owns, instead of [`VecEnv::obs`] (which keeps what was last written
    /// into it); [`VecEnv::final_obs`] and [`VecEnv::infos`] are updated as by `step`.
    ///
    /// # Panics
    /// When `actions` or `obs` have the wrong length.
    pub fn step_into(&mut self, actions: &[f32], obs: &mut [f32]) {
        let (d, a) = (self.obs_dim, self.act_dim);
        assert_eq!(
            actions.len(),
            self.envs.len() * a,
            "actions of the wrong size"
        );
        assert_eq!(
            obs.len(),
            self.envs.len() * d,
            "observations of the wrong size"
        );
        let (envs, final_obs, infos) = (&mut self.envs, &mut self.final_obs, &mut self.infos);
        in_pool(self.pool.as_deref(), || {
            envs.par_iter_mut()
                .zip(obs.par_chunks_mut(d))
                .zip(final_obs.par_chunks_mut(d))
                .zip(infos.par_iter_mut())
                .zip(actions.par_chunks(a))
                .for_each(|((((env, obs), final_obs), info), act)| {
                    *info = env.step(act, obs);
                    if info.done != Done::Running {
                        final_obs.copy_from_slice(obs);
                        env.reset(obs);
                    }
                });
        });
    }

    /// Number of environments.
    pub fn num_envs(&self) -> usize {
        self.envs.len()
    }

    /// Observation size.
    pub fn obs_dim(&self) -> usize {
        self.obs_dim
    }

    /// Action size.
    pub fn act_dim(&self) -> usize {
        self.act_dim
    }

    /// Current observations, `num_envs × obs_dim`: those of the last `new`, `restart`,
    /// `reset_all` or `step` (the `_into` variants write into the caller's buffer instead).
    pub fn obs(&self) -> &[f32] {
        &self.obs
    }

    /// For environments whose episode ended in the last step: the last observation of that
    /// episode (`num_envs × obs_dim`; other rows are stale; all zeros after
    /// [`Done::Invalid`], whose episode is to be discarded).
    pub fn final_obs(&self) -> &[f32] {
        &self.final_obs
    }

    /// Reward and end state of each environment's last step.
    pub fn infos(&self) -> &[StepInfo] {
        &self.infos
    }

    /// The environments (for measurements and the viewer).
    pub fn envs(&self) -> &[ImitationEnv] {
        &self.envs
    }

    /// Sets every environment's time limit (s) for the episodes they start from now on
    /// (`f64::INFINITY`: none).
    pub fn set_time_limit_secs(&mut self, secs: f64) {
        for e in &mut self.envs {
            e.set_time_limit_secs(secs);
        }
    }

    /// Draws every environment's starts from now on by `weights` (fall-weighted starts).
    pub fn set_start_weights(&mut self, weights: StartWeights) {
        let w = Arc::new(weights);
        for e in &mut self.envs {
            e.set_start_weights(Arc::clone(&w));
        }
    }

    /// The start outcomes of every environment since the last call, summed, and clears
    /// them (see [`ImitationEnv::take_start_outcomes`]).
    pub fn take_start_outcomes(&mut self) -> StartCounts {
        let mut taken = self.envs.iter_mut().map(|e| e.take_start_outcomes());
        let mut sum = taken.next().unwrap_or_default();
        for counts in taken {
            sum.add(&counts);
        }
        sum
    }

    /// Counters summed over the environments.
    pub fn counters(&self) -> EnvCounters {
        self.envs.iter().fold(EnvCounters::default(), |mut acc, e| {
            let c = e.counters();
            acc.episodes += c.episodes;
            acc.invalid_episodes += c.invalid_episodes;
            acc.steps += c.steps;
            acc.physics_nanos += c.physics_nanos;
            acc.physics_steps += c.physics_steps;
            acc
        })
    }
}
