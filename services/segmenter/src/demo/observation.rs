//! From a demonstration to the observation ψ (the paper's Appendix D-1 and D-3): resample both
//! streams to one clock, express the fingertips in the object frame {o} at the centre of mass,
//! and build ᵒψ_t = [ω₁ᵀ, p₁, …, ω₄ᵀ, p₄]ᵀ — each fingertip's angular velocity about the
//! object, relative to the object, and its pressure (16 dimensions).

use nalgebra::{Quaternion, UnitQuaternion, Vector3};

use super::format::Demonstration;
use crate::error::{Result, SegmenterError, invalid};

/// Dimension of ψ: 4 fingers × (3 angular-velocity components + 1 pressure).
pub const PSI_DIM: usize = 16;

/// How demonstrations become observations.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ObservationSettings {
    /// Common clock (Hz) both streams are resampled to (linear interpolation, quaternions by
    /// normalised linear interpolation in one hemisphere).
    pub rate_hz: f64,
    /// Width (s) of the local least-squares line fitted to positions to get velocities
    /// (differentiation of noisy motion capture needs smoothing).
    pub velocity_window_s: f64,
}

impl Default for ObservationSettings {
    /// 50 Hz (the pressure rate; see [`crate::SegmentSettings`]) and a 60 ms velocity window.
    fn default() -> Self {
        Self {
            rate_hz: 50.0,
            velocity_window_s: 0.06,
        }
    }
}

/// A demonstration on one clock, in the object frame.
#[derive(Debug, Clone, PartialEq)]
pub struct ProcessedDemonstration {
    /// Name of the source demonstration.
    pub name: String,
    /// Clock rate (Hz).
    pub rate_hz: f64,
    /// Sample times (s).
    pub times: Vec<f64>,
    /// ᵒx_i: fingertip positions in the object frame (m).
    pub positions: Vec<[[f64; 3]; 4]>,
    /// Fingertip positions relative to the object's centre in the capture frame's axes (the
    /// hand's palm in the sim's demonstrations; m): where a finger is with respect to the
    /// object, however the object has turned.
    pub capture_positions: Vec<[[f64; 3]; 4]>,
    /// ᵒẋ_i: fingertip velocities relative to the object, in the object frame (m/s).
    pub velocities: Vec<[[f64; 3]; 4]>,
    /// ω_i = ᵒx_i × ᵒẋ_i / ‖ᵒx_i‖²: angular velocity of fingertip i about the object centre,
    /// relative to the object (rad/s).
    pub angular_velocities: Vec<[[f64; 3]; 4]>,
    /// Fingertip pressures.
    pub pressures: Vec<[f64; 4]>,
    /// Object twist in the world frame: linear velocity (m/s) then angular velocity (rad/s).
    pub object_twist: Vec<[f64; 6]>,
    /// Ground-truth labels (zero-order hold of the mocap labels), if known.
    pub labels: Option<Vec<usize>>,
}

impl ProcessedDemonstration {
    /// Number of steps.
    pub fn len(&self) -> usize {
        self.times.len()
    }

    /// Whether there are no steps.
    pub fn is_empty(&self) -> bool {
        self.times.is_empty()
    }

    /// ψ_t for every step, row-major `T × 16`: [ω₁, p₁, ω₂, p₂, ω₃, p₃, ω₄, p₄].
    pub fn psi(&self) -> Vec<f64> {
        let mut out = Vec::with_capacity(self.len() * PSI_DIM);
        for (w, p) in self.angular_velocities.iter().zip(&self.pressures) {
            for f in 0..4 {
                out.extend_from_slice(&w[f]);
                out.push(p[f]);
            }
        }
        out
    }
}

/// Index of the last sample with time ≤ t (clamped) and the interpolation weight towards the
/// next one.
fn bracket(times: &[f64], cursor: &mut usize, t: f64) -> (usize, f64) {
    while *cursor + 1 < times.len() && times[*cursor + 1] <= t {
        *cursor += 1;
    }
    let i = (*cursor).min(times.len() - 2);
    let (a, b) = (times[i], times[i + 1]);
    (i, ((t - a) / (b - a)).clamp(0.0, 1.0))
}

fn lerp(a: f64, b: f64, w: f64) -> f64 {
    a + (b - a) * w
}

/// Local least-squares slope of `x` (sampled every `dt`) at every index over ±`h` samples
/// (window truncated at the ends).
fn slope(x: &[f64], h: usize, dt: f64, out: &mut Vec<f64>) {
    out.clear();
    let n = x.len();
    for i in 0..n {
        let (a, b) = (i.saturating_sub(h), (i + h).min(n - 1));
        let m = (b - a + 1) as f64;
        let tbar = (a + b) as f64 / 2.0;
        let xbar: f64 = x[a..=b].iter().sum::<f64>() / m;
        let (mut num, mut den) = (0.0, 0.0);
        for (k, &v) in x[a..=b].iter().enumerate() {
            let dtk = (a + k) as f64 - tbar;
            num += dtk * (v - xbar);
            den += dtk * dtk;
        }
        out.push(if den > 0.0 { num / den / dt } else { 0.0 });
    }
}

/// Resamples, transforms and differentiates one demonstration.
pub fn process_demonstration(
    demo: &Demonstration,
    settings: &ObservationSettings,
) -> Result<ProcessedDemonstration> {
    if !(settings.rate_hz > 0.0 && settings.rate_hz.is_finite()) {
        return Err(invalid("observation.rate_hz", "must be positive"));
    }
    if !(settings.velocity_window_s > 0.0 && settings.velocity_window_s.is_finite()) {
        return Err(invalid("observation.velocity_window_s", "must be positive"));
    }
    let bad = |reason: String| SegmenterError::Demonstration {
        path: demo.name.clone().into(),
        reason,
    };
    if demo.mocap.len() < 2 || demo.pressure.len() < 2 {
        return Err(bad("each stream needs at least 2 samples".into()));
    }
    let mt: Vec<f64> = demo.mocap.iter().map(|s| s.t).collect();
    let pt: Vec<f64> = demo.pressure.iter().map(|s| s.t).collect();
    let start = mt[0].max(pt[0]);
    let end = mt[mt.len() - 1].min(pt[pt.len() - 1]);
    let dt = 1.0 / settings.rate_hz;
    if end <= start {
        return Err(bad(format!(
            "motion capture [{:.3}, {:.3}] s and pressure [{:.3}, {:.3}] s do not overlap",
            mt[0],
            mt[mt.len() - 1],
            pt[0],
            pt[pt.len() - 1]
        )));
    }
    let n = ((end - start) / dt).floor() as usize + 1;
    if n < 3 {
        return Err(bad(format!("only {n} samples at {} Hz", settings.rate_hz)));
    }
    let labelled = demo.has_labels();
    let mut times = Vec::with_capacity(n);
    let mut positions = Vec::with_capacity(n);
    let mut capture_positions = Vec::with_capacity(n);
    let mut pressures = Vec::with_capacity(n);
    let mut object_pos = Vec::with_capacity(n);
    let mut object_q: Vec<[f64; 4]> = Vec::with_capacity(n);
    let mut labels = Vec::with_capacity(if labelled { n } else { 0 });
    let (mut mc, mut pc) = (0, 0);
    let mut prev_q: Option<[f64; 4]> = None;
    for s in 0..n {
        let t = start + s as f64 * dt;
        let (i, w) = bracket(&mt, &mut mc, t);
        let (a, b) = (&demo.mocap[i], &demo.mocap[i + 1]);
        let (qa, mut qb) = (a.object_orientation, b.object_orientation);
        if qa.iter().zip(&qb).map(|(x, y)| x * y).sum::<f64>() < 0.0 {
            qb = qb.map(|v| -v);
        }
        let mut q = [0.0; 4];
        for c in 0..4 {
            q[c] = lerp(qa[c], qb[c], w);
        }
        // Keep the resampled quaternion sequence in one hemisphere (continuous for slopes).
        if let Some(p) = prev_q
            && p.iter().zip(&q).map(|(x, y)| x * y).sum::<f64>() < 0.0
        {
            q = q.map(|v| -v);
        }
        prev_q = Some(q);
        let rot = UnitQuaternion::from_quaternion(Quaternion::new(q[0], q[1], q[2], q[3]));
        let c = Vector3::from_fn(|k, _| lerp(a.object_position[k], b.object_position[k], w));
        let mut tips = [[0.0; 3]; 4];
        let mut captured = [[0.0; 3]; 4];
        for f in 0..4 {
            let p = Vector3::from_fn(|k, _| lerp(a.fingertips[f][k], b.fingertips[f][k], w));
            let local = rot.inverse_transform_vector(&(p - c));
            tips[f] = [local.x, local.y, local.z];
            captured[f] = [p.x - c.x, p.y - c.y, p.z - c.z];
        }
        let (j, wp) = bracket(&pt, &mut pc, t);
        let mut pr = [0.0; 4];
        for f in 0..4 {
            pr[f] = lerp(
                demo.pressure[j].pressure[f],
                demo.pressure[j + 1].pressure[f],
                wp,
            );
        }
        if labelled {
            // Zero-order hold: the label of the last mocap sample at or before t.
            let k = if w >= 1.0 { i + 1 } else { i };
            labels.push(demo.mocap[k].label.unwrap_or(0));
        }
        times.push(t);
        positions.push(tips);
        capture_positions.push(captured);
        pressures.push(pr);
        object_pos.push([c.x, c.y, c.z]);
        object_q.push(q);
    }
    let h = ((settings.velocity_window_s * settings.rate_hz / 2.0).round() as usize).max(1);
    let mut velocities = vec![[[0.0; 3]; 4]; n];
    let mut series = Vec::with_capacity(n);
    let mut d = Vec::with_capacity(n);
    for f in 0..4 {
        for k in 0..3 {
            series.clear();
            series.extend(positions.iter().map(|p| p[f][k]));
            slope(&series, h, dt, &mut d);
            for (v, dv) in velocities.iter_mut().zip(&d) {
                v[f][k] = *dv;
            }
        }
    }
    let mut angular_velocities = vec![[[0.0; 3]; 4]; n];
    for s in 0..n {
        for f in 0..4 {
            let r = Vector3::from(positions[s][f]);
            let v = Vector3::from(velocities[s][f]);
            let r2 = r.norm_squared().max(1e-12);
            let w = r.cross(&v) / r2;
            angular_velocities[s][f] = [w.x, w.y, w.z];
        }
    }
    let mut object_twist = vec![[0.0; 6]; n];
    for k in 0..3 {
        series.clear();
        series.extend(object_pos.iter().map(|p| p[k]));
        slope(&series, h, dt, &mut d);
        for (tw, dv) in object_twist.iter_mut().zip(&d) {
            tw[k] = *dv;
        }
    }
    let mut qdot = vec![[0.0; 4]; n];
    for c in 0..4 {
        series.clear();
        series.extend(object_q.iter().map(|q| q[c]));
        slope(&series, h, dt, &mut d);
        for (qd, dv) in qdot.iter_mut().zip(&d) {
            qd[c] = *dv;
        }
    }
    for s in 0..n {
        // World-frame angular velocity ω = 2 q̇ q*.
        let q = Quaternion::new(
            object_q[s][0],
            object_q[s][1],
            object_q[s][2],
            object_q[s][3],
        );
        let qd = Quaternion::new(qdot[s][0], qdot[s][1], qdot[s][2], qdot[s][3]);
        let w = (qd * q.conjugate()) * 2.0 / q.norm_squared();
        object_twist[s][3] = w.i;
        object_twist[s][4] = w.j;
        object_twist[s][5] = w.k;
    }
    Ok(ProcessedDemonstration {
        name: demo.name.clone(),
        rate_hz: settings.rate_hz,
        times,
        positions,
        capture_positions,
        velocities,
        angular_velocities,
        pressures,
        object_twist,
        labels: labelled.then_some(labels),
    })
}
