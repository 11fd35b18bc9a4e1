//! Fall-weighted reference state initialisation: episodes start more often at the clip phases
//! from which the policy falls.
//!
//! Plain reference state initialisation (DeepMimic) draws an episode's start uniformly over
//! the clip. With `[episode] start_fall_boost = b > 0` the clip is cut into `start_bins` equal
//! phase bins, and bin `k` is drawn with probability proportional to `1 + b · r_k` (uniform
//! within the bin), where `r_k` is the share of the training episodes started in bin `k`
//! that fell within one cycle of the clip from their start (a fall later on says little about
//! the start). A bin that always falls is drawn at most `1 + b` times as often as one that
//! never does, so a phase no policy survives cannot take the whole batch.
//!
//! The rates are decayed counts ([`START_MEMORY`] per iteration) with a Laplace prior
//! (`r_k = (falls_k + 1) / (starts_k + 2)`, ½ with no data, so the draw starts uniform). The
//! trainer owns them (they are saved with its state, so a resume is exact) and sets the
//! weights; an environment given weights ([`StartWeights`]) draws its starts by them and
//! records their outcomes ([`StartCounts`]). Without weights (the test protocol, `trainer
//! eval`) it starts uniformly and records nothing.

use rand::Rng;
use serde::{Deserialize, Serialize};

/// Per-iteration decay of the counts behind the fall rates: an outcome weighs half after
/// about 6.6 iterations (0.9^6.6 ≈ 0.5), so the rates follow the policy as it learns.
pub const START_MEMORY: f64 = 0.9;

/// The bin of clip time `time_secs` among `bins` equal bins of a clip `duration_secs` long.
pub fn bin_of(time_secs: f64, duration_secs: f64, bins: usize) -> usize {
    if bins == 0 || duration_secs.is_nan() || duration_secs <= 0.0 {
        return 0;
    }
    let phase = (time_secs / duration_secs).rem_euclid(1.0);
    ((phase * bins as f64) as usize).min(bins - 1)
}

/// Per-bin counts of starts whose outcome is known (they fell, ended otherwise, or lived one
/// cycle) and of those that fell within one cycle. An environment keeps whole counts since
/// they were last taken; the trainer keeps them decayed ([`StartCounts::add_iteration`]) as
/// the fall rates the weights come from, and saves them with its state.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct StartCounts {
    /// Starts whose outcome is known.
    pub starts: Vec<f64>,
    /// Of those, the ones that fell within one cycle.
    pub falls: Vec<f64>,
}

impl StartCounts {
    /// No starts over `bins` bins: every rate ½.
    pub fn new(bins: usize) -> Self {
        Self {
            starts: vec![0.0; bins],
            falls: vec![0.0; bins],
        }
    }

    /// Number of bins.
    pub fn bins(&self) -> usize {
        self.starts.len()
    }

    /// Records one start in `bin` and whether it fell within one cycle (a bin beyond these
    /// is ignored).
    pub fn record(&mut self, bin: usize, fell: bool) {
        if let (Some(s), Some(f)) = (self.starts.get_mut(bin), self.falls.get_mut(bin)) {
            *s += 1.0;
            if fell {
                *f += 1.0;
            }
        }
    }

    /// Adds `other`'s counts (bins beyond this one's are ignored).
    pub fn add(&mut self, other: &StartCounts) {
        for (a, b) in self.starts.iter_mut().zip(&other.starts) {
            *a += b;
        }
        for (a, b) in self.falls.iter_mut().zip(&other.falls) {
            *a += b;
        }
    }

    /// The counts as one slice, starts then falls (for summing over ranks).
    pub fn to_sums(&self) -> Vec<f64> {
        self.starts.iter().chain(&self.falls).copied().collect()
    }

    /// Decays the counts by [`START_MEMORY`] and adds one iteration's, given as
    /// [`StartCounts::to_sums`] (summed over ranks). Sums of another length are ignored.
    pub fn add_iteration(&mut self, sums: &[f64]) {
        let n = self.bins();
        if sums.len() != 2 * n {
            return;
        }
        for (k, (s, f)) in self.starts.iter_mut().zip(&mut self.falls).enumerate() {
            *s = START_MEMORY * *s + sums[k];
            *f = START_MEMORY * *f + sums[n + k];
        }
    }

    /// Bin `k`'s fall rate with a Laplace prior: `(falls + 1) / (starts + 2)`.
    pub fn rate(&self, k: usize) -> f64 {
        (self.falls[k] + 1.0) / (self.starts[k] + 2.0)
    }

    /// The draw's weights for `boost`: bin `k` in proportion to `1 + boost · rate(k)`.
    pub fn weights(&self, boost: f64) -> StartWeights {
        StartWeights::new(
            (0..self.bins())
                .map(|k| 1.0 + boost * self.rate(k))
                .collect(),
        )
    }
}

/// Probabilities of the phase bins of a start, as a cumulative distribution.
#[derive(Clone, Debug, PartialEq)]
pub struct StartWeights {
    cumulative: Vec<f64>,
}

impl StartWeights {
    /// Bins in proportion to `weights` (negative or non-finite weights count as 0; all zero
    /// means uniform).
    pub fn new(weights: Vec<f64>) -> Self {
        let clean: Vec<f64> = weights
            .iter()
            .map(|w| if w.is_finite() && *w > 0.0 { *w } else { 0.0 })
            .collect();
        let total: f64 = clean.iter().sum();
        let n = clean.len().max(1) as f64;
        let mut acc = 0.0;
        let cumulative = clean
            .iter()
            .map(|w| {
                acc += if total > 0.0 { w / total } else { 1.0 / n };
                acc
            })
            .collect();
        Self { cumulative }
    }

    /// Number of bins.
    pub fn bins(&self) -> usize {
        self.cumulative.len()
    }

    /// The probability of bin `k`.
    pub fn probability(&self, k: usize) -> f64 {
        let before = if k == 0 { 0.0 } else { self.cumulative[k - 1] };
        self.cumulative[k] - before
    }

    /// A clip time in `[0, duration_secs)`: a bin by the weights, then uniform within it.
    pub fn sample<R: Rng>(&self, duration_secs: f64, rng: &mut R) -> f64 {
        let n = self.bins();
        if n == 0 {
            return rng.random_range(0.0..duration_secs);
        }
        let u: f64 = rng.random_range(0.0..1.0);
        let k = self.cumulative.partition_point(|&c| c <= u).min(n - 1);
        let within: f64 = rng.random_range(0.0..1.0);
        let t = (k as f64 + within) / n as f64 * duration_secs;
        // Rounding at the very end of the last bin stays inside the clip.
        t.min(duration_secs * (1.0 - f64::EPSILON))
    }
}

#[cfg(test)]
mod tests {
    #![allow(
        clippy::unwrap_used,
        reason = "test code: a failed unwrap is a failed test"
    )]
    use super::*;
    use rand::SeedableRng;
    use rand_pcg::Pcg64Mcg;

    #[test]
    fn the_weights_follow_the_fall_rates_as_worked_out_by_hand() {
        // Two bins, one iteration: bin 0 had 8 starts and 0 falls, bin 1 had 8 and 8.
        let mut r = StartCounts::new(2);
        r.add_iteration(&[8.0, 8.0, 0.0, 8.0]);
        // Laplace: bin 0 (0+1)/(8+2) = 0.1, bin 1 (8+1)/(8+2) = 0.9.
        assert!((r.rate(0) - 0.1).abs() < 1e-12);
        assert!((r.rate(1) - 0.9).abs() < 1e-12);
        // Boost 4: weights 1.4 and 4.6, probabilities 1.4/6 and 4.6/6.
        let w = r.weights(4.0);
        assert!((w.probability(0) - 1.4 / 6.0).abs() < 1e-12);
        assert!((w.probability(1) - 4.6 / 6.0).abs() < 1e-12);
        // A second iteration with nothing: the counts decay to 7.2, the rates to
        // 1/9.2 and 8.2/9.2.
        r.add_iteration(&[0.0; 4]);
        assert!((r.starts[1] - 7.2).abs() < 1e-12);
        assert!((r.rate(0) - 1.0 / 9.2).abs() < 1e-12);
        assert!((r.rate(1) - 8.2 / 9.2).abs() < 1e-12);
        // Without data every rate is 1/2, so any boost draws uniformly.
        let fresh = StartCounts::new(4).weights(3.0);
        for k in 0..4 {
            assert!((fresh.probability(k) - 0.25).abs() < 1e-12);
        }
    }

    #[test]
    fn draws_land_in_the_bins_in_proportion() {
        // Bin 1 of 4 three times as likely as each other: 3/6 of the draws there.
        let w = StartWeights::new(vec![1.0, 3.0, 1.0, 1.0]);
        let mut rng = Pcg64Mcg::seed_from_u64(7);
        let duration = 2.0;
        let n = 60_000;
        let mut counts = [0usize; 4];
        for _ in 0..n {
            let t = w.sample(duration, &mut rng);
            assert!((0.0..duration).contains(&t), "{t}");
            counts[bin_of(t, duration, 4)] += 1;
        }
        // Binomial standard deviation for p = 0.5: sqrt(n/4) ≈ 122; 5 sigma is 612.
        assert!(
            (counts[1] as f64 - 0.5 * n as f64).abs() < 612.0,
            "{counts:?}"
        );
        for k in [0, 2, 3] {
            // p = 1/6: sd = sqrt(n · 5/36) ≈ 91; 5 sigma is 456.
            assert!(
                (counts[k] as f64 - n as f64 / 6.0).abs() < 456.0,
                "{counts:?}"
            );
        }
    }

    #[test]
    fn bins_of_clip_times() {
        assert_eq!(bin_of(0.0, 2.0, 20), 0);
        assert_eq!(bin_of(1.95, 2.0, 20), 19);
        assert_eq!(bin_of(2.0, 2.0, 20), 0); // a whole cycle on: the start again
        assert_eq!(bin_of(0.1, 2.0, 20), 1);
        assert_eq!(bin_of(0.5, 0.0, 20), 0);
    }

    #[test]
    fn outcomes_sum_as_numbers() {
        let mut a = StartCounts::new(3);
        a.record(2, true);
        a.record(2, false);
        a.record(0, false);
        a.record(9, true); // no such bin: ignored
        let mut b = StartCounts::new(3);
        b.record(1, true);
        a.add(&b);
        assert_eq!(a.to_sums(), vec![1.0, 1.0, 2.0, 0.0, 1.0, 1.0]);
    }
}
