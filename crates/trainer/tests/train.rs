//! `trainer run.toml`, `--resume` and `eval`, run as a user would on the tiny smoke config.
#![allow(
    clippy::unwrap_used,
    reason = "test code: a failed unwrap is a failed test"
)]

mod common;

use common::{repo, smoke, trainer, trainer_in};

use std::path::Path;

fn metrics(run: &Path) -> Vec<serde_json::Value> {
    std::fs::read_to_string(run.join("metrics.jsonl"))
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

#[test]
fn smoke_run_writes_a_complete_run_folder() {
    // A budget of 127 samples, not a whole number of 32-sample iterations: the run stops
    // at the last whole iteration within it, 96 samples (a rule of "stop once past the
    // budget" would run a third iteration to 128).
    let Some((dir, cfg)) = smoke("smoke_run", 127) else {
        return;
    };
    let (ok, out, err) = trainer(&[cfg.to_str().unwrap()]);
    assert!(ok, "{out}\n{err}");
    let run = dir.join("runs/smoke");
    for f in [
        "config.toml",
        "metrics.jsonl",
        "checkpoints/latest.safetensors",
        "checkpoints/best.safetensors",
        "checkpoints/iter_000002.safetensors",
        "state/agent.pt",
        "state/trainer.json",
    ] {
        assert!(run.join(f).is_file(), "{f} missing");
    }
    // 96 samples of 4 envs × 8 steps: one rollout seeds the normaliser, then 2 iterations,
    // one metrics line each, with every metric.
    let m = metrics(&run);
    assert_eq!(m.len(), 2);
    // smoke.toml tests every 5 iterations: iteration 1 is tested as the first, iteration 2 as
    // the last of the run.
    assert_eq!(m[0]["tested"], true);
    assert_eq!(m[1]["tested"], true);
    for (i, line) in m.iter().enumerate() {
        assert_eq!(line["iteration"], i as u64 + 1);
        assert_eq!(line["samples"], 32 * (i as u64 + 2));
        for key in [
            "wall_secs",
            "samples_per_s",
            "normalized_return",
            "fall_rate",
            "pose_termination_rate",
            "reward_pose",
            "reward_com",
            "actor_loss",
            "critic_loss",
            "approx_kl",
            "clip_fraction",
            "explained_variance",
            "secs_physics_cpu",
            "secs_update",
            "minibatch_dropped_samples",
        ] {
            assert!(!line[key].is_null(), "iteration {}: {key} missing", i + 1);
        }
        // 32 samples in minibatches of 16: nothing is left out of the update.
        assert_eq!(line["minibatch_dropped_samples"], 0);
    }
    // The checkpoint is a humanoid policy the plain-Rust crate loads: 197 in, 36 out.
    let ck = policy::Checkpoint::load(&run.join("checkpoints/latest.safetensors")).unwrap();
    assert_eq!(
        (ck.obs_dim(), ck.act_dim(), ck.iteration, ck.samples),
        (197, 36, 2, 96)
    );
    assert_eq!(ck.meta("sim_hz"), Some("240"));
    // Training into the same folder again is refused with the way out.
    let (ok, _, err) = trainer(&[cfg.to_str().unwrap()]);
    assert!(!ok && err.contains("--resume"), "{err}");
    // plot draws the learning curve into a PNG.
    let png = dir.join("curve.png");
    let (ok, out, err) = trainer(&[
        "plot",
        run.to_str().unwrap(),
        "--out",
        png.to_str().unwrap(),
    ]);
    assert!(ok, "{out}\n{err}");
    let bytes = std::fs::read(&png).unwrap();
    assert_eq!(
        &bytes[..8],
        &[0x89, b'P', b'N', b'G', 0x0D, 0x0A, 0x1A, 0x0A]
    );
    // 1100 × 760 RGB (the IHDR width and height, big-endian at bytes 16..24).
    assert_eq!(&bytes[16..24], &[0, 0, 4, 76, 0, 0, 2, 248]);
    // The curves are drawn in (200, 40, 40) and the labels in black: both are there.
    let img = image::load_from_memory(&bytes).unwrap().to_rgb8();
    let count = |c: [u8; 3]| img.pixels().filter(|p| p.0 == c).count();
    assert!(count([200, 40, 40]) > 50, "no curve drawn");
    assert!(count([0, 0, 0]) > 500, "no axes or labels drawn");
    // eval --json reports the documented keys.
    let (ok, out, err) = trainer(&["eval", run.to_str().unwrap(), "--episodes", "2", "--json"]);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    for key in [
        "normalized_return",
        "success_rate",
        "mpjpe_mm",
        "episode_len_mean",
    ] {
        assert!(v[key].is_number(), "{key} missing: {out}");
    }
    // smoke.toml trains without pose termination: there is none to keep, and eval says so.
    let (ok, _, err) = trainer(&["eval", run.to_str().unwrap(), "--pose-termination"]);
    assert!(!ok && err.contains("pose_termination_m = 0"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn pose_terminations_are_counted_in_the_metrics() {
    let Some((dir, cfg)) = smoke("smoke_pose_limit", 96) else {
        return;
    };
    // A 5 cm limit: an untrained policy's bodies stray that far within a few steps, long
    // before anything falls (smoke.toml starts on the walk's standing frames).
    let (ok, out, err) = trainer(&[
        cfg.to_str().unwrap(),
        "--set",
        "episode.pose_termination_m=0.05",
    ]);
    assert!(ok, "{out}\n{err}");
    let m = metrics(&dir.join("runs/smoke"));
    let mut seen = 0.0;
    for line in &m {
        let (pose, fall) = (
            line["pose_termination_rate"].as_f64().unwrap(),
            line["fall_rate"].as_f64().unwrap(),
        );
        assert!((0.0..=fall).contains(&pose), "{line}");
        seen += pose;
    }
    assert!(seen > 0.0, "no pose terminations counted: {m:?}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn eval_keeps_the_training_pose_termination_on_request() {
    // The shipped repaired jump hop trained without a pose limit and falls in none of its
    // test episodes. Given a 0.5 m limit in its config.toml (a
    // copy of the row) and kept in the test, the limit ends its episodes sooner (measured on
    // the 32 episodes of seed 12345: 600.0 steps without, 304.6 with, 30 of the 30 ends
    // caused by the limit; a 1 m limit ends none of them).
    let row = repo().join("data/study/jump_hop_repaired");
    let dir = std::env::temp_dir().join(format!("dm-pose-limit-{}", std::process::id()));
    std::fs::create_dir_all(dir.join("checkpoints")).unwrap();
    let config = std::fs::read_to_string(row.join("config.toml")).unwrap();
    assert!(config.contains("\npose_termination_m = 0.0\n"), "{config}");
    std::fs::write(
        dir.join("config.toml"),
        config.replace(
            "\npose_termination_m = 0.0\n",
            "\npose_termination_m = 0.5\n",
        ),
    )
    .unwrap();
    std::fs::copy(
        row.join("checkpoints/latest.safetensors"),
        dir.join("checkpoints/latest.safetensors"),
    )
    .unwrap();
    let eval = |extra: &[&str]| -> serde_json::Value {
        let mut args = vec!["eval", dir.to_str().unwrap(), "--json"];
        args.extend_from_slice(extra);
        let (ok, out, err) = trainer(&args);
        assert!(ok, "{out}\n{err}");
        serde_json::from_str(&out).unwrap()
    };
    let (test, kept) = (eval(&[]), eval(&["--pose-termination"]));
    let len = |v: &serde_json::Value| v["episode_len_mean"].as_f64().unwrap();
    assert!(
        len(&kept) < len(&test),
        "with the limit {kept}, without {test}"
    );
    assert_eq!(test["pose_termination_m"], 0.0);
    assert_eq!(test["pose_terminations"], 0);
    assert_eq!(kept["pose_termination_m"], 0.5);
    let ended = kept["pose_terminations"].as_u64().unwrap();
    assert!(
        ended > 0 && ended <= kept["falls"].as_u64().unwrap(),
        "{kept}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn resume_continues_where_the_run_stopped() {
    let Some((dir, cfg)) = smoke("resume", 64) else {
        return;
    };
    let (ok, out, err) = trainer(&[cfg.to_str().unwrap()]);
    assert!(ok, "{out}\n{err}");
    let run = dir.join("runs/smoke");
    let before = policy::Checkpoint::load(&run.join("checkpoints/latest.safetensors")).unwrap();
    assert_eq!(before.samples, 64);
    // Raise the budget in the run's own config and continue.
    let c = run.join("config.toml");
    let text = std::fs::read_to_string(&c)
        .unwrap()
        .replace("max_samples = 64", "max_samples = 128");
    std::fs::write(&c, text).unwrap();
    let (ok, out, err) = trainer(&["--resume", run.to_str().unwrap()]);
    assert!(ok, "{out}\n{err}");
    assert!(
        out.contains("resuming") && out.contains("iteration 1, 64 samples"),
        "{out}"
    );
    let m = metrics(&run);
    let iters: Vec<u64> = m.iter().map(|l| l["iteration"].as_u64().unwrap()).collect();
    assert_eq!(iters, [1, 2, 3]);
    let after = policy::Checkpoint::load(&run.join("checkpoints/latest.safetensors")).unwrap();
    assert_eq!((after.iteration, after.samples), (3, 128));
    // The normaliser continued from its saved sums: its mean moved on, not restarted.
    assert_ne!(after.obs_mean, before.obs_mean);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A metrics row without the fields that measure time (wall-clock, rates, phase timings).
fn without_timing(row: &serde_json::Value) -> serde_json::Value {
    let mut row = row.clone();
    if let Some(map) = row.as_object_mut() {
        map.retain(|k, _| !(k.starts_with("secs_") || k == "wall_secs" || k == "samples_per_s"));
    }
    row
}

#[test]
fn same_seed_same_run_with_one_or_two_threads_and_another_seed_differs() {
    // The smoke run widened to the fast preset's networks ([256, 256]) and 16 envs, so that
    // libtorch's matrix products are big enough to split over threads: 2048 samples, 15
    // iterations with tests and checkpoints in between. Trained three times: seed 1 on 1
    // thread, seed 1 on 2 threads, seed 2 on 2 threads.
    let run = |name: &str, threads: usize, seed: u64| {
        let (dir, cfg) = smoke(name, 2048)?;
        let (ok, out, err) = trainer(&[
            cfg.to_str().unwrap(),
            "--set",
            &format!("train.threads={threads}"),
            "--set",
            &format!("train.seed={seed}"),
            "--set",
            "train.num_envs=16",
            "--set",
            "ppo.actor_hidden=[256, 256]",
            "--set",
            "ppo.critic_hidden=[256, 256]",
            "--set",
            "ppo.minibatch=256",
        ]);
        assert!(ok, "{out}\n{err}");
        let run = dir.join("runs/smoke");
        let rows: Vec<serde_json::Value> = metrics(&run).iter().map(without_timing).collect();
        let mut ck = policy::Checkpoint::load(&run.join("checkpoints/latest.safetensors")).unwrap();
        // The configuration hash covers `train.threads` and `train.seed` too.
        ck.config_hash.clear();
        std::fs::remove_dir_all(&dir).unwrap();
        Some((rows, ck))
    };
    let Some((rows_1, ck_1)) = run("repro-1t", 1, 1) else {
        return;
    };
    let (rows_2, ck_2) = run("repro-2t", 2, 1).unwrap();
    assert_eq!(rows_1, rows_2, "metrics differ between 1 and 2 threads");
    assert!(ck_1 == ck_2, "checkpoints differ between 1 and 2 threads");
    assert!(ck_1.actor.layers[0].weight.iter().all(|w| w.is_finite()));
    let (rows_3, ck_3) = run("repro-seed2", 2, 2).unwrap();
    assert_ne!(rows_1, rows_3, "another seed gave the same metrics");
    assert!(ck_1 != ck_3, "another seed gave the same checkpoint");
}

#[test]
fn unknown_keys_are_named() {
    let dir = std::env::temp_dir().join(format!("trainer-badkey-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let cfg = dir.join("bad.toml");
    std::fs::write(&cfg, "[train]\nnum_envz = 4\n").unwrap();
    let (ok, _, err) = trainer(&[cfg.to_str().unwrap()]);
    assert!(!ok);
    assert!(
        err.contains("bad.toml") && err.contains("num_envz"),
        "{err}"
    );
    std::fs::write(&cfg, "[ppo]\npreset = \"fast\"\nminibatch = 0\n").unwrap();
    let (ok, _, err) = trainer(&[cfg.to_str().unwrap()]);
    assert!(!ok && err.contains("ppo.minibatch"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn every_shipped_run_config_checks() {
    let walk = repo().join("data/motions/humanoid3d_walk.txt");
    if !walk.is_file() {
        println!(
            "SKIP every_shipped_run_config_checks: {} is absent (run scripts/setup-data.sh)",
            walk.display()
        );
        return;
    }
    let mut n = 0;
    for dir in ["data/runs", "data/runs/suite"] {
        for entry in std::fs::read_dir(repo().join(dir)).unwrap() {
            let path = entry.unwrap().path();
            if path.extension().is_some_and(|e| e == "toml") {
                let (ok, out, err) = trainer(&["--check", path.to_str().unwrap()]);
                assert!(ok && out.contains(": ok"), "{}: {out}{err}", path.display());
                // DeepMimic's state: 13 numbers per body (position, rotation, linear and
                // angular velocity) and 2 more; actions: 4 per spherical joint, 1 per hinge.
                // The humanoid: 15 bodies, 8 spherical joints and 4 hinges; the imported CMU
                // humanoid: 59 bodies and 56 hinges.
                let dims = if path.ends_with("humanoid_cmu_walk.toml") {
                    "769 obs, 56 actions"
                } else {
                    "197 obs, 36 actions"
                };
                assert!(out.contains(dims), "{out}");
                n += 1;
            }
        }
    }
    // walk, walk_paper, run, run_heavy_left_hip, jump_hop, jump_hop_repaired, run_paper,
    // smoke, humanoid_cmu_walk; the suite's backflip, crawl, jump, kick, punch, roll, spin,
    // dance_a.
    assert!(n >= 17, "only {n} run configs");
}

#[test]
fn config_hash_does_not_depend_on_how_the_path_is_spelt() {
    let Some((dir, cfg)) = smoke("hash_spelling", 64) else {
        return;
    };
    let run = dir.join("runs/smoke");
    let hash_of = |cwd: &Path, spelt: &str| {
        let _ = std::fs::remove_dir_all(&run);
        let (ok, out, err) = trainer_in(cwd, &[spelt]);
        assert!(ok, "{spelt}: {out}\n{err}");
        let ck = policy::Checkpoint::load(&run.join("checkpoints/latest.safetensors")).unwrap();
        ck.config_hash
    };
    let absolute = hash_of(&repo(), cfg.to_str().unwrap());
    // The same file from its own folder, and by a detour through a subfolder.
    std::fs::create_dir_all(dir.join("sub")).unwrap();
    assert_eq!(hash_of(&dir, "smoke.toml"), absolute);
    assert_eq!(hash_of(&dir, "./sub/../smoke.toml"), absolute);
}

#[test]
fn run_folder_stays_valid_when_moved_and_keeps_milestones() {
    let Some((dir, cfg)) = smoke("portable", 96) else {
        return;
    };
    // 32 samples seed the normaliser and each iteration adds 32: iteration 1 reaches 64
    // and iteration 2 reaches 96, so keep_at_samples = [50, 96] keeps iterations 1 and 2.
    let (ok, out, err) = trainer(&[
        cfg.to_str().unwrap(),
        "--set",
        "train.keep_at_samples=[50, 96]",
    ]);
    assert!(ok, "{out}\n{err}");
    let run = dir.join("runs/smoke");
    let ck = |name: &str| policy::Checkpoint::load(&run.join("checkpoints").join(name)).unwrap();
    assert_eq!(ck("samples_50.safetensors").samples, 64);
    assert_eq!(ck("samples_96.safetensors").samples, 96);
    // The clip was given as an absolute path inside the repository: config.toml stores it
    // relative to the repository root, not to the directory the training started from.
    let text = std::fs::read_to_string(run.join("config.toml")).unwrap();
    assert!(
        text.contains("file = \"data/motions/humanoid3d_walk.txt\"")
            && text.contains("file = \"data/characters/humanoid3d.toml\""),
        "{text}"
    );
    // Moved elsewhere and used from another directory, the folder still evaluates and resumes.
    let moved = dir.join("elsewhere/smoke_moved");
    std::fs::create_dir_all(moved.parent().unwrap()).unwrap();
    std::fs::rename(&run, &moved).unwrap();
    let (ok, out, err) = trainer_in(
        &dir,
        &["eval", "elsewhere/smoke_moved", "--episodes", "1", "--json"],
    );
    assert!(ok, "{out}\n{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    for key in [
        "airborne_secs_per_cycle",
        "clip_airborne_secs_per_cycle",
        "peak_root_height_m",
        "clip_peak_root_height_m",
        "com_lateral_offset_m",
        "com_lateral_rms_m",
    ] {
        assert!(v[key].is_number(), "{key} missing: {out}");
    }
    // The walk clip walks: at every 30 Hz sample some body is within 2 cm of the ground (its
    // lowest point peaks at 14 mm, by forward kinematics of the clip in Python).
    assert_eq!(v["clip_airborne_secs_per_cycle"], 0.0, "{out}");
    let (ok, out, err) = trainer_in(&dir, &["--resume", "elsewhere/smoke_moved"]);
    assert!(ok && out.contains("finished"), "{out}\n{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn set_overrides_a_key_and_names_bad_ones() {
    let Some((dir, cfg)) = smoke("set", 96) else {
        return;
    };
    let cfg = cfg.to_str().unwrap();
    let (ok, out, err) = trainer(&["--check", cfg, "--set", "train.num_envs=3"]);
    assert!(ok && out.contains(" 3 envs"), "{out}{err}");
    let (ok, out, err) = trainer(&["--check", cfg, "--set", "train.name=other"]);
    assert!(ok && out.contains("run other in"), "{out}{err}");
    let (ok, _, err) = trainer(&["--check", cfg, "--set", "train.num_envz=3"]);
    assert!(!ok && err.contains("num_envz"), "{err}");
    let (ok, _, err) = trainer(&["--check", cfg, "--set", "seed=3"]);
    assert!(!ok && err.contains("section.key"), "{err}");
    let (ok, _, err) = trainer(&["--check", cfg, "--set", "train.num_envs=-1"]);
    assert!(!ok && err.contains("num_envs"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_sample_budget_below_the_first_iteration_is_refused() {
    let Some((dir, cfg)) = smoke("small_budget", 96) else {
        return;
    };
    let cfg = cfg.to_str().unwrap();
    // data/runs/smoke.toml: 4 envs x 8 steps per env = 32 samples per rollout, and the
    // first iteration takes two rollouts (one seeds the normaliser): 64 samples at least.
    let (ok, _, err) = trainer(&["--check", cfg, "--set", "train.max_samples=63"]);
    assert!(
        !ok && err.contains("train.max_samples") && err.contains("at least 64"),
        "{err}"
    );
    let (ok, out, err) = trainer(&["--check", cfg, "--set", "train.max_samples=64"]);
    assert!(ok && out.contains(": ok"), "{out}{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_run_name_that_is_a_path_is_refused_and_nothing_is_written() {
    let Some((dir, cfg)) = smoke("run_name", 96) else {
        return;
    };
    let cfg = cfg.to_str().unwrap();
    // The run folder is <runs_dir>/<name>: a name with a path in it would write elsewhere.
    let outside = dir.join("x");
    for name in [
        "../x".to_string(),
        outside.display().to_string(),
        "a/b".into(),
        "..".into(),
        String::new(),
    ] {
        let set = format!("train.name={name:?}");
        let (ok, _, err) = trainer(&[cfg, "--set", &set]);
        assert!(
            !ok && err.contains("train.name") && err.contains("plain folder name"),
            "{name:?}: {err}"
        );
    }
    assert!(!outside.exists() && !dir.join("runs").exists());
    let (ok, out, err) = trainer(&["--check", cfg, "--set", "train.name=\"walk_s2.b\""]);
    assert!(ok && out.contains("run walk_s2.b in"), "{out}{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn eval_refuses_zero_episodes() {
    let walk = repo().join("data/study/walk");
    if !walk.join("config.toml").is_file() {
        println!("SKIP eval_refuses_zero_episodes: no data/study/walk");
        return;
    }
    let (ok, out, err) = trainer(&["eval", walk.to_str().unwrap(), "--episodes", "0"]);
    assert!(!ok && err.contains("--episodes 0"), "{out}{err}");
}

#[cfg(feature = "test-hooks")]
#[test]
fn a_nan_observation_stops_training_and_the_resume_goes_on_from_the_last_good_save() {
    let Some((dir, cfg)) = smoke("nan_obs", 32 * 31) else {
        return;
    };
    let run = dir.join("runs/smoke");
    // The learner is handed a NaN observation at iteration 15 (the test hook `nan_obs`):
    // an error naming it and the iteration, a non-zero exit, and nothing of it saved.
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_trainer"))
        .arg(&cfg)
        .env("DEEPMIMIC_TEST_FAULT", "nan_obs:0:15")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{err}");
    assert!(
        err.contains("the rollout of iteration 15")
            && err.contains("observation 0 of environment 0 (NaN) is not finite"),
        "{err}"
    );
    assert_eq!(
        metrics(&run).len(),
        14,
        "the metrics stop before iteration 15"
    );
    // The last checkpoint is the last good one: whole, finite, of iteration 14 or before.
    let ck = policy::Checkpoint::load(&run.join("checkpoints/latest.safetensors")).unwrap();
    assert!(ck.iteration <= 14, "{}", ck.iteration);
    let mut act = vec![0.0; ck.act_dim()];
    let mut p = policy::Policy::new(ck);
    p.act(&vec![0.0; p.obs_dim()], &mut act);
    assert!(act.iter().all(|a| a.is_finite()), "{act:?}");
    // Without the fault the resume finishes the run from the last state save (iteration 10).
    let (ok, out, err) = trainer(&["--resume", run.to_str().unwrap()]);
    assert!(ok, "{out}{err}");
    assert!(out.contains("at iteration 10"), "{out}");
    assert_eq!(metrics(&run).len(), 30);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_folder_with_progress_but_no_state_is_never_overwritten() {
    let Some((dir, _)) = smoke("no_state", 96) else {
        return;
    };
    // A shipped study row: config.toml, metrics.jsonl and checkpoints, no state/.
    let shipped = repo().join("data/study/walk");
    let run = dir.join("walk");
    std::fs::create_dir_all(run.join("checkpoints")).unwrap();
    for f in [
        "config.toml",
        "metrics.jsonl",
        "checkpoints/latest.safetensors",
    ] {
        std::fs::copy(shipped.join(f), run.join(f)).unwrap();
    }
    let before = std::fs::read(run.join("metrics.jsonl")).unwrap();
    let (ok, out, err) = trainer(&["--resume", run.to_str().unwrap()]);
    assert!(
        !ok && err.contains("no saved state to resume from") && err.contains("left as it is"),
        "{out}{err}"
    );
    assert_eq!(std::fs::read(run.join("metrics.jsonl")).unwrap(), before);
    assert!(run.join("checkpoints/latest.safetensors").is_file());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_start_that_failed_before_its_first_save_can_be_started_again() {
    let Some((dir, cfg)) = smoke("failed_start", 96) else {
        return;
    };
    let cfg = cfg.to_str().unwrap();
    let run = dir.join("runs/smoke");
    // Without a GPU, `ppo.device = "cuda"` fails once the folder and its config.toml are
    // written (the agent comes after them).
    if !tch::Cuda::is_available() {
        let (ok, _, err) = trainer(&[cfg, "--set", "ppo.device=\"cuda\""]);
        assert!(!ok, "{err}");
        assert!(run.join("config.toml").is_file(), "the folder comes first");
        // Fixed, the same run.toml starts afresh in that folder, saying so.
        let (ok, out, err) = trainer(&[cfg]);
        assert!(ok && out.contains("starting afresh"), "{out}{err}");
        assert_eq!(metrics(&run).len(), 2);
    } else {
        println!(
            "SKIP a_start_that_failed_before_its_first_save_can_be_started_again: a GPU is there"
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The study's rows as shipped under data/study (docs/STUDY.md).
const STUDY_ROWS: [&str; 6] = [
    "walk",
    "run",
    "run_heavy_left_hip",
    "jump_hop",
    "jump_hop_repaired",
    "run_paper",
];

#[test]
fn every_shipped_study_folder_evaluates() {
    // data/study is committed: every row of the study is there (docs/STUDY.md), and so is
    // each skill of the suite that has been shipped to data/suite.
    let mut rows = shipped_folders_evaluate("data/study", &STUDY_ROWS);
    rows.sort();
    let mut want = STUDY_ROWS.to_vec();
    want.sort();
    assert_eq!(rows, want, "data/study");
    let skills = shipped_folders_evaluate("data/suite", &SUITE_SKILLS);
    println!(
        "{} study folders and {} suite skills evaluated",
        rows.len(),
        skills.len()
    );
}

/// The suite's skills (docs/STUDY.md, "The suite"; data/runs/suite), and the CMU humanoid's
/// walk (docs/CHARACTERS.md).
const SUITE_SKILLS: [&str; 9] = [
    "backflip",
    "crawl",
    "jump",
    "kick",
    "punch",
    "roll",
    "spin",
    "dance_a",
    "humanoid_cmu_walk",
];

/// The clip of the row file that trains `row` (data/runs/ROW.toml, or data/runs/suite/ROW.toml
/// for a suite skill), resolved against the row file's folder as the trainer resolves it.
fn row_file_motion(row: &str) -> std::path::PathBuf {
    let file = [
        format!("data/runs/{row}.toml"),
        format!("data/runs/suite/{row}.toml"),
    ]
    .into_iter()
    .map(|f| repo().join(f))
    .find(|f| f.exists())
    .unwrap_or_else(|| panic!("no row file for {row} in data/runs or data/runs/suite"));
    let config: toml::Value = toml::from_str(&std::fs::read_to_string(&file).unwrap()).unwrap();
    let motion = config["motion"]["file"].as_str().unwrap();
    normalized(&file.parent().unwrap().join(motion))
}

/// `path` with its `.` and `..` components folded away (the files need not exist).
fn normalized(path: &std::path::Path) -> std::path::PathBuf {
    let mut out = std::path::PathBuf::new();
    for part in path.components() {
        match part {
            std::path::Component::ParentDir => {
                out.pop();
            }
            std::path::Component::CurDir => {}
            other => out.push(other),
        }
    }
    out
}

/// Evaluates every run folder under `dir` (2 episodes, from another directory as a user of
/// a fresh checkout would) and returns their names, each of which must be in `names`.
fn shipped_folders_evaluate(dir: &str, names: &[&str]) -> Vec<String> {
    let mut found = Vec::new();
    for entry in std::fs::read_dir(repo().join(dir)).unwrap() {
        let path = entry.unwrap().path();
        if !path.is_dir() {
            continue;
        }
        let row = path.file_name().unwrap().to_string_lossy().into_owned();
        assert!(
            names.contains(&row.as_str()),
            "{dir}/{row} is not one of {names:?}"
        );
        // Its clip must be there (the DeepMimic clips come from scripts/setup-data.sh).
        let text = std::fs::read_to_string(path.join("config.toml")).unwrap();
        // The run's name: the row's, a seed of it (`scripts/study.sh` trains ROW_sN; an arm
        // trained under --set train.name is ROW_TAG_sN) or the suite's skill (suite_SKILL).
        let config: toml::Value = toml::from_str(&text).unwrap();
        let name = config["train"]["name"].as_str().unwrap();
        assert!(
            name == row
                || name == format!("suite_{row}")
                || name
                    .strip_prefix(&format!("{row}_"))
                    .is_some_and(|rest| rest.starts_with('s') || rest.contains("_s")),
            "{dir}/{row}: run name {name:?}"
        );
        // ...and not a run of a longer row whose name starts with this one (run_heavy_left_hip
        // for run).
        for other in STUDY_ROWS.iter().chain(&SUITE_SKILLS) {
            assert!(
                other.len() <= row.len() || !name.starts_with(&format!("{other}_")),
                "{dir}/{row}: run name {name:?} is a run of {other}"
            );
        }
        // A name prefix alone cannot tell jump_hop from jump_hop_repaired: the folder's clip
        // must be its row file's.
        let shipped_motion = config["motion"]["file"].as_str().unwrap();
        assert_eq!(
            normalized(&repo().join(shipped_motion)),
            row_file_motion(&row),
            "{dir}/{row}: its clip is not data/runs' {row} row file's"
        );
        let (ok, out, err) = trainer_in(
            &std::env::temp_dir(),
            &["eval", path.to_str().unwrap(), "--episodes", "2", "--json"],
        );
        assert!(ok, "{dir}/{row}: {out}\n{err}");
        let v: serde_json::Value = serde_json::from_str(&out).unwrap();
        assert!(
            v["normalized_return"].as_f64().unwrap() > 0.0,
            "{row}: {out}"
        );
        // Invalid episodes are reported on their own, and counted among the falls.
        let invalid = v["invalid_episodes"].as_u64().unwrap();
        assert!(invalid <= v["falls"].as_u64().unwrap(), "{row}: {out}");
        let ck = policy::Checkpoint::load(&path.join("checkpoints/latest.safetensors")).unwrap();
        assert!(ck.samples > 0, "{row}");
        found.push(row);
    }
    found
}
