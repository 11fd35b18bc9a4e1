//! The imitation reward: a pure function of the simulated and the reference [`CharState`].
//!
//! Code formula (default; DeepMimic `cSceneImitate::CalcRewardImitate`), with joint weights
//! `w_j = pose_weight_j / Σ pose_weight` (humanoid3d: DiffWeight / 4.8):
//! - pose: `err = w_root·θ(root)² + Σ_j w_j·θ_j²`, θ_j the angle of the local rotation
//!   difference (revolute: the angle difference), the root's in the world (heading included);
//! - vel: `err = w_root·|Δω_root|² + Σ_j w_j·|Δq̇_j|²` (spherical: child-local angular
//!   velocity; revolute: rate; root: world);
//! - end effector: `err = Σ_e |Δp_e|²`, `p_e` = the end-effector joint minus the root joint
//!   in x and z, its height above the ground in y, in that character's own heading frame;
//! - root: `err = |Δroot|² + 0.1·θ(root)² + 0.01·|Δv_root|² + 0.001·|Δω_root|²` (world; the
//!   height measured above each character's ground);
//! - com: `err = 0.1·|Δv_com|²`.
//!
//! Each term is `exp(−scale·err)` and the reward is the weighted sum (weights sum to 1).
//!
//! Paper formula (Peng et al. 2018, eq. 5–9): pose and velocity sums are unweighted over all
//! joints (root included), the end-effector scale is 40, the COM term compares COM
//! *positions* (`err = |Δp_com|²`), and there is no root term.

use glam::Vec3;
use motion::math::{along_axis, heading_rot, quat_angle};
use motion::{Character, JointKind};

use crate::config::{RewardConfig, RewardFormula, RewardTermValues};
use crate::error::Result;
use crate::state::CharState;

/// Each term's value in [0, 1], its error, and the weighted total.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RewardTerms {
    /// Pose term value.
    pub pose: f32,
    /// Velocity term value.
    pub vel: f32,
    /// End-effector term value.
    pub end_effector: f32,
    /// Root term value.
    pub root: f32,
    /// Centre-of-mass term value.
    pub com: f32,
    /// Weighted sum in [0, 1] (0 when the character has fallen).
    pub total: f32,
    /// The errors inside each exponential, in the same order.
    pub errors: [f32; 5],
}

/// Everything the reward needs that does not change during an episode.
#[derive(Clone, Debug, PartialEq)]
pub struct RewardModel {
    formula: RewardFormula,
    weights: RewardTermValues,
    scales: RewardTermValues,
    joint_weights: Vec<f32>,
    end_effectors: Vec<usize>,
}

impl RewardModel {
    /// The reward of `config` for `character`.
    pub fn new(character: &Character, config: &RewardConfig) -> Result<Self> {
        let joint_weights = match config.formula {
            RewardFormula::Code => character.pose_weights_normalized(),
            RewardFormula::Paper => character
                .joints
                .iter()
                .map(|j| if j.kind == JointKind::Fixed { 0.0 } else { 1.0 })
                .collect(),
        };
        Ok(Self {
            formula: config.formula,
            weights: config.resolved_weights()?,
            scales: config.resolved_scales()?,
            joint_weights,
            end_effectors: character
                .joints
                .iter()
                .enumerate()
                .filter(|(_, j)| j.end_effector)
                .map(|(i, _)| i)
                .collect(),
        })
    }

    /// Term weights (sum 1).
    pub fn weights(&self) -> RewardTermValues {
        self.weights
    }

    /// The reward of `sim` imitating `reference`. `sim_ground_y_m` / `ref_ground_y_m` are the
    /// ground heights each character stands on (the reference's moves with its origin).
    pub fn compute(
        &self,
        character: &Character,
        sim: &CharState,
        reference: &CharState,
        sim_ground_y_m: f32,
        ref_ground_y_m: f32,
    ) -> RewardTerms {
        let mut pose_err = 0.0;
        let mut vel_err = 0.0;
        for (j, joint) in character.joints.iter().enumerate() {
            let w = self.joint_weights[j];
            if w == 0.0 {
                continue;
            }
            let (dq2, dv2) = match joint.kind {
                JointKind::Free => {
                    let a = quat_angle(reference.root_rot() * sim.root_rot().conjugate());
                    let dw = reference.body_ang_vel_rad_per_s[0] - sim.body_ang_vel_rad_per_s[0];
                    (a * a, dw.length_squared())
                }
                JointKind::Spherical => {
                    let a = quat_angle(
                        reference.local_rot(character, j) * sim.local_rot(character, j).conjugate(),
                    );
                    let dw =
                        reference.local_ang_vel(character, j) - sim.local_ang_vel(character, j);
                    (a * a, dw.length_squared())
                }
                JointKind::Revolute => {
                    let a = motion::math::wrap_angle(
                        reference.revolute_angle(character, j) - sim.revolute_angle(character, j),
                    );
                    let axis = character.joints[j].axis;
                    let dw = along_axis(reference.local_ang_vel(character, j), axis)
                        - along_axis(sim.local_ang_vel(character, j), axis);
                    (a * a, dw * dw)
                }
                JointKind::Fixed => (0.0, 0.0),
            };
            pose_err += w * dq2;
            vel_err += w * dv2;
        }

        let ee = |s: &CharState, ground: f32, e: usize| -> Vec3 {
            let root = s.root_pos_m();
            let p = s.joint_pos_m[e];
            let rel = Vec3::new(p.x - root.x, p.y - ground, p.z - root.z);
            heading_rot(s.root_rot()).conjugate() * rel
        };
        let ee_err: f32 = self
            .end_effectors
            .iter()
            .map(|&e| {
                (ee(sim, sim_ground_y_m, e) - ee(reference, ref_ground_y_m, e)).length_squared()
            })
            .sum();

        let (root_err, com_err) = match self.formula {
            RewardFormula::Code => {
                let rs = sim.root_pos_m() - Vec3::new(0.0, sim_ground_y_m, 0.0);
                let rr = reference.root_pos_m() - Vec3::new(0.0, ref_ground_y_m, 0.0);
                let a = quat_angle(reference.root_rot() * sim.root_rot().conjugate());
                let dv = reference.joint_lin_vel_m_per_s[0] - sim.joint_lin_vel_m_per_s[0];
                let dw = reference.body_ang_vel_rad_per_s[0] - sim.body_ang_vel_rad_per_s[0];
                let root_err = (rr - rs).length_squared()
                    + 0.1 * a * a
                    + 0.01 * dv.length_squared()
                    + 0.001 * dw.length_squared();
                let dc = reference.com_vel_m_per_s(character) - sim.com_vel_m_per_s(character);
                (root_err, 0.1 * dc.length_squared())
            }
            RewardFormula::Paper => {
                let dc = (reference.com_m(character) - Vec3::new(0.0, ref_ground_y_m, 0.0))
                    - (sim.com_m(character) - Vec3::new(0.0, sim_ground_y_m, 0.0));
                (0.0, dc.length_squared())
            }
        };

        let s = &self.scales;
        let w = &self.weights;
        let pose = (-s.pose * pose_err).exp();
        let vel = (-s.vel * vel_err).exp();
        let end_effector = (-s.end_effector * ee_err).exp();
        let root = (-s.root * root_err).exp();
        let com = (-s.com * com_err).exp();
        let total = w.pose * pose
            + w.vel * vel
            + w.end_effector * end_effector
            + w.root * root
            + w.com * com;
        RewardTerms {
            pose,
            vel,
            end_effector,
            root,
            com,
            total,
            errors: [pose_err, vel_err, ee_err, root_err, com_err],
        }
    }
}
