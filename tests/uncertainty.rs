//! Do the error bars say what the runs know? A small study (the floating
//! anvil with its five operators, the carrier isolator and the axial
//! absorber, short runs) with its replicas and step-bias checks, against a
//! reference ensemble it does not see: the converged scheme at a quarter of
//! the step, four other nudges of the preload per configuration. The
//! reported 95 % intervals of every value (Wh RMS x, y, z, a_hv of each
//! configuration) and of every change over the operators must cover the
//! reference's in at least 90 % of the cases, and the interval of a change
//! may not be wider than twice the replicas' standard deviation of the
//! paired change (what a rerun would scatter by) unless a step bias was
//! found in it (a systematic error no replica shrinks, counted on top; found
//! in at most half of the changes).

use mitigate::study::analysis::changes::{changes, value_of, A_HV};
use mitigate::study::expand::{parse_study, plan, Plan};
use mitigate::study::run::exec::{execute, ExecOptions, RunResult, RunSettings};
use std::path::Path;

/// The study: its scheme, step and replicas as given.
fn study(scheme: &str, dt: f64, replicas: &str) -> String {
    let hands = Path::new(env!("CARGO_MANIFEST_DIR")).join("studies/hands/floating-anvil.ron");
    format!(
        r#"Study(
    title: "coverage",
    baseline: Baseline(preset: "fixed-anvil", overrides: [Mechanism(FloatingAnvil), Set(path: "integration.dt_s", value: {dt:e})]),
    hands: [File("{}")],
    duration_s: 0.5,
    window_s: 0.4,
    scheme: {scheme},
    replicas: Some({replicas}),
    variants: [
        Variant(name: "isolator", transforms: [AxialIsolator(hz: 40, zeta: 0.2)]),
        Variant(name: "absorber", transforms: [AxialAbsorber(mass_kg: 0.2, hz: 84, zeta: 0.1)]),
    ],
)"#,
        hands.display()
    )
}

fn run(source: String) -> (Plan, Vec<RunResult>) {
    let plan = plan(parse_study(Path::new("coverage.ron"), source).unwrap()).unwrap();
    let s = &plan.file.study;
    let settings = RunSettings {
        metrics: s.metrics.clone(),
        daily_hours: s.daily_hours,
        error_levels: None,
        replicas: s.replicas.as_ref().map(|r| r.plan()),
    };
    let (results, _) = execute(&plan.runs, &settings, &ExecOptions::default());
    assert!(results.iter().all(|r| r.is_ok()), "every run finishes");
    (plan, results)
}

/// The mean over a reference configuration's replicas of value `k`.
fn mean(r: &RunResult, k: usize) -> f64 {
    let v = r.replicas().unwrap().at_dt(k);
    v.iter().sum::<f64>() / v.len() as f64
}

#[test]
fn the_error_bars_cover_a_finer_converged_ensemble() {
    let (plan, results) = run(study("PublishedEuler", 1e-6, "Replicas(count: 3)"));
    let (_, reference) = run(study(
        "Converged",
        2.5e-7,
        "Replicas(count: 4, seed: 99, step_bias: Off)",
    ));
    let find = |rs: &[RunResult], v: &str, h: &str| rs.iter().find(|r| r.variant == v && r.hand == h).cloned().unwrap();
    let (mut covered, mut cases) = (0, 0);
    let (mut biased, mut changes_seen, mut wide) = (0, 0, Vec::new());
    let mut missed = vec![];
    // every value of every configuration
    for r in &results {
        let rf = find(&reference, &r.variant, &r.hand);
        for k in 0..=A_HV {
            let (i, _) = value_of(r.replicas().unwrap(), k).unwrap();
            cases += 1;
            if i.covers(mean(&rf, k)) {
                covered += 1;
            } else {
                missed.push(format!("{} {} value {k}: {i:?} vs {}", r.variant, r.hand, mean(&rf, k)));
            }
        }
    }
    // every change over the operators, and its width against the replicas' scatter
    let ours = changes(&plan, &results, A_HV);
    for v in ["isolator", "absorber"] {
        let c = &ours[v];
        for k in 0..=A_HV {
            let change = c.values[k].as_ref().unwrap();
            let per_operator: Vec<f64> = change
                .per_operator
                .iter()
                .map(|(h, _)| {
                    let (var, base) = (find(&reference, v, h), find(&reference, "baseline", h));
                    let (vr, br) = (var.replicas().unwrap().at_dt(k), base.replicas().unwrap().at_dt(k));
                    vr.iter().zip(&br).map(|(a, b)| 100.0 * (a / b - 1.0)).sum::<f64>() / vr.len() as f64
                })
                .collect();
            let reference_change = per_operator.iter().sum::<f64>() / per_operator.len() as f64;
            cases += 1;
            if change.over.mean.covers(reference_change) {
                covered += 1;
            } else {
                missed.push(format!("{v} change {k}: {:?} vs {reference_change}", change.over.mean));
            }
            // the replicas' standard deviation of the paired change, pooled over operators
            let var_pooled = change
                .per_operator
                .iter()
                .map(|(_, i)| i.u * i.u * (i.df + 1.0))
                .sum::<f64>()
                / change.per_operator.len() as f64;
            let sd = var_pooled.sqrt();
            // the replica part of the bar: a step bias found is a systematic
            // error the replicas do not shrink, counted on top
            let found = change.step_bias.iter().any(|b| b.found);
            if found {
                biased += 1;
            } else if change.over.mean.half_width() > 2.0 * sd {
                wide.push(format!(
                    "{v} change {k}: half-width {} above twice the paired sd {sd}",
                    change.over.mean.half_width()
                ));
            }
            changes_seen += 1;
        }
    }
    assert!(wide.is_empty(), "{wide:#?}");
    assert!(
        biased * 2 <= changes_seen,
        "a step bias found in {biased} of {changes_seen} changes"
    );
    eprintln!("covered {covered} of {cases}; missed: {missed:#?}");
    assert!(
        covered as f64 >= 0.9 * cases as f64,
        "the intervals cover the reference in {covered} of {cases} cases: {missed:#?}"
    );
}
