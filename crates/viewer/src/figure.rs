//! Headless figures like the study's: a strip of snapshots of the simulated character (with
//! its ghost if asked) at chosen times, the value function's plot inset in the corner of
//! each, one row per compared run; or one PNG per frame.

use std::path::Path;
use std::sync::Arc;

use image::RgbaImage;

use crate::camera::{OrbitCamera, ViewPreset};
use crate::error::{Error, Result};
use crate::gpu::SceneCallback;
use crate::gpu::headless::OffscreenUi;
use crate::plots;
use crate::stage::Stage;
use crate::view::{self, Ghost, ViewOptions};

/// What to render.
#[derive(Clone, Debug, PartialEq)]
pub struct FigureSpec {
    /// Episode times of the snapshots (s), ascending.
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
        }
    }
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

/// Renders one snapshot of `stage` (its current state) with `camera`.
pub fn snapshot(
    ui: &mut OffscreenUi,
    stage: &Stage,
    camera: &OrbitCamera,
    spec: &FigureSpec,
) -> Result<RgbaImage> {
    let size = spec.size_px;
    let frame = Arc::new(view::frame(stage, camera, &spec.options, size));
    let inset = spec.value_inset && stage.has_policy();
    let title = format!("{}   t = {:.2} s", stage.source.label(), stage.time_secs);
    let img = ui.render(size, |ui| {
        egui::CentralPanel::default()
            .frame(egui::Frame::NONE)
            .show(ui, |ui| {
                let rect = ui.max_rect();
                ui.painter().add(egui_wgpu::Callback::new_paint_callback(
                    rect,
                    SceneCallback {
                        view_id: 0,
                        size_px: size,
                        frame: Arc::clone(&frame),
                    },
                ));
                ui.painter().text(
                    rect.min + egui::vec2(8.0, 6.0),
                    egui::Align2::LEFT_TOP,
                    &title,
                    egui::FontId::proportional(13.0),
                    egui::Color32::from_gray(20),
                );
                if inset {
                    let w = (rect.width() * 0.38).max(120.0);
                    let h = (rect.height() * 0.3).max(70.0);
                    let area = egui::Rect::from_min_size(
                        egui::pos2(rect.max.x - w - 6.0, rect.min.y + 6.0),
                        egui::vec2(w, h),
                    );
                    let mut child = ui.new_child(egui::UiBuilder::new().max_rect(area));
                    egui::Frame::new()
                        .fill(egui::Color32::from_white_alpha(200))
                        .inner_margin(2.0)
                        .show(&mut child, |ui| {
                            plots::value_plot_ui(ui, "value inset", &stage.history, h - 8.0);
                        });
                }
            });
    })?;
    Ok(img)
}

/// Steps `stages` from the spec's start phase and renders a snapshot of each at every
/// time, calling `each(row, column, image)`; stops early for a stage once it has fallen
/// (its later snapshots show it lying down).
pub fn render_frames(
    ui: &mut OffscreenUi,
    stages: &mut [Stage],
    spec: &FigureSpec,
    mut each: impl FnMut(usize, usize, RgbaImage) -> Result<()>,
) -> Result<()> {
    for (row, s) in stages.iter_mut().enumerate() {
        s.reset(Some(spec.start_phase));
        let mut camera = OrbitCamera::preset(spec.view, glam::Vec3::new(0.0, 0.9, 0.0));
        for (col, &t) in spec.times_secs.iter().enumerate() {
            let dt = s.control_dt_secs();
            while s.time_secs + 0.5 * dt < t && s.last_done == sim::Done::Running {
                s.step();
            }
            camera.follow_root(s.root_m());
            each(row, col, snapshot(ui, s, &camera, spec)?)?;
        }
    }
    Ok(())
}

/// The strip: one row per stage, one column per time.
pub fn render_strip(
    ui: &mut OffscreenUi,
    stages: &mut [Stage],
    spec: &FigureSpec,
) -> Result<RgbaImage> {
    let [w, h] = spec.size_px;
    let cols = spec.times_secs.len() as u32;
    let rows = stages.len() as u32;
    let mut strip = RgbaImage::new(w * cols, h * rows);
    render_frames(ui, stages, spec, |r, c, img| {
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
}
