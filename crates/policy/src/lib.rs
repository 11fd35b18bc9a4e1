//! Trained policies of deepmimic-rs: the checkpoint format (safetensors) and a plain-Rust
//! forward pass, so that the viewer and evaluation run without libtorch.
//!
//! [`onnx`] writes a checkpoint as an ONNX model.
//!
//! What this crate does not do: train (that is `ppo`) or simulate (`sim`).

pub mod checkpoint;
pub mod error;
pub mod mlp;
pub mod onnx;

pub use checkpoint::{Checkpoint, FORMAT};
pub use error::{Error, Result};
pub use mlp::{Linear, Mlp};

use std::path::Path;

/// A loaded policy ready to act: normalise the observation, run the actor, de-normalise.
#[derive(Clone, Debug)]
pub struct Policy {
    /// The checkpoint it came from.
    pub checkpoint: Checkpoint,
    norm_obs: Vec<f32>,
    mean: Vec<f32>,
    value_out: Vec<f32>,
    scratch: [Vec<f32>; 2],
}

impl Policy {
    /// A policy from a checkpoint.
    pub fn new(checkpoint: Checkpoint) -> Self {
        Self {
            norm_obs: vec![0.0; checkpoint.obs_dim()],
            mean: vec![0.0; checkpoint.act_dim()],
            value_out: vec![0.0; 1],
            scratch: [Vec::new(), Vec::new()],
            checkpoint,
        }
    }

    /// Loads a checkpoint file.
    pub fn load(path: &Path) -> Result<Self> {
        Checkpoint::load(path).map(Self::new)
    }

    /// Observation size.
    pub fn obs_dim(&self) -> usize {
        self.checkpoint.obs_dim()
    }

    /// Action size.
    pub fn act_dim(&self) -> usize {
        self.checkpoint.act_dim()
    }

    fn normalize(&mut self, obs: &[f32]) {
        let c = &self.checkpoint;
        for (i, (n, o)) in self.norm_obs.iter_mut().zip(obs).enumerate() {
            *n = (o - c.obs_mean[i]) / c.obs_std[i];
        }
    }

    /// The deterministic action (the Gaussian's mean) in physical units.
    ///
    /// # Panics
    /// When `obs` or `action` have the wrong length.
    pub fn act(&mut self, obs: &[f32], action: &mut [f32]) {
        assert_eq!(obs.len(), self.obs_dim(), "observation of the wrong length");
        assert_eq!(action.len(), self.act_dim(), "action of the wrong length");
        self.normalize(obs);
        self.checkpoint
            .actor
            .forward(&self.norm_obs, 1, &mut self.mean, &mut self.scratch);
        let c = &self.checkpoint;
        for (i, a) in action.iter_mut().enumerate() {
            *a = c.action_offset[i] + c.action_scale[i] * self.mean[i];
        }
    }

    /// The critic's value of `obs`.
    ///
    /// # Panics
    /// When `obs` has the wrong length.
    pub fn value(&mut self, obs: &[f32]) -> f32 {
        assert_eq!(obs.len(), self.obs_dim(), "observation of the wrong length");
        self.normalize(obs);
        self.checkpoint
            .critic
            .forward(&self.norm_obs, 1, &mut self.value_out, &mut self.scratch);
        self.checkpoint.value_offset + self.checkpoint.value_scale * self.value_out[0]
    }
}
