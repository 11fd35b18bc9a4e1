//! PPO checks: hand-worked losses, the tch forward against the plain-Rust forward, exact
//! resume, and learning a toy task to a known return in seconds.
#![allow(clippy::unwrap_used, reason = "test code")]

use std::collections::BTreeMap;

use ppo::agent::{bound_penalty, clipped_surrogate};
use ppo::rollout::gaussian_log_prob;
use ppo::{Agent, DeviceKind, Env, PpoConfig, Preset, Resolved, Rollout, Single, Spaces, StepEnd};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;
use tch::Tensor;

#[test]
fn hand_worked_losses() {
    // ρ = (0.5, 1.0, 1.5), A = (1, −1, 2), ε = 0.2:
    // min(0.5, 0.8) = 0.5; min(−1, −1) = −1; min(3, 2.4) = 2.4.
    let s = clipped_surrogate(
        &Tensor::from_slice(&[0.5f32, 1.0, 1.5]),
        &Tensor::from_slice(&[1.0f32, -1.0, 2.0]),
        0.2,
    );
    assert_eq!(Vec::<f32>::try_from(s).unwrap(), [0.5, -1.0, 2.4]);
    // Negative advantage with a low ratio is clipped from below: ρ = 0.5, A = −1 →
    // min(−0.5, −0.8) = −0.8.
    let s = clipped_surrogate(
        &Tensor::from_slice(&[0.5f32]),
        &Tensor::from_slice(&[-1.0f32]),
        0.2,
    );
    assert!((Vec::<f32>::try_from(s).unwrap()[0] + 0.8).abs() < 1e-6);
    // Bounds [−1, 1]: μ = (2, 0.5) → ½·(1² + 0) = 0.5; μ = (−3, −1) → ½·4 = 2.
    let mean = Tensor::from_slice(&[2.0f32, 0.5, -3.0, -1.0]).view([2, 2]);
    let b = bound_penalty(
        &mean,
        &Tensor::from_slice(&[-1.0f32, -1.0]),
        &Tensor::from_slice(&[1.0f32, 1.0]),
    );
    assert_eq!(Vec::<f32>::try_from(b).unwrap(), [0.5, 2.0]);
    // log N(1; 0, 0.5²) = −½·2² − ln 0.5 − ½ ln 2π = −2 + 0.693147 − 0.918939 = −2.225791.
    assert!((gaussian_log_prob(&[1.0], &[0.0], &[0.5]) + 2.225791).abs() < 1e-5);
}

/// A toy task with a known optimum: each episode draws a target in [−1, 1]; the observation
/// is (target, step/10); the reward is exp(−4 (a − target)²) per step for 10 steps. The best
/// return is 10 (reward 1 per step); a policy that ignores the target gets about 0.6 per step.
struct Toy {
    n: usize,
    obs: Vec<f32>,
    final_obs: Vec<f32>,
    t: Vec<usize>,
    rng: Pcg64Mcg,
}

impl Toy {
    fn new(n: usize, seed: u64) -> Self {
        let mut s = Self {
            n,
            obs: vec![0.0; 2 * n],
            final_obs: vec![0.0; 2 * n],
            t: vec![0; n],
            rng: Pcg64Mcg::seed_from_u64(seed),
        };
        for i in 0..n {
            s.reset(i);
        }
        s
    }
    fn reset(&mut self, i: usize) {
        self.obs[2 * i] = self.rng.random_range(-1.0..1.0);
        self.obs[2 * i + 1] = 0.0;
        self.t[i] = 0;
    }
}

impl Env for Toy {
    fn num_envs(&self) -> usize {
        self.n
    }
    fn obs_dim(&self) -> usize {
        2
    }
    fn act_dim(&self) -> usize {
        1
    }
    fn obs(&self) -> &[f32] {
        &self.obs
    }
    fn step(&mut self, actions: &[f32], rewards: &mut [f32], ends: &mut [StepEnd]) {
        for i in 0..self.n {
            let e = actions[i] - self.obs[2 * i];
            rewards[i] = (-4.0 * e * e).exp();
            self.t[i] += 1;
            self.obs[2 * i + 1] = self.t[i] as f32 / 10.0;
            ends[i] = if self.t[i] >= 10 {
                StepEnd::Truncated
            } else {
                StepEnd::Continue
            };
            if ends[i] != StepEnd::Continue {
                self.final_obs[2 * i..2 * i + 2].copy_from_slice(&self.obs[2 * i..2 * i + 2]);
                self.reset(i);
            }
        }
    }
    fn final_obs(&self) -> &[f32] {
        &self.final_obs
    }
}

fn toy_spaces() -> Spaces {
    Spaces {
        obs_dim: 2,
        act_dim: 1,
        fixed_obs: vec![],
        action_offset: vec![0.0],
        action_scale: vec![1.0],
        bound_low: vec![-2.0],
        bound_high: vec![2.0],
    }
}

fn toy_cfg() -> Resolved {
    let cfg = PpoConfig {
        preset: Preset::Fast,
        actor_hidden: Some(vec![32, 32]),
        critic_hidden: Some(vec![32, 32]),
        actor_lr: Some(1e-3),
        critic_lr: Some(3e-3),
        kl_target: Some(0.0),
        steps_per_env: Some(16),
        minibatch: Some(128),
        action_std: Some(0.2),
        normalizer_samples: Some(10_000),
        ..PpoConfig::default()
    };
    cfg.resolve().unwrap()
}

/// Mean reward per step of the deterministic policy over fresh episodes.
fn test_reward(agent: &Agent) -> f64 {
    let mut env = Toy::new(64, 999);
    let (mut mean, mut val) = (vec![0.0; 64], vec![0.0; 64]);
    let (mut r, mut e) = (vec![0.0; 64], vec![StepEnd::Continue; 64]);
    let mut total = 0.0;
    for _ in 0..10 {
        let obs = env.obs().to_vec();
        agent.act(&obs, 64, &mut mean, &mut val);
        env.step(&mean, &mut r, &mut e);
        total += r.iter().map(|x| f64::from(*x)).sum::<f64>();
    }
    total / 640.0
}

#[test]
fn learns_the_toy_task_to_its_known_return() {
    tch::manual_seed(0);
    let cfg = toy_cfg();
    let mut agent = Agent::new(cfg.clone(), toy_spaces()).unwrap();
    let mut env = Toy::new(32, 1);
    let mut rollout = Rollout::new(cfg.steps_per_env, 32, 2, 1);
    let before = test_reward(&agent);
    for it in 0..60u64 {
        rollout.collect(&agent, &mut env, 1.0, 2 + it).unwrap();
        let batch = rollout.to_batch(cfg.gamma, cfg.lambda);
        agent.norm.update(&batch.obs, batch.len());
        let mut shuffle_rng = Pcg64Mcg::seed_from_u64(3);
        agent
            .update(
                &batch,
                |n| ppo::rollout::permutation(n, &mut shuffle_rng),
                &Single,
            )
            .unwrap();
        agent.refresh_norm();
    }
    let after = test_reward(&agent);
    println!("toy: mean reward per step {before:.3} → {after:.3} (optimum 1)");
    // Ignoring the target: E[exp(−4 t²)], t ~ U[−1, 1] = 0.598 (the initial policy's level);
    // reward 0.95 per step needs |a − t| < 0.11 on average.
    assert!(before < 0.7, "{before}");
    assert!(
        after > 0.95,
        "PPO reached only {after} of the optimum 1 per step"
    );
}

#[test]
fn tch_and_plain_rust_forward_agree() {
    tch::manual_seed(4);
    let cfg = PpoConfig {
        preset: Preset::Paper,
        ..PpoConfig::default()
    }
    .resolve()
    .unwrap();
    let spaces = Spaces {
        obs_dim: 197,
        act_dim: 36,
        fixed_obs: vec![(0, 0.5, 0.5)],
        action_offset: (0..36).map(|i| i as f32 * 0.01).collect(),
        action_scale: vec![2.0; 36],
        bound_low: vec![-1.0; 36],
        bound_high: vec![1.0; 36],
    };
    let mut agent = Agent::new(cfg, spaces).unwrap();
    let mut rng = Pcg64Mcg::seed_from_u64(5);
    let obs: Vec<f32> = (0..197 * 4).map(|_| rng.random_range(-2.0..2.0)).collect();
    agent.norm.update(&obs, 4);
    agent.refresh_norm();
    let (mut mean, mut val) = (vec![0.0; 36 * 4], vec![0.0; 4]);
    agent.act(&obs, 4, &mut mean, &mut val);
    let ck = agent.to_checkpoint(1, 2, "h", BTreeMap::new()).unwrap();
    let mut p = policy::Policy::new(ck);
    let (mut worst, mut worst_value) = (0.0f32, 0.0f32);
    for r in 0..4 {
        let o = &obs[r * 197..(r + 1) * 197];
        let mut act = vec![0.0; 36];
        p.act(o, &mut act);
        for k in 0..36 {
            // Physical action = offset + scale · normalised mean.
            let want = (k as f32 * 0.01) + 2.0 * mean[r * 36 + k];
            worst = worst.max((act[k] - want).abs());
        }
        // The value in return units (up to 1 / (1 − γ) = 20): compared relative to its size,
        // as f32 numbers of that size are.
        worst_value = worst_value.max((p.value(o) - val[r]).abs() / val[r].abs().max(1.0));
    }
    println!("largest difference: actions {worst:.2e}, values (relative) {worst_value:.2e}");
    assert!(worst < 1e-5, "tch and plain-Rust actions differ by {worst}");
    assert!(
        worst_value < 1e-5,
        "tch and plain-Rust values differ by {worst_value} (relative)"
    );
}

#[test]
fn saved_state_resumes_exactly() {
    tch::manual_seed(6);
    let cfg = toy_cfg();
    let mut a = Agent::new(cfg.clone(), toy_spaces()).unwrap();
    let mut env = Toy::new(16, 7);
    let mut rollout = Rollout::new(cfg.steps_per_env, 16, 2, 1);
    let step = |agent: &mut Agent, env: &mut Toy, rollout: &mut Rollout, seed: u64| {
        rollout.collect(agent, env, 1.0, seed).unwrap();
        let batch = rollout.to_batch(0.95, 0.95);
        agent.norm.update(&batch.obs, batch.len());
        let mut srng = Pcg64Mcg::seed_from_u64(9);
        let s = agent
            .update(&batch, |n| ppo::rollout::permutation(n, &mut srng), &Single)
            .unwrap();
        agent.refresh_norm();
        s
    };
    step(&mut a, &mut env, &mut rollout, 8);
    let dir = std::env::temp_dir().join(format!("ppo-state-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("state.pt");
    a.save_state(&path, b"{\"iteration\": 7}").unwrap();
    tch::manual_seed(123); // a different init, overwritten by the load
    let mut b = Agent::new(cfg, toy_spaces()).unwrap();
    let extra = b.load_state(&path).unwrap();
    assert_eq!(extra.as_deref(), Some(&b"{\"iteration\": 7}"[..]));
    // Continue both from identical environments and generators: identical updates.
    let (mut env_a, mut env_b) = (Toy::new(16, 10), Toy::new(16, 10));
    let sa = step(&mut a, &mut env_a, &mut rollout, 11);
    let sb = step(&mut b, &mut env_b, &mut rollout, 11);
    assert_eq!(sa, sb);
    let obs = [0.3f32, 0.1];
    let (mut ma, mut va, mut mb, mut vb) = ([0.0], [0.0], [0.0], [0.0]);
    a.act(&obs, 1, &mut ma, &mut va);
    b.act(&obs, 1, &mut mb, &mut vb);
    assert_eq!((ma, va), (mb, vb));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn cuda_device_is_used_when_present_and_refused_clearly_otherwise() {
    assert_eq!(
        ppo::agent::device(DeviceKind::Cpu).unwrap(),
        tch::Device::Cpu
    );
    match ppo::agent::device(DeviceKind::Cuda) {
        Ok(d) => {
            assert!(
                tch::Cuda::is_available(),
                "cuda accepted without a CUDA device"
            );
            assert_eq!(d, tch::Device::Cuda(0));
            // The tensors really live there.
            let t = Tensor::from_slice(&[1.0f32, 2.0]).to_device(d);
            assert_eq!(t.device(), d);
        }
        Err(e) => {
            assert!(
                !tch::Cuda::is_available(),
                "cuda refused although present: {e}"
            );
            let msg = e.to_string();
            assert!(
                msg.contains("ppo.device") && msg.contains("no CUDA device"),
                "{msg}"
            );
        }
    }
    // Any other name is a parse error that lists the two there are.
    let e = toml::from_str::<PpoConfig>("device = \"tpu\"\n")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("device") && e.contains("tpu") && e.contains("cpu") && e.contains("cuda"),
        "{e}"
    );
}

#[test]
fn an_actor_lr_the_adaptive_rate_would_move_is_refused() {
    // The fast preset adapts the rate (kl_target 0.05) within [1e-5, 1e-3]: 5e-6 would be
    // raised to 1e-5 after the first update without a word, so it is an error naming the key.
    let cfg = |lr: f64, kl: Option<f64>| PpoConfig {
        preset: Preset::Fast,
        actor_lr: Some(lr),
        kl_target: kl,
        ..PpoConfig::default()
    };
    let err = cfg(5e-6, None).resolve().unwrap_err().to_string();
    assert!(
        err.contains("ppo.actor_lr") && err.contains("[1e-5, 1e-3]") && err.contains("kl_target"),
        "{err}"
    );
    assert!(cfg(2e-3, None).resolve().is_err());
    // Inside the range, or with a fixed rate (kl_target = 0, as the paper preset), it stands.
    assert_eq!(cfg(1e-5, None).resolve().unwrap().actor_lr, 1e-5);
    assert_eq!(cfg(5e-6, Some(0.0)).resolve().unwrap().actor_lr, 5e-6);
}

#[test]
fn the_schedules_are_linear_and_the_decay_holds_the_kl_rule() {
    // By hand, a decay over [5 M, 7.5 M] samples: 1 up to 5 M, (7.5 − 6.25)/2.5 = 0.5 at
    // 6.25 M, 0 at 7.5 M and after; and the jump hop row's exploration rate, 1 → 0.05 over
    // 7.5 M: 1 − 0.95/2 = 0.525 at 3.75 M, 0.05 at 7.5 M and after.
    let cfg = PpoConfig {
        actor_lr_decay_samples: Some(Some([5_000_000, 7_500_000])),
        exploration_end: Some(0.05),
        exploration_anneal_samples: Some(7_500_000),
        ..PpoConfig::default()
    }
    .resolve()
    .unwrap();
    for (samples, factor, rate) in [
        (0, 1.0, 1.0),
        (3_750_000, 1.0, 0.525),
        (5_000_000, 1.0, 1.0 - 0.95 * 2.0 / 3.0),
        (6_250_000, 0.5, 1.0 - 0.95 * 6.25 / 7.5),
        (7_000_000, 0.2, 1.0 - 0.95 * 7.0 / 7.5),
        (7_500_000, 0.0, 0.05),
        (9_000_000, 0.0, 0.05),
    ] {
        let got = (cfg.actor_lr_factor(samples), cfg.exploration_rate(samples));
        assert!(
            (got.0 - factor).abs() < 1e-12 && (got.1 - rate).abs() < 1e-12,
            "{samples}: {got:?} != ({factor}, {rate})"
        );
    }
    // The fast preset's defaults: no decay, and exploration 1 → 1.
    assert_eq!(
        PpoConfig::default()
            .resolve()
            .unwrap()
            .exploration_rate(1 << 30),
        1.0
    );
    assert_eq!(
        PpoConfig::default()
            .resolve()
            .unwrap()
            .actor_lr_factor(1 << 40),
        1.0
    );
    let err = PpoConfig {
        actor_lr_decay_samples: Some(Some([7_500_000, 5_000_000])),
        ..PpoConfig::default()
    }
    .resolve()
    .unwrap_err()
    .to_string();
    assert!(
        err.contains("ppo.actor_lr_decay_samples") && err.contains("from < to"),
        "{err}"
    );

    // A factor of 0 leaves the actor where it is (the same means, KL exactly 0) and the KL
    // rule holds its rate, which a KL of 0 (below half the target) would otherwise raise by
    // 1.5; the critic still learns. A factor of 1 moves the actor.
    let update_with = |factor: f64| {
        tch::manual_seed(0);
        let cfg = Resolved {
            kl_target: 0.01,
            ..toy_cfg()
        };
        let mut agent = Agent::new(cfg.clone(), toy_spaces()).unwrap();
        let mut env = Toy::new(32, 1);
        let mut rollout = Rollout::new(cfg.steps_per_env, 32, 2, 1);
        rollout.collect(&agent, &mut env, 1.0, 2).unwrap();
        let batch = rollout.to_batch(cfg.gamma, cfg.lambda);
        let obs = batch.obs[..64].to_vec();
        let (mut m0, mut v0) = (vec![0.0; 32], vec![0.0; 32]);
        agent.act(&obs, 32, &mut m0, &mut v0);
        agent.set_actor_lr_factor(factor);
        let mut rng = Pcg64Mcg::seed_from_u64(3);
        let stats = agent
            .update(&batch, |n| ppo::rollout::permutation(n, &mut rng), &Single)
            .unwrap();
        let (mut m1, mut v1) = (vec![0.0; 32], vec![0.0; 32]);
        agent.act(&obs, 32, &mut m1, &mut v1);
        (
            m0 == m1,
            v0 == v1,
            stats.approx_kl,
            agent.actor_lr,
            stats.actor_lr,
        )
    };
    let (same_means, same_values, kl, rate, used) = update_with(0.0);
    assert!(
        same_means && !same_values && kl == 0.0,
        "{same_means} {same_values} {kl}"
    );
    assert_eq!((rate, used), (1e-3, 0.0));
    let (same_means, _, kl, _, used) = update_with(1.0);
    assert!(
        !same_means && kl != 0.0 && used == 1e-3,
        "{same_means} {kl} {used}"
    );
}

/// The toy task with one observation or reward of one environment made NaN after `at`
/// steps, the step reported as `end` (a bug of an environment that does not discard).
struct Poisoned {
    toy: Toy,
    steps: usize,
    at: usize,
    obs: bool,
    end: StepEnd,
}

impl Env for Poisoned {
    fn num_envs(&self) -> usize {
        self.toy.num_envs()
    }
    fn obs_dim(&self) -> usize {
        2
    }
    fn act_dim(&self) -> usize {
        1
    }
    fn obs(&self) -> &[f32] {
        self.toy.obs()
    }
    fn step(&mut self, actions: &[f32], rewards: &mut [f32], ends: &mut [StepEnd]) {
        self.toy.step(actions, rewards, ends);
        self.steps += 1;
        if self.steps == self.at {
            ends[3] = self.end;
            match (self.obs, self.end) {
                // A discarded step: the environment resets, so the NaN is in the final
                // observation, which a discarded episode never bootstraps from.
                (true, StepEnd::Discard) => {
                    self.toy.final_obs[2 * 3] = f32::NAN;
                    self.toy.reset(3);
                }
                (true, _) => self.toy.obs[2 * 3] = f32::NAN,
                (false, _) => rewards[3] = f32::INFINITY,
            }
        }
    }
    fn final_obs(&self) -> &[f32] {
        self.toy.final_obs()
    }
}

#[test]
fn a_nan_observation_reward_or_loss_stops_the_update_and_names_itself() {
    tch::manual_seed(0);
    let cfg = toy_cfg();
    let agent = Agent::new(cfg.clone(), toy_spaces()).unwrap();
    let collect = |obs: bool, end: StepEnd| {
        let mut env = Poisoned {
            toy: Toy::new(8, 1),
            steps: 0,
            at: 5,
            obs,
            end,
        };
        let mut rollout = Rollout::new(cfg.steps_per_env, 8, 2, 1);
        rollout.collect(&agent, &mut env, 1.0, 2).map(|_| rollout)
    };
    // An observation that goes NaN while its episode continues: named, with its step.
    let err = collect(true, StepEnd::Continue).err().unwrap().to_string();
    assert!(
        err.contains("observation 0 of environment 3 (NaN) is not finite (rollout step 6)"),
        "{err}"
    );
    // An infinite reward of a step that is not discarded.
    let err = collect(false, StepEnd::Continue).err().unwrap().to_string();
    assert!(
        err.contains("the reward of environment 3 (inf) is not finite (rollout step 5)"),
        "{err}"
    );
    // A discarded step (an exploded episode, reset): its reward and final observation are
    // never learnt from, so they stop nothing.
    assert!(collect(true, StepEnd::Discard).is_ok());
    assert!(collect(false, StepEnd::Discard).is_ok());
    // Losses: a NaN value target makes the critic loss NaN, a NaN old log-probability the
    // actor's; each stops the update in its first minibatch.
    let good = collect(true, StepEnd::Discard)
        .unwrap()
        .to_batch(cfg.gamma, cfg.lambda);
    for (field, what) in [("returns", "the critic loss"), ("logp", "the actor loss")] {
        let mut batch = good.clone();
        match field {
            "returns" => batch.returns[7] = f32::NAN,
            _ => batch.logp[7] = f32::NAN,
        }
        let mut agent = Agent::new(cfg.clone(), toy_spaces()).unwrap();
        let mut rng = Pcg64Mcg::seed_from_u64(3);
        let err = agent
            .update(&batch, |n| ppo::rollout::permutation(n, &mut rng), &Single)
            .unwrap_err()
            .to_string();
        assert!(
            err.contains(&format!("{what} (NaN) is not finite (pass 1, minibatch 1)")),
            "{field}: {err}"
        );
    }
}
