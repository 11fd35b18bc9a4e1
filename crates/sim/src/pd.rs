//! Stable PD: the pure parts. [`crate::world::SimWorld::apply_pd`] feeds these with the joint
//! state each physics step.
//!
//! rapier's multibody integrates joint springs and damping implicitly, i.e. it solves
//! `(M + dt·Kd + dt²·Kp)·Δv = …`, which is Tan et al.'s stable PD in reduced coordinates. The
//! torque that results over one step is `τ = kp·(e − dt·v⁺) − kd·v⁺`, with `e` the pose error
//! at the start of the step and `v⁺` the joint velocity at its end; the prediction used for
//! torque limiting takes the current velocity for `v⁺`.
//!
//! A spherical joint's generalized coordinates in rapier are the time integral of its angular
//! velocity, not an orientation. The error is therefore computed from the true joint rotation,
//! `e = log(q_target · q⁻¹)` (parent frame, shortest arc), and the spring's rest position is set
//! to `coords + e`, where the spring then sees exactly `e`.

use glam::{Quat, Vec3};
use motion::math::quat_to_rotvec;

/// The PD target of one joint: a local rotation (spherical), an angle (revolute) or nothing.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum JointTarget {
    /// The root and fixed joints are not actuated.
    None,
    /// Target local rotation (parent joint frame from joint frame).
    Rotation(Quat),
    /// Target angle about local z (rad).
    Angle(f32),
}

/// Pose error of a spherical joint, in the parent joint frame: the rotation vector of
/// `target · current⁻¹`, shortest arc (angle ≤ π).
pub fn spherical_error(target: Quat, current: Quat) -> Vec3 {
    quat_to_rotvec(target * current.conjugate())
}

/// The torque implicit PD applies over one step of `dt_secs` when the velocity stays `vel`.
pub fn predicted_torque(kp: f32, kd: f32, error: Vec3, vel: Vec3, dt_secs: f32) -> Vec3 {
    kp * (error - dt_secs * vel) - kd * vel
}

/// The factor in (0, 1] that brings a torque of norm `torque_norm` within `limit` (1 when it
/// is already within, or when there is no limit).
pub fn limit_scale(torque_norm: f32, limit: Option<f32>) -> f32 {
    match limit {
        Some(l) if torque_norm > l && torque_norm.is_finite() && l > 0.0 => l / torque_norm,
        _ => 1.0,
    }
}

/// `v` shortened to norm `limit` when longer.
pub fn clamp_norm(v: Vec3, limit: Option<f32>) -> Vec3 {
    v * limit_scale(v.length(), limit)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spherical_error_is_parent_frame_difference() {
        // current = 0.3 rad about x; target = 0.5 rad about x: error is +0.2 about x.
        let e = spherical_error(Quat::from_rotation_x(0.5), Quat::from_rotation_x(0.3));
        assert!((e - Vec3::new(0.2, 0.0, 0.0)).length() < 1e-6);
        // Applying the error on the left reaches the target: exp(e) · current = target.
        let cur = Quat::from_rotation_y(0.7) * Quat::from_rotation_x(-0.4);
        let tgt = Quat::from_rotation_z(1.1);
        let e = spherical_error(tgt, cur);
        let reached = motion::math::rotvec_to_quat(e) * cur;
        assert!(motion::math::quat_angle(reached * tgt.conjugate()) < 1e-5);
    }

    #[test]
    fn limit_scale_by_norm() {
        // |(30, 40, 0)| = 50 against a limit of 25: half.
        let t = clamp_norm(Vec3::new(30.0, 40.0, 0.0), Some(25.0));
        assert!((t - Vec3::new(15.0, 20.0, 0.0)).length() < 1e-5);
        assert_eq!(limit_scale(10.0, Some(25.0)), 1.0);
        assert_eq!(limit_scale(100.0, None), 1.0);
        // kp = 500, e = 0.1, v = 0, dt = 1/600: 50 N·m.
        let t = predicted_torque(500.0, 50.0, Vec3::X * 0.1, Vec3::ZERO, 1.0 / 600.0);
        assert!((t.x - 50.0).abs() < 1e-4);
        // With v = 2 rad/s: 500·(0.1 − 2/600) − 50·2 = 48.333 − 100 = −51.667.
        let t = predicted_torque(500.0, 50.0, Vec3::X * 0.1, Vec3::X * 2.0, 1.0 / 600.0);
        assert!((t.x + 51.6667).abs() < 1e-3);
    }
}
