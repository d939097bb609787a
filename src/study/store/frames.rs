//! A report's tables read back: CSV and Parquet files as polars frames (a
//! Parquet file's page headers checked first, so that a damaged one cannot
//! stop the program) and `spectra.parquet` as each run's spectra. The writer
//! writes them with `report::tables`; `stored` verifies a report with these.

use crate::metrics::AXES;
use crate::metrics::{Spectra, Spectrum};
use polars::prelude::*;

/// What is wrong with a report table that cannot be read back (the caller
/// names the file).
#[derive(Debug, thiserror::Error)]
pub enum TableReadError {
    #[error("cannot be opened ({0})")]
    Open(#[from] std::io::Error),
    /// Not a file of the format, or truncated.
    #[error("cannot be read as {format} ({message})")]
    Format { format: &'static str, message: String },
    /// Readable, but not the table the report writes.
    #[error("{0}")]
    Content(String),
}

impl From<PolarsError> for TableReadError {
    fn from(e: PolarsError) -> Self {
        TableReadError::Content(e.to_string())
    }
}

/// Reads a Parquet file, its page headers checked first
/// ([`crate::parquet_check`]: a damaged one must not stop the program).
pub fn read_parquet(path: &std::path::Path) -> Result<DataFrame, TableReadError> {
    let f = std::fs::File::open(path)?;
    let format = |message: String| TableReadError::Format {
        format: "Parquet",
        message,
    };
    crate::parquet_check::check_pages(path).map_err(format)?;
    crate::parquet_check::guarded(|| ParquetReader::new(f).finish()).map_err(format)
}

/// Reads a CSV file with a header, every cell as text (so that reading
/// back infers nothing).
pub fn read_csv(path: &std::path::Path) -> Result<DataFrame, TableReadError> {
    std::fs::File::open(path)?;
    CsvReadOptions::default()
        .with_has_header(true)
        .with_infer_schema_length(Some(0))
        .try_into_reader_with_file_path(Some(path.to_path_buf()))
        .and_then(|r| r.finish())
        .map_err(|e| TableReadError::Format {
            format: "CSV",
            message: e.to_string(),
        })
}

/// Reads `spectra.parquet` back: the spectra of each run, by run index.
/// Every row's cells must be present and each spectrum's bins in order.
pub fn read_spectra(path: &std::path::Path) -> Result<std::collections::BTreeMap<usize, Spectra>, TableReadError> {
    let df = read_parquet(path)?;
    let run: Vec<Option<u32>> = df.column("run")?.u32()?.iter().collect();
    let bins: Vec<Option<u32>> = df.column("bin")?.u32()?.iter().collect();
    let axis: Vec<Option<&str>> = df.column("axis")?.str()?.iter().collect();
    let dfs: Vec<Option<f64>> = df.column("df_hz")?.f64()?.iter().collect();
    let freq: Vec<Option<f64>> = df.column("frequency_hz")?.f64()?.iter().collect();
    let amp: Vec<Option<f64>> = df.column("amplitude")?.f64()?.iter().collect();
    let mut out: std::collections::BTreeMap<usize, [Spectrum; 3]> = Default::default();
    for i in 0..df.height() {
        let (Some(r), Some(b), Some(a), Some(d), Some(f), Some(v)) =
            (run[i], bins[i], axis[i], dfs[i], freq[i], amp[i])
        else {
            return Err(TableReadError::Content(format!("row {i} has an empty cell")));
        };
        let k = AXES
            .iter()
            .position(|x| *x == a)
            .ok_or_else(|| TableReadError::Content(format!("row {i} has axis `{a}`, not one of x, y, z")))?;
        let e = out.entry(r as usize).or_insert_with(|| {
            std::array::from_fn(|_| Spectrum {
                df: d,
                amplitude: vec![],
            })
        });
        if b as usize != e[k].amplitude.len() {
            return Err(TableReadError::Content(format!(
                "row {i} is bin {b} of run {r}, axis {a}, where bin {} follows",
                e[k].amplitude.len()
            )));
        }
        if b == 0 {
            e[k].df = d;
        }
        // one spacing per spectrum, every frequency on it (as the writer computes it)
        if d.to_bits() != e[k].df.to_bits() || f.to_bits() != e[k].frequency(b as usize).to_bits() {
            return Err(TableReadError::Content(format!(
                "row {i} (run {r}, axis {a}, bin {b}) has df_hz {d} and frequency_hz {f} where the spectrum's \
                 bins are {} Hz apart",
                e[k].df
            )));
        }
        e[k].amplitude.push(v);
    }
    Ok(out.into_iter().map(|(k, [x, y, z])| (k, Spectra { x, y, z })).collect())
}
