//! The kinematic reference character: the clip played at the episode's clock, placed where
//! the simulated character started, and (for looping clips) re-synced to the character's
//! x and z at the start of each new cycle (DeepMimic `cSceneImitate::SyncKinCharNewCycle`).

use glam::Vec3;
use motion::{Character, Kinematics, LoopMode, MotionClip, Pose, PoseVel};

use crate::state::CharState;

/// The reference's pose, velocity and state at the current time.
#[derive(Clone, Debug)]
pub struct Reference {
    time_secs: f64,
    offset_m: Vec3,
    cycle: f64,
    pose: Pose,
    vel: PoseVel,
    kin: Kinematics,
    state: CharState,
}

impl Reference {
    /// A reference for `character` at time 0 with no offset.
    pub fn new(character: &Character) -> Self {
        Self {
            time_secs: 0.0,
            offset_m: Vec3::ZERO,
            cycle: 0.0,
            pose: Pose::rest(character),
            vel: PoseVel::zero(character),
            kin: Kinematics::new(character),
            state: CharState::new(character),
        }
    }

    /// Starts at clip time `time_secs`, the sampled root moved by `offset_m`.
    pub fn start(
        &mut self,
        character: &Character,
        clip: &MotionClip,
        time_secs: f64,
        offset_m: Vec3,
    ) {
        self.offset_m = offset_m;
        self.cycle = cycle_index(clip, time_secs);
        self.evaluate(character, clip, time_secs);
    }

    /// Moves to clip time `time_secs`; at a new cycle of a looping clip (when `sync` is on) the
    /// root's x and z are moved onto `sim_root_m`.
    pub fn advance(
        &mut self,
        character: &Character,
        clip: &MotionClip,
        time_secs: f64,
        sync: bool,
        sim_root_m: Vec3,
    ) {
        self.evaluate(character, clip, time_secs);
        let cycle = cycle_index(clip, time_secs);
        if cycle != self.cycle {
            self.cycle = cycle;
            if sync && clip.loop_mode() == LoopMode::Wrap {
                // x and z onto the character; the height back to the clip's own above the
                // ground (this drops a start lift), as `SyncKinCharNewCycle`.
                let d = sim_root_m - self.pose.root_pos_m;
                self.offset_m = Vec3::new(self.offset_m.x + d.x, 0.0, self.offset_m.z + d.z);
                self.evaluate(character, clip, time_secs);
            }
        }
    }

    fn evaluate(&mut self, character: &Character, clip: &MotionClip, time_secs: f64) {
        self.time_secs = time_secs;
        clip.sample_pose_into(time_secs, &mut self.pose);
        clip.sample_vel_into(time_secs, &mut self.vel);
        self.pose.root_pos_m += self.offset_m;
        self.kin.compute_with_vel(character, &self.pose, &self.vel);
        self.state.copy_from_kinematics(&self.kin);
    }

    /// Clip time (s).
    pub fn time_secs(&self) -> f64 {
        self.time_secs
    }

    /// The offset applied to the clip's root (m); its y is the reference's ground height
    /// (the start lift, until the first re-sync).
    pub fn offset_m(&self) -> Vec3 {
        self.offset_m
    }

    /// The pose at the current time.
    pub fn pose(&self) -> &Pose {
        &self.pose
    }

    /// The pose velocity at the current time.
    pub fn vel(&self) -> &PoseVel {
        &self.vel
    }

    /// The forward kinematics at the current time.
    pub fn kinematics(&self) -> &Kinematics {
        &self.kin
    }

    /// The world state at the current time.
    pub fn state(&self) -> &CharState {
        &self.state
    }
}

fn cycle_index(clip: &MotionClip, t: f64) -> f64 {
    clip.cycle_count(t)
}
