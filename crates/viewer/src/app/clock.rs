//! The fixed-step clock: how much simulated time each frame owes the panes, the
//! steps-per-frame cap, playback speed, and the frame statistics.

use super::ViewerApp;

/// Longest frame interval the simulation catches up on (s): slower frames slow it down.
pub const MAX_FRAME_SECS: f64 = 0.25;

/// The most control steps the pane with the shortest control step takes in one frame; time
/// beyond that is dropped (for every pane alike), so that a slow frame does not snowball.
pub const MAX_STEPS_PER_FRAME: u32 = 8;

/// Speeds offered, slowest to fastest.
pub const SPEED_RANGE: (f32, f32) = (0.1, 4.0);

/// The factor one "faster" or "slower" key press changes the speed by.
pub const SPEED_STEP_FACTOR: f32 = 1.5;

/// Frames left out of [`FrameStats`] at the start (they compile pipelines).
pub const WARMUP_FRAMES: u64 = 5;

/// Frame-time statistics, summed since the first frame (the first [`WARMUP_FRAMES`] frames
/// are left out).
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

    /// Counts one frame (after the warm-up).
    pub fn record(&mut self, wall_secs: f64, sim_secs: f64, simulated_secs: f64) {
        if self.skipped < WARMUP_FRAMES {
            self.skipped += 1;
            return;
        }
        self.frames += 1;
        self.wall_secs += wall_secs;
        self.sim_secs += sim_secs;
        self.simulated_secs += simulated_secs;
    }

    /// One line: frame time, frame rate, simulation time per frame, real-time factor.
    pub fn summary(&self) -> String {
        format!(
            "{:.1} ms per frame ({:.0} fps), simulation {:.2} ms per frame, {:.2}x real time",
            1000.0 * self.frame_secs(),
            1.0 / self.frame_secs().max(1e-6),
            1000.0 * self.sim_secs_per_frame(),
            self.realtime_factor()
        )
    }
}

impl ViewerApp {
    /// One control step of every pane.
    pub fn step_once(&mut self) {
        for p in &mut self.panes {
            p.stage.step();
        }
    }

    /// Plays faster by [`SPEED_STEP_FACTOR`], up to the top of [`SPEED_RANGE`].
    pub fn faster(&mut self) {
        self.speed = (self.speed * SPEED_STEP_FACTOR).min(SPEED_RANGE.1);
    }

    /// Plays slower by [`SPEED_STEP_FACTOR`], down to the bottom of [`SPEED_RANGE`].
    pub fn slower(&mut self) {
        self.speed = (self.speed / SPEED_STEP_FACTOR).max(SPEED_RANGE.0);
    }

    /// Advances the simulation by `wall_secs` of real time at the current speed. Each pane
    /// steps at its own control rate (panes of runs trained at different rates stay together
    /// in simulated time); time beyond [`MAX_STEPS_PER_FRAME`] steps of the fastest pane is
    /// dropped. Returns the simulated time advanced (s; the most of any pane).
    pub fn advance(&mut self, wall_secs: f64) -> f64 {
        for p in &mut self.panes {
            if p.stage.last_done == sim::Done::Running {
                p.down_secs = 0.0;
            } else {
                p.down_secs += wall_secs;
            }
        }
        if self.auto_reset
            && self
                .panes
                .iter()
                .any(|p| p.down_secs > super::AUTO_RESET_SECS)
        {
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
            .map(|p| p.stage.control_dt_secs())
            .min_by(f64::total_cmp)
        else {
            return 0.0;
        };
        let owed_secs =
            (wall_secs * f64::from(self.speed)).min(f64::from(MAX_STEPS_PER_FRAME) * min_dt);
        let mut advanced_secs = 0.0f64;
        for p in &mut self.panes {
            let dt = p.stage.control_dt_secs();
            p.accumulator_secs += owed_secs;
            let mut n = 0u32;
            while p.accumulator_secs >= dt {
                p.stage.step();
                p.accumulator_secs -= dt;
                n += 1;
            }
            advanced_secs = advanced_secs.max(f64::from(n) * dt);
        }
        advanced_secs
    }

    /// Advances by the wall time since the last frame (at most [`MAX_FRAME_SECS`]) and
    /// records the frame in [`ViewerApp::stats`].
    pub(super) fn tick(&mut self) {
        let t0 = std::time::Instant::now();
        let wall = self.last_frame.map_or(0.0, |t| (t0 - t).as_secs_f64());
        self.last_frame = Some(t0);
        let simulated = self.advance(wall.min(MAX_FRAME_SECS));
        let sim_secs = t0.elapsed().as_secs_f64();
        self.stats.record(wall, sim_secs, simulated);
    }
}
