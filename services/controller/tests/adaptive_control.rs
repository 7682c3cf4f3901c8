//! MRAC (Eq. 11, 13, 14) on a SYNTHETIC uncertain linear joint plant (a labelled test plant,
//! not the Allegro): M q̈ + D_p q̇ + K_p q = τ with a coupled inertia M, unknown to the
//! controller. The adaptive gains start at zero (the paper's Section VII-A1); the tracking error
//! of a periodic joint reference must fall as the gains adapt.

use handsync_controller::{
    AdaptationForm, AdaptationParams, AdaptiveGains, AdaptiveLaw, JointState, JointVector,
    ReferenceModel, joint_state,
};
use nalgebra::Matrix4;

/// The labelled test plant.
struct TestPlant {
    m_inv: Matrix4<f64>,
    damping: Matrix4<f64>,
    stiffness: Matrix4<f64>,
    q: JointVector,
    qd: JointVector,
}

impl TestPlant {
    fn new(scale: f64) -> Self {
        let m = Matrix4::new(
            2.0, 0.3, 0.1, 0.0, //
            0.3, 1.5, 0.2, 0.05, //
            0.1, 0.2, 1.0, 0.1, //
            0.0, 0.05, 0.1, 0.6,
        ) * (1e-3 * scale);
        Self {
            m_inv: m.try_inverse().unwrap(),
            damping: Matrix4::from_diagonal(&JointVector::new(0.03, 0.02, 0.02, 0.01)),
            stiffness: Matrix4::from_diagonal(&JointVector::new(0.02, 0.01, 0.01, 0.005)),
            q: JointVector::new(0.1, 0.4, 0.3, 0.2),
            qd: JointVector::zeros(),
        }
    }

    /// Semi-implicit Euler with 10 sub-steps per control period.
    fn advance(&mut self, tau: &JointVector, dt: f64) {
        let h = dt / 10.0;
        for _ in 0..10 {
            let qdd = self.m_inv * (tau - self.damping * self.qd - self.stiffness * self.q);
            self.qd += qdd * h;
            self.q += self.qd * h;
        }
    }
}

fn desired(t: f64) -> JointState {
    let w = std::f64::consts::TAU * 0.5;
    let mut q = JointVector::zeros();
    let mut qd = JointVector::zeros();
    for j in 0..4 {
        let phase = j as f64 * 0.7;
        q[j] = 0.5 + 0.3 * (w * t + phase).sin();
        qd[j] = 0.3 * w * (w * t + phase).cos();
    }
    joint_state(&q, &qd)
}

/// RMS of ‖ζ − ζ^d‖ over consecutive windows of `window` seconds.
fn run(form: AdaptationForm, scale: f64, seconds: f64, window: f64) -> Vec<f64> {
    let dt = 1e-3;
    let model = ReferenceModel::default();
    // This synthetic plant (inertias 0.3–4 g·m², no damping) was tuned with Λ = 0.05; the
    // default (1.0) is tuned for the simulated Allegro hand, whose 0.1 N·m·s/rad joint damping
    // this plant lacks.
    // The authors' form clips ‖e‖ to e_max = 0.1, so its gradient is up to ~20× smaller here
    // (errors ≈ 2 at the start): it runs at the default rate.
    let rate = match form {
        AdaptationForm::Printed => 0.05,
        AdaptationForm::Authors => AdaptationParams::default().lambda_r[0],
    };
    let params = AdaptationParams {
        form,
        lambda_zeta: [rate; 4],
        lambda_r: [rate; 4],
        ..AdaptationParams::default()
    };
    let mut law = AdaptiveLaw::new(model, params, AdaptiveGains::default()).unwrap();
    let mut plant = TestPlant::new(scale);
    law.reset(&joint_state(&plant.q, &plant.qd));
    let steps = (seconds / dt) as usize;
    let per_window = (window / dt) as usize;
    let mut out = Vec::new();
    let mut acc = 0.0;
    for k in 0..steps {
        let t = k as f64 * dt;
        let zd = desired(t);
        let r = model.regulation_signal(&zd);
        let zeta = joint_state(&plant.q, &plant.qd);
        let tau = law.control(&zeta, &r);
        law.update(&zeta, &r, dt);
        plant.advance(&tau, dt);
        acc += (zeta - zd).norm_squared();
        if (k + 1) % per_window == 0 {
            out.push((acc / per_window as f64).sqrt());
            acc = 0.0;
        }
        assert!(law.gains().is_finite());
    }
    out
}

#[test]
fn adaptation_reduces_tracking_error() {
    for form in [AdaptationForm::Authors, AdaptationForm::Printed] {
        for scale in [0.5, 1.0, 2.0] {
            let rms = run(form, scale, 20.0, 2.0);
            eprintln!("{form:?}, plant scale {scale}: windowed RMS ‖ζ − ζ^d‖ = {rms:.4?}");
            let first = rms[0];
            let last = *rms.last().unwrap();
            assert!(
                last < 0.25 * first,
                "{form:?}, scale {scale}: first {first}, last {last}"
            );
        }
    }
}
