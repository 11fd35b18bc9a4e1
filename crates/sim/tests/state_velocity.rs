//! The state's velocities belong to the same instant as its positions.
//!
//! - Free fall from rest: after n physics steps of semi-implicit Euler, the centre of mass
//!   moves at v = −g·n·dt exactly (internal joint forces cancel in the sum). Until session 4
//!   `SimWorld::read_state` reported −g·(n − 1)·dt: rapier copies a multibody link's velocity
//!   into its rigid body only at the start of the next step, and the state read that copy.
#![allow(clippy::unwrap_used, reason = "test code")]

mod common;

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
