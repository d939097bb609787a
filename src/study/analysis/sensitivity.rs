//! The study's sensitivity analysis: the outputs of a Morris or Sobol
//! design's runs handed to the estimators of [`crate::sensitivity`], per
//! hand and output, as rows of `sensitivity.csv`; the design itself as
//! `samples.csv` (run order, unit-cube and physical coordinates), so that
//! SALib applied to `samples.csv` and `runs.csv` reproduces the indices.

use crate::sensitivity as sa;
use crate::study::expand::spec::Sweep;
use crate::study::expand::Plan;
use crate::study::run::result::RunResult;
use crate::study::store::columns::runs as R;
use crate::study::StudyError;
use polars::prelude::*;
use std::collections::HashMap;

/// Columns of `sensitivity.csv`.
pub const COLUMNS: [&str; 7] = ["hand", "output", "parameter", "index", "value", "ci_low", "ci_high"];

/// One index of one parameter for one output and hand.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    pub hand: String,
    pub output: String,
    /// A parameter path, or `a × b` for a second-order index.
    pub parameter: String,
    /// `mu`, `mu_star`, `sigma` (Morris) or `S1`, `ST`, `S2` (Sobol).
    pub index: &'static str,
    pub value: f64,
    /// The bootstrap 95 % interval (value ∓ 1.96 bootstrap standard
    /// deviations, as SALib's `*_conf`); `None` for μ and σ.
    pub ci: Option<(f64, f64)>,
}

/// The analysis of a study's design.
#[derive(Debug, Clone)]
pub struct Analysis {
    /// `Morris` or `Sobol`.
    pub method: &'static str,
    /// The index the report ranks by (`mu_star`, `ST`).
    pub rank_index: &'static str,
    pub rows: Vec<Row>,
    /// Outputs left out for a hand, with why (a run failed or has no value).
    pub skipped: Vec<String>,
}

/// An output's value in a run.
type Output<'a> = Box<dyn Fn(&RunResult) -> Option<f64> + 'a>;

/// The outputs analysed: a_hv, the Wh RMS per axis and the tightening metric.
fn outputs(plan: &Plan) -> Vec<(&'static str, Output<'_>)> {
    let metric = plan.tightening_metric;
    vec![
        (R::A_HV, Box::new(|r: &RunResult| r.metrics().map(|m| m.a_hv))),
        (R::WH_RMS[0], Box::new(|r: &RunResult| r.metrics().map(|m| m.wh_rms.x))),
        (R::WH_RMS[1], Box::new(|r: &RunResult| r.metrics().map(|m| m.wh_rms.y))),
        (R::WH_RMS[2], Box::new(|r: &RunResult| r.metrics().map(|m| m.wh_rms.z))),
        (
            R::metric_column(metric),
            Box::new(move |r: &RunResult| r.tightening().and_then(|t| metric.value(&t))),
        ),
    ]
}

/// The indices of every output for every hand; `None` without a design.
pub fn analyze(plan: &Plan, results: &[RunResult]) -> Option<Analysis> {
    let d = plan.design.as_ref()?;
    let names: Vec<String> = d.dims().iter().map(|x| x.path.to_string()).collect();
    let (method, rank_index) = match d.sweep {
        Sweep::Morris { .. } => ("Morris", "mu_star"),
        _ => ("Sobol", "ST"),
    };
    let mut rows = vec![];
    let mut skipped = vec![];
    for hand in &plan.hands {
        let by_variant: HashMap<&str, &RunResult> = results
            .iter()
            .filter(|r| &r.hand == hand)
            .map(|r| (r.variant.as_str(), r))
            .collect();
        for (output, value) in outputs(plan) {
            let y: Option<Vec<f64>> = d
                .variants
                .iter()
                .map(|v| by_variant.get(v.as_str()).and_then(|r| value(r)))
                .collect();
            let Some(y) = y else {
                skipped.push(format!(
                    "{output} with {hand}: a run of the design failed or has no value"
                ));
                continue;
            };
            let row = |parameter: String, index: &'static str, value: f64, ci: Option<f64>| Row {
                hand: hand.clone(),
                output: output.to_string(),
                parameter,
                index,
                value,
                ci: ci.map(|c| (value - c, value + c)),
            };
            match &d.sweep {
                Sweep::Morris {
                    levels,
                    resamples,
                    seed,
                    ..
                } => {
                    for (k, m) in sa::morris_indices(&d.unit, &y, *levels, *resamples, *seed)
                        .into_iter()
                        .enumerate()
                    {
                        rows.push(row(names[k].clone(), "mu", m.mu, None));
                        rows.push(row(names[k].clone(), "mu_star", m.mu_star, Some(m.mu_star_ci)));
                        rows.push(row(names[k].clone(), "sigma", m.sigma, None));
                    }
                }
                Sweep::Sobol {
                    second_order,
                    resamples,
                    seed,
                    ..
                } => {
                    let s = sa::sobol_indices(&y, names.len(), *second_order, *resamples, *seed as u64);
                    for k in 0..names.len() {
                        rows.push(row(names[k].clone(), "S1", s.s1[k].value, Some(s.s1[k].ci)));
                        rows.push(row(names[k].clone(), "ST", s.st[k].value, Some(s.st[k].ci)));
                    }
                    for (j, k, w) in s.s2 {
                        rows.push(row(format!("{} × {}", names[j], names[k]), "S2", w.value, Some(w.ci)));
                    }
                }
                _ => {}
            }
        }
    }
    Some(Analysis {
        method,
        rank_index,
        rows,
        skipped,
    })
}

/// `sensitivity.csv`: one row per (hand, output, parameter, index).
pub fn sensitivity_frame(a: &Analysis) -> Result<DataFrame, StudyError> {
    let r = &a.rows;
    let s = |f: &dyn Fn(&Row) -> String| r.iter().map(f).collect::<Vec<_>>();
    let v = |f: &dyn Fn(&Row) -> Option<f64>| r.iter().map(f).collect::<Vec<_>>();
    Ok(DataFrame::new(
        r.len(),
        vec![
            Column::new(COLUMNS[0].into(), s(&|x| x.hand.clone())),
            Column::new(COLUMNS[1].into(), s(&|x| x.output.clone())),
            Column::new(COLUMNS[2].into(), s(&|x| x.parameter.clone())),
            Column::new(COLUMNS[3].into(), s(&|x| x.index.to_string())),
            Column::new(COLUMNS[4].into(), v(&|x| Some(x.value))),
            Column::new(COLUMNS[5].into(), v(&|x| x.ci.map(|c| c.0))),
            Column::new(COLUMNS[6].into(), v(&|x| x.ci.map(|c| c.1))),
        ],
    )?)
}

/// `samples.csv`: the design in run order, one row per run of it: `run`
/// (as in `runs.csv`), `variant`, `hand`, `design_row`, then per dimension
/// its unit-cube coordinate `u_<path>` and its physical value `<path>`.
pub fn samples_frame(plan: &Plan) -> Result<Option<DataFrame>, StudyError> {
    let Some(d) = plan.design.as_ref() else {
        return Ok(None);
    };
    let row_of: HashMap<&str, usize> = d.variants.iter().enumerate().map(|(k, v)| (v.as_str(), k)).collect();
    let runs: Vec<(&crate::study::expand::RunSpec, usize)> = plan
        .runs
        .iter()
        .filter_map(|r| row_of.get(r.variant.as_str()).map(|&k| (r, k)))
        .collect();
    let mut cols = vec![
        Column::new(
            "run".into(),
            runs.iter().map(|(r, _)| r.index as u32).collect::<Vec<_>>(),
        ),
        Column::new(
            "variant".into(),
            runs.iter().map(|(r, _)| r.variant.clone()).collect::<Vec<_>>(),
        ),
        Column::new(
            "hand".into(),
            runs.iter().map(|(r, _)| r.hand.clone()).collect::<Vec<_>>(),
        ),
        Column::new(
            "design_row".into(),
            runs.iter().map(|(_, k)| *k as u32).collect::<Vec<_>>(),
        ),
    ];
    for (i, dim) in d.dims().iter().enumerate() {
        cols.push(Column::new(
            format!("u_{}", dim.path).into(),
            runs.iter().map(|(_, k)| d.unit[*k][i]).collect::<Vec<_>>(),
        ));
    }
    for (i, dim) in d.dims().iter().enumerate() {
        cols.push(Column::new(
            dim.path.as_str().into(),
            runs.iter().map(|(_, k)| dim.at(d.unit[*k][i])).collect::<Vec<_>>(),
        ));
    }
    Ok(Some(DataFrame::new(runs.len(), cols)?))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_estimate_counts_every_output_analysed() {
        let src = r#"Study(title: "t", baseline: Baseline(preset: "fixed-anvil"), duration_s: 0.02, window_s: 0.01, hands: [Preset("sample-1")])"#;
        let file = crate::study::expand::parse_study(std::path::Path::new("t.ron"), src.into()).unwrap();
        let plan = crate::study::expand::plan(file).unwrap();
        assert_eq!(
            outputs(&plan).len() as u128,
            crate::study::expand::budget::SENSITIVITY_OUTPUTS
        );
    }
}
