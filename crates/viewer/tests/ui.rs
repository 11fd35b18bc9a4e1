//! UI checks with egui_kittest: the help panel lists every shortcut, the app opens a clip and
//! shows its controls (snapshot), the controls act on the app, a right-drag on a body pushes
//! it, bad input becomes a message in the window rather than a crash, and the app follows a
//! training in progress (a replaced checkpoint is loaded and its iteration shown).
#![allow(
    clippy::unwrap_used,
    reason = "test code: a failed unwrap is a failed test"
)]

mod common;

use std::path::{Path, PathBuf};

use egui::{Event, Modifiers, PointerButton, Vec2};
use egui_kittest::kittest::Queryable as _;
use egui_kittest::{Harness, SnapshotOptions};
use viewer::app::{SHORTCUTS, help_ui};
use viewer::{Stage, ViewerApp};

fn snapshot_options() -> SnapshotOptions {
    // lavapipe and llvmpipe differ in a handful of anti-aliased pixels.
    SnapshotOptions::new().max_failed_pixels(200)
}

fn walk_clip(test: &str) -> Option<PathBuf> {
    test_data::deepmimic_clip(test, "humanoid3d_walk.txt")
}

#[test]
fn help_panel_lists_every_shortcut() {
    let mut harness = Harness::builder()
        .with_size(egui::vec2(460.0, 420.0))
        .wgpu()
        .build_ui(help_ui);
    harness.run();
    for (key, what) in SHORTCUTS {
        harness.get_by_label(key);
        harness.get_by_label(what);
    }
    harness.snapshot_options("help_panel", &snapshot_options());
}

fn app_harness(path: &Path) -> Harness<'static, ViewerApp> {
    let stage = Stage::open(path, None).unwrap();
    Harness::builder()
        .with_size(egui::vec2(1280.0, 720.0))
        .wgpu()
        .build_eframe(move |cc| {
            let mut app = ViewerApp::new(cc.wgpu_render_state.as_ref(), vec![stage]);
            app.playing = false;
            app.show_stats = false;
            app
        })
}

#[test]
fn app_shows_a_clip_and_its_controls() {
    let Some(clip) = walk_clip("app_shows_a_clip_and_its_controls") else {
        return;
    };
    let mut harness = app_harness(&clip);
    harness.run();
    harness.get_by_label("Play");
    harness.get_by_label("Reset (random)");
    harness.snapshot_options("app_clip_playback", &snapshot_options());

    // One step while paused advances one control step (1/30 s).
    harness.get_by_label("Step").click();
    harness.run();
    let t = harness.state().panes[0].stage.time_secs;
    assert!((t - 1.0 / 30.0).abs() < 1e-9, "{t}");
    // Play starts the clock.
    harness.get_by_label("Play").click();
    harness.step();
    assert!(harness.state().playing);
}

#[test]
fn bad_input_is_a_message_not_a_crash() {
    let Some(clip) = walk_clip("bad_input_is_a_message_not_a_crash") else {
        return;
    };
    let mut harness = app_harness(&clip);
    harness.run();
    harness.state_mut().open(
        Path::new("/nonexistent/run/checkpoints/latest.safetensors"),
        0,
    );
    // A clip for another character: the walk clip on a one-joint character file.
    let dir = std::env::temp_dir().join(format!("viewer-ui-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let broken = dir.join("broken.txt");
    std::fs::write(&broken, "{\"Loop\": \"wrap\", \"Frames\": [[0.5, 1, 2]]}").unwrap();
    harness.state_mut().open(&broken, 0);
    harness.run();
    let msgs = harness.state().messages.clone();
    assert_eq!(msgs.len(), 2, "{msgs:?}");
    assert!(msgs[0].contains("/nonexistent/run"), "{}", msgs[0]);
    assert!(msgs[1].contains("broken.txt"), "{}", msgs[1]);
    harness.get_by_label(msgs[0].as_str());
    // The app still shows the clip it had.
    assert_eq!(harness.state().panes.len(), 1);
    assert!(harness.state().panes[0].stage.clip_label().contains("walk"));
}

#[test]
fn right_drag_on_a_body_pushes_it_along_the_drag() {
    const CHEST: usize = 1;
    let run = common::standing_run("ui-drag");
    let mut harness = app_harness(&run);
    harness.run();
    let ppp = harness.ctx.pixels_per_point();
    let press = harness.state().body_screen_pos(0, CHEST, ppp).unwrap();
    let button = |pos, pressed| Event::PointerButton {
        pos,
        button: PointerButton::Secondary,
        pressed,
        modifiers: Modifiers::NONE,
    };
    harness.hover_at(press);
    harness.run();
    harness.event(button(press, true));
    harness.run();
    // 100 points to the right in ten moves, then release.
    for k in 1..=10 {
        harness.hover_at(press + Vec2::new(10.0 * k as f32, 0.0));
        harness.run();
    }
    assert_eq!(
        harness.state().panes[0].stage.pushes.given,
        0,
        "pushes on release"
    );
    harness.event(button(press + Vec2::new(100.0, 0.0), false));
    harness.run();
    let app = harness.state();
    let s = &app.panes[0].stage;
    assert_eq!(s.pushes.given, 1);
    // drag_push::drag_force: 100 points = the configured force, along the camera's right.
    let expected = app.panes[0].camera.right_horizontal() * app.push.force_n;
    let (body, force) = s.active_push().unwrap();
    assert_eq!(body, CHEST);
    assert!(force.distance(expected) < 1e-3, "{force} vs {expected}");
}

#[test]
fn the_app_follows_a_training_in_progress() {
    // A run folder whose latest checkpoint is at iteration 0; the "trainer" then replaces it
    // (a temporary file renamed over it, as the trainer writes) with one at iteration 42.
    let dir = common::standing_run("follows_training");
    let mut harness = app_harness(&dir);
    harness.run();
    harness.get_by_label_contains("iteration 0, 0.00 M samples (following the run");
    let latest = dir.join("checkpoints/latest.safetensors");
    let mut policy = policy::Policy::load(&latest).unwrap();
    policy.checkpoint.iteration = 42;
    policy.checkpoint.samples = 1_234_567;
    let tmp = dir.join("checkpoints/.latest.tmp");
    policy.checkpoint.save(&tmp).unwrap();
    std::fs::rename(&tmp, &latest).unwrap();
    // The app looks once a second, also while paused.
    std::thread::sleep(std::time::Duration::from_millis(1100));
    harness.run();
    assert_eq!(
        harness.state().panes[0].stage.checkpoint_iteration(),
        Some((42, 1_234_567))
    );
    harness.get_by_label_contains("iteration 42, 1.23 M samples");
    std::fs::remove_dir_all(&dir).unwrap();
}
