//! The learning curve over seeds: every seed's test NR against samples as a thin line, the
//! band between the lowest and highest seed shaded, the median over the seeds drawn thick,
//! and the row's bar, when given, as a dashed line.

use anyhow::Result;
use plotters::prelude::*;

use super::band::{BandPoint, band};
use super::{FONT, drawing, legend, register_font};

/// The image's size (px).
pub const WIDTH_PX: u32 = 1100;
pub const HEIGHT_PX: u32 = 620;

/// The median's colour; the band is the same, mostly transparent.
pub const MEDIAN: RGBColor = RGBColor(200, 40, 40);
/// The seeds' thin lines.
const SEED: RGBColor = RGBColor(150, 150, 150);
/// The bar's dashed line.
const BAR: RGBColor = RGBColor(40, 90, 200);

/// One seed's curve: its label and its (samples in millions, test NR) points.
pub struct SeedCurve {
    pub label: String,
    pub points: Vec<(f64, f64)>,
}

/// The figure as an RGB image (`WIDTH_PX` × `HEIGHT_PX`, 3 bytes per pixel), and the band
/// it drew.
pub fn render(
    name: &str,
    seeds: &[SeedCurve],
    bar: Option<f64>,
) -> Result<(Vec<u8>, Vec<BandPoint>)> {
    let points: Vec<Vec<(f64, f64)>> = seeds.iter().map(|s| s.points.clone()).collect();
    let band = band(&points);
    anyhow::ensure!(
        !band.is_empty(),
        "plot: the seeds' tests share no span of samples to draw a median over"
    );
    register_font()?;
    let x_max = points
        .iter()
        .flatten()
        .map(|p| p.0)
        .fold(0.0, f64::max)
        .max(1e-9)
        * 1.02;
    let mut px = vec![255u8; (WIDTH_PX * HEIGHT_PX * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut px, (WIDTH_PX, HEIGHT_PX)).into_drawing_area();
        root.fill(&WHITE).map_err(drawing)?;
        let title = match seeds.len() {
            1 => format!("learning curve: {name}, 1 seed"),
            n => format!("learning curve: {name}, {n} seeds"),
        };
        let mut chart = ChartBuilder::on(&root)
            .caption(title, (FONT, 26))
            .margin(16)
            .x_label_area_size(48)
            .y_label_area_size(64)
            .build_cartesian_2d(0.0..x_max, 0.0..1.0)
            .map_err(drawing)?;
        chart
            .configure_mesh()
            .x_desc("samples (millions)")
            .y_desc("normalized test return (1 = max)")
            .label_style((FONT, 16))
            .axis_desc_style((FONT, 18))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(drawing)?;
        let outline: Vec<(f64, f64)> = band
            .iter()
            .map(|p| (p.x, p.max))
            .chain(band.iter().rev().map(|p| (p.x, p.min)))
            .collect();
        chart
            .draw_series(std::iter::once(Polygon::new(
                outline,
                MEDIAN.mix(0.18).filled(),
            )))
            .map_err(drawing)?
            .label("lowest to highest seed")
            .legend(|(x, y)| {
                Rectangle::new([(x, y - 6), (x + 20, y + 6)], MEDIAN.mix(0.18).filled())
            });
        for (k, s) in seeds.iter().enumerate() {
            let series = chart
                .draw_series(LineSeries::new(
                    s.points.iter().copied(),
                    SEED.stroke_width(1),
                ))
                .map_err(drawing)?;
            if k == 0 {
                let names: Vec<&str> = seeds.iter().map(|s| s.label.as_str()).collect();
                series
                    .label(format!("each seed ({})", names.join(", ")))
                    .legend(|(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], SEED.stroke_width(1))
                    });
            }
        }
        chart
            .draw_series(LineSeries::new(
                band.iter().map(|p| (p.x, p.median)),
                MEDIAN.stroke_width(3),
            ))
            .map_err(drawing)?
            .label("median over the seeds")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], MEDIAN.stroke_width(3)));
        if let Some(b) = bar {
            chart
                .draw_series(DashedLineSeries::new(
                    [(0.0, b), (x_max, b)],
                    10,
                    6,
                    BAR.stroke_width(2),
                ))
                .map_err(drawing)?
                .label(format!("bar: NR {b}"))
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BAR.stroke_width(2)));
        }
        legend(&mut chart, 16)?;
        root.present().map_err(drawing)?;
    }
    Ok((px, band))
}
