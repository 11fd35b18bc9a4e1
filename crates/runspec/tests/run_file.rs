//! Reading run files without the trainer: the shipped walk.toml builds the 197/36 humanoid
//! environment (spec §5 and §4.3 sizes), and bad files are errors naming the file and key.
#![allow(
    clippy::unwrap_used,
    reason = "test code: a failed unwrap is a failed test"
)]

use std::path::{Path, PathBuf};

use runspec::{EnvSpec, Error};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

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
