//! A motion clip and its sampling at any time, exactly as DeepMimic does it (spec §3):
//! binary search over frame start times, lerp for positions and revolute angles, slerp for
//! rotations, the last frame's dt ignored, wrapping with the cycle root offset, clamping for
//! non-looping clips, and linearly interpolated filtered velocities.

use glam::Vec3;

use crate::character::Character;
use crate::error::{Error, Result};
use crate::math::quat_renormalize;
use crate::pose::{JointCoord, Pose, PoseVel};
use crate::velocity::frame_velocities;

/// What happens past the end of a clip.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LoopMode {
    /// Cyclic (`"wrap"`): time wraps, and each elapsed cycle offsets the root by the clip's
    /// root displacement.
    Wrap,
    /// Acyclic (`"none"`): time is clamped to the clip; past the end the velocity is zero.
    Clamp,
}

impl LoopMode {
    /// The DeepMimic file spelling.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Wrap => "wrap",
            Self::Clamp => "none",
        }
    }
}

/// Shortest frame duration accepted (s): shorter ones would make velocities overflow in f32.
pub const MIN_FRAME_DT_SECS: f64 = 1e-6;

/// Default velocity filter cut-off (Hz), DeepMimic's `VelFilterCutoff` default.
pub const DEFAULT_VEL_FILTER_CUTOFF_HZ: f64 = 6.0;

/// A keyframed motion with precomputed frame times and velocities.
#[derive(Clone, Debug, PartialEq)]
pub struct MotionClip {
    loop_mode: LoopMode,
    frames: Vec<Pose>,
    frame_dt_secs: Vec<f64>,
    vel_filter_cutoff_hz: f64,
    joint_lists: Option<(Vec<usize>, Vec<usize>)>,
    cycle_sync: [Option<bool>; 3],
    frame_start_secs: Vec<f64>,
    frame_vels: Vec<PoseVel>,
}

impl MotionClip {
    /// Builds a clip from frames and their durations (`frame_dt_secs[i]` is how long frame i
    /// lasts; the last entry is kept for writing but ignored). Quaternions are renormalised.
    /// `source` names the input in errors.
    pub fn new(
        source: &str,
        loop_mode: LoopMode,
        mut frames: Vec<Pose>,
        frame_dt_secs: Vec<f64>,
        vel_filter_cutoff_hz: f64,
    ) -> Result<Self> {
        if frames.len() < 2 {
            return Err(Error::invalid(
                source,
                "Frames",
                format!("a clip needs at least 2 frames, found {}", frames.len()),
            ));
        }
        if frame_dt_secs.len() != frames.len() {
            return Err(Error::invalid(
                source,
                "Frames",
                format!(
                    "{} frames but {} durations",
                    frames.len(),
                    frame_dt_secs.len()
                ),
            ));
        }
        let last = frames.len() - 1;
        for (i, &dt) in frame_dt_secs.iter().enumerate() {
            let ok = if i < last {
                dt >= MIN_FRAME_DT_SECS && dt.is_finite()
            } else {
                dt.is_finite()
            };
            if !ok {
                return Err(Error::invalid(
                    source,
                    format!("frame {i}, value 0 (dt)"),
                    format!(
                        "expected a positive, finite frame duration (s, at least {MIN_FRAME_DT_SECS}), found {dt}"
                    ),
                ));
            }
        }
        if !vel_filter_cutoff_hz.is_finite() {
            return Err(Error::invalid(source, "VelFilterCutoff", "not finite"));
        }
        let layout: Vec<std::mem::Discriminant<JointCoord>> = frames[0]
            .joints
            .iter()
            .map(std::mem::discriminant)
            .collect();
        for (i, f) in frames.iter_mut().enumerate() {
            let at = |what: &str| format!("frame {i}, {what}");
            if f.joints.len() != layout.len()
                || f.joints
                    .iter()
                    .map(std::mem::discriminant)
                    .ne(layout.iter().copied())
            {
                return Err(Error::invalid(
                    source,
                    at("joints"),
                    "frames differ in layout",
                ));
            }
            if !f.root_pos_m.is_finite() {
                return Err(Error::invalid(source, at("root position"), "not finite"));
            }
            f.root_rot = quat_renormalize(f.root_rot).ok_or_else(|| {
                Error::invalid(
                    source,
                    at("root rotation"),
                    "quaternion cannot be normalised (zero or not finite)",
                )
            })?;
            for (j, c) in f.joints.iter_mut().enumerate() {
                match c {
                    JointCoord::Rotation(q) => {
                        *q = quat_renormalize(*q).ok_or_else(|| {
                            Error::invalid(
                                source,
                                at(&format!("joint {j}")),
                                "quaternion cannot be normalised (zero or not finite)",
                            )
                        })?;
                    }
                    JointCoord::Angle(a) if !a.is_finite() => {
                        return Err(Error::invalid(
                            source,
                            at(&format!("joint {j}")),
                            "angle not finite",
                        ));
                    }
                    _ => {}
                }
            }
        }
        let mut frame_start_secs = Vec::with_capacity(frames.len());
        let mut t = 0.0;
        for &dt in &frame_dt_secs {
            frame_start_secs.push(t);
            t += dt;
        }
        let frame_vels = frame_velocities(&frames, &frame_dt_secs, vel_filter_cutoff_hz);
        Ok(Self {
            loop_mode,
            frames,
            frame_dt_secs,
            vel_filter_cutoff_hz,
            joint_lists: None,
            cycle_sync: [None; 3],
            frame_start_secs,
            frame_vels,
        })
    }

    /// Attaches DeepMimic's optional `RightJoints`/`LeftJoints` lists (kept for writing).
    pub fn with_joint_lists(mut self, lists: Option<(Vec<usize>, Vec<usize>)>) -> Self {
        self.joint_lists = lists;
        self
    }

    /// Attaches DeepMimic HEAD's optional `CycleSyncRootPos`, `CycleSyncRootRot` and
    /// `CycleSyncRootHeight` flags (AMP clips; kept for writing, not used for imitation).
    pub fn with_cycle_sync(mut self, flags: [Option<bool>; 3]) -> Self {
        self.cycle_sync = flags;
        self
    }

    /// The cycle-sync flags read from the file (position, rotation, height).
    pub fn cycle_sync(&self) -> [Option<bool>; 3] {
        self.cycle_sync
    }

    /// The `RightJoints`/`LeftJoints` lists read from the file, if any.
    pub fn joint_lists(&self) -> Option<&(Vec<usize>, Vec<usize>)> {
        self.joint_lists.as_ref()
    }

    /// Checks that the clip's frames have `character`'s joint layout (one coordinate per
    /// joint, of the joint's kind), so that per-joint code can index both together.
    pub fn check_layout(&self, character: &Character) -> Result<()> {
        let frame = &self.frames[0];
        let ok = frame.joints.len() == character.num_joints()
            && frame.joints.iter().zip(&character.joints).all(|(c, j)| {
                std::mem::discriminant(c) == std::mem::discriminant(&JointCoord::rest(j.kind))
            });
        if ok {
            Ok(())
        } else {
            Err(Error::invalid(
                &character.name,
                "clip",
                format!(
                    "the clip's frames do not have this character's {} joints",
                    character.num_joints()
                ),
            ))
        }
    }

    /// Loop mode.
    pub fn loop_mode(&self) -> LoopMode {
        self.loop_mode
    }

    /// The keyframes.
    pub fn frames(&self) -> &[Pose] {
        &self.frames
    }

    /// Frame durations as given (the last one is ignored by sampling).
    pub fn frame_dt_secs(&self) -> &[f64] {
        &self.frame_dt_secs
    }

    /// Start time of each frame (s).
    pub fn frame_start_secs(&self) -> &[f64] {
        &self.frame_start_secs
    }

    /// Filtered velocity at each frame.
    pub fn frame_vels(&self) -> &[PoseVel] {
        &self.frame_vels
    }

    /// Velocity filter cut-off (Hz); ≤ 0 means no filtering.
    pub fn vel_filter_cutoff_hz(&self) -> f64 {
        self.vel_filter_cutoff_hz
    }

    /// Number of frames.
    pub fn num_frames(&self) -> usize {
        self.frames.len()
    }

    /// Duration (s): the start time of the last frame.
    pub fn duration_secs(&self) -> f64 {
        self.frame_start_secs.last().copied().unwrap_or(0.0)
    }

    /// Root displacement over one cycle: last frame's root position minus the first's.
    pub fn cycle_delta_m(&self) -> Vec3 {
        match (self.frames.first(), self.frames.last()) {
            (Some(a), Some(b)) => b.root_pos_m - a.root_pos_m,
            _ => Vec3::ZERO,
        }
    }

    /// Phase: `(t / duration) mod 1` ∈ [0, 1) for wrapping clips; `clamp(t / duration, 0, 1)`
    /// ∈ [0, 1] for non-looping clips, which reach 1 at their end (as DeepMimic).
    pub fn phase(&self, t_secs: f64) -> f64 {
        let p = t_secs / self.duration_secs();
        match self.loop_mode {
            LoopMode::Wrap => p.rem_euclid(1.0),
            LoopMode::Clamp => p.clamp(0.0, 1.0),
        }
    }

    /// Number of whole cycles elapsed at `t_secs` (0 for non-looping clips).
    pub fn cycle_count(&self, t_secs: f64) -> f64 {
        match self.loop_mode {
            LoopMode::Wrap => (t_secs / self.duration_secs()).floor(),
            LoopMode::Clamp => 0.0,
        }
    }

    /// The frame segment and blend weight at `t_secs`: (cycles elapsed, index i, alpha) with
    /// the pose between frames i and i + 1 at alpha ∈ [0, 1].
    /// A time that is not finite counts as 0.
    pub fn locate(&self, t_secs: f64) -> (f64, usize, f32) {
        let t_secs = if t_secs.is_finite() { t_secs } else { 0.0 };
        let dur = self.duration_secs();
        let (cycles, local) = match self.loop_mode {
            LoopMode::Wrap => {
                let c = (t_secs / dur).floor();
                (c, (t_secs - c * dur).clamp(0.0, dur))
            }
            LoopMode::Clamp => (0.0, t_secs.clamp(0.0, dur)),
        };
        let last_segment = self.frames.len() - 2;
        // Largest i with start[i] <= local, limited to the last segment.
        let i = self
            .frame_start_secs
            .partition_point(|&s| s <= local)
            .saturating_sub(1)
            .min(last_segment);
        let seg = self.frame_start_secs[i + 1] - self.frame_start_secs[i];
        let alpha = ((local - self.frame_start_secs[i]) / seg).clamp(0.0, 1.0) as f32;
        (cycles, i, alpha)
    }

    /// The pose at `t_secs`, written into `out` (which must have this clip's layout; a fresh
    /// [`Pose`] from [`MotionClip::sample_pose`] does).
    pub fn sample_pose_into(&self, t_secs: f64, out: &mut Pose) {
        let (cycles, i, alpha) = self.locate(t_secs);
        let (a, b) = (&self.frames[i], &self.frames[i + 1]);
        // Keyframes come back exactly (slerp at 0 or 1 is only exact to rounding).
        let exact = match alpha {
            0.0 => Some(a),
            1.0 => Some(b),
            _ => None,
        };
        if let Some(frame) = exact {
            out.clone_from(frame);
            out.root_pos_m += self.cycle_delta_m() * cycles as f32;
            return;
        }
        out.interpolate_from(a, b, alpha);
        out.root_pos_m += self.cycle_delta_m() * cycles as f32;
    }

    /// The pose at `t_secs`.
    pub fn sample_pose(&self, t_secs: f64) -> Pose {
        let mut out = self.frames[0].clone();
        self.sample_pose_into(t_secs, &mut out);
        out
    }

    /// The velocity at `t_secs`, written into `out` (same layout as the clip's frames).
    pub fn sample_vel_into(&self, t_secs: f64, out: &mut PoseVel) {
        if out.joints.len() != self.frame_vels[0].joints.len() {
            *out = self.frame_vels[0].clone();
        }
        if self.loop_mode == LoopMode::Clamp && t_secs > self.duration_secs() {
            out.set_zero();
            return;
        }
        let (_, i, alpha) = self.locate(t_secs);
        out.lerp_into(&self.frame_vels[i], &self.frame_vels[i + 1], alpha);
    }

    /// The velocity at `t_secs`.
    pub fn sample_vel(&self, t_secs: f64) -> PoseVel {
        let mut out = self.frame_vels[0].clone();
        self.sample_vel_into(t_secs, &mut out);
        out
    }

    /// A copy with other frames (same timing and loop mode); velocities are recomputed.
    pub fn with_frames(&self, source: &str, frames: Vec<Pose>) -> Result<Self> {
        Ok(Self::new(
            source,
            self.loop_mode,
            frames,
            self.frame_dt_secs.clone(),
            self.vel_filter_cutoff_hz,
        )?
        .with_joint_lists(self.joint_lists.clone())
        .with_cycle_sync(self.cycle_sync))
    }
}
