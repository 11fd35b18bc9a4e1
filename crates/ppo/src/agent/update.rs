//! [`Agent::update`]: one PPO update on an iteration's samples, in phases: the batch as
//! tensors (advantages standardised, value targets normalised), `passes` shuffled passes of
//! minibatch steps (critic, then actor), the KL and clip fraction of the whole batch under
//! the new policy, and the KL rule's new actor rate.
//!
//! Data-parallel (DeepMimic's MPI solver): with several ranks, the batch is the ranks'
//! batches one after another. Every rank draws the same permutation of the whole batch;
//! each minibatch's loss is the sum over the rank's own samples in it divided by the
//! minibatch's size over all ranks, so the gradients summed over ranks (one all-reduce
//! before each optimiser step) are the gradient of the whole minibatch's loss, and every
//! rank takes the same step. Advantage statistics, the KL, the clip fraction and the loss
//! means are sums over ranks too. With one rank every reduction is the identity.

use tch::{Device, Kind, Tensor};

use super::{Agent, Batch, UpdateStats, bound_penalty, clipped_surrogate};
use crate::collective::Collective;
use crate::error::{Error, Result};

/// Added to the advantages' std before dividing by it.
const ADV_STD_EPS: f32 = 1e-5;

/// An iteration's samples as tensors (on the CPU; minibatches are moved to the device).
struct Samples {
    /// This rank's samples.
    n: usize,
    /// The whole batch's samples (all ranks).
    total: usize,
    /// Where this rank's samples start in the whole batch.
    offset: usize,
    /// Explored flags (1 or 0) of the whole batch, for each minibatch's policy weight.
    explored_all: Vec<f32>,
    obs: Tensor,
    actions: Tensor,
    logp: Tensor,
    /// Standardised and clipped advantages.
    adv: Tensor,
    /// Normalised value targets.
    targets: Tensor,
    /// 1 for an explored (sampled) action, 0 for a mean action: the policy loss's weights.
    explored: Tensor,
    /// The action bounds (normalised units) on the device, for the bound loss.
    bound_low: Tensor,
    /// See `bound_low`.
    bound_high: Tensor,
}

/// One minibatch step's losses.
#[derive(Default)]
struct LossSums {
    actor: f64,
    critic: f64,
    bound: f64,
    steps: usize,
}

/// `value`, or an error naming `what` when it is NaN or infinite.
fn finite(what: &str, value: f64) -> Result<f64> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(Error::NonFinite {
            what: format!("{what} ({value})"),
            at: String::new(),
        })
    }
}

/// Advantages standardised over the explored samples of all ranks (`explored` holds 1 or
/// 0), then clipped to ± `clip`.
fn standardised_advantages(
    adv: &[f32],
    explored: &[f32],
    clip: f32,
    comm: &dyn Collective,
) -> Vec<f32> {
    let mut sums = [
        explored.iter().map(|e| f64::from(*e)).sum::<f64>(),
        adv.iter()
            .zip(explored)
            .map(|(x, e)| f64::from(x * e))
            .sum::<f64>(),
    ];
    comm.sum_f64(&mut sums);
    let m = sums[0].max(1.0);
    let mean = sums[1] / m;
    let mut var = [adv
        .iter()
        .zip(explored)
        .map(|(x, e)| f64::from(*e) * (f64::from(*x) - mean).powi(2))
        .sum::<f64>()];
    comm.sum_f64(&mut var);
    let std = (var[0] / m).sqrt() as f32 + ADV_STD_EPS;
    let mean = mean as f32;
    adv.iter()
        .map(|x| ((x - mean) / std).clamp(-clip, clip))
        .collect()
}

/// The sizes of every rank's batch, this rank's `n` among them.
fn batch_sizes(n: usize, comm: &dyn Collective) -> Vec<usize> {
    comm.gather_u64(n as u64)
        .into_iter()
        .map(|x| x as usize)
        .collect()
}

impl Agent {
    /// One PPO update over `batch` (this rank's part of the iteration's samples, with
    /// `comm` the ranks: [`crate::Single`] for one process); `shuffle(n)` returns a
    /// permutation of 0..n (the caller's seeded generator, the same on every rank, so the
    /// update is reproducible).
    pub fn update(
        &mut self,
        batch: &Batch,
        mut shuffle: impl FnMut(usize) -> Vec<usize>,
        comm: &dyn Collective,
    ) -> Result<UpdateStats> {
        let mut stats = UpdateStats {
            actor_lr: self.actor_lr * self.actor_lr_factor,
            ..UpdateStats::default()
        };
        let samples = self.samples(batch, comm);
        let total = samples.total;
        if total == 0 {
            return Ok(stats);
        }
        let mb = self.cfg.minibatch.min(total);
        let mut sums = LossSums::default();
        let mut dropped = 0usize;
        for pass in 0..self.cfg.passes {
            let perm = shuffle(total);
            for (k, chunk) in perm.chunks(mb).enumerate() {
                if (chunk.len() as f64) < self.cfg.min_minibatch_fraction * mb as f64
                    && sums.steps > 0
                {
                    dropped += chunk.len();
                    continue;
                }
                self.minibatch_step(&samples, chunk, &mut sums, comm)
                    .map_err(|e| e.at(&format!("pass {}, minibatch {}", pass + 1, k + 1)))?;
            }
        }
        self.check_weights_finite()?;
        let (kl, clip_fraction) = self.kl_and_clip_fraction(&samples, comm)?;
        let steps = sums.steps.max(1) as f64;
        let mut losses = [sums.actor, sums.critic, sums.bound];
        comm.sum_f64(&mut losses);
        stats.actor_loss = losses[0] / steps;
        stats.critic_loss = losses[1] / steps;
        stats.bound_loss = losses[2] / steps;
        stats.approx_kl = kl;
        stats.clip_fraction = clip_fraction;
        stats.steps = sums.steps;
        stats.dropped_samples = dropped;
        self.adapt_actor_lr(kl);
        Ok(stats)
    }

    /// An error unless every weight of both networks is finite (after an update).
    fn check_weights_finite(&self) -> Result<()> {
        for (name, t) in self.vs.variables() {
            let sum = f64::try_from(t.abs().sum(Kind::Double))?;
            if !sum.is_finite() {
                return Err(Error::NonFinite {
                    what: format!("the weights {name}"),
                    at: "after the update".into(),
                });
            }
        }
        Ok(())
    }

    /// The batch as tensors, advantages standardised and value targets normalised, with
    /// where it sits in the whole batch of all ranks.
    fn samples(&self, batch: &Batch, comm: &dyn Collective) -> Samples {
        let n = batch.len();
        let sizes = batch_sizes(n, comm);
        let offset: usize = sizes[..comm.rank()].iter().sum();
        let total: usize = sizes.iter().sum();
        let d = self.spaces.obs_dim as i64;
        let a = self.spaces.act_dim as i64;
        let explored: Vec<f32> = batch
            .explored
            .iter()
            .map(|e| f32::from(u8::from(*e)))
            .collect();
        let adv = standardised_advantages(&batch.adv, &explored, self.cfg.adv_clip as f32, comm);
        let mut explored_all = vec![0.0f32; total];
        explored_all[offset..offset + n].copy_from_slice(&explored);
        comm.sum_f32(&mut explored_all);
        let vmax = (1.0 / (1.0 - self.cfg.gamma)) as f32;
        let targets: Vec<f32> = batch
            .returns
            .iter()
            .map(|r| (r.clamp(0.0, vmax) - self.value_offset as f32) / self.value_scale as f32)
            .collect();
        Samples {
            n,
            total,
            offset,
            explored_all,
            obs: Tensor::from_slice(&batch.obs).view([n as i64, d]),
            actions: Tensor::from_slice(&batch.actions).view([n as i64, a]),
            logp: Tensor::from_slice(&batch.logp),
            adv: Tensor::from_slice(&adv),
            targets: Tensor::from_slice(&targets),
            explored: Tensor::from_slice(&explored),
            bound_low: Tensor::from_slice(&self.spaces.bound_low).to_device(self.device),
            bound_high: Tensor::from_slice(&self.spaces.bound_high).to_device(self.device),
        }
    }

    /// One optimiser step of the critic, then of the actor, on the samples `chunk` (indices
    /// into the whole batch; this rank computes the part of the loss of its own samples
    /// there, and the gradients are summed over ranks before each step).
    fn minibatch_step(
        &mut self,
        s: &Samples,
        chunk: &[usize],
        sums: &mut LossSums,
        comm: &dyn Collective,
    ) -> Result<()> {
        let local: Vec<i64> = chunk
            .iter()
            .filter(|&&g| g >= s.offset && g < s.offset + s.n)
            .map(|&g| (g - s.offset) as i64)
            .collect();
        let rows = chunk.len() as f64;
        let wsum = chunk
            .iter()
            .map(|&g| f64::from(s.explored_all[g]))
            .sum::<f64>()
            .max(1.0);
        let idx = Tensor::from_slice(&local);
        let dev = |t: &Tensor| t.index_select(0, &idx).to_device(self.device);
        let x = (dev(&s.obs) - &self.obs_mean) / &self.obs_std;
        // Critic.
        let v = self.critic.forward(&x).flatten(0, -1);
        let critic_loss = (v - dev(&s.targets)).square().sum(Kind::Float) * (0.5 / rows);
        let critic_value = finite("the critic loss", f64::try_from(&critic_loss)?)?;
        self.critic_opt.zero_grad();
        critic_loss.backward();
        self.critic_opt.all_reduce_grads(comm);
        finite(
            "the critic's gradient norm",
            self.critic_opt.clip_grad_norm(self.cfg.grad_clip_norm)?,
        )?;
        self.critic_opt.step(self.cfg.critic_lr);
        // Actor.
        let mean = self.actor.forward(&x);
        let logp = self.log_prob(&mean, &dev(&s.actions));
        let ratio = (logp - dev(&s.logp)).exp();
        let w = dev(&s.explored);
        let surr = clipped_surrogate(&ratio, &dev(&s.adv), self.cfg.clip);
        let actor_loss = -(surr * &w).sum(Kind::Float) / wsum;
        let bound = bound_penalty(&mean, &s.bound_low, &s.bound_high).sum(Kind::Float) / rows;
        let loss = &actor_loss + &bound * self.cfg.action_bound_weight;
        let actor_value = finite("the actor loss", f64::try_from(&actor_loss)?)?;
        let bound_value = finite("the action-bound loss", f64::try_from(&bound)?)?;
        self.actor_opt.zero_grad();
        loss.backward();
        self.actor_opt.all_reduce_grads(comm);
        finite(
            "the actor's gradient norm",
            self.actor_opt.clip_grad_norm(self.cfg.grad_clip_norm)?,
        )?;
        self.actor_opt.step(self.actor_lr * self.actor_lr_factor);
        sums.actor += actor_value;
        sums.critic += critic_value;
        sums.bound += bound_value;
        sums.steps += 1;
        Ok(())
    }

    /// The approximate KL (old log-probability minus new, averaged) and the fraction of
    /// ratios outside the clip range, over the explored samples of all ranks under the new
    /// policy.
    fn kl_and_clip_fraction(&self, s: &Samples, comm: &dyn Collective) -> Result<(f64, f64)> {
        let mut sums = tch::no_grad(|| -> Result<[f64; 3]> {
            let x = (s.obs.to_device(self.device) - &self.obs_mean) / &self.obs_std;
            let mean = self.actor.forward(&x);
            let logp = self
                .log_prob(&mean, &s.actions.to_device(self.device))
                .to_device(Device::Cpu);
            let diff = &s.logp - &logp;
            let w = &s.explored;
            let sum = |t: Tensor| f64::try_from(t.sum(Kind::Double));
            let ratio = (-&diff).exp();
            let clipped = (ratio - 1.0).abs().gt(self.cfg.clip).to_kind(Kind::Float);
            Ok([sum(&diff * w)?, sum(clipped * w)?, sum(w.shallow_clone())?])
        })?;
        comm.sum_f64(&mut sums);
        let wsum = sums[2].max(1.0);
        let kl = finite("the approximate KL", sums[0] / wsum)?;
        Ok((kl, sums[1] / wsum))
    }

    /// The KL rule (with `kl_target` > 0): the actor rate is divided by `kl_lr_factor` after
    /// an update whose KL is above twice the target, multiplied by it below half, and kept
    /// in `actor_lr_range`; held while the rate decays (a factor below 1).
    fn adapt_actor_lr(&mut self, kl: f64) {
        if self.cfg.kl_target <= 0.0 || self.actor_lr_factor < 1.0 {
            return;
        }
        if kl > 2.0 * self.cfg.kl_target {
            self.actor_lr /= self.cfg.kl_lr_factor;
        } else if kl < 0.5 * self.cfg.kl_target {
            self.actor_lr *= self.cfg.kl_lr_factor;
        }
        let [lo, hi] = self.cfg.actor_lr_range;
        self.actor_lr = self.actor_lr.clamp(lo, hi);
    }
}

#[cfg(test)]
mod tests {
    use super::standardised_advantages;
    use crate::collective::Single;

    #[test]
    fn a_weight_gone_to_nan_is_named() {
        let cfg = crate::PpoConfig {
            actor_hidden: Some(vec![4]),
            critic_hidden: Some(vec![4]),
            ..crate::PpoConfig::default()
        }
        .resolve()
        .unwrap();
        let spaces = crate::Spaces {
            obs_dim: 2,
            act_dim: 1,
            fixed_obs: vec![],
            action_offset: vec![0.0],
            action_scale: vec![1.0],
            bound_low: vec![-1.0],
            bound_high: vec![1.0],
        };
        let agent = crate::Agent::new(cfg, spaces).unwrap();
        assert!(agent.check_weights_finite().is_ok());
        let (name, t) = agent.vs.variables().into_iter().next().unwrap();
        tch::no_grad(|| {
            let _ = t.shallow_clone().view(-1).get(0).fill_(f64::NAN);
        });
        let err = agent.check_weights_finite().unwrap_err().to_string();
        assert!(
            err.contains(&format!("the weights {name}")) && err.contains("not finite"),
            "{err}"
        );
    }

    #[test]
    fn advantages_are_standardised_over_explored_samples_only() {
        // By hand: explored advantages 1 and 3 have mean 2 and (population) std 1; the
        // unexplored 100 is standardised with them but does not move them: (100 − 2)/1 = 98,
        // clipped to 4.
        let out = standardised_advantages(&[1.0, 3.0, 100.0], &[1.0, 1.0, 0.0], 4.0, &Single);
        let want = [-1.0 / (1.0 + 1e-5), 1.0 / (1.0 + 1e-5), 4.0];
        for (o, w) in out.iter().zip(want) {
            assert!((o - w).abs() < 1e-6, "{out:?}");
        }
    }
}
