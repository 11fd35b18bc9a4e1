//! Forward kinematics: world transforms of every joint and body, body linear and angular
//! velocities, and the centre of mass with its velocity.
//!
//! `world_from_joint[j] = world_from_joint[parent] · translate(offset_j) · local_rot_j`, and
//! `world_from_body[j] = world_from_joint[j] · translate(body_offset_j)` (bodies are not
//! rotated relative to their joints).

use glam::Vec3;

use crate::character::Character;
use crate::math::Transform;
use crate::pose::{Pose, PoseVel};

/// Reusable FK buffers and results for one character.
#[derive(Clone, Debug, Default)]
pub struct Kinematics {
    /// World transform of each joint frame.
    pub world_from_joint: Vec<Transform>,
    /// World transform of each body (its centre of mass).
    pub world_from_body: Vec<Transform>,
    /// World linear velocity of each joint origin (m/s); filled by [`Kinematics::compute_with_vel`].
    pub joint_lin_vel_m_per_s: Vec<Vec3>,
    /// World angular velocity of each joint frame and its body (rad/s).
    pub ang_vel_rad_per_s: Vec<Vec3>,
    /// World linear velocity of each body centre (m/s).
    pub body_lin_vel_m_per_s: Vec<Vec3>,
}

impl Kinematics {
    /// Buffers sized for `character`.
    pub fn new(character: &Character) -> Self {
        let n = character.num_joints();
        Self {
            world_from_joint: vec![Transform::IDENTITY; n],
            world_from_body: vec![Transform::IDENTITY; n],
            joint_lin_vel_m_per_s: vec![Vec3::ZERO; n],
            ang_vel_rad_per_s: vec![Vec3::ZERO; n],
            body_lin_vel_m_per_s: vec![Vec3::ZERO; n],
        }
    }

    /// Computes joint and body transforms of `pose`.
    pub fn compute(&mut self, character: &Character, pose: &Pose) {
        debug_assert_eq!(
            pose.joints.len(),
            character.num_joints(),
            "pose of another character"
        );
        let n = character.num_joints();
        self.world_from_joint.resize(n, Transform::IDENTITY);
        self.world_from_body.resize(n, Transform::IDENTITY);
        for (j, joint) in character.joints.iter().enumerate() {
            let t = match joint.parent {
                None => Transform::new(pose.root_pos_m, pose.root_rot),
                Some(p) => {
                    let parent = self.world_from_joint[p];
                    let local = pose
                        .joints
                        .get(j)
                        .map_or(glam::Quat::IDENTITY, |c| c.local_rot(joint.axis));
                    Transform::new(
                        parent.transform_point(joint.offset_m),
                        parent.rotation * local,
                    )
                }
            };
            self.world_from_joint[j] = t;
            self.world_from_body[j] =
                Transform::new(t.transform_point(character.bodies[j].offset_m), t.rotation);
        }
    }

    /// Computes transforms and velocities of `pose` moving with `vel`.
    pub fn compute_with_vel(&mut self, character: &Character, pose: &Pose, vel: &PoseVel) {
        self.compute(character, pose);
        let n = character.num_joints();
        self.joint_lin_vel_m_per_s.resize(n, Vec3::ZERO);
        self.ang_vel_rad_per_s.resize(n, Vec3::ZERO);
        self.body_lin_vel_m_per_s.resize(n, Vec3::ZERO);
        for (j, joint) in character.joints.iter().enumerate() {
            let (v, w) = match joint.parent {
                None => (vel.root_lin_m_per_s, vel.root_ang_rad_per_s),
                Some(p) => {
                    let op = self.world_from_joint[p].translation;
                    let oj = self.world_from_joint[j].translation;
                    let wp = self.ang_vel_rad_per_s[p];
                    let v = self.joint_lin_vel_m_per_s[p] + wp.cross(oj - op);
                    let local = vel
                        .joints
                        .get(j)
                        .map_or(Vec3::ZERO, |r| r.local_ang_vel(joint.axis));
                    (v, wp + self.world_from_joint[j].rotation * local)
                }
            };
            self.joint_lin_vel_m_per_s[j] = v;
            self.ang_vel_rad_per_s[j] = w;
            let r = self.world_from_body[j].translation - self.world_from_joint[j].translation;
            self.body_lin_vel_m_per_s[j] = v + w.cross(r);
        }
    }

    /// Whole-body centre of mass (m) from the last [`Kinematics::compute`].
    pub fn com_m(&self, character: &Character) -> Vec3 {
        let m = character.total_mass_kg();
        self.world_from_body
            .iter()
            .zip(&character.bodies)
            .map(|(t, b)| t.translation * b.mass_kg)
            .sum::<Vec3>()
            / m
    }

    /// Whole-body centre-of-mass velocity (m/s) from the last [`Kinematics::compute_with_vel`].
    pub fn com_vel_m_per_s(&self, character: &Character) -> Vec3 {
        let m = character.total_mass_kg();
        self.body_lin_vel_m_per_s
            .iter()
            .zip(&character.bodies)
            .map(|(v, b)| *v * b.mass_kg)
            .sum::<Vec3>()
            / m
    }

    /// Lowest point (world y, m) over the bodies `joints` in the last computed pose.
    pub fn lowest_y(&self, character: &Character, joints: impl IntoIterator<Item = usize>) -> f32 {
        joints
            .into_iter()
            .map(|j| character.bodies[j].lowest_y(&self.world_from_body[j]))
            .fold(f32::INFINITY, f32::min)
    }
}

/// World transforms of every body in the rest pose with the root at the origin.
pub fn rest_body_transforms(character: &Character) -> Vec<Transform> {
    let mut k = Kinematics::new(character);
    k.compute(character, &Pose::rest(character));
    k.world_from_body
}

/// The feet of `character`: end-effector joints whose body is, in the rest pose, within
/// 0.15 m of the lowest body point of the whole character (the ankles of the humanoid, not
/// its wrists).
pub fn foot_joints(character: &Character) -> Vec<usize> {
    let rest = rest_body_transforms(character);
    let lows: Vec<f32> = character
        .bodies
        .iter()
        .zip(&rest)
        .map(|(b, t)| b.lowest_y(t))
        .collect();
    let lowest = lows.iter().copied().fold(f32::INFINITY, f32::min);
    character
        .joints
        .iter()
        .enumerate()
        .filter(|(i, j)| j.end_effector && lows[*i] < lowest + 0.15)
        .map(|(i, _)| i)
        .collect()
}
