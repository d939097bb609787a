//! The report of an optimisation: the best design first (its variables,
//! objective with its error bar, each constraint's value and whether it is
//! active, the designs tied with it), then the search (method, budget, runs
//! spent, every evaluated design), `optimization.csv` and the figures (the
//! best objective against the runs spent; the objective against each
//! constraint for every design).

use crate::study::analysis::minimize::{feasible, ties_of, Evaluation, Trace};
use crate::study::analysis::optimize::{chosen, designs, search_problem, Design};
use crate::study::expand::optimize::{Constraint, Method, Optimize, Over};
use crate::study::expand::Plan;
use crate::study::format as fmt;
use crate::study::report::content::Figures;
use crate::study::report::document::{Align, Block, Section, Table, Text};
use crate::study::report::plots;
use crate::study::run::result::RunResult;
use crate::study::store::names;
use crate::study::StudyError;
use polars::prelude::*;
use std::path::Path;

/// A constraint counts as active when its margin is within this share of its limit.
const ACTIVE_SHARE: f64 = 0.02;

/// The designs read back from the runs, with the best and its ties marked.
pub struct Found {
    pub designs: Vec<Design>,
    /// Index of the best design (feasible, lowest objective).
    pub best: Option<usize>,
    /// Indices of the designs within the best one's error bar (the best included).
    pub ties: Vec<usize>,
    /// The best feasible objective after each design.
    pub convergence: Vec<f64>,
    /// The baseline's objective, computed as a design's.
    pub baseline: crate::study::analysis::minimize::Value,
    /// The global search's surrogate at the best design.
    pub prediction: Option<Prediction>,
    /// The surrogates fitted to the designs computed (the global search's
    /// answer and the design map read them; none for COBYLA over one variable).
    pub surrogates: Option<crate::study::analysis::global::Surrogates>,
}

/// The surrogate's prediction of the objective at a design, m/s²: its mean
/// and standard deviation, and the scatter between neighbouring designs no
/// error bar explains (the fitted nugget's standard deviation).
#[derive(Debug, Clone, Copy)]
pub struct Prediction {
    pub mean: f64,
    pub sd: f64,
    pub nugget_sd: f64,
}

/// Reads the search back from the runs (the same function the search ran)
/// and the design it answers with ([`chosen`]).
pub fn searched(plan: &Plan, opt: &Optimize, results: &[RunResult]) -> Found {
    let designs = designs(plan, opt, results);
    let evaluations: Vec<Evaluation> = designs.iter().map(|d| d.evaluation()).collect();
    // the surrogates fitted once: the global search's answer, its prediction and the design map read them
    let problem = search_problem(opt, 1);
    // (beyond the global search's largest number of designs a fit would take hours: a COBYLA search that
    // long gets no design map)
    let surrogates = ((opt.method == Method::Global || opt.variables.len() >= 2)
        && evaluations.len() <= crate::study::expand::optimize::MAX_GLOBAL_DESIGNS)
        .then(|| crate::study::analysis::global::fit(&problem, &evaluations, false));
    let best = chosen(opt, &evaluations, surrogates.as_ref());
    let ties = best.map_or(vec![], |b| ties_of(&evaluations, b));
    let prediction = match (opt.method, best, surrogates.as_ref().and_then(|s| s.objective.as_ref())) {
        (Method::Global, Some(b), Some(g)) => {
            let (m, sd) = g.predict(&crate::study::analysis::global::to_unit(
                &evaluations[b].x,
                &problem.bounds,
            ));
            Some(Prediction {
                mean: m,
                sd,
                nugget_sd: g.nugget_sd(),
            })
        }
        _ => None,
    };
    Found {
        baseline: crate::study::analysis::optimize::baseline_value(plan, opt, results).0,
        convergence: Trace { evaluations }.convergence(),
        designs,
        best,
        ties,
        prediction,
        surrogates,
    }
}

/// `optimization.csv`: one row per design.
pub fn frame(opt: &Optimize, s: &Found) -> Result<DataFrame, StudyError> {
    let n = s.designs.len();
    let mut cols: Vec<Column> = vec![Column::new(
        "design".into(),
        s.designs.iter().map(|d| d.variant.clone()).collect::<Vec<_>>(),
    )];
    for (k, v) in opt.variables.iter().enumerate() {
        cols.push(Column::new(
            v.path.as_str().into(),
            s.designs.iter().map(|d| d.x.get(k).copied()).collect::<Vec<_>>(),
        ));
    }
    cols.push(Column::new(
        format!("objective_{}_m_s2", opt.objective.metric.label()).into(),
        s.designs.iter().map(|d| d.value.objective).collect::<Vec<_>>(),
    ));
    cols.push(Column::new(
        "objective_err_m_s2".into(),
        s.designs.iter().map(|d| d.value.error).collect::<Vec<_>>(),
    ));
    for (k, c) in opt.constraints.iter().enumerate() {
        cols.push(Column::new(
            c.column().trim_start_matches("margin_").into(),
            s.designs.iter().map(|d| d.constraint_values[k]).collect::<Vec<_>>(),
        ));
        cols.push(Column::new(
            c.column().into(),
            s.designs.iter().map(|d| d.value.margins[k]).collect::<Vec<_>>(),
        ));
    }
    cols.push(Column::new(
        "regimes".into(),
        s.designs
            .iter()
            .map(|d| {
                d.regimes
                    .iter()
                    .map(|(f, h, g)| {
                        let who = if f.is_empty() { h.clone() } else { format!("{f}/{h}") };
                        format!("{who}: {}", g.label())
                    })
                    .collect::<Vec<_>>()
                    .join("; ")
            })
            .collect::<Vec<_>>(),
    ));
    cols.push(Column::new(
        "feasible".into(),
        s.designs
            .iter()
            .map(|d| feasible(d.value.objective, &d.value.margins))
            .collect::<Vec<_>>(),
    ));
    cols.push(Column::new(
        "best".into(),
        (0..n).map(|i| s.best == Some(i)).collect::<Vec<_>>(),
    ));
    cols.push(Column::new(
        "tie".into(),
        (0..n).map(|i| s.ties.contains(&i)).collect::<Vec<_>>(),
    ));
    Ok(DataFrame::new(n, cols)?)
}

/// Whether a constraint is active at a design: its margin within
/// [`ACTIVE_SHARE`] of its limit.
fn active(c: &Constraint, margin: f64) -> bool {
    let limit = c.limit();
    margin.abs() <= ACTIVE_SHARE * limit.abs().max(1e-9)
}

/// A design's variables, `mitigation.isolator_hz = 41.2`.
fn variables(opt: &Optimize, d: &Design) -> String {
    opt.variables
        .iter()
        .zip(&d.x)
        .map(|(v, x)| format!("{} = {}", v.path, fmt::num(Some(*x), 4)))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The objective with its error bar, m/s².
fn objective(d: &Design) -> String {
    match d.value.error {
        Some(e) => format!(
            "{} ± {} m/s²",
            fmt::num(Some(d.value.objective), 3),
            fmt::num(Some(e), 3)
        ),
        None => format!("{} m/s² (no error estimate)", fmt::num(Some(d.value.objective), 3)),
    }
}

/// The first section: the best design and its constraints, the ties.
pub fn best_section(plan: &Plan, opt: &Optimize, s: &Found) -> Section {
    let mut sec = Section::new(crate::study::report::answer::HEADING);
    let over = match opt.objective.over {
        _ if opt.objective.metric == crate::study::expand::optimize::Metric::AHdPlusK => {
            "the operators as a type test declares them: their mean a_hv plus K = 1.65·s_R, one run each"
        }
        Over::Mean => "the mean over the operators",
        Over::Worst => "the worst operator",
    };
    // the forms the concept runs in (a form that does not define it has no design runs)
    let mut forms: Vec<String> = vec![];
    for r in plan
        .runs
        .iter()
        .filter(|r| r.concept == opt.concept && !r.form.is_empty())
    {
        let f = format!("`{}`", r.form);
        if !forms.contains(&f) {
            forms.push(f);
        }
    }
    let Some(b) = s.best.map(|i| &s.designs[i]) else {
        sec.push(Block::Paragraph(no_feasible(plan, opt, s)));
        return sec;
    };
    let on_bound: Vec<&str> = opt
        .variables
        .iter()
        .zip(&b.x)
        .filter(|(v, x)| {
            let tol = 1e-3 * (v.high - v.low);
            (**x - v.low).abs() <= tol || (v.high - **x).abs() <= tol
        })
        .map(|(v, _)| v.path.as_str())
        .collect();
    sec.push(Block::Paragraph(Text::from(format!(
        "Best design of `{}` ({} of {} designs, {} runs): {}. Objective {} of {} ({}): {}, against the baseline's {}.{}",
        opt.concept,
        b.variant,
        s.designs.len(),
        plan.runs.len(),
        variables(opt, b),
        opt.objective.metric.label(),
        over,
        if forms.is_empty() {
            "the model".to_string()
        } else {
            format!("the worst of the forms {}", forms.join(", "))
        },
        objective(b),
        match s.baseline.error {
            Some(e) => format!("{} ± {} m/s²", fmt::num(Some(s.baseline.objective), 3), fmt::num(Some(e), 3)),
            None => format!("{} m/s²", fmt::num(Some(s.baseline.objective), 3)),
        },
        if on_bound.is_empty() {
            String::new()
        } else {
            format!(
                " On a bound: {}; the optimum may lie beyond it (widen the bound if the hardware allows).",
                on_bound.join(", ")
            )
        }
    ))));
    if let Some(p) = &s.prediction {
        sec.push(Block::Paragraph(Text::from(format!(
            "The global search answers with the design whose predicted objective is lowest (the lowest observed one \
             is biased low by its noise): its surrogate (a Gaussian process fitted to the {} designs computed, their \
             replicas' variance pooled as the noise) predicts {} ± {} m/s² there (95 %); the scatter between neighbouring designs that this \
             noise does not explain (the fitted nugget: a change of blow regime, a trend the surrogate cannot \
             follow) is {} m/s² (one standard deviation).",
            s.designs.iter().filter(|d| d.value.objective.is_finite()).count(),
            fmt::num(Some(p.mean), 3),
            fmt::num(Some(1.96 * p.sd), 2),
            fmt::num(Some(p.nugget_sd), 2),
        ))));
    }
    sec.push(Block::Paragraph(Text::from(regime_text(opt, s, b))));
    let mut t = Table::new(
        &["constraint", "value at the best design", "margin", "active"],
        &Align::columns("lrrl"),
    );
    for (k, c) in opt.constraints.iter().enumerate() {
        t.row(vec![
            c.describe(),
            fmt::num(Some(b.constraint_values[k]), 3),
            fmt::num(Some(b.value.margins[k]), 3),
            if active(c, b.value.margins[k]) { "yes" } else { "no" }.into(),
        ]);
    }
    if !opt.constraints.is_empty() {
        sec.push(Block::Table(t));
    }
    let mut ties = ties_text(opt, s, b);
    if !plan.file.study.error_estimate && plan.file.study.replicas.is_none() && b.value.error.is_some() {
        ties = Text::from(format!(
            "The study computes no error estimate; the best design and the baseline were run again with it \
             ({} levels), so their objectives carry error bars, and another design ties with the best when it lies \
             within the best's error bar. ",
            plan.file.study.error_levels
        ))
        .then(ties);
    }
    sec.push(Block::Paragraph(ties));
    sec
}

/// The blow regime of each operator at the best design, and how often it
/// changed between neighbouring designs.
fn regime_text(opt: &Optimize, s: &Found, b: &Design) -> String {
    let forms =
        b.regimes.iter().any(|(f, _, _)| !f.is_empty()) && b.regimes.iter().any(|(f, _, _)| f != &b.regimes[0].0);
    let at: Vec<String> = b
        .regimes
        .iter()
        .map(|(f, h, g)| {
            if forms {
                format!("{h} ({f}): {}", g.label())
            } else {
                format!("{h}: {}", g.label())
            }
        })
        .collect();
    let (changed, compared) = crate::study::analysis::optimize::regime_changes(opt, &s.designs);
    format!(
        "Blow regime at the best design (the period of the blow pattern its spectrum shows: lines at whole orders of \
         the blow rate only, or at half orders too; and whether a blow keeps its full energy, ≥ {} × the \
         baseline's, or is softened by the concept): {}. {}",
        crate::study::analysis::optimize::FULL_BLOW_RATIO,
        if at.is_empty() {
            "not known (no blows)".to_string()
        } else {
            at.join("; ")
        },
        if compared == 0 {
            String::new()
        } else if changed == 0 {
            format!("No operator changed regime between neighbouring designs ({compared} designs compared).")
        } else {
            format!(
                "At {changed} of {compared} designs an operator is in another regime than at the nearest design: \
                 there the objective can jump (column `regimes` of `optimization.csv`)."
            )
        }
    )
}

/// The first screen's paragraph when no design met every constraint: the
/// closest one and what it still violates.
fn no_feasible(plan: &Plan, opt: &Optimize, s: &Found) -> Text {
    if s.designs.iter().all(|d| !d.value.objective.is_finite()) {
        return Text::from(format!(
            "Every design of `{}` the search evaluated failed ({} designs, {} runs: their runs diverged or were \
             refused), so no design is feasible and none is best; the reasons are in the section \"Failed runs\".",
            opt.concept,
            s.designs.len(),
            plan.runs.len()
        ));
    }
    // the design that violates its worst constraint least, of those computed
    let least = s
        .designs
        .iter()
        .filter(|d| d.value.objective.is_finite())
        .max_by(|a, b| {
            let worst = |d: &Design| d.value.margins.iter().fold(f64::INFINITY, |m, v| m.min(*v));
            worst(a).total_cmp(&worst(b))
        });
    let closest = least.map_or(String::new(), |d| {
        let violated: Vec<String> = opt
            .constraints
            .iter()
            .zip(&d.constraint_values)
            .zip(&d.value.margins)
            .filter(|(_, m)| **m < 0.0)
            .map(|((c, v), _)| format!("{} ({})", c.describe(), fmt::num(Some(*v), 3)))
            .collect();
        format!(
            " The closest, {} ({}), still violates: {}.",
            d.variant,
            variables(opt, d),
            violated.join(", ")
        )
    });
    Text::from(format!(
        "None of the designs of `{}` the search evaluated satisfies every constraint ({} designs, {} runs; that \
         no design can is not proven, only these were tried).{closest} Every design's constraint values are in the \
         table below, its margins in `optimization.csv`.",
        opt.concept,
        s.designs.len(),
        plan.runs.len()
    ))
}

/// The designs tied with the best `b`.
fn ties_text(opt: &Optimize, s: &Found, b: &Design) -> Text {
    // the ties closest to the best first, the first few named (all are marked in optimization.csv)
    const NAMED_TIES: usize = 5;
    let mut others: Vec<usize> = s.ties.iter().copied().filter(|i| Some(*i) != s.best).collect();
    others.sort_by(|a, b| s.designs[*a].value.objective.total_cmp(&s.designs[*b].value.objective));
    let named: Vec<String> = others
        .iter()
        .take(NAMED_TIES)
        .map(|i| {
            format!(
                "{} ({}: {})",
                s.designs[*i].variant,
                variables(opt, &s.designs[*i]),
                objective(&s.designs[*i])
            )
        })
        .collect();
    Text::from(match others.len() {
        _ if b.value.error.is_none() => {
            "The runs carry no error estimate (`error_estimate: true`), so designs close to \
                                     the best cannot be told from it: no ties are named."
                .to_string()
        }
        0 => "No other design lies within the best one's error bar.".to_string(),
        n if n <= NAMED_TIES => format!("Tied with the best (within its error bar): {}.", named.join("; ")),
        n => format!(
            "{n} of the {} designs lie within the best one's error bar and are tied with it (column `tie` of \
         `optimization.csv`); the tied designs span {}. The closest: {}.",
            s.designs.len(),
            tie_span(opt, s),
            named.join("; ")
        ),
    })
}

/// The range of each variable over the designs tied with the best.
fn tie_span(opt: &Optimize, s: &Found) -> String {
    opt.variables
        .iter()
        .enumerate()
        .map(|(k, v)| {
            let xs = s.ties.iter().map(|i| s.designs[*i].x[k]);
            let lo = xs.clone().fold(f64::INFINITY, f64::min);
            let hi = xs.fold(f64::NEG_INFINITY, f64::max);
            format!("{} {} … {}", v.path, fmt::num(Some(lo), 3), fmt::num(Some(hi), 3))
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// The search: method, budget, every design.
pub fn search_section(opt: &Optimize, s: &Found) -> Section {
    let mut sec = Section::new("The search");
    let method = match opt.method {
        Method::Cobyla => format!(
            "COBYLA (Powell's constrained optimisation by linear approximation, the `cobyla` crate) from up to {} \
             starts (the box's centre, then a Latin hypercube drawn with seed {}; a start the budget does not reach is \
             not made), budget {} runs; each design runs every operator of every form that defines the concept. The \
             optimiser reads the objective and the constraint margins; the error bars go to the report and decide the \
             ties.",
            opt.starts, opt.seed, opt.budget_runs
        ),
        Method::Global => format!(
            "Efficient global optimisation (Jones, Schonlau & Welch 1998): {} designs of a Latin hypercube (the box's \
             centre and a hypercube drawn with seed {}) run at once, then one design at a time where the expected \
             improvement times the probability that every constraint holds is largest, on Gaussian-process surrogates \
             of the objective (each design's standard uncertainty its noise, a fitted nugget for the scatter the error \
             bars do not explain, such as a change of blow regime) and of each constraint; budget {} runs; each design \
             runs every operator of every form that defines the concept. The answer is the feasible design with the \
             lowest predicted objective.",
            crate::study::analysis::global::initial_designs(&search_problem(opt, 1)),
            opt.seed,
            opt.budget_runs
        ),
    };
    sec.push(Block::Paragraph(Text::from(format!(
        "{method} Every design is in `optimization.csv`."
    ))));
    let mut header: Vec<String> = vec!["design".into()];
    header.extend(opt.variables.iter().map(|v| v.path.to_string()));
    header.push(format!("{} (m/s²)", opt.objective.metric.label()));
    header.extend(opt.constraints.iter().map(|c| c.describe()));
    header.push("feasible".into());
    let refs: Vec<&str> = header.iter().map(String::as_str).collect();
    let align = format!(
        "l{}r{}l",
        "r".repeat(opt.variables.len()),
        "r".repeat(opt.constraints.len())
    );
    let mut t = Table::new(&refs, &Align::columns(&align));
    for d in &s.designs {
        let mut row = vec![d.variant.clone()];
        row.extend(d.x.iter().map(|x| fmt::num(Some(*x), 4)));
        row.push(objective(d).replace(" m/s²", ""));
        row.extend(d.constraint_values.iter().map(|v| fmt::num(Some(*v), 3)));
        row.push(
            if feasible(d.value.objective, &d.value.margins) {
                "yes"
            } else {
                "no"
            }
            .into(),
        );
        t.row(row);
    }
    sec.push(Block::Table(t));
    sec
}

/// The figures: convergence, and the objective against each constraint.
pub fn figures(opt: &Optimize, s: &Found, dir: &Path) -> Result<Figures, StudyError> {
    let mut figures = Figures { items: vec![] };
    let label = opt.objective.metric.label();
    let conv: Vec<plots::Marked> = s
        .convergence
        .iter()
        .enumerate()
        .filter(|(_, v)| v.is_finite())
        .map(|(k, v)| plots::Marked {
            x: (k + 1) as f64,
            y: *v,
            marked: true,
        })
        .collect();
    if !conv.is_empty() {
        plots::xy_points(
            &dir.join(names::CONVERGENCE_FIGURE),
            "Best feasible objective against the designs evaluated",
            "designs evaluated",
            &format!("best {label} (m/s²)"),
            &conv,
            true,
            None,
            ("best feasible so far", ""),
        )?;
        figures.items.push((
            names::CONVERGENCE_FIGURE.into(),
            format!("The best feasible {label} after each design the search evaluated"),
        ));
    }
    for (k, c) in opt.constraints.iter().enumerate() {
        let pts: Vec<plots::Marked> = s
            .designs
            .iter()
            .map(|d| plots::Marked {
                x: d.constraint_values[k],
                y: d.value.objective,
                marked: d.value.margins.iter().all(|m| *m >= 0.0),
            })
            .collect();
        if pts.iter().all(|p| !p.x.is_finite() || !p.y.is_finite()) {
            continue;
        }
        let limit = c.limit();
        let stem = names::form_figure(names::TRADE_FIGURE, c.column());
        plots::xy_points(
            &dir.join(&stem),
            &format!("{label} against {}", c.describe()),
            c.column().trim_start_matches("margin_"),
            &format!("{label} (m/s²)"),
            &pts,
            false,
            Some(limit),
            ("feasible design", "infeasible design"),
        )?;
        figures.items.push((
            stem,
            format!(
                "The objective against the constraint {} for every evaluated design; the vertical line is the limit",
                c.describe()
            ),
        ));
    }
    Ok(figures)
}
