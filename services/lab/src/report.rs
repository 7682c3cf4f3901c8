//! The output folder of a run: `trials.csv`, `series.csv`, the figure, `report.md`.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::criteria::GraspCriteria;
use crate::error::LabError;
use crate::protocol::{Controller, Experiment, Protocol};
use crate::trial::TrialResult;
use crate::variation::{
    HAND_OVER_TOLERANCE_S, MASS_TOLERANCE, POSITION_TOLERANCE_M, ROTATION_TOLERANCE_DEG,
};
use crate::{csv, plots, tables};

/// How a run was made (printed in the report's head).
#[derive(Debug, Clone)]
pub struct RunInfo {
    /// The experiment run.
    pub experiment: Experiment,
    /// The controllers run, in order.
    pub controllers: Vec<Controller>,
    /// Successes wanted per cell.
    pub replicates: u32,
    /// Attempts per cell at most.
    pub max_attempts: u32,
    /// The sim's `--stepping`.
    pub stepping: String,
    /// The run's `--seed`.
    pub seed: u64,
    /// The schedule of every trial.
    pub protocol: Protocol,
    /// How the adaptive controller's gains start: "zero gains", "gains-left.json", with
    /// "warm start" when each trial carries on from its cell's previous one.
    pub adaptive_start: String,
    /// Cells run at once (`--jobs`), each on its own bus.
    pub jobs: usize,
    /// Wall-clock seconds of the whole run.
    pub wall_s: f64,
    /// Per controller, the wall-clock seconds its cells took, summed (with several jobs they
    /// overlap, so these add up to more than [`RunInfo::wall_s`]).
    pub cell_wall_s: Vec<(Controller, f64)>,
}

/// The files written.
#[derive(Debug, Clone)]
pub struct Written {
    /// `report.md`.
    pub report: PathBuf,
    /// The figure: Fig 12 or Fig 15.
    pub figure: PathBuf,
    /// `trials.csv`.
    pub trials: PathBuf,
}

/// "12.3 min (2 jobs); cells' time: adaptive 10.1 min, passive-ds 13.0 min".
pub fn wall_time(info: &RunInfo) -> String {
    let cells: Vec<String> = info
        .cell_wall_s
        .iter()
        .map(|(c, s)| format!("{} {:.1} min", c.name(), s / 60.0))
        .collect();
    format!(
        "{:.1} min{}; cells' time: {}",
        info.wall_s / 60.0,
        if info.jobs > 1 {
            format!(" ({} jobs at once)", info.jobs)
        } else {
            String::new()
        },
        cells.join(", ")
    )
}

/// The Markdown table of the experiment (Table I or II).
pub fn table(info: &RunInfo, trials: &[TrialResult]) -> String {
    match info.experiment {
        Experiment::WristRotation => tables::table1(trials, info.replicates, &info.controllers),
        Experiment::InHand => tables::table2(trials, info.replicates, &info.controllers),
    }
}

/// Writes every output of a run under `dir`.
pub fn write_all(dir: &Path, info: &RunInfo, trials: &[TrialResult]) -> Result<Written, LabError> {
    std::fs::create_dir_all(dir).map_err(LabError::io(dir))?;
    let trials_path = dir.join("trials.csv");
    csv::write(&trials_path, &csv::trials_csv(trials))?;
    csv::write(&dir.join("series.csv"), &csv::series_csv(trials))?;
    let (figure, fig_name) = match info.experiment {
        Experiment::WristRotation => (dir.join("fig12.png"), "fig12.png"),
        Experiment::InHand => (dir.join("fig15.png"), "fig15.png"),
    };
    match info.experiment {
        Experiment::WristRotation => plots::fig12(trials, &info.controllers, &figure)?,
        Experiment::InHand => plots::fig15(trials, &info.controllers, &figure)?,
    }
    let report = dir.join("report.md");
    csv::write(&report, &report_md(info, trials, fig_name))?;
    Ok(Written {
        report,
        figure,
        trials: trials_path,
    })
}

fn report_md(info: &RunInfo, trials: &[TrialResult], fig: &str) -> String {
    let p = &info.protocol;
    let mut out = String::new();
    let (title, what) = match info.experiment {
        Experiment::WristRotation => (
            "Table I / Fig 12: grasp adaptation during the wrist rotation",
            format!(
                "grasp, settle {:.1} s, 90° clockwise wrist rotation (minimum jerk, {:.1} s), hold {:.1} s",
                p.settle_s, p.rotation_s, p.hold_s
            ),
        ),
        Experiment::InHand => (
            "Table II / Fig 15: in-hand manipulation",
            format!(
                "grasp, settle {:.1} s, task goal (Eq. 17 attractors, object gain {:.1}/s), {:.1} s of manipulation, steady state = mean of the last {:.1} s",
                p.settle_s, p.object_gain, p.manipulate_s, p.steady_window_s
            ),
        ),
    };
    let c = match info.experiment {
        Experiment::WristRotation => GraspCriteria::wrist_rotation(),
        Experiment::InHand => GraspCriteria::in_hand(),
    };
    let _ = writeln!(out, "# {title}\n");
    let _ = writeln!(
        out,
        "`handsync lab {}`: {} successes wanted per cell, at most {} attempts, stepping {}, seed {}, adaptive gains from {}. Trial: {what}.\n",
        info.experiment,
        info.replicates,
        info.max_attempts,
        info.stepping,
        info.seed,
        info.adaptive_start
    );
    let _ = writeln!(
        out,
        "Success: ≥ {} fingertips on the object{} when the motion starts, never farther than {:.0} mm from there nor fewer than {} fingertips on it (or without the thumb) for more than {:.1} s, ≥ {} at the end{}.",
        c.grasped_contacts,
        if c.thumb_opposes {
            ", the thumb among them"
        } else {
            ""
        },
        c.drop_bound_m * 1e3,
        c.held_contacts,
        c.contact_loss_s,
        c.held_contacts,
        c.displacement_bound_m.map_or(String::new(), |b| format!(
            ", in-hand displacement below {:.0} mm",
            b * 1e3
        ))
    );
    let _ = writeln!(
        out,
        "Replicates vary the start position (±{:.0} mm per axis), orientation (±{:.0}° per axis), hand-over time (±{:.1} s), mass and inertia (±{:.0} %) and the sensor noise seed.\n",
        POSITION_TOLERANCE_M * 1e3,
        ROTATION_TOLERANCE_DEG,
        HAND_OVER_TOLERANCE_S,
        MASS_TOLERANCE * 100.0
    );
    if info.experiment == Experiment::InHand {
        let _ = writeln!(
            out,
            "Error = 100 (commanded − achieved) / commanded: positive short of the target. Translation along the palm's {} axis, rotations about its {} axis (x: the palm normal, y: across the fingers).\n",
            crate::protocol::palm_axis_name(&p.translation_axis),
            crate::protocol::palm_axis_name(&p.rotation_axis)
        );
    }
    out.push_str(&table(info, trials));
    let _ = writeln!(out, "\nWall time: {}.\n", wall_time(info));
    let _ = writeln!(out, "![{fig}]({fig})\n");
    let _ = writeln!(
        out,
        "Every trial: `trials.csv`; displacement and error samples: `series.csv`."
    );
    out
}
