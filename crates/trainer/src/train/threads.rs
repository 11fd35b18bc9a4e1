//! The threads of the environments and of libtorch.

use crate::cluster;

/// Threads for the environments (rayon's global pool) and the PPO update (libtorch):
/// `threads`, or when 0 one per core this process may use, shared among the `local_ranks`
/// ranks on this machine.
///
/// libtorch runs on one thread outside the update (`Trainer::rollout_and_update` raises it for
/// the update only): its OpenMP workers spin-wait for a while after every parallel region,
/// and during a rollout, with a policy inference every control step, that spinning takes the
/// cores from the environments' threads (docs/PERFORMANCE.md, "Training throughput").
pub(super) fn set_threads(threads: usize, local_ranks: usize) -> usize {
    let threads = if threads == 0 {
        cluster::default_threads(local_ranks)
    } else {
        threads
    };
    // A second build (tests running several trainings) keeps the first.
    let _ = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build_global();
    tch::set_num_threads(1);
    threads
}
