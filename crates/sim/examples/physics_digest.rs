//! A digest of a fixed random-action rollout: 16 walk environments, seeded uniform random
//! actions, 600 control steps, hashed (FNV-1a over the bits of every observation, reward and
//! done flag). Two builds whose physics is bit-identical print the same digests; the first
//! step at which two builds part is printed by comparing their `--trace` output.
//!
//! `cargo run --release -p sim --example physics_digest -- [--trace]`
//!
//! One line per rate: `physics-digest hz=<H> steps=<N> digest=<hex>`.

use std::path::PathBuf;
use std::sync::Arc;

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;
use sim::{ActionMode, EnvModel, EpisodeConfig, RewardConfig, SimConfig, VecEnv};

const NUM_ENVS: usize = 16;
const STEPS: usize = 600;

fn fnv(hash: &mut u64, word: u32) {
    for byte in word.to_le_bytes() {
        *hash ^= u64::from(byte);
        *hash = hash.wrapping_mul(0x0100_0000_01b3);
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let trace = std::env::args().any(|a| a == "--trace");
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let character = motion::character_toml::load(&root.join("data/characters/humanoid3d.toml"))?;
    let clip =
        motion::deepmimic::load_clip(&root.join("data/motions/humanoid3d_walk.txt"), &character)?;
    for (sim_hz, action_mode) in [(120.0, ActionMode::Residual), (600.0, ActionMode::Absolute)] {
        let sim = SimConfig {
            sim_hz,
            action_mode,
            ..SimConfig::default()
        };
        let model = Arc::new(EnvModel::new(
            &character,
            clip.clone(),
            sim,
            EpisodeConfig::default(),
            &RewardConfig::default(),
        )?);
        let mut envs = VecEnv::new(model.clone(), NUM_ENVS, 7)?;
        let mut rng = Pcg64Mcg::seed_from_u64(11);
        let d = model.act_dim();
        let mut norm = vec![0.0f32; NUM_ENVS * d];
        let mut act = vec![0.0f32; NUM_ENVS * d];
        let mut hash = 0xcbf2_9ce4_8422_2325_u64;
        for step in 0..STEPS {
            for x in &mut norm {
                *x = rng.random_range(-1.0..1.0);
            }
            for (a, n) in act.chunks_mut(d).zip(norm.chunks(d)) {
                model.action_space.denormalize(n, a);
            }
            envs.step(&act);
            for x in envs.obs() {
                fnv(&mut hash, x.to_bits());
            }
            for info in envs.infos() {
                fnv(&mut hash, info.reward.total.to_bits());
                fnv(&mut hash, info.done as u32);
            }
            if trace {
                println!("trace hz={sim_hz} step={step} digest={hash:016x}");
            }
        }
        println!("physics-digest hz={sim_hz} steps={STEPS} digest={hash:016x}");
    }
    Ok(())
}
