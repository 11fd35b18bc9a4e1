//! Finds the humanoid in a screenshot: pixels of its bluish-grey body colour (blue above red
//! by 16 to 59: less saturated than plot lines; darker than the sky, unlike the grey ground).
//! Prints their count and bounding box; exits 1 when fewer than `min` pixels (default 500) or
//! a box under 100 px tall are found.
//!
//! `cargo run --release -p viewer --example find_character -- shot.png [min]`

use std::process::ExitCode;

fn main() -> ExitCode {
    let mut args = std::env::args().skip(1);
    let Some(path) = args.next() else {
        eprintln!("usage: find_character SHOT.png [MIN_PIXELS]");
        return ExitCode::FAILURE;
    };
    let min: usize = args.next().and_then(|m| m.parse().ok()).unwrap_or(500);
    let img = match image::open(&path) {
        Ok(i) => i.to_rgb8(),
        Err(e) => {
            eprintln!("{path}: {e}");
            return ExitCode::FAILURE;
        }
    };
    let (mut n, mut x0, mut y0, mut x1, mut y1) = (0usize, u32::MAX, u32::MAX, 0, 0);
    for (x, y, p) in img.enumerate_pixels() {
        let [r, g, b] = p.0.map(i32::from);
        let lum = (299 * r + 587 * g + 114 * b) / 1000;
        if b - r > 15 && b - r < 60 && b >= g && lum < 200 && lum > 60 {
            n += 1;
            x0 = x0.min(x);
            y0 = y0.min(y);
            x1 = x1.max(x);
            y1 = y1.max(y);
        }
    }
    if n == 0 {
        println!("{path}: no character pixels");
        return ExitCode::FAILURE;
    }
    println!(
        "{path}: {n} character pixels in x {x0}..{x1}, y {y0}..{y1} ({}x{} px)",
        x1 - x0 + 1,
        y1 - y0 + 1
    );
    if n >= min && y1 - y0 + 1 >= 100 {
        ExitCode::SUCCESS
    } else {
        println!("{path}: too few character pixels (need {min} and a 100 px tall box)");
        ExitCode::FAILURE
    }
}
