//! The demonstration file format and its loader.
//!
//! A demonstration `NAME` is two CSV files side by side (comma-separated, one header line,
//! columns matched by name so their order is free, `#` starts a comment line):
//!
//! **`NAME.mocap.csv`** — motion capture, nominally 250 Hz (the paper's OptiTrack rate):
//!
//! | column | meaning | unit |
//! |---|---|---|
//! | `t` | time, strictly increasing | s |
//! | `obj_x`, `obj_y`, `obj_z` | object centre of mass in the capture (world) frame | m |
//! | `obj_qw`, `obj_qx`, `obj_qy`, `obj_qz` | object orientation, object → world, unit quaternion (w, x, y, z) | — |
//! | `thumb_x` … `thumb_z`, `index_x` … `index_z`, `middle_x` … `middle_z`, `ring_x` … `ring_z` | fingertip positions in the world frame | m |
//! | `label` *(optional)* | ground-truth segment label, a non-negative integer (synthetic data) | — |
//!
//! **`NAME.pressure.csv`** — fingertip pressures, nominally 50 Hz (the paper's TPS sensors):
//! columns `t` (s, strictly increasing) and `thumb`, `index`, `middle`, `ring` (any consistent
//! pressure unit; the synthetic generator writes kPa).
//!
//! Values must be finite; quaternions within 5 % of unit norm (they are normalised on load).
//! Every error names the file, the line (the header is line 1) and the column.

use std::path::{Path, PathBuf};

use crate::error::{Result, SegmenterError};

/// Finger order of every per-finger array and of ψ.
pub const FINGERS: [&str; 4] = ["thumb", "index", "middle", "ring"];

/// One motion-capture sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MocapSample {
    /// Time (s).
    pub t: f64,
    /// Object centre in the world frame (m).
    pub object_position: [f64; 3],
    /// Object orientation (w, x, y, z), object → world, unit norm.
    pub object_orientation: [f64; 4],
    /// Fingertip positions in the world frame (m), in [`FINGERS`] order.
    pub fingertips: [[f64; 3]; 4],
    /// Ground-truth segment label, if the file has one.
    pub label: Option<usize>,
}

/// One pressure sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PressureSample {
    /// Time (s).
    pub t: f64,
    /// Fingertip pressures in [`FINGERS`] order.
    pub pressure: [f64; 4],
}

/// A recorded (or synthetic) demonstration.
#[derive(Debug, Clone, PartialEq)]
pub struct Demonstration {
    /// Name (the files' common stem).
    pub name: String,
    /// Motion-capture stream.
    pub mocap: Vec<MocapSample>,
    /// Pressure stream.
    pub pressure: Vec<PressureSample>,
}

fn mocap_columns() -> Vec<String> {
    let mut c: Vec<String> = [
        "t", "obj_x", "obj_y", "obj_z", "obj_qw", "obj_qx", "obj_qy", "obj_qz",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    for f in FINGERS {
        for a in ["x", "y", "z"] {
            c.push(format!("{f}_{a}"));
        }
    }
    c
}

/// One parsed row: line number, the required columns' values, the optional column's text.
type Row = (u64, Vec<f64>, Option<String>);

struct Table {
    path: PathBuf,
    reader: csv::Reader<std::fs::File>,
    index: Vec<usize>,
    names: Vec<String>,
    optional: Option<usize>,
}

impl Table {
    fn open(path: &Path, required: &[String], optional: Option<&str>) -> Result<Self> {
        let file = std::fs::File::open(path).map_err(|source| SegmenterError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let mut reader = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .comment(Some(b'#'))
            .from_reader(file);
        let headers = reader
            .headers()
            .map_err(|e| SegmenterError::Parse {
                path: path.to_path_buf(),
                line: 1,
                field: "header".into(),
                reason: e.to_string(),
            })?
            .clone();
        let find = |name: &str| headers.iter().position(|h| h == name);
        let mut index = Vec::with_capacity(required.len());
        for name in required {
            index.push(find(name).ok_or_else(|| SegmenterError::Parse {
                path: path.to_path_buf(),
                line: 1,
                field: name.clone(),
                reason: "missing column".into(),
            })?);
        }
        Ok(Self {
            path: path.to_path_buf(),
            reader,
            index,
            names: required.to_vec(),
            optional: optional.and_then(find),
        })
    }

    /// Reads every row as the required columns (finite f64) plus the optional column's text.
    fn rows(mut self) -> Result<Vec<Row>> {
        let mut out = Vec::new();
        for record in self.reader.records() {
            let record = record.map_err(|e| SegmenterError::Parse {
                path: self.path.clone(),
                line: e.position().map_or(0, |p| p.line()),
                field: "record".into(),
                reason: e.to_string(),
            })?;
            let line = record.position().map_or(0, |p| p.line());
            let mut values = Vec::with_capacity(self.index.len());
            for (&i, name) in self.index.iter().zip(&self.names) {
                let err = |reason: String| SegmenterError::Parse {
                    path: self.path.clone(),
                    line,
                    field: name.clone(),
                    reason,
                };
                let text = record.get(i).ok_or_else(|| err("missing value".into()))?;
                let v: f64 = text
                    .parse()
                    .map_err(|_| err(format!("`{text}` is not a number")))?;
                if !v.is_finite() {
                    return Err(err(format!("`{text}` is not finite")));
                }
                values.push(v);
            }
            let extra = self
                .optional
                .and_then(|i| record.get(i))
                .map(str::to_string);
            out.push((line, values, extra));
        }
        Ok(out)
    }
}

fn check_time(path: &Path, line: u64, t: f64, prev: Option<f64>) -> Result<()> {
    if let Some(p) = prev
        && t <= p
    {
        return Err(SegmenterError::Parse {
            path: path.to_path_buf(),
            line,
            field: "t".into(),
            reason: format!("time {t} does not increase (previous {p})"),
        });
    }
    Ok(())
}

impl Demonstration {
    /// Loads `NAME.mocap.csv` and `NAME.pressure.csv` from `dir`.
    pub fn load(dir: &Path, name: &str) -> Result<Self> {
        Self::load_files(
            name,
            &dir.join(format!("{name}.mocap.csv")),
            &dir.join(format!("{name}.pressure.csv")),
        )
    }

    /// Loads a demonstration from explicit file paths.
    pub fn load_files(name: &str, mocap_path: &Path, pressure_path: &Path) -> Result<Self> {
        let rows = Table::open(mocap_path, &mocap_columns(), Some("label"))?.rows()?;
        let mut mocap = Vec::with_capacity(rows.len());
        let mut prev = None;
        for (line, v, label) in rows {
            check_time(mocap_path, line, v[0], prev)?;
            prev = Some(v[0]);
            let q = [v[4], v[5], v[6], v[7]];
            let norm = q.iter().map(|x| x * x).sum::<f64>().sqrt();
            if (norm - 1.0).abs() > 0.05 {
                return Err(SegmenterError::Parse {
                    path: mocap_path.to_path_buf(),
                    line,
                    field: "obj_qw".into(),
                    reason: format!("quaternion norm {norm:.4} is not 1"),
                });
            }
            let label = match label {
                None => None,
                Some(text) => Some(text.parse::<usize>().map_err(|_| SegmenterError::Parse {
                    path: mocap_path.to_path_buf(),
                    line,
                    field: "label".into(),
                    reason: format!("`{text}` is not a non-negative integer"),
                })?),
            };
            let mut fingertips = [[0.0; 3]; 4];
            for (f, tip) in fingertips.iter_mut().enumerate() {
                tip.copy_from_slice(&v[8 + 3 * f..11 + 3 * f]);
            }
            mocap.push(MocapSample {
                t: v[0],
                object_position: [v[1], v[2], v[3]],
                object_orientation: q.map(|x| x / norm),
                fingertips,
                label,
            });
        }
        let columns: Vec<String> = std::iter::once("t")
            .chain(FINGERS)
            .map(str::to_string)
            .collect();
        let rows = Table::open(pressure_path, &columns, None)?.rows()?;
        let mut pressure = Vec::with_capacity(rows.len());
        let mut prev = None;
        for (line, v, _) in rows {
            check_time(pressure_path, line, v[0], prev)?;
            prev = Some(v[0]);
            pressure.push(PressureSample {
                t: v[0],
                pressure: [v[1], v[2], v[3], v[4]],
            });
        }
        for (path, n) in [(mocap_path, mocap.len()), (pressure_path, pressure.len())] {
            if n < 2 {
                return Err(SegmenterError::Demonstration {
                    path: path.to_path_buf(),
                    reason: format!("{n} samples; at least 2 are needed"),
                });
            }
        }
        let labelled = mocap.iter().filter(|s| s.label.is_some()).count();
        if labelled != 0 && labelled != mocap.len() {
            return Err(SegmenterError::Demonstration {
                path: mocap_path.to_path_buf(),
                reason: "column `label` is empty on some lines".into(),
            });
        }
        Ok(Self {
            name: name.to_string(),
            mocap,
            pressure,
        })
    }

    /// Loads every `*.mocap.csv` in `dir` with its `*.pressure.csv`, sorted by name.
    pub fn load_dir(dir: &Path) -> Result<Vec<Self>> {
        let entries = std::fs::read_dir(dir).map_err(|source| SegmenterError::Io {
            path: dir.to_path_buf(),
            source,
        })?;
        let mut names = Vec::new();
        for entry in entries {
            let entry = entry.map_err(|source| SegmenterError::Io {
                path: dir.to_path_buf(),
                source,
            })?;
            if let Some(stem) = entry
                .file_name()
                .to_str()
                .and_then(|n| n.strip_suffix(".mocap.csv"))
            {
                names.push(stem.to_string());
            }
        }
        names.sort();
        if names.is_empty() {
            return Err(SegmenterError::Demonstration {
                path: dir.to_path_buf(),
                reason: "no *.mocap.csv files".into(),
            });
        }
        names.iter().map(|n| Self::load(dir, n)).collect()
    }

    /// Whether every mocap sample carries a ground-truth label.
    pub fn has_labels(&self) -> bool {
        self.mocap.iter().all(|s| s.label.is_some())
    }

    /// Writes the two files into `dir` (created if missing); returns their paths.
    pub fn write(&self, dir: &Path) -> Result<(PathBuf, PathBuf)> {
        let werr = |path: &Path| {
            let path = path.to_path_buf();
            move |source: std::io::Error| SegmenterError::Write { path, source }
        };
        std::fs::create_dir_all(dir).map_err(werr(dir))?;
        let mp = dir.join(format!("{}.mocap.csv", self.name));
        let pp = dir.join(format!("{}.pressure.csv", self.name));
        let labelled = self.has_labels();
        let mut text = mocap_columns().join(",");
        if labelled {
            text.push_str(",label");
        }
        text.push('\n');
        for s in &self.mocap {
            let mut fields: Vec<String> = vec![format!("{:.6}", s.t)];
            fields.extend(s.object_position.iter().map(|v| format!("{v:.7}")));
            fields.extend(s.object_orientation.iter().map(|v| format!("{v:.8}")));
            for tip in &s.fingertips {
                fields.extend(tip.iter().map(|v| format!("{v:.7}")));
            }
            if let (true, Some(l)) = (labelled, s.label) {
                fields.push(l.to_string());
            }
            text.push_str(&fields.join(","));
            text.push('\n');
        }
        crate::persist::write_atomically(&mp, text.as_bytes())?;
        let mut text = String::from("t,thumb,index,middle,ring\n");
        for s in &self.pressure {
            let f: Vec<String> = s.pressure.iter().map(|v| format!("{v:.4}")).collect();
            text.push_str(&format!("{:.6},{}\n", s.t, f.join(",")));
        }
        crate::persist::write_atomically(&pp, text.as_bytes())?;
        Ok((mp, pp))
    }
}
