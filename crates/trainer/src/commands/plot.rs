//! `trainer plot runs/<name> --out curve.png`: the learning curve from metrics.jsonl —
//! normalized (test) return and mean training episode length, against samples and against
//! wall-clock minutes — drawn with plotters and written as a PNG.

use std::path::PathBuf;

use anyhow::{Context as _, Result};
use image::ImageEncoder as _;
use plotters::prelude::*;

/// Arguments of `trainer plot`.
#[derive(clap::Args)]
pub struct Args {
    /// The run folder (with metrics.jsonl).
    pub run: PathBuf,
    /// Output PNG file.
    #[arg(long, default_value = "curve.png")]
    pub out: PathBuf,
}

/// The image's size (px).
const WIDTH_PX: u32 = 1100;
const HEIGHT_PX: u32 = 760;

/// The font family the labels use (registered from egui's Ubuntu Light).
const FONT: &str = "sans-serif";

/// The curves' colour and the test points' marker radius (px).
const CURVE: RGBColor = RGBColor(200, 40, 40);
const MARKER_RADIUS_PX: i32 = 3;
/// Series with more points than this (one per iteration) are drawn as a line only.
const MAX_MARKED_POINTS: usize = 200;

/// A plotters error (generic over the backend, so not an `std::error::Error` anyhow can
/// wrap with `?`) as an error of `trainer plot`.
fn drawing(e: impl std::fmt::Display) -> anyhow::Error {
    anyhow::anyhow!("plot: {e}")
}

/// One of the four panels.
struct Panel<'a> {
    title: &'a str,
    x_label: &'a str,
    y_label: &'a str,
    /// The series' name in the legend.
    legend: &'a str,
    points: &'a [(f64, f64)],
    /// The y axis's top; `None`: 10% above the highest point.
    y_max: Option<f64>,
}

/// The learning curve's series, each against samples (M) and wall-clock (min).
#[derive(Default)]
struct Curves {
    nr_by_samples: Vec<(f64, f64)>,
    nr_by_minutes: Vec<(f64, f64)>,
    len_by_samples: Vec<(f64, f64)>,
    len_by_minutes: Vec<(f64, f64)>,
}

/// Draws one panel into `area`.
fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    p: &Panel<'_>,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let x_max = p.points.iter().map(|q| q.0).fold(0.0, f64::max).max(1e-9) * 1.02;
    let y_max = p
        .y_max
        .unwrap_or_else(|| p.points.iter().map(|q| q.1).fold(0.0, f64::max) * 1.1)
        .max(1e-9);
    let mut chart = ChartBuilder::on(area)
        .caption(p.title, (FONT, 22))
        .margin(12)
        .x_label_area_size(44)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..x_max, 0.0..y_max)
        .map_err(drawing)?;
    chart
        .configure_mesh()
        .x_desc(p.x_label)
        .y_desc(p.y_label)
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 17))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(drawing)?;
    chart
        .draw_series(LineSeries::new(
            p.points.iter().copied(),
            CURVE.stroke_width(2),
        ))
        .map_err(drawing)?
        .label(p.legend)
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], CURVE.stroke_width(2)));
    if p.points.len() <= MAX_MARKED_POINTS {
        chart
            .draw_series(
                p.points
                    .iter()
                    .map(|&q| Circle::new(q, MARKER_RADIUS_PX, CURVE.filled())),
            )
            .map_err(drawing)?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .label_font((FONT, 15))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(drawing)?;
    Ok(())
}

/// The four panels as an RGB image (`WIDTH_PX` × `HEIGHT_PX`, 3 bytes per pixel).
fn render(c: &Curves, run_name: &str) -> Result<Vec<u8>> {
    // Registering twice (a second plot in one process) replaces the same font.
    plotters::style::register_font(FONT, FontStyle::Normal, epaint_default_fonts::UBUNTU_LIGHT)
        .map_err(|_| anyhow::anyhow!("plot: the built-in font did not load"))?;
    let mut px = vec![255u8; (WIDTH_PX * HEIGHT_PX * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut px, (WIDTH_PX, HEIGHT_PX)).into_drawing_area();
        root.fill(&WHITE).map_err(drawing)?;
        let root = root
            .titled(&format!("learning curve: {run_name}"), (FONT, 26))
            .map_err(drawing)?;
        let areas = root.split_evenly((2, 2));
        let nr = "normalized test return (1 = max)";
        let len = "mean training episode (s)";
        let panels = [
            Panel {
                title: "normalized return",
                x_label: "samples (millions)",
                y_label: nr,
                legend: "test return / max",
                points: &c.nr_by_samples,
                y_max: Some(1.0),
            },
            Panel {
                title: "normalized return",
                x_label: "wall-clock (minutes)",
                y_label: nr,
                legend: "test return / max",
                points: &c.nr_by_minutes,
                y_max: Some(1.0),
            },
            Panel {
                title: "episode length",
                x_label: "samples (millions)",
                y_label: len,
                legend: "training episodes",
                points: &c.len_by_samples,
                y_max: None,
            },
            Panel {
                title: "episode length",
                x_label: "wall-clock (minutes)",
                y_label: len,
                legend: "training episodes",
                points: &c.len_by_minutes,
                y_max: None,
            },
        ];
        for (area, panel) in areas.iter().zip(&panels) {
            draw_panel(area, panel)?;
        }
        root.present().map_err(drawing)?;
    }
    Ok(px)
}

/// Runs `trainer plot`.
pub fn run(args: &Args) -> Result<()> {
    let folder = runspec::RunFolder::new(&args.run);
    let path = folder.metrics();
    let text =
        std::fs::read_to_string(&path).with_context(|| format!("reading {}", path.display()))?;
    let (rows, problem) = runspec::parse_metrics(&text, &path.display().to_string());
    if let Some(p) = problem {
        eprintln!("trainer plot: skipping unreadable lines, the first: {p}");
    }
    // Episode lengths are logged in control steps: seconds need the run's control rate.
    let control_hz = match runspec::EnvSpec::load_run_file(&folder.config()) {
        Ok(spec) => spec.sim.control_hz,
        Err(e) => {
            let hz = sim::SimConfig::default().control_hz;
            eprintln!("trainer plot: {e}; episode lengths assume the default {hz} Hz control rate");
            hz
        }
    };
    let mut c = Curves::default();
    for r in &rows {
        let samples_m = r.samples as f64 / 1e6;
        let minutes = r.wall_secs / 60.0;
        if r.tested
            && let Some(nr) = r.normalized_return
        {
            c.nr_by_samples.push((samples_m, nr));
            c.nr_by_minutes.push((minutes, nr));
        }
        if let Some(l) = r.episode_len_mean {
            let secs = l / control_hz;
            c.len_by_samples.push((samples_m, secs));
            c.len_by_minutes.push((minutes, secs));
        }
    }
    anyhow::ensure!(
        !c.len_by_samples.is_empty() || !c.nr_by_samples.is_empty(),
        "{}: no iterations logged yet",
        path.display()
    );
    let name = args.run.file_name().map_or_else(
        || args.run.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    );
    let px = render(&c, &name)?;
    let mut png = Vec::new();
    image::codecs::png::PngEncoder::new(&mut png)
        .write_image(&px, WIDTH_PX, HEIGHT_PX, image::ExtendedColorType::Rgb8)
        .context("encoding the PNG")?;
    atomic_write::write(&args.out, &png)?;
    println!(
        "plot: {} ({} test points, {} iterations)",
        args.out.display(),
        c.nr_by_samples.len(),
        c.len_by_samples.len()
    );
    Ok(())
}
