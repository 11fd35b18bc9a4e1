//! `viewer`: the desktop app, or headless figures with `--headless`.

use std::path::PathBuf;

use anyhow::{Context as _, Result, bail};
use clap::{Parser, ValueEnum};
use viewer::camera::ViewPreset;
use viewer::figure::{self, FigureSpec};
use viewer::gpu::Gpu;
use viewer::gpu::headless::OffscreenUi;
use viewer::view::{Ghost, ViewOptions};
use viewer::{Stage, ViewerApp};

#[derive(Clone, Copy, Debug, ValueEnum)]
enum ViewArg {
    Side,
    Front,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
enum GhostArg {
    Off,
    Overlay,
    Offset,
}

/// Watch, probe and compare trained characters; or render figures without a window.
#[derive(Parser, Debug)]
#[command(
    name = "viewer",
    version,
    about,
    long_about = "Watch, probe and compare trained deepmimic-rs characters.\n\n\
        Live:      viewer runs/walk                       (latest checkpoint)\n\
        \x20          viewer runs/walk/checkpoints/best.safetensors\n\
        \x20          viewer --motion data/motions/humanoid3d_walk.txt   (clip playback)\n\
        \x20          viewer --compare runs/walk runs/walk_paper\n\
        Headless:  viewer --headless runs/walk --out strip.png --every 0.5 --count 6\n\
        \x20          viewer --headless runs/run --out grid.png --per-cycle 8 --cycles 2\n\
        \x20          viewer --headless --compare runs/a runs/b --view front --out cmp.png\n\
        \x20          viewer --headless runs/walk --frames-dir frames/ --every 0.0333 --count 150\n\
        \x20          viewer --headless runs/walk --video walk.mp4 --video-secs 10   (or walk.gif)\n\n\
        Without a GPU it renders through Mesa's software drivers (see docs/USAGE.md, Viewer)."
)]
struct Cli {
    /// A run folder (its latest checkpoint), a checkpoint in <run>/checkpoints/, or a clip.
    target: Option<PathBuf>,
    /// Play a clip kinematically (no policy).
    #[arg(long, conflicts_with_all = ["target", "compare"])]
    motion: Option<PathBuf>,
    /// Character for --motion (default: data/characters/humanoid3d.toml).
    #[arg(long, requires = "motion")]
    character: Option<PathBuf>,
    /// Two runs or checkpoints side by side (headless: two rows).
    #[arg(long, num_args = 2, value_names = ["A", "B"], conflicts_with = "target")]
    compare: Option<Vec<PathBuf>>,
    /// Render figures without a window.
    #[arg(long)]
    headless: bool,
    /// Headless: the strip PNG.
    #[arg(long, requires = "headless")]
    out: Option<PathBuf>,
    /// Headless: write one PNG per snapshot into this folder.
    #[arg(long, requires = "headless")]
    frames_dir: Option<PathBuf>,
    /// Headless: a video of the run, clip or comparison: FILE.mp4 (H.264 through ffmpeg) or
    /// FILE.gif (pure Rust), --video-secs long at --video-fps.
    #[arg(long, requires = "headless", value_name = "FILE")]
    video: Option<PathBuf>,
    /// Headless: video length (s).
    #[arg(long, requires = "video", value_name = "SECS", default_value_t = 5.0)]
    video_secs: f64,
    /// Headless: video frame rate (frames per second; the character moves at its control
    /// rate, 30 Hz, so more repeats frames).
    #[arg(long, requires = "video", value_name = "FPS", default_value_t = 30.0)]
    video_fps: f64,
    /// Headless: snapshot times in seconds, comma-separated (default 0,0.5,1,1.5,2).
    #[arg(long, conflicts_with_all = ["every", "per_cycle"])]
    times: Option<String>,
    /// Headless: N snapshots evenly spaced in clip phase over each whole cycle of the clip
    /// (of the first run given), one grid row per cycle.
    #[arg(long, value_name = "N", conflicts_with = "every")]
    per_cycle: Option<usize>,
    /// Headless: how many cycles with --per-cycle.
    #[arg(long, value_name = "K", requires = "per_cycle", default_value_t = 1)]
    cycles: usize,
    /// Headless: snapshots per grid row (default: --per-cycle's N, else all in one row).
    #[arg(long, value_name = "C", requires = "headless")]
    columns: Option<usize>,
    /// Headless: a snapshot every SECS seconds (with --count).
    #[arg(long, requires = "count", value_name = "SECS")]
    every: Option<f64>,
    /// Headless: how many snapshots with --every.
    #[arg(long, requires = "every")]
    count: Option<usize>,
    /// Headless: camera.
    #[arg(long, value_enum, default_value_t = ViewArg::Side)]
    view: ViewArg,
    /// Headless: snapshot width (px).
    #[arg(long, default_value_t = 480)]
    width: u32,
    /// Headless: snapshot height (px).
    #[arg(long, default_value_t = 360)]
    height: u32,
    /// Reference ghost (headless default: off; the app starts with overlay).
    #[arg(long, value_enum)]
    ghost: Option<GhostArg>,
    /// Clip phase in [0, 1) to start at (default 0).
    #[arg(long, default_value_t = 0.0)]
    phase: f64,
    /// Headless: no value-function inset.
    #[arg(long, requires = "headless")]
    no_value: bool,
    /// Headless: no centre-of-mass disc and gait-width bracket (drawn in the front view).
    #[arg(long, requires = "headless")]
    no_marks: bool,
    /// Live: close after SECS seconds and print frame statistics (for scripted checks).
    #[arg(long, value_name = "SECS", conflicts_with = "headless")]
    exit_after: Option<f64>,
}

fn stages(cli: &Cli) -> Result<Vec<Stage>> {
    let mut out = Vec::new();
    if let Some(m) = &cli.motion {
        out.push(Stage::open(m, cli.character.as_deref())?);
    } else if let Some(pair) = &cli.compare {
        for p in pair {
            out.push(Stage::open(p, None)?);
        }
    } else if let Some(t) = &cli.target {
        out.push(Stage::open(t, None)?);
    } else {
        bail!("give a run folder, a checkpoint, --motion CLIP or --compare A B (see --help)");
    }
    Ok(out)
}

fn ghost(g: GhostArg) -> Ghost {
    match g {
        GhostArg::Off => Ghost::Off,
        GhostArg::Overlay => Ghost::Overlay,
        GhostArg::Offset => Ghost::Offset,
    }
}

fn headless(cli: &Cli, mut stages: Vec<Stage>) -> Result<()> {
    if cli.out.is_none() && cli.frames_dir.is_none() && cli.video.is_none() {
        bail!(
            "--headless needs --out strip.png, --frames-dir DIR and/or --video FILE.mp4|FILE.gif"
        );
    }
    if let Some(v) = &cli.video {
        viewer::video::VideoFormat::of(v)?;
    }
    anyhow::ensure!(
        (16..=8192).contains(&cli.width) && (16..=8192).contains(&cli.height),
        "--width and --height must be between 16 and 8192 pixels"
    );
    let times = match (&cli.times, cli.every, cli.count, cli.per_cycle) {
        (Some(t), ..) => figure::parse_times(t).map_err(|e| anyhow::anyhow!("--times: {e}"))?,
        (None, Some(e), Some(n), _) => {
            anyhow::ensure!(e > 0.0 && n > 0, "--every must be > 0 and --count >= 1");
            figure::every(e, n)
        }
        (None, None, _, Some(n)) => {
            anyhow::ensure!(
                (1..=64).contains(&n) && (1..=16).contains(&cli.cycles),
                "--per-cycle takes 1 to 64 snapshots and --cycles 1 to 16"
            );
            let cycle_secs = stages.first().map_or(0.0, |s| s.model.clip.duration_secs());
            figure::cycle_times(cycle_secs, n, cli.cycles)
        }
        _ => FigureSpec::default().times_secs,
    };
    if let Some(c) = cli.columns {
        anyhow::ensure!(c >= 1, "--columns must be at least 1");
    }
    let view = match cli.view {
        ViewArg::Side => ViewPreset::Side,
        ViewArg::Front => ViewPreset::Front,
    };
    let spec = FigureSpec {
        times_secs: times,
        view,
        size_px: [cli.width, cli.height],
        options: ViewOptions {
            ghost: cli.ghost.map_or(Ghost::Off, ghost),
            ..ViewOptions::default()
        },
        start_phase: cli.phase,
        value_inset: !cli.no_value,
        columns: cli.columns.or(cli.per_cycle),
        marks: view == ViewPreset::Front && !cli.no_marks,
    };
    let gpu = Gpu::new()?;
    eprintln!(
        "viewer: rendering on {} ({:?}, {:?})",
        gpu.info.name, gpu.info.backend, gpu.info.device_type
    );
    let mut ui = OffscreenUi::new(gpu);
    let total = stages.len() * spec.times_secs.len();
    let bar = indicatif::ProgressBar::new(total as u64);
    if let Some(dir) = &cli.frames_dir {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        let rows = stages.len();
        figure::render_frames(&mut ui, &mut stages, &spec, |r, c, img| {
            let name = if rows > 1 {
                format!("frame_{r}_{c:05}.png")
            } else {
                format!("frame_{c:05}.png")
            };
            bar.inc(1);
            figure::save_png(&img, &dir.join(name))
        })?;
        bar.finish_and_clear();
        eprintln!("viewer: wrote {total} frames into {}", dir.display());
    }
    if let Some(path) = &cli.video {
        let video = viewer::video::VideoSpec {
            figure: spec.clone(),
            secs: cli.video_secs,
            fps: cli.video_fps,
        };
        let frames = video.frames();
        let bar = indicatif::ProgressBar::new(frames as u64);
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "video {bar:30} {pos}/{len} frames ({eta} left)",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        viewer::video::render_video(&mut ui, &mut stages, &video, path, |k, _| {
            bar.set_position(k as u64)
        })?;
        bar.finish_and_clear();
        eprintln!(
            "viewer: wrote {} ({frames} frames, {} s at {} fps)",
            path.display(),
            cli.video_secs,
            cli.video_fps
        );
    }
    if let Some(out) = &cli.out {
        let strip = figure::render_strip(&mut ui, &mut stages, &spec)?;
        figure::save_png(&strip, out)?;
        eprintln!(
            "viewer: wrote {} ({}x{} px)",
            out.display(),
            strip.width(),
            strip.height()
        );
    }
    Ok(())
}

fn live(cli: &Cli, stages: Vec<Stage>) -> Result<()> {
    let options = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_inner_size([1280.0, 720.0])
            .with_title("deepmimic-rs viewer")
            .with_drag_and_drop(true),
        renderer: eframe::Renderer::Wgpu,
        depth_buffer: 0,
        multisampling: 0,
        ..Default::default()
    };
    let ghost_choice = cli.ghost.map(ghost);
    let phase = cli.phase;
    let exit_after = cli.exit_after;
    eframe::run_native(
        "deepmimic-rs viewer",
        options,
        Box::new(move |cc| {
            let mut app = ViewerApp::new(cc.wgpu_render_state.as_ref(), stages);
            if let Some(g) = ghost_choice {
                app.options.ghost = g;
            }
            app.phase = phase as f32;
            for p in &mut app.panes {
                p.stage.reset(Some(phase));
            }
            app.exit_after_secs = exit_after;
            Ok(Box::new(app))
        }),
    )
    .map_err(|e| {
        anyhow::anyhow!(
            "the window could not start: {e} (no display? use --headless, or run under xvfb-run)"
        )
    })
}

fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    let result = stages(&cli).and_then(|s| {
        if cli.headless {
            headless(&cli, s)
        } else {
            live(&cli, s)
        }
    });
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}
