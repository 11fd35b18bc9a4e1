//! Episode ends: a fall is `Fail` (reward 0), the time limit is `TimeLimit`, a finished
//! non-looping clip is `Success`, an exploding simulation is `Invalid` and counted.
//! Expected behaviour from docs/DEEPMIMIC.md §4 (`HasVelExploded`) and §6 (falls).
#![allow(clippy::unwrap_used, reason = "test code")]

mod common;

use std::sync::Arc;

use motion::LoopMode;
use sim::{Done, EnvModel, EpisodeConfig, ImitationEnv, RewardConfig, SimConfig};

fn env_for(
    pose: motion::Pose,
    loop_mode: LoopMode,
    sim: SimConfig,
    episode: EpisodeConfig,
) -> (ImitationEnv, Vec<f32>, Vec<f32>) {
    let c = common::humanoid();
    let clip = common::still_clip(pose.clone(), loop_mode);
    let model = Arc::new(EnvModel::new(&c, clip, sim, episode, &RewardConfig::default()).unwrap());
    let mut action = vec![0.0; model.act_dim()];
    model.action_space.encode_pose(&pose, &mut action);
    let obs = vec![0.0; model.obs_dim()];
    (ImitationEnv::new(model, 1).unwrap(), obs, action)
}

fn fixed_start(limit_secs: f64) -> EpisodeConfig {
    EpisodeConfig {
        random_start: false,
        time_limit_secs: limit_secs,
        ..EpisodeConfig::default()
    }
}

#[test]
fn head_on_the_ground_is_a_fall() {
    let c = common::humanoid();
    // Face down, the head lowest (common::head_down); the start drops it from 1 mm. Only
    // the head (neck body) counts as a fall.
    let (pose, sim) = common::head_down(&c);
    let (mut env, mut obs, action) = env_for(pose, LoopMode::Wrap, sim, fixed_start(20.0));
    env.reset(&mut obs);
    let mut steps = 0;
    let info = loop {
        let info = env.step(&action, &mut obs);
        steps += 1;
        if info.done != Done::Running || steps > 30 {
            break info;
        }
    };
    assert_eq!(info.done, Done::Fail, "after {steps} steps");
    assert!(!info.pose_terminated, "a fall is not a pose termination");
    assert!(
        steps <= 5,
        "the head should touch within a few steps, took {steps}"
    );
    assert_eq!(info.reward.total, 0.0, "a fall earns nothing");
}

#[test]
fn standing_still_runs_into_the_time_limit() {
    let c = common::humanoid();
    let pose = common::standing_pose(&c, 0.001);
    // Default fall bodies: everything but the feet.
    let (mut env, mut obs, action) =
        env_for(pose, LoopMode::Wrap, SimConfig::default(), fixed_start(1.0));
    env.reset(&mut obs);
    for i in 1..=30 {
        let info = env.step(&action, &mut obs);
        let expected = if i < 30 {
            Done::Running
        } else {
            Done::TimeLimit
        };
        assert_eq!(info.done, expected, "step {i}");
        assert!(info.reward.total > 0.9, "step {i}: {:?}", info.reward);
    }
}

#[test]
fn a_clamped_clip_played_to_its_end_is_a_success() {
    let c = common::humanoid();
    let pose = common::standing_pose(&c, 0.001);
    let (mut env, mut obs, action) = env_for(
        pose,
        LoopMode::Clamp,
        SimConfig::default(),
        fixed_start(20.0),
    );
    env.reset(&mut obs);
    // The still clip lasts 1 s: step 30 reaches t = 1 s exactly, step 31 is past it.
    let mut done_at = None;
    for i in 1..=40 {
        if env.step(&action, &mut obs).done != Done::Running {
            done_at = Some(i);
            break;
        }
    }
    assert_eq!(done_at, Some(31));
}

#[test]
fn an_exploding_simulation_is_invalid_and_counted() {
    let c = common::humanoid();
    let pose = common::standing_pose(&c, 0.05);
    // A speed limit no falling body can keep: the first step "explodes".
    let sim = SimConfig {
        max_body_speed: 1e-3,
        ..SimConfig::default()
    };
    let (mut env, mut obs, action) = env_for(pose, LoopMode::Wrap, sim, fixed_start(20.0));
    env.reset(&mut obs);
    let info = env.step(&action, &mut obs);
    assert_eq!(info.done, Done::Invalid);
    assert_eq!(env.counters().invalid_episodes, 1);
    assert!(obs.iter().all(|x| *x == 0.0));
    // The environment carries on after a reset.
    env.reset(&mut obs);
    assert!(obs.iter().all(|x| x.is_finite()));
}

#[test]
fn a_new_time_limit_applies_from_the_next_episode() {
    let c = common::humanoid();
    let pose = common::standing_pose(&c, 0.001);
    let (mut env, mut obs, action) =
        env_for(pose, LoopMode::Wrap, SimConfig::default(), fixed_start(1.0));
    env.reset(&mut obs);
    let mut ends = Vec::new();
    for i in 1..=60 {
        if i == 10 {
            // A curriculum shortens the limit mid-episode: this episode keeps 1 s.
            env.set_time_limit_secs(0.5);
        }
        if env.step(&action, &mut obs).done != Done::Running {
            ends.push(i);
            env.reset(&mut obs);
        }
    }
    // 1 s = 30 steps, then 0.5 s = 15 steps per episode.
    assert_eq!(ends, [30, 45, 60]);
}

#[test]
fn pose_termination_fails_a_drifting_character_from_the_second_step() {
    let c = common::humanoid();
    // A reference that rises 1 m in 1 s while the character, holding its pose, jumps off at
    // 1 m/s and falls back: the bodies drift apart by about 0.5 m after 0.5 s.
    let standing = common::standing_pose(&c, 0.001);
    let mut up = standing.clone();
    up.root_pos_m.y += 1.0;
    let clip = motion::MotionClip::new(
        "rising",
        LoopMode::Clamp,
        vec![standing.clone(), up],
        vec![1.0, 1.0],
        6.0,
    )
    .unwrap();
    let run = |pose_termination_m: f32| -> Vec<Done> {
        let episode = EpisodeConfig {
            pose_termination_m,
            ..fixed_start(20.0)
        };
        let model = Arc::new(
            EnvModel::new(
                &c,
                clip.clone(),
                SimConfig::default(),
                episode,
                &RewardConfig::default(),
            )
            .unwrap(),
        );
        let mut env = ImitationEnv::new(model.clone(), 1).unwrap();
        let mut obs = vec![0.0; model.obs_dim()];
        let mut action = vec![0.0; model.act_dim()];
        model.action_space.encode_pose(&standing, &mut action);
        env.reset(&mut obs);
        let mut dones = Vec::new();
        for _ in 0..25 {
            let info = env.step(&action, &mut obs);
            let d = info.done;
            // The flag marks exactly the failures of this test: nothing here touches the
            // ground with a fall-contact body.
            assert_eq!(
                info.pose_terminated,
                d == Done::Fail,
                "step {}",
                dones.len()
            );
            dones.push(d);
            if d != Done::Running {
                break;
            }
        }
        dones
    };
    // Off: the character lands and stands; nothing ends in 25 steps.
    assert!(run(0.0).iter().all(|d| *d == Done::Running));
    // 0.3 m: a failure once the gap exceeds it, well before the end.
    let d = run(0.3);
    assert_eq!(d.last(), Some(&Done::Fail), "{d:?}");
    assert!((5..=20).contains(&d.len()), "failed at step {}", d.len());
    // A limit nothing can meet still spares the first step.
    assert_eq!(run(1e-6), [Done::Running, Done::Fail]);
}

#[test]
fn with_contact_fall_off_the_head_on_the_ground_is_no_fall() {
    let c = common::humanoid();
    // The head-down start of `head_on_the_ground_is_a_fall`, with DeepMimic's roll switch
    // (`--enable_char_contact_fall false`): the head lands and the episode goes on.
    let (pose, sim) = common::head_down(&c);
    let sim = SimConfig {
        contact_fall: false,
        ..sim
    };
    let (mut env, mut obs, action) = env_for(pose, LoopMode::Wrap, sim, fixed_start(1.0));
    env.reset(&mut obs);
    let dones: Vec<Done> = (0..30).map(|_| env.step(&action, &mut obs).done).collect();
    assert!(dones[..29].iter().all(|d| *d == Done::Running), "{dones:?}");
    assert_eq!(dones[29], Done::TimeLimit);
}

#[test]
fn root_rotation_fail_ends_an_episode_whose_reference_turns_away() {
    let c = common::humanoid();
    let standing = common::standing_pose(&c, 0.001);
    // The reference stands still for 1 s, then turns 120 degrees about the vertical in the
    // next second (a clamped clip of 2 s); the character holds the standing pose, and its
    // root, which no PD target turns, keeps its heading. The reference is 90 degrees away
    // at 1.75 s: after control step 52 (1.733 s, 88 degrees) and by step 53 (1.767 s, 92).
    let mut turned = standing.clone();
    turned.root_rot = glam::Quat::from_rotation_y(120f32.to_radians()) * turned.root_rot;
    let clip = motion::MotionClip::new(
        "turning",
        LoopMode::Clamp,
        vec![standing.clone(), standing.clone(), turned],
        vec![1.0, 1.0, 1.0],
        6.0,
    )
    .unwrap();
    let run = |root_rot_fail: bool| -> (usize, Done) {
        let episode = EpisodeConfig {
            root_rot_fail,
            ..fixed_start(20.0)
        };
        let model = Arc::new(
            EnvModel::new(
                &c,
                clip.clone(),
                SimConfig::default(),
                episode,
                &RewardConfig::default(),
            )
            .unwrap(),
        );
        let mut env = ImitationEnv::new(model.clone(), 1).unwrap();
        let mut obs = vec![0.0; model.obs_dim()];
        let mut action = vec![0.0; model.act_dim()];
        model.action_space.encode_pose(&standing, &mut action);
        env.reset(&mut obs);
        let mut steps = 0;
        loop {
            steps += 1;
            let done = env.step(&action, &mut obs).done;
            if done != Done::Running {
                return (steps, done);
            }
        }
    };
    // Off (DeepMimic's default): the clip plays to its end, the first step whose clock,
    // 1/30 s summed step by step, is past 2 s (step 60: the sum lands a hair above 2).
    let mut t = 0.0f64;
    let end = (1..).find(|_| {
        t += 1.0 / 30.0;
        t > 2.0
    });
    assert_eq!(Some(run(false)), end.map(|k| (k, Done::Success)));
    // On: a fail within two steps of the quarter turn (the standing root drifts a little).
    let (steps, done) = run(true);
    assert_eq!(done, Done::Fail);
    assert!((51..=55).contains(&steps), "failed at step {steps}");
}

#[test]
fn possible_steps_are_the_steps_an_unbroken_episode_lasts() {
    let c = common::humanoid();
    let pose = common::standing_pose(&c, 0.001);
    // A clamped 1 s still clip from 0: the 31st step is the first past its end (the
    // success test above); from 0.5 s, 0.5 / (1/30) = 15 steps reach the end and the 16th
    // passes it. A 20 s time limit does not bind; a 0.2 s one (6 steps) does.
    for (start_secs, limit_secs, expected) in [(0.0, 20.0, 31), (0.5, 20.0, 16), (0.0, 0.2, 6)] {
        let episode = EpisodeConfig {
            start_time_secs: start_secs,
            ..fixed_start(limit_secs)
        };
        let (mut env, mut obs, action) =
            env_for(pose.clone(), LoopMode::Clamp, SimConfig::default(), episode);
        env.reset(&mut obs);
        assert_eq!(env.possible_steps(), Some(expected), "start {start_secs} s");
        let mut steps = 0;
        while env.step(&action, &mut obs).done == Done::Running {
            steps += 1;
        }
        assert_eq!(
            steps + 1,
            expected,
            "start {start_secs} s: the episode itself"
        );
    }
    // A looping clip: the time limit alone (1 s at 30 Hz); none without one.
    let (mut env, mut obs, _) = env_for(
        pose.clone(),
        LoopMode::Wrap,
        SimConfig::default(),
        fixed_start(1.0),
    );
    env.reset(&mut obs);
    assert_eq!(env.possible_steps(), Some(30));
    let (mut env, mut obs, _) = env_for(
        pose,
        LoopMode::Wrap,
        SimConfig::default(),
        fixed_start(f64::INFINITY),
    );
    env.reset(&mut obs);
    assert_eq!(env.possible_steps(), None);
}
