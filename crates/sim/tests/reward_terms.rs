//! The imitation reward term by term, against values worked out by hand from the formula in
//! docs/DEEPMIMIC.md §6 (the code's version, `scenes/SceneImitate.cpp`: weights 0.5/0.05/0.15/0.2/0.1,
//! scales 2/0.1/10/5/10, joint weights DiffWeight/4.8 — neck 0.3/4.8 = 0.0625).
//!
//! Each case changes one error source of a standing humanoid and checks that exactly that
//! term falls, to the hand-computed value, and the total with it.
#![allow(clippy::unwrap_used, reason = "test code")]

mod common;

use glam::{Quat, Vec3};
use motion::{JointCoord, JointRate, Kinematics, PoseVel};
use sim::{CharState, RewardConfig, RewardFormula, RewardModel, RewardTerms};

fn state_of(c: &motion::Character, pose: &motion::Pose, vel: &PoseVel) -> CharState {
    let mut kin = Kinematics::new(c);
    kin.compute_with_vel(c, pose, vel);
    let mut s = CharState::new(c);
    s.copy_from_kinematics(&kin);
    s
}

fn terms(t: &RewardTerms) -> [f32; 5] {
    [t.pose, t.vel, t.end_effector, t.root, t.com]
}

/// Asserts that the terms equal `expected` (1 where the case leaves a term alone).
fn check(case: &str, t: &RewardTerms, expected: [f32; 5]) {
    let w = [0.5, 0.05, 0.15, 0.2, 0.1];
    let total: f32 = w.iter().zip(expected).map(|(w, e)| w * e).sum();
    for (i, (got, want)) in terms(t).iter().zip(expected).enumerate() {
        assert!(
            (got - want).abs() < 2e-5,
            "{case}: term {i} is {got}, expected {want} ({t:?})"
        );
    }
    assert!(
        (t.total - total).abs() < 2e-5,
        "{case}: total {} expected {total}",
        t.total
    );
}

#[test]
fn each_term_falls_only_with_its_own_error() {
    let c = common::humanoid();
    let model = RewardModel::new(&c, &RewardConfig::default()).unwrap();
    let neck = c.joint_index("neck").unwrap();
    let wrist = c.joint_index("right_wrist").unwrap();
    let pose = common::standing_pose(&c, 0.0);
    let vel = PoseVel::zero(&c);
    let reference = state_of(&c, &pose, &vel);

    // Identical states: every term 1.
    let t = model.compute(&c, &reference, &reference, 0.0, 0.0);
    check("identical", &t, [1.0; 5]);

    // Pose: the neck turned 0.2 rad. err = 0.0625 · 0.2² = 0.0025; exp(−2 · 0.0025) = 0.995012.
    let mut p = pose.clone();
    p.joints[neck] = JointCoord::Rotation(Quat::from_rotation_y(0.2));
    let t = model.compute(&c, &state_of(&c, &p, &vel), &reference, 0.0, 0.0);
    check("pose", &t, [0.995012, 1.0, 1.0, 1.0, 1.0]);

    // Velocity: the neck spinning at 2 rad/s about its own y axis, which passes through the
    // head's centre (so no body moves and the COM velocity stays 0).
    // err = 0.0625 · 2² = 0.25; exp(−0.1 · 0.25) = 0.975310.
    let mut v = vel.clone();
    v.joints[neck] = JointRate::Angular(Vec3::new(0.0, 2.0, 0.0));
    let t = model.compute(&c, &state_of(&c, &pose, &v), &reference, 0.0, 0.0);
    check("vel", &t, [1.0, 0.975310, 1.0, 1.0, 1.0]);

    // End effector: the right wrist 0.1 m off. err = 0.01; exp(−10 · 0.01) = 0.904837.
    let mut s = reference.clone();
    s.joint_pos_m[wrist] += Vec3::new(0.1, 0.0, 0.0);
    let t = model.compute(&c, &s, &reference, 0.0, 0.0);
    check("end effector", &t, [1.0, 1.0, 0.904837, 1.0, 1.0]);

    // Root: the whole character 0.1 m to the side (drift). err = 0.01; exp(−5 · 0.01) = 0.951229.
    let mut p = pose.clone();
    p.root_pos_m += Vec3::new(0.0, 0.0, 0.1);
    let t = model.compute(&c, &state_of(&c, &p, &vel), &reference, 0.0, 0.0);
    check("root", &t, [1.0, 1.0, 1.0, 0.951229, 1.0]);

    // COM: every body 0.5 m/s faster (root joint velocity untouched).
    // err = 0.1 · 0.5² = 0.025; exp(−10 · 0.025) = 0.778801.
    let mut s = reference.clone();
    for v in &mut s.body_lin_vel_m_per_s {
        *v += Vec3::new(0.5, 0.0, 0.0);
    }
    let t = model.compute(&c, &s, &reference, 0.0, 0.0);
    check("com", &t, [1.0, 1.0, 1.0, 1.0, 0.778801]);

    // Heading: the whole character turned 0.1 rad about y. Pose sees the root rotation
    // (err = 0.01 / 4.8 → exp(−2 · 0.0020833) = 0.995842), root sees 0.1 · 0.1² = 0.001
    // (exp(−0.005) = 0.995012); end effectors are measured in each character's own heading
    // frame and do not change.
    let mut p = pose.clone();
    p.root_rot = Quat::from_rotation_y(0.1);
    let t = model.compute(&c, &state_of(&c, &p, &vel), &reference, 0.0, 0.0);
    check("heading", &t, [0.995842, 1.0, 1.0, 0.995012, 1.0]);
}

#[test]
fn paper_formula() {
    let c = common::humanoid();
    let cfg = RewardConfig {
        formula: RewardFormula::Paper,
        ..RewardConfig::default()
    };
    let model = RewardModel::new(&c, &cfg).unwrap();
    let w = model.weights();
    // Paper weights 0.65, 0.1, 0.15, 0.1 (no root term) already sum to 1.
    assert!((w.pose - 0.65).abs() < 1e-6 && w.root == 0.0 && (w.com - 0.1).abs() < 1e-6);
    let pose = common::standing_pose(&c, 0.0);
    let vel = PoseVel::zero(&c);
    let reference = state_of(&c, &pose, &vel);
    let t = model.compute(&c, &reference, &reference, 0.0, 0.0);
    assert!((t.total - 1.0).abs() < 1e-6);
    // Unweighted pose sum: the neck turned 0.2 rad gives err 0.04, exp(−0.08) = 0.923116;
    // the head moves, so the COM *position* term falls too: the head body (2 kg of 45) swings
    // 0.175 m about the neck by 0.2 rad, a COM shift of (2/45) · 0.175 · 2 sin(0.1) m.
    let neck = c.joint_index("neck").unwrap();
    let mut p = pose.clone();
    p.joints[neck] = JointCoord::Rotation(Quat::from_rotation_x(0.2));
    let t = model.compute(&c, &state_of(&c, &p, &vel), &reference, 0.0, 0.0);
    assert!((t.pose - 0.923116).abs() < 2e-5, "{t:?}");
    let shift = (2.0 / 45.0) * 0.175 * 2.0 * 0.1f32.sin();
    assert!(
        (t.com - (-10.0 * shift * shift).exp()).abs() < 2e-5,
        "{t:?}"
    );
}
