//! The service's own command-line flags and the settings derived from them.

use std::time::Duration;

use handsync_grasp::{
    Friction, FrictionPyramid, ModelChoice, ObjectShape, PlannerConfig, Stiffness, StreamConfig,
    TABLE_IV_NORMAL_ERROR_DEG,
};
use nalgebra::Vector3;

/// The shapes of the sim's objects (services/sim/src/objects: the cuboid 0.05 × 0.05 × 0.09 m,
/// the baseball r 0.0366 m, the tumbler r 0.035 × 0.10 m, the glass r 0.035 × 0.11 m; object
/// frame at the geometric centre, axis along z).
pub fn known_shape(name: &str) -> Option<ObjectShape> {
    match name {
        "cuboid" => Some(ObjectShape::Box {
            half: Vector3::new(0.025, 0.025, 0.045),
        }),
        "baseball" => Some(ObjectShape::Sphere { radius: 0.0366 }),
        "tumbler" => Some(ObjectShape::Cylinder {
            radius: 0.035,
            half_height: 0.05,
        }),
        "glass" => Some(ObjectShape::Cylinder {
            radius: 0.035,
            half_height: 0.055,
        }),
        _ => None,
    }
}

/// Grasp-optimisation flags (besides the bus flags).
#[derive(Debug, Clone, clap::Args)]
pub struct GraspArgs {
    /// Instance name (liveliness `alive/grasp/<instance>`, health, header source).
    #[arg(long, default_value = "0")]
    pub instance: String,
    /// Use the simulator's ground-truth contacts (`debug/contact/*`) instead of the tactile
    /// service's estimates (`contact/*`).
    #[arg(long)]
    pub ground_truth_contacts: bool,
    /// Contact frames from this object's known shape (cuboid, baseball, tumbler, glass), its
    /// pose (object state) and the hand's forward kinematics (joint state) instead of contact
    /// messages, as the paper did for finger gaiting (Section VII-D3).
    #[arg(long, value_parser = ["cuboid", "baseball", "tumbler", "glass"])]
    pub shape_contacts: Option<String>,
    /// With --shape-contacts: a fingertip touches when its surface is within this of the
    /// object's (mm).
    #[arg(long, default_value_t = 2.0)]
    pub shape_tolerance_mm: f64,
    /// Nominal friction μ_n (μ = μ_n − tan ε_nm).
    #[arg(long, default_value_t = 0.8)]
    pub friction: f64,
    /// Contact-normal error ε_nm in degrees (default: the paper's Table IV mean, 5.70°).
    #[arg(long, default_value_t = TABLE_IV_NORMAL_ERROR_DEG)]
    pub normal_error_deg: f64,
    /// Finger-object stiffness K_x (N/m, isotropic) of Eq. 16/17.
    #[arg(long, default_value_t = 200.0)]
    pub stiffness: f64,
    /// Facets of the friction pyramid.
    #[arg(long, default_value_t = 4)]
    pub facets: usize,
    /// Wrench balance: planar (Eq. 15 as in the paper), spatial, or auto (planar for ≤ 3
    /// contacts, spatial for 4).
    #[arg(long, default_value = "auto", value_parser = ["auto", "planar", "spatial"])]
    pub model: String,
    /// Most re-solves per second (the tactile rate).
    #[arg(long, default_value_t = 60.0)]
    pub rate_hz: f64,
    /// The clock the re-solve rate and the inputs' freshness run on: `wall` (arrival times on
    /// this machine) or `sim` (the inputs' simulation-clock stamps, for a lockstep sim: the
    /// same plans per simulated second whatever the machine's load).
    #[arg(long, default_value = "wall", value_parser = ["wall", "sim"])]
    pub clock: String,
    /// Inputs count as stopped after this many periods without a contact message; a contact,
    /// fingertip or object state older than that is not used.
    #[arg(long, default_value_t = 5)]
    pub stale_periods: u32,
    /// δ of Eq. 17 in seconds (default: one period, 1/rate).
    #[arg(long)]
    pub delta: Option<f64>,
    /// Gain (1/s) of the object DS toward the task goal's target pose: ζ̇_o^d = gain · error.
    #[arg(long, default_value_t = 1.0)]
    pub object_gain: f64,
    /// Cap on the desired object speed (m/s).
    #[arg(long, default_value_t = 0.05)]
    pub max_object_speed: f64,
    /// Cap on the desired object angular speed (rad/s).
    #[arg(long, default_value_t = 0.5)]
    pub max_object_angular_speed: f64,
}

/// A length given in mm, finite and > 0, in m.
pub fn positive_mm(mm: f64, what: &str) -> anyhow::Result<f64> {
    if !(mm.is_finite() && mm > 0.0) {
        anyhow::bail!("--{what} {mm} must be a finite number > 0");
    }
    Ok(mm * 1e-3)
}

/// Validated settings.
#[derive(Debug, Clone, Copy)]
pub struct Settings {
    pub nominal_friction: f64,
    pub normal_error_rad: f64,
    pub stiffness: f64,
    pub pyramid: FrictionPyramid,
    pub model: ModelChoice,
    pub period: Duration,
    pub delta: f64,
    /// Freshness and the object DS of the plan stream.
    pub stream: StreamConfig,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            nominal_friction: 0.8,
            normal_error_rad: TABLE_IV_NORMAL_ERROR_DEG.to_radians(),
            stiffness: 200.0,
            pyramid: FrictionPyramid::default(),
            model: ModelChoice::Auto,
            period: Duration::from_secs_f64(1.0 / 60.0),
            delta: 1.0 / 60.0,
            stream: StreamConfig {
                stale_after: Duration::from_secs_f64(5.0 / 60.0),
                object_gain: 1.0,
                max_object_speed: 0.05,
                max_object_angular_speed: 0.5,
            },
        }
    }
}

impl Settings {
    pub fn from_args(a: &GraspArgs) -> anyhow::Result<Settings> {
        let positive = |v: f64, what: &str| {
            if v.is_finite() && v > 0.0 {
                Ok(v)
            } else {
                Err(anyhow::anyhow!("--{what} must be finite and > 0, got {v}"))
            }
        };
        let rate = positive(a.rate_hz, "rate-hz")?;
        if a.stale_periods == 0 {
            anyhow::bail!("--stale-periods must be at least 1");
        }
        let s = Settings {
            nominal_friction: a.friction,
            normal_error_rad: a.normal_error_deg.to_radians(),
            stiffness: a.stiffness,
            pyramid: FrictionPyramid::new(a.facets)?,
            model: match a.model.as_str() {
                "planar" => ModelChoice::Planar,
                "spatial" => ModelChoice::Spatial,
                _ => ModelChoice::Auto,
            },
            period: Duration::from_secs_f64(1.0 / rate),
            delta: positive(a.delta.unwrap_or(1.0 / rate), "delta")?,
            stream: StreamConfig {
                stale_after: Duration::from_secs_f64(a.stale_periods as f64 / rate),
                object_gain: positive(a.object_gain, "object-gain")?,
                max_object_speed: positive(a.max_object_speed, "max-object-speed")?,
                max_object_angular_speed: positive(
                    a.max_object_angular_speed,
                    "max-object-angular-speed",
                )?,
            },
        };
        s.planner_config()?;
        Ok(s)
    }

    /// The streaming planner's configuration.
    pub fn planner_config(&self) -> anyhow::Result<PlannerConfig> {
        let friction = Friction::new(self.nominal_friction, self.normal_error_rad)?;
        let mut c = PlannerConfig::new(friction, Stiffness::isotropic(self.stiffness)?);
        c.pyramid = self.pyramid;
        c.model = self.model;
        c.delta = self.delta;
        Ok(c)
    }
}
