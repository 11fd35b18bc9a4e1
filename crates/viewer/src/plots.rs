//! The plots (egui_plot): the value function's prediction over the last seconds beside the
//! per-term imitation reward, as in the study's figures, and the run's learning curve. The
//! series are built by pure functions (tested); the `_ui` functions only draw them.

use std::collections::VecDeque;

use egui_plot::{Legend, Line, Plot, PlotPoints};

use crate::source::MetricsRow;
use crate::stage::Sample;

/// (t, V) points of the history, t in seconds relative to the newest sample (≤ 0).
pub fn value_series(history: &VecDeque<Sample>) -> Vec<[f64; 2]> {
    let now = history.back().map_or(0.0, |s| s.time_secs);
    history
        .iter()
        .map(|s| [s.time_secs - now, f64::from(s.value)])
        .collect()
}

/// The reward terms' names, in [`reward_series`] order.
pub const REWARD_TERMS: [&str; 6] = ["total", "pose", "velocity", "end effector", "root", "COM"];

/// Per term (in [`REWARD_TERMS`] order): (t, r) points, t as in [`value_series`].
pub fn reward_series(history: &VecDeque<Sample>) -> [Vec<[f64; 2]>; 6] {
    let now = history.back().map_or(0.0, |s| s.time_secs);
    let mut out: [Vec<[f64; 2]>; 6] = Default::default();
    for s in history {
        let t = s.time_secs - now;
        let r = &s.reward;
        for (k, v) in [r.total, r.pose, r.vel, r.end_effector, r.root, r.com]
            .into_iter()
            .enumerate()
        {
            out[k].push([t, f64::from(v)]);
        }
    }
    out
}

/// Learning curve: (million samples, NR) at the iterations that ran a test, and (million
/// samples, mean training episode length in seconds at `control_hz`) at every iteration.
pub fn learning_series(rows: &[MetricsRow], control_hz: f64) -> (Vec<[f64; 2]>, Vec<[f64; 2]>) {
    let nr = rows
        .iter()
        .filter(|r| r.tested)
        .filter_map(|r| Some([r.samples as f64 / 1e6, r.normalized_return?]))
        .collect();
    // An iteration in which no episode ended has no mean length: a gap, not a zero.
    let len = rows
        .iter()
        .filter_map(|r| Some([r.samples as f64 / 1e6, r.episode_len_mean? / control_hz]))
        .collect();
    (nr, len)
}

const VALUE_COLOR: egui::Color32 = egui::Color32::from_rgb(40, 110, 220);

/// A plot of the recent history: fixed axes (no drag, zoom or scroll), y from 0.
fn history_plot(id: &str, height: f32) -> Plot<'_> {
    Plot::new(id)
        .height(height)
        .allow_drag(false)
        .allow_zoom(false)
        .allow_scroll(false)
        .include_y(0.0)
        .x_axis_label("time (s)")
}

/// The value function's prediction over the last seconds.
pub fn value_plot_ui(ui: &mut egui::Ui, id: &str, history: &VecDeque<Sample>, height: f32) {
    history_plot(id, height)
        .y_axis_label("value")
        .show(ui, |p| {
            p.line(Line::new("V(s)", PlotPoints::from(value_series(history))).color(VALUE_COLOR));
        });
}

/// The imitation reward's terms over the last seconds.
pub fn reward_plot_ui(ui: &mut egui::Ui, id: &str, history: &VecDeque<Sample>, height: f32) {
    let series = reward_series(history);
    history_plot(id, height)
        .include_y(1.0)
        .legend(Legend::default())
        .show(ui, |p| {
            for (name, points) in REWARD_TERMS.iter().zip(series) {
                p.line(Line::new(*name, PlotPoints::from(points)));
            }
        });
}

/// The run's learning curve.
pub fn learning_plot_ui(ui: &mut egui::Ui, rows: &[MetricsRow], control_hz: f64, height: f32) {
    let (nr, len) = learning_series(rows, control_hz);
    Plot::new("learning curve")
        .height(height)
        .include_y(0.0)
        .legend(Legend::default())
        .x_axis_label("samples (M)")
        .show(ui, |p| {
            p.line(Line::new("normalized return", PlotPoints::from(nr)));
            p.line(Line::new("episode length (s)", PlotPoints::from(len)));
        });
}

#[cfg(test)]
mod tests {
    use super::*;
    use sim::RewardTerms;

    fn history() -> VecDeque<Sample> {
        (1..=3)
            .map(|k| Sample {
                time_secs: f64::from(k) / 30.0,
                value: 10.0 * k as f32,
                reward: RewardTerms {
                    total: 0.5,
                    pose: 0.9,
                    vel: 0.3,
                    end_effector: 0.2,
                    root: 0.8,
                    com: 0.7,
                    errors: [0.0; 5],
                },
            })
            .collect()
    }

    #[test]
    fn series_are_relative_to_the_newest_sample() {
        let v = value_series(&history());
        assert_eq!(v.len(), 3);
        assert!((v[0][0] + 2.0 / 30.0).abs() < 1e-12 && v[2][0] == 0.0);
        assert_eq!(v[1][1], 20.0);
        let r = reward_series(&history());
        assert_eq!(r[0][2], [0.0, 0.5]);
        assert!((r[2][0][1] - 0.3).abs() < 1e-6, "velocity term");
        assert!((r[5][1][1] - 0.7).abs() < 1e-6, "COM term");
        assert!(value_series(&VecDeque::new()).is_empty());
    }

    #[test]
    fn learning_curve_uses_tested_rows_for_the_return() {
        let rows = vec![
            MetricsRow {
                iteration: 1,
                samples: 500_000,
                tested: true,
                normalized_return: Some(0.1),
                episode_len_mean: Some(30.0),
                ..MetricsRow::default()
            },
            MetricsRow {
                iteration: 2,
                samples: 1_000_000,
                tested: false,
                normalized_return: Some(0.1),
                episode_len_mean: Some(60.0),
                ..MetricsRow::default()
            },
            // No episode ended: no length point (not a zero).
            MetricsRow {
                iteration: 3,
                samples: 1_500_000,
                tested: true,
                normalized_return: Some(0.2),
                episode_len_mean: None,
                ..MetricsRow::default()
            },
        ];
        let (nr, len) = learning_series(&rows, 30.0);
        assert_eq!(nr, vec![[0.5, 0.1], [1.5, 0.2]]);
        assert_eq!(len, vec![[0.5, 1.0], [1.0, 2.0]]);
    }
}
