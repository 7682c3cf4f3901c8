//! Fig 12 (box plot of the object's displacement in the hand over the wrist rotation) and
//! Fig 15 (mean tracking-error profile of the 30° rotation per object), with plotters.

use std::path::Path;

use plotters::prelude::*;

use crate::error::LabError;
use crate::protocol::{Controller, InHandTask};
use crate::stats::box_stats;
use crate::trial::{TrialResult, objects_in};

pub(crate) const COLOURS: [RGBColor; 5] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
];

pub(crate) fn plot_err(path: &Path) -> impl Fn(String) -> LabError + '_ {
    move |why| LabError::Plot {
        path: path.to_path_buf(),
        why,
    }
}

/// Fig 12: per object and controller, the box plot of every displacement sample (mm) of the
/// successful trials over the rotation and hold.
pub fn fig12(
    trials: &[TrialResult],
    controllers: &[Controller],
    path: &Path,
) -> Result<(), LabError> {
    let e = plot_err(path);
    let objects = objects_in(trials);
    let mut boxes = Vec::new();
    for (oi, o) in objects.iter().enumerate() {
        for (ci, c) in controllers.iter().enumerate() {
            let v: Vec<f64> = trials
                .iter()
                .filter(|t| t.object == *o && t.controller == *c && t.succeeded())
                .flat_map(|t| t.displacement.iter().map(|(_, d)| d * 1e3))
                .collect();
            if let Some(b) = box_stats(&v) {
                let x = oi as f64 + (ci as f64 + 0.5) / (controllers.len() as f64 + 0.5) - 0.35;
                boxes.push((x, ci, b));
            }
        }
    }
    let top = boxes.iter().map(|(_, _, b)| b.max).fold(1.0_f64, f64::max) * 1.1;
    let root = BitMapBackend::new(path, (900, 520)).into_drawing_area();
    root.fill(&WHITE).map_err(|x| e(x.to_string()))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            "Fig 12: object displacement in the hand during the 90° wrist rotation",
            ("sans-serif", 20),
        )
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(-0.5f64..(objects.len() as f64 - 0.5), 0f64..top)
        .map_err(|x| e(x.to_string()))?;
    let labels: Vec<&str> = objects.iter().map(|o| o.label()).collect();
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(objects.len().max(1))
        .x_label_formatter(&|x| {
            let i = x.round();
            if (x - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < labels.len() {
                labels[i as usize].to_string()
            } else {
                String::new()
            }
        })
        .y_desc("displacement from the reference (mm)")
        .draw()
        .map_err(|x| e(x.to_string()))?;
    let w = 0.12;
    for (x, ci, b) in &boxes {
        let col = COLOURS[ci % COLOURS.len()];
        chart
            .draw_series([Rectangle::new(
                [(x - w, b.q1), (x + w, b.q3)],
                col.mix(0.35).filled(),
            )])
            .map_err(|x| e(x.to_string()))?;
        chart
            .draw_series([Rectangle::new(
                [(x - w, b.q1), (x + w, b.q3)],
                col.stroke_width(2),
            )])
            .map_err(|x| e(x.to_string()))?;
        for seg in [
            vec![(x - w, b.median), (x + w, b.median)],
            vec![(*x, b.q3), (*x, b.upper_whisker)],
            vec![(*x, b.q1), (*x, b.lower_whisker)],
            vec![
                (x - w / 2.0, b.upper_whisker),
                (x + w / 2.0, b.upper_whisker),
            ],
            vec![
                (x - w / 2.0, b.lower_whisker),
                (x + w / 2.0, b.lower_whisker),
            ],
        ] {
            chart
                .draw_series(LineSeries::new(seg, col.stroke_width(2)))
                .map_err(|x| e(x.to_string()))?;
        }
    }
    for (ci, c) in controllers.iter().enumerate() {
        let col = COLOURS[ci % COLOURS.len()];
        chart
            .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())
            .map_err(|x| e(x.to_string()))?
            .label(c.name())
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 12, y + 5)], col.filled()));
    }
    chart
        .configure_series_labels()
        .border_style(BLACK)
        .background_style(WHITE.mix(0.9))
        .draw()
        .map_err(|x| e(x.to_string()))?;
    root.present().map_err(|x| e(x.to_string()))
}

/// The mean of the successful trials' profiles on a common time grid (step `dt`), up to the
/// shortest trial.
pub fn mean_profile(profiles: &[&[(f64, f64)]], dt: f64) -> Vec<(f64, f64)> {
    let end = profiles
        .iter()
        .filter_map(|p| p.last().map(|l| l.0))
        .fold(f64::INFINITY, f64::min);
    if profiles.is_empty() || !end.is_finite() {
        return vec![];
    }
    let mut out = Vec::new();
    let mut t = 0.0;
    while t <= end + 1e-9 {
        let vals: Vec<f64> = profiles.iter().filter_map(|p| interpolate(p, t)).collect();
        if !vals.is_empty() {
            out.push((t, vals.iter().sum::<f64>() / vals.len() as f64));
        }
        t += dt;
    }
    out
}

fn interpolate(p: &[(f64, f64)], t: f64) -> Option<f64> {
    let i = p.partition_point(|(s, _)| *s < t);
    match (i.checked_sub(1).and_then(|j| p.get(j)), p.get(i)) {
        (Some(a), Some(b)) if b.0 > a.0 => Some(a.1 + (b.1 - a.1) * (t - a.0) / (b.0 - a.0)),
        (_, Some(b)) => Some(b.1),
        (Some(a), None) => Some(a.1),
        _ => None,
    }
}

/// Fig 15: the mean tracking error (% of 30°) of the successful 30° rotations, per object
/// (solid: the first controller, dashed-lighter: the others).
pub fn fig15(
    trials: &[TrialResult],
    controllers: &[Controller],
    path: &Path,
) -> Result<(), LabError> {
    let e = plot_err(path);
    let objects = objects_in(trials);
    let mut curves = Vec::new();
    for (oi, o) in objects.iter().enumerate() {
        for (ci, c) in controllers.iter().enumerate() {
            let ps: Vec<&[(f64, f64)]> = trials
                .iter()
                .filter(|t| {
                    t.object == *o
                        && t.controller == *c
                        && t.task == Some(InHandTask::Rotate30)
                        && t.succeeded()
                })
                .map(|t| t.error_profile.as_slice())
                .collect();
            let m = mean_profile(&ps, 0.02);
            if !m.is_empty() {
                curves.push((
                    oi,
                    ci,
                    format!("{} ({}, n = {})", o.label(), c.name(), ps.len()),
                    m,
                ));
            }
        }
    }
    let t_end = curves
        .iter()
        .filter_map(|c| c.3.last().map(|l| l.0))
        .fold(0.5_f64, f64::max);
    let (lo, hi) = curves
        .iter()
        .flat_map(|c| c.3.iter().map(|p| p.1))
        .fold((0.0_f64, 100.0_f64), |(l, h), v| (l.min(v), h.max(v)));
    let root = BitMapBackend::new(path, (900, 520)).into_drawing_area();
    root.fill(&WHITE).map_err(|x| e(x.to_string()))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            "Fig 15: mean tracking error of the 30° in-hand rotation",
            ("sans-serif", 20),
        )
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(0f64..t_end, (lo - 5.0)..(hi + 5.0))
        .map_err(|x| e(x.to_string()))?;
    chart
        .configure_mesh()
        .x_desc("time since the task goal (s)")
        .y_desc("error (% of 30°)")
        .draw()
        .map_err(|x| e(x.to_string()))?;
    for (oi, ci, label, m) in curves {
        let col = COLOURS[oi % COLOURS.len()];
        let style = if ci == 0 {
            col.stroke_width(2)
        } else {
            col.mix(0.5).stroke_width(1)
        };
        chart
            .draw_series(LineSeries::new(m, style))
            .map_err(|x| e(x.to_string()))?
            .label(label)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], style));
    }
    chart
        .configure_series_labels()
        .border_style(BLACK)
        .background_style(WHITE.mix(0.9))
        .draw()
        .map_err(|x| e(x.to_string()))?;
    root.present().map_err(|x| e(x.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_mean_profile_interpolates_on_the_grid() {
        let a = [(0.0, 100.0), (1.0, 0.0)];
        let b = [(0.0, 100.0), (0.5, 50.0), (2.0, 50.0)];
        let m = mean_profile(&[&a, &b], 0.5);
        assert_eq!(m.len(), 3, "up to the shortest: {m:?}");
        assert!((m[1].1 - 50.0).abs() < 1e-9);
        assert!((m[2].1 - 25.0).abs() < 1e-9);
    }
}
