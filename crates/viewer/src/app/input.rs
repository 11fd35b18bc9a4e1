//! Input: the keyboard map (and the shortcut list the help panel shows), dropped files, and
//! pushes by right-dragging a body.

use egui::{Key, PointerButton, Pos2};
use glam::Vec3;

use super::ViewerApp;
use super::views::project_to_rect;
use crate::camera::ViewPreset;
use crate::drag_push;
use crate::scene;
use crate::view::Ghost;

/// Keyboard shortcuts, as listed in the help panel.
pub const SHORTCUTS: &[(&str, &str)] = &[
    ("Space", "play / pause"),
    ("Right arrow or S", "one control step (when paused)"),
    ("R", "reset at a random phase"),
    ("0", "reset at the chosen phase"),
    ("+ / -", "faster / slower (0.1x to 4x)"),
    ("P", "push the chosen body"),
    ("G", "ghost: overlay / beside / off"),
    ("F", "camera follows the character"),
    ("1 / 2", "side / front view"),
    ("O", "open a run, checkpoint or clip"),
    ("H or F1", "this help"),
    ("left drag / wheel", "orbit / zoom"),
    (
        "right drag on a body",
        "push it (direction and strength of the drag)",
    ),
];

/// A push being dragged out with the right mouse button.
pub(super) struct DragPush {
    pane: usize,
    body: usize,
    start: Pos2,
    now: Pos2,
}

/// An arrow drawn `1 / ARROW_N_PER_M` metres long per newton of a dragged push.
const ARROW_N_PER_M: f32 = 500.0;

impl ViewerApp {
    /// The keyboard map of [`SHORTCUTS`].
    pub(super) fn keyboard(&mut self, ctx: &egui::Context) {
        if ctx.egui_wants_keyboard_input() {
            return;
        }
        let pressed = |k: Key| ctx.input(|i| i.key_pressed(k));
        if pressed(Key::Space) {
            self.playing = !self.playing;
        }
        if !self.playing && (pressed(Key::ArrowRight) || pressed(Key::S)) {
            self.step_once();
        }
        if pressed(Key::R) {
            self.sync_resets(None);
        }
        if pressed(Key::Num0) {
            self.sync_resets(Some(f64::from(self.phase)));
        }
        if pressed(Key::Plus) || pressed(Key::Equals) {
            self.faster();
        }
        if pressed(Key::Minus) {
            self.slower();
        }
        if pressed(Key::P)
            && let Some(p) = self.panes.first()
        {
            let right = p.camera.right_horizontal();
            self.push_now(right);
        }
        if pressed(Key::G) {
            self.options.ghost = match self.options.ghost {
                Ghost::Overlay => Ghost::Offset,
                Ghost::Offset => Ghost::Off,
                Ghost::Off => Ghost::Overlay,
            };
        }
        if pressed(Key::F) {
            for p in &mut self.panes {
                p.camera.follow = !p.camera.follow;
            }
        }
        for (key, preset) in [
            (Key::Num1, ViewPreset::Side),
            (Key::Num2, ViewPreset::Front),
        ] {
            if pressed(key) {
                self.set_view_preset(preset);
            }
        }
        if pressed(Key::O) {
            self.open_browser(0);
        }
        if pressed(Key::H) || pressed(Key::F1) {
            self.show_help = !self.show_help;
        }
    }

    /// Opens the files dropped onto the window into the main view.
    pub(super) fn dropped_files(&mut self, ctx: &egui::Context) {
        for f in ctx.input(|i| i.raw.dropped_files.clone()) {
            let path = f.path().to_owned();
            self.open(&path, 0);
        }
    }

    /// Right-drag pushes in view `k` (drawn in `rect`): picks the body nearest the press,
    /// follows the drag, and pushes every pane along it on release. Returns the arrow to
    /// draw while dragging.
    pub(super) fn drag_push(
        &mut self,
        ui: &egui::Ui,
        response: &egui::Response,
        k: usize,
        rect: egui::Rect,
    ) -> Vec<scene::Item> {
        let ppp = ui.ctx().pixels_per_point();
        // The drag starts where the button went down, not where egui first saw it move.
        if response.drag_started_by(PointerButton::Secondary)
            && let Some(press) = ui
                .input(|i| i.pointer.press_origin())
                .or_else(|| response.interact_pointer_pos())
        {
            let pane = &self.panes[k];
            let projected = pane
                .stage
                .state()
                .body_pos_m
                .iter()
                .map(|p| project_to_rect(&pane.camera, *p, rect, ppp));
            if let Some(body) = drag_push::pick_body(projected, press) {
                self.drag = Some(DragPush {
                    pane: k,
                    body,
                    start: press,
                    now: press,
                });
            }
        }
        let mut arrow = Vec::new();
        let right = self.panes[k].camera.right_horizontal();
        if let Some(d) = self.drag.as_mut().filter(|d| d.pane == k)
            && let Some(p) = response.interact_pointer_pos()
        {
            d.now = p;
        }
        if let Some(d) = self.drag.as_ref().filter(|d| d.pane == k) {
            let at = self.panes[k].stage.state().body_pos_m[d.body];
            let force = drag_push::drag_force(d.start, d.now, right, self.push.force_n);
            scene::arrow_items(
                at - force / ARROW_N_PER_M,
                at,
                [1.0, 0.8, 0.0, 0.6],
                &mut arrow,
            );
            if response.drag_stopped_by(PointerButton::Secondary) {
                let body = d.body;
                self.drag = None;
                self.push_all(body, force);
            }
        }
        arrow
    }

    /// Pushes the configured body of every pane along `direction` (unit, world frame) with
    /// the configured force and duration.
    pub(super) fn push_now(&mut self, direction: Vec3) {
        let body = self.push.body;
        self.push_all(body, direction * self.push.force_n);
    }

    /// Pushes `body` of every pane with `force_n` (N, world frame) for the configured
    /// duration.
    fn push_all(&mut self, body: usize, force_n: Vec3) {
        let secs = f64::from(self.push.duration_secs);
        for p in &mut self.panes {
            p.stage.push(body, force_n, secs);
        }
    }
}
