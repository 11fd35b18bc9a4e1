//! Rollouts: `T` control steps of `N` environments gathered into preallocated buffers, with
//! the policy forward batched across the environments, then turned into a PPO [`Batch`].
//!
//! Environment `i` of a rollout is environment `first_env + i` of the whole run (several
//! ranks each hold a slice of the run's environments): its exploration noise comes from its
//! own random stream, seeded from the iteration's seed and that global index, and the batch
//! lists samples environment by environment. So the ranks' batches, put one after another,
//! are the batch one process with all the environments collects.

use rand::{Rng, SeedableRng as _};
use rand_pcg::Pcg64Mcg;

use crate::agent::{Agent, Batch};
use crate::gae::{self, StepEnd};

/// What PPO needs from a vectorised environment. Actions are in normalised units.
pub trait Env {
    /// Number of environments.
    fn num_envs(&self) -> usize;
    /// Observation size.
    fn obs_dim(&self) -> usize;
    /// Action size.
    fn act_dim(&self) -> usize;
    /// Current observations, `num_envs × obs_dim`.
    fn obs(&self) -> &[f32];
    /// Steps every environment (resetting those that end) and reports each one's reward and
    /// how its step ended.
    fn step(&mut self, actions: &[f32], rewards: &mut [f32], ends: &mut [StepEnd]);
    /// For environments whose episode ended in the last step, the observation it ended on.
    fn final_obs(&self) -> &[f32];
}

/// One finished training episode.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Episode {
    /// Undiscounted return.
    pub ret: f64,
    /// Length in control steps.
    pub len: usize,
    /// How it ended.
    pub end: StepEnd,
}

/// Rollout buffers, step-major (`t · N + i`).
pub struct Rollout {
    steps: usize,
    envs: usize,
    first_env: usize,
    obs_dim: usize,
    act_dim: usize,
    obs: Vec<f32>,
    actions: Vec<f32>,
    logp: Vec<f32>,
    values: Vec<f32>,
    rewards: Vec<f32>,
    ends: Vec<StepEnd>,
    final_values: Vec<f32>,
    explored: Vec<bool>,
    last_values: Vec<f32>,
    mean: Vec<f32>,
    value_now: Vec<f32>,
    act_now: Vec<f32>,
    rew_now: Vec<f32>,
    end_now: Vec<StepEnd>,
    ep_ret: Vec<f64>,
    ep_len: Vec<usize>,
    /// Episodes that finished during the last [`Rollout::collect`].
    pub episodes: Vec<Episode>,
    /// Wall seconds spent in the policy forward during the last collect.
    pub inference_secs: f64,
    /// Wall seconds spent stepping the environments during the last collect.
    pub env_secs: f64,
}

/// Log-density of `a` under N(`mean`, `std`²) per dimension, summed.
pub fn gaussian_log_prob(a: &[f32], mean: &[f32], std: &[f32]) -> f32 {
    let mut lp = 0.0f32;
    for ((x, m), s) in a.iter().zip(mean).zip(std) {
        let z = (x - m) / s;
        lp += -0.5 * z * z - s.ln() - 0.5 * (2.0 * std::f32::consts::PI).ln();
    }
    lp
}

/// A uniformly random permutation of `0..n` (Fisher–Yates), for minibatch order.
pub fn permutation(n: usize, rng: &mut impl Rng) -> Vec<usize> {
    let mut v: Vec<usize> = (0..n).collect();
    for i in (1..n).rev() {
        let j = rng.random_range(0..=i);
        v.swap(i, j);
    }
    v
}

/// The seed of global environment `env`'s exploration stream in an iteration seeded `seed`.
pub fn noise_seed(seed: u64, env: usize) -> u64 {
    (seed ^ 0x5851_F42D_4C95_7F2D).wrapping_add((env as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15))
}

fn standard_normal(rng: &mut impl Rng) -> f32 {
    // Box–Muller.
    let u1: f64 = rng.random_range(f64::EPSILON..1.0);
    let u2: f64 = rng.random_range(0.0..1.0);
    ((-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()) as f32
}

impl Rollout {
    /// Buffers for `steps` × `envs` samples.
    pub fn new(steps: usize, envs: usize, obs_dim: usize, act_dim: usize) -> Self {
        let n = steps * envs;
        Self {
            steps,
            envs,
            first_env: 0,
            obs_dim,
            act_dim,
            obs: vec![0.0; n * obs_dim],
            actions: vec![0.0; n * act_dim],
            logp: vec![0.0; n],
            values: vec![0.0; n],
            rewards: vec![0.0; n],
            ends: vec![StepEnd::Continue; n],
            final_values: vec![0.0; n],
            explored: vec![false; n],
            last_values: vec![0.0; envs],
            mean: vec![0.0; envs * act_dim],
            value_now: vec![0.0; envs],
            act_now: vec![0.0; envs * act_dim],
            rew_now: vec![0.0; envs],
            end_now: vec![StepEnd::Continue; envs],
            ep_ret: vec![0.0; envs],
            ep_len: vec![0; envs],
            episodes: Vec::new(),
            inference_secs: 0.0,
            env_secs: 0.0,
        }
    }

    /// These are environments `first_env..first_env + envs` of the run (default 0).
    #[must_use]
    pub fn with_first_env(mut self, first_env: usize) -> Self {
        self.first_env = first_env;
        self
    }

    /// Forgets the episodes in progress (their return and length so far), for when the
    /// environments start over ([`Env`] implementations' own restart).
    pub fn restart(&mut self) {
        self.ep_ret.fill(0.0);
        self.ep_len.fill(0);
        self.episodes.clear();
    }

    /// The observations of the last [`Rollout::collect`], `len × obs_dim`.
    pub fn observations(&self) -> &[f32] {
        &self.obs
    }

    /// Samples per rollout.
    pub fn len(&self) -> usize {
        self.steps * self.envs
    }

    /// True for an empty rollout.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Runs the policy in `env` for `steps` control steps. With probability
    /// `exploration_rate` a step samples the Gaussian, otherwise it takes the mean; each
    /// environment draws from its own stream ([`noise_seed`] of `seed` and its global
    /// index). Fails only when libtorch cannot hand over the policy's std.
    pub fn collect(
        &mut self,
        agent: &Agent,
        env: &mut impl Env,
        exploration_rate: f64,
        seed: u64,
    ) -> crate::Result<()> {
        let (n, d, a) = (self.envs, self.obs_dim, self.act_dim);
        let std = agent.std()?;
        let mut rngs: Vec<Pcg64Mcg> = (0..n)
            .map(|i| Pcg64Mcg::seed_from_u64(noise_seed(seed, self.first_env + i)))
            .collect();
        self.episodes.clear();
        self.inference_secs = 0.0;
        self.env_secs = 0.0;
        let mut trunc_rows: Vec<usize> = Vec::new();
        let mut trunc_obs: Vec<f32> = Vec::new();
        let mut trunc_vals: Vec<f32> = Vec::new();
        for t in 0..self.steps {
            let base = t * n;
            self.check_finite("observation", env.obs(), d, t)?;
            self.obs[base * d..(base + n) * d].copy_from_slice(env.obs());
            let t0 = std::time::Instant::now();
            agent.act(
                &self.obs[base * d..(base + n) * d],
                n,
                &mut self.mean,
                &mut self.value_now,
            );
            self.inference_secs += t0.elapsed().as_secs_f64();
            for (i, rng) in rngs.iter_mut().enumerate() {
                let explore = rng.random_range(0.0..1.0) < exploration_rate;
                let m = &self.mean[i * a..(i + 1) * a];
                let out = &mut self.act_now[i * a..(i + 1) * a];
                for k in 0..a {
                    out[k] = if explore {
                        m[k] + std[k] * standard_normal(&mut *rng)
                    } else {
                        m[k]
                    };
                }
                self.logp[base + i] = gaussian_log_prob(out, m, &std);
                self.explored[base + i] = explore;
                self.values[base + i] = self.value_now[i];
            }
            self.actions[base * a..(base + n) * a].copy_from_slice(&self.act_now);
            let t0 = std::time::Instant::now();
            env.step(&self.act_now, &mut self.rew_now, &mut self.end_now);
            self.env_secs += t0.elapsed().as_secs_f64();
            trunc_rows.clear();
            trunc_obs.clear();
            for i in 0..n {
                let k = base + i;
                if self.end_now[i] != StepEnd::Discard && !self.rew_now[i].is_finite() {
                    return Err(crate::Error::NonFinite {
                        what: format!(
                            "the reward of environment {} ({})",
                            self.first_env + i,
                            self.rew_now[i]
                        ),
                        at: format!("rollout step {}", t + 1),
                    });
                }
                self.rewards[k] = self.rew_now[i];
                self.ends[k] = self.end_now[i];
                self.final_values[k] = 0.0;
                self.ep_ret[i] += f64::from(self.rew_now[i]);
                self.ep_len[i] += 1;
                if self.end_now[i] != StepEnd::Continue {
                    self.episodes.push(Episode {
                        ret: self.ep_ret[i],
                        len: self.ep_len[i],
                        end: self.end_now[i],
                    });
                    self.ep_ret[i] = 0.0;
                    self.ep_len[i] = 0;
                }
                if self.end_now[i] == StepEnd::Truncated {
                    trunc_rows.push(i);
                    trunc_obs.extend_from_slice(&env.final_obs()[i * d..(i + 1) * d]);
                }
            }
            if !trunc_rows.is_empty() {
                self.check_finite("final observation", &trunc_obs, d, t)?;
                trunc_vals.resize(trunc_rows.len(), 0.0);
                let t0 = std::time::Instant::now();
                agent.values(&trunc_obs, trunc_rows.len(), &mut trunc_vals);
                self.inference_secs += t0.elapsed().as_secs_f64();
                for (r, v) in trunc_rows.iter().zip(&trunc_vals) {
                    self.final_values[base + r] = *v;
                }
            }
        }
        let t0 = std::time::Instant::now();
        agent.values(env.obs(), n, &mut self.last_values);
        self.inference_secs += t0.elapsed().as_secs_f64();
        Ok(())
    }

    /// An error naming the first entry of `rows` (observations `d` wide, one environment
    /// after another) that is NaN or infinite, at rollout step `t`. The environment ends an
    /// episode whose state is not finite as discarded, and resets it, before its observation
    /// gets here: one that does get here is a bug, and training must not learn from it.
    fn check_finite(&self, what: &str, rows: &[f32], d: usize, t: usize) -> crate::Result<()> {
        match rows.iter().position(|x| !x.is_finite()) {
            None => Ok(()),
            Some(k) => Err(crate::Error::NonFinite {
                what: format!(
                    "{what} {} of environment {} ({})",
                    k % d.max(1),
                    self.first_env + k / d.max(1),
                    rows[k]
                ),
                at: format!("rollout step {}", t + 1),
            }),
        }
    }

    /// GAE over the rollout and the PPO batch of its valid samples (those of discarded
    /// episodes are dropped), environment by environment, in time order within each.
    pub fn to_batch(&self, gamma: f64, lambda: f64) -> Batch {
        let len = self.len();
        let mut adv = vec![0.0; len];
        let mut ret = vec![0.0; len];
        gae::compute(
            &self.rewards,
            &self.values,
            &self.ends,
            &self.final_values,
            &self.last_values,
            gamma as f32,
            lambda as f32,
            &mut adv,
            &mut ret,
        );
        // Samples of a discarded episode: from the Discard step back to the previous end.
        let n = self.envs;
        let mut keep = vec![true; len];
        for i in 0..n {
            let mut discarding = false;
            for t in (0..self.steps).rev() {
                let k = t * n + i;
                match self.ends[k] {
                    StepEnd::Discard => discarding = true,
                    StepEnd::Continue => {}
                    _ => discarding = false,
                }
                if discarding {
                    keep[k] = false;
                }
            }
        }
        let (d, a) = (self.obs_dim, self.act_dim);
        let mut b = Batch::default();
        let env_major = (0..n).flat_map(|i| (0..self.steps).map(move |t| t * n + i));
        for k in env_major.filter(|&k| keep[k]) {
            b.obs.extend_from_slice(&self.obs[k * d..(k + 1) * d]);
            b.actions
                .extend_from_slice(&self.actions[k * a..(k + 1) * a]);
            b.logp.push(self.logp[k]);
            b.adv.push(adv[k]);
            b.returns.push(ret[k]);
            b.explored.push(self.explored[k]);
            b.values.push(self.values[k]);
        }
        b
    }
}
