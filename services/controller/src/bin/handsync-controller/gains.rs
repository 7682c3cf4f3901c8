//! The adaptive gains across runs (Algorithm 1: the trained gains are the next trial's initial
//! guess): the gains file's path, loading at start, saving on stop.

use std::path::{Path, PathBuf};

use handsync_controller::{AnyFingerController, default_models_dir, load_gains, save_gains};

use crate::Loop;
use crate::args::Args;

/// The gains file: `--gains`, else `<models>/controller/gains-<hand>.json`.
pub fn gains_path(args: &Args, hand: &str) -> PathBuf {
    args.gains
        .clone()
        .unwrap_or_else(|| default_models_dir().join(format!("gains-{hand}.json")))
}

pub fn load_initial_gains(control: &mut Loop, path: &Path) {
    if !path.exists() {
        tracing::info!(path = %path.display(), "no gains file: adaptive gains start at zero");
        return;
    }
    match load_gains(path) {
        Ok(gains) => {
            let mut n = 0;
            for (f, g) in control.hand_mut().fingers_mut().iter_mut().zip(gains) {
                if let AnyFingerController::Adaptive(a) = f {
                    if let Err(e) = a.law_mut().set_gains(g) {
                        tracing::warn!("gains rejected: {e}");
                    } else {
                        n += 1;
                    }
                }
            }
            tracing::info!(path = %path.display(), fingers = n, "adaptive gains loaded");
        }
        Err(e) => {
            tracing::warn!(path = %path.display(), "gains file unusable ({e}); starting at zero")
        }
    }
}

pub fn save_final_gains(control: &Loop, path: &Path) {
    let fingers = control.hand().fingers();
    let mut gains = [handsync_controller::AdaptiveGains::default(); 4];
    for (g, f) in gains.iter_mut().zip(fingers) {
        match f {
            AnyFingerController::Adaptive(a) => *g = *a.law().gains(),
            AnyFingerController::PassiveDs(_) => {
                tracing::info!("passive-ds has no adaptive gains to save");
                return;
            }
        }
    }
    let note = format!(
        "saved by handsync-controller after {} cycles",
        control.telemetry().cycles
    );
    match save_gains(path, &gains, &note) {
        Ok(()) => tracing::info!(path = %path.display(), "adaptive gains saved"),
        Err(e) => tracing::warn!("saving gains failed: {e}"),
    }
}
