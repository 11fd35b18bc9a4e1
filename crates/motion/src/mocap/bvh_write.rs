//! BVH writer: a character's poses as a Biovision hierarchy that DCC tools (Blender,
//! MotionBuilder, game engines) and our own reader ([`crate::mocap::bvh`]) read.
//!
//! Layout, fixed and documented here once:
//! - One BVH joint per character joint, same names, same tree; `OFFSET` = the joint's offset
//!   from its parent in the chosen units; the root's offset is zero.
//! - The root has 6 channels `Xposition Yposition Zposition Zrotation Yrotation Xrotation`,
//!   every other joint 3 channels `Zrotation Yrotation Xrotation`: `R = Rz · Ry · Rx`, angles
//!   in degrees. Revolute joints turn about their local z only (so only `Zrotation` moves);
//!   fixed joints keep 3 channels at zero (some readers reject `CHANNELS 0`).
//! - A joint without children ends in an `End Site` at twice its body's centre offset: the
//!   far end of a segment whose centre of mass sits in its middle ([`SHORT_BONE_M`] along
//!   its parent's bone for a body centred on its joint).
//! - Axes are the character's own: y up, the character starting towards +x, +z its right
//!   (no axis change on the way out; `import-bvh --up y` reads them back as they are).
//! - Euler angles are unwrapped frame to frame (no 360° jumps), so curves stay smooth in an
//!   animation editor.

use std::fmt::Write as _;
use std::path::Path;

use glam::Quat;

use crate::character::Character;
use crate::error::{Error, Result};
use crate::pose::Pose;

/// Length unit of a written BVH.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BvhUnits {
    /// Metres (the character's own unit; Blender's default).
    Metres,
    /// Centimetres (what MotionBuilder, Maya and Unreal expect).
    Centimetres,
}

impl BvhUnits {
    /// File units per metre.
    pub fn per_metre(self) -> f32 {
        match self {
            Self::Metres => 1.0,
            Self::Centimetres => 100.0,
        }
    }
}

/// Length (m) of the End Site of a leaf whose body is centred on its joint.
pub const SHORT_BONE_M: f32 = 0.05;

/// Channel names of the root and of every other joint, in file order.
pub const ROOT_CHANNELS: &str = "Xposition Yposition Zposition Zrotation Yrotation Xrotation";
/// See [`ROOT_CHANNELS`].
pub const JOINT_CHANNELS: &str = "Zrotation Yrotation Xrotation";

/// A length in file units with 1 µm resolution, trailing zeros trimmed (`-42.1546`, `0`).
fn length(v_m: f32, per_m: f32) -> String {
    let decimals = if per_m >= 100.0 { 4 } else { 6 };
    let text = format!("{:.*}", decimals, f64::from(v_m) * f64::from(per_m));
    let text = text.trim_end_matches('0').trim_end_matches('.');
    match text {
        "-0" | "" => "0".to_owned(),
        t => t.to_owned(),
    }
}

/// A vector of lengths, space-separated.
fn lengths(v_m: glam::Vec3, per_m: f32) -> String {
    format!(
        "{} {} {}",
        length(v_m.x, per_m),
        length(v_m.y, per_m),
        length(v_m.z, per_m)
    )
}

/// `q` as intrinsic Z-Y-X Euler angles in degrees, `(z, y, x)` with `q = Rz · Ry · Rx`,
/// computed in f64 from the rotation matrix (`R20 = -sin y`, `R10 / R00 = tan z`,
/// `R21 / R22 = tan x`; at gimbal lock, |sin y| = 1, x = 0); after the first frame, of the
/// two angle sets of the rotation the one nearer `previous`, unwrapped to it.
fn euler_zyx_deg(q: Quat, previous: Option<[f64; 3]>) -> [f64; 3] {
    let (x, y, z, w) = (
        f64::from(q.x),
        f64::from(q.y),
        f64::from(q.z),
        f64::from(q.w),
    );
    let n = (x * x + y * y + z * z + w * w).sqrt();
    let (x, y, z, w) = if n > 0.0 {
        (x / n, y / n, z / n, w / n)
    } else {
        (0.0, 0.0, 0.0, 1.0)
    };
    let r00 = 1.0 - 2.0 * (y * y + z * z);
    let r01 = 2.0 * (x * y - z * w);
    let r10 = 2.0 * (x * y + z * w);
    let r11 = 1.0 - 2.0 * (x * x + z * z);
    let r20 = 2.0 * (x * z - y * w);
    let r21 = 2.0 * (y * z + x * w);
    let r22 = 1.0 - 2.0 * (x * x + y * y);
    let ry = (-r20).clamp(-1.0, 1.0).asin();
    let (rz, rx) = if r20.abs() < 1.0 - 1e-12 {
        (r10.atan2(r00), r21.atan2(r22))
    } else {
        ((-r01).atan2(r11), 0.0)
    };
    let principal = [rz.to_degrees(), ry.to_degrees(), rx.to_degrees()];
    let Some(prev) = previous else {
        return principal;
    };
    // The same rotation's other set of Z-Y-X angles: (z + 180°, 180° - y, x + 180°). With y
    // up the middle angle is the heading, which the principal set keeps within ±90°: past
    // that, a turning character would jump by 180° between frames. Each set is unwrapped to
    // within 180° of the previous frame, and the nearer set is written.
    let other = [
        principal[0] + 180.0,
        180.0 - principal[1],
        principal[2] + 180.0,
    ];
    let unwrap = |mut a: [f64; 3]| {
        for (x, p) in a.iter_mut().zip(prev) {
            *x += 360.0 * ((p - *x) / 360.0).round();
        }
        a
    };
    let distance = |a: &[f64; 3]| a.iter().zip(prev).map(|(x, p)| (x - p).abs()).sum::<f64>();
    let (a, b) = (unwrap(principal), unwrap(other));
    if distance(&b) < distance(&a) { b } else { a }
}

fn write_joint(
    s: &mut String,
    character: &Character,
    children: &[Vec<usize>],
    j: usize,
    depth: usize,
    scale: f32,
) {
    let pad = "  ".repeat(depth);
    let joint = &character.joints[j];
    if joint.parent.is_none() {
        let _ = writeln!(s, "{pad}ROOT {}", joint.name);
        let _ = writeln!(s, "{pad}{{");
        let _ = writeln!(s, "{pad}  OFFSET 0 0 0");
        let _ = writeln!(s, "{pad}  CHANNELS 6 {ROOT_CHANNELS}");
    } else {
        let _ = writeln!(s, "{pad}JOINT {}", joint.name);
        let _ = writeln!(s, "{pad}{{");
        let _ = writeln!(s, "{pad}  OFFSET {}", lengths(joint.offset_m, scale));
        let _ = writeln!(s, "{pad}  CHANNELS 3 {JOINT_CHANNELS}");
    }
    if children[j].is_empty() {
        // A body centred on its joint (the humanoid's hands) still gets a short bone,
        // continuing its parent's: a zero-length End Site hides the joint in some viewers.
        let b = character.bodies[j].offset_m;
        let end_m = if b.length_squared() > 1e-12 {
            2.0 * b
        } else {
            joint.offset_m.normalize_or_zero() * SHORT_BONE_M
        };
        let _ = writeln!(s, "{pad}  End Site");
        let _ = writeln!(s, "{pad}  {{");
        let _ = writeln!(s, "{pad}    OFFSET {}", lengths(end_m, scale));
        let _ = writeln!(s, "{pad}  }}");
    }
    for &c in &children[j] {
        write_joint(s, character, children, c, depth + 1, scale);
    }
    let _ = writeln!(s, "{pad}}}");
}

/// The joints in the order the hierarchy lists them (depth first, children in joint order):
/// the order of the channels in each frame line.
pub fn file_order(character: &Character) -> Vec<usize> {
    fn visit(children: &[Vec<usize>], j: usize, out: &mut Vec<usize>) {
        out.push(j);
        for &c in &children[j] {
            visit(children, c, out);
        }
    }
    let children = character.children();
    let mut out = Vec::with_capacity(character.num_joints());
    visit(&children, 0, &mut out);
    out
}

/// `poses` of `character`, one every `frame_time_secs`, as BVH text in `units`.
///
/// # Errors
/// No poses, a frame time that is not positive and finite, or a pose of another character.
pub fn bvh_string(
    character: &Character,
    poses: &[Pose],
    frame_time_secs: f64,
    units: BvhUnits,
) -> Result<String> {
    build(character, poses, frame_time_secs, units, "BVH export")
}

fn build(
    character: &Character,
    poses: &[Pose],
    frame_time_secs: f64,
    units: BvhUnits,
    src: &str,
) -> Result<String> {
    if poses.is_empty() {
        return Err(Error::invalid(src, "frames", "no poses to write"));
    }
    if !(frame_time_secs > 0.0 && frame_time_secs.is_finite()) {
        return Err(Error::invalid(
            src,
            "frame time",
            format!("expected a positive number of seconds, found {frame_time_secs}"),
        ));
    }
    if let Some((i, p)) = poses
        .iter()
        .enumerate()
        .find(|(_, p)| p.joints.len() != character.num_joints())
    {
        return Err(Error::invalid(
            src,
            format!("frame {i}"),
            format!(
                "a pose of {} joints; the character has {}",
                p.joints.len(),
                character.num_joints()
            ),
        ));
    }
    let scale = units.per_metre();
    let children = character.children();
    let order = file_order(character);
    let mut s = String::from("HIERARCHY\n");
    write_joint(&mut s, character, &children, 0, 0, scale);
    let _ = writeln!(
        s,
        "MOTION\nFrames: {}\nFrame Time: {frame_time_secs}",
        poses.len()
    );
    let mut previous: Vec<Option<[f64; 3]>> = vec![None; character.num_joints()];
    for pose in poses {
        s.push_str(&lengths(pose.root_pos_m, scale));
        for &j in &order {
            let q = if j == 0 {
                pose.root_rot
            } else {
                pose.joints[j].local_rot(character.joints[j].axis)
            };
            let a = euler_zyx_deg(q, previous[j]);
            previous[j] = Some(a);
            // 1e-6 degree is far below what f32 angles resolve.
            let _ = write!(s, " {:.6} {:.6} {:.6}", a[0], a[1], a[2]);
        }
        s.push('\n');
    }
    Ok(s)
}

/// Writes [`bvh_string`] to `path` atomically.
///
/// # Errors
/// As [`bvh_string`], or the file cannot be written.
pub fn save_bvh(
    path: &Path,
    character: &Character,
    poses: &[Pose],
    frame_time_secs: f64,
    units: BvhUnits,
) -> Result<()> {
    let text = build(
        character,
        poses,
        frame_time_secs,
        units,
        &path.display().to_string(),
    )?;
    Ok(atomic_write::write(path, text.as_bytes())?)
}

#[cfg(test)]
mod tests {
    use glam::Vec3;

    use super::*;
    use crate::kinematics::Kinematics;
    use crate::mocap::bvh::Bvh;
    use crate::pose::JointCoord;
    use crate::test_support::humanoid;

    #[test]
    fn euler_angles_compose_back_and_unwrap() {
        // Rz(30°)·Ry(-40°)·Rx(170°) by hand: the angles come back as given.
        let q = Quat::from_rotation_z(30f32.to_radians())
            * Quat::from_rotation_y((-40f32).to_radians())
            * Quat::from_rotation_x(170f32.to_radians());
        let a = euler_zyx_deg(q, None);
        for (got, want) in a.iter().zip([30.0, -40.0, 170.0]) {
            assert!((got - want).abs() < 1e-4, "{a:?}");
        }
        // Gimbal lock: 90° about y with 25° about z (x folds into z there).
        let q =
            Quat::from_rotation_z(25f32.to_radians()) * Quat::from_rotation_y(90f32.to_radians());
        let a = euler_zyx_deg(q, None);
        let back = Quat::from_rotation_z((a[0] as f32).to_radians())
            * Quat::from_rotation_y((a[1] as f32).to_radians())
            * Quat::from_rotation_x((a[2] as f32).to_radians());
        assert!(back.angle_between(q) < 1e-3, "{a:?}");
        // Just past 180° about x the principal value jumps to -179°; after 179° it is
        // unwrapped to 181°.
        let q = Quat::from_rotation_x(181f32.to_radians());
        let a = euler_zyx_deg(q, Some([0.0, 0.0, 179.0]));
        assert!((a[2] - 181.0).abs() < 1e-3, "{a:?}");
        // A character turning about y (the middle angle) past 90°: 89°, 91°, ..., 269°
        // come out as themselves (no jump to the other angle set), and compose back.
        let mut prev = None;
        for k in 0..=90 {
            let heading = 89.0 + 2.0 * f64::from(k);
            let q = Quat::from_rotation_y((heading as f32).to_radians());
            let a = euler_zyx_deg(q, prev);
            if prev.is_some() {
                assert!(
                    (a[1] - heading).abs() < 1e-3 && a[0].abs() < 1e-3 && a[2].abs() < 1e-3,
                    "{heading}: {a:?}"
                );
            }
            prev = Some(a);
        }
    }

    #[test]
    fn written_bvh_reads_back_with_the_characters_kinematics() {
        let c = humanoid();
        let mut pose = Pose::rest(&c);
        pose.root_pos_m = Vec3::new(0.3, 0.9, -0.2);
        pose.root_rot = Quat::from_rotation_y(0.7) * Quat::from_rotation_x(0.2);
        for (j, coord) in pose.joints.iter_mut().enumerate() {
            let t = j as f32 * 0.37;
            *coord = match *coord {
                JointCoord::Rotation(_) => JointCoord::Rotation(
                    Quat::from_rotation_z(t)
                        * Quat::from_rotation_y(-0.5 * t)
                        * Quat::from_rotation_x(0.3),
                ),
                JointCoord::Angle(_) => JointCoord::Angle(-0.4 - 0.1 * t),
                JointCoord::None => JointCoord::None,
            };
        }
        for units in [BvhUnits::Metres, BvhUnits::Centimetres] {
            let text = bvh_string(&c, &[pose.clone(), Pose::rest(&c)], 1.0 / 30.0, units).unwrap();
            let bvh = Bvh::parse(&text, "exported").unwrap();
            assert_eq!(bvh.joints.len(), c.num_joints());
            assert_eq!(bvh.frames.len(), 2);
            let mut world = Vec::new();
            bvh.world_transforms(0, &mut world);
            let mut k = Kinematics::new(&c);
            k.compute(&c, &pose);
            for (j, joint) in c.joints.iter().enumerate() {
                let b = bvh.joint_index(&joint.name).unwrap();
                let got = world[b].translation / units.per_metre();
                let want = k.world_from_joint[j].translation;
                assert!(
                    got.distance(want) < 1e-5,
                    "{} {units:?}: {got} vs {want}",
                    joint.name
                );
                // Half the angle between the rotations (f32 `angle_between` resolves only
                // about 5e-4 rad near zero).
                let d = world[b].rotation.conjugate() * k.world_from_joint[j].rotation;
                assert!(
                    d.xyz().length() < 1e-5,
                    "{} {units:?}: rotation off by {d}",
                    joint.name
                );
            }
        }
    }

    #[test]
    fn lengths_have_micrometre_resolution() {
        assert_eq!(length(-0.421546, 100.0), "-42.1546");
        assert_eq!(length(0.236151, 1.0), "0.236151");
        assert_eq!(length(0.0, 100.0), "0");
        assert_eq!(length(-1e-9, 1.0), "0");
        assert_eq!(length(2.5, 100.0), "250");
    }

    #[test]
    fn bad_input_is_an_error() {
        let c = humanoid();
        assert!(bvh_string(&c, &[], 0.1, BvhUnits::Metres).is_err());
        let err = bvh_string(&c, &[Pose::rest(&c)], 0.0, BvhUnits::Metres).unwrap_err();
        assert!(err.to_string().contains("frame time"), "{err}");
    }
}
