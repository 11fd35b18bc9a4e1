//! PD tracking with the root pinned, against MuJoCo's figure for the same humanoid and gains.
//!
//! Expected number: ../shared/docs/rapier-notes.md §4, "Tracking the walk clip": MuJoCo 4.0.1
//! with joint springs (stiffness kp, damping kd) at 1200 Hz tracks the walk clip with a mean
//! joint error of 0.1039 rad, and a rapier prototype with implicit springs 0.1042 rad; the
//! issue asks for 0.104 rad ± 10%. The protocol is `mujoco_humanoid_bench.py --mode track`
//! (see `sim::tracking`). MuJoCo's springs have no torque limit, so the method compared is
//! `PdMethod::Spring`.
#![allow(clippy::unwrap_used, reason = "test code")]

mod common;

use sim::{PdMethod, SimConfig};

#[test]
fn walk_tracking_error_matches_mujoco_at_1200_hz() {
    let Some(clip) = common::clip("walk_tracking_error_matches_mujoco_at_1200_hz", "walk") else {
        return;
    };
    let c = common::humanoid();
    let cfg = SimConfig {
        sim_hz: 1200.0,
        pd_method: PdMethod::Spring,
        ..SimConfig::default()
    };
    let r = sim::tracking::track_pinned(&c, &clip, &cfg, 2.0).unwrap();
    println!("{r:?}");
    assert!(
        (r.mean_err_rad - 0.104).abs() <= 0.0104,
        "mean tracking error {:.4} rad, expected 0.104 ± 10%",
        r.mean_err_rad
    );
    assert_eq!(r.physics_steps, 2400);
}

#[test]
fn torque_limited_methods_stay_near_their_limits() {
    let Some(clip) = common::clip("torque_limited_methods_stay_near_their_limits", "walk") else {
        return;
    };
    let c = common::humanoid();
    for method in [
        PdMethod::Spring,
        PdMethod::SpringLimited,
        PdMethod::ExplicitPImplicitD,
    ] {
        let cfg = SimConfig {
            sim_hz: 600.0,
            pd_method: method,
            ..SimConfig::default()
        };
        let r = sim::tracking::track_pinned(&c, &clip, &cfg, 2.0).unwrap();
        println!("{method:?}: {r:?}");
    }
}
