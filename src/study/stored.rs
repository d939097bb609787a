//! The files of a report that are read back: `results.json` (every number
//! of every run but the spectra), `spectra.parquet` and `manifest.json`
//! (how the report was made and which files it holds). Used by merge, diff
//! and the report writer; one schema, one reader.

use super::result::{ExecStats, RunResult};
use super::tables;
use super::StudyError;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Per-run entry of the manifest.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ManifestRun {
    pub index: usize,
    pub variant: String,
    pub hand: String,
    pub hash: String,
    pub status: String,
    pub wall_s: f64,
    pub cached: bool,
    pub params: crate::params::Params,
}

/// `manifest.json`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Manifest {
    pub tool: String,
    pub tool_version: String,
    pub model_version: String,
    pub study_file: String,
    pub study_hash: String,
    pub study_source: String,
    pub date: String,
    pub threads: usize,
    pub total_wall_s: f64,
    pub runs_total: usize,
    pub shard: Option<(usize, usize)>,
    pub stats: ExecStats,
    /// Every file of the report directory but the manifest itself: the
    /// proof that lets a later run replace the directory.
    #[serde(default)]
    pub files: Vec<String>,
    /// The striking mechanism's form of the runs, with the variants that use it.
    #[serde(default)]
    pub mechanism: Vec<(crate::params::MechanismForm, Vec<String>)>,
    /// The time-stepping scheme of the runs and the error estimate's step levels (none: no estimate).
    #[serde(default)]
    pub scheme: crate::params::IntegrationScheme,
    #[serde(default)]
    pub error_levels: Option<u8>,
    pub runs: Vec<ManifestRun>,
}

/// `results.json`: the numbers of every run, without timings (so that two
/// reports of the same inputs are identical file for file).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct StoredResults {
    pub study_hash: String,
    pub model_version: String,
    pub runs_total: usize,
    pub shard: Option<(usize, usize)>,
    pub runs: Vec<RunResult>,
}

/// Reads one JSON file of a report directory.
fn read_report_json<T: serde::de::DeserializeOwned>(dir: &Path, file: &str, what: &str) -> Result<T, StudyError> {
    let path = dir.join(file);
    let text = std::fs::read_to_string(&path).map_err(|e| StudyError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    })?;
    serde_json::from_str(&text)
        .map_err(|e| StudyError::Merge(format!("{} is not a mitigate {what}: {e}", path.display())))
}

/// Reads a report's `results.json`.
pub fn read_results(dir: &Path) -> Result<StoredResults, StudyError> {
    read_report_json(dir, "results.json", "results file")
}

/// File of a report holding every run's spectra.
pub const SPECTRA_FILE: &str = "spectra.parquet";

/// Reads a report's `results.json` with the spectra of `spectra.parquet`.
pub fn read_results_with_spectra(dir: &Path) -> Result<StoredResults, StudyError> {
    let mut r = read_results(dir)?;
    let mut spectra = tables::read_spectra(&dir.join(SPECTRA_FILE))?;
    r.runs = std::mem::take(&mut r.runs)
        .into_iter()
        .map(|run| {
            let s = spectra.remove(&run.index);
            run.with_spectra(s)
        })
        .collect();
    Ok(r)
}

/// Reads a report's `manifest.json`.
pub fn read_manifest(dir: &Path) -> Result<Manifest, StudyError> {
    read_report_json(dir, "manifest.json", "manifest")
}
