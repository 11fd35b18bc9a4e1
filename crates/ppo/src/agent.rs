//! The PPO agent: actor and critic MLPs on libtorch, the Gaussian policy, the observation
//! normaliser, the update, and export to a `policy` checkpoint.
//!
//! Conventions (DeepMimic v2018, docs/DEEPMIMIC.md §7): the actor outputs the action mean in
//! normalised units; the policy is N(mean, std²) with a state-independent std; the critic
//! outputs a normalised value, `V = offset + scale · out` with `offset = scale = ½ / (1 − γ)`
//! (rewards in [0, 1]: V in [0, 1/(1 − γ)], i.e. (V − 10)/10 for γ = 0.95).

use std::collections::BTreeMap;
use std::path::Path;

use tch::nn::{self, Module};
use tch::{Device, Kind, Tensor};

use crate::config::{DeviceKind, Resolved};
use crate::error::{Error, Result};
use crate::normalizer::RunningNorm;
use crate::optim::Optim;

/// Sizes and fixed normalisation of the environment the agent is built for.
#[derive(Clone, Debug, PartialEq)]
pub struct Spaces {
    /// Observation size.
    pub obs_dim: usize,
    /// Action size.
    pub act_dim: usize,
    /// Observation dimensions with fixed normalisation: (index, mean, std).
    pub fixed_obs: Vec<(usize, f32, f32)>,
    /// Action = offset + scale · normalised action.
    pub action_offset: Vec<f32>,
    /// See `action_offset`.
    pub action_scale: Vec<f32>,
    /// Action bounds in normalised units (for the bound loss).
    pub bound_low: Vec<f32>,
    /// See `bound_low`.
    pub bound_high: Vec<f32>,
}

/// A batch for [`Agent::update`] (rows = samples; only valid samples).
#[derive(Clone, Debug, Default)]
pub struct Batch {
    /// Observations, `rows × obs_dim`.
    pub obs: Vec<f32>,
    /// Normalised actions taken, `rows × act_dim`.
    pub actions: Vec<f32>,
    /// Log-probabilities of the actions when taken.
    pub logp: Vec<f32>,
    /// Advantages (raw; standardised and clipped by the update).
    pub adv: Vec<f32>,
    /// Value targets (returns).
    pub returns: Vec<f32>,
    /// Whether the action was sampled (exploratory); only these enter the policy loss.
    pub explored: Vec<bool>,
    /// The critic's values when the samples were taken.
    pub values: Vec<f32>,
}

impl Batch {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.logp.len()
    }

    /// True when empty.
    pub fn is_empty(&self) -> bool {
        self.logp.is_empty()
    }

    /// Explained variance of the values against the returns, `1 − Var(R − V) / Var(R)`.
    pub fn explained_variance(&self) -> f64 {
        let n = self.returns.len();
        if n < 2 {
            return 0.0;
        }
        let r: Vec<f64> = self.returns.iter().map(|x| f64::from(*x)).collect();
        let d: Vec<f64> = r
            .iter()
            .zip(&self.values)
            .map(|(r, v)| r - f64::from(*v))
            .collect();
        let var = |x: &[f64]| {
            let m = x.iter().sum::<f64>() / x.len() as f64;
            x.iter().map(|y| (y - m).powi(2)).sum::<f64>() / x.len() as f64
        };
        let vr = var(&r);
        if vr <= 1e-12 { 0.0 } else { 1.0 - var(&d) / vr }
    }
}

/// What one update did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct UpdateStats {
    /// Mean actor (clipped surrogate) loss.
    pub actor_loss: f64,
    /// Mean critic loss (normalised values).
    pub critic_loss: f64,
    /// Mean action-bound loss.
    pub bound_loss: f64,
    /// Approximate KL between the old and new policy over the batch.
    pub approx_kl: f64,
    /// Fraction of policy samples whose ratio was clipped.
    pub clip_fraction: f64,
    /// Actor learning rate used.
    pub actor_lr: f64,
    /// Minibatch steps taken.
    pub steps: usize,
    /// Samples left out of the update, summed over passes: a last minibatch of a pass under
    /// half the minibatch size is skipped (a step on so few samples is mostly noise); 0
    /// when the batch divides into minibatches.
    pub dropped_samples: usize,
}

struct Net {
    layers: Vec<nn::Linear>,
}

impl Net {
    fn new(path: nn::Path<'_>, sizes: &[usize], out_scale: Option<f64>) -> Self {
        let mut layers = Vec::new();
        for i in 0..sizes.len() - 1 {
            let last = i + 2 == sizes.len();
            let cfg = match (last, out_scale) {
                (true, Some(s)) => nn::LinearConfig {
                    ws_init: nn::Init::Uniform { lo: -s, up: s },
                    bs_init: Some(nn::Init::Const(0.0)),
                    bias: true,
                },
                _ => nn::LinearConfig {
                    ws_init: nn::init::DEFAULT_KAIMING_UNIFORM,
                    bs_init: Some(nn::Init::Const(0.0)),
                    bias: true,
                },
            };
            layers.push(nn::linear(
                &path / format!("l{i}"),
                sizes[i] as i64,
                sizes[i + 1] as i64,
                cfg,
            ));
        }
        Self { layers }
    }

    fn forward(&self, x: &Tensor) -> Tensor {
        let mut h = x.shallow_clone();
        let n = self.layers.len();
        for (i, l) in self.layers.iter().enumerate() {
            h = l.forward(&h);
            if i + 1 < n {
                h = h.relu();
            }
        }
        h
    }

    fn params(&self) -> Vec<(Tensor, bool)> {
        let mut out = Vec::new();
        for l in &self.layers {
            out.push((l.ws.shallow_clone(), true));
            if let Some(b) = &l.bs {
                out.push((b.shallow_clone(), false));
            }
        }
        out
    }

    fn export(&self) -> Result<policy::Mlp> {
        let layers = self
            .layers
            .iter()
            .map(|l| {
                let w = l.ws.to_device(Device::Cpu).to_kind(Kind::Float);
                let size = w.size();
                let bias = match &l.bs {
                    Some(b) => Vec::<f32>::try_from(b.to_device(Device::Cpu).to_kind(Kind::Float))?,
                    None => vec![0.0; size[0] as usize],
                };
                Ok(policy::Linear {
                    inputs: size[1] as usize,
                    outputs: size[0] as usize,
                    weight: Vec::<f32>::try_from(w.flatten(0, -1))?,
                    bias,
                })
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(policy::Mlp { layers })
    }
}

/// The PPO agent.
pub struct Agent {
    /// The resolved settings.
    pub cfg: Resolved,
    /// Sizes and fixed normalisation.
    pub spaces: Spaces,
    device: Device,
    vs: nn::VarStore,
    actor: Net,
    critic: Net,
    log_std: Tensor,
    actor_opt: Optim,
    critic_opt: Optim,
    /// The observation normaliser.
    pub norm: RunningNorm,
    /// The actor learning rate now (adapted when `kl_target` > 0).
    pub actor_lr: f64,
    obs_mean: Tensor,
    obs_std: Tensor,
    value_offset: f64,
    value_scale: f64,
}

/// PPO's clipped surrogate per sample, `min(ρ·A, clip(ρ, 1 − ε, 1 + ε)·A)`.
pub fn clipped_surrogate(ratio: &Tensor, adv: &Tensor, clip: f64) -> Tensor {
    (ratio * adv).minimum(&(ratio.clamp(1.0 - clip, 1.0 + clip) * adv))
}

/// The action-bound penalty per sample (DeepMimic): `½ Σ_d (min(μ − lo, 0)² + max(μ − hi, 0)²)`.
pub fn bound_penalty(mean: &Tensor, lo: &Tensor, hi: &Tensor) -> Tensor {
    ((mean - lo).clamp_max(0.0).square() + (mean - hi).clamp_min(0.0).square()).sum_dim_intlist(
        [1i64].as_slice(),
        false,
        Kind::Float,
    ) * 0.5
}

/// The device named in the configuration, checked.
pub fn device(kind: DeviceKind) -> Result<Device> {
    match kind {
        DeviceKind::Cpu => Ok(Device::Cpu),
        DeviceKind::Cuda => {
            if tch::Cuda::is_available() {
                Ok(Device::Cuda(0))
            } else {
                Err(Error::Device(
                    "ppo.device = \"cuda\", but libtorch sees no CUDA device (no GPU, or no \
                     driver); use device = \"cpu\""
                        .into(),
                ))
            }
        }
    }
}

impl Agent {
    /// A fresh agent (weights drawn from libtorch's generator; call `tch::manual_seed` first).
    pub fn new(cfg: Resolved, spaces: Spaces) -> Result<Self> {
        let device = device(cfg.device)?;
        let vs = nn::VarStore::new(device);
        let root = vs.root();
        let mut a_sizes = vec![spaces.obs_dim];
        a_sizes.extend(&cfg.actor_hidden);
        a_sizes.push(spaces.act_dim);
        let mut c_sizes = vec![spaces.obs_dim];
        c_sizes.extend(&cfg.critic_hidden);
        c_sizes.push(1);
        let actor = Net::new(&root / "actor", &a_sizes, Some(cfg.actor_init_output_scale));
        let critic = Net::new(&root / "critic", &c_sizes, None);
        let log_std = if cfg.learn_std {
            root.var(
                "log_std",
                &[spaces.act_dim as i64],
                nn::Init::Const(cfg.action_std.ln()),
            )
        } else {
            Tensor::full(
                [spaces.act_dim as i64],
                cfg.action_std.ln(),
                (Kind::Float, device),
            )
        };
        let mut actor_params = actor.params();
        if cfg.learn_std {
            actor_params.push((log_std.shallow_clone(), false));
        }
        let actor_opt = Optim::new(
            cfg.optimizer,
            actor_params,
            cfg.momentum,
            cfg.actor_weight_decay,
        );
        let critic_opt = Optim::new(cfg.optimizer, critic.params(), cfg.momentum, 0.0);
        let norm = RunningNorm::new(
            spaces.obs_dim,
            &spaces.fixed_obs,
            cfg.normalizer_samples,
            cfg.normalizer_std_floor as f32,
        );
        let value_scale = 0.5 / (1.0 - cfg.gamma);
        let mut a = Self {
            actor_lr: cfg.actor_lr,
            device,
            vs,
            actor,
            critic,
            log_std,
            actor_opt,
            critic_opt,
            norm,
            obs_mean: Tensor::zeros([spaces.obs_dim as i64], (Kind::Float, device)),
            obs_std: Tensor::ones([spaces.obs_dim as i64], (Kind::Float, device)),
            value_offset: value_scale,
            value_scale,
            cfg,
            spaces,
        };
        a.refresh_norm();
        Ok(a)
    }

    /// Re-reads the normaliser's statistics into the networks' input transform.
    pub fn refresh_norm(&mut self) {
        let (m, s) = self.norm.mean_std();
        self.obs_mean = Tensor::from_slice(&m).to_device(self.device);
        self.obs_std = Tensor::from_slice(&s).to_device(self.device);
    }

    fn input(&self, obs: &[f32], rows: usize) -> Tensor {
        let x = Tensor::from_slice(obs)
            .view([rows as i64, self.spaces.obs_dim as i64])
            .to_device(self.device);
        (x - &self.obs_mean) / &self.obs_std
    }

    /// The policy std in normalised units, per action dimension.
    pub fn std(&self) -> Result<Vec<f32>> {
        Ok(Vec::<f32>::try_from(
            self.log_std.exp().to_device(Device::Cpu),
        )?)
    }

    /// Action means (normalised units, `rows × act_dim`) and values (`rows`) of `obs`.
    pub fn act(&self, obs: &[f32], rows: usize, mean_out: &mut [f32], value_out: &mut [f32]) {
        tch::no_grad(|| {
            let x = self.input(obs, rows);
            let mean = self.actor.forward(&x).to_device(Device::Cpu).flatten(0, -1);
            let v = self
                .critic
                .forward(&x)
                .to_device(Device::Cpu)
                .flatten(0, -1);
            let v = v * self.value_scale + self.value_offset;
            mean.to_kind(Kind::Float)
                .copy_data(mean_out, mean_out.len());
            v.to_kind(Kind::Float).copy_data(value_out, value_out.len());
        });
    }

    /// Values of `obs` (`rows`).
    pub fn values(&self, obs: &[f32], rows: usize, out: &mut [f32]) {
        tch::no_grad(|| {
            let x = self.input(obs, rows);
            let v = self
                .critic
                .forward(&x)
                .to_device(Device::Cpu)
                .flatten(0, -1);
            let v = v * self.value_scale + self.value_offset;
            v.to_kind(Kind::Float).copy_data(out, out.len());
        });
    }

    fn log_prob(&self, mean: &Tensor, actions: &Tensor) -> Tensor {
        let std = self.log_std.exp();
        let z = (actions - mean) / &std;
        let k = self.spaces.act_dim as f64;
        (z.square() * -0.5).sum_dim_intlist([1i64].as_slice(), false, Kind::Float)
            - self.log_std.sum(Kind::Float)
            - 0.5 * k * (2.0 * std::f64::consts::PI).ln()
    }

    /// One PPO update over `batch`; `shuffle(n)` returns a permutation of 0..n (the caller's
    /// seeded generator, so the update is reproducible).
    pub fn update(
        &mut self,
        batch: &Batch,
        mut shuffle: impl FnMut(usize) -> Vec<usize>,
    ) -> UpdateStats {
        let n = batch.len();
        let mut stats = UpdateStats {
            actor_lr: self.actor_lr,
            ..UpdateStats::default()
        };
        if n == 0 {
            return stats;
        }
        let d = self.spaces.obs_dim as i64;
        let a = self.spaces.act_dim as i64;
        let obs_all = Tensor::from_slice(&batch.obs).view([n as i64, d]);
        let act_all = Tensor::from_slice(&batch.actions).view([n as i64, a]);
        let logp_all = Tensor::from_slice(&batch.logp);
        // Advantages standardised over the policy samples, then clipped.
        let explored: Vec<f32> = batch
            .explored
            .iter()
            .map(|e| f32::from(u8::from(*e)))
            .collect();
        let m = explored.iter().sum::<f32>().max(1.0);
        let mean_adv = batch
            .adv
            .iter()
            .zip(&explored)
            .map(|(x, e)| x * e)
            .sum::<f32>()
            / m;
        let var = batch
            .adv
            .iter()
            .zip(&explored)
            .map(|(x, e)| e * (x - mean_adv).powi(2))
            .sum::<f32>()
            / m;
        let clip = self.cfg.adv_clip as f32;
        let adv: Vec<f32> = batch
            .adv
            .iter()
            .map(|x| ((x - mean_adv) / (var.sqrt() + 1e-5)).clamp(-clip, clip))
            .collect();
        let adv_all = Tensor::from_slice(&adv);
        let vmax = (1.0 / (1.0 - self.cfg.gamma)) as f32;
        let targets: Vec<f32> = batch
            .returns
            .iter()
            .map(|r| (r.clamp(0.0, vmax) - self.value_offset as f32) / self.value_scale as f32)
            .collect();
        let tgt_all = Tensor::from_slice(&targets);
        let exp_all = Tensor::from_slice(&explored);
        let lo = Tensor::from_slice(&self.spaces.bound_low).to_device(self.device);
        let hi = Tensor::from_slice(&self.spaces.bound_high).to_device(self.device);
        let mb = self.cfg.minibatch.min(n);
        let (mut sum_actor, mut sum_critic, mut sum_bound, mut count) = (0.0, 0.0, 0.0, 0usize);
        let mut dropped = 0usize;
        for _ in 0..self.cfg.passes {
            let perm = shuffle(n);
            for chunk in perm.chunks(mb) {
                if (chunk.len() as f64) < self.cfg.min_minibatch_fraction * mb as f64 && count > 0 {
                    dropped += chunk.len();
                    continue;
                }
                let idx = Tensor::from_slice(&chunk.iter().map(|&i| i as i64).collect::<Vec<_>>());
                let dev = |t: &Tensor| t.index_select(0, &idx).to_device(self.device);
                let x = (dev(&obs_all) - &self.obs_mean) / &self.obs_std;
                // Critic.
                let v = self.critic.forward(&x).flatten(0, -1);
                let critic_loss = (v - dev(&tgt_all)).square().mean(Kind::Float) * 0.5;
                self.critic_opt.zero_grad();
                critic_loss.backward();
                self.critic_opt.clip_grad_norm(self.cfg.grad_clip_norm);
                self.critic_opt.step(self.cfg.critic_lr);
                // Actor.
                let mean = self.actor.forward(&x);
                let logp = self.log_prob(&mean, &dev(&act_all));
                let ratio = (logp - dev(&logp_all)).exp();
                let adv_mb = dev(&adv_all);
                let w = dev(&exp_all);
                let surr = clipped_surrogate(&ratio, &adv_mb, self.cfg.clip);
                let wsum = w.sum(Kind::Float).clamp_min(1.0);
                let actor_loss = -(surr * &w).sum(Kind::Float) / &wsum;
                let bound = bound_penalty(&mean, &lo, &hi).mean(Kind::Float);
                let loss = &actor_loss + &bound * self.cfg.action_bound_weight;
                self.actor_opt.zero_grad();
                loss.backward();
                self.actor_opt.clip_grad_norm(self.cfg.grad_clip_norm);
                self.actor_opt.step(self.actor_lr);
                sum_actor += f64::try_from(&actor_loss).unwrap_or(0.0);
                sum_critic += f64::try_from(&critic_loss).unwrap_or(0.0);
                sum_bound += f64::try_from(&bound).unwrap_or(0.0);
                count += 1;
            }
        }
        // KL and clip fraction of the whole batch under the new policy.
        let (kl, clipfrac) = tch::no_grad(|| {
            let x = (obs_all.to_device(self.device) - &self.obs_mean) / &self.obs_std;
            let mean = self.actor.forward(&x);
            let logp = self
                .log_prob(&mean, &act_all.to_device(self.device))
                .to_device(Device::Cpu);
            let diff = &logp_all - &logp;
            let w = &exp_all;
            let wsum = w.sum(Kind::Float).clamp_min(1.0);
            let kl = f64::try_from((&diff * w).sum(Kind::Float) / &wsum).unwrap_or(0.0);
            let ratio = (-diff).exp();
            let clipped = (ratio - 1.0).abs().gt(self.cfg.clip).to_kind(Kind::Float);
            let cf = f64::try_from((clipped * w).sum(Kind::Float) / wsum).unwrap_or(0.0);
            (kl, cf)
        });
        stats.actor_loss = sum_actor / count.max(1) as f64;
        stats.critic_loss = sum_critic / count.max(1) as f64;
        stats.bound_loss = sum_bound / count.max(1) as f64;
        stats.approx_kl = kl;
        stats.clip_fraction = clipfrac;
        stats.steps = count;
        stats.dropped_samples = dropped;
        if self.cfg.kl_target > 0.0 {
            if kl > 2.0 * self.cfg.kl_target {
                self.actor_lr /= self.cfg.kl_lr_factor;
            } else if kl < 0.5 * self.cfg.kl_target {
                self.actor_lr *= self.cfg.kl_lr_factor;
            }
            let [lo, hi] = self.cfg.actor_lr_range;
            self.actor_lr = self.actor_lr.clamp(lo, hi);
        }
        stats
    }

    /// The policy checkpoint of the current weights and normaliser.
    pub fn to_checkpoint(
        &self,
        iteration: u64,
        samples: u64,
        config_hash: &str,
        meta: BTreeMap<String, String>,
    ) -> Result<policy::Checkpoint> {
        let (m, s) = self.norm.mean_std();
        Ok(policy::Checkpoint {
            actor: self.actor.export()?,
            critic: self.critic.export()?,
            obs_mean: m,
            obs_std: s,
            action_offset: self.spaces.action_offset.clone(),
            action_scale: self.spaces.action_scale.clone(),
            log_std: Vec::<f32>::try_from(self.log_std.to_device(Device::Cpu))?,
            value_offset: self.value_offset as f32,
            value_scale: self.value_scale as f32,
            iteration,
            samples,
            config_hash: config_hash.to_string(),
            meta,
        })
    }

    /// Saves everything needed to continue training exactly: weights, optimiser moments and
    /// step counts, the normaliser's sums and the adapted learning rate, plus the caller's
    /// `extra` bytes (the trainer's own state), in one file (libtorch format, written
    /// atomically), so that the agent and the caller's state can never be of different
    /// iterations after a hard kill.
    pub fn save_state(&self, path: &Path, extra: &[u8]) -> Result<()> {
        let mut named: Vec<(String, Tensor)> = Vec::new();
        for (name, t) in self.vs.variables() {
            named.push((format!("var.{name}"), t));
        }
        for (tag, opt) in [("actor", &self.actor_opt), ("critic", &self.critic_opt)] {
            let (m, v) = opt.moments();
            for (i, t) in m.iter().enumerate() {
                named.push((format!("opt.{tag}.m{i}"), t.shallow_clone()));
            }
            for (i, t) in v.iter().enumerate() {
                named.push((format!("opt.{tag}.v{i}"), t.shallow_clone()));
            }
            named.push((format!("opt.{tag}.steps"), Tensor::from_slice(&[opt.steps])));
        }
        let (count, sum, sum_sq) = self.norm.raw();
        named.push(("norm.count".into(), Tensor::from_slice(&[count])));
        named.push(("norm.sum".into(), Tensor::from_slice(sum)));
        named.push(("norm.sum_sq".into(), Tensor::from_slice(sum_sq)));
        named.push(("actor_lr".into(), Tensor::from_slice(&[self.actor_lr])));
        named.push(("extra".into(), Tensor::from_slice(extra)));
        let named: Vec<(&str, &Tensor)> = named.iter().map(|(n, t)| (n.as_str(), t)).collect();
        atomic_write::write_with(path, |tmp| {
            Tensor::save_multi(&named, tmp).map_err(std::io::Error::other)
        })
        .map_err(|e| Error::State {
            path: path.display().to_string(),
            message: e.to_string(),
        })
    }

    /// Restores a state written by [`Agent::save_state`] for an agent of the same shape, and
    /// returns its `extra` bytes (`None` for a state written before they were saved).
    pub fn load_state(&mut self, path: &Path) -> Result<Option<Vec<u8>>> {
        let bad = |message: String| Error::State {
            path: path.display().to_string(),
            message,
        };
        let named: BTreeMap<String, Tensor> = Tensor::load_multi(path)?.into_iter().collect();
        let get = |k: &str| named.get(k).ok_or_else(|| bad(format!("missing {k}")));
        tch::no_grad(|| -> Result<()> {
            for (name, mut t) in self.vs.variables() {
                let src = get(&format!("var.{name}"))?;
                if src.size() != t.size() {
                    return Err(bad(format!(
                        "{name}: shape {:?}, this agent has {:?}",
                        src.size(),
                        t.size()
                    )));
                }
                t.copy_(&src.to_device(self.device));
            }
            Ok(())
        })?;
        for (tag, opt) in [
            ("actor", &mut self.actor_opt),
            ("critic", &mut self.critic_opt),
        ] {
            let (nm, nv) = (opt.moments().0.len(), opt.moments().1.len());
            let m: Vec<Tensor> = (0..nm)
                .map(|i| get(&format!("opt.{tag}.m{i}")).map(|t| t.to_device(self.device)))
                .collect::<Result<_>>()?;
            let v: Vec<Tensor> = (0..nv)
                .map(|i| get(&format!("opt.{tag}.v{i}")).map(|t| t.to_device(self.device)))
                .collect::<Result<_>>()?;
            let steps =
                i64::try_from(get(&format!("opt.{tag}.steps"))?).map_err(|e| bad(e.to_string()))?;
            if !opt.set_moments(&m, &v, steps) {
                return Err(bad(format!("optimiser {tag}: shapes differ")));
            }
        }
        let count = f64::try_from(get("norm.count")?).map_err(|e| bad(e.to_string()))?;
        let sum = Vec::<f64>::try_from(get("norm.sum")?).map_err(|e| bad(e.to_string()))?;
        let sum_sq = Vec::<f64>::try_from(get("norm.sum_sq")?).map_err(|e| bad(e.to_string()))?;
        if !self.norm.set_raw(count, &sum, &sum_sq) {
            return Err(bad("normaliser size differs".into()));
        }
        self.actor_lr = f64::try_from(get("actor_lr")?).map_err(|e| bad(e.to_string()))?;
        self.refresh_norm();
        named
            .get("extra")
            .map(|t| Vec::<u8>::try_from(t).map_err(|e| bad(e.to_string())))
            .transpose()
    }
}
