//! Every trial as one CSV row (`trials.csv`), and the samples behind the figures.

use std::fmt::Write as _;
use std::path::Path;

use crate::error::LabError;
use crate::trial::TrialResult;

/// The header row of `trials.csv`, one column per [`TrialResult`] field and variation.
pub const HEADER: &str = "experiment,object,task,controller,attempt,verdict,success,detail,max_displacement_mm,final_displacement_mm,tracking_error_pct,force_closure_plans,dropped_messages,wall_s,offset_x_mm,offset_y_mm,offset_z_mm,rot_x_deg,rot_y_deg,rot_z_deg,release_after_s,mass_scale,sim_seed";

/// The CSV text of `trials` (header first).
pub fn trials_csv(trials: &[TrialResult]) -> String {
    let mut out = String::from(HEADER);
    out.push('\n');
    for t in trials {
        let v = &t.variation;
        let detail = t.verdict.to_string().replace([',', '"', '\n'], ";");
        let _ = writeln!(
            out,
            "{},{},{},{},{},{},{},{},{:.3},{:.3},{:.3},{},{},{:.2},{:.3},{:.3},{:.3},{:.3},{:.3},{:.3},{:.3},{:.4},{}",
            t.experiment.name(),
            t.object.scene(),
            t.task.map_or("", |k| k.name()),
            t.controller.name(),
            t.attempt,
            t.verdict.kind(),
            t.succeeded(),
            detail,
            t.max_displacement * 1e3,
            t.final_displacement * 1e3,
            t.tracking_error_pct,
            t.force_closure_plans,
            t.dropped_messages,
            t.wall_s,
            v.position_offset[0] * 1e3,
            v.position_offset[1] * 1e3,
            v.position_offset[2] * 1e3,
            v.rotation_deg[0],
            v.rotation_deg[1],
            v.rotation_deg[2],
            v.release_after,
            v.mass_scale,
            v.sim_seed,
        );
    }
    out
}

/// The per-sample series of every trial: displacement (mm) and, in hand, the error (%).
pub fn series_csv(trials: &[TrialResult]) -> String {
    let mut out = String::from("object,task,controller,attempt,success,series,t_s,value\n");
    for t in trials {
        let head = format!(
            "{},{},{},{},{}",
            t.object.scene(),
            t.task.map_or("", |k| k.name()),
            t.controller.name(),
            t.attempt,
            t.succeeded()
        );
        for (s, v) in &t.displacement {
            let _ = writeln!(out, "{head},displacement_mm,{s:.4},{:.4}", v * 1e3);
        }
        for (s, v) in &t.error_profile {
            let _ = writeln!(out, "{head},error_pct,{s:.4},{v:.4}");
        }
    }
    out
}

/// Writes `text` to `path`, creating its folder.
pub fn write(path: &Path, text: &str) -> Result<(), LabError> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).map_err(LabError::io(dir))?;
    }
    std::fs::write(path, text).map_err(LabError::io(path))
}
