//! Left/right mirroring of poses and clips about the character's sagittal (x–y) plane.
//!
//! Reflecting z → −z maps a position (x, y, z) to (x, y, −z) and a rotation with vector part
//! (x, y, z) to one with (−x, −y, z) (rotations are pseudovectors). Revolute joints turn about
//! z, so their angles are unchanged. The joints of each declared pair swap their coordinates.

use glam::{Quat, Vec3};

use crate::character::Character;
use crate::clip::MotionClip;
use crate::error::{Error, Result};
use crate::pose::{JointCoord, Pose};

fn mirror_quat(q: Quat) -> Quat {
    Quat::from_xyzw(-q.x, -q.y, q.z, q.w)
}

fn mirror_coord(c: JointCoord) -> JointCoord {
    match c {
        JointCoord::Rotation(q) => JointCoord::Rotation(mirror_quat(q)),
        other => other,
    }
}

/// Checks that the character is left/right symmetric for its declared pairs: the two joints of
/// each pair have mirrored offsets and bodies (to 0.1 mm).
pub fn check_symmetric(character: &Character) -> Result<()> {
    if character.mirror_pairs.is_empty() {
        return Err(Error::invalid(
            &character.name,
            "mirror_pairs",
            "the character declares no left/right joint pairs",
        ));
    }
    let flip = |v: Vec3| Vec3::new(v.x, v.y, -v.z);
    for &(r, l) in &character.mirror_pairs {
        let (jr, jl) = (&character.joints[r], &character.joints[l]);
        let (br, bl) = (&character.bodies[r], &character.bodies[l]);
        if (flip(jr.offset_m) - jl.offset_m).length() > 1e-4
            || (flip(br.offset_m) - bl.offset_m).length() > 1e-4
        {
            return Err(Error::invalid(
                &character.name,
                format!("mirror pair ({}, {})", jr.name, jl.name),
                "the two joints are not mirror images (offsets differ beyond 0.1 mm)",
            ));
        }
    }
    Ok(())
}

/// The mirror image of `pose`.
pub fn mirror_pose(character: &Character, pose: &Pose) -> Pose {
    let mut joints: Vec<JointCoord> = pose.joints.iter().copied().map(mirror_coord).collect();
    for &(r, l) in &character.mirror_pairs {
        joints.swap(r, l);
    }
    Pose {
        root_pos_m: Vec3::new(pose.root_pos_m.x, pose.root_pos_m.y, -pose.root_pos_m.z),
        root_rot: mirror_quat(pose.root_rot),
        joints,
    }
}

/// The mirror image of a clip (same timing); velocities are recomputed from the mirrored frames.
pub fn mirror_clip(character: &Character, clip: &MotionClip) -> Result<MotionClip> {
    check_symmetric(character)?;
    clip.check_layout(character)?;
    let frames = clip
        .frames()
        .iter()
        .map(|p| mirror_pose(character, p))
        .collect();
    clip.with_frames("mirrored clip", frames)
}
