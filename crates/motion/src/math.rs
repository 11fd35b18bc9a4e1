//! Small rigid-body maths on glam types: transforms, quaternion log/exp, heading, swing–twist.
//!
//! Conventions (see ARCHITECTURE.md): y is up, the character faces +x, +z is its right.
//! Quaternions are glam's `Quat` (stored x, y, z, w); the w-first order of DeepMimic and MJCF
//! files is converted only by [`quat_from_wxyz`] and [`quat_to_wxyz`].

use glam::{Quat, Vec3};

/// A quaternion from the w-first (w, x, y, z) order of DeepMimic's and MJCF's files.
pub fn quat_from_wxyz(w: f32, x: f32, y: f32, z: f32) -> Quat {
    Quat::from_xyzw(x, y, z, w)
}

/// A quaternion in the w-first (w, x, y, z) order of DeepMimic's files.
pub fn quat_to_wxyz(q: Quat) -> [f32; 4] {
    [q.w, q.x, q.y, q.z]
}

/// The rotation by `angle_rad` about the unit `axis`: a revolute joint's local rotation. About
/// z it is exactly `Quat::from_rotation_z`, as DeepMimic's characters have always been built.
pub fn hinge_rot(axis: Vec3, angle_rad: f32) -> Quat {
    if axis == Vec3::Z {
        Quat::from_rotation_z(angle_rad)
    } else {
        Quat::from_axis_angle(axis, angle_rad)
    }
}

/// The angular velocity (rad/s) of a hinge about the unit `axis` turning at `rate_rad_per_s`.
pub fn hinge_ang_vel(axis: Vec3, rate_rad_per_s: f32) -> Vec3 {
    if axis == Vec3::Z {
        Vec3::new(0.0, 0.0, rate_rad_per_s)
    } else {
        axis * rate_rad_per_s
    }
}

/// The component of `w` along the unit `axis` (about z exactly `w.z`).
pub fn along_axis(w: Vec3, axis: Vec3) -> f32 {
    if axis == Vec3::Z { w.z } else { w.dot(axis) }
}

/// A rigid transform: rotate, then translate. `world_from_body * p_in_body = p_in_world`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transform {
    /// Translation (m).
    pub translation: Vec3,
    /// Rotation (unit quaternion).
    pub rotation: Quat,
}

impl Default for Transform {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl Transform {
    /// The identity transform.
    pub const IDENTITY: Self = Self {
        translation: Vec3::ZERO,
        rotation: Quat::IDENTITY,
    };

    /// A transform from its parts.
    pub fn new(translation: Vec3, rotation: Quat) -> Self {
        Self {
            translation,
            rotation,
        }
    }

    /// `self * other`: first `other`, then `self`.
    pub fn mul(&self, other: &Self) -> Self {
        Self {
            translation: self.translation + self.rotation * other.translation,
            rotation: self.rotation * other.rotation,
        }
    }

    /// Maps a point.
    pub fn transform_point(&self, p: Vec3) -> Vec3 {
        self.translation + self.rotation * p
    }

    /// The inverse transform.
    pub fn inverse(&self) -> Self {
        let inv = self.rotation.conjugate();
        Self {
            translation: -(inv * self.translation),
            rotation: inv,
        }
    }
}

/// Normalises a quaternion, or `None` when its norm is zero, tiny or not finite.
pub fn quat_try_normalize(q: Quat) -> Option<Quat> {
    let n2 = q.length_squared();
    if !n2.is_finite() || n2 < 1e-12 {
        return None;
    }
    Some(q * n2.sqrt().recip())
}

/// Normalises a quaternion that is known to be close to unit length; leaves it untouched when
/// it is already unit to f32 precision (so that normalising twice is bitwise idempotent).
pub(crate) fn quat_renormalize(q: Quat) -> Option<Quat> {
    let n2 = q.length_squared();
    if (n2 - 1.0).abs() < 1e-6 {
        Some(q)
    } else {
        quat_try_normalize(q)
    }
}

/// Flips the sign so that w ≥ 0 (the same rotation; DeepMimic's state convention).
pub fn quat_canonical(q: Quat) -> Quat {
    if q.w < 0.0 { -q } else { q }
}

/// Rotation angle of a unit quaternion in [0, π] (the short way round).
pub fn quat_angle(q: Quat) -> f32 {
    let q = quat_canonical(q);
    2.0 * q.xyz().length().atan2(q.w)
}

/// Logarithm map: axis · angle (rad) of the shortest rotation equal to `q`, angle in [0, π].
pub fn quat_to_rotvec(q: Quat) -> Vec3 {
    let q = quat_canonical(q);
    let v = q.xyz();
    let s = v.length();
    if s < 1e-8 {
        // Small-angle limit: angle ≈ 2 s, axis = v / s, so rotvec ≈ 2 v.
        return 2.0 * v;
    }
    let angle = 2.0 * s.atan2(q.w);
    v * (angle / s)
}

/// Exponential map: the rotation by |v| rad about v / |v|.
pub fn rotvec_to_quat(v: Vec3) -> Quat {
    let angle = v.length();
    if angle < 1e-8 {
        return quat_try_normalize(Quat::from_xyzw(0.5 * v.x, 0.5 * v.y, 0.5 * v.z, 1.0))
            .unwrap_or(Quat::IDENTITY);
    }
    Quat::from_axis_angle(v / angle, angle)
}

/// Heading (rad) of a rotation: the world x axis rotated by `q`, projected on the ground,
/// measured as `atan2(-d.z, d.x)` (DeepMimic's `CalcHeading`).
pub fn heading_rad(q: Quat) -> f32 {
    let d = q * Vec3::X;
    (-d.z).atan2(d.x)
}

/// The rotation about +y by the heading of `q`.
pub fn heading_rot(q: Quat) -> Quat {
    Quat::from_rotation_y(heading_rad(q))
}

/// Twist angle (rad, in (−π, π]) of `q` about the unit axis `axis` (swing–twist split).
pub fn twist_angle(q: Quat, axis: Vec3) -> f32 {
    let q = quat_canonical(q);
    let p = q.xyz().dot(axis);
    wrap_angle(2.0 * p.atan2(q.w))
}

/// Wraps an angle to (−π, π].
pub fn wrap_angle(a: f32) -> f32 {
    use std::f32::consts::{PI, TAU};
    let mut r = (a + PI).rem_euclid(TAU) - PI;
    if r <= -PI {
        r += TAU;
    }
    r
}

/// Angle (rad) between two directions, robust near 0 and π (atan2 of |a × b| and a · b).
pub fn angle_between(a: Vec3, b: Vec3) -> f32 {
    a.cross(b).length().atan2(a.dot(b))
}

/// The shortest rotation taking direction `from` to direction `to` (both non-zero).
pub fn rotation_between(from: Vec3, to: Vec3) -> Quat {
    match (from.try_normalize(), to.try_normalize()) {
        (Some(a), Some(b)) => Quat::from_rotation_arc(a, b),
        _ => Quat::IDENTITY,
    }
}

/// The rotation that takes the frame (`from_primary`, `from_secondary`) onto
/// (`to_primary`, `to_secondary`): primaries match exactly, secondaries as well as they can.
pub fn rotation_between_frames(
    from_primary: Vec3,
    from_secondary: Vec3,
    to_primary: Vec3,
    to_secondary: Vec3,
) -> Quat {
    let frame = |p: Vec3, s: Vec3| -> Option<glam::Mat3> {
        let x = p.try_normalize()?;
        let z = x.cross(s).try_normalize()?;
        let y = z.cross(x);
        Some(glam::Mat3::from_cols(x, y, z))
    };
    match (
        frame(from_primary, from_secondary),
        frame(to_primary, to_secondary),
    ) {
        (Some(a), Some(b)) => {
            let q = Quat::from_mat3(&(b * a.transpose()));
            quat_try_normalize(q).unwrap_or(Quat::IDENTITY)
        }
        _ => rotation_between(from_primary, to_primary),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f32::consts::{FRAC_PI_2, PI};

    #[test]
    fn rotvec_round_trip() {
        let v = Vec3::new(0.3, -0.7, 1.1);
        let q = rotvec_to_quat(v);
        assert!((quat_to_rotvec(q) - v).length() < 1e-5);
        // A rotation of more than π comes back the short way: 1.5π about z = −0.5π about z.
        let q = Quat::from_rotation_z(1.5 * PI);
        assert!((quat_to_rotvec(q) - Vec3::new(0.0, 0.0, -0.5 * PI)).length() < 1e-5);
    }

    #[test]
    fn heading_matches_deepmimic_definition() {
        // Yaw by +90° about y takes +x to −z, so d = (0, 0, −1) and heading = atan2(1, 0) = π/2.
        let q = Quat::from_rotation_y(FRAC_PI_2);
        assert!((heading_rad(q) - FRAC_PI_2).abs() < 1e-6);
        // Pitch does not change the heading.
        let q = Quat::from_rotation_y(0.4) * Quat::from_rotation_z(0.3);
        assert!((heading_rad(q) - 0.4).abs() < 1e-6);
    }

    #[test]
    fn twist_about_z_recovers_the_angle() {
        let q = Quat::from_rotation_z(-1.2) * Quat::IDENTITY;
        assert!((twist_angle(q, Vec3::Z) + 1.2).abs() < 1e-6);
        let swung = Quat::from_rotation_x(0.2) * Quat::from_rotation_z(0.7);
        assert!((twist_angle(swung, Vec3::Z) - 0.7).abs() < 0.05);
    }

    #[test]
    fn wrap_angle_range() {
        assert!((wrap_angle(3.0 * PI) - PI).abs() < 1e-5);
        assert!((wrap_angle(-0.5) + 0.5).abs() < 1e-7);
        assert!((wrap_angle(2.0 * PI + 0.25) - 0.25).abs() < 1e-5);
    }

    #[test]
    fn transform_inverse() {
        let t = Transform::new(Vec3::new(1.0, 2.0, 3.0), Quat::from_rotation_x(0.5));
        let p = Vec3::new(-0.2, 0.4, 0.9);
        let back = t.inverse().transform_point(t.transform_point(p));
        assert!((back - p).length() < 1e-6);
    }

    #[test]
    fn frames_align() {
        let q = rotation_between_frames(Vec3::Y, Vec3::X, Vec3::X, -Vec3::Y);
        assert!((q * Vec3::Y - Vec3::X).length() < 1e-6);
        assert!((q * Vec3::X + Vec3::Y).length() < 1e-6);
    }
}
