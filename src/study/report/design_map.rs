//! The design map of an optimisation: the objective and each constraint
//! over the first two variables (the others at the best design), as the
//! surrogates fitted to every design computed predict them (the global
//! search's own model, fitted once in [`Found`]), with the feasible region (every constraint predicted to hold
//! with probability ≥ 1/2), the designs run, the optimum and the study's
//! concepts as written marked; `design_map.csv` holds the same grid.

use crate::study::analysis::global::to_unit;
use crate::study::analysis::optimize::search_problem;
use crate::study::expand::optimize::Optimize;
use crate::study::expand::{Plan, BASELINE};
use crate::study::report::content::Figures;
use crate::study::report::optimization::Found;
use crate::study::report::plots::{self, MapGrid, MapMark};
use crate::study::store::names;
use crate::study::StudyError;
use polars::prelude::*;
use std::path::Path;

/// Grid points along the first and the second variable.
pub const MAP_X: usize = 30;
pub const MAP_Y: usize = 24;

/// The surrogates' predictions on the grid: `[j][i]` at `(xs[i], ys[j])`.
pub struct DesignMap {
    pub xs: Vec<f64>,
    pub ys: Vec<f64>,
    /// The objective's predicted mean and standard deviation.
    pub objective: Vec<Vec<(f64, f64)>>,
    /// Each constraint's predicted value (its unit), `[k][j][i]`.
    pub constraints: Vec<Vec<Vec<f64>>>,
    /// The probability that every constraint holds.
    pub feasible: Vec<Vec<f64>>,
    /// The variables beyond the first two, fixed at the best design's values.
    pub fixed: Vec<(String, f64)>,
}

fn linspace(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    (0..n).map(|k| lo + (hi - lo) * k as f64 / (n - 1) as f64).collect()
}

/// The map of a search: `None` with fewer than two variables, fewer than
/// three designs computed, or no surrogate of the objective.
pub fn map(opt: &Optimize, s: &Found) -> Option<DesignMap> {
    if opt.variables.len() < 2 {
        return None;
    }
    let problem = search_problem(opt, 1);
    if s.designs.iter().filter(|d| d.value.objective.is_finite()).count() < 3 {
        return None;
    }
    let sur = s.surrogates.as_ref()?;
    let gp = sur.objective.as_ref()?;
    let (vx, vy) = (&opt.variables[0], &opt.variables[1]);
    let xs = linspace(vx.low, vx.high, MAP_X);
    let ys = linspace(vy.low, vy.high, MAP_Y);
    // the other variables at the best design (else the box's centre)
    let at: Vec<f64> = opt
        .variables
        .iter()
        .enumerate()
        .map(|(k, v)| s.best.map_or(0.5 * (v.low + v.high), |b| s.designs[b].x[k]))
        .collect();
    let point = |x: f64, y: f64| {
        let mut p = at.clone();
        p[0] = x;
        p[1] = y;
        to_unit(&p, &problem.bounds)
    };
    let objective = ys
        .iter()
        .map(|y| xs.iter().map(|x| gp.predict(&point(*x, *y))).collect())
        .collect();
    let constraints = opt
        .constraints
        .iter()
        .zip(&sur.margins)
        .map(|(c, g)| {
            ys.iter()
                .map(|y| {
                    xs.iter()
                        .map(|x| {
                            g.as_ref()
                                .map_or(f64::NAN, |g| c.value_of_margin(g.predict(&point(*x, *y)).0))
                        })
                        .collect()
                })
                .collect()
        })
        .collect();
    let feasible = ys
        .iter()
        .map(|y| xs.iter().map(|x| sur.feasibility(&point(*x, *y))).collect())
        .collect();
    Some(DesignMap {
        xs,
        ys,
        objective,
        constraints,
        feasible,
        fixed: opt.variables[2..]
            .iter()
            .zip(&at[2..])
            .map(|(v, x)| (v.path.to_string(), *x))
            .collect(),
    })
}

/// `design_map.csv`: one row per grid point.
pub fn frame(opt: &Optimize, m: &DesignMap) -> Result<DataFrame, StudyError> {
    let mut xs = vec![];
    let mut ys = vec![];
    let mut mean = vec![];
    let mut sd = vec![];
    let mut pf = vec![];
    let mut cons: Vec<Vec<f64>> = vec![vec![]; opt.constraints.len()];
    for (j, y) in m.ys.iter().enumerate() {
        for (i, x) in m.xs.iter().enumerate() {
            xs.push(*x);
            ys.push(*y);
            mean.push(m.objective[j][i].0);
            sd.push(m.objective[j][i].1);
            pf.push(m.feasible[j][i]);
            for (k, c) in cons.iter_mut().enumerate() {
                c.push(m.constraints[k][j][i]);
            }
        }
    }
    let n = xs.len();
    let label = opt.objective.metric.label();
    let mut cols = vec![
        Column::new(opt.variables[0].path.as_str().into(), xs),
        Column::new(opt.variables[1].path.as_str().into(), ys),
        Column::new(format!("predicted_{label}_m_s2").into(), mean),
        Column::new(format!("predicted_{label}_sd_m_s2").into(), sd),
    ];
    for (c, v) in opt.constraints.iter().zip(cons) {
        cols.push(Column::new(
            format!("predicted_{}", c.column().trim_start_matches("margin_")).into(),
            v,
        ));
    }
    cols.push(Column::new("probability_feasible".into(), pf.clone()));
    cols.push(Column::new(
        "feasible".into(),
        pf.iter().map(|p| *p >= 0.5).collect::<Vec<_>>(),
    ));
    Ok(DataFrame::new(n, cols)?)
}

/// The study's concepts as written (every variant but the baseline, not
/// the search's designs: the study expanded again as written) at their
/// values of the map's two variables.
pub fn marks(plan: &Plan, opt: &Optimize) -> Vec<MapMark> {
    let (a, b) = (opt.variables[0].path.as_str(), opt.variables[1].path.as_str());
    let Ok(plan) = crate::study::expand::plan(plan.file.clone()) else {
        return vec![];
    };
    plan.variants
        .iter()
        .filter(|v| v.name != BASELINE)
        .filter_map(|v| {
            let r = plan.runs.iter().find(|r| r.variant == v.name)?;
            let x = r.params.get(a).ok().flatten()?;
            let y = r.params.get(b).ok().flatten()?;
            Some(MapMark {
                x,
                y,
                label: v.name.clone(),
            })
        })
        .collect()
}

/// The map's figures: the objective, then each constraint.
pub fn figures(plan: &Plan, opt: &Optimize, s: &Found, m: &DesignMap, dir: &Path) -> Result<Figures, StudyError> {
    let mut figures = Figures { items: vec![] };
    let designs: Vec<(f64, f64)> = s.designs.iter().map(|d| (d.x[0], d.x[1])).collect();
    let optimum = s.best.map(|b| (s.designs[b].x[0], s.designs[b].x[1]));
    let marks = marks(plan, opt);
    let (xd, yd) = (opt.variables[0].path.to_string(), opt.variables[1].path.to_string());
    let feasible: Vec<Vec<bool>> = m
        .feasible
        .iter()
        .map(|r| r.iter().map(|p| *p >= 0.5).collect())
        .collect();
    let fixed = if m.fixed.is_empty() {
        String::new()
    } else {
        format!(
            " ({} at the best design)",
            m.fixed
                .iter()
                .map(|(p, x)| format!("{p} = {}", crate::study::format::num(Some(*x), 4)))
                .collect::<Vec<_>>()
                .join(", ")
        )
    };
    let label = opt.objective.metric.label();
    let grid = MapGrid {
        xs: m.xs.clone(),
        ys: m.ys.clone(),
        values: m.objective.iter().map(|r| r.iter().map(|v| v.0).collect()).collect(),
        feasible: feasible.clone(),
    };
    plots::design_map(
        &dir.join(names::MAP_FIGURE),
        &format!("Predicted {label} (m/s²) over the design box{fixed}"),
        &xd,
        &yd,
        label,
        &grid,
        &designs,
        optimum,
        &marks,
    )?;
    figures.items.push((
        names::MAP_FIGURE.into(),
        format!(
            "The design map: the objective {label} as the surrogate fitted to the {} designs run predicts it over the \
             box{fixed}; grey where the probability that every constraint holds is below 1/2, dots the designs run, the ring the optimum, crosses the study's concepts as written; the grid is \
             in `{}`",
            s.designs.len(),
            names::DESIGN_MAP
        ),
    ));
    for (k, c) in opt.constraints.iter().enumerate() {
        let values = m.constraints[k].clone();
        if values.iter().flatten().all(|v| !v.is_finite()) {
            continue;
        }
        let broken: Vec<Vec<bool>> = values
            .iter()
            .map(|r| {
                r.iter()
                    .map(|v| {
                        let margin = if c.value_of_margin(1.0) > c.limit() {
                            v - c.limit()
                        } else {
                            c.limit() - v
                        };
                        margin >= 0.0
                    })
                    .collect()
            })
            .collect();
        let column = c.column().trim_start_matches("margin_").to_string();
        let stem = names::form_figure(names::MAP_FIGURE, &column);
        plots::design_map(
            &dir.join(&stem),
            &format!("Predicted {} over the design box{fixed}", c.describe()),
            &xd,
            &yd,
            &column,
            &MapGrid {
                xs: m.xs.clone(),
                ys: m.ys.clone(),
                values,
                feasible: broken,
            },
            &designs,
            optimum,
            &marks,
        )?;
        figures.items.push((
            stem,
            format!(
                "The constraint {} as its surrogate predicts it over the box; grey where it is predicted broken",
                c.describe()
            ),
        ));
    }
    Ok(figures)
}
