//! Validation against measurements and calibration of hand models.
//!
//! Validation: a study with `measurements` compares, per sample and axis,
//! the measured Wh RMS with the baseline's run for the matching hand model
//! (the layout of the article's Tables 2, 4 and 5) and marks each cell
//! inside or outside ±15 % (ISO 28927 tolerance).
//!
//! Calibration: a study with `calibration` searches, for each measured
//! sample, the person who reproduces it: grip force, push force and subject
//! factor of the KIT hand-arm ([`crate::arm`]) inside the ranges its chains
//! were fitted over — never a free per-axis frequency. First a starting
//! grid, then grids of half the spacing around each sample's best points,
//! round after round, until every axis is within the target error or the
//! budget is spent (`method: Grid`), or the starting grid and then COBYLA
//! per sample on the minimax fit (`method: Cobyla`, [`cobyla_search`]).
//! Every round's runs go through the parallel executor; runs shared by
//! several samples are computed once.

use crate::metrics::AXES;
use crate::metrics::G;
use crate::params::ParamPath;
use crate::presets::{Person, PERSON_BOUNDS, PERSON_PARAMETERS};
use crate::study::analysis::measure::Measured;
use crate::study::analysis::minimize::{minimize, Problem, Value};
use crate::study::expand::spec::{Calibration, CalibrationMethod};
use crate::study::expand::{Plan, RunSpec, VariantInfo, BASELINE};
use crate::study::format;
use crate::study::report::document::{Align, Block, Section, Table, Text};
use crate::study::report::tables::{f64_column, str_column};
use crate::study::run::result::{ExecStats, RunResult};
use crate::study::StudyError;
use polars::prelude::*;
use std::collections::HashMap;

/// ISO 28927 / article tolerance on per-axis RMS, %.
pub const TOLERANCE_PCT: f64 = 15.0;
const MAX_ROUNDS: usize = 12;
/// Points refined around per sample and round.
const SEEDS: usize = 3;

/// A point of the search: a person's grip force (N), push force (N) and
/// subject factor, as one vector so that the search can step all three.
type GridPoint = [f64; 3];

/// `p` moved into the people's range.
fn clamp(p: GridPoint) -> GridPoint {
    std::array::from_fn(|k| p[k].clamp(PERSON_BOUNDS[k].0, PERSON_BOUNDS[k].1))
}

/// The properties of `p` at the edge of the people's range (within 1 % of
/// it, [`crate::presets::edges`]), with the side.
fn on_bound(p: GridPoint) -> Vec<(&'static str, &'static str)> {
    crate::presets::edges(&p)
}

/// The 3³ grid of half-spacing neighbours, moved into the people's range.
fn neighbours(p: GridPoint, step: GridPoint, out: &mut Vec<GridPoint>) {
    for dg in [-1.0, 0.0, 1.0] {
        for dp in [-1.0, 0.0, 1.0] {
            for df in [-1.0, 0.0, 1.0] {
                out.push(clamp([p[0] + dg * step[0], p[1] + dp * step[1], p[2] + df * step[2]]));
            }
        }
    }
}

/// Validation table: per measured sample and axis, measured vs model.
pub fn validation_table(
    plan: &Plan,
    results: &[RunResult],
    measured: &[Measured],
) -> Result<Option<DataFrame>, StudyError> {
    let study = &plan.file.study;
    if study.measurements.is_empty() || study.calibration.is_some() {
        return Ok(None);
    }
    let measured: Vec<[f64; 3]> = measured.iter().map(|m| m.g).collect();
    let (mut variant, mut sample, mut hand, mut axis, mut meas, mut model, mut err, mut pct, mut inside) =
        (vec![], vec![], vec![], vec![], vec![], vec![], vec![], vec![], vec![]);
    for (v, (m, g)) in plan
        .variants
        .iter()
        .flat_map(|v| study.measurements.iter().zip(&measured).map(move |mg| (v, mg)))
    {
        let h = m.hand.clone().unwrap_or_else(|| m.name.clone());
        let run = results.iter().find(|r| r.variant == v.name && r.hand == h && r.is_ok());
        for k in 0..3 {
            variant.push(v.name.clone());
            let model_g = run.and_then(|r| r.metrics()).map(|mt| mt.wh_rms.to_array()[k] / G);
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
            Column::new("variant".into(), variant),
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

/// The validation section of the report (Tables 2, 4 and 5 of the
/// article), for the baseline and for every variant (e.g. the other form of
/// the striking mechanism), with a comparison of their errors per axis.
pub fn validation_section(v: &DataFrame) -> Result<Section, StudyError> {
    let variants = str_column(v, "variant")?;
    let samples = str_column(v, "sample")?;
    let axes = str_column(v, "axis")?;
    let meas = f64_column(v, "measured_g")?;
    let model = f64_column(v, "model_g")?;
    let err = f64_column(v, "error_g")?;
    let pct = f64_column(v, "error_pct")?;
    let mut names: Vec<String> = vec![];
    let mut variant_names: Vec<String> = vec![];
    for (s, vn) in samples.iter().zip(&variants) {
        if !names.contains(s) {
            names.push(s.clone());
        }
        if !variant_names.contains(vn) {
            variant_names.push(vn.clone());
        }
    }
    let rows = |vn: &str, a: &str| -> Vec<usize> {
        (0..samples.len())
            .filter(|&i| variants[i] == vn && axes[i] == a)
            .collect()
    };
    let mut sec = Section::new("Validation against measurements");
    sec.push(Block::Paragraph(Text::from("Measured Wh RMS, g (as Table 2):")));
    // the row of (variant, sample, axis)
    let find_in = |vn: String| {
        let (variants, samples, axes) = (&variants, &samples, &axes);
        move |name: &str, axis: &str| {
            (0..samples.len()).find(|&i| variants[i] == vn && samples[i] == name && axes[i] == axis)
        }
    };
    sec.push(Block::Table(sample_table(
        &names,
        &find_in(variant_names[0].clone()),
        &meas,
        None,
        2,
    )));
    for vn in &variant_names {
        let find = find_in(vn.clone());
        let label = if variant_names.len() > 1 {
            format!(" — {vn}")
        } else {
            String::new()
        };
        let mut table = |title: &str, col: &[Option<f64>], d: usize, mark: Option<&[Option<f64>]>| {
            sec.push(Block::Paragraph(Text::from(format!("{title}{label}:"))));
            sec.push(Block::Table(sample_table(&names, &find, col, mark, d)));
        };
        table("Model Wh RMS, g (as Table 4)", &model, 3, None);
        table("Error model − measured, g", &err, 3, None);
        table(
            "Error, % of measured (as Table 5; ✓ inside ±15 %, ✗ outside)",
            &pct,
            1,
            Some(&pct),
        );
    }
    let mut t = Table::new(
        &["variant", "x-axis", "y-axis", "z-axis"],
        &[Align::Left, Align::Right, Align::Right, Align::Right],
    );
    let mut summary = vec![];
    for vn in &variant_names {
        let mut cells = vec![vn.clone()];
        for a in AXES {
            let idx = rows(vn, a);
            let errs: Vec<f64> = idx.iter().filter_map(|&i| pct[i]).map(f64::abs).collect();
            let inside = errs.iter().filter(|e| **e <= TOLERANCE_PCT).count();
            let mean = (!errs.is_empty()).then(|| errs.iter().sum::<f64>() / errs.len() as f64);
            cells.push(format!("{} ({inside}/{} inside)", format::num(mean, 1), idx.len()));
            if variant_names.len() == 1 {
                let worst = errs.iter().copied().fold(0.0, f64::max);
                summary.push(Text::from(format!(
                    "{a}-axis: {inside} of {} samples inside ±{TOLERANCE_PCT} % (largest error {worst:.1} %)",
                    idx.len()
                )));
            }
        }
        t.row(cells);
    }
    if variant_names.len() > 1 {
        sec.push(Block::Paragraph(Text::from(
            "Mean |error| over the samples per axis, % of measured (samples inside ±15 %):",
        )));
        sec.push(Block::Table(t));
    } else {
        sec.push(Block::List(summary));
    }
    Ok(sec)
}

/// One table sample × axis of column `col`, `find` giving the row of a
/// (sample, axis), marked ✓/✗ against ±15 % when `mark` holds the errors in %.
fn sample_table(
    names: &[String],
    find: &dyn Fn(&str, &str) -> Option<usize>,
    col: &[Option<f64>],
    mark: Option<&[Option<f64>]>,
    d: usize,
) -> Table {
    let mut t = Table::new(
        &["sample", "x-axis", "y-axis", "z-axis"],
        &[Align::Left, Align::Right, Align::Right, Align::Right],
    );
    for n in names {
        let mut cells = vec![n.clone()];
        cells.extend(AXES.iter().map(|a| {
            let i = find(n, a);
            let m = match (mark, i) {
                (Some(p), Some(i)) => match p[i] {
                    Some(p) if p.abs() <= TOLERANCE_PCT => " ✓",
                    Some(_) => " ✗",
                    None => "",
                },
                _ => "",
            };
            format!("{}{m}", format::num(i.and_then(|i| col[i]), d))
        }));
        t.row(cells);
    }
    t
}

type Key = [u64; 3];

fn key(p: GridPoint) -> Key {
    p.map(|v| ((v * 1e6).round()) as u64)
}

/// Best grid point found for one measured sample.
#[derive(Debug, Clone, PartialEq)]
pub struct Calibrated {
    pub name: String,
    /// Index of the run of the best point.
    pub run: usize,
    /// The person: grip force (N), push force (N), subject factor.
    pub person: GridPoint,
    /// |Z| of the person's hand-arm at the blow rate (42 Hz), x / y / z, N s/m.
    pub impedance_at_blow_rate: [f64; 3],
    pub measured_g: [f64; 3],
    pub model_g: [f64; 3],
    pub error_pct: [f64; 3],
    pub runs_evaluated: usize,
    /// The person's properties at a bound of their range, with the side.
    pub on_bound: Vec<(&'static str, &'static str)>,
    /// Input uncertainty of the model's Wh RMS per axis, g: its spread over
    /// the evaluated people that fit as well as the target asks (or as the
    /// best one, when that is worse); `None` with fewer than two such people.
    pub u_input_g: [Option<f64>; 3],
    /// Numerical uncertainty of the model's Wh RMS per axis, g: the best
    /// run's discretization error estimate read as an expanded (≈ 95 %,
    /// k = 2) uncertainty; `None` when the study has no error estimate.
    pub u_num_g: [Option<f64>; 3],
}

impl Calibrated {
    /// The calibrated operator as a person named `name`.
    pub fn as_person(&self, name: String) -> Person {
        Person {
            name,
            grip_force_n: self.person[0],
            push_force_n: self.person[1],
            subject_factor: self.person[2],
        }
    }
}

/// Coverage factor the error estimate is read with to give u_num: the
/// estimate (Richardson with F_s = 1.25, or the formal order with F_s = 3) is
/// taken as an expanded uncertainty at about 95 %, so u_num = estimate / 2.
pub const ERROR_ESTIMATE_COVERAGE: f64 = 2.0;

/// The discretization part of u_num of the Wh RMS `value` of axis `k` (in
/// `value`'s unit): the run's error estimate read as an expanded (≈ 95 %)
/// uncertainty; `None` without an estimate.
pub fn discretization_uncertainty(errors: Option<crate::simulation::ErrorBars>, k: usize, value: f64) -> Option<f64> {
    errors
        .and_then(|b| b.wh_rms[k])
        .map(|e| e.err_pct / 100.0 * value.abs() / ERROR_ESTIMATE_COVERAGE)
}

/// u_num of axis `k` of a finished run whose value there is `value` (g or
/// m/s², as `value`): its discretization error (the ≈ 95 % estimate halved)
/// and the window's statistical error (one standard error) in quadrature;
/// `None` when the run has no discretization estimate. The one rule for
/// every V&V 20 comparison of the tool.
pub fn numerical_uncertainty(c: &crate::study::run::result::Computed, k: usize, value: f64) -> Option<f64> {
    let stat = c.metrics.wh_rms_stat_pct.map_or(0.0, |p| p.to_array()[k]) / 100.0 * value.abs();
    discretization_uncertainty(c.errors, k, value).map(|disc| (disc * disc + stat * stat).sqrt())
}

impl Calibrated {
    /// The V&V 20 comparison of axis `k` with the measurement's standard
    /// uncertainty `u_d_pct` (% of the measured value); an uncertainty not
    /// estimated counts as zero (the report says which were).
    pub fn comparison(&self, k: usize, u_d_pct: f64) -> crate::validation::Comparison {
        crate::validation::Comparison {
            simulated: self.model_g[k],
            measured: self.measured_g[k],
            u_num: self.u_num_g[k].unwrap_or(0.0),
            u_input: self.u_input_g[k].unwrap_or(0.0),
            u_d: crate::validation::from_pct(self.measured_g[k], u_d_pct),
        }
    }

    /// Whether every axis has |E| ≤ 2·u_val.
    pub fn admissible(&self, u_d_pct: f64) -> bool {
        (0..3).all(|k| self.comparison(k, u_d_pct).within(crate::validation::COVERAGE))
    }
}

impl Calibrated {
    pub fn worst_pct(&self) -> f64 {
        self.error_pct.iter().map(|e| e.abs()).fold(0.0, f64::max)
    }
}

fn score(model: [f64; 3], meas: [f64; 3]) -> f64 {
    relative_errors(model, meas).iter().map(|e| e.abs()).fold(0.0, f64::max)
}

/// The person of resolved parameters, as a grid point.
fn grid_point(p: &crate::params::Params) -> GridPoint {
    [p.operator.grip_force_n, p.grip.feed_force_n, p.operator.subject_factor]
}

/// A finished run of the search: its run index, grid point and model Wh RMS (g).
#[derive(Debug, Clone, Copy)]
struct Evaluated {
    run: usize,
    hz: GridPoint,
    model_g: [f64; 3],
}

/// A finished run's Wh RMS per axis, g.
fn model_g(r: &RunResult) -> Option<[f64; 3]> {
    r.metrics().map(|mt| mt.wh_rms.to_array().map(|v| v / G))
}

/// The finished runs with their grid points, read from their resolved parameters.
fn evaluated_points(runs: &[RunSpec], results: &[RunResult]) -> Vec<Evaluated> {
    results
        .iter()
        .filter_map(|r| {
            Some(Evaluated {
                run: r.index,
                hz: grid_point(&runs.get(r.index)?.params),
                model_g: model_g(r)?,
            })
        })
        .collect()
}

/// The `k` best distinct evaluated points for one measurement, best first.
fn ranked_points(evals: &[Evaluated], meas: [f64; 3], k: usize) -> Vec<Evaluated> {
    let mut pts = evals.to_vec();
    pts.sort_by(|a, b| {
        score(a.model_g, meas)
            .total_cmp(&score(b.model_g, meas))
            .then(a.hz.partial_cmp(&b.hz).unwrap_or(std::cmp::Ordering::Equal))
    });
    pts.truncate(k);
    pts
}

/// The best evaluated point for every measurement.
pub fn best_points(
    runs: &[RunSpec],
    results: &[RunResult],
    measured: &[[f64; 3]],
    names: &[String],
    target_pct: f64,
) -> Vec<Option<Calibrated>> {
    let evals = evaluated_points(runs, results);
    let u_num = |run: usize, model: [f64; 3]| -> [Option<f64>; 3] {
        let computed = results.iter().find(|r| r.index == run).and_then(|r| r.computed());
        std::array::from_fn(|k| computed.and_then(|c| numerical_uncertainty(c, k, model[k])))
    };
    measured
        .iter()
        .zip(names)
        .map(|(meas, name)| {
            ranked_points(&evals, *meas, 1).into_iter().next().map(
                |Evaluated {
                     run,
                     hz,
                     model_g: model,
                 }| {
                    // the hands that fit as well: within the target, or as the best does
                    let fit = score(model, *meas).max(target_pct / 100.0);
                    let alike: Vec<&Evaluated> = evals.iter().filter(|e| score(e.model_g, *meas) <= fit).collect();
                    let u_input_g = std::array::from_fn(|k| {
                        crate::validation::input_uncertainty(&alike.iter().map(|e| e.model_g[k]).collect::<Vec<_>>())
                    });
                    let arm = crate::arm::HandArm::kit(hz[0], hz[1], hz[2]);
                    Calibrated {
                        name: name.clone(),
                        run,
                        person: hz,
                        impedance_at_blow_rate: arm.translational.map(|n| n.impedance(crate::arm::BLOW_RATE_HZ).norm()),
                        measured_g: *meas,
                        model_g: model,
                        error_pct: [0, 1, 2].map(|k| 100.0 * (model[k] - meas[k]) / meas[k]),
                        runs_evaluated: results.len(),
                        on_bound: on_bound(hz),
                        u_input_g,
                        u_num_g: u_num(run, model),
                    }
                },
            )
        })
        .collect()
}

fn grid_variant(p: GridPoint) -> VariantInfo {
    VariantInfo {
        name: format!(
            "person[grip={},push={},factor={}]",
            format::trimmed(p[0], 4),
            format::trimmed(p[1], 4),
            format::trimmed(p[2], 4)
        ),
        concept: "calibration".into(),
        description: "a person of the calibration search".into(),
        swept: calibrated_paths().into_iter().zip(p).collect(),
        reference: BASELINE.into(),
    }
}

/// Checks a calibration study before anything runs; returns the measured
/// targets.
pub fn check_calibration(plan: &Plan, cal: &Calibration, measured: &[Measured]) -> Result<Vec<[f64; 3]>, StudyError> {
    let measured: Vec<[f64; 3]> = measured.iter().map(|m| m.g).collect();
    if measured.is_empty() {
        return Err(plan
            .file
            .error_at("calibration", 0, "a calibration needs at least one measurement".into()));
    }
    for (k, grid) in [&cal.grip_force_n, &cal.push_force_n, &cal.subject_factor]
        .into_iter()
        .enumerate()
    {
        let field = PERSON_PARAMETERS[k];
        let (lo, hi) = PERSON_BOUNDS[k];
        if grid.is_empty() {
            return Err(plan.file.error_at(
                field,
                0,
                format!("calibration {field} needs at least one starting value"),
            ));
        }
        if let Some(v) = grid.iter().find(|v| !(**v >= lo && **v <= hi)) {
            return Err(plan.file.error_at(
                field,
                0,
                format!(
                    "calibration {field} starts at {v}, outside the people's range {lo}–{hi} \
                     (the range every KIT hand-arm chain was fitted over); start inside it"
                ),
            ));
        }
    }
    if cal.target_pct.is_nan() || cal.target_pct <= 0.0 || cal.budget_runs == 0 {
        return Err(plan
            .file
            .error_at("calibration", 0, "target_pct must be > 0 and budget_runs ≥ 1".into()));
    }
    // COBYLA's first simplex is n + 1 = 4 persons; a start needs one step beyond it
    let per_start = PERSON_BOUNDS.len() + 2;
    let grid = cal
        .grip_force_n
        .len()
        .saturating_mul(cal.push_force_n.len())
        .saturating_mul(cal.subject_factor.len());
    let max_starts = crate::study::expand::optimize::MAX_STARTS;
    let refuse = |field: &str, message: String| Err(plan.file.error_at(field, 0, message));
    match cal.method {
        CalibrationMethod::Grid if cal.starts != 1 || cal.seed.is_some() => refuse(
            if cal.starts != 1 { "starts" } else { "seed" },
            format!(
                "calibration {} applies to method: Cobyla only; the grid starts from its starting grid \
                 (leave it out, or set method: Cobyla)",
                if cal.starts != 1 {
                    format!("starts = {}", cal.starts)
                } else {
                    format!("seed = {:?}", cal.seed)
                }
            ),
        ),
        CalibrationMethod::Cobyla if cal.starts == 0 || cal.starts > max_starts => refuse(
            "starts",
            format!("calibration starts = {}; give 1 to {max_starts}", cal.starts),
        ),
        CalibrationMethod::Cobyla if cal.starts == 1 && cal.seed.is_some() => refuse(
            "seed",
            format!(
                "calibration seed = {:?} draws the starts after the first, and starts = 1; give starts > 1 or \
                 leave seed out",
                cal.seed
            ),
        ),
        CalibrationMethod::Cobyla if cal.budget_runs < grid.saturating_add(per_start * cal.starts) => refuse(
            "budget_runs",
            format!(
                "calibration budget_runs = {} with method: Cobyla and starts = {}: the budget holds the starting \
                 grid ({grid} persons) and at least {per_start} runs per start; give budget_runs ≥ {}",
                cal.budget_runs,
                cal.starts,
                grid.saturating_add(per_start * cal.starts)
            ),
        ),
        _ => Ok(measured),
    }
}

/// What a calibration search evaluated: its own variants (one per grid
/// point), runs and results, in evaluation order.
#[derive(Debug, Clone, Default)]
pub struct Searched {
    pub variants: Vec<VariantInfo>,
    pub runs: Vec<RunSpec>,
    pub results: Vec<RunResult>,
    pub stats: ExecStats,
}

/// Runs a batch of runs and returns their results in order, with the counts.
pub type Executor<'a> = dyn FnMut(&[RunSpec]) -> (Vec<RunResult>, ExecStats) + 'a;

/// Hand name of the runs of a calibration.
pub const CALIBRATED_HAND: &str = "calibrated";

/// Paths a calibration sweeps, in the order of a grid point.
pub const CALIBRATED_PATHS: [&str; 3] = ["operator.grip_force_n", "grip.feed_force_n", "operator.subject_factor"];

/// The paths of a grid point, typed.
pub fn calibrated_paths() -> Vec<ParamPath> {
    CALIBRATED_PATHS
        .iter()
        .map(|p| ParamPath::new(p).expect("the operator paths exist"))
        .collect()
}

/// The variant and run of the search at person `point`, run number `index`.
fn person_run(
    plan: &Plan,
    template: &crate::params::Params,
    point: GridPoint,
    index: usize,
) -> Result<(VariantInfo, RunSpec), StudyError> {
    let v = grid_variant(point);
    let mut p = template.clone();
    Person {
        name: String::new(),
        grip_force_n: point[0],
        push_force_n: point[1],
        subject_factor: point[2],
    }
    .apply(&mut p);
    p.validate()
        .map_err(|e| plan.file.error_at("calibration", 0, e.to_string()))?;
    let spec = RunSpec {
        index,
        variant: v.name.clone(),
        concept: v.concept.clone(),
        hand: CALIBRATED_HAND.into(),
        form: String::new(),
        swept: v.swept.clone(),
        params: p,
        paths: false,
    };
    Ok((v, spec))
}

/// Searches the person of every measured sample with the calibration's
/// method. `execute` runs a batch of runs (in parallel, with the cache) and
/// returns their results in order; the search itself writes nothing.
pub fn search(
    plan: &Plan,
    cal: &Calibration,
    measured: &[Measured],
    execute: &mut Executor,
) -> Result<Searched, StudyError> {
    let measured = check_calibration(plan, cal, measured)?;
    match cal.method {
        CalibrationMethod::Grid => grid_search(plan, cal, &measured, execute),
        CalibrationMethod::Cobyla => cobyla_search(plan, cal, &measured, execute),
    }
}

/// The calibration's starting grid of people.
fn start_grid(cal: &Calibration) -> Vec<GridPoint> {
    let mut g = vec![];
    for &grip in &cal.grip_force_n {
        for &push in &cal.push_force_n {
            for &factor in &cal.subject_factor {
                g.push([grip, push, factor]);
            }
        }
    }
    g
}

/// The starting grid's spacing per property (the smallest gap between its
/// values; a quarter of the range for a single value).
fn start_spacing(cal: &Calibration) -> GridPoint {
    let spacing = |g: &[f64], k: usize| {
        let mut s = g.to_vec();
        s.sort_by(f64::total_cmp);
        let d = s
            .windows(2)
            .map(|w| w[1] - w[0])
            .filter(|d| *d > 0.0)
            .fold(f64::INFINITY, f64::min);
        if d.is_finite() {
            d
        } else {
            0.25 * (PERSON_BOUNDS[k].1 - PERSON_BOUNDS[k].0)
        }
    };
    [
        spacing(&cal.grip_force_n, 0),
        spacing(&cal.push_force_n, 1),
        spacing(&cal.subject_factor, 2),
    ]
}

/// Runs the persons of `points` not run before (by any sample) as one
/// batch, and records them in `found` and `evaluated`.
fn run_new(
    plan: &Plan,
    template: &crate::params::Params,
    points: &[GridPoint],
    evaluated: &mut HashMap<Key, usize>,
    found: &mut Searched,
    execute: &mut Executor,
) -> Result<(), StudyError> {
    let mut new_specs: Vec<RunSpec> = vec![];
    for p in points {
        let k = key(*p);
        if evaluated.contains_key(&k) {
            continue;
        }
        let (v, spec) = person_run(plan, template, *p, found.runs.len() + new_specs.len())?;
        evaluated.insert(k, spec.index);
        found.variants.push(v);
        new_specs.push(spec);
    }
    if !new_specs.is_empty() {
        let (mut res, st) = execute(&new_specs);
        found.stats += st;
        found.runs.extend(new_specs);
        found.results.append(&mut res);
    }
    Ok(())
}

/// The grid search: the starting grid, then finer grids round after round.
fn grid_search(
    plan: &Plan,
    cal: &Calibration,
    measured: &[[f64; 3]],
    execute: &mut Executor,
) -> Result<Searched, StudyError> {
    let template = plan.runs[0].params.clone();
    let mut step = start_spacing(cal);
    let mut evaluated: HashMap<Key, usize> = HashMap::new();
    let mut found = Searched::default();
    let mut used = vec![0usize; measured.len()];
    let mut candidates: Vec<Vec<GridPoint>> = vec![start_grid(cal)];
    candidates.resize(measured.len(), candidates[0].clone());
    for _round in 0..MAX_ROUNDS {
        // each sample's new points, within its budget (a point another sample took first is not counted again)
        let mut batch: Vec<GridPoint> = vec![];
        let mut taken: std::collections::HashSet<Key> = std::collections::HashSet::new();
        for (m, cands) in candidates.iter().enumerate() {
            for point in cands {
                if used[m] >= cal.budget_runs {
                    break;
                }
                let k = key(*point);
                if evaluated.contains_key(&k) || !taken.insert(k) {
                    continue;
                }
                used[m] += 1;
                batch.push(*point);
            }
        }
        if batch.is_empty() {
            break;
        }
        run_new(plan, &template, &batch, &mut evaluated, &mut found, execute)?;
        // next candidates, for each unfinished sample: finer grids around its three best points
        step = step.map(|s| s / 2.0);
        let evals = evaluated_points(&found.runs, &found.results);
        candidates = measured
            .iter()
            .map(|meas| {
                let ranked = ranked_points(&evals, *meas, SEEDS);
                match ranked.first() {
                    Some(best) if score(best.model_g, *meas) * 100.0 > cal.target_pct => {
                        let mut c = vec![];
                        for seed in &ranked {
                            neighbours(seed.hz, step, &mut c);
                        }
                        c
                    }
                    _ => vec![],
                }
            })
            .collect();
    }
    Ok(found)
}

/// A sample's search asks the coordinator for the model at a person.
enum Ask {
    /// Sample `m` wants the model's Wh RMS (g) at a person.
    At(usize, GridPoint),
    /// A sample's search has ended.
    Done,
}

/// Tells the coordinator that a sample's search has ended, however it ends.
struct Finished(std::sync::mpsc::Sender<Ask>);

impl Drop for Finished {
    fn drop(&mut self) {
        let _ = self.0.send(Ask::Done);
    }
}

/// A person of a COBYLA search, rounded to the 4 decimals its variant is
/// named with (two persons of one name are one run).
fn rounded(x: &[f64]) -> GridPoint {
    clamp(std::array::from_fn(|k| (x[k] * 1e4).round() / 1e4))
}

/// The relative errors model − measured per axis.
fn relative_errors(model: [f64; 3], meas: [f64; 3]) -> [f64; 3] {
    std::array::from_fn(|k| (model[k] - meas[k]) / meas[k])
}

/// A sample's COBYLA problem: the person and the bound t on the worst
/// axis's relative error, from the sample's best grid person `best` (its
/// score, the person), with `runs` new runs to spend.
fn fit_problem(cal: &Calibration, best: (f64, GridPoint), runs: usize) -> Problem {
    let (s0, p0) = best;
    let mut bounds = PERSON_BOUNDS.to_vec();
    bounds.push((0.0, 2.0 * s0 + 0.01));
    // first steps of half the grid's spacing, and a quarter of the start's error for t
    let mut first_step = start_spacing(cal).map(|d| d / 2.0).to_vec();
    first_step.push(0.25 * s0 + 0.001);
    // a person to a hundredth of each property's range, the bound t to a tenth of a percentage point
    let mut x_tolerance: Vec<f64> = PERSON_BOUNDS.iter().map(|(lo, hi)| 1e-2 * (hi - lo)).collect();
    x_tolerance.push(1e-3);
    Problem {
        bounds,
        constraints: 6,
        // moves of t alone run nothing: the evaluations may outnumber the runs
        budget: 4 * runs,
        seed: cal.seed.unwrap_or(1),
        starts: cal.starts,
        stop_at: Some(cal.target_pct / 100.0),
        first: Some(vec![p0[0], p0[1], p0[2], s0]),
        first_step: Some(first_step),
        x_tolerance: Some(x_tolerance),
        f_tolerance: 1e-3,
    }
}

/// The COBYLA search. The starting grid is run once for every sample; then
/// per sample COBYLA ([`minimize`]) from its best grid person, with first
/// steps of half the grid's spacing, until the target or the sample's
/// budget (the grid included). The worst axis's error is not smooth where
/// two axes are equally wrong (the minimum of a fit usually sits there), so
/// COBYLA minimises a bound `t` on it instead, subject to
/// −t ≤ (model − measured)/measured ≤ t on every axis — the minimax problem
/// as linear constraints, which COBYLA is built for; a move of `t` alone
/// runs nothing. Each sample's search runs in a thread of its own that only
/// asks for model values; this thread gathers one ask of every unfinished
/// sample into a batch, runs the batch's new persons through `execute`
/// (persons run before, for any sample, are not run again) and answers. A
/// sample's sequence of persons depends on its own answers only, so the
/// runs are the same for any thread count.
fn cobyla_search(
    plan: &Plan,
    cal: &Calibration,
    measured: &[[f64; 3]],
    execute: &mut Executor,
) -> Result<Searched, StudyError> {
    use std::sync::mpsc;
    let template = plan.runs[0].params.clone();
    let mut found = Searched::default();
    let mut evaluated: HashMap<Key, usize> = HashMap::new();
    let grid = start_grid(cal);
    run_new(plan, &template, &grid, &mut evaluated, &mut found, execute)?;
    let model_at = |found: &Searched, evaluated: &HashMap<Key, usize>, p: GridPoint| {
        evaluated
            .get(&key(p))
            .and_then(|&i| found.results.get(i))
            .and_then(model_g)
    };
    // the new runs a sample's search may ask for, and those it still may
    let per_sample = cal.budget_runs.saturating_sub(grid.len());
    let mut left: Vec<usize> = vec![per_sample; measured.len()];
    let problems: Vec<Option<Problem>> = measured
        .iter()
        .map(|meas| {
            let best = grid
                .iter()
                .filter_map(|p| model_at(&found, &evaluated, *p).map(|g| (score(g, *meas), *p)))
                .min_by(|a, b| a.0.total_cmp(&b.0))?;
            Some(fit_problem(cal, best, per_sample))
        })
        .collect();
    let (ask_tx, ask_rx) = mpsc::channel::<Ask>();
    let mut failure: Option<StudyError> = None;
    std::thread::scope(|scope| {
        // owned here, so that a panic below drops them and no search waits on an answer forever
        let ask_rx = ask_rx;
        let mut answer: Vec<mpsc::Sender<Option<[f64; 3]>>> = vec![];
        let mut live = 0;
        for (m, (meas, problem)) in measured.iter().zip(problems).enumerate() {
            let (tx, rx) = mpsc::channel::<Option<[f64; 3]>>();
            answer.push(tx);
            // a sample no grid person could be run for is not searched
            let Some(problem) = problem else { continue };
            live += 1;
            let ask = ask_tx.clone();
            scope.spawn(move || {
                let _finished = Finished(ask.clone());
                let mut seen: HashMap<Key, Option<[f64; 3]>> = HashMap::new();
                let mut f = |x: &[f64]| {
                    let p = rounded(&x[..3]);
                    let model = *seen
                        .entry(key(p))
                        .or_insert_with(|| ask.send(Ask::At(m, p)).ok().and_then(|_| rx.recv().ok().flatten()));
                    let t = x[3];
                    Value {
                        objective: t,
                        error: None,
                        margins: match model {
                            Some(g) => relative_errors(g, *meas).iter().flat_map(|e| [t - e, t + e]).collect(),
                            None => vec![f64::NAN; 6],
                        },
                    }
                };
                minimize(&problem, &mut f);
            });
        }
        drop(ask_tx);
        let mut asked: Vec<Option<GridPoint>> = vec![None; measured.len()];
        while live > 0 {
            // one ask of every unfinished sample
            while asked.iter().flatten().count() < live {
                match ask_rx.recv() {
                    Ok(Ask::At(m, p)) => asked[m] = Some(p),
                    Ok(Ask::Done) => live -= 1,
                    Err(_) => live = 0,
                }
            }
            // a new person within the asking sample's budget
            let mut batch: Vec<GridPoint> = vec![];
            for (m, p) in asked.iter().enumerate() {
                if let Some(p) = p.filter(|p| !evaluated.contains_key(&key(*p)) && !batch.contains(p)) {
                    if left[m] > 0 {
                        left[m] -= 1;
                        batch.push(p);
                    }
                }
            }
            if failure.is_none() {
                failure = run_new(plan, &template, &batch, &mut evaluated, &mut found, execute).err();
            }
            for (m, p) in asked.iter_mut().enumerate() {
                if let Some(p) = p.take() {
                    let model = model_at(&found, &evaluated, p).filter(|_| failure.is_none());
                    let _ = answer[m].send(model);
                }
            }
        }
    });
    match failure {
        Some(e) => Err(e),
        None => Ok(found),
    }
}

/// The study's calibration target, % (5 when not a calibration).
fn target_pct(plan: &Plan) -> f64 {
    plan.file
        .study
        .calibration
        .as_ref()
        .map(|c| c.target_pct)
        .unwrap_or(crate::study::expand::spec::DEFAULT_TARGET_PCT)
}

/// The calibration table and the calibrated hand models.
pub fn calibration_table(
    plan: &Plan,
    results: &[RunResult],
    measured: &[Measured],
) -> Result<(DataFrame, Vec<Person>, Vec<Calibrated>), StudyError> {
    let measured: Vec<[f64; 3]> = measured.iter().map(|m| m.g).collect();
    let names: Vec<String> = plan.file.study.measurements.iter().map(|m| m.name.clone()).collect();
    let best: Vec<Calibrated> = best_points(&plan.runs, results, &measured, &names, target_pct(plan))
        .into_iter()
        .flatten()
        .collect();
    let target = target_pct(plan);
    let col = |f: &dyn Fn(&Calibrated) -> f64| best.iter().map(f).collect::<Vec<f64>>();
    let mut cols = vec![Column::new(
        "sample".into(),
        best.iter().map(|b| b.name.clone()).collect::<Vec<_>>(),
    )];
    for (k, name) in PERSON_PARAMETERS.iter().enumerate() {
        cols.push(Column::new((*name).into(), col(&|b| b.person[k])));
    }
    for (k, a) in AXES.iter().enumerate() {
        cols.push(Column::new(
            format!("impedance_{a}_42hz_nspm").into(),
            col(&|b| b.impedance_at_blow_rate[k]),
        ));
    }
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
    cols.push(Column::new(
        "on_bound".into(),
        best.iter().map(|b| bound_text(&b.on_bound)).collect::<Vec<_>>(),
    ));
    // the V&V 20 comparison per axis
    let u_d_pct = plan.file.study.measurement_uncertainty_pct;
    for (k, a) in AXES.iter().enumerate() {
        let c = |b: &Calibrated| b.comparison(k, u_d_pct);
        let opt = |f: &dyn Fn(&Calibrated) -> Option<f64>| best.iter().map(f).collect::<Vec<Option<f64>>>();
        cols.push(Column::new(format!("u_num_{a}_g").into(), opt(&|b| b.u_num_g[k])));
        cols.push(Column::new(format!("u_input_{a}_g").into(), opt(&|b| b.u_input_g[k])));
        cols.push(Column::new(format!("u_d_{a}_g").into(), col(&|b| c(b).u_d)));
        cols.push(Column::new(format!("u_val_{a}_g").into(), col(&|b| c(b).u_val())));
        cols.push(Column::new(
            format!("within_2uval_{a}").into(),
            best.iter()
                .map(|b| c(b).within(crate::validation::COVERAGE))
                .collect::<Vec<_>>(),
        ));
    }
    cols.push(Column::new(
        "admissible".into(),
        best.iter().map(|b| b.admissible(u_d_pct)).collect::<Vec<_>>(),
    ));
    let hands = best.iter().map(|b| b.as_person(format!("cal-{}", b.name))).collect();
    let n = best.len();
    Ok((DataFrame::new(n, cols)?, hands, best))
}

/// The V&V 20 comparison of the calibrated hands: E ± u_val per sample and
/// axis, which uncertainties were estimated, and whether the measurements
/// support the study's form (every operator within 2·u_val on every axis).
fn vv20_blocks(plan: &Plan, best: &[Calibrated]) -> Vec<Block> {
    let s = &plan.file.study;
    let u_d_pct = s.measurement_uncertainty_pct;
    let mut t = Table::new(
        &[
            "sample",
            "x: E ± u_val (g)",
            "y: E ± u_val (g)",
            "z: E ± u_val (g)",
            "admissible",
        ],
        &Align::columns("lrrrl"),
    );
    for b in best {
        let mut cells = vec![b.name.clone()];
        for k in 0..3 {
            let c = b.comparison(k, u_d_pct);
            cells.push(format!(
                "{:+.3} ± {:.3} {}",
                c.error(),
                c.u_val(),
                if c.within(crate::validation::COVERAGE) {
                    "✓"
                } else {
                    "✗"
                }
            ));
        }
        cells.push(if b.admissible(u_d_pct) { "yes" } else { "no" }.to_string());
        t.row(cells);
    }
    let num = best.iter().any(|b| b.u_num_g.iter().any(Option::is_some));
    let input_missing: Vec<&str> = best
        .iter()
        .filter(|b| b.u_input_g.iter().any(Option::is_none))
        .map(|b| b.name.as_str())
        .collect();
    let mut notes = format!(
        "Validation as ASME V&V 20 frames it: E = model − measured and u_val = √(u_num² + u_input² + u_D²); \
         a sample is admissible when |E| ≤ 2·u_val on every axis. u_D = {u_d_pct} % of the measured value ({}). ",
        s.measurement_uncertainty_source
    );
    notes.push_str(if num {
        "u_num: the best run's discretization error estimate read as a 95 % bound (k = 2), with the window's \
         statistical error (one standard error) in quadrature. "
    } else {
        "u_num: not estimated (set `error_estimate: true` to include it; it counts as 0 here). "
    });
    notes.push_str(
        "u_input: the spread (standard deviation) of the model's Wh RMS over the evaluated people that fit \
         as well as the target asks, or as the best one does.",
    );
    if !input_missing.is_empty() {
        notes.push_str(&format!(
            " For {} only one person fits that well: u_input is not estimated and counts as 0.",
            input_missing.join(", ")
        ));
    }
    let failing: Vec<String> = best
        .iter()
        .filter(|b| !b.admissible(u_d_pct))
        .map(|b| {
            let axes: Vec<String> = (0..3)
                .filter(|&k| !b.comparison(k, u_d_pct).within(crate::validation::COVERAGE))
                .map(|k| {
                    let c = b.comparison(k, u_d_pct);
                    format!("{} E = {:+.3} ± {:.3} g", AXES[k], c.error(), c.u_val())
                })
                .collect();
            format!("{} ({})", b.name, axes.join(", "))
        })
        .collect();
    let bounded = best.iter().any(|b| !b.on_bound.is_empty());
    let verdict = if best.is_empty() {
        "No sample was calibrated, so the measurements cannot judge this form.".to_string()
    } else if failing.is_empty() {
        format!(
            "The measurements support this form: every one of the {} operators, as a person inside the people's range{}, \
             is within 2·u_val on every axis.",
            best.len(),
            if bounded { " (some on a bound, see above)" } else { "" }
        )
    } else {
        format!(
            "The measurements do not support this form: with operators who are people, {} of {} operators \
             fall outside 2·u_val: {}.",
            failing.len(),
            best.len(),
            failing.join("; ")
        )
    };
    vec![
        Block::Paragraph(Text::from(notes)),
        Block::Table(t),
        Block::Paragraph(Text::new().strong(verdict)),
    ]
}

/// `damping_ratio at lower, z_hz at upper` (empty when inside).
fn bound_text(on: &[(&str, &str)]) -> String {
    on.iter()
        .map(|(p, side)| format!("{p} at {side}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The calibration section of the report.
pub fn calibration_section(plan: &Plan, best: &[Calibrated], runs: usize, hands_file: &str) -> Section {
    let target = target_pct(plan);
    let mut sec = Section::new("Calibrated operators");
    let how = match plan.file.study.calibration.as_ref().map(|c| (c.method, c.starts)) {
        Some((CalibrationMethod::Cobyla, starts)) => format!(
            "the starting grid of people, then COBYLA per sample on the worst axis's error from its best grid \
             person{}, stopped at the target or the budget",
            if starts == 1 {
                String::new()
            } else {
                format!(" and {} Latin-hypercube starts", starts - 1)
            }
        ),
        _ => "a starting grid of people, then grids of half the spacing around each sample's best points".into(),
    };
    sec.push(Block::Paragraph(Text::from(format!(
        "{runs} runs evaluated ({how}). Each operator is a person: grip force, push force and subject factor of the KIT hand-arm chains \
         with mass, inside the ranges the chains were fitted over; no free per-axis frequency. Target: every axis \
         within ±{target} %."
    ))));
    let mut t = Table::new(
        &[
            "sample",
            "grip N",
            "push N",
            "factor",
            "|Z| at 42 Hz x/y/z (N s/m)",
            "measured x/y/z (g)",
            "model x/y/z (g)",
            "error x/y/z (%)",
            "worst %",
            "",
        ],
        &Align::columns("lrrrllllrl"),
    );
    for b in best {
        let z = b.impedance_at_blow_rate;
        t.row(vec![
            b.name.clone(),
            format::trimmed(b.person[0], 4),
            format::trimmed(b.person[1], 4),
            format::trimmed(b.person[2], 4),
            format!("{:.0} / {:.0} / {:.0}", z[0], z[1], z[2]),
            format!(
                "{:.2} / {:.2} / {:.2}",
                b.measured_g[0], b.measured_g[1], b.measured_g[2]
            ),
            format!("{:.3} / {:.3} / {:.3}", b.model_g[0], b.model_g[1], b.model_g[2]),
            format!(
                "{:+.1} / {:+.1} / {:+.1}",
                b.error_pct[0], b.error_pct[1], b.error_pct[2]
            ),
            format!("{:.1}", b.worst_pct()),
            if b.worst_pct() <= target {
                "✓ target"
            } else if b.worst_pct() <= TOLERANCE_PCT {
                "✓ ±15 %"
            } else {
                "✗"
            }
            .to_string(),
        ]);
    }
    sec.push(Block::Table(t));
    let r = PERSON_BOUNDS;
    sec.push(Block::Paragraph(Text::from(format!(
        "The search stays inside the people's range: grip {}–{} N, push {}–{} N, subject factor {:.2}–{:.2} \
         (±2σ of the spread between subjects).",
        r[0].0, r[0].1, r[1].0, r[1].1, r[2].0, r[2].1
    ))));
    let bounded: Vec<&Calibrated> = best.iter().filter(|b| !b.on_bound.is_empty()).collect();
    if !bounded.is_empty() {
        sec.push(Block::List(
            bounded
                .iter()
                .map(|b| {
                    Text::from(format!(
                        "{}: the best person sits at the edge of the people's range ({}), worst error {:.1} %: the form would need an operator beyond it to fit better{}.",
                        b.name,
                        bound_text(&b.on_bound),
                        b.worst_pct(),
                        if b.worst_pct() <= target { ", although it meets the target" } else { "" }
                    ))
                })
                .collect(),
        ));
    }
    for b in vv20_blocks(plan, best) {
        sec.push(b);
    }
    let within_t = best.iter().filter(|b| b.worst_pct() <= target).count();
    let within_15 = best.iter().filter(|b| b.worst_pct() <= TOLERANCE_PCT).count();
    sec.push(Block::Paragraph(
        Text::new()
            .plain(format!(
                "{within_t} of {} samples have all three axes within ±{target} %, {within_15} within ±{TOLERANCE_PCT} %. The calibrated operators are in ",
                best.len()
            ))
            .code(hands_file)
            .plain("; use them in another study with ")
            .code(format!("hands: [File(\"…/{hands_file}\")]"))
            .plain("."),
    ));
    sec
}
