//! The value inset of a snapshot, drawn with egui's painter: the critic's value V against
//! episode time up to the snapshot, on axes that every snapshot of a figure shares (time
//! from 0 to the figure's last snapshot, value from 0 to the highest value any of its
//! characters reaches), with ticks, tick labels and units. Where it sits in the snapshot
//! is [`layout`]: below the title band, so that it never covers the title's time label.

use std::collections::VecDeque;

use crate::stage::Sample;

/// The shared axes of a figure's insets.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InsetRange {
    /// The time axis's end (s): the figure's last snapshot.
    pub t_max_secs: f64,
    /// The value axis's end (return units), a tick value.
    pub v_max: f64,
}

/// Height of the title band at the top of every snapshot (px).
pub const TITLE_BAND_PX: f32 = 22.0;

/// Where a snapshot's parts go: the title band across the top, the inset at the left below
/// it (clear of the followed character in the middle, whose head leans right when it
/// runs or walks to the right).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Layout {
    /// The title's band across the top.
    pub title_band: egui::Rect,
    /// The value inset.
    pub inset: egui::Rect,
}

/// The layout of a snapshot of `size_px`.
pub fn layout(size_px: [u32; 2]) -> Layout {
    let (w, h) = (size_px[0] as f32, size_px[1] as f32);
    let title_band = egui::Rect::from_min_size(egui::pos2(0.0, 0.0), egui::vec2(w, TITLE_BAND_PX));
    let inset_w = (w * 0.40).clamp(120.0_f32.min(w * 0.45), w * 0.45);
    let inset_h = (h * 0.26).clamp(80.0, (h - TITLE_BAND_PX - 12.0).max(40.0));
    let inset = egui::Rect::from_min_size(
        egui::pos2(6.0, TITLE_BAND_PX + 4.0),
        egui::vec2(inset_w, inset_h),
    );
    Layout { title_band, inset }
}

/// The tick step for an axis from 0 to `span` with about `target` intervals: 1, 2, 2.5 or
/// 5 times a power of ten.
pub fn nice_step(span: f64, target: usize) -> f64 {
    if !(span.is_finite() && span > 0.0) {
        return 1.0;
    }
    let raw = span / target.max(1) as f64;
    let decade = 10f64.powf(raw.log10().floor());
    [1.0, 2.0, 2.5, 5.0, 10.0]
        .into_iter()
        .map(|m| m * decade)
        .find(|&s| s >= raw * (1.0 - 1e-9))
        .unwrap_or(10.0 * decade)
}

/// The ticks 0, step, 2·step, ... up to `max` (inclusive, allowing rounding).
pub fn ticks(max: f64, step: f64) -> Vec<f64> {
    let n = (max / step + 1e-9).floor().max(0.0) as usize;
    (0..=n).map(|k| k as f64 * step).collect()
}

/// The shared value axis's end for a figure whose characters reach `v_highest`: the first
/// tick at or above it (a step of [`nice_step`] for four intervals), at least 1.
pub fn value_axis_max(v_highest: f64) -> f64 {
    let v = v_highest.max(1.0);
    let step = nice_step(v, 4);
    (v / step - 1e-9).ceil() * step
}

/// A tick label: no trailing zeros ("0", "0.5", "2.5", "10").
fn tick_label(v: f64) -> String {
    let s = format!("{v:.2}");
    s.trim_end_matches('0').trim_end_matches('.').to_owned()
}

const FONT_PX: f32 = 10.0;

/// Draws the inset for `history` (episode times from 0) into `rect`.
pub fn draw(
    painter: &egui::Painter,
    rect: egui::Rect,
    history: &VecDeque<Sample>,
    range: InsetRange,
) {
    let ink = egui::Color32::from_gray(30);
    let grid = egui::Color32::from_gray(215);
    let font = egui::FontId::proportional(FONT_PX);
    painter.rect_filled(rect, 2.0, egui::Color32::from_white_alpha(225));
    painter.rect_stroke(
        rect,
        2.0,
        egui::Stroke::new(1.0, egui::Color32::from_gray(160)),
        egui::StrokeKind::Inside,
    );
    // Caption row, plot, then the time labels' row; the value labels on the left.
    let plot = egui::Rect::from_min_max(
        rect.min + egui::vec2(24.0, 15.0),
        rect.max - egui::vec2(8.0, 15.0),
    );
    // The units go in the caption: a label at the time axis's end would meet its last tick.
    painter.text(
        rect.min + egui::vec2(4.0, 2.0),
        egui::Align2::LEFT_TOP,
        "value V (return) against t (s)",
        font.clone(),
        ink,
    );
    let t_max = range.t_max_secs.max(1e-6);
    let v_max = range.v_max.max(1e-6);
    let to_px = |t: f64, v: f64| {
        egui::pos2(
            plot.min.x + (t / t_max).clamp(0.0, 1.0) as f32 * plot.width(),
            plot.max.y - (v / v_max).clamp(0.0, 1.0) as f32 * plot.height(),
        )
    };
    let v_step = nice_step(v_max, 4);
    for v in ticks(v_max, v_step) {
        let y = to_px(0.0, v).y;
        painter.line_segment(
            [egui::pos2(plot.min.x, y), egui::pos2(plot.max.x, y)],
            egui::Stroke::new(1.0, grid),
        );
        painter.line_segment(
            [egui::pos2(plot.min.x - 3.0, y), egui::pos2(plot.min.x, y)],
            egui::Stroke::new(1.0, ink),
        );
        painter.text(
            egui::pos2(plot.min.x - 4.0, y),
            egui::Align2::RIGHT_CENTER,
            tick_label(v),
            font.clone(),
            ink,
        );
    }
    let t_step = nice_step(t_max, 4);
    for t in ticks(t_max, t_step) {
        let x = to_px(t, 0.0).x;
        painter.line_segment(
            [egui::pos2(x, plot.min.y), egui::pos2(x, plot.max.y)],
            egui::Stroke::new(1.0, grid),
        );
        painter.line_segment(
            [egui::pos2(x, plot.max.y), egui::pos2(x, plot.max.y + 3.0)],
            egui::Stroke::new(1.0, ink),
        );
        painter.text(
            egui::pos2(x, plot.max.y + 3.0),
            egui::Align2::CENTER_TOP,
            tick_label(t),
            font.clone(),
            ink,
        );
    }
    painter.line_segment(
        [plot.left_bottom(), plot.right_bottom()],
        egui::Stroke::new(1.0, ink),
    );
    painter.line_segment(
        [plot.left_bottom(), plot.left_top()],
        egui::Stroke::new(1.0, ink),
    );
    let color = egui::Color32::from_rgb(40, 110, 220);
    let points: Vec<egui::Pos2> = history
        .iter()
        .map(|s| to_px(s.time_secs, f64::from(s.value)))
        .collect();
    if points.len() >= 2 {
        painter.line(points.clone(), egui::Stroke::new(1.5, color));
    }
    if let Some(&last) = points.last() {
        painter.circle_filled(last, 2.5, color);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steps_are_round_numbers() {
        // By hand: 20/4 = 5; 2.8/4 = 0.7 -> 1; 0.3/4 = 0.075 -> 0.1; 17/4 = 4.25 -> 5;
        // 1.2/4 = 0.3 -> 0.5; 9/4 = 2.25 -> 2.5.
        for (span, step) in [
            (20.0, 5.0),
            (2.8, 1.0),
            (0.3, 0.1),
            (17.0, 5.0),
            (1.2, 0.5),
            (9.0, 2.5),
        ] {
            assert!(
                (nice_step(span, 4) - step).abs() < 1e-12,
                "{span}: {}",
                nice_step(span, 4)
            );
        }
        assert_eq!(ticks(2.8, 1.0), vec![0.0, 1.0, 2.0]);
        assert_eq!(ticks(20.0, 5.0), vec![0.0, 5.0, 10.0, 15.0, 20.0]);
        // A highest value of 19.3 rounds up to the tick 20; 3 to 3 (step 1); below 1 to 1.
        assert_eq!(value_axis_max(19.3), 20.0);
        assert_eq!(value_axis_max(3.0), 3.0);
        assert_eq!(value_axis_max(0.2), 1.0);
        assert_eq!(tick_label(2.5), "2.5");
        assert_eq!(tick_label(10.0), "10");
        assert_eq!(tick_label(0.0), "0");
    }

    #[test]
    fn the_inset_sits_below_the_title_band_inside_the_snapshot() {
        for size in [[320, 360], [480, 360], [160, 120], [1920, 1080]] {
            let l = layout(size);
            let full = egui::Rect::from_min_size(
                egui::Pos2::ZERO,
                egui::vec2(size[0] as f32, size[1] as f32),
            );
            assert!(l.inset.min.y >= l.title_band.max.y, "{size:?}: {l:?}");
            assert!(full.contains_rect(l.inset), "{size:?}: {l:?}");
            // Clear of the middle of the picture, where the followed character stands.
            assert!(l.inset.max.x < 0.5 * size[0] as f32, "{size:?}: {l:?}");
        }
    }
}
