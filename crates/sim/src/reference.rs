//! The kinematic reference character: the clip played at the episode's clock, placed where
//! the simulated character started, and (for looping clips) re-synced to the character's
//! x and z, and optionally its heading, at the start of each new cycle (DeepMimic
//! `cSceneImitate::SyncKinCharNewCycle`).

use glam::{Quat, Vec3};
use motion::math::{heading_rad, quat_try_normalize};
use motion::{Character, Kinematics, LoopMode, MotionClip, Pose, PoseVel};

use crate::state::CharState;

/// What the reference re-syncs to the simulated character at each new cycle of a looping
/// clip (`[episode] sync_root_each_cycle`, `sync_heading_each_cycle`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CycleSync {
    /// The root's x and z (DeepMimic `--sync_char_root_pos`).
    pub root: bool,
    /// The heading (DeepMimic `--sync_char_root_rot`).
    pub heading: bool,
}

/// The reference's pose, velocity and state at the current time.
#[derive(Clone, Debug)]
pub struct Reference {
    time_secs: f64,
    offset_m: Vec3,
    /// Rotation about +y applied to the clip's root (identity until a heading re-sync).
    heading_turn: Quat,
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
            heading_turn: Quat::IDENTITY,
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
        self.heading_turn = Quat::IDENTITY;
        self.cycle = cycle_index(clip, time_secs);
        self.evaluate(character, clip, time_secs);
    }

    /// Moves to clip time `time_secs`. At a new cycle of a looping clip the reference is
    /// re-synced to the simulated character: with `sync.heading` it is turned about the
    /// vertical through its root so that its heading is the character's (`sim_root_rot`),
    /// then with `sync.root` its root's x and z are moved onto `sim_root_m`.
    pub fn advance(
        &mut self,
        character: &Character,
        clip: &MotionClip,
        time_secs: f64,
        sync: CycleSync,
        sim_root_m: Vec3,
        sim_root_rot: Quat,
    ) {
        self.evaluate(character, clip, time_secs);
        let cycle = cycle_index(clip, time_secs);
        if cycle != self.cycle {
            self.cycle = cycle;
            if clip.loop_mode() == LoopMode::Wrap && (sync.root || sync.heading) {
                // The reference's root now (world); a heading turn keeps it in place.
                let root_m = self.pose.root_pos_m;
                if sync.heading {
                    // Turn by the heading difference about the root's vertical; the rest of
                    // the cycle follows the new heading.
                    let turn = Quat::from_rotation_y(
                        heading_rad(sim_root_rot) - heading_rad(self.pose.root_rot),
                    );
                    // A non-finite character heading (an exploded state) keeps the old turn.
                    self.heading_turn =
                        quat_try_normalize(turn * self.heading_turn).unwrap_or(self.heading_turn);
                    clip.sample_pose_into(time_secs, &mut self.pose);
                    self.offset_m = root_m - self.heading_turn * self.pose.root_pos_m;
                }
                if sync.root {
                    // x and z onto the character; the height back to the clip's own above
                    // the ground (this drops a start lift), as `SyncKinCharNewCycle`.
                    let d = sim_root_m - root_m;
                    self.offset_m = Vec3::new(self.offset_m.x + d.x, 0.0, self.offset_m.z + d.z);
                }
                self.evaluate(character, clip, time_secs);
            }
        }
    }

    fn evaluate(&mut self, character: &Character, clip: &MotionClip, time_secs: f64) {
        self.time_secs = time_secs;
        clip.sample_pose_into(time_secs, &mut self.pose);
        clip.sample_vel_into(time_secs, &mut self.vel);
        if self.heading_turn != Quat::IDENTITY {
            let q = self.heading_turn;
            self.pose.root_pos_m = q * self.pose.root_pos_m;
            self.pose.root_rot =
                quat_try_normalize(q * self.pose.root_rot).unwrap_or(self.pose.root_rot);
            self.vel.root_lin_m_per_s = q * self.vel.root_lin_m_per_s;
            self.vel.root_ang_rad_per_s = q * self.vel.root_ang_rad_per_s;
        }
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

    /// The rotation about +y that heading re-syncs have applied to the clip (identity
    /// without them).
    pub fn heading_turn(&self) -> Quat {
        self.heading_turn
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
