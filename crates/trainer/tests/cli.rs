//! The `trainer` binary's motion commands, run as a user would.
#![allow(
    clippy::unwrap_used,
    reason = "test code: a failed unwrap is a failed test"
)]

mod common;

use common::{repo, trainer};

use std::path::{Path, PathBuf};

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
    // 0.8135 s at 30 Hz: round(24.41) = 24 samples, each a line with its time, the last at
    // 23/30 s.
    assert!(stdout.contains("  0.767  "), "{stdout}");
    assert!(!stdout.contains("  0.800  "), "{stdout}");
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

/// data/study/walk (the shipped walk policy) and a fresh temporary directory, or `None`
/// with a SKIP line when the walk clip is absent.
fn shipped_walk(test: &str) -> Option<(PathBuf, PathBuf)> {
    let (_, dir) = common::walk_clip_and_temp_dir(test)?;
    Some((repo().join("data/study/walk"), dir))
}

/// `trainer export WALK --out OUT --secs SECS EXTRA...`: its stdout (the export must succeed).
fn export(walk: &std::path::Path, out: &std::path::Path, secs: &str, extra: &[&str]) -> String {
    let mut args = vec![
        "export",
        walk.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--secs",
        secs,
    ];
    args.extend_from_slice(extra);
    let (ok, stdout, stderr) = trainer(&args);
    assert!(ok, "{stderr}");
    stdout
}

/// The humanoid the study's runs use.
fn humanoid() -> motion::Character {
    motion::character_toml::load(&repo().join("data/characters/humanoid3d.toml")).unwrap()
}

/// Largest distance (m) between the bodies of two clips' frames (forward kinematics).
fn largest_body_distance_m(
    c: &motion::Character,
    a: &motion::MotionClip,
    b: &motion::MotionClip,
) -> f32 {
    assert_eq!(a.num_frames(), b.num_frames());
    let (mut ka, mut kb) = (motion::Kinematics::new(c), motion::Kinematics::new(c));
    let mut worst = 0.0f32;
    for (pa, pb) in a.frames().iter().zip(b.frames()) {
        ka.compute(c, pa);
        kb.compute(c, pb);
        for (ta, tb) in ka.world_from_body.iter().zip(&kb.world_from_body) {
            worst = worst.max(ta.translation.distance(tb.translation));
        }
    }
    worst
}

#[test]
fn export_round_trips_through_bvh_an_independent_reader_and_import() {
    let Some((walk, dir)) = shipped_walk("export_round_trips") else {
        return;
    };
    let (bvh, clip, joints) = (
        dir.join("walk.bvh"),
        dir.join("walk.txt"),
        dir.join("joints.json"),
    );
    let export = |out: &std::path::Path, extra: &[&str]| export(&walk, out, "2", extra);
    let stdout = export(
        &bvh,
        &[
            "--units",
            "cm",
            "--joint-positions",
            joints.to_str().unwrap(),
        ],
    );
    // 2 s at the control rate (30 Hz): the start and 60 frames after it.
    assert!(stdout.contains("(61 frames at 30 Hz, 2.000 s)"), "{stdout}");
    assert!(
        stdout.contains("read back: 61 frames, bodies within 0.0"),
        "{stdout}"
    );
    let text = std::fs::read_to_string(&bvh).unwrap();
    assert!(
        text.contains("CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation")
    );
    // The humanoid's thigh is 0.421546 m long (data/characters/humanoid3d.toml, the knee's
    // offset from the hip): 42.1546 cm in a take written in centimetres.
    assert!(
        text.contains("OFFSET 0 -42.15"),
        "{}",
        &text[..text.len().min(2000)]
    );
    let stdout = export(&clip, &[]);
    assert!(stdout.contains("read back: 61 frames"), "{stdout}");

    // An independent reader (bvhio from PyPI, its own forward kinematics) puts every joint
    // within 1 mm of the simulation's joints.
    let python = repo().join(".venv/bin/python");
    let out = std::process::Command::new(&python)
        .arg(repo().join("scripts/check-bvh.py"))
        .args([
            bvh.to_str().unwrap(),
            joints.to_str().unwrap(),
            "--units",
            "cm",
        ])
        .output()
        .unwrap_or_else(|e| panic!("{}: {e} (run scripts/setup-bvhio.sh)", python.display()));
    let report =
        String::from_utf8_lossy(&out.stdout).into_owned() + &String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success(),
        "{report} (run scripts/setup-bvhio.sh)"
    );
    assert!(
        report.contains("bvhio read 61 frames, 915 joint positions"),
        "{report}"
    );

    // import-bvh onto the same character gives the exported clip back: joint to joint by
    // name, no turn, no grounding, the same frame rate.
    let imported = dir.join("imported.txt");
    let (ok, stdout, stderr) = trainer(&[
        "import-bvh",
        "--bvh",
        bvh.to_str().unwrap(),
        "--map",
        "auto",
        "--out",
        imported.to_str().unwrap(),
        "--no-align",
        "--no-ground",
        "--fps",
        "30",
    ]);
    assert!(ok, "{stderr}");
    assert!(stdout.contains("the character's own names"), "{stdout}");
    let c = humanoid();
    let a = motion::deepmimic::load_clip(&clip, &c).unwrap();
    let b = motion::deepmimic::load_clip(&imported, &c).unwrap();
    let err_m = largest_body_distance_m(&c, &a, &b);
    assert!(
        err_m < 0.001,
        "import-bvh of the export: bodies up to {:.3} mm away",
        1000.0 * err_m
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn export_records_at_the_physics_rate_and_pushes() {
    let Some((walk, dir)) = shipped_walk("export_pushes") else {
        return;
    };
    let run = |out: &std::path::Path, extra: &[&str]| {
        let mut all = vec!["--fps", "120"];
        all.extend_from_slice(extra);
        export(&walk, out, "1", &all)
    };
    let (calm, pushed) = (dir.join("calm.txt"), dir.join("pushed.txt"));
    // 1 s at the walk's 120 Hz physics rate: 121 frames.
    assert!(run(&calm, &[]).contains("(121 frames at 120 Hz"));
    run(&pushed, &["--push", "root:0,0,150:0.2@0.3"]);
    let c = humanoid();
    let a = motion::deepmimic::load_clip(&calm, &c).unwrap();
    let b = motion::deepmimic::load_clip(&pushed, &c).unwrap();
    // Until the push (0.3 s = frame 36) the two exports are the same motion.
    for f in 0..=36 {
        assert!(
            a.frames()[f].root_pos_m.distance(b.frames()[f].root_pos_m) < 1e-6,
            "frame {f}"
        );
    }
    // 150 N to the right for 0.2 s is 30 N·s on a 45.0 kg character (the humanoid's mass):
    // 0.67 m/s to the right, which moves the pelvis at least several centimetres right
    // (+z, the character's right at the start) within the next 0.5 s.
    let dz = b.frames()[120].root_pos_m.z - a.frames()[120].root_pos_m.z;
    assert!(dz > 0.03, "the push moved the pelvis {dz:+.3} m sideways");
    // Bad requests are named errors.
    for (args, want) in [
        (vec!["--fps", "25"], "must divide"),
        (vec!["--push", "hand:100:0.2@1"], "no body 'hand'"),
        (vec!["--push", "root:100@1"], "expected BODY:FORCE:SECS@T"),
    ] {
        let mut all = vec!["export", walk.to_str().unwrap(), "--out", "/tmp/x.bvh"];
        all.extend(args);
        let (ok, _, stderr) = trainer(&all);
        assert!(!ok && stderr.contains(want), "{stderr}");
    }
    let (ok, _, stderr) = trainer(&["export", walk.to_str().unwrap(), "--out", "/tmp/x.fbx"]);
    assert!(!ok && stderr.contains("expected a .bvh"), "{stderr}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_push_test_finds_a_force_in_each_direction() {
    let Some((walk, dir)) = shipped_walk("push_test") else {
        return;
    };
    let (ok, stdout, stderr) = trainer(&[
        "eval",
        walk.to_str().unwrap(),
        "--push-test",
        "--push-phases",
        "2",
        "--json",
    ]);
    assert!(ok, "{stderr}");
    let report: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    let dirs = report["directions"].as_array().unwrap();
    let names: Vec<&str> = dirs
        .iter()
        .map(|d| d["direction"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["forward", "backward", "left", "right"]);
    for d in dirs {
        let f = d["survived_n"].as_f64().unwrap();
        // The shipped walk (NR 0.90) survives a small push, and no policy survives the
        // bisection's 4000 N top (800 N·s on the 45 kg humanoid: 18 m/s): a force outside
        // both bounds means the push was not applied or not bisected.
        assert!((50.0..4000.0).contains(&f), "{d}");
        assert_eq!(d["per_phase_n"].as_array().unwrap().len(), 2);
    }
    assert_eq!(report["push_secs"].as_f64(), Some(0.2));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn per_episode_lists_the_jump_hop_starts_that_cannot_stand() {
    // The jump hop clip's last two frames snap its root back 0.73 m, and the filtered
    // reference velocity of a start in its last 4.2% (phase 0.958 on) throws the character
    // backwards at 0.6-11.4 m/s: the shipped policy falls from every such start within 1 s
    // (docs/RESULTS.md, "Starts the jump hop clip cannot give", measured with `trainer
    // export --start-phase`). The test's seed 12345 starts one of its 32 episodes there.
    let run = repo().join("data/study/jump_hop");
    let (ok, stdout, stderr) = trainer(&["eval", run.to_str().unwrap(), "--per-episode", "--json"]);
    assert!(ok, "{stderr}");
    let report: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    let episodes = report["per_episode"].as_array().unwrap();
    assert_eq!(episodes.len(), 32);
    let field = |e: &serde_json::Value, k: &str| e[k].as_f64().unwrap();
    let late: Vec<&serde_json::Value> = episodes
        .iter()
        .filter(|e| field(e, "start_phase") >= 0.958)
        .collect();
    assert!(!late.is_empty(), "{episodes:?}");
    for e in &late {
        assert_eq!(e["end"], "fall", "{e}");
        assert!(field(e, "steps") <= 30.0, "{e}");
    }
    let falls = episodes.iter().filter(|e| e["end"] == "fall").count();
    assert_eq!(Some(falls as u64), report["falls"].as_u64());
    let mean = episodes
        .iter()
        .map(|e| field(e, "normalized_return"))
        .sum::<f64>()
        / 32.0;
    let nr = report["normalized_return"].as_f64().unwrap();
    assert!((mean - nr).abs() < 1e-9, "{mean} against {nr}");
    // The text form lists them too: a header and one line per episode, the same episodes.
    let (ok, stdout, stderr) = trainer(&[
        "eval",
        run.to_str().unwrap(),
        "--per-episode",
        "--episodes",
        "3",
    ]);
    assert!(ok, "{stderr}");
    let table: Vec<&str> = stdout
        .lines()
        .skip_while(|l| !l.starts_with("episode  start phase"))
        .skip(1)
        .collect();
    assert_eq!(table.len(), 3, "{stdout}");
    for (line, e) in table.iter().zip(episodes) {
        let phase: f64 = line.split_whitespace().nth(1).unwrap().parse().unwrap();
        assert!(
            (phase - field(e, "start_phase")).abs() < 1e-4,
            "{line} against {e}"
        );
    }
}

#[test]
fn plot_draws_the_median_over_seeds_of_a_shipped_row() {
    // A shipped row as scripts/study-ship.sh lays it out: the median seed at the top, the
    // others in seeds/N/. Seed 1 tests 0.2 then 0.6, seed 2 0.4 then 0.8, seed 3 0.0 then
    // 0.9 (at 1 M and 2 M samples): the median is seed 2's 0.4 and then 0.8.
    let dir = std::env::temp_dir().join(format!("dm_plot_seeds_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let row = dir.join("run");
    let write = |folder: &std::path::Path, seed: u32, nrs: [f64; 2]| {
        std::fs::create_dir_all(folder).unwrap();
        std::fs::write(
            folder.join("config.toml"),
            format!("[train]\nseed = {seed}\n"),
        )
        .unwrap();
        let lines: Vec<String> = nrs
            .iter()
            .enumerate()
            .map(|(k, nr)| {
                format!(
                    r#"{{"iteration":{},"samples":{},"wall_secs":1.0,"tested":true,"normalized_return":{nr}}}"#,
                    k + 1,
                    (k + 1) * 1_000_000
                )
            })
            .collect();
        std::fs::write(folder.join("metrics.jsonl"), lines.join("\n") + "\n").unwrap();
    };
    write(&row, 2, [0.4, 0.8]);
    write(&row.join("seeds/1"), 1, [0.2, 0.6]);
    write(&row.join("seeds/3"), 3, [0.0, 0.9]);
    let png = dir.join("curve.png");
    // `trainer plot RUN --bar 0.5` into curve.png; its stdout must name `said`.
    let plot = |run: &Path, said: &str| {
        let (ok, stdout, stderr) = trainer(&[
            "plot",
            run.to_str().unwrap(),
            "--bar",
            "0.5",
            "--out",
            png.to_str().unwrap(),
        ]);
        assert!(ok, "{stderr}");
        assert!(stdout.contains(said), "{stdout}");
    };
    plot(&row, "3 seeds, median test NR 0.800 at 2.00 M samples");
    // 1100 × 620, 8-bit RGB (colour type 2), not interlaced: the IHDR fields.
    let bytes = std::fs::read(&png).unwrap();
    assert_eq!(&bytes[16..24], &[0, 0, 4, 76, 0, 0, 2, 108]);
    assert_eq!((bytes[24], bytes[25], bytes[28]), (8, 2, 0));
    // The median line is drawn in (200, 40, 40) and the bar in (40, 90, 200).
    let img = image::load_from_memory(&bytes).unwrap().to_rgb8();
    let count = |c: [u8; 3]| img.pixels().filter(|p| p.0 == c).count();
    assert!(count([200, 40, 40]) > 200, "no median drawn");
    assert!(count([40, 90, 200]) > 200, "no bar drawn");
    // One run with a bar (a suite skill's single seed) is drawn as the seeds' figure, bar
    // included: 1100 px wide, where the one-run figure without a bar has other panels.
    let one = dir.join("one");
    write(&one, 1, [0.3, 0.7]);
    plot(&one, "1 seed, median test NR 0.700 at 2.00 M samples");
    let img = image::open(&png).unwrap().to_rgb8();
    assert_eq!(img.dimensions(), (1100, 620));
    let count = |c: [u8; 3]| img.pixels().filter(|p| p.0 == c).count();
    assert!(count([40, 90, 200]) > 200, "no bar drawn for one run");
    // A bar outside [0, 1] is refused.
    let (ok, _, stderr) = trainer(&["plot", row.to_str().unwrap(), "--bar", "1.5"]);
    assert!(!ok && stderr.contains("between 0 and 1"), "{stderr}");
    let _ = std::fs::remove_dir_all(&dir);
}
