//! One character on screen: the simulated character driven by a policy (or a clip played
//! kinematically), its reference, the value and reward history, pushes, and the run's
//! learning curve. Pure Rust, no GPU: the app and the headless figures both drive it.

use std::collections::VecDeque;
use std::path::Path;
use std::sync::Arc;

use glam::Vec3;
use motion::{Kinematics, Pose, PoseVel};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;
use sim::{CharState, Done, EnvModel, ImitationEnv, RewardTerms};

use crate::error::Result;
use crate::source::{MetricsRow, Source, read_metrics};

mod follow;
pub use follow::Followed;

/// Seconds of value and reward history kept for the plots.
pub const HISTORY_SECS: f64 = 10.0;

// A survived push: no fall within this many seconds after it (sim's rule, shared with the
// push test).
pub use sim::PUSH_SURVIVAL_SECS;

/// One control step's record.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Sample {
    /// Episode time (s).
    pub time_secs: f64,
    /// The critic's value of the state before the step (return units).
    pub value: f32,
    /// The step's reward terms.
    pub reward: RewardTerms,
}

/// Push bookkeeping.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PushStats {
    /// Pushes given.
    pub given: u32,
    /// Pushes followed by [`PUSH_SURVIVAL_SECS`] without a fall.
    pub survived: u32,
    /// Pushes followed by a fall.
    pub failed: u32,
    pending_since_secs: Option<f64>,
}

struct Playback {
    pose: Pose,
    vel: PoseVel,
    kin: Kinematics,
    state: CharState,
}

enum Driver {
    Policy(Box<policy::Policy>),
    Clip(Box<Playback>),
}

/// One character being simulated (or played back).
pub struct Stage {
    /// What was opened.
    pub source: Source,
    /// The environment (character with the run's overrides, clip, rates, reward).
    pub model: Arc<EnvModel>,
    /// The clip's file.
    pub clip_path: std::path::PathBuf,
    env: ImitationEnv,
    driver: Driver,
    obs: Vec<f32>,
    action: Vec<f32>,
    /// Episode time (s).
    pub time_secs: f64,
    /// Clip time at the episode start (s).
    pub start_clip_secs: f64,
    /// Recent steps, oldest first (at most [`HISTORY_SECS`]).
    pub history: VecDeque<Sample>,
    /// How the last step ended.
    pub last_done: Done,
    /// Pushes.
    pub pushes: PushStats,
    /// The run's learning curve (empty for a clip).
    pub metrics: Vec<MetricsRow>,
    /// A problem reading the learning curve, shown beside it.
    pub metrics_problem: Option<String>,
    rng: Pcg64Mcg,
    /// The run folder's files as last seen by [`Stage::follow`].
    watch: follow::Watch,
}

fn viewing_model(mut spec: runspec::EnvSpec) -> Result<(EnvModel, std::path::PathBuf)> {
    // Watch without a time limit or pose termination; falls still end the episode.
    spec.episode.time_limit_secs = f64::INFINITY;
    spec.episode.pose_termination_m = 0.0;
    spec.episode.random_start = true;
    Ok((spec.build_model()?, spec.motion.file))
}

impl Stage {
    /// Opens a run folder, a checkpoint or a clip (see [`Source::from_path`]).
    pub fn open(path: &Path, character: Option<&Path>) -> Result<Self> {
        let mut source = Source::from_path(path)?;
        if let Source::Clip { character: c, .. } = &mut source {
            *c = character.map(Path::to_owned);
        }
        Self::from_source(source)
    }

    /// Builds the stage for `source`.
    pub fn from_source(source: Source) -> Result<Self> {
        let ((model, clip_path), driver, metrics, metrics_problem) = match &source {
            Source::Run {
                run_dir,
                checkpoint,
            } => {
                // The run as `trainer eval` opens it; watched without its episode limits.
                let run = playback::TrainedRun::open(checkpoint)?;
                let built = viewing_model(run.spec)?;
                let (metrics, problem) = read_metrics(run_dir);
                (
                    built,
                    Driver::Policy(Box::new(run.policy)),
                    metrics,
                    problem,
                )
            }
            Source::Clip { motion, character } => {
                let mut spec = runspec::EnvSpec::default();
                spec.motion.file = motion.clone();
                if let Some(c) = character {
                    spec.character.file = c.clone();
                }
                spec.resolve_paths(Path::new("."));
                let built = viewing_model(spec)?;
                let c = &built.0.character;
                let driver = Driver::Clip(Box::new(Playback {
                    pose: Pose::rest(c),
                    vel: PoseVel::zero(c),
                    kin: Kinematics::new(c),
                    state: CharState::new(c),
                }));
                (built, driver, Vec::new(), None)
            }
        };
        let model = Arc::new(model);
        let env = ImitationEnv::new(Arc::clone(&model), 0)?;
        let watch = follow::Watch::of(&source);
        let mut s = Self {
            obs: vec![0.0; model.obs_dim()],
            action: vec![0.0; model.act_dim()],
            source,
            env,
            driver,
            time_secs: 0.0,
            start_clip_secs: 0.0,
            history: VecDeque::new(),
            last_done: Done::Running,
            pushes: PushStats::default(),
            metrics,
            metrics_problem,
            rng: Pcg64Mcg::seed_from_u64(7),
            watch,
            model,
            clip_path,
        };
        s.reset(Some(0.0));
        Ok(s)
    }

    /// The clip's file name.
    pub fn clip_label(&self) -> String {
        self.clip_path
            .file_name()
            .map_or_else(String::new, |n| n.to_string_lossy().into_owned())
    }

    /// Whether a policy drives the character (false: clip playback).
    pub fn has_policy(&self) -> bool {
        matches!(self.driver, Driver::Policy(_))
    }

    /// Restarts at clip phase `phase` in [0, 1), or a random phase.
    pub fn reset(&mut self, phase: Option<f64>) {
        let d = self.model.clip.duration_secs();
        let phase = phase.unwrap_or_else(|| self.rng.random_range(0.0..1.0));
        self.start_clip_secs = phase.clamp(0.0, 1.0) * d;
        self.env.reset_at(self.start_clip_secs, &mut self.obs);
        self.time_secs = 0.0;
        self.history.clear();
        self.last_done = Done::Running;
        self.pushes.pending_since_secs = None;
        self.update_clip_state();
    }

    fn update_clip_state(&mut self) {
        if let Driver::Clip(p) = &mut self.driver {
            let c = &self.model.character;
            let t = self.start_clip_secs + self.time_secs;
            self.model.clip.sample_pose_into(t, &mut p.pose);
            self.model.clip.sample_vel_into(t, &mut p.vel);
            p.kin.compute_with_vel(c, &p.pose, &p.vel);
            p.state.copy_from_kinematics(&p.kin);
        }
    }

    /// Control step length (s).
    pub fn control_dt_secs(&self) -> f64 {
        self.model.control_dt_secs()
    }

    /// One control step (physics at the trained rate inside). After a fall the character
    /// stays down until [`Stage::reset`].
    pub fn step(&mut self) {
        if self.last_done != Done::Running {
            return;
        }
        let dt = self.control_dt_secs();
        match &mut self.driver {
            Driver::Policy(p) => {
                let value = p.value(&self.obs);
                p.act(&self.obs, &mut self.action);
                let info = self.env.step(&self.action, &mut self.obs);
                self.time_secs += dt;
                self.last_done = info.done;
                self.history.push_back(Sample {
                    time_secs: self.time_secs,
                    value,
                    reward: info.reward,
                });
            }
            Driver::Clip(_) => {
                self.time_secs += dt;
                self.update_clip_state();
                self.history.push_back(Sample {
                    time_secs: self.time_secs,
                    value: 0.0,
                    reward: RewardTerms::default(),
                });
            }
        }
        while self
            .history
            .front()
            .is_some_and(|s| s.time_secs < self.time_secs - HISTORY_SECS)
        {
            self.history.pop_front();
        }
        if let Some(t0) = self.pushes.pending_since_secs {
            if matches!(self.last_done, Done::Fail | Done::Invalid) {
                self.pushes.failed += 1;
                self.pushes.pending_since_secs = None;
            } else if self.time_secs - t0 >= PUSH_SURVIVAL_SECS {
                self.pushes.survived += 1;
                self.pushes.pending_since_secs = None;
            }
        }
    }

    /// Pushes `body` with `force_n` (N, world frame) for `duration_secs` (simulated
    /// characters only; ignored in clip playback or after a fall).
    pub fn push(&mut self, body: usize, force_n: Vec3, duration_secs: f64) {
        if !self.has_policy() || self.last_done != Done::Running {
            return;
        }
        self.env.push(body, force_n, duration_secs);
        self.pushes.given += 1;
        self.pushes.pending_since_secs = Some(self.time_secs);
    }

    /// The push in progress: body and force.
    pub fn active_push(&self) -> Option<(usize, Vec3)> {
        self.env.active_push().map(|p| (p.body, p.force_n))
    }

    /// The state drawn as the character: simulated, or the clip's in playback.
    pub fn state(&self) -> &CharState {
        match &self.driver {
            Driver::Policy(_) => self.env.state(),
            Driver::Clip(p) => &p.state,
        }
    }

    /// The reference (ghost) state.
    pub fn reference_state(&self) -> &CharState {
        match &self.driver {
            Driver::Policy(_) => self.env.reference().state(),
            Driver::Clip(p) => &p.state,
        }
    }

    /// Per body: ground contact in the last physics step (all false in playback).
    pub fn contacts(&self) -> Vec<bool> {
        match &self.driver {
            Driver::Policy(_) => self.env.ground_contacts().to_vec(),
            Driver::Clip(_) => vec![false; self.model.character.num_joints()],
        }
    }

    /// The root position (m) of the drawn character.
    pub fn root_m(&self) -> Vec3 {
        self.state().root_pos_m()
    }
}
