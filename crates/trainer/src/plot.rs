//! `trainer plot runs/<name> --out curve.png`: the learning curve from metrics.jsonl —
//! normalized (test) return and mean training episode length, against samples and against
//! wall-clock minutes — drawn into a PNG without plotting dependencies.

use std::path::PathBuf;

use anyhow::{Context as _, Result};

/// Arguments of `trainer plot`.
#[derive(clap::Args)]
pub struct Args {
    /// The run folder (with metrics.jsonl).
    pub run: PathBuf,
    /// Output PNG file.
    #[arg(long, default_value = "curve.png")]
    pub out: PathBuf,
}

const W: usize = 1000;
const H: usize = 660;

struct Canvas {
    px: Vec<u8>,
}

impl Canvas {
    fn new() -> Self {
        Self {
            px: vec![255; W * H * 3],
        }
    }
    fn set(&mut self, x: i64, y: i64, c: [u8; 3]) {
        if x >= 0 && y >= 0 && (x as usize) < W && (y as usize) < H {
            let i = (y as usize * W + x as usize) * 3;
            self.px[i..i + 3].copy_from_slice(&c);
        }
    }
    fn line(&mut self, (x0, y0): (f64, f64), (x1, y1): (f64, f64), c: [u8; 3], thick: i64) {
        let n = ((x1 - x0).abs().max((y1 - y0).abs()) as usize).max(1);
        for k in 0..=n {
            let t = k as f64 / n as f64;
            let (x, y) = (x0 + (x1 - x0) * t, y0 + (y1 - y0) * t);
            for dx in 0..thick {
                for dy in 0..thick {
                    self.set(x as i64 + dx, y as i64 + dy, c);
                }
            }
        }
    }
    fn text(&mut self, x: i64, y: i64, s: &str, scale: i64) {
        let mut cx = x;
        for ch in s.chars() {
            if let Some(rows) = glyph(ch.to_ascii_uppercase()) {
                for (r, row) in rows.iter().enumerate() {
                    for (c, b) in row.bytes().enumerate() {
                        if b == b'#' {
                            for dx in 0..scale {
                                for dy in 0..scale {
                                    self.set(
                                        cx + c as i64 * scale + dx,
                                        y + r as i64 * scale + dy,
                                        [0, 0, 0],
                                    );
                                }
                            }
                        }
                    }
                }
            }
            cx += 6 * scale;
        }
    }
}

fn glyph(c: char) -> Option<[&'static str; 7]> {
    Some(match c {
        '0' => [
            ".###.", "#...#", "#..##", "#.#.#", "##..#", "#...#", ".###.",
        ],
        '1' => [
            "..#..", ".##..", "..#..", "..#..", "..#..", "..#..", ".###.",
        ],
        '2' => [
            ".###.", "#...#", "....#", "...#.", "..#..", ".#...", "#####",
        ],
        '3' => [
            "####.", "....#", "....#", ".###.", "....#", "....#", "####.",
        ],
        '4' => [
            "...#.", "..##.", ".#.#.", "#..#.", "#####", "...#.", "...#.",
        ],
        '5' => [
            "#####", "#....", "####.", "....#", "....#", "#...#", ".###.",
        ],
        '6' => [
            ".###.", "#....", "#....", "####.", "#...#", "#...#", ".###.",
        ],
        '7' => [
            "#####", "....#", "...#.", "..#..", ".#...", ".#...", ".#...",
        ],
        '8' => [
            ".###.", "#...#", "#...#", ".###.", "#...#", "#...#", ".###.",
        ],
        '9' => [
            ".###.", "#...#", "#...#", ".####", "....#", "....#", ".###.",
        ],
        '.' => [
            ".....", ".....", ".....", ".....", ".....", ".##..", ".##..",
        ],
        '-' => [
            ".....", ".....", ".....", "#####", ".....", ".....", ".....",
        ],
        '(' => [
            "...#.", "..#..", ".#...", ".#...", ".#...", "..#..", "...#.",
        ],
        ')' => [
            ".#...", "..#..", "...#.", "...#.", "...#.", "..#..", ".#...",
        ],
        'A' => [
            ".###.", "#...#", "#...#", "#####", "#...#", "#...#", "#...#",
        ],
        'D' => [
            "####.", "#...#", "#...#", "#...#", "#...#", "#...#", "####.",
        ],
        'E' => [
            "#####", "#....", "#....", "####.", "#....", "#....", "#####",
        ],
        'G' => [
            ".###.", "#...#", "#....", "#.###", "#...#", "#...#", ".###.",
        ],
        'H' => [
            "#...#", "#...#", "#...#", "#####", "#...#", "#...#", "#...#",
        ],
        'I' => [
            ".###.", "..#..", "..#..", "..#..", "..#..", "..#..", ".###.",
        ],
        'L' => [
            "#....", "#....", "#....", "#....", "#....", "#....", "#####",
        ],
        'M' => [
            "#...#", "##.##", "#.#.#", "#.#.#", "#...#", "#...#", "#...#",
        ],
        'N' => [
            "#...#", "##..#", "#.#.#", "#..##", "#...#", "#...#", "#...#",
        ],
        'O' => [
            ".###.", "#...#", "#...#", "#...#", "#...#", "#...#", ".###.",
        ],
        'P' => [
            "####.", "#...#", "#...#", "####.", "#....", "#....", "#....",
        ],
        'R' => [
            "####.", "#...#", "#...#", "####.", "#.#..", "#..#.", "#...#",
        ],
        'S' => [
            ".####", "#....", "#....", ".###.", "....#", "....#", "####.",
        ],
        'T' => [
            "#####", "..#..", "..#..", "..#..", "..#..", "..#..", "..#..",
        ],
        'U' => [
            "#...#", "#...#", "#...#", "#...#", "#...#", "#...#", ".###.",
        ],
        'W' => [
            "#...#", "#...#", "#...#", "#.#.#", "#.#.#", "##.##", "#...#",
        ],
        'Z' => [
            "#####", "....#", "...#.", "..#..", ".#...", "#....", "#####",
        ],
        ' ' => [
            ".....", ".....", ".....", ".....", ".....", ".....", ".....",
        ],
        _ => return None,
    })
}

fn fmt_tick(v: f64) -> String {
    if v == 0.0 {
        "0".into()
    } else if v.abs() >= 100.0 {
        format!("{v:.0}")
    } else if v.abs() >= 10.0 {
        format!("{v:.1}")
    } else {
        format!("{v:.2}")
    }
}

/// One panel: `points` (x, y) drawn in the rectangle at (`x0`, `y0`) of size `w` × `h`.
#[allow(clippy::too_many_arguments, reason = "a panel's geometry and labels")]
fn panel(
    c: &mut Canvas,
    x0: f64,
    y0: f64,
    w: f64,
    h: f64,
    points: &[(f64, f64)],
    title: &str,
    xlabel: &str,
    y_max: Option<f64>,
) {
    let black = [0, 0, 0];
    let grey = [215, 215, 215];
    c.line((x0, y0 + h), (x0 + w, y0 + h), black, 2);
    c.line((x0, y0), (x0, y0 + h), black, 2);
    c.text(x0 as i64, (y0 - 26.0) as i64, title, 2);
    c.text(
        (x0 + w / 2.0 - 40.0) as i64,
        (y0 + h + 30.0) as i64,
        xlabel,
        2,
    );
    let xmax = points.iter().map(|p| p.0).fold(0.0, f64::max).max(1e-9);
    let ymax = y_max
        .unwrap_or_else(|| points.iter().map(|p| p.1).fold(0.0, f64::max) * 1.1)
        .max(1e-9);
    for k in 0..=4 {
        let fy = k as f64 / 4.0;
        let y = y0 + h - fy * h;
        c.line((x0, y), (x0 + w, y), grey, 1);
        c.text(
            (x0 - 58.0) as i64,
            (y - 6.0) as i64,
            &fmt_tick(fy * ymax),
            2,
        );
        let x = x0 + fy * w;
        c.text(
            (x - 12.0) as i64,
            (y0 + h + 8.0) as i64,
            &fmt_tick(fy * xmax),
            2,
        );
    }
    let map = |p: &(f64, f64)| (x0 + p.0 / xmax * w, y0 + h - (p.1 / ymax).min(1.0) * h);
    for pair in points.windows(2) {
        c.line(map(&pair[0]), map(&pair[1]), [200, 40, 40], 2);
    }
    for p in points {
        let (x, y) = map(p);
        c.line((x - 2.0, y - 2.0), (x + 2.0, y + 2.0), [200, 40, 40], 2);
    }
}

/// Runs `trainer plot`.
pub fn run(args: &Args) -> Result<()> {
    let path = runspec::RunFolder::new(&args.run).metrics();
    let text =
        std::fs::read_to_string(&path).with_context(|| format!("reading {}", path.display()))?;
    let mut nr_s = Vec::new();
    let mut nr_t = Vec::new();
    let mut len_s = Vec::new();
    let mut len_t = Vec::new();
    let (rows, problem) = runspec::parse_metrics(&text, &path.display().to_string());
    if let Some(p) = problem {
        eprintln!("trainer plot: skipping unreadable lines, the first: {p}");
    }
    for r in &rows {
        let samples_m = r.samples as f64 / 1e6;
        let minutes = r.wall_secs / 60.0;
        if r.tested
            && let Some(nr) = r.normalized_return
        {
            nr_s.push((samples_m, nr));
            nr_t.push((minutes, nr));
        }
        if let Some(l) = r.episode_len_mean {
            let secs = l / 30.0;
            len_s.push((samples_m, secs));
            len_t.push((minutes, secs));
        }
    }
    anyhow::ensure!(
        !len_s.is_empty() || !nr_s.is_empty(),
        "{}: no iterations logged yet",
        path.display()
    );
    let mut c = Canvas::new();
    panel(
        &mut c,
        80.0,
        50.0,
        380.0,
        220.0,
        &nr_s,
        "NORMALIZED RETURN",
        "SAMPLES (M)",
        Some(1.0),
    );
    panel(
        &mut c,
        580.0,
        50.0,
        380.0,
        220.0,
        &nr_t,
        "NORMALIZED RETURN",
        "WALL (MIN)",
        Some(1.0),
    );
    panel(
        &mut c,
        80.0,
        380.0,
        380.0,
        220.0,
        &len_s,
        "EPISODE LENGTH (S)",
        "SAMPLES (M)",
        None,
    );
    panel(
        &mut c,
        580.0,
        380.0,
        380.0,
        220.0,
        &len_t,
        "EPISODE LENGTH (S)",
        "WALL (MIN)",
        None,
    );
    let png = crate::png::encode(W as u32, H as u32, &c.px);
    policy::write_atomic(&args.out, &png)
        .with_context(|| format!("writing {}", args.out.display()))?;
    println!(
        "plot: {} ({} test points, {} iterations)",
        args.out.display(),
        nr_s.len(),
        len_s.len()
    );
    Ok(())
}
