//! How long the humanoid survives open loop: PD targets = the reference pose (the clip as
//! targets, no feedback) against the zero normalised action (every target at its range centre).
//! A baseline for learning: a policy should beat the first and starts from the second.
//!
//! `[OPEN_LOOP_HZ=240] cargo run --release -p sim --example open_loop -- [clip.txt] [character.toml]`

use std::path::PathBuf;
use std::sync::Arc;

use sim::{ActionMode, Done, EnvModel, EpisodeConfig, ImitationEnv, RewardConfig, SimConfig};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let mut args = std::env::args().skip(1);
    let clip_path = args.next().map_or_else(
        || root.join("data/motions/humanoid3d_walk.txt"),
        PathBuf::from,
    );
    let char_path = args.next().map_or_else(
        || root.join("data/characters/humanoid3d.toml"),
        PathBuf::from,
    );
    let character = motion::character_toml::load(&char_path)?;
    let clip = motion::deepmimic::load_clip(&clip_path, &character)?;
    let episode = EpisodeConfig {
        time_limit_secs: 20.0,
        random_start: false,
        ..EpisodeConfig::default()
    };
    // OPEN_LOOP_HZ: the physics rate (default: SimConfig's).
    let sim_hz = std::env::var("OPEN_LOOP_HZ")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(SimConfig::default().sim_hz);
    let base = SimConfig {
        sim_hz,
        ..SimConfig::default()
    };
    println!("physics at {sim_hz} Hz");
    let model = Arc::new(EnvModel::new(
        &character,
        clip.clone(),
        base.clone(),
        episode.clone(),
        &RewardConfig::default(),
    )?);
    let residual = Arc::new(EnvModel::new(
        &character,
        clip,
        SimConfig {
            action_mode: ActionMode::Residual,
            ..base
        },
        episode,
        &RewardConfig::default(),
    )?);
    let dur = model.clip.duration_secs();
    let starts = 16;
    let mut obs = vec![0.0_f32; model.obs_dim()];
    let mut action = vec![0.0_f32; model.act_dim()];
    for mode in [
        "reference targets",
        "zero normalised action",
        "zero residual action",
    ] {
        let (mut steps_sum, mut ret_sum) = (0usize, 0.0_f64);
        let m = if mode == "zero residual action" {
            &residual
        } else {
            &model
        };
        for k in 0..starts {
            let mut env = ImitationEnv::new(Arc::clone(m), 7)?;
            env.reset_at(dur * k as f64 / starts as f64, &mut obs);
            let mut steps = 0;
            loop {
                if mode == "reference targets" {
                    let t = env.reference().time_secs() + model.control_dt_secs();
                    let mut p = motion::Pose::rest(&model.character);
                    model.clip.sample_pose_into(t, &mut p);
                    model.action_space.encode_pose(&p, &mut action);
                } else {
                    let zero = vec![0.0_f32; model.act_dim()];
                    m.action_space.denormalize(&zero, &mut action);
                }
                let info = env.step(&action, &mut obs);
                steps += 1;
                ret_sum += f64::from(info.reward.total);
                if info.done != Done::Running {
                    break;
                }
            }
            steps_sum += steps;
        }
        println!(
            "{mode}: mean survival {:.1} steps ({:.2} s), return per start {:.2} (NR {:.3})",
            steps_sum as f64 / starts as f64,
            steps_sum as f64 / starts as f64 / model.sim.control_hz,
            ret_sum / starts as f64,
            ret_sum / starts as f64 / 600.0
        );
    }
    Ok(())
}
