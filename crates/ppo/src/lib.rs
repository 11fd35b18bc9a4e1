//! PPO on libtorch (tch) for deepmimic-rs: actor and critic MLPs, a Gaussian policy with
//! state-independent std, the running observation normaliser, GAE, the clipped surrogate with
//! the action-bound loss, SGD-momentum and Adam with resumable state, and the `paper` and
//! `fast` presets.
//!
//! What this crate does not do: simulate (it sees environments through [`rollout::Env`]) or
//! draw. Checkpoints it exports are `policy::Checkpoint`s that run without libtorch.

pub mod agent;
pub mod collective;
pub mod config;
pub mod error;
pub mod gae;
pub mod normalizer;
pub mod optim;
pub mod rollout;

pub use agent::{Agent, Batch, Spaces, UpdateStats};
pub use collective::{Collective, Fnv1a, Single};
pub use config::{DeviceKind, OptimizerKind, PpoConfig, Preset, Resolved};
pub use error::{Error, Result};
pub use gae::StepEnd;
pub use rollout::{Env, Rollout};
