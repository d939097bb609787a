//! The files of a report that are read back: `results.json` (every number
//! of every run but the spectra), `spectra.parquet` and `manifest.json`
//! (how the report was made and which files it holds), and the one check
//! that a report directory is whole before `diff` or `merge` trusts it
//! (`verify_report`). One schema, one reader.

use crate::metrics::AXES;
use crate::study::run::result::{ExecStats, RunResult};
use crate::study::store::columns::runs as R;
use crate::study::store::frames::{self, TableReadError};
use crate::study::store::output::{MANIFEST, TOOL};
use crate::study::{ReportError, StudyError};
use polars::prelude::{DataFrame, DataType};
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Display;
use std::path::Path;

/// Per-run entry of the manifest.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ManifestRun {
    pub index: usize,
    pub variant: String,
    pub hand: String,
    /// The model form (a study with `forms` only).
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub form: String,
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
    /// The SHA-256 (hex) of every file of `files`, by name, taken when the
    /// report was written and checked whenever it is read back. `None` in a
    /// report of an earlier mitigate, which recorded none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub digests: Option<BTreeMap<String, String>>,
    /// The striking mechanism's form of the runs, with the variants that use it.
    #[serde(default)]
    pub mechanism: Vec<(crate::params::MechanismForm, Vec<String>)>,
    /// The time-stepping scheme of the runs and the error estimate's step levels (none: no estimate).
    #[serde(default)]
    pub scheme: crate::params::IntegrationScheme,
    #[serde(default)]
    pub error_levels: Option<u8>,
    /// An optimisation without the study's error estimate: the step levels
    /// its best design and the baseline were run again with (their runs'
    /// hashes are those of the reruns).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rerun_error_levels: Option<u8>,
    pub runs: Vec<ManifestRun>,
    /// The manifest sealed under the key of the user who wrote it
    /// (`digest::user_key`): a plain digest anyone can recompute after an
    /// edit, this seal only the key's owner. `None`: written where no key
    /// could be had, or by an earlier mitigate.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seal: Option<Seal>,
}

/// A manifest's seal: the id of the key and the HMAC-SHA256 under it of
/// the manifest without its seal (which lists every file's digest).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Seal {
    pub key_id: String,
    pub hmac: String,
}

impl Manifest {
    /// The manifest's seal under `key`: of its JSON without the seal.
    pub fn seal_under(&self, key: &crate::study::digest::UserKey) -> Seal {
        let bare = Manifest {
            seal: None,
            ..self.clone()
        };
        Seal {
            key_id: key.id.clone(),
            hmac: key.seal(serde_json::to_string(&bare).expect("manifest serialises").as_bytes()),
        }
    }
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

/// File of a report holding every run's numbers but the spectra.
pub const RESULTS_FILE: &str = crate::study::store::names::RESULTS;
/// File of a report holding every run's spectra.
pub const SPECTRA_FILE: &str = crate::study::store::names::SPECTRA;
/// The per-run table, as CSV and as Parquet.
pub const RUNS_CSV: &str = crate::study::store::names::RUNS_CSV;
pub const RUNS_PARQUET: &str = crate::study::store::names::RUNS_PARQUET;
/// The ranking of a full report.
pub const RANKING_CSV: &str = crate::study::store::names::RANKING;

/// The files every report holds beside its manifest.
const CORE_FILES: [&str; 4] = [RESULTS_FILE, RUNS_CSV, RUNS_PARQUET, SPECTRA_FILE];

/// True for a shard `I/N` with 1 ≤ I ≤ N.
pub fn is_valid_shard(i: usize, n: usize) -> bool {
    n > 0 && (1..=n).contains(&i)
}

/// Indices of the runs of shard `i` of `n` (1-based, valid): every n-th
/// run; all runs when unsharded. What a partial report holds.
pub fn shard_indices(total: usize, shard: Option<(usize, usize)>) -> Vec<usize> {
    match shard {
        None => (0..total).collect(),
        Some((i, n)) => (0..total).filter(|k| k % n == i - 1).collect(),
    }
}

/// A file of a report that is not what the report wrote.
fn damaged(path: &Path, what: impl Display) -> StudyError {
    ReportError::Damaged {
        path: path.display().to_string(),
        what: what.to_string(),
    }
    .into()
}

fn read_text(path: &Path) -> Result<String, StudyError> {
    std::fs::read_to_string(path).map_err(|e| match e.kind() {
        std::io::ErrorKind::NotFound => damaged(path, "is missing"),
        _ => StudyError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        },
    })
}

/// Reads a report's `manifest.json`: written by mitigate, in this schema.
fn read_manifest(dir: &Path) -> Result<Manifest, StudyError> {
    let path = dir.join(MANIFEST);
    if !path.exists() {
        let dir = dir.display().to_string();
        return Err(ReportError::NoManifest { dir }.into());
    }
    let value: serde_json::Value = serde_json::from_str(&read_text(&path)?)
        .map_err(|e| damaged(&path, format!("cannot be read as JSON ({e})")))?;
    if value.get("tool").and_then(|t| t.as_str()) != Some(TOOL) {
        return Err(ReportError::NotOurs {
            path: path.display().to_string(),
            tool: value.get("tool").unwrap_or(&serde_json::Value::Null).to_string(),
        }
        .into());
    }
    serde_json::from_value(value).map_err(|e| damaged(&path, format!("is not a mitigate manifest ({e})")))
}

/// Reads a report's `results.json`.
fn read_results(dir: &Path) -> Result<StoredResults, StudyError> {
    let path = dir.join(RESULTS_FILE);
    serde_json::from_str(&read_text(&path)?)
        .map_err(|e| damaged(&path, format!("cannot be read as mitigate results ({e})")))
}

/// The shard of the mitigate report in `dir` when it is a partial report
/// (its manifest readable and says so); `None` for anything else.
pub fn partial_shard(dir: &Path) -> Option<(usize, usize)> {
    let text = std::fs::read_to_string(dir.join(MANIFEST)).ok()?;
    let v: serde_json::Value = serde_json::from_str(&text).ok()?;
    if v.get("tool")?.as_str()? != TOOL {
        return None;
    }
    serde_json::from_value(v.get("shard")?.clone()).ok()?
}

/// The SHA-256 (hex) of each of `files` in `dir`, by name: what a
/// manifest records ([`Manifest::digests`]).
pub fn file_digests(dir: &Path, files: &[String]) -> std::io::Result<BTreeMap<String, String>> {
    files
        .iter()
        .map(|f| Ok((f.clone(), crate::study::digest::sha256_file(&dir.join(f))?)))
        .collect()
}

/// A report directory read back whole and checked.
#[derive(Debug, Clone)]
pub struct VerifiedReport {
    pub manifest: Manifest,
    /// `results.json`, each computed run with its spectra from `spectra.parquet`.
    pub results: StoredResults,
    /// Whether every file was checked against its digest in the manifest
    /// (false: a report of an earlier mitigate, only its structure checked).
    pub sealed: bool,
    /// Whether the manifest's seal was checked under this user's key (false:
    /// no seal, no key, or another user's key: an edit with its digests
    /// recomputed could not be told).
    pub authentic: bool,
}

/// Reads the report in `dir` and checks that it is whole: the manifest is
/// mitigate's and agrees with `results.json` run for run; the runs are
/// those of the report's study (or of its shard); every file the manifest
/// lists is there as a regular file; `runs.csv` and `runs.parquet` hold one
/// row per run, `spectra.parquet` the spectra of every computed run and no
/// other; the other tables, figures and documents are what their names say.
/// Anything else is bad input naming the file and what is wrong with it.
pub fn verify_report(dir: &Path) -> Result<VerifiedReport, StudyError> {
    if !dir.is_dir() {
        let dir = dir.display().to_string();
        return Err(ReportError::NotADirectory { dir }.into());
    }
    let manifest = read_manifest(dir)?;
    check_listed_files(dir, &manifest)?;
    let sealed = check_digests(dir, &manifest)?;
    check_study_hash(dir, &manifest)?;
    let mut results = read_results(dir)?;
    check_runs(dir, &manifest, &results)?;
    check_derived(dir, &results)?;
    for file in [RUNS_CSV, RUNS_PARQUET] {
        check_runs_table(&dir.join(file), &results)?;
    }
    check_runs_tables_agree(dir, &results)?;
    let spectra_path = dir.join(SPECTRA_FILE);
    let mut spectra = frames::read_spectra(&spectra_path).map_err(|e| table_damaged(&spectra_path, e))?;
    check_spectra(&spectra_path, &manifest, &spectra)?;
    for run in &results.runs {
        match (run.is_ok(), spectra.get(&run.index)) {
            (true, None) => {
                return Err(damaged(
                    &spectra_path,
                    format!(
                        "holds no spectra of run {}, which {RESULTS_FILE} says computed",
                        run.index
                    ),
                ))
            }
            (false, Some(_)) => {
                return Err(damaged(
                    &spectra_path,
                    format!("holds spectra of run {}, which {RESULTS_FILE} says failed", run.index),
                ))
            }
            (true, Some(s)) => {
                if let Some(k) = (0..AXES.len()).find(|&k| s.axis(k).amplitude.is_empty()) {
                    return Err(damaged(
                        &spectra_path,
                        format!("run {} has no {} spectrum", run.index, AXES[k]),
                    ));
                }
            }
            (false, None) => {}
        }
    }
    let held: BTreeSet<usize> = results.runs.iter().map(|r| r.index).collect();
    if let Some(k) = spectra.keys().find(|k| !held.contains(*k)) {
        return Err(damaged(
            &spectra_path,
            format!("holds spectra of run {k}, which is not a run of the report"),
        ));
    }
    for name in &manifest.files {
        check_file_content(&dir.join(name), name, &results)?;
    }
    // last: a structural damage is named as such, an edit that keeps the structure by the seal
    let authentic = check_seal(dir, &manifest)?;
    results.runs = std::mem::take(&mut results.runs)
        .into_iter()
        .map(|run| {
            let s = spectra.remove(&run.index);
            run.with_spectra(s)
        })
        .collect();
    Ok(VerifiedReport {
        manifest,
        results,
        sealed,
        authentic,
    })
}

/// Whether the manifest's seal holds under this user's key: `true` when it
/// does, `false` when it cannot be checked (no seal, no key, another key);
/// a seal of this key that does not hold is an edit (damaged).
fn check_seal(dir: &Path, manifest: &Manifest) -> Result<bool, StudyError> {
    let (Some(seal), Some(key)) = (&manifest.seal, crate::study::digest::user_key()) else {
        return Ok(false);
    };
    if seal.key_id != key.id {
        return Ok(false);
    }
    if manifest.seal_under(key).hmac != seal.hmac {
        return Err(damaged(
            &dir.join(MANIFEST),
            "its seal under your key does not match what it lists: the report was edited after mitigate wrote it \
             (its digests recomputed)"
                .to_string(),
        ));
    }
    Ok(true)
}

/// Every run's numbers derive as the metrics derive them (a_hv from its Wh
/// RMS, g from m/s², the exposure from a_hv): a `results.json` edited with
/// its digest recomputed (and `runs.csv` and `runs.parquet` edited alike)
/// is still damaged.
fn check_derived(dir: &Path, results: &StoredResults) -> Result<(), StudyError> {
    for r in &results.runs {
        if let Some(why) = r.inconsistency() {
            return Err(damaged(
                &dir.join(RESULTS_FILE),
                format!("run {} ({}, {}): {why}", r.index, r.variant, r.hand),
            ));
        }
    }
    Ok(())
}

/// Every listed file is what the report wrote: its SHA-256 is the one the
/// manifest records. Returns whether the manifest records digests (a
/// report of an earlier mitigate has none: false, nothing checked here).
fn check_digests(dir: &Path, manifest: &Manifest) -> Result<bool, StudyError> {
    let manifest_path = dir.join(MANIFEST);
    let Some(digests) = &manifest.digests else {
        return Ok(false);
    };
    if let Some(extra) = digests.keys().find(|k| !manifest.files.contains(k)) {
        return Err(damaged(
            &manifest_path,
            format!("records a digest of `{extra}`, which it does not list as a file of the report"),
        ));
    }
    for name in &manifest.files {
        let path = dir.join(name);
        let Some(recorded) = digests.get(name) else {
            return Err(damaged(
                &manifest_path,
                format!("lists {name} but records no digest of it"),
            ));
        };
        let now = crate::study::digest::sha256_file(&path).map_err(|e| StudyError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        if &now != recorded {
            return Err(damaged(
                &path,
                format!(
                    "is not the file the report wrote (its SHA-256 is {now}, {MANIFEST} records {recorded}): \
                     it was changed or damaged since"
                ),
            ));
        }
    }
    Ok(true)
}

/// The manifest's study hash is the SHA-256 of the study source it holds
/// (a forged source, or hash, is refused: merge plans the runs from it).
fn check_study_hash(dir: &Path, manifest: &Manifest) -> Result<(), StudyError> {
    let of_source = crate::study::digest::sha256_hex(manifest.study_source.as_bytes());
    if of_source != manifest.study_hash {
        return Err(damaged(
            &dir.join(MANIFEST),
            format!(
                "its study_hash {} is not the SHA-256 of its study_source ({of_source}): the manifest was edited",
                manifest.study_hash
            ),
        ));
    }
    Ok(())
}

/// `runs.csv` and `runs.parquet` are one table written twice: they agree
/// cell by cell (numbers to 1e-12), and their a_hv and Wh RMS are those of
/// `results.json` (an edited number in either is found, digests or not).
fn check_runs_tables_agree(dir: &Path, results: &StoredResults) -> Result<(), StudyError> {
    let (csv_path, pq_path) = (dir.join(RUNS_CSV), dir.join(RUNS_PARQUET));
    let csv = frames::read_csv(&csv_path).map_err(|e| table_damaged(&csv_path, e))?;
    let pq = frames::read_parquet(&pq_path).map_err(|e| table_damaged(&pq_path, e))?;
    let bad = |e: polars::error::PolarsError| damaged(&pq_path, format!("is not the runs table ({e})"));
    let csv_names: Vec<String> = csv.get_column_names().iter().map(|n| n.to_string()).collect();
    let pq_names: Vec<String> = pq.get_column_names().iter().map(|n| n.to_string()).collect();
    if csv_names != pq_names {
        return Err(damaged(
            &csv_path,
            format!("its columns are not those of {RUNS_PARQUET} (the same table)"),
        ));
    }
    let close = |a: f64, b: f64| a == b || (a.is_nan() && b.is_nan()) || (a - b).abs() <= 1e-12 * a.abs().max(b.abs());
    for name in &csv_names {
        let text = csv.column(name).and_then(|c| c.str().cloned()).map_err(bad)?;
        let col = pq.column(name).map_err(bad)?;
        let numeric = col.dtype().is_primitive_numeric();
        let values: Vec<Option<f64>> = if numeric {
            col.cast(&DataType::Float64)
                .and_then(|c| Ok(c.f64()?.iter().collect()))
                .map_err(bad)?
        } else {
            vec![]
        };
        let strings = if numeric {
            None
        } else {
            Some(col.cast(&DataType::String).map_err(bad)?)
        };
        for row in 0..csv.height() {
            let cell = text.get(row);
            let agree = match (numeric, cell) {
                (true, None | Some("")) => values[row].is_none(),
                (true, Some(t)) => match (t.parse::<f64>(), values[row]) {
                    (Ok(a), Some(b)) => close(a, b),
                    _ => false,
                },
                (false, cell) => {
                    let s = strings.as_ref().expect("text column");
                    s.str().map_err(bad)?.get(row).unwrap_or_default() == cell.unwrap_or_default()
                }
            };
            if !agree {
                return Err(damaged(
                    &csv_path,
                    format!(
                        "row {}, column {name} holds {} where {RUNS_PARQUET} holds another value",
                        row + 1,
                        cell.map_or("nothing".to_string(), |c| format!("`{c}`"))
                    ),
                ));
            }
        }
    }
    type Of = fn(&crate::metrics::Metrics) -> f64;
    let headline: [(&str, Of); 4] = [
        (R::A_HV, |m| m.a_hv),
        (R::WH_RMS[0], |m| m.wh_rms.x),
        (R::WH_RMS[1], |m| m.wh_rms.y),
        (R::WH_RMS[2], |m| m.wh_rms.z),
    ];
    for (name, of) in headline {
        let Ok(col) = pq.column(name) else { continue };
        let values: Vec<Option<f64>> = col
            .cast(&DataType::Float64)
            .and_then(|c| Ok(c.f64()?.iter().collect()))
            .map_err(bad)?;
        for (run, v) in results.runs.iter().zip(values) {
            let stored = run.metrics().map(of);
            let agree = match (stored, v) {
                (Some(a), Some(b)) => close(a, b),
                (None, None) => true,
                _ => false,
            };
            if !agree {
                return Err(damaged(
                    &pq_path,
                    format!(
                        "run {} has {name} {} where {RESULTS_FILE} has {}",
                        run.index,
                        v.map_or("(empty)".into(), |x| x.to_string()),
                        stored.map_or("(none)".into(), |x| x.to_string())
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// The spectra are what a run writes: each run's three axes of one bin
/// spacing and length, every amplitude finite and not negative, and the
/// bin spacing the run's window gives (about 1/window_s: a spacing changed
/// in the file moves every frequency).
fn check_spectra(
    path: &Path,
    manifest: &Manifest,
    spectra: &BTreeMap<usize, crate::metrics::Spectra>,
) -> Result<(), StudyError> {
    let window: BTreeMap<usize, f64> = manifest
        .runs
        .iter()
        .map(|r| (r.index, r.params.integration.window_s))
        .collect();
    for (run, s) in spectra {
        let (x, y, z) = (&s.x, &s.y, &s.z);
        if !(x.amplitude.len() == y.amplitude.len() && y.amplitude.len() == z.amplitude.len()) {
            return Err(damaged(
                path,
                format!(
                    "run {run} has {}, {} and {} bins on x, y and z, where a run has as many on each axis",
                    x.amplitude.len(),
                    y.amplitude.len(),
                    z.amplitude.len()
                ),
            ));
        }
        for (k, a) in [x, y, z].into_iter().enumerate() {
            if let Some((b, v)) = a
                .amplitude
                .iter()
                .enumerate()
                .find(|(_, v)| !(v.is_finite() && **v >= 0.0))
            {
                return Err(damaged(
                    path,
                    format!(
                        "run {run}, axis {}, bin {b} has amplitude {v}; an amplitude is finite and not negative",
                        AXES[k]
                    ),
                ));
            }
            let w = window.get(run).copied().unwrap_or(f64::NAN);
            let ratio = a.df * w;
            if a.df != x.df || a.df.is_nan() || a.df <= 0.0 || !(0.9..=1.1).contains(&ratio) {
                return Err(damaged(
                    path,
                    format!(
                        "run {run}, axis {} has bins {} Hz apart where its window of {w} s gives about {} Hz",
                        AXES[k],
                        a.df,
                        1.0 / w
                    ),
                ));
            }
        }
    }
    Ok(())
}

fn table_damaged(path: &Path, e: TableReadError) -> StudyError {
    match e {
        TableReadError::Open(e) if e.kind() == std::io::ErrorKind::NotFound => damaged(path, "is missing"),
        e => damaged(path, e),
    }
}

/// Every file the manifest lists (and every file a report holds) is there
/// as a regular file.
fn check_listed_files(dir: &Path, manifest: &Manifest) -> Result<(), StudyError> {
    let manifest_path = dir.join(MANIFEST);
    for name in &manifest.files {
        if Path::new(name).file_name().and_then(|n| n.to_str()) != Some(name.as_str()) || name == MANIFEST {
            return Err(damaged(
                &manifest_path,
                format!("lists `{name}`, which is not a file name of the report"),
            ));
        }
        let path = dir.join(name);
        match std::fs::symlink_metadata(&path) {
            Ok(m) if m.is_file() => {}
            Ok(_) => return Err(damaged(&path, "is not a regular file (the manifest lists it as one)")),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                return Err(damaged(&path, "is missing (the manifest lists it)"))
            }
            Err(e) => {
                return Err(StudyError::Io {
                    path: path.display().to_string(),
                    message: e.to_string(),
                })
            }
        }
    }
    if let Some(core) = CORE_FILES
        .iter()
        .find(|c| !manifest.files.iter().any(|f| f.as_str() == **c))
    {
        return Err(damaged(
            &manifest_path,
            format!("does not list {core}, which every report holds"),
        ));
    }
    Ok(())
}

/// `results.json` agrees with the manifest, and holds the runs its study
/// (or its shard) calls for.
fn check_runs(dir: &Path, manifest: &Manifest, results: &StoredResults) -> Result<(), StudyError> {
    let (results_path, manifest_path) = (dir.join(RESULTS_FILE), dir.join(MANIFEST));
    let shard_label = |s: Option<(usize, usize)>| s.map_or("none".to_string(), |(i, n)| format!("{i}/{n}"));
    let fields = [
        ("study_hash", results.study_hash.clone(), manifest.study_hash.clone()),
        (
            "model_version",
            results.model_version.clone(),
            manifest.model_version.clone(),
        ),
        (
            "runs_total",
            results.runs_total.to_string(),
            manifest.runs_total.to_string(),
        ),
        ("shard", shard_label(results.shard), shard_label(manifest.shard)),
    ];
    for (field, r, m) in fields {
        if r != m {
            return Err(damaged(
                &results_path,
                format!("its {field} is {r} where {MANIFEST} says {m}"),
            ));
        }
    }
    if let Some((i, n)) = results.shard.filter(|&(i, n)| !is_valid_shard(i, n)) {
        return Err(damaged(
            &results_path,
            format!("its shard {i}/{n} is not one of 1/{n} … {n}/{n}"),
        ));
    }
    let expected = shard_indices(results.runs_total, results.shard);
    let held: Vec<usize> = results.runs.iter().map(|r| r.index).collect();
    if held != expected {
        let of = match results.shard {
            None => format!("the study's {} runs", results.runs_total),
            Some((i, n)) => format!("shard {i}/{n} of the study's {} runs", results.runs_total),
        };
        let what = match held.iter().zip(&expected).find(|(h, e)| h != e) {
            Some((h, e)) if held.len() == expected.len() => format!("holds run {h} where {of} have run {e}"),
            _ => format!("holds {} runs where {of} are {}", held.len(), expected.len()),
        };
        return Err(damaged(&results_path, what));
    }
    if manifest.runs.len() != results.runs.len() {
        return Err(damaged(
            &manifest_path,
            format!(
                "lists {} runs where {RESULTS_FILE} holds {}",
                manifest.runs.len(),
                results.runs.len()
            ),
        ));
    }
    for (m, r) in manifest.runs.iter().zip(&results.runs) {
        if (m.index, &m.variant, &m.hand, &m.form, &m.hash) != (r.index, &r.variant, &r.hand, &r.form, &r.hash) {
            return Err(damaged(
                &manifest_path,
                format!(
                    "lists run {} as `{}` with hand `{}` (hash {}) where {RESULTS_FILE} has run {} `{}` with hand `{}` (hash {})",
                    m.index, m.variant, m.hand, m.hash, r.index, r.variant, r.hand, r.hash
                ),
            ));
        }
    }
    Ok(())
}

/// The `run` and `hash` cells of a runs table's rows.
type RunCells = (Vec<Option<u64>>, Vec<Option<String>>);

/// The `run` and `hash` columns of a runs table, whatever types they were read as.
fn run_and_hash(df: &DataFrame) -> Result<RunCells, TableReadError> {
    let run = df.column(R::RUN)?.cast(&DataType::UInt64)?;
    let hash = df.column(R::HASH)?.cast(&DataType::String)?;
    let runs = run.u64()?.iter().collect();
    let hashes = hash.str()?.iter().map(|h| h.map(str::to_string)).collect();
    Ok((runs, hashes))
}

/// A runs table holds one row per run, in order, each with the run's index
/// and hash (the last column, so a cut row shows).
fn check_runs_table(path: &Path, results: &StoredResults) -> Result<(), StudyError> {
    let read = if path.extension().is_some_and(|e| e == "csv") {
        frames::read_csv(path)
    } else {
        frames::read_parquet(path)
    };
    let df = read.map_err(|e| table_damaged(path, e))?;
    let (runs, hashes) = run_and_hash(&df).map_err(|e| table_damaged(path, e))?;
    if runs.len() != results.runs.len() {
        return Err(damaged(
            path,
            format!(
                "has {} rows where {RESULTS_FILE} holds {} runs",
                runs.len(),
                results.runs.len()
            ),
        ));
    }
    for (row, (r, (run, hash))) in results.runs.iter().zip(runs.iter().zip(&hashes)).enumerate() {
        if *run != Some(r.index as u64) || hash.as_deref() != Some(r.hash.as_str()) {
            return Err(damaged(
                path,
                format!(
                    "row {} has run {} with hash {} where {RESULTS_FILE} has run {} with hash {}",
                    row + 1,
                    run.map_or("(empty)".into(), |x| x.to_string()),
                    hash.as_deref().unwrap_or("(empty)"),
                    r.index,
                    r.hash
                ),
            ));
        }
    }
    Ok(())
}

/// A CSV table as the writer leaves it: every row with as many cells as
/// the header, and the last row ended (a row cut anywhere shows, even one
/// whose cells still parse).
fn check_csv_shape(path: &Path) -> Result<(), StudyError> {
    let bytes = std::fs::read(path).map_err(|e| StudyError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    })?;
    if !bytes.ends_with(b"\n") {
        return Err(damaged(
            path,
            "its last row is cut (the file does not end with a line break)",
        ));
    }
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(true)
        .flexible(true)
        .from_reader(bytes.as_slice());
    let header = rdr
        .headers()
        .map_err(|e| damaged(path, format!("cannot be read as CSV ({e})")))?
        .len();
    for (row, rec) in rdr.records().enumerate() {
        let rec = rec.map_err(|e| damaged(path, format!("cannot be read as CSV ({e})")))?;
        if rec.len() != header {
            return Err(damaged(
                path,
                format!("row {} has {} cells where the header has {header}", row + 1, rec.len()),
            ));
        }
    }
    Ok(())
}

/// The content of a listed file beyond the run tables: tables parse (the
/// ranking with one row per variant), figures start as their format does
/// (an SVG also ends), documents are not empty and the HTML is complete.
fn check_file_content(path: &Path, name: &str, results: &StoredResults) -> Result<(), StudyError> {
    const PNG_SIGNATURE: &[u8] = b"\x89PNG\r\n\x1a\n";
    let bytes = || {
        std::fs::read(path).map_err(|e| StudyError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })
    };
    if name.ends_with(".csv") {
        check_csv_shape(path)?;
    }
    if CORE_FILES.contains(&name) {
        return Ok(());
    }
    if name == RANKING_CSV {
        let df = frames::read_csv(path).map_err(|e| table_damaged(path, e))?;
        // one row per variant of each form (a study without forms has one, unnamed)
        let variants: BTreeSet<(&str, &str)> = results
            .runs
            .iter()
            .map(|r| (r.variant.as_str(), r.form.as_str()))
            .collect();
        if df.height() != variants.len() {
            return Err(damaged(
                path,
                format!(
                    "has {} rows where the report's runs are of {} variants",
                    df.height(),
                    variants.len()
                ),
            ));
        }
    } else if name.ends_with(".csv") {
        frames::read_csv(path).map_err(|e| table_damaged(path, e))?;
    } else if name.ends_with(".png") {
        if !bytes()?.starts_with(PNG_SIGNATURE) {
            return Err(damaged(path, "is not a PNG image"));
        }
    } else if name.ends_with(".svg") {
        let text = String::from_utf8_lossy(&bytes()?).trim().to_string();
        if !(text.starts_with("<svg") || text.starts_with("<?xml")) || !text.ends_with("</svg>") {
            return Err(damaged(path, "is not a complete SVG image"));
        }
    } else if name.ends_with(".md") {
        if bytes()?.iter().all(u8::is_ascii_whitespace) {
            return Err(damaged(path, "is empty"));
        }
    } else if name.ends_with(".html") {
        let text = String::from_utf8_lossy(&bytes()?).to_string();
        if !text.trim_end().ends_with("</html>") {
            return Err(damaged(path, "is not a complete HTML document (no closing </html>)"));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The SHA-256 of an empty study source.
    const EMPTY: &str = "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855";

    /// A manifest of a report with no runs that lists `files`.
    fn manifest_listing(dir: &Path, files: &[&str]) {
        let m = serde_json::json!({
            "tool": TOOL, "tool_version": "0", "model_version": "m", "study_file": "s.ron",
            "study_hash": EMPTY, "study_source": "", "date": "", "threads": 1, "total_wall_s": 0.0,
            "runs_total": 0, "shard": null,
            "stats": {"computed": 0, "cached": 0, "corrupt_cache_records": 0},
            "files": files, "runs": []
        });
        std::fs::write(dir.join(MANIFEST), m.to_string()).unwrap();
    }

    fn message(r: Result<VerifiedReport, StudyError>) -> String {
        let e = r.expect_err("refused");
        assert!(e.is_input(), "{e}");
        e.to_string()
    }

    #[test]
    fn shards_partition_the_runs() {
        for n in 1..=4 {
            let mut all: Vec<usize> = (1..=n).flat_map(|i| shard_indices(10, Some((i, n)))).collect();
            all.sort();
            assert_eq!(all, shard_indices(10, None), "{n} shards");
        }
        assert!(is_valid_shard(1, 1) && is_valid_shard(3, 3));
        assert!(!is_valid_shard(0, 3) && !is_valid_shard(4, 3) && !is_valid_shard(0, 0));
    }

    #[test]
    fn only_a_directory_with_mitigate_s_manifest_is_a_report() {
        let d = tempfile::tempdir().unwrap();
        let e = message(verify_report(d.path()));
        assert!(e.contains("not a mitigate report") && e.contains(MANIFEST), "{e}");
        let e = message(verify_report(&d.path().join("nowhere")));
        assert!(e.contains("not a report directory"), "{e}");
        std::fs::write(d.path().join(MANIFEST), r#"{"tool":"other"}"#).unwrap();
        let e = message(verify_report(d.path()));
        assert!(e.contains("not written by mitigate") && e.contains("\"other\""), "{e}");
        std::fs::write(d.path().join(MANIFEST), r#"{"tool":"mitigate","runs":["#).unwrap();
        let e = message(verify_report(d.path()));
        assert!(
            e.contains("manifest.json: cannot be read as JSON") && e.contains("damaged"),
            "{e}"
        );
        assert_eq!(partial_shard(d.path()), None);
    }

    #[test]
    fn every_listed_file_and_every_table_a_report_holds_must_be_there() {
        let d = tempfile::tempdir().unwrap();
        manifest_listing(d.path(), &["../elsewhere.txt"]);
        let e = message(verify_report(d.path()));
        assert!(e.contains("lists `../elsewhere.txt`"), "{e}");
        manifest_listing(d.path(), &["report.md"]);
        let e = message(verify_report(d.path()));
        assert!(e.contains("report.md: is missing"), "{e}");
        std::fs::create_dir(d.path().join("report.md")).unwrap();
        let e = message(verify_report(d.path()));
        assert!(e.contains("report.md: is not a regular file"), "{e}");
        std::fs::remove_dir(d.path().join("report.md")).unwrap();
        std::fs::write(d.path().join("report.md"), "# r").unwrap();
        let e = message(verify_report(d.path()));
        assert!(e.contains("does not list results.json"), "{e}");
    }

    #[test]
    fn results_that_disagree_with_the_manifest_are_damaged() {
        let d = tempfile::tempdir().unwrap();
        manifest_listing(d.path(), &CORE_FILES);
        for f in CORE_FILES {
            std::fs::write(d.path().join(f), "").unwrap();
        }
        let results = |hash: &str, total: usize| {
            serde_json::json!({"study_hash": hash, "model_version": "m", "runs_total": total, "shard": null, "runs": []})
                .to_string()
        };
        std::fs::write(d.path().join(RESULTS_FILE), results("other", 0)).unwrap();
        let e = message(verify_report(d.path()));
        assert!(
            e.contains(&format!(
                "results.json: its study_hash is other where manifest.json says {EMPTY}"
            )),
            "{e}"
        );
        std::fs::write(d.path().join(RESULTS_FILE), "{").unwrap();
        let e = message(verify_report(d.path()));
        assert!(e.contains("results.json: cannot be read as mitigate results"), "{e}");
        // no runs where the study has none: the empty tables are next
        std::fs::write(d.path().join(RESULTS_FILE), results(EMPTY, 0)).unwrap();
        let e = message(verify_report(d.path()));
        assert!(
            e.contains("runs.csv: cannot be read as CSV") && e.contains("rerun the study"),
            "{e}"
        );
    }

    #[test]
    fn figures_and_documents_must_be_complete() {
        let d = tempfile::tempdir().unwrap();
        let results = StoredResults {
            study_hash: "h".into(),
            model_version: "m".into(),
            runs_total: 0,
            shard: None,
            runs: vec![],
        };
        let check = |name: &str, content: &[u8]| {
            let p = d.path().join(name);
            std::fs::write(&p, content).unwrap();
            check_file_content(&p, name, &results).map_err(|e| e.to_string())
        };
        assert!(check("a.png", b"\x89PNG\r\n\x1a\nIHDR").is_ok());
        assert!(check("a.png", b"").unwrap_err().contains("a.png: is not a PNG image"));
        assert!(check("a.svg", b"<svg width=\"1\">\n</svg>\n").is_ok());
        assert!(check("a.svg", b"<svg width=\"1\">\n<path")
            .unwrap_err()
            .contains("not a complete SVG"));
        assert!(check("report.md", b"# t\n").is_ok());
        assert!(check("report.md", b" \n").unwrap_err().contains("report.md: is empty"));
        assert!(check("report.html", b"<html><body></body></html>\n").is_ok());
        assert!(check("report.html", b"<html><body>").unwrap_err().contains("</html>"));
        assert!(
            check("notes.ron", b"").is_ok(),
            "presence is all a file of unknown kind needs"
        );
        assert!(check(RANKING_CSV, b"rank,variant\n").is_ok());
        assert!(check(RANKING_CSV, b"rank,variant\n1,baseline\n")
            .unwrap_err()
            .contains("has 1 rows where the report's runs are of 0 variants"));
    }

    #[test]
    fn a_partial_report_is_known_by_its_manifest() {
        let d = tempfile::tempdir().unwrap();
        std::fs::write(d.path().join(MANIFEST), r#"{"tool":"mitigate","shard":[2,3]}"#).unwrap();
        assert_eq!(partial_shard(d.path()), Some((2, 3)));
        std::fs::write(d.path().join(MANIFEST), r#"{"tool":"mitigate","shard":null}"#).unwrap();
        assert_eq!(partial_shard(d.path()), None);
        std::fs::write(d.path().join(MANIFEST), r#"{"tool":"other","shard":[2,3]}"#).unwrap();
        assert_eq!(partial_shard(d.path()), None);
    }
}
