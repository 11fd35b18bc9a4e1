//! Simulation throughput of the walk environment (`cargo bench -p sim`, or `cargo bench`
//! from the root). Not criterion: the figures are throughputs over a few seconds of stepping,
//! printed one line per configuration:
//!
//! ```text
//! sim-throughput hz=<H> mode=<M> threads=<T> samples_per_s=<N> us_per_physics_step=<U>
//! sim-physics hz=<H> us_per_physics_step=<U> samples_per_s_bound=<N>
//! sim-overhead hz=<H> env_over_bare_percent=<P>
//! sim-rate hz=<H> tracking_err_rad=<E> samples_per_s=<N>
//! ```
//!
//! - `sim-throughput`: 16 walk environments with uniformly random actions (normalised units in
//!   [−1, 1]) stepped by a VecEnv on T rayon threads; a sample is one 30 Hz control step;
//!   `us_per_physics_step` is the CPU time per physics step (T · wall time / physics steps),
//!   everything included (PD, state, reward, termination, resets). `mode` is the action mode
//!   (`absolute` PD targets, or `residual` offsets from the reference pose as in the shipped
//!   run files).
//! - `sim-physics`: the bare `world.step()` of the same character from the same states, on
//!   one thread; `samples_per_s_bound` is what the physics alone would allow.
//! - `sim-overhead`: the environment's own work on top of the bare step (1 thread).
//! - `sim-rate`: the root-pinned tracking error of the walk clip (see `sim::tracking`) and
//!   the 1-thread samples/s at each candidate rate: the table that picks the default rate.
//!
//! `SIM_BENCH_SECS` sets the seconds per measurement (default 3). The walk clip is read from
//! data/motions (scripts/setup-data.sh fills it).
#![allow(clippy::unwrap_used, clippy::expect_used, reason = "benchmark driver")]

use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

use motion::Kinematics;
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;
use sim::{
    ActionMode, EnvModel, EpisodeConfig, RewardConfig, RootMode, SimConfig, SimWorld, VecEnv,
};

const NUM_ENVS: usize = 16;

fn load() -> Option<(motion::Character, motion::MotionClip)> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let c = motion::character_toml::load(&root.join("data/characters/humanoid3d.toml")).unwrap();
    let p = root.join("data/motions/humanoid3d_walk.txt");
    if !p.is_file() {
        return None;
    }
    let clip = motion::deepmimic::load_clip(&p, &c).unwrap();
    Some((c, clip))
}

fn secs() -> f64 {
    std::env::var("SIM_BENCH_SECS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(3.0)
}

/// Samples per second of a VecEnv on `threads` threads, the mean episode length (samples),
/// the share of CPU time spent inside rapier's step and the CPU µs per physics step.
fn env_throughput(model: &Arc<EnvModel>, threads: usize) -> (f64, f64, f64, f64) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        let mut v = VecEnv::new(model.clone(), NUM_ENVS, 1).unwrap();
        let mut rng = Pcg64Mcg::seed_from_u64(2);
        let d = model.act_dim();
        let mut norm = vec![0.0f32; NUM_ENVS * d];
        let mut act = vec![0.0f32; NUM_ENVS * d];
        let mut step = |v: &mut VecEnv| {
            for x in &mut norm {
                *x = rng.random_range(-1.0..1.0);
            }
            for (a, n) in act.chunks_mut(d).zip(norm.chunks(d)) {
                model.action_space.denormalize(n, a);
            }
            v.step(&act);
        };
        for _ in 0..20 {
            step(&mut v);
        }
        let c0 = v.counters();
        let t0 = Instant::now();
        let mut samples = 0usize;
        while t0.elapsed().as_secs_f64() < secs() {
            step(&mut v);
            samples += NUM_ENVS;
        }
        let wall = t0.elapsed().as_secs_f64();
        let c1 = v.counters();
        let episodes = (c1.episodes - c0.episodes).max(1) as f64;
        let physics_secs = 1e-9 * (c1.physics_nanos - c0.physics_nanos) as f64;
        let physics_steps = (c1.physics_steps - c0.physics_steps).max(1) as f64;
        (
            samples as f64 / wall,
            samples as f64 / episodes,
            physics_secs / (wall * threads as f64),
            1e6 * wall * threads as f64 / physics_steps,
        )
    })
}

/// Microseconds per bare physics step, one thread, from RSI states of the clip.
fn bare_physics_us(model: &EnvModel) -> f64 {
    let c = &model.character;
    let clip = &model.clip;
    let mut kin = Kinematics::new(c);
    let mut rng = Pcg64Mcg::seed_from_u64(3);
    let per_episode = model.sim.sim_hz as usize / 2;
    let (mut total_secs, mut steps) = (0.0, 0usize);
    let t_start = Instant::now();
    while t_start.elapsed().as_secs_f64() < secs() {
        let mut world = SimWorld::new(c, &model.sim, RootMode::Free).unwrap();
        let t = rng.random_range(0.0..clip.duration_secs());
        let mut pose = clip.sample_pose(t);
        pose.root_pos_m.y += 0.01;
        let vel = clip.sample_vel(t);
        kin.compute_with_vel(c, &pose, &vel);
        world.set_state(&pose, &vel, &kin);
        let targets: Vec<sim::JointTarget> = pose
            .joints
            .iter()
            .map(|j| match *j {
                motion::JointCoord::Rotation(q) => sim::JointTarget::Rotation(q),
                motion::JointCoord::Angle(a) => sim::JointTarget::Angle(a),
                motion::JointCoord::None => sim::JointTarget::None,
            })
            .collect();
        world.apply_pd(&targets);
        let t0 = Instant::now();
        for _ in 0..per_episode {
            world.step();
        }
        total_secs += t0.elapsed().as_secs_f64();
        steps += per_episode;
    }
    1e6 * total_secs / steps as f64
}

/// The speed-ups tried within rapier's public API (`SIM_BENCH_VARIANTS=1`): 1-thread
/// samples/s at 600 Hz (`SIM_BENCH_VARIANT_HZ` to change), median of 3 interleaved rounds,
/// with the tracking error of each.
fn variants(character: &motion::Character, clip: &motion::MotionClip) {
    type Tweak = fn(&mut SimConfig);
    // Ratios are against rapier's own defaults (the first entry).
    let list: [(&str, Tweak); 8] = [
        ("rapier_defaults", |c| c.tuning.prediction_distance_m = 0.02),
        ("sim_default(prediction_distance_m=0.005)", |_| {}),
        ("prediction_distance_m=0.002", |c| {
            c.tuning.prediction_distance_m = 0.002
        }),
        ("stabilization_iterations=0", |c| {
            c.tuning.prediction_distance_m = 0.02;
            c.tuning.stabilization_iterations = 0;
        }),
        ("contact_clustering=false", |c| {
            c.tuning.prediction_distance_m = 0.02;
            c.tuning.contact_clustering = false;
        }),
        ("self_collisions=false", |c| {
            c.tuning.prediction_distance_m = 0.02;
            c.tuning.self_collisions = false;
        }),
        ("pd_method=spring(no torque limit)", |c| {
            c.tuning.prediction_distance_m = 0.02;
            c.pd_method = sim::PdMethod::Spring;
        }),
        ("pd_method=explicit_p_implicit_d", |c| {
            c.tuning.prediction_distance_m = 0.02;
            c.pd_method = sim::PdMethod::ExplicitPImplicitD;
        }),
    ];
    let models: Vec<_> = list
        .iter()
        .map(|(_, tweak)| {
            let hz = std::env::var("SIM_BENCH_VARIANT_HZ")
                .ok()
                .and_then(|s| s.parse().ok())
                .unwrap_or(600.0);
            let mut sim = SimConfig {
                sim_hz: hz,
                ..SimConfig::default()
            };
            tweak(&mut sim);
            Arc::new(
                EnvModel::new(
                    character,
                    clip.clone(),
                    sim,
                    EpisodeConfig::default(),
                    &RewardConfig::default(),
                )
                .unwrap(),
            )
        })
        .collect();
    let mut rounds = vec![Vec::new(); list.len()];
    for _ in 0..3 {
        for (i, m) in models.iter().enumerate() {
            rounds[i].push(env_throughput(m, 1).0);
        }
    }
    let base = {
        let mut r = rounds[0].clone();
        r.sort_by(f64::total_cmp);
        r[1]
    };
    for (i, (name, _)) in list.iter().enumerate() {
        let mut r = rounds[i].clone();
        r.sort_by(f64::total_cmp);
        let err = sim::tracking::track_pinned(character, clip, &models[i].sim, 2.0).unwrap();
        println!(
            "sim-variant {name} samples_per_s={:.1} ratio={:.3} tracking_err_rad={:.4}",
            r[1],
            r[1] / base,
            err.mean_err_rad
        );
    }
}

fn main() {
    let Some((character, clip)) = load() else {
        println!("sim-throughput: SKIP: no walk clip (run scripts/setup-data.sh)");
        return;
    };
    let model_with = |hz: f64, action_mode: ActionMode| {
        let sim = SimConfig {
            sim_hz: hz,
            action_mode,
            ..SimConfig::default()
        };
        Arc::new(
            EnvModel::new(
                &character,
                clip.clone(),
                sim,
                EpisodeConfig::default(),
                &RewardConfig::default(),
            )
            .unwrap(),
        )
    };
    let model_at = |hz: f64| model_with(hz, ActionMode::Absolute);
    if std::env::var_os("SIM_BENCH_VARIANTS").is_some() {
        variants(&character, &clip);
        return;
    }
    // The original's 600 Hz, SimConfig's default, and the shipped run files' environment
    // (data/runs/walk.toml: 120 Hz, residual targets): the trainer's throughput target is a
    // share of that last line's 2-thread figure.
    let default = SimConfig::default();
    let mut configs = vec![(600.0, ActionMode::Absolute)];
    if default.sim_hz != 600.0 {
        configs.push((default.sim_hz, default.action_mode));
    }
    configs.push((120.0, ActionMode::Residual));
    for &(hz, mode) in &configs {
        let model = model_with(hz, mode);
        let mode = match mode {
            ActionMode::Absolute => "absolute",
            ActionMode::Residual => "residual",
        };
        let substeps = model.substeps() as f64;
        let mut one_thread = 0.0;
        let mut physics_share = 1.0;
        for threads in [1, 2] {
            let (sps, ep_len, share, us) = env_throughput(&model, threads);
            if threads == 1 {
                one_thread = sps;
                physics_share = share;
            }
            println!(
                "sim-throughput hz={hz} mode={mode} threads={threads} samples_per_s={sps:.1} us_per_physics_step={us:.1}"
            );
            println!(
                "  (mean episode length {ep_len:.1} samples; 2/1-thread ratio so far {:.2})",
                sps / one_thread
            );
        }
        let bare = bare_physics_us(&model);
        println!(
            "sim-physics hz={hz} us_per_physics_step={bare:.1} samples_per_s_bound={:.1}",
            1e6 / (bare * substeps)
        );
        // The environment's own work, timed in the same run: everything but rapier's step.
        println!(
            "sim-overhead hz={hz} env_over_bare_percent={:.1}",
            100.0 * (1.0 / physics_share - 1.0)
        );
    }
    for hz in [30.0, 60.0, 90.0, 120.0, 240.0, 600.0, 1200.0] {
        let cfg = SimConfig {
            sim_hz: hz,
            ..SimConfig::default()
        };
        let r = sim::tracking::track_pinned(&character, &clip, &cfg, 2.0).unwrap();
        let (sps, _, _, _) = env_throughput(&model_at(hz), 1);
        println!(
            "sim-rate hz={hz} tracking_err_rad={:.4} samples_per_s={sps:.1}",
            r.mean_err_rad
        );
    }
}
