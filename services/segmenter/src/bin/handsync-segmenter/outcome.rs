//! From the best trial to what a user sees: number of states, Hamming error, roles, the plan
//! (library `TaskPlan` persisted as JSON, `handsync.v1.TaskPlan` on the wire).

use handsync_proto::v1 as pb;
use handsync_segmenter::{
    EmissionModel, FINGERS, FingerRole, JobOutcome, TaskPlan, TrialResult, build_plan,
    hamming_error, segment_sequences,
};

use crate::wire::JobInput;

/// Builds the outcome from every trial's result (any order).
pub fn outcome_of_trials(
    job_id: &str,
    input: &JobInput,
    mut results: Vec<TrialResult>,
) -> Result<JobOutcome, String> {
    results.sort_by_key(|r| r.trial);
    let trials = results
        .iter()
        .map(|r| (r.trial, r.joint_log_likelihood, r.states_used))
        .collect();
    let best = handsync_segmenter::select_best(results).ok_or("no trial finished")?;
    outcome(job_id, input, best, trials)
}

/// Builds the outcome from the best trial and the summary of every trial.
pub fn outcome(
    job_id: &str,
    input: &JobInput,
    best: TrialResult,
    trials: Vec<(u32, f64, usize)>,
) -> Result<JobOutcome, String> {
    let rates: Option<Vec<f64>> = input
        .processed
        .as_ref()
        .map(|p| p.iter().map(|d| d.rate_hz).collect());
    let (_, kept) = segment_sequences(
        &best.state_sequences,
        rates.as_deref(),
        &input.settings.plan,
    );
    let plan = match &input.processed {
        Some(p) => Some(
            build_plan(p, &best.state_sequences, &input.settings.plan)
                .map_err(|e| e.to_string())?,
        ),
        None => None,
    };
    let hamming = input
        .labels
        .as_ref()
        .and_then(|t| hamming_error(&best.state_sequences, t));
    Ok(JobOutcome {
        job_id: job_id.to_string(),
        num_states: kept.len(),
        states_used: best.states_used,
        log_likelihood: best.joint_log_likelihood,
        best_trial: best.trial,
        trials,
        state_sequences: best.state_sequences,
        hamming,
        plan,
        rate_hz: input
            .processed
            .as_ref()
            .and_then(|p| p.first())
            .map_or(0.0, |p| p.rate_hz),
        emission: input.settings.sampler.emission,
    })
}

fn role(r: FingerRole) -> i32 {
    match r {
        FingerRole::Contributing => pb::FingerRole::Contributing as i32,
        FingerRole::Detached => pb::FingerRole::Detached as i32,
    }
}

/// Library finger order (thumb, index, middle, ring) → wire order (ff, mf, rf, th).
const WIRE_ORDER: [usize; 4] = [1, 2, 3, 0];
const WIRE_FINGER: [pb::Finger; 4] = [
    pb::Finger::Thumb,
    pb::Finger::Index,
    pb::Finger::Middle,
    pb::Finger::Ring,
];

/// The library plan as `handsync.v1.TaskPlan`: one `TaskSegment` per run of the first
/// demonstration (the demonstrated order; indices at `rate_hz`), detached fingers' attractors per finger.
pub fn plan_to_wire(
    plan: &TaskPlan,
    job_id: &str,
    rate_hz: f64,
    emission: EmissionModel,
) -> pb::TaskPlan {
    let mut segments = Vec::new();
    if let Some(runs) = plan.runs.first() {
        for run in runs {
            let Some(s) = plan.segments.get(run.segment) else {
                continue;
            };
            segments.push(pb::TaskSegment {
                state: s.state as u32,
                start_index: (run.start_s * rate_hz).round() as u64,
                end_index: (run.end_s * rate_hz).round() as u64,
                duration_s: run.end_s - run.start_s,
                roles: WIRE_ORDER.iter().map(|&f| role(s.roles[f])).collect(),
                object_velocity: Some(pb::Vec3 {
                    x: s.object_velocity[3],
                    y: s.object_velocity[4],
                    z: s.object_velocity[5],
                }),
            });
        }
    }
    let mut detached_attractors = Vec::new();
    for (f, finger) in WIRE_FINGER.iter().enumerate() {
        let x2: Vec<pb::Vec3> = plan
            .order
            .iter()
            .filter_map(|&s| plan.segments.get(s).and_then(|s| s.attractors[f]))
            .map(|a| pb::Vec3 {
                x: a[0],
                y: a[1],
                z: a[2],
            })
            .collect();
        if !x2.is_empty() {
            detached_attractors.push(pb::FingerAttractors {
                finger: *finger as i32,
                role: pb::FingerRole::Detached as i32,
                x1: vec![],
                x2,
            });
        }
    }
    pb::TaskPlan {
        header: None,
        segments,
        detached_attractors,
        source_job: job_id.to_string(),
        emission: emission.to_string(),
    }
}

/// The outcome as `handsync.v1.SegmentationResult`.
pub fn result_to_wire(o: &JobOutcome) -> pb::SegmentationResult {
    pb::SegmentationResult {
        header: None,
        job_id: o.job_id.clone(),
        state: pb::JobState::Done as i32,
        num_states: o.num_states as u32,
        log_likelihood: o.log_likelihood,
        state_sequences: o
            .state_sequences
            .iter()
            .map(|s| pb::Sequence {
                dim: 1,
                data: s.iter().map(|&k| k as f64).collect(),
                labels: vec![],
            })
            .collect(),
        plan: o
            .plan
            .as_ref()
            .map(|p| plan_to_wire(p, &o.job_id, o.rate_hz, o.emission)),
        hamming_error: o.hamming.unwrap_or(-1.0),
        emission: o.emission.to_string(),
    }
}

/// What `segment` and `submit` print.
pub fn print_summary(o: &JobOutcome) {
    println!(
        "emission model: {}; states found: {} (states used incl. short-lived: {}); best trial {} of {} (joint log-lik {:.3})",
        o.emission,
        o.num_states,
        o.states_used,
        o.best_trial,
        o.trials.len(),
        o.log_likelihood
    );
    match o.hamming {
        Some(h) => println!("Hamming error: {:.2} %", 100.0 * h),
        None => println!("Hamming error: n/a (labels unknown)"),
    }
    match &o.plan {
        Some(plan) => {
            for (i, s) in plan.segments.iter().enumerate() {
                let roles: Vec<String> = FINGERS
                    .iter()
                    .zip(s.roles)
                    .map(|(f, r)| format!("{f}={r:?}"))
                    .collect();
                println!(
                    "segment {i} (state {}): {} ({} runs of {:.2} s)",
                    s.state,
                    roles.join(" "),
                    s.runs,
                    s.mean_duration_s
                );
            }
            println!("segment order: {:?}", plan.order);
        }
        None => println!("no plan (the demonstrations carried no kinematics)"),
    }
}
