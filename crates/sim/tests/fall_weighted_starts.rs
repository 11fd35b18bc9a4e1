//! Fall-weighted starts (`[episode] start_fall_boost`, `sim::start_sampler`): environments
//! given weights draw their starts by them and record, per phase bin, whether each start fell
//! within one cycle of the clip; without weights they record nothing.
//!
//! Expected outcomes come from poses whose fate is known without the sampler: face down with
//! the head touching the ground is a fall at once (`termination.rs`), and the standing pose
//! held by PD stands for 2 s (`stand.rs`), longer than the 1 s still clip's cycle.
#![allow(clippy::unwrap_used, reason = "test code")]

mod common;

use std::sync::Arc;

use motion::LoopMode;
use sim::{
    Done, EnvModel, EpisodeConfig, ImitationEnv, RewardConfig, SimConfig, StartWeights, VecEnv,
};

fn model(pose: motion::Pose, sim: SimConfig, episode: EpisodeConfig) -> Arc<EnvModel> {
    let c = common::humanoid();
    let clip = common::still_clip(pose, LoopMode::Wrap);
    Arc::new(EnvModel::new(&c, clip, sim, episode, &RewardConfig::default()).unwrap())
}

fn fixed_start() -> EpisodeConfig {
    EpisodeConfig {
        random_start: false,
        ..EpisodeConfig::default()
    }
}

/// An environment of `m` drawing by uniform weights over `bins` bins (so that it records).
fn weighted_env(m: &Arc<EnvModel>, bins: usize) -> ImitationEnv {
    let mut env = ImitationEnv::new(Arc::clone(m), 1).unwrap();
    env.set_start_weights(Arc::new(StartWeights::new(vec![1.0; bins])));
    env
}

/// Steps `env` holding `pose` until the episode ends or `secs` have passed.
fn run(env: &mut ImitationEnv, pose: &motion::Pose, secs: f64) -> Done {
    let m = Arc::clone(env.model());
    let mut action = vec![0.0; m.act_dim()];
    m.action_space.encode_pose(pose, &mut action);
    let mut obs = vec![0.0; m.obs_dim()];
    while env.elapsed_secs() < secs {
        let info = env.step(&action, &mut obs);
        if info.done != Done::Running {
            return info.done;
        }
    }
    Done::Running
}

#[test]
fn a_start_that_falls_at_once_is_counted_a_fall_in_its_bin() {
    let c = common::humanoid();
    // As termination.rs's head-on-the-ground test: face down, the head lowest.
    let (pose, sim) = common::head_down(&c);
    let m = model(pose.clone(), sim, fixed_start());
    let mut env = weighted_env(&m, 4);
    let mut obs = vec![0.0; m.obs_dim()];
    // Clip time 0.6 s of the 1 s clip: bin 2 of 4.
    env.reset_at(0.6, &mut obs);
    assert_eq!(run(&mut env, &pose, 1.0), Done::Fail);
    let o = env.take_start_outcomes();
    assert_eq!(o.starts, vec![0.0, 0.0, 1.0, 0.0]);
    assert_eq!(o.falls, vec![0.0, 0.0, 1.0, 0.0]);
    // Taken: cleared.
    assert_eq!(env.take_start_outcomes().starts, vec![0.0; 4]);
}

#[test]
fn a_start_that_stands_a_cycle_is_counted_once_and_not_a_fall() {
    let c = common::humanoid();
    let pose = common::standing_pose(&c, 0.001);
    let m = model(pose.clone(), SimConfig::default(), fixed_start());
    let mut env = weighted_env(&m, 4);
    let mut obs = vec![0.0; m.obs_dim()];
    env.reset_at(0.1, &mut obs); // bin 0
    // Half a cycle: the outcome is not known yet.
    assert_eq!(run(&mut env, &pose, 0.5), Done::Running);
    assert_eq!(env.take_start_outcomes().starts, vec![0.0; 4]);
    // A whole cycle (1 s) and more: one start, no fall, and only once.
    assert_eq!(run(&mut env, &pose, 1.5), Done::Running);
    let o = env.take_start_outcomes();
    assert_eq!(o.starts, vec![1.0, 0.0, 0.0, 0.0]);
    assert_eq!(o.falls, vec![0.0; 4]);
}

#[test]
fn without_weights_nothing_is_recorded() {
    let c = common::humanoid();
    let pose = common::standing_pose(&c, 0.001);
    let m = model(pose.clone(), SimConfig::default(), fixed_start());
    let mut env = ImitationEnv::new(m.clone(), 1).unwrap();
    let mut obs = vec![0.0; m.obs_dim()];
    env.reset_at(0.1, &mut obs);
    run(&mut env, &pose, 1.5);
    assert!(env.take_start_outcomes().starts.is_empty());
}

#[test]
fn starts_are_drawn_by_the_weights_given() {
    let c = common::humanoid();
    let pose = common::standing_pose(&c, 0.001);
    let m = model(pose, SimConfig::default(), EpisodeConfig::default());
    let mut venv = VecEnv::new(m, 16, 3).unwrap();
    // Uniform before any weights: over 16 environments some start outside the last bin
    // (the chance that all 16 land in it is 4^-16).
    assert!(venv.envs().iter().any(|e| e.reference().time_secs() < 0.75));
    // Every start in the last quarter of the 1 s clip once all the weight is there.
    venv.set_start_weights(StartWeights::new(vec![0.0, 0.0, 0.0, 1.0]));
    for seed in 0..4 {
        venv.restart(seed);
        for e in venv.envs() {
            let t = e.reference().time_secs();
            assert!((0.75..1.0).contains(&t), "start at {t} s");
        }
    }
}
