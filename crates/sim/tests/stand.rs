//! The free-rooted humanoid holds its neutral standing pose under PD for 2 s.
//!
//! Expected behaviour (docs/PEERS.md §1, "Standing"): with multibody springs the prototype stood at 240, 600 and 1200 Hz with 8 mm root drift and
//! 0.0076 rad joint error (MuJoCo: stands, 0.012 rad). Bounds here: root height within 3 cm
//! of its start, drift under 3 cm, every joint within 0.05 rad of its target.
#![allow(clippy::unwrap_used, reason = "test code")]

mod common;

use motion::{Kinematics, PoseVel};
use sim::{CharState, JointTarget, PdMethod, RootMode, SimConfig, SimWorld};

#[test]
fn free_root_stands_for_two_seconds() {
    let c = common::humanoid();
    for (hz, method) in [
        (120.0, PdMethod::SpringLimited),
        (240.0, PdMethod::SpringLimited),
        (600.0, PdMethod::SpringLimited),
        (1200.0, PdMethod::Spring),
        (600.0, PdMethod::ExplicitPImplicitD),
    ] {
        let cfg = SimConfig {
            sim_hz: hz,
            pd_method: method,
            ..SimConfig::default()
        };
        let pose = common::standing_pose(&c, 0.001);
        let vel = PoseVel::zero(&c);
        let mut kin = Kinematics::new(&c);
        kin.compute_with_vel(&c, &pose, &vel);
        let mut world = SimWorld::new(&c, &cfg, RootMode::Free).unwrap();
        world.set_state(&pose, &vel, &kin);
        let targets: Vec<JointTarget> = pose
            .joints
            .iter()
            .map(|j| match *j {
                motion::JointCoord::Rotation(q) => JointTarget::Rotation(q),
                motion::JointCoord::Angle(a) => JointTarget::Angle(a),
                motion::JointCoord::None => JointTarget::None,
            })
            .collect();
        for _ in 0..(2.0 * hz) as usize {
            world.apply_pd(&targets);
            world.step();
        }
        let mut s = CharState::new(&c);
        world.read_state(&mut s);
        let root = s.root_pos_m();
        let drift = (root - pose.root_pos_m).length();
        let mut err = 0.0f32;
        for j in 1..c.num_joints() {
            err = err.max(motion::math::quat_angle(s.local_rot(&c, j)));
        }
        println!(
            "{hz} Hz {method:?}: root {root}, drift {drift:.4} m, max joint error {err:.4} rad"
        );
        assert!(drift < 0.03, "{hz} Hz {method:?}: root drifted {drift} m");
        assert!(err < 0.05, "{hz} Hz {method:?}: joint error {err} rad");
    }
}
