//! Running a study end to end and writing its report directory:
//! `runs.csv`, `runs.parquet`, `ranking.csv`, `results.json`, the figures,
//! `report.md`, a self-contained `report.html` and `manifest.json`.
//!
//! The directory is assembled in a temporary sibling and renamed into place
//! at the end, so a failure never leaves a half report and never destroys
//! the previous one.

use super::cache::Cache;
use super::exec::{execute, ExecOptions, ExecStats, RunResult, RunSettings, RunStatus, MODEL_VERSION};
use super::expand::{parse_study, plan, Plan, RunSpec, BASELINE};
use super::plots::{self, Series};
use super::spec::{HandRef, Transform};
use super::tables::{self, f64_column, str_column};
use super::StudyError;
use crate::metrics::{Spectrum, G};
use base64::Engine;
use polars::prelude::DataFrame;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Where the run cache lives.
#[derive(Debug, Clone, PartialEq)]
pub enum CacheMode {
    /// `<report dir parent>/.cache/` (shared by the studies of a reports folder).
    Default,
    Dir(PathBuf),
    Off,
}

/// Options of `mitigate run`.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Report directory; default `reports/<study stem>`.
    pub out: Option<PathBuf>,
    pub threads: Option<usize>,
    pub progress: bool,
    pub cache: CacheMode,
    /// Run only slice I of N (1-based) and write a partial report.
    pub shard: Option<(usize, usize)>,
    pub abort_after: Option<usize>,
}

impl Default for RunOptions {
    fn default() -> Self {
        Self {
            out: None,
            threads: None,
            progress: false,
            cache: CacheMode::Default,
            shard: None,
            abort_after: None,
        }
    }
}

/// What a study run produced.
#[derive(Debug, Clone)]
pub struct StudyOutcome {
    pub report_dir: PathBuf,
    pub runs: usize,
    pub failed: usize,
    pub stats: ExecStats,
    pub wall_s: f64,
    /// The ranking's rows, best first.
    pub top: Vec<TopRow>,
}

/// One row of the ranking as printed by `mitigate run`.
#[derive(Debug, Clone, PartialEq)]
pub struct TopRow {
    pub rank: Option<u32>,
    pub variant: String,
    pub a_hv_mean: Option<f64>,
    pub reduction_pct: Option<f64>,
    pub tightening_flag: bool,
}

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
    pub runs: Vec<ManifestRun>,
}

/// Default report directory of a study file.
pub fn default_report_dir(study: &Path) -> PathBuf {
    let stem = study
        .file_stem()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_else(|| "study".into());
    PathBuf::from("reports").join(stem)
}

/// Indices of the runs of shard `i` of `n` (1-based): every n-th run.
pub fn shard_indices(total: usize, shard: Option<(usize, usize)>) -> Vec<usize> {
    match shard {
        None => (0..total).collect(),
        Some((i, n)) => (0..total).filter(|k| k % n == i - 1).collect(),
    }
}

/// Runs a planned study and writes its report.
pub fn run_study(plan: Plan, opts: &RunOptions) -> Result<StudyOutcome, StudyError> {
    if let Some(cal) = plan.file.study.calibration.clone() {
        if opts.shard.is_some() {
            return Err(plan.file.error_at(
                "calibration",
                0,
                "a calibration runs in rounds and cannot be sharded; run it whole".into(),
            ));
        }
        return super::calibrate::run_calibration(plan, &cal, opts);
    }
    if let Some((i, n)) = opts.shard {
        if n == 0 || i == 0 || i > n {
            return Err(StudyError::At {
                file: "--shard".into(),
                line: 1,
                col: 1,
                message: format!("shard {i}/{n}: give I/N with 1 ≤ I ≤ N"),
            });
        }
    }
    let t0 = Instant::now();
    let out = opts.out.clone().unwrap_or_else(|| default_report_dir(&plan.file.path));
    let cache = match &opts.cache {
        CacheMode::Off => None,
        CacheMode::Default => Some(default_cache_dir(&out)),
        CacheMode::Dir(d) => Some(d.clone()),
    }
    .map(|d| {
        Cache::new(&d).map_err(|e| StudyError::Write {
            path: d.display().to_string(),
            message: e.to_string(),
        })
    })
    .transpose()?;
    let selected: Vec<RunSpec> = shard_indices(plan.runs.len(), opts.shard)
        .into_iter()
        .map(|k| plan.runs[k].clone())
        .collect();
    let settings = RunSettings {
        metrics: plan.file.study.metrics.clone(),
        daily_hours: plan.file.study.daily_hours,
    };
    let threads = opts.threads.unwrap_or_else(rayon::current_num_threads);
    let (results, stats) = execute(
        &selected,
        &settings,
        &ExecOptions {
            threads: opts.threads,
            progress: opts.progress,
            cache,
            abort_after: opts.abort_after,
        },
    );
    let wall_s = t0.elapsed().as_secs_f64();
    write_report(&plan, &results, &out, opts.shard, threads, stats, wall_s)
}

/// The cache folder used when none is given.
pub fn default_cache_dir(report_dir: &Path) -> PathBuf {
    report_dir
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_default()
        .join(".cache")
}

/// Writes the report of `results` (all runs, or one shard's) into `out`.
pub fn write_report(
    plan: &Plan,
    results: &[RunResult],
    out: &Path,
    shard: Option<(usize, usize)>,
    threads: usize,
    stats: ExecStats,
    wall_s: f64,
) -> Result<StudyOutcome, StudyError> {
    let parent = out
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(parent).map_err(|e| werr(parent, e))?;
    let name = out
        .file_name()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_else(|| "report".into());
    let tmp = parent.join(format!(".{name}.tmp-{}", std::process::id()));
    if tmp.exists() {
        std::fs::remove_dir_all(&tmp).map_err(|e| werr(&tmp, e))?;
    }
    std::fs::create_dir_all(&tmp).map_err(|e| werr(&tmp, e))?;
    let outcome = fill_report(plan, results, &tmp, shard, threads, stats, wall_s);
    let mut outcome = match outcome {
        Ok(o) => o,
        Err(e) => {
            let _ = std::fs::remove_dir_all(&tmp);
            return Err(e);
        }
    };
    // swap into place: the old report survives until the new one is complete
    let old = parent.join(format!(".{name}.old-{}", std::process::id()));
    if out.exists() {
        std::fs::rename(out, &old).map_err(|e| werr(out, e))?;
    }
    if let Err(e) = std::fs::rename(&tmp, out) {
        if old.exists() {
            let _ = std::fs::rename(&old, out);
        }
        return Err(werr(out, e));
    }
    if old.exists() {
        std::fs::remove_dir_all(&old).map_err(|e| werr(&old, e))?;
    }
    outcome.report_dir = out.to_path_buf();
    Ok(outcome)
}

fn werr(path: &Path, e: impl std::fmt::Display) -> StudyError {
    StudyError::Write {
        path: path.display().to_string(),
        message: e.to_string(),
    }
}

fn write_text(path: &Path, text: &str) -> Result<(), StudyError> {
    std::fs::write(path, text).map_err(|e| werr(path, e))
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

fn fill_report(
    plan: &Plan,
    results: &[RunResult],
    dir: &Path,
    shard: Option<(usize, usize)>,
    threads: usize,
    stats: ExecStats,
    wall_s: f64,
) -> Result<StudyOutcome, StudyError> {
    let study = &plan.file.study;
    let stored = StoredResults {
        study_hash: plan.file.hash.clone(),
        model_version: MODEL_VERSION.into(),
        runs_total: plan.runs.len(),
        shard,
        runs: results
            .iter()
            .map(|r| RunResult {
                wall_s: 0.0,
                cached: false,
                ..r.clone()
            })
            .collect(),
    };
    write_text(
        &dir.join("results.json"),
        &serde_json::to_string_pretty(&stored).expect("results serialise"),
    )?;
    let manifest = Manifest {
        tool: "mitigate".into(),
        tool_version: env!("CARGO_PKG_VERSION").into(),
        model_version: MODEL_VERSION.into(),
        study_file: plan.file.path.display().to_string(),
        study_hash: plan.file.hash.clone(),
        study_source: plan.file.source.clone(),
        date: humantime::format_rfc3339_seconds(std::time::SystemTime::now()).to_string(),
        threads,
        total_wall_s: wall_s,
        runs_total: plan.runs.len(),
        shard,
        stats,
        runs: results
            .iter()
            .map(|r| ManifestRun {
                index: r.index,
                variant: r.variant.clone(),
                hand: r.hand.clone(),
                hash: r.hash.clone(),
                status: r.status.label().into(),
                wall_s: r.wall_s,
                cached: r.cached,
                params: plan.runs[r.index].params.clone(),
            })
            .collect(),
    };
    write_text(
        &dir.join("manifest.json"),
        &serde_json::to_string_pretty(&manifest).expect("manifest serialises"),
    )?;
    let mut runs = tables::runs_frame(plan, results)?;
    tables::write_csv(&mut runs, &dir.join("runs.csv"))?;
    tables::write_parquet(&mut runs, &dir.join("runs.parquet"))?;
    let failed = results.iter().filter(|r| r.status != RunStatus::Ok).count();
    if shard.is_some() {
        return Ok(StudyOutcome {
            report_dir: dir.to_path_buf(),
            runs: results.len(),
            failed,
            stats,
            wall_s,
            top: vec![],
        });
    }
    if let Some(cal) = &study.calibration {
        let (mut table, hands, best) = super::calibrate::calibration_table(plan, results)?;
        tables::write_csv(&mut table, &dir.join("calibration.csv"))?;
        let hands_text =
            ron::ser::to_string_pretty(&hands, ron::ser::PrettyConfig::default()).expect("hands serialise");
        write_text(
            &dir.join(&cal.write_hands),
            &format!(
                "// Hand models calibrated by `mitigate run {}`\n{hands_text}\n",
                plan.file.path.display()
            ),
        )?;
        let mut figures = Figures { items: vec![] };
        let labelled: Vec<(String, &RunResult)> = best
            .iter()
            .filter_map(|b| {
                results
                    .iter()
                    .find(|r| r.swept.iter().map(|x| x.1).collect::<Vec<_>>() == b.hz.to_vec())
                    .map(|r| (format!("model cal-{}", b.name), r))
            })
            .collect();
        draw_axis_spectra(plan, dir, &mut figures, |k| {
            let mut v: Vec<(String, Spectrum)> = labelled
                .iter()
                .filter_map(|(l, r)| r.spectra.as_ref().map(|s| (l.clone(), s.axis(k).clone())))
                .collect();
            v.extend(super::calibrate::measured_spectra(plan, k)?);
            Ok(v)
        })?;
        let section = super::calibrate::calibration_markdown(plan, &best, results.len(), &cal.write_hands);
        let md = markdown(plan, results, None, None, Some(section), &figures)?;
        write_text(&dir.join("report.md"), &md)?;
        write_text(&dir.join("report.html"), &html(&md, dir, &figures)?)?;
        return Ok(StudyOutcome {
            report_dir: dir.to_path_buf(),
            runs: results.len(),
            failed,
            stats,
            wall_s,
            top: vec![],
        });
    }
    let mut ranking = tables::ranking_frame(plan, &runs, study.rank_by, study.tightening_tolerance_pct)?;
    tables::write_csv(&mut ranking, &dir.join("ranking.csv"))?;
    let validation = super::calibrate::validation_table(plan, results)?;
    if let Some(v) = &validation {
        let mut v = v.clone();
        tables::write_csv(&mut v, &dir.join("validation.csv"))?;
    }
    let figures = draw_figures(plan, results, &ranking, dir)?;
    let top = top_rows(&ranking)?;
    let section = validation
        .as_ref()
        .map(super::calibrate::validation_markdown)
        .transpose()?;
    let md = markdown(plan, results, Some(&ranking), section, None, &figures)?;
    write_text(&dir.join("report.md"), &md)?;
    write_text(&dir.join("report.html"), &html(&md, dir, &figures)?)?;
    Ok(StudyOutcome {
        report_dir: dir.to_path_buf(),
        runs: results.len(),
        failed,
        stats,
        wall_s,
        top,
    })
}

fn top_rows(ranking: &DataFrame) -> Result<Vec<TopRow>, StudyError> {
    let ranks: Vec<Option<u32>> = ranking.column("rank")?.u32()?.iter().collect();
    let names = str_column(ranking, "variant")?;
    let a = f64_column(ranking, "a_hv_mean")?;
    let red = f64_column(ranking, "a_hv_reduction_pct")?;
    let flag: Vec<bool> = ranking
        .column("tightening_flag")?
        .bool()?
        .iter()
        .map(|b| b.unwrap_or(false))
        .collect();
    Ok((0..names.len())
        .map(|i| TopRow {
            rank: ranks[i],
            variant: names[i].clone(),
            a_hv_mean: a[i],
            reduction_pct: red[i],
            tightening_flag: flag[i],
        })
        .collect())
}

/// Hand-averaged amplitude spectrum of a variant's successful runs.
fn mean_spectrum(results: &[RunResult], variant: &str, axis: usize) -> Option<Spectrum> {
    let specs: Vec<&Spectrum> = results
        .iter()
        .filter(|r| r.variant == variant)
        .filter_map(|r| r.spectra.as_ref().map(|s| s.axis(axis)))
        .collect();
    let first = specs.first()?;
    let len = specs.iter().map(|s| s.amplitude.len()).min()?;
    let amplitude = (0..len)
        .map(|k| specs.iter().map(|s| s.amplitude[k]).sum::<f64>() / specs.len() as f64)
        .collect();
    Some(Spectrum {
        df: first.df,
        amplitude,
    })
}

/// Figures written, as (file stem, caption).
struct Figures {
    items: Vec<(String, String)>,
}

fn draw_figures(plan: &Plan, results: &[RunResult], ranking: &DataFrame, dir: &Path) -> Result<Figures, StudyError> {
    let study = &plan.file.study;
    let names = str_column(ranking, "variant")?;
    let ranks: Vec<Option<u32>> = ranking.column("rank")?.u32()?.iter().collect();
    let ranked: Vec<&String> = names
        .iter()
        .zip(&ranks)
        .filter(|(n, r)| r.is_some() && n.as_str() != BASELINE)
        .map(|(n, _)| n)
        .collect();
    let mut figures = Figures { items: vec![] };
    draw_axis_spectra(plan, dir, &mut figures, |k| {
        let mut owned: Vec<(String, Spectrum)> = Vec::new();
        if let Some(s) = mean_spectrum(results, BASELINE, k) {
            owned.push((BASELINE.to_string(), s));
        }
        for v in ranked.iter().take(study.top_spectra) {
            if let Some(s) = mean_spectrum(results, v, k) {
                owned.push((v.to_string(), s));
            }
        }
        owned.extend(super::calibrate::measured_spectra(plan, k)?);
        Ok(owned)
    })?;
    let reductions: Vec<(String, [f64; 3])> = {
        let rx = f64_column(ranking, "reduction_x_pct")?;
        let ry = f64_column(ranking, "reduction_y_pct")?;
        let rz = f64_column(ranking, "reduction_z_pct")?;
        (0..names.len())
            .filter(|&i| names[i] != BASELINE && ranks[i].is_some())
            .take(16)
            .map(|i| {
                (
                    names[i].clone(),
                    [rx[i].unwrap_or(0.0), ry[i].unwrap_or(0.0), rz[i].unwrap_or(0.0)],
                )
            })
            .collect()
    };
    if !reductions.is_empty() {
        plots::reductions(
            &dir.join("reductions"),
            "Per-axis Wh RMS reduction by variant (best first)",
            &reductions,
        )?;
        figures.items.push((
            "reductions".into(),
            "Per-axis reduction of the Wh-weighted RMS against the baseline, mean over hands".into(),
        ));
    }
    Ok(figures)
}

/// Draws one spectra figure per axis from the series `series(k)` gives.
fn draw_axis_spectra(
    plan: &Plan,
    dir: &Path,
    figures: &mut Figures,
    series: impl Fn(usize) -> Result<Vec<(String, Spectrum)>, StudyError>,
) -> Result<(), StudyError> {
    let study = &plan.file.study;
    let axis_names = ["x (transverse)", "y (vertical)", "z (longitudinal)"];
    let max_hz = study.metrics.peak_max_hz;
    for (k, axis) in ["x", "y", "z"].iter().enumerate() {
        let owned = series(k)?;
        if owned.is_empty() {
            continue;
        }
        let series: Vec<Series> = owned
            .iter()
            .map(|(l, s)| Series {
                label: l.clone(),
                spectrum: s,
            })
            .collect();
        let stem = format!("spectra_{axis}");
        let caption = format!(
            "Amplitude spectrum, {} axis, {} Hz low-pass, mean over hands, up to {max_hz} Hz",
            axis_names[k], study.metrics.lowpass_hz
        );
        plots::spectra(
            &dir.join(&stem),
            &format!("Sensor acceleration, {} axis", axis_names[k]),
            &series,
            max_hz,
        )?;
        figures.items.push((stem, caption));
    }
    Ok(())
}

fn fmt(v: Option<f64>, digits: usize) -> String {
    match v {
        Some(x) if x.is_finite() => format!("{x:.digits$}"),
        Some(x) => format!("{x}"),
        None => "–".into(),
    }
}

fn describe_transform(t: &Transform) -> String {
    match t {
        Transform::Set { path, value } => format!("`{path}` = {value}"),
        Transform::Scale { path, factor } => format!("`{path}` × {factor}"),
        other => format!("`{other:?}`"),
    }
}

fn markdown(
    plan: &Plan,
    results: &[RunResult],
    ranking: Option<&DataFrame>,
    validation: Option<String>,
    calibration: Option<String>,
    figures: &Figures,
) -> Result<String, StudyError> {
    let s = &plan.file.study;
    let mut md = String::new();
    let _ = writeln!(md, "# {}\n", s.title);
    if !s.purpose.trim().is_empty() {
        let _ = writeln!(md, "## Question\n\n{}\n", s.purpose.trim());
    }
    let _ = writeln!(md, "## Baseline\n");
    let _ = writeln!(md, "- preset `{}`", s.baseline.preset);
    for t in &s.baseline.overrides {
        let _ = writeln!(md, "- override {}", describe_transform(t));
    }
    let hands: Vec<String> = s
        .hands
        .iter()
        .map(|h| match h {
            HandRef::Preset(n) => n.clone(),
            HandRef::Custom(h) => format!("{} ({}/{}/{} Hz)", h.name, h.x_hz, h.y_hz, h.z_hz),
            HandRef::File(f) => format!("hands from `{f}`"),
            HandRef::PresetGrip => "preset-grip".into(),
        })
        .collect();
    let _ = writeln!(
        md,
        "- hand population: {} ({} hand models)",
        hands.join(", "),
        plan.hands.len()
    );
    let _ = writeln!(
        md,
        "- {} s simulated per run, metrics over the last {} s, daily exposure {} h; {} variants × {} hands = {} runs\n",
        s.duration_s,
        s.window_s,
        s.daily_hours,
        plan.variants.len(),
        plan.hands.len(),
        plan.runs.len()
    );
    if let Some(ranking) = ranking {
        ranking_markdown(&mut md, plan, ranking)?;
    }
    if let Some(v) = validation {
        md.push_str(&v);
    }
    if let Some(c) = calibration {
        md.push_str(&c);
    }
    let _ = writeln!(md, "## Figures\n");
    for (stem, caption) in &figures.items {
        let _ = writeln!(md, "![{caption}]({stem}.png)\n\n*{caption}* ([SVG]({stem}.svg))\n");
    }
    let failed: Vec<&RunResult> = results.iter().filter(|r| r.status != RunStatus::Ok).collect();
    let _ = writeln!(md, "## Failed runs\n");
    if failed.is_empty() {
        let _ = writeln!(md, "None: all {} runs finished.\n", results.len());
    } else {
        let _ = writeln!(md, "| variant | hand | reason |\n|---|---|---|");
        for r in failed {
            let _ = writeln!(
                md,
                "| {} | {} | {} |",
                r.variant,
                r.hand,
                r.status.reason().unwrap_or_default()
            );
        }
        let _ = writeln!(md);
    }
    let _ = writeln!(md, "## Per-run results (Wh RMS, g)\n");
    let _ = writeln!(md, "| variant | hand | x | y | z | a_hv (m/s²) | blow rate (Hz) | anvil impulse (N m) |\n|---|---|---:|---:|---:|---:|---:|---:|");
    for r in results.iter().take(400) {
        let m = r.metrics.as_ref();
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} | {} | {} |",
            r.variant,
            r.hand,
            fmt(m.map(|m| m.wh_rms.x / G), 3),
            fmt(m.map(|m| m.wh_rms.y / G), 3),
            fmt(m.map(|m| m.wh_rms.z / G), 3),
            fmt(m.map(|m| m.a_hv), 3),
            fmt(r.tightening.map(|t| t.blow_rate_hz), 1),
            fmt(r.tightening.map(|t| t.anvil_impulse), 3),
        );
    }
    let _ = writeln!(md);
    let _ = writeln!(
        md,
        "## How to rerun\n\n```\nmitigate run {}\n```\n\nStudy file SHA-256 `{}`, model `{}`, mitigate {}. Tables: `runs.csv`, `runs.parquet`, `ranking.csv`; resolved parameters of every run in `manifest.json`.\n",
        plan.file.path.display(),
        plan.file.hash,
        MODEL_VERSION,
        env!("CARGO_PKG_VERSION")
    );
    Ok(md)
}

fn ranking_markdown(md: &mut String, plan: &Plan, ranking: &DataFrame) -> Result<(), StudyError> {
    let s = &plan.file.study;
    let _ = writeln!(md, "## Ranking\n");
    let _ = writeln!(
        md,
        "Ranked by the mean {} over the hand population (lower is better). Reductions are per hand against the baseline with the same hand, then averaged (min/max over hands). \
         Wh-weighted RMS after ISO 5349-1; a_hv in m/s². The tightening proxy is the mean angular impulse delivered to the anvil per second; ⚠ marks a variant whose proxy or blow rate drops more than {}% below the baseline's.\n",
        s.rank_by.column(),
        s.tightening_tolerance_pct
    );
    let _ = writeln!(
        md,
        "| rank | variant | a_hv (m/s²) | a_hv reduction % (min…max) | x % | y % | z % | A(8) (m/s²) | blow rate (Hz) | tightening ratio | |"
    );
    let _ = writeln!(md, "|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---|");
    let ranks: Vec<Option<u32>> = ranking.column("rank")?.u32()?.iter().collect();
    let names = str_column(ranking, "variant")?;
    let col = |n: &str| f64_column(ranking, n);
    let (a, red, rmin, rmax) = (
        col("a_hv_mean")?,
        col("a_hv_reduction_pct")?,
        col("a_hv_reduction_min_pct")?,
        col("a_hv_reduction_max_pct")?,
    );
    let (rx, ry, rz) = (
        col("reduction_x_pct")?,
        col("reduction_y_pct")?,
        col("reduction_z_pct")?,
    );
    let (a8, blow, tr) = (col("a8_mean")?, col("blow_rate_hz_mean")?, col("tightening_ratio")?);
    let flags: Vec<bool> = ranking
        .column("tightening_flag")?
        .bool()?
        .iter()
        .map(|b| b.unwrap_or(false))
        .collect();
    for i in 0..names.len() {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} ({}…{}) | {} | {} | {} | {} | {} | {} | {} |",
            ranks[i].map(|r| r.to_string()).unwrap_or_else(|| "–".into()),
            names[i],
            fmt(a[i], 3),
            fmt(red[i], 1),
            fmt(rmin[i], 1),
            fmt(rmax[i], 1),
            fmt(rx[i], 1),
            fmt(ry[i], 1),
            fmt(rz[i], 1),
            fmt(a8[i], 3),
            fmt(blow[i], 1),
            fmt(tr[i], 3),
            if flags[i] { "⚠ tightening" } else { "" }
        );
    }
    let _ = writeln!(md);
    Ok(())
}

/// A small Markdown-to-HTML rendering of the report (headings, lists,
/// tables, code blocks, images embedded as data URIs).
fn html(md: &str, dir: &Path, figures: &Figures) -> Result<String, StudyError> {
    let esc = |s: &str| s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;");
    let inline = |s: &str| {
        let mut out = String::new();
        for (i, part) in esc(s).split('`').enumerate() {
            if i % 2 == 1 {
                let _ = write!(out, "<code>{part}</code>");
            } else {
                out.push_str(part);
            }
        }
        out
    };
    let mut body = String::new();
    let mut in_table = false;
    let mut in_code = false;
    let mut in_list = false;
    for line in md.lines() {
        if line.starts_with("```") {
            body.push_str(if in_code { "</pre>\n" } else { "<pre>" });
            in_code = !in_code;
            continue;
        }
        if in_code {
            let _ = writeln!(body, "{}", esc(line));
            continue;
        }
        if in_list && !line.starts_with("- ") {
            body.push_str("</ul>\n");
            in_list = false;
        }
        if in_table && !line.starts_with('|') {
            body.push_str("</table>\n");
            in_table = false;
        }
        if let Some(h) = line.strip_prefix("## ") {
            let _ = writeln!(body, "<h2>{}</h2>", inline(h));
        } else if let Some(h) = line.strip_prefix("# ") {
            let _ = writeln!(body, "<h1>{}</h1>", inline(h));
        } else if let Some(item) = line.strip_prefix("- ") {
            if !in_list {
                body.push_str("<ul>\n");
                in_list = true;
            }
            let _ = writeln!(body, "<li>{}</li>", inline(item));
        } else if line.starts_with('|') {
            let cells: Vec<&str> = line.trim_matches('|').split('|').map(str::trim).collect();
            if cells.iter().all(|c| c.chars().all(|ch| ch == '-' || ch == ':')) {
                continue;
            }
            let tag = if in_table { "td" } else { "th" };
            if !in_table {
                body.push_str("<table>\n");
                in_table = true;
            }
            body.push_str("<tr>");
            for c in cells {
                let _ = write!(body, "<{tag}>{}</{tag}>", inline(c));
            }
            body.push_str("</tr>\n");
        } else if line.starts_with("![") {
            let stem = line
                .split("](")
                .nth(1)
                .and_then(|s| s.split(".png)").next())
                .unwrap_or_default();
            if let Some((_, caption)) = figures.items.iter().find(|(s, _)| s == stem) {
                let png = dir.join(format!("{stem}.png"));
                let bytes = std::fs::read(&png).map_err(|e| werr(&png, e))?;
                let b64 = base64::engine::general_purpose::STANDARD.encode(bytes);
                let _ = writeln!(
                    body,
                    "<figure><img alt=\"{}\" src=\"data:image/png;base64,{b64}\"><figcaption>{}</figcaption></figure>",
                    esc(caption),
                    esc(caption)
                );
            }
        } else if line.starts_with('*') && line.contains("[SVG]") {
            continue;
        } else if !line.trim().is_empty() {
            let _ = writeln!(body, "<p>{}</p>", inline(line));
        }
    }
    if in_table {
        body.push_str("</table>\n");
    }
    if in_list {
        body.push_str("</ul>\n");
    }
    let title = md.lines().next().unwrap_or("# report").trim_start_matches("# ");
    Ok(format!(
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{}</title>\n<style>\
body{{font-family:sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;color:#222}}\
table{{border-collapse:collapse;margin:1em 0;font-size:0.9em}}td,th{{border:1px solid #bbb;padding:3px 7px;text-align:right}}\
th{{background:#eee}}td:nth-child(2){{text-align:left}}img{{max-width:100%}}figure{{margin:1.5em 0}}\
figcaption{{font-style:italic;color:#555}}pre{{background:#f4f4f4;padding:0.6em}}code{{background:#f4f4f4}}\
</style></head><body>\n{}</body></html>\n",
        esc(title),
        body
    ))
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

/// Reads a report's `manifest.json`.
pub fn read_manifest(dir: &Path) -> Result<Manifest, StudyError> {
    read_report_json(dir, "manifest.json", "manifest")
}

/// Combines partial (sharded) reports into the full report.
pub fn merge(partials: &[PathBuf], out: &Path) -> Result<StudyOutcome, StudyError> {
    let first = partials
        .first()
        .ok_or_else(|| StudyError::Merge("give at least one partial report directory".into()))?;
    let manifest = read_manifest(first)?;
    let file = parse_study(Path::new(&manifest.study_file), manifest.study_source.clone())?;
    let plan = plan(file)?;
    let mut slots: Vec<Option<RunResult>> = vec![None; plan.runs.len()];
    let mut stats = ExecStats::default();
    let mut wall = 0.0;
    for dir in partials {
        let m = read_manifest(dir)?;
        let r = read_results(dir)?;
        if m.study_hash != manifest.study_hash || r.study_hash != manifest.study_hash {
            return Err(StudyError::Merge(format!(
                "{} belongs to another study (hash {}) than {} ({})",
                dir.display(),
                m.study_hash,
                first.display(),
                manifest.study_hash
            )));
        }
        if r.model_version != MODEL_VERSION {
            return Err(StudyError::Merge(format!(
                "{} was computed by model {}, this is {MODEL_VERSION}",
                dir.display(),
                r.model_version
            )));
        }
        stats.computed += m.stats.computed;
        stats.cached += m.stats.cached;
        stats.corrupt_cache_records += m.stats.corrupt_cache_records;
        wall += m.total_wall_s;
        let timing: std::collections::HashMap<usize, (f64, bool)> =
            m.runs.iter().map(|x| (x.index, (x.wall_s, x.cached))).collect();
        for mut run in r.runs {
            let k = run.index;
            if k >= slots.len() || run.hash != super::exec::run_hash(&plan.runs[k], &settings_of(&plan)) {
                return Err(StudyError::Merge(format!(
                    "{}: run {k} does not match the study's run list",
                    dir.display()
                )));
            }
            if let Some((w, c)) = timing.get(&k) {
                run.wall_s = *w;
                run.cached = *c;
            }
            slots[k] = Some(run);
        }
    }
    let missing: Vec<usize> = slots
        .iter()
        .enumerate()
        .filter(|(_, s)| s.is_none())
        .map(|(k, _)| k)
        .collect();
    if !missing.is_empty() {
        return Err(StudyError::Merge(format!(
            "the partial reports miss {} of {} runs (first missing: run {}); merge every shard",
            missing.len(),
            slots.len(),
            missing[0]
        )));
    }
    let results: Vec<RunResult> = slots.into_iter().map(|s| s.expect("checked")).collect();
    write_report(&plan, &results, out, None, manifest.threads, stats, wall)
}

fn settings_of(plan: &Plan) -> RunSettings {
    RunSettings {
        metrics: plan.file.study.metrics.clone(),
        daily_hours: plan.file.study.daily_hours,
    }
}
