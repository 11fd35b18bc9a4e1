//! Headless figures like the study's: a grid of snapshots of the simulated character (with
//! its ghost if asked) at chosen times — rows of `columns` snapshots, one block of rows per
//! compared run — with the value function's inset in the corner of each (`inset.rs`) and,
//! in the front view, the centre of mass and the gait width (`marks.rs`); or one PNG per
//! frame.

pub mod inset;
pub mod marks;

use std::path::Path;
use std::sync::Arc;

use image::RgbaImage;

use crate::camera::{OrbitCamera, ViewPreset};
use crate::error::{Error, Result};
use crate::gpu::SceneCallback;
use crate::gpu::headless::OffscreenUi;
use crate::stage::Stage;
use crate::view::{self, Ghost, ViewOptions};
use inset::InsetRange;

/// What to render.
#[derive(Clone, Debug, PartialEq)]
pub struct FigureSpec {
    /// Episode times of the snapshots (s), ascending; each snapshot shows the control step
    /// nearest its time and is titled with the time.
    pub times_secs: Vec<f64>,
    /// Side or front view.
    pub view: ViewPreset,
    /// Size of one snapshot (px).
    pub size_px: [u32; 2],
    /// Ghost and markers.
    pub options: ViewOptions,
    /// Clip phase the episode starts at.
    pub start_phase: f64,
    /// The value-function inset (when a policy drives the character).
    pub value_inset: bool,
    /// Snapshots per row of the grid (`None`: all in one row).
    pub columns: Option<usize>,
    /// The centre-of-mass disc and the gait-width bracket (`marks.rs`).
    pub marks: bool,
}

impl Default for FigureSpec {
    fn default() -> Self {
        Self {
            times_secs: vec![0.0, 0.5, 1.0, 1.5, 2.0],
            view: ViewPreset::Side,
            size_px: [480, 360],
            options: ViewOptions {
                ghost: Ghost::Off,
                ..ViewOptions::default()
            },
            start_phase: 0.0,
            value_inset: true,
            columns: None,
            marks: false,
        }
    }
}

impl FigureSpec {
    /// The grid's shape for one run: (rows, columns).
    pub fn grid(&self) -> (usize, usize) {
        let n = self.times_secs.len().max(1);
        let cols = self.columns.unwrap_or(n).clamp(1, n);
        (n.div_ceil(cols), cols)
    }
}

/// `per_cycle` times evenly spaced in clip phase over each of `cycles` whole cycles of
/// `cycle_secs`: k · cycle_secs / per_cycle for k = 0 .. per_cycle · cycles − 1.
pub fn cycle_times(cycle_secs: f64, per_cycle: usize, cycles: usize) -> Vec<f64> {
    (0..per_cycle * cycles)
        .map(|k| k as f64 * cycle_secs / per_cycle as f64)
        .collect()
}

/// `count` times `every_secs` apart from 0.
pub fn every(every_secs: f64, count: usize) -> Vec<f64> {
    (0..count).map(|k| k as f64 * every_secs).collect()
}

/// Parses "0,0.5,1.0" into ascending times.
pub fn parse_times(text: &str) -> std::result::Result<Vec<f64>, String> {
    let mut out = Vec::new();
    for part in text.split(',').map(str::trim).filter(|p| !p.is_empty()) {
        let t: f64 = part
            .parse()
            .map_err(|_| format!("`{part}` is not a number of seconds"))?;
        if !(t.is_finite() && t >= 0.0) {
            return Err(format!("`{part}`: times must be finite and >= 0"));
        }
        out.push(t);
    }
    if out.is_empty() {
        return Err("give at least one time, for example 0,0.5,1.0".into());
    }
    if out.windows(2).any(|w| w[1] < w[0]) {
        return Err("times must be ascending".into());
    }
    Ok(out)
}

/// The shortest time axis an inset gets (s), so that a figure of one snapshot at 0 still
/// has one.
const MIN_TIME_AXIS_SECS: f64 = 1.0;

/// The shared axes of the figure's value insets: time to `until_secs`, value to the first
/// tick above the highest value any of `stages` reaches by then (each stepped from the
/// spec's start phase, as the figure steps them); `None` without an inset.
pub fn inset_range(stages: &mut [Stage], spec: &FigureSpec, until_secs: f64) -> Option<InsetRange> {
    if !spec.value_inset || !stages.iter().any(Stage::has_policy) {
        return None;
    }
    let mut highest = 0.0f64;
    for s in stages.iter_mut() {
        s.reset(Some(spec.start_phase));
        let dt = s.control_dt_secs();
        loop {
            if let Some(v) = s.history.back() {
                highest = highest.max(f64::from(v.value));
            }
            if s.time_secs + 0.5 * dt >= until_secs || s.last_done != sim::Done::Running {
                break;
            }
            s.step();
        }
    }
    Some(InsetRange {
        t_max_secs: until_secs.max(MIN_TIME_AXIS_SECS),
        v_max: inset::value_axis_max(highest),
    })
}

/// Renders one snapshot of `stage` (its current state) with `camera`, titled with the time
/// asked for, `label_secs` (the stage is at the control step nearest it, at most half a
/// step away: 1/60 s at 30 Hz); `range` gives the value inset's axes (no inset when `None`
/// or no policy drives the character).
pub fn snapshot(
    ui: &mut OffscreenUi,
    stage: &Stage,
    camera: &OrbitCamera,
    spec: &FigureSpec,
    range: Option<InsetRange>,
    label_secs: f64,
) -> Result<RgbaImage> {
    let size = spec.size_px;
    let frame = Arc::new(view::frame(stage, camera, &spec.options, size));
    let inset = range.filter(|_| spec.value_inset && stage.has_policy());
    let marks = if spec.marks {
        marks::front_marks(stage, camera, size)
    } else {
        None
    };
    let layout = inset::layout(size);
    let title = format!("{}   t = {label_secs:.2} s", stage.source.label());
    let img = ui.render(size, |ui| {
        egui::CentralPanel::default()
            .frame(egui::Frame::NONE)
            .show(ui, |ui| {
                let rect = ui.max_rect();
                let painter = ui.painter();
                painter.add(egui_wgpu::Callback::new_paint_callback(
                    rect,
                    SceneCallback {
                        view_id: 0,
                        size_px: size,
                        frame: Arc::clone(&frame),
                    },
                ));
                if let Some(m) = &marks {
                    marks::draw(painter, rect.min, m);
                }
                let band = layout.title_band.translate(rect.min.to_vec2());
                painter.rect_filled(band, 0.0, egui::Color32::from_white_alpha(150));
                painter.text(
                    band.left_center() + egui::vec2(8.0, 0.0),
                    egui::Align2::LEFT_CENTER,
                    &title,
                    egui::FontId::proportional(13.0),
                    egui::Color32::from_gray(20),
                );
                if let Some(r) = inset {
                    let area = layout.inset.translate(rect.min.to_vec2());
                    inset::draw(painter, area, &stage.history, r);
                }
            });
    })?;
    Ok(img)
}

/// Steps `stages` from the spec's start phase and renders a snapshot of each at every
/// time, calling `each(row, column, image)` with the stage's index and the time's; stops
/// stepping a stage once it has fallen (its later snapshots show it lying down).
pub fn render_frames(
    ui: &mut OffscreenUi,
    stages: &mut [Stage],
    spec: &FigureSpec,
    mut each: impl FnMut(usize, usize, RgbaImage) -> Result<()>,
) -> Result<()> {
    let last = spec.times_secs.last().copied().unwrap_or(0.0);
    let range = inset_range(stages, spec, last);
    for (row, s) in stages.iter_mut().enumerate() {
        s.reset(Some(spec.start_phase));
        let mut camera = OrbitCamera::preset(spec.view, glam::Vec3::new(0.0, 0.9, 0.0));
        for (col, &t) in spec.times_secs.iter().enumerate() {
            let dt = s.control_dt_secs();
            while s.time_secs + 0.5 * dt < t && s.last_done == sim::Done::Running {
                s.step();
            }
            camera.follow_root(s.root_m());
            each(row, col, snapshot(ui, s, &camera, spec, range, t)?)?;
        }
    }
    Ok(())
}

/// The grid: for each stage, [`FigureSpec::grid`] rows of snapshots in time order, the
/// stages' blocks one under another.
pub fn render_strip(
    ui: &mut OffscreenUi,
    stages: &mut [Stage],
    spec: &FigureSpec,
) -> Result<RgbaImage> {
    let [w, h] = spec.size_px;
    let (rows, cols) = spec.grid();
    let mut strip = RgbaImage::new(w * cols as u32, h * (rows * stages.len()) as u32);
    render_frames(ui, stages, spec, |stage, k, img| {
        let (r, c) = (stage * rows + k / cols, k % cols);
        image::imageops::replace(
            &mut strip,
            &img,
            i64::from(c as u32 * w),
            i64::from(r as u32 * h),
        );
        Ok(())
    })?;
    Ok(strip)
}

/// Writes `img` as a PNG at `path` (atomically: a temporary file, then a rename).
pub fn save_png(img: &RgbaImage, path: &Path) -> Result<()> {
    let mut bytes = Vec::new();
    img.write_to(
        &mut std::io::Cursor::new(&mut bytes),
        image::ImageFormat::Png,
    )
    .map_err(|e| Error::Write {
        path: path.to_owned(),
        msg: e.to_string(),
    })?;
    atomic_write::write(path, &bytes).map_err(|e| Error::Write {
        path: e.path,
        msg: e.source.to_string(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn times_parse_and_bad_ones_are_explained() {
        assert_eq!(
            parse_times("0, 0.5,1").unwrap_or_default(),
            vec![0.0, 0.5, 1.0]
        );
        assert!(parse_times("0,x").unwrap_err().contains("`x`"));
        assert!(parse_times("1,0").unwrap_err().contains("ascending"));
        assert!(parse_times("").is_err());
        assert!(parse_times("-1").is_err());
        assert_eq!(every(0.5, 3), vec![0.0, 0.5, 1.0]);
    }

    #[test]
    fn cycle_times_are_even_in_phase_and_the_grid_wraps_them() {
        // The run clip's cycle, 0.8 s, in 8 poses over 2 cycles: 0.1 s apart, 16 of them.
        let t = cycle_times(0.8, 8, 2);
        assert_eq!(t.len(), 16);
        assert!(
            t.iter()
                .enumerate()
                .all(|(k, &x)| (x - 0.1 * k as f64).abs() < 1e-12)
        );
        let spec = FigureSpec {
            times_secs: t,
            columns: Some(8),
            ..FigureSpec::default()
        };
        assert_eq!(spec.grid(), (2, 8));
        // 5 snapshots in rows of 3: 2 rows, the second one short; no columns: one row.
        let five = FigureSpec {
            times_secs: every(0.5, 5),
            columns: Some(3),
            ..FigureSpec::default()
        };
        assert_eq!(five.grid(), (2, 3));
        assert_eq!(FigureSpec::default().grid(), (1, 5));
    }
}
