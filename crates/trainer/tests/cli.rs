//! The `trainer` binary's motion commands, run as a user would.
#![allow(
    clippy::unwrap_used,
    reason = "test code: a failed unwrap is a failed test"
)]

mod common;

use common::{repo, trainer};

use std::path::PathBuf;

fn shared(test: &str) -> Option<PathBuf> {
    test_data::shared_data(test)
}

#[test]
fn help_lists_the_commands() {
    let (ok, stdout, _) = trainer(&["--help"]);
    assert!(ok);
    assert!(
        stdout.contains("import-bvh")
            && stdout.contains("inspect-motion")
            && stdout.contains("repair-motion"),
        "{stdout}"
    );
    let (ok, stdout, _) = trainer(&["import-bvh", "--help"]);
    assert!(ok);
    for flag in ["--bvh", "--map", "--out", "--start", "--end", "--fps"] {
        assert!(stdout.contains(flag), "{flag} missing from:\n{stdout}");
    }
}

#[test]
fn inspect_motion_warns_about_the_incomplete_jump_hop_cycle() {
    // The study's clip ships with the project (data/motions/README.md).
    let hop = repo().join("data/motions/jump_hop.txt");
    let (ok, stdout, stderr) = trainer(&["inspect-motion", hop.to_str().unwrap()]);
    assert!(ok, "{stderr}");
    // The clip's source notes: 120 frames at 1/60 s, 1.983 s, the root advances +1.894 m in x.
    assert!(stdout.contains("duration      1.98"), "{stdout}");
    assert!(stdout.contains("(120 frames at 60.0 Hz)"), "{stdout}");
    assert!(stdout.contains("root delta    (+1.894,"), "{stdout}");
    assert!(stdout.contains("WARNING: not a complete cycle"), "{stdout}");
    // Its lowest point leaves the ground after frame 8 and never comes back (the clip ends
    // about 10 cm up, before the landing): forward kinematics of its frames in Python, at
    // t = i/30 s for i = 0..58, puts 53 of the 59 samples above 2 cm: 53/59 × 1.9833 s.
    assert!(stdout.contains("flight        airborne 1.78"), "{stdout}");
    let walk = repo().join("data/motions/humanoid3d_walk.txt");
    if !walk.is_file() {
        println!(
            "SKIP the walk half: {} is absent (run scripts/setup-data.sh)",
            walk.display()
        );
        return;
    }
    let (ok, stdout, stderr) = trainer(&["inspect-motion", walk.to_str().unwrap()]);
    assert!(ok, "{stderr}");
    // The walk clip's root advances 1.239 m per 1.2666 s cycle: its last frame's root x
    // minus its first's, read off the file (DeepMimic's humanoid3d_walk.txt).
    assert!(stdout.contains("root delta    (+1.239,"), "{stdout}");
    assert!(!stdout.contains("WARNING"), "{stdout}");
    assert!(
        stdout.contains("right_ankle") && stdout.contains("fastest joints"),
        "{stdout}"
    );
}

#[test]
fn repair_motion_closes_the_jump_hop_and_refuses_a_walk() {
    let hop = repo().join("data/motions/jump_hop.txt");
    let out = std::env::temp_dir().join(format!("dm-repair-{}.txt", std::process::id()));
    let (ok, stdout, stderr) = trainer(&[
        "repair-motion",
        hop.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{stderr}");
    // docs/STUDY.md: a 0.256 m rise in 0.80 s against a ballistic 0.229 s gives x3.50; the
    // repaired clip closes (no warning in the report of the written clip).
    assert!(stdout.contains("x3.50 from gravity"), "{stdout}");
    assert!(!stdout.contains("WARNING"), "{stdout}");
    let (ok, stdout, stderr) = trainer(&["inspect-motion", out.to_str().unwrap(), "--frames"]);
    assert!(ok, "{stderr}");
    // 0.862 s at 30 Hz: 26 samples, each a line with its time.
    assert!(stdout.contains("  0.833  "), "{stdout}");
    assert!(stdout.contains("lowest_body"), "{stdout}");
    std::fs::remove_file(&out).unwrap();
    // A clip that never leaves the ground has no flight to repair: an error naming the file.
    let walk = repo().join("data/motions/humanoid3d_walk.txt");
    if !walk.is_file() {
        println!("SKIP the walk half: {} is absent", walk.display());
        return;
    }
    let (ok, _, stderr) = trainer(&[
        "repair-motion",
        walk.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!ok);
    assert!(
        stderr.contains("humanoid3d_walk.txt") && stderr.contains("no frame is airborne"),
        "{stderr}"
    );
    assert!(!out.exists());
}

#[test]
fn import_bvh_writes_a_clip_that_inspect_motion_reads() {
    let Some(shared) = shared("import_bvh_writes_a_clip_that_inspect_motion_reads") else {
        return;
    };
    let dir = std::env::temp_dir().join(format!("dm-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("walk.txt");
    let map = dir.join("map.toml");
    let bvh = shared.join("bvh/cmu_131_01_walk.bvh");
    let (ok, stdout, stderr) = trainer(&[
        "import-bvh",
        "--bvh",
        bvh.to_str().unwrap(),
        "--map",
        "auto",
        "--out",
        out.to_str().unwrap(),
        "--start",
        "1",
        "--end",
        "3",
        "--fps",
        "60",
        "--save-map",
        map.to_str().unwrap(),
    ]);
    assert!(ok, "{stderr}");
    // The guessed map is printed, then the report.
    assert!(stdout.contains("right_knee = \"RightKnee\""), "{stdout}");
    assert!(
        stdout.contains("bone-direction error") && stdout.contains("loop closure"),
        "{stdout}"
    );
    // 2 s at 60 Hz: frames 0, 1/60, ..., 2 s → 121 frames.
    assert!(stdout.contains("(121 frames at 60 Hz"), "{stdout}");
    // The saved map is a valid map file.
    let (ok, _, stderr) = trainer(&[
        "import-bvh",
        "--bvh",
        bvh.to_str().unwrap(),
        "--map",
        map.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{stderr}");
    let (ok, stdout, stderr) = trainer(&["inspect-motion", out.to_str().unwrap()]);
    assert!(ok, "{stderr}");
    assert!(stdout.contains("loop          none"), "{stdout}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_closed_pipe_ends_the_output_quietly() {
    // `trainer inspect-motion … | head` closes the pipe early: the trainer ends with 141
    // (128 + SIGPIPE, as a shell reports it), without a panic message. The pipe's read end is
    // closed before the trainer starts, so its first write fails.
    let (reader, writer) = std::io::pipe().unwrap();
    drop(reader);
    let hop = repo().join("data/motions/jump_hop.txt");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_trainer"))
        .args(["inspect-motion", hop.to_str().unwrap(), "--frames"])
        .stdout(writer)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(141), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
}

#[test]
fn bad_input_is_a_clear_error_not_a_panic() {
    let bad = repo().join("tests/corpus/motion/frame_43_numbers.txt");
    let (ok, _, stderr) = trainer(&["inspect-motion", bad.to_str().unwrap()]);
    assert!(!ok);
    assert!(
        stderr.starts_with("error: ")
            && stderr.contains("frame_43_numbers.txt: frame 1: expected 44 numbers"),
        "{stderr}"
    );
    assert!(!stderr.contains("panicked"), "{stderr}");
    let (ok, _, stderr) = trainer(&["inspect-motion", "no/such/clip.txt"]);
    assert!(
        !ok && stderr.contains("no/such/clip.txt: cannot read"),
        "{stderr}"
    );
    let bvh = repo().join("tests/corpus/bvh/valid_tiny.bvh");
    let (ok, _, stderr) = trainer(&[
        "import-bvh",
        "--bvh",
        bvh.to_str().unwrap(),
        "--map",
        "auto",
        "--out",
        "/tmp/never.txt",
    ]);
    assert!(!ok && stderr.contains("must be mapped"), "{stderr}");
}
