//! Test fixtures: a run folder that needs no training.
//!
//! The clip holds the humanoid standing still (its rest pose with the feet on the ground);
//! the policy's actor outputs zero, which in residual mode makes the PD targets the
//! reference pose itself. sim's tests/stand.rs shows the humanoid stands under exactly these
//! targets (8 mm of drift over seconds), so the character stands until something pushes it.
#![allow(dead_code, reason = "each test binary uses a part")]

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use motion::{Character, Kinematics, LoopMode, MotionClip, Pose};
use policy::{Checkpoint, Linear, Mlp};

/// The repository's humanoid.
pub fn character_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/characters/humanoid3d.toml")
}

/// A fresh temporary folder for `test`.
pub fn temp_dir(test: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("viewer-{test}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The repository's humanoid and its rest pose with the lowest point on the ground.
pub fn standing_pose() -> (Character, Pose) {
    let c = motion::character_toml::load(&character_path()).unwrap();
    let mut pose = Pose::rest(&c);
    let mut kin = Kinematics::new(&c);
    kin.compute(&c, &pose);
    pose.root_pos_m.y -= kin.lowest_y(&c, 0..c.num_joints());
    (c, pose)
}

/// Writes the standing run folder under a temporary folder and returns it.
pub fn standing_run(test: &str) -> PathBuf {
    let dir = temp_dir(test);
    let (_, pose) = standing_pose();
    let clip = MotionClip::new(
        "standing",
        LoopMode::Wrap,
        vec![pose.clone(), pose],
        vec![1.0, 1.0],
        6.0,
    )
    .unwrap();
    let clip_path = dir.join("stand.txt");
    motion::deepmimic::save_clip(&clip_path, &clip, motion::deepmimic::ClipFormat::Pretty).unwrap();
    let config = format!(
        "[character]\nfile = {:?}\n\n[motion]\nfile = {:?}\n\n[sim]\nsim_hz = 120\naction_mode = \"residual\"\n",
        character_path().display().to_string(),
        clip_path.display().to_string()
    );
    std::fs::write(dir.join("config.toml"), config).unwrap();
    let model = runspec::EnvSpec::load_run_file(&dir.join("config.toml"))
        .unwrap()
        .build_model()
        .unwrap();
    let (obs, act) = (model.obs_dim(), model.act_dim());
    let zeros = |inputs: usize, outputs: usize| Linear {
        inputs,
        outputs,
        weight: vec![0.0; inputs * outputs],
        bias: vec![0.0; outputs],
    };
    let checkpoint = Checkpoint {
        actor: Mlp {
            layers: vec![zeros(obs, act)],
        },
        critic: Mlp {
            layers: vec![zeros(obs, 1)],
        },
        obs_mean: vec![0.0; obs],
        obs_std: vec![1.0; obs],
        action_offset: vec![0.0; act],
        action_scale: vec![1.0; act],
        log_std: vec![-3.0; act],
        value_offset: 0.0,
        value_scale: 1.0,
        iteration: 0,
        samples: 0,
        config_hash: "standing-fixture".into(),
        meta: BTreeMap::new(),
    };
    std::fs::create_dir_all(dir.join("checkpoints")).unwrap();
    checkpoint
        .save(&dir.join("checkpoints/latest.safetensors"))
        .unwrap();
    dir
}
