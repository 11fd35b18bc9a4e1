//! SGD with momentum and Adam written on tensors, so that their state (moments, step count)
//! can be saved and restored exactly for `--resume`.

use tch::Tensor;

use crate::collective::Collective;
use crate::config::OptimizerKind;

/// An optimiser over a fixed list of parameters.
pub struct Optim {
    kind: OptimizerKind,
    params: Vec<Tensor>,
    /// Kernels get weight decay, biases do not.
    decay: Vec<bool>,
    m: Vec<Tensor>,
    v: Vec<Tensor>,
    /// Steps taken (Adam's bias correction).
    pub steps: i64,
    momentum: f64,
    weight_decay: f64,
}

const BETA1: f64 = 0.9;
const BETA2: f64 = 0.999;
const EPS: f64 = 1e-5;

impl Optim {
    /// An optimiser of `kind` over `params` (with their weight-decay flags).
    pub fn new(
        kind: OptimizerKind,
        params: Vec<(Tensor, bool)>,
        momentum: f64,
        weight_decay: f64,
    ) -> Self {
        let m = params.iter().map(|(p, _)| p.zeros_like()).collect();
        let v = params.iter().map(|(p, _)| p.zeros_like()).collect();
        let (params, decay) = params.into_iter().unzip();
        Self {
            kind,
            params,
            decay,
            m,
            v,
            steps: 0,
            momentum,
            weight_decay,
        }
    }

    /// Clears the parameters' gradients.
    pub fn zero_grad(&mut self) {
        for p in &mut self.params {
            p.zero_grad();
        }
    }

    /// Sums the gradients over ranks (one all-reduce of all of them in one buffer); a no-op
    /// for one rank. Every parameter must have a gradient (a loss over no local samples
    /// still gives zero gradients).
    pub fn all_reduce_grads(&mut self, comm: &dyn Collective) {
        if comm.size() <= 1 {
            return;
        }
        let grads: Vec<Tensor> = self.params.iter().map(Tensor::grad).collect();
        let sizes: Vec<usize> = grads
            .iter()
            .map(|g| if g.defined() { g.numel() } else { 0 })
            .collect();
        let mut flat = vec![0.0f32; sizes.iter().sum()];
        let mut at = 0;
        for (g, &k) in grads.iter().zip(&sizes) {
            if k > 0 {
                g.to_device(tch::Device::Cpu)
                    .to_kind(tch::Kind::Float)
                    .flatten(0, -1)
                    .copy_data(&mut flat[at..at + k], k);
            }
            at += k;
        }
        comm.sum_f32(&mut flat);
        let mut at = 0;
        tch::no_grad(|| {
            for (g, &k) in grads.iter().zip(&sizes) {
                if k > 0 {
                    let summed = Tensor::from_slice(&flat[at..at + k])
                        .view(g.size().as_slice())
                        .to_device(g.device());
                    let mut g = g.shallow_clone();
                    g.copy_(&summed);
                }
                at += k;
            }
        });
    }

    /// Scales the gradients down to global norm `max_norm` (0: no clipping); returns the norm
    /// before clipping.
    pub fn clip_grad_norm(&mut self, max_norm: f64) -> Result<f64, tch::TchError> {
        let mut total = 0.0;
        for p in &self.params {
            let g = p.grad();
            if g.defined() {
                total += f64::try_from(g.square().sum(tch::Kind::Double))?;
            }
        }
        let norm = total.sqrt();
        if max_norm > 0.0 && norm > max_norm {
            let s = max_norm / (norm + 1e-6);
            tch::no_grad(|| -> Result<(), tch::TchError> {
                for p in &self.params {
                    let mut g = p.grad();
                    if g.defined() {
                        let _scaled = g.f_mul_scalar_(s)?;
                    }
                }
                Ok(())
            })?;
        }
        Ok(norm)
    }

    /// One step with learning rate `lr`.
    pub fn step(&mut self, lr: f64) {
        self.steps += 1;
        let t = self.steps as f64;
        tch::no_grad(|| {
            for i in 0..self.params.len() {
                let g = self.params[i].grad();
                if !g.defined() {
                    continue;
                }
                let g = if self.decay[i] && self.weight_decay > 0.0 {
                    &g + &self.params[i] * self.weight_decay
                } else {
                    g
                };
                match self.kind {
                    OptimizerKind::SgdMomentum => {
                        let m = &self.m[i] * self.momentum + &g;
                        self.m[i].copy_(&m);
                        let _ = self.params[i].g_sub_(&(&m * lr));
                    }
                    OptimizerKind::Adam => {
                        let m = &self.m[i] * BETA1 + &g * (1.0 - BETA1);
                        let v = &self.v[i] * BETA2 + g.square() * (1.0 - BETA2);
                        self.m[i].copy_(&m);
                        self.v[i].copy_(&v);
                        let mhat = &m / (1.0 - BETA1.powf(t));
                        let vhat = &v / (1.0 - BETA2.powf(t));
                        let upd = mhat / (vhat.sqrt() + EPS) * lr;
                        let _ = self.params[i].g_sub_(&upd);
                    }
                }
            }
        });
    }

    /// The moment tensors, for saving (`m` then `v`, one per parameter).
    pub fn moments(&self) -> (&[Tensor], &[Tensor]) {
        (&self.m, &self.v)
    }

    /// Restores moments saved with [`Optim::moments`]; false when the shapes differ.
    pub fn set_moments(&mut self, m: &[Tensor], v: &[Tensor], steps: i64) -> bool {
        if m.len() != self.m.len() || v.len() != self.v.len() {
            return false;
        }
        for (dst, src) in self
            .m
            .iter_mut()
            .chain(self.v.iter_mut())
            .zip(m.iter().chain(v))
        {
            if dst.size() != src.size() {
                return false;
            }
            tch::no_grad(|| dst.copy_(src));
        }
        self.steps = steps;
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_gradient_norm_of_an_infinite_gradient_is_infinite() {
        // d/dw sqrt(w) at w = 0 is +inf while the loss, sqrt(0), is 0: a finite loss with an
        // infinite gradient. The norm says so (the update stops on it), and a finite
        // gradient gives its own norm: d/dw (3 w) = 3 on two weights, norm √18.
        let w = Tensor::zeros([2], (tch::Kind::Float, tch::Device::Cpu)).set_requires_grad(true);
        let mut opt = Optim::new(
            OptimizerKind::Adam,
            vec![(w.shallow_clone(), true)],
            0.9,
            0.0,
        );
        let loss = w.sqrt().sum(tch::Kind::Float);
        assert_eq!(f64::try_from(&loss).unwrap(), 0.0);
        loss.backward();
        assert_eq!(opt.clip_grad_norm(1.0).unwrap(), f64::INFINITY);
        opt.zero_grad();
        (&w * 3.0).sum(tch::Kind::Float).backward();
        let norm = opt.clip_grad_norm(0.0).unwrap();
        assert!((norm - 18f64.sqrt()).abs() < 1e-6, "{norm}");
    }
}
