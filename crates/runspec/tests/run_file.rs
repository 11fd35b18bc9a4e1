//! Reading run files without the trainer: the shipped walk.toml builds the 197/36 humanoid
//! environment (spec §5 and §4.3 sizes), and bad files are errors naming the file and key.
#![allow(
    clippy::unwrap_used,
    reason = "test code: a failed unwrap is a failed test"
)]

use std::path::PathBuf;

use runspec::{EnvSpec, Error};

use test_data::repo_root as repo;

#[test]
fn shipped_walk_toml_builds_the_humanoid_environment() {
    let run = repo().join("data/runs/walk.toml");
    let spec = EnvSpec::load_run_file(&run).unwrap();
    assert!(spec.motion.file.is_absolute() || spec.motion.file.starts_with(repo()));
    if !spec.motion.file.is_file() {
        println!(
            "SKIP shipped_walk_toml_builds_the_humanoid_environment: {} is missing (run scripts/setup-data.sh)",
            spec.motion.file.display()
        );
        return;
    }
    let model = spec.build_model().unwrap();
    assert_eq!((model.obs_dim(), model.act_dim()), (197, 36));
    // walk.toml's own [sim] and [episode] values came through.
    assert_eq!(model.sim.sim_hz, 120.0);
    assert_eq!(model.sim.action_mode, sim::ActionMode::Residual);
    assert_eq!(model.episode.pose_termination_m, 1.0);
}

fn write(name: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("runspec-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn unknown_key_names_the_key_and_the_file() {
    let p = write(
        "bad_key.toml",
        "[train]\nnum_envs = 4\n\n[sim]\nsim_herz = 240\n",
    );
    let err = EnvSpec::load_run_file(&p).unwrap_err();
    let msg = err.to_string();
    assert!(matches!(err, Error::Parse { .. }), "{msg}");
    assert!(
        msg.contains("sim_herz") && msg.contains("bad_key.toml"),
        "{msg}"
    );
}

#[test]
fn missing_files_are_named() {
    let p = repo().join("data/runs/no_such_run.toml");
    let msg = EnvSpec::load_run_file(&p).unwrap_err().to_string();
    assert!(msg.contains("no_such_run.toml"), "{msg}");

    let p = write(
        "missing_clip.toml",
        "[motion]\nfile = \"/nonexistent/clip.txt\"\n",
    );
    let err = EnvSpec::load_run_file(&p)
        .unwrap()
        .build_model()
        .unwrap_err();
    let msg = err.to_string();
    assert!(matches!(err, Error::Motion { .. }), "{msg}");
    assert!(
        msg.contains("motion clip") && msg.contains("/nonexistent/clip.txt"),
        "{msg}"
    );
}

#[test]
fn motion_loop_overrides_the_clip_files_loop() {
    // The shipped jump-hop clip says "wrap" (data/motions/README.md); `[motion] loop = "none"`
    // makes it acyclic: past its end the reference holds the last frame, so the root no
    // longer advances by the cycle's +1.894 m.
    let clip = repo().join("data/motions/jump_hop.txt");
    let text = format!(
        "[motion]\nfile = {:?}\nloop = \"none\"\n",
        clip.display().to_string()
    );
    let spec = EnvSpec::load_run_file(&write("loop_none.toml", &text)).unwrap();
    let model = spec.build_model().unwrap();
    let c = &model.clip;
    assert_eq!(c.loop_mode(), motion::LoopMode::Clamp);
    let end = c.sample_pose(c.duration_secs()).root_pos_m;
    let later = c.sample_pose(c.duration_secs() + 1.0).root_pos_m;
    assert_eq!(end, later);
    // Without the key the file's own "wrap" holds: one cycle later the root is 1.894 m on.
    let text = format!("[motion]\nfile = {:?}\n", clip.display().to_string());
    let spec = EnvSpec::load_run_file(&write("loop_file.toml", &text)).unwrap();
    let c = spec.build_model().unwrap().clip;
    assert_eq!(c.loop_mode(), motion::LoopMode::Wrap);
    let dx = c.sample_pose(c.duration_secs() + 0.5).root_pos_m.x - c.sample_pose(0.5).root_pos_m.x;
    assert!((dx - 1.894).abs() < 1e-3, "{dx}");
    // A bad value names the key.
    let text = format!(
        "[motion]\nfile = {:?}\nloop = \"mirror\"\n",
        clip.display().to_string()
    );
    let err = EnvSpec::load_run_file(&write("loop_bad.toml", &text))
        .unwrap_err()
        .to_string();
    assert!(err.contains("loop") && err.contains("mirror"), "{err}");
}
