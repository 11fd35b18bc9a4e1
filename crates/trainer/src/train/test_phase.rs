//! The test phase: the deterministic policy on the test protocol, its episodes split among
//! the ranks; the best checkpoint.

use std::sync::Arc;
use std::time::Instant;

use anyhow::Result;

use super::Trainer;
use super::state::iter_seed;
use crate::cluster;
use playback::evaluate::{self, EvalReport};
use ppo::Collective;
use runspec::run_folder;

impl Trainer<'_> {
    /// The test phase, at iteration 1, every `test_every_iters` and at the last iteration
    /// (the budget check will stop after this one: a run always ends with a fresh test of
    /// its final policy). Keeps the best checkpoint. Returns its seconds (0: no test).
    pub(super) fn test_phase(&mut self) -> Result<f64> {
        self.sync_clock(false);
        let i = self.state.iteration;
        if !(i == 1 || i.is_multiple_of(self.cfg.train.test_every_iters) || self.budget_spent()) {
            return Ok(0.0);
        }
        let t0 = Instant::now();
        let report = test(
            &self.pool,
            &self.agent,
            &self.test_model,
            self.cfg.train.test_episodes,
            iter_seed(self.seed, i, 3),
            self.comm,
        )?;
        let secs = t0.elapsed().as_secs_f64();
        if self
            .state
            .best_test_return
            .is_none_or(|b| report.mean_return > b)
        {
            self.state.best_test_return = Some(report.mean_return);
            self.save(run_folder::BEST)?;
        }
        self.state.last_test = Some(report);
        Ok(secs)
    }
}

/// The test phase with the agent's deterministic policy; each rank runs its share of the
/// episodes, and their sums make the report.
pub(super) fn test(
    pool: &rayon::ThreadPool,
    agent: &ppo::Agent,
    model: &Arc<sim::EnvModel>,
    episodes: usize,
    seed: u64,
    comm: &dyn Collective,
) -> Result<EvalReport> {
    let a = model.act_dim();
    let space = model.action_space.clone();
    let mut mean = Vec::new();
    let mut values = Vec::new();
    let mut act = |obs: &[f32], rows: usize, out: &mut [f32]| {
        mean.resize(rows * a, 0.0);
        values.resize(rows, 0.0);
        agent.act(obs, rows, &mut mean, &mut values);
        for (o, m) in out.chunks_mut(a).zip(mean.chunks(a)) {
            space.denormalize(m, o);
        }
    };
    let (first, count) = cluster::share(episodes, comm);
    let part = evaluate::evaluate_part(Some(pool), model, first..first + count, seed, &mut act)?;
    let mut sums = part.to_vec();
    comm.sum_f64(&mut sums);
    Ok(evaluate::EvalSums::from_vec(&sums).report(model)?)
}
