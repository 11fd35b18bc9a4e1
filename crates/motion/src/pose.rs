//! Poses and pose velocities of a character, structured by joint.
//!
//! A [`Pose`] is what one motion-clip frame holds: the root's world position and rotation and
//! each joint's local coordinates. A [`PoseVel`] holds the matching velocities: root linear and
//! angular velocity in the world frame, spherical joint angular velocity in the joint's own
//! (child-local) frame, revolute joint angle rates.

use glam::{Quat, Vec3};

use crate::character::{Character, JointKind};
use crate::math::{hinge_ang_vel, hinge_rot};

/// The local coordinates of one joint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum JointCoord {
    /// A joint without coordinates of its own: the root (see [`Pose::root_rot`]) or a fixed joint.
    None,
    /// A spherical joint's rotation (parent joint frame from this joint's frame).
    Rotation(Quat),
    /// A revolute joint's angle about its hinge axis (rad).
    Angle(f32),
}

impl JointCoord {
    /// The local rotation this coordinate stands for; `hinge_axis` is the joint's
    /// [`crate::Joint::axis`] (used by revolute joints only).
    pub fn local_rot(&self, hinge_axis: Vec3) -> Quat {
        match *self {
            Self::None => Quat::IDENTITY,
            Self::Rotation(q) => q,
            Self::Angle(a) => hinge_rot(hinge_axis, a),
        }
    }

    /// The coordinate a joint of this kind holds at rest.
    pub fn rest(kind: JointKind) -> Self {
        match kind {
            JointKind::Free | JointKind::Fixed => Self::None,
            JointKind::Spherical => Self::Rotation(Quat::IDENTITY),
            JointKind::Revolute => Self::Angle(0.0),
        }
    }
}

/// The velocity of one joint's coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum JointRate {
    /// No coordinates (root: see [`PoseVel`]; fixed joints).
    None,
    /// Angular velocity (rad/s) in the joint's child-local frame.
    Angular(Vec3),
    /// Angle rate (rad/s).
    Angle(f32),
}

impl JointRate {
    /// The rate a joint of this kind has at rest (zero).
    pub fn zero(kind: JointKind) -> Self {
        match kind {
            JointKind::Free | JointKind::Fixed => Self::None,
            JointKind::Spherical => Self::Angular(Vec3::ZERO),
            JointKind::Revolute => Self::Angle(0.0),
        }
    }

    /// The angular velocity (rad/s) in the joint's child-local frame; `hinge_axis` is the
    /// joint's [`crate::Joint::axis`] (used by revolute joints only).
    pub fn local_ang_vel(&self, hinge_axis: Vec3) -> Vec3 {
        match *self {
            Self::None => Vec3::ZERO,
            Self::Angular(w) => w,
            Self::Angle(r) => hinge_ang_vel(hinge_axis, r),
        }
    }
}

/// A full character pose.
#[derive(Clone, Debug, PartialEq)]
pub struct Pose {
    /// Root joint position in the world (m).
    pub root_pos_m: Vec3,
    /// Root joint rotation (world from root).
    pub root_rot: Quat,
    /// One entry per joint, in joint order; the root's entry is [`JointCoord::None`].
    pub joints: Vec<JointCoord>,
}

impl Pose {
    /// The rest pose: root at the origin, every joint at zero.
    pub fn rest(character: &Character) -> Self {
        Self {
            root_pos_m: Vec3::ZERO,
            root_rot: Quat::IDENTITY,
            joints: character
                .joints
                .iter()
                .map(|j| JointCoord::rest(j.kind))
                .collect(),
        }
    }

    /// Sets `self` to the pose between `a` (at `alpha` = 0) and `b` (at 1): root position
    /// lerped, root and spherical-joint rotations slerped, revolute angles lerped. `a` and `b`
    /// must have the same layout.
    pub fn interpolate_from(&mut self, a: &Self, b: &Self, alpha: f32) {
        self.root_pos_m = a.root_pos_m.lerp(b.root_pos_m, alpha);
        self.root_rot = a.root_rot.slerp(b.root_rot, alpha);
        self.joints.clear();
        self.joints.extend(
            a.joints
                .iter()
                .zip(&b.joints)
                .map(|(ja, jb)| match (*ja, *jb) {
                    (JointCoord::Rotation(qa), JointCoord::Rotation(qb)) => {
                        JointCoord::Rotation(qa.slerp(qb, alpha))
                    }
                    (JointCoord::Angle(x), JointCoord::Angle(y)) => {
                        JointCoord::Angle(x + (y - x) * alpha)
                    }
                    (c, _) => c,
                }),
        );
    }
}

/// The velocity of a full character pose.
#[derive(Clone, Debug, PartialEq)]
pub struct PoseVel {
    /// Root linear velocity, world frame (m/s).
    pub root_lin_m_per_s: Vec3,
    /// Root angular velocity, world frame (rad/s).
    pub root_ang_rad_per_s: Vec3,
    /// One entry per joint, in joint order; the root's entry is [`JointRate::None`].
    pub joints: Vec<JointRate>,
}

impl PoseVel {
    /// All velocities zero.
    pub fn zero(character: &Character) -> Self {
        Self {
            root_lin_m_per_s: Vec3::ZERO,
            root_ang_rad_per_s: Vec3::ZERO,
            joints: character
                .joints
                .iter()
                .map(|j| JointRate::zero(j.kind))
                .collect(),
        }
    }

    /// Number of scalar columns: 6 for the root, 3 per spherical and 1 per revolute joint.
    pub fn num_columns(&self) -> usize {
        6 + self
            .joints
            .iter()
            .map(|r| match r {
                JointRate::None => 0,
                JointRate::Angular(_) => 3,
                JointRate::Angle(_) => 1,
            })
            .sum::<usize>()
    }

    /// Writes the velocity as flat scalar columns (root linear, root angular, then joints).
    pub fn write_columns(&self, out: &mut Vec<f32>) {
        out.clear();
        out.extend_from_slice(&self.root_lin_m_per_s.to_array());
        out.extend_from_slice(&self.root_ang_rad_per_s.to_array());
        for r in &self.joints {
            match *r {
                JointRate::None => {}
                JointRate::Angular(w) => out.extend_from_slice(&w.to_array()),
                JointRate::Angle(a) => out.push(a),
            }
        }
    }

    /// Reads the flat columns written by [`PoseVel::write_columns`] back into `self`
    /// (whose joint kinds decide the layout).
    pub fn read_columns(&mut self, cols: &[f32]) {
        let v3 = |k: usize| Vec3::new(cols[k], cols[k + 1], cols[k + 2]);
        self.root_lin_m_per_s = v3(0);
        self.root_ang_rad_per_s = v3(3);
        let mut k = 6;
        for r in &mut self.joints {
            match r {
                JointRate::None => {}
                JointRate::Angular(w) => {
                    *w = v3(k);
                    k += 3;
                }
                JointRate::Angle(a) => {
                    *a = cols[k];
                    k += 1;
                }
            }
        }
    }

    /// Linear blend `a + (b - a) * alpha` of two velocities of the same character into `self`.
    pub fn lerp_into(&mut self, a: &Self, b: &Self, alpha: f32) {
        self.root_lin_m_per_s = a.root_lin_m_per_s.lerp(b.root_lin_m_per_s, alpha);
        self.root_ang_rad_per_s = a.root_ang_rad_per_s.lerp(b.root_ang_rad_per_s, alpha);
        for ((out, ra), rb) in self.joints.iter_mut().zip(&a.joints).zip(&b.joints) {
            *out = match (*ra, *rb) {
                (JointRate::Angular(x), JointRate::Angular(y)) => {
                    JointRate::Angular(x.lerp(y, alpha))
                }
                (JointRate::Angle(x), JointRate::Angle(y)) => JointRate::Angle(x + (y - x) * alpha),
                _ => *ra,
            };
        }
    }

    /// Sets every velocity to zero, keeping the layout.
    pub fn set_zero(&mut self) {
        self.root_lin_m_per_s = Vec3::ZERO;
        self.root_ang_rad_per_s = Vec3::ZERO;
        for r in &mut self.joints {
            *r = match r {
                JointRate::None => JointRate::None,
                JointRate::Angular(_) => JointRate::Angular(Vec3::ZERO),
                JointRate::Angle(_) => JointRate::Angle(0.0),
            };
        }
    }
}
