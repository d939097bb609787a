//! Validation against measurements and calibration of hand models.
//!
//! Validation: a study with `measurements` compares, per sample and axis,
//! the measured Wh RMS with the baseline's run for the matching hand model
//! (the layout of the article's Tables 2, 4 and 5) and marks each cell
//! inside or outside ±15 % (ISO 28927 tolerance).
//!
//! Calibration: a study with `calibration` searches the grip restraint
//! frequencies (x, y, z) for each measured sample: first the article's grid
//! (§5.2), then grids of half the spacing around each sample's best point,
//! round after round, until every axis is within the target error or the
//! budget is spent. Every round's runs go through the parallel executor;
//! runs shared by several samples are computed once.

use super::exec::{execute, ExecOptions, RunResult, RunSettings, RunStatus};
use super::expand::{Plan, RunSpec, VariantInfo, BASELINE};
use super::output::Target;
use super::report::{write_report, RunOptions, StudyOutcome};
use super::spec::{Calibration, Measurement};
use super::tables::{f64_column, str_column};
use super::StudyError;
use crate::metrics::{analyze_record, Spectra, Spectrum, G};
use crate::presets::HandModel;
use crate::record::Record;
use polars::prelude::*;
use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

/// ISO 28927 / article tolerance on per-axis RMS, %.
pub const TOLERANCE_PCT: f64 = 15.0;
const AXES: [&str; 3] = ["x", "y", "z"];
/// Lowest grip frequency the search may propose, Hz.
const MIN_HZ: f64 = 0.5;
const MAX_ROUNDS: usize = 12;
/// Points refined around per sample and round.
const SEEDS: usize = 3;
/// Lowest damping ratio the search may propose.
const MIN_DAMPING: f64 = 0.05;

/// The 3^4 (or 3^3 without damping steps) grid of half-spacing neighbours.
fn neighbours(p: [f64; 4], step: [f64; 4], out: &mut Vec<[f64; 4]>) {
    let dampings: &[f64] = if step[3] > 0.0 { &[-1.0, 0.0, 1.0] } else { &[0.0] };
    for &dd in dampings {
        for dx in [-1.0, 0.0, 1.0] {
            for dy in [-1.0, 0.0, 1.0] {
                for dz in [-1.0, 0.0, 1.0] {
                    out.push([
                        (p[0] + dx * step[0]).max(MIN_HZ),
                        (p[1] + dy * step[1]).max(MIN_HZ),
                        (p[2] + dz * step[2]).max(MIN_HZ),
                        (p[3] + dd * step[3]).max(MIN_DAMPING),
                    ]);
                }
            }
        }
    }
}

fn record_path(plan: &Plan, rel: &str) -> PathBuf {
    plan.file
        .path
        .parent()
        .map(|d| d.join(rel))
        .unwrap_or_else(|| PathBuf::from(rel))
}

fn analyzed(plan: &Plan, rel: &str) -> Result<(crate::metrics::Metrics, crate::metrics::Spectra), StudyError> {
    let path = record_path(plan, rel);
    let rec = Record::read(&path).map_err(|e| plan.file.error_at(rel, 0, e.to_string()))?;
    let s = &plan.file.study;
    analyze_record(
        &rec.x,
        &rec.y,
        &rec.z,
        rec.sample_rate(),
        s.window_s,
        s.daily_hours,
        s.metrics.clone(),
    )
    .map_err(|e| plan.file.error_at(rel, 0, e.to_string()))
}

/// A measured sample: its Wh RMS per axis (g, given or from its record) and,
/// when it has a record, the record's spectra.
#[derive(Debug, Clone, PartialEq)]
pub struct Measured {
    pub g: [f64; 3],
    pub spectra: Option<Spectra>,
}

fn measure(plan: &Plan, m: &Measurement) -> Result<Measured, StudyError> {
    let given = [m.x_g, m.y_g, m.z_g];
    let analysed = m.record.as_ref().map(|rel| analyzed(plan, rel)).transpose()?;
    let g = match &analysed {
        Some((metrics, _)) => {
            let w = metrics.wh_rms_g.to_array();
            [0, 1, 2].map(|k| given[k].unwrap_or(w[k]))
        }
        None if given.iter().all(Option::is_some) => given.map(|v| v.expect("checked")),
        None => {
            return Err(plan.file.error_at(
                &m.name,
                0,
                format!("measurement `{}` needs x_g, y_g and z_g, or a record", m.name),
            ))
        }
    };
    if let Some(v) = g.iter().find(|v| v.is_nan() || **v <= 0.0) {
        return Err(plan.file.error_at(
            &m.name,
            0,
            format!("measurement `{}` has a non-positive RMS {v} g", m.name),
        ));
    }
    Ok(Measured {
        g,
        spectra: analysed.map(|(_, s)| s),
    })
}

/// The study's measurements; each record is read and analysed once per plan.
pub fn measurements(plan: &Plan) -> Result<&[Measured], StudyError> {
    if plan.measured.get().is_none() {
        let all = plan
            .file
            .study
            .measurements
            .iter()
            .map(|m| measure(plan, m))
            .collect::<Result<Vec<_>, _>>()?;
        let _ = plan.measured.set(all);
    }
    Ok(plan.measured.get().expect("set above"))
}

/// Checks the measurements before anything runs; returns their Wh RMS per axis, g.
pub fn check_measurements(plan: &Plan) -> Result<Vec<[f64; 3]>, StudyError> {
    Ok(measurements(plan)?.iter().map(|m| m.g).collect())
}

/// Measured spectra (records only) for axis `k`, labelled.
pub fn measured_spectra(plan: &Plan, k: usize) -> Result<Vec<(String, Spectrum)>, StudyError> {
    Ok(plan
        .file
        .study
        .measurements
        .iter()
        .zip(measurements(plan)?)
        .filter_map(|(m, d)| {
            d.spectra
                .as_ref()
                .map(|s| (format!("measured {}", m.name), s.axis(k).clone()))
        })
        .collect())
}

/// Validation table: per measured sample and axis, measured vs model.
pub fn validation_table(plan: &Plan, results: &[RunResult]) -> Result<Option<DataFrame>, StudyError> {
    let study = &plan.file.study;
    if study.measurements.is_empty() || study.calibration.is_some() {
        return Ok(None);
    }
    let measured = check_measurements(plan)?;
    let (mut sample, mut hand, mut axis, mut meas, mut model, mut err, mut pct, mut inside) =
        (vec![], vec![], vec![], vec![], vec![], vec![], vec![], vec![]);
    for (m, g) in study.measurements.iter().zip(&measured) {
        let h = m.hand.clone().unwrap_or_else(|| m.name.clone());
        let run = results
            .iter()
            .find(|r| r.variant == BASELINE && r.hand == h && r.status == RunStatus::Ok);
        for k in 0..3 {
            let model_g = run
                .and_then(|r| r.metrics.as_ref())
                .map(|mt| mt.wh_rms.to_array()[k] / G);
            sample.push(m.name.clone());
            hand.push(h.clone());
            axis.push(AXES[k].to_string());
            meas.push(g[k]);
            model.push(model_g);
            err.push(model_g.map(|v| v - g[k]));
            let p = model_g.map(|v| 100.0 * (v - g[k]) / g[k]);
            pct.push(p);
            inside.push(p.map(|p| p.abs() <= TOLERANCE_PCT));
        }
    }
    let n = sample.len();
    Ok(Some(DataFrame::new(
        n,
        vec![
            Column::new("sample".into(), sample),
            Column::new("hand".into(), hand),
            Column::new("axis".into(), axis),
            Column::new("measured_g".into(), meas),
            Column::new("model_g".into(), model),
            Column::new("error_g".into(), err),
            Column::new("error_pct".into(), pct),
            Column::new("within_15pct".into(), inside),
        ],
    )?))
}

fn opt(v: Option<f64>, d: usize) -> String {
    v.map(|x| format!("{x:.d$}")).unwrap_or_else(|| "–".into())
}

/// The validation section of the report (Tables 2, 4 and 5 of the article).
pub fn validation_markdown(v: &DataFrame) -> Result<String, StudyError> {
    let samples = str_column(v, "sample")?;
    let axes = str_column(v, "axis")?;
    let meas = f64_column(v, "measured_g")?;
    let model = f64_column(v, "model_g")?;
    let err = f64_column(v, "error_g")?;
    let pct = f64_column(v, "error_pct")?;
    let mut names: Vec<String> = vec![];
    for s in &samples {
        if !names.contains(s) {
            names.push(s.clone());
        }
    }
    let cell = |name: &str, axis: &str, col: &[Option<f64>]| -> Option<f64> {
        (0..samples.len())
            .find(|&i| samples[i] == name && axes[i] == axis)
            .and_then(|i| col[i])
    };
    let mut md = String::from("## Validation against measurements\n\n");
    let table = |title: &str, col: &[Option<f64>], d: usize, mark: bool| {
        let mut t = format!("{title}\n\n| sample | x-axis | y-axis | z-axis |\n|---|---:|---:|---:|\n");
        for n in &names {
            let cells: Vec<String> = AXES
                .iter()
                .map(|a| {
                    let v = cell(n, a, col);
                    let m = if mark {
                        match cell(n, a, &pct) {
                            Some(p) if p.abs() <= TOLERANCE_PCT => " ✓",
                            Some(_) => " ✗",
                            None => "",
                        }
                    } else {
                        ""
                    };
                    format!("{}{m}", opt(v, d))
                })
                .collect();
            let _ = writeln!(t, "| {n} | {} |", cells.join(" | "));
        }
        t.push('\n');
        t
    };
    md.push_str(&table("Measured Wh RMS, g (as Table 2):", &meas, 2, false));
    md.push_str(&table("Model Wh RMS, g (as Table 4):", &model, 3, false));
    md.push_str(&table("Error model − measured, g:", &err, 3, false));
    md.push_str(&table(
        "Error, % of measured (as Table 5; ✓ inside ±15 %, ✗ outside):",
        &pct,
        1,
        true,
    ));
    for a in AXES {
        let idx: Vec<usize> = (0..axes.len()).filter(|&i| axes[i] == a).collect();
        let inside = idx
            .iter()
            .filter(|&&i| pct[i].map(|p| p.abs() <= TOLERANCE_PCT).unwrap_or(false))
            .count();
        let worst = idx.iter().filter_map(|&i| pct[i]).map(f64::abs).fold(0.0, f64::max);
        let _ = writeln!(
            md,
            "- {a}-axis: {inside} of {} samples inside ±{TOLERANCE_PCT} % (largest error {worst:.1} %)",
            idx.len()
        );
    }
    md.push('\n');
    Ok(md)
}

type Key = [u64; 4];

fn key(hz: [f64; 4]) -> Key {
    hz.map(|v| ((v * 1e6).round()) as u64)
}

/// Best grid point found for one measured sample.
#[derive(Debug, Clone, PartialEq)]
pub struct Calibrated {
    pub name: String,
    /// Grip frequencies x, y, z (Hz) and translational damping ratio.
    pub hz: [f64; 4],
    pub measured_g: [f64; 3],
    pub model_g: [f64; 3],
    pub error_pct: [f64; 3],
    pub runs_evaluated: usize,
}

impl Calibrated {
    pub fn worst_pct(&self) -> f64 {
        self.error_pct.iter().map(|e| e.abs()).fold(0.0, f64::max)
    }
}

fn score(model: [f64; 3], meas: [f64; 3]) -> f64 {
    (0..3)
        .map(|k| ((model[k] - meas[k]) / meas[k]).abs())
        .fold(0.0, f64::max)
}

fn hz_of(r: &RunResult) -> Option<[f64; 4]> {
    let get = |p: &str| r.swept.iter().find(|(q, _)| q == p).map(|(_, v)| *v);
    Some([
        get("grip.x_hz")?,
        get("grip.y_hz")?,
        get("grip.z_hz")?,
        get("grip.damping_ratio")?,
    ])
}

/// The `k` best distinct evaluated points for one measurement, best first.
fn ranked_points(results: &[RunResult], meas: [f64; 3], k: usize) -> Vec<([f64; 4], [f64; 3])> {
    let mut pts: Vec<([f64; 4], [f64; 3])> = results
        .iter()
        .filter(|r| r.status == RunStatus::Ok)
        .filter_map(|r| Some((hz_of(r)?, r.metrics.as_ref()?.wh_rms.to_array().map(|v| v / G))))
        .collect();
    pts.sort_by(|a, b| {
        score(a.1, meas)
            .total_cmp(&score(b.1, meas))
            .then(a.0.partial_cmp(&b.0).unwrap_or(std::cmp::Ordering::Equal))
    });
    pts.truncate(k);
    pts
}

/// Axes are nearly independent (each grip frequency mostly sets its own
/// axis): per axis, the frequency of the evaluated point (at the best
/// point's damping) that matches that axis best.
fn per_axis_combination(results: &[RunResult], meas: [f64; 3], damping: f64) -> Option<[f64; 4]> {
    let pts: Vec<([f64; 4], [f64; 3])> = results
        .iter()
        .filter(|r| r.status == RunStatus::Ok)
        .filter_map(|r| Some((hz_of(r)?, r.metrics.as_ref()?.wh_rms.to_array().map(|v| v / G))))
        .filter(|(p, _)| p[3] == damping)
        .collect();
    let best_for = |k: usize| {
        pts.iter()
            .min_by(|a, b| ((a.1[k] - meas[k]).abs()).total_cmp(&(b.1[k] - meas[k]).abs()))
            .map(|p| p.0[k])
    };
    Some([best_for(0)?, best_for(1)?, best_for(2)?, damping])
}

/// The best evaluated point for every measurement.
pub fn best_points(results: &[RunResult], measured: &[[f64; 3]], names: &[String]) -> Vec<Option<Calibrated>> {
    measured
        .iter()
        .zip(names)
        .map(|(meas, name)| {
            ranked_points(results, *meas, 1)
                .into_iter()
                .next()
                .map(|(hz, model)| Calibrated {
                    name: name.clone(),
                    hz,
                    measured_g: *meas,
                    model_g: model,
                    error_pct: [0, 1, 2].map(|k| 100.0 * (model[k] - meas[k]) / meas[k]),
                    runs_evaluated: results.len(),
                })
        })
        .collect()
}

fn grid_variant(hz: [f64; 4]) -> VariantInfo {
    VariantInfo {
        name: format!(
            "grip[x={},y={},z={},zeta={}]",
            trim(hz[0]),
            trim(hz[1]),
            trim(hz[2]),
            trim(hz[3])
        ),
        concept: "calibration".into(),
        description: "grip restraint frequencies of the calibration search".into(),
        swept: vec![
            ("grip.x_hz".into(), hz[0]),
            ("grip.y_hz".into(), hz[1]),
            ("grip.z_hz".into(), hz[2]),
            ("grip.damping_ratio".into(), hz[3]),
        ],
    }
}

fn trim(v: f64) -> String {
    let s = format!("{v:.4}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

/// Checks a calibration study before anything runs; returns the measured
/// targets.
pub fn check_calibration(plan: &Plan, cal: &Calibration) -> Result<Vec<[f64; 3]>, StudyError> {
    let measured = check_measurements(plan)?;
    if measured.is_empty() {
        return Err(plan
            .file
            .error_at("calibration", 0, "a calibration needs at least one measurement".into()));
    }
    for (field, grid) in [
        ("x_hz", &cal.x_hz),
        ("y_hz", &cal.y_hz),
        ("z_hz", &cal.z_hz),
        ("damping_ratios", &cal.damping_ratios),
    ] {
        if grid.is_empty() || grid.iter().any(|v| v.is_nan() || *v <= 0.0) {
            return Err(plan
                .file
                .error_at(field, 0, format!("calibration {field} needs positive starting values")));
        }
    }
    if cal.target_pct.is_nan() || cal.target_pct <= 0.0 || cal.budget_runs == 0 {
        return Err(plan
            .file
            .error_at("calibration", 0, "target_pct must be > 0 and budget_runs ≥ 1".into()));
    }
    Ok(measured)
}

/// Runs a calibration study and writes its report.
pub fn run_calibration(
    mut plan: Plan,
    cal: &Calibration,
    opts: &RunOptions,
    target: &Target,
) -> Result<StudyOutcome, StudyError> {
    let t0 = Instant::now();
    let measured = check_calibration(&plan, cal)?;
    let template = plan.runs[0].params.clone();
    let settings = RunSettings {
        metrics: plan.file.study.metrics.clone(),
        daily_hours: plan.file.study.daily_hours,
    };
    let cache = match &opts.cache {
        super::report::CacheMode::Off => None,
        super::report::CacheMode::Default => Some(super::report::default_cache_dir(
            &opts
                .out
                .clone()
                .unwrap_or_else(|| super::report::default_report_dir(&plan.file.path)),
        )),
        super::report::CacheMode::Dir(d) => Some(d.clone()),
    }
    .map(|d| {
        super::cache::Cache::new(&d).map_err(|e| StudyError::Write {
            path: d.display().to_string(),
            message: e.to_string(),
        })
    })
    .transpose()?;
    let exec_opts = ExecOptions {
        threads: opts.threads,
        progress: opts.progress,
        cache,
        abort_after: opts.abort_after,
    };
    let spacing = |g: &[f64]| {
        let mut s = g.to_vec();
        s.sort_by(f64::total_cmp);
        let d = s
            .windows(2)
            .map(|w| w[1] - w[0])
            .filter(|d| *d > 0.0)
            .fold(f64::INFINITY, f64::min);
        // a single starting value: steps of half its size
        if d.is_finite() {
            d
        } else {
            0.5 * s[0]
        }
    };
    let damping_step = if cal.damping_ratios.len() > 1 {
        spacing(&cal.damping_ratios)
    } else {
        0.0
    };
    let mut step = [spacing(&cal.x_hz), spacing(&cal.y_hz), spacing(&cal.z_hz), damping_step];
    let mut evaluated: HashMap<Key, usize> = HashMap::new();
    let mut results: Vec<RunResult> = Vec::new();
    let mut variants: Vec<VariantInfo> = Vec::new();
    let mut runs: Vec<RunSpec> = Vec::new();
    let mut used = vec![0usize; measured.len()];
    let mut stats = super::exec::ExecStats::default();
    let mut candidates: Vec<Vec<[f64; 4]>> = vec![{
        let mut g = vec![];
        for &d in &cal.damping_ratios {
            for &x in &cal.x_hz {
                for &y in &cal.y_hz {
                    for &z in &cal.z_hz {
                        g.push([x, y, z, d]);
                    }
                }
            }
        }
        g
    }];
    candidates.resize(measured.len(), candidates[0].clone());
    for _round in 0..MAX_ROUNDS {
        let mut new_specs: Vec<RunSpec> = Vec::new();
        for (m, cands) in candidates.iter().enumerate() {
            for hz in cands {
                if used[m] >= cal.budget_runs {
                    break;
                }
                let k = key(*hz);
                if evaluated.contains_key(&k) {
                    continue;
                }
                used[m] += 1;
                let v = grid_variant(*hz);
                let mut p = template.clone();
                p.grip.x_hz = hz[0];
                p.grip.y_hz = hz[1];
                p.grip.z_hz = hz[2];
                p.grip.damping_ratio = hz[3];
                p.validate()
                    .map_err(|e| plan.file.error_at("calibration", 0, e.to_string()))?;
                let spec = RunSpec {
                    index: runs.len() + new_specs.len(),
                    variant: v.name.clone(),
                    concept: v.concept.clone(),
                    hand: "calibrated".into(),
                    swept: v.swept.clone(),
                    params: p,
                };
                evaluated.insert(k, spec.index);
                variants.push(v);
                new_specs.push(spec);
            }
        }
        if new_specs.is_empty() {
            break;
        }
        let (mut res, st) = execute(&new_specs, &settings, &exec_opts);
        stats.computed += st.computed;
        stats.cached += st.cached;
        stats.corrupt_cache_records += st.corrupt_cache_records;
        runs.extend(new_specs);
        results.append(&mut res);
        // next candidates, for each unfinished sample: the per-axis best
        // combination, then finer grids around its three best points
        step = step.map(|s| s / 2.0);
        candidates = measured
            .iter()
            .map(|meas| {
                let ranked = ranked_points(&results, *meas, SEEDS);
                match ranked.first() {
                    Some((_, model)) if score(*model, *meas) * 100.0 > cal.target_pct => {
                        let mut c = vec![];
                        if let Some(p) = per_axis_combination(&results, *meas, ranked[0].0[3]) {
                            c.push(p);
                        }
                        for (seed, _) in &ranked {
                            neighbours(*seed, step, &mut c);
                        }
                        c
                    }
                    _ => vec![],
                }
            })
            .collect();
    }
    plan.variants = variants;
    plan.runs = runs;
    plan.hands = vec!["calibrated".into()];
    plan.swept_paths = vec![
        "grip.x_hz".into(),
        "grip.y_hz".into(),
        "grip.z_hz".into(),
        "grip.damping_ratio".into(),
    ];
    let threads = opts.threads.unwrap_or_else(rayon::current_num_threads);
    write_report(
        &plan,
        &results,
        target,
        None,
        threads,
        stats,
        t0.elapsed().as_secs_f64(),
    )
}

/// The study's calibration target, % (5 when not a calibration).
fn target_pct(plan: &Plan) -> f64 {
    plan.file
        .study
        .calibration
        .as_ref()
        .map(|c| c.target_pct)
        .unwrap_or(5.0)
}

/// The calibration table and the calibrated hand models.
pub fn calibration_table(
    plan: &Plan,
    results: &[RunResult],
) -> Result<(DataFrame, Vec<HandModel>, Vec<Calibrated>), StudyError> {
    let measured = check_measurements(plan)?;
    let names: Vec<String> = plan.file.study.measurements.iter().map(|m| m.name.clone()).collect();
    let best: Vec<Calibrated> = best_points(results, &measured, &names).into_iter().flatten().collect();
    let target = target_pct(plan);
    let col = |f: &dyn Fn(&Calibrated) -> f64| best.iter().map(f).collect::<Vec<f64>>();
    let mut cols = vec![Column::new(
        "sample".into(),
        best.iter().map(|b| b.name.clone()).collect::<Vec<_>>(),
    )];
    for (k, a) in AXES.iter().enumerate() {
        cols.push(Column::new(format!("{a}_hz").into(), col(&|b| b.hz[k])));
    }
    cols.push(Column::new("damping_ratio".into(), col(&|b| b.hz[3])));
    for (k, a) in AXES.iter().enumerate() {
        cols.push(Column::new(format!("measured_{a}_g").into(), col(&|b| b.measured_g[k])));
        cols.push(Column::new(format!("model_{a}_g").into(), col(&|b| b.model_g[k])));
        cols.push(Column::new(format!("error_{a}_pct").into(), col(&|b| b.error_pct[k])));
    }
    cols.push(Column::new("worst_error_pct".into(), col(&|b| b.worst_pct())));
    cols.push(Column::new(
        "within_target".into(),
        best.iter().map(|b| b.worst_pct() <= target).collect::<Vec<_>>(),
    ));
    cols.push(Column::new(
        "within_15pct".into(),
        best.iter().map(|b| b.worst_pct() <= TOLERANCE_PCT).collect::<Vec<_>>(),
    ));
    let hands = best
        .iter()
        .map(|b| HandModel {
            name: format!("cal-{}", b.name),
            x_hz: b.hz[0],
            y_hz: b.hz[1],
            z_hz: b.hz[2],
            damping_ratio: Some(b.hz[3]),
        })
        .collect();
    let n = best.len();
    Ok((DataFrame::new(n, cols)?, hands, best))
}

/// The calibration section of the report.
pub fn calibration_markdown(plan: &Plan, best: &[Calibrated], runs: usize, hands_file: &str) -> String {
    let target = target_pct(plan);
    let mut md = String::from("## Calibrated hand models\n\n");
    let _ = writeln!(
        md,
        "{runs} runs evaluated (the article's grid first, then grids of half the spacing around each sample's best point). Target: every axis within ±{target} %.\n"
    );
    md.push_str("| sample | x Hz | y Hz | z Hz | damping ratio | measured x/y/z (g) | model x/y/z (g) | error x/y/z (%) | worst % | |\n|---|---:|---:|---:|---:|---|---|---|---:|---|\n");
    for b in best {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {:.2} / {:.2} / {:.2} | {:.3} / {:.3} / {:.3} | {:+.1} / {:+.1} / {:+.1} | {:.1} | {} |",
            b.name,
            trim(b.hz[0]),
            trim(b.hz[1]),
            trim(b.hz[2]),
            trim(b.hz[3]),
            b.measured_g[0],
            b.measured_g[1],
            b.measured_g[2],
            b.model_g[0],
            b.model_g[1],
            b.model_g[2],
            b.error_pct[0],
            b.error_pct[1],
            b.error_pct[2],
            b.worst_pct(),
            if b.worst_pct() <= target {
                "✓ target"
            } else if b.worst_pct() <= TOLERANCE_PCT {
                "✓ ±15 %"
            } else {
                "✗"
            }
        );
    }
    let within_t = best.iter().filter(|b| b.worst_pct() <= target).count();
    let within_15 = best.iter().filter(|b| b.worst_pct() <= TOLERANCE_PCT).count();
    let _ = writeln!(
        md,
        "\n{within_t} of {} samples have all three axes within ±{target} %, {within_15} within ±{TOLERANCE_PCT} %. The calibrated hand models are in `{hands_file}`; use them in another study with `hands: [File(\"…/{hands_file}\")]`.\n",
        best.len()
    );
    md
}
