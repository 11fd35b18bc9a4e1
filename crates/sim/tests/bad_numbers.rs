//! The simulation under bad numbers (issue 12, point 2): NaN, infinite and huge actions, a
//! policy whose every output is NaN, and extreme but valid body overrides (mass scale 1e-3
//! and 1e3). Never a panic: a non-finite or exploding state ends the episode as Invalid
//! (DeepMimic's `HasVelExploded`, docs/DEEPMIMIC.md §4), it is counted, and the environment
//! (and the vectorised rollout around it) carries on with finite observations.
#![allow(clippy::unwrap_used, reason = "test code")]

mod common;

use std::sync::Arc;

use sim::{
    BodyOverride, Done, EnvModel, EpisodeConfig, ImitationEnv, RewardConfig, SimConfig, VecEnv,
};

fn standing_model(sim: SimConfig) -> Arc<EnvModel> {
    let c = common::humanoid();
    let pose = common::standing_pose(&c, 0.001);
    let clip = common::still_clip(pose, motion::LoopMode::Wrap);
    let episode = EpisodeConfig {
        random_start: false,
        time_limit_secs: 2.0,
        ..EpisodeConfig::default()
    };
    Arc::new(EnvModel::new(&c, clip, sim, episode, &RewardConfig::default()).unwrap())
}

/// Steps `env` with `action` until the episode ends (at most `max` steps); the end and the
/// number of steps.
fn run_until_done(
    env: &mut ImitationEnv,
    action: &[f32],
    obs: &mut [f32],
    max: usize,
) -> (Done, usize) {
    for i in 1..=max {
        let info = env.step(action, obs);
        assert!(
            info.reward.total.is_finite(),
            "step {i}: reward {:?}",
            info.reward
        );
        if info.done != Done::Running {
            return (info.done, i);
        }
    }
    (Done::Running, max)
}

#[test]
fn non_finite_and_huge_actions_end_the_episode_as_invalid_and_the_env_carries_on() {
    let model = standing_model(SimConfig::default());
    let mut env = ImitationEnv::new(model.clone(), 1).unwrap();
    let mut obs = vec![0.0; model.obs_dim()];
    let a = model.act_dim();
    let mut expected_invalid = 0;
    for (what, value) in [
        ("NaN", f32::NAN),
        ("+inf", f32::INFINITY),
        ("-inf", f32::NEG_INFINITY),
        ("1e30", 1e30),
    ] {
        env.reset(&mut obs);
        // One bad dimension (the first), then every dimension.
        for bad in [1, a] {
            env.reset(&mut obs);
            let mut action = vec![0.0; a];
            action[..bad].fill(value);
            let (done, steps) = run_until_done(&mut env, &action, &mut obs, 60);
            if value.is_finite() {
                // 1e30 is a target no joint can reach (measured): in one dimension the
                // character falls after 50 steps, in all 36 the simulation explodes at the
                // first (Invalid).
                let want = if bad == 1 {
                    (Done::Fail, 50)
                } else {
                    (Done::Invalid, 1)
                };
                assert_eq!((done, steps), want, "{what} in {bad} dimension(s)");
            } else {
                // A non-finite action never reaches the physics: the first step ends the
                // episode as Invalid (ImitationEnv::step).
                assert_eq!(
                    (done, steps),
                    (Done::Invalid, 1),
                    "{what} in {bad} dimension(s)"
                );
            }
            if done == Done::Invalid {
                expected_invalid += 1;
            }
            assert!(
                obs.iter().all(|x| x.is_finite()),
                "{what}: observation not finite"
            );
        }
    }
    // The six non-finite cases, and 1e30 in all 36 dimensions (it explodes at the first
    // step; in one dimension the character falls after 50 steps, as measured): 7, each
    // counted.
    assert_eq!(expected_invalid, 7);
    assert_eq!(env.counters().invalid_episodes, expected_invalid);
    // A finite action afterwards: the next episode is a normal one (standing holds 2 s).
    env.reset(&mut obs);
    let mut hold = vec![0.0; a];
    let c = common::humanoid();
    model
        .action_space
        .encode_pose(&common::standing_pose(&c, 0.001), &mut hold);
    let (done, steps) = run_until_done(&mut env, &hold, &mut obs, 90);
    assert_eq!(
        (done, steps),
        (Done::TimeLimit, 60),
        "a clean episode after the bad ones"
    );
}

#[test]
fn a_nan_policy_in_one_environment_leaves_the_others_running() {
    // A vectorised rollout where environment 0's policy outputs NaN everywhere: its episodes
    // end as Invalid and are counted; environments 1-3, holding their pose, never notice.
    let model = standing_model(SimConfig::default());
    let mut venv = VecEnv::new(model.clone(), 4, 7).unwrap();
    venv.reset_all();
    let a = model.act_dim();
    let c = common::humanoid();
    let mut hold = vec![0.0; a];
    model
        .action_space
        .encode_pose(&common::standing_pose(&c, 0.001), &mut hold);
    let mut actions = Vec::new();
    actions.extend(std::iter::repeat_n(f32::NAN, a));
    for _ in 1..4 {
        actions.extend_from_slice(&hold);
    }
    let mut invalid_0 = 0;
    for step in 0..30 {
        venv.step(&actions);
        let infos = venv.infos();
        if infos[0].done == Done::Invalid {
            invalid_0 += 1;
        }
        for (i, info) in infos.iter().enumerate().skip(1) {
            assert_eq!(info.done, Done::Running, "step {step}: env {i}");
        }
        assert!(venv.obs().iter().all(|x| x.is_finite()), "step {step}");
    }
    // A NaN action ends its episode at the step it is given (ImitationEnv::step), and the
    // environment restarts: every one of the 30 steps is an invalid episode of env 0.
    assert_eq!(
        invalid_0, 30,
        "env 0 restarts and fails again at every step: {invalid_0} invalid episodes"
    );
    assert_eq!(venv.counters().invalid_episodes, invalid_0);
}

#[test]
fn extreme_body_overrides_build_and_step_without_a_panic() {
    // Every body's mass 1e-3 or 1e3 times DeepMimic's, and the gains 1e-3 or 1e3 times: valid
    // settings that no sane run uses. They must build and step; the episode may end in any
    // way (a 45 t character sinks its PD targets, a 45 g one flies apart), but never panics,
    // and the state stays finite or the episode is Invalid.
    let c = common::humanoid();
    for (mass, gain) in [
        (1e-3, 1.0),
        (1e3, 1.0),
        (1.0, 1e-3),
        (1.0, 1e3),
        (1e-3, 1e3),
        (1e3, 1e-3),
    ] {
        let sim = SimConfig {
            body_overrides: c
                .joints
                .iter()
                .map(|j| BodyOverride {
                    body: j.name.clone(),
                    mass_scale: mass,
                    gain_scale: gain,
                })
                .collect(),
            ..SimConfig::default()
        };
        let model = standing_model(sim);
        let mut env = ImitationEnv::new(model.clone(), 3).unwrap();
        let mut obs = vec![0.0; model.obs_dim()];
        let mut hold = vec![0.0; model.act_dim()];
        model
            .action_space
            .encode_pose(&common::standing_pose(&c, 0.001), &mut hold);
        env.reset(&mut obs);
        let (done, steps) = run_until_done(&mut env, &hold, &mut obs, 60);
        assert!(
            obs.iter().all(|x| x.is_finite()),
            "mass x{mass}, gains x{gain}"
        );
        println!("mass x{mass}, gains x{gain}: {done:?} after {steps} steps");
    }
}
