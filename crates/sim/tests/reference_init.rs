//! Setting the simulation to a clip pose reproduces the motion crate's forward kinematics.
//!
//! Expected numbers: `motion::Kinematics` of the same pose, which matches PyBullet 3.2.7's
//! `getLinkState` on humanoid.urdf to 1e-4 m (crates/motion/tests/fk_pybullet.rs). Tolerance
//! 1e-5 m (issue 3); the rapier prototype measured 2e-7 m for its reset path
//! (docs/PEERS.md §1).
#![allow(clippy::unwrap_used, reason = "test code")]

mod common;

use motion::Kinematics;
use sim::{CharState, RootMode, SimConfig, SimWorld};

#[test]
fn set_state_reproduces_motion_fk() {
    let Some(clip) = common::clip("set_state_reproduces_motion_fk", "walk") else {
        return;
    };
    let c = common::humanoid();
    let cfg = SimConfig::default();
    let mut world = SimWorld::new(&c, &cfg, RootMode::Free).unwrap();
    assert_eq!(world.dof(), 34, "humanoid3d has 34 DoF with a free root");
    let mut kin = Kinematics::new(&c);
    let mut state = CharState::new(&c);
    let mut expected = CharState::new(&c);
    let mut worst = (0.0f32, 0.0f32, 0.0f32, 0.0f32);
    for &t in &[0.0, 0.1, 0.37, 0.8, 1.2, 2.9] {
        let pose = clip.sample_pose(t);
        let vel = clip.sample_vel(t);
        kin.compute_with_vel(&c, &pose, &vel);
        world.set_state(&pose, &vel, &kin);
        world.read_state(&mut state);
        expected.copy_from_kinematics(&kin);
        for j in 0..c.num_joints() {
            worst.0 = worst
                .0
                .max((state.body_pos_m[j] - expected.body_pos_m[j]).length());
            worst.0 = worst
                .0
                .max((state.joint_pos_m[j] - expected.joint_pos_m[j]).length());
            worst.1 = worst.1.max(motion::math::quat_angle(
                state.body_rot[j] * expected.body_rot[j].conjugate(),
            ));
            worst.2 = worst
                .2
                .max((state.body_lin_vel_m_per_s[j] - expected.body_lin_vel_m_per_s[j]).length());
            worst.3 = worst.3.max(
                (state.body_ang_vel_rad_per_s[j] - expected.body_ang_vel_rad_per_s[j]).length(),
            );
        }
    }
    println!(
        "worst: position {:.2e} m, rotation {:.2e} rad, lin vel {:.2e} m/s, ang vel {:.2e} rad/s",
        worst.0, worst.1, worst.2, worst.3
    );
    assert!(worst.0 < 1e-5, "body position differs by {} m", worst.0);
    assert!(worst.1 < 1e-5, "body rotation differs by {} rad", worst.1);
    assert!(worst.2 < 1e-4, "body velocity differs by {} m/s", worst.2);
    assert!(
        worst.3 < 1e-4,
        "body angular velocity differs by {} rad/s",
        worst.3
    );
}

#[test]
fn reset_copies_the_reference_and_lifts_out_of_the_ground() {
    let Some(model) = common::walk_model(
        "reset_copies_the_reference_and_lifts_out_of_the_ground",
        SimConfig::default(),
        sim::EpisodeConfig::default(),
    ) else {
        return;
    };
    let c = &model.character;
    let mut env = sim::ImitationEnv::new(model.clone(), 7).unwrap();
    let mut obs = vec![0.0; model.obs_dim()];
    assert_eq!(obs.len(), 197);
    for &t in &[0.0, 0.5, 1.0] {
        env.reset_at(t, &mut obs);
        let s = env.state();
        let r = env.reference().state();
        // RSI: root x, z at the origin, the reference moved onto the character.
        assert!(s.root_pos_m().x.abs() < 1e-6 && s.root_pos_m().z.abs() < 1e-6);
        for j in 0..c.num_joints() {
            assert!((s.body_pos_m[j] - r.body_pos_m[j]).length() < 1e-5);
        }
        // Every body clears the ground by at least 1 mm (less a float ulp).
        let mut lowest = f32::INFINITY;
        for j in 0..c.num_joints() {
            let t = motion::Transform::new(s.body_pos_m[j], s.body_rot[j]);
            lowest = lowest.min(c.bodies[j].lowest_y(&t));
        }
        assert!(lowest >= 0.001 - 1e-5, "lowest point {lowest} m");
        // Phase = t / 1.2666 s (walk duration, docs/DEEPMIMIC.md §3).
        assert!(
            (obs[0] - (t / 1.26660) as f32).abs() < 1e-3,
            "phase {}",
            obs[0]
        );
        // The imitation reward of the initial state: pose, velocity and COM terms are
        // exactly 1 (the same state); the root and end-effector heights are measured above
        // each character's ground (the reference's is the start lift), so they differ by the
        // lift, at most a few mm for walk: err ≤ (1 + 4) · lift², total above 0.999.
        let lift = env.reference().offset_m().y;
        assert!((0.0..0.01).contains(&lift), "lift {lift} m");
        let terms = model.reward.compute(c, s, r, 0.0, lift);
        assert!(
            terms.pose > 0.99999 && terms.vel > 0.99999 && terms.com > 0.99999,
            "{terms:?}"
        );
        assert!(terms.total > 0.999, "{terms:?}");
        let same_ground = model.reward.compute(c, s, r, 0.0, 0.0);
        assert!((same_ground.total - 1.0).abs() < 1e-5, "{same_ground:?}");
    }
}

#[test]
fn reference_resyncs_to_the_character_at_each_new_cycle() {
    let episode = sim::EpisodeConfig {
        random_start: false,
        start_time_secs: 1.2,
        ..sim::EpisodeConfig::default()
    };
    let Some(model) = common::walk_model(
        "reference_resyncs_to_the_character_at_each_new_cycle",
        SimConfig::default(),
        episode,
    ) else {
        return;
    };
    let mut env = sim::ImitationEnv::new(model.clone(), 3).unwrap();
    let mut obs = vec![0.0; model.obs_dim()];
    env.reset(&mut obs);
    // Zero normalised actions (knees at −1.57): the character drifts from the reference.
    let mut action = vec![0.0; model.act_dim()];
    model
        .action_space
        .denormalize(&vec![0.0; model.act_dim()], &mut action);
    // Walk lasts 1.2666 s (docs/DEEPMIMIC.md §3): from 1.2 s the second step (t = 1.2667 s)
    // starts a new cycle.
    let info = env.step(&action, &mut obs);
    let before = (
        env.state().root_pos_m(),
        env.reference().state().root_pos_m(),
    );
    assert!(info.done == sim::Done::Running);
    let d = before.0 - before.1;
    assert!(d.x.abs() + d.z.abs() > 1e-4, "no drift to re-sync: {d}");
    env.step(&action, &mut obs);
    let (s, r) = (
        env.state().root_pos_m(),
        env.reference().state().root_pos_m(),
    );
    assert!(
        (s.x - r.x).abs() < 1e-5 && (s.z - r.z).abs() < 1e-5,
        "sim {s} ref {r}"
    );
    // The height is the clip's own (not synced).
    assert!((s.y - r.y).abs() > 1e-6);
}

#[test]
fn body_overrides_reach_the_physics() {
    let c = common::humanoid();
    let cfg = SimConfig {
        body_overrides: vec![sim::BodyOverride {
            body: "left_hip".into(),
            mass_scale: 10.0,
            gain_scale: 1.0,
        }],
        ..SimConfig::default()
    };
    // 45 kg (docs/DEEPMIMIC.md §2); the left thigh (4.5 kg) ten times heavier adds 40.5 kg.
    let plain = SimWorld::new(&c, &SimConfig::default(), RootMode::Free).unwrap();
    assert!(
        (plain.total_mass_kg() - 45.0).abs() < 1e-3,
        "{}",
        plain.total_mass_kg()
    );
    let heavy_char = sim::prepare_character(&c, &cfg).unwrap();
    let heavy = SimWorld::new(&heavy_char, &cfg, RootMode::Free).unwrap();
    assert!(
        (heavy.total_mass_kg() - 85.5).abs() < 1e-3,
        "{}",
        heavy.total_mass_kg()
    );
}
