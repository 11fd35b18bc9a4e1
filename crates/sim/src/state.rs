//! [`CharState`]: the plain-data snapshot of a character that everything outside the physics
//! sees (observation, reward, termination, the viewer). The simulated character and the
//! kinematic reference are both described by one, so every formula compares like with like.
//!
//! Index `j` is joint `j` of the character and the body attached to it. Positions and
//! velocities are in the world frame (y up). A body's frame is its joint's frame moved to the
//! body centre (bodies are not rotated relative to their joints).

use glam::{Quat, Vec3};
use motion::math::twist_angle;
use motion::{Character, JointKind, Kinematics};

/// World-frame state of every joint and body of one character.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CharState {
    /// Joint origins (m).
    pub joint_pos_m: Vec<Vec3>,
    /// Velocities of the joint origins (m/s).
    pub joint_lin_vel_m_per_s: Vec<Vec3>,
    /// Body centres (m).
    pub body_pos_m: Vec<Vec3>,
    /// Body (and joint frame) rotations, world from body.
    pub body_rot: Vec<Quat>,
    /// Body-centre linear velocities (m/s).
    pub body_lin_vel_m_per_s: Vec<Vec3>,
    /// Body angular velocities (rad/s).
    pub body_ang_vel_rad_per_s: Vec<Vec3>,
}

impl CharState {
    /// A zeroed state sized for `character`.
    pub fn new(character: &Character) -> Self {
        let n = character.num_joints();
        Self {
            joint_pos_m: vec![Vec3::ZERO; n],
            joint_lin_vel_m_per_s: vec![Vec3::ZERO; n],
            body_pos_m: vec![Vec3::ZERO; n],
            body_rot: vec![Quat::IDENTITY; n],
            body_lin_vel_m_per_s: vec![Vec3::ZERO; n],
            body_ang_vel_rad_per_s: vec![Vec3::ZERO; n],
        }
    }

    /// Number of joints (= bodies).
    pub fn len(&self) -> usize {
        self.body_pos_m.len()
    }

    /// True for a state of no joints.
    pub fn is_empty(&self) -> bool {
        self.body_pos_m.is_empty()
    }

    /// Copies a kinematic pose (after [`Kinematics::compute_with_vel`]) into `self`.
    pub fn copy_from_kinematics(&mut self, kin: &Kinematics) {
        let n = kin.world_from_body.len();
        self.joint_pos_m.resize(n, Vec3::ZERO);
        self.joint_lin_vel_m_per_s.resize(n, Vec3::ZERO);
        self.body_pos_m.resize(n, Vec3::ZERO);
        self.body_rot.resize(n, Quat::IDENTITY);
        self.body_lin_vel_m_per_s.resize(n, Vec3::ZERO);
        self.body_ang_vel_rad_per_s.resize(n, Vec3::ZERO);
        for j in 0..n {
            self.joint_pos_m[j] = kin.world_from_joint[j].translation;
            self.joint_lin_vel_m_per_s[j] = kin.joint_lin_vel_m_per_s[j];
            self.body_pos_m[j] = kin.world_from_body[j].translation;
            self.body_rot[j] = kin.world_from_body[j].rotation;
            self.body_lin_vel_m_per_s[j] = kin.body_lin_vel_m_per_s[j];
            self.body_ang_vel_rad_per_s[j] = kin.ang_vel_rad_per_s[j];
        }
    }

    /// Root joint position (m).
    pub fn root_pos_m(&self) -> Vec3 {
        self.joint_pos_m[0]
    }

    /// Root rotation (world from root).
    pub fn root_rot(&self) -> Quat {
        self.body_rot[0]
    }

    /// Joint `j`'s rotation relative to its parent (parent joint frame from joint frame).
    pub fn local_rot(&self, character: &Character, j: usize) -> Quat {
        match character.joints[j].parent {
            None => self.body_rot[j],
            Some(p) => self.body_rot[p].conjugate() * self.body_rot[j],
        }
    }

    /// Joint `j`'s angular velocity relative to its parent, in its own (child) frame (rad/s).
    pub fn local_ang_vel(&self, character: &Character, j: usize) -> Vec3 {
        match character.joints[j].parent {
            None => self.body_ang_vel_rad_per_s[j],
            Some(p) => {
                self.body_rot[j].conjugate()
                    * (self.body_ang_vel_rad_per_s[j] - self.body_ang_vel_rad_per_s[p])
            }
        }
    }

    /// A revolute joint's angle about its axis (rad).
    pub fn revolute_angle(&self, character: &Character, j: usize) -> f32 {
        debug_assert_eq!(character.joints[j].kind, JointKind::Revolute);
        twist_angle(self.local_rot(character, j), character.joints[j].axis)
    }

    /// The pose this state stands for, in a motion clip's coordinates: the root joint's
    /// position and rotation, each spherical joint's rotation relative to its parent, each
    /// revolute joint's angle, into `out` (laid out for `character`). Forward kinematics of
    /// the result gives this state's joints and bodies back (the simulated character is a
    /// reduced-coordinate multibody: its revolute joints turn about their axis only).
    pub fn pose_into(&self, character: &Character, out: &mut motion::Pose) {
        out.root_pos_m = self.root_pos_m();
        out.root_rot = self.root_rot();
        out.joints.clear();
        out.joints.extend(
            character
                .joints
                .iter()
                .enumerate()
                .map(|(j, joint)| match joint.kind {
                    JointKind::Free | JointKind::Fixed => motion::JointCoord::None,
                    JointKind::Spherical => {
                        motion::JointCoord::Rotation(self.local_rot(character, j))
                    }
                    JointKind::Revolute => {
                        motion::JointCoord::Angle(self.revolute_angle(character, j))
                    }
                }),
        );
    }

    /// Whole-body centre-of-mass velocity (m/s) with the character's body masses.
    pub fn com_vel_m_per_s(&self, character: &Character) -> Vec3 {
        let m = character.total_mass_kg();
        self.body_lin_vel_m_per_s
            .iter()
            .zip(&character.bodies)
            .map(|(v, b)| *v * b.mass_kg)
            .sum::<Vec3>()
            / m
    }

    /// Whole-body centre of mass (m) with the character's body masses.
    pub fn com_m(&self, character: &Character) -> Vec3 {
        let m = character.total_mass_kg();
        self.body_pos_m
            .iter()
            .zip(&character.bodies)
            .map(|(p, b)| *p * b.mass_kg)
            .sum::<Vec3>()
            / m
    }

    /// True when every number is finite.
    pub fn is_finite(&self) -> bool {
        let v = |xs: &[Vec3]| xs.iter().all(|x| x.is_finite());
        v(&self.joint_pos_m)
            && v(&self.joint_lin_vel_m_per_s)
            && v(&self.body_pos_m)
            && v(&self.body_lin_vel_m_per_s)
            && v(&self.body_ang_vel_rad_per_s)
            && self.body_rot.iter().all(|q| q.is_finite())
    }

    /// The largest absolute component of any body's linear or angular velocity.
    pub fn max_speed_component(&self) -> f32 {
        self.body_lin_vel_m_per_s
            .iter()
            .chain(&self.body_ang_vel_rad_per_s)
            .map(|v| v.abs().max_element())
            .fold(0.0, f32::max)
    }
}
