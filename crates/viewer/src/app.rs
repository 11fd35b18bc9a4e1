//! The desktop app: one or two 3D views of simulated characters with their ghosts, the
//! controls, the value/reward plots and the learning curve.
//!
//! By concern: [`clock`] (the fixed-step clock, speed and frame statistics), [`input`]
//! (keyboard map, dropped files, drag pushes), [`panels`] (controls, pushes, plots, help) and
//! `views` (the 3D views and their cameras); this module holds the app's state and the
//! frame's layout.

use std::path::{Path, PathBuf};

use glam::Vec3;
use rand::Rng as _;

use crate::camera::{OrbitCamera, ViewPreset};
use crate::file_browser::FileBrowser;
use crate::gpu::ViewerGpu;
use crate::stage::Stage;
use crate::view::ViewOptions;

pub mod clock;
pub mod input;
pub mod panels;
mod views;

pub use clock::{FrameStats, MAX_FRAME_SECS, MAX_STEPS_PER_FRAME, SPEED_RANGE};
pub use input::SHORTCUTS;
pub use panels::{PLOTS_HEIGHT_PX, help_ui};

/// A pane whose character has been down this long (s) resets every pane, with
/// [`ViewerApp::auto_reset`].
pub const AUTO_RESET_SECS: f64 = 1.0;

/// How often the app looks for a newer checkpoint and learning curve in the run folders it
/// shows (s).
pub const FOLLOW_INTERVAL_SECS: f64 = 1.0;

/// Where a new pane's camera looks (m): the standing character's chest.
const CAMERA_TARGET_M: Vec3 = Vec3::new(0.0, 0.9, 0.0);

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

/// One view: a stage and its camera.
pub struct Pane {
    /// The character.
    pub stage: Stage,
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
    fn new(stage: Stage, view_id: u64) -> Self {
        Self {
            stage,
            camera: OrbitCamera::preset(ViewPreset::Side, CAMERA_TARGET_M),
            view_rect: None,
            view_id,
            down_secs: 0.0,
            accumulator_secs: 0.0,
        }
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
    /// Reset after a fall by itself (after [`AUTO_RESET_SECS`]).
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
    last_follow: Option<std::time::Instant>,
    last_frame: Option<std::time::Instant>,
    browser: FileBrowser,
    browser_pane: usize,
    drag: Option<input::DragPush>,
    rng: rand_pcg::Pcg64Mcg,
    next_view_id: u64,
}

impl ViewerApp {
    /// An app showing `stages` (one, or two to compare). With a render state the 3D state
    /// is installed into it (MSAA 1 on software renderers, 4 otherwise).
    pub fn new(render_state: Option<&egui_wgpu::RenderState>, stages: Vec<Stage>) -> Self {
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
            last_follow: None,
            last_frame: None,
            browser: FileBrowser::default(),
            browser_pane: 0,
            drag: None,
            rng: rand::SeedableRng::seed_from_u64(11),
            next_view_id: 1,
        };
        for s in stages {
            app.add_pane(s);
        }
        app
    }

    fn add_pane(&mut self, stage: Stage) {
        let id = self.next_view_id;
        self.next_view_id += 1;
        self.panes.push(Pane::new(stage, id));
    }

    /// Opens `path` into pane `k` (0 replaces the main view, 1 the comparison); errors
    /// become messages.
    pub fn open(&mut self, path: &Path, k: usize) {
        match Stage::open(path, None) {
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

    /// Resets every pane at `phase` (a random one with `None`), so that they stay together.
    fn sync_resets(&mut self, phase: Option<f64>) {
        let phase = phase.unwrap_or_else(|| self.rng.random_range(0.0..1.0));
        for p in &mut self.panes {
            p.stage.reset(Some(phase));
            p.down_secs = 0.0;
            p.accumulator_secs = 0.0;
        }
    }

    /// Puts every pane's camera at `preset` around its current target, keeping its follow
    /// setting.
    pub fn set_view_preset(&mut self, preset: ViewPreset) {
        for p in &mut self.panes {
            let follow = p.camera.follow;
            p.camera = OrbitCamera::preset(preset, p.camera.target_m);
            p.camera.follow = follow;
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
    /// path can call it): the clock's tick, input, then the panels and views.
    pub fn ui_contents(&mut self, ui: &mut egui::Ui) {
        let ctx = ui.ctx().clone();
        self.tick();
        self.follow_runs(&ctx);
        self.keyboard(&ctx);
        self.dropped_files(&ctx);
        self.messages_ui(ui);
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
        self.exit_when_due(&ctx);
    }

    /// Every [`FOLLOW_INTERVAL_SECS`]: loads newer checkpoints and learning curves of the run
    /// folders shown (a training in progress), even while paused; a problem becomes a
    /// message (once).
    fn follow_runs(&mut self, ctx: &egui::Context) {
        let due = self
            .last_follow
            .is_none_or(|t| t.elapsed().as_secs_f64() >= FOLLOW_INTERVAL_SECS);
        if due {
            self.last_follow = Some(std::time::Instant::now());
            for p in &mut self.panes {
                if let Err(e) = p.stage.follow() {
                    let m = format!("Could not load the newer checkpoint: {e}");
                    if !self.messages.contains(&m) {
                        self.messages.push(m);
                    }
                }
            }
        }
        if self.panes.iter().any(|p| p.stage.follows_training()) {
            ctx.request_repaint_after(std::time::Duration::from_secs_f64(FOLLOW_INTERVAL_SECS));
        }
    }

    /// With [`ViewerApp::exit_after_secs`] passed: prints the frame statistics and closes.
    fn exit_when_due(&mut self, ctx: &egui::Context) {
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
}

impl eframe::App for ViewerApp {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        self.ui_contents(ui);
    }
}
