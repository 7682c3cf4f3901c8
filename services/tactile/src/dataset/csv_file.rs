//! CSV loader. Two layouts, told apart by the header:
//!
//! * normal form: `e1..e19,nx,ny,nz` (the shared BioTac recording's layout);
//! * raw form (Appendix C's ground truth): `e1..e19,qf_w,qf_x,qf_y,qf_z,qc_w,qc_x,qc_y,qc_z`,
//!   the fingertip and contact-plane quaternions, turned into n̂ᴮ by
//!   [`normal_from_quaternions`](super::normal_from_quaternions).
//!
//! Every bad row (wrong width, unparsable or non-finite value, non-unit normal, degenerate
//! quaternion) is reported with its line number: an error listing them, or, with
//! [`LoadOptions::skip_bad_rows`], skipped and listed in [`Dataset::skipped`].

use std::path::Path;

use sha2::{Digest, Sha256};

use super::{BadRow, Dataset, LoadOptions, Sample, normal_from_quaternions};
use crate::{ELECTRODE_COUNT, TactileError};

const NORMAL_COLUMNS: [&str; 3] = ["nx", "ny", "nz"];
const RAW_COLUMNS: [&str; 8] = [
    "qf_w", "qf_x", "qf_y", "qf_z", "qc_w", "qc_x", "qc_y", "qc_z",
];

#[derive(Debug, Clone, Copy, PartialEq)]
enum Layout {
    Normal,
    Raw,
}

impl Layout {
    fn width(self) -> usize {
        ELECTRODE_COUNT
            + match self {
                Layout::Normal => NORMAL_COLUMNS.len(),
                Layout::Raw => RAW_COLUMNS.len(),
            }
    }
}

/// Reads a CSV file (see the module docs for the layouts).
pub fn load_csv(path: &Path, options: LoadOptions) -> Result<Dataset, TactileError> {
    let bytes = std::fs::read(path).map_err(|source| TactileError::Io {
        path: path.display().to_string(),
        source,
    })?;
    parse_csv(&bytes, &path.display().to_string(), options)
}

/// Parses CSV bytes; `source` names them in errors and in [`Dataset::source`].
pub fn parse_csv(
    bytes: &[u8],
    source: &str,
    options: LoadOptions,
) -> Result<Dataset, TactileError> {
    let tolerance = options.unit_tolerance.unwrap_or(1e-3);
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(true)
        .flexible(true)
        .trim(csv::Trim::All)
        .from_reader(bytes);
    let header = reader.headers().map_err(|e| TactileError::Csv {
        path: source.to_string(),
        message: e.to_string(),
    })?;
    let layout = detect_layout(header).ok_or_else(|| TactileError::Header {
        path: source.to_string(),
        got: header.iter().collect::<Vec<_>>().join(","),
    })?;
    let mut samples = Vec::new();
    let mut bad = Vec::new();
    let mut record = csv::StringRecord::new();
    loop {
        let line = reader.position().line() + 1;
        match reader.read_record(&mut record) {
            Ok(false) => break,
            Ok(true) => {
                let line = record.position().map_or(line, |p| p.line());
                match parse_row(&record, layout, tolerance) {
                    Ok(s) => samples.push(s),
                    Err(reason) => bad.push(BadRow { line, reason }),
                }
            }
            Err(e) => bad.push(BadRow {
                line: e.position().map_or(line, |p| p.line()),
                reason: e.to_string(),
            }),
        }
    }
    if !bad.is_empty() && !options.skip_bad_rows {
        return Err(TactileError::BadRows {
            path: source.to_string(),
            rows: bad,
        });
    }
    Ok(Dataset {
        samples,
        source: source.to_string(),
        sha256: sha256_hex(bytes),
        synthetic: false,
        skipped: bad,
    })
}

/// Lower-case hex SHA-256 of `bytes`.
pub(crate) fn sha256_hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

fn detect_layout(header: &csv::StringRecord) -> Option<Layout> {
    let names: Vec<String> = header.iter().map(|h| h.to_ascii_lowercase()).collect();
    if names.len() < ELECTRODE_COUNT
        || (0..ELECTRODE_COUNT).any(|i| names[i] != format!("e{}", i + 1))
    {
        return None;
    }
    let rest: Vec<&str> = names[ELECTRODE_COUNT..]
        .iter()
        .map(String::as_str)
        .collect();
    if rest == NORMAL_COLUMNS {
        Some(Layout::Normal)
    } else if rest == RAW_COLUMNS {
        Some(Layout::Raw)
    } else {
        None
    }
}

fn parse_row(record: &csv::StringRecord, layout: Layout, tol: f64) -> Result<Sample, String> {
    if record.len() != layout.width() {
        return Err(format!(
            "{} columns, expected {}",
            record.len(),
            layout.width()
        ));
    }
    let mut values = [0f64; ELECTRODE_COUNT + 8];
    for (i, field) in record.iter().enumerate() {
        let v: f64 = field
            .parse()
            .map_err(|_| format!("column {}: {field:?} is not a number", i + 1))?;
        if !v.is_finite() {
            return Err(format!("column {}: {field} is not finite", i + 1));
        }
        values[i] = v;
    }
    let mut electrodes = [0f32; ELECTRODE_COUNT];
    for (e, v) in electrodes.iter_mut().zip(&values) {
        *e = *v as f32;
    }
    let e = ELECTRODE_COUNT;
    let normal = match layout {
        Layout::Normal => nalgebra::Vector3::new(values[e], values[e + 1], values[e + 2]),
        Layout::Raw => {
            let q = |k: usize| [values[k], values[k + 1], values[k + 2], values[k + 3]];
            normal_from_quaternions(q(e), q(e + 4)).map_err(|err| err.to_string())?
        }
    };
    let norm = normal.norm();
    if (norm - 1.0).abs() > tol {
        return Err(format!("normal has length {norm:.6}, not 1"));
    }
    let normal = normal / norm;
    Ok(Sample {
        electrodes,
        normal: [normal.x as f32, normal.y as f32, normal.z as f32],
    })
}
