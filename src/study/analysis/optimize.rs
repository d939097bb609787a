//! The optimiser's wiring: a constrained, derivative-free minimisation of an
//! expensive function over a box, with Powell's COBYLA (the `cobyla` crate,
//! a pure-Rust translation of NLopt's COBYLA 2.7.1) restarted from a seeded
//! Latin hypercube of starts. Every evaluation is kept (the trace: point,
//! objective, its error bar, constraint values), points already evaluated
//! are served from the trace, and the budget counts evaluations. The
//! function evaluated here is a closure; the study layer makes it run the
//! model. Pure: no I/O, no threads of its own.
//!
//! Why COBYLA: it handles inequality constraints one by one (no penalty
//! weights to tune), needs no gradients (each evaluation is a set of
//! simulations), converges in a few tens of evaluations on smooth problems
//! of a few variables, and the crate has no dependencies (the Gaussian
//! process optimiser `egobox-ego` would bring ndarray, linfa and argmin to
//! the build). It does not read the error bars: the study layer gives them
//! to the report, reruns the optimum with its error estimate and reports
//! the designs within the optimum's error bar as ties.

use crate::params::{ParamPath, Params};
use crate::study::analysis::calibrate::{Executor, Searched};
use crate::study::expand::optimize::{Constraint, Metric, Optimize, Over};
use crate::study::expand::{Plan, Point, RunSpec, VariantInfo, BASELINE};
use crate::study::run::result::{ExecStats, RunResult};
use crate::study::StudyError;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::cell::RefCell;

/// One evaluation of the objective and the constraints at a point.
#[derive(Debug, Clone, PartialEq)]
pub struct Evaluation {
    /// The variables, in the problem's units.
    pub x: Vec<f64>,
    /// The objective (minimised).
    pub objective: f64,
    /// The objective's error bar (same unit), when the evaluation gives one.
    pub error: Option<f64>,
    /// Each constraint's margin: ≥ 0 where the constraint holds.
    pub margins: Vec<f64>,
    /// The start (0-based) whose search made the evaluation.
    pub start: usize,
}

impl Evaluation {
    /// Whether every constraint holds.
    pub fn feasible(&self) -> bool {
        self.margins.iter().all(|m| *m >= 0.0)
    }
}

/// What the evaluated function returns at a point.
#[derive(Debug, Clone, PartialEq)]
pub struct Value {
    pub objective: f64,
    pub error: Option<f64>,
    /// One margin per constraint, ≥ 0 where it holds.
    pub margins: Vec<f64>,
}

/// The problem's box and budget.
#[derive(Debug, Clone)]
pub struct Problem {
    /// Lower and upper bound of each variable.
    pub bounds: Vec<(f64, f64)>,
    /// The number of constraints the function returns margins for.
    pub constraints: usize,
    /// Most evaluations, over every start.
    pub budget: usize,
    /// Seed of the starts after the first (the box's centre).
    pub seed: u64,
    /// Number of starts (the budget is shared out among them).
    pub starts: usize,
}

/// The search's result: every evaluation, in the order made.
#[derive(Debug, Clone, Default)]
pub struct Trace {
    pub evaluations: Vec<Evaluation>,
}

impl Trace {
    /// The best feasible evaluation (the lowest objective; ties go to the
    /// first found), else the least infeasible one.
    pub fn best(&self) -> Option<&Evaluation> {
        let feasible = self
            .evaluations
            .iter()
            .filter(|e| e.feasible() && e.objective.is_finite());
        feasible.min_by(|a, b| a.objective.total_cmp(&b.objective)).or_else(|| {
            self.evaluations.iter().min_by(|a, b| {
                let worst = |e: &Evaluation| e.margins.iter().fold(0.0f64, |m, v| m.min(*v));
                worst(b).total_cmp(&worst(a))
            })
        })
    }

    /// The best feasible objective after each evaluation (NaN before the
    /// first feasible one): the convergence curve.
    pub fn convergence(&self) -> Vec<f64> {
        let mut best = f64::NAN;
        self.evaluations
            .iter()
            .map(|e| {
                if e.feasible() && e.objective.is_finite() && (best.is_nan() || e.objective < best) {
                    best = e.objective;
                }
                best
            })
            .collect()
    }

    /// The feasible evaluations whose objective lies within the combined
    /// error bars of the best one (the best included): designs the
    /// numerical error cannot tell apart.
    pub fn ties(&self) -> Vec<&Evaluation> {
        let Some(best) = self.best().filter(|b| b.feasible()) else {
            return vec![];
        };
        let eb = best.error.unwrap_or(0.0);
        self.evaluations
            .iter()
            .filter(|e| e.feasible() && e.objective - best.objective <= eb + e.error.unwrap_or(0.0))
            .collect()
    }
}

/// The starts: the box's centre, then a Latin hypercube of `n − 1` points
/// drawn with `seed` (one point per stratum of each variable).
pub fn starts(bounds: &[(f64, f64)], n: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut out = vec![bounds.iter().map(|(lo, hi)| 0.5 * (lo + hi)).collect::<Vec<f64>>()];
    let m = n.saturating_sub(1);
    if m == 0 {
        return out;
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut strata: Vec<Vec<usize>> = Vec::with_capacity(bounds.len());
    for _ in bounds {
        let mut s: Vec<usize> = (0..m).collect();
        // Fisher-Yates with the seeded generator
        for i in (1..m).rev() {
            let j = rng.random_range(0..=i);
            s.swap(i, j);
        }
        strata.push(s);
    }
    for k in 0..m {
        out.push(
            bounds
                .iter()
                .enumerate()
                .map(|(d, (lo, hi))| {
                    let u: f64 = rng.random();
                    lo + (hi - lo) * (strata[d][k] as f64 + u) / m as f64
                })
                .collect(),
        );
    }
    out
}

/// A constraint's margin as COBYLA calls it.
type Margin<'a> = dyn Fn(&[f64], &mut ()) -> f64 + 'a;

/// Minimises `f` over the problem's box subject to its margins ≥ 0, with
/// COBYLA from each start in turn, within the budget of evaluations. A
/// point evaluated before (to the bit) is served from the trace and not
/// counted again.
pub fn minimize(problem: &Problem, f: &mut dyn FnMut(&[f64]) -> Value) -> Trace {
    let trace = RefCell::new(Trace::default());
    let f = RefCell::new(f);
    let n_starts = problem.starts.max(1);
    let per_start = (problem.budget / n_starts).max(problem.bounds.len() + 2);
    for (s, x0) in starts(&problem.bounds, n_starts, problem.seed).into_iter().enumerate() {
        let used = trace.borrow().evaluations.len();
        if used >= problem.budget {
            break;
        }
        let allowed = per_start.min(problem.budget - used);
        let counted = RefCell::new(0usize);
        // the value at x, evaluated once (the objective and every constraint read the same run)
        let value = |x: &[f64]| -> Option<Value> {
            let x: Vec<f64> = x
                .iter()
                .zip(&problem.bounds)
                .map(|(v, (lo, hi))| v.clamp(*lo, *hi))
                .collect();
            if let Some(e) = trace.borrow().evaluations.iter().find(|e| e.x == x) {
                return Some(Value {
                    objective: e.objective,
                    error: e.error,
                    margins: e.margins.clone(),
                });
            }
            if *counted.borrow() >= allowed {
                return None;
            }
            *counted.borrow_mut() += 1;
            let v = (f.borrow_mut())(&x);
            trace.borrow_mut().evaluations.push(Evaluation {
                x,
                objective: v.objective,
                error: v.error,
                margins: v.margins.clone(),
                start: s,
            });
            Some(v)
        };
        // beyond the budget the search sees a flat, infeasible landscape and stops on its evaluation limit
        let objective = |x: &[f64], _: &mut ()| value(x).map_or(f64::INFINITY, |v| finite(v.objective));
        let margins: Vec<Box<Margin<'_>>> = (0..problem.constraints)
            .map(|k| {
                let value = &value;
                Box::new(move |x: &[f64], _: &mut ()| value(x).map_or(-1.0, |v| finite_margin(v.margins[k])))
                    as Box<Margin<'_>>
            })
            .collect();
        let cons: Vec<&Margin<'_>> = margins.iter().map(|c| c.as_ref()).collect();
        let rho: Vec<f64> = problem.bounds.iter().map(|(lo, hi)| 0.25 * (hi - lo)).collect();
        let tols = cobyla::StopTols {
            xtol_abs: problem.bounds.iter().map(|(lo, hi)| 1e-3 * (hi - lo)).collect(),
            ..cobyla::StopTols::default()
        };
        // the status says why a start ended; the trace holds everything it found
        let _ = cobyla::minimize(
            objective,
            &x0,
            &problem.bounds,
            &cons,
            (),
            allowed,
            cobyla::RhoBeg::Set(rho),
            Some(tols),
        );
    }
    trace.into_inner()
}

/// A failed evaluation (NaN) reads as the worst objective.
fn finite(v: f64) -> f64 {
    if v.is_finite() {
        v
    } else {
        f64::MAX
    }
}

/// A failed constraint (NaN) reads as violated.
fn finite_margin(v: f64) -> f64 {
    if v.is_finite() {
        v
    } else {
        -1.0
    }
}

/// One evaluated design as the study and its report read it back from the
/// runs: its variant, its variables, the objective (m/s²) with its error
/// bar, and each constraint's value and margin.
#[derive(Debug, Clone, PartialEq)]
pub struct Design {
    pub variant: String,
    pub x: Vec<f64>,
    pub value: Value,
    /// Each constraint's value (ratio, Hz, mm, kg), worst over the runs.
    pub constraint_values: Vec<f64>,
}

/// The variant name of the `k`-th design of `concept`.
pub fn design_name(concept: &str, k: usize) -> String {
    format!("{concept}#{k}")
}

/// The objective's metric of one run, m/s².
fn metric_of(m: Metric, r: &RunResult) -> Option<(f64, Option<f64>)> {
    let c = r.computed()?;
    let (v, err_pct) = match m {
        Metric::AHv => (
            c.metrics.a_hv,
            c.errors.as_ref().and_then(|e| e.a_hv.map(|x| x.err_pct)),
        ),
        Metric::WhRmsX | Metric::WhRmsY | Metric::WhRmsZ => {
            let k = match m {
                Metric::WhRmsX => 0,
                Metric::WhRmsY => 1,
                _ => 2,
            };
            (
                c.metrics.wh_rms.to_array()[k],
                c.errors.as_ref().and_then(|e| e.wh_rms[k].map(|x| x.err_pct)),
            )
        }
    };
    Some((v, err_pct.map(|p| (p / 100.0 * v).abs())))
}

/// Mass a design adds to the tool, kg: the axial absorber (an isolated
/// handle's mass is taken out of the tool's, `mitigation.handle_mass_kg`,
/// so it adds none).
fn added_mass_kg(p: &Params) -> f64 {
    p.mitigation.axial_absorber_mass_kg
}

/// A design's objective and constraint margins from its runs and the
/// baseline's (matched by form and hand). A failed run makes the design's
/// objective NaN (the search reads it as the worst).
pub fn design_value(
    opt: &Optimize,
    runs: &[(&RunSpec, &RunResult)],
    base: &[(&RunSpec, &RunResult)],
) -> (Value, Vec<f64>) {
    let base_of = |s: &RunSpec| base.iter().find(|(b, _)| b.form == s.form && b.hand == s.hand);
    // the objective: over each form's operators, then the worst form
    let mut forms: Vec<&str> = vec![];
    for (s, _) in runs {
        if !forms.contains(&s.form.as_str()) {
            forms.push(&s.form);
        }
    }
    let mut objective = f64::NEG_INFINITY;
    let mut error: Option<f64> = None;
    let mut failed = runs.is_empty();
    for f in &forms {
        let vals: Vec<Option<(f64, Option<f64>)>> = runs
            .iter()
            .filter(|(s, _)| s.form == *f)
            .map(|(_, r)| metric_of(opt.objective.metric, r))
            .collect();
        if vals.iter().any(Option::is_none) {
            failed = true;
            continue;
        }
        let vals: Vec<(f64, Option<f64>)> = vals.into_iter().flatten().collect();
        let (v, e) = match opt.objective.over {
            Over::Mean => {
                let n = vals.len() as f64;
                let errs: Option<Vec<f64>> = vals.iter().map(|x| x.1).collect();
                (
                    vals.iter().map(|x| x.0).sum::<f64>() / n,
                    errs.map(|e| e.iter().sum::<f64>() / n),
                )
            }
            Over::Worst => vals
                .iter()
                .copied()
                .max_by(|a, b| a.0.total_cmp(&b.0))
                .unwrap_or((f64::NAN, None)),
        };
        if v > objective {
            objective = v;
            error = e;
        }
    }
    if failed {
        objective = f64::NAN;
    }
    let ratio = |a: Option<f64>, b: Option<f64>| match (a, b) {
        (Some(a), Some(b)) if b > 0.0 => a / b,
        _ => 0.0,
    };
    let mut values = vec![];
    let mut margins = vec![];
    for c in &opt.constraints {
        let fold_min = |it: &mut dyn Iterator<Item = f64>| it.fold(f64::INFINITY, f64::min);
        let (value, margin) = match *c {
            Constraint::TighteningRatio(lim) | Constraint::PeakTorqueRatio(lim) => {
                let energy = matches!(c, Constraint::TighteningRatio(_));
                let v = fold_min(&mut runs.iter().map(|(s, r)| {
                    let pick = |r: &RunResult| {
                        r.tightening()
                            .and_then(|t| if energy { t.energy_per_blow_j } else { t.peak_torque_nm })
                    };
                    ratio(pick(r), base_of(s).and_then(|(_, b)| pick(b)))
                }));
                (v, v - lim)
            }
            Constraint::BlowRateHz(lim) => {
                let v = fold_min(&mut runs.iter().map(|(_, r)| r.tightening().map_or(0.0, |t| t.blow_rate_hz)));
                (v, v - lim)
            }
            Constraint::IsolatorTravelMm(lim) => {
                let v = runs
                    .iter()
                    .map(|(_, r)| {
                        r.computed()
                            .map_or(f64::INFINITY, |c| c.summary.isolator_travel_mm.unwrap_or(0.0))
                    })
                    .fold(0.0f64, f64::max);
                (v, lim - v)
            }
            Constraint::AddedMassKg(lim) => {
                let v = runs
                    .iter()
                    .map(|(s, _)| added_mass_kg(&s.params) - base_of(s).map_or(0.0, |(b, _)| added_mass_kg(&b.params)))
                    .fold(0.0f64, f64::max);
                (v, lim - v)
            }
        };
        values.push(value);
        margins.push(margin);
    }
    (
        Value {
            objective,
            error,
            margins,
        },
        values,
    )
}

/// The baseline's objective (and constraint values) as a design's are
/// computed: the reference a designer compares the best design with.
pub fn baseline_value(plan: &Plan, opt: &Optimize, results: &[RunResult]) -> (Value, Vec<f64>) {
    let base: Vec<(&RunSpec, &RunResult)> = paired(plan, results)
        .into_iter()
        .filter(|(s, _)| s.variant == BASELINE)
        .collect();
    design_value(opt, &base, &base)
}

/// The plan's runs paired with their results (matched by run index).
fn paired<'a>(plan: &'a Plan, results: &'a [RunResult]) -> Vec<(&'a RunSpec, &'a RunResult)> {
    let by_index: std::collections::HashMap<usize, &RunResult> = results.iter().map(|r| (r.index, r)).collect();
    plan.runs
        .iter()
        .filter_map(|s| by_index.get(&s.index).map(|r| (s, *r)))
        .collect()
}

/// Every evaluated design of an optimisation's runs, in the order the
/// search made them (the trace, read back from the runs).
pub fn designs(plan: &Plan, opt: &Optimize, results: &[RunResult]) -> Vec<Design> {
    let paired = paired(plan, results);
    let base: Vec<(&RunSpec, &RunResult)> = paired.iter().copied().filter(|(s, _)| s.variant == BASELINE).collect();
    plan.variants
        .iter()
        .filter(|v| v.name != BASELINE && v.concept == opt.concept)
        .map(|v| {
            let runs: Vec<(&RunSpec, &RunResult)> =
                paired.iter().copied().filter(|(s, _)| s.variant == v.name).collect();
            let (value, constraint_values) = design_value(opt, &runs, &base);
            Design {
                variant: v.name.clone(),
                x: v.swept.iter().map(|(_, x)| *x).collect(),
                value,
                constraint_values,
            }
        })
        .collect()
}

/// The search of a study's optimisation: the baseline's runs, then
/// COBYLA over the concept's variables, each design run for every operator
/// of every form through `execute` (in parallel, with the cache). Returns
/// the runs made, for the report.
pub fn search(plan: &Plan, opt: &Optimize, execute: &mut Executor) -> Result<Searched, StudyError> {
    let per_design = crate::study::expand::optimize::check(plan, opt)?;
    let mut stats = ExecStats::default();
    let mut runs: Vec<RunSpec> = plan.runs.iter().filter(|r| r.variant == BASELINE).cloned().collect();
    for (k, r) in runs.iter_mut().enumerate() {
        r.index = k;
    }
    let (mut results, st) = execute(&runs);
    stats += st;
    // the baseline's runs with their results (in the order run), the reference of every design
    let base_pairs: Vec<(RunSpec, RunResult)> = runs.iter().cloned().zip(results.iter().cloned()).collect();
    let first = plan
        .runs
        .iter()
        .find(|r| r.concept == opt.concept)
        .map(|r| r.variant.clone())
        .unwrap_or_default();
    // (the check has refused a concept with a sweep: its one variant's runs are one design's)
    let template: Vec<RunSpec> = plan.runs.iter().filter(|r| r.variant == first).cloned().collect();
    let mut variants: Vec<VariantInfo> = plan.variants.iter().filter(|v| v.name == BASELINE).cloned().collect();
    let paths: Vec<ParamPath> = opt.variables.iter().map(|v| v.path.clone()).collect();
    let mut failure: Option<StudyError> = None;
    let problem = Problem {
        bounds: opt.variables.iter().map(|v| (v.low, v.high)).collect(),
        constraints: opt.constraints.len(),
        budget: opt.budget_runs / per_design,
        seed: opt.seed,
        starts: opt.starts,
    };
    let mut evaluate = |x: &[f64]| -> Value {
        let k = variants.len();
        let name = design_name(&opt.concept, k);
        let swept: Point = paths.iter().cloned().zip(x.iter().copied()).collect();
        let mut specs = vec![];
        let mut invalid = false;
        for t in &template {
            let mut p = t.params.clone();
            let set: Result<(), _> = swept.iter().try_for_each(|(path, v)| p.set(path.as_str(), *v));
            if let Err(e) = set.and_then(|_| p.validate()) {
                failure.get_or_insert(StudyError::Usage(format!("optimize: design {name}: {e}")));
                invalid = true;
            }
            specs.push(RunSpec {
                index: runs.len() + specs.len(),
                variant: name.clone(),
                concept: opt.concept.clone(),
                swept: swept.clone(),
                params: p,
                paths: false,
                ..t.clone()
            });
        }
        // hardware the parameters forbid is not run: the search sees it as infeasible and the study fails after
        if invalid {
            return Value {
                objective: f64::NAN,
                error: None,
                margins: vec![-1.0; opt.constraints.len()],
            };
        }
        let (res, st) = execute(&specs);
        stats += st;
        variants.push(VariantInfo {
            name: name.clone(),
            concept: opt.concept.clone(),
            description: format!("design {k} of the optimisation"),
            swept,
            reference: BASELINE.into(),
        });
        let base: Vec<(&RunSpec, &RunResult)> = base_pairs.iter().map(|(s, r)| (s, r)).collect();
        let mine: Vec<(&RunSpec, &RunResult)> = specs.iter().zip(&res).collect();
        let (value, _) = design_value(opt, &mine, &base);
        runs.extend(specs);
        results.extend(res);
        value
    };
    minimize(&problem, &mut evaluate);
    if let Some(e) = failure {
        return Err(e);
    }
    Ok(Searched {
        variants,
        runs,
        results,
        stats,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Branin-Hoo on x1 ∈ [−5, 10], x2 ∈ [0, 15]: global minimum
    /// 0.397887 at (−π, 12.275), (π, 2.275) and (9.42478, 2.475).
    fn branin(x: &[f64]) -> f64 {
        let (a, b, c) = (
            1.0,
            5.1 / (4.0 * std::f64::consts::PI.powi(2)),
            5.0 / std::f64::consts::PI,
        );
        let (r, s, t) = (6.0, 10.0, 1.0 / (8.0 * std::f64::consts::PI));
        a * (x[1] - b * x[0] * x[0] + c * x[0] - r).powi(2) + s * (1.0 - t) * x[0].cos() + s
    }

    #[test]
    fn branin_reaches_its_global_minimum() {
        let problem = Problem {
            bounds: vec![(-5.0, 10.0), (0.0, 15.0)],
            constraints: 0,
            budget: 150,
            seed: 7,
            starts: 5,
        };
        let mut n = 0;
        let trace = minimize(&problem, &mut |x| {
            n += 1;
            Value {
                objective: branin(x),
                error: None,
                margins: vec![],
            }
        });
        let best = trace.best().unwrap();
        assert!(trace.evaluations.len() <= 150 && n == trace.evaluations.len());
        assert!((best.objective - 0.397887).abs() < 1e-3, "{best:?}");
        let minima = [
            (-std::f64::consts::PI, 12.275),
            (std::f64::consts::PI, 2.275),
            (9.42478, 2.475),
        ];
        assert!(
            minima
                .iter()
                .any(|m| (best.x[0] - m.0).abs() < 0.02 && (best.x[1] - m.1).abs() < 0.05),
            "{best:?}"
        );
        // the convergence curve never rises
        let c = trace.convergence();
        assert!(c.windows(2).all(|w| w[0].is_nan() || w[1] <= w[0]));
    }

    #[test]
    fn a_constrained_problem_finds_its_known_optimum_on_the_active_constraint() {
        // min (x − 2)² + (y − 1)² subject to x + y ≤ 2 and x ≥ 0.2: optimum (1.5, 0.5), f = 0.5,
        // the first constraint active, the second inactive
        let problem = Problem {
            bounds: vec![(0.0, 3.0), (0.0, 3.0)],
            constraints: 2,
            budget: 120,
            seed: 1,
            starts: 2,
        };
        let trace = minimize(&problem, &mut |x| Value {
            objective: (x[0] - 2.0).powi(2) + (x[1] - 1.0).powi(2),
            error: None,
            margins: vec![2.0 - x[0] - x[1], x[0] - 0.2],
        });
        let best = trace.best().unwrap();
        assert!(best.feasible());
        assert!(
            (best.x[0] - 1.5).abs() < 1e-2 && (best.x[1] - 0.5).abs() < 1e-2,
            "{best:?}"
        );
        assert!((best.objective - 0.5).abs() < 1e-2, "{best:?}");
        assert!(best.margins[0].abs() < 1e-2 && best.margins[1] > 1.0, "{best:?}");
    }

    #[test]
    fn the_same_seed_gives_the_same_trace_and_the_budget_holds() {
        let problem = Problem {
            bounds: vec![(-5.0, 10.0), (0.0, 15.0)],
            constraints: 0,
            budget: 40,
            seed: 3,
            starts: 4,
        };
        let run = || {
            minimize(&problem, &mut |x| Value {
                objective: branin(x),
                error: None,
                margins: vec![],
            })
        };
        let (a, b) = (run(), run());
        assert_eq!(a.evaluations, b.evaluations);
        assert!(a.evaluations.len() <= 40);
        let other = minimize(
            &Problem {
                seed: 4,
                ..problem.clone()
            },
            &mut |x| Value {
                objective: branin(x),
                error: None,
                margins: vec![],
            },
        );
        assert_ne!(a.evaluations, other.evaluations);
    }

    #[test]
    fn designs_within_the_error_bar_of_the_best_are_ties() {
        let e = |x: f64, objective: f64, error: f64, margin: f64| Evaluation {
            x: vec![x],
            objective,
            error: Some(error),
            margins: vec![margin],
            start: 0,
        };
        let trace = Trace {
            evaluations: vec![
                e(0.0, 10.0, 1.0, 1.0),
                e(1.0, 8.0, 0.5, 1.0),
                e(2.0, 9.0, 0.6, 1.0),
                e(3.0, 5.0, 0.1, -1.0),
            ],
        };
        // the infeasible 5.0 is not the best; 9.0 lies within 0.5 + 0.6 of 8.0, 10.0 does not
        assert_eq!(trace.best().unwrap().x, vec![1.0]);
        let ties: Vec<f64> = trace.ties().iter().map(|e| e.x[0]).collect();
        assert_eq!(ties, vec![1.0, 2.0]);
        assert_eq!(trace.convergence(), vec![10.0, 8.0, 8.0, 8.0]);
    }

    #[test]
    fn starts_cover_each_stratum_once() {
        let s = starts(&[(0.0, 1.0), (10.0, 20.0)], 6, 9);
        assert_eq!(s.len(), 6);
        assert_eq!(s[0], vec![0.5, 15.0]);
        for d in 0..2 {
            let (lo, hi) = [(0.0, 1.0), (10.0, 20.0)][d];
            let mut strata: Vec<usize> = s[1..]
                .iter()
                .map(|p| ((p[d] - lo) / (hi - lo) * 5.0) as usize)
                .collect();
            strata.sort();
            assert_eq!(strata, vec![0, 1, 2, 3, 4]);
        }
    }
}
