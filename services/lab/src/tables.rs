//! Table I and Table II as Markdown, ours (per controller) beside the paper's.

use std::collections::BTreeMap;

use crate::paper::{self, PAPER_REPLICATES};
use crate::protocol::{Controller, InHandTask, LabObject};
use crate::stats::{box_stats, mean_sd};
use crate::trial::{TrialResult, objects_in};

/// The trials of one object (and task) with one controller, summarised.
#[derive(Debug, Clone, PartialEq)]
pub struct CellSummary {
    /// Trials run.
    pub attempts: u32,
    /// Trials that succeeded.
    pub successes: u32,
    /// Steady-state tracking error of the successful trials (%): mean, sd.
    pub error: Option<(f64, f64)>,
    /// Median and largest in-hand displacement of the successful trials' maxima (m).
    pub displacement_median: Option<f64>,
    /// Largest of the successful trials' maximum in-hand displacements (m).
    pub displacement_max: Option<f64>,
    /// Verdict kinds of the failures, counted.
    pub failures: BTreeMap<&'static str, u32>,
}

type Key = (LabObject, Option<InHandTask>, Controller);

/// Groups trials by object, task and controller.
pub fn summarise(trials: &[TrialResult]) -> BTreeMap<Key, CellSummary> {
    let mut groups: BTreeMap<Key, Vec<&TrialResult>> = BTreeMap::new();
    for t in trials {
        groups
            .entry((t.object, t.task, t.controller))
            .or_default()
            .push(t);
    }
    groups
        .into_iter()
        .map(|(k, ts)| {
            let ok: Vec<&&TrialResult> = ts.iter().filter(|t| t.succeeded()).collect();
            let errors: Vec<f64> = ok.iter().map(|t| t.tracking_error_pct).collect();
            let disp: Vec<f64> = ok.iter().map(|t| t.max_displacement).collect();
            let mut failures = BTreeMap::new();
            for t in ts.iter().filter(|t| !t.succeeded()) {
                *failures.entry(t.verdict.kind()).or_insert(0) += 1;
            }
            let b = box_stats(&disp);
            (
                k,
                CellSummary {
                    attempts: ts.len() as u32,
                    successes: ok.len() as u32,
                    error: mean_sd(&errors),
                    displacement_median: b.map(|b| b.median),
                    displacement_max: b.map(|b| b.max),
                    failures,
                },
            )
        })
        .collect()
}

/// "12" when the replicates were reached in 12 attempts, "≥ 15 (7 of 10)" when they were not.
pub fn attempts_cell(s: &CellSummary, replicates: u32) -> String {
    if s.successes >= replicates {
        s.attempts.to_string()
    } else {
        format!("≥ {} ({} of {replicates})", s.attempts, s.successes)
    }
}

fn failures_cell(s: &CellSummary) -> String {
    if s.failures.is_empty() {
        return "—".into();
    }
    s.failures
        .iter()
        .map(|(k, n)| format!("{n} {k}"))
        .collect::<Vec<_>>()
        .join(", ")
}

fn mm(v: Option<f64>) -> String {
    v.map_or("—".into(), |v| format!("{:.1}", v * 1e3))
}

fn pct(e: Option<(f64, f64)>) -> String {
    e.map_or("—".into(), |(m, sd)| format!("{m:.1} ± {sd:.1}"))
}

/// Table I: attempts per `replicates` successes per object, per controller, and the paper's
/// (for 10), with the in-hand displacement of the successful trials.
pub fn table1(trials: &[TrialResult], replicates: u32, controllers: &[Controller]) -> String {
    let sums = summarise(trials);
    let objects = objects_in(trials);
    let mut out = format!(
        "| object | controller | attempts for {replicates} successes | paper (for {PAPER_REPLICATES}) | median / max displacement (mm) | failures |\n|---|---|---:|---:|---:|---|\n"
    );
    for o in objects {
        for c in controllers {
            let Some(s) = sums.get(&(o, None, *c)) else {
                continue;
            };
            out.push_str(&format!(
                "| {} | {} | {} | {} | {} / {} | {} |\n",
                o.label(),
                c.name(),
                attempts_cell(s, replicates),
                paper::table1_attempts(o).map_or("—".into(), |a| a.to_string()),
                mm(s.displacement_median),
                mm(s.displacement_max),
                failures_cell(s),
            ));
        }
    }
    out
}

/// Table II: per task and object, the steady-state error (% of the commanded motion, mean ±
/// sd over the successful trials) and attempts, per controller, beside the paper's.
pub fn table2(trials: &[TrialResult], replicates: u32, controllers: &[Controller]) -> String {
    let sums = summarise(trials);
    let mut cells: Vec<(InHandTask, LabObject)> = trials
        .iter()
        .filter_map(|t| t.task.map(|k| (k, t.object)))
        .collect();
    cells.sort();
    cells.dedup();
    let mut out = format!(
        "| task | object | controller | error (%) | paper error (%) | attempts for {replicates} | paper attempts (for {PAPER_REPLICATES}) | failures |\n|---|---|---|---:|---:|---:|---:|---|\n"
    );
    for (task, o) in cells {
        let p = paper::table2(task, o);
        for c in controllers {
            let Some(s) = sums.get(&(o, Some(task), *c)) else {
                continue;
            };
            out.push_str(&format!(
                "| {} | {} | {} | {} | {} | {} | {} | {} |\n",
                task.label(),
                o.label(),
                c.name(),
                pct(s.error),
                p.map_or("—".into(), |p| format!(
                    "{:.1} ± {:.1}",
                    p.error_mean, p.error_sd
                )),
                attempts_cell(s, replicates),
                p.map_or("—".into(), |p| p.attempts.to_string()),
                failures_cell(s),
            ));
        }
    }
    out
}
