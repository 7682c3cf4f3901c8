//! Table IV protocol: 75/25 train/test split repeated over folds, absolute angle error in
//! degrees (mean ± std) on training and test sets, for a random split (the paper's) and a
//! blocked split (contiguous chunks held out, since consecutive rows are correlated); an
//! optional grid search over hidden layers {1, 2, 3} × width {50, 100, 200}.

use indicatif::{ProgressBar, ProgressStyle};
use serde::{Deserialize, Serialize};

use crate::TactileError;
use crate::dataset::{Dataset, EpisodeOptions, retare_per_episode};
use crate::metrics::{MeanStd, angle_deg};
use crate::network::{Architecture, ContactNormalNet};
use crate::splits::{Split, blocked_splits, random_splits};
use crate::training::{FitOptions, angle_errors, fit};

/// What to run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainOptions {
    /// Folds per split kind (random and blocked).
    pub folds: usize,
    /// Share of the samples held out for testing in each fold.
    pub test_fraction: f64,
    /// Grid search over layers × width before the folds (else `architecture` is used).
    pub grid: bool,
    /// Random folds per grid cell (the grid is scored on mean test error).
    pub grid_folds: usize,
    /// The network's shape without a grid search.
    pub architecture: Architecture,
    /// Optimiser settings.
    pub fit: FitOptions,
    /// Seed of the random splits.
    pub split_seed: u64,
    /// Show progress bars on stderr.
    pub progress: bool,
    /// Re-tare every contact episode by its onset before anything else (train and test rows
    /// alike: the inputs as the service's tare at rest gives them; `dataset::retare_per_episode`).
    #[serde(default)]
    pub retare: Option<EpisodeOptions>,
}

impl Default for TrainOptions {
    fn default() -> Self {
        TrainOptions {
            folds: 20,
            test_fraction: 0.25,
            grid: false,
            grid_folds: 3,
            architecture: Architecture::PAPER,
            fit: FitOptions::default(),
            split_seed: 42,
            progress: true,
            retare: None,
        }
    }
}

/// Errors of one split kind over all its folds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SplitReport {
    /// `random` or `blocked`.
    pub kind: String,
    /// Folds run.
    pub folds: usize,
    /// Pooled over every sample of every fold: mean ± std of the absolute angle error (°).
    pub train: MeanStd,
    /// The same on the test samples.
    pub test: MeanStd,
    /// Fold-to-fold spread: mean ± std of the per-fold mean errors (°).
    pub train_fold_means: MeanStd,
    /// The same on the test samples.
    pub test_fold_means: MeanStd,
    /// Each fold's mean test error (°), in fold order: the folds are the same for every
    /// choice, so two choices compare fold by fold (absent in older reports).
    #[serde(default)]
    pub test_fold_each: Vec<f64>,
    /// Test error of the best constant guess (the training set's mean normal), for scale.
    pub baseline_test: MeanStd,
}

/// One grid cell.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GridRow {
    /// The cell's shape.
    pub architecture: Architecture,
    /// Its training error (°).
    pub train: MeanStd,
    /// Its test error (°).
    pub test: MeanStd,
}

/// The whole report.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainReport {
    /// Where the data came from.
    pub data_source: String,
    /// SHA-256 of the data (hex).
    pub data_sha256: String,
    /// Number of samples.
    pub samples: usize,
    /// Whether the data were SYNTHETIC.
    pub synthetic: bool,
    /// The shape trained (the grid's best, or as given).
    pub architecture: Architecture,
    /// What was run.
    pub options: TrainOptions,
    /// The grid search's cells (empty without one).
    pub grid: Vec<GridRow>,
    /// Random folds.
    pub random: SplitReport,
    /// Blocked folds (one contiguous test window per fold).
    pub blocked: SplitReport,
    /// Error of the final model (trained on all samples) on those same samples.
    pub final_fit: MeanStd,
}

fn bar(total: u64, label: &str, show: bool) -> ProgressBar {
    if !show {
        return ProgressBar::hidden();
    }
    let pb = ProgressBar::new(total);
    if let Ok(style) = ProgressStyle::with_template(
        "{prefix:>22} [{bar:30}] {pos}/{len} epochs {elapsed} eta {eta}",
    ) {
        pb.set_style(style.progress_chars("=> "));
    }
    pb.set_prefix(label.to_string());
    pb
}

fn run_folds(
    data: &Dataset,
    architecture: Architecture,
    splits: &[Split],
    fit_options: &FitOptions,
    pb: &ProgressBar,
    kind: &str,
) -> Result<SplitReport, TactileError> {
    let (mut train_all, mut test_all) = (Vec::new(), Vec::new());
    let (mut train_means, mut test_means) = (Vec::new(), Vec::new());
    let mut baseline = Vec::new();
    for (k, split) in splits.iter().enumerate() {
        // early stopping holds out the LAST training rows: put them in time order
        let mut train_rows = split.train.clone();
        if fit_options.validation_fraction > 0.0 {
            train_rows.sort_unstable();
        }
        let train = data.select(&train_rows);
        let test = data.select(&split.test);
        let options = FitOptions {
            seed: fit_options.seed.wrapping_add(k as u64),
            ..*fit_options
        };
        let mut mean_normal = [0f32; 3];
        for s in &train {
            for (m, v) in mean_normal.iter_mut().zip(s.normal) {
                *m += v;
            }
        }
        baseline.extend(test.iter().map(|s| angle_deg(mean_normal, s.normal)));
        let net = fit(architecture, &train, &options, |_| pb.inc(1))?;
        let tr = angle_errors(&net, &train)?;
        let te = angle_errors(&net, &test)?;
        train_means.push(MeanStd::of(&tr).mean);
        test_means.push(MeanStd::of(&te).mean);
        train_all.extend(tr);
        test_all.extend(te);
    }
    Ok(SplitReport {
        kind: kind.to_string(),
        folds: splits.len(),
        train: MeanStd::of(&train_all),
        test: MeanStd::of(&test_all),
        train_fold_means: MeanStd::of(&train_means),
        test_fold_means: MeanStd::of(&test_means),
        test_fold_each: test_means,
        baseline_test: MeanStd::of(&baseline),
    })
}

/// The grid of Appendix C: hidden layers {1, 2, 3} × neurons {50, 100, 200}.
pub const GRID: [Architecture; 9] = {
    let mut g = [Architecture::PAPER; 9];
    let widths = [50, 100, 200];
    let mut k = 0;
    while k < 9 {
        g[k] = Architecture {
            hidden_layers: k / 3 + 1,
            width: widths[k % 3],
            members: 1,
        };
        k += 1;
    }
    g
};

/// Runs the protocol on `data` and returns the report and the final model (the selected
/// architecture trained on every sample; it is what gets saved).
pub fn train_report(
    data: &Dataset,
    options: &TrainOptions,
) -> Result<(TrainReport, ContactNormalNet), TactileError> {
    if data.len() < 8 {
        return Err(TactileError::TooSmall(format!("{} samples", data.len())));
    }
    if options.folds == 0 || !(0.0 < options.test_fraction && options.test_fraction < 1.0) {
        return Err(TactileError::Invalid(
            "folds must be > 0 and the test fraction in (0, 1)".into(),
        ));
    }
    let retared;
    let data = match &options.retare {
        Some(episodes) => {
            retared = Dataset {
                samples: retare_per_episode(&data.samples, episodes)?,
                ..data.clone()
            };
            &retared
        }
        None => data,
    };
    let epochs = options.fit.epochs as u64;
    let n = data.len();
    let mut grid = Vec::new();
    let mut architecture = options.architecture;
    if options.grid {
        let splits = random_splits(
            n,
            options.grid_folds,
            options.test_fraction,
            options.split_seed,
        );
        let pb = bar(
            epochs * (GRID.len() * splits.len()) as u64,
            "grid search",
            options.progress,
        );
        for arch in GRID {
            let r = run_folds(data, arch, &splits, &options.fit, &pb, "grid")?;
            grid.push(GridRow {
                architecture: arch,
                train: r.train,
                test: r.test,
            });
        }
        pb.finish();
        if let Some(best) = grid
            .iter()
            .min_by(|a, b| a.test.mean.total_cmp(&b.test.mean))
        {
            architecture = best.architecture;
        }
    }
    let folds = options.folds as u64;
    let pb = bar(epochs * folds, "random 75/25 folds", options.progress);
    let random = run_folds(
        data,
        architecture,
        &random_splits(n, options.folds, options.test_fraction, options.split_seed),
        &options.fit,
        &pb,
        "random",
    )?;
    pb.finish();
    let pb = bar(epochs * folds, "blocked 75/25 folds", options.progress);
    let blocked = run_folds(
        data,
        architecture,
        &blocked_splits(n, options.folds, options.test_fraction),
        &options.fit,
        &pb,
        "blocked",
    )?;
    pb.finish();
    let pb = bar(epochs, "final model (all rows)", options.progress);
    let net = fit(architecture, &data.samples, &options.fit, |_| pb.inc(1))?;
    pb.finish();
    let final_fit = MeanStd::of(&angle_errors(&net, &data.samples)?);
    Ok((
        TrainReport {
            data_source: data.source.clone(),
            data_sha256: data.sha256.clone(),
            samples: n,
            synthetic: data.synthetic,
            architecture,
            options: options.clone(),
            grid,
            random,
            blocked,
            final_fit,
        },
        net,
    ))
}

impl TrainReport {
    /// The report as text: Table IV's columns, one row per split kind, then the grid.
    pub fn to_table(&self) -> String {
        let mut s = String::new();
        let label = if self.synthetic { " (SYNTHETIC)" } else { "" };
        s.push_str(&format!(
            "data: {}{label}\n  {} samples, sha256 {}\n",
            self.data_source, self.samples, self.data_sha256
        ));
        s.push_str(&format!(
            "protocol: {} folds, {:.0}/{:.0} train/test, {} epochs, batch {}, Adam lr {}\n",
            self.options.folds,
            100.0 * (1.0 - self.options.test_fraction),
            100.0 * self.options.test_fraction,
            self.options.fit.epochs,
            self.options.fit.batch_size,
            self.options.fit.learning_rate
        ));
        let f = &self.options.fit;
        s.push_str(&format!(
            "generalisation: weight decay {}, gain σ {}, drift σ {} (raw), noise σ {} (×σₑ), \
             early stopping on the last {:.0} % of the training rows, re-tare per episode: {}, \
             input transform: {}, standardise: {}, loss: {}\n\n",
            f.weight_decay,
            f.gain_std,
            f.drift_std,
            f.noise_std,
            100.0 * f.validation_fraction,
            if self.options.retare.is_some() {
                "yes"
            } else {
                "no"
            },
            f.input,
            f.standardise,
            f.loss
        ));
        s.push_str("split    hidden layers  neurons  training set abs. error  test set abs. error  (fold means: train / test)\n");
        for r in [&self.random, &self.blocked] {
            s.push_str(&format!(
                "{:<8} {:>13}  {:>7}  {:>23}  {:>19}  ({} / {})\n",
                r.kind,
                self.architecture.hidden_layers,
                self.architecture.width,
                r.train.to_string(),
                r.test.to_string(),
                r.train_fold_means,
                r.test_fold_means
            ));
        }
        s.push_str("paper    (Table IV)         2      200            1.81° ± 1.40°        5.70° ± 1.90°\n");
        s.push_str(&format!(
            "constant guess (training mean normal) on the test sets: random {}, blocked {}\n",
            self.random.baseline_test, self.blocked.baseline_test
        ));
        if !self.grid.is_empty() {
            s.push_str(&format!(
                "\ngrid search ({} random folds each, selected by mean test error):\n",
                self.options.grid_folds
            ));
            for g in &self.grid {
                s.push_str(&format!(
                    "  {:>5}  train {:>15}  test {:>15}{}\n",
                    g.architecture.to_string(),
                    g.train.to_string(),
                    g.test.to_string(),
                    if g.architecture == self.architecture {
                        "  ← selected"
                    } else {
                        ""
                    }
                ));
            }
        }
        s.push_str(&format!(
            "\nfinal model ({}, all {} samples): {} on its own training data\n",
            self.architecture, self.samples, self.final_fit
        ));
        s
    }
}
