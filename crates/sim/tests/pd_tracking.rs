//! PD tracking with the root pinned, against MuJoCo's figure for the same humanoid and gains.
//!
//! Expected number (docs/PEERS.md §1, "Tracking the walk clip"): MuJoCo 4.0.1
//! with joint springs (stiffness kp, damping kd) at 1200 Hz tracks the walk clip with a mean
//! joint error of 0.1039 rad, and a rapier prototype with implicit springs 0.1042 rad; the
//! issue asks for 0.104 rad ± 10%. The protocol is the MuJoCo measurement's (see
//! `sim::tracking`). MuJoCo's springs have no torque limit, so the method compared is
//! `PdMethod::Spring`.
#![allow(clippy::unwrap_used, reason = "test code")]

mod common;

use sim::{PdMethod, SimConfig};

/// How far over its limit a torque-limited method may end a step: the ratio of the
/// end-of-step PD torque to the limit. The limit is applied to the torque of the pre-step
/// error, so the end-of-step torque can be a little over it (measured 1.022 for
/// `SpringLimited` in torque_limited_methods_stay_near_their_limits).
const LIMIT_SLACK: f32 = 1.05;

#[test]
fn walk_tracking_error_matches_mujoco_at_1200_hz() {
    let Some(clip) = common::clip("walk_tracking_error_matches_mujoco_at_1200_hz", "walk") else {
        return;
    };
    let c = common::humanoid();
    let cfg = SimConfig {
        sim_hz: 1200.0,
        pd_method: PdMethod::Spring,
        ..SimConfig::default()
    };
    let r = sim::tracking::track_pinned(&c, &clip, &cfg, 2.0).unwrap();
    println!("{r:?}");
    assert!(
        (r.mean_err_rad - 0.104).abs() <= 0.0104,
        "mean tracking error {:.4} rad, expected 0.104 ± 10%",
        r.mean_err_rad
    );
    assert_eq!(r.physics_steps, 2400);
}

#[test]
fn torque_limited_methods_stay_near_their_limits() {
    // The walk at full limits never asks for more than 0.38 of a joint's torque limit
    // (measured), so the limits are cut to a tenth here: then the unlimited spring must exceed
    // them (by construction: 0.38 of the limit becomes 3.8; 1.2% of its joint-steps are over)
    // and the limited methods must not (measured: SpringLimited 1.022 at most, over on
    // 0.008% of joint-steps; ExplicitPImplicitD 0.64).
    let Some(clip) = common::clip("torque_limited_methods_stay_near_their_limits", "walk") else {
        return;
    };
    let mut c = common::humanoid();
    for j in &mut c.joints {
        if let Some(limit) = j.torque_limit_nm.as_mut() {
            *limit *= 0.1;
        }
    }
    let report = |method| {
        let cfg = SimConfig {
            sim_hz: 600.0,
            pd_method: method,
            ..SimConfig::default()
        };
        let r = sim::tracking::track_pinned(&c, &clip, &cfg, 2.0).unwrap();
        println!("{method:?}: {r:?}");
        r
    };
    let unlimited = report(PdMethod::Spring);
    assert!(
        unlimited.max_torque_ratio > 2.0 && unlimited.over_limit_fraction > 0.005,
        "the cut limits do not bind: {unlimited:?}"
    );
    for method in [PdMethod::SpringLimited, PdMethod::ExplicitPImplicitD] {
        let r = report(method);
        assert!(
            r.max_torque_ratio <= LIMIT_SLACK && r.over_limit_fraction <= 0.001,
            "{method:?} exceeds its torque limits: {r:?}"
        );
        // Weaker joints track worse than the unlimited spring.
        assert!(r.mean_err_rad > unlimited.mean_err_rad, "{method:?}: {r:?}");
    }
}

#[test]
fn knee_and_elbow_limits_are_hard() {
    // Targets 1.5 rad beyond the limits (knee [−3.14, 0], elbow [0, 3.14], humanoid3d.toml
    // from docs/DEEPMIMIC.md §2), pressed with the full torque limit (150 and 60 N·m):
    // the joints stop at the limit, within the slack of rapier's one-iteration solver
    // (measured 0.019 rad at the knees, up to 0.026 rad at an elbow; bound 2°).
    use motion::{Kinematics, PoseVel};
    use sim::{CharState, JointTarget, RootMode, SimWorld};
    let c = common::humanoid();
    let cfg = SimConfig::default();
    let mut world = SimWorld::new(&c, &cfg, RootMode::Pinned).unwrap();
    let mut pose = motion::Pose::rest(&c);
    pose.root_pos_m.y = 2.0;
    let vel = PoseVel::zero(&c);
    let mut kin = Kinematics::new(&c);
    kin.compute_with_vel(&c, &pose, &vel);
    world.set_state(&pose, &vel, &kin);
    let mut targets = vec![JointTarget::None; c.num_joints()];
    for (j, joint) in c.joints.iter().enumerate() {
        targets[j] = match (joint.kind, joint.name.contains("knee")) {
            (motion::JointKind::Revolute, true) => JointTarget::Angle(1.5),
            (motion::JointKind::Revolute, false) => JointTarget::Angle(-1.5),
            (motion::JointKind::Spherical, _) => JointTarget::Rotation(glam::Quat::IDENTITY),
            _ => JointTarget::None,
        };
    }
    for _ in 0..240 {
        world.apply_pd(&targets);
        world.step();
    }
    let mut s = CharState::new(&c);
    world.read_state(&mut s);
    for (j, joint) in c.joints.iter().enumerate() {
        if joint.kind == motion::JointKind::Revolute {
            let a = s.revolute_angle(&c, j);
            let past = if joint.name.contains("knee") { a } else { -a };
            println!("{}: {a:.4} rad", joint.name);
            assert!(
                past < 0.035,
                "{} went {past} rad past its limit",
                joint.name
            );
        }
    }
}
