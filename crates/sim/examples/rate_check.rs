//! The physics rate, by measurement: for each candidate rate (whole multiples of the 30 Hz
//! control rate, and 1200 Hz as the reference), with the shipped PD and contact settings:
//!
//! - `track`: the root-pinned tracking error of the walk clip (`sim::tracking`, 2 s) and its
//!   difference from 1200 Hz's;
//! - `stand`: the neutral standing pose held under PD for 10 s from 1 mm above the ground:
//!   root drift, the largest joint error, and how far the feet's centres sank below their
//!   start (contacts that let feet sink show here);
//! - `open loop`: the walk clip's own poses as PD targets (residual action 0) from 16 evenly
//!   spaced starts: mean survival (control steps) and return;
//! - `random`: 16 environments under uniformly random actions for 3000 control steps: episodes
//!   ended as invalid (non-finite state or a speed past the environment's bound: an
//!   explosion), out of all episodes.
//!
//! `cargo run --release -p sim --example rate_check -- [rates...]` (default 30 60 90 120 1200).

use std::path::PathBuf;
use std::sync::Arc;

use motion::{JointCoord, Kinematics, PoseVel};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;
use sim::{
    ActionMode, CharState, Done, EnvModel, EpisodeConfig, ImitationEnv, JointTarget, RewardConfig,
    RootMode, SimConfig, SimWorld, VecEnv,
};

type Res<T> = Result<T, Box<dyn std::error::Error>>;

fn main() -> Res<()> {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let character = motion::character_toml::load(&root.join("data/characters/humanoid3d.toml"))?;
    let clip =
        motion::deepmimic::load_clip(&root.join("data/motions/humanoid3d_walk.txt"), &character)?;
    let mut rates: Vec<f64> = std::env::args()
        .skip(1)
        .map(|a| a.parse())
        .collect::<Result<_, _>>()?;
    if rates.is_empty() {
        rates = vec![30.0, 60.0, 90.0, 120.0, 1200.0];
    }
    let reference_err = {
        let cfg = SimConfig {
            sim_hz: 1200.0,
            ..SimConfig::default()
        };
        sim::tracking::track_pinned(&character, &clip, &cfg, 2.0)?.mean_err_rad
    };
    for &hz in &rates {
        let sim = SimConfig {
            sim_hz: hz,
            action_mode: ActionMode::Residual,
            ..SimConfig::default()
        };
        let track = sim::tracking::track_pinned(&character, &clip, &sim, 2.0)?;
        println!(
            "rate hz={hz} track_err_rad={:.4} vs_1200hz_percent={:+.2}",
            track.mean_err_rad,
            100.0 * (track.mean_err_rad / reference_err - 1.0)
        );
        stand(&character, &sim)?;
        open_loop(&character, &clip, &sim)?;
        random_actions(&character, &clip, &sim)?;
    }
    Ok(())
}

/// The neutral pose held under PD for 10 s from 1 mm above the ground.
fn stand(character: &motion::Character, sim: &SimConfig) -> Res<()> {
    let hz = sim.sim_hz;
    // Standing for 10 s.
    let mut pose = motion::Pose::rest(character);
    let mut kin = Kinematics::new(character);
    kin.compute(character, &pose);
    pose.root_pos_m.y = 0.001 - kin.lowest_y(character, 0..character.num_joints());
    let vel = PoseVel::zero(character);
    kin.compute_with_vel(character, &pose, &vel);
    let mut world = SimWorld::new(character, sim, RootMode::Free)?;
    world.set_state(&pose, &vel, &kin);
    let targets: Vec<JointTarget> = pose
        .joints
        .iter()
        .map(|j| match *j {
            JointCoord::Rotation(q) => JointTarget::Rotation(q),
            JointCoord::Angle(a) => JointTarget::Angle(a),
            JointCoord::None => JointTarget::None,
        })
        .collect();
    let feet: Vec<usize> = character
        .joints
        .iter()
        .enumerate()
        .filter(|(_, j)| j.name.contains("ankle"))
        .map(|(i, _)| i)
        .collect();
    let mut s = CharState::new(character);
    world.read_state(&mut s);
    let feet_start: Vec<f32> = feet.iter().map(|&f| s.body_pos_m[f].y).collect();
    let mut sink_m = 0.0f32;
    for _ in 0..(10.0 * hz) as usize {
        world.apply_pd(&targets);
        world.step();
        world.read_state(&mut s);
        for (&f, &y0) in feet.iter().zip(&feet_start) {
            sink_m = sink_m.max(y0 - s.body_pos_m[f].y);
        }
    }
    let drift = (s.root_pos_m() - pose.root_pos_m).length();
    let mut joint_err = 0.0f32;
    for j in 1..character.num_joints() {
        joint_err = joint_err.max(motion::math::quat_angle(s.local_rot(character, j)));
    }
    println!(
        "rate hz={hz} stand_secs=10 root_drift_m={drift:.4} max_joint_err_rad={joint_err:.4} feet_sink_m={sink_m:.4}"
    );

    Ok(())
}

/// The clip's own poses as PD targets from 16 evenly spaced starts.
fn open_loop(character: &motion::Character, clip: &motion::MotionClip, sim: &SimConfig) -> Res<()> {
    let hz = sim.sim_hz;
    let episode = EpisodeConfig {
        time_limit_secs: 20.0,
        random_start: false,
        ..EpisodeConfig::default()
    };
    let model = Arc::new(EnvModel::new(
        character,
        clip.clone(),
        sim.clone(),
        episode,
        &RewardConfig::default(),
    )?);
    let starts = 16;
    let (mut steps_sum, mut ret_sum) = (0usize, 0.0f64);
    let mut obs = vec![0.0f32; model.obs_dim()];
    let mut action = vec![0.0f32; model.act_dim()];
    let zero = vec![0.0f32; model.act_dim()];
    model.action_space.denormalize(&zero, &mut action);
    for k in 0..starts {
        let mut env = ImitationEnv::new(Arc::clone(&model), 7)?;
        env.reset_at(
            model.clip.duration_secs() * k as f64 / starts as f64,
            &mut obs,
        );
        loop {
            let info = env.step(&action, &mut obs);
            steps_sum += 1;
            ret_sum += f64::from(info.reward.total);
            if info.done != Done::Running {
                break;
            }
        }
    }
    println!(
        "rate hz={hz} open_loop_steps={:.1} open_loop_return={:.2}",
        steps_sum as f64 / starts as f64,
        ret_sum / starts as f64
    );

    Ok(())
}

/// 16 environments under uniformly random actions for 3000 control steps.
fn random_actions(
    character: &motion::Character,
    clip: &motion::MotionClip,
    sim: &SimConfig,
) -> Res<()> {
    let hz = sim.sim_hz;
    let model = Arc::new(EnvModel::new(
        character,
        clip.clone(),
        sim.clone(),
        EpisodeConfig::default(),
        &RewardConfig::default(),
    )?);
    let n = 16;
    let mut envs = VecEnv::new(model.clone(), n, 3)?;
    let mut rng = Pcg64Mcg::seed_from_u64(5);
    let d = model.act_dim();
    let mut norm = vec![0.0f32; n * d];
    let mut act = vec![0.0f32; n * d];
    let (mut episodes, mut invalid) = (0usize, 0usize);
    for _ in 0..3000 {
        for x in &mut norm {
            *x = rng.random_range(-1.0..1.0);
        }
        for (a, z) in act.chunks_mut(d).zip(norm.chunks(d)) {
            model.action_space.denormalize(z, a);
        }
        envs.step(&act);
        for info in envs.infos() {
            match info.done {
                Done::Running => {}
                Done::Invalid => {
                    episodes += 1;
                    invalid += 1;
                }
                _ => episodes += 1,
            }
        }
    }
    println!("rate hz={hz} random_episodes={episodes} invalid={invalid}");
    Ok(())
}
