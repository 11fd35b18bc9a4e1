//! The test protocol (DeepMimic's, docs/DEEPMIMIC.md §6; success rate and MPJPE as PHC's,
//! docs/PEERS.md §4): deterministic episodes of `[train] test_episode_secs` from random reference times, ended only
//! by falls (no pose termination); normalised return = mean undiscounted return / the
//! episode's control steps (600 for 20 s at 30 Hz). A clip that does not loop ends as a
//! success once played past its end, so each episode could last only the steps from its
//! start to there: its normalised return is the returns' sum over those steps' sum.

use std::sync::Arc;

use serde::{Deserialize, Serialize};
use sim::vec_env::in_pool;
use sim::{Done, EnvModel, ImitationEnv};

use crate::error::{Error, Result};

/// Results of a test phase.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct EvalReport {
    /// Episodes run.
    pub episodes: usize,
    /// Mean undiscounted return.
    pub mean_return: f64,
    /// `mean_return` / control steps per test episode; for a clip that does not loop, the
    /// summed return / the summed steps each episode could last (to the clip's end and
    /// hold time, at most the test length).
    pub normalized_return: f64,
    /// Mean episode length (control steps).
    pub episode_len_mean: f64,
    /// Episodes that ended in a fall (invalid episodes included).
    pub falls: usize,
    /// Episodes whose simulation became invalid (non-finite state or exploded velocities):
    /// counted as falls, and here on their own.
    pub invalid_episodes: usize,
    /// The pose limit the episodes ran with (m; `[episode] pose_termination_m`): 0, none,
    /// in the test protocol; the training's with `trainer eval --pose-termination`.
    #[serde(default)]
    pub pose_termination_m: f32,
    /// Of the falls, the episodes that only the pose limit ended.
    #[serde(default)]
    pub pose_terminations: usize,
    /// Fraction of episodes that neither fell nor strayed: mean body distance to the
    /// reference ≤ 0.5 m at every step (the PHC/UHC rule).
    pub success_rate: f64,
    /// Global mean per-joint position error (mm), over all test steps.
    pub mpjpe_mm: f64,
    /// Root-relative mean per-joint position error (mm).
    pub mpjpe_local_mm: f64,
    /// Time the simulated character is airborne per cycle of the clip (s), over all test
    /// steps (rule: `motion::airborne`).
    pub airborne_secs_per_cycle: f64,
    /// The same for the clip itself, played kinematically over one cycle.
    pub clip_airborne_secs_per_cycle: f64,
    /// Time the simulated character is in flight per cycle of the clip (s): every body at
    /// least 3 cm above the ground, counted only in unbroken spans of at least 0.1 s (rule:
    /// `motion::airborne`), over all test steps.
    #[serde(default)]
    pub flight_secs_per_cycle: f64,
    /// The same for the clip itself, played kinematically over one cycle.
    #[serde(default)]
    pub clip_flight_secs_per_cycle: f64,
    /// The simulated root's highest point above standing (m), averaged over episodes.
    pub peak_root_height_m: f64,
    /// The clip's root's highest point above standing (m).
    pub clip_peak_root_height_m: f64,
    /// Mean sideways offset of the simulated centre of mass from the reference's (m), along
    /// the reference's heading-frame right (+z rotated by its heading): + = to the
    /// character's right. Over all test steps, that is over whole gait cycles.
    pub com_lateral_offset_m: f64,
    /// Root mean square of that offset (m): how far it swings either way.
    pub com_lateral_rms_m: f64,
}

/// The episode model of the test protocol: `model` with the test length, random starts and
/// no pose termination.
pub fn test_model(model: &EnvModel, secs: f64) -> sim::Result<Arc<EnvModel>> {
    let episode = sim::EpisodeConfig {
        time_limit_secs: secs,
        random_start: true,
        pose_termination_m: 0.0,
        ..model.episode.clone()
    };
    Ok(Arc::new(model.with_episode(episode)?))
}

/// A batched deterministic policy: `(observations, rows, physical actions out)`.
pub type ActFn<'a> = dyn FnMut(&[f32], usize, &mut [f32]) + 'a;

/// How a test episode ended (serialised as its [`EpisodeEnd::name`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EpisodeEnd {
    /// It lasted the test's length.
    TimeLimit,
    /// A clip that does not loop was played to its end (and held).
    ClipEnd,
    /// A fall-contact body touched the ground (or the root left the ground's bounds).
    Fall,
    /// The pose limit ended it (only with `trainer eval --pose-termination`).
    PoseLimit,
    /// The simulation became invalid (non-finite state or exploded velocities).
    Invalid,
}

impl EpisodeEnd {
    /// Its name as the JSON report spells it.
    pub fn name(self) -> &'static str {
        match self {
            Self::TimeLimit => "time_limit",
            Self::ClipEnd => "clip_end",
            Self::Fall => "fall",
            Self::PoseLimit => "pose_limit",
            Self::Invalid => "invalid",
        }
    }
}

impl Serialize for EpisodeEnd {
    fn serialize<S: serde::Serializer>(
        &self,
        serializer: S,
    ) -> std::result::Result<S::Ok, S::Error> {
        serializer.serialize_str(self.name())
    }
}

/// One test episode: where in the clip it started, how long it lasted and how it ended.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct EpisodeRecord {
    /// The episode's index in the test (its start comes from the stream
    /// `env_seed(seed, index)`).
    pub index: usize,
    /// The clip time it started at, as a fraction of the clip's duration.
    pub start_phase: f64,
    /// Control steps it lasted.
    pub steps: usize,
    /// Its undiscounted return over the control steps it could last (the test's for a
    /// looping clip): its share of the report's normalised return.
    pub normalized_return: f64,
    /// How it ended.
    pub end: EpisodeEnd,
}

/// Runs `episodes` deterministic episodes; `act(obs, rows, actions)` writes physical actions
/// for `rows` observations. Episodes run side by side in rayon's global pool. An
/// environment that cannot be built, or a clip the character cannot play, is an error: every
/// episode asked for is run or none is.
pub fn evaluate(
    model: &Arc<EnvModel>,
    episodes: usize,
    seed: u64,
    act: &mut ActFn<'_>,
) -> Result<EvalReport> {
    evaluate_part(None, model, 0..episodes, seed, act)?.report(model)
}

/// [`evaluate`], with every episode's record, in the order of their indices.
pub fn evaluate_episodes(
    model: &Arc<EnvModel>,
    episodes: usize,
    seed: u64,
    act: &mut ActFn<'_>,
) -> Result<(EvalReport, Vec<EpisodeRecord>)> {
    let (sums, records) = run_part(None, model, 0..episodes, seed, act)?;
    Ok((sums.report(model)?, records))
}

/// The episodes `range` of a test of `seed` (episode `i` starts from the stream
/// `env_seed(seed, i)` whichever part runs it), as sums that add up over parts: several
/// ranks each run a part, sum them ([`EvalSums::to_vec`]) and report the whole test. The
/// episodes step side by side in `pool` (`None`: rayon's global pool); `act` runs here.
pub fn evaluate_part(
    pool: Option<&rayon::ThreadPool>,
    model: &Arc<EnvModel>,
    range: std::ops::Range<usize>,
    seed: u64,
    act: &mut ActFn<'_>,
) -> Result<EvalSums> {
    Ok(run_part(pool, model, range, seed, act)?.0)
}

/// [`evaluate_part`], with the episodes' records.
fn run_part(
    pool: Option<&rayon::ThreadPool>,
    model: &Arc<EnvModel>,
    range: std::ops::Range<usize>,
    seed: u64,
    act: &mut ActFn<'_>,
) -> Result<(EvalSums, Vec<EpisodeRecord>)> {
    use rayon::prelude::*;
    let (d, a) = (model.obs_dim(), model.act_dim());
    let episodes = range.len();
    let first = range.start;
    let mut envs = range
        .map(|i| {
            ImitationEnv::new(model.clone(), sim::vec_env::env_seed(seed, i))
                .map_err(|e| Error::env(format!("building test environment {i}"), e))
        })
        .collect::<Result<Vec<ImitationEnv>>>()?;
    let n = envs.len();
    let mut obs = vec![0.0f32; n * d];
    in_pool(pool, || {
        envs.par_iter_mut()
            .zip(obs.par_chunks_mut(d))
            .for_each(|(e, o)| e.reset(o));
    });
    let steps_max = (model.episode.time_limit_secs * model.sim.control_hz)
        .round()
        .max(1.0);
    let possible: Vec<f64> = envs
        .iter()
        .map(|e| e.possible_steps().map_or(steps_max, |k| k as f64))
        .collect();
    let duration_secs = model.clip.duration_secs();
    let start_phase: Vec<f64> = envs
        .iter()
        .map(|e| e.reference().time_secs() / duration_secs)
        .collect();
    let mut end = vec![EpisodeEnd::TimeLimit; n];
    let mut actions = vec![0.0f32; n * a];
    let mut active = vec![true; n];
    let mut ret = vec![0.0f64; n];
    let mut len = vec![0usize; n];
    let mut fell = vec![false; n];
    let mut invalid = vec![false; n];
    let mut pose_ended = vec![false; n];
    let mut strayed = vec![false; n];
    let c = &model.character;
    let mut tally = Tally::new(c, model.control_dt_secs(), n);
    // Per episode, the root's highest point (m).
    let mut peak_root_m = vec![f32::NEG_INFINITY; n];
    while active.iter().any(|x| *x) {
        act(&obs, n, &mut actions);
        let infos: Vec<Option<sim::StepInfo>> = in_pool(pool, || {
            envs.par_iter_mut()
                .zip(obs.par_chunks_mut(d))
                .zip(actions.par_chunks(a))
                .zip(active.par_iter())
                .map(|(((e, o), act), on)| if *on { Some(e.step(act, o)) } else { None })
                .collect()
        });
        for (i, info) in infos.into_iter().enumerate() {
            let Some(info) = info else { continue };
            ret[i] += f64::from(info.reward.total);
            len[i] += 1;
            let s = envs[i].state();
            let body_err_m = tally.add(c, i, s, envs[i].reference().state());
            peak_root_m[i] = peak_root_m[i].max(s.root_pos_m().y);
            if len[i] > 1 && body_err_m > STRAYED_BODY_ERR_M {
                strayed[i] = true;
            }
            if info.done != Done::Running {
                active[i] = false;
                fell[i] = matches!(info.done, Done::Fail | Done::Invalid);
                invalid[i] = info.done == Done::Invalid;
                pose_ended[i] = info.pose_terminated;
                end[i] = match info.done {
                    Done::Invalid => EpisodeEnd::Invalid,
                    Done::Fail if info.pose_terminated => EpisodeEnd::PoseLimit,
                    Done::Fail => EpisodeEnd::Fall,
                    Done::Success => EpisodeEnd::ClipEnd,
                    Done::TimeLimit | Done::Running => EpisodeEnd::TimeLimit,
                };
            }
        }
    }
    let standing_m = motion::airborne::standing_root_height_m(c);
    let flight = tally.flight_counts();
    let count = |v: &[bool]| v.iter().filter(|x| **x).count() as f64;
    let records = (0..n)
        .map(|i| EpisodeRecord {
            index: first + i,
            start_phase: start_phase[i],
            steps: len[i],
            normalized_return: ret[i] / possible[i].max(1.0),
            end: end[i],
        })
        .collect();
    let sums = EvalSums {
        episodes: episodes as f64,
        ret: ret.iter().sum(),
        len: len.iter().sum::<usize>() as f64,
        falls: count(&fell),
        invalid: count(&invalid),
        pose_terminations: count(&pose_ended),
        successes: fell
            .iter()
            .zip(&strayed)
            .filter(|(f, s)| !**f && !**s)
            .count() as f64,
        peak_root_above_standing_m: peak_root_m.iter().map(|&y| f64::from(y - standing_m)).sum(),
        steps: tally.steps as f64,
        mpjpe_m: tally.mpjpe_sum_m,
        mpjpe_local_m: tally.mpjpe_local_sum_m,
        lateral_m: tally.lateral_sum_m,
        lateral_sq_m2: tally.lateral_sq_m2,
        flight_samples: flight.samples as f64,
        flight_airborne: flight.airborne as f64,
        flight_spans: flight.flight as f64,
        possible_steps: possible.iter().sum(),
    };
    Ok((sums, records))
}

/// A test's sums over its episodes and steps: what adds up when parts of a test run on
/// several ranks.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EvalSums {
    /// Episodes.
    pub episodes: f64,
    /// Undiscounted returns.
    pub ret: f64,
    /// Episode lengths (control steps).
    pub len: f64,
    /// Falls (invalid episodes included).
    pub falls: f64,
    /// Invalid episodes.
    pub invalid: f64,
    /// Episodes that only the pose limit ended.
    pub pose_terminations: f64,
    /// Episodes that neither fell nor strayed.
    pub successes: f64,
    /// Per episode, the root's highest point above standing (m).
    pub peak_root_above_standing_m: f64,
    /// Test steps.
    pub steps: f64,
    /// Per step, the mean joint position error (m).
    pub mpjpe_m: f64,
    /// Per step, the root-relative one (m).
    pub mpjpe_local_m: f64,
    /// Per step, the centre of mass's lateral offset (m).
    pub lateral_m: f64,
    /// Per step, its square (m²).
    pub lateral_sq_m2: f64,
    /// Flight meter samples.
    pub flight_samples: f64,
    /// Of those, airborne.
    pub flight_airborne: f64,
    /// Of those, in flight (spans of at least 0.1 s at least 3 cm up).
    pub flight_spans: f64,
    /// Per episode, the control steps it could last ([`sim::ImitationEnv::possible_steps`]).
    pub possible_steps: f64,
}

impl EvalSums {
    /// The sums in a fixed order, for summing over ranks.
    pub fn to_vec(self) -> Vec<f64> {
        vec![
            self.episodes,
            self.ret,
            self.len,
            self.falls,
            self.invalid,
            self.successes,
            self.peak_root_above_standing_m,
            self.steps,
            self.mpjpe_m,
            self.mpjpe_local_m,
            self.lateral_m,
            self.lateral_sq_m2,
            self.flight_samples,
            self.flight_airborne,
            self.pose_terminations,
            self.flight_spans,
            self.possible_steps,
        ]
    }

    /// The inverse of [`EvalSums::to_vec`].
    pub fn from_vec(v: &[f64]) -> Self {
        let g = |i: usize| v.get(i).copied().unwrap_or(0.0);
        Self {
            episodes: g(0),
            ret: g(1),
            len: g(2),
            falls: g(3),
            invalid: g(4),
            successes: g(5),
            peak_root_above_standing_m: g(6),
            steps: g(7),
            mpjpe_m: g(8),
            mpjpe_local_m: g(9),
            lateral_m: g(10),
            lateral_sq_m2: g(11),
            flight_samples: g(12),
            flight_airborne: g(13),
            pose_terminations: g(14),
            flight_spans: g(15),
            possible_steps: g(16),
        }
    }

    /// The test's report, with the clip's own flight for comparison.
    pub fn report(&self, model: &EnvModel) -> Result<EvalReport> {
        let c = &model.character;
        let steps_max = (model.episode.time_limit_secs * model.sim.control_hz)
            .round()
            .max(1.0);
        let k = self.episodes.max(1.0);
        let mean_return = self.ret / k;
        let mut meter = motion::airborne::FlightMeter::new(c, model.control_dt_secs());
        meter.add_counts(motion::airborne::FlightCounts {
            samples: self.flight_samples as u64,
            airborne: self.flight_airborne as u64,
            flight: self.flight_spans as u64,
        });
        let sim_flight = meter.flight(model.clip.duration_secs());
        let err_n = self.steps.max(1.0);
        let clip_flight =
            motion::airborne::clip_flight(c, &model.clip).map_err(|source| Error::Motion {
                what: "measuring the clip's own flight",
                source,
            })?;
        Ok(EvalReport {
            episodes: self.episodes as usize,
            mean_return,
            normalized_return: if model.clip.loop_mode() == motion::LoopMode::Wrap {
                // Every episode could last the whole test.
                mean_return / steps_max
            } else {
                self.ret / self.possible_steps.max(1.0)
            },
            episode_len_mean: self.len / k,
            falls: self.falls as usize,
            invalid_episodes: self.invalid as usize,
            pose_termination_m: model.episode.pose_termination_m,
            pose_terminations: self.pose_terminations as usize,
            success_rate: self.successes / k,
            mpjpe_mm: 1000.0 * self.mpjpe_m / err_n,
            mpjpe_local_mm: 1000.0 * self.mpjpe_local_m / err_n,
            airborne_secs_per_cycle: sim_flight.airborne_secs_per_cycle,
            clip_airborne_secs_per_cycle: clip_flight.airborne_secs_per_cycle,
            flight_secs_per_cycle: sim_flight.flight_secs_per_cycle,
            clip_flight_secs_per_cycle: clip_flight.flight_secs_per_cycle,
            peak_root_height_m: self.peak_root_above_standing_m / k,
            clip_peak_root_height_m: clip_flight.peak_root_height_m,
            com_lateral_offset_m: self.lateral_m / err_n,
            com_lateral_rms_m: (self.lateral_sq_m2 / err_n).sqrt(),
        })
    }
}

/// An episode whose mean body-position error exceeds this (m) at any step after its first
/// has strayed from the clip: it does not count as a success even without a fall.
const STRAYED_BODY_ERR_M: f64 = 0.5;

/// Sums over every test step of every episode, for the report's means.
struct Tally {
    /// Steps added.
    steps: u64,
    /// Per step, the mean joint-position error (m), summed: world frame and root-relative.
    mpjpe_sum_m: f64,
    mpjpe_local_sum_m: f64,
    /// The centre of mass's offset from the clip's along the clip's right (m), and its
    /// square, summed.
    lateral_sum_m: f64,
    lateral_sq_m2: f64,
    /// Airborne time and flight of the simulated character, one meter per episode (flight
    /// spans run within an episode).
    flight: Vec<motion::airborne::FlightMeter>,
    /// Scratch: the bodies' transforms.
    bodies: Vec<motion::Transform>,
}

impl Tally {
    fn new(c: &motion::Character, control_dt_secs: f64, episodes: usize) -> Self {
        Self {
            steps: 0,
            mpjpe_sum_m: 0.0,
            mpjpe_local_sum_m: 0.0,
            lateral_sum_m: 0.0,
            lateral_sq_m2: 0.0,
            flight: vec![motion::airborne::FlightMeter::new(c, control_dt_secs); episodes],
            bodies: vec![motion::Transform::default(); c.num_joints()],
        }
    }

    /// The flight counts of every episode, added up.
    fn flight_counts(&self) -> motion::airborne::FlightCounts {
        let mut sum = motion::airborne::FlightCounts::default();
        for m in &self.flight {
            sum += m.counts();
        }
        sum
    }

    /// Adds one step of episode `episode`'s simulated state `s` against the reference `r`;
    /// returns the step's mean body-position error (m).
    fn add(
        &mut self,
        c: &motion::Character,
        episode: usize,
        s: &sim::CharState,
        r: &sim::CharState,
    ) -> f64 {
        let nj = c.num_joints();
        let (mut g, mut l, mut body) = (0.0f64, 0.0f64, 0.0f64);
        for j in 0..nj {
            g += f64::from(s.joint_pos_m[j].distance(r.joint_pos_m[j]));
            let ls = s.joint_pos_m[j] - s.root_pos_m();
            let lr = r.joint_pos_m[j] - r.root_pos_m();
            l += f64::from(ls.distance(lr));
            body += f64::from(s.body_pos_m[j].distance(r.body_pos_m[j]));
        }
        for ((t, p), q) in self.bodies.iter_mut().zip(&s.body_pos_m).zip(&s.body_rot) {
            t.translation = *p;
            t.rotation = *q;
        }
        let lowest_m = motion::airborne::lowest_point_m(c, &self.bodies);
        if let Some(m) = self.flight.get_mut(episode) {
            m.add(lowest_m, s.root_pos_m().y);
        }
        let right = motion::math::heading_rot(r.root_rot()) * glam::Vec3::Z;
        let lateral_m = f64::from((s.com_m(c) - r.com_m(c)).dot(right));
        self.lateral_sum_m += lateral_m;
        self.lateral_sq_m2 += lateral_m * lateral_m;
        self.mpjpe_sum_m += g / nj as f64;
        self.mpjpe_local_sum_m += l / nj as f64;
        self.steps += 1;
        body / nj as f64
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, reason = "test code")]
    use super::*;
    use motion::LoopMode;

    /// A 1 s clip holding the humanoid's rest pose, standing 1 mm up, and the policy that
    /// holds it (its PD targets are the pose): the character stands through every episode.
    fn still(loop_mode: LoopMode, test_secs: f64) -> (Arc<EnvModel>, Vec<f32>) {
        let c = motion::character_toml::load(&test_data::humanoid_file()).unwrap();
        let mut pose = motion::Pose::rest(&c);
        let mut kin = motion::Kinematics::new(&c);
        kin.compute(&c, &pose);
        pose.root_pos_m.y = 0.001 - kin.lowest_y(&c, 0..c.num_joints());
        let clip = motion::MotionClip::new(
            "still pose",
            loop_mode,
            vec![pose.clone(), pose.clone()],
            vec![1.0, 1.0],
            6.0,
        )
        .unwrap();
        let model = EnvModel::new(
            &c,
            clip,
            sim::SimConfig::default(),
            sim::EpisodeConfig::default(),
            &sim::RewardConfig::default(),
        )
        .unwrap();
        let mut action = vec![0.0; model.act_dim()];
        model.action_space.encode_pose(&pose, &mut action);
        (test_model(&model, test_secs).unwrap(), action)
    }

    fn run(model: &Arc<EnvModel>, action: &[f32]) -> (EvalSums, EvalReport) {
        let a = action.len();
        let mut act = |_: &[f32], rows: usize, out: &mut [f32]| {
            for r in 0..rows {
                out[r * a..(r + 1) * a].copy_from_slice(action);
            }
        };
        let sums = evaluate_part(None, model, 0..4, 7, &mut act).unwrap();
        (sums, sums.report(model).unwrap())
    }

    #[test]
    fn a_clip_that_does_not_loop_is_normalised_by_the_steps_it_allows() {
        // Clamped: each episode ends as a success at the clip's end, after at most 31 of the
        // test's 600 steps (random starts in [0, 1) s). Standing through all of them, the
        // possible steps are the steps run, and the NR is the mean reward per step, close
        // to 1 (the standing test's per-step reward is above 0.9), not about 15/600.
        let (model, action) = still(LoopMode::Clamp, 20.0);
        let (sums, report) = run(&model, &action);
        assert_eq!(report.falls, 0);
        assert_eq!(sums.possible_steps, sums.len);
        assert!(sums.len <= 4.0 * 31.0, "{}", sums.len);
        assert_eq!(report.normalized_return, sums.ret / sums.len);
        assert!(report.normalized_return > 0.9, "{report:?}");
    }

    #[test]
    fn the_episode_records_add_up_to_the_report() {
        // Standing through a 2 s test of a looping clip: each record lasts the test's 60
        // steps to its time limit, starts where its reference started, and the report's
        // normalised return is the records' mean (every episode could last 60 steps).
        let (model, action) = still(LoopMode::Wrap, 2.0);
        let a = action.len();
        let mut act = |_: &[f32], rows: usize, out: &mut [f32]| {
            for r in 0..rows {
                out[r * a..(r + 1) * a].copy_from_slice(&action);
            }
        };
        let (report, records) = evaluate_episodes(&model, 4, 7, &mut act).unwrap();
        let (_, alone) = run(&model, &action);
        assert_eq!(report, alone, "the records change nothing in the report");
        assert_eq!(records.len(), 4);
        for (i, r) in records.iter().enumerate() {
            assert_eq!((r.index, r.steps, r.end), (i, 60, EpisodeEnd::TimeLimit));
            assert!((0.0..1.0).contains(&r.start_phase), "{r:?}");
            // The start comes from the stream env_seed(7, i), drawn as ImitationEnv::reset
            // draws it.
            let mut env = ImitationEnv::new(model.clone(), sim::vec_env::env_seed(7, i)).unwrap();
            let mut obs = vec![0.0; model.obs_dim()];
            env.reset(&mut obs);
            let phase = env.reference().time_secs() / model.clip.duration_secs();
            assert_eq!(r.start_phase, phase);
        }
        let mean = records.iter().map(|r| r.normalized_return).sum::<f64>() / 4.0;
        assert!(
            (mean - report.normalized_return).abs() < 1e-12,
            "{mean} {report:?}"
        );
    }

    #[test]
    fn a_looping_clip_is_normalised_by_the_test_length() {
        // Looping: every episode could last the whole test, here 2 s: 60 steps at 30 Hz.
        let (model, action) = still(LoopMode::Wrap, 2.0);
        let (sums, report) = run(&model, &action);
        assert_eq!(sums.possible_steps, 4.0 * 60.0);
        assert_eq!(report.normalized_return, report.mean_return / 60.0);
    }
}
