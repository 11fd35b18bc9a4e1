//! Root-pinned PD tracking of a clip: the measurement behind the choice of `sim_hz` and of
//! the PD method (docs/PERFORMANCE.md), and the cross-check against MuJoCo (docs/PEERS.md §1).
//!
//! Protocol (the one of the MuJoCo measurement in docs/PEERS.md §1): the character starts in the clip's frame-0 pose with zero velocity, its root
//! pinned 5 cm above the clip's root; at every physics step `i` the PD targets are the clip
//! pose at `t = (i + 1) / sim_hz` (zero target velocity); after the step each actuated joint's
//! error is the angle between its rotation and the target (revolute: the angle difference).
//! The mean is over joints and steps after a 0.2 s warm-up.

use motion::math::quat_angle;
use motion::{Character, JointCoord, Kinematics, MotionClip, Pose, PoseVel};

use crate::character::prepare_character;
use crate::config::SimConfig;
use crate::error::Result;
use crate::pd::JointTarget;
use crate::state::CharState;
use crate::world::{RootMode, SimWorld, TorqueReport};

/// Height the root is pinned above the clip's root (m).
pub const PIN_LIFT_M: f32 = 0.05;
/// Steps before this time (s) are not counted.
pub const WARMUP_SECS: f64 = 0.2;

/// Result of [`track_pinned`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TrackingReport {
    /// Mean joint error (rad).
    pub mean_err_rad: f64,
    /// Largest joint error (rad).
    pub max_err_rad: f32,
    /// Physics steps simulated.
    pub physics_steps: usize,
    /// Largest PD torque over its joint's limit (1 = at the limit).
    pub max_torque_ratio: f32,
    /// Fraction of (joint, step) samples whose PD torque exceeds the limit by more than 1%.
    pub over_limit_fraction: f64,
}

/// Tracks `clip` for `duration_secs` with the root pinned (see the module docs).
pub fn track_pinned(
    character: &Character,
    clip: &MotionClip,
    config: &SimConfig,
    duration_secs: f64,
) -> Result<TrackingReport> {
    clip.check_layout(character)?;
    let c = prepare_character(character, config)?;
    let mut world = SimWorld::new(&c, config, RootMode::Pinned)?;
    let mut pose = clip.sample_pose(0.0);
    pose.root_pos_m.y += PIN_LIFT_M;
    let vel = PoseVel::zero(&c);
    let mut kin = Kinematics::new(&c);
    kin.compute_with_vel(&c, &pose, &vel);
    world.set_state(&pose, &vel, &kin);

    let hz = config.sim_hz;
    let n = (duration_secs * hz).round() as usize;
    let mut target_pose = Pose::rest(&c);
    let mut targets = vec![JointTarget::None; c.num_joints()];
    let mut state = CharState::new(&c);
    let mut torques = TorqueReport::default();
    let (mut sum, mut count, mut max_err) = (0.0f64, 0usize, 0.0f32);
    let (mut max_ratio, mut over, mut limited) = (0.0f32, 0usize, 0usize);
    for i in 0..n {
        let t = (i + 1) as f64 / hz;
        clip.sample_pose_into(t, &mut target_pose);
        for (tg, coord) in targets.iter_mut().zip(&target_pose.joints) {
            *tg = match *coord {
                JointCoord::Rotation(q) => JointTarget::Rotation(q),
                JointCoord::Angle(a) => JointTarget::Angle(a),
                JointCoord::None => JointTarget::None,
            };
        }
        world.apply_pd(&targets);
        world.step();
        if t <= WARMUP_SECS {
            continue;
        }
        world.read_state(&mut state);
        world.torque_report(&mut torques);
        for (j, joint) in c.joints.iter().enumerate() {
            let err = match target_pose.joints[j] {
                JointCoord::Rotation(q) => quat_angle(state.local_rot(&c, j) * q.conjugate()),
                JointCoord::Angle(a) => (state.revolute_angle(&c, j) - a).abs(),
                JointCoord::None => continue,
            };
            sum += f64::from(err);
            count += 1;
            max_err = max_err.max(err);
            if let Some(limit) = joint.torque_limit_nm {
                let r = torques.torque_nm[j] / limit;
                max_ratio = max_ratio.max(r);
                limited += 1;
                if r > 1.01 {
                    over += 1;
                }
            }
        }
    }
    Ok(TrackingReport {
        mean_err_rad: if count > 0 { sum / count as f64 } else { 0.0 },
        max_err_rad: max_err,
        physics_steps: n,
        max_torque_ratio: max_ratio,
        over_limit_fraction: if limited > 0 {
            over as f64 / limited as f64
        } else {
            0.0
        },
    })
}
