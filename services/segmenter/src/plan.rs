//! From task segments to a task plan (Section VII-D2).
//!
//! For each segment s (an HMM state covering at least `min_state_fraction` of all steps):
//! * the finger roles ℓ_i(s) = 1 (contributing: in contact, moving with the object) if the
//!   relative mean velocity x̄̇_i(s) = Σ_k ‖ᵒẋ_i^k‖² / n_s < ε, else 0 (detached/updating);
//! * for a detached finger, the attractor x_i⁽²⁾ in the object frame (see [`AttractorRule`]);
//! * the desired object velocity ζ̇_o^d: the mean object twist over the segment;
//! * the order of segments, from the transitions between consecutive runs.
//!
//! Steps in states below the occupancy threshold (short-lived states the sampler opens for a
//! few outlying steps) are first merged into the preceding segment of their sequence, and so
//! are runs shorter than `min_run_s` (the sampler's transition states between two actions).

use std::path::Path;

use crate::demo::format::FINGERS;
use crate::demo::observation::ProcessedDemonstration;
use crate::error::{Result, SegmenterError, invalid};

/// How the attractor x_i⁽²⁾ of a detached finger is computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum AttractorRule {
    /// The paper's rule: the mean object-frame position over the segment's steps where the
    /// finger is (nearly) at rest, ‖ᵒẋ_i‖² < δ (normalised by the number of such steps; the
    /// paper's 1/n_s would shrink the mean towards the object centre).
    RestMean,
    /// The mean, over the segment's runs, of the finger's object-frame position at the end of
    /// the run: where the updating motion delivers the finger. Default, because an updating
    /// finger rests at both ends of its motion, so [`AttractorRule::RestMean`] averages the old
    /// and the new contact.
    RunEnd,
}

/// Settings of plan extraction.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PlanSettings {
    /// ε of ℓ_i(s), in (m/s)²: 1e-4 is an RMS relative speed of 1 cm/s.
    pub epsilon: f64,
    /// δ of the rest test of [`AttractorRule::RestMean`], in (m/s)².
    pub delta: f64,
    /// States covering less than this fraction of all steps are not segments.
    pub min_state_fraction: f64,
    /// Runs shorter than this (s) are not segments: they join the run before them
    /// ([`merge_short_runs`]). Below the shortest action of the sim's teacher (≈ 0.36 s), above
    /// the sampler's transition states between two actions (0.05–0.2 s in its
    /// demonstrations). 0 keeps every run.
    #[serde(default = "default_min_run_s")]
    pub min_run_s: f64,
    /// x̄̇_i(s) leaves out this much (s) at both ends of each run: the velocity estimate there
    /// (a line fitted over the processing's 60 ms window) mixes the two segments, and a
    /// finger's motion in the next segment would make it look detached in this one.
    #[serde(default = "default_boundary_trim_s")]
    pub boundary_trim_s: f64,
    /// Attractor rule.
    pub attractor: AttractorRule,
}

impl Default for PlanSettings {
    fn default() -> Self {
        Self {
            epsilon: 1e-4,
            delta: 2.5e-5,
            min_state_fraction: 0.01,
            min_run_s: default_min_run_s(),
            boundary_trim_s: default_boundary_trim_s(),
            attractor: AttractorRule::RunEnd,
        }
    }
}

fn default_min_run_s() -> f64 {
    0.25
}

fn default_boundary_trim_s() -> f64 {
    0.03
}

/// ℓ_i(s).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum FingerRole {
    /// ℓ = 1: in contact, contributing to (or supporting) the object motion.
    Contributing,
    /// ℓ = 0: detached, moving to a new position.
    Detached,
}

/// One segment of the plan.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PlanSegment {
    /// The HMM state behind the segment.
    pub state: usize,
    /// Steps in the segment over all demonstrations (after merging).
    pub steps: usize,
    /// Number of runs (occurrences).
    pub runs: usize,
    /// Their mean duration (s).
    pub mean_duration_s: f64,
    /// ℓ_i(s) in [`FINGERS`] order.
    pub roles: [FingerRole; 4],
    /// x̄̇_i(s) in (m/s)².
    pub mean_squared_velocity: [f64; 4],
    /// x_i⁽²⁾ (object frame, m) for detached fingers; `None` for contributing ones.
    pub attractors: [Option<[f64; 3]>; 4],
    /// x_i⁽²⁾ by the same rule about the object's centre in the capture frame's axes (the
    /// palm's), for detached fingers.
    #[serde(default)]
    pub capture_attractors: [Option<[f64; 3]>; 4],
    /// For each detached finger, the frame in which its run ends agree best (the smaller RMS
    /// spread about x⁽²⁾): where the demonstrations put the finger consistently. A finger
    /// that goes back to the same place in the hand while the object turns on by a step each
    /// task ends its runs at one palm point and at a new object point each time.
    #[serde(default)]
    pub attractor_frames: [Option<AttractorFrame>; 4],
    /// RMS spread of the run ends about their mean, [object frame, capture axes] (m).
    #[serde(default)]
    pub attractor_spread: [Option<[f64; 2]>; 4],
    /// Mean object-frame fingertip positions over the segment (m).
    pub mean_positions: [[f64; 3]; 4],
    /// Mean fingertip positions about the object's centre in capture axes over the segment
    /// (m).
    #[serde(default)]
    pub capture_mean_positions: [[f64; 3]; 4],
    /// Mean pressures.
    pub mean_pressures: [f64; 4],
    /// ζ̇_o^d: mean object twist in the world frame [v (m/s); ω (rad/s)].
    pub object_velocity: [f64; 6],
}

/// The frame an attractor x_i⁽²⁾ is given in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum AttractorFrame {
    /// The object's frame (the paper's: x⁽²⁾ from Ψ_o).
    Object,
    /// The capture frame's axes (the hand's palm) about the object's centre: the finger
    /// returns to the same place beside the object while the object turns.
    Capture,
}

/// Per step of `seq`, whether it lies more than `trim` steps inside its run (every step of a
/// run too short to trim on both sides counts).
fn run_interiors(seq: &[usize], trim: usize) -> Vec<bool> {
    let mut out = vec![true; seq.len()];
    for (start, len, _) in runs_of(seq) {
        if len > 2 * trim {
            for (i, flag) in out[start..start + len].iter_mut().enumerate() {
                *flag = i >= trim && i + trim < len;
            }
        }
    }
    out
}

/// The runs of `seq`: (first step, length, state).
fn runs_of(seq: &[usize]) -> Vec<(usize, usize, usize)> {
    let mut runs: Vec<(usize, usize, usize)> = Vec::new();
    for (t, &k) in seq.iter().enumerate() {
        match runs.last_mut() {
            Some(r) if r.2 == k => r.1 += 1,
            _ => runs.push((t, 1, k)),
        }
    }
    runs
}

/// The mean of `points`; `None` without any.
fn mean_point(points: &[[f64; 3]]) -> Option<[f64; 3]> {
    let n = points.len();
    (n > 0).then(|| {
        let mut m = [0.0; 3];
        for p in points {
            for c in 0..3 {
                m[c] += p[c] / n as f64;
            }
        }
        m
    })
}

/// Root-mean-square distance of `points` from their mean (m; 0 without any).
fn rms_spread(points: &[[f64; 3]]) -> f64 {
    let Some(m) = mean_point(points) else {
        return 0.0;
    };
    let sum: f64 = points
        .iter()
        .map(|p| (0..3).map(|c| (p[c] - m[c]).powi(2)).sum::<f64>())
        .sum();
    (sum / points.len() as f64).sqrt()
}

/// One run of a segment in a demonstration.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SegmentRun {
    /// Index into [`TaskPlan::segments`].
    pub segment: usize,
    /// Start time in the demonstration (s).
    pub start_s: f64,
    /// End time in the demonstration (s).
    pub end_s: f64,
}

/// The task plan learned from demonstrations (mapped to the protobuf `TaskPlan` by the
/// service).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TaskPlan {
    /// Format version of this JSON.
    pub format_version: u32,
    /// Finger names, the order of every per-finger array.
    pub fingers: [String; 4],
    /// Segments, numbered by first appearance.
    pub segments: Vec<PlanSegment>,
    /// The order segments follow (indices into `segments`), one cycle.
    pub order: Vec<usize>,
    /// Per demonstration, its runs.
    pub runs: Vec<Vec<SegmentRun>>,
    /// Names of the demonstrations.
    pub demonstrations: Vec<String>,
    /// The settings used.
    pub settings: PlanSettings,
}

impl TaskPlan {
    /// Writes the plan as pretty JSON (creating the parent folder), atomically
    /// ([`crate::write_atomically`]: temporary file, fsync, rename).
    pub fn save_json(&self, path: &Path) -> Result<()> {
        let text = serde_json::to_string_pretty(self)?;
        crate::persist::write_atomically(path, (text + "\n").as_bytes())
    }

    /// Reads a plan written by [`TaskPlan::save_json`].
    pub fn load_json(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|source| SegmenterError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Ok(serde_json::from_str(&text)?)
    }
}

/// Replaces steps of states below `min_fraction` occupancy with the preceding kept state of
/// their sequence (the following one at a sequence start). Returns the cleaned sequences and
/// the kept states.
pub fn merge_minor_states(
    states: &[Vec<usize>],
    min_fraction: f64,
) -> (Vec<Vec<usize>>, Vec<usize>) {
    let total: usize = states.iter().map(Vec::len).sum();
    let kmax = states.iter().flatten().max().map_or(0, |m| m + 1);
    let mut occupancy = vec![0usize; kmax];
    for &k in states.iter().flatten() {
        occupancy[k] += 1;
    }
    let mut kept: Vec<usize> = (0..kmax)
        .filter(|&k| occupancy[k] > 0 && occupancy[k] as f64 >= min_fraction * total as f64)
        .collect();
    if kept.is_empty() {
        // Degenerate case: keep the most occupied state.
        let best = (0..kmax).max_by_key(|&k| occupancy[k]).unwrap_or(0);
        kept.push(best);
    }
    let is_kept = |k: usize| kept.contains(&k);
    let cleaned = states
        .iter()
        .map(|seq| {
            let first = seq.iter().copied().find(|&k| is_kept(k)).unwrap_or(kept[0]);
            let mut prev = first;
            seq.iter()
                .map(|&k| {
                    if is_kept(k) {
                        prev = k;
                    }
                    prev
                })
                .collect()
        })
        .collect();
    (cleaned, kept)
}

/// Relabels every run of a state shorter than `min_steps[d]` steps in sequence d with the
/// state of the run before it (of the first run long enough, at the start of a sequence).
/// Sequences without such a run are left as they are.
pub fn merge_short_runs(states: &[Vec<usize>], min_steps: &[usize]) -> Vec<Vec<usize>> {
    states
        .iter()
        .zip(min_steps.iter().copied().chain(std::iter::repeat(0)))
        .map(|(seq, min)| {
            let runs = runs_of(seq);
            let Some(first_long) = runs.iter().find(|r| r.1 >= min).map(|r| r.2) else {
                return seq.clone();
            };
            let mut out = seq.clone();
            let mut prev = first_long;
            for &(start, len, k) in &runs {
                let label = if len >= min { k } else { prev };
                out[start..start + len].fill(label);
                prev = label;
            }
            out
        })
        .collect()
}

/// The state sequences as segments: [`merge_minor_states`], then [`merge_short_runs`] with
/// `settings.min_run_s` at each sequence's rate (`rates_hz`; `None`: no run merging). Returns
/// the cleaned sequences and the states left in them.
pub fn segment_sequences(
    states: &[Vec<usize>],
    rates_hz: Option<&[f64]>,
    settings: &PlanSettings,
) -> (Vec<Vec<usize>>, Vec<usize>) {
    let (cleaned, kept) = merge_minor_states(states, settings.min_state_fraction);
    let Some(rates) = rates_hz else {
        return (cleaned, kept);
    };
    let min_steps: Vec<usize> = rates
        .iter()
        .map(|r| (settings.min_run_s * r).ceil().max(0.0) as usize)
        .collect();
    let merged = merge_short_runs(&cleaned, &min_steps);
    let kept = kept
        .into_iter()
        .filter(|k| merged.iter().flatten().any(|s| s == k))
        .collect();
    (merged, kept)
}

/// Builds the plan from processed demonstrations and their state sequences.
pub fn build_plan(
    demos: &[ProcessedDemonstration],
    states: &[Vec<usize>],
    settings: &PlanSettings,
) -> Result<TaskPlan> {
    if !(settings.epsilon > 0.0 && settings.delta > 0.0) {
        return Err(invalid("plan.epsilon/delta", "must be positive"));
    }
    if !(0.0..1.0).contains(&settings.min_state_fraction) {
        return Err(invalid("plan.min_state_fraction", "must be in [0, 1)"));
    }
    if !(settings.min_run_s.is_finite() && settings.min_run_s >= 0.0) {
        return Err(invalid("plan.min_run_s", "must be finite and ≥ 0"));
    }
    if !(settings.boundary_trim_s.is_finite() && settings.boundary_trim_s >= 0.0) {
        return Err(invalid("plan.boundary_trim_s", "must be finite and ≥ 0"));
    }
    if demos.len() != states.len() || demos.iter().zip(states).any(|(d, s)| d.len() != s.len()) {
        return Err(SegmenterError::InvalidObservations(
            "state sequences do not match the demonstrations".into(),
        ));
    }
    let rates: Vec<f64> = demos.iter().map(|d| d.rate_hz).collect();
    let (cleaned, _) = segment_sequences(states, Some(&rates), settings);
    // Segment numbering by first appearance.
    let mut seg_of_state: Vec<Option<usize>> = Vec::new();
    let mut seg_states = Vec::new();
    for &k in cleaned.iter().flatten() {
        if seg_of_state.len() <= k {
            seg_of_state.resize(k + 1, None);
        }
        if seg_of_state[k].is_none() {
            seg_of_state[k] = Some(seg_states.len());
            seg_states.push(k);
        }
    }
    let nseg = seg_states.len();
    let seg = |k: usize| seg_of_state[k].unwrap_or(0);
    let mut steps = vec![0usize; nseg];
    let mut sq = vec![[0.0; 4]; nseg];
    // Per segment, per frame (object, capture), per finger.
    let mut pos = vec![[[[0.0; 3]; 4]; 2]; nseg];
    let mut pressure = vec![[0.0; 4]; nseg];
    let mut twist = vec![[0.0; 6]; nseg];
    let mut rest_sum = vec![[[[0.0; 3]; 4]; 2]; nseg];
    let mut rest_n = vec![[0usize; 4]; nseg];
    let mut ends: Vec<[[Vec<[f64; 3]>; 4]; 2]> = vec![Default::default(); nseg];
    let mut runs_n = vec![0usize; nseg];
    let mut duration = vec![0.0; nseg];
    let mut all_runs = Vec::with_capacity(demos.len());
    let mut successors = vec![vec![0usize; nseg]; nseg];
    let mut sq_n = vec![0usize; nseg];
    for (demo, seq) in demos.iter().zip(&cleaned) {
        let dt = 1.0 / demo.rate_hz;
        let trim = (settings.boundary_trim_s * demo.rate_hz).round() as usize;
        let interior = run_interiors(seq, trim);
        let mut runs: Vec<SegmentRun> = Vec::new();
        for (t, &k) in seq.iter().enumerate() {
            let s = seg(k);
            steps[s] += 1;
            let at = [
                demo.positions[t],
                demo.capture_positions
                    .get(t)
                    .copied()
                    .unwrap_or(demo.positions[t]),
            ];
            for f in 0..4 {
                let v = demo.velocities[t][f];
                let v2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
                if interior[t] {
                    sq[s][f] += v2;
                }
                pressure[s][f] += demo.pressures[t][f];
                for (frame, x) in at.iter().enumerate() {
                    for c in 0..3 {
                        pos[s][frame][f][c] += x[f][c];
                        if v2 < settings.delta {
                            rest_sum[s][frame][f][c] += x[f][c];
                        }
                    }
                }
                if v2 < settings.delta {
                    rest_n[s][f] += 1;
                }
            }
            for c in 0..6 {
                twist[s][c] += demo.object_twist[t][c];
            }
            if interior[t] {
                sq_n[s] += 1;
            }
            let last = t + 1 == seq.len() || seg(seq[t + 1]) != s;
            if t == 0 || seg(seq[t - 1]) != s {
                runs.push(SegmentRun {
                    segment: s,
                    start_s: demo.times[t],
                    end_s: demo.times[t],
                });
            }
            if last {
                if let Some(run) = runs.last_mut() {
                    run.end_s = demo.times[t] + dt;
                    duration[s] += run.end_s - run.start_s;
                }
                runs_n[s] += 1;
                for (frame, x) in at.iter().enumerate() {
                    for f in 0..4 {
                        ends[s][frame][f].push(x[f]);
                    }
                }
            }
        }
        for w in runs.windows(2) {
            successors[w[0].segment][w[1].segment] += 1;
        }
        all_runs.push(runs);
    }
    let mut segments = Vec::with_capacity(nseg);
    for s in 0..nseg {
        let n = steps[s].max(1) as f64;
        let mean_sq = sq[s].map(|v| v / sq_n[s].max(1) as f64);
        let roles = mean_sq.map(|v| {
            if v < settings.epsilon {
                FingerRole::Contributing
            } else {
                FingerRole::Detached
            }
        });
        // x⁽²⁾ by the rule in both frames, and how far the run ends scatter about it.
        let mut found = [[None; 4]; 2];
        let mut spread = [None; 4];
        for f in 0..4 {
            if roles[f] != FingerRole::Detached {
                continue;
            }
            for (frame, out) in found.iter_mut().enumerate() {
                out[f] = match settings.attractor {
                    AttractorRule::RunEnd => mean_point(&ends[s][frame][f]),
                    AttractorRule::RestMean => (rest_n[s][f] > 0)
                        .then(|| rest_sum[s][frame][f].map(|v| v / rest_n[s][f] as f64)),
                };
            }
            spread[f] = Some([0, 1].map(|frame| rms_spread(&ends[s][frame][f])));
        }
        let [attractors, capture_attractors] = found;
        let attractor_frames = spread.map(|sp| {
            sp.map(|[object, capture]| {
                if capture < object {
                    AttractorFrame::Capture
                } else {
                    AttractorFrame::Object
                }
            })
        });
        segments.push(PlanSegment {
            state: seg_states[s],
            steps: steps[s],
            runs: runs_n[s],
            mean_duration_s: duration[s] / runs_n[s].max(1) as f64,
            roles,
            mean_squared_velocity: mean_sq,
            attractors,
            capture_attractors,
            attractor_frames,
            attractor_spread: spread,
            mean_positions: pos[s][0].map(|p| p.map(|v| v / n)),
            capture_mean_positions: pos[s][1].map(|p| p.map(|v| v / n)),
            mean_pressures: pressure[s].map(|v| v / n),
            object_velocity: twist[s].map(|v| v / n),
        });
    }
    // Order: from the first run's segment, follow the most frequent unvisited successor.
    let mut order = Vec::new();
    if let Some(first) = all_runs.iter().flat_map(|r| r.first()).next() {
        let mut cur = first.segment;
        order.push(cur);
        loop {
            let next = (0..nseg)
                .filter(|s| !order.contains(s) && successors[cur][*s] > 0)
                .max_by_key(|&s| (successors[cur][s], std::cmp::Reverse(s)));
            match next {
                Some(n) => {
                    order.push(n);
                    cur = n;
                }
                None => break,
            }
        }
    }
    Ok(TaskPlan {
        format_version: 1,
        fingers: FINGERS.map(str::to_string),
        segments,
        order,
        runs: all_runs,
        demonstrations: demos.iter().map(|d| d.name.clone()).collect(),
        settings: settings.clone(),
    })
}

#[cfg(test)]
mod tests {
    use super::run_interiors;

    #[test]
    fn run_interiors_leave_out_the_ends_of_runs_long_enough_to_trim() {
        let seq = [0, 0, 0, 0, 0, 0, 1, 1, 2, 2, 2, 2, 2];
        let inside = run_interiors(&seq, 2);
        let expected = [
            false, false, true, true, false, false, // six steps: two kept
            true, true, // two steps: too short to trim, all kept
            false, false, true, false, false, // five steps: the middle one
        ];
        assert_eq!(inside, expected);
        assert!(run_interiors(&seq, 0).iter().all(|k| *k));
    }
}
