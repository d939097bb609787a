//! A study's design optimisation (`optimize:`, its fields in
//! `optimize_spec`): the checks made before any run, and its cost.

use crate::study::expand::read::StudyFile;
use crate::study::expand::run_list::{Plan, RunSpec};
use crate::study::expand::spec::BASELINE;
use crate::study::StudyError;

pub use crate::study::expand::optimize_spec::*;

/// An optimisation in a study that also calibrates, declares or samples a
/// design: refused, the study does one of them.
pub(crate) fn not_alone(file: &StudyFile) -> StudyError {
    file.error_at(
        "optimize",
        0,
        "optimize: a study optimises, calibrates, declares or samples a design, one at a time; \
         give the optimisation its own study"
            .into(),
    )
}

/// Checks an optimisation against its plan before anything runs: the
/// concept, the variables and bounds, the constraints' limits, the budget.
/// Returns the number of runs one design costs (operators × forms).
/// (An optimisation with a calibration or a type test is refused where the
/// study's kind is decided, with [`not_alone`].)
/// The runs of one design: those of the concept's first variant.
fn template<'a>(plan: &'a Plan, opt: &Optimize) -> Vec<&'a RunSpec> {
    let first = plan
        .runs
        .iter()
        .find(|r| r.concept == opt.concept)
        .map(|r| r.variant.clone());
    plan.runs
        .iter()
        .filter(|r| Some(&r.variant) == first.as_ref())
        .collect()
}

/// The variables' values at corner `corner` of the box (bit k: variable k
/// at its high bound).
fn corner_x(opt: &Optimize, corner: usize) -> Vec<f64> {
    opt.variables
        .iter()
        .enumerate()
        .map(|(k, v)| if corner >> k & 1 == 0 { v.low } else { v.high })
        .collect()
}

pub fn check(plan: &Plan, opt: &Optimize) -> Result<usize, StudyError> {
    let err = |needle: &str, message: String| plan.file.error_at(needle, 0, format!("optimize: {message}"));
    let s = &plan.file.study;
    if plan.design.is_some() {
        return Err(not_alone(&plan.file));
    }
    if !s.measurements.is_empty() {
        return Err(err(
            "optimize",
            "an optimisation does not validate its forms against `measurements`: decide the supported forms in a \
             ranking study first (e.g. studies/z-decoupling.ron), then list only those forms here and remove \
             `measurements`"
                .into(),
        ));
    }
    // the concept's first variant: its runs are one design's
    let template = template(plan, opt);
    let points = plan.variants.iter().filter(|v| v.concept == opt.concept).count();
    if points > 1 {
        return Err(err(
            "concept",
            format!(
                "concept `{}` has a sweep ({points} points); the optimisation sets its parameters itself: remove the \
                 variant's `sweep`",
                opt.concept
            ),
        ));
    }
    if opt.concept == BASELINE || template.is_empty() {
        let names: Vec<&str> = plan
            .variants
            .iter()
            .filter(|v| v.name != BASELINE)
            .map(|v| v.concept.as_str())
            .collect();
        return Err(err(
            "concept",
            format!(
                "concept `{}` is not a variant of the study (or not defined in any form); name one of: {}",
                opt.concept,
                if names.is_empty() {
                    "(none: add the concept to `variants`)".to_string()
                } else {
                    names.join(", ")
                }
            ),
        ));
    }
    check_variables(plan, opt, &template)?;
    check_corners(plan, opt, &template)?;
    check_constraints(plan, opt, &template)?;
    if opt.starts == 0 || opt.starts > MAX_STARTS {
        return Err(err(
            "starts",
            format!("starts = {}; give 1 to {MAX_STARTS}", opt.starts),
        ));
    }
    if opt.objective.metric == Metric::AHdPlusK {
        check_declared(plan, opt, &template)?;
    }
    if opt.method == Method::Global && !s.error_estimate && s.replicas.is_none() {
        return Err(err(
            "method",
            "method: Global reads each design's uncertainty as the noise of its surrogate, and the study gives none: \
             add `replicas: Some(Replicas(count: 2))` (or `error_estimate: true`), or use method: Cobyla"
                .into(),
        ));
    }
    let per_design = template.len();
    if opt.method == Method::Global && opt.budget_runs / per_design.max(1) > MAX_GLOBAL_DESIGNS {
        return Err(err(
            "budget_runs",
            format!(
                "budget_runs = {}: {} designs of {per_design} runs; the global search fits its surrogates to every \
                 design each round (the cost grows with the cube of the designs), so give at most \
                 {MAX_GLOBAL_DESIGNS} designs ({} runs), or use method: Cobyla",
                opt.budget_runs,
                opt.budget_runs / per_design.max(1),
                MAX_GLOBAL_DESIGNS * per_design
            ),
        ));
    }
    let designs = opt.method.least_designs(opt.variables.len());
    let least = per_design * designs;
    if opt.budget_runs < least || opt.budget_runs > MAX_BUDGET_RUNS {
        let why = match opt.method {
            Method::Cobyla => format!("COBYLA needs at least {designs} designs (its simplex, variables + 2)"),
            Method::Global => format!(
                "the global search runs an initial design of {} designs (4 per variable + 2) and then chooses at \
                 least one itself",
                designs - 1
            ),
        };
        return Err(err(
            "budget_runs",
            format!(
                "budget_runs = {}: a design costs {per_design} runs (every operator of every form) and {why}; give \
                 {least} to {MAX_BUDGET_RUNS}",
                opt.budget_runs,
            ),
        ));
    }
    Ok(per_design)
}

/// The objective a_hd + K: over the operators already (`over: Mean`), and
/// K needs at least two of them in every form.
fn check_declared(plan: &Plan, opt: &Optimize, template: &[&RunSpec]) -> Result<(), StudyError> {
    let err = |needle: &str, message: String| plan.file.error_at(needle, 0, format!("optimize: {message}"));
    if opt.objective.over != Over::Mean {
        return Err(err(
            "over",
            "objective a_hd + K (metric: AHdPlusK) is a statistic of the operators (their mean a_hv plus 1.65 times \
             their spread), so over: Worst has no meaning for it; write over: Mean"
                .into(),
        ));
    }
    let mut forms: Vec<&str> = template.iter().map(|r| r.form.as_str()).collect();
    forms.sort_unstable();
    forms.dedup();
    for f in forms {
        let n = template.iter().filter(|r| r.form == f).count();
        if n < 2 {
            return Err(err(
                "hands",
                format!(
                    "objective a_hd + K needs at least 2 operators{}: K is 1.65 times their spread, and {} has {n}; \
                     give the study (or the form) more `hands`",
                    if f.is_empty() {
                        String::new()
                    } else {
                        format!(" in form `{f}`")
                    },
                    if f.is_empty() { "the study" } else { "it" }
                ),
            ));
        }
    }
    Ok(())
}

/// The error of an optimisation's field, located at `needle`.
fn field_error(plan: &Plan, needle: &str, message: String) -> StudyError {
    plan.file.error_at(needle, 0, format!("optimize: {message}"))
}

/// Each variable: bounds, an operator's parameter refused, listed once, both bounds valid hardware.
fn check_variables(plan: &Plan, opt: &Optimize, template: &[&RunSpec]) -> Result<(), StudyError> {
    let err = |needle: &str, message: String| field_error(plan, needle, message);
    if opt.variables.is_empty() || opt.variables.len() > MAX_VARIABLES {
        return Err(err(
            "variables",
            format!(
                "{} variables; give 1 to {MAX_VARIABLES} (e.g. Variable(path: \"mitigation.isolator_hz\", low: 20, high: 120))",
                opt.variables.len()
            ),
        ));
    }
    for (i, v) in opt.variables.iter().enumerate() {
        if !(v.low.is_finite() && v.high.is_finite() && v.low < v.high) {
            return Err(plan.file.error_at(
                "Variable(",
                i,
                format!(
                    "optimize: variable `{}`: bounds low = {}, high = {}: give finite bounds with low < high",
                    v.path, v.low, v.high
                ),
            ));
        }
        if ["grip.", "operator.", "tip."]
            .iter()
            .any(|p| v.path.as_str().starts_with(p))
        {
            return Err(plan.file.error_at(
                "Variable(",
                i,
                format!(
                    "optimize: variable `{}` belongs to the operator or the work, not the tool's hardware; optimise a \
                     parameter the designer chooses (e.g. `mitigation.*`, `hammer.*`)",
                    v.path
                ),
            ));
        }
        if opt.variables[..i].iter().any(|w| w.path == v.path) {
            return Err(err(
                "variables",
                format!("variable `{}` is listed twice; list it once", v.path),
            ));
        }
        if let Some(why) = not_the_concepts(opt, template, v.path.as_str()) {
            return Err(plan
                .file
                .error_at("Variable(", i, format!("optimize: variable `{}` {why}", v.path)));
        }
        // both bounds must be valid hardware for every run of the concept
        for x in [v.low, v.high] {
            for r in template {
                let mut p = r.params.clone();
                p.set(v.path.as_str(), x).and_then(|_| p.validate()).map_err(|e| {
                    plan.file.error_at(
                        "Variable(",
                        i,
                        format!("optimize: variable `{}` at its bound {x}: {e}", v.path),
                    )
                })?;
            }
        }
    }
    Ok(())
}

/// Every corner of the box valid hardware (rules that link two parameters).
fn check_corners(plan: &Plan, opt: &Optimize, template: &[&RunSpec]) -> Result<(), StudyError> {
    let err = |needle: &str, message: String| field_error(plan, needle, message);
    // every corner of the box must be valid hardware too (rules that link two parameters)
    let n = opt.variables.len();
    for corner in 0..(1usize << n) {
        let x = corner_x(opt, corner);
        for r in template {
            let mut p = r.params.clone();
            let set: Result<(), _> = opt
                .variables
                .iter()
                .zip(&x)
                .try_for_each(|(v, x)| p.set(v.path.as_str(), *x));
            set.and_then(|_| p.validate()).map_err(|e| {
                err(
                    "variables",
                    format!(
                        "the corner {} of the box is not valid hardware: {e}; narrow the bounds",
                        opt.variables
                            .iter()
                            .zip(&x)
                            .map(|(v, x)| format!("{} = {x}", v.path))
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                )
            })?;
        }
    }
    Ok(())
}

/// Why `path` does not belong to the concept, if it does not: it is a
/// parameter of a mitigation element ([`crate::params::ELEMENTS`]) the concept as written
/// does not have, so optimising it would add hardware the concept does not
/// have (an isolator to an absorber). The tool's own parameters (such as
/// `hammer.mass_kg`) and the shares of the axial path belong to every concept.
fn not_the_concepts(opt: &Optimize, template: &[&RunSpec], path: &str) -> Option<String> {
    let (switch, _, name) = crate::params::ELEMENTS
        .iter()
        .find(|(_, paths, _)| paths.iter().any(|p| path.starts_with(p)))?;
    let has = template
        .iter()
        .any(|r| r.params.get(switch).ok().flatten().is_some_and(|v| v != 0.0));
    (!has).then(|| {
        format!(
            "is a parameter of {name}, which concept `{}` does not have: optimising it would add that hardware to \
             the concept; optimise the concept's own parameters, or a concept that has {name}",
            opt.concept
        )
    })
}

/// Each constraint's limit in range, and defined for the concept.
fn check_constraints(plan: &Plan, opt: &Optimize, template: &[&RunSpec]) -> Result<(), StudyError> {
    let err = |needle: &str, message: String| field_error(plan, needle, message);
    if let Some(m) = Constraint::listed_twice(&opt.constraints) {
        return Err(err("constraints", m));
    }
    for c in &opt.constraints {
        if matches!(c, Constraint::IsolatorTravelMm(_))
            && template.iter().all(|r| r.params.mitigation.isolator_hz == 0.0)
            && !opt
                .variables
                .iter()
                .any(|v| v.path.as_str() == "mitigation.isolator_hz")
        {
            return Err(err(
                "constraints",
                format!(
                    "constraint {c:?}: concept `{}` has no carrier isolator, so its travel is not defined; remove the \
                     constraint or add AxialIsolator to the concept",
                    opt.concept
                ),
            ));
        }
        if matches!(c, Constraint::IsolatorTravelMm(_))
            && opt
                .variables
                .iter()
                .any(|v| v.path.as_str() == "mitigation.isolator_hz" && v.low <= 0.0)
        {
            return Err(err(
                "constraints",
                format!(
                    "constraint {c:?} with variable `mitigation.isolator_hz` down to 0: at 0 Hz there is no isolator \
                     and its travel is not defined; give the variable a low bound above 0"
                ),
            ));
        }
        if matches!(c, Constraint::AddedMassKg(_))
            && template
                .iter()
                .all(|r| r.params.mitigation.axial_absorber_mass_kg == 0.0)
            && !opt
                .variables
                .iter()
                .any(|v| v.path.as_str() == "mitigation.axial_absorber_mass_kg")
        {
            return Err(err(
                "constraints",
                format!(
                    "constraint {c:?}: concept `{}` adds no mass (no axial absorber), so the constraint always holds; \
                     remove it",
                    opt.concept
                ),
            ));
        }
        if let Some(m) = c.limit_problem() {
            return Err(err("constraints", m));
        }
    }
    Ok(())
}

/// The cost of an optimisation: the plan's estimate scaled from its runs as
/// written to the baseline's runs and the budget's, and, for a study
/// without an error estimate, the rerun of the best design and the baseline
/// with it.
pub fn estimate(plan: &Plan, opt: &Optimize, per_design: usize) -> crate::study::expand::budget::Estimate {
    let base = plan.runs.iter().filter(|r| r.variant == BASELINE).count();
    let designs = opt.budget_runs / per_design.max(1);
    let study = &plan.file.study;
    let rerun = if study.error_estimate || study.replicas.is_some() {
        0
    } else {
        base + per_design
    };
    // a design costs what its dearest corner does (a variable may set the step or the duration)
    let corner = corner_scale(plan, opt);
    let rerun_cost = (base as f64 + per_design as f64 * corner)
        * crate::study::expand::budget::error_estimate_factor(true, study.error_levels)
        * f64::from(u8::from(rerun > 0));
    let runs = (base + designs * per_design + rerun) as f64;
    // the plan's estimate is of runs without the error estimate when the study has none
    let scale = (base as f64 + (designs * per_design) as f64 * corner + rerun_cost) / plan.runs.len().max(1) as f64;
    let e = plan.estimate;
    crate::study::expand::budget::Estimate {
        runs: runs as u128,
        steps: (e.steps as f64 * scale) as u128,
        cpu_s: e.cpu_s * scale,
        wall_s: e.wall_s * scale,
        ..e
    }
}

/// What a design costs at the dearest corner of the box against the design
/// as written (≥ 1 where a variable sets the step, the duration or the
/// form's cost; 1 where none does): the cost of its runs' steps at each
/// corner, as the sweeps are costed run by run.
fn corner_scale(plan: &Plan, opt: &Optimize) -> f64 {
    let cost = |p: &crate::params::Params| p.steps() as f64 * crate::study::expand::budget::ns_per_step(p);
    let template = template(plan, opt);
    let written: f64 = template.iter().map(|r| cost(&r.params)).sum();
    if written.is_nan() || written <= 0.0 {
        return 1.0;
    }
    let n = opt.variables.len().min(16);
    (0..(1usize << n))
        .map(|corner| {
            let x = corner_x(opt, corner);
            template
                .iter()
                .map(|r| {
                    let mut p = r.params.clone();
                    for (v, x) in opt.variables.iter().zip(&x) {
                        // a corner that is not valid hardware was refused by `check`
                        let _ = p.set(v.path.as_str(), *x);
                    }
                    cost(&p)
                })
                .sum::<f64>()
                / written
        })
        .fold(1.0f64, f64::max)
}
