//! From a study file to the list of runs: parsing with positions, checks of
//! everything that can be checked before a simulation starts, sweep
//! expansion (values, linear, log, full factorial, Latin hypercube), and the
//! resolved parameters of every (variant, hand) pair.
//!
//! This file holds the entry points ([`plan`], [`check`]), the one
//! expansion behind both, which reads as its steps, and the one decision of
//! the study's [`StudyKind`]; each step lives in the file of what it does:
//!
//! - `read`: the study file read and parsed, errors located in it;
//! - `run_list`: what a study will run ([`Plan`], [`RunSpec`], …);
//! - `checks`: the checks that need no expansion;
//! - `hands`: the hand populations, the baseline's parameters, a type
//!   test's operators;
//! - `cost`: the study's cost from its file;
//! - `variants`: the variants expanded into their points;
//! - `sweeps`, `designs`: a sweep's points, a design's rows;
//! - `matrix`, `forms`: the run matrix, without and with model forms;
//! - [`spec`] (the RON format), [`budget`] (the cost model), [`trials`] (a
//!   type test's runs).

pub mod budget;
mod checks;
mod cost;
mod designs;
mod forms;
mod hands;
mod matrix;
pub mod optimize;
pub mod optimize_spec;
mod read;
mod run_list;
pub mod spec;
mod sweeps;
pub mod trials;
mod variants;

pub use crate::study::expand::designs::{design_rows, latin_hypercube};
pub use crate::study::expand::hands::operators;
pub use crate::study::expand::read::{
    parse_hands_file, parse_study, read_study, read_text_file, StudyFile, MAX_STUDY_BYTES,
};
pub use crate::study::expand::run_list::{
    Design, FormInfo, Plan, Point, RunSpec, StudyKind, Undefined, UndefinedConcept, UndefinedWhy, VariantInfo,
};
pub use crate::study::expand::spec::BASELINE;
pub use crate::study::expand::sweeps::{CHECK_EVERY_RUN_LIMIT, SAMPLE_POINTS};

use crate::study::expand::checks::{
    check_forms_use, check_measured_hands, check_measurements_unique, check_references, check_run_length,
    check_type_test, check_variant_names_unique, resolve_tightening_metric,
};
use crate::study::expand::cost::{form_probes, study_cost, variant_probes, Costed};
use crate::study::expand::forms::{forms_matrix, resolve_forms};
use crate::study::expand::hands::{
    baseline_params, hand_names, resolve_hands, type_test_population, type_test_warning,
};
use crate::study::expand::matrix::run_matrix;
use crate::study::expand::sweeps::points_per_sampled_sweep;
use crate::study::expand::variants::{expand_variants, swept_paths};
use crate::study::StudyError;

/// How much of a study was resolved and validated run by run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scope {
    /// Every run, as `run` does before any simulation.
    Every,
    /// The study has more than [`CHECK_EVERY_RUN_LIMIT`] runs: each
    /// variant's transforms, each swept dimension at its ends (every corner
    /// of the swept ranges, or each dimension at both ends) and up to
    /// [`SAMPLE_POINTS`] evenly spread points per sweep, with every hand;
    /// the sweeps' settings and their repeated values are checked from the
    /// file. `run` resolves and validates every run before any simulation.
    Sampled {
        /// The runs resolved and validated.
        runs: usize,
    },
}

/// A study checked without running it.
#[derive(Debug, Clone)]
pub struct Checked {
    /// The runs validated: all of them ([`Scope::Every`]) or the sampled
    /// ones; `run` expands its own plan with [`plan`].
    pub plan: Plan,
    /// Variants (with the baseline) and runs of the full study, counted.
    pub variants: u128,
    pub runs: u128,
    pub scope: Scope,
}

/// Expands a study into its runs, checking everything before any simulation.
pub fn plan(file: StudyFile) -> Result<Plan, StudyError> {
    expand(file, true).map(|c| c.plan)
}

/// Checks a study without expanding what is too large to resolve run by
/// run: its size comes from counts, and beyond [`CHECK_EVERY_RUN_LIMIT`]
/// runs only a sample of the runs is resolved ([`Scope::Sampled`]).
pub fn check(file: StudyFile) -> Result<Checked, StudyError> {
    expand(file, false)
}

/// The one expansion behind [`plan`] (`every`: resolve every run) and
/// [`check`] (sample a study too large to resolve run by run). Its steps
/// run in this order so that the first error a file holds is the one
/// reported.
fn expand(file: StudyFile, every: bool) -> Result<Checked, StudyError> {
    let base = baseline_params(&file)?;
    check_run_length(&file)?;
    let kind = study_kind(&file)?;
    check_design_constraints(&file, &kind)?;
    check_forms_use(&file, &kind)?;
    if let StudyKind::TypeTest(tt) = &kind {
        check_type_test(&file, tt)?;
    }
    let hands = resolve_hands(&file, &file.study.hands)?;
    let hand_names = hand_names(&file, &hands)?;
    // with forms, each form's population becomes its type test's
    let mut left_out = vec![];
    let (hands, hand_names, trials) = if file.study.forms.is_empty() {
        let t = type_test_population(&file, hands, hand_names, "the study's")?;
        left_out.extend(t.left_out);
        (t.models, t.names, t.trials)
    } else {
        (hands, hand_names, vec![])
    };
    let forms = resolve_forms(&file, &base, &mut left_out)?;
    check_measurements_unique(&file)?;
    check_measured_hands(&file, &forms)?;
    let probes = variant_probes(&file, &base)?;
    let hands_total = if forms.is_empty() {
        hands.len()
    } else {
        forms.iter().map(|(f, _)| f.hands.len()).sum()
    };
    let costed: Vec<Costed> = if forms.is_empty() {
        vec![Costed {
            base: &base,
            probes,
            hands: hands.len(),
            population: 0,
        }]
    } else {
        forms
            .iter()
            .map(|(f, p)| Costed {
                base: p,
                probes: form_probes(&file, p),
                hands: f.hands.len(),
                population: f.population.len(),
            })
            .collect()
    };
    let cost = study_cost(&file, &kind, &costed, hands_total)?;
    let sample =
        (!every && cost.planned_runs > CHECK_EVERY_RUN_LIMIT).then(|| points_per_sampled_sweep(&file, hands_total));
    let expanded = expand_variants(&file, sample)?;
    if expanded.design.is_some() && !file.study.design_constraints.is_empty() {
        return Err(file.error_at(
            "design_constraints",
            0,
            "design_constraints: a Morris or Sobol design screens parameters and ranks no concept, so nothing would \
             be checked against them; leave them out"
                .into(),
        ));
    }
    check_variant_names_unique(&file, &expanded.variants)?;
    check_references(&file)?;
    let tightening_metric = resolve_tightening_metric(&file, &base)?;
    let (runs, undefined) = if forms.is_empty() {
        (
            run_matrix(&file, &base, &expanded, &hands, &hand_names, &trials)?,
            vec![],
        )
    } else {
        forms_matrix(&file, &expanded, &forms)?
    };
    let (hand_names, trials) = if forms.is_empty() {
        (hand_names, trials)
    } else {
        forms_union(&forms)
    };
    let swept_paths = swept_paths(&expanded.variants);
    let scope = match sample {
        Some(_) => Scope::Sampled { runs: runs.len() },
        None => Scope::Every,
    };
    // every run is known: the variants a form does not define cost nothing
    let (estimate, planned_runs) = match scope {
        Scope::Every if !forms.is_empty() => (cost.estimate.for_runs(runs.len() as u128), runs.len() as u128),
        _ => (cost.estimate, cost.planned_runs),
    };
    let warnings = expanded
        .warnings
        .into_iter()
        .chain(type_test_warning(&file, &left_out))
        .collect();
    Ok(Checked {
        plan: Plan {
            file,
            kind,
            hands: hand_names,
            variants: expanded.variants,
            runs,
            swept_paths,
            estimate,
            tightening_metric,
            design: expanded.design,
            warnings,
            trials,
            forms: forms.into_iter().map(|(f, _)| f).collect(),
            undefined,
        },
        variants: cost.variant_count,
        runs: planned_runs,
        scope,
    })
}

/// The study's kind, decided once, before anything is expanded: the kinds
/// that exclude each other are refused here (a type test with a
/// calibration; an optimisation with either).
fn study_kind(file: &StudyFile) -> Result<StudyKind, StudyError> {
    let s = &file.study;
    match (&s.calibration, &s.optimize, &s.type_test) {
        (Some(_), _, Some(_)) => Err(file.error_at(
            "type_test",
            0,
            "a type test declares what a tool emits with given hands; a calibration fits the hands: run them as two studies"
                .into(),
        )),
        (Some(_), Some(_), None) | (None, Some(_), Some(_)) => Err(optimize::not_alone(file)),
        (Some(c), None, None) => Ok(StudyKind::Calibration(c.clone())),
        (None, Some(o), None) => Ok(StudyKind::Optimization(o.clone())),
        (None, None, Some(t)) => Ok(StudyKind::TypeTest(t.clone())),
        (None, None, None) => Ok(StudyKind::Ranking),
    }
}

/// The study's `design_constraints`: a ranking's only, each kind once, each
/// limit in range.
fn check_design_constraints(file: &StudyFile, kind: &StudyKind) -> Result<(), StudyError> {
    let list = &file.study.design_constraints;
    let err = |m: String| Err(file.error_at("design_constraints", 0, format!("design_constraints: {m}")));
    if list.is_empty() {
        return Ok(());
    }
    if !matches!(kind, StudyKind::Ranking) {
        return err(
            "they check the concepts a ranking compares; an optimisation's constraints are `optimize.constraints`, \
             a type test and a calibration rank nothing: leave them out"
                .into(),
        );
    }
    if let Some(m) = optimize_spec::Constraint::listed_twice(list) {
        return err(m);
    }
    match list.iter().find_map(optimize_spec::Constraint::limit_problem) {
        Some(m) => err(m),
        None => Ok(()),
    }
}

/// The hands of a study with forms, each once in first-seen order, and
/// its type test's runs, each trial once.
fn forms_union(forms: &[(FormInfo, crate::params::Params)]) -> (Vec<String>, Vec<trials::Trial>) {
    let mut hands: Vec<String> = vec![];
    for h in forms.iter().flat_map(|(f, _)| &f.hands) {
        if !hands.contains(h) {
            hands.push(h.clone());
        }
    }
    let mut all: Vec<trials::Trial> = vec![];
    for t in forms.iter().flat_map(|(f, _)| &f.trials) {
        if !all.iter().any(|a| a.name == t.name) {
            all.push(t.clone());
        }
    }
    (hands, all)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::ParamPath;
    use std::path::Path;

    pub(super) fn parse(src: &str) -> Result<Plan, StudyError> {
        plan(parse_study(Path::new("t.ron"), src.to_string())?)
    }

    pub(super) const BASE: &str = r#"Study(title: "t", baseline: Baseline(preset: "fixed-anvil"), duration_s: 0.02, window_s: 0.01, hands: [Preset("sample-1"), Preset("sample-2")],"#;

    #[test]
    fn expands_variants_times_hands() {
        let p = parse(&format!(
            r#"{BASE} variants: [
                Variant(name: "no-z", transforms: [RemoveAxialImpact]),
                Variant(name: "iso", transforms: [Mechanism(Consistent)], sweep: Some(Values(path: "mitigation.isolator_hz", values: [20, 40]))),
                Variant(name: "grid", sweep: Some(Grid([Linear(path: "control.kp_wcg", from: 0, to: 1, steps: 3), Log(path: "grip.roll_hz", from: 10, to: 1000, steps: 3)]))),
            ])"#
        ))
        .unwrap();
        assert_eq!(p.variants.len(), 1 + 1 + 2 + 9);
        assert_eq!(p.runs.len(), p.variants.len() * 2);
        assert!(
            p.runs.iter().enumerate().all(|(k, r)| r.index == k),
            "indices are the run order"
        );
        assert_eq!(p.variants[2].name, "iso[isolator_hz=20]");
        assert_eq!(p.runs[2].params.mitigation.axial_transmission, 0.0);
        assert_eq!(p.runs[4].params.mitigation.isolator_hz, 20.0);
        let g = &p.variants[4 + 4].swept;
        assert_eq!(g[0], (ParamPath::new("control.kp_wcg").unwrap(), 0.5));
        assert!((g[1].1 - 100.0).abs() < 1e-9);
        assert_eq!(p.swept_paths.len(), 3);
        // hands are applied, baseline duration overrides the preset
        assert_eq!(p.runs[1].params.grip.x_hz, 2.0);
        assert_eq!(p.runs[0].params.integration.duration_s, 0.02);
    }

    #[test]
    fn check_counts_large_sweeps_and_samples_their_runs() {
        let src = format!(
            r#"{BASE} variants: [
                Variant(name: "lhs", sweep: Some(LatinHypercube(dims: [LhsDim(path: "grip.z_hz", low: 60, high: 130), LhsDim(path: "tip.hz", low: 50, high: 150)], samples: 100000, seed: 1))),
                Variant(name: "grid", sweep: Some(Grid([Values(path: "tip.hz", values: [50, 60]), Linear(path: "grip.z_hz", from: 60, to: 130, steps: 40000)]))),
            ])"#
        );
        let c = check(parse_study(Path::new("t.ron"), src).unwrap()).unwrap();
        assert_eq!(c.variants, 1 + 100_000 + 80_000);
        assert_eq!(c.runs, 2 * c.variants);
        let Scope::Sampled { runs } = c.scope else {
            panic!("not sampled")
        };
        assert_eq!(runs, c.plan.runs.len());
        assert!(runs < 200, "{runs} runs resolved");
        // the corners and the grid's ends are among them
        let z: Vec<f64> = c.plan.runs.iter().map(|r| r.params.grip.z_hz).collect();
        assert!(z.contains(&60.0) && z.contains(&130.0), "{z:?}");
        let grid_points: Vec<&Point> = c
            .plan
            .variants
            .iter()
            .filter(|v| v.concept == "grid")
            .map(|v| &v.swept)
            .collect();
        assert!(
            grid_points.iter().any(|p| p[0].1 == 60.0 && p[1].1 == 130.0),
            "{grid_points:?}"
        );
        // a small study is checked run by run, as `run` plans it
        let small = format!(
            r#"{BASE} variants: [Variant(name: "a", sweep: Some(Values(path: "grip.z_hz", values: [50, 60])))])"#
        );
        let c = check(parse_study(Path::new("t.ron"), small.clone()).unwrap()).unwrap();
        assert_eq!(c.scope, Scope::Every);
        assert_eq!(c.plan.runs, parse(&small).unwrap().runs);
    }

    #[test]
    fn bad_inputs_are_located() {
        let e = parse(&format!(
            r#"{BASE} variants: [Variant(name: "a", transforms: [Set(path: "grip.zhz", value: 1)])])"#
        ))
        .unwrap_err()
        .to_string();
        assert!(e.contains("t.ron:1:") && e.contains("grip.z_hz"), "{e}");
        let e = parse(&format!(
            "{BASE}\n variants: [Variant(name: \"a\"),\n Variant(name: \"a\")])"
        ))
        .unwrap_err()
        .to_string();
        assert!(e.contains("t.ron:3:") && e.contains("duplicate"), "{e}");
        let e = parse(&format!(
            r#"{BASE} variants: [Variant(name: "a", sweep: Some(Values(path: "grip.z_hz", values: [])))])"#
        ))
        .unwrap_err()
        .to_string();
        assert!(e.contains("empty"), "{e}");
        let e = parse(&format!(
            r#"{BASE} variants: [Variant(name: "a", transforms: [Explode])])"#
        ))
        .unwrap_err()
        .to_string();
        assert!(e.contains("Explode") && e.contains("RemoveAxialImpact"), "{e}");
        let e = parse(&format!(r#"{BASE} colour: "red")"#)).unwrap_err().to_string();
        assert!(e.contains("colour"), "{e}");
        let e = parse(&format!(
            r#"{BASE} variants: [Variant(name: "a", transforms: [Set(path: "hammer.mass_kg", value: -1)])])"#
        ))
        .unwrap_err()
        .to_string();
        assert!(e.contains("hammer.mass_kg") && e.contains("-1"), "{e}");
    }
}
