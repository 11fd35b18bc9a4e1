//! Keeping the ranks' agents one agent: [`Agent::broadcast_from_root`] gives every rank
//! rank 0's whole training state, and [`Agent::checksum`] fingerprints it so that ranks can
//! check that they still agree.

use tch::{Device, Kind, Tensor};

use super::Agent;
use crate::collective::{Collective, Fnv1a};

impl Agent {
    /// Every tensor of the training state, in a fixed order: the variables by name, then
    /// the optimisers' moments.
    fn state_tensors(&self) -> Vec<Tensor> {
        let mut vars: Vec<(String, Tensor)> = self.vs.variables().into_iter().collect();
        vars.sort_by(|a, b| a.0.cmp(&b.0));
        let mut out: Vec<Tensor> = vars.into_iter().map(|(_, t)| t).collect();
        for opt in [&self.actor_opt, &self.critic_opt] {
            let (m, v) = opt.moments();
            out.extend(m.iter().chain(v).map(Tensor::shallow_clone));
        }
        out
    }

    /// The state's scalars: the normaliser's sums, the actor rate and the optimisers' steps.
    fn state_scalars(&self) -> Vec<f64> {
        let (count, sum, sum_sq) = self.norm.raw();
        let mut out = vec![count];
        out.extend_from_slice(sum);
        out.extend_from_slice(sum_sq);
        out.push(self.actor_lr);
        out.push(self.actor_opt.steps as f64);
        out.push(self.critic_opt.steps as f64);
        out
    }

    /// The tensors flattened into one buffer.
    fn flat_tensors(tensors: &[Tensor]) -> Vec<f32> {
        let mut flat = Vec::new();
        for t in tensors {
            let t = t.to_device(Device::Cpu).to_kind(Kind::Float).flatten(0, -1);
            let k = t.numel();
            let at = flat.len();
            flat.resize(at + k, 0.0);
            t.copy_data(&mut flat[at..], k);
        }
        flat
    }

    /// Replaces this rank's weights, optimiser moments and steps, normaliser and learning
    /// rate with rank 0's (a no-op for one rank). All ranks call it at the same point.
    pub fn broadcast_from_root(&mut self, comm: &dyn Collective) {
        if comm.size() <= 1 {
            return;
        }
        let tensors = self.state_tensors();
        let mut flat = Self::flat_tensors(&tensors);
        comm.broadcast_f32(&mut flat);
        let mut at = 0;
        tch::no_grad(|| {
            for t in &tensors {
                let k = t.numel();
                let src = Tensor::from_slice(&flat[at..at + k])
                    .view(t.size().as_slice())
                    .to_device(t.device());
                t.shallow_clone().copy_(&src);
                at += k;
            }
        });
        let mut bytes: Vec<u8> = self
            .state_scalars()
            .iter()
            .flat_map(|x| x.to_le_bytes())
            .collect();
        comm.broadcast_bytes(&mut bytes);
        let s: Vec<f64> = bytes
            .chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().unwrap_or([0; 8])))
            .collect();
        let d = (s.len().saturating_sub(4)) / 2;
        self.norm.set_raw(s[0], &s[1..1 + d], &s[1 + d..1 + 2 * d]);
        self.actor_lr = s[1 + 2 * d];
        self.actor_opt.steps = s[2 + 2 * d] as i64;
        self.critic_opt.steps = s[3 + 2 * d] as i64;
        self.refresh_norm();
    }

    /// A 64-bit fingerprint (FNV-1a) of the exact bits of the training state: equal on two
    /// ranks exactly when their weights, moments, normaliser and rate are bit for bit equal
    /// (up to hash collisions).
    pub fn checksum(&self) -> u64 {
        let mut h = Fnv1a::default();
        for x in Self::flat_tensors(&self.state_tensors()) {
            h.write(&x.to_bits().to_le_bytes());
        }
        for x in self.state_scalars() {
            h.write(&x.to_bits().to_le_bytes());
        }
        h.finish()
    }
}
