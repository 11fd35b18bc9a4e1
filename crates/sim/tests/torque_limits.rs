//! Torque limits (the character's `torque_limit_nm`, by norm for spherical joints) under
//! random PD targets, the case where they bind. Limits: docs/DEEPMIMIC.md §4
//! (`cSimBodyJoint::ApplyTau*`).
//!
//! The torque of a step is the one the implicit integration applied,
//! `τ = s·kp·(e − dt·v⁺) − s·kd·v⁺` (see `sim::pd`), read after the step.
#![allow(clippy::unwrap_used, reason = "test code")]

mod common;

use motion::Kinematics;
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;
use sim::world::TorqueReport;
use sim::{ActionSpace, CharState, JointTarget, PdMethod, RootMode, SimConfig, SimWorld};

/// (mean excess over the limit in units of the limit, fraction of joint-steps more than 5%
/// over the limit).
fn random_target_torques(method: PdMethod) -> Option<(f64, f64)> {
    let clip = common::clip("random_target_torques", "walk")?;
    let c = common::humanoid();
    let cfg = SimConfig {
        pd_method: method,
        ..SimConfig::default()
    };
    let space = ActionSpace::new(&c, cfg.action_encoding, cfg.action_mode);
    let mut rng = Pcg64Mcg::seed_from_u64(1);
    let mut kin = Kinematics::new(&c);
    let mut report = TorqueReport::default();
    let mut state = CharState::new(&c);
    let (mut excess, mut over, mut total) = (0.0f64, 0usize, 0usize);
    let substeps = cfg.substeps().unwrap();
    for episode in 0..6 {
        let mut world = SimWorld::new(&c, &cfg, RootMode::Free).unwrap();
        let mut pose = clip.sample_pose(0.2 * f64::from(episode));
        pose.root_pos_m.y += 0.02;
        let vel = clip.sample_vel(0.2 * f64::from(episode));
        kin.compute_with_vel(&c, &pose, &vel);
        world.set_state(&pose, &vel, &kin);
        let mut targets = Vec::new();
        for _ in 0..15 {
            let norm: Vec<f32> = (0..space.dim())
                .map(|_| rng.random_range(-0.3..0.3))
                .collect();
            let mut action = vec![0.0; space.dim()];
            space.denormalize(&norm, &mut action);
            space.decode(&action, &mut targets);
            for _ in 0..substeps {
                world.apply_pd(&targets);
                world.step();
                world.torque_report(&mut report);
                for (j, joint) in c.joints.iter().enumerate() {
                    if let (Some(limit), false) = (
                        joint.torque_limit_nm,
                        matches!(targets[j], JointTarget::None),
                    ) {
                        let r = report.torque_nm[j] / limit;
                        excess += f64::from((r - 1.0).max(0.0));
                        total += 1;
                        if r > 1.05 {
                            over += 1;
                        }
                    }
                }
            }
        }
        world.read_state(&mut state);
        assert!(state.is_finite());
    }
    Some((excess / total as f64, over as f64 / total as f64))
}

#[test]
fn limited_methods_keep_torques_near_the_limits() {
    let Some(spring) = random_target_torques(PdMethod::Spring) else {
        return;
    };
    let limited = random_target_torques(PdMethod::SpringLimited).unwrap();
    let explicit = random_target_torques(PdMethod::ExplicitPImplicitD).unwrap();
    for (name, m) in [
        ("spring (no limit)", spring),
        ("spring_limited", limited),
        ("explicit P + implicit D", explicit),
    ] {
        println!(
            "{name}: mean excess {:.4} of the limit, {:.1}% of joint-steps over",
            m.0,
            100.0 * m.1
        );
    }
    // Random targets drive unlimited PD well past the limits ...
    assert!(spring.0 > 0.1 && spring.1 > 0.05, "{spring:?}");
    // ... the limited methods cut the mean excess at least tenfold and the joint-steps over
    // the limit at least sevenfold (measured at 240 Hz: 32% → 3.2% and 2.1%; at 600 Hz
    // 32% → 2.3% and 2.7%). What remains is the implicit damping at contact impacts: it acts
    // on the end-of-step velocity, which the prediction before the step cannot see.
    for (name, m) in [("spring_limited", limited), ("explicit", explicit)] {
        assert!(m.1 < 0.15 * spring.1, "{name}: {m:?} against {spring:?}");
        assert!(m.0 < 0.1 * spring.0, "{name}: {m:?} against {spring:?}");
    }
}
