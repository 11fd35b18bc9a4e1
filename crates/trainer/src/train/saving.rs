//! What an iteration leaves: its metrics row, the checkpoints and the saved state, and the
//! run's last words.

use anyhow::{Context as _, Result};

use runspec::MetricsRow;
use runspec::run_folder;

use super::Trainer;
use super::metrics_row::{Iteration, Traffic};
use super::run_files::save_state;
use super::state::STATE_SAVE_EVERY_ITERS;

impl Trainer<'_> {
    /// The iteration's metrics row (the clock as [`Trainer::sync_clock`] left it).
    pub(super) fn metrics_row(&mut self, it: &Iteration, test_secs: f64) -> MetricsRow {
        let (secs, bytes) = self.comm.take_traffic();
        let traffic = Traffic {
            ranks: self.comm.size(),
            secs,
            bytes,
        };
        super::metrics_row::build(&self.state, it, test_secs, traffic)
    }

    /// Appends `row` to metrics.jsonl in one write (a hard kill leaves it complete or absent);
    /// rank 0 only.
    pub(super) fn log(&mut self, row: &MetricsRow) -> Result<()> {
        let Some(metrics) = self.metrics.as_mut() else {
            return Ok(());
        };
        Ok(atomic_write::append(
            metrics,
            &self.dir.metrics(),
            row.to_line().as_bytes(),
        )?)
    }

    /// The checkpoints of this iteration: the state and `latest` at a save point, those kept
    /// at sample counts first reached in it, and the periodic one. `samples_before` is the
    /// count before this iteration. Rank 0 only.
    pub(super) fn checkpoint(&self, samples_before: u64) -> Result<()> {
        if !self.comm.is_root() {
            return Ok(());
        }
        let state = &self.state;
        if state.iteration.is_multiple_of(STATE_SAVE_EVERY_ITERS) {
            save_state(&self.agent, state, &self.dir)?;
            self.save(run_folder::LATEST)?;
        }
        // Iteration 1 also counts the normaliser's rollout, so a count inside it is kept at
        // iteration 1.
        let before = if state.iteration == 1 {
            0
        } else {
            samples_before
        };
        for &at in &self.cfg.train.keep_at_samples {
            // The first iteration at or past `at` (a resumed run has kept the earlier ones).
            if state.samples >= at && before < at {
                self.save(&run_folder::samples_checkpoint(at))?;
            }
        }
        if state
            .iteration
            .is_multiple_of(self.cfg.train.checkpoint_every_iters)
        {
            self.save(&run_folder::iteration_checkpoint(state.iteration))?;
        }
        Ok(())
    }

    /// Writes the policy checkpoint `checkpoints/<name>` (rank 0; a no-op on the others).
    pub(super) fn save(&self, name: &str) -> Result<()> {
        if !self.comm.is_root() {
            return Ok(());
        }
        let ck = self.agent.to_checkpoint(
            self.state.iteration,
            self.state.samples,
            &self.hash,
            self.meta.clone(),
        )?;
        ck.save(&self.dir.checkpoint(name))
            .with_context(|| format!("saving {name}"))
    }

    /// Saves the state and `latest`, and says how the run ended (and how to continue it).
    pub(super) fn finish(&self, interrupted: bool) -> Result<()> {
        if !self.comm.is_root() {
            return Ok(());
        }
        save_state(&self.agent, &self.state, &self.dir)?;
        self.save(run_folder::LATEST)?;
        let how = if interrupted {
            "interrupted"
        } else {
            "finished"
        };
        println!(
            "trainer: {how} at iteration {}, {} samples, {:.1} min; checkpoint {}{}",
            self.state.iteration,
            self.state.samples,
            self.state.wall_secs / 60.0,
            self.dir.latest().display(),
            self.state
                .last_test
                .as_ref()
                .map_or(String::new(), |t| format!(
                    "; last test: normalized return {:.3}",
                    t.normalized_return
                ))
        );
        if interrupted {
            println!(
                "trainer: continue with `trainer --resume {}`",
                self.dir.root.display()
            );
        }
        Ok(())
    }
}
