//! The PPO agent: actor and critic MLPs on libtorch, the Gaussian policy, the observation
//! normaliser, the update, and export to a `policy` checkpoint.
//!
//! Conventions (DeepMimic v2018, docs/DEEPMIMIC.md §7): the actor outputs the action mean in
//! normalised units; the policy is N(mean, std²) with a state-independent std; the critic
//! outputs a normalised value, `V = offset + scale · out` with `offset = scale = ½ / (1 − γ)`
//! (rewards in [0, 1]: V in [0, 1/(1 − γ)], i.e. (V − 10)/10 for γ = 0.95).

use std::collections::BTreeMap;

use tch::nn::{self, Module};
use tch::{Device, Kind, Tensor};

use crate::config::{DeviceKind, Resolved};
use crate::error::{Error, Result};
use crate::normalizer::RunningNorm;
use crate::optim::Optim;

pub mod archive;
mod state;
mod sync;
mod update;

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

    /// Explained variance of the values against the returns over every rank's batch,
    /// `1 − Var(R − V) / Var(R)` (0 for fewer than 2 samples or constant returns).
    pub fn explained_variance(&self, comm: &dyn crate::Collective) -> f64 {
        let mut s = [0.0f64; 5];
        for (r, v) in self.returns.iter().zip(&self.values) {
            let (r, d) = (f64::from(*r), f64::from(*r) - f64::from(*v));
            s[0] += 1.0;
            s[1] += r;
            s[2] += r * r;
            s[3] += d;
            s[4] += d * d;
        }
        comm.sum_f64(&mut s);
        let n = s[0];
        if n < 2.0 {
            return 0.0;
        }
        let var = |sum: f64, sum_sq: f64| (sum_sq / n - (sum / n).powi(2)).max(0.0);
        let vr = var(s[1], s[2]);
        if vr <= 1e-12 {
            0.0
        } else {
            1.0 - var(s[3], s[4]) / vr
        }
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
    /// The factor on `actor_lr` of the next update (the decay of
    /// [`Resolved::actor_lr_factor`], set by the caller each iteration; 1 without one).
    actor_lr_factor: f64,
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
            actor_lr_factor: 1.0,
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

    /// Sets the factor on the actor's rate for the next updates (in [0, 1]; from
    /// [`Resolved::actor_lr_factor`] at the samples so far). Below 1 the KL rule holds the
    /// rate where it is.
    pub fn set_actor_lr_factor(&mut self, factor: f64) {
        self.actor_lr_factor = factor.clamp(0.0, 1.0);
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
}
