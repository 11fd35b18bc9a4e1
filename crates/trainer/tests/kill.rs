//! Hard kills: the smoke configuration with a checkpoint every iteration (so that kills land
//! in checkpoint and metrics writes too) is killed with SIGKILL at 20 pseudo-random moments,
//! the first before its first state save, and resumed with `--resume` each time. After every
//! kill, every file of the run folder parses, metrics.jsonl holds iterations 1..n in order
//! with no torn or repeated line, and the resume starts at most `STATE_SAVE_EVERY_ITERS` (10)
//! iterations before the last line written (or, with no state saved yet, starts the run
//! over from its config.toml). Then the run finishes. SIGTERM stops a run cleanly, with the
//! resume command.
#![allow(
    clippy::unwrap_used,
    reason = "test code: a failed unwrap is a failed test"
)]

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Duration;

/// The trainer's state-save cadence (src/train/state.rs `STATE_SAVE_EVERY_ITERS`).
const STATE_SAVE_EVERY_ITERS: u64 = 10;

/// A smoke run of `iterations` iterations (4 envs × 8 steps = 32 samples each, plus the
/// normaliser's first rollout) in a fresh folder, checkpointing every iteration.
fn config(test: &str, iterations: u64) -> Option<(PathBuf, PathBuf)> {
    let (dir, cfg) = common::smoke(test, 32 * (iterations + 1))?;
    let text = std::fs::read_to_string(&cfg)
        .unwrap()
        .replace("checkpoint_every_iters = 2", "checkpoint_every_iters = 1");
    std::fs::write(&cfg, text).unwrap();
    Some((dir, cfg))
}

/// Iterations of metrics.jsonl, checking that every line is complete JSON.
fn metric_iterations(run: &Path) -> Vec<u64> {
    let text = std::fs::read_to_string(run.join("metrics.jsonl")).unwrap_or_default();
    assert!(
        text.is_empty() || text.ends_with('\n'),
        "torn last line: {text:?}"
    );
    text.lines()
        .map(|l| {
            let v: serde_json::Value =
                serde_json::from_str(l).unwrap_or_else(|e| panic!("torn line {l:?}: {e}"));
            v["iteration"].as_u64().unwrap()
        })
        .collect()
}

/// The last iteration in metrics.jsonl while the trainer may be writing it (a line being
/// written is not counted).
fn metric_iterations_lenient(run: &Path) -> u64 {
    std::fs::read_to_string(run.join("metrics.jsonl"))
        .unwrap_or_default()
        .lines()
        .rev()
        .filter_map(|l| serde_json::from_str::<serde_json::Value>(l).ok())
        .find_map(|v| v["iteration"].as_u64())
        .unwrap_or(0)
}

/// Every file of the run folder parses (temporary files of a killed write aside: their
/// targets hold the last complete contents, and the resume removes them).
fn check_files(run: &Path) {
    for folder in [
        run.to_path_buf(),
        run.join("checkpoints"),
        run.join("state"),
    ] {
        let Ok(entries) = std::fs::read_dir(&folder) else {
            continue;
        };
        for entry in entries {
            let path = entry.unwrap().path();
            let name = path.file_name().unwrap().to_string_lossy().into_owned();
            if name.starts_with('.') || path.is_dir() {
                continue;
            }
            let text = || std::fs::read_to_string(&path).unwrap();
            match path.extension().and_then(|e| e.to_str()) {
                Some("safetensors") => {
                    policy::Checkpoint::load(&path).unwrap_or_else(|e| panic!("{name}: {e}"));
                }
                Some("json") => {
                    serde_json::from_str::<serde_json::Value>(&text())
                        .unwrap_or_else(|e| panic!("{name}: {e}"));
                }
                Some("toml") => {
                    assert!(text().contains("[train]"), "{name}");
                }
                // metrics.jsonl: checked line by line; agent.pt: the resume loads it.
                _ => {}
            }
        }
    }
    let iters = metric_iterations(run);
    let expected: Vec<u64> = (1..=iters.len() as u64).collect();
    assert_eq!(iters, expected, "metrics lines out of order or repeated");
}

#[test]
fn twenty_hard_kills_lose_at_most_one_save_interval_and_the_run_finishes() {
    // Long enough that no start runs to the end before its kill: each start adds at most
    // 22 lines (and loses up to a save interval), 20 starts at most 440.
    let iterations = 500;
    let Some((dir, cfg)) = config("kill", iterations) else {
        return;
    };
    let run = dir.join("runs/smoke");
    // Kill moments from a fixed linear congruential sequence: after 3-22 more metrics lines
    // than the previous start left, plus 0-99 ms, so that kills fall at random points of an
    // iteration (rollout, update, test, metrics and checkpoint writes) whatever the speed.
    // The first kill comes 1-5 lines into the fresh run, before its first state save.
    let mut x: u64 = 12345;
    let mut next = || {
        x = x
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        x >> 33
    };
    let mut kills = 0;
    let mut resumes = 0;
    let mut starts_over = 0;
    while kills < 20 {
        let resume = run.join("config.toml").is_file();
        let mut cmd = Command::new(env!("CARGO_BIN_EXE_trainer"));
        if resume {
            cmd.args(["--resume", run.to_str().unwrap()]);
        } else {
            cmd.arg(cfg.to_str().unwrap());
        }
        let last_before = metric_iterations(&run).last().copied().unwrap_or(0);
        let target = if resume {
            last_before + 3 + next() % 20
        } else {
            1 + next() % 5
        };
        let extra_ms = next() % 100;
        let mut child = cmd
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        while child.try_wait().unwrap().is_none() && metric_iterations_lenient(&run) < target {
            std::thread::sleep(Duration::from_millis(5));
        }
        std::thread::sleep(Duration::from_millis(extra_ms));
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended before kill {}",
            kills + 1
        );
        if kills == 0 {
            assert!(
                !run.join("state/agent.pt").is_file(),
                "the first kill is meant to land before the first state save"
            );
        }
        child.kill().unwrap(); // SIGKILL
        kills += 1;
        let out = child.wait_with_output().unwrap();
        let stdout = String::from_utf8_lossy(&out.stdout);
        if resume {
            resumes += 1;
            // "resuming run … at iteration k, …": k is at most one save interval back; or,
            // with no state saved yet, the run starts over from its config.toml.
            let k: u64 = if stdout.contains("starting it over from its config.toml") {
                starts_over += 1;
                0
            } else {
                stdout
                    .split("at iteration ")
                    .nth(1)
                    .and_then(|s| s.split(',').next())
                    .and_then(|s| s.trim().parse().ok())
                    .unwrap_or_else(|| panic!("no resume line in {stdout}"))
            };
            assert!(
                last_before <= k + STATE_SAVE_EVERY_ITERS,
                "resumed at {k}, but iteration {last_before} had been written"
            );
        }
        check_files(&run);
    }
    // Every kill but the first is of a resume, and the first resume started the run over.
    assert_eq!(resumes, 19);
    assert!(starts_over >= 1, "no resume started over");
    // Now let it finish: the 20th resume.
    resume_to_the_end(&run, iterations);
    let leftovers: Vec<_> = std::fs::read_dir(run.join("checkpoints"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with('.'))
        .collect();
    assert!(leftovers.is_empty(), "temporary files left: {leftovers:?}");
    assert!(
        !run.join("metrics.bad.jsonl").exists(),
        "a kill tore a metrics line"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_run_stopped_before_its_first_save_resumes_by_starting_over() {
    let Some((dir, cfg)) = config("first_save", 12) else {
        return;
    };
    let run = dir.join("runs/smoke");
    // Killed after its second metrics line: config.toml is there, no saved state.
    let mut child = common::train_until_lines(&cfg, &run, 2);
    child.kill().unwrap();
    let _ = child.wait();
    assert!(run.join("config.toml").is_file());
    assert!(!run.join("state/agent.pt").exists());
    let out = Command::new(env!("CARGO_BIN_EXE_trainer"))
        .args(["--resume", run.to_str().unwrap()])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(stdout.contains("no saved state yet"), "{stdout}");
    assert_eq!(metric_iterations(&run), (1..=12).collect::<Vec<u64>>());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Starts the smoke run of `iterations` iterations, sends `signal` (`TERM`, `HUP`) after
/// its first metrics line, and checks that it saved, said how to continue and exited 0.
/// Returns the run folder and the temporary folder holding it.
fn stopped_by(signal: &str, test: &str, iterations: u64) -> Option<(PathBuf, PathBuf)> {
    let (dir, cfg) = config(test, iterations)?;
    let run = dir.join("runs/smoke");
    let child = Command::new(env!("CARGO_BIN_EXE_trainer"))
        .arg(cfg.to_str().unwrap())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    // Wait for the first iterations, then ask it to stop.
    for _ in 0..600 {
        if !metric_iterations(&run).is_empty() {
            break;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    let ok = Command::new("kill")
        .args([format!("-{signal}"), child.id().to_string()])
        .status()
        .unwrap()
        .success();
    assert!(ok);
    let out = child.wait_with_output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "SIG{signal}: {stdout}");
    assert!(
        stdout.contains("interrupted") && stdout.contains("--resume"),
        "SIG{signal}: {stdout}"
    );
    // It saved where it stopped: the latest checkpoint is its last iteration.
    let n = metric_iterations(&run).len() as u64;
    assert!(
        n < iterations,
        "SIG{signal}: the run finished before the signal"
    );
    let ck = policy::Checkpoint::load(&run.join("checkpoints/latest.safetensors")).unwrap();
    assert_eq!(ck.iteration, n, "SIG{signal}");
    Some((run, dir))
}

#[test]
fn sigterm_saves_and_prints_the_resume_command() {
    let Some((_, dir)) = stopped_by("TERM", "sigterm", 100_000) else {
        return;
    };
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn sighup_saves_exits_0_and_the_resume_finishes_the_run() {
    // A closed terminal: the run stops as on Ctrl-C, and `--resume` then runs it to its end.
    let iterations = 300;
    let Some((run, dir)) = stopped_by("HUP", "sighup", iterations) else {
        return;
    };
    resume_to_the_end(&run, iterations);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `--resume` of `run` finishes it: exit 0, every file parses, `iterations` metrics lines in
/// order, and the latest checkpoint is the last iteration.
fn resume_to_the_end(run: &Path, iterations: u64) {
    let out = Command::new(env!("CARGO_BIN_EXE_trainer"))
        .args(["--resume", run.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    check_files(run);
    assert_eq!(metric_iterations(run).len() as u64, iterations);
    let ck = policy::Checkpoint::load(&run.join("checkpoints/latest.safetensors")).unwrap();
    assert_eq!(ck.iteration, iterations);
}
