//! `mitigate check`: a study file validated without running it, and its estimate.

use anyhow::Result;
use mitigate::study::expand::read_study;
use std::path::PathBuf;

pub fn check(study: PathBuf) -> Result<u8> {
    use mitigate::study::expand::{check, Scope, StudyKind};
    let checked = check(read_study(&study)?)?;
    let plan = &checked.plan;
    for w in &plan.warnings {
        eprintln!("warning: {}: {w}", study.display());
    }
    let per_design = mitigate::study::run::check_inputs(plan)?;
    let notes = notes(plan);
    let verdict = if notes.is_empty() {
        "ok".to_string()
    } else {
        format!(
            "valid, {} note{} below",
            notes.len(),
            if notes.len() == 1 { "" } else { "s" }
        )
    };
    if let StudyKind::Calibration(cal) = &plan.kind {
        let n = plan.file.study.measurements.len();
        println!(
            "{}: {verdict}; calibration of {n} measured samples, at most {} runs ({} per sample), {} s each",
            study.display(),
            n * cal.budget_runs,
            cal.budget_runs,
            plan.file.study.duration_s
        );
    } else if !plan.forms.is_empty() {
        let population = |hands: usize| match &plan.kind {
            StudyKind::TypeTest(tt) => tt.population(),
            _ => format!("{hands} hands"),
        };
        println!(
            "{}: {verdict}; {} variants × {} forms ({}) with their hands = {} runs",
            study.display(),
            checked.variants,
            plan.forms.len(),
            plan.forms
                .iter()
                .map(|f| match f.population.len() {
                    0 => format!("{}: {}", f.name, population(f.hands.len())),
                    n => format!(
                        "{}: {} and {n} people drawn (baseline only)",
                        f.name,
                        population(f.hands.len())
                    ),
                })
                .collect::<Vec<_>>()
                .join(", "),
            checked.runs,
        );
    } else {
        let population = match &plan.kind {
            StudyKind::TypeTest(tt) => format!("{} of the type test", tt.population()),
            _ => format!("{} hands", plan.hands.len()),
        };
        println!(
            "{}: {verdict}; {} variants × {population} = {} runs",
            study.display(),
            checked.variants,
            checked.runs,
        );
    }
    match checked.scope {
        Scope::Every => println!("validated: every run"),
        Scope::Sampled { runs } => println!(
            "validated: {runs} of the {} runs (each variant's transforms, every swept dimension at its ends \
             and a few spread points of each sweep, with every hand) and every sweep's settings and repeated values; \
             `mitigate run` validates every run before any simulation",
            checked.runs
        ),
    }
    match (&plan.kind, per_design) {
        (StudyKind::Optimization(opt), Some(per_design)) => {
            println!(
                "optimize: `{}` over {} variables, at most {} designs × {per_design} runs (the budget's {} runs) \
                 after the baseline's; the variants as written are not run",
                opt.concept,
                opt.variables.len(),
                opt.budget_runs / per_design,
                opt.budget_runs
            );
            let e = mitigate::study::expand::optimize::estimate(plan, opt, per_design);
            println!("estimate: {}", e.describe());
        }
        _ => println!("estimate: {}", plan.estimate.describe()),
    }
    if !notes.is_empty() {
        println!("notes:");
        for n in &notes {
            println!("  - {n}");
        }
    }
    Ok(0)
}

/// What needs the user's attention though the study is valid: a concept not
/// defined in a form (one line per concept and form, a sweep's points
/// counted), and a study that needs `--yes`.
fn notes(plan: &mitigate::study::expand::Plan) -> Vec<String> {
    let mut out: Vec<String> = plan
        .undefined_concepts()
        .into_iter()
        .map(|u| {
            let what = if u.points > 1 {
                format!(" ({} points)", u.points)
            } else {
                String::new()
            };
            format!(
                "`{}`{what} is not defined in form `{}` and is not run there: {}",
                u.concept, u.form, u.reason
            )
        })
        .collect();
    if let Some(why) = plan.estimate.needs_confirmation() {
        out.push(format!("`mitigate run` needs --yes for this study ({why})"));
    }
    out
}
