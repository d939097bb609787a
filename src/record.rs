//! Measured (or simulated) three-axis acceleration records on disk: CSV and
//! Parquet with columns `t, accel_x, accel_y, accel_z` in SI units. Every
//! defect is reported with the line (CSV) or row (Parquet) where it is.

use polars::prelude::*;
use std::path::Path;
use thiserror::Error;

/// A uniformly sampled three-axis record.
#[derive(Debug, Clone, PartialEq)]
pub struct Record {
    pub t: Vec<f64>,
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub z: Vec<f64>,
}

/// Why a record cannot be used.
#[derive(Debug, Error, PartialEq)]
pub enum RecordError {
    #[error("cannot read {path}: {message}")]
    Io { path: String, message: String },
    #[error("{path}: missing column `{column}` (need t, accel_x, accel_y, accel_z; found {found})")]
    MissingColumn {
        path: String,
        column: String,
        found: String,
    },
    #[error("{path}:{line}: {message}")]
    Line { path: String, line: usize, message: String },
    #[error("{path}: {message}")]
    Other { path: String, message: String },
}

const COLUMNS: [&str; 4] = ["t", "accel_x", "accel_y", "accel_z"];
/// Largest tolerated deviation of one time step from the mean step (relative).
const STEP_TOLERANCE: f64 = 1e-3;

impl Record {
    /// Sampling rate from the time column, Hz.
    pub fn sample_rate(&self) -> f64 {
        let n = self.t.len();
        (n - 1) as f64 / (self.t[n - 1] - self.t[0])
    }

    /// Reads a CSV or Parquet record (by extension).
    pub fn read(path: &Path) -> Result<Record, RecordError> {
        let is_parquet = path
            .extension()
            .map(|e| e.eq_ignore_ascii_case("parquet"))
            .unwrap_or(false);
        let rec = if is_parquet {
            read_parquet(path)?
        } else {
            read_csv(path)?
        };
        rec.check(path, if is_parquet { 0 } else { 2 })?;
        Ok(rec)
    }

    /// Time must increase at an even step; `first_line` is the line (or row)
    /// number of the first sample, for messages.
    fn check(&self, path: &Path, first_line: usize) -> Result<(), RecordError> {
        let p = path.display().to_string();
        let n = self.t.len();
        if n < 3 {
            return Err(RecordError::Other {
                path: p,
                message: format!("only {n} samples; a record needs at least 3"),
            });
        }
        let mean = (self.t[n - 1] - self.t[0]) / (n - 1) as f64;
        for i in 1..n {
            let dt = self.t[i] - self.t[i - 1];
            if dt <= 0.0 {
                return Err(RecordError::Line {
                    path: p,
                    line: first_line + i,
                    message: format!("time does not increase (t = {} after {})", self.t[i], self.t[i - 1]),
                });
            }
            if (dt - mean).abs() > STEP_TOLERANCE * mean {
                return Err(RecordError::Line {
                    path: p,
                    line: first_line + i,
                    message: format!("uneven sampling: step {dt:e} s where the record's mean step is {mean:e} s; resample the record first"),
                });
            }
        }
        Ok(())
    }
}

fn read_csv(path: &Path) -> Result<Record, RecordError> {
    let p = path.display().to_string();
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(true)
        .trim(csv::Trim::All)
        .from_path(path)
        .map_err(|e| RecordError::Io {
            path: p.clone(),
            message: e.to_string(),
        })?;
    let headers = rdr.headers().map_err(|e| RecordError::Io {
        path: p.clone(),
        message: e.to_string(),
    })?;
    let found: Vec<String> = headers.iter().map(str::to_string).collect();
    let idx: Vec<usize> = COLUMNS
        .iter()
        .map(|c| {
            found
                .iter()
                .position(|h| h == c)
                .ok_or_else(|| RecordError::MissingColumn {
                    path: p.clone(),
                    column: c.to_string(),
                    found: found.join(", "),
                })
        })
        .collect::<Result<_, _>>()?;
    let mut cols: [Vec<f64>; 4] = Default::default();
    for (k, row) in rdr.records().enumerate() {
        let line = k + 2;
        let row = row.map_err(|e| RecordError::Line {
            path: p.clone(),
            line,
            message: e.to_string(),
        })?;
        for (c, &j) in idx.iter().enumerate() {
            let cell = row.get(j).ok_or_else(|| RecordError::Line {
                path: p.clone(),
                line,
                message: format!("missing cell for `{}`", COLUMNS[c]),
            })?;
            let v: f64 = cell.parse().map_err(|_| RecordError::Line {
                path: p.clone(),
                line,
                message: format!("`{}` is not a number: {cell:?}", COLUMNS[c]),
            })?;
            if !v.is_finite() {
                return Err(RecordError::Line {
                    path: p.clone(),
                    line,
                    message: format!("`{}` is {v}; the record must be finite", COLUMNS[c]),
                });
            }
            cols[c].push(v);
        }
    }
    let [t, x, y, z] = cols;
    Ok(Record { t, x, y, z })
}

fn read_parquet(path: &Path) -> Result<Record, RecordError> {
    let p = path.display().to_string();
    let io = |e: &dyn std::fmt::Display| RecordError::Io {
        path: p.clone(),
        message: e.to_string(),
    };
    let f = std::fs::File::open(path).map_err(|e| io(&e))?;
    let df = ParquetReader::new(f).finish().map_err(|e| io(&e))?;
    let found: Vec<String> = df.get_column_names().iter().map(|s| s.to_string()).collect();
    let mut cols: Vec<Vec<f64>> = Vec::new();
    for c in COLUMNS {
        let col = df.column(c).map_err(|_| RecordError::MissingColumn {
            path: p.clone(),
            column: c.into(),
            found: found.join(", "),
        })?;
        let col = col.cast(&DataType::Float64).map_err(|e| io(&e))?;
        let mut v = Vec::with_capacity(col.len());
        for (row, x) in col.f64().map_err(|e| io(&e))?.iter().enumerate() {
            match x {
                Some(x) if x.is_finite() => v.push(x),
                other => {
                    return Err(RecordError::Line {
                        path: format!("{p} row"),
                        line: row,
                        message: format!("`{c}` is {other:?}; the record must be finite"),
                    })
                }
            }
        }
        cols.push(v);
    }
    let z = cols.pop().expect("4 columns");
    let y = cols.pop().expect("4 columns");
    let x = cols.pop().expect("4 columns");
    let t = cols.pop().expect("4 columns");
    Ok(Record { t, x, y, z })
}
