//! The panels around the views: controls (open, play, speed, phase, ghost, camera), pushes,
//! the plots under the views, the messages bar and the help window.

use egui::Color32;

use super::ViewerApp;
use super::clock::SPEED_RANGE;
use super::input::SHORTCUTS;
use crate::camera::ViewPreset;
use crate::plots;
use crate::view::Ghost;

/// Height of the plots panel (points).
pub const PLOTS_HEIGHT_PX: f32 = 200.0;

/// Height of the learning curve in the controls panel (points).
const LEARNING_PLOT_HEIGHT_PX: f32 = 150.0;

/// Messages (errors) in red.
const MESSAGE_COLOR: Color32 = Color32::from_rgb(190, 30, 30);

impl ViewerApp {
    /// The side panel's controls.
    pub fn controls_ui(&mut self, ui: &mut egui::Ui) {
        ui.heading("deepmimic-rs viewer");
        self.sources_ui(ui);
        ui.separator();
        self.playback_ui(ui);
        ui.separator();
        ui.label("Reference ghost");
        ui.horizontal(|ui| {
            ui.radio_value(&mut self.options.ghost, Ghost::Overlay, "overlay");
            ui.radio_value(&mut self.options.ghost, Ghost::Offset, "beside");
            ui.radio_value(&mut self.options.ghost, Ghost::Off, "off");
        });
        ui.checkbox(&mut self.options.shadows, "shadows");
        ui.checkbox(&mut self.options.contacts, "ground-contact markers");
        ui.separator();
        self.camera_ui(ui);
        ui.separator();
        self.push_ui(ui);
        ui.separator();
        if self.show_stats {
            ui.label(self.stats.summary());
        }
        if let Some(p) = self.panes.first()
            && !p.stage.metrics.is_empty()
        {
            egui::CollapsingHeader::new("learning curve (metrics.jsonl)").show(ui, |ui| {
                if let Some(m) = &p.stage.metrics_problem {
                    ui.colored_label(MESSAGE_COLOR, m);
                }
                plots::learning_plot_ui(
                    ui,
                    &p.stage.metrics,
                    p.stage.model.sim.control_hz,
                    LEARNING_PLOT_HEIGHT_PX,
                );
            });
        }
        if ui.button("Help (H)").clicked() {
            self.show_help = true;
        }
    }

    /// What each view shows, and the buttons that open another.
    fn sources_ui(&mut self, ui: &mut egui::Ui) {
        for (k, p) in self.panes.iter().enumerate() {
            let s = &p.stage;
            ui.label(format!(
                "{}: {}  |  {} on {}",
                if k == 0 { "view" } else { "compare" },
                s.source.label(),
                s.clip_label(),
                s.model.character.name
            ));
            if let Some((iteration, samples)) = s.checkpoint_iteration() {
                ui.label(format!(
                    "    iteration {iteration}, {:.2} M samples{}",
                    samples as f64 / 1e6,
                    if s.follows_training() {
                        " (following the run: a newer checkpoint loads by itself)"
                    } else {
                        ""
                    }
                ));
            }
        }
        ui.horizontal(|ui| {
            if ui.button("Open...").clicked() {
                self.open_browser(0);
            }
            if ui.button("Compare with...").clicked() {
                self.open_browser(1);
            }
            if self.panes.len() > 1 && ui.button("Single view").clicked() {
                self.panes.truncate(1);
            }
        });
    }

    /// Play, step, reset, speed, phase, and the main view's clock.
    fn playback_ui(&mut self, ui: &mut egui::Ui) {
        ui.horizontal(|ui| {
            let label = if self.playing { "Pause" } else { "Play" };
            if ui.button(label).clicked() {
                self.playing = !self.playing;
            }
            if ui
                .add_enabled(!self.playing, egui::Button::new("Step"))
                .clicked()
            {
                self.step_once();
            }
            if ui.button("Reset (random)").clicked() {
                self.sync_resets(None);
            }
        });
        ui.add(
            egui::Slider::new(&mut self.speed, SPEED_RANGE.0..=SPEED_RANGE.1)
                .logarithmic(true)
                .text("speed"),
        );
        ui.horizontal(|ui| {
            ui.add(egui::Slider::new(&mut self.phase, 0.0..=0.999).text("phase"));
            if ui.button("Reset here").clicked() {
                self.sync_resets(Some(f64::from(self.phase)));
            }
        });
        ui.checkbox(&mut self.auto_reset, "reset 1 s after a fall");
        if let Some(p) = self.panes.first() {
            let s = &p.stage;
            ui.label(format!(
                "t = {:.2} s  (clip {:.2} s)  |  {}",
                s.time_secs,
                s.start_clip_secs + s.time_secs,
                match s.last_done {
                    sim::Done::Running => "running",
                    sim::Done::Fail => "fell",
                    sim::Done::TimeLimit => "time limit",
                    sim::Done::Success => "clip finished",
                    sim::Done::Invalid => "simulation exploded",
                }
            ));
        }
    }

    /// Follow and the side / front presets.
    fn camera_ui(&mut self, ui: &mut egui::Ui) {
        ui.label("Camera");
        ui.horizontal(|ui| {
            let mut follow = self.panes.first().is_some_and(|p| p.camera.follow);
            if ui.checkbox(&mut follow, "follow").changed() {
                for p in &mut self.panes {
                    p.camera.follow = follow;
                }
            }
            for (name, preset) in [("side", ViewPreset::Side), ("front", ViewPreset::Front)] {
                if ui.button(name).clicked() {
                    self.set_view_preset(preset);
                }
            }
        });
    }

    /// The push settings and buttons, and each pane's push tally.
    fn push_ui(&mut self, ui: &mut egui::Ui) {
        ui.label("Push");
        let Some(p) = self.panes.first() else {
            return;
        };
        let joints: Vec<String> = p
            .stage
            .model
            .character
            .joints
            .iter()
            .map(|j| j.name.clone())
            .collect();
        let has_policy = p.stage.has_policy();
        let cam = p.camera;
        let current = joints.get(self.push.body).cloned().unwrap_or_default();
        egui::ComboBox::from_label("body to push")
            .selected_text(current)
            .show_ui(ui, |ui| {
                for (k, name) in joints.iter().enumerate() {
                    ui.selectable_value(&mut self.push.body, k, name.as_str());
                }
            });
        ui.add(egui::Slider::new(&mut self.push.force_n, 10.0..=2000.0).text("force (N)"));
        ui.add(egui::Slider::new(&mut self.push.duration_secs, 0.02..=1.0).text("duration (s)"));
        ui.label(format!(
            "impulse {:.0} N s",
            self.push.force_n * self.push.duration_secs
        ));
        ui.add_enabled_ui(has_policy, |ui| {
            ui.horizontal(|ui| {
                let right = cam.right_horizontal();
                let toward = cam.toward_eye_horizontal();
                for (label, dir) in [
                    ("right", right),
                    ("left", -right),
                    ("toward me", toward),
                    ("away", -toward),
                ] {
                    if ui.button(label).clicked() {
                        self.push_now(dir);
                    }
                }
            });
        });
        for p in &self.panes {
            let s = p.stage.pushes;
            ui.label(format!(
                "pushes: {} given, {} survived, {} fell",
                s.given, s.survived, s.failed
            ));
        }
    }

    /// The plots under the views: value and reward terms of the main view, value of the
    /// comparison.
    pub(super) fn plots_ui(&mut self, ui: &mut egui::Ui) {
        let h = PLOTS_HEIGHT_PX - 40.0;
        let n = self.panes.len();
        ui.columns(2 + usize::from(n > 1), |cols| {
            if let Some(p) = self.panes.first() {
                cols[0].label("value V(s), last 10 s");
                plots::value_plot_ui(&mut cols[0], "value 0", &p.stage.history, h);
                cols[1].label("imitation reward terms");
                plots::reward_plot_ui(&mut cols[1], "reward 0", &p.stage.history, h);
            }
            if let Some(p) = self.panes.get(1) {
                cols[2].label("compare: value V(s)");
                plots::value_plot_ui(&mut cols[2], "value 1", &p.stage.history, h);
            }
        });
    }

    /// The messages bar, each message with its dismiss button.
    pub(super) fn messages_ui(&mut self, ui: &mut egui::Ui) {
        if self.messages.is_empty() {
            return;
        }
        egui::Panel::top("messages").show(ui, |ui| {
            let mut dismiss = None;
            for (k, m) in self.messages.iter().enumerate() {
                ui.horizontal(|ui| {
                    ui.colored_label(MESSAGE_COLOR, m);
                    if ui.small_button("dismiss").clicked() {
                        dismiss = Some(k);
                    }
                });
            }
            if let Some(k) = dismiss {
                self.messages.remove(k);
            }
        });
    }
}

/// The help panel's contents.
pub fn help_ui(ui: &mut egui::Ui) {
    egui::Grid::new("shortcuts").striped(true).show(ui, |ui| {
        for (key, what) in SHORTCUTS {
            ui.strong(*key);
            ui.label(*what);
            ui.end_row();
        }
    });
    ui.label("Drop a run folder, checkpoint or clip onto the window to open it.");
}
