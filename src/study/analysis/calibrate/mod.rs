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
//! budget is spent (`method: Grid`, [`grid`]), or the starting grid and then COBYLA
//! per sample on the minimax fit (`method: Cobyla`, [`cobyla`]).
//! Every round's runs go through the parallel executor; runs shared by
//! several samples are computed once. This module holds the validation and
//! calibration tables, the checks, the calibrated people and the search's
//! shared steps; the report renders its sections
//! (`crate::study::report::calibration`).

use crate::metrics::AXES;
use crate::metrics::G;
use crate::params::ParamPath;
use crate::presets::{Person, PERSON_BOUNDS, PERSON_PARAMETERS};
use crate::study::analysis::measure::Measured;
use crate::study::expand::spec::{Calibration, CalibrationMethod};
use crate::study::expand::{Plan, RunSpec, VariantInfo, BASELINE};
use crate::study::format;
use crate::study::run::result::{ExecStats, RunResult};
use crate::study::StudyError;
use polars::prelude::*;
use std::collections::HashMap;

mod cobyla;
mod grid;

/// ISO 28927 / article tolerance on per-axis RMS, %.
pub const TOLERANCE_PCT: f64 = 15.0;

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
    if study.measurements.is_empty() || plan.kind.calibration().is_some() {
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
///
/// With replicas, u_num is the 95 % half-width of the replica mean over
/// the comparison's coverage factor 2 (the standard error over replicas
/// times t(R − 1)/2, a step bias counted where it was checked:
/// [`crate::study::analysis::changes::value_of`]), so that 2·u_num is that
/// half-width.
pub fn numerical_uncertainty(c: &crate::study::run::result::Computed, k: usize, value: f64) -> Option<f64> {
    if let Some(rep) = &c.replicas {
        // read at 95 % with its own degrees of freedom, as the comparison's k = 2 reads it
        let (i, _) = crate::study::analysis::changes::value_of(rep, k)?;
        return Some(i.half_width() / ERROR_ESTIMATE_COVERAGE / i.value.abs() * value.abs());
    }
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
        step_bias: false,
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
        CalibrationMethod::Grid => grid::grid_search(plan, cal, &measured, execute),
        CalibrationMethod::Cobyla => cobyla::cobyla_search(plan, cal, &measured, execute),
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

/// The relative errors model − measured per axis.
fn relative_errors(model: [f64; 3], meas: [f64; 3]) -> [f64; 3] {
    std::array::from_fn(|k| (model[k] - meas[k]) / meas[k])
}
/// The study's calibration target, % (5 when not a calibration).
pub fn target_pct(plan: &Plan) -> f64 {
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

/// `damping_ratio at lower, z_hz at upper` (empty when inside).
pub fn bound_text(on: &[(&str, &str)]) -> String {
    on.iter()
        .map(|(p, side)| format!("{p} at {side}"))
        .collect::<Vec<_>>()
        .join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::testutil;

    fn calibration(text: &str) -> Calibration {
        ron::from_str(text).expect("the calibration parses")
    }

    fn inside(p: GridPoint) -> bool {
        (0..3).all(|k| p[k] >= PERSON_BOUNDS[k].0 && p[k] <= PERSON_BOUNDS[k].1)
    }

    fn evaluated(run: usize, model_g: [f64; 3]) -> Evaluated {
        Evaluated {
            run,
            hz: [80.0, 40.0, 1.0 + run as f64 / 100.0],
            model_g,
        }
    }

    #[test]
    fn clamp_keeps_a_person_inside_the_range_and_leaves_one_inside_alone() {
        let far = clamp([-1e9, 1e9, f64::MAX]);
        assert!(inside(far), "{far:?}");
        assert_eq!(clamp(far), far, "clamping twice changes nothing");
        let mid: GridPoint = std::array::from_fn(|k| 0.5 * (PERSON_BOUNDS[k].0 + PERSON_BOUNDS[k].1));
        assert_eq!(clamp(mid), mid);
    }

    #[test]
    fn the_neighbours_are_27_people_inside_the_range_around_the_point() {
        let mid: GridPoint = std::array::from_fn(|k| 0.5 * (PERSON_BOUNDS[k].0 + PERSON_BOUNDS[k].1));
        let step: GridPoint = std::array::from_fn(|k| 0.1 * (PERSON_BOUNDS[k].1 - PERSON_BOUNDS[k].0));
        let mut out = vec![];
        neighbours(mid, step, &mut out);
        assert_eq!(out.len(), 27);
        assert!(out.contains(&mid));
        let keys: std::collections::HashSet<Key> = out.iter().map(|p| key(*p)).collect();
        assert_eq!(keys.len(), 27, "inside the range every neighbour is another person");
        // at a corner, with a huge step, every neighbour is still a person
        let mut edge = vec![];
        neighbours(clamp([0.0, 0.0, 0.0]), [1e6; 3], &mut edge);
        assert!(edge.iter().all(|p| inside(*p)));
    }

    #[test]
    fn the_score_is_the_worst_axis_relative_error() {
        let meas = [1.0, 2.0, 4.0];
        assert_eq!(score(meas, meas), 0.0);
        let model = [1.1, 1.0, 4.2];
        let e = relative_errors(model, meas);
        assert!((e[0] - 0.1).abs() < 1e-12 && (e[1] + 0.5).abs() < 1e-12 && (e[2] - 0.05).abs() < 1e-12);
        assert!(
            (score(model, meas) - 0.5).abs() < 1e-12,
            "a too low axis counts as much as a too high one"
        );
    }

    #[test]
    fn ranked_points_are_the_k_best_best_first() {
        let meas = [1.0, 1.0, 1.0];
        let evals = [
            evaluated(0, [1.3, 1.0, 1.0]),
            evaluated(1, [1.0, 1.01, 1.0]),
            evaluated(2, [0.5, 1.0, 1.0]),
            evaluated(3, [1.0, 1.0, 1.1]),
        ];
        let ranked = ranked_points(&evals, meas, 3);
        assert_eq!(ranked.iter().map(|e| e.run).collect::<Vec<_>>(), vec![1, 3, 0]);
        let scores: Vec<f64> = ranked.iter().map(|e| score(e.model_g, meas)).collect();
        assert!(scores.windows(2).all(|w| w[0] <= w[1]));
        assert_eq!(ranked_points(&evals, meas, 10).len(), evals.len());
    }

    #[test]
    fn the_start_grid_holds_every_combination_and_its_spacing_the_smallest_gap() {
        let cal = calibration("(grip_force_n: [90, 70, 80], push_force_n: [40, 50], subject_factor: [1.0])");
        let g = start_grid(&cal);
        assert_eq!(g.len(), 3 * 2);
        for grip in [70.0, 80.0, 90.0] {
            for push in [40.0, 50.0] {
                assert!(g.contains(&[grip, push, 1.0]));
            }
        }
        let s = start_spacing(&cal);
        assert_eq!(s[0], 10.0);
        assert_eq!(s[1], 10.0);
        // a single value: a quarter of the people's range
        assert!((s[2] - 0.25 * (PERSON_BOUNDS[2].1 - PERSON_BOUNDS[2].0)).abs() < 1e-12);
    }

    #[test]
    fn the_best_point_of_a_measurement_a_run_reproduces_is_that_run() {
        let plan = testutil::plan();
        let results = testutil::results(&plan);
        let target = results
            .iter()
            .find(|r| r.index == 2)
            .and_then(model_g)
            .expect("run 2 finishes");
        let best = best_points(&plan.runs, &results, &[target], &["s".into()], 5.0);
        let b = best[0].as_ref().expect("a best point");
        assert_eq!(b.run, 2);
        assert_eq!(b.model_g, target);
        assert!(b.worst_pct() < 1e-9);
        assert_eq!(b.runs_evaluated, results.len());
        assert_eq!(b.person, grid_point(&plan.runs[2].params));
        // without an error estimate there is no numerical uncertainty
        assert!(b.u_num_g.iter().all(Option::is_none));
    }

    #[test]
    fn no_finished_run_gives_no_best_point() {
        let plan = testutil::plan();
        let results: Vec<RunResult> = plan.runs.iter().map(|r| testutil::failed(r, "diverged")).collect();
        let best = best_points(&plan.runs, &results, &[[1.0; 3]], &["s".into()], 5.0);
        assert_eq!(best, vec![None]);
    }

    #[test]
    fn bound_text_names_each_property_and_side() {
        assert_eq!(bound_text(&[]), "");
        assert_eq!(
            bound_text(&[("grip_force_n", "lower"), ("subject_factor", "upper")]),
            "grip_force_n at lower, subject_factor at upper"
        );
    }
}
