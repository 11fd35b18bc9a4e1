//! Pushes in the viewer: the survived/fell counter and the arrow, on the standing fixture
//! (tests/common: a zero residual policy on a still standing clip, which stands unpushed).
//!
//! Expected outcomes, worked by hand: the humanoid weighs about 45 kg, so 50 N for 0.1 s
//! (5 N·s) moves its centre of mass at about 0.1 m/s, a nudge the PD stance absorbs; 600 N
//! for 0.3 s (180 N·s) is about 4 m/s sideways, more than any standing pose recovers from.
#![allow(
    clippy::unwrap_used,
    reason = "test code: a failed unwrap is a failed test"
)]

mod common;

use glam::Vec3;
use sim::Done;
use viewer::Stage;
use viewer::camera::{OrbitCamera, ViewPreset};
use viewer::stage::PUSH_SURVIVAL_SECS;
use viewer::view::{self, ViewOptions};

const ROOT: usize = 0;
const CHEST: usize = 1;

fn standing_stage(test: &str) -> Stage {
    let run = common::standing_run(test);
    let s = Stage::open(&run, None).unwrap();
    assert!(s.has_policy());
    s
}

fn run_for(s: &mut Stage, secs: f64) {
    let steps = (secs / s.control_dt_secs()).ceil() as usize;
    for _ in 0..steps {
        s.step();
    }
}

#[test]
fn the_fixture_stands_when_nobody_pushes() {
    let mut s = standing_stage("stands");
    run_for(&mut s, 3.0);
    assert_eq!(s.last_done, Done::Running);
    assert_eq!(s.pushes.given, 0);
}

#[test]
fn a_nudge_counts_as_survived_after_the_survival_window() {
    let mut s = standing_stage("nudge");
    s.push(ROOT, Vec3::new(50.0, 0.0, 0.0), 0.1);
    assert_eq!(s.pushes.given, 1);
    // Not decided before the window has passed.
    run_for(&mut s, PUSH_SURVIVAL_SECS - 0.2);
    assert_eq!((s.pushes.survived, s.pushes.failed), (0, 0));
    run_for(&mut s, 0.3);
    assert_eq!(s.last_done, Done::Running);
    assert_eq!((s.pushes.survived, s.pushes.failed), (1, 0));
}

#[test]
fn a_shove_counts_as_a_fall_and_further_pushes_wait_for_a_reset() {
    let mut s = standing_stage("shove");
    s.push(CHEST, Vec3::new(0.0, 0.0, 600.0), 0.3);
    run_for(&mut s, PUSH_SURVIVAL_SECS);
    assert_ne!(
        s.last_done,
        Done::Running,
        "600 N for 0.3 s should topple it"
    );
    assert_eq!((s.pushes.survived, s.pushes.failed), (0, 1));
    // After the fall a push is ignored; a reset lets the next one count again.
    s.push(CHEST, Vec3::new(0.0, 0.0, 50.0), 0.1);
    assert_eq!(s.pushes.given, 1);
    s.reset(Some(0.0));
    s.push(CHEST, Vec3::new(0.0, 0.0, 50.0), 0.1);
    assert_eq!(s.pushes.given, 2);
}

#[test]
fn clip_playback_ignores_pushes() {
    let run = common::standing_run("playback");
    let mut s = Stage::open(&run.join("stand.txt"), None).unwrap();
    assert!(!s.has_policy());
    s.push(CHEST, Vec3::new(0.0, 0.0, 600.0), 0.3);
    assert_eq!(s.pushes.given, 0);
    assert!(s.active_push().is_none());
}

#[test]
fn the_push_arrow_ends_at_the_body_and_scales_with_the_force() {
    let mut s = standing_stage("arrow");
    let force = Vec3::new(0.0, 0.0, 300.0);
    s.push(CHEST, force, 0.2);
    assert_eq!(s.active_push(), Some((CHEST, force)));
    let chest = s.state().body_pos_m[CHEST];
    let camera = OrbitCamera::preset(ViewPreset::Side, s.root_m());
    let frame = view::frame(&s, &camera, &ViewOptions::default(), [640, 480]);
    let arrow: Vec<_> = frame
        .items
        .iter()
        .filter(|i| i.instance.color == [1.0, 0.55, 0.0, 1.0])
        .collect();
    assert_eq!(arrow.len(), 2, "a shaft and a head");
    // 1 m per 500 N ending at the body: 300 N → a 0.6 m shaft centred 0.3 m behind the
    // chest along the force, its head on the chest.
    let [_, y_axis, _, shaft_at] = arrow[0].instance.model;
    let y_scale = Vec3::from_slice(&y_axis[..3]).length();
    assert!((y_scale - 0.3).abs() < 1e-4, "half shaft length {y_scale}");
    let shaft = Vec3::from_slice(&shaft_at[..3]);
    assert!(
        shaft.distance(chest - Vec3::new(0.0, 0.0, 0.3)) < 1e-4,
        "{shaft}"
    );
    let head = Vec3::from_slice(&arrow[1].instance.model[3][..3]);
    assert!(head.distance(chest) < 1e-4, "{head} vs {chest}");
    // After the push the arrow is gone.
    run_for(&mut s, 0.3);
    assert!(s.active_push().is_none());
    let frame = view::frame(&s, &camera, &ViewOptions::default(), [640, 480]);
    assert!(
        frame
            .items
            .iter()
            .all(|i| i.instance.color != [1.0, 0.55, 0.0, 1.0])
    );
}
