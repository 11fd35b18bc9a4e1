//! An imported character in the simulator: dm_control's CMU humanoid (hinges about tilted
//! axes, chains of hinges through massless links, several shapes per body) held by its PD at
//! the rest pose, with the root pinned, settles where the PD torque and the file's passive
//! springs balance gravity on every hinge: (Kp + k)·(0 − q) − Kd·q̇ + G(q) = 0, with G the engine's own generalized gravity at the settled
//! state (`SimWorld::joint_space_dynamics`, checked against Newton–Euler in
//! joint_space_dynamics.rs). A hinge driven about the wrong axis, with the wrong sign or gain,
//! settles elsewhere.
#![allow(clippy::unwrap_used, reason = "test code")]

mod common;

use glam::{Quat, Vec3};
use motion::{JointKind, Kinematics, Pose, PoseVel};
use sim::{CharState, JointTarget, PdMethod, RootMode, SimConfig, SimWorld};

#[test]
fn cmu_humanoid_settles_where_its_pd_balances_gravity() {
    let Some(c) = common::cmu_humanoid("cmu_humanoid_settles_where_its_pd_balances_gravity") else {
        return;
    };
    // The implicit springs of the default PD, and the explicit P torque (turned about each
    // hinge's axis by the simulator itself).
    for method in [PdMethod::SpringLimited, PdMethod::ExplicitPImplicitD] {
        settles(c.clone(), method);
    }
}

fn settles(mut c: motion::Character, pd_method: PdMethod) {
    // Without joint limits: several of the file's ranges end at the rest angle (the clavicles'
    // 0 to 20°), where gravity would hold a joint on its limit instead of its PD.
    for j in &mut c.joints {
        j.limits_rad.clear();
    }
    let mut cfg = SimConfig {
        sim_hz: 600.0,
        pd_method,
        ..SimConfig::default()
    };
    // Gravity and the PD alone: no contacts between the character's own bodies.
    cfg.tuning.self_collisions = false;
    let mut world = SimWorld::new(&c, &cfg, RootMode::Pinned).unwrap();
    // Pinned 2 m up, clear of the ground.
    let mut pose = Pose::rest(&c);
    pose.root_pos_m = Vec3::new(0.0, 2.0, 0.0);
    let vel = PoseVel::zero(&c);
    let mut kin = Kinematics::new(&c);
    kin.compute_with_vel(&c, &pose, &vel);
    world.set_state(&pose, &vel, &kin);
    let targets: Vec<JointTarget> = c
        .joints
        .iter()
        .map(|j| match j.kind {
            JointKind::Revolute => JointTarget::Angle(0.0),
            JointKind::Spherical => JointTarget::Rotation(Quat::IDENTITY),
            JointKind::Free | JointKind::Fixed => JointTarget::None,
        })
        .collect();
    // 4 s. The file's passive damping (1 N·m·s/rad on every joint, in the PD damping) leaves
    // the fingers and thumbs overdamped: they creep on with a time constant of Kd/Kp, minutes,
    // so the balance below counts the damping torque of their last speed.
    for _ in 0..2400 {
        world.apply_pd(&targets);
        world.step();
    }
    let mut state = CharState::new(&c);
    world.read_state(&mut state);
    let dynamics = world.joint_space_dynamics().unwrap();
    let g_max = dynamics.bias.iter().fold(0.0f32, |a, v| a.max(v.abs()));
    let (mut worst, mut sag) = (0.0f32, 0.0f32);
    for (j, joint) in c.joints.iter().enumerate() {
        if joint.kind != JointKind::Revolute {
            continue;
        }
        let q = state.revolute_angle(&c, j);
        let dof = dynamics.first_dof[j].unwrap();
        let gravity = dynamics.bias[dof];
        let damping = joint.kd_nm_s_per_rad * dynamics.velocity[dof];
        let stiffness = joint.kp_nm_per_rad + joint.passive_stiffness_nm_per_rad;
        let residual = -stiffness * q - damping + gravity;
        worst = worst.max(residual.abs());
        sag = sag.max(q.abs());
        assert!(
            residual.abs() <= 1e-4 * g_max,
            "{pd_method:?} {}: (Kp + k)·q = {} against gravity {gravity} (q = {q} rad)",
            joint.name,
            stiffness * q
        );
    }
    println!(
        "{pd_method:?}: largest gravity term {g_max:.3} N·m, worst residual {worst:.2e} N·m, largest sag {sag:.3} rad"
    );
    // The balance is not trivial: gravity bends some joint visibly.
    assert!(sag > 0.01, "largest sag {sag} rad");
}
