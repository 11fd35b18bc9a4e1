//! A flight whose angular momentum is conserved: in the air nothing but gravity acts on a
//! body, and gravity exerts no torque about the centre of mass, so the whole-body angular
//! momentum L about it stays what the take-off gave. A clip estimated from video need not
//! keep it: the study's jump hop, played at gravity's speed, rolls its root sideways by
//! about 6° and back within the flight while its limbs swing, which no body can do in the
//! air. A character started in such a flight (reference state initialisation) inherits the
//! clip's momentum of that instant and keeps it: from some phases it lands rolled over.
//!
//! [`conserve_flight_momentum`] keeps every frame's joint angles and turns the root instead:
//! with L0 the clip's momentum averaged over the flight, the root turns at
//! ω = I⁻¹ (L0 − L_joints), where I is the pose's locked inertia about its centre of mass
//! and L_joints the momentum of the joints' motion alone (the root not turning); ω is
//! integrated frame to frame by Heun's rule. Every frame then has the same L (to the
//! integration's error), and the clip turns through the flight as a body in the air would.

use glam::{Mat3, Quat, Vec3};

use crate::character::Character;
use crate::inertia::{angular_momentum_about_com, body_inertias_kg_m2, locked_inertia_about_com};
use crate::kinematics::Kinematics;
use crate::pose::{Pose, PoseVel};

/// What [`conserve_flight_momentum`] did.
#[derive(Clone, Debug)]
pub struct FlightMomentum {
    /// The momentum every frame keeps (kg·m²/s, world axes): the clip's own, averaged over
    /// the frames `average` names.
    pub l0: Vec3,
    /// The clip's own momentum (kg·m²/s) in each frame, before the root is turned.
    pub before: Vec<Vec3>,
    /// The root's angular velocity (rad/s, world) in each frame after the repair.
    pub root_ang_rad_per_s: Vec<Vec3>,
}

/// Turns the roots of `poses` (consecutive frames at `times_secs`, moving with `vels`) so that
/// each frame's angular momentum about the centre of mass is the clip's average over the
/// frames `average` (a range of indices into `poses`). The first frame keeps its rotation;
/// every frame keeps its joint angles and root position. `vels` are the frames' own
/// velocities (their root angular velocity gives the clip's momentum; their joint rates the
/// joints' motion).
pub fn conserve_flight_momentum(
    character: &Character,
    poses: &mut [Pose],
    vels: &[PoseVel],
    times_secs: &[f64],
    average: std::ops::Range<usize>,
) -> FlightMomentum {
    let n = poses.len();
    debug_assert_eq!(vels.len(), n);
    debug_assert_eq!(times_secs.len(), n);
    let inertias = body_inertias_kg_m2(character);
    let mut k = Kinematics::new(character);
    let before: Vec<Vec3> = poses
        .iter()
        .zip(vels)
        .map(|(p, v)| {
            k.compute_with_vel(character, p, v);
            angular_momentum_about_com(character, &k, &inertias)
        })
        .collect();
    let l0 = mean_over_time(&before, times_secs, average);
    let mut omega = |pose: &Pose, vel: &PoseVel| -> Vec3 {
        let still = PoseVel {
            root_ang_rad_per_s: Vec3::ZERO,
            ..vel.clone()
        };
        k.compute_with_vel(character, pose, &still);
        let l_joints = angular_momentum_about_com(character, &k, &inertias);
        let locked = locked_inertia_about_com(character, &k, &inertias);
        solve(locked, l0 - l_joints)
    };
    let mut root_ang = Vec::with_capacity(n);
    if n > 0 {
        root_ang.push(omega(&poses[0], &vels[0]));
    }
    for i in 1..n {
        let dt = (times_secs[i] - times_secs[i - 1]) as f32;
        let w0 = root_ang[i - 1];
        let prev = poses[i - 1].root_rot;
        let mut trial = poses[i].clone();
        trial.root_rot = turn(prev, w0, dt);
        let w1 = omega(&trial, &vels[i]);
        poses[i].root_rot = turn(prev, 0.5 * (w0 + w1), dt);
        let w = omega(&poses[i], &vels[i]);
        root_ang.push(w);
    }
    FlightMomentum {
        l0,
        before,
        root_ang_rad_per_s: root_ang,
    }
}

/// How far the momenta `momenta` stray from `mean` at most (kg·m²/s): the spread that a
/// flight which keeps its momentum brings to about zero.
pub fn momentum_spread(momenta: &[Vec3], mean: Vec3) -> f32 {
    momenta
        .iter()
        .map(|l| (*l - mean).length())
        .fold(0.0f32, f32::max)
}

/// `q` turned at the world angular velocity `w` for `dt` seconds.
#[expect(
    clippy::disallowed_methods,
    reason = "a product of unit quaternions is never near zero length, and a non-finite `w` \
              (a singular inertia) makes a frame that MotionClip::new refuses; glam's own \
              normalisation keeps the shipped repaired clip bit for bit"
)]
fn turn(q: Quat, w: Vec3, dt: f32) -> Quat {
    (Quat::from_scaled_axis(w * dt) * q).normalize()
}

/// `a⁻¹ b` for a symmetric positive definite `a` (a locked inertia always is).
fn solve(a: Mat3, b: Vec3) -> Vec3 {
    a.inverse() * b
}

/// The trapezoid-rule mean of `values` at `times_secs` over the indices `range` (the value
/// itself for a single index).
fn mean_over_time(values: &[Vec3], times_secs: &[f64], range: std::ops::Range<usize>) -> Vec3 {
    let (a, b) = (range.start, range.end.min(values.len()));
    if b <= a + 1 {
        return values.get(a).copied().unwrap_or(Vec3::ZERO);
    }
    let mut sum = Vec3::ZERO;
    for i in a + 1..b {
        let dt = (times_secs[i] - times_secs[i - 1]) as f32;
        sum += (values[i] + values[i - 1]) * (0.5 * dt);
    }
    sum / (times_secs[b - 1] - times_secs[a]) as f32
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, reason = "test code")]
    use super::*;
    use crate::pose::{JointCoord, JointRate};
    use crate::test_support::humanoid;

    /// Both knees and both elbows swing at `rate` rad/s from angle 0 over `n` frames `dt`
    /// apart; the root never turns (as a clip from video might have it).
    fn swinging(
        c: &Character,
        rate: f32,
        n: usize,
        dt: f64,
    ) -> (Vec<Pose>, Vec<PoseVel>, Vec<f64>) {
        let hinges: Vec<usize> = ["right_knee", "left_knee", "right_elbow", "left_elbow"]
            .iter()
            .map(|name| c.joints.iter().position(|j| j.name == *name).unwrap())
            .collect();
        let mut poses = Vec::new();
        let mut vels = Vec::new();
        let mut times = Vec::new();
        for i in 0..n {
            let t = i as f64 * dt;
            let mut p = Pose::rest(c);
            p.root_pos_m = Vec3::new(0.0, 1.0, 0.0);
            let mut v = PoseVel::zero(c);
            for &j in &hinges {
                p.joints[j] = JointCoord::Angle(-rate * t as f32);
                v.joints[j] = JointRate::Angle(-rate);
            }
            poses.push(p);
            vels.push(v);
            times.push(t);
        }
        (poses, vels, times)
    }

    /// Limbs that swing while the root stays still have a momentum that varies; the repaired
    /// root turns so that the momentum is the clip's mean in every frame, measured afresh
    /// with the repaired root's rate, to within 0.5% of its size.
    #[test]
    fn the_root_turns_against_the_limbs_and_the_momentum_holds() {
        let c = humanoid();
        let (mut poses, vels, times) = swinging(&c, 3.0, 60, 1.0 / 120.0);
        let n = poses.len();
        let out = conserve_flight_momentum(&c, &mut poses, &vels, &times, 0..n);
        let spread = momentum_spread(&out.before, out.l0);
        assert!(
            spread > 0.05 * out.l0.length(),
            "the clip's momentum varies"
        );
        let inertias = body_inertias_kg_m2(&c);
        let mut k = Kinematics::new(&c);
        for i in 0..n {
            let mut v = vels[i].clone();
            v.root_ang_rad_per_s = out.root_ang_rad_per_s[i];
            k.compute_with_vel(&c, &poses[i], &v);
            let l = angular_momentum_about_com(&c, &k, &inertias);
            assert!(
                (l - out.l0).length() <= 5e-3 * out.l0.length(),
                "frame {i}: {l} vs {}",
                out.l0
            );
        }
        // The swing is about z (DeepMimic's hinges), so the root turns about z alone, and
        // by less than the limbs do: the rest of the body is heavier.
        let last = poses[n - 1].root_rot.to_scaled_axis();
        assert!(last.x.abs() < 1e-3 && last.y.abs() < 1e-3, "{last}");
        assert!(
            last.z != 0.0 && last.z.abs() < 3.0 * times[n - 1] as f32,
            "{last}"
        );
    }

    /// A rigid pose (no joint moves) spinning about a principal axis of its inertia already
    /// conserves its momentum: the repair keeps its root's rotations and rate. The humanoid
    /// is mirror-symmetric across its sagittal plane, so its lateral axis (z) is principal.
    #[test]
    fn a_rigid_spin_is_kept() {
        let c = humanoid();
        let w = Vec3::new(0.0, 0.0, 2.0);
        let dt = 1.0 / 120.0;
        let n = 30;
        let mut poses: Vec<Pose> = (0..n)
            .map(|i| {
                let mut p = Pose::rest(&c);
                p.root_pos_m = Vec3::new(0.0, 1.0, 0.0);
                p.root_rot = Quat::from_scaled_axis(w * (i as f64 * dt) as f32);
                p
            })
            .collect();
        let vels: Vec<PoseVel> = (0..n)
            .map(|_| PoseVel {
                root_ang_rad_per_s: w,
                ..PoseVel::zero(&c)
            })
            .collect();
        let times: Vec<f64> = (0..n).map(|i| i as f64 * dt).collect();
        let want: Vec<Quat> = poses.iter().map(|p| p.root_rot).collect();
        let out = conserve_flight_momentum(&c, &mut poses, &vels, &times, 0..n);
        for (p, q) in poses.iter().zip(&want) {
            // The angle from the difference's vector part (f32 `angle_between` goes through
            // acos near 1, whose resolution is 7e-4 rad).
            let d = p.root_rot * q.inverse();
            let angle = 2.0 * d.xyz().length().asin();
            assert!(angle < 1e-5, "{angle} rad from {q}");
        }
        for r in &out.root_ang_rad_per_s {
            assert!((*r - w).length() < 1e-4, "{r}");
        }
    }
}
