//! The action vector: PD targets for every actuated joint, and its fixed normalisation.
//!
//! Layout (DeepMimic v2018, `sim/CtCtrlUtil.cpp` with `ENABLE_PD_SPHERE_AXIS`), joints in id
//! order, root and fixed joints skipped:
//! - spherical, [`ActionEncoding::AxisAngle`]: 4 numbers (θ, ax, ay, az): the target local
//!   rotation is θ rad about the normalised axis (a zero axis means +z);
//! - spherical, [`ActionEncoding::ExpMap`] (v2021): 3 numbers, the rotation vector, its norm
//!   clamped to 2π;
//! - revolute: 1 number, the target angle (rad).
//!
//! With [`ActionMode::Residual`] the same numbers are composed with the reference pose of the
//! step's end time (spherical `q_ref · q_action`, revolute `θ_ref + a`) and revolute offsets
//! are 0, so the zero normalised action is the clip itself as targets.
//!
//! Normalisation: the policy works in units `a_n = (a − offset) / scale`. With `lo`/`hi` the
//! lowest/highest of the joint's limits (±π when it has none) and `Δ = hi − lo`,
//! `m = (lo + hi)/2`: spherical θ has offset 0 and scale 2Δ, the axis offset (0, 0, 0.2) and
//! scale 1; revolute has offset m and scale 2Δ; exp-map components offset 0, scale π. Bounds
//! (for the policy's bound penalty; actions are not clipped): θ and revolute in
//! [m − 2Δ, m + 2Δ], axis components in [−1, 1], exp-map components in [−2π, 2π].

use std::f32::consts::PI;

use glam::{Quat, Vec3};
use motion::math::{quat_to_rotvec, rotvec_to_quat};
use motion::{Character, JointCoord, JointKind, Pose};

use crate::config::{ActionEncoding, ActionMode};
use crate::pd::JointTarget;

#[derive(Clone, Copy, Debug, PartialEq)]
struct ActionJoint {
    joint: usize,
    kind: JointKind,
    start: usize,
}

/// Size, normalisation and bounds of a character's action vector.
#[derive(Clone, Debug, PartialEq)]
pub struct ActionSpace {
    encoding: ActionEncoding,
    mode: ActionMode,
    joints: Vec<ActionJoint>,
    num_joints: usize,
    /// Per component: `a = offset + scale · a_n`.
    pub offset: Vec<f32>,
    /// Per component scale (see [`ActionSpace::offset`]).
    pub scale: Vec<f32>,
    /// Per component lower bound (physical units).
    pub low: Vec<f32>,
    /// Per component upper bound (physical units).
    pub high: Vec<f32>,
}

fn limit_range(limits: &[[f32; 2]]) -> (f32, f32) {
    let lo = limits.iter().map(|l| l[0]).fold(f32::INFINITY, f32::min);
    let hi = limits
        .iter()
        .map(|l| l[1])
        .fold(f32::NEG_INFINITY, f32::max);
    if lo.is_finite() && hi.is_finite() && lo < hi {
        (lo, hi)
    } else {
        (-PI, PI)
    }
}

impl ActionSpace {
    /// The action space of `character` with `encoding` and `mode`.
    pub fn new(character: &Character, encoding: ActionEncoding, mode: ActionMode) -> Self {
        let mut s = Self {
            encoding,
            mode,
            joints: Vec::new(),
            num_joints: character.num_joints(),
            offset: Vec::new(),
            scale: Vec::new(),
            low: Vec::new(),
            high: Vec::new(),
        };
        for (j, joint) in character.joints.iter().enumerate() {
            let start = s.offset.len();
            let (lo, hi) = limit_range(&joint.limits_rad);
            let (m, d) = (0.5 * (lo + hi), hi - lo);
            let mut push = |offset: f32, scale: f32, low: f32, high: f32| {
                s.offset.push(offset);
                s.scale.push(scale);
                s.low.push(low);
                s.high.push(high);
            };
            match (joint.kind, encoding) {
                (JointKind::Spherical, ActionEncoding::AxisAngle) => {
                    push(0.0, 2.0 * d, m - 2.0 * d, m + 2.0 * d);
                    push(0.0, 1.0, -1.0, 1.0);
                    push(0.0, 1.0, -1.0, 1.0);
                    push(0.2, 1.0, -1.0, 1.0);
                }
                (JointKind::Spherical, ActionEncoding::ExpMap) => {
                    for _ in 0..3 {
                        push(0.0, PI, -2.0 * PI, 2.0 * PI);
                    }
                }
                (JointKind::Revolute, _) => {
                    let centre = match mode {
                        ActionMode::Absolute => m,
                        ActionMode::Residual => 0.0,
                    };
                    push(centre, 2.0 * d, centre - 2.0 * d, centre + 2.0 * d);
                }
                _ => continue,
            }
            s.joints.push(ActionJoint {
                joint: j,
                kind: joint.kind,
                start,
            });
        }
        s
    }

    /// Number of action components (36 for humanoid3d axis-angle, 28 exp-map).
    pub fn dim(&self) -> usize {
        self.offset.len()
    }

    /// The encoding.
    pub fn encoding(&self) -> ActionEncoding {
        self.encoding
    }

    /// Absolute or residual targets.
    pub fn mode(&self) -> ActionMode {
        self.mode
    }

    /// Physical action from normalised units.
    pub fn denormalize(&self, normalized: &[f32], out: &mut [f32]) {
        for (i, (o, n)) in out.iter_mut().zip(normalized).enumerate() {
            *o = self.offset[i] + self.scale[i] * n;
        }
    }

    /// Normalised units from a physical action.
    pub fn normalize(&self, action: &[f32], out: &mut [f32]) {
        for (i, (o, a)) in out.iter_mut().zip(action).enumerate() {
            *o = (a - self.offset[i]) / self.scale[i];
        }
    }

    /// PD targets (one per joint) from a physical action of length [`ActionSpace::dim`]:
    /// the action itself ([`ActionMode::Absolute`]) or composed with `reference`, the pose
    /// of the step's end time ([`ActionMode::Residual`]).
    pub fn decode_with_reference(
        &self,
        action: &[f32],
        reference: &Pose,
        targets: &mut Vec<JointTarget>,
    ) {
        self.decode(action, targets);
        if self.mode == ActionMode::Absolute {
            return;
        }
        for aj in &self.joints {
            let t = &mut targets[aj.joint];
            *t = match (*t, reference.joints[aj.joint]) {
                (JointTarget::Rotation(q), JointCoord::Rotation(r)) => {
                    JointTarget::Rotation(motion::math::quat_try_normalize(r * q).unwrap_or(r))
                }
                (JointTarget::Angle(a), JointCoord::Angle(r)) => JointTarget::Angle(r + a),
                (other, _) => other,
            };
        }
    }

    /// PD targets (one per joint) from a physical action of length [`ActionSpace::dim`],
    /// read as absolute targets whatever the mode (see
    /// [`ActionSpace::decode_with_reference`]).
    pub fn decode(&self, action: &[f32], targets: &mut Vec<JointTarget>) {
        targets.clear();
        targets.resize(self.num_joints, JointTarget::None);
        for aj in &self.joints {
            let a = &action[aj.start..];
            targets[aj.joint] = match (aj.kind, self.encoding) {
                (JointKind::Spherical, ActionEncoding::AxisAngle) => {
                    let axis = Vec3::new(a[1], a[2], a[3])
                        .try_normalize()
                        .unwrap_or(Vec3::Z);
                    let theta = if a[0].is_finite() { a[0] } else { 0.0 };
                    JointTarget::Rotation(Quat::from_axis_angle(axis, theta))
                }
                (JointKind::Spherical, ActionEncoding::ExpMap) => {
                    let mut v = Vec3::new(a[0], a[1], a[2]);
                    if !v.is_finite() {
                        v = Vec3::ZERO;
                    }
                    let n = v.length();
                    if n > 2.0 * PI {
                        v *= 2.0 * PI / n;
                    }
                    JointTarget::Rotation(rotvec_to_quat(v))
                }
                (JointKind::Revolute, _) => {
                    JointTarget::Angle(if a[0].is_finite() { a[0] } else { 0.0 })
                }
                _ => JointTarget::None,
            };
        }
    }

    /// The physical action whose targets are `pose`'s joint coordinates (the clip as targets).
    pub fn encode_pose(&self, pose: &Pose, out: &mut [f32]) {
        for aj in &self.joints {
            let o = &mut out[aj.start..];
            match (pose.joints[aj.joint], self.encoding) {
                (JointCoord::Rotation(q), ActionEncoding::AxisAngle) => {
                    let v = quat_to_rotvec(q);
                    let theta = v.length();
                    let axis = if theta > 1e-8 { v / theta } else { Vec3::Z };
                    o[0] = theta;
                    o[1] = axis.x;
                    o[2] = axis.y;
                    o[3] = axis.z;
                }
                (JointCoord::Rotation(q), ActionEncoding::ExpMap) => {
                    let v = quat_to_rotvec(q);
                    o[0] = v.x;
                    o[1] = v.y;
                    o[2] = v.z;
                }
                (JointCoord::Angle(a), _) => o[0] = a,
                _ => {}
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::test_support::humanoid;

    #[test]
    #[allow(
        clippy::approx_constant,
        reason = "6.28 is the spec table's 2·(0 − (−3.14)), not τ"
    )]
    fn humanoid_dimensions_and_spec_table() {
        let c = humanoid();
        let a = ActionSpace::new(&c, ActionEncoding::AxisAngle, ActionMode::Absolute);
        assert_eq!(a.dim(), 36);
        assert_eq!(
            ActionSpace::new(&c, ActionEncoding::ExpMap, ActionMode::Absolute).dim(),
            28
        );
        // docs/DEEPMIMIC.md §5: chest σ 4.8, bounds ±4.8; hips σ 8.28, [−7.78, 8.78];
        // knees μ −1.57, σ 6.28, [−7.85, 4.71]. Component order: chest 0..4, neck 4..8,
        // right_hip 8..12, right_knee 12.
        let close = |x: f32, y: f32| (x - y).abs() < 1e-3;
        assert!(close(a.scale[0], 4.8) && close(a.low[0], -4.8) && close(a.high[0], 4.8));
        assert!(close(a.offset[3], 0.2));
        assert!(close(a.scale[8], 8.28) && close(a.low[8], -7.78) && close(a.high[8], 8.78));
        assert!(close(a.offset[12], -1.57) && close(a.scale[12], 6.28));
        assert!(close(a.low[12], -7.85) && close(a.high[12], 4.71));
        // A zero network output gives θ = 0 and knees at −1.57 (spec §4.3 note).
        let mut phys = vec![0.0; 36];
        a.denormalize(&[0.0; 36], &mut phys);
        let mut t = Vec::new();
        a.decode(&phys, &mut t);
        assert_eq!(t[1], JointTarget::Rotation(Quat::IDENTITY));
        assert_eq!(t[4], JointTarget::Angle(-1.57));
    }

    #[test]
    fn encode_decode_round_trip() {
        let c = humanoid();
        for enc in [ActionEncoding::AxisAngle, ActionEncoding::ExpMap] {
            let a = ActionSpace::new(&c, enc, ActionMode::Absolute);
            let mut pose = Pose::rest(&c);
            pose.joints[1] =
                JointCoord::Rotation(Quat::from_rotation_y(0.4) * Quat::from_rotation_x(-0.3));
            pose.joints[4] = JointCoord::Angle(-0.9);
            let mut act = vec![0.0; a.dim()];
            a.encode_pose(&pose, &mut act);
            let mut t = Vec::new();
            a.decode(&act, &mut t);
            match (t[1], pose.joints[1]) {
                (JointTarget::Rotation(q), JointCoord::Rotation(p)) => {
                    assert!(motion::math::quat_angle(q * p.conjugate()) < 1e-5);
                }
                other => panic!("{other:?}"),
            }
            assert_eq!(t[4], JointTarget::Angle(-0.9));
        }
    }

    #[test]
    #[allow(
        clippy::approx_constant,
        reason = "6.28 is the knee's 2·(0 − (−3.14)), not τ"
    )]
    fn residual_zero_action_is_the_reference() {
        // Hand-worked: the zero normalised action decodes to θ = 0 (identity) and revolute 0,
        // so the composed targets are the reference's own joint coordinates.
        let c = humanoid();
        let a = ActionSpace::new(&c, ActionEncoding::AxisAngle, ActionMode::Residual);
        assert_eq!(a.offset[12], 0.0);
        assert!((a.low[12] + 6.28).abs() < 1e-3 && (a.high[12] - 6.28).abs() < 1e-3);
        let mut reference = Pose::rest(&c);
        let r = Quat::from_rotation_y(0.4) * Quat::from_rotation_x(-0.3);
        reference.joints[1] = JointCoord::Rotation(r);
        reference.joints[4] = JointCoord::Angle(-0.9);
        let mut phys = vec![0.0; a.dim()];
        a.denormalize(&vec![0.0; a.dim()], &mut phys);
        let mut t = Vec::new();
        a.decode_with_reference(&phys, &reference, &mut t);
        match t[1] {
            JointTarget::Rotation(q) => assert!(motion::math::quat_angle(q * r.conjugate()) < 1e-6),
            other => panic!("{other:?}"),
        }
        assert_eq!(t[4], JointTarget::Angle(-0.9));
        // A knee action of +0.3 rad on top of the reference: −0.9 + 0.3 = −0.6.
        phys[12] = 0.3;
        // θ = 0.5 rad about x on the chest: target r · R_x(0.5).
        phys[0] = 0.5;
        phys[1] = 1.0;
        phys[2] = 0.0;
        phys[3] = 0.0;
        a.decode_with_reference(&phys, &reference, &mut t);
        assert!(matches!(t[4], JointTarget::Angle(x) if (x + 0.6).abs() < 1e-6));
        match t[1] {
            JointTarget::Rotation(q) => {
                let want = r * Quat::from_rotation_x(0.5);
                assert!(motion::math::quat_angle(q * want.conjugate()) < 1e-6);
            }
            other => panic!("{other:?}"),
        }
        // Absolute mode ignores the reference.
        let abs = ActionSpace::new(&c, ActionEncoding::AxisAngle, ActionMode::Absolute);
        abs.decode_with_reference(&phys, &reference, &mut t);
        assert_eq!(t[4], JointTarget::Angle(0.3));
    }
}
