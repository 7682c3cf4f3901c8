//! The JSON the browser receives: one [`Hello`] on connect, then a [`Frame`] per tick.
//! Per-finger arrays are in controller order (ff, mf, rf, th); absent data is `null`.

use serde::Serialize;

/// First message on a WebSocket: what the page needs once.
#[derive(Debug, Clone, Serialize)]
pub struct Hello {
    /// Always `"hello"`.
    #[serde(rename = "type")]
    pub kind: &'static str,
    /// Hand watched.
    pub hand: String,
    /// Frames per second sent.
    pub rate_hz: f64,
    /// Whether operator commands are enabled at all (a token is configured).
    pub commands: bool,
    /// Finger names, in array order.
    pub fingers: [&'static str; 4],
}

/// One finger's controller telemetry over a tick.
#[derive(Debug, Clone, Default, Serialize, PartialEq)]
pub struct FingerView {
    /// ‖x_i − x_i^d‖ latest, metres.
    pub err: f64,
    /// Largest tracking error in the tick, metres.
    pub err_max: f64,
    /// α_i (Eq. 7).
    pub alpha: f64,
    /// z_i (Alg. 1 step 5).
    pub z: f64,
    /// Commanded torques τ_i, N·m, per joint.
    pub tau: Vec<f64>,
    /// Joint stiffness κ per joint (Eq. 14).
    pub kappa: Vec<f64>,
    /// Whether the finger is coupled.
    pub coupled: bool,
}

/// The controller over a tick.
#[derive(Debug, Clone, Default, Serialize, PartialEq)]
pub struct ControllerView {
    /// `<service>/<instance>` of the publisher.
    pub source: String,
    /// "coupled-adaptive" or "passive-ds".
    pub law: String,
    /// κ* per joint as the controller reports it (Eq. 14; the κ chart's reference lines);
    /// empty for Passive-DS.
    pub kappa_star: Vec<f64>,
    /// "active", "safe-stop", "idle" or "unspecified".
    pub mode: String,
    /// z^c (Eq. 10).
    pub zc: f64,
    /// z^d.
    pub zd: f64,
    /// Compute time of the latest cycle, µs.
    pub loop_us: f64,
    /// Largest compute time in the tick, µs.
    pub loop_us_max: f64,
    /// Period jitter of the latest cycle, µs.
    pub jitter_us: f64,
    /// Largest period jitter in the tick, µs.
    pub jitter_us_max: f64,
    /// Deadline misses since the controller started.
    pub misses: u64,
    /// Deadline misses during the tick.
    pub misses_new: u64,
    /// Cycles since the controller started.
    pub cycles: u64,
    /// Telemetry messages folded into this tick.
    pub samples: u32,
    /// Telemetry rate measured over the last second, Hz.
    pub rate_hz: f64,
    /// Seconds since the latest telemetry.
    pub age_s: f64,
    /// Per finger.
    pub fingers: Vec<FingerView>,
}

/// The latest grasp plan.
#[derive(Debug, Clone, Default, Serialize, PartialEq)]
pub struct GraspView {
    /// "force-closure", "no-force-closure", "solver-failure", "invalid-input", "unspecified".
    pub status: String,
    /// η, the force-closure margin (Eq. 15).
    pub eta: f64,
    /// λ_i in the contact frame (n̂, t̂, ô) per finger; `null` for a finger not in the plan.
    pub lambda: Vec<Option<[f64; 3]>>,
    /// The plan is the last good one republished.
    pub stale: bool,
    /// Solve time, µs.
    pub solve_us: f64,
    /// Human-readable detail.
    pub message: String,
    /// Seconds since the plan arrived.
    pub age_s: f64,
}

/// One finger's latest contact frame.
#[derive(Debug, Clone, Default, Serialize, PartialEq)]
pub struct ContactView {
    /// In contact.
    pub touching: bool,
    /// Contact point, metres.
    pub point: [f64; 3],
    /// n̂, toward the object.
    pub normal: [f64; 3],
    /// Normal force, N (0 when unknown).
    pub force: f64,
    /// Frame the vectors are in.
    pub frame: String,
    /// `contact` (estimated) or `debug/contact` (ground truth).
    pub origin: &'static str,
    /// Seconds since it arrived.
    pub age_s: f64,
}

/// The object and its error against the task goal.
#[derive(Debug, Clone, Default, Serialize, PartialEq)]
pub struct ObjectView {
    /// Object name.
    pub name: String,
    /// Position, metres.
    pub position: [f64; 3],
    /// Goal name, when a goal was seen.
    pub goal: Option<String>,
    /// z^d of the goal.
    pub goal_zd: Option<f64>,
    /// ‖p − p_goal‖, mm, when a goal with a target position was seen.
    pub pos_err_mm: Option<f64>,
    /// Rotation angle to the goal orientation, degrees.
    pub rot_err_deg: Option<f64>,
    /// Seconds since the object state arrived.
    pub age_s: f64,
}

/// One service instance.
#[derive(Debug, Clone, Default, Serialize, PartialEq)]
pub struct ServiceView {
    /// `<service>/<instance>`.
    pub name: String,
    /// "up", "degraded", "stale" or "down".
    pub status: &'static str,
    /// Liveliness token present.
    pub alive: bool,
    /// State reported in the latest health ("running", "stopping", ...).
    pub state: String,
    /// Detail of the latest health.
    pub detail: String,
    /// Seconds since the latest health (`null`: none seen).
    pub health_age_s: Option<f64>,
    /// Uptime reported, seconds.
    pub uptime_s: f64,
    /// Samples received over every key.
    pub received: u64,
    /// Samples published over every key.
    pub published: u64,
    /// Samples dropped (decode errors + invalid) over every key.
    pub dropped: u64,
}

/// One segmentation job.
#[derive(Debug, Clone, Default, Serialize, PartialEq)]
pub struct JobView {
    /// Job id.
    pub id: String,
    /// "queued", "running", "done", "failed", "cancelled".
    pub state: String,
    /// Trials done.
    pub done: u32,
    /// Trials in all.
    pub total: u32,
    /// Best log-likelihood so far.
    pub best_ll: f64,
    /// Message of the latest progress.
    pub message: String,
    /// Seconds since the latest progress.
    pub age_s: f64,
}

/// What `handsync lab` is running (the latest LabStatus).
#[derive(Debug, Clone, Default, Serialize, PartialEq)]
pub struct LabView {
    /// "wrist-rotation" or "in-hand".
    pub experiment: String,
    /// The scene's object, e.g. "cuboid".
    pub object: String,
    /// In-hand task, empty in the wrist rotation.
    pub task: String,
    /// "adaptive" or "passive-ds".
    pub controller: String,
    /// 1-based attempt of this object (and task).
    pub attempt: u32,
    /// Successes so far of this object (and task).
    pub successes: u32,
    /// Successes wanted.
    pub replicates: u32,
    /// Attempts allowed.
    pub max_attempts: u32,
    /// "grasp", "settle", "rotate", "manipulate" or "judged".
    pub phase: String,
    /// The last judged trial's verdict.
    pub verdict: String,
    /// Seconds since the latest status.
    pub age_s: f64,
}

/// What the monitor itself saw.
#[derive(Debug, Clone, Default, Serialize, PartialEq)]
pub struct BusView {
    /// Messages folded in since start.
    pub messages: u64,
    /// Messages the monitor could not use (decode or validation failures seen by its node).
    pub dropped: u64,
}

/// One tick of the dashboard.
#[derive(Debug, Clone, Default, Serialize, PartialEq)]
pub struct Frame {
    /// Always `"frame"`.
    #[serde(rename = "type")]
    pub kind: &'static str,
    /// Seconds since the monitor started.
    pub t: f64,
    /// Frame number.
    pub seq: u64,
    /// Controller, when telemetry was seen.
    pub controller: Option<ControllerView>,
    /// Grasp plan, when one was seen.
    pub grasp: Option<GraspView>,
    /// Contacts per finger.
    pub contacts: Vec<Option<ContactView>>,
    /// Object, when seen.
    pub object: Option<ObjectView>,
    /// Every service instance seen, sorted by name.
    pub services: Vec<ServiceView>,
    /// Most recent segmentation jobs first.
    pub jobs: Vec<JobView>,
    /// The experiment runner's latest status, when one was seen.
    pub lab: Option<LabView>,
    /// Monitor's own counts.
    pub bus: BusView,
}
