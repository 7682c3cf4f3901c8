//! One cell of a run: an object (and in-hand task) with one controller, its attempts in order
//! until the replicates succeeded or the attempts ran out, on one bus of the run.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use handsync_bus::Node;
use handsync_proto::v1 as pb;

use super::binaries::Binaries;
use super::progress::Progress;
use super::runner::LabOptions;
use super::trial_run::{Outputs, TrialSpec, run_trial};
use crate::criteria::Verdict;
use crate::protocol::{Controller, InHandTask, LabObject};
use crate::trial::TrialResult;
use crate::variation::Variation;

/// A cell: what its trials run, and its place in the run's order (the order of the results).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Cell {
    /// The low-level controller.
    pub controller: Controller,
    /// The object.
    pub object: LabObject,
    /// The in-hand task (`None` for the wrist rotation).
    pub task: Option<InHandTask>,
    /// 0-based place in the run: controllers, then objects, then tasks.
    pub order: usize,
}

impl Cell {
    /// Every cell of a run, in order: each controller's objects, each object's tasks.
    pub fn all(
        controllers: &[Controller],
        objects: &[LabObject],
        tasks: &[Option<InHandTask>],
    ) -> Vec<Cell> {
        let mut cells = Vec::new();
        for &controller in controllers {
            for &object in objects {
                for &task in tasks {
                    cells.push(Cell {
                        controller,
                        object,
                        task,
                        order: cells.len(),
                    });
                }
            }
        }
        cells
    }

    /// `adaptive cuboid rotate-30deg`.
    pub fn name(&self) -> String {
        format!(
            "{} {}{}",
            self.controller.name(),
            self.object.scene(),
            self.task
                .map_or(String::new(), |t| format!(" {}", t.name()))
        )
    }

    /// The file of the cell's warm-start gains under the run's output folder.
    fn gains_file(&self, out: &Path) -> PathBuf {
        out.join("gains").join(format!(
            "{}{}.json",
            self.object.scene(),
            self.task
                .map_or(String::new(), |t| format!("-{}", t.name()))
        ))
    }
}

/// One bus of the run: the runner's node, what it publishes, and the rendezvous its trials'
/// services connect to.
pub struct LabBus {
    /// The runner's node on this bus.
    pub node: Node,
    /// The wrist profile and task goal publishers.
    pub outputs: Outputs,
    /// The endpoint the services connect to.
    pub rendezvous: String,
}

/// What a cell's trials share with the rest of the run.
pub struct CellContext<'a> {
    /// The run's options.
    pub opts: &'a LabOptions,
    /// The service binaries.
    pub bins: &'a Binaries,
    /// Service logs.
    pub logs: &'a Path,
    /// MCAP recordings (`--record`).
    pub mcap: &'a Path,
    /// Set by Ctrl-C or SIGTERM.
    pub interrupted: &'a AtomicBool,
    /// The progress bar.
    pub progress: &'a Progress,
    /// Successes so far over the whole run (the bar's count).
    pub done: &'a std::sync::atomic::AtomicU32,
    /// The lab status the monitor shows.
    pub status: &'a tokio::sync::mpsc::Sender<pb::LabStatus>,
}

/// The initial gains of an adaptive trial and where it keeps its final ones (`--warm-start`).
fn gains_of(spec: TrialSpec, opts: &LabOptions, cell: &Path) -> TrialSpec {
    if spec.controller != Controller::Adaptive {
        return spec;
    }
    let (initial_gains, keep_gains) = if opts.warm_start {
        let initial = if cell.exists() {
            Some(cell.to_path_buf())
        } else {
            opts.initial_gains.clone()
        };
        (initial, Some(cell.to_path_buf()))
    } else {
        (opts.initial_gains.clone(), None)
    };
    TrialSpec {
        initial_gains,
        keep_gains,
        ..spec
    }
}

fn status(
    opts: &LabOptions,
    cell: &Cell,
    attempt: u32,
    successes: u32,
    phase: &str,
    verdict: &str,
) -> pb::LabStatus {
    pb::LabStatus {
        header: None,
        experiment: opts.experiment.name().into(),
        object: cell.object.scene().into(),
        task: cell.task.map_or(String::new(), |t| t.name().into()),
        controller: cell.controller.name().into(),
        attempt,
        successes,
        replicates: opts.replicates,
        max_attempts: opts.max_attempts,
        phase: phase.into(),
        verdict: verdict.into(),
    }
}

/// Runs `cell`'s attempts on `bus`; returns its trials in the order run and the wall-clock
/// seconds they took. `job` names the bus in the progress lines when the run has several.
pub async fn run_cell(
    ctx: &CellContext<'_>,
    bus: &LabBus,
    cell: Cell,
    job: Option<usize>,
) -> (Vec<TrialResult>, f64) {
    let opts = ctx.opts;
    let started = Instant::now();
    let cell_gains = cell.gains_file(&opts.out);
    // A warm start begins at the run's initial guess, not at an earlier run's.
    let _ = std::fs::remove_file(&cell_gains);
    let mut trials = Vec::new();
    let mut successes = 0;
    let mut attempt = 0;
    let tag = job.map_or(String::new(), |j| format!("[job {j}] "));
    while successes < opts.replicates
        && attempt < opts.max_attempts
        && !ctx.interrupted.load(Ordering::Relaxed)
    {
        attempt += 1;
        let spec = TrialSpec {
            experiment: opts.experiment,
            object: cell.object,
            task: cell.task,
            controller: cell.controller,
            attempt,
            variation: Variation::draw(
                opts.seed,
                opts.experiment,
                cell.object,
                cell.task,
                attempt,
                &opts.protocol,
            ),
            protocol: opts.protocol,
            stepping: opts.stepping,
            record: None,
            initial_gains: None,
            keep_gains: None,
        };
        let spec = gains_of(spec, opts, &cell_gains);
        let spec = TrialSpec {
            record: opts
                .record
                .then(|| ctx.mcap.join(format!("{}.mcap", spec.slug()))),
            ..spec
        };
        let what = format!(
            "{tag}{} attempt {attempt} ({successes}/{} held)",
            cell.name(),
            opts.replicates
        );
        let mut last_status = Instant::now() - Duration::from_secs(5);
        let result = run_trial(
            &bus.node,
            &bus.outputs,
            &bus.rendezvous,
            ctx.bins,
            &spec,
            ctx.logs,
            ctx.interrupted,
            |phase| {
                ctx.progress.draw(
                    ctx.done.load(Ordering::Relaxed),
                    &format!("{what} · {phase}"),
                );
                if last_status.elapsed() > Duration::from_millis(200) {
                    last_status = Instant::now();
                    let m = status(opts, &cell, attempt, successes, phase, "");
                    let _ = ctx.status.try_send(m);
                }
            },
        )
        .await;
        let result = match result {
            Ok(r) => r,
            Err(e) => {
                ctx.progress
                    .line(&format!("{what}: trial failed to run: {e}"));
                spec.unmeasured(Verdict::Aborted { why: e.to_string() })
            }
        };
        if result.succeeded() {
            successes += 1;
            ctx.done.fetch_add(1, Ordering::Relaxed);
        }
        ctx.progress.line(&format!(
            "{what}: {} (max displacement {:.1} mm{}, {:.1} s)",
            result.verdict,
            result.max_displacement * 1e3,
            if result.tracking_error_pct.is_finite() {
                format!(", error {:.1} %", result.tracking_error_pct)
            } else {
                String::new()
            },
            result.wall_s
        ));
        let _ = ctx
            .status
            .send(status(
                opts,
                &cell,
                attempt,
                successes,
                "judged",
                &result.verdict.to_string(),
            ))
            .await;
        trials.push(result);
    }
    (trials, started.elapsed().as_secs_f64())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cells_come_in_the_runs_order() {
        let cells = Cell::all(
            &[Controller::Adaptive, Controller::PassiveDs],
            &[LabObject::Cuboid, LabObject::Ring],
            &[Some(InHandTask::Translate20mm), Some(InHandTask::Rotate30)],
        );
        assert_eq!(cells.len(), 8);
        assert!(cells.iter().enumerate().all(|(i, c)| c.order == i));
        assert_eq!(cells[0].name(), "adaptive cuboid translate-20mm");
        assert_eq!(cells[3].name(), "adaptive ring rotate-30deg");
        assert_eq!(cells[4].controller, Controller::PassiveDs);
    }
}
