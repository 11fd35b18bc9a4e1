//! Hooks for the tests (`tests/mpi.rs`, `tests/train.rs`), read from the environment; inert
//! unless their variable is set. They let a test see what a rank learns from and make a rank
//! fail on purpose, which cannot be done from outside a running MPI job. They exist only with
//! the trainer's `test-hooks` feature, which only the tests turn on (scripts/test.sh): a
//! release build does nothing here and names none of the variables.
//!
//! - `DEEPMIMIC_TEST_DUMP_BATCH=DIR`: at iteration 1, each rank writes the batch it learns
//!   from to `DIR/batch_rank<R>.bin`: per sample, in batch order, its observation, action,
//!   log-probability, advantage, return and value as little-endian f32. The ranks' files put
//!   one after another are the batch of the whole run.
//! - `DEEPMIMIC_TEST_FAULT=KIND:RANK:ITERATION`: rank RANK, when it reaches ITERATION,
//!   `error`s (returns an error), `panic`s, is `kill`ed (SIGKILL, by `kill -9` on itself),
//!   or `perturb`s its training state (nudges its actor learning rate, so that the next
//!   checksum comparison differs), or hands the learner a NaN observation (`nan_obs`: the
//!   first observation of its first environment, at the iteration's first rollout step), or
//!   fills the disk (`disk_full`: every later write of the trainer's main thread, which
//!   writes the run folder, fails with `ENOSPC`: atomic_write's injected full disk).

#[cfg(feature = "test-hooks")]
pub use hooks::*;

/// Without the `test-hooks` feature every hook does nothing.
#[cfg(not(feature = "test-hooks"))]
mod inert {
    use anyhow::Result;
    use ppo::Collective;

    /// Does nothing (no `test-hooks` feature).
    pub fn dump_batch(_: &dyn Collective, _: u64, _: &ppo::Batch) -> Result<()> {
        Ok(())
    }

    /// Does nothing (no `test-hooks` feature).
    pub fn fault(_: &dyn Collective, _: u64) -> Result<()> {
        Ok(())
    }

    /// Does nothing (no `test-hooks` feature).
    pub fn perturb(_: &dyn Collective, _: u64, _: &mut ppo::Agent) {}

    /// Does nothing (no `test-hooks` feature).
    pub fn poison_observations(_: &dyn Collective, _: u64, _: &mut crate::adapter::SimEnvs) {}
}
#[cfg(not(feature = "test-hooks"))]
pub use inert::*;

#[cfg(feature = "test-hooks")]
mod hooks {
    use std::io::Write as _;

    use anyhow::{Context as _, Result};
    use ppo::Collective;

    const DUMP_VAR: &str = "DEEPMIMIC_TEST_DUMP_BATCH";
    const FAULT_VAR: &str = "DEEPMIMIC_TEST_FAULT";

    /// Writes this rank's batch of `iteration` when asked to (iteration 1 only).
    pub fn dump_batch(comm: &dyn Collective, iteration: u64, batch: &ppo::Batch) -> Result<()> {
        let Some(dir) = std::env::var_os(DUMP_VAR) else {
            return Ok(());
        };
        if iteration != 1 {
            return Ok(());
        }
        let n = batch.len();
        let (d, a) = (batch.obs.len() / n.max(1), batch.actions.len() / n.max(1));
        let mut out = Vec::with_capacity(n * (d + a + 4) * 4);
        for k in 0..n {
            let row = batch.obs[k * d..(k + 1) * d]
                .iter()
                .chain(&batch.actions[k * a..(k + 1) * a])
                .chain([
                    &batch.logp[k],
                    &batch.adv[k],
                    &batch.returns[k],
                    &batch.values[k],
                ]);
            for x in row {
                out.extend_from_slice(&x.to_le_bytes());
            }
        }
        let path = std::path::Path::new(&dir).join(format!("batch_rank{}.bin", comm.rank()));
        std::fs::File::create(&path)
            .and_then(|mut f| f.write_all(&out))
            .with_context(|| format!("{DUMP_VAR}: writing {}", path.display()))
    }

    /// The fault asked for this rank at `iteration`, if any.
    fn fault_here(comm: &dyn Collective, iteration: u64) -> Option<String> {
        let spec = std::env::var(FAULT_VAR).ok()?;
        let mut parts = spec.split(':');
        let kind = parts.next()?.to_string();
        let rank: usize = parts.next()?.parse().ok()?;
        let at: u64 = parts.next()?.parse().ok()?;
        (rank == comm.rank() && at == iteration).then_some(kind)
    }

    /// Fails as asked at the start of `iteration` (`error`, `panic`, `kill`, `disk_full`).
    pub fn fault(comm: &dyn Collective, iteration: u64) -> Result<()> {
        match fault_here(comm, iteration).as_deref() {
            Some("error") => {
                anyhow::bail!("{FAULT_VAR}: an error on purpose at iteration {iteration}")
            }
            Some("panic") => panic!("{FAULT_VAR}: a panic on purpose at iteration {iteration}"),
            Some("disk_full") => {
                atomic_write::fault::fill_the_disk();
                Ok(())
            }
            Some("kill") => {
                let _ = std::process::Command::new("kill")
                    .args(["-9", &std::process::id().to_string()])
                    .status();
                Ok(())
            }
            _ => Ok(()),
        }
    }

    /// Perturbs this rank's training state when asked to (`perturb`) at `iteration`.
    pub fn perturb(comm: &dyn Collective, iteration: u64, agent: &mut ppo::Agent) {
        if fault_here(comm, iteration).as_deref() == Some("perturb") {
            agent.actor_lr *= 1.0 + 1e-6;
        }
    }

    /// Poisons this rank's observations when asked to (`nan_obs`) at `iteration`: the learner
    /// sees a NaN as the first observation of the first environment at the first rollout step,
    /// an observation the environment did not end as invalid.
    pub fn poison_observations(
        comm: &dyn Collective,
        iteration: u64,
        envs: &mut crate::adapter::SimEnvs,
    ) {
        if fault_here(comm, iteration).as_deref() == Some("nan_obs") {
            let mut obs = ppo::Env::obs(envs).to_vec();
            if let Some(x) = obs.first_mut() {
                *x = f32::NAN;
            }
            envs.poisoned_obs = Some(obs);
        }
    }
}
