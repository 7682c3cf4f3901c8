//! A saved model on any recording (`handsync-tactile eval`): Table IV's metric, the absolute
//! angle between f_NN(ρ) and the labelled normal n̂ᴮ (Appendix C), per sample, summarised as
//! mean, sd, median and p90, and binned into a histogram (drawn as a PNG with the `plot`
//! feature). A user checks a sensor session with it before trusting the grasp planner (Eq. 15)
//! with its contact frames (Eq. 28).

use serde::{Deserialize, Serialize};

use crate::TactileError;
use crate::dataset::Sample;
use crate::network::NormalModel;
use crate::training::angle_errors;

/// Summary of a set of angle errors (degrees).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ErrorSummary {
    /// Number of errors.
    pub count: usize,
    /// Mean (degrees).
    pub mean: f64,
    /// Population standard deviation (as Table IV's ±).
    pub sd: f64,
    /// Median.
    pub median: f64,
    /// 90th percentile.
    pub p90: f64,
    /// Largest.
    pub max: f64,
}

/// The `q`-quantile (0 ≤ q ≤ 1) of ascending `sorted` values, linearly interpolated between
/// the order statistics at rank q·(n − 1) (NumPy's default, "type 7"). `None` when empty.
pub fn quantile(sorted: &[f64], q: f64) -> Option<f64> {
    let n = sorted.len();
    if n == 0 || !(0.0..=1.0).contains(&q) {
        return None;
    }
    let rank = q * (n - 1) as f64;
    let lo = rank.floor() as usize;
    let hi = (lo + 1).min(n - 1);
    let frac = rank - lo as f64;
    Some(sorted[lo] + frac * (sorted[hi] - sorted[lo]))
}

impl ErrorSummary {
    /// Summary of `errors`; an empty set or a non-finite or negative value is an error.
    pub fn of(errors: &[f64]) -> Result<ErrorSummary, TactileError> {
        if errors.is_empty() {
            return Err(TactileError::TooSmall(
                "no angle errors to summarise".into(),
            ));
        }
        if let Some((i, v)) = errors
            .iter()
            .enumerate()
            .find(|(_, v)| !v.is_finite() || **v < 0.0)
        {
            return Err(TactileError::Invalid(format!(
                "angle error {i} is {v}, not a finite non-negative angle"
            )));
        }
        let mut sorted = errors.to_vec();
        sorted.sort_by(f64::total_cmp);
        let n = sorted.len() as f64;
        let mean = sorted.iter().sum::<f64>() / n;
        let var = sorted.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / n;
        let q = |p| quantile(&sorted, p).unwrap_or(f64::NAN);
        Ok(ErrorSummary {
            count: sorted.len(),
            mean,
            sd: var.sqrt(),
            median: q(0.5),
            p90: q(0.9),
            max: sorted[sorted.len() - 1],
        })
    }
}

impl std::fmt::Display for ErrorSummary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "mean {:.3}°  sd {:.3}°  median {:.3}°  p90 {:.3}°  max {:.3}°  count {}",
            self.mean, self.sd, self.median, self.p90, self.max, self.count
        )
    }
}

/// Counts of angle errors in equal bins [k·w, (k+1)·w) from 0°, the last bin open-ended
/// (every value ≥ its lower edge, so outliers are counted, not dropped).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Histogram {
    /// Bin width w (degrees).
    pub bin_width: f64,
    /// Count per bin, from 0°.
    pub counts: Vec<u64>,
}

/// Bin widths [`Histogram::auto`] picks from (degrees).
const NICE_WIDTHS: [f64; 9] = [0.1, 0.2, 0.25, 0.5, 1.0, 2.0, 2.5, 5.0, 10.0];

impl Histogram {
    /// `bins` bins of `bin_width` degrees (the last one open-ended).
    pub fn of(values: &[f64], bin_width: f64, bins: usize) -> Result<Histogram, TactileError> {
        if !(bin_width.is_finite() && bin_width > 0.0) || bins == 0 {
            return Err(TactileError::Invalid(format!(
                "histogram needs a positive bin width and at least one bin (got {bin_width}, {bins})"
            )));
        }
        let mut counts = vec![0u64; bins];
        for &v in values {
            if !v.is_finite() || v < 0.0 {
                return Err(TactileError::Invalid(format!(
                    "{v} is not a finite non-negative angle"
                )));
            }
            let k = ((v / bin_width).floor() as usize).min(bins - 1);
            counts[k] += 1;
        }
        Ok(Histogram { bin_width, counts })
    }

    /// About `target` bins (at least 1) over [0, p99]: the smallest of 0.1, 0.2, 0.25, 0.5, 1,
    /// 2, 2.5, 5, 10° that needs no more than `target` bins to reach the 99th percentile, plus
    /// the open-ended last bin for the rest.
    pub fn auto(values: &[f64], target: usize) -> Result<Histogram, TactileError> {
        let mut sorted: Vec<f64> = values.to_vec();
        sorted.sort_by(f64::total_cmp);
        let top = quantile(&sorted, 0.99).unwrap_or(1.0).max(1e-9);
        let target = target.max(1);
        let width = NICE_WIDTHS
            .iter()
            .copied()
            .find(|w| (top / w).ceil() as usize <= target)
            .unwrap_or(NICE_WIDTHS[NICE_WIDTHS.len() - 1]);
        let bins = ((top / width).floor() as usize + 1).max(1);
        Histogram::of(values, width, bins)
    }

    /// Lower edge of bin `k` (degrees).
    pub fn lower_edge(&self, k: usize) -> f64 {
        k as f64 * self.bin_width
    }

    /// Errors counted.
    pub fn total(&self) -> u64 {
        self.counts.iter().sum()
    }
}

/// A model's errors on a recording.
#[derive(Debug, Clone, PartialEq)]
pub struct Evaluation {
    /// Per sample, in the recording's order (degrees).
    pub errors: Vec<f64>,
    /// Their summary.
    pub summary: ErrorSummary,
    /// Their histogram.
    pub histogram: Histogram,
}

/// Angle errors of `model` on `samples`, their summary and a histogram of about 40 bins.
pub fn evaluate(model: &dyn NormalModel, samples: &[Sample]) -> Result<Evaluation, TactileError> {
    if samples.is_empty() {
        return Err(TactileError::TooSmall("no samples to evaluate".into()));
    }
    let errors = angle_errors(model, samples)?;
    let summary = ErrorSummary::of(&errors)?;
    let histogram = Histogram::auto(&errors, 40)?;
    Ok(Evaluation {
        errors,
        summary,
        histogram,
    })
}

/// Draws `histogram` (with `summary`'s mean, median and p90 as vertical lines) into a PNG.
#[cfg(feature = "plot")]
pub fn write_histogram_png(
    histogram: &Histogram,
    summary: &ErrorSummary,
    title: &str,
    path: &std::path::Path,
) -> Result<(), TactileError> {
    use plotters::prelude::*;

    let e = |why: String| TactileError::Plot {
        path: path.display().to_string(),
        why,
    };
    let bins = histogram.counts.len();
    let x_max = histogram.lower_edge(bins);
    let y_max = histogram.counts.iter().copied().max().unwrap_or(1).max(1) as f64 * 1.1;
    let root = BitMapBackend::new(path, (900, 520)).into_drawing_area();
    root.fill(&WHITE).map_err(|x| e(x.to_string()))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 18))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(0f64..x_max, 0f64..y_max)
        .map_err(|x| e(x.to_string()))?;
    let last = bins - 1;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_desc(format!(
            "angle error (°), bins of {}°, the last one ≥ {}°",
            histogram.bin_width,
            histogram.lower_edge(last)
        ))
        .y_desc("samples")
        .y_label_formatter(&|v| format!("{v:.0}"))
        .draw()
        .map_err(|x| e(x.to_string()))?;
    let bar = RGBColor(31, 119, 180);
    chart
        .draw_series(histogram.counts.iter().enumerate().map(|(k, &c)| {
            let x0 = histogram.lower_edge(k);
            let x1 = x0 + histogram.bin_width * 0.92;
            Rectangle::new([(x0, 0.0), (x1, c as f64)], bar.filled())
        }))
        .map_err(|x| e(x.to_string()))?;
    let lines = [
        ("mean", summary.mean, RGBColor(214, 39, 40)),
        ("median", summary.median, RGBColor(44, 160, 44)),
        ("p90", summary.p90, RGBColor(255, 127, 14)),
    ];
    for (name, x, colour) in lines {
        let x = x.min(x_max);
        chart
            .draw_series(LineSeries::new(
                [(x, 0.0), (x, y_max)],
                colour.stroke_width(2),
            ))
            .map_err(|x| e(x.to_string()))?
            .label(format!("{name} {:.2}°", x))
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 18, y)], colour.stroke_width(2)));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(|x| e(x.to_string()))?;
    root.present().map_err(|x| e(x.to_string()))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_interpolate_like_numpy() {
        let v = [1.0, 2.0, 3.0, 4.0];
        assert_eq!(quantile(&v, 0.0), Some(1.0));
        assert_eq!(quantile(&v, 1.0), Some(4.0));
        assert_eq!(quantile(&v, 0.5), Some(2.5));
        // numpy.percentile([1,2,3,4], 90) = 3.7
        assert!((quantile(&v, 0.9).unwrap() - 3.7).abs() < 1e-12);
        assert_eq!(quantile(&[], 0.5), None);
        assert_eq!(quantile(&v, 1.5), None);
    }

    #[test]
    fn summary_of_known_values() {
        let s = ErrorSummary::of(&[4.0, 1.0, 3.0, 2.0]).unwrap();
        assert_eq!(s.count, 4);
        assert!((s.mean - 2.5).abs() < 1e-12);
        assert!((s.sd - 1.25f64.sqrt()).abs() < 1e-12);
        assert!((s.median - 2.5).abs() < 1e-12);
        assert!((s.p90 - 3.7).abs() < 1e-12);
        assert_eq!(s.max, 4.0);
        assert!(s.to_string().contains("mean 2.500°"));
    }

    #[test]
    fn summary_refuses_empty_and_non_finite() {
        assert!(matches!(
            ErrorSummary::of(&[]),
            Err(TactileError::TooSmall(_))
        ));
        assert!(ErrorSummary::of(&[1.0, f64::NAN]).is_err());
        assert!(ErrorSummary::of(&[-1.0]).is_err());
    }

    #[test]
    fn histogram_bins_and_open_last_bin() {
        let h = Histogram::of(&[0.0, 0.4, 0.5, 1.2, 7.0, 100.0], 0.5, 4).unwrap();
        assert_eq!(h.counts, vec![2, 1, 1, 2]);
        assert_eq!(h.total(), 6);
        assert_eq!(h.lower_edge(3), 1.5);
        assert!(Histogram::of(&[1.0], 0.0, 3).is_err());
        assert!(Histogram::of(&[1.0], 1.0, 0).is_err());
        assert!(Histogram::of(&[f64::NAN], 1.0, 3).is_err());
    }

    #[test]
    fn auto_histogram_covers_the_99th_percentile_in_nice_bins() {
        let v: Vec<f64> = (0..1000).map(|i| i as f64 * 0.01).collect(); // 0 … 9.99
        let h = Histogram::auto(&v, 40).unwrap();
        assert_eq!(h.bin_width, 0.25);
        assert_eq!(h.total(), 1000);
        assert!(h.counts.len() <= 41);
        assert!(h.lower_edge(h.counts.len()) > quantile(&v, 0.99).unwrap());
        // a single value still gives a histogram
        assert_eq!(Histogram::auto(&[0.0], 40).unwrap().total(), 1);
    }
}
