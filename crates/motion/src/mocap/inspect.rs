//! Measurements of a clip on its character: loop closure, foot contact and penetration, joint
//! speeds. Used by `trainer inspect-motion` and by the retarget quality report.

use std::fmt;

use glam::Vec3;

use crate::character::Character;
use crate::clip::{LoopMode, MotionClip};
use crate::error::Result;
use crate::kinematics::Kinematics;
use crate::math::quat_angle;
use crate::pose::{JointCoord, JointRate};

/// A foot counts as in contact when its lowest point is below this height (m) …
pub const CONTACT_HEIGHT_M: f32 = 0.05;
/// … and its body centre moves slower than this (m/s).
pub const CONTACT_SPEED_M_PER_S: f32 = 1.0;
/// A clip is not a complete cycle when some joint (or the root rotation) jumps from the last
/// frame to the first by more than this many of its own largest frame-to-frame steps …
pub const CYCLE_JUMP_STEPS: f32 = 8.0;
/// … and by more than this angle (rad), so that nearly static joints do not count …
pub const CYCLE_MIN_JUMP_RAD: f32 = 0.175;
/// … or when the root height jumps by more than this (m).
pub const CYCLE_ROOT_HEIGHT_JUMP_M: f32 = 0.05;

/// How well the end of a clip joins its start.
#[derive(Clone, Debug, PartialEq)]
pub struct LoopClosure {
    /// Mean over actuated joints of the rotation from the last frame to the first (rad).
    pub pose_jump_mean_rad: f32,
    /// Largest such rotation (rad) and its joint.
    pub pose_jump_max_rad: f32,
    /// Joint with the largest jump.
    pub pose_jump_max_joint: String,
    /// Root rotation jump (rad).
    pub root_rot_jump_rad: f32,
    /// |root height last − first| (m).
    pub root_height_jump_m: f32,
    /// Largest jump measured in that joint's own largest frame-to-frame step (the root rotation
    /// counts as a joint here), among jumps above [`CYCLE_MIN_JUMP_RAD`]; 0 when there are none.
    pub jump_in_steps: f32,
    /// Joint of [`LoopClosure::jump_in_steps`].
    pub jump_in_steps_joint: String,
    /// Mean over actuated joints of |ω_last − ω_first| (rad/s).
    pub vel_jump_mean_rad_per_s: f32,
    /// |root linear velocity last − first| (m/s).
    pub root_vel_jump_m_per_s: f32,
}

impl LoopClosure {
    /// Whether the clip closes into a complete cycle (see the thresholds above).
    pub fn is_complete_cycle(&self) -> bool {
        self.jump_in_steps <= CYCLE_JUMP_STEPS
            && self.root_height_jump_m <= CYCLE_ROOT_HEIGHT_JUMP_M
    }
}

/// Measures the jump from the last frame to the first.
pub fn loop_closure(character: &Character, clip: &MotionClip) -> Result<LoopClosure> {
    clip.check_layout(character)?;
    let frames = clip.frames();
    let (a, b) = (&frames[frames.len() - 1], &frames[0]);
    let vels = clip.frame_vels();
    let (va, vb) = (&vels[vels.len() - 1], &vels[0]);
    let mut jumps = Vec::new();
    let mut vjumps = Vec::new();
    let mut best = (0.0_f32, String::new());
    for (j, joint) in character.joints.iter().enumerate() {
        let jump = match (a.joints[j], b.joints[j]) {
            (JointCoord::Rotation(x), JointCoord::Rotation(y)) => quat_angle(x.conjugate() * y),
            (JointCoord::Angle(x), JointCoord::Angle(y)) => (y - x).abs(),
            _ => continue,
        };
        if jump > best.0 {
            best = (jump, joint.name.clone());
        }
        jumps.push(jump);
        let dv = match (va.joints[j], vb.joints[j]) {
            (JointRate::Angular(x), JointRate::Angular(y)) => (y - x).length(),
            (JointRate::Angle(x), JointRate::Angle(y)) => (y - x).abs(),
            _ => 0.0,
        };
        vjumps.push(dv);
    }
    // The jump of each joint in units of its largest frame-to-frame step.
    let step_angle = |x: &JointCoord, y: &JointCoord| match (*x, *y) {
        (JointCoord::Rotation(p), JointCoord::Rotation(q)) => quat_angle(p.conjugate() * q),
        (JointCoord::Angle(p), JointCoord::Angle(q)) => (q - p).abs(),
        _ => 0.0,
    };
    let mut steps = (0.0_f32, String::new());
    let root_step = frames
        .windows(2)
        .map(|w| quat_angle(w[0].root_rot.conjugate() * w[1].root_rot))
        .fold(0.0, f32::max);
    let root_jump = quat_angle(a.root_rot.conjugate() * b.root_rot);
    if root_jump > CYCLE_MIN_JUMP_RAD {
        steps = (root_jump / root_step.max(1e-3), "root".to_owned());
    }
    for (j, joint) in character.joints.iter().enumerate() {
        let jump = step_angle(&a.joints[j], &b.joints[j]);
        if jump <= CYCLE_MIN_JUMP_RAD {
            continue;
        }
        let step = frames
            .windows(2)
            .map(|w| step_angle(&w[0].joints[j], &w[1].joints[j]))
            .fold(0.0, f32::max);
        let ratio = jump / step.max(1e-3);
        if ratio > steps.0 {
            steps = (ratio, joint.name.clone());
        }
    }
    let mean = |v: &[f32]| {
        if v.is_empty() {
            0.0
        } else {
            v.iter().sum::<f32>() / v.len() as f32
        }
    };
    Ok(LoopClosure {
        pose_jump_mean_rad: mean(&jumps),
        pose_jump_max_rad: best.0,
        pose_jump_max_joint: best.1,
        root_rot_jump_rad: root_jump,
        jump_in_steps: steps.0,
        jump_in_steps_joint: steps.1,
        root_height_jump_m: (a.root_pos_m.y - b.root_pos_m.y).abs(),
        vel_jump_mean_rad_per_s: mean(&vjumps),
        root_vel_jump_m_per_s: (va.root_lin_m_per_s - vb.root_lin_m_per_s).length(),
    })
}

/// Ground contact of one foot over a clip.
#[derive(Clone, Debug, PartialEq)]
pub struct FootStats {
    /// Joint name.
    pub joint: String,
    /// Lowest point over the clip (m; negative = below the ground).
    pub lowest_m: f32,
    /// Mean height of the lowest point while in contact (m), if it ever is.
    pub contact_height_mean_m: Option<f32>,
    /// Fraction of frames in contact.
    pub contact_fraction: f32,
    /// Mean absolute pitch of the foot while in contact (deg): the angle between the foot
    /// body's forward axis and the ground ([`foot_pitch_deg`]), toes up or down alike. A
    /// flat-footed stance is near 0; a foot retargeted along a bone that points another way
    /// stands on its toes.
    pub contact_pitch_mean_deg: Option<f32>,
    /// The largest absolute pitch while in contact (deg).
    pub contact_pitch_max_deg: Option<f32>,
}

/// A foot whose mean pitch in contact exceeds this (deg) is reported as not flat.
pub const FLAT_FOOT_LIMIT_DEG: f32 = 20.0;

/// The pitch (deg, + = toes up) of a foot body rotated by `rotation`: the elevation of its
/// forward axis (+x in the character's rest pose) above the ground plane.
pub fn foot_pitch_deg(rotation: glam::Quat) -> f32 {
    let forward = rotation * Vec3::X;
    forward.y.clamp(-1.0, 1.0).asin().to_degrees()
}

/// Per-foot contact statistics and the deepest ground penetration of any body (m, ≥ 0).
pub fn ground_stats(character: &Character, clip: &MotionClip) -> Result<(Vec<FootStats>, f32)> {
    clip.check_layout(character)?;
    let feet = crate::kinematics::foot_joints(character);
    let mut k = Kinematics::new(character);
    let mut lowest = vec![f32::INFINITY; feet.len()];
    let mut contact_sum = vec![0.0_f32; feet.len()];
    let mut contact_n = vec![0_usize; feet.len()];
    let mut pitch_sum = vec![0.0_f32; feet.len()];
    let mut pitch_max = vec![0.0_f32; feet.len()];
    let mut penetration = 0.0_f32;
    for (pose, vel) in clip.frames().iter().zip(clip.frame_vels()) {
        k.compute_with_vel(character, pose, vel);
        for (b, body) in character.bodies.iter().enumerate() {
            penetration = penetration.max(-body.lowest_y(&k.world_from_body[b]));
        }
        for (i, &f) in feet.iter().enumerate() {
            let y = character.bodies[f].lowest_y(&k.world_from_body[f]);
            lowest[i] = lowest[i].min(y);
            if y < CONTACT_HEIGHT_M && k.body_lin_vel_m_per_s[f].length() < CONTACT_SPEED_M_PER_S {
                contact_sum[i] += y;
                contact_n[i] += 1;
                let pitch = foot_pitch_deg(k.world_from_body[f].rotation).abs();
                pitch_sum[i] += pitch;
                pitch_max[i] = pitch_max[i].max(pitch);
            }
        }
    }
    let n = clip.num_frames() as f32;
    let stats = feet
        .iter()
        .enumerate()
        .map(|(i, &f)| FootStats {
            joint: character.joints[f].name.clone(),
            lowest_m: lowest[i],
            contact_height_mean_m: (contact_n[i] > 0).then(|| contact_sum[i] / contact_n[i] as f32),
            contact_fraction: contact_n[i] as f32 / n,
            contact_pitch_mean_deg: (contact_n[i] > 0).then(|| pitch_sum[i] / contact_n[i] as f32),
            contact_pitch_max_deg: (contact_n[i] > 0).then_some(pitch_max[i]),
        })
        .collect();
    Ok((stats, penetration))
}

/// Everything `trainer inspect-motion` prints.
#[derive(Clone, Debug, PartialEq)]
pub struct ClipReport {
    /// Duration (s).
    pub duration_secs: f64,
    /// Number of frames.
    pub num_frames: usize,
    /// Frame rate of the first frame (Hz).
    pub frame_rate_hz: f64,
    /// Loop mode.
    pub loop_mode: LoopMode,
    /// Root displacement per cycle (m).
    pub root_delta_m: Vec3,
    /// Loop closure.
    pub loop_closure: LoopClosure,
    /// Feet.
    pub feet: Vec<FootStats>,
    /// Deepest penetration of any body (m).
    pub penetration_m: f32,
    /// The fastest joints: (name, peak angular speed rad/s), fastest first.
    pub joint_speeds: Vec<(String, f32)>,
    /// Time off the ground and peak root height over one cycle ([`crate::airborne`]).
    pub flight: crate::airborne::Flight,
}

/// Inspects a clip.
pub fn inspect(character: &Character, clip: &MotionClip) -> Result<ClipReport> {
    let (feet, penetration_m) = ground_stats(character, clip)?;
    let mut speeds: Vec<(String, f32)> = character
        .joints
        .iter()
        .enumerate()
        .filter(|(j, _)| !matches!(clip.frame_vels()[0].joints[*j], JointRate::None))
        .map(|(j, joint)| {
            let peak = clip
                .frame_vels()
                .iter()
                .map(|v| v.joints[j].local_ang_vel(joint.axis).length())
                .fold(0.0_f32, f32::max);
            (joint.name.clone(), peak)
        })
        .collect();
    speeds.sort_by(|a, b| b.1.total_cmp(&a.1));
    Ok(ClipReport {
        duration_secs: clip.duration_secs(),
        num_frames: clip.num_frames(),
        frame_rate_hz: 1.0 / clip.frame_dt_secs()[0],
        loop_mode: clip.loop_mode(),
        root_delta_m: clip.cycle_delta_m(),
        loop_closure: loop_closure(character, clip)?,
        feet,
        penetration_m,
        joint_speeds: speeds,
        flight: crate::airborne::clip_flight(character, clip)?,
    })
}

impl fmt::Display for LoopClosure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "  pose jump     mean {:.1} deg, max {:.1} deg ({}), root rotation {:.1} deg, root height {:.3} m",
            self.pose_jump_mean_rad.to_degrees(),
            self.pose_jump_max_rad.to_degrees(),
            self.pose_jump_max_joint,
            self.root_rot_jump_rad.to_degrees(),
            self.root_height_jump_m
        )?;
        if self.jump_in_steps > 0.0 {
            writeln!(
                f,
                "  largest jump  {:.1}x the largest frame-to-frame step ({})",
                self.jump_in_steps, self.jump_in_steps_joint
            )?;
        }
        writeln!(
            f,
            "  velocity jump mean {:.2} rad/s over joints, root {:.2} m/s",
            self.vel_jump_mean_rad_per_s, self.root_vel_jump_m_per_s
        )
    }
}

/// Writes the foot lines shared by the clip and retarget reports.
pub(crate) fn fmt_feet(
    f: &mut fmt::Formatter<'_>,
    feet: &[FootStats],
    penetration_m: f32,
) -> fmt::Result {
    for foot in feet {
        let contact = foot.contact_height_mean_m.map_or_else(
            || "never in contact".to_owned(),
            |h| format!("{:.3} m mean height in contact", h),
        );
        let pitch = match (foot.contact_pitch_mean_deg, foot.contact_pitch_max_deg) {
            (Some(mean), Some(max)) => {
                format!(", pitch in contact {mean:.1} deg mean, {max:.1} max")
            }
            _ => String::new(),
        };
        writeln!(
            f,
            "  {:<14} lowest {:+.3} m, {contact}, in contact {:.0}% of frames{pitch}",
            foot.joint,
            foot.lowest_m,
            foot.contact_fraction * 100.0
        )?;
        if let Some(mean) = foot
            .contact_pitch_mean_deg
            .filter(|m| *m > FLAT_FOOT_LIMIT_DEG)
        {
            writeln!(
                f,
                "  WARNING: {} is {mean:.0} deg from flat while in contact (over {FLAT_FOOT_LIMIT_DEG:.0}): \
                 the character stands on its toes or heels",
                foot.joint
            )?;
        }
    }
    writeln!(
        f,
        "  ground penetration (deepest body) {:.3} m",
        penetration_m
    )
}

impl fmt::Display for ClipReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "duration      {:.4} s ({} frames at {:.1} Hz)",
            self.duration_secs, self.num_frames, self.frame_rate_hz
        )?;
        writeln!(f, "loop          {}", self.loop_mode.as_str())?;
        let d = self.root_delta_m;
        writeln!(
            f,
            "root delta    ({:+.3}, {:+.3}, {:+.3}) m per cycle ({:.2} m/s)",
            d.x,
            d.y,
            d.z,
            Vec3::new(d.x, 0.0, d.z).length() / self.duration_secs as f32
        )?;
        writeln!(f, "loop closure (last frame -> first frame)")?;
        write!(f, "{}", self.loop_closure)?;
        if !self.loop_closure.is_complete_cycle() {
            let why = format!(
                "the last frame does not join the first (a jump of more than {CYCLE_JUMP_STEPS} frame steps and {:.0} deg, or {:.2} m of root height)",
                CYCLE_MIN_JUMP_RAD.to_degrees(),
                CYCLE_ROOT_HEIGHT_JUMP_M
            );
            if self.loop_mode == LoopMode::Wrap {
                writeln!(
                    f,
                    "  WARNING: not a complete cycle: {why}; with Loop \"wrap\" the reference jumps every cycle"
                )?;
            } else {
                writeln!(
                    f,
                    "  note: not a cycle ({why}); fine for Loop \"none\", do not wrap it"
                )?;
            }
        }
        writeln!(f, "feet")?;
        fmt_feet(f, &self.feet, self.penetration_m)?;
        writeln!(
            f,
            "flight        airborne {:.3} s per cycle ({:.0}% of it, no body within {:.0} mm of the ground), root peaks {:.3} m above standing",
            self.flight.airborne_secs_per_cycle,
            100.0 * self.flight.airborne_fraction,
            1000.0 * crate::airborne::AIRBORNE_CLEARANCE_M,
            self.flight.peak_root_height_m
        )?;
        writeln!(f, "fastest joints (peak angular speed)")?;
        for (name, s) in self.joint_speeds.iter().take(5) {
            writeln!(f, "  {name:<14} {s:.2} rad/s")?;
        }
        Ok(())
    }
}
