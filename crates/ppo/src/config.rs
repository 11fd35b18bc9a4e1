//! The `[ppo]` section: a preset plus optional overrides of any of its values.
//!
//! `paper` is DeepMimic v2018's agent (docs/DEEPMIMIC.md §7). `fast`, the default, is this
//! project's choice for a 2-core machine: Adam with a KL-adapted actor rate, small networks
//! with 2 passes, plain PPO exploration, 10 s episodes; the settings of other imitation
//! systems it started from are in docs/PEERS.md §2, and the A/B runs behind each value in
//! docs/RESULTS.md ("The `fast` preset, value by value").

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// Default of [`PpoConfig::actor_lr_range`]: the rl_games / Brax rule's clamp.
pub const ADAPTIVE_ACTOR_LR_RANGE: [f64; 2] = [1e-5, 1e-3];
/// Default of [`PpoConfig::kl_lr_factor`].
pub const KL_LR_FACTOR: f64 = 1.5;
/// Default of [`PpoConfig::normalizer_std_floor`] (DeepMimic's normaliser's).
pub const NORMALIZER_STD_FLOOR: f64 = 0.02;
/// Default of [`PpoConfig::min_minibatch_fraction`].
pub const MIN_MINIBATCH_FRACTION: f64 = 0.5;
/// A named set of PPO settings.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Preset {
    /// DeepMimic v2018's settings end to end.
    Paper,
    /// Our tuned settings (default).
    Fast,
}

impl std::fmt::Display for Preset {
    /// The name as written in run.toml (`paper`, `fast`).
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::Paper => "paper",
            Self::Fast => "fast",
        })
    }
}

/// The optimiser.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OptimizerKind {
    /// SGD with momentum (DeepMimic).
    SgdMomentum,
    /// Adam (β 0.9 / 0.999, ε 1e-5).
    Adam,
}

/// Where the networks live.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum DeviceKind {
    /// The CPU (default).
    #[default]
    Cpu,
    /// The first CUDA device; refused with a clear error when libtorch sees none.
    Cuda,
}

/// `[ppo]` as written in run.toml: a preset and optional overrides.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PpoConfig {
    /// Preset the unset values come from. Default `fast`.
    pub preset: Preset,
    /// Where the networks live: `cpu` (default) or `cuda`.
    pub device: DeviceKind,
    /// Actor hidden layer sizes.
    pub actor_hidden: Option<Vec<usize>>,
    /// Critic hidden layer sizes.
    pub critic_hidden: Option<Vec<usize>>,
    /// Optimiser for both networks.
    pub optimizer: Option<OptimizerKind>,
    /// Actor learning rate (initial, when adaptive).
    pub actor_lr: Option<f64>,
    /// Critic learning rate.
    pub critic_lr: Option<f64>,
    /// Momentum for `sgd_momentum`.
    pub momentum: Option<f64>,
    /// Actor L2 weight decay on kernels (× ½‖W‖²).
    pub actor_weight_decay: Option<f64>,
    /// Adaptive actor learning rate: the KL target per iteration; 0 = constant rate.
    pub kl_target: Option<f64>,
    /// Gradient clipping by global norm per network; 0 = none.
    pub grad_clip_norm: Option<f64>,
    /// Discount γ.
    pub gamma: Option<f64>,
    /// GAE / TD(λ) λ.
    pub lambda: Option<f64>,
    /// PPO ratio clip.
    pub clip: Option<f64>,
    /// Standardised advantages are clipped to ± this.
    pub adv_clip: Option<f64>,
    /// Control steps per environment per iteration.
    pub steps_per_env: Option<usize>,
    /// Passes (epochs) over each iteration's samples.
    pub passes: Option<usize>,
    /// Minibatch size (samples).
    pub minibatch: Option<usize>,
    /// Policy std in normalised action units (initial, when learned).
    pub action_std: Option<f64>,
    /// Learn the log std instead of keeping it fixed.
    pub learn_std: Option<bool>,
    /// Exploration rate at the start: the probability that a training step samples the
    /// Gaussian instead of taking its mean (DeepMimic's `Rate`).
    pub exploration_start: Option<f64>,
    /// Exploration rate at the end of the anneal.
    pub exploration_end: Option<f64>,
    /// Samples over which the exploration rate anneals linearly.
    pub exploration_anneal_samples: Option<u64>,
    /// Weight of the action-bound loss.
    pub action_bound_weight: Option<f64>,
    /// Samples after which the observation normaliser freezes.
    pub normalizer_samples: Option<u64>,
    /// Initial scale of the actor's output layer weights.
    pub actor_init_output_scale: Option<f64>,
    /// The observation normaliser's smallest std (normalised inputs are divided by at least
    /// this, so a nearly constant input does not blow up).
    pub normalizer_std_floor: Option<f64>,
    /// A pass's last minibatch is skipped when it holds less than this fraction of the
    /// minibatch size (a step on so few samples is mostly noise); the skipped samples are
    /// counted in the metrics (`minibatch_dropped_samples`).
    pub min_minibatch_fraction: Option<f64>,
    /// The adaptive actor rate's factor: after an update whose KL is above twice
    /// `kl_target` the rate is divided by it, below half it is multiplied by it.
    pub kl_lr_factor: Option<f64>,
    /// The range the adaptive actor rate is kept in, `[low, high]`; a configured `actor_lr`
    /// outside it is refused (with `kl_target` > 0).
    pub actor_lr_range: Option<[f64; 2]>,
    /// The actor rate's linear decay, `[from, to]` in samples: the rate each step uses is
    /// the rate times 1 before `from`, falling linearly to 0 at `to` (and 0 after it), so
    /// that the policy settles instead of ending on a random point of its plateau (cleanrl's
    /// `anneal_lr`, over the end of the budget only). The KL rule stops adapting once the
    /// decay starts (it would otherwise raise the rate to undo it). Unset: no decay.
    pub actor_lr_decay_samples: Option<[u64; 2]>,
}

impl Default for PpoConfig {
    fn default() -> Self {
        Self {
            preset: Preset::Fast,
            device: DeviceKind::Cpu,
            actor_hidden: None,
            critic_hidden: None,
            optimizer: None,
            actor_lr: None,
            critic_lr: None,
            momentum: None,
            actor_weight_decay: None,
            kl_target: None,
            grad_clip_norm: None,
            gamma: None,
            lambda: None,
            clip: None,
            adv_clip: None,
            steps_per_env: None,
            passes: None,
            minibatch: None,
            action_std: None,
            learn_std: None,
            exploration_start: None,
            exploration_end: None,
            exploration_anneal_samples: None,
            action_bound_weight: None,
            normalizer_samples: None,
            actor_init_output_scale: None,
            normalizer_std_floor: None,
            min_minibatch_fraction: None,
            kl_lr_factor: None,
            actor_lr_range: None,
            actor_lr_decay_samples: None,
        }
    }
}

/// Every PPO value, resolved from a preset and overrides.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Resolved {
    /// See [`PpoConfig::preset`].
    pub preset: Preset,
    /// See [`PpoConfig::device`].
    pub device: DeviceKind,
    /// See [`PpoConfig::actor_hidden`].
    pub actor_hidden: Vec<usize>,
    /// See [`PpoConfig::critic_hidden`].
    pub critic_hidden: Vec<usize>,
    /// See [`PpoConfig::optimizer`].
    pub optimizer: OptimizerKind,
    /// See [`PpoConfig::actor_lr`].
    pub actor_lr: f64,
    /// See [`PpoConfig::critic_lr`].
    pub critic_lr: f64,
    /// See [`PpoConfig::momentum`].
    pub momentum: f64,
    /// See [`PpoConfig::actor_weight_decay`].
    pub actor_weight_decay: f64,
    /// See [`PpoConfig::kl_target`].
    pub kl_target: f64,
    /// See [`PpoConfig::grad_clip_norm`].
    pub grad_clip_norm: f64,
    /// See [`PpoConfig::gamma`].
    pub gamma: f64,
    /// See [`PpoConfig::lambda`].
    pub lambda: f64,
    /// See [`PpoConfig::clip`].
    pub clip: f64,
    /// See [`PpoConfig::adv_clip`].
    pub adv_clip: f64,
    /// See [`PpoConfig::steps_per_env`].
    pub steps_per_env: usize,
    /// See [`PpoConfig::passes`].
    pub passes: usize,
    /// See [`PpoConfig::minibatch`].
    pub minibatch: usize,
    /// See [`PpoConfig::action_std`].
    pub action_std: f64,
    /// See [`PpoConfig::learn_std`].
    pub learn_std: bool,
    /// See [`PpoConfig::exploration_start`].
    pub exploration_start: f64,
    /// See [`PpoConfig::exploration_end`].
    pub exploration_end: f64,
    /// See [`PpoConfig::exploration_anneal_samples`].
    pub exploration_anneal_samples: u64,
    /// See [`PpoConfig::action_bound_weight`].
    pub action_bound_weight: f64,
    /// See [`PpoConfig::normalizer_samples`].
    pub normalizer_samples: u64,
    /// See [`PpoConfig::actor_init_output_scale`].
    pub actor_init_output_scale: f64,
    /// See [`PpoConfig::normalizer_std_floor`].
    pub normalizer_std_floor: f64,
    /// See [`PpoConfig::min_minibatch_fraction`].
    pub min_minibatch_fraction: f64,
    /// See [`PpoConfig::kl_lr_factor`].
    pub kl_lr_factor: f64,
    /// See [`PpoConfig::actor_lr_range`].
    pub actor_lr_range: [f64; 2],
    /// See [`PpoConfig::actor_lr_decay_samples`].
    pub actor_lr_decay_samples: Option<[u64; 2]>,
}

impl Resolved {
    /// The preset's own values.
    pub fn preset(preset: Preset) -> Self {
        match preset {
            // docs/DEEPMIMIC.md §7 (v2018).
            Preset::Paper => Self {
                preset,
                device: DeviceKind::Cpu,
                actor_hidden: vec![1024, 512],
                critic_hidden: vec![1024, 512],
                optimizer: OptimizerKind::SgdMomentum,
                actor_lr: 2.5e-6,
                critic_lr: 0.01,
                momentum: 0.9,
                actor_weight_decay: 5e-4,
                kl_target: 0.0,
                grad_clip_norm: 0.0,
                gamma: 0.95,
                lambda: 0.95,
                clip: 0.2,
                adv_clip: 4.0,
                // 4096 samples per iteration: the trainer's num_envs × steps_per_env.
                steps_per_env: 256,
                passes: 1,
                minibatch: 256,
                action_std: 0.05,
                learn_std: false,
                exploration_start: 1.0,
                exploration_end: 0.2,
                exploration_anneal_samples: 64_000_000,
                action_bound_weight: 1.0,
                normalizer_samples: 1_000_000,
                actor_init_output_scale: 0.01,
                normalizer_std_floor: NORMALIZER_STD_FLOOR,
                min_minibatch_fraction: MIN_MINIBATCH_FRACTION,
                kl_lr_factor: KL_LR_FACTOR,
                actor_lr_range: ADAPTIVE_ACTOR_LR_RANGE,
                actor_lr_decay_samples: None,
            },
            // docs/PEERS.md §2; each value's A/B runs are in docs/RESULTS.md.
            Preset::Fast => Self {
                preset,
                device: DeviceKind::Cpu,
                actor_hidden: vec![256, 256],
                critic_hidden: vec![256, 256],
                optimizer: OptimizerKind::Adam,
                actor_lr: 1e-4,
                critic_lr: 5e-4,
                momentum: 0.9,
                actor_weight_decay: 0.0,
                kl_target: 0.01,
                grad_clip_norm: 1.0,
                gamma: 0.95,
                lambda: 0.95,
                clip: 0.2,
                adv_clip: 4.0,
                steps_per_env: 128,
                passes: 2,
                minibatch: 1024,
                action_std: 0.05,
                learn_std: false,
                exploration_start: 1.0,
                exploration_end: 1.0,
                exploration_anneal_samples: 1,
                action_bound_weight: 10.0,
                normalizer_samples: 1_000_000,
                actor_init_output_scale: 0.01,
                normalizer_std_floor: NORMALIZER_STD_FLOOR,
                min_minibatch_fraction: MIN_MINIBATCH_FRACTION,
                kl_lr_factor: KL_LR_FACTOR,
                actor_lr_range: ADAPTIVE_ACTOR_LR_RANGE,
                actor_lr_decay_samples: None,
            },
        }
    }
}

/// The schedules over the samples trained so far.
impl Resolved {
    /// The exploration rate after `samples` samples: `exploration_start`, annealed linearly
    /// to `exploration_end` over `exploration_anneal_samples`, then held.
    pub fn exploration_rate(&self, samples: u64) -> f64 {
        let x = (samples as f64 / self.exploration_anneal_samples.max(1) as f64).min(1.0);
        self.exploration_start + (self.exploration_end - self.exploration_start) * x
    }

    /// The factor on the actor's rate after `samples` samples
    /// ([`PpoConfig::actor_lr_decay_samples`]): 1 without a decay or before it starts, then
    /// linear to 0 at its end.
    pub fn actor_lr_factor(&self, samples: u64) -> f64 {
        match self.actor_lr_decay_samples {
            None => 1.0,
            Some([from, to]) => {
                let x = (samples.saturating_sub(from) as f64
                    / to.saturating_sub(from).max(1) as f64)
                    .min(1.0);
                1.0 - x
            }
        }
    }
}

impl PpoConfig {
    /// The preset with the overrides applied, range-checked ([`Resolved::validate`]).
    pub fn resolve(&self) -> Result<Resolved> {
        let mut r = Resolved::preset(self.preset);
        r.device = self.device;
        macro_rules! take {
            ($($f:ident),*) => { $( if let Some(v) = self.$f.clone() { r.$f = v; } )* };
        }
        take!(
            actor_hidden,
            critic_hidden,
            optimizer,
            actor_lr,
            critic_lr,
            momentum,
            actor_weight_decay,
            kl_target,
            grad_clip_norm,
            gamma,
            lambda,
            clip,
            adv_clip,
            steps_per_env,
            passes,
            minibatch,
            action_std,
            learn_std,
            exploration_start,
            exploration_end,
            exploration_anneal_samples,
            action_bound_weight,
            normalizer_samples,
            actor_init_output_scale,
            normalizer_std_floor,
            min_minibatch_fraction,
            kl_lr_factor,
            actor_lr_range
        );
        r.actor_lr_decay_samples = self.actor_lr_decay_samples;
        r.validate()?;
        Ok(r)
    }
}

impl Resolved {
    /// Every value in its range (rates positive, γ and λ in (0, 1), a fixed actor rate
    /// inside the adaptive range when the KL rule is on, ...); the error names the key.
    pub fn validate(&self) -> Result<()> {
        let r = self;
        let positive = |name: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(Error::config(
                    format!("ppo.{name}"),
                    "must be a positive number",
                ))
            }
        };
        positive("actor_lr", r.actor_lr)?;
        let [lr_min, lr_max] = r.actor_lr_range;
        if !(lr_min.is_finite() && lr_max.is_finite() && lr_min > 0.0 && lr_min <= lr_max) {
            return Err(Error::config(
                "ppo.actor_lr_range",
                "must be [low, high] with 0 < low <= high",
            ));
        }
        positive("normalizer_std_floor", r.normalizer_std_floor)?;
        if let Some([from, to]) = r.actor_lr_decay_samples
            && from >= to
        {
            return Err(Error::config(
                "ppo.actor_lr_decay_samples",
                format!("must be [from, to] samples with from < to, got [{from}, {to}]"),
            ));
        }
        if !(r.kl_lr_factor.is_finite() && r.kl_lr_factor > 1.0) {
            return Err(Error::config("ppo.kl_lr_factor", "must be a number > 1"));
        }
        if !(0.0..=1.0).contains(&r.min_minibatch_fraction) {
            return Err(Error::config(
                "ppo.min_minibatch_fraction",
                "must be in [0, 1]",
            ));
        }
        if r.kl_target > 0.0 && !(lr_min..=lr_max).contains(&r.actor_lr) {
            return Err(Error::config(
                "ppo.actor_lr",
                format!(
                    "{} is outside [{lr_min:e}, {lr_max:e}], the range the adaptive learning rate \
                     (kl_target > 0) keeps it in; set it inside, or set kl_target = 0 for a fixed rate",
                    r.actor_lr
                ),
            ));
        }
        positive("critic_lr", r.critic_lr)?;
        positive("clip", r.clip)?;
        positive("adv_clip", r.adv_clip)?;
        positive("action_std", r.action_std)?;
        for (name, v) in [("gamma", r.gamma), ("lambda", r.lambda)] {
            if !(v > 0.0 && v < 1.0) {
                return Err(Error::config(format!("ppo.{name}"), "must be in (0, 1)"));
            }
        }
        for (name, v) in [
            ("exploration_start", r.exploration_start),
            ("exploration_end", r.exploration_end),
        ] {
            if !(v > 0.0 && v <= 1.0) {
                return Err(Error::config(format!("ppo.{name}"), "must be in (0, 1]"));
            }
        }
        for (name, v) in [
            ("momentum", r.momentum),
            ("actor_weight_decay", r.actor_weight_decay),
            ("kl_target", r.kl_target),
            ("grad_clip_norm", r.grad_clip_norm),
            ("action_bound_weight", r.action_bound_weight),
            ("actor_init_output_scale", r.actor_init_output_scale),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::config(
                    format!("ppo.{name}"),
                    "must be a number >= 0",
                ));
            }
        }
        for (name, v) in [
            ("steps_per_env", r.steps_per_env),
            ("passes", r.passes),
            ("minibatch", r.minibatch),
        ] {
            if v == 0 {
                return Err(Error::config(format!("ppo.{name}"), "must be at least 1"));
            }
        }
        for (name, h) in [
            ("actor_hidden", &r.actor_hidden),
            ("critic_hidden", &r.critic_hidden),
        ] {
            if h.is_empty() || h.contains(&0) {
                return Err(Error::config(
                    format!("ppo.{name}"),
                    "must list at least one layer size, none of them 0",
                ));
            }
        }
        Ok(())
    }
}
