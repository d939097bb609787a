//! The optimiser's wiring: a constrained, derivative-free minimisation of an
//! expensive function over a box, with Powell's COBYLA (the `cobyla` crate,
//! a pure-Rust translation of NLopt's COBYLA 2.7.1) restarted from a seeded
//! Latin hypercube of starts. Every evaluation is kept (the trace: point,
//! objective, its error bar, constraint values), points already evaluated
//! are served from the trace, and the budget counts evaluations. The
//! function evaluated here is a closure; the study layer makes it run the
//! model (a design's runs in `optimize`, a person's run in `calibrate`).
//! Pure: no I/O, no threads of its own.
//!
//! Why COBYLA: it handles inequality constraints one by one (no penalty
//! weights to tune), needs no gradients (each evaluation is a set of
//! simulations), converges in a few tens of evaluations on smooth problems
//! of a few variables, and the crate has no dependencies (the Gaussian
//! process optimiser `egobox-ego` would bring ndarray, linfa and argmin to
//! the build). It does not read the error bars: the study layer gives them
//! to the report and reports the evaluations within the best one's error
//! bar as ties.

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
    /// The objective's standard uncertainty (same unit): the noise the
    /// global search's surrogate reads (the error bar is its 95 % reach,
    /// t(df) of these with few replicas).
    pub noise_sd: Option<f64>,
    /// Each constraint's margin: ≥ 0 where the constraint holds.
    pub margins: Vec<f64>,
    /// The start (0-based) whose search made the evaluation.
    pub start: usize,
}

impl Evaluation {
    /// Whether the evaluation is a design: see [`feasible`].
    pub fn feasible(&self) -> bool {
        feasible(self.objective, &self.margins)
    }
}

/// Whether a design with this objective and these constraint margins is
/// feasible: its objective was computed (a design whose runs failed or
/// diverged, objective NaN, never is) and every constraint holds.
pub fn feasible(objective: f64, margins: &[f64]) -> bool {
    objective.is_finite() && margins.iter().all(|m| *m >= 0.0)
}

/// What the evaluated function returns at a point.
#[derive(Debug, Clone, PartialEq)]
pub struct Value {
    pub objective: f64,
    /// The objective's 95 % error bar.
    pub error: Option<f64>,
    /// The objective's standard uncertainty.
    pub noise_sd: Option<f64>,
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
    /// The search ends at the first feasible evaluation whose objective is
    /// at most this (a target reached); `None` searches the whole budget.
    pub stop_at: Option<f64>,
    /// The first start, when not the box's centre.
    pub first: Option<Vec<f64>>,
    /// COBYLA's first step per variable (its `rhobeg`); `None`: a quarter
    /// of the box.
    pub first_step: Option<Vec<f64>>,
    /// A start ends when no variable moves by more than this; `None`: a
    /// thousandth of the box.
    pub x_tolerance: Option<Vec<f64>>,
    /// A start ends when a step improves the objective by less than this
    /// (absolute); 0: never.
    pub f_tolerance: f64,
}

/// The search's result: every evaluation, in the order made.
#[derive(Debug, Clone, Default)]
pub struct Trace {
    pub evaluations: Vec<Evaluation>,
}

impl Trace {
    /// The best feasible evaluation, else the least infeasible one whose
    /// objective was computed ([`best_of`]).
    pub fn best(&self) -> Option<&Evaluation> {
        best_of(&self.evaluations).map(|i| &self.evaluations[i])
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
        match best_of(&self.evaluations).filter(|b| self.evaluations[*b].feasible()) {
            Some(b) => ties_of(&self.evaluations, b)
                .into_iter()
                .map(|i| &self.evaluations[i])
                .collect(),
            None => vec![],
        }
    }
}

/// The index of the best feasible evaluation (the lowest objective; ties
/// go to the first found), else of the least infeasible one whose
/// objective was computed; `None` when every evaluation failed.
pub fn best_of(evaluations: &[Evaluation]) -> Option<usize> {
    let computed = || (0..evaluations.len()).filter(|i| evaluations[*i].objective.is_finite());
    computed()
        .filter(|i| evaluations[*i].feasible())
        .min_by(|a, b| evaluations[*a].objective.total_cmp(&evaluations[*b].objective))
        .or_else(|| {
            // a NaN margin (a constraint that could not be computed) is the worst violation
            let worst = |i: usize| {
                evaluations[i]
                    .margins
                    .iter()
                    .fold(0.0f64, |m, v| if v.is_nan() { f64::NEG_INFINITY } else { m.min(*v) })
            };
            computed().min_by(|a, b| worst(*b).total_cmp(&worst(*a)))
        })
}

/// The feasible evaluations (indices) whose objective lies within the
/// combined error bars of evaluation `best` (itself included), at or
/// below it or above: designs the numerical error cannot tell from it.
pub fn ties_of(evaluations: &[Evaluation], best: usize) -> Vec<usize> {
    let b = &evaluations[best];
    let eb = b.error.unwrap_or(0.0);
    (0..evaluations.len())
        .filter(|i| {
            let e = &evaluations[*i];
            *i == best || (e.feasible() && (e.objective - b.objective).abs() <= eb + e.error.unwrap_or(0.0))
        })
        .collect()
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
    let reached = |e: &Evaluation| problem.stop_at.is_some_and(|t| e.feasible() && e.objective <= t);
    let mut from = starts(&problem.bounds, n_starts, problem.seed);
    if let Some(x0) = &problem.first {
        from[0] = x0.clone();
    }
    for (s, x0) in from.into_iter().enumerate() {
        let used = trace.borrow().evaluations.len();
        if used >= problem.budget || trace.borrow().evaluations.iter().any(reached) {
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
                    noise_sd: e.noise_sd,
                    margins: e.margins.clone(),
                });
            }
            // the budget spent, or the target reached: nothing more is run
            if *counted.borrow() >= allowed || trace.borrow().evaluations.last().is_some_and(reached) {
                return None;
            }
            *counted.borrow_mut() += 1;
            let v = (f.borrow_mut())(&x);
            trace.borrow_mut().evaluations.push(Evaluation {
                x,
                objective: v.objective,
                error: v.error,
                noise_sd: v.noise_sd,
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
        let rho: Vec<f64> = problem
            .first_step
            .clone()
            .unwrap_or_else(|| problem.bounds.iter().map(|(lo, hi)| 0.25 * (hi - lo)).collect());
        let tols = cobyla::StopTols {
            xtol_abs: problem
                .x_tolerance
                .clone()
                .unwrap_or_else(|| problem.bounds.iter().map(|(lo, hi)| 1e-3 * (hi - lo)).collect()),
            ftol_abs: problem.f_tolerance,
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

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A design whose runs failed (objective NaN) is never feasible and
    /// never best; with every design failed there is no best.
    #[test]
    fn a_failed_design_is_never_feasible_nor_best() {
        let e = |objective: f64, margins: Vec<f64>| Evaluation {
            x: vec![0.0],
            objective,
            error: None,
            noise_sd: None,
            margins,
            start: 0,
        };
        assert!(!e(f64::NAN, vec![]).feasible());
        assert!(!e(1.0, vec![f64::NAN]).feasible());
        assert!(e(1.0, vec![0.0]).feasible());
        let all_failed = Trace {
            evaluations: vec![e(f64::NAN, vec![]), e(f64::NAN, vec![1.0])],
        };
        assert!(all_failed.best().is_none() && all_failed.ties().is_empty());
        let some = Trace {
            evaluations: vec![e(f64::NAN, vec![]), e(3.0, vec![-1.0]), e(5.0, vec![-0.5])],
        };
        assert_eq!(
            some.best().map(|b| b.objective),
            Some(5.0),
            "the least infeasible computed one"
        );
        assert!(!some.best().unwrap().feasible());
    }

    /// Branin-Hoo on x1 ∈ [−5, 10], x2 ∈ [0, 15]: global minimum
    /// 0.397887 at (−π, 12.275), (π, 2.275) and (9.42478, 2.475).
    pub(crate) fn branin(x: &[f64]) -> f64 {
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
            stop_at: None,
            first: None,
            first_step: None,
            x_tolerance: None,
            f_tolerance: 0.0,
        };
        let mut n = 0;
        let trace = minimize(&problem, &mut |x| {
            n += 1;
            Value {
                objective: branin(x),
                error: None,
                noise_sd: None,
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
            stop_at: None,
            first: None,
            first_step: None,
            x_tolerance: None,
            f_tolerance: 0.0,
        };
        let trace = minimize(&problem, &mut |x| Value {
            objective: (x[0] - 2.0).powi(2) + (x[1] - 1.0).powi(2),
            error: None,
            noise_sd: None,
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
            stop_at: None,
            first: None,
            first_step: None,
            x_tolerance: None,
            f_tolerance: 0.0,
        };
        let run = || {
            minimize(&problem, &mut |x| Value {
                objective: branin(x),
                error: None,
                noise_sd: None,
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
                noise_sd: None,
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
            noise_sd: None,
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
