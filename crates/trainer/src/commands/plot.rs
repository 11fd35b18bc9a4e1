//! `trainer plot runs/<name> --out curve.png`: the learning curve from metrics.jsonl —
//! normalized (test) return and mean training episode length, against samples and against
//! wall-clock minutes — drawn with plotters and written as a PNG. Given several runs, or a
//! shipped study folder with its other seeds in `seeds/N/`, it draws the curve over the
//! seeds instead (`seeds.rs`).

mod band;
mod seeds;

use std::path::{Path, PathBuf};

use anyhow::{Context as _, Result};
use image::ImageEncoder as _;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

/// Arguments of `trainer plot`.
#[derive(clap::Args)]
pub struct Args {
    /// The run folder (with metrics.jsonl); several folders are seeds of one row, drawn as
    /// their median and band. A folder with `seeds/N/metrics.jsonl` (a shipped study row)
    /// brings its seeds along.
    #[arg(required = true, value_name = "RUN")]
    pub runs: Vec<PathBuf>,
    /// Output PNG file.
    #[arg(long, default_value = "curve.png")]
    pub out: PathBuf,
    /// A dashed line at this normalized return (the row's bar). With it, a single run is
    /// drawn as the seeds' figure (NR against samples, one seed); without it, as the
    /// four-panel figure of one run (NR and episode length against samples and wall-clock).
    #[arg(long, value_name = "NR")]
    pub bar: Option<f64>,
}

/// The image's size (px).
const WIDTH_PX: u32 = 1100;
const HEIGHT_PX: u32 = 760;

/// The font family the labels use (registered from egui's Ubuntu Light).
pub(crate) const FONT: &str = "sans-serif";

/// The curves' colour and the test points' marker radius (px).
const CURVE: RGBColor = RGBColor(200, 40, 40);
const MARKER_RADIUS_PX: i32 = 3;
/// Series with more points than this (one per iteration) are drawn as a line only.
const MAX_MARKED_POINTS: usize = 200;

/// A plotters error (generic over the backend, so not an `std::error::Error` anyhow can
/// wrap with `?`) as an error of `trainer plot`.
pub(crate) fn drawing(e: impl std::fmt::Display) -> anyhow::Error {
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
    // A dense series (one point per iteration) zig-zags: a polyline wider than a pixel is
    // drawn with mitred joins, whose spikes at its sharp turns reach far outside the panel,
    // so it is drawn a pixel wide.
    let width = if p.points.len() <= MAX_MARKED_POINTS {
        2
    } else {
        1
    };
    chart
        .draw_series(LineSeries::new(
            p.points.iter().copied(),
            CURVE.stroke_width(width),
        ))
        .map_err(drawing)?
        .label(p.legend)
        .legend(move |(x, y)| {
            PathElement::new(vec![(x, y), (x + 20, y)], CURVE.stroke_width(width))
        });
    if p.points.len() <= MAX_MARKED_POINTS {
        chart
            .draw_series(
                p.points
                    .iter()
                    .map(|&q| Circle::new(q, MARKER_RADIUS_PX, CURVE.filled())),
            )
            .map_err(drawing)?;
    }
    legend(&mut chart, 15)
}

/// The legend of `chart`'s labelled series, boxed in its lower right corner.
pub(crate) fn legend<'a, DB: DrawingBackend + 'a>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    font_px: u32,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .label_font((FONT, font_px))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(drawing)?;
    Ok(())
}

/// Registers the labels' font, egui's Ubuntu Light, under [`FONT`] (again is harmless: a
/// second plot in one process replaces the same font).
pub(crate) fn register_font() -> Result<()> {
    plotters::style::register_font(FONT, FontStyle::Normal, epaint_default_fonts::UBUNTU_LIGHT)
        .map_err(|_| anyhow::anyhow!("plot: the built-in font did not load"))
}

/// The four panels as an RGB image (`WIDTH_PX` × `HEIGHT_PX`, 3 bytes per pixel).
fn render(c: &Curves, run_name: &str) -> Result<Vec<u8>> {
    register_font()?;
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

/// A run's metrics rows (unreadable lines skipped with a note).
fn read_rows(run: &Path) -> Result<Vec<runspec::MetricsRow>> {
    let path = runspec::RunFolder::new(run).metrics();
    let text =
        std::fs::read_to_string(&path).with_context(|| format!("reading {}", path.display()))?;
    let (rows, problem) = runspec::parse_metrics(&text, &path.display().to_string());
    if let Some(p) = problem {
        eprintln!("trainer plot: skipping unreadable lines, the first: {p}");
    }
    Ok(rows)
}

/// A folder's last path component (the run's name).
fn folder_name(run: &Path) -> String {
    run.file_name().map_or_else(
        || run.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    )
}

/// The seed folders of a shipped study row (`RUN/seeds/N/` with a metrics.jsonl), by
/// ascending N.
fn seed_folders(run: &Path) -> Result<Vec<PathBuf>> {
    let dir = run.join("seeds");
    if !dir.is_dir() {
        return Ok(Vec::new());
    }
    let mut out = Vec::new();
    for e in std::fs::read_dir(&dir).with_context(|| format!("reading {}", dir.display()))? {
        let p = e
            .with_context(|| format!("reading {}", dir.display()))?
            .path();
        if runspec::RunFolder::new(&p).metrics().is_file() {
            out.push(p);
        }
    }
    out.sort_by_key(|p| {
        let name = folder_name(p);
        (name.parse::<u64>().unwrap_or(u64::MAX), name)
    });
    Ok(out)
}

/// A run's label among seeds: "seed N" from its config.toml's `train.seed`, else its name.
fn seed_label(run: &Path) -> String {
    let seed = std::fs::read_to_string(runspec::RunFolder::new(run).config())
        .ok()
        .and_then(|t| t.parse::<toml::Table>().ok())
        .and_then(|t| t.get("train")?.get("seed")?.as_integer());
    seed.map_or_else(|| folder_name(run), |s| format!("seed {s}"))
}

/// Runs `trainer plot`.
pub fn run(args: &Args) -> Result<()> {
    // (folder, whether it is a shipped row's own seed among its seeds/N/).
    let mut runs = Vec::new();
    for r in &args.runs {
        let seeds = seed_folders(r)?;
        runs.push((r.clone(), !seeds.is_empty()));
        runs.extend(seeds.into_iter().map(|s| (s, false)));
    }
    if let Some(b) = args.bar {
        anyhow::ensure!(
            b.is_finite() && (0.0..=1.0).contains(&b),
            "--bar {b}: a normalized return is between 0 and 1"
        );
    }
    match runs.as_slice() {
        // One run without a bar: its four panels. With a bar, or several runs: the seeds'
        // figure, which draws the bar (for one run, with a single seed).
        [(one, _)] if args.bar.is_none() => run_one(one, &args.out),
        _ => run_seeds(&runs, &args.runs[0], args.bar, &args.out),
    }
}

/// The curve over seeds.
fn run_seeds(runs: &[(PathBuf, bool)], named: &Path, bar: Option<f64>, out: &Path) -> Result<()> {
    let mut curves = Vec::new();
    for (r, shipped) in runs {
        let points: Vec<(f64, f64)> = read_rows(r)?
            .iter()
            .filter(|row| row.tested)
            .filter_map(|row| Some((row.samples as f64 / 1e6, row.normalized_return?)))
            .collect();
        anyhow::ensure!(!points.is_empty(), "{}: no test logged yet", r.display());
        let mut label = seed_label(r);
        if *shipped {
            label.push_str(" shipped");
        }
        curves.push(seeds::SeedCurve { label, points });
    }
    curves.sort_by_key(|c| natural_key(&c.label));
    let (px, band) = seeds::render(&folder_name(named), &curves, bar)?;
    write_png(&px, seeds::WIDTH_PX, seeds::HEIGHT_PX, out)?;
    let last = band.last().map_or(0.0, |p| p.median);
    let seeds = match curves.len() {
        1 => "1 seed".to_string(),
        n => format!("{n} seeds"),
    };
    println!(
        "plot: {} ({seeds}, median test NR {last:.3} at {:.2} M samples)",
        out.display(),
        band.last().map_or(0.0, |p| p.x)
    );
    Ok(())
}

/// Orders "seed 10" after "seed 9": the label's digits as a number, then the label.
fn natural_key(label: &str) -> (u64, String) {
    let digits: String = label.chars().filter(char::is_ascii_digit).collect();
    (digits.parse().unwrap_or(u64::MAX), label.to_owned())
}

/// Writes an RGB buffer as a PNG (8-bit RGB, not interlaced), atomically.
fn write_png(px: &[u8], width: u32, height: u32, out: &Path) -> Result<()> {
    let mut png = Vec::new();
    image::codecs::png::PngEncoder::new(&mut png)
        .write_image(px, width, height, image::ExtendedColorType::Rgb8)
        .context("encoding the PNG")?;
    atomic_write::write(out, &png)?;
    Ok(())
}

/// One run's four panels.
fn run_one(run: &Path, out: &Path) -> Result<()> {
    let folder = runspec::RunFolder::new(run);
    let path = folder.metrics();
    let rows = read_rows(run)?;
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
    let px = render(&c, &folder_name(run))?;
    write_png(&px, WIDTH_PX, HEIGHT_PX, out)?;
    println!(
        "plot: {} ({} test points, {} iterations)",
        out.display(),
        c.nr_by_samples.len(),
        c.len_by_samples.len()
    );
    Ok(())
}
