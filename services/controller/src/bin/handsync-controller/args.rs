//! Command-line flags of handsync-controller.

use std::path::PathBuf;

/// Which low-level controller drives the fingers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ControllerArg {
    /// The paper's adaptive joint-space controller (Eq. 11–14).
    Adaptive,
    /// The Passive-DS baseline (Kronander & Billard).
    PassiveDs,
}

/// Which reading of Eq. 14's regulation term (adaptive controller only).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum AdaptationArg {
    /// Eq. 14 exactly as printed.
    Printed,
    /// The first author's implementation (the default): S on inside the error band, Υ drawing
    /// the gain rows' norms to κ*, the error clipped with a dead zone.
    Authors,
}

impl AdaptationArg {
    /// The library's form.
    pub fn form(self) -> handsync_controller::AdaptationForm {
        match self {
            AdaptationArg::Authors => handsync_controller::AdaptationForm::Authors,
            AdaptationArg::Printed => handsync_controller::AdaptationForm::Printed,
        }
    }
}

/// Which IK path produces the regulation signal r (adaptive controller only).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum IkArg {
    /// Damped-least-squares pseudo-inverse: allocation-free.
    Pinv,
    /// The QP of Eq. 23 (condensed form, clarabel; allocates once per solve inside clarabel).
    Qp,
}

/// What releases a cycle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum TriggerArg {
    /// As soon as a new joint state arrives, in the loop thread the bus callback wakes (the
    /// watchdog still runs once per period).
    State,
    /// As soon as a new joint state arrives, in the bus thread that delivers it, which also
    /// publishes the command: no thread hand-off on the sensor → torque path. A watchdog
    /// thread runs the cycle when no state came for 1.5 periods (→ SAFE_STOP when stale).
    Callback,
    /// Fixed rate with absolute deadlines.
    Timer,
}

impl TriggerArg {
    /// The library's trigger.
    pub fn trigger(self) -> handsync_controller::Trigger {
        match self {
            TriggerArg::State => handsync_controller::Trigger::State,
            TriggerArg::Callback => handsync_controller::Trigger::Callback,
            TriggerArg::Timer => handsync_controller::Trigger::Timer,
        }
    }
}

/// handsync-controller: the coupled-DS adaptive finger controller on the bus.
#[derive(Debug, clap::Parser)]
#[command(name = "handsync-controller", version)]
pub struct Args {
    #[command(flatten)]
    pub bus: handsync_bus::cli::BusArgs,
    #[command(flatten)]
    pub metrics: handsync_bus::cli::MetricsArgs,
    /// Instance name (liveliness, health).
    #[arg(long, default_value = "main")]
    pub instance: String,
    /// Low-level controller.
    #[arg(long, value_enum, default_value = "adaptive")]
    pub controller: ControllerArg,
    /// Eq. 14's regulation term (adaptive controller).
    #[arg(
        long,
        value_enum,
        default_value = "authors",
        env = "HANDSYNC_ADAPTATION"
    )]
    pub adaptation: AdaptationArg,
    /// e_max of the authors' form: ‖e‖ clipped to it (rad, rad/s); default `AUTHORS_ERROR_CLIP`.
    #[arg(long, env = "HANDSYNC_ADAPTATION_ERROR_CLIP")]
    pub error_clip: Option<f64>,
    /// e_dz of the authors' form: ‖e‖ below it adapts nothing; default `AUTHORS_DEAD_ZONE`.
    #[arg(long, env = "HANDSYNC_ADAPTATION_DEAD_ZONE")]
    pub dead_zone: Option<f64>,
    /// IK path of the adaptive controller (env `HANDSYNC_IK`, so `HANDSYNC_IK=qp handsync lab …`
    /// reaches every controller the runner starts).
    #[arg(long, value_enum, env = "HANDSYNC_IK", default_value = "pinv")]
    pub ik: IkArg,
    /// k (1/s) of the pinv IK's posture term in the fingertip Jacobian's null space (Eq. 23's
    /// w₂ term: joints drawn to the middle of their ranges); 0, the default, turns it off.
    #[arg(long, env = "HANDSYNC_POSTURE_GAIN", default_value_t = handsync_controller::DEFAULT_POSTURE_GAIN)]
    pub posture_gain: f64,
    /// What releases a cycle.
    #[arg(long, value_enum, default_value = "state", env = "HANDSYNC_TRIGGER")]
    pub trigger: TriggerArg,
    /// Busy-wait instead of sleeping until woken: the loop thread polls for the next joint
    /// state (state trigger) and the publisher thread for the next command (no effect with
    /// `--trigger callback`, which has no hand-off to wait for). Takes the two
    /// thread wake-ups out of the sensor → command path at the cost of two busy CPUs: for
    /// isolated cores (with --cpu), not for a shared laptop.
    #[arg(long)]
    pub spin: bool,
    /// Loop rate, Hz (timer trigger; the nominal period for the watchdog and dt otherwise).
    #[arg(long, default_value_t = 1000.0)]
    pub rate_hz: f64,
    /// Joint state older than this many periods → SAFE_STOP.
    #[arg(long, default_value_t = 5)]
    pub stale_periods: u32,
    /// SCHED_FIFO priority of the loop thread (the watchdog thread with `--trigger callback`,
    /// whose cycles run in zenoh's threads) (1–99); 0 leaves the default scheduler.
    #[arg(long, default_value_t = 0)]
    pub rt_priority: i32,
    /// Pin the loop thread to this CPU.
    #[arg(long)]
    pub cpu: Option<usize>,
    /// Telemetry publication rate, Hz (≥ 100 recommended).
    #[arg(long, default_value_t = 100.0)]
    pub telemetry_hz: f64,
    /// Adaptive gains file (default: models/controller/gains-<hand>.json); loaded if present.
    #[arg(long)]
    pub gains: Option<PathBuf>,
    /// Adaptation rate Λ_ζ = Λ_r (Eq. 14, every joint); default: `AdaptationParams::default()`.
    #[arg(long, env = "HANDSYNC_ADAPTATION_RATE")]
    pub adaptation_rate: Option<f64>,
    /// Passive-DS damping λ₁ along the desired velocity (N·s/m; λ₂ = λ₃ = λ₁ / 2); default:
    /// `PassiveDsParams::default()`.
    #[arg(long, env = "HANDSYNC_PDS_DAMPING")]
    pub pds_damping: Option<f64>,
    /// Save the adaptive gains to the gains file on stop.
    #[arg(long)]
    pub save_gains: bool,
    /// Padding of each finger's workspace box (m): a grasp plan or task goal with an attractor
    /// outside it (by more than `--workspace-clamp`) is refused, with the finger and point in
    /// the log.
    #[arg(long, default_value_t = handsync_controller::WORKSPACE_MARGIN)]
    pub workspace_margin: f64,
    /// An attractor at most this far outside its finger's padded box (m) is projected onto the
    /// box instead of refusing the plan (Eq. 17's lead of a pushing finger); 0: refuse any.
    #[arg(long, env = "HANDSYNC_WORKSPACE_CLAMP", default_value_t = handsync_controller::WORKSPACE_CLAMP)]
    pub workspace_clamp: f64,
    /// Depth of the built-in approach's x⁽²⁾ inside the object, m.
    #[arg(long, default_value_t = handsync_controller::DEFAULT_APPROACH_DEPTH)]
    pub approach_depth: f64,
    /// Print a status line (mode, z^c, α, tracking error) every this many seconds; 0 = never.
    #[arg(long, default_value_t = 1.0)]
    pub status_every: f64,
}
