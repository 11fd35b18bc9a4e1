//! A recorded rollout: a trained policy played deterministically in its run's own
//! environment, the simulated character's pose (and body and joint positions) kept at a
//! frame rate that divides the physics rate, with pushes given on the way (what
//! `trainer export` writes as a BVH take or a DeepMimic clip).

use glam::Vec3;
use motion::{Character, Kinematics, Pose};
use sim::{CharState, Done, ImitationEnv};

use crate::error::{Error, Result};
use crate::push_spec::{PushSpec, resolve_all};
use crate::run::TrainedRun;

/// What to record.
#[derive(Clone, Debug, PartialEq)]
pub struct RecordSpec {
    /// Seconds of motion (fewer when the character falls: the recording ends there).
    pub secs: f64,
    /// Start at this phase of the clip, 0 to 1 (when `seed` is `None`).
    pub start_phase: f64,
    /// Start where test episode 0 of `trainer eval --seed N` starts (a random clip time).
    pub seed: Option<u64>,
    /// Physics steps per recorded frame ([`physics_steps_per_frame`]).
    pub steps_per_frame: u64,
    /// Pushes given on the way.
    pub pushes: Vec<PushSpec>,
}

/// The simulated motion, one entry per frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Recording {
    /// The character's pose at each frame.
    pub poses: Vec<Pose>,
    /// Body centres (m) of the simulation at each frame.
    pub body_pos_m: Vec<Vec<Vec3>>,
    /// Joint origins (m) of the simulation at each frame.
    pub joint_pos_m: Vec<Vec<Vec3>>,
    /// Seconds recorded.
    pub secs: f64,
    /// Why the recording stopped.
    pub end: End,
}

/// Why a recording ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum End {
    /// After the seconds asked for.
    Complete,
    /// The character fell.
    Fell,
    /// The simulation became invalid (non-finite or exploding); its last step is dropped.
    Invalid,
}

impl Recording {
    fn add(&mut self, c: &Character, state: &CharState) {
        let mut pose = Pose::rest(c);
        state.pose_into(c, &mut pose);
        self.poses.push(pose);
        self.body_pos_m.push(state.body_pos_m.clone());
        self.joint_pos_m.push(state.joint_pos_m.clone());
    }

    fn truncate(&mut self, frames: usize) {
        self.poses.truncate(frames);
        self.body_pos_m.truncate(frames);
        self.joint_pos_m.truncate(frames);
    }
}

/// Physics steps per recorded frame: `sim_hz / fps` (`fps` defaults to the control rate),
/// which must be a whole number.
pub fn physics_steps_per_frame(sim_hz: f64, control_hz: f64, fps: Option<f64>) -> Result<u64> {
    let fps = fps.unwrap_or(control_hz);
    let k = sim_hz / fps;
    if fps > 0.0 && fps.is_finite() && (k - k.round()).abs() < 1e-9 && k.round() >= 1.0 {
        return Ok(k.round() as u64);
    }
    Err(Error::arg(
        format!("--fps {fps}"),
        format!(
            "the frame rate must divide the run's physics rate ({sim_hz} Hz), e.g. \
             {control_hz} (the control rate) or {sim_hz}"
        ),
    ))
}

/// Plays `run`'s policy as `spec` asks and records the motion.
pub fn record(run: &mut TrainedRun, spec: &RecordSpec) -> Result<Recording> {
    if !(spec.secs > 0.0 && spec.secs.is_finite()) {
        return Err(Error::arg(
            format!("--secs {}", spec.secs),
            "expected a positive number of seconds",
        ));
    }
    if !(0.0..=1.0).contains(&spec.start_phase) {
        return Err(Error::arg(
            format!("--start-phase {}", spec.start_phase),
            "expected a phase from 0 to 1",
        ));
    }
    let c = run.model.character.clone();
    let pushes = resolve_all(&spec.pushes, &c)?;
    let episode = sim::EpisodeConfig {
        time_limit_secs: spec.secs,
        random_start: spec.seed.is_some(),
        start_time_secs: spec.start_phase * run.model.clip.duration_secs(),
        pose_termination_m: 0.0,
        ..run.model.episode.clone()
    };
    let model = run.model_with(episode)?;
    let seed = sim::vec_env::env_seed(spec.seed.unwrap_or(0), 0);
    let mut env = ImitationEnv::new(model.clone(), seed)
        .map_err(|e| Error::env("building the environment", e))?;
    let mut obs = vec![0.0f32; model.obs_dim()];
    let mut action = vec![0.0f32; model.act_dim()];
    env.reset(&mut obs);
    let mut rec = Recording {
        poses: Vec::new(),
        body_pos_m: Vec::new(),
        joint_pos_m: Vec::new(),
        secs: 0.0,
        end: End::Complete,
    };
    rec.add(&c, env.state());
    let mut physics_steps = 0u64;
    let mut scratch = CharState::new(&c);
    // In start order and never overlapping (resolve_all checks), so each push is given in
    // full before the next replaces it.
    let mut pending = pushes.into_iter().peekable();
    let steps_per_frame = spec.steps_per_frame.max(1);
    let frame_secs = steps_per_frame as f64 / model.sim.sim_hz;
    loop {
        let t = env.elapsed_secs();
        if let Some(p) = pending.next_if(|p| p.at_secs <= t + 1e-9) {
            env.push_heading(p.body, p.force_heading_n, p.secs);
        }
        run.act_rows(&obs, 1, &mut action);
        let frames_before = rec.poses.len();
        let info = env.step_observed(&action, &mut obs, &mut |world| {
            physics_steps += 1;
            if physics_steps.is_multiple_of(steps_per_frame) {
                world.read_state(&mut scratch);
                rec.add(&c, &scratch);
            }
        });
        match info.done {
            Done::Running => {}
            Done::Fail => {
                rec.end = End::Fell;
                break;
            }
            Done::Invalid => {
                // The step's frames may hold non-finite numbers: keep the motion up to it.
                rec.truncate(frames_before);
                rec.end = End::Invalid;
                break;
            }
            _ => break,
        }
    }
    // A fall ends its control step at the physics step where it happens: the frames say
    // how long the motion is.
    rec.secs = (rec.poses.len() - 1) as f64 * frame_secs;
    Ok(rec)
}

/// Largest distance (m) between the bodies of `poses` (the character's forward
/// kinematics) and `bodies`, frame by frame: how far a written clip read back lies from
/// the recording.
pub fn clip_error_m(c: &Character, poses: &[Pose], bodies: &[Vec<Vec3>]) -> f32 {
    let mut k = Kinematics::new(c);
    let mut worst = 0.0f32;
    for (pose, want) in poses.iter().zip(bodies) {
        k.compute(c, pose);
        for (t, w) in k.world_from_body.iter().zip(want) {
            worst = worst.max(t.translation.distance(*w));
        }
    }
    worst
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_frame_rate_must_divide_the_physics_rate() {
        assert_eq!(physics_steps_per_frame(120.0, 30.0, None).unwrap(), 4);
        assert_eq!(
            physics_steps_per_frame(120.0, 30.0, Some(120.0)).unwrap(),
            1
        );
        assert_eq!(
            physics_steps_per_frame(1200.0, 30.0, Some(60.0)).unwrap(),
            20
        );
        for bad in [25.0, 240.0, 0.0, -30.0, f64::NAN] {
            let err = physics_steps_per_frame(120.0, 30.0, Some(bad)).unwrap_err();
            assert!(err.to_string().contains("must divide"), "{err}");
        }
    }
}
