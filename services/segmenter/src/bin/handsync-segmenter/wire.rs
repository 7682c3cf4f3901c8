//! The job on the wire (`handsync.v1.SegmentationJob`) ↔ the library's inputs.
//!
//! Convention for `Demonstration.sequences` (documented in the README):
//! * `sequences[0]`: ψ rows (`dim` values per step, row-major; `labels`, when given, one per
//!   step). With `dim = 16` it is the library's ψ = [ω₁, p₁, …, ω₄, p₄].
//! * `sequences[1]` (optional, only with `dim = 16` ψ): kinematics, `dim = 30` per step:
//!   ᵒx_i (thumb, index, middle, ring × 3, m), ᵒẋ_i (4 × 3, m/s), object twist (6). It lets the
//!   coordinator build the task plan (roles need fingertip speeds, attractors positions);
//!   without it the job still segments but the result carries no plan.

use handsync_proto::v1 as pb;
use handsync_segmenter::{
    EmissionModel, EmissionPrior, Observations, PSI_DIM, ProcessedDemonstration, SegmentSettings,
};

/// Values per kinematics row: object-frame positions (12), velocities (12), the object twist
/// (6), positions about the object's centre in capture axes (12).
pub const KINEMATICS_DIM: usize = 42;

/// A validated job, ready to run.
pub struct JobInput {
    /// Standardised ψ of every demonstration.
    pub observations: Observations,
    /// Full demonstrations when every one carried kinematics (plan possible).
    pub processed: Option<Vec<ProcessedDemonstration>>,
    /// Ground truth when every demonstration is labelled.
    pub labels: Option<Vec<Vec<usize>>>,
    pub settings: SegmentSettings,
}

/// Library settings from the wire settings: 0 means "the default".
pub fn settings_from(s: Option<&pb::SegmentationSettings>) -> Result<SegmentSettings, String> {
    let mut out = SegmentSettings::default();
    if let Some(s) = s {
        if s.truncation > 0 {
            out.sampler.truncation = s.truncation as usize;
        }
        if s.trials > 0 {
            out.protocol.trials = s.trials;
        }
        if s.iterations > 0 {
            out.sampler.iterations = s.iterations as usize;
        }
        out.protocol.seed = s.seed;
        out.sampler.emission = emission_from(s)?;
        let c = &mut out.sampler.concentrations;
        for (name, v, slot) in [
            ("alpha", s.alpha, &mut c.alpha),
            ("gamma", s.gamma, &mut c.gamma),
            ("kappa", s.kappa, &mut c.kappa),
        ] {
            if !v.is_finite() || v < 0.0 {
                return Err(format!("settings.{name} = {v}: must be finite and >= 0"));
            }
            if v > 0.0 {
                *slot = v;
            }
        }
    }
    out.sampler.burn_in = out.sampler.burn_in.min(out.sampler.iterations / 2);
    if out.protocol.trials > 10_000 {
        return Err(format!(
            "settings.trials = {}: at most 10000",
            out.protocol.trials
        ));
    }
    if out.sampler.iterations > 1_000_000 {
        return Err("settings.iterations: at most 1000000".into());
    }
    out.sampler.validate(PSI_DIM).map_err(|e| e.to_string())?;
    Ok(out)
}

/// The emission model of wire settings: unspecified (jobs from before the field) or GAUSSIAN
/// is Gaussian and needs `ar_order = 0`; AUTOREGRESSIVE needs `ar_order` in 1..=2.
pub fn emission_from(s: &pb::SegmentationSettings) -> Result<EmissionModel, String> {
    let model = match pb::EmissionModel::try_from(s.emission) {
        Ok(pb::EmissionModel::Unspecified | pb::EmissionModel::Gaussian) if s.ar_order == 0 => {
            EmissionModel::Gaussian
        }
        Ok(pb::EmissionModel::Unspecified | pb::EmissionModel::Gaussian) => {
            return Err(format!(
                "settings.ar_order = {} needs emission = EMISSION_MODEL_AUTOREGRESSIVE",
                s.ar_order
            ));
        }
        Ok(pb::EmissionModel::Autoregressive) => EmissionModel::Autoregressive {
            order: s.ar_order as usize,
        },
        Err(_) => return Err(format!("settings.emission = {}: unknown", s.emission)),
    };
    model
        .validate()
        .map_err(|e| format!("settings.ar_order: {e}"))?;
    Ok(model)
}

/// Wire settings from library settings (for `submit`).
pub fn settings_to(s: &SegmentSettings) -> pb::SegmentationSettings {
    let c = &s.sampler.concentrations;
    let (emission, ar_order) = match s.sampler.emission {
        EmissionModel::Gaussian => (pb::EmissionModel::Gaussian, 0),
        EmissionModel::Autoregressive { order } => {
            (pb::EmissionModel::Autoregressive, order as u32)
        }
    };
    pb::SegmentationSettings {
        truncation: s.sampler.truncation as u32,
        trials: s.protocol.trials,
        iterations: s.sampler.iterations as u32,
        seed: s.protocol.seed,
        alpha: c.alpha,
        gamma: c.gamma,
        kappa: c.kappa,
        emission: emission as i32,
        ar_order,
    }
}

fn rows(seq: &pb::Sequence, what: &str) -> Result<usize, String> {
    let dim = seq.dim as usize;
    if dim == 0 {
        return Err(format!("{what}: dim is 0"));
    }
    if seq.data.is_empty() || !seq.data.len().is_multiple_of(dim) {
        return Err(format!(
            "{what}: {} values is not a positive multiple of dim {dim}",
            seq.data.len()
        ));
    }
    if let Some(i) = seq.data.iter().position(|v| !v.is_finite()) {
        return Err(format!("{what}: value {i} is not finite ({})", seq.data[i]));
    }
    Ok(seq.data.len() / dim)
}

fn triple(v: &[f64]) -> [f64; 3] {
    [v[0], v[1], v[2]]
}

/// Validates a job and turns it into library inputs.
pub fn job_input(job: &pb::SegmentationJob) -> Result<JobInput, String> {
    let settings = settings_from(job.settings.as_ref())?;
    if job.demonstrations.is_empty() {
        return Err("job has no demonstrations".into());
    }
    // Samples × dim and the sampler's memory, checked before anything is copied or allocated.
    if let Some(first) = job.demonstrations.iter().find_map(|d| d.sequences.first())
        && first.dim > 0
    {
        let values: usize = job
            .demonstrations
            .iter()
            .filter_map(|d| d.sequences.first())
            .map(|s| s.data.len())
            .fold(0, usize::saturating_add);
        handsync_segmenter::check_size_for(
            values / first.dim as usize,
            first.dim as usize,
            settings.sampler.truncation,
            settings.sampler.emission,
        )
        .map_err(|e| e.to_string())?;
    }
    let mut psi = Vec::new();
    let mut labels = Vec::new();
    let mut processed = Vec::new();
    let mut dim = None;
    for (d, demo) in job.demonstrations.iter().enumerate() {
        let what = format!("demonstrations[{d}] ({:?})", demo.name);
        let Some(first) = demo.sequences.first() else {
            return Err(format!("{what}: no sequences"));
        };
        if demo.sequences.len() > 2 {
            return Err(format!(
                "{what}: {} sequences, expected ψ and optional kinematics",
                demo.sequences.len()
            ));
        }
        let n = rows(first, &format!("{what}.sequences[0]"))?;
        if *dim.get_or_insert(first.dim) != first.dim {
            return Err(format!(
                "{what}: ψ dim {} differs from the first demonstration's",
                first.dim
            ));
        }
        if !first.labels.is_empty() {
            if first.labels.len() != n {
                return Err(format!(
                    "{what}: {} labels for {n} steps",
                    first.labels.len()
                ));
            }
            labels.push(first.labels.iter().map(|&l| l as usize).collect::<Vec<_>>());
        }
        psi.push(first.data.clone());
        if let Some(kin) = demo.sequences.get(1) {
            if first.dim as usize != PSI_DIM || kin.dim as usize != KINEMATICS_DIM {
                return Err(format!(
                    "{what}: kinematics needs ψ dim {PSI_DIM} and kinematics dim {KINEMATICS_DIM}"
                ));
            }
            if rows(kin, &format!("{what}.sequences[1]"))? != n {
                return Err(format!("{what}: kinematics rows differ from ψ rows"));
            }
            if !(demo.rate_hz > 0.0 && demo.rate_hz.is_finite()) {
                return Err(format!("{what}: rate_hz {} must be positive", demo.rate_hz));
            }
            processed.push(processed_of(demo, first, kin, n, labels.last().cloned()));
        }
    }
    let dim = dim.unwrap_or(0) as usize;
    let observations = Observations::new(dim, psi)
        .map_err(|e| e.to_string())?
        .standardized();
    let mut settings = settings;
    if dim != PSI_DIM {
        settings.sampler.validate(dim).map_err(|e| e.to_string())?;
    }
    if let EmissionPrior::Explicit(_) = settings.sampler.emission_prior {
        settings.sampler.emission_prior = SegmentSettings::default().sampler.emission_prior;
    }
    let all_labels = labels.len() == job.demonstrations.len();
    let all_kin = processed.len() == job.demonstrations.len();
    Ok(JobInput {
        observations,
        processed: all_kin.then_some(processed),
        labels: all_labels.then_some(labels),
        settings,
    })
}

fn processed_of(
    demo: &pb::Demonstration,
    psi: &pb::Sequence,
    kin: &pb::Sequence,
    n: usize,
    labels: Option<Vec<usize>>,
) -> ProcessedDemonstration {
    let mut p = ProcessedDemonstration {
        name: demo.name.clone(),
        rate_hz: demo.rate_hz,
        times: (0..n).map(|t| t as f64 / demo.rate_hz).collect(),
        positions: Vec::with_capacity(n),
        capture_positions: Vec::with_capacity(n),
        velocities: Vec::with_capacity(n),
        angular_velocities: Vec::with_capacity(n),
        pressures: Vec::with_capacity(n),
        object_twist: Vec::with_capacity(n),
        labels,
    };
    for t in 0..n {
        let y = &psi.data[t * PSI_DIM..(t + 1) * PSI_DIM];
        let k = &kin.data[t * KINEMATICS_DIM..(t + 1) * KINEMATICS_DIM];
        p.angular_velocities
            .push(std::array::from_fn(|f| triple(&y[4 * f..])));
        p.pressures.push(std::array::from_fn(|f| y[4 * f + 3]));
        p.positions
            .push(std::array::from_fn(|f| triple(&k[3 * f..])));
        p.velocities
            .push(std::array::from_fn(|f| triple(&k[12 + 3 * f..])));
        p.object_twist.push(std::array::from_fn(|c| k[24 + c]));
        p.capture_positions
            .push(std::array::from_fn(|f| triple(&k[30 + 3 * f..])));
    }
    p
}

/// A processed demonstration on the wire: ψ (with labels) and kinematics.
pub fn demonstration_to(d: &ProcessedDemonstration) -> pb::Demonstration {
    let mut kin = Vec::with_capacity(d.len() * KINEMATICS_DIM);
    for t in 0..d.len() {
        kin.extend(d.positions[t].iter().flatten());
        kin.extend(d.velocities[t].iter().flatten());
        kin.extend(d.object_twist[t]);
        kin.extend(d.capture_positions[t].iter().flatten());
    }
    pb::Demonstration {
        header: None,
        name: d.name.clone(),
        rate_hz: d.rate_hz,
        sequences: vec![
            pb::Sequence {
                dim: PSI_DIM as u32,
                data: d.psi(),
                labels: d
                    .labels
                    .as_ref()
                    .map(|l| l.iter().map(|&v| v as u32).collect())
                    .unwrap_or_default(),
            },
            pb::Sequence {
                dim: KINEMATICS_DIM as u32,
                data: kin,
                labels: vec![],
            },
        ],
        synthetic: false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use handsync_segmenter::{ObservationSettings, SyntheticGaiting, process_demonstration};

    #[test]
    fn zero_settings_mean_the_defaults() {
        let s = settings_from(Some(&pb::SegmentationSettings {
            iterations: 40,
            ..Default::default()
        }))
        .unwrap();
        let d = SegmentSettings::default();
        assert_eq!(s.sampler.truncation, d.sampler.truncation);
        assert_eq!(s.protocol.trials, d.protocol.trials);
        assert_eq!(s.sampler.concentrations, d.sampler.concentrations);
        assert_eq!((s.sampler.iterations, s.sampler.burn_in), (40, 20));
    }

    #[test]
    fn a_job_beyond_samples_times_dim_is_refused_before_copying() {
        let seq = |rows: usize, dim: u32| pb::Sequence {
            dim,
            data: vec![0.5; rows * dim as usize],
            ..Default::default()
        };
        let job = |rows: usize, truncation: u32| pb::SegmentationJob {
            demonstrations: vec![pb::Demonstration {
                name: "big".into(),
                sequences: vec![seq(rows, 4)],
                ..Default::default()
            }],
            settings: Some(pb::SegmentationSettings {
                truncation,
                ..Default::default()
            }),
            ..Default::default()
        };
        let e = job_input(&job(1_100_000, 10))
            .err()
            .expect("too many values");
        assert!(e.contains("job too large") && e.contains("values"), "{e}");
        let e = job_input(&job(300_000, 1000))
            .err()
            .expect("too much memory");
        assert!(e.contains("MiB"), "{e}");
    }

    #[test]
    fn bad_settings_are_rejected() {
        for bad in [
            pb::SegmentationSettings {
                kappa: -1.0,
                ..Default::default()
            },
            pb::SegmentationSettings {
                alpha: f64::NAN,
                ..Default::default()
            },
            pb::SegmentationSettings {
                trials: 1_000_000,
                ..Default::default()
            },
        ] {
            assert!(settings_from(Some(&bad)).is_err(), "{bad:?}");
        }
    }

    #[test]
    fn the_emission_model_crosses_the_wire() {
        for model in [
            EmissionModel::Gaussian,
            EmissionModel::Autoregressive { order: 1 },
            EmissionModel::Autoregressive { order: 2 },
        ] {
            let mut s = SegmentSettings::default();
            s.sampler.emission = model;
            let back = settings_from(Some(&settings_to(&s))).unwrap();
            assert_eq!(back.sampler.emission, model);
        }
        // A job from before the field: Gaussian.
        let old = settings_from(Some(&pb::SegmentationSettings::default())).unwrap();
        assert_eq!(old.sampler.emission, EmissionModel::Gaussian);
        for (emission, ar_order, why) in [
            (
                pb::EmissionModel::Autoregressive as i32,
                0,
                "must be in 1..=2",
            ),
            (
                pb::EmissionModel::Autoregressive as i32,
                3,
                "must be in 1..=2",
            ),
            (pb::EmissionModel::Gaussian as i32, 1, "needs emission"),
            (pb::EmissionModel::Unspecified as i32, 2, "needs emission"),
            (7, 0, "unknown"),
        ] {
            let e = settings_from(Some(&pb::SegmentationSettings {
                emission,
                ar_order,
                ..Default::default()
            }))
            .expect_err("refused");
            assert!(e.contains(why), "{emission}/{ar_order}: {e}");
        }
    }

    #[test]
    fn a_processed_demonstration_survives_the_wire() {
        let raw = SyntheticGaiting {
            cycles: 1,
            ..Default::default()
        }
        .generate("d");
        let p = process_demonstration(&raw, &ObservationSettings::default()).unwrap();
        let job = pb::SegmentationJob {
            demonstrations: vec![demonstration_to(&p)],
            ..Default::default()
        };
        let input = job_input(&job).unwrap();
        let back = &input.processed.as_ref().unwrap()[0];
        assert_eq!(back.psi(), p.psi());
        assert_eq!(back.positions, p.positions);
        assert_eq!(back.velocities, p.velocities);
        assert_eq!(back.object_twist, p.object_twist);
        assert_eq!(back.labels, p.labels);
        assert_eq!(input.labels.as_ref().map(Vec::len), Some(1));
        assert_eq!(input.observations.total_len(), p.len());
    }
}
