//! Fig. 17 for one trial: the object's roll about the plan's axis and each finger's role ℓ over
//! time (ℓ = 1 while the goal names the finger contributing, 0 while it is detached).

use std::path::Path;

use plotters::prelude::*;

use crate::error::LabError;
use crate::plots::{COLOURS, plot_err};

/// Draws `series` ((t, roll rad, fingertips in contact); NaN rolls are skipped) above the
/// fingers' roles, `roles` ((t, contributing per finger, model order) each time a goal changed
/// them; every finger contributes before the first), into a PNG at `path`.
pub fn roll_and_roles(
    series: &[(f64, f64, u8)],
    roles: &[(f64, [bool; 4])],
    title: &str,
    path: &Path,
) -> Result<(), LabError> {
    let e = plot_err(path);
    let finite: Vec<(f64, f64)> = series
        .iter()
        .filter(|(t, r, _)| t.is_finite() && r.is_finite())
        .map(|(t, r, _)| (*t, r.to_degrees()))
        .collect();
    let (Some(first), Some(last)) = (finite.first(), finite.last()) else {
        return Err(e("no finite roll samples to draw".into()));
    };
    let (t0, t1) = (first.0, last.0.max(first.0 + 1e-3));
    let (lo, hi) = finite.iter().fold((0.0_f64, 0.0_f64), |(lo, hi), (_, r)| {
        (lo.min(*r), hi.max(*r))
    });
    let root = BitMapBackend::new(path, (900, 560)).into_drawing_area();
    root.fill(&WHITE).map_err(|x| e(x.to_string()))?;
    let (upper, lower) = root.split_vertically(330);
    let mut chart = ChartBuilder::on(&upper)
        .caption(title, ("sans-serif", 18))
        .margin(10)
        .x_label_area_size(30)
        .y_label_area_size(60)
        .build_cartesian_2d(t0..t1, (lo - 2.0)..(hi + 2.0))
        .map_err(|x| e(x.to_string()))?;
    chart
        .configure_mesh()
        .y_desc("roll (°)")
        .draw()
        .map_err(|x| e(x.to_string()))?;
    chart
        .draw_series(LineSeries::new(
            finite.iter().copied(),
            COLOURS[0].stroke_width(2),
        ))
        .map_err(|x| e(x.to_string()))?;
    let mut chart = ChartBuilder::on(&lower)
        .margin(10)
        .x_label_area_size(30)
        .y_label_area_size(60)
        .build_cartesian_2d(t0..t1, -0.5f64..3.5)
        .map_err(|x| e(x.to_string()))?;
    chart
        .configure_mesh()
        .disable_y_mesh()
        .y_labels(4)
        .y_label_formatter(&|y| {
            let i = y.round();
            if (y - i).abs() < 1e-6 && (0.0..4.0).contains(&i) {
                handsync_hand::Finger::ALL[i as usize].name().to_string()
            } else {
                String::new()
            }
        })
        .x_desc("simulated time (s); bars: ℓ = 1 (contributing)")
        .draw()
        .map_err(|x| e(x.to_string()))?;
    let mut changes = vec![(t0, [true; 4])];
    changes.extend(roles.iter().filter(|(t, _)| *t >= t0 && *t <= t1).copied());
    for (k, (from, on)) in changes.iter().enumerate() {
        let to = changes.get(k + 1).map_or(t1, |c| c.0);
        for (i, contributing) in on.iter().enumerate() {
            if *contributing && to > *from {
                let y = i as f64;
                chart
                    .draw_series([Rectangle::new(
                        [(*from, y - 0.3), (to, y + 0.3)],
                        COLOURS[(i + 1) % COLOURS.len()].filled(),
                    )])
                    .map_err(|x| e(x.to_string()))?;
            }
        }
    }
    root.present().map_err(|x| e(x.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_trial_is_drawn_and_an_empty_one_refused() {
        let dir = std::env::temp_dir().join(format!("handsync-fig17-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("roles.png");
        let series: Vec<_> = (0..200)
            .map(|k| (k as f64 * 0.05, -(k as f64 * 0.002), 4))
            .chain([(10.0, f64::NAN, 2)])
            .collect();
        let roles = [(2.0, [true, true, true, false]), (4.0, [true; 4])];
        roll_and_roles(&series, &roles, "one trial", &path).unwrap();
        let png = std::fs::read(&path).unwrap();
        assert_eq!(&png[1..4], b"PNG");
        assert!(roll_and_roles(&[(0.0, f64::NAN, 0)], &roles, "none", &path).is_err());
        std::fs::remove_dir_all(&dir).ok();
    }
}
