//! Algorithm 1's closing step: store the trained Ψ_ζ, Ψ_r and use them as the next trial's
//! initial guess. JSON, one record per finger, validated on load.

use std::path::{Path, PathBuf};

use nalgebra::SMatrix;
use serde::{Deserialize, Serialize};

use crate::error::ControllerError;
use crate::joint_control::adaptive_law::AdaptiveGains;
use crate::types::{FINGERS, JOINTS_PER_FINGER as NJ, STATE_DIM as NS};

/// The format tag written into every gains file.
pub const GAINS_FORMAT: &str = "handsync-controller/adaptive-gains/v1";

/// `models/controller/` of the repository (override with `HANDSYNC_MODELS_DIR`, which names
/// the folder holding `controller/`).
pub fn default_models_dir() -> PathBuf {
    match std::env::var_os("HANDSYNC_MODELS_DIR") {
        Some(dir) => PathBuf::from(dir).join("controller"),
        None => Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/controller"),
    }
}

#[derive(Serialize, Deserialize)]
struct FingerRecord {
    /// Ψ_ζ, 4 rows of 8.
    psi_zeta: Vec<Vec<f64>>,
    /// Ψ_r, 4 rows of 4.
    psi_r: Vec<Vec<f64>>,
}

#[derive(Serialize, Deserialize)]
struct GainsRecord {
    format: String,
    /// Free text: where the gains came from.
    #[serde(default)]
    note: String,
    fingers: Vec<FingerRecord>,
}

fn rows_of<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> Vec<Vec<f64>> {
    (0..R)
        .map(|i| (0..C).map(|j| m[(i, j)]).collect())
        .collect()
}

fn matrix_of<const R: usize, const C: usize>(
    rows: &[Vec<f64>],
    what: &'static str,
) -> Result<SMatrix<f64, R, C>, ControllerError> {
    if rows.len() != R {
        return Err(ControllerError::WrongSize {
            what,
            expected: R,
            got: rows.len(),
        });
    }
    let mut m = SMatrix::<f64, R, C>::zeros();
    for (i, row) in rows.iter().enumerate() {
        if row.len() != C {
            return Err(ControllerError::WrongSize {
                what,
                expected: C,
                got: row.len(),
            });
        }
        for (j, v) in row.iter().enumerate() {
            if !v.is_finite() {
                return Err(ControllerError::NonFinite(what));
            }
            m[(i, j)] = *v;
        }
    }
    Ok(m)
}

/// Serialises the four fingers' gains to JSON text.
pub fn gains_to_json(
    gains: &[AdaptiveGains; FINGERS],
    note: &str,
) -> Result<String, ControllerError> {
    if !gains.iter().all(AdaptiveGains::is_finite) {
        return Err(ControllerError::NonFinite("adaptive gains"));
    }
    let rec = GainsRecord {
        format: GAINS_FORMAT.to_string(),
        note: note.to_string(),
        fingers: gains
            .iter()
            .map(|g| FingerRecord {
                psi_zeta: rows_of(&g.psi_zeta),
                psi_r: rows_of(&g.psi_r),
            })
            .collect(),
    };
    Ok(serde_json::to_string_pretty(&rec)?)
}

/// Parses and validates JSON text (format tag, 4 fingers, 4×8 and 4×4, all finite).
/// JSON itself cannot hold NaN; a `null` or string in its place fails to parse.
pub fn gains_from_json(text: &str) -> Result<[AdaptiveGains; FINGERS], ControllerError> {
    let rec: GainsRecord = serde_json::from_str(text)?;
    if rec.format != GAINS_FORMAT {
        return Err(ControllerError::InvalidParameter {
            name: "format",
            reason: "not a handsync-controller/adaptive-gains/v1 file",
        });
    }
    if rec.fingers.len() != FINGERS {
        return Err(ControllerError::WrongSize {
            what: "fingers",
            expected: FINGERS,
            got: rec.fingers.len(),
        });
    }
    let mut out = [AdaptiveGains::default(); FINGERS];
    for (o, f) in out.iter_mut().zip(&rec.fingers) {
        o.psi_zeta = matrix_of::<NJ, NS>(&f.psi_zeta, "psi_zeta")?;
        o.psi_r = matrix_of::<NJ, NJ>(&f.psi_r, "psi_r")?;
    }
    Ok(out)
}

/// Writes the gains to `path` (creating its folder).
pub fn save_gains(
    path: &Path,
    gains: &[AdaptiveGains; FINGERS],
    note: &str,
) -> Result<(), ControllerError> {
    let text = gains_to_json(gains, note)?;
    let io = |source| ControllerError::Io {
        path: path.display().to_string(),
        source,
    };
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).map_err(io)?;
    }
    std::fs::write(path, text).map_err(io)
}

/// Reads and validates gains from `path`.
pub fn load_gains(path: &Path) -> Result<[AdaptiveGains; FINGERS], ControllerError> {
    let text = std::fs::read_to_string(path).map_err(|source| ControllerError::Io {
        path: path.display().to_string(),
        source,
    })?;
    gains_from_json(&text)
}
