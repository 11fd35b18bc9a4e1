//! Running observation normaliser (DeepMimic `learning/normalizer.py`): per-dimension mean and
//! std over every training state, frozen once a sample budget is reached, std floored, some
//! dimensions (the phase) fixed instead of learned.

use serde::{Deserialize, Serialize};

use crate::collective::Collective;

/// Per-dimension running statistics.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunningNorm {
    count: f64,
    sum: Vec<f64>,
    sum_sq: Vec<f64>,
    fixed: Vec<Option<(f32, f32)>>,
    freeze_after: u64,
    std_floor: f32,
}

impl RunningNorm {
    /// `dim` dimensions; `fixed` lists (index, mean, std) kept constant; statistics stop
    /// after `freeze_after` samples; std never below `std_floor`.
    pub fn new(dim: usize, fixed: &[(usize, f32, f32)], freeze_after: u64, std_floor: f32) -> Self {
        let mut f = vec![None; dim];
        for &(i, m, s) in fixed {
            if let Some(slot) = f.get_mut(i) {
                *slot = Some((m, s));
            }
        }
        Self {
            count: 0.0,
            sum: vec![0.0; dim],
            sum_sq: vec![0.0; dim],
            fixed: f,
            freeze_after,
            std_floor,
        }
    }

    /// Samples seen so far.
    pub fn count(&self) -> u64 {
        self.count as u64
    }

    /// True once the statistics no longer change.
    pub fn frozen(&self) -> bool {
        self.count >= self.freeze_after as f64
    }

    /// Adds `rows` observations (`rows × dim`, row-major), unless frozen.
    pub fn update(&mut self, obs: &[f32], rows: usize) {
        if self.frozen() || rows == 0 {
            return;
        }
        let sums = self.sums_of(obs, rows);
        self.add_sums(&sums);
    }

    /// `[rows, Σx per dimension, Σx² per dimension]` of `rows` observations.
    fn sums_of(&self, obs: &[f32], rows: usize) -> Vec<f64> {
        let d = self.sum.len();
        let mut sums = vec![0.0f64; 1 + 2 * d];
        for r in obs.chunks_exact(d).take(rows) {
            for (j, x) in r.iter().enumerate() {
                let x = f64::from(*x);
                sums[1 + j] += x;
                sums[1 + d + j] += x * x;
            }
            sums[0] += 1.0;
        }
        sums
    }

    /// Adds sums made by [`RunningNorm::sums_of`] (of one rank, or summed over ranks).
    fn add_sums(&mut self, sums: &[f64]) {
        let d = self.sum.len();
        self.count += sums[0];
        for j in 0..d {
            self.sum[j] += sums[1 + j];
            self.sum_sq[j] += sums[1 + d + j];
        }
    }

    /// Adds every rank's `rows` observations (their sums reduced over ranks), unless
    /// frozen; the same as [`RunningNorm::update`] for one rank.
    pub fn update_all(&mut self, obs: &[f32], rows: usize, comm: &dyn Collective) {
        if self.frozen() {
            return;
        }
        let mut sums = self.sums_of(obs, rows);
        comm.sum_f64(&mut sums);
        self.add_sums(&sums);
    }

    /// Current mean and std per dimension (mean 0, std 1 before any sample).
    pub fn mean_std(&self) -> (Vec<f32>, Vec<f32>) {
        let d = self.sum.len();
        let mut mean = vec![0.0; d];
        let mut std = vec![1.0; d];
        for j in 0..d {
            if let Some((m, s)) = self.fixed[j] {
                mean[j] = m;
                std[j] = s;
            } else if self.count > 0.0 {
                let m = self.sum[j] / self.count;
                let var = (self.sum_sq[j] / self.count - m * m).max(0.0);
                mean[j] = m as f32;
                std[j] = (var.sqrt() as f32).max(self.std_floor);
            }
        }
        (mean, std)
    }
}

impl RunningNorm {
    /// The raw running sums `(count, sum, sum of squares)`, for saving training state.
    pub fn raw(&self) -> (f64, &[f64], &[f64]) {
        (self.count, &self.sum, &self.sum_sq)
    }

    /// Restores raw sums saved with [`RunningNorm::raw`]; false when the sizes differ.
    pub fn set_raw(&mut self, count: f64, sum: &[f64], sum_sq: &[f64]) -> bool {
        if sum.len() != self.sum.len() || sum_sq.len() != self.sum_sq.len() {
            return false;
        }
        self.count = count;
        self.sum.copy_from_slice(sum);
        self.sum_sq.copy_from_slice(sum_sq);
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn statistics_fixed_dims_floor_and_freeze() {
        // dim 0 fixed (phase: mean 0.5, std 0.5); dim 1 takes 1, 3 → mean 2, std 1;
        // dim 2 constant 7 → std floored to 0.02.
        let mut n = RunningNorm::new(3, &[(0, 0.5, 0.5)], 3, 0.02);
        n.update(&[0.9, 1.0, 7.0, 0.1, 3.0, 7.0], 2);
        let (m, s) = n.mean_std();
        assert_eq!(m, vec![0.5, 2.0, 7.0]);
        assert_eq!(s, vec![0.5, 1.0, 0.02]);
        // One more sample reaches the budget of 3; later samples are ignored.
        n.update(&[0.0, 2.0, 7.0], 1);
        assert!(n.frozen());
        let before = n.mean_std();
        n.update(&[0.0, 100.0, 7.0], 1);
        assert_eq!(n.mean_std(), before);
        assert_eq!(n.count(), 3);
    }
}
