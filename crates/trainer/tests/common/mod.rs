//! Helpers shared by the trainer's integration tests.
#![allow(dead_code, reason = "each test file uses a different subset")]
#![allow(
    clippy::unwrap_used,
    reason = "test code: a failed unwrap is a failed test"
)]

use std::path::{Path, PathBuf};
use std::process::Command;

/// The repository root.
pub fn repo() -> PathBuf {
    test_data::repo_root()
}

/// Runs the trainer binary from the repository root: (success, stdout, stderr).
pub fn trainer(args: &[&str]) -> (bool, String, String) {
    trainer_in(&repo(), args)
}

/// Runs the trainer binary from `cwd`: (success, stdout, stderr).
pub fn trainer_in(cwd: &Path, args: &[&str]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_trainer"))
        .args(args)
        .current_dir(cwd)
        .output()
        .unwrap();
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// The walk clip (scripts/setup-data.sh puts it in data/motions) and a fresh temporary
/// directory for `test`; `None`, with a SKIP line, when the clip is absent.
pub fn walk_clip_and_temp_dir(test: &str) -> Option<(PathBuf, PathBuf)> {
    let walk = repo().join("data/motions/humanoid3d_walk.txt");
    if !walk.is_file() {
        println!(
            "SKIP {test}: {} is absent (run scripts/setup-data.sh)",
            walk.display()
        );
        return None;
    }
    Some((walk, temp_dir(test)))
}

/// A fresh, empty temporary directory for `test`.
pub fn temp_dir(test: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("trainer-{test}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// data/runs/smoke.toml with `max_samples`, its runs folder in a fresh temporary directory
/// for `test` and the clip path made absolute: (that directory, the config file).
pub fn smoke(test: &str, max_samples: u64) -> Option<(PathBuf, PathBuf)> {
    let (walk, dir) = walk_clip_and_temp_dir(test)?;
    let text = std::fs::read_to_string(repo().join("data/runs/smoke.toml")).unwrap();
    let text = text
        .replace(
            "max_samples = 96",
            &format!(
                "max_samples = {max_samples}\nruns_dir = {:?}\nname = \"smoke\"",
                dir.join("runs")
            ),
        )
        .replace(
            "../motions/humanoid3d_walk.txt",
            &walk.display().to_string(),
        );
    let cfg = dir.join("smoke.toml");
    std::fs::write(&cfg, text).unwrap();
    Some((dir.clone(), cfg))
}

/// Whole (parseable) lines of `run`'s metrics.jsonl; a line being written is not counted.
pub fn whole_metrics_lines(run: &Path) -> usize {
    std::fs::read_to_string(run.join("metrics.jsonl"))
        .unwrap_or_default()
        .lines()
        .filter(|l| serde_json::from_str::<serde_json::Value>(l).is_ok())
        .count()
}

/// Starts the trainer on `config` (stdout and stderr piped) and returns once `run`'s
/// metrics.jsonl holds `lines` whole lines, failing if the run ends first or makes no
/// progress for two minutes.
pub fn train_until_lines(config: &Path, run: &Path, lines: usize) -> std::process::Child {
    let mut child = Command::new(env!("CARGO_BIN_EXE_trainer"))
        .arg(config)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let t0 = std::time::Instant::now();
    while whole_metrics_lines(run) < lines {
        assert!(child.try_wait().unwrap().is_none(), "the run ended early");
        assert!(
            t0.elapsed() < std::time::Duration::from_secs(120),
            "no progress"
        );
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
    child
}
