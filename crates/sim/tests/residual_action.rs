//! Residual actions: the zero normalised action in `residual` mode must drive the character
//! exactly as the absolute targets built from the clip (DeepMimic's open-loop tracking,
//! `ActionSpace::encode_pose` of the reference pose at the step's end time) do.

mod common;

use std::sync::Arc;

use sim::{ActionMode, Done, EnvModel, EpisodeConfig, ImitationEnv, RewardConfig, SimConfig};

#[test]
fn zero_residual_equals_open_loop_reference_targets() {
    let Some(clip) = common::clip("zero_residual_equals_open_loop_reference_targets", "walk")
    else {
        return;
    };
    let c = common::humanoid();
    let episode = EpisodeConfig {
        random_start: false,
        start_time_secs: 0.3,
        ..EpisodeConfig::default()
    };
    let model = |mode| {
        let sim = SimConfig {
            action_mode: mode,
            ..SimConfig::default()
        };
        Arc::new(
            EnvModel::new(
                &c,
                clip.clone(),
                sim,
                episode.clone(),
                &RewardConfig::default(),
            )
            .unwrap(),
        )
    };
    let (abs, res) = (model(ActionMode::Absolute), model(ActionMode::Residual));
    let (mut env_a, mut env_r) = (
        ImitationEnv::new(Arc::clone(&abs), 3).unwrap(),
        ImitationEnv::new(Arc::clone(&res), 3).unwrap(),
    );
    let mut obs_a = vec![0.0; abs.obs_dim()];
    let mut obs_r = vec![0.0; res.obs_dim()];
    env_a.reset(&mut obs_a);
    env_r.reset(&mut obs_r);
    let mut act_a = vec![0.0; abs.act_dim()];
    let mut act_r = vec![0.0; res.act_dim()];
    res.action_space
        .denormalize(&vec![0.0; res.act_dim()], &mut act_r);
    let mut pose = motion::Pose::rest(&c);
    let mut steps = 0;
    for _ in 0..20 {
        let t = env_a.reference().time_secs() + abs.control_dt_secs();
        abs.clip.sample_pose_into(t, &mut pose);
        abs.action_space.encode_pose(&pose, &mut act_a);
        let (ia, ir) = (
            env_a.step(&act_a, &mut obs_a),
            env_r.step(&act_r, &mut obs_r),
        );
        steps += 1;
        assert_eq!(ia.done, ir.done);
        let max_diff = obs_a
            .iter()
            .zip(&obs_r)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0_f32, f32::max);
        // Same targets up to the axis-angle round trip (≈1e-7 rad), so the same states.
        assert!(
            max_diff < 1e-3,
            "step {steps}: observations differ by {max_diff}"
        );
        if ia.done != Done::Running {
            break;
        }
    }
    assert!(steps >= 10, "open-loop tracking fell after {steps} steps");
}
