//! Every variant's changes against its reference from the replicas of its
//! runs ([`crate::uncertainty`]): per operator, the change taken replica by
//! replica (baseline and variant share their nudges: common random
//! numbers), a step bias counted where both were also checked
//! ([`crate::simulation::BiasCheck`]) and found to differ; then the mean over operators with its standard error and the
//! spread over operators apart, and the verdict. The ranking, its ties, the
//! tightening guard (each operator's ratio with its variant's pooled
//! scatter), the Answer, V&V 20's u_num and the optimiser read it; nothing
//! else computes an uncertainty of a change.

use crate::simulation::{Replicas, TighteningMetric};
use crate::study::expand::Plan;
use crate::study::run::result::RunResult;
use crate::uncertainty::{self, Interval, OverOperators, Regimes, StepBias, Verdict};
use std::collections::HashMap;

/// Index of a_hv among [`crate::simulation::REPLICA_VALUES`].
pub const A_HV: usize = 3;

/// One quantity's change over the operators, %.
#[derive(Debug, Clone, PartialEq)]
pub struct Change {
    /// Mean change over operators (variant/reference − 1, %), its standard
    /// error and the lowest and highest operator's change.
    pub over: OverOperators,
    /// The verdict on `over.mean` against the practical threshold.
    pub verdict: Verdict,
    /// Each operator's change, in the order of the variant's runs.
    pub per_operator: Vec<(String, Interval)>,
    /// The change's step bias, pooled over its operators (empty where not
    /// every operator's variant and reference were checked).
    pub step_bias: Vec<StepBias>,
}

/// A variant's changes against its reference, and what its replicas say.
#[derive(Debug, Clone, PartialEq)]
pub struct VariantChanges {
    /// Wh RMS x, y, z and a_hv ([`crate::simulation::REPLICA_VALUES`] 0–3).
    pub values: [Option<Change>; 4],
    /// The rank metric's value (mean over operators of the replica means) with its uncertainty.
    pub rank_metric: Option<Interval>,
    /// Replicas per configuration.
    pub replicas: usize,
    /// Operators whose variant replicas fall into two blow patterns (a_hv).
    pub regimes: Vec<(String, Regimes)>,
}

impl VariantChanges {
    pub fn a_hv(&self) -> Option<&Change> {
        self.values[A_HV].as_ref()
    }
}

/// The changes of every variant of `plan` with replicated runs, by variant
/// name, from `results` (one form's: at most one run per variant and hand);
/// empty when the runs carry no replicas.
pub fn changes(plan: &Plan, results: &[RunResult], rank_value: usize) -> HashMap<String, VariantChanges> {
    let by_key: HashMap<(&str, &str), &RunResult> = results
        .iter()
        .map(|r| ((r.variant.as_str(), r.hand.as_str()), r))
        .collect();
    let mut out = HashMap::new();
    for v in &plan.variants {
        let runs: Vec<(&RunResult, &Replicas)> = results
            .iter()
            .filter(|r| r.variant == v.name)
            .filter_map(|r| Some((r, r.replicas()?)))
            .collect();
        let Some(count) = runs.first().map(|(_, rep)| rep.at_dt.len()) else {
            continue;
        };
        let pairs: Vec<(&str, &Replicas, &Replicas)> = runs
            .iter()
            .filter_map(|(r, rep)| {
                let base = by_key.get(&(v.reference.as_str(), r.hand.as_str()))?;
                Some((r.hand.as_str(), *rep, base.replicas()?))
            })
            .collect();
        let values = std::array::from_fn(|k| change_of(&pairs, k, count));
        let per_operator: Option<Vec<Interval>> = runs
            .iter()
            .map(|(_, rep)| uncertainty::of_replicas(&rep.at_dt(rank_value)))
            .collect();
        let rank_metric = per_operator
            .and_then(|p| uncertainty::over_operators(&p))
            .map(|o| o.mean);
        let regimes = runs
            .iter()
            .filter_map(|(r, rep)| Some((r.hand.clone(), uncertainty::regimes(&rep.at_dt(A_HV))?)))
            .collect();
        out.insert(
            v.name.clone(),
            VariantChanges {
                values,
                rank_metric,
                replicas: count,
                regimes,
            },
        );
    }
    out
}

/// Value `k`'s change over the operators of `pairs` (hand, variant,
/// reference): each operator's paired change, then their mean over
/// operators; where both runs of every operator were checked for a step
/// bias, the change's bias is the mean over operators of each one's
/// difference between its change and the check's (a systematic error of
/// the concept, common to its operators), counted where that mean exceeds
/// its own uncertainty and else bounded by it.
fn change_of(pairs: &[(&str, &Replicas, &Replicas)], k: usize, replicas: usize) -> Option<Change> {
    let mut per_operator = Vec::new();
    let mut differences = Vec::new();
    let mut factor = None;
    for (hand, var, base) in pairs {
        let change = uncertainty::paired_change_pct(&base.at_dt(k), &var.at_dt(k))?;
        // an operator whose check has no usable change leaves the bias unchecked, not the operator out
        let checked = var.check.as_ref().zip(base.checked(k)).zip(var.checked(k));
        if let Some(((vc, b), v)) = checked {
            if let Some(fine) = check_change(&b, &v, &change) {
                differences.push(uncertainty::check_difference(&change, &fine));
                factor = Some(vc.kind.bias_per_difference());
            }
        }
        per_operator.push((hand.to_string(), change));
    }
    let intervals: Vec<Interval> = per_operator.iter().map(|(_, i)| *i).collect();
    let mut over = uncertainty::over_operators(&intervals)?;
    let mut step_bias = Vec::new();
    let mut fixed_var = 0.0;
    if let (Some(factor), true) = (factor, differences.len() == per_operator.len()) {
        let bias = pooled_bias(&differences, factor);
        over.mean = bias.applied(over.mean);
        if bias.found {
            fixed_var = bias.bias() * bias.bias();
        }
        step_bias.push(bias);
    }
    Some(Change {
        verdict: uncertainty::verdict(&over.mean, uncertainty::NO_EFFECT_PCT, replicas, fixed_var),
        over,
        per_operator,
        step_bias,
    })
}

/// The mean of a check's values with the scatter of the replicas they were
/// run beside (`replicas`: one replica's scatter is the replicas' standard
/// error times √R; a single check run has no scatter of its own): `None`
/// when there is no value or one is not finite.
fn check_interval(values: &[f64], replicas: &Interval) -> Option<Interval> {
    let n = values.len() as f64;
    if n == 0.0 || values.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let sd = replicas.u * (replicas.df + 1.0).sqrt();
    Some(Interval {
        value: values.iter().sum::<f64>() / n,
        u: sd / n.sqrt(),
        df: replicas.df,
    })
}

/// The check's change of one operator: its paired changes with the scatter
/// of the operator's change at dt (`None` when a reference value is not
/// positive or a value not finite).
fn check_change(base: &[f64], var: &[f64], at_dt: &Interval) -> Option<Interval> {
    if base.iter().any(|b| b.is_nan() || *b <= 0.0) {
        return None;
    }
    let changes: Vec<f64> = base.iter().zip(var).map(|(b, v)| 100.0 * (v / b - 1.0)).collect();
    check_interval(&changes, at_dt)
}

/// The step bias common to the operators: the mean of their differences
/// between change and check, its uncertainty √Σu²/n (Welch), found where it
/// exceeds its own 95 % half-width; `factor` scales a difference to the
/// bias at the study's step.
fn pooled_bias(differences: &[Interval], factor: f64) -> StepBias {
    let mean = uncertainty::over_operators(differences)
        .map(|o| o.mean)
        .unwrap_or(Interval {
            value: 0.0,
            u: 0.0,
            df: f64::INFINITY,
        });
    StepBias::from_difference(mean, factor)
}

/// The tightening metric's ratio to the reference's, replica by replica
/// (`None` when the reference lacks the metric).
pub fn tightening_ratio(metric: TighteningMetric, var: &Replicas, base: &Replicas) -> Option<Interval> {
    let k = match metric {
        TighteningMetric::EnergyPerBlow => 4,
        TighteningMetric::PeakTorque => 5,
        TighteningMetric::TimeToTarget => 7,
    };
    let (v, b) = (var.at_dt(k), base.at_dt(k));
    if v.len() != b.len() {
        return None;
    }
    let finite = |x: f64| x.is_finite().then_some(x);
    let ratios: Option<Vec<f64>> = v
        .iter()
        .zip(&b)
        .map(|(v, b)| metric.ratio(finite(*v), finite(*b)))
        .collect();
    uncertainty::of_replicas(&ratios?)
}

/// Per-run intervals (parallel to `results`) with the replica scatter of
/// each variant's runs in one form pooled over its operators
/// ([`uncertainty::pooled`]).
pub fn pooled_by_variant(results: &[RunResult], per_run: &[Option<Interval>]) -> Vec<Option<Interval>> {
    let mut out = per_run.to_vec();
    let mut groups: HashMap<(&str, &str), Vec<usize>> = HashMap::new();
    for (k, r) in results.iter().enumerate() {
        if per_run[k].is_some() {
            groups.entry((r.variant.as_str(), r.form.as_str())).or_default().push(k);
        }
    }
    for ks in groups.values() {
        let per: Vec<Interval> = ks.iter().filter_map(|k| per_run[*k]).collect();
        for (k, i) in ks.iter().zip(uncertainty::pooled(&per)) {
            out[*k] = Some(i);
        }
    }
    out
}

/// A configuration's value `k` from its replicas, with its step bias
/// counted where it was checked: the value the validation compares with a
/// measurement, and its numerical uncertainty.
pub fn value_of(replicas: &Replicas, k: usize) -> Option<(Interval, Option<StepBias>)> {
    let coarse = uncertainty::of_replicas(&replicas.at_dt(k))?;
    let check = replicas
        .check
        .as_ref()
        .zip(replicas.checked(k).and_then(|v| check_interval(&v, &coarse)));
    let Some((check, fine)) = check else {
        return Some((coarse, None));
    };
    let bias = StepBias::from_difference(
        uncertainty::check_difference(&coarse, &fine),
        check.kind.bias_per_difference(),
    );
    Some((bias.applied(coarse), Some(bias)))
}

/// A run's uncertainty of value `k` of [`crate::simulation::REPLICA_VALUES`]
/// (Wh RMS x, y, z, a_hv, then the per-blow quantities), % of the value, as
/// the error bars and the ties read it: with replicas, the 95 % half-width
/// over them (the step bias counted where checked); with an error estimate
/// (Wh RMS and a_hv only), √(err² + (2·stat)²) of the discretization error
/// and the window's statistical error, both read at about 95 %; else `None`.
pub fn uncertainty_pct(r: &RunResult, k: usize) -> Option<f64> {
    if let Some(rep) = r.replicas() {
        return value_of(rep, k).map(|(i, _)| 100.0 * i.half_width() / i.value.abs());
    }
    if k > A_HV {
        return None;
    }
    let c = r.computed()?;
    let e = c.errors.as_ref()?;
    let err = if k < 3 { e.wh_rms[k] } else { e.a_hv }?.err_pct;
    let stat = if k < 3 {
        c.metrics.wh_rms_stat_pct.map(|s| s.to_array()[k])
    } else {
        c.metrics.a_hv_stat_pct
    };
    Some((err * err + (2.0 * stat.unwrap_or(0.0)).powi(2)).sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn reps(a_hv: &[f64]) -> Replicas {
        Replicas {
            nudges: vec![0.0; a_hv.len()],
            at_dt: a_hv
                .iter()
                .map(|a| [1.0, 1.0, 1.0, *a, 2.0, 3.0, 4.0, f64::NAN])
                .collect(),
            check: None,
        }
    }

    /// Common random numbers: a variant that moves every replica of its
    /// reference by the same factor changes by that factor with no
    /// uncertainty, however much the replicas scatter.
    #[test]
    fn a_paired_change_cancels_the_shared_scatter() {
        let base = reps(&[10.0, 12.0, 8.0]);
        let var = reps(&[6.0, 7.2, 4.8]);
        let c = change_of(&[("a", &var, &base), ("b", &var, &base)], A_HV, 3).unwrap();
        assert!((c.over.mean.value + 40.0).abs() < 1e-9, "{c:?}");
        assert!(c.over.mean.u < 1e-9);
        assert!(matches!(c.verdict, Verdict::Changes { .. }));
    }

    /// A step bias found in the change (the same in every operator) is
    /// counted: the interval widens by it and covers the checked change;
    /// a check that agrees within the scatter only bounds it.
    #[test]
    fn a_found_step_bias_widens_the_change() {
        use crate::simulation::{BiasCheck, StepCheck};
        let base = reps(&[10.0, 10.1, 9.9]);
        let var = reps(&[6.0, 6.1, 5.9]);
        let without = change_of(&[("a", &var, &base), ("b", &var, &base)], A_HV, 3).unwrap();
        let checked = |r: &Replicas, a_hv: f64| {
            let mut r = r.clone();
            r.check = Some(StepCheck {
                kind: BiasCheck::Converged,
                values: reps(&[a_hv]).at_dt,
            });
            r
        };
        let (base_c, var_c) = (checked(&base, 10.0), checked(&var, 7.0));
        let with = change_of(&[("a", &var_c, &base_c), ("b", &var_c, &base_c)], A_HV, 3).unwrap();
        assert!(with.step_bias[0].found, "{with:?}");
        assert!((with.step_bias[0].bias() + 10.0).abs() < 0.01, "{with:?}");
        assert!(with.over.mean.covers(-30.0) && !without.over.mean.covers(-30.0));
        assert_eq!(with.over.mean.value, without.over.mean.value);
        let var_same = checked(&var, 6.0);
        let same = change_of(&[("a", &var_same, &base_c), ("b", &var_same, &base_c)], A_HV, 3).unwrap();
        assert!(!same.step_bias[0].found);
        assert!(same.over.mean.half_width() < with.over.mean.half_width());
    }

    #[test]
    fn a_tightening_ratio_is_taken_replica_by_replica() {
        let base = reps(&[1.0, 1.0]);
        let mut var = reps(&[1.0, 1.0]);
        var.at_dt[0][4] = 1.8;
        var.at_dt[1][4] = 1.6;
        let i = tightening_ratio(TighteningMetric::EnergyPerBlow, &var, &base).unwrap();
        assert!((i.value - 0.85).abs() < 1e-12 && i.df == 1.0, "{i:?}");
        assert!(tightening_ratio(TighteningMetric::TimeToTarget, &var, &base).is_none());
    }
}
