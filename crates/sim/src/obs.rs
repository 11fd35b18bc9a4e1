//! The observation vector (DeepMimic v2018 `CtController::BuildStatePose`/`BuildStateVel`
//! with `RecordWorldRootRot = true`; 197 numbers for humanoid3d's 15 bodies).
//!
//! | offset | size | content |
//! |---|---|---|
//! | 0 | 1 | phase of the reference clip: [0, 1) for looping clips, [0, 1] otherwise |
//! | 1 | 1 | root joint height, world y (m) |
//! | 2 + 7·b | 3 | body b's centre minus the root joint, heading frame (m) |
//! | 5 + 7·b | 4 | body b's rotation (w, x, y, z), w ≥ 0: heading frame, except the root body (b = 0): world |
//! | 2 + 7·B + 6·b | 3 | body b's linear velocity, heading frame (root body: world) (m/s) |
//! | 5 + 7·B + 6·b | 3 | body b's angular velocity, heading frame (root body: world) (rad/s) |
//!
//! B is the number of bodies. The heading frame is the world rotated about y by minus the
//! root's heading (`motion::math::heading_rad`); it moves with the root's x and z.

use motion::deepmimic::quat_to_wxyz;
use motion::math::{heading_rot, quat_canonical};

use crate::state::CharState;

/// Index of the phase in the observation (left out of running normalisation).
pub const PHASE_INDEX: usize = 0;

/// Observation size for a character of `num_bodies` bodies (197 for 15).
pub fn obs_dim(num_bodies: usize) -> usize {
    2 + 7 * num_bodies + 6 * num_bodies
}

/// Writes the observation of `state` at reference `phase` into `out`.
///
/// # Panics
/// When `out` is not [`obs_dim`]`(state.len())` long.
pub fn write(state: &CharState, phase: f32, out: &mut [f32]) {
    let n = state.len();
    assert_eq!(
        out.len(),
        obs_dim(n),
        "observation buffer of the wrong length"
    );
    let root_pos = state.root_pos_m();
    let heading_inv = heading_rot(state.root_rot()).conjugate();
    out[PHASE_INDEX] = phase;
    out[1] = root_pos.y;
    let mut i = 2;
    for b in 0..n {
        let p = heading_inv * (state.body_pos_m[b] - root_pos);
        let q = if b == 0 {
            state.body_rot[b]
        } else {
            heading_inv * state.body_rot[b]
        };
        let q = quat_to_wxyz(quat_canonical(q));
        out[i..i + 3].copy_from_slice(&p.to_array());
        out[i + 3..i + 7].copy_from_slice(&q);
        i += 7;
    }
    for b in 0..n {
        let (v, w) = if b == 0 {
            (
                state.body_lin_vel_m_per_s[b],
                state.body_ang_vel_rad_per_s[b],
            )
        } else {
            (
                heading_inv * state.body_lin_vel_m_per_s[b],
                heading_inv * state.body_ang_vel_rad_per_s[b],
            )
        };
        out[i..i + 3].copy_from_slice(&v.to_array());
        out[i + 3..i + 6].copy_from_slice(&w.to_array());
        i += 6;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::{Quat, Vec3};

    #[test]
    fn heading_frame_by_hand() {
        // Two bodies; the root faces −z (heading +90°: x axis rotated to −z, atan2(1, 0)).
        let root_rot = Quat::from_rotation_y(std::f32::consts::FRAC_PI_2);
        let s = CharState {
            joint_pos_m: vec![Vec3::new(5.0, 0.9, 2.0), Vec3::new(5.0, 1.1, 2.0)],
            joint_lin_vel_m_per_s: vec![Vec3::ZERO; 2],
            body_pos_m: vec![Vec3::new(5.0, 0.97, 2.0), Vec3::new(5.0, 1.2, 1.0)],
            body_rot: vec![root_rot, root_rot],
            body_lin_vel_m_per_s: vec![Vec3::new(0.0, 0.0, -1.0), Vec3::new(0.0, 0.0, -1.0)],
            body_ang_vel_rad_per_s: vec![Vec3::ZERO, Vec3::new(1.0, 0.0, 0.0)],
        };
        let mut o = vec![0.0; obs_dim(2)];
        write(&s, 0.25, &mut o);
        assert_eq!(o.len(), 28);
        assert_eq!(o[0], 0.25);
        assert!((o[1] - 0.9).abs() < 1e-6);
        // Body 1 is 1 m along −z of the root = 1 m ahead of a root facing −z: heading-frame +x.
        let p1 = Vec3::new(o[9], o[10], o[11]);
        assert!((p1 - Vec3::new(1.0, 0.3, 0.0)).length() < 1e-5, "{p1}");
        // Its rotation in the heading frame is the identity: (1, 0, 0, 0).
        assert!((o[12] - 1.0).abs() < 1e-6 && o[13].abs() < 1e-6);
        // Root rotation stays in the world: w = cos 45°, y = sin 45°.
        let h = std::f32::consts::FRAC_1_SQRT_2;
        assert!((o[5] - h).abs() < 1e-4 && (o[7] - h).abs() < 1e-4);
        // Root velocity stays in the world; body 1's velocity becomes heading-frame +x.
        assert_eq!(&o[16..19], &[0.0, 0.0, -1.0]);
        let v1 = Vec3::new(o[22], o[23], o[24]);
        assert!((v1 - Vec3::X).length() < 1e-5, "{v1}");
        // World +x angular velocity is, for a root facing −z, heading-frame +z (its right side).
        let w1 = Vec3::new(o[25], o[26], o[27]);
        assert!((w1 - Vec3::Z).length() < 1e-5, "{w1}");
    }
}
