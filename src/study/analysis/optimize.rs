//! Design optimisation of a study's concept: each design (a point of the
//! concept's variables) is run for every operator of every form, its
//! objective and constraint margins are read from those runs against the
//! baseline's, and [`minimize`] (COBYLA) chooses the next design. The
//! search returns every run it made, for the report.

use crate::params::{ParamPath, Params};
use crate::study::analysis::calibrate::{Executor, Searched};
use crate::study::analysis::global::{minimize_global, recommend, recommend_with, to_unit, Surrogates};
use crate::study::analysis::minimize::{best_of, minimize, Evaluation, Problem, Value};
use crate::study::expand::optimize::{Constraint, Method, Metric, Optimize, Over};
use crate::study::expand::{Plan, Point, RunSpec, VariantInfo, BASELINE};
use crate::study::run::result::{ExecStats, RunResult};
use crate::study::StudyError;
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
    /// Each run's blow regime (its form, its hand, the regime), in run order.
    pub regimes: Vec<(String, String, Regime)>,
}

/// The period of a run's blow pattern in blows, read from its spectrum. A blow train that repeats every blow has its
/// spectral lines at whole orders of the blow rate; one that alternates
/// (a strong blow, a weak one: period doubling, the first step of the
/// chaotic train) has lines at half orders too.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Period {
    /// The dominant lines at whole orders only: every blow alike.
    EveryBlow,
    /// A dominant line at a half order: the pattern repeats every second blow.
    EverySecondBlow,
    /// A dominant line at neither: no period of one or two blows.
    Irregular,
}

/// How close to a whole or half order a line must lie to count as one, orders.
const ORDER_TOLERANCE: f64 = 0.08;
/// The dominant lines per axis the regime reads.
const REGIME_LINES: usize = 3;

impl Period {
    /// The period of a run (`None` when it failed or made no blows).
    pub fn of(r: &RunResult) -> Option<Period> {
        let c = r.computed()?;
        let rate = r.tightening()?.blow_rate_hz;
        if rate.is_nan() || rate <= 0.0 {
            return None;
        }
        let p = &c.metrics.peaks_hz;
        let orders: Vec<f64> = [&p.x, &p.y, &p.z]
            .iter()
            .flat_map(|axis| axis.iter().take(REGIME_LINES))
            .map(|hz| hz / rate)
            .filter(|o| *o >= 0.5)
            .collect();
        // no line recorded at half an order or above: the period is not known
        (!orders.is_empty()).then(|| Self::of_orders(&orders))
    }

    /// The period of a spectrum's dominant lines, in orders of the blow rate.
    pub fn of_orders(orders: &[f64]) -> Period {
        let near = |o: f64, step: f64| ((o / step).round() * step - o).abs() <= ORDER_TOLERANCE;
        if orders.iter().any(|o| !near(*o, 1.0) && near(*o, 0.5)) {
            Period::EverySecondBlow
        } else if orders.iter().all(|o| near(*o, 1.0)) {
            Period::EveryBlow
        } else {
            Period::Irregular
        }
    }

    /// The period as the report and `optimization.csv` write it.
    pub fn label(self) -> &'static str {
        match self {
            Period::EveryBlow => "every blow",
            Period::EverySecondBlow => "every second blow",
            Period::Irregular => "irregular",
        }
    }
}

/// How often the blow regime changed between neighbouring designs: the
/// designs at which some operator is in another regime than at the design
/// nearest to it (distance in the box scaled to a unit cube), and the
/// designs compared (those with a regime for every run). A regime change is
/// what makes the objective jump.
pub fn regime_changes(opt: &Optimize, designs: &[Design]) -> (usize, usize) {
    let bounds = search_problem(opt, 1).bounds;
    let unit = |d: &Design| to_unit(&d.x, &bounds);
    let full: Vec<&Design> = designs
        .iter()
        .filter(|d| !d.regimes.is_empty() && d.value.objective.is_finite())
        .collect();
    let mut changed = 0;
    for (i, d) in full.iter().enumerate() {
        let u = unit(d);
        let nearest = full
            .iter()
            .enumerate()
            .filter(|(j, _)| *j != i)
            .map(|(_, e)| {
                let dist: f64 = unit(e).iter().zip(&u).map(|(a, b)| (a - b).powi(2)).sum();
                (dist, *e)
            })
            .min_by(|a, b| a.0.total_cmp(&b.0));
        if let Some((_, e)) = nearest {
            let differs = d.regimes.iter().any(|(f, h, g)| {
                e.regimes
                    .iter()
                    .find(|(f2, h2, _)| f2 == f && h2 == h)
                    .is_some_and(|(_, _, g2)| g2.differs(g))
            });
            changed += usize::from(differs);
        }
    }
    (changed, if full.len() > 1 { full.len() } else { 0 })
}

/// A blow keeps its full energy when it delivers at least this share of
/// the baseline's (same operator and form): the mount then takes no part in
/// the blow (the design's other regime delivers about 0.75 of it).
pub const FULL_BLOW_RATIO: f64 = 0.9;

/// The blow regime a run is in: the period of its blow pattern and whether
/// its blows keep the baseline's energy. An operator whose regime changes
/// between neighbouring designs makes the objective jump (a full blow
/// brings the baseline's vibration back).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Regime {
    pub period: Period,
    /// Energy per blow against the baseline's of the same operator and form.
    pub energy_ratio: Option<f64>,
}

impl Regime {
    /// The regime of run `r` against its baseline run `base`.
    pub fn of(r: &RunResult, base: Option<&RunResult>) -> Option<Regime> {
        let energy = |r: &RunResult| r.tightening().and_then(|t| t.energy_per_blow_j);
        Some(Regime {
            period: Period::of(r)?,
            energy_ratio: match (energy(r), base.and_then(energy)) {
                (Some(a), Some(b)) if b > 0.0 => Some(a / b),
                _ => None,
            },
        })
    }

    /// Whether the blows keep their full energy (`None`: not known).
    pub fn full_blow(&self) -> Option<bool> {
        self.energy_ratio.map(|e| e >= FULL_BLOW_RATIO)
    }

    /// Whether two runs are in different regimes.
    pub fn differs(&self, other: &Regime) -> bool {
        self.period != other.period || self.full_blow() != other.full_blow()
    }

    /// The regime as the report and `optimization.csv` write it.
    pub fn label(&self) -> String {
        match self.energy_ratio {
            Some(e) => format!(
                "{}, {} blow (energy ×{:.2})",
                self.period.label(),
                if e >= FULL_BLOW_RATIO { "full" } else { "softened" },
                e
            ),
            None => self.period.label().to_string(),
        }
    }
}

impl Design {
    /// The design as the search saw it (its trace's evaluation).
    pub fn evaluation(&self) -> Evaluation {
        Evaluation {
            x: self.x.clone(),
            objective: self.value.objective,
            error: self.value.error,
            noise_sd: self.value.noise_sd,
            margins: self.value.margins.clone(),
            start: 0,
        }
    }
}

/// The variant name of the `k`-th design of `concept`.
pub fn design_name(concept: &str, k: usize) -> String {
    format!("{concept}#{k}")
}

/// A value, its 95 % error bar and its standard uncertainty.
type Metered = (f64, Option<f64>, Option<f64>);

/// The objective's metric of one run, m/s², with its 95 % error bar and
/// its standard uncertainty.
fn metric_of(m: Metric, r: &RunResult) -> Option<Metered> {
    let c = r.computed()?;
    let k = match m {
        Metric::AHv | Metric::AHdPlusK => crate::study::analysis::changes::A_HV,
        Metric::WhRmsX => 0,
        Metric::WhRmsY => 1,
        Metric::WhRmsZ => 2,
    };
    let v = if k == crate::study::analysis::changes::A_HV {
        c.metrics.a_hv
    } else {
        c.metrics.wh_rms.to_array()[k]
    };
    // replicated: the value's 95 % half-width over its replicas (its step bias where checked), and its u
    if let Some(rep) = &c.replicas {
        let i = crate::study::analysis::changes::value_of(rep, k).map(|(i, _)| i);
        return Some((v, i.map(|i| i.half_width()), i.map(|i| i.u)));
    }
    // the older estimate: its bar read at about 95 %, so about two standard uncertainties
    let err_pct = c.errors.as_ref().and_then(|e| {
        if k == crate::study::analysis::changes::A_HV {
            e.a_hv.map(|x| x.err_pct)
        } else {
            e.wh_rms[k].map(|x| x.err_pct)
        }
    });
    let half = err_pct.map(|p| (p / 100.0 * v).abs());
    Some((v, half, half.map(|h| h / 2.0)))
}

/// The largest of values with error bars, and its error bar: how far the
/// largest can lie above it, max(v_i + e_i) − max v_i (the largest value's
/// own bar when it also has the largest upper end; wider when another
/// value, within its bar, could be the largest). NaN for no values; no bar
/// when a value has none.
pub fn worst_of(vals: &[(f64, Option<f64>)]) -> (f64, Option<f64>) {
    let top = vals.iter().map(|v| v.0).fold(f64::NAN, f64::max);
    let upper: Option<Vec<f64>> = vals.iter().map(|v| v.1.map(|e| v.0 + e)).collect();
    let error = upper
        .filter(|u| !u.is_empty())
        .map(|u| u.iter().copied().fold(f64::NEG_INFINITY, f64::max) - top);
    (top, error)
}

/// The largest of values and the uncertainty of that one (`None` when it
/// has none, NaN for no values).
fn top_of(vals: &[(f64, Option<f64>)]) -> (f64, Option<f64>) {
    vals.iter()
        .copied()
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .unwrap_or((f64::NAN, None))
}

/// a_hd + K of the operators' a_hv values (one run each, m/s²) as a type
/// test declares them ([`crate::declaration::declare`] with its default
/// rule: K = 1.65·s_R), NaN when it cannot be declared (fewer than two
/// operators, a value not positive). Its error bar, when every value has
/// one: a bound on the change of a_hd + K when each value moves by δ_i,
/// |δ_i| ≤ e_i. The mean moves by m = mean(δ), the standard deviation (a
/// norm of the deviations from the mean over √(n − 1)) by at most
/// |δ − m|/√(n − 1), and |δ − m|² = |δ|² − n·m² ≤ |e|² − n·m²; so the change
/// is at most m + c·√(|e|² − n·m²)/√(n − 1) ≤ |e|·√(1/n + c²/(n − 1))
/// (Cauchy–Schwarz), c = 1.65, and also at most mean(e) + c·|e|/√(n − 1)
/// (the terms apart); the smaller of the two.
pub fn declared(vals: &[(f64, Option<f64>)]) -> (f64, Option<f64>) {
    let rule = crate::declaration::Rule::default();
    let series: Vec<(String, Vec<f64>)> = vals
        .iter()
        .enumerate()
        .map(|(k, v)| (k.to_string(), vec![v.0]))
        .collect();
    let Some(d) = crate::declaration::declare(&series, &rule) else {
        return (f64::NAN, None);
    };
    let n = vals.len() as f64;
    let errors: Option<Vec<f64>> = vals.iter().map(|v| v.1).collect();
    let c = rule.coverage;
    let bound = errors.map(|e| {
        let norm = e.iter().map(|x| x * x).sum::<f64>().sqrt();
        let joint = norm * (1.0 / n + c * c / (n - 1.0)).sqrt();
        let apart = e.iter().sum::<f64>() / n + c * norm / (n - 1.0).sqrt();
        joint.min(apart)
    });
    (d.a_hd_ms2 + d.k_ms2, bound)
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
    // the objective: over each form's operators, then the worst form
    let mut forms: Vec<&str> = vec![];
    for (s, _) in runs {
        if !forms.contains(&s.form.as_str()) {
            forms.push(&s.form);
        }
    }
    let mut failed = runs.is_empty();
    // each form's value with its error bar, and with its standard uncertainty (the same combination of either)
    let mut per_form: Vec<(f64, Option<f64>)> = vec![];
    let mut per_form_sd: Vec<(f64, Option<f64>)> = vec![];
    // the operators' values combined with their 95 % bars (`sd` false) or their standard uncertainties
    // (`sd`: the top operator's for the worst, √Σu²/n for the mean; a_hd + K's bound either way)
    let combine = |vals: &[(f64, Option<f64>)], sd: bool| match opt.objective.over {
        _ if opt.objective.metric == Metric::AHdPlusK => declared(vals),
        Over::Mean => {
            let n = vals.len() as f64;
            let errs: Option<Vec<f64>> = vals.iter().map(|x| x.1).collect();
            let spread = |e: Vec<f64>| {
                if sd {
                    e.iter().map(|v| v * v).sum::<f64>().sqrt() / n
                } else {
                    e.iter().sum::<f64>() / n
                }
            };
            (vals.iter().map(|x| x.0).sum::<f64>() / n, errs.map(spread))
        }
        Over::Worst if sd => top_of(vals),
        Over::Worst => worst_of(vals),
    };
    for f in &forms {
        let vals: Vec<Option<Metered>> = runs
            .iter()
            .filter(|(s, _)| s.form == *f)
            .map(|(_, r)| metric_of(opt.objective.metric, r))
            .collect();
        if vals.iter().any(Option::is_none) {
            failed = true;
            continue;
        }
        let vals: Vec<Metered> = vals.into_iter().flatten().collect();
        let (v, e) = combine(&vals.iter().map(|x| (x.0, x.1)).collect::<Vec<_>>(), false);
        let (_, u) = combine(&vals.iter().map(|x| (x.0, x.2)).collect::<Vec<_>>(), true);
        failed |= v.is_nan();
        per_form.push((v, e));
        per_form_sd.push((v, u));
    }
    let (mut objective, error) = worst_of(&per_form);
    let (_, noise_sd) = top_of(&per_form_sd);
    if failed {
        objective = f64::NAN;
    }
    let (values, margins) = constraint_values(&opt.constraints, runs, base).into_iter().unzip();
    (
        Value {
            objective,
            error,
            noise_sd,
            margins,
        },
        values,
    )
}

/// Each constraint's value over `runs` (the worst operator's, in every
/// form) and its margin (negative: broken), each run against the `base` run
/// of the same form and hand: the optimiser's feasibility and the Answer's
/// design check.
pub fn constraint_values(
    constraints: &[Constraint],
    runs: &[(&RunSpec, &RunResult)],
    base: &[(&RunSpec, &RunResult)],
) -> Vec<(f64, f64)> {
    let base_of = |s: &RunSpec| base_of(base, s);
    let ratio = |a: Option<f64>, b: Option<f64>| match (a, b) {
        (Some(a), Some(b)) if b > 0.0 => a / b,
        _ => 0.0,
    };
    let mut out = vec![];
    for c in constraints {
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
        out.push((value, margin));
    }
    out
}

/// The baseline run of the same form and hand as `s`.
fn base_of<'a>(base: &[(&'a RunSpec, &'a RunResult)], s: &RunSpec) -> Option<(&'a RunSpec, &'a RunResult)> {
    base.iter().copied().find(|(b, _)| b.form == s.form && b.hand == s.hand)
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
pub fn paired<'a>(plan: &'a Plan, results: &'a [RunResult]) -> Vec<(&'a RunSpec, &'a RunResult)> {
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
                regimes: runs
                    .iter()
                    .filter_map(|(s, r)| {
                        Regime::of(r, base_of(&base, s).map(|(_, b)| b)).map(|g| (s.form.clone(), s.hand.clone(), g))
                    })
                    .collect(),
            }
        })
        .collect()
}

/// The search of a study's optimisation: the baseline's runs, then
/// COBYLA over the concept's variables, each design run for every operator
/// of every form through `execute` (in parallel, with the cache), each
/// design `per_design` runs (as [`crate::study::expand::optimize::check`],
/// which the caller has run, returns it). With
/// `rerun` (a study without an error estimate), the best design's runs and
/// the baseline's are run again through it, with the error estimate, and
/// their results replace the first ones (the same values, now with their
/// error bars). Returns the runs made, for the report.
pub fn search(
    plan: &Plan,
    opt: &Optimize,
    per_design: usize,
    execute: &mut Executor,
    rerun: Option<&mut Executor>,
) -> Result<Searched, StudyError> {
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
    let problem = search_problem(opt, per_design);
    // a batch of designs: their runs made together (in parallel, with the cache), each design's value read back
    let mut evaluate = |xs: &[Vec<f64>]| -> Vec<Value> {
        let mut batch: Vec<(usize, Vec<RunSpec>)> = vec![];
        let mut values: Vec<Option<Value>> = vec![];
        let mut next_index = runs.len();
        for x in xs {
            let k = variants.len();
            let name = design_name(&opt.concept, k);
            let swept: Point = paths.iter().cloned().zip(x.iter().copied()).collect();
            let (specs, invalid) = design_runs(opt, &template, &swept, &name, next_index);
            // hardware the parameters forbid is not run: the search sees it as infeasible and the study fails after
            if let Some(e) = invalid {
                failure.get_or_insert(e);
                values.push(Some(Value {
                    objective: f64::NAN,
                    error: None,
                    noise_sd: None,
                    margins: vec![-1.0; opt.constraints.len()],
                }));
                continue;
            }
            variants.push(VariantInfo {
                name: name.clone(),
                concept: opt.concept.clone(),
                description: format!("design {k} of the optimisation"),
                swept,
                reference: BASELINE.into(),
            });
            next_index += specs.len();
            batch.push((values.len(), specs));
            values.push(None);
        }
        let all: Vec<RunSpec> = batch.iter().flat_map(|(_, s)| s.iter().cloned()).collect();
        if !all.is_empty() {
            let (res, st) = execute(&all);
            stats += st;
            let base: Vec<(&RunSpec, &RunResult)> = base_pairs.iter().map(|(s, r)| (s, r)).collect();
            let mut at = 0;
            for (slot, specs) in &batch {
                let mine: Vec<(&RunSpec, &RunResult)> = specs.iter().zip(&res[at..at + specs.len()]).collect();
                values[*slot] = Some(design_value(opt, &mine, &base).0);
                at += specs.len();
            }
            runs.extend(all);
            results.extend(res);
        }
        values.into_iter().flatten().collect()
    };
    let trace = match opt.method {
        Method::Cobyla => minimize(&problem, &mut |x: &[f64]| {
            evaluate(&[x.to_vec()]).pop().expect("one value per design")
        }),
        Method::Global => minimize_global(&problem, &mut evaluate),
    };
    if let Some(e) = failure {
        return Err(e);
    }
    // the variants after the baseline are the trace's designs, in order (an invalid design failed above)
    let best = chosen(opt, &trace.evaluations, None).map(|k| variants[k + 1].name.clone());
    if let (Some(rerun), Some(best)) = (rerun, best) {
        let again: Vec<RunSpec> = runs
            .iter()
            .filter(|r| r.variant == BASELINE || r.variant == best)
            .cloned()
            .collect();
        let (res, st) = rerun(&again);
        stats += st;
        for r in res {
            let i = r.index;
            results[i] = r;
        }
    }
    Ok(Searched {
        variants,
        runs,
        results,
        stats,
    })
}

/// The design a search answers with, of its evaluations (in the order
/// made), feasible only: COBYLA's lowest objective; the global search's
/// lowest *predicted* objective ([`recommend`]; the lowest observed one is
/// biased low by its noise), from `fitted` when the caller has fitted the
/// surrogates to the evaluations already. The one decision the search's
/// rerun and the report read.
pub fn chosen(opt: &Optimize, evaluations: &[Evaluation], fitted: Option<&Surrogates>) -> Option<usize> {
    match opt.method {
        Method::Cobyla => best_of(evaluations).filter(|b| evaluations[*b].feasible()),
        Method::Global => {
            let problem = search_problem(opt, 1);
            match fitted {
                Some(s) => recommend_with(&problem, evaluations, s),
                None => recommend(&problem, evaluations),
            }
            .map(|(i, _, _)| i)
        }
    }
}

/// The problem the search solves: the variables' bounds, the constraints, the
/// budget in designs (`per_design` runs each), the seed and the starts.
pub fn search_problem(opt: &Optimize, per_design: usize) -> Problem {
    Problem {
        bounds: opt.variables.iter().map(|v| (v.low, v.high)).collect(),
        constraints: opt.constraints.len(),
        budget: opt.budget_runs / per_design,
        seed: opt.seed,
        starts: opt.starts,
        stop_at: None,
        first: None,
        first_step: None,
        x_tolerance: None,
        f_tolerance: 0.0,
    }
}

/// The runs of design `name` at `swept`: the template's runs (one per
/// operator of every form) with the design's values, numbered from
/// `first_index`, and the first error of a value the parameters refuse.
fn design_runs(
    opt: &Optimize,
    template: &[RunSpec],
    swept: &Point,
    name: &str,
    first_index: usize,
) -> (Vec<RunSpec>, Option<StudyError>) {
    let mut specs = vec![];
    let mut invalid = None;
    for t in template {
        let mut p = t.params.clone();
        let set: Result<(), _> = swept.iter().try_for_each(|(path, v)| p.set(path.as_str(), *v));
        if let Err(e) = set.and_then(|_| p.validate()) {
            invalid.get_or_insert(StudyError::Design {
                design: name.to_string(),
                error: e,
            });
        }
        specs.push(RunSpec {
            index: first_index + specs.len(),
            variant: name.to_string(),
            concept: opt.concept.clone(),
            swept: swept.clone(),
            params: p,
            paths: false,
            ..t.clone()
        });
    }
    (specs, invalid)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_blow_train_s_regime_is_read_from_its_orders() {
        // lines at 2 and 4 times the blow rate: every blow alike
        assert_eq!(Period::of_orders(&[2.0, 3.99, 1.02]), Period::EveryBlow);
        // a line at 3.5 (153 Hz at 43.8 Hz): every second blow
        assert_eq!(Period::of_orders(&[3.494, 4.0]), Period::EverySecondBlow);
        // a line at 2.3: neither
        assert_eq!(Period::of_orders(&[2.3, 4.0]), Period::Irregular);
        // the tolerance: 0.08 of an order
        assert_eq!(Period::of_orders(&[3.07]), Period::EveryBlow);
        assert_eq!(Period::of_orders(&[3.1]), Period::Irregular);
        // the blow's energy: full at 0.9 of the baseline's and above
        let g = |e: f64| Regime {
            period: Period::EverySecondBlow,
            energy_ratio: Some(e),
        };
        assert!(g(0.77).differs(&g(1.01)));
        assert!(!g(0.77).differs(&g(0.74)));
        assert_eq!(g(0.9).full_blow(), Some(true));
        assert_eq!(g(0.77).label(), "every second blow, softened blow (energy ×0.77)");
    }

    #[test]
    fn the_worst_of_values_with_error_bars_reaches_the_highest_upper_end() {
        // 6.0 ± 0.1 is the largest, but 5.9 ± 3 could lie up to 8.9
        let (v, e) = worst_of(&[(6.0, Some(0.1)), (5.9, Some(3.0))]);
        assert_eq!(v, 6.0);
        assert!((e.unwrap() - 2.9).abs() < 1e-12);
        assert_eq!(worst_of(&[(6.0, Some(0.5)), (5.0, Some(0.1))]), (6.0, Some(0.5)));
        assert_eq!(worst_of(&[(6.0, Some(0.5)), (5.0, None)]).1, None);
        assert!(worst_of(&[]).0.is_nan());
    }

    #[test]
    fn a_hd_plus_k_is_the_operators_mean_plus_1_65_times_their_spread() {
        // 4 and 6 m/s²: a_hd = 5, s_R = √2, K = 1.65·√2
        let (v, e) = declared(&[(4.0, Some(0.1)), (6.0, Some(0.3))]);
        assert!((v - (5.0 + 1.65 * 2f64.sqrt())).abs() < 1e-12, "{v}");
        let norm = (0.1f64.powi(2) + 0.3f64.powi(2)).sqrt();
        let want = (norm * (0.5f64 + 1.65 * 1.65).sqrt()).min(0.2 + 1.65 * norm);
        assert!((e.unwrap() - want).abs() < 1e-12, "{e:?} against {want}");
        // three operators: s_R with n − 1 = 2
        let (v, e) = declared(&[(4.0, Some(0.1)), (6.0, Some(0.1)), (8.0, Some(0.1))]);
        assert!((v - (6.0 + 1.65 * 2.0)).abs() < 1e-12, "{v}");
        let norm = 0.03f64.sqrt();
        let want = (norm * (1.0 / 3.0 + 1.65f64 * 1.65 / 2.0).sqrt()).min(0.1 + 1.65 * norm / 2f64.sqrt());
        assert!((e.unwrap() - want).abs() < 1e-12, "{e:?} against {want}");
        // the bound holds for every move of the values within their errors (the corners and inside)
        let vals = [(4.0, 0.1), (6.0, 0.3), (5.5, 0.2)];
        let (v0, e0) = declared(&vals.map(|(a, e)| (a, Some(e))));
        let e0 = e0.unwrap();
        for mask in 0..27u32 {
            let moved: Vec<(f64, Option<f64>)> = vals
                .iter()
                .enumerate()
                .map(|(k, (a, e))| {
                    let s = [-1.0, 0.0, 1.0][((mask / 3u32.pow(k as u32)) % 3) as usize];
                    (a + s * e, None)
                })
                .collect();
            let (v1, _) = declared(&moved);
            assert!((v1 - v0).abs() <= e0 + 1e-12, "{mask}: {v1} vs {v0} ± {e0}");
        }
        // the bound is reached: one value up by its error, one down, as far as 27 moves show
        let worst = (0..27u32)
            .map(|mask| {
                let moved: Vec<(f64, Option<f64>)> = vals
                    .iter()
                    .enumerate()
                    .map(|(k, (a, e))| {
                        (
                            a + [-1.0, 0.0, 1.0][((mask / 3u32.pow(k as u32)) % 3) as usize] * e,
                            None,
                        )
                    })
                    .collect();
                (declared(&moved).0 - v0).abs()
            })
            .fold(0.0, f64::max);
        assert!(worst > 0.5 * e0, "{worst} against the bound {e0}");
        // one operator declares nothing; a missing error leaves the bound out
        assert!(declared(&[(4.0, Some(0.1))]).0.is_nan());
        assert_eq!(declared(&[(4.0, Some(0.1)), (6.0, None)]).1, None);
    }
}
