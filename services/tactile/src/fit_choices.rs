//! Two training-only choices of [`crate::FitOptions`] (issue 19, part 2), neither of which changes
//! what a saved model stores or how it runs: how the input standardisation's σ is fitted, and
//! which loss the optimiser minimises.

use serde::{Deserialize, Serialize};
use tch::{Kind, Tensor};

use crate::TactileError;

/// How σ of the input standardisation (t(ρ) − μ)/σ is fitted (μ is always per feature).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Standardise {
    /// σ of each feature (the paper's): a quiet electrode is amplified to unit spread.
    #[default]
    PerFeature,
    /// One σ for all features (the root mean of their variances): the electrodes keep their
    /// relative sizes, so a quiet electrode's noise is not amplified. Stored as the same σ
    /// repeated, so the model file's format does not change.
    Global,
}

/// What the optimiser minimises between the unit prediction and the unit label.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Loss {
    /// The mean absolute angle atan2(‖a×b‖, a·b) (Table IV's metric; bounded gradient near 0).
    #[default]
    Angle,
    /// The mean of 1 − a·b (≈ θ²/2: large errors weigh more, small ones less).
    Cosine,
}

impl Standardise {
    /// The name on the command line and in the JSON.
    pub fn name(self) -> &'static str {
        match self {
            Standardise::PerFeature => "per-feature",
            Standardise::Global => "global",
        }
    }
}

impl Loss {
    /// The name on the command line and in the JSON.
    pub fn name(self) -> &'static str {
        match self {
            Loss::Angle => "angle",
            Loss::Cosine => "cosine",
        }
    }

    /// The loss (radians for the angle) between the rows of unit `pred` ((n × 3), or
    /// (K × n × 3) for an ensemble's members) and unit `target` (n × 3).
    pub(crate) fn of(self, pred: &Tensor, target: &Tensor) -> Tensor {
        let target = target.expand_as(pred);
        let last = [-1i64];
        let dot = (pred * &target).sum_dim_intlist(last.as_slice(), false, Kind::Float);
        match self {
            Loss::Angle => {
                let cross = pred.linalg_cross(&target, -1);
                let sin = ((&cross * &cross).sum_dim_intlist(last.as_slice(), false, Kind::Float)
                    + 1e-12)
                    .sqrt();
                sin.atan2(&dot).mean(Kind::Float)
            }
            Loss::Cosine => (dot.neg() + 1.0).mean(Kind::Float),
        }
    }
}

macro_rules! named_choice {
    ($t:ty, $what:literal, [$($v:expr),+]) => {
        impl std::fmt::Display for $t {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str(self.name())
            }
        }

        impl std::str::FromStr for $t {
            type Err = TactileError;

            fn from_str(s: &str) -> Result<Self, Self::Err> {
                let all = [$($v),+];
                all.into_iter().find(|c| c.name() == s).ok_or_else(|| {
                    let names: Vec<&str> = all.iter().map(|c| c.name()).collect();
                    TactileError::Invalid(format!(
                        concat!("unknown ", $what, " {:?}, expected one of {}"),
                        s,
                        names.join(", ")
                    ))
                })
            }
        }
    };
}

named_choice!(
    Standardise,
    "standardisation",
    [Standardise::PerFeature, Standardise::Global]
);
named_choice!(Loss, "loss", [Loss::Angle, Loss::Cosine]);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn losses_are_zero_on_the_label_and_grow_with_the_angle() {
        let target = Tensor::from_slice(&[0f32, 0.0, 1.0]).view([1, 3]);
        let at = |deg: f64| {
            let r = deg.to_radians();
            Tensor::from_slice(&[r.sin() as f32, 0.0, r.cos() as f32]).view([1, 3])
        };
        for loss in [Loss::Angle, Loss::Cosine] {
            let l0 = loss.of(&at(0.0), &target).double_value(&[]);
            let l5 = loss.of(&at(5.0), &target).double_value(&[]);
            let l30 = loss.of(&at(30.0), &target).double_value(&[]);
            assert!(
                l0.abs() < 1e-5 && l0 < l5 && l5 < l30,
                "{loss}: {l0} {l5} {l30}"
            );
        }
        let a = Loss::Angle.of(&at(30.0), &target).double_value(&[]);
        assert!((a - 30f64.to_radians()).abs() < 1e-5);
    }

    #[test]
    fn names_round_trip() {
        for s in [Standardise::PerFeature, Standardise::Global] {
            assert_eq!(s.name().parse::<Standardise>().unwrap(), s);
        }
        for l in [Loss::Angle, Loss::Cosine] {
            assert_eq!(l.name().parse::<Loss>().unwrap(), l);
        }
        assert!(
            "mse"
                .parse::<Loss>()
                .unwrap_err()
                .to_string()
                .contains("angle, cosine")
        );
    }
}
