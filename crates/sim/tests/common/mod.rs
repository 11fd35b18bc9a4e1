//! Shared helpers of the sim crate's integration tests.
#![allow(dead_code, reason = "each test file uses a different subset")]
#![allow(
    clippy::unwrap_used,
    reason = "test code: a failed unwrap is a failed test"
)]

use std::sync::Arc;

use motion::{Character, MotionClip};
use sim::{EnvModel, EpisodeConfig, RewardConfig, SimConfig};

#[allow(unused_imports, reason = "each test file uses a different subset")]
pub use test_data::repo_root;

/// Our humanoid definition (in git).
pub fn humanoid() -> Character {
    motion::character_toml::load(&repo_root().join("data/characters/humanoid3d.toml")).unwrap()
}

/// dm_control's CMU humanoid imported from the file the set-up fetches; `None` after printing
/// why the test is skipped when it is absent.
pub fn cmu_humanoid(test: &str) -> Option<Character> {
    let xml = test_data::imported_character(test, "dm_control/suite/humanoid_CMU.xml")?;
    let options = motion::import::ImportOptions::default();
    Some(
        motion::import::import_file(&xml, &options)
            .unwrap()
            .character,
    )
}

/// A DeepMimic humanoid clip by short name (`walk`, `run`, …): the copy `scripts/setup-data.sh`
/// extracts into data/motions, else the shared data set's; `None` after printing why the
/// test is skipped when neither exists.
pub fn clip(test: &str, name: &str) -> Option<MotionClip> {
    let file = format!("humanoid3d_{name}.txt");
    test_data::deepmimic_clip(test, &file)
        .map(|p| motion::deepmimic::load_clip(&p, &humanoid()).unwrap())
}

/// The walk environment model with `sim` settings and default episode and reward.
pub fn walk_model(test: &str, sim: SimConfig, episode: EpisodeConfig) -> Option<Arc<EnvModel>> {
    let clip = clip(test, "walk")?;
    Some(Arc::new(
        EnvModel::new(&humanoid(), clip, sim, episode, &RewardConfig::default()).unwrap(),
    ))
}

/// A two-frame clip holding `pose` still for 1 s (for tests of standing and falling).
pub fn still_clip(pose: motion::Pose, loop_mode: motion::LoopMode) -> MotionClip {
    MotionClip::new(
        "still pose",
        loop_mode,
        vec![pose.clone(), pose],
        vec![1.0, 1.0],
        6.0,
    )
    .unwrap()
}

/// The rest pose with feet flat on the ground (lowest point `clearance_m` above it).
pub fn standing_pose(c: &Character, clearance_m: f32) -> motion::Pose {
    let mut pose = motion::Pose::rest(c);
    let mut kin = motion::Kinematics::new(c);
    kin.compute(c, &pose);
    pose.root_pos_m.y = clearance_m - kin.lowest_y(c, 0..c.num_joints());
    pose
}

/// Face down with the head lowest: the rest pose turned −90° about z (head towards +x, front
/// towards −y), the neck bent 0.6 rad forward (about −z); and physics where only the head
/// (neck body) counts as a fall. Started from 1 mm, it falls at once.
pub fn head_down(c: &Character) -> (motion::Pose, SimConfig) {
    let mut pose = motion::Pose::rest(c);
    pose.root_rot = glam::Quat::from_rotation_z(-std::f32::consts::FRAC_PI_2);
    let neck = c.joint_index("neck").unwrap();
    pose.joints[neck] = motion::JointCoord::Rotation(glam::Quat::from_rotation_z(-0.6));
    let sim = SimConfig {
        fall_contact_bodies: vec!["neck".into()],
        ..SimConfig::default()
    };
    (pose, sim)
}
