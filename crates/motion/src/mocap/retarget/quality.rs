//! The quality report of a retarget: bone-direction errors, foot contact height, ground
//! penetration and loop closure.

use std::fmt;

use crate::character::Character;
use crate::clip::MotionClip;
use crate::mocap::inspect::{FootStats, LoopClosure, fmt_feet, ground_stats, loop_closure};

/// Error of one mapped joint over the take: for a bone-direction transfer the angle between
/// the character's and the BVH's bone direction, for a rest-relative one the angle between
/// their orientations (each from its rest pose). Fixed joints have none.
#[derive(Clone, Debug, PartialEq)]
pub struct JointError {
    /// Character joint.
    pub joint: String,
    /// BVH joint driving it.
    pub bvh_joint: String,
    /// How its rotation was carried over.
    pub transfer: super::Transfer,
    /// Mean angle (deg).
    pub mean_deg: f32,
    /// Largest such angle (deg).
    pub max_deg: f32,
}

/// Measured quality of a retarget.
#[derive(Clone, Debug, PartialEq)]
pub struct RetargetReport {
    /// Length scale applied to the BVH (character leg length / BVH leg length).
    pub scale: f32,
    /// BVH frames used (first, last).
    pub bvh_frames: (usize, usize),
    /// Per mapped joint.
    pub joint_errors: Vec<JointError>,
    /// Per foot.
    pub feet: Vec<FootStats>,
    /// Deepest penetration of any body below the ground (m).
    pub penetration_m: f32,
    /// Last-to-first jump.
    pub loop_closure: LoopClosure,
}

impl RetargetReport {
    pub(crate) fn measure(
        character: &Character,
        clip: &MotionClip,
        joint_errors: Vec<JointError>,
        scale: f32,
        first: usize,
        last: usize,
    ) -> crate::error::Result<Self> {
        let (feet, penetration_m) = ground_stats(character, clip)?;
        Ok(Self {
            scale,
            bvh_frames: (first, last),
            joint_errors,
            feet,
            penetration_m,
            loop_closure: loop_closure(character, clip)?,
        })
    }

    /// Measures the feet, the penetration and the loop closure again on `clip` (the clip
    /// after a change such as [`crate::mocap::loop_close::close_loop`]); the joint errors
    /// against the take stay those of the retarget.
    pub fn remeasure(
        &mut self,
        character: &Character,
        clip: &MotionClip,
    ) -> crate::error::Result<()> {
        let (feet, penetration_m) = ground_stats(character, clip)?;
        self.feet = feet;
        self.penetration_m = penetration_m;
        self.loop_closure = loop_closure(character, clip)?;
        Ok(())
    }
}

impl fmt::Display for RetargetReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "scale         {:.5} (character leg / BVH leg), BVH frames {}..={}",
            self.scale, self.bvh_frames.0, self.bvh_frames.1
        )?;
        writeln!(
            f,
            "bone-direction error (character vs BVH; orientation error for rest-relative joints; fixed joints follow their parent)"
        )?;
        for e in &self.joint_errors {
            writeln!(
                f,
                "  {:<14} <- {:<14} mean {:5.1} deg, max {:5.1} deg  ({})",
                e.joint,
                e.bvh_joint,
                e.mean_deg,
                e.max_deg,
                e.transfer.as_str()
            )?;
        }
        writeln!(f, "feet")?;
        fmt_feet(f, &self.feet, self.penetration_m)?;
        writeln!(f, "loop closure (last frame -> first frame)")?;
        write!(f, "{}", self.loop_closure)
    }
}
