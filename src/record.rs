//! Measured (or simulated) three-axis acceleration records on disk: CSV and
//! Parquet with columns `t, accel_x, accel_y, accel_z` in SI units. Every
//! defect is reported with the line (CSV) or row (Parquet) where it is.
//!
//! A record is never held in memory: it is read twice in chunks of
//! [`CHUNK_ROWS`] rows, once to check the time column and count the samples
//! ([`scan`]), once to stream the samples into the metrics ([`analyze`]).
//! Memory stays at a few megabytes for any length (for Parquet, at most one
//! row group more).

use crate::error::MetricsError;
use crate::metrics::{Metrics, MetricsConfig, MetricsStream, Spectra};
use polars::prelude::*;
use std::path::Path;
use thiserror::Error;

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
    #[error("{path}: {metrics}")]
    Metrics { path: String, metrics: MetricsError },
}

const COLUMNS: [&str; 4] = ["t", "accel_x", "accel_y", "accel_z"];
/// Largest tolerated deviation of one time step from the mean step (relative).
const STEP_TOLERANCE: f64 = 1e-3;
/// Rows read at a time.
pub const CHUNK_ROWS: usize = 65_536;

/// What the first pass over a record found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RecordInfo {
    /// Number of samples.
    pub samples: u64,
    /// First and last time stamp, s.
    pub t_first: f64,
    pub t_last: f64,
}

impl RecordInfo {
    /// Sampling rate from the time column, Hz.
    pub fn sample_rate(&self) -> f64 {
        (self.samples - 1) as f64 / (self.t_last - self.t_first)
    }
}

/// One chunk of rows, the buffers reused from chunk to chunk.
#[derive(Default)]
struct Chunk {
    /// Index (0-based) of the chunk's first row in the record.
    first_row: usize,
    cols: [Vec<f64>; 4],
}

impl Chunk {
    fn clear(&mut self, first_row: usize) {
        self.first_row = first_row;
        for c in &mut self.cols {
            c.clear();
        }
    }
    fn len(&self) -> usize {
        self.cols[0].len()
    }
}

/// Whether `path` names a Parquet file (by its extension; anything else is CSV).
pub fn is_parquet(path: &Path) -> bool {
    path.extension()
        .map(|e| e.eq_ignore_ascii_case("parquet"))
        .unwrap_or(false)
}

/// Where a row is, for messages: the CSV line (header on line 1) or the Parquet row (0-based).
struct Locator {
    path: String,
    parquet: bool,
}

impl Locator {
    fn line(&self, row: usize, message: String) -> RecordError {
        if self.parquet {
            RecordError::Line {
                path: format!("{} row", self.path),
                line: row,
                message,
            }
        } else {
            RecordError::Line {
                path: self.path.clone(),
                line: row + 2,
                message,
            }
        }
    }
}

/// Calls `f` with each chunk of the record, in order.
fn for_each_chunk(path: &Path, f: &mut dyn FnMut(&Chunk) -> Result<(), RecordError>) -> Result<(), RecordError> {
    // a device or a pipe would never end (or block): records are files
    match std::fs::metadata(path) {
        Ok(m) if !m.is_file() => {
            return Err(RecordError::Other {
                path: path.display().to_string(),
                message: "not a regular file (a directory, device or pipe); give the path of a record file".into(),
            })
        }
        _ => {}
    }
    if is_parquet(path) {
        parquet_chunks(path, f)
    } else {
        csv_chunks(path, f)
    }
}

fn csv_chunks(path: &Path, f: &mut dyn FnMut(&Chunk) -> Result<(), RecordError>) -> Result<(), RecordError> {
    let p = path.display().to_string();
    let at = Locator {
        path: p.clone(),
        parquet: false,
    };
    let io = |e: &dyn std::fmt::Display| RecordError::Io {
        path: p.clone(),
        message: e.to_string(),
    };
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(true)
        .trim(csv::Trim::All)
        .from_path(path)
        .map_err(|e| io(&e))?;
    let found: Vec<String> = rdr.headers().map_err(|e| io(&e))?.iter().map(str::to_string).collect();
    let read: Vec<String> = found
        .iter()
        .filter(|h| COLUMNS.contains(&h.as_str()))
        .cloned()
        .collect();
    check_unique(&p, &read)?;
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
    let mut chunk = Chunk::default();
    let mut row = csv::StringRecord::new();
    let mut k = 0usize;
    loop {
        let more = rdr.read_record(&mut row).map_err(|e| at.line(k, e.to_string()))?;
        if !more {
            break;
        }
        for (c, &j) in idx.iter().enumerate() {
            let cell = row
                .get(j)
                .ok_or_else(|| at.line(k, format!("missing cell for `{}`", COLUMNS[c])))?;
            let v: f64 = cell
                .parse()
                .map_err(|_| at.line(k, format!("`{}` is not a number: {cell:?}", COLUMNS[c])))?;
            if !v.is_finite() {
                return Err(at.line(k, format!("`{}` is {v}; the record must be finite", COLUMNS[c])));
            }
            chunk.cols[c].push(v);
        }
        k += 1;
        if chunk.len() == CHUNK_ROWS {
            f(&chunk)?;
            chunk.clear(k);
        }
    }
    if chunk.len() > 0 {
        f(&chunk)?;
    }
    Ok(())
}

fn parquet_chunks(path: &Path, f: &mut dyn FnMut(&Chunk) -> Result<(), RecordError>) -> Result<(), RecordError> {
    let p = path.display().to_string();
    let at = Locator {
        path: p.clone(),
        parquet: true,
    };
    let io = |e: &dyn std::fmt::Display| RecordError::Io {
        path: p.clone(),
        message: e.to_string(),
    };
    let open = || std::fs::File::open(path).map_err(|e| io(&e));
    // a damaged page header would stop polars (and the program), not fail
    let damaged = |message: String| RecordError::Other {
        path: p.clone(),
        message: format!("not a readable Parquet file: {message}"),
    };
    open()?;
    crate::parquet_check::check_pages(path).map_err(damaged)?;
    let mut reader = ParquetReader::new(open()?);
    let rows = reader.num_rows().map_err(|e| io(&e))?;
    // the file's own column list (the schema below is keyed by name, so it
    // would hide a name given twice)
    let names: Vec<String> = reader
        .get_metadata()
        .map_err(|e| io(&e))?
        .schema_descr
        .fields()
        .iter()
        .map(|f| f.name().to_string())
        .collect();
    check_unique(&p, &names)?;
    let schema = reader.schema().map_err(|e| io(&e))?;
    let found: Vec<String> = schema.iter_names().map(|s| s.to_string()).collect();
    for c in COLUMNS {
        if !found.iter().any(|n| n == c) {
            return Err(RecordError::MissingColumn {
                path: p.clone(),
                column: c.into(),
                found: found.join(", "),
            });
        }
    }
    // every column's type checked before anything is read: a type polars
    // cannot hold would stop the program, and a sample must be a number
    for f in schema.iter_values() {
        check_parquet_column(&p, f.name.as_str(), &f.dtype)?;
    }
    let mut chunk = Chunk::default();
    let mut start = 0usize;
    while start < rows {
        let len = CHUNK_ROWS.min(rows - start);
        let file = open()?;
        let df = crate::parquet_check::guarded(|| {
            ParquetReader::new(file)
                .with_columns(Some(COLUMNS.iter().map(|c| c.to_string()).collect()))
                .with_slice(Some((start, len)))
                .finish()
        })
        .map_err(damaged)?;
        chunk.clear(start);
        for (c, name) in COLUMNS.iter().enumerate() {
            let col = df.column(name).map_err(|e| io(&e))?;
            // checked on the file's schema; a file that changes while it is read is refused here
            if !col.dtype().is_primitive_numeric() {
                return Err(RecordError::Other {
                    path: p.clone(),
                    message: format!("column `{name}` holds {} values; {}", col.dtype(), number_fix(name)),
                });
            }
            let col = col.cast(&DataType::Float64).map_err(|e| io(&e))?;
            for (i, x) in col.f64().map_err(|e| io(&e))?.iter().enumerate() {
                match x {
                    Some(x) if x.is_finite() => chunk.cols[c].push(x),
                    other => {
                        return Err(at.line(start + i, format!("`{name}` is {other:?}; the record must be finite")))
                    }
                }
            }
        }
        f(&chunk)?;
        start += len;
    }
    Ok(())
}

/// A record names each column once (which of two `accel_x` would be the record's?).
fn check_unique(path: &str, names: &[String]) -> Result<(), RecordError> {
    match names.iter().enumerate().find(|(i, n)| names[..*i].contains(n)) {
        Some((_, n)) => Err(RecordError::Other {
            path: path.into(),
            message: format!("column `{n}` appears twice; give each column once"),
        }),
        None => Ok(()),
    }
}

fn number_fix(name: &str) -> String {
    format!("a record needs one number per row in every column (store `{name}` as a floating-point or integer column)")
}

/// Refuses, by name and type, a Parquet column mitigate does not read: the
/// samples (`t`, `accel_*`) must be floating-point or integer numbers (not
/// booleans, decimals, text or lists); another column is ignored when it
/// holds numbers, booleans or text, and refused when it holds anything else
/// (decimals, dates, lists, structs …), which the reader does not take.
fn check_parquet_column(path: &str, name: &str, dtype: &ArrowDataType) -> Result<(), RecordError> {
    use ArrowDataType as A;
    let number = matches!(
        dtype,
        A::Float32
            | A::Float64
            | A::Int8
            | A::Int16
            | A::Int32
            | A::Int64
            | A::UInt8
            | A::UInt16
            | A::UInt32
            | A::UInt64
    );
    let ignorable = number || matches!(dtype, A::Boolean | A::Utf8 | A::LargeUtf8 | A::Utf8View);
    let kind = match dtype {
        A::Boolean => "boolean".to_string(),
        A::Utf8 | A::LargeUtf8 | A::Utf8View => "text".to_string(),
        A::Decimal(p, s) | A::Decimal32(p, s) | A::Decimal64(p, s) | A::Decimal256(p, s) => {
            format!("decimal({p}, {s})")
        }
        A::List(_) | A::LargeList(_) | A::FixedSizeList(..) => "list".to_string(),
        A::Struct(_) => "struct".to_string(),
        other => format!("{other:?}").to_lowercase(),
    };
    let message = if COLUMNS.contains(&name) && !number {
        format!("column `{name}` holds {kind} values; {}", number_fix(name))
    } else if !ignorable {
        format!(
            "column `{name}` holds {kind} values, a type mitigate does not read; \
             remove the column or store it as a floating-point, integer or text column"
        )
    } else {
        return Ok(());
    };
    Err(RecordError::Other {
        path: path.into(),
        message,
    })
}

/// The first pass: every cell a finite number, time strictly increasing at
/// an even step (within 0.1 % of the record's mean step), at least 3 samples.
pub fn scan(path: &Path) -> Result<RecordInfo, RecordError> {
    let at = Locator {
        path: path.display().to_string(),
        parquet: is_parquet(path),
    };
    let mut n = 0u64;
    let (mut first, mut last) = (f64::NAN, f64::NAN);
    // the smallest and largest step and the row each ends on
    let (mut min_dt, mut max_dt) = ((f64::INFINITY, 0usize), (f64::NEG_INFINITY, 0usize));
    for_each_chunk(path, &mut |c: &Chunk| {
        for (i, &t) in c.cols[0].iter().enumerate() {
            let row = c.first_row + i;
            if n == 0 {
                first = t;
            } else {
                let dt = t - last;
                if dt <= 0.0 {
                    return Err(at.line(row, format!("time does not increase (t = {t} after {last})")));
                }
                if dt < min_dt.0 {
                    min_dt = (dt, row);
                }
                if dt > max_dt.0 {
                    max_dt = (dt, row);
                }
            }
            last = t;
            n += 1;
        }
        Ok(())
    })?;
    if n < 3 {
        return Err(RecordError::Other {
            path: at.path,
            message: format!("only {n} samples; a record needs at least 3"),
        });
    }
    let mean = (last - first) / (n - 1) as f64;
    // the step that deviates most from the mean
    let worst = if (max_dt.0 - mean) >= (mean - min_dt.0) {
        max_dt
    } else {
        min_dt
    };
    if (worst.0 - mean).abs() > STEP_TOLERANCE * mean {
        return Err(at.line(
            worst.1,
            format!(
                "uneven sampling: step {:e} s where the record's mean step is {mean:e} s; resample the record first",
                worst.0
            ),
        ));
    }
    Ok(RecordInfo {
        samples: n,
        t_first: first,
        t_last: last,
    })
}

/// The settling time the default window leaves out, s: the model's own
/// (the defaults of `integration.duration_s` − `integration.window_s`, 0.5 s).
pub fn settling_s() -> f64 {
    let d = crate::params::Integration::default();
    d.duration_s - d.window_s
}

/// The window [`analyze`] takes when none is given, s, and why: the record
/// after its settling time ([`settling_s`]); of a record shorter than twice
/// that, its second half.
pub fn default_window(info: &RecordInfo) -> (f64, String) {
    let length = info.t_last - info.t_first;
    let settle = settling_s();
    if length >= 2.0 * settle {
        (
            length - settle,
            format!("the {length:.3} s record less its first {settle} s (the settling time)"),
        )
    } else {
        (
            0.5 * length,
            format!("the second half of the {length:.3} s record (shorter than twice the {settle} s settling time)"),
        )
    }
}

/// The metrics of the last `window_s` seconds of the record at `path`
/// (`None`: [`default_window`]), read in two streaming passes ([`scan`],
/// then the samples into a [`MetricsStream`]); with the record's sampling.
/// The window taken is the metrics' `window_s`.
pub fn analyze(
    path: &Path,
    window_s: Option<f64>,
    daily_hours: f64,
    cfg: MetricsConfig,
) -> Result<(Metrics, Spectra, RecordInfo), RecordError> {
    let info = scan(path)?;
    let window_s = window_s.unwrap_or_else(|| default_window(&info).0);
    let p = path.display().to_string();
    let metrics_err = |metrics: MetricsError| RecordError::Metrics {
        path: p.clone(),
        metrics,
    };
    let fs = info.sample_rate();
    let n = info.samples;
    let window = crate::metrics::window_samples(n, fs, window_s).map_err(metrics_err)?;
    let mut stream = MetricsStream::new(fs, n, window, cfg).map_err(metrics_err)?;
    let mut i = 0u64;
    for_each_chunk(path, &mut |c: &Chunk| {
        for k in 0..c.len() {
            if i < n {
                stream.push(i, [c.cols[1][k], c.cols[2][k], c.cols[3][k]]);
            }
            i += 1;
        }
        Ok(())
    })?;
    if i != n {
        return Err(RecordError::Other {
            path: p.clone(),
            message: format!("the record changed while it was read ({n} samples, then {i})"),
        });
    }
    let (m, s) = stream.finish(daily_hours).map_err(metrics_err)?;
    Ok((m, s, info))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn csv_file(dir: &Path, name: &str, rows: impl Iterator<Item = String>) -> std::path::PathBuf {
        let p = dir.join(name);
        let mut s = String::from("t,accel_x,accel_y,accel_z\n");
        for r in rows {
            s.push_str(&r);
            s.push('\n');
        }
        std::fs::write(&p, s).unwrap();
        p
    }

    #[test]
    fn time_running_backwards_is_named_as_such() {
        let d = tempfile::tempdir().unwrap();
        // a reversed record: the first step already goes back
        let p = csv_file(
            d.path(),
            "rev.csv",
            (0..10).rev().map(|k| format!("{},0,0,0", k as f64 * 1e-4)),
        );
        let e = scan(&p).unwrap_err().to_string();
        assert!(e.contains("time does not increase") && e.contains("rev.csv:3"), "{e}");
        // time going back late in a record, after steps that the late
        // reversal would make look uneven against the mean
        let p = csv_file(
            d.path(),
            "late.csv",
            (0..1000)
                .map(|k| if k == 999 { 0.0 } else { k as f64 * 1e-4 })
                .map(|t| format!("{t},0,0,0")),
        );
        let e = scan(&p).unwrap_err().to_string();
        assert!(
            e.contains("time does not increase") && e.contains("late.csv:1001"),
            "{e}"
        );
    }

    #[test]
    fn uneven_step_is_located_at_the_worst_step() {
        let d = tempfile::tempdir().unwrap();
        let p = csv_file(
            d.path(),
            "uneven.csv",
            (0..200)
                .map(|k| k as f64 * 1e-4 + if k >= 120 { 5e-5 } else { 0.0 })
                .map(|t| format!("{t},0,0,0")),
        );
        let e = scan(&p).unwrap_err().to_string();
        // row 120 (0-based) is on line 122
        assert!(e.contains("uneven sampling") && e.contains("uneven.csv:122"), "{e}");
    }

    #[test]
    fn chunked_reading_equals_one_pass() {
        // a record longer than one chunk, analysed by streaming, against the
        // pure in-memory analysis of the same samples
        let d = tempfile::tempdir().unwrap();
        let fs = 20_000.0;
        let n = CHUNK_ROWS * 2 + 1234;
        let sig = |k: usize, f: f64| (2.0 * std::f64::consts::PI * f * k as f64 / fs).sin();
        let p = csv_file(
            d.path(),
            "long.csv",
            (0..n).map(|k| format!("{},{},{},{}", k as f64 / fs, sig(k, 31.5), sig(k, 80.0), sig(k, 160.0))),
        );
        let (m, _, info) = analyze(&p, Some(5.0), 1.0, MetricsConfig::default()).unwrap();
        assert_eq!(info.samples, n as u64);
        let col = |f: f64| (0..n).map(|k| sig(k, f)).collect::<Vec<_>>();
        let (x, y, z) = (col(31.5), col(80.0), col(160.0));
        let (r, _) =
            crate::metrics::analyze_record(&x, &y, &z, info.sample_rate(), 5.0, 1.0, MetricsConfig::default()).unwrap();
        for k in 0..3 {
            let (a, b) = (m.wh_rms.to_array()[k], r.wh_rms.to_array()[k]);
            assert!((a - b).abs() <= 1e-12 * b, "axis {k}: {a} vs {b}");
        }
    }
}
