//! The threads of the environments and of libtorch.

use std::sync::Arc;

use anyhow::Context as _;

use crate::cluster;

/// The run's own pool of threads for the environments (training and test phase), and
/// libtorch's threads for the PPO update: `threads`, or when 0 one per core this process
/// may use, shared among the `local_ranks` ranks on this machine. Returns the pool and its
/// thread count. The pool is the run's, not rayon's global one, so that a run gets the
/// threads its config asks for whatever ran before it in the process.
///
/// libtorch runs on one thread outside the update (`Trainer::rollout_and_update` raises it for
/// the update only): its OpenMP workers spin-wait for a while after every parallel region,
/// and during a rollout, with a policy inference every control step, that spinning takes the
/// cores from the environments' threads (docs/PERFORMANCE.md, "Training throughput").
pub(super) fn run_pool(
    threads: usize,
    local_ranks: usize,
) -> anyhow::Result<(Arc<rayon::ThreadPool>, usize)> {
    let threads = if threads == 0 {
        cluster::default_threads(local_ranks)
    } else {
        threads
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .thread_name(|i| format!("env-{i}"))
        .build()
        .context("starting the environments' threads")?;
    tch::set_num_threads(1);
    Ok((Arc::new(pool), threads))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_pool_has_the_threads_asked_for_each_time() {
        // Two runs in one process with different thread counts: each pool has its own
        // (rayon's global pool would keep the first count for the whole process), and the
        // work in it runs on exactly that many threads.
        for n in [1, 2, 1] {
            let (pool, threads) = run_pool(n, 1).unwrap();
            assert_eq!((threads, pool.current_num_threads()), (n, n));
            let names: std::collections::BTreeSet<String> = pool.install(|| {
                use rayon::prelude::*;
                (0..64)
                    .into_par_iter()
                    .map(|_| {
                        std::thread::sleep(std::time::Duration::from_millis(1));
                        std::thread::current().name().unwrap_or("").to_owned()
                    })
                    .collect()
            });
            assert!(
                names.len() == n && names.iter().all(|t| t.starts_with("env-")),
                "{n} threads asked for, the work ran on {names:?}"
            );
        }
    }
}
