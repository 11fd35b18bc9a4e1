//! The `[ppo]` section: a preset plus optional overrides of any of its values.
//!
//! `paper` is DeepMimic v2018's agent (docs/DEEPMIMIC.md §7). `fast`, the default, is this
//! project's choice for a 2-core machine: Adam with a KL-adapted actor rate (target 0.05),
//! small networks with 2 passes, plain PPO exploration, 10 s episodes; the settings of other
//! imitation systems it started from are in docs/PEERS.md §2, and the A/B runs behind each
//! value in docs/RESULTS.md ("The `fast` preset, value by value") and docs/PERFORMANCE.md §10.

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

/// Declares every PPO hyperparameter once, in one table: its documentation, its type and its
/// value in each preset. From the table come [`PpoConfig`] (the `[ppo]` section of a
/// run.toml: a preset and an optional override per key, the key being the field's name),
/// [`Resolved`] (every value set), [`Resolved::preset`] and the overrides' merge.
macro_rules! hyperparameters {
    ($(
        $(#[doc = $doc:literal])+
        $name:ident: $ty:ty = { paper: $paper:expr, fast: $fast:expr $(,)? }
    ),+ $(,)?) => {
        /// `[ppo]` as written in run.toml: a preset and optional overrides.
        #[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
        #[serde(default, deny_unknown_fields)]
        pub struct PpoConfig {
            /// Preset the unset values come from. Default `fast`.
            pub preset: Preset,
            /// Where the networks live: `cpu` (default) or `cuda`.
            pub device: DeviceKind,
            $( $(#[doc = $doc])+ pub $name: Option<$ty>, )+
        }

        impl Default for PpoConfig {
            fn default() -> Self {
                Self { preset: Preset::Fast, device: DeviceKind::Cpu, $( $name: None, )+ }
            }
        }

        /// Every PPO value, resolved from a preset and overrides.
        #[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
        pub struct Resolved {
            /// See [`PpoConfig::preset`].
            pub preset: Preset,
            /// See [`PpoConfig::device`].
            pub device: DeviceKind,
            $( #[doc = concat!("See [`PpoConfig::", stringify!($name), "`].")] pub $name: $ty, )+
        }

        impl Resolved {
            /// The preset's own values.
            pub fn preset(preset: Preset) -> Self {
                match preset {
                    Preset::Paper => Self { preset, device: DeviceKind::Cpu, $( $name: $paper, )+ },
                    Preset::Fast => Self { preset, device: DeviceKind::Cpu, $( $name: $fast, )+ },
                }
            }

            /// The keys of the table, in its order (what a `[ppo]` section may set besides
            /// `preset` and `device`).
            pub const KEYS: &'static [&'static str] = &[$( stringify!($name), )+];
        }

        impl Resolved {
            /// The `[ppo]` section that sets every value to this one's, whatever the
            /// preset's values are: what a run folder's config.toml stores, so that a
            /// change to a preset never changes a run that exists.
            pub fn to_config(&self) -> PpoConfig {
                PpoConfig {
                    preset: self.preset,
                    device: self.device,
                    $( $name: Some(self.$name.clone()), )+
                }
            }
        }

        impl PpoConfig {
            /// Sets every value this section overrides in `r`.
            fn apply_overrides(&self, r: &mut Resolved) {
                $( if let Some(v) = &self.$name { r.$name = v.clone(); } )+
            }
        }
    };
}

// The `paper` column is DeepMimic v2018's agent (docs/DEEPMIMIC.md §7); the `fast` column
// starts from the peers' settings (docs/PEERS.md §2), and each of its values' A/B runs are
// in docs/RESULTS.md ("The `fast` preset, value by value") and docs/PERFORMANCE.md
// ("Learning per sample").
hyperparameters! {
    /// Actor hidden layer sizes.
    actor_hidden: Vec<usize> = { paper: vec![1024, 512], fast: vec![256, 256] },
    /// Critic hidden layer sizes.
    critic_hidden: Vec<usize> = { paper: vec![1024, 512], fast: vec![256, 256] },
    /// Optimiser for both networks.
    optimizer: OptimizerKind = { paper: OptimizerKind::SgdMomentum, fast: OptimizerKind::Adam },
    /// Actor learning rate (initial, when adaptive).
    actor_lr: f64 = { paper: 2.5e-6, fast: 1e-4 },
    /// Critic learning rate.
    critic_lr: f64 = { paper: 0.01, fast: 5e-4 },
    /// Momentum for `sgd_momentum`.
    momentum: f64 = { paper: 0.9, fast: 0.9 },
    /// Actor L2 weight decay on kernels (× ½‖W‖²).
    actor_weight_decay: f64 = { paper: 5e-4, fast: 0.0 },
    /// Adaptive actor learning rate: the KL target per iteration; 0 = constant rate.
    kl_target: f64 = { paper: 0.0, fast: 0.05 },
    /// Gradient clipping by global norm per network; 0 = none.
    grad_clip_norm: f64 = { paper: 0.0, fast: 1.0 },
    /// Discount γ.
    gamma: f64 = { paper: 0.95, fast: 0.95 },
    /// GAE / TD(λ) λ.
    lambda: f64 = { paper: 0.95, fast: 0.95 },
    /// PPO ratio clip.
    clip: f64 = { paper: 0.2, fast: 0.2 },
    /// Standardised advantages are clipped to ± this.
    adv_clip: f64 = { paper: 4.0, fast: 4.0 },
    /// Control steps per environment per iteration (`paper`: DeepMimic's 4096 samples per
    /// iteration with the 16 environments of data/runs/walk_paper.toml).
    steps_per_env: usize = { paper: 256, fast: 128 },
    /// Passes (epochs) over each iteration's samples.
    passes: usize = { paper: 1, fast: 2 },
    /// Minibatch size (samples).
    minibatch: usize = { paper: 256, fast: 1024 },
    /// Policy std in normalised action units (initial, when learned).
    action_std: f64 = { paper: 0.05, fast: 0.05 },
    /// Learn the log std instead of keeping it fixed.
    learn_std: bool = { paper: false, fast: false },
    /// Exploration rate at the start: the probability that a training step samples the
    /// Gaussian instead of taking its mean (DeepMimic's `Rate`).
    exploration_start: f64 = { paper: 1.0, fast: 1.0 },
    /// Exploration rate at the end of the anneal.
    exploration_end: f64 = { paper: 0.2, fast: 1.0 },
    /// Samples over which the exploration rate anneals linearly.
    exploration_anneal_samples: u64 = { paper: 64_000_000, fast: 1 },
    /// Weight of the action-bound loss.
    action_bound_weight: f64 = { paper: 1.0, fast: 10.0 },
    /// Samples after which the observation normaliser freezes.
    normalizer_samples: u64 = { paper: 1_000_000, fast: 1_000_000 },
    /// Initial scale of the actor's output layer weights.
    actor_init_output_scale: f64 = { paper: 0.01, fast: 0.01 },
    /// The observation normaliser's smallest std (normalised inputs are divided by at least
    /// this, so a nearly constant input does not blow up).
    normalizer_std_floor: f64 = { paper: NORMALIZER_STD_FLOOR, fast: NORMALIZER_STD_FLOOR },
    /// A pass's last minibatch is skipped when it holds less than this fraction of the
    /// minibatch size (a step on so few samples is mostly noise); the skipped samples are
    /// counted in the metrics (`minibatch_dropped_samples`).
    min_minibatch_fraction: f64 = { paper: MIN_MINIBATCH_FRACTION, fast: MIN_MINIBATCH_FRACTION },
    /// The adaptive actor rate's factor: after an update whose KL is above twice
    /// `kl_target` the rate is divided by it, below half it is multiplied by it.
    kl_lr_factor: f64 = { paper: KL_LR_FACTOR, fast: KL_LR_FACTOR },
    /// The range the adaptive actor rate is kept in, `[low, high]`; a configured `actor_lr`
    /// outside it is refused (with `kl_target` > 0).
    actor_lr_range: [f64; 2] = { paper: ADAPTIVE_ACTOR_LR_RANGE, fast: ADAPTIVE_ACTOR_LR_RANGE },
    /// The actor rate's linear decay, `[from, to]` in samples: the rate each step uses is
    /// the rate times 1 before `from`, falling linearly to 0 at `to` (and 0 after it), so
    /// that the policy settles instead of ending on a random point of its plateau (cleanrl's
    /// `anneal_lr`, over the end of the budget only). The KL rule stops adapting once the
    /// decay starts (it would otherwise raise the rate to undo it). Unset: no decay.
    actor_lr_decay_samples: Option<[u64; 2]> = { paper: None, fast: None },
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
        self.apply_overrides(&mut r);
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

#[cfg(test)]
#[allow(
    clippy::unwrap_used,
    reason = "test code: a failed unwrap is a failed test"
)]
mod tests {
    use super::*;

    /// Every key of every preset is a `[ppo]` key: each preset written out as TOML reads
    /// back as a `PpoConfig` (which refuses unknown keys) that resolves to the same values,
    /// and its keys are the table's.
    #[test]
    fn every_preset_key_is_a_field() {
        for preset in [Preset::Paper, Preset::Fast] {
            let r = Resolved::preset(preset);
            let text = toml::to_string(&r).unwrap();
            let cfg: PpoConfig =
                toml::from_str(&text).unwrap_or_else(|e| panic!("{preset}: {e}\n{text}"));
            assert_eq!(cfg.resolve().unwrap(), r, "{preset}");
            let table: toml::Table = toml::from_str(&text).unwrap();
            let mut keys: Vec<&str> = table.keys().map(String::as_str).collect();
            keys.retain(|k| !matches!(*k, "preset" | "device"));
            let mut expected: Vec<&str> = Resolved::KEYS.to_vec();
            // An unset optional value is not written.
            if r.actor_lr_decay_samples.is_none() {
                expected.retain(|k| *k != "actor_lr_decay_samples");
            }
            keys.sort_unstable();
            expected.sort_unstable();
            assert_eq!(keys, expected, "{preset}");
        }
    }

    /// A section that pins every value ([`Resolved::to_config`]) resolves to the same values
    /// through TOML, and stays so when the preset it names has other values: a preset with
    /// every value overridden is the pinned values.
    #[test]
    fn a_pinned_section_round_trips_and_ignores_its_preset() {
        let mut r = Resolved::preset(Preset::Fast);
        r.passes = 4;
        r.actor_lr_decay_samples = Some([1, 2]);
        let pinned = r.to_config();
        let text = toml::to_string(&pinned).unwrap();
        let back: PpoConfig = toml::from_str(&text).unwrap();
        assert_eq!(back.resolve().unwrap(), r, "{text}");
        let other = PpoConfig {
            preset: Preset::Paper,
            ..back
        };
        let mut expected = r.clone();
        expected.preset = Preset::Paper;
        assert_eq!(other.resolve().unwrap(), expected);
        // An unset decay is written as no key, and reads back unset.
        let plain = Resolved::preset(Preset::Fast).to_config();
        let text = toml::to_string(&plain).unwrap();
        assert!(!text.contains("actor_lr_decay_samples"), "{text}");
        let back: PpoConfig = toml::from_str(&text).unwrap();
        assert_eq!(back.resolve().unwrap(), Resolved::preset(Preset::Fast));
    }
}
