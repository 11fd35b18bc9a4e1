//! Compare mode with runs trained at different control rates: each pane steps at its own
//! rate, so both show the same simulated time (by hand: 0.2 s is 6 steps at 30 Hz and 3 at
//! 15 Hz; stepping both at the first pane's rate would put the 15 Hz pane at 0.4 s).
#![allow(
    clippy::unwrap_used,
    reason = "test code: a failed unwrap is a failed test"
)]

mod common;

use viewer::{Stage, ViewerApp};

#[test]
fn panes_at_different_control_rates_keep_the_same_time() {
    let fast = common::standing_run("compare-rates-30");
    let slow = common::standing_run("compare-rates-15");
    let config = std::fs::read_to_string(slow.join("config.toml")).unwrap();
    std::fs::write(
        slow.join("config.toml"),
        config.replace("[sim]\n", "[sim]\ncontrol_hz = 15\n"),
    )
    .unwrap();
    let a = Stage::open(&fast, None).unwrap();
    let b = Stage::open(&slow, None).unwrap();
    assert_eq!(a.control_dt_secs(), 1.0 / 30.0);
    assert_eq!(b.control_dt_secs(), 1.0 / 15.0);
    let mut app = ViewerApp::new(None, vec![a, b]);
    app.playing = true;
    app.speed = 1.0;
    // 0.2 s plus a little, so that rounding does not leave the last step owed.
    let advanced = app.advance(0.2 + 1e-9);
    assert!((advanced - 0.2).abs() < 1e-9, "{advanced}");
    let times: Vec<f64> = app.panes.iter().map(|p| p.stage.time_secs).collect();
    for t in &times {
        assert!((t - 0.2).abs() < 1e-9, "{times:?}");
    }
    // A slow frame (1 s owed) is capped at 8 steps of the 30 Hz pane (0.267 s) for both
    // panes alike: they stay within one step of the slower pane (1/15 s) of each other.
    app.advance(1.0);
    let (a, b) = (app.panes[0].stage.time_secs, app.panes[1].stage.time_secs);
    assert!((a - (0.2 + 8.0 / 30.0)).abs() < 1e-9, "{a}");
    assert!((a - b).abs() <= 1.0 / 15.0 + 1e-9, "{a} {b}");
}
