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

/// data/runs/smoke.toml with `max_samples`, its runs folder in a fresh temporary directory
/// for `test` and the clip path made absolute: (that directory, the config file).
pub fn smoke(test: &str, max_samples: u64) -> Option<(PathBuf, PathBuf)> {
    let walk = repo().join("data/motions/humanoid3d_walk.txt");
    if !walk.is_file() {
        println!(
            "SKIP {test}: {} is absent (run scripts/setup-data.sh)",
            walk.display()
        );
        return None;
    }
    let dir = std::env::temp_dir().join(format!("trainer-{test}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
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
