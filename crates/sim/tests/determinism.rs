//! Reproducibility: the same seed and number of environments give bitwise-identical results,
//! whatever the number of threads; resetting an environment reproduces a fresh one.
#![allow(clippy::unwrap_used, reason = "test code")]

mod common;

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;
use sim::{EpisodeConfig, ImitationEnv, SimConfig, VecEnv};

/// Uniform random actions in normalised units [−1, 1], mapped to physical units.
fn random_actions(model: &sim::EnvModel, rng: &mut Pcg64Mcg, n: usize) -> Vec<f32> {
    let d = model.act_dim();
    let mut out = vec![0.0; n * d];
    let norm: Vec<f32> = (0..n * d).map(|_| rng.random_range(-1.0..1.0)).collect();
    for (o, a) in out.chunks_mut(d).zip(norm.chunks(d)) {
        model.action_space.denormalize(a, o);
    }
    out
}

fn fingerprint(v: &VecEnv) -> Vec<u32> {
    let mut f: Vec<u32> = v.obs().iter().map(|x| x.to_bits()).collect();
    for i in v.infos() {
        f.push(i.reward.total.to_bits());
        f.push(i.done as u32);
    }
    f
}

fn run(threads: usize, seed: u64) -> Vec<u32> {
    let model = common::walk_model(
        "determinism",
        SimConfig::default(),
        EpisodeConfig::default(),
    )
    .unwrap();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        let mut v = VecEnv::new(model.clone(), 4, seed).unwrap();
        let mut rng = Pcg64Mcg::seed_from_u64(99);
        let mut fp = Vec::new();
        for _ in 0..40 {
            let a = random_actions(&model, &mut rng, 4);
            v.step(&a);
            fp.extend(fingerprint(&v));
        }
        // Random actions make the character fall: resets happened inside the run.
        assert!(v.counters().episodes > 4, "{:?}", v.counters());
        fp
    })
}

#[test]
fn same_seed_same_bits_for_one_and_two_threads() {
    if common::clip("same_seed_same_bits_for_one_and_two_threads", "walk").is_none() {
        return;
    }
    let a = run(1, 5);
    let b = run(1, 5);
    let c = run(2, 5);
    assert_eq!(a, b, "two runs with one thread differ");
    assert_eq!(a, c, "one and two threads differ");
    assert_ne!(a, run(2, 6), "another seed should give another rollout");
}

#[test]
fn reset_reproduces_a_fresh_environment() {
    let Some(model) = common::walk_model(
        "reset_reproduces_a_fresh_environment",
        SimConfig::default(),
        EpisodeConfig::default(),
    ) else {
        return;
    };
    let mut obs = vec![0.0; model.obs_dim()];
    let trace = |env: &mut ImitationEnv, obs: &mut Vec<f32>| {
        let mut rng = Pcg64Mcg::seed_from_u64(3);
        let mut bits = Vec::new();
        env.reset_at(0.3, obs);
        for _ in 0..20 {
            let a = random_actions(&model, &mut rng, 1);
            let info = env.step(&a, obs);
            bits.extend(obs.iter().map(|x| x.to_bits()));
            bits.push(info.reward.total.to_bits());
        }
        bits
    };
    let mut fresh = ImitationEnv::new(model.clone(), 11).unwrap();
    let expected = trace(&mut fresh, &mut obs);
    let mut used = ImitationEnv::new(model.clone(), 11).unwrap();
    used.reset_at(0.9, &mut obs);
    let mut rng = Pcg64Mcg::seed_from_u64(8);
    for _ in 0..15 {
        let a = random_actions(&model, &mut rng, 1);
        used.step(&a, &mut obs);
    }
    assert_eq!(trace(&mut used, &mut obs), expected);
    // And a second fresh environment agrees as well (rebuilding reproduces).
    let mut again = ImitationEnv::new(model.clone(), 12).unwrap();
    assert_eq!(trace(&mut again, &mut obs), expected);
}
