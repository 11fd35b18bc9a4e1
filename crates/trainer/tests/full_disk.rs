//! A full disk while training: the trainer must stop with an error that names the file it
//! could not write and says the device is full; the last checkpoint and saved state stay
//! loadable; once space is freed, `--resume` finishes the run with every metrics line in
//! order (a line torn by the full disk is set aside by the resume). Two ways: the run folder
//! on an 8 MiB tmpfs filled up while the smoke run trains (mounting needs root: without it
//! that test prints SKIP and the reason), and, on any machine, atomic_write's injected full
//! disk (the `disk_full` test hook: every write from iteration 13 on fails with ENOSPC).
#![allow(
    clippy::unwrap_used,
    reason = "test code: a failed unwrap is a failed test"
)]

mod common;

use std::io::Write as _;
use std::path::PathBuf;
use std::process::Command;

/// Unmounts on drop, so that a failed assertion leaves no mount behind.
struct Mount(PathBuf);

impl Drop for Mount {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(&self.0).status();
    }
}

#[test]
fn a_full_disk_stops_the_run_with_a_clear_error_and_keeps_the_last_checkpoint() {
    let iterations = 40;
    let Some((dir, cfg)) = common::smoke("full-disk", 32 * (iterations + 1)) else {
        return;
    };
    let disk = dir.join("disk");
    std::fs::create_dir_all(&disk).unwrap();
    let mounted = Command::new("mount")
        .args(["-t", "tmpfs", "-o", "size=8m", "tmpfs"])
        .arg(&disk)
        .output();
    match mounted {
        Ok(o) if o.status.success() => {}
        Ok(o) => {
            println!(
                "SKIP full_disk: cannot mount a tmpfs here ({})",
                String::from_utf8_lossy(&o.stderr).trim()
            );
            return;
        }
        Err(e) => {
            println!("SKIP full_disk: cannot run mount ({e})");
            return;
        }
    }
    let _mount = Mount(disk.clone());
    let text = std::fs::read_to_string(&cfg).unwrap().replace(
        &format!("{:?}", dir.join("runs")),
        &format!("{:?}", disk.join("runs")),
    );
    std::fs::write(&cfg, text).unwrap();
    let run = disk.join("runs/smoke");

    // Past the first state save (iteration 10), then fill the disk to the last byte.
    let child = common::train_until_lines(&cfg, &run, 12);
    let filler = disk.join("filler");
    let mut f = std::fs::File::create(&filler).unwrap();
    let chunk = vec![0u8; 64 << 10];
    while f.write_all(&chunk).is_ok() {}
    while f.write_all(&[0u8]).is_ok() {}
    drop(f);
    let out = child.wait_with_output().unwrap();
    // Space again once the filler goes: the checks, then the resume.
    stopped_by_a_full_disk_then_resumed(out, &run, iterations, || {
        std::fs::remove_file(&filler).unwrap();
    });
    drop(_mount);
    let _ = std::fs::remove_dir_all(&dir);
}

/// The checks after a run stopped by a full disk, then `free` (space again) and the
/// resume: it finishes with every metrics line in order.
fn stopped_by_a_full_disk_then_resumed(
    out: std::process::Output,
    run: &std::path::Path,
    iterations: u64,
    free: impl FnOnce(),
) {
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "the run went on with a full disk");
    println!("full disk: {}", stderr.trim());
    assert!(
        stderr.contains("No space left on device"),
        "the error does not say the disk is full: {stderr}"
    );
    assert!(
        stderr.contains(&run.display().to_string()),
        "the error does not name the file in the run folder: {stderr}"
    );
    // The last good checkpoint and state load.
    let ck = policy::Checkpoint::load(&run.join("checkpoints/latest.safetensors")).unwrap();
    assert!(ck.iteration >= 10, "latest is iteration {}", ck.iteration);
    free();
    let (ok, stdout, stderr) = common::trainer(&["--resume", run.to_str().unwrap()]);
    assert!(ok, "{stdout}\n{stderr}");
    let text = std::fs::read_to_string(run.join("metrics.jsonl")).unwrap();
    let iters: Vec<u64> = text
        .lines()
        .map(|l| {
            serde_json::from_str::<serde_json::Value>(l).unwrap_or_else(|e| panic!("{l:?}: {e}"))
                ["iteration"]
                .as_u64()
                .unwrap()
        })
        .collect();
    assert_eq!(iters, (1..=iterations).collect::<Vec<_>>());
}

#[cfg(feature = "test-hooks")]
#[test]
fn an_injected_full_disk_stops_the_run_with_a_clear_error_and_the_resume_finishes_it() {
    let iterations = 40;
    let Some((dir, cfg)) = common::smoke("injected-full-disk", 32 * (iterations + 1)) else {
        return;
    };
    let run = dir.join("runs/smoke");
    // Past the first state save (iteration 10), every write fails from iteration 13 on: the
    // first to fail is iteration 13's metrics line.
    let out = Command::new(env!("CARGO_BIN_EXE_trainer"))
        .arg(&cfg)
        .env("DEEPMIMIC_TEST_FAULT", "disk_full:0:13")
        .output()
        .unwrap();
    let lines = std::fs::read_to_string(run.join("metrics.jsonl"))
        .unwrap()
        .lines()
        .count();
    assert_eq!(lines, 12, "every metrics line before the full disk is kept");
    // The write that failed is iteration 13's metrics line, and it left nothing torn.
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(
        err.contains(&format!(
            "cannot write {}",
            run.join("metrics.jsonl").display()
        )),
        "{err}"
    );
    stopped_by_a_full_disk_then_resumed(out, &run, iterations, || {});
    assert!(!run.join("metrics.bad.jsonl").exists());
    let _ = std::fs::remove_dir_all(&dir);
}
