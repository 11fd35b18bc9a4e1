//! Where the trainer stands between iterations (saved beside the agent state), how often it
//! saves, and the random streams derived from (seed, iteration).

use serde::{Deserialize, Serialize};

use playback::EvalReport;

/// Where the trainer stands, saved beside the agent state.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct TrainerState {
    /// Iterations done.
    pub iteration: u64,
    /// Samples (control steps) trained on.
    pub samples: u64,
    /// Wall-clock seconds of training so far (summed over every start and resume).
    pub wall_secs: f64,
    /// Best test return so far.
    pub best_test_return: Option<f64>,
    /// The latest test phase (metrics rows repeat it until the next one), so that a resumed
    /// run writes the rows the uninterrupted run writes.
    #[serde(default)]
    pub last_test: Option<EvalReport>,
    /// Fall-weighted starts (`[episode] start_fall_boost > 0`): the decayed per-bin counts
    /// the start weights come from, so that a resumed run draws the starts this one would.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start_fall_rates: Option<sim::StartCounts>,
}

/// Iterations between saves of the resumable state (`state/`) and `latest.safetensors`: a
/// hard kill loses at most this many iterations.
pub const STATE_SAVE_EVERY_ITERS: u64 = 10;

/// Iterations between the ranks' comparisons of their training state's checksum.
pub const CHECKSUM_EVERY_ITERS: u64 = 10;

pub(super) fn iter_seed(seed: u64, iteration: u64, stream: u64) -> u64 {
    seed ^ (iteration.wrapping_add(1)).wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ stream.wrapping_mul(0xD1B5_4A32_D192_ED03)
}
