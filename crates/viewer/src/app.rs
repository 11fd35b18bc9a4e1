//! The desktop app: one or two 3D views of simulated characters with their ghosts, the
//! controls, the value/reward plots and the learning curve.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use egui::{Color32, Key, PointerButton, Pos2, Vec2};
use glam::Vec3;
use rand::Rng as _;

use crate::camera::{OrbitCamera, ViewPreset};
use crate::drag_push;
use crate::file_browser::FileBrowser;
use crate::gpu::{SceneCallback, ViewerGpu};
use crate::plots;
use crate::scene;
use crate::session::Session;
use crate::view::{self, Ghost, ViewOptions};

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

/// Height of the plots panel (points).
pub const PLOTS_HEIGHT_PX: f32 = 200.0;

/// Longest frame interval the simulation catches up on (s): slower frames slow it down.
pub const MAX_FRAME_SECS: f64 = 0.25;

/// The most control steps the pane with the shortest control step takes in one frame; time
/// beyond that is dropped (for every pane alike), so that a slow frame does not snowball.
pub const MAX_STEPS_PER_FRAME: u32 = 8;

/// Speeds offered, slowest to fastest.
pub const SPEED_RANGE: (f32, f32) = (0.1, 4.0);

/// Push settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PushSettings {
    /// Body index (joint order).
    pub body: usize,
    /// Force (N).
    pub force_n: f32,
    /// Duration (s).
    pub duration_secs: f32,
}

impl Default for PushSettings {
    fn default() -> Self {
        // 300 N for 0.2 s = 60 N·s on the chest: a firm shove for a 45 kg humanoid.
        Self {
            body: 1,
            force_n: 300.0,
            duration_secs: 0.2,
        }
    }
}

/// One view: a session and its camera.
pub struct Pane {
    /// The character.
    pub session: Session,
    /// Its camera.
    pub camera: OrbitCamera,
    /// Where the view was drawn in the last frame (points); `None` before the first frame.
    pub view_rect: Option<egui::Rect>,
    view_id: u64,
    down_secs: f64,
    /// Simulated time owed to this pane (s): each pane steps at its own control rate.
    accumulator_secs: f64,
}

impl Pane {
    fn new(session: Session, view_id: u64) -> Self {
        let target = Vec3::new(0.0, 0.9, 0.0);
        Self {
            session,
            camera: OrbitCamera::preset(ViewPreset::Side, target),
            view_rect: None,
            view_id,
            down_secs: 0.0,
            accumulator_secs: 0.0,
        }
    }
}

struct DragPush {
    pane: usize,
    body: usize,
    start: Pos2,
    now: Pos2,
}

/// Frame-time statistics, summed since the first frame (the first 5 frames, which compile
/// pipelines, are left out).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FrameStats {
    /// Frames counted.
    pub frames: u64,
    /// Wall time of the counted frames (s).
    pub wall_secs: f64,
    /// CPU time spent stepping the simulation and the policy (s).
    pub sim_secs: f64,
    /// Simulated time advanced (s).
    pub simulated_secs: f64,
    skipped: u64,
}

impl FrameStats {
    /// Mean frame interval (s).
    pub fn frame_secs(&self) -> f64 {
        self.wall_secs / self.frames.max(1) as f64
    }

    /// Simulated seconds per wall second (1 = real time).
    pub fn realtime_factor(&self) -> f64 {
        self.simulated_secs / self.wall_secs.max(1e-9)
    }

    /// Mean simulation CPU time per frame (s).
    pub fn sim_secs_per_frame(&self) -> f64 {
        self.sim_secs / self.frames.max(1) as f64
    }
}

/// The viewer app.
pub struct ViewerApp {
    /// Views: one, or two when comparing.
    pub panes: Vec<Pane>,
    /// Simulation running.
    pub playing: bool,
    /// Playback speed.
    pub speed: f32,
    /// Drawing options.
    pub options: ViewOptions,
    /// Reset after a fall by itself (after 1 s).
    pub auto_reset: bool,
    /// Help panel shown.
    pub show_help: bool,
    /// Push settings.
    pub push: PushSettings,
    /// Phase for "reset at phase".
    pub phase: f32,
    /// Messages (errors) shown at the top until dismissed.
    pub messages: Vec<String>,
    /// Frame statistics.
    pub stats: FrameStats,
    /// Close after this many seconds and print the frame statistics (scripted checks).
    pub exit_after_secs: Option<f64>,
    /// Show the frame-time line (off in snapshot tests, where it would vary).
    pub show_stats: bool,
    started: std::time::Instant,
    last_frame: Option<std::time::Instant>,
    browser: FileBrowser,
    browser_pane: usize,
    drag: Option<DragPush>,
    rng: rand_pcg::Pcg64Mcg,
    next_view_id: u64,
}

impl ViewerApp {
    /// An app showing `sessions` (one, or two to compare). With a render state the 3D state
    /// is installed into it (MSAA 1 on software renderers, 4 otherwise).
    pub fn new(render_state: Option<&egui_wgpu::RenderState>, sessions: Vec<Session>) -> Self {
        if let Some(rs) = render_state {
            let software = rs.adapter.get_info().device_type == wgpu::DeviceType::Cpu;
            ViewerGpu::install(rs, if software { 1 } else { 4 });
        }
        let mut app = Self {
            panes: Vec::new(),
            playing: true,
            speed: 1.0,
            options: ViewOptions::default(),
            auto_reset: true,
            show_help: false,
            push: PushSettings::default(),
            phase: 0.0,
            messages: Vec::new(),
            stats: FrameStats::default(),
            exit_after_secs: None,
            show_stats: true,
            started: std::time::Instant::now(),
            last_frame: None,
            browser: FileBrowser::default(),
            browser_pane: 0,
            drag: None,
            rng: rand::SeedableRng::seed_from_u64(11),
            next_view_id: 1,
        };
        for s in sessions {
            app.add_pane(s);
        }
        app
    }

    fn add_pane(&mut self, session: Session) {
        let id = self.next_view_id;
        self.next_view_id += 1;
        self.panes.push(Pane::new(session, id));
    }

    /// Opens `path` into pane `k` (0 replaces the main view, 1 the comparison); errors
    /// become messages.
    pub fn open(&mut self, path: &Path, k: usize) {
        match Session::open(path, None) {
            Ok(s) => {
                if k < self.panes.len() {
                    let id = self.panes[k].view_id;
                    self.panes[k] = Pane::new(s, id);
                } else {
                    self.add_pane(s);
                }
                self.sync_resets(Some(f64::from(self.phase)));
            }
            Err(e) => self.messages.push(format!("Could not open: {e}")),
        }
    }

    fn sync_resets(&mut self, phase: Option<f64>) {
        let phase = phase.unwrap_or_else(|| self.rng.random_range(0.0..1.0));
        for p in &mut self.panes {
            p.session.reset(Some(phase));
            p.down_secs = 0.0;
            p.accumulator_secs = 0.0;
        }
    }

    /// One control step of every pane.
    pub fn step_once(&mut self) {
        for p in &mut self.panes {
            p.session.step();
        }
    }

    /// Advances the simulation by `wall_secs` of real time at the current speed. Each pane
    /// steps at its own control rate (panes of runs trained at different rates stay together
    /// in simulated time); time beyond [`MAX_STEPS_PER_FRAME`] steps of the fastest pane is
    /// dropped. Returns the simulated time advanced (s; the most of any pane).
    pub fn advance(&mut self, wall_secs: f64) -> f64 {
        for p in &mut self.panes {
            if p.session.last_done == sim::Done::Running {
                p.down_secs = 0.0;
            } else {
                p.down_secs += wall_secs;
            }
        }
        if self.auto_reset && self.panes.iter().any(|p| p.down_secs > 1.0) {
            self.sync_resets(None);
        }
        if !self.playing {
            return 0.0;
        }
        // The same simulated time for every pane, capped so that the pane with the shortest
        // control step takes at most MAX_STEPS_PER_FRAME steps: the others take fewer, and the
        // panes stay together in time.
        let Some(min_dt) = self
            .panes
            .iter()
            .map(|p| p.session.control_dt_secs())
            .min_by(f64::total_cmp)
        else {
            return 0.0;
        };
        let owed_secs =
            (wall_secs * f64::from(self.speed)).min(f64::from(MAX_STEPS_PER_FRAME) * min_dt);
        let mut advanced_secs = 0.0f64;
        for p in &mut self.panes {
            let dt = p.session.control_dt_secs();
            p.accumulator_secs += owed_secs;
            let mut n = 0u32;
            while p.accumulator_secs >= dt {
                p.session.step();
                p.accumulator_secs -= dt;
                n += 1;
            }
            advanced_secs = advanced_secs.max(f64::from(n) * dt);
        }
        advanced_secs
    }

    /// Where body `body` of pane `k` appeared in the last frame (points), for scripted input.
    pub fn body_screen_pos(&self, k: usize, body: usize, pixels_per_point: f32) -> Option<Pos2> {
        let pane = self.panes.get(k)?;
        let at = *pane.session.state().body_pos_m.get(body)?;
        project_to_rect(&pane.camera, at, pane.view_rect?, pixels_per_point)
    }

    fn push_now(&mut self, direction: Vec3) {
        let s = self.push;
        for p in &mut self.panes {
            p.session
                .push(s.body, direction * s.force_n, f64::from(s.duration_secs));
        }
    }

    fn keyboard(&mut self, ctx: &egui::Context) {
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
            self.speed = (self.speed * 1.5).min(SPEED_RANGE.1);
        }
        if pressed(Key::Minus) {
            self.speed = (self.speed / 1.5).max(SPEED_RANGE.0);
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
                for p in &mut self.panes {
                    let follow = p.camera.follow;
                    p.camera = OrbitCamera::preset(preset, p.camera.target_m);
                    p.camera.follow = follow;
                }
            }
        }
        if pressed(Key::O) {
            self.open_browser(0);
        }
        if pressed(Key::H) || pressed(Key::F1) {
            self.show_help = !self.show_help;
        }
    }

    fn open_browser(&mut self, pane: usize) {
        self.browser_pane = pane;
        let dir = std::env::current_dir().unwrap_or_else(|_| PathBuf::from("."));
        let runs = dir.join("runs");
        self.browser
            .show_at(if runs.is_dir() { &runs } else { &dir });
    }

    /// Everything drawn in a frame (without eframe's `Frame`, so tests and the headless
    /// path can call it).
    pub fn ui_contents(&mut self, ui: &mut egui::Ui) {
        let ctx = ui.ctx().clone();
        let t0 = std::time::Instant::now();
        let wall = self.last_frame.map_or(0.0, |t| (t0 - t).as_secs_f64());
        self.last_frame = Some(t0);
        let simulated = self.advance(wall.min(MAX_FRAME_SECS));
        let sim_secs = t0.elapsed().as_secs_f64();
        self.record_frame(wall, sim_secs, simulated);
        self.keyboard(&ctx);
        for f in ctx.input(|i| i.raw.dropped_files.clone()) {
            let path = f.path().to_owned();
            self.open(&path, 0);
        }

        if !self.messages.is_empty() {
            egui::Panel::top("messages").show(ui, |ui| {
                let mut dismiss = None;
                for (k, m) in self.messages.iter().enumerate() {
                    ui.horizontal(|ui| {
                        ui.colored_label(Color32::from_rgb(190, 30, 30), m);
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
        egui::Panel::left("controls")
            .default_size(330.0)
            .show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| self.controls_ui(ui));
            });
        egui::Panel::bottom("plots")
            .exact_size(PLOTS_HEIGHT_PX)
            .resizable(false)
            .show(ui, |ui| self.plots_ui(ui));
        egui::CentralPanel::default()
            .frame(egui::Frame::NONE)
            .show(ui, |ui| self.views_ui(ui));
        if self.show_help {
            let mut open = true;
            egui::Window::new("Help")
                .open(&mut open)
                .show(&ctx, help_ui);
            self.show_help = open;
        }
        if let Some(path) = self.browser.ui(&ctx) {
            let k = self.browser_pane;
            self.open(&path, k);
        }
        if self.playing {
            ctx.request_repaint();
        }
        if let Some(limit) = self.exit_after_secs
            && self.started.elapsed().as_secs_f64() >= limit
        {
            let s = &self.stats;
            println!(
                "viewer: {} frames, {:.1} ms per frame ({:.1} fps), simulation {:.2} ms per frame, {:.2}x real time",
                s.frames,
                1000.0 * s.frame_secs(),
                1.0 / s.frame_secs().max(1e-6),
                1000.0 * s.sim_secs_per_frame(),
                s.realtime_factor()
            );
            self.exit_after_secs = None;
            ctx.send_viewport_cmd(egui::ViewportCommand::Close);
        }
    }

    fn record_frame(&mut self, wall_secs: f64, sim_secs: f64, simulated_secs: f64) {
        let s = &mut self.stats;
        if s.skipped < 5 {
            s.skipped += 1;
            return;
        }
        s.frames += 1;
        s.wall_secs += wall_secs;
        s.sim_secs += sim_secs;
        s.simulated_secs += simulated_secs;
    }

    /// The side panel's controls.
    pub fn controls_ui(&mut self, ui: &mut egui::Ui) {
        ui.heading("deepmimic-rs viewer");
        for (k, p) in self.panes.iter().enumerate() {
            let s = &p.session;
            ui.label(format!(
                "{}: {}  |  {} on {}",
                if k == 0 { "view" } else { "compare" },
                s.source.label(),
                s.clip_label(),
                s.model.character.name
            ));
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
        ui.separator();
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
            let s = &p.session;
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
                    for p in &mut self.panes {
                        let follow = p.camera.follow;
                        p.camera = OrbitCamera::preset(preset, p.camera.target_m);
                        p.camera.follow = follow;
                    }
                }
            }
        });
        ui.separator();
        self.push_ui(ui);
        ui.separator();
        if self.show_stats {
            ui.label(format!(
                "{:.1} ms per frame ({:.0} fps), simulation {:.1} ms per frame, {:.2}x real time",
                1000.0 * self.stats.frame_secs(),
                1.0 / self.stats.frame_secs().max(1e-6),
                1000.0 * self.stats.sim_secs_per_frame(),
                self.stats.realtime_factor()
            ));
        }
        if let Some(p) = self.panes.first()
            && !p.session.metrics.is_empty()
        {
            egui::CollapsingHeader::new("learning curve (metrics.jsonl)").show(ui, |ui| {
                if let Some(m) = &p.session.metrics_problem {
                    ui.colored_label(Color32::from_rgb(190, 30, 30), m);
                }
                plots::learning_plot_ui(
                    ui,
                    &p.session.metrics,
                    p.session.model.sim.control_hz,
                    150.0,
                );
            });
        }
        if ui.button("Help (H)").clicked() {
            self.show_help = true;
        }
    }

    fn push_ui(&mut self, ui: &mut egui::Ui) {
        ui.label("Push");
        let Some(p) = self.panes.first() else {
            return;
        };
        let joints: Vec<String> = p
            .session
            .model
            .character
            .joints
            .iter()
            .map(|j| j.name.clone())
            .collect();
        let has_policy = p.session.has_policy();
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
                let cam = self.panes.first().map(|p| p.camera).unwrap_or_default();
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
            let s = p.session.pushes;
            ui.label(format!(
                "pushes: {} given, {} survived, {} fell",
                s.given, s.survived, s.failed
            ));
        }
    }

    fn plots_ui(&mut self, ui: &mut egui::Ui) {
        let h = PLOTS_HEIGHT_PX - 40.0;
        let n = self.panes.len();
        ui.columns(2 + usize::from(n > 1), |cols| {
            if let Some(p) = self.panes.first() {
                cols[0].label("value V(s), last 10 s");
                plots::value_plot_ui(&mut cols[0], "value 0", &p.session.history, h);
                cols[1].label("imitation reward terms");
                plots::reward_plot_ui(&mut cols[1], "reward 0", &p.session.history, h);
            }
            if let Some(p) = self.panes.get(1) {
                cols[2].label("compare: value V(s)");
                plots::value_plot_ui(&mut cols[2], "value 1", &p.session.history, h);
            }
        });
    }

    fn views_ui(&mut self, ui: &mut egui::Ui) {
        let full = ui.available_rect_before_wrap();
        let n = self.panes.len().max(1);
        let w = full.width() / n as f32;
        for k in 0..self.panes.len() {
            let rect = egui::Rect::from_min_size(
                full.min + Vec2::new(w * k as f32, 0.0),
                Vec2::new(w, full.height()),
            );
            self.view_ui(ui, k, rect);
        }
    }

    fn view_ui(&mut self, ui: &mut egui::Ui, k: usize, rect: egui::Rect) {
        let id = ui.make_persistent_id(("view", k));
        let response = ui.interact(rect, id, egui::Sense::click_and_drag());
        let ppp = ui.ctx().pixels_per_point();
        let size_px = rect_size_px(rect, ppp);
        let pane = &mut self.panes[k];
        if response.dragged_by(PointerButton::Primary) {
            let d = response.drag_delta();
            pane.camera.orbit(d.x, d.y);
        }
        if response.hovered() {
            let scroll = ui.input(|i| i.smooth_scroll_delta.y);
            if scroll != 0.0 {
                pane.camera.zoom(scroll / 50.0);
            }
        }
        let root = pane.session.root_m();
        pane.camera.follow_root(root);
        pane.view_rect = Some(rect);
        // Right-drag pushes: pick the body nearest the press, then push along the drag.
        // The drag starts where the button went down, not where egui first saw it move.
        if response.drag_started_by(PointerButton::Secondary)
            && let Some(press) = ui
                .input(|i| i.pointer.press_origin())
                .or_else(|| response.interact_pointer_pos())
        {
            let projected = pane
                .session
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
        let mut extra = Vec::new();
        let cam = self.panes[k].camera;
        let right = cam.right_horizontal();
        let drag_force =
            |d: &DragPush| drag_push::drag_force(d.start, d.now, right, self.push.force_n);
        if let Some(d) = self.drag.as_mut().filter(|d| d.pane == k)
            && let Some(p) = response.interact_pointer_pos()
        {
            d.now = p;
        }
        if let Some(d) = self.drag.as_ref().filter(|d| d.pane == k) {
            let at = self.panes[k].session.state().body_pos_m[d.body];
            let f = drag_force(d);
            scene::arrow_items(at - f / 500.0, at, [1.0, 0.8, 0.0, 0.6], &mut extra);
            if response.drag_stopped_by(PointerButton::Secondary) {
                let (body, force) = (d.body, f);
                let secs = f64::from(self.push.duration_secs);
                self.drag = None;
                for p in &mut self.panes {
                    p.session.push(body, force, secs);
                }
            }
        }
        let pane = &self.panes[k];
        let mut frame = view::frame(&pane.session, &pane.camera, &self.options, size_px);
        frame.items.extend(extra);
        ui.painter().add(egui_wgpu::Callback::new_paint_callback(
            rect,
            SceneCallback {
                view_id: pane.view_id,
                size_px,
                frame: Arc::new(frame),
            },
        ));
        let s = &pane.session;
        let status = if s.last_done == sim::Done::Running {
            String::new()
        } else {
            "  -  fell".to_owned()
        };
        ui.painter().text(
            rect.min + Vec2::new(10.0, 8.0),
            egui::Align2::LEFT_TOP,
            format!("{}  t = {:.1} s{status}", s.source.label(), s.time_secs),
            egui::FontId::proportional(15.0),
            Color32::from_gray(20),
        );
    }
}

/// The pixel size of a view drawn in `rect` (points): what its render target and its
/// projection both use.
fn rect_size_px(rect: egui::Rect, ppp: f32) -> [u32; 2] {
    [
        (rect.width() * ppp).round().max(1.0) as u32,
        (rect.height() * ppp).round().max(1.0) as u32,
    ]
}

/// Where `world_m` appears in a view drawn in `rect` (points) by `camera`.
fn project_to_rect(
    camera: &OrbitCamera,
    world_m: Vec3,
    rect: egui::Rect,
    ppp: f32,
) -> Option<Pos2> {
    let [w_px, h_px] = rect_size_px(rect, ppp);
    camera
        .project_px(world_m, w_px, h_px)
        .map(|(x, y)| rect.min + Vec2::new(x / ppp, y / ppp))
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

impl eframe::App for ViewerApp {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        self.ui_contents(ui);
    }
}
