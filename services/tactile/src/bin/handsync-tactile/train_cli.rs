//! `handsync-tactile train` (and `handsync tactile train`, which flattens [`TrainArgs`]): load a
//! CSV (or generate SYNTHETIC data), run [`train_report`], print the Table IV report, save the
//! final model under `models/tactile/`.

use std::path::{Path, PathBuf};

use handsync_hand::HandModel;
use handsync_hand::biotac::BiotacParams;

use handsync_tactile::dataset::{
    EpisodeOptions, LoadOptions, SyntheticOptions, load_csv, synthetic_dataset,
};
use handsync_tactile::{
    Architecture, ELECTRODE_COUNT, FitOptions, InputTransform, Loss, SavedModel, Standardise,
    TactileError, TrainOptions, TrainReport, train_report,
};

/// The shared BioTac recording: `$HANDSYNC_SHARED_DIR/data/biotac/trial1.csv`, by default
/// `<repo>/../shared/data/biotac/trial1.csv`.
pub fn default_biotac_csv() -> PathBuf {
    let shared = std::env::var_os("HANDSYNC_SHARED_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared")));
    shared.join("data/biotac/trial1.csv")
}

/// The repository's `models/tactile/` folder.
pub fn default_model_dir() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/tactile"))
}

/// Arguments of `train`.
#[derive(Debug, Clone, clap::Args)]
pub struct TrainArgs {
    /// CSV of e1..e19,nx,ny,nz (or the raw quaternion form); default: the shared BioTac trial.
    #[arg(long, conflicts_with = "synthetic")]
    pub data: Option<PathBuf>,
    /// Train on this many SYNTHETIC samples from the BioTac forward model instead.
    #[arg(long)]
    pub synthetic: Option<usize>,
    /// Skip bad CSV rows (they are listed) instead of failing.
    #[arg(long)]
    pub skip_bad_rows: bool,
    /// 75/25 folds of each split kind (Table IV: 20).
    #[arg(long, default_value_t = 20)]
    pub folds: usize,
    /// Grid search over hidden layers {1,2,3} × width {50,100,200} first.
    #[arg(long)]
    pub grid: bool,
    /// Random folds per grid cell.
    #[arg(long, default_value_t = 3)]
    pub grid_folds: usize,
    /// Hidden layers (without --grid).
    #[arg(long, default_value_t = 2)]
    pub layers: usize,
    /// Neurons per hidden layer (without --grid).
    #[arg(long, default_value_t = 200)]
    pub width: usize,
    /// Epochs (80: the lowest blocked-split error of a single network measured).
    #[arg(long, default_value_t = 80)]
    pub epochs: usize,
    #[arg(long, default_value_t = FitOptions::default().batch_size)]
    pub batch: usize,
    #[arg(long, default_value_t = FitOptions::default().learning_rate)]
    pub lr: f64,
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Ensemble members (networks averaged; batched in one forward pass). 5 × 2 × 200 had the
    /// lowest blocked-split error measured but costs 2.2–2.8× the single network's batch-4
    /// inference (services/tactile/README.md), too much for the 30 µs budget to be shown, so 1
    /// (the paper's) stays the default.
    #[arg(long, default_value_t = 1)]
    pub members: usize,
    /// Adam weight decay (L2).
    #[arg(long, default_value_t = 0.0)]
    pub weight_decay: f64,
    /// Gain augmentation: σ of the per-sample scale 1 + N(0, σ²) of the electrodes.
    #[arg(long, default_value_t = 0.0)]
    pub gain_std: f64,
    /// Drift augmentation: σ of a per-sample baseline offset per electrode (raw units).
    #[arg(long, default_value_t = 0.0)]
    pub drift_std: f64,
    /// Noise augmentation: σ of white noise per electrode, in units of its spread.
    #[arg(long, default_value_t = 0.0)]
    pub noise_std: f64,
    /// Early stopping on the last (contiguous) fraction of the training rows, e.g. 0.15.
    #[arg(long, default_value_t = 0.0)]
    pub validation: f64,
    /// Per-sample input transform before the standardisation: raw, l2 (ρ/‖ρ‖₂), l2-log-norm
    /// (and ln‖ρ‖₂), l1, l1-log-norm, mean-residual (ρ − ρ̄), mean-residual-l2. Saved with the
    /// model; the service and `eval` apply it the same way.
    #[arg(long, default_value_t = InputTransform::Raw)]
    pub input: InputTransform,
    /// σ of the input standardisation: per-feature (each input to unit spread) or global (one
    /// σ for all, keeping the electrodes' relative sizes). Training only; the file format is
    /// the same.
    #[arg(long, default_value_t = Standardise::PerFeature)]
    pub standardise: Standardise,
    /// Loss: angle (mean absolute angle, the reported metric) or cosine (mean 1 − cos).
    #[arg(long, default_value_t = Loss::Angle)]
    pub loss: Loss,
    /// Re-tare each contact episode by its first rows (recordings without resting rows).
    #[arg(long)]
    pub retare: bool,
    /// Where the model goes (default: <repo>/models/tactile).
    #[arg(long)]
    pub out_dir: Option<PathBuf>,
    /// Model file stem (default: biotac_trial1, or synthetic for --synthetic).
    #[arg(long)]
    pub name: Option<String>,
    /// Do not save the model.
    #[arg(long)]
    pub no_save: bool,
    /// No progress bars.
    #[arg(long)]
    pub quiet: bool,
    /// libtorch intra-op threads (1: a small network trains fastest on one, and a busy
    /// machine is not oversubscribed).
    #[arg(long, default_value_t = 1)]
    pub threads: usize,
    /// Also write the report as JSON to this file.
    #[arg(long)]
    pub report_json: Option<PathBuf>,
}

/// What a `train` run produced.
#[derive(Debug)]
pub struct TrainOutcome {
    pub report: TrainReport,
    pub saved: Option<PathBuf>,
}

/// Runs `train` (see the module docs).
pub fn run_train(args: &TrainArgs) -> Result<TrainOutcome, TactileError> {
    tch::set_num_threads(args.threads.max(1) as i32);
    let (dataset, rest) = match args.synthetic {
        Some(n) => {
            let hand = HandModel::allegro_left();
            let params = BiotacParams::default();
            let data = synthetic_dataset(
                &hand,
                params,
                SyntheticOptions {
                    samples: n,
                    seed: args.seed.wrapping_add(1),
                    ..Default::default()
                },
            )?;
            // the forward model's resting values, for the service's tare
            let model = handsync_hand::biotac::BiotacModel::new(
                hand.fingertip_capsule(handsync_hand::Finger::Index),
                nalgebra::Vector3::x(),
                params,
                0,
            );
            let rest: Vec<f32> = model.baselines().iter().map(|v| *v as f32).collect();
            debug_assert_eq!(rest.len(), ELECTRODE_COUNT);
            (data, (Some(rest), Some(params.pressure_baseline)))
        }
        None => {
            let path = args.data.clone().unwrap_or_else(default_biotac_csv);
            let data = load_csv(
                &path,
                LoadOptions {
                    skip_bad_rows: args.skip_bad_rows,
                    unit_tolerance: None,
                },
            )?;
            (data, (None, None))
        }
    };
    for bad in &dataset.skipped {
        eprintln!("skipped {bad}");
    }
    let options = TrainOptions {
        folds: args.folds,
        grid: args.grid,
        grid_folds: args.grid_folds,
        architecture: Architecture {
            hidden_layers: args.layers,
            width: args.width,
            members: args.members,
        },
        fit: FitOptions {
            epochs: args.epochs,
            batch_size: args.batch,
            learning_rate: args.lr,
            seed: args.seed,
            weight_decay: args.weight_decay,
            gain_std: args.gain_std,
            drift_std: args.drift_std,
            noise_std: args.noise_std,
            validation_fraction: args.validation,
            input: args.input,
            standardise: args.standardise,
            loss: args.loss,
        },
        progress: !args.quiet,
        retare: args.retare.then(EpisodeOptions::default),
        ..Default::default()
    };
    let (mut report, net) = train_report(&dataset, &options)?;
    // The report goes into committed files too (the model's metadata, --report-json).
    let source = display_source(&dataset.source);
    report.data_source = source.clone();
    if let Some(path) = &args.report_json {
        let text = serde_json::to_string_pretty(&report).map_err(|e| TactileError::Metadata {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        std::fs::write(path, text + "\n").map_err(|source| TactileError::Io {
            path: path.display().to_string(),
            source,
        })?;
    }
    let saved = if args.no_save {
        None
    } else {
        let dir = args.out_dir.clone().unwrap_or_else(default_model_dir);
        let default_name = if dataset.synthetic {
            "synthetic"
        } else {
            "biotac_trial1"
        };
        let name = args.name.as_deref().unwrap_or(default_name);
        Some(SavedModel::save(
            &net,
            &dir,
            name,
            Some(&report),
            (&source, &dataset.sha256, dataset.synthetic),
            rest,
        )?)
    };
    Ok(TrainOutcome { report, saved })
}

/// A data path as stored in metadata: relative to the repository when it is inside or next to
/// it (`../shared/...`), so committed metadata holds no machine paths.
fn display_source(source: &str) -> String {
    let repo = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."));
    let (Ok(repo), Ok(path)) = (repo.canonicalize(), Path::new(source).canonicalize()) else {
        return source.to_string();
    };
    if let Ok(rel) = path.strip_prefix(&repo) {
        return rel.display().to_string();
    }
    if let Some(parent) = repo.parent()
        && let Ok(rel) = path.strip_prefix(parent)
    {
        return format!("../{}", rel.display());
    }
    source.to_string()
}
