//! The global, noise-aware optimiser (`method: Global`): efficient global
//! optimisation (Jones, Schonlau & Welch 1998, J. Global Optim. 13:455)
//! with constraints (Schonlau, Welch & Jones 1998, "Global versus local
//! search in constrained optimization of computer models", IMS Lecture
//! Notes 34:11) and noisy evaluations (the plug-in criterion of Picheny et
//! al. 2013, Struct. Multidisc. Optim. 48:607: improvement over the best
//! *predicted* value among the designs run, not the best observed one).
//!
//! A seeded Latin hypercube of designs is run first, in one batch; then,
//! until the budget is spent, a Gaussian process ([`Gp`]) is fitted to the
//! objective (each design's standard uncertainty its known noise, a fitted nugget for
//! what the bars do not explain, such as a jump between blow regimes) and
//! one to each constraint margin, and the next design is the one that
//! maximises the expected improvement times the probability that every
//! constraint holds (the probability alone while no design is feasible).
//! The answer is the feasible design run whose *predicted* objective is
//! lowest ([`recommend`]): the lowest observed value is biased low by its
//! noise. Pure: no I/O, no threads of its own; the study layer makes the
//! evaluations run the model.

use crate::study::analysis::minimize::{starts, Evaluation, Problem, Trace, Value};
use crate::study::analysis::surrogate::{expected_improvement, normal_cdf, Gp};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Random candidates per variable where the acquisition is evaluated.
const CANDIDATES_PER_VARIABLE: usize = 1500;
/// Candidates drawn near each of the best designs so far (local refinement).
const LOCAL_CANDIDATES: usize = 300;
/// The local candidates' spread, a share of the box.
const LOCAL_SPREAD: f64 = 0.04;
/// A candidate this close (share of the box's diagonal) to a design run is
/// not proposed again: the same design gives the same runs.
const MIN_SEPARATION: f64 = 0.005;

/// The initial design's size: 4·d + 2 (ten designs for two variables), at
/// most the budget.
pub fn initial_designs(problem: &Problem) -> usize {
    let d = problem.bounds.len();
    (4 * d + 2).min(problem.budget.max(1))
}

/// A point of the box in the unit box.
pub fn to_unit(x: &[f64], bounds: &[(f64, f64)]) -> Vec<f64> {
    x.iter().zip(bounds).map(|(v, (lo, hi))| (v - lo) / (hi - lo)).collect()
}

fn from_unit(u: &[f64], bounds: &[(f64, f64)]) -> Vec<f64> {
    u.iter()
        .zip(bounds)
        .map(|(v, (lo, hi))| (lo + v * (hi - lo)).clamp(*lo, *hi))
        .collect()
}

/// The surrogates of a trace: the objective's and each constraint
/// margin's.
pub struct Surrogates {
    pub objective: Option<Gp>,
    pub margins: Vec<Option<Gp>>,
}

/// The noise of each design: its standard uncertainty's variance pooled
/// over the designs that have one (the replicas of one design alone give it
/// one degree of freedom per replica less one, so two replicas that happen
/// to agree would otherwise read as a noise-free design), `None` where no
/// design has one.
fn pooled_noise(evaluations: &[&Evaluation]) -> Vec<Option<f64>> {
    let known: Vec<f64> = evaluations
        .iter()
        .filter_map(|e| e.noise_sd)
        .filter(|u| u.is_finite())
        .collect();
    let pooled = (!known.is_empty()).then(|| (known.iter().map(|u| u * u).sum::<f64>() / known.len() as f64).sqrt());
    evaluations.iter().map(|e| e.noise_sd.and(pooled)).collect()
}

/// Fits the surrogates to the trace's evaluations. With `avoid_failed` (the
/// search's own model) a failed design counts at the worst objective and
/// the worst margin seen, so the search keeps away from it; without (the
/// model the answer and the report read), failed designs are left out.
pub fn fit(problem: &Problem, evaluations: &[Evaluation], avoid_failed: bool) -> Surrogates {
    let kept: Vec<&Evaluation> = evaluations
        .iter()
        .filter(|e| avoid_failed || e.objective.is_finite())
        .collect();
    let unit: Vec<Vec<f64>> = kept.iter().map(|e| to_unit(&e.x, &problem.bounds)).collect();
    let noise = pooled_noise(&kept);
    let worst = kept
        .iter()
        .map(|e| e.objective)
        .filter(|v| v.is_finite())
        .fold(f64::NEG_INFINITY, f64::max);
    let objective = if worst.is_finite() {
        Gp::fit(
            &unit,
            &kept
                .iter()
                .map(|e| if e.objective.is_finite() { e.objective } else { worst })
                .collect::<Vec<_>>(),
            &noise,
            problem.seed,
        )
    } else {
        None
    };
    let margins = (0..problem.constraints)
        .map(|k| {
            let seen: Vec<f64> = kept
                .iter()
                .filter_map(|e| e.margins.get(k).copied())
                .filter(|m| m.is_finite())
                .collect();
            let worst = seen.iter().copied().fold(f64::INFINITY, f64::min);
            let worst = if worst.is_finite() { worst.min(-1e-9) } else { -1.0 };
            let y: Vec<f64> = kept
                .iter()
                .map(|e| {
                    let m = e.margins.get(k).copied().unwrap_or(f64::NAN);
                    if e.objective.is_finite() && m.is_finite() {
                        m
                    } else {
                        worst
                    }
                })
                .collect();
            Gp::fit(&unit, &y, &vec![None; y.len()], problem.seed.wrapping_add(1 + k as u64))
        })
        .collect();
    Surrogates { objective, margins }
}

impl Surrogates {
    /// The probability that every constraint holds at `u` (unit box): each
    /// margin's predicted observation (the function's uncertainty and its
    /// nugget) above zero, the margins taken as independent. A margin
    /// without a surrogate (too few designs) counts as 1/2.
    pub fn feasibility(&self, u: &[f64]) -> f64 {
        self.margins
            .iter()
            .map(|g| match g {
                Some(g) => {
                    let (m, s) = g.predict(u);
                    let s = (s * s + g.nugget_sd().powi(2)).sqrt();
                    if s > 0.0 {
                        normal_cdf(m / s)
                    } else if m >= 0.0 {
                        1.0
                    } else {
                        0.0
                    }
                }
                None => 0.5,
            })
            .product()
    }
}

/// The recommended design of a trace: among the feasible designs run, the
/// one whose surrogate-predicted objective is lowest, with that prediction
/// (mean, standard deviation); without a surrogate, the lowest observed.
/// `None` when no design run is feasible.
pub fn recommend(problem: &Problem, evaluations: &[Evaluation]) -> Option<(usize, f64, f64)> {
    recommend_with(problem, evaluations, &fit(problem, evaluations, false))
}

/// [`recommend`] with the surrogates already fitted to the evaluations
/// (`fit(problem, evaluations, false)`).
pub fn recommend_with(problem: &Problem, evaluations: &[Evaluation], s: &Surrogates) -> Option<(usize, f64, f64)> {
    evaluations
        .iter()
        .enumerate()
        .filter(|(_, e)| e.feasible())
        .map(|(i, e)| {
            let (m, sd) = s
                .objective
                .as_ref()
                .map_or((e.objective, 0.0), |g| g.predict(&to_unit(&e.x, &problem.bounds)));
            (i, m, sd)
        })
        .min_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)))
}

/// Minimises over the problem's box with efficient global optimisation;
/// `f` evaluates a batch of designs (the initial design in one batch, then
/// one at a time). Stops at the budget (in designs). Deterministic for a
/// given seed.
pub fn minimize_global(problem: &Problem, f: &mut dyn FnMut(&[Vec<f64>]) -> Vec<Value>) -> Trace {
    let mut trace = Trace::default();
    let d = problem.bounds.len();
    let budget = problem.budget.max(1);
    let mut first = starts(&problem.bounds, initial_designs(problem), problem.seed);
    if let Some(x0) = &problem.first {
        first[0] = x0.clone();
    }
    let push = |trace: &mut Trace, xs: &[Vec<f64>], values: Vec<Value>, start: usize| {
        for (x, v) in xs.iter().zip(values) {
            trace.evaluations.push(Evaluation {
                x: x.clone(),
                objective: v.objective,
                error: v.error,
                noise_sd: v.noise_sd,
                margins: v.margins,
                start,
            });
        }
    };
    let values = f(&first);
    push(&mut trace, &first, values, 0);
    let mut rng = ChaCha8Rng::seed_from_u64(problem.seed ^ 0x5eed_0e90);
    let diagonal = (d as f64).sqrt();
    let mut round = 1;
    while trace.evaluations.len() < budget {
        if problem
            .stop_at
            .is_some_and(|t| trace.evaluations.iter().any(|e| e.feasible() && e.objective <= t))
        {
            break;
        }
        let s = fit(problem, &trace.evaluations, true);
        let run: Vec<Vec<f64>> = trace
            .evaluations
            .iter()
            .map(|e| to_unit(&e.x, &problem.bounds))
            .collect();
        // the plug-in target: the lowest predicted objective among the feasible designs run
        let predicted = |u: &[f64]| s.objective.as_ref().map(|g| g.predict(u));
        let target = trace
            .evaluations
            .iter()
            .zip(&run)
            .filter(|(e, _)| e.feasible())
            .filter_map(|(_, u)| predicted(u).map(|p| p.0))
            .fold(f64::INFINITY, f64::min);
        // candidates: uniform over the box, and near the best designs so far
        let mut candidates: Vec<Vec<f64>> = (0..CANDIDATES_PER_VARIABLE * d)
            .map(|_| (0..d).map(|_| rng.random::<f64>()).collect())
            .collect();
        let mut ranked: Vec<(f64, &Vec<f64>)> = trace
            .evaluations
            .iter()
            .zip(&run)
            .filter(|(e, _)| e.feasible())
            .map(|(e, u)| (predicted(u).map_or(e.objective, |p| p.0), u))
            .collect();
        ranked.sort_by(|a, b| a.0.total_cmp(&b.0));
        for (_, u) in ranked.iter().take(3) {
            for _ in 0..LOCAL_CANDIDATES {
                candidates.push(
                    u.iter()
                        .map(|v| (v + LOCAL_SPREAD * (2.0 * rng.random::<f64>() - 1.0)).clamp(0.0, 1.0))
                        .collect(),
                );
            }
        }
        // the box's corners: an optimum on a bound is found there
        for c in 0..(1usize << d.min(8)) {
            candidates.push((0..d).map(|k| ((c >> k) & 1) as f64).collect());
        }
        let acquisition = |u: &[f64]| -> f64 {
            let pf = s.feasibility(u);
            match (predicted(u), target.is_finite()) {
                (Some((m, sd)), true) => expected_improvement(m, sd, target) * pf,
                _ => pf,
            }
        };
        let far = |u: &[f64]| {
            run.iter()
                .all(|r| r.iter().zip(u).map(|(a, b)| (a - b).powi(2)).sum::<f64>().sqrt() > MIN_SEPARATION * diagonal)
        };
        let next = candidates
            .iter()
            .filter(|u| far(u))
            .map(|u| (acquisition(u), u))
            .filter(|(a, _)| a.is_finite())
            .max_by(|a, b| a.0.total_cmp(&b.0))
            .map(|(_, u)| u.clone());
        let Some(next) = next else {
            break;
        };
        let x = from_unit(&next, &problem.bounds);
        let values = f(std::slice::from_ref(&x));
        push(&mut trace, &[x], values, round);
        round += 1;
    }
    trace
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::analysis::minimize::tests::branin;

    /// A value known exactly (no error bar, no noise).
    fn exact(objective: f64, margins: Vec<f64>) -> Value {
        Value {
            objective,
            error: None,
            noise_sd: None,
            margins,
        }
    }

    fn problem(bounds: Vec<(f64, f64)>, constraints: usize, budget: usize) -> Problem {
        Problem {
            bounds,
            constraints,
            budget,
            seed: 7,
            starts: 1,
            stop_at: None,
            first: None,
            first_step: None,
            x_tolerance: None,
            f_tolerance: 0.0,
        }
    }

    #[test]
    fn branin_reaches_its_global_minimum_within_thirty_designs() {
        // three global minima of 0.397887 (Dixon & Szegő 1978)
        let p = problem(vec![(-5.0, 10.0), (0.0, 15.0)], 0, 30);
        let mut f = |xs: &[Vec<f64>]| -> Vec<Value> { xs.iter().map(|x| exact(branin(x), vec![])).collect() };
        let t = minimize_global(&p, &mut f);
        assert_eq!(t.evaluations.len(), 30);
        let best = t.best().unwrap().objective;
        assert!(best < 0.397887 + 0.05, "{best}");
        // the same seed: the same trace
        let again = minimize_global(&p, &mut f);
        assert_eq!(again.evaluations, t.evaluations);
    }

    #[test]
    fn a_noisy_objective_with_a_jump_is_recommended_at_its_true_minimum() {
        // (x−0.3)² + (y−0.6)² on the unit box, a +2 regime beyond x > 0.8, and seeded noise
        // of sd 0.02 known to the optimiser (its 95 % half-width 0.039)
        let p = problem(vec![(0.0, 1.0), (0.0, 1.0)], 0, 30);
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let mut f = |xs: &[Vec<f64>]| -> Vec<Value> {
            xs.iter()
                .map(|x| {
                    let jump = if x[0] > 0.8 { 2.0 } else { 0.0 };
                    let noise: f64 = (0..12).map(|_| rng.random::<f64>()).sum::<f64>() - 6.0;
                    Value {
                        objective: (x[0] - 0.3).powi(2) + (x[1] - 0.6).powi(2) + jump + 0.02 * noise,
                        error: Some(0.039),
                        noise_sd: Some(0.02),
                        margins: vec![],
                    }
                })
                .collect()
        };
        let t = minimize_global(&p, &mut f);
        let (i, m, sd) = recommend(&p, &t.evaluations).unwrap();
        let x = &t.evaluations[i].x;
        let truth = (x[0] - 0.3).powi(2) + (x[1] - 0.6).powi(2);
        assert!(truth < 0.01, "recommended {x:?}, true value {truth}");
        assert!((m - truth).abs() < 3.0 * sd + 0.04, "{m} ± {sd} against {truth}");
    }

    #[test]
    fn a_constrained_optimum_on_the_active_constraint() {
        // min x + y subject to x² + y² ≥ 1 on [0, 2]²: the optimum 1 at (1, 0) and (0, 1)
        let p = problem(vec![(0.0, 2.0), (0.0, 2.0)], 1, 30);
        let mut f = |xs: &[Vec<f64>]| -> Vec<Value> {
            xs.iter()
                .map(|x| exact(x[0] + x[1], vec![x[0] * x[0] + x[1] * x[1] - 1.0]))
                .collect()
        };
        let t = minimize_global(&p, &mut f);
        let (i, _, _) = recommend(&p, &t.evaluations).unwrap();
        let e = &t.evaluations[i];
        assert!(e.feasible());
        assert!(e.objective < 1.08, "{e:?}");
    }

    #[test]
    fn the_initial_design_is_one_batch_and_the_budget_holds() {
        let p = problem(vec![(0.0, 1.0), (0.0, 1.0)], 0, 12);
        let mut batches = vec![];
        let mut f = |xs: &[Vec<f64>]| -> Vec<Value> {
            batches.push(xs.len());
            xs.iter().map(|x| exact(x[0] + x[1], vec![])).collect()
        };
        let t = minimize_global(&p, &mut f);
        assert_eq!(t.evaluations.len(), 12);
        assert_eq!(batches[0], initial_designs(&p));
        assert_eq!(batches[0], 10);
        assert!(batches[1..].iter().all(|b| *b == 1));
        // a budget below the initial design: the budget
        let p = problem(vec![(0.0, 1.0), (0.0, 1.0)], 0, 4);
        assert_eq!(initial_designs(&p), 4);
    }

    #[test]
    fn failed_designs_are_never_recommended() {
        // the objective fails (NaN) left of x = 0.5; the optimum x + y is there, the search keeps right of it
        let p = problem(vec![(0.0, 1.0), (0.0, 1.0)], 0, 20);
        let mut f = |xs: &[Vec<f64>]| -> Vec<Value> {
            xs.iter()
                .map(|x| exact(if x[0] < 0.5 { f64::NAN } else { x[0] + x[1] }, vec![]))
                .collect()
        };
        let t = minimize_global(&p, &mut f);
        let (i, _, _) = recommend(&p, &t.evaluations).unwrap();
        assert!(t.evaluations[i].x[0] >= 0.5);
        assert!(t.evaluations[i].objective < 0.65, "{:?}", t.evaluations[i]);
    }
}
