//! The COBYLA calibration search (`method: Cobyla`): the starting grid run
//! once for every sample, then per sample COBYLA ([`minimize`]) on the
//! minimax fit from its best grid person. Each sample's search runs in a
//! thread of its own that only asks for model values; the calling thread
//! gathers one ask of every unfinished sample into a batch, runs the
//! batch's new persons through the executor and answers.

use super::clamp;
use super::{
    key, model_g, relative_errors, run_new, score, start_grid, start_spacing, Executor, GridPoint, Key, Searched,
};
use crate::presets::PERSON_BOUNDS;
use crate::study::analysis::minimize::{minimize, Problem, Value};
use crate::study::expand::spec::Calibration;
use crate::study::expand::Plan;
use crate::study::StudyError;
use std::collections::HashMap;
use std::sync::mpsc;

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
pub(super) fn cobyla_search(
    plan: &Plan,
    cal: &Calibration,
    measured: &[[f64; 3]],
    execute: &mut Executor,
) -> Result<Searched, StudyError> {
    let mut runs = Runs {
        plan,
        template: plan.runs[0].params.clone(),
        found: Searched::default(),
        evaluated: HashMap::new(),
        execute,
    };
    let grid = start_grid(cal);
    runs.run(&grid)?;
    // the new runs a sample's search may ask for, and those it still may
    let per_sample = cal.budget_runs.saturating_sub(grid.len());
    let mut left: Vec<usize> = vec![per_sample; measured.len()];
    let problems: Vec<Option<Problem>> = measured
        .iter()
        .map(|meas| {
            let best = grid
                .iter()
                .filter_map(|p| runs.model(*p).map(|g| (score(g, *meas), *p)))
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
            scope.spawn(move || sample_search(m, *meas, &problem, ask, rx));
        }
        drop(ask_tx);
        failure = coordinate(&mut runs, &ask_rx, &answer, live, &mut left);
    });
    match failure {
        Some(e) => Err(e),
        None => Ok(runs.found),
    }
}

/// The runs of a search so far, and how to run new persons.
struct Runs<'p, 'e, 'x> {
    plan: &'p Plan,
    template: crate::params::Params,
    found: Searched,
    evaluated: HashMap<Key, usize>,
    execute: &'e mut Executor<'x>,
}

impl Runs<'_, '_, '_> {
    /// Runs the persons of `points` not run before.
    fn run(&mut self, points: &[GridPoint]) -> Result<(), StudyError> {
        run_new(
            self.plan,
            &self.template,
            points,
            &mut self.evaluated,
            &mut self.found,
            self.execute,
        )
    }

    /// The model's Wh RMS (g) at a person run before, when its run finished.
    fn model(&self, p: GridPoint) -> Option<[f64; 3]> {
        self.evaluated
            .get(&key(p))
            .and_then(|&i| self.found.results.get(i))
            .and_then(model_g)
    }

    fn contains(&self, p: GridPoint) -> bool {
        self.evaluated.contains_key(&key(p))
    }
}

/// Sample `m`'s COBYLA search in its own thread: every new person's model
/// asked of the coordinator (each person once), the fit's margins
/// −t ≤ relative error ≤ t per axis.
fn sample_search(
    m: usize,
    meas: [f64; 3],
    problem: &Problem,
    ask: mpsc::Sender<Ask>,
    rx: mpsc::Receiver<Option<[f64; 3]>>,
) {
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
            noise_sd: None,
            margins: match model {
                Some(g) => relative_errors(g, meas).iter().flat_map(|e| [t - e, t + e]).collect(),
                None => vec![f64::NAN; 6],
            },
        }
    };
    minimize(problem, &mut f);
}

/// The coordinator: gathers one ask of each of the `live` unfinished
/// samples, runs the new persons within each asking sample's budget
/// (`left`) as one batch and answers every ask, until every search has
/// ended. Returns the first failure to run (after which every answer is
/// `None`).
fn coordinate(
    runs: &mut Runs,
    asks: &mpsc::Receiver<Ask>,
    answer: &[mpsc::Sender<Option<[f64; 3]>>],
    mut live: usize,
    left: &mut [usize],
) -> Option<StudyError> {
    let mut failure: Option<StudyError> = None;
    let mut asked: Vec<Option<GridPoint>> = vec![None; answer.len()];
    while live > 0 {
        // one ask of every unfinished sample
        while asked.iter().flatten().count() < live {
            match asks.recv() {
                Ok(Ask::At(m, p)) => asked[m] = Some(p),
                Ok(Ask::Done) => live -= 1,
                Err(_) => live = 0,
            }
        }
        // a new person within the asking sample's budget
        let mut batch: Vec<GridPoint> = vec![];
        for (m, p) in asked.iter().enumerate() {
            if let Some(p) = p.filter(|p| !runs.contains(*p) && !batch.contains(p)) {
                if left[m] > 0 {
                    left[m] -= 1;
                    batch.push(p);
                }
            }
        }
        if failure.is_none() {
            failure = runs.run(&batch).err();
        }
        for (m, p) in asked.iter_mut().enumerate() {
            if let Some(p) = p.take() {
                let model = runs.model(p).filter(|_| failure.is_none());
                let _ = answer[m].send(model);
            }
        }
    }
    failure
}
