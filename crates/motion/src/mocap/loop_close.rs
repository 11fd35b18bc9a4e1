//! Closing a cycle: a clip cut from a take ends near, not at, the pose it starts with, and a
//! wrapping clip jumps at the seam by the difference. The difference is spread over the
//! cycle, growing linearly from none at the first frame to all of it at the last, so that
//! the last frame is the first one again (its horizontal position aside, which is the
//! cycle's displacement):
//!
//! * each revolute angle gains `u · wrap(a_first − a_last)`, at frame `u` of the cycle (0 to
//!   1); each spherical rotation is turned by `slerp(1, q_first · q_last⁻¹, u)` (in its
//!   parent's frame);
//! * the root's heading (its turn about the vertical) likewise, which also turns the root's
//!   horizontal path about the first frame's position, so that the character walks the way
//!   it faces; the root's tilt is left as it is (turning the root tilts the whole body, and
//!   the feet would leave the ground or sink into it), and stays in the seam;
//! * the root height gains `u · (y_first − y_last)`.
//!
//! Frame timing and the loop mode stay as they are.

use glam::{Quat, Vec3};

use crate::clip::MotionClip;
use crate::error::Result;
use crate::math::{heading_rad, quat_angle, wrap_angle};
use crate::pose::{JointCoord, Pose};

/// What the closing changed: the seam it removed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Seam {
    /// The largest joint change at the last frame (rad).
    pub joint_rad: f32,
    /// The root rotation's difference between the last frame and the first (rad).
    pub root_rad: f32,
    /// Its heading part (rad), which the closing removes.
    pub heading_rad: f32,
    /// The root height's change at the last frame (m).
    pub height_m: f32,
}

/// `clip` with its last frame turned into its first (but the horizontal position and the
/// root's tilt), the difference spread linearly over the frames; and the seam it had.
pub fn close_loop(clip: &MotionClip) -> Result<(MotionClip, Seam)> {
    let frames = clip.frames();
    let (first, last) = (&frames[0], &frames[frames.len() - 1]);
    let span = clip.duration_secs();
    let starts = clip.frame_start_secs();
    let root_turn = first.root_rot * last.root_rot.conjugate();
    // The difference of the headings (turning a rotation about the vertical adds to its
    // heading exactly; the heading of `root_turn` would mix in the tilts).
    let heading = wrap_angle(heading_rad(first.root_rot) - heading_rad(last.root_rot));
    let mut seam = Seam {
        joint_rad: 0.0,
        root_rad: quat_angle(root_turn),
        heading_rad: heading,
        height_m: first.root_pos_m.y - last.root_pos_m.y,
    };
    // Per joint: the whole correction at the last frame.
    let corrections: Vec<Correction> = first
        .joints
        .iter()
        .zip(&last.joints)
        .map(|(a, b)| match (*a, *b) {
            (JointCoord::Angle(x), JointCoord::Angle(y)) => Correction::Angle(wrap_angle(x - y)),
            (JointCoord::Rotation(p), JointCoord::Rotation(q)) => {
                Correction::Rotation(p * q.conjugate())
            }
            _ => Correction::None,
        })
        .collect();
    for c in &corrections {
        let size = match *c {
            Correction::Angle(d) => d.abs(),
            Correction::Rotation(d) => quat_angle(d),
            Correction::None => 0.0,
        };
        seam.joint_rad = seam.joint_rad.max(size);
    }
    let origin = first.root_pos_m;
    let closed: Vec<Pose> = frames
        .iter()
        .zip(starts)
        .map(|(pose, &t)| {
            let u = if span > 0.0 { (t / span) as f32 } else { 0.0 };
            let mut out = pose.clone();
            for (coord, c) in out.joints.iter_mut().zip(&corrections) {
                match (coord, *c) {
                    (JointCoord::Angle(a), Correction::Angle(d)) => *a += u * d,
                    (JointCoord::Rotation(q), Correction::Rotation(d)) => {
                        *q = Quat::IDENTITY.slerp(d, u) * *q;
                    }
                    _ => {}
                }
            }
            let turn = Quat::from_rotation_y(u * heading);
            out.root_rot = turn * pose.root_rot;
            let flat = pose.root_pos_m - origin;
            let turned = turn * Vec3::new(flat.x, 0.0, flat.z);
            out.root_pos_m = Vec3::new(
                origin.x + turned.x,
                pose.root_pos_m.y + u * seam.height_m,
                origin.z + turned.z,
            );
            out
        })
        .collect();
    let out = MotionClip::new(
        "closed loop",
        clip.loop_mode(),
        closed,
        clip.frame_dt_secs().to_vec(),
        clip.vel_filter_cutoff_hz(),
    )?;
    Ok((out, seam))
}

#[derive(Clone, Copy)]
enum Correction {
    None,
    Angle(f32),
    Rotation(Quat),
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::clip::LoopMode;

    fn humanoid() -> crate::Character {
        let text = std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../data/characters/humanoid3d.toml"
        ))
        .unwrap_or_default();
        crate::character_toml::parse(&text, "humanoid3d.toml").unwrap_or_else(|e| panic!("{e}"))
    }

    #[test]
    fn the_last_frame_becomes_the_first_and_half_way_gets_half() {
        let c = humanoid();
        let knee = c.joint_index("right_knee").unwrap_or(0);
        let hip = c.joint_index("right_hip").unwrap_or(0);
        // Three frames 0.5 s apart walking +x; the last one 0.2 rad of knee, 0.3 rad of hip
        // about x, 0.1 rad of heading and 2 cm of height away from the first.
        let mut frames = Vec::new();
        for k in 0..3 {
            let mut p = Pose::rest(&c);
            p.root_pos_m = Vec3::new(0.5 * k as f32, 0.9, 0.0);
            frames.push(p);
        }
        frames[2].joints[knee] = JointCoord::Angle(-0.2);
        frames[2].joints[hip] = JointCoord::Rotation(Quat::from_rotation_x(0.3));
        frames[2].root_rot = Quat::from_rotation_y(0.1);
        frames[2].root_pos_m.y = 0.88;
        let clip = MotionClip::new("t", LoopMode::Wrap, frames, vec![0.5, 0.5, 0.5], 0.0)
            .unwrap_or_else(|e| panic!("{e}"));
        let (out, seam) = close_loop(&clip).unwrap_or_else(|e| panic!("{e}"));
        assert!((seam.joint_rad - 0.3).abs() < 1e-5, "{seam:?}");
        assert!((seam.heading_rad + 0.1).abs() < 1e-5, "{seam:?}");
        assert!((seam.height_m - 0.02).abs() < 1e-5, "{seam:?}");
        let f = out.frames();
        // The first frame is untouched; the last one is the first but for where it stands.
        assert_eq!(f[0], clip.frames()[0]);
        assert!(matches!(f[2].joints[knee], JointCoord::Angle(a) if a.abs() < 1e-6));
        let JointCoord::Rotation(q) = f[2].joints[hip] else {
            panic!("not a rotation")
        };
        assert!(quat_angle(q) < 1e-5);
        assert!(quat_angle(f[2].root_rot) < 1e-5, "{}", f[2].root_rot);
        assert!((f[2].root_pos_m.y - 0.9).abs() < 1e-6);
        // Half way: half of each correction (the height rises 1 cm from its own 0.9 m), and
        // the path turned by half the heading.
        assert!(matches!(f[1].joints[knee], JointCoord::Angle(a) if (a - 0.1).abs() < 1e-6));
        assert!((heading_rad(f[1].root_rot) + 0.05).abs() < 1e-5);
        let turned = Quat::from_rotation_y(-0.05) * Vec3::new(0.5, 0.0, 0.0);
        assert!((f[1].root_pos_m - Vec3::new(turned.x, 0.91, turned.z)).length() < 1e-5);
    }
}
