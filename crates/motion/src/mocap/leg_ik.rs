//! Two-bone leg inverse kinematics: a leg of a spherical hip, a revolute knee and a foot joint
//! is bent so that the foot joint's frame reaches a given world position and orientation.
//!
//! The knee angle sets the hip-to-foot distance: with `o_k` the knee's offset in the hip frame,
//! `o_f` the foot joint's offset in the knee frame and `a` the knee's hinge axis,
//! `|o_k + R(a, θ)·o_f|² = |o_k|² + |o_f|² + 2·(c₀ + P·cos θ + Q·sin θ)`, where `o_f = o_∥ + o_⊥`
//! along and across `a`, `c₀ = o_k·o_∥`, `P = o_k·o_⊥` and `Q = o_k·(a × o_⊥)` (Rodrigues), so
//! `θ = φ ± acos(·)` with `φ = atan2(Q, P)`: of the two roots clamped to the knee's limits, the
//! one that reaches the distance, else the one nearer the current angle. The smallest hip rotation then points the leg at the target (the knee keeps
//! its swivel about the hip-to-foot line), and the foot joint's rotation restores the foot's
//! world orientation. A target out of reach leaves the leg as straight (or as bent) as its
//! limits allow, pointing at it.

use glam::Quat;

use crate::character::{Character, JointKind};
use crate::error::{Error, Result};
use crate::kinematics::{Kinematics, foot_joints};
use crate::math::{Transform, quat_try_normalize};
use crate::pose::{JointCoord, Pose};

/// One leg: its hip (spherical), knee (revolute) and foot joint (spherical), by joint index.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Leg {
    /// The hip joint.
    pub hip: usize,
    /// The knee joint.
    pub knee: usize,
    /// The foot joint (the ankle), whose frame the solve places.
    pub foot: usize,
}

/// The legs of `character`: one per foot ([`foot_joints`]), each a spherical hip, a revolute
/// knee and a spherical foot joint. `source` names the character in the error for a leg of
/// another shape.
pub fn legs(character: &Character, source: &str) -> Result<Vec<Leg>> {
    let joints = &character.joints;
    foot_joints(character)
        .into_iter()
        .map(|foot| {
            let knee = joints[foot].parent;
            let hip = knee.and_then(|k| joints[k].parent);
            match (knee, hip) {
                (Some(knee), Some(hip))
                    if joints[foot].kind == JointKind::Spherical
                        && joints[knee].kind == JointKind::Revolute
                        && joints[hip].kind == JointKind::Spherical =>
                {
                    Ok(Leg { hip, knee, foot })
                }
                _ => Err(Error::invalid(
                    source,
                    joints[foot].name.clone(),
                    "expected a leg of a spherical hip, a revolute knee and a spherical foot joint above this foot",
                )),
            }
        })
        .collect()
}

/// Bends `leg` of `pose` so that its foot joint's frame is `target` (world), as the module
/// documentation says. `k` is scratch space.
pub fn place_foot(
    character: &Character,
    k: &mut Kinematics,
    pose: &mut Pose,
    leg: Leg,
    target: &Transform,
) {
    let joints = &character.joints;
    k.compute(character, pose);
    let hip_at = k.world_from_joint[leg.hip].translation;
    let want = target.translation - hip_at;

    // The knee angle whose hip-to-foot distance is |want|.
    let (o_k, o_f, axis) = (
        joints[leg.knee].offset_m,
        joints[leg.foot].offset_m,
        joints[leg.knee].axis,
    );
    let o_par = axis * axis.dot(o_f);
    let o_perp = o_f - o_par;
    let c0 = o_k.dot(o_par);
    let (p, q) = (o_k.dot(o_perp), o_k.dot(axis.cross(o_perp)));
    let r = p.hypot(q);
    if let JointCoord::Angle(theta) = pose.joints[leg.knee]
        && r > 1e-6
    {
        let phi = q.atan2(p);
        let cos =
            ((want.length_squared() - o_k.length_squared() - o_f.length_squared()) / 2.0 - c0) / r;
        let delta = cos.clamp(-1.0, 1.0).acos();
        // The two roots φ ± δ, each taken to within π of the current angle.
        let near =
            |x: f32| x + std::f32::consts::TAU * ((theta - x) / std::f32::consts::TAU).round();
        let limit = |x: f32| match joints[leg.knee].limits_rad.first() {
            Some(&[lo, hi]) => x.clamp(lo, hi),
            None => x,
        };
        // Inside the limits, the root whose distance is nearer |want| (both, when the limits
        // allow both), then the one nearer the current angle.
        let miss =
            |x: f32| (c0 + p * x.cos() + q * x.sin() - (c0 + r * cos.clamp(-1.0, 1.0))).abs();
        let (a, b) = (limit(near(phi + delta)), limit(near(phi - delta)));
        let key = |x: f32| (miss(x) > 1e-6, (x - theta).abs());
        let solved = if key(a) <= key(b) { a } else { b };
        pose.joints[leg.knee] = JointCoord::Angle(solved);
    }

    // The smallest hip rotation that points the leg at the target.
    k.compute(character, pose);
    let now = k.world_from_joint[leg.foot].translation - hip_at;
    if let (Some(from), Some(to)) = (now.try_normalize(), want.try_normalize())
        && let (JointCoord::Rotation(local), Some(parent)) =
            (pose.joints[leg.hip], joints[leg.hip].parent)
    {
        let parent_rot = k.world_from_joint[parent].rotation;
        let turn = Quat::from_rotation_arc(from, to);
        if let Some(q) = quat_try_normalize(parent_rot.conjugate() * turn * parent_rot * local) {
            pose.joints[leg.hip] = JointCoord::Rotation(q);
        }
    }

    // The foot joint's rotation that keeps the foot's world orientation.
    k.compute(character, pose);
    if let JointCoord::Rotation(_) = pose.joints[leg.foot] {
        let knee_rot = k.world_from_joint[leg.knee].rotation;
        if let Some(q) = quat_try_normalize(knee_rot.conjugate() * target.rotation) {
            pose.joints[leg.foot] = JointCoord::Rotation(q);
        }
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, reason = "test code")]
    use glam::{Quat, Vec3};

    use super::*;
    use crate::test_support::humanoid;

    /// Targets made by forward kinematics of a bent leg are reached from the straight rest
    /// leg: the knee comes back to the bent angle (the distance fixes it; the limits pick its
    /// sign), the foot to the target within 1e-5 m and its orientation within 1e-4 rad.
    #[test]
    fn a_leg_reaches_what_forward_kinematics_made() {
        let c = humanoid();
        let legs = legs(&c, "humanoid3d").unwrap();
        assert_eq!(legs.len(), 2);
        let mut k = Kinematics::new(&c);
        for leg in legs {
            let mut bent = Pose::rest(&c);
            bent.root_pos_m = Vec3::new(0.3, 0.7, -0.2);
            bent.root_rot = Quat::from_rotation_y(0.4);
            bent.joints[leg.hip] =
                JointCoord::Rotation(Quat::from_euler(glam::EulerRot::XYZ, 0.2, -0.3, 0.9));
            bent.joints[leg.knee] = JointCoord::Angle(-1.1);
            bent.joints[leg.foot] = JointCoord::Rotation(Quat::from_rotation_z(0.3));
            k.compute(&c, &bent);
            let target = k.world_from_joint[leg.foot];

            let mut pose = Pose::rest(&c);
            pose.root_pos_m = bent.root_pos_m;
            pose.root_rot = bent.root_rot;
            place_foot(&c, &mut k, &mut pose, leg, &target);
            let JointCoord::Angle(knee) = pose.joints[leg.knee] else {
                panic!()
            };
            assert!((knee + 1.1).abs() < 1e-4, "knee {knee}");
            k.compute(&c, &pose);
            let got = k.world_from_joint[leg.foot];
            assert!(got.translation.distance(target.translation) < 1e-5);
            assert!(got.rotation.angle_between(target.rotation) < 1e-4);
        }
    }

    /// A target beyond the leg's length leaves the knee straight (its limit 0) with the leg
    /// pointing at the target.
    #[test]
    fn a_target_out_of_reach_straightens_the_leg_towards_it() {
        let c = humanoid();
        let leg = legs(&c, "humanoid3d").unwrap()[0];
        let mut k = Kinematics::new(&c);
        let mut pose = Pose::rest(&c);
        pose.root_pos_m = Vec3::new(0.0, 1.0, 0.0);
        pose.joints[leg.knee] = JointCoord::Angle(-0.5);
        k.compute(&c, &pose);
        let hip = k.world_from_joint[leg.hip].translation;
        let target = Transform::new(hip + Vec3::new(0.3, -2.0, 0.1), Quat::IDENTITY);
        place_foot(&c, &mut k, &mut pose, leg, &target);
        assert_eq!(pose.joints[leg.knee], JointCoord::Angle(0.0));
        k.compute(&c, &pose);
        let (dir, want) = (
            k.world_from_joint[leg.foot].translation - hip,
            target.translation - hip,
        );
        // The angle between them, from atan2 (acos near 1 is too coarse in f32).
        assert!(dir.cross(want).length().atan2(dir.dot(want)) < 1e-4);
    }
}
