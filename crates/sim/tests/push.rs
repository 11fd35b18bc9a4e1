//! Pushes: a constant force F on a body for T seconds changes the character's linear
//! momentum by F·T (Newton's second law; internal PD forces cancel), so in the air, where
//! only gravity (along −y) acts besides the push, the centre-of-mass velocity along the push
//! grows by F·T / M.
//! (That the reported velocities belong to the positions' instant: tests/state_velocity.rs.)
#![allow(clippy::unwrap_used, reason = "test code")]

mod common;

use std::sync::Arc;

use glam::Vec3;
use motion::LoopMode;
use sim::{EnvModel, EpisodeConfig, ImitationEnv, RewardConfig, SimConfig};

fn airborne_env() -> (ImitationEnv, Vec<f32>, Vec<f32>) {
    let c = common::humanoid();
    let mut pose = common::standing_pose(&c, 0.0);
    pose.root_pos_m.y += 2.0;
    let clip = common::still_clip(pose.clone(), LoopMode::Wrap);
    let episode = EpisodeConfig {
        random_start: false,
        ..EpisodeConfig::default()
    };
    let model = Arc::new(
        EnvModel::new(
            &c,
            clip,
            SimConfig::default(),
            episode,
            &RewardConfig::default(),
        )
        .unwrap(),
    );
    let mut action = vec![0.0; model.act_dim()];
    model.action_space.encode_pose(&pose, &mut action);
    let mut obs = vec![0.0; model.obs_dim()];
    let mut env = ImitationEnv::new(model, 1).unwrap();
    env.reset(&mut obs);
    (env, obs, action)
}

#[test]
fn push_changes_momentum_by_force_times_duration() {
    let (mut env, mut obs, action) = airborne_env();
    let c = env.model().character.clone();
    let mass_kg = env.world().total_mass_kg();
    let root = 0;
    // 450 N along +z for 0.1 s = 45 N·s: 3 control steps of 8 physics steps at 240 Hz.
    env.push(root, Vec3::new(0.0, 0.0, 450.0), 0.1);
    assert!(env.active_push().is_some());
    for _ in 0..3 {
        env.step(&action, &mut obs);
    }
    assert!(env.active_push().is_none(), "the push lasts 0.1 s");
    let expected = 45.0 / mass_kg;
    let vz = env.state().com_vel_m_per_s(&c).z;
    assert!(
        (vz - expected).abs() < 0.005 * expected,
        "COM velocity {vz} m/s right after the push, expected {expected} m/s \
         (45 N·s over {mass_kg} kg)"
    );
    // After the push nothing else acts along z.
    env.step(&action, &mut obs);
    let vz2 = env.state().com_vel_m_per_s(&c).z;
    assert!((vz2 - vz).abs() < 0.005 * expected, "{vz2} vs {vz}");
}

#[test]
fn no_push_no_sideways_motion_and_reset_cancels() {
    let (mut env, mut obs, action) = airborne_env();
    let c = env.model().character.clone();
    env.push(0, Vec3::new(0.0, 0.0, 450.0), 1.0);
    env.reset(&mut obs);
    assert!(env.active_push().is_none());
    for _ in 0..3 {
        env.step(&action, &mut obs);
    }
    assert!(env.state().com_vel_m_per_s(&c).z.abs() < 1e-3);
}
