//! The push test (`trainer eval --push-test`): the largest push a policy survives, DeepMimic's protocol
//! (paper §9, Table 3: a force on the pelvis for 0.2 s; the humanoid's walk survives 240 N
//! forward and 300 N sideways).
//!
//! For each direction in the character's heading frame (forward, backward, left, right) and
//! each of several push phases of the clip, one deterministic episode per trial: start
//! `SETTLE_SECS` before the push phase, push the body with the force for the push's
//! duration, then watch `SURVIVE_SECS`; a fall (or an invalid simulation) before then
//! fails the trial. The largest force survived is found by bisection between 0 and
//! `MAX_FORCE_N` to `RESOLUTION_N` (assuming a policy that survives a push survives any
//! smaller one in the same direction and phase). The headline per direction is the force
//! survived at every phase (the minimum over phases).

use std::sync::Arc;

use glam::Vec3;
use rayon::prelude::*;
use serde::Serialize;
use sim::{Done, EnvModel, ImitationEnv};

use crate::error::{Error, Result};

/// Seconds of the policy's own motion before the push.
pub const SETTLE_SECS: f64 = 0.5;
/// Seconds after the push's end that the character must stay up.
pub const SURVIVE_SECS: f64 = sim::PUSH_SURVIVAL_SECS;
/// Upper end of the bisection (N): about 15 times DeepMimic's walk figures.
pub const MAX_FORCE_N: f64 = 4000.0;
/// The bisection stops when the bracket is this narrow (N).
pub const RESOLUTION_N: f64 = 5.0;

/// The four push directions, in the character's heading frame (x forward, z right).
pub const DIRECTIONS: [(&str, Vec3); 4] = [
    ("forward", Vec3::X),
    ("backward", Vec3::NEG_X),
    ("left", Vec3::NEG_Z),
    ("right", Vec3::Z),
];

/// What a push test measures.
#[derive(Clone, Debug, PartialEq)]
pub struct PushTestConfig {
    /// The pushed body (joint index).
    pub body: usize,
    /// Its name.
    pub body_name: String,
    /// Push duration (s).
    pub push_secs: f64,
    /// Push phases, evenly spread over the clip (`k / phases` for a looping clip; over the
    /// phases whose trial fits for one that does not loop).
    pub phases: usize,
}

/// One direction's result.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DirectionResult {
    /// forward, backward, left or right.
    pub direction: String,
    /// The largest force (N) survived at every phase (the minimum of `per_phase_n`).
    pub survived_n: f64,
    /// Its mean over the phases (N).
    pub mean_n: f64,
    /// Per phase, the largest force survived (N); `MAX_FORCE_N` when even that was survived.
    pub per_phase_n: Vec<f64>,
    /// Phases at which the character fell without any push (their force is 0).
    pub falls_unpushed: usize,
}

/// The whole test.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PushTestReport {
    /// Pushed body.
    pub body: String,
    /// Push duration (s).
    pub push_secs: f64,
    /// Seconds of the policy's own motion before the push.
    pub settle_secs: f64,
    /// Seconds after the push without a fall for a trial to survive.
    pub survive_secs: f64,
    /// Push phases.
    pub phases: Vec<f64>,
    /// Upper end of the bisection (N).
    pub max_force_n: f64,
    /// Width of the bisection's final bracket (N).
    pub resolution_n: f64,
    /// Per direction.
    pub directions: Vec<DirectionResult>,
}

/// The episode model of a trial: no random start, no pose termination, long enough.
fn trial_model(model: &EnvModel, push_secs: f64) -> Result<Arc<EnvModel>> {
    let episode = sim::EpisodeConfig {
        time_limit_secs: SETTLE_SECS + push_secs + SURVIVE_SECS + 1.0,
        random_start: false,
        pose_termination_m: 0.0,
        ..model.episode.clone()
    };
    Ok(Arc::new(model.with_episode(episode)?))
}

/// The clip time at which a trial pushing at `phase` starts (`phase` lies in
/// [`push_phases`]' window, so a clip that does not loop never ends inside a trial).
fn start_time_secs(model: &EnvModel, phase: f64) -> f64 {
    let dur = model.clip.duration_secs();
    let t = phase * dur - SETTLE_SECS;
    if model.clip.loop_mode() == motion::LoopMode::Wrap {
        t.rem_euclid(dur)
    } else {
        t.max(0.0)
    }
}

/// `n` push phases: `k / n` over a looping clip; for a clip that does not loop, spread over
/// the phases whose trial fits in the clip (the settling before the push, the push and the
/// watch after it), which must leave room for one.
fn push_phases(model: &EnvModel, push_secs: f64, n: usize) -> Result<Vec<f64>> {
    if model.clip.loop_mode() == motion::LoopMode::Wrap {
        return Ok((0..n).map(|k| k as f64 / n as f64).collect());
    }
    let dur = model.clip.duration_secs();
    let (lo, hi) = (SETTLE_SECS / dur, 1.0 - (push_secs + SURVIVE_SECS) / dur);
    if hi < lo {
        return Err(Error::arg(
            "--push-test",
            format!(
                "the clip does not loop and lasts {dur:.2} s: a push trial needs {:.2} s of it \
                 ({SETTLE_SECS} s before the push, the push, {SURVIVE_SECS} s after)",
                SETTLE_SECS + push_secs + SURVIVE_SECS
            ),
        ));
    }
    Ok((0..n)
        .map(|k| lo + (hi - lo) * (k as f64 + 0.5) / n as f64)
        .collect())
}

/// One trial: does the policy stay up after a push of `force_n` along `dir`?
fn survives(
    env: &mut ImitationEnv,
    policy: &mut policy::Policy,
    cfg: &PushTestConfig,
    start_secs: f64,
    dir: Vec3,
    force_n: f64,
) -> bool {
    let model = Arc::clone(env.model());
    let mut obs = vec![0.0f32; model.obs_dim()];
    let mut action = vec![0.0f32; model.act_dim()];
    env.reset_at(start_secs, &mut obs);
    let end_secs = SETTLE_SECS + cfg.push_secs + SURVIVE_SECS;
    let mut pushed = false;
    while env.elapsed_secs() < end_secs - 1e-9 {
        if !pushed && env.elapsed_secs() >= SETTLE_SECS - 1e-9 {
            env.push_heading(cfg.body, dir * force_n as f32, cfg.push_secs);
            pushed = true;
        }
        policy.act(&obs, &mut action);
        match env.step(&action, &mut obs).done {
            Done::Running => {}
            Done::Fail | Done::Invalid => return false,
            // Neither the time limit nor the end of a clip that does not loop lies before
            // `end_secs` (`trial_model`, `push_phases`).
            _ => return true,
        }
    }
    true
}

/// The largest force survived along `dir` at `phase`, by bisection; `None` when the
/// character falls even without a push.
fn threshold_n(
    model: &Arc<EnvModel>,
    mut policy: policy::Policy,
    cfg: &PushTestConfig,
    phase: f64,
    dir: Vec3,
) -> Result<Option<f64>> {
    let mut env = ImitationEnv::new(Arc::clone(model), 0)
        .map_err(|e| Error::env("building a push-test environment", e))?;
    let start = start_time_secs(model, phase);
    let mut trial = |f: f64| survives(&mut env, &mut policy, cfg, start, dir, f);
    if !trial(0.0) {
        return Ok(None);
    }
    if trial(MAX_FORCE_N) {
        return Ok(Some(MAX_FORCE_N));
    }
    let (mut lo, mut hi) = (0.0, MAX_FORCE_N);
    while hi - lo > RESOLUTION_N {
        let mid = 0.5 * (lo + hi);
        if trial(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok(Some(lo))
}

/// Runs the push test of `policy` in `model` (the run's own environment).
pub fn run(
    model: &EnvModel,
    policy: &policy::Policy,
    cfg: &PushTestConfig,
) -> Result<PushTestReport> {
    if cfg.phases < 1 {
        return Err(Error::arg("--push-phases", "must be at least 1"));
    }
    if !(cfg.push_secs > 0.0 && cfg.push_secs.is_finite()) {
        return Err(Error::arg(
            format!("--push-secs {}", cfg.push_secs),
            "expected a positive duration",
        ));
    }
    let model = trial_model(model, cfg.push_secs)?;
    let phases = push_phases(&model, cfg.push_secs, cfg.phases)?;
    let jobs: Vec<(usize, usize)> = (0..DIRECTIONS.len())
        .flat_map(|d| (0..phases.len()).map(move |p| (d, p)))
        .collect();
    let bar = indicatif::ProgressBar::new(jobs.len() as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "push test {bar:30} {pos}/{len} bisections ({eta} left)",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let found: Vec<Option<f64>> = jobs
        .par_iter()
        .map(|&(d, p)| {
            let r = threshold_n(&model, policy.clone(), cfg, phases[p], DIRECTIONS[d].1);
            bar.inc(1);
            r
        })
        .collect::<Result<_>>()?;
    bar.finish_and_clear();
    let directions = DIRECTIONS
        .iter()
        .enumerate()
        .map(|(d, (name, _))| {
            let per: Vec<Option<f64>> = (0..phases.len())
                .map(|p| found[d * phases.len() + p])
                .collect();
            let per_phase_n: Vec<f64> = per.iter().map(|f| f.unwrap_or(0.0)).collect();
            DirectionResult {
                direction: (*name).to_owned(),
                survived_n: per_phase_n.iter().copied().fold(f64::INFINITY, f64::min),
                mean_n: per_phase_n.iter().sum::<f64>() / per_phase_n.len() as f64,
                falls_unpushed: per.iter().filter(|f| f.is_none()).count(),
                per_phase_n,
            }
        })
        .collect();
    Ok(PushTestReport {
        body: cfg.body_name.clone(),
        push_secs: cfg.push_secs,
        settle_secs: SETTLE_SECS,
        survive_secs: SURVIVE_SECS,
        phases,
        max_force_n: MAX_FORCE_N,
        resolution_n: RESOLUTION_N,
        directions,
    })
}

impl std::fmt::Display for PushTestReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(
            f,
            "push test: {} pushed for {} s after {} s of the policy's own motion; survived = no \
             fall in the {} s after the push; {} push phases; bisection 0-{} N to {} N",
            self.body,
            self.push_secs,
            self.settle_secs,
            self.survive_secs,
            self.phases.len(),
            self.max_force_n,
            self.resolution_n
        )?;
        writeln!(
            f,
            "direction  survived at every phase  mean over phases  per phase (N)"
        )?;
        for d in &self.directions {
            let per: Vec<String> = d.per_phase_n.iter().map(|v| format!("{v:.0}")).collect();
            writeln!(
                f,
                "{:<10} {:>8.0} N {:>23.0} N  {}{}",
                d.direction,
                d.survived_n,
                d.mean_n,
                per.join(" "),
                if d.falls_unpushed > 0 {
                    format!("  ({} phases fall without a push)", d.falls_unpushed)
                } else {
                    String::new()
                }
            )?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model_of(clip: &str) -> Option<EnvModel> {
        let path = test_data::deepmimic_clip("push_phases", clip)?;
        let mut spec = runspec::EnvSpec::default();
        spec.motion.file = path;
        spec.character.file = test_data::repo_root().join("data/characters/humanoid3d.toml");
        Some(spec.build_model().unwrap())
    }

    #[test]
    fn a_clip_that_does_not_loop_is_pushed_only_where_a_trial_fits() {
        let (Some(walk), Some(getup), Some(kick)) = (
            model_of("humanoid3d_walk.txt"),
            model_of("humanoid3d_getup_faceup.txt"),
            model_of("humanoid3d_kick.txt"),
        ) else {
            return;
        };
        // A looping clip: k / n.
        assert_eq!(
            push_phases(&walk, 0.2, 4).unwrap(),
            vec![0.0, 0.25, 0.5, 0.75]
        );
        // The face-up get-up does not loop and lasts 3.767 s (the sum of its frame times):
        // a trial (0.5 s before, 0.2 s push, 2 s after) fits for push phases from
        // 0.5 / 3.767 = 0.1327 to 1 - 2.2 / 3.767 = 0.4160; 2 phases at the quarter points.
        let p = push_phases(&getup, 0.2, 2).unwrap();
        let (lo, hi) = (0.5 / 3.767, 1.0 - 2.2 / 3.767);
        for (got, want) in p.iter().zip([lo + 0.25 * (hi - lo), lo + 0.75 * (hi - lo)]) {
            assert!((got - want).abs() < 1e-3, "{p:?}");
        }
        // The kick (1.533 s) is too short for one.
        let err = push_phases(&kick, 0.2, 4).unwrap_err().to_string();
        assert!(err.contains("needs 2.70 s"), "{err}");
    }
}
