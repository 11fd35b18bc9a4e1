//! A run folder's metrics.jsonl as its readers see it (the viewer's learning curve and
//! `trainer plot`): one JSON object per iteration, of which these fields are read. The
//! trainer writes each line in one write, so a line is whole or absent; a line that does not
//! parse (hand edits, another tool's output) is reported by its number and the rest are kept.

use std::path::Path;

use serde::{Deserialize, Serialize};

/// One line of a run's metrics.jsonl: the trainer writes it, the viewer, `trainer plot` and
/// the study's scripts read it. `iteration`, `samples` and `wall_secs` are required; every
/// other field may be missing (rows of older runs) and reads as its default, a number written
/// as null (a NaN) reads as NaN, and a mean with nothing to average is null (`None`).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct MetricsRow {
    /// Iteration (1 = the first update).
    pub iteration: u64,
    /// Samples (control steps) so far, the normaliser's first rollout included.
    pub samples: u64,
    /// Wall-clock seconds of training so far, summed over every start and resume of the run.
    pub wall_secs: f64,
    /// Samples per second of this iteration, end to end.
    #[serde(default, deserialize_with = "nan_if_null")]
    pub samples_per_s: f64,
    /// Mean undiscounted return of the training episodes that ended in this iteration.
    #[serde(default)]
    pub train_return: Option<f64>,
    /// Mean return of the latest test phase.
    #[serde(default)]
    pub test_return: Option<f64>,
    /// Normalized return of the latest test phase (return / test steps); null before it.
    #[serde(default)]
    pub normalized_return: Option<f64>,
    /// Mean episode length (control steps) of the latest test phase.
    #[serde(default)]
    pub test_episode_len: Option<f64>,
    /// Whether this iteration ran the test phase.
    #[serde(default)]
    pub tested: bool,
    /// Mean length (control steps) of the training episodes that ended in this iteration;
    /// null when none did.
    #[serde(default)]
    pub episode_len_mean: Option<f64>,
    /// Falls among the episode ends of this iteration.
    #[serde(default, deserialize_with = "nan_if_null")]
    pub fall_rate: f64,
    /// Pose terminations among the episode ends of this iteration (a part of `fall_rate`:
    /// episodes ended only because a body strayed beyond `[episode] pose_termination_m`);
    /// `None` in rows written by trainers that did not record it yet.
    #[serde(default)]
    pub pose_termination_rate: Option<f64>,
    /// Episodes that exploded (left out of the batch).
    #[serde(default)]
    pub invalid_episodes: u64,
    /// Mean pose reward term per step.
    #[serde(default, deserialize_with = "nan_if_null")]
    pub reward_pose: f64,
    /// Mean joint-velocity term.
    #[serde(default, deserialize_with = "nan_if_null")]
    pub reward_vel: f64,
    /// Mean end-effector term.
    #[serde(default, deserialize_with = "nan_if_null")]
    pub reward_end_effector: f64,
    /// Mean root term.
    #[serde(default, deserialize_with = "nan_if_null")]
    pub reward_root: f64,
    /// Mean centre-of-mass term.
    #[serde(default, deserialize_with = "nan_if_null")]
    pub reward_com: f64,
    /// PPO actor loss (mean over minibatches).
    #[serde(default, deserialize_with = "nan_if_null")]
    pub actor_loss: f64,
    /// Critic loss.
    #[serde(default, deserialize_with = "nan_if_null")]
    pub critic_loss: f64,
    /// Action-bound loss.
    #[serde(default, deserialize_with = "nan_if_null")]
    pub bound_loss: f64,
    /// KL between the policy before and after the update.
    #[serde(default, deserialize_with = "nan_if_null")]
    pub approx_kl: f64,
    /// Fraction of samples whose ratio left the clip range.
    #[serde(default, deserialize_with = "nan_if_null")]
    pub clip_fraction: f64,
    /// Samples of a last minibatch too small to use.
    #[serde(default)]
    pub minibatch_dropped_samples: u64,
    /// Explained variance of the critic on the batch.
    #[serde(default, deserialize_with = "nan_if_null")]
    pub explained_variance: f64,
    /// The actor's (adapted) learning rate.
    #[serde(default, deserialize_with = "nan_if_null")]
    pub actor_lr: f64,
    /// Exploration rate (fraction of steps with noise).
    #[serde(default, deserialize_with = "nan_if_null")]
    pub exploration_rate: f64,
    /// Training episode time limit in this iteration (s).
    #[serde(default, deserialize_with = "nan_if_null")]
    pub time_limit_secs: f64,
    /// Wall seconds of the rollout.
    #[serde(default, deserialize_with = "nan_if_null")]
    pub secs_rollout: f64,
    /// CPU seconds in rapier's step, over all threads.
    #[serde(default, deserialize_with = "nan_if_null")]
    pub secs_physics_cpu: f64,
    /// Wall seconds of policy inference in the rollout.
    #[serde(default, deserialize_with = "nan_if_null")]
    pub secs_inference: f64,
    /// Wall seconds of environment stepping in the rollout.
    #[serde(default, deserialize_with = "nan_if_null")]
    pub secs_env: f64,
    /// Wall seconds of the PPO update.
    #[serde(default, deserialize_with = "nan_if_null")]
    pub secs_update: f64,
    /// Wall seconds of the test phase (0 when there was none).
    #[serde(default, deserialize_with = "nan_if_null")]
    pub secs_test: f64,
    /// Ranks the iteration ran on (1: one process; 0 in rows of runs before MPI).
    #[serde(default)]
    pub ranks: u64,
    /// Wall seconds rank 0 spent in collectives (all-reduce, broadcast, gather) this
    /// iteration; 0 for one process.
    #[serde(default, deserialize_with = "nan_if_null")]
    pub secs_allreduce: f64,
    /// Bytes rank 0 handed to collectives this iteration (the payload; 0 for one process).
    #[serde(default)]
    pub allreduce_bytes: u64,
}

impl MetricsRow {
    /// The row as one metrics.jsonl line, newline included.
    pub fn to_line(&self) -> String {
        // Serialising plain numbers, options and bools cannot fail; NaN becomes null.
        let mut s = serde_json::to_string(self).unwrap_or_default();
        s.push('\n');
        s
    }
}

/// A number that may have been written as null (serde_json writes NaN so).
fn nan_if_null<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

/// The rows of a metrics.jsonl text, and a message (`source:line: what`) for the first line
/// that could not be read; blank lines are skipped.
pub fn parse_metrics(text: &str, source: &str) -> (Vec<MetricsRow>, Option<String>) {
    let mut rows = Vec::new();
    let mut problem = None;
    for (i, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        match serde_json::from_str::<MetricsRow>(line) {
            Ok(r) => rows.push(r),
            Err(e) if problem.is_none() => {
                problem = Some(format!("{source}:{}: {e}", i + 1));
            }
            Err(_) => {}
        }
    }
    (rows, problem)
}

/// [`parse_metrics`] of `run_dir/metrics.jsonl`; a file that cannot be read gives no rows
/// and the reason.
pub fn read_metrics(run_dir: &Path) -> (Vec<MetricsRow>, Option<String>) {
    let path = crate::RunFolder::new(run_dir).metrics();
    match std::fs::read_to_string(&path) {
        Ok(text) => parse_metrics(&text, &path.display().to_string()),
        Err(e) => (Vec::new(), Some(format!("{}: {e}", path.display()))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn metrics_lines_parse_and_a_bad_line_is_named() {
        let (rows, problem) = parse_metrics(
            "{\"iteration\":1,\"samples\":8192,\"wall_secs\":7.5,\"tested\":true,\
             \"normalized_return\":0.02,\"episode_len_mean\":17.0,\"other\":1}\n\
             not json\n\
             \n\
             {\"iteration\":2,\"samples\":16384,\"wall_secs\":15.0,\
             \"normalized_return\":0.02,\"episode_len_mean\":18.0}\n",
            "run/metrics.jsonl",
        );
        assert_eq!(rows.len(), 2);
        assert_eq!(rows[1].samples, 16384);
        assert!(rows[0].tested && !rows[1].tested);
        let p = problem.unwrap_or_default();
        assert!(p.starts_with("run/metrics.jsonl:2: "), "{p}");
    }

    #[test]
    fn metrics_rows_with_null_fields_are_kept() {
        // The trainer writes null for a mean with nothing to average: no episode ended in
        // iteration 2 (episode_len_mean), and no test has run yet (normalized_return).
        let (rows, problem) = parse_metrics(
            "{\"iteration\":1,\"samples\":8192,\"wall_secs\":7.5,\"tested\":false,\
             \"normalized_return\":null,\"episode_len_mean\":17.0}\n\
             {\"iteration\":2,\"samples\":16384,\"wall_secs\":15.0,\"tested\":true,\
             \"normalized_return\":0.25,\"episode_len_mean\":null}\n",
            "m",
        );
        assert_eq!(problem, None);
        assert_eq!(rows.len(), 2);
        assert_eq!(rows[0].normalized_return, None);
        assert_eq!(rows[0].episode_len_mean, Some(17.0));
        assert_eq!(rows[1].normalized_return, Some(0.25));
        assert_eq!(rows[1].episode_len_mean, None);
    }

    #[test]
    fn a_row_written_reads_back_the_same_and_nan_survives_as_nan() {
        let row = MetricsRow {
            iteration: 3,
            samples: 24576,
            wall_secs: 21.5,
            normalized_return: Some(0.25),
            explained_variance: f64::NAN,
            actor_lr: 1e-5,
            ..MetricsRow::default()
        };
        let line = row.to_line();
        assert!(line.ends_with("}\n") && !line[..line.len() - 1].contains('\n'));
        assert!(line.contains("\"explained_variance\":null"), "{line}");
        let (rows, problem) = parse_metrics(&line, "m");
        assert_eq!(problem, None);
        let back = &rows[0];
        assert!(back.explained_variance.is_nan());
        let mut same = back.clone();
        same.explained_variance = row.explained_variance;
        assert_eq!(same.iteration, row.iteration);
        assert_eq!(same.normalized_return, row.normalized_return);
        assert_eq!(same.actor_lr.to_bits(), row.actor_lr.to_bits());
        // The three required fields.
        let (rows, problem) = parse_metrics("{\"iteration\":1,\"samples\":8}\n", "m");
        assert!(rows.is_empty());
        assert!(problem.unwrap_or_default().contains("wall_secs"));
    }

    #[test]
    fn an_unreadable_file_is_named() {
        let (rows, problem) = read_metrics(Path::new("/nonexistent-run-folder"));
        assert!(rows.is_empty());
        let p = problem.unwrap_or_default();
        assert!(
            p.starts_with("/nonexistent-run-folder/metrics.jsonl: "),
            "{p}"
        );
    }
}
