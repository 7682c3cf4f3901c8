//! What the segmenter learned, as a user reads it: the segments with their finger roles
//! ℓ_i(s), durations and pressures, and the Hamming error against the teacher's phases.

use handsync_segmenter::{FINGERS, FingerRole, JobOutcome};

/// A Markdown summary of a segmentation outcome.
pub fn plan_summary(o: &JobOutcome) -> String {
    let mut s = format!(
        "states found: {} (joint log-likelihood {:.1}, best of {} trials)\n",
        o.num_states,
        o.log_likelihood,
        o.trials.len()
    );
    match o.hamming {
        Some(h) => s.push_str(&format!(
            "Hamming error against the teacher's phases: {:.2} %\n",
            100.0 * h
        )),
        None => s.push_str("Hamming error: no labels\n"),
    }
    let Some(plan) = &o.plan else {
        s.push_str("no plan (the demonstrations carried no kinematics)\n");
        return s;
    };
    s.push_str(&format!(
        "\n| segment | state | runs | mean duration (s) | {} | pressure {} |\n|---|---|---|---|{}---|\n",
        FINGERS.map(|f| format!("ℓ {f}")).join(" | "),
        FINGERS.join(" / "),
        "---|".repeat(4)
    ));
    for (i, seg) in plan.segments.iter().enumerate() {
        let roles = seg.roles.map(|r| match r {
            FingerRole::Contributing => "1",
            FingerRole::Detached => "0",
        });
        let p: Vec<String> = seg
            .mean_pressures
            .iter()
            .map(|v| format!("{v:.2}"))
            .collect();
        s.push_str(&format!(
            "| {i} | {} | {} | {:.2} | {} | {} |\n",
            seg.state,
            seg.runs,
            seg.mean_duration_s,
            roles.join(" | "),
            p.join(" / ")
        ));
    }
    let order: Vec<String> = plan.order.iter().map(|k| k.to_string()).collect();
    s.push_str(&format!(
        "\nsegment order (one cycle): {}\n",
        order.join(" → ")
    ));
    s
}
