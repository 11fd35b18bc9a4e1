//! The seeds' band of a learning curve: at every sample count where all seeds have been
//! tested, the lowest, median and highest test NR over the seeds (each seed's curve
//! interpolated linearly between its own tests).

/// One point of the band.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BandPoint {
    /// Samples (millions).
    pub x: f64,
    pub min: f64,
    pub median: f64,
    pub max: f64,
}

/// The band over `curves`, each a seed's (samples, NR) points in ascending samples. It spans
/// the samples every curve covers (from the latest first test to the earliest last one) at
/// every curve's own test points in that span; empty when the curves share no span or one
/// of them is empty.
pub fn band(curves: &[Vec<(f64, f64)>]) -> Vec<BandPoint> {
    if curves.is_empty() || curves.iter().any(Vec::is_empty) {
        return Vec::new();
    }
    let first = curves.iter().map(|c| c[0].0).fold(f64::MIN, f64::max);
    let last = curves
        .iter()
        .map(|c| c[c.len() - 1].0)
        .fold(f64::MAX, f64::min);
    let mut xs: Vec<f64> = curves
        .iter()
        .flatten()
        .map(|p| p.0)
        .filter(|&x| x >= first && x <= last)
        .collect();
    xs.sort_by(f64::total_cmp);
    xs.dedup();
    xs.into_iter()
        .map(|x| {
            let mut ys: Vec<f64> = curves.iter().map(|c| at(c, x)).collect();
            ys.sort_by(f64::total_cmp);
            let n = ys.len();
            let median = if n % 2 == 1 {
                ys[n / 2]
            } else {
                0.5 * (ys[n / 2 - 1] + ys[n / 2])
            };
            BandPoint {
                x,
                min: ys[0],
                median,
                max: ys[n - 1],
            }
        })
        .collect()
}

/// The curve's value at `x` (inside its span), linear between its points.
fn at(curve: &[(f64, f64)], x: f64) -> f64 {
    let k = curve.partition_point(|p| p.0 < x);
    if k == 0 {
        return curve[0].1;
    }
    if k == curve.len() {
        return curve[k - 1].1;
    }
    let (x0, y0) = curve[k - 1];
    let (x1, y1) = curve[k];
    if x1 <= x0 {
        return y1;
    }
    y0 + (y1 - y0) * (x - x0) / (x1 - x0)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(x: f64, min: f64, median: f64, max: f64) -> BandPoint {
        BandPoint {
            x,
            min,
            median,
            max,
        }
    }

    #[test]
    fn two_seeds_interpolate_and_average_at_the_median() {
        // Worked by hand: seed a rises 0 -> 1 over 0..2 M (0.5 at 1 M); seed b is flat at
        // 0.5 to 3 M. The span is 0..2 M (a's last test); 3 M is past it.
        let a = vec![(0.0, 0.0), (2.0, 1.0)];
        let b = vec![(0.0, 0.5), (1.0, 0.5), (3.0, 0.5)];
        assert_eq!(
            band(&[a, b]),
            vec![
                p(0.0, 0.0, 0.25, 0.5),
                p(1.0, 0.5, 0.5, 0.5),
                p(2.0, 0.5, 0.75, 1.0)
            ]
        );
    }

    #[test]
    fn three_seeds_take_the_middle_one() {
        // The span starts at the latest first test (c's, 1 M): c at 1 M is 0.3; a is 0.1
        // (its only point before 2 M is 0 at 0: 0.1 at 1 M on its way to 0.2); b is 0.9.
        let a = vec![(0.0, 0.0), (2.0, 0.2)];
        let b = vec![(0.0, 0.9), (2.0, 0.9)];
        let c = vec![(1.0, 0.3), (2.0, 0.4)];
        let got = band(&[a, b, c]);
        assert_eq!(got.len(), 2);
        assert_eq!(got[0].x, 1.0);
        assert!((got[0].min - 0.1).abs() < 1e-12);
        assert_eq!((got[0].median, got[0].max), (0.3, 0.9));
        assert_eq!(got[1], p(2.0, 0.2, 0.4, 0.9));
    }

    #[test]
    fn no_band_without_a_shared_span() {
        assert!(band(&[vec![(0.0, 0.1)], vec![]]).is_empty());
        assert!(band(&[vec![(0.0, 0.1), (1.0, 0.2)], vec![(2.0, 0.3), (3.0, 0.4)]]).is_empty());
        assert_eq!(band(&[vec![(1.0, 0.7)]]), vec![p(1.0, 0.7, 0.7, 0.7)]);
    }
}
