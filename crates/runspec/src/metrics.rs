//! A run folder's metrics.jsonl as its readers see it (the viewer's learning curve and
//! `trainer plot`): one JSON object per iteration, of which these fields are read. The
//! trainer writes each line in one write, so a line is whole or absent; a line that does not
//! parse (hand edits, another tool's output) is reported by its number and the rest are kept.

use std::path::Path;

use serde::Deserialize;

/// One line of a run's metrics.jsonl, the fields the learning curve needs.
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
pub struct MetricsRow {
    /// Iteration.
    pub iteration: u64,
    /// Samples so far.
    pub samples: u64,
    /// Wall-clock seconds so far.
    pub wall_secs: f64,
    /// Whether this iteration ran the test phase.
    #[serde(default)]
    pub tested: bool,
    /// Normalized test return (latest test); null before the first test.
    pub normalized_return: Option<f64>,
    /// Mean training episode length (control steps); null when no episode ended in the
    /// iteration.
    pub episode_len_mean: Option<f64>,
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
    let path = run_dir.join("metrics.jsonl");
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
