//! The state's velocities belong to the same instant as its positions.
//!
//! - Free fall from rest: after n physics steps of semi-implicit Euler, the centre of mass
//!   moves at v = −g·n·dt exactly (internal joint forces cancel in the sum). A state read from
//!   the rigid bodies' own velocities would report −g·(n − 1)·dt: rapier copies a multibody link's velocity
//!   into its rigid body only at the start of the next step.
//! - Tumbling in the air: every body's position, differenced over one physics step, moves at
//!   the velocity the state reports (semi-implicit Euler: `x_n − x_{n−1} = dt·v_n`, exact for
//!   translation; the remaining error is the rotation's chord against its tangent, about
//!   `ω²·r·dt/2` < 0.02 m/s here). With the root body's frame at the root
//!   joint instead, 0.07 m below the pelvis's centre of mass, and rapier's free root moved that origin
//!   with the velocity its mass matrix treats as the centre of mass's: while the root turns,
//!   every body drifts from its reported velocity by `ω × 0.07 m` (0.32 m/s here, at 5 rad/s).
#![allow(clippy::unwrap_used, reason = "test code")]

mod common;

use glam::Vec3;
use motion::{Kinematics, PoseVel};
use sim::{CharState, RootMode, SimConfig, SimWorld};

#[test]
fn free_fall_velocity_is_current() {
    let c = common::humanoid();
    let sim = SimConfig::default();
    let mut world = SimWorld::new(&c, &sim, RootMode::Free).unwrap();
    let mut pose = common::standing_pose(&c, 0.0);
    pose.root_pos_m.y += 2.0;
    let vel = PoseVel::zero(&c);
    let mut kin = Kinematics::new(&c);
    kin.compute_with_vel(&c, &pose, &vel);
    world.set_state(&pose, &vel, &kin);
    let mut state = CharState::new(&c);
    let dt_secs = world.dt_secs();
    for n in 1..=24_u32 {
        world.step();
        world.read_state(&mut state);
        let expected = -sim::GRAVITY_M_PER_S2 * n as f32 * dt_secs;
        let vy = state.com_vel_m_per_s(&c).y;
        assert!(
            (vy - expected).abs() < 1e-3,
            "after {n} physics steps: COM vy {vy} m/s, expected {expected} m/s"
        );
    }
}

#[test]
fn tumbling_positions_follow_velocities() {
    let c = common::humanoid();
    // A fine step keeps the chord error (ω²·r·dt/2) far below the 0.32 m/s drift of the bug.
    let sim = SimConfig {
        sim_hz: 1200.0,
        ..SimConfig::default()
    };
    let mut world = SimWorld::new(&c, &sim, RootMode::Free).unwrap();
    let mut pose = common::standing_pose(&c, 0.0);
    pose.root_pos_m.y += 3.0;
    let mut vel = PoseVel::zero(&c);
    vel.root_ang_rad_per_s = Vec3::new(1.0, 2.0, 4.0).normalize_or_zero() * 5.0;
    vel.root_lin_m_per_s = Vec3::new(0.5, 1.0, 0.0);
    let mut kin = Kinematics::new(&c);
    kin.compute_with_vel(&c, &pose, &vel);
    world.set_state(&pose, &vel, &kin);
    let dt_secs = world.dt_secs();
    let mut before = CharState::new(&c);
    let mut now = CharState::new(&c);
    world.read_state(&mut before);
    let mut worst_m_per_s = 0.0_f32;
    let mut worst_at = String::new();
    // 0.4 s: the root turns through 2 rad, still well above the ground.
    for n in 1..=480_u32 {
        world.step();
        world.read_state(&mut now);
        for j in 0..c.num_joints() {
            let pairs = [
                (
                    "body",
                    now.body_pos_m[j],
                    before.body_pos_m[j],
                    now.body_lin_vel_m_per_s[j],
                ),
                (
                    "joint",
                    now.joint_pos_m[j],
                    before.joint_pos_m[j],
                    now.joint_lin_vel_m_per_s[j],
                ),
            ];
            for (what, p1, p0, v) in pairs {
                let err = ((p1 - p0) / dt_secs - v).length();
                if err > worst_m_per_s {
                    worst_m_per_s = err;
                    worst_at = format!("{what} {} at step {n}", c.joints[j].name);
                }
            }
        }
        std::mem::swap(&mut before, &mut now);
    }
    assert!(
        before.body_pos_m[0].y > 1.0,
        "the character reached the ground"
    );
    assert!(
        worst_m_per_s < 0.05,
        "position change per step disagrees with the reported velocity by {worst_m_per_s} m/s \
         ({worst_at})"
    );
}
