//! [`ImitationEnv`]: one character imitating one clip, DeepMimic style.
//!
//! A control step (1/`control_hz` s) reads as its stages: decode the action into PD targets →
//! `substeps` × (PD forces, physics step, ground contacts) → read the state → advance the
//! reference (re-sync at a new cycle) → reward → termination → observation.
//!
//! Every episode starts in a freshly built world (rapier keeps warm-start and contact caches
//! across a teleport; a fresh world makes resets reproducible, and costs tens of µs).
//!
//! Deviation from DeepMimic's timing: the default 240 Hz physics applies PD at every physics
//! step (DeepMimic: 1200 Hz physics, stable PD at 600 Hz); docs/PERFORMANCE.md measures why.

use std::sync::Arc;
use std::time::Instant;

use glam::Vec3;
use motion::{Character, Kinematics, LoopMode, MotionClip, Pose, PoseVel};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;

use crate::action::ActionSpace;
use crate::character::prepare_character;
use crate::config::{ActionMode, EpisodeConfig, RewardConfig, SimConfig};
use crate::error::{Error, Result};
use crate::obs;
use crate::pd::JointTarget;
use crate::reference::{CycleSync, Reference};
use crate::reward::{RewardModel, RewardTerms};
use crate::start_sampler::{self, StartCounts, StartWeights};
use crate::state::CharState;
use crate::termination::{self, Done, StepObservation};
use crate::world::{RootMode, SimWorld};

/// Everything an environment needs that no episode changes; shared by all environments.
#[derive(Clone, Debug)]
pub struct EnvModel {
    /// The character with the run's overrides applied.
    pub character: Character,
    /// The reference clip.
    pub clip: MotionClip,
    /// Physics and control settings.
    pub sim: SimConfig,
    /// Episode settings.
    pub episode: EpisodeConfig,
    /// Action layout and normalisation.
    pub action_space: ActionSpace,
    /// The reward.
    pub reward: RewardModel,
    substeps: usize,
}

impl EnvModel {
    /// Checks the configuration and that `clip` fits `character`, and builds the character
    /// once to be sure it simulates.
    pub fn new(
        character: &Character,
        clip: MotionClip,
        sim: SimConfig,
        episode: EpisodeConfig,
        reward: &RewardConfig,
    ) -> Result<Self> {
        sim.validate()?;
        episode.validate()?;
        let substeps = sim.substeps()?;
        clip.check_layout(character)?;
        let character = prepare_character(character, &sim)?;
        if clip.duration_secs() <= 0.0 {
            return Err(Error::Mismatch(
                "the clip lasts 0 s; it needs at least two frames".into(),
            ));
        }
        SimWorld::new(&character, &sim, RootMode::Free)?;
        Ok(Self {
            action_space: ActionSpace::new(&character, sim.action_encoding, sim.action_mode),
            reward: RewardModel::new(&character, reward)?,
            character,
            clip,
            sim,
            episode,
            substeps,
        })
    }

    /// This model with other episode settings (the test protocol's, say): the character (its
    /// overrides already applied), clip, physics, actions and reward stay as they are.
    pub fn with_episode(&self, episode: EpisodeConfig) -> Result<Self> {
        episode.validate()?;
        Ok(Self {
            episode,
            ..self.clone()
        })
    }

    /// Observation size (197 for humanoid3d).
    pub fn obs_dim(&self) -> usize {
        obs::obs_dim(self.character.num_joints())
    }

    /// Action size (36 for humanoid3d with axis-angle targets).
    pub fn act_dim(&self) -> usize {
        self.action_space.dim()
    }

    /// Physics steps per control step.
    pub fn substeps(&self) -> usize {
        self.substeps
    }

    /// Control step length (s).
    pub fn control_dt_secs(&self) -> f64 {
        1.0 / self.sim.control_hz
    }
}

/// The outcome of one control step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepInfo {
    /// The reward and its terms (total 0 after a fall).
    pub reward: RewardTerms,
    /// Whether and how the episode ended.
    pub done: Done,
    /// The episode failed only because a body strayed beyond the pose-termination distance
    /// (`[episode] pose_termination_m`): no fall contact, still inside the ground's bounds.
    pub pose_terminated: bool,
}

/// Counters over the environment's life.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct EnvCounters {
    /// Episodes started.
    pub episodes: u64,
    /// Episodes discarded because the simulation exploded.
    pub invalid_episodes: u64,
    /// Control steps taken.
    pub steps: u64,
    /// Physics steps taken (fewer than `steps × substeps` when falls end steps early).
    pub physics_steps: u64,
    /// Wall time spent inside the physics step (`world.step()`), in nanoseconds. The rest of
    /// a control step is the environment's own work (PD targets, state, reward, resets).
    pub physics_nanos: u64,
}

/// One imitation environment.
pub struct ImitationEnv {
    model: Arc<EnvModel>,
    world: SimWorld,
    rng: Pcg64Mcg,
    reference: Reference,
    state: CharState,
    targets: Vec<JointTarget>,
    scratch_pose: Pose,
    scratch_vel: PoseVel,
    scratch_kin: Kinematics,
    elapsed_secs: f64,
    /// Clip time (s) the running episode started at.
    start_time_secs: f64,
    time_limit_secs: f64,
    next_time_limit_secs: f64,
    counters: EnvCounters,
    push: Option<Push>,
    /// The weights of fall-weighted starts, when the trainer has set them.
    start_weights: Option<Arc<StartWeights>>,
    /// Outcomes of this environment's starts since they were last taken (with weights).
    start_outcomes: StartCounts,
    /// The start bin of the running episode while its outcome is unknown (with weights).
    pending_start_bin: Option<usize>,
}

/// A push counts as survived when no fall follows within this many seconds of it (the
/// viewer's push counter and `trainer eval --push-test`; DeepMimic's paper does not say).
pub const PUSH_SURVIVAL_SECS: f64 = 2.0;

/// An external push: a constant force on one body's centre for a while.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Push {
    /// The body (joint index).
    pub body: usize,
    /// Force (N, world frame).
    pub force_n: Vec3,
    /// Physics steps left.
    pub remaining_steps: u32,
}

impl ImitationEnv {
    /// Restarts the environment's random stream (the start times of its episodes) from
    /// `seed`; the episode in progress is left as it is.
    pub fn reseed(&mut self, seed: u64) {
        self.rng = Pcg64Mcg::seed_from_u64(seed);
    }

    /// An environment with its own random stream `seed`. Call [`ImitationEnv::reset`] first.
    pub fn new(model: Arc<EnvModel>, seed: u64) -> Result<Self> {
        let c = &model.character;
        let world = SimWorld::new(c, &model.sim, RootMode::Free)?;
        Ok(Self {
            world,
            rng: Pcg64Mcg::seed_from_u64(seed),
            reference: Reference::new(c),
            state: CharState::new(c),
            targets: Vec::with_capacity(c.num_joints()),
            scratch_pose: Pose::rest(c),
            scratch_vel: PoseVel::zero(c),
            scratch_kin: Kinematics::new(c),
            elapsed_secs: 0.0,
            start_time_secs: 0.0,
            time_limit_secs: model.episode.time_limit_secs,
            next_time_limit_secs: model.episode.time_limit_secs,
            counters: EnvCounters::default(),
            push: None,
            start_weights: None,
            start_outcomes: StartCounts::default(),
            pending_start_bin: None,
            model,
        })
    }

    /// The shared model.
    pub fn model(&self) -> &Arc<EnvModel> {
        &self.model
    }

    /// Sets the time limit (s) of the episodes started from now on, e.g. for a curriculum;
    /// the running episode keeps its own. `f64::INFINITY` means no limit; values that are
    /// not positive are ignored.
    pub fn set_time_limit_secs(&mut self, secs: f64) {
        if secs > 0.0 {
            self.next_time_limit_secs = secs;
        }
    }

    /// Fall-weighted starts (`start_sampler`): from now on, draws the episodes' starts by
    /// `weights` over the clip's phase bins instead of uniformly (with `random_start`), and
    /// records in which bin each started and whether it fell within one cycle.
    pub fn set_start_weights(&mut self, weights: Arc<StartWeights>) {
        if self.start_outcomes.bins() != weights.bins() {
            self.start_outcomes = StartCounts::new(weights.bins());
        }
        self.start_weights = Some(weights);
    }

    /// The outcomes of the starts recorded since the last call (none before
    /// [`ImitationEnv::set_start_weights`]), and clears them.
    pub fn take_start_outcomes(&mut self) -> StartCounts {
        let bins = self.start_outcomes.bins();
        std::mem::replace(&mut self.start_outcomes, StartCounts::new(bins))
    }

    /// Starts an episode at a clip time drawn as configured (uniform over the clip with
    /// reference state initialisation, or by the weights of fall-weighted starts once they
    /// are set) and writes the first observation.
    pub fn reset(&mut self, obs_out: &mut [f32]) {
        let duration = self.model.clip.duration_secs();
        let t = if self.model.episode.random_start {
            match &self.start_weights {
                Some(w) => w.sample(duration, &mut self.rng),
                None => self.rng.random_range(0.0..duration),
            }
        } else {
            self.model.episode.start_time_secs
        };
        self.reset_at(t, obs_out);
    }

    /// Starts an episode at clip time `time_secs` (a time that is not finite counts as 0)
    /// and writes the first observation.
    ///
    /// # Panics
    /// When `obs_out` is not [`EnvModel::obs_dim`] long.
    pub fn reset_at(&mut self, time_secs: f64, obs_out: &mut [f32]) {
        let time_secs = if time_secs.is_finite() {
            time_secs
        } else {
            0.0
        };
        let m = Arc::clone(&self.model);
        let c = &m.character;
        // `EnvModel::new` built this character once, so building it again cannot fail; if
        // it somehow did, the previous world is reused (and fully reset by `set_state`).
        if let Ok(w) = SimWorld::new(c, &m.sim, RootMode::Free) {
            self.world = w;
        }
        self.time_limit_secs = self.next_time_limit_secs;
        self.push = None;
        self.pending_start_bin = self
            .start_weights
            .as_ref()
            .map(|w| start_sampler::bin_of(time_secs, m.clip.duration_secs(), w.bins()));
        m.clip.sample_pose_into(time_secs, &mut self.scratch_pose);
        m.clip.sample_vel_into(time_secs, &mut self.scratch_vel);
        let root = self.scratch_pose.root_pos_m;
        let mut offset = Vec3::new(-root.x, 0.0, -root.z);
        self.scratch_pose.root_pos_m.x = 0.0;
        self.scratch_pose.root_pos_m.z = 0.0;
        self.scratch_kin
            .compute_with_vel(c, &self.scratch_pose, &self.scratch_vel);
        let lowest = self.scratch_kin.lowest_y(c, 0..c.num_joints());
        let clearance = m.episode.start_clearance_m;
        if lowest < clearance {
            let lift = clearance - lowest;
            self.scratch_pose.root_pos_m.y += lift;
            offset.y += lift;
            self.scratch_kin
                .compute_with_vel(c, &self.scratch_pose, &self.scratch_vel);
        }
        self.world
            .set_state(&self.scratch_pose, &self.scratch_vel, &self.scratch_kin);
        self.reference.start(c, &m.clip, time_secs, offset);
        self.world.read_state(&mut self.state);
        self.elapsed_secs = 0.0;
        self.start_time_secs = time_secs;
        self.counters.episodes += 1;
        self.write_obs(obs_out);
    }

    /// The control steps the running episode lasts when nothing ends it early: until its
    /// time limit, or, for a clip that does not loop, until the step that plays the clip past
    /// its end and hold time (a success), whichever comes first. `None` for a looping clip
    /// without a time limit. The test protocol normalises returns by it. The clocks are
    /// summed step by step as [`ImitationEnv::step`] sums them, so the count is exact.
    pub fn possible_steps(&self) -> Option<u64> {
        let m = &self.model;
        let dt = m.control_dt_secs();
        let clamp = m.clip.loop_mode() == LoopMode::Clamp;
        let end_secs = m.clip.duration_secs() + m.episode.hold_end_secs;
        if !clamp && !self.time_limit_secs.is_finite() {
            return None;
        }
        let (mut elapsed, mut t_ref, mut k) = (0.0f64, self.start_time_secs, 0u64);
        loop {
            k += 1;
            elapsed += dt;
            t_ref += dt;
            let done = (clamp && t_ref > end_secs)
                || elapsed + termination::TIME_EPS_SECS >= self.time_limit_secs;
            if done {
                return Some(k);
            }
        }
    }

    /// One control step with a physical action; writes the next observation. After a
    /// `done` other than [`Done::Running`], call `reset`.
    ///
    /// A fall ends the step at the physics step where it happens (as DeepMimic, which checks
    /// after every update); the episode clock still advances by the whole control step.
    ///
    /// # Panics
    /// When `action` is not [`EnvModel::act_dim`] long or `obs_out` not [`EnvModel::obs_dim`].
    pub fn step(&mut self, action: &[f32], obs_out: &mut [f32]) -> StepInfo {
        self.step_observed(action, obs_out, &mut |_| {})
    }

    /// [`ImitationEnv::step`], calling `after_physics_step(world)` after each of its physics
    /// steps (for recording the motion at the physics rate: `trainer export --fps`).
    ///
    /// # Panics
    /// As [`ImitationEnv::step`].
    pub fn step_observed(
        &mut self,
        action: &[f32],
        obs_out: &mut [f32],
        after_physics_step: &mut dyn FnMut(&SimWorld),
    ) -> StepInfo {
        let m = Arc::clone(&self.model);
        let c = &m.character;
        assert_eq!(action.len(), m.act_dim(), "action of the wrong length");
        let dt = m.control_dt_secs();
        // A non-finite action (a policy gone to NaN) never reaches the physics: the step ends
        // the episode as Invalid. Decoded, one NaN dimension was silently lost in the
        // axis-angle conversion and the episode went on.
        let action_finite = action.iter().all(|x| x.is_finite());
        if action_finite {
            if m.action_space.mode() == ActionMode::Residual {
                // The reference pose at the end of this control step, as the absolute targets
                // of DeepMimic's open-loop tracking would be.
                m.clip
                    .sample_pose_into(self.reference.time_secs() + dt, &mut self.scratch_pose);
                m.action_space
                    .decode_with_reference(action, &self.scratch_pose, &mut self.targets);
            } else {
                m.action_space.decode(action, &mut self.targets);
            }
        }
        let mut fall_contact = false;
        let substeps = if action_finite { m.substeps } else { 0 };
        for _ in 0..substeps {
            self.world.apply_pd(&self.targets);
            let push = self.active_push();
            self.world.set_push(push.map(|p| (p.body, p.force_n)));
            if let Some(p) = self.push.as_mut() {
                p.remaining_steps = p.remaining_steps.saturating_sub(1);
            }
            let t0 = Instant::now();
            self.world.step();
            self.counters.physics_nanos += t0.elapsed().as_nanos() as u64;
            self.counters.physics_steps += 1;
            after_physics_step(&self.world);
            fall_contact = self
                .world
                .ground_contact()
                .iter()
                .zip(&c.bodies)
                .any(|(touch, b)| *touch && b.fall_contact);
            if fall_contact {
                break;
            }
        }
        self.counters.steps += 1;
        self.elapsed_secs += dt;
        self.world.read_state(&mut self.state);
        let t_ref = self.reference.time_secs() + dt;
        self.reference.advance(
            c,
            &m.clip,
            t_ref,
            CycleSync {
                root: m.episode.sync_root_each_cycle,
                heading: m.episode.sync_heading_each_cycle,
            },
            self.state.root_pos_m(),
            self.state.root_rot(),
        );

        let valid = action_finite
            && self.state.is_finite()
            && self.state.max_speed_component() <= m.sim.max_body_speed;
        let root = self.state.root_pos_m();
        let pose_limit = m.episode.pose_termination_m;
        let pose_too_far = pose_limit > 0.0
            && self.elapsed_secs > 1.5 * dt
            && self
                .state
                .body_pos_m
                .iter()
                .zip(&self.reference.state().body_pos_m)
                .any(|(s, r)| s.distance_squared(*r) > pose_limit * pose_limit);
        let root_rot_off = m.episode.root_rot_fail
            && termination::root_rot_too_far(
                self.state.root_rot(),
                self.reference.state().root_rot(),
            );
        let o = StepObservation {
            fall_contact,
            pose_too_far,
            out_of_bounds: m.sim.off_the_ground(root),
            root_rot_off,
            valid,
            elapsed_secs: self.elapsed_secs,
            time_limit_secs: self.time_limit_secs,
            clip_finished: m.clip.loop_mode() == LoopMode::Clamp
                && t_ref > m.clip.duration_secs() + m.episode.hold_end_secs,
        };
        let done = termination::check(&o);
        let mut reward = if valid {
            // The reference stands on its origin's height (DeepMimic's `GetOriginPos()[1]`):
            // after a lifted start the height targets stay the clip's own, and the re-sync at
            // the next cycle drops the lift.
            m.reward.compute(
                c,
                &self.state,
                self.reference.state(),
                0.0,
                self.reference.offset_m().y,
            )
        } else {
            RewardTerms::default()
        };
        if done == Done::Fail {
            reward.total = 0.0;
        }
        self.record_start_outcome(done);
        if done == Done::Invalid {
            self.counters.invalid_episodes += 1;
            obs_out.fill(0.0);
        } else {
            self.write_obs(obs_out);
        }
        StepInfo {
            reward,
            done,
            pose_terminated: termination::ended_by_pose_limit(&o),
        }
    }

    /// Fall-weighted starts: the running episode's start falls within one cycle of the clip,
    /// or its outcome is known otherwise (it ended, or lived a cycle). An exploded episode
    /// says nothing about its start.
    fn record_start_outcome(&mut self, done: Done) {
        let Some(bin) = self.pending_start_bin else {
            return;
        };
        let lived_a_cycle = self.elapsed_secs >= self.model.clip.duration_secs();
        match done {
            Done::Invalid => self.pending_start_bin = None,
            Done::Fail => {
                self.start_outcomes.record(bin, true);
                self.pending_start_bin = None;
            }
            _ if done != Done::Running || lived_a_cycle => {
                self.start_outcomes.record(bin, false);
                self.pending_start_bin = None;
            }
            _ => {}
        }
    }

    fn write_obs(&self, out: &mut [f32]) {
        let phase = self.model.clip.phase(self.reference.time_secs()) as f32;
        obs::write(&self.state, phase, out);
    }

    /// Pushes body `body` (joint index) with a constant force `force_n` (N, world frame)
    /// on its centre for `duration_secs`, from the next physics step on (the impulse is
    /// `force_n · duration_secs`). Replaces a push in progress; a reset cancels it.
    pub fn push(&mut self, body: usize, force_n: Vec3, duration_secs: f64) {
        self.push = (body < self.model.character.num_joints()).then_some(Push {
            body,
            force_n,
            // Whole physics steps: 0.1 s at 240 Hz is exactly 24.
            remaining_steps: (duration_secs.max(0.0) * self.model.sim.sim_hz).round() as u32,
        });
    }

    /// [`ImitationEnv::push`] with the force given in the character's heading frame now (x
    /// forward, y up, z right; the root's rotation about the vertical only).
    pub fn push_heading(&mut self, body: usize, force_heading_n: Vec3, duration_secs: f64) {
        let heading = motion::math::heading_rot(self.state.root_rot());
        self.push(body, heading * force_heading_n, duration_secs);
    }

    /// The push in progress, if any.
    pub fn active_push(&self) -> Option<Push> {
        self.push.filter(|p| p.remaining_steps > 0)
    }

    /// Per body: whether it touched the ground in the last physics step.
    pub fn ground_contacts(&self) -> &[bool] {
        self.world.ground_contact()
    }

    /// The simulated character's state.
    pub fn state(&self) -> &CharState {
        &self.state
    }

    /// The reference.
    pub fn reference(&self) -> &Reference {
        &self.reference
    }

    /// Seconds since the episode started.
    pub fn elapsed_secs(&self) -> f64 {
        self.elapsed_secs
    }

    /// Life-time counters.
    pub fn counters(&self) -> EnvCounters {
        self.counters
    }

    /// The underlying world (for measurements: torque reports, contacts).
    pub fn world(&self) -> &SimWorld {
        &self.world
    }
}
