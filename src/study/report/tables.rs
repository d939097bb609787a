//! The study's tables with polars: one row per run, and the ranking (a
//! group-by over the hand population joined against the baseline).

use crate::metrics::Xyz;
use crate::metrics::AXES;
use crate::simulation::Tightening;
use crate::study::analysis::changes::{uncertainty_pct, value_of};
use crate::study::expand::spec::{RankBy, TighteningMetric};
use crate::study::expand::Plan;
use crate::study::run::result::{RunResult, STATUS_OK};
use crate::study::store::columns::{ranking as K, runs as R};
use crate::study::StudyError;
use polars::prelude::*;

/// One per-blow quantity's error estimate of a run's error bars.
type PerBlowError = fn(&crate::simulation::ErrorBars) -> Option<crate::convergence::Estimate>;

fn f64_col(name: &str, v: Vec<Option<f64>>) -> Column {
    Column::new(name.into(), v)
}

/// One row per run: identity, status, metrics (m/s² and g), exposure,
/// error estimates, tightening quantities, the run against its reference,
/// the mechanism and its travels, the swept parameter values and the run
/// hash, in this column order.
pub fn runs_frame(plan: &Plan, results: &[RunResult]) -> Result<DataFrame, StudyError> {
    let mut cols = identity_columns(results, !plan.forms.is_empty());
    cols.extend(metric_columns(results));
    cols.extend(error_columns(results));
    cols.extend(tightening_columns(results));
    cols.extend(reference_columns(plan, results));
    cols.extend(mechanism_columns(plan, results));
    cols.extend(swept_columns(plan, results));
    cols.push(Column::new(
        R::HASH.into(),
        results.iter().map(|r| r.hash.clone()).collect::<Vec<_>>(),
    ));
    Ok(DataFrame::new(results.len(), cols)?)
}

/// Which run: index, variant, concept, hand, the form (for a study with
/// `forms`), status and failure reason.
fn identity_columns(results: &[RunResult], with_form: bool) -> Vec<Column> {
    let mut cols = vec![
        Column::new(
            R::RUN.into(),
            results.iter().map(|r| r.index as u32).collect::<Vec<_>>(),
        ),
        Column::new(
            R::VARIANT.into(),
            results.iter().map(|r| r.variant.clone()).collect::<Vec<_>>(),
        ),
        Column::new(
            R::CONCEPT.into(),
            results.iter().map(|r| r.concept.clone()).collect::<Vec<_>>(),
        ),
        Column::new(
            R::HAND.into(),
            results.iter().map(|r| r.hand.clone()).collect::<Vec<_>>(),
        ),
    ];
    if with_form {
        cols.push(Column::new(
            R::FORM.into(),
            results.iter().map(|r| r.form.clone()).collect::<Vec<_>>(),
        ));
    }
    cols.extend([
        Column::new(
            R::STATUS.into(),
            results.iter().map(|r| r.status_label().to_string()).collect::<Vec<_>>(),
        ),
        Column::new(
            R::REASON.into(),
            results
                .iter()
                .map(|r| r.reason().map(str::to_string))
                .collect::<Vec<_>>(),
        ),
    ]);
    cols
}

/// The vibration metrics: Wh-weighted RMS and a_hv (m/s² and g), unweighted
/// RMS, peaks, exposure, and each axis's dominant spectral peak.
fn metric_columns(results: &[RunResult]) -> Vec<Column> {
    let mut cols = vec![];
    let metric = |f: &dyn Fn(&crate::metrics::Metrics) -> f64| -> Vec<Option<f64>> {
        results.iter().map(|r| r.metrics().map(f)).collect()
    };
    let per_axis =
        |cols: &mut Vec<Column>, prefix: &str, suffix: &str, get: &dyn Fn(&crate::metrics::Metrics) -> Xyz| {
            for (k, a) in AXES.iter().enumerate() {
                cols.push(f64_col(
                    &format!("{prefix}_{a}{suffix}"),
                    metric(&|m| get(m).to_array()[k]),
                ));
            }
        };
    per_axis(&mut cols, "wh_rms", "", &|m| m.wh_rms);
    cols.push(f64_col(R::A_HV, metric(&|m| m.a_hv)));
    per_axis(&mut cols, "wh_rms", "_g", &|m| m.wh_rms_g);
    cols.push(f64_col("a_hv_g", metric(&|m| m.a_hv_g)));
    per_axis(&mut cols, "unweighted_rms", "", &|m| m.unweighted_rms);
    per_axis(&mut cols, "peak", "", &|m| m.peak);
    cols.push(f64_col(R::A8, metric(&|m| m.exposure.a8)));
    cols.push(f64_col(R::POINTS, metric(&|m| m.exposure.points)));
    cols.push(f64_col("time_to_eav_h", metric(&|m| m.exposure.time_to_eav_h)));
    cols.push(f64_col("time_to_elv_h", metric(&|m| m.exposure.time_to_elv_h)));
    for (k, a) in AXES.iter().enumerate() {
        cols.push(f64_col(
            &format!("peak_hz_{a}"),
            metric(&|m| {
                [&m.peaks_hz.x, &m.peaks_hz.y, &m.peaks_hz.z][k]
                    .first()
                    .copied()
                    .unwrap_or(f64::NAN)
            }),
        ));
    }
    cols
}

/// The discretization error of each Wh RMS and of a_hv, and how it was estimated.
fn error_columns(results: &[RunResult]) -> Vec<Column> {
    let mut cols = vec![];
    let err = |f: &dyn Fn(&crate::simulation::ErrorBars) -> Option<f64>| -> Vec<Option<f64>> {
        results
            .iter()
            .map(|r| r.computed().and_then(|c| c.errors.as_ref()).and_then(f))
            .collect()
    };
    // per metric (Wh RMS x, y, z, then a_hv): the discretization error and
    // the window's statistical error, each computed once
    let errs: Vec<Vec<Option<f64>>> = (0..4)
        .map(|k| err(&|e| if k < 3 { e.wh_rms[k] } else { e.a_hv }.map(|x| x.err_pct)))
        .collect();
    let stats: Vec<Vec<Option<f64>>> = (0..4)
        .map(|k| {
            results
                .iter()
                .map(|r| {
                    let m = r.metrics()?;
                    if k < 3 {
                        m.wh_rms_stat_pct.map(|s| s.to_array()[k])
                    } else {
                        m.a_hv_stat_pct
                    }
                })
                .collect()
        })
        .collect();
    let name = |axes: [&'static str; 3], a_hv: &'static str, k: usize| if k < 3 { axes[k] } else { a_hv };
    for (k, e) in errs.into_iter().enumerate() {
        cols.push(f64_col(name(R::WH_RMS_ERR_PCT, R::A_HV_ERR_PCT, k), e));
    }
    for (k, st) in stats.into_iter().enumerate() {
        cols.push(f64_col(name(R::WH_RMS_STAT_PCT, R::A_HV_STAT_PCT, k), st));
    }
    // the uncertainty the error bars read (`uncertainty_pct`)
    for k in 0..4 {
        let unc = results.iter().map(|r| uncertainty_pct(r, k)).collect();
        cols.push(f64_col(name(R::WH_RMS_UNC_PCT, R::A_HV_UNC_PCT, k), unc));
    }
    cols.extend(replica_columns(results));
    let per_blow: [(&str, PerBlowError); 4] = [
        (R::ENERGY_PER_BLOW_ERR_PCT, |e| e.energy_per_blow),
        (R::PEAK_TORQUE_ERR_PCT, |e| e.peak_torque),
        (R::IMPULSE_PER_BLOW_ERR_PCT, |e| e.impulse_per_blow),
        (R::TIME_TO_TARGET_ERR_PCT, |e| e.time_to_target),
    ];
    for (column, of) in per_blow {
        cols.push(f64_col(column, err(&|e| of(e).map(|x| x.err_pct))));
    }
    cols.push(Column::new(
        R::ERR_METHOD.into(),
        results
            .iter()
            .map(|r| r.computed().and_then(|c| c.errors.as_ref()).map(err_method))
            .collect::<Vec<_>>(),
    ));
    cols
}

/// A replicated run's replicas: their count, the standard deviation of
/// a_hv over them (% of the mean) and a_hv's step bias where it was checked
/// (value at dt − value at dt/2, % of the mean, and whether it exceeds its
/// own uncertainty).
fn replica_columns(results: &[RunResult]) -> Vec<Column> {
    let reps: Vec<Option<&crate::simulation::Replicas>> = results.iter().map(RunResult::replicas).collect();
    let a_hv = crate::study::analysis::changes::A_HV;
    let sd_pct = |rep: &crate::simulation::Replicas| {
        crate::uncertainty::mean_sd(&rep.at_dt(a_hv)).map(|(m, sd)| 100.0 * sd / m.abs())
    };
    let bias = |rep: &crate::simulation::Replicas| value_of(rep, a_hv).and_then(|(i, b)| Some((i.value, b?)));
    vec![
        Column::new(
            R::REPLICAS.into(),
            reps.iter().map(|r| r.map(|r| r.at_dt.len() as u32)).collect::<Vec<_>>(),
        ),
        f64_col(
            R::A_HV_REPLICA_SD_PCT,
            reps.iter().map(|r| r.and_then(sd_pct)).collect(),
        ),
        f64_col(
            R::A_HV_STEP_BIAS_PCT,
            reps.iter()
                .map(|r| r.and_then(bias).map(|(v, b)| 100.0 * b.difference / v.abs()))
                .collect(),
        ),
        Column::new(
            R::A_HV_STEP_BIAS_FOUND.into(),
            reps.iter()
                .map(|r| r.and_then(bias).map(|(_, b)| b.found))
                .collect::<Vec<_>>(),
        ),
    ]
}

/// What each run delivers to the bolt: blow rate, reaction torque, energy,
/// peak torque and impulse per blow, joint torque and time to target.
fn tightening_columns(results: &[RunResult]) -> Vec<Column> {
    let mut cols = vec![];
    let tight = |f: &dyn Fn(&Tightening) -> Option<f64>| -> Vec<Option<f64>> {
        results.iter().map(|r| r.tightening().and_then(|t| f(&t))).collect()
    };
    cols.push(f64_col(R::BLOW_RATE_HZ, tight(&|t| Some(t.blow_rate_hz))));
    cols.push(f64_col(R::CONTACTS_PER_BLOW, tight(&|t| t.contacts_per_blow)));
    cols.push(f64_col(R::LATER_CONTACT_ENERGY_J, tight(&|t| t.later_contact_energy_j)));
    cols.push(f64_col(
        R::MEAN_REACTION_TORQUE_NM,
        tight(&|t| Some(t.mean_reaction_torque_nm)),
    ));
    cols.push(f64_col(R::ENERGY_PER_BLOW_J, tight(&|t| t.energy_per_blow_j)));
    cols.push(f64_col(R::ENERGY_PER_BLOW_MIN_J, tight(&|t| t.energy_per_blow_min_j)));
    cols.push(f64_col(R::PEAK_TORQUE_NM, tight(&|t| t.peak_torque_nm)));
    cols.push(f64_col(R::PEAK_TORQUE_MIN_NM, tight(&|t| t.peak_torque_min_nm)));
    cols.push(f64_col(R::IMPULSE_PER_BLOW_NMS, tight(&|t| t.impulse_per_blow_nms)));
    cols.push(f64_col(
        R::IMPULSE_PER_BLOW_MIN_NMS,
        tight(&|t| t.impulse_per_blow_min_nms),
    ));
    cols.push(f64_col(R::JOINT_TORQUE_NM, tight(&|t| t.joint_torque_nm)));
    cols.push(Column::new(
        R::BLOWS_TO_TARGET.into(),
        results
            .iter()
            .map(|r| r.tightening().and_then(|t| t.blows_to_target))
            .collect::<Vec<_>>(),
    ));
    cols.push(f64_col(R::TIME_TO_TARGET_S, tight(&|t| t.time_to_target_s)));
    cols
}

/// Each run against its reference with the same hand: the reference's name
/// and the tightening ratio (the study's tightening metric, run over reference).
fn reference_columns(plan: &Plan, results: &[RunResult]) -> Vec<Column> {
    let reference: std::collections::HashMap<&str, &str> = plan
        .variants
        .iter()
        .map(|v| (v.name.as_str(), v.reference.as_str()))
        .collect();
    let by_key: std::collections::HashMap<(&str, &str, &str), &RunResult> = results
        .iter()
        .map(|r| ((r.variant.as_str(), r.hand.as_str(), r.form.as_str()), r))
        .collect();
    let metric = plan.tightening_metric;
    let refs: Vec<Option<String>> = results
        .iter()
        .map(|r| reference.get(r.variant.as_str()).map(|s| s.to_string()))
        .collect();
    let reference_of = |r: &RunResult, reference: &Option<String>| -> Option<&RunResult> {
        by_key
            .get(&(reference.as_deref()?, r.hand.as_str(), r.form.as_str()))
            .copied()
    };
    // replicated: the ratio replica by replica, and its 95 % half-width
    let replicated: Vec<Option<crate::uncertainty::Interval>> = results
        .iter()
        .zip(&refs)
        .map(|(r, reference)| {
            let base = reference_of(r, reference)?.replicas()?;
            crate::study::analysis::changes::tightening_ratio(metric, r.replicas()?, base)
        })
        .collect();
    // each operator's ratio with the scatter its variant's operators share
    let replicated = crate::study::analysis::changes::pooled_by_variant(results, &replicated);
    let ratios: Vec<Option<f64>> = results
        .iter()
        .zip(&refs)
        .zip(&replicated)
        .map(|((r, reference), rep)| {
            if let Some(i) = rep {
                return Some(i.value);
            }
            let t = r.tightening()?;
            let base = reference_of(r, reference)?.tightening()?;
            metric.ratio(metric.value(&t), metric.value(&base))
        })
        .collect();
    // the ratio's error bar: its metric's relative error and the reference's, summed
    let metric_err =
        |r: &RunResult| -> Option<f64> { r.computed()?.errors?.of_tightening(metric).map(|e| e.err_pct / 100.0) };
    let ratio_errs: Vec<Option<f64>> = results
        .iter()
        .zip(&refs)
        .zip(ratios.iter().zip(&replicated))
        .map(|((r, reference), (ratio, rep))| match rep {
            Some(i) => Some(i.half_width()),
            None => Some(ratio.as_ref()? * (metric_err(r)? + metric_err(reference_of(r, reference)?)?)),
        })
        .collect();
    vec![
        Column::new(R::REFERENCE.into(), refs),
        f64_col(R::TIGHTENING_RATIO, ratios),
        f64_col(R::TIGHTENING_RATIO_ERR, ratio_errs),
    ]
}

/// The striking mechanism's form, the mean axial force it puts on the
/// housing, the travels of the carrier isolator, the isolated handle, the
/// axial absorber and the floating anvil, and whether an axial element
/// needs more stroke than the tool has.
fn mechanism_columns(plan: &Plan, results: &[RunResult]) -> Vec<Column> {
    let summary = |f: &dyn Fn(&crate::model::SimSummary) -> Option<f64>| -> Vec<Option<f64>> {
        results
            .iter()
            .map(|r| r.computed().and_then(|c| f(&c.summary)))
            .collect()
    };
    let spec: std::collections::HashMap<usize, &crate::study::expand::RunSpec> =
        plan.runs.iter().map(|s| (s.index, s)).collect();
    vec![
        Column::new(
            R::MECHANISM.into(),
            results
                .iter()
                .map(|r| spec.get(&r.index).map(|s| format!("{:?}", s.params.mechanism.form)))
                .collect::<Vec<_>>(),
        ),
        f64_col(
            R::HOUSING_AXIAL_FORCE_MEAN_N,
            summary(&|s| Some(s.housing_axial_force_mean_n)),
        ),
        f64_col(R::ISOLATOR_TRAVEL_MM, summary(&|s| s.isolator_travel_mm)),
        f64_col(R::HANDLE_TRAVEL_MM, summary(&|s| s.handle_travel_mm)),
        f64_col(R::AXIAL_ABSORBER_TRAVEL_MM, summary(&|s| s.axial_absorber_travel_mm)),
        f64_col(R::ANVIL_TRAVEL_MM, summary(&|s| s.anvil_span_mm())),
        f64_col(
            R::AXIAL_STROKE_MM,
            results
                .iter()
                .map(|r| spec.get(&r.index).map(|s| s.params.mitigation.axial_stroke_m * 1e3))
                .collect(),
        ),
        Column::new(
            R::STROKE_FLAG.into(),
            results
                .iter()
                .map(|r| {
                    let stroke = spec.get(&r.index)?.params.mitigation.axial_stroke_m * 1e3;
                    Some(r.computed()?.summary.axial_travel_mm()? > stroke)
                })
                .collect::<Vec<Option<bool>>>(),
        ),
    ]
}

/// One column per swept parameter path (empty where a run does not sweep it).
fn swept_columns(plan: &Plan, results: &[RunResult]) -> Vec<Column> {
    plan.swept_paths
        .iter()
        .map(|path| {
            f64_col(
                path.as_str(),
                results
                    .iter()
                    .map(|r| r.swept.iter().find(|(p, _)| p == path).map(|(_, v)| *v))
                    .collect(),
            )
        })
        .collect()
}

/// How a run's errors were estimated: `richardson` (observed order, F_s
/// 1.25, for every metric), `formal` (formal order, F_s 3), `propagated`
/// (a_hv from its axes) or `mixed`.
fn err_method(e: &crate::simulation::ErrorBars) -> String {
    use crate::convergence::Method;
    let methods: Vec<Method> = e.wh_rms.iter().chain([&e.a_hv]).flatten().map(|x| x.method).collect();
    let label = |m: Method| match m {
        Method::Richardson => "richardson",
        Method::FormalOrder => "formal",
        Method::Propagated => "propagated",
    };
    match methods.first() {
        Some(m) if methods.iter().all(|x| x == m) => format!("{}-{}", label(*m), e.levels),
        Some(_) => format!("mixed-{}", e.levels),
        None => String::new(),
    }
}

/// One row per variant, ranked by the study's metric (mean over hands,
/// lower is better), with reductions against the baseline per hand and the
/// tightening check.
pub fn ranking_frame(
    plan: &Plan,
    runs: &DataFrame,
    results: &[RunResult],
    rank_by: RankBy,
    tolerance_pct: f64,
) -> Result<DataFrame, StudyError> {
    let metric = rank_by.column();
    let per_variant = per_variant_means(against_reference(runs), metric);
    let mut ranked = variant_order(plan)?
        .lazy()
        .join(
            per_variant,
            [col(R::VARIANT)],
            [col(R::VARIANT)],
            JoinArgs::new(JoinType::Left),
        )
        .join(
            failed_counts(runs),
            [col(R::VARIANT)],
            [col(R::VARIANT)],
            JoinArgs::new(JoinType::Left),
        )
        .with_columns(tightening_check(plan, tolerance_pct))
        .sort(
            ["rank_metric", "order"],
            SortMultipleOptions::default()
                .with_nulls_last(true)
                .with_maintain_order(true),
        )
        .with_row_index("rank", Some(1))
        .with_columns([when(col("rank_metric").is_null())
            .then(lit(NULL).cast(DataType::UInt32))
            .otherwise(col(K::RANK).cast(DataType::UInt32))
            .alias(K::RANK)])
        .select(ranking_columns(metric))
        .collect()?;
    let rank_value = R::WH_RMS.iter().position(|c| *c == metric).unwrap_or(R::WH_RMS.len());
    add_change_columns(
        &mut ranked,
        &crate::study::analysis::changes::changes(plan, results, rank_value),
    )?;
    add_pareto_column(&mut ranked)?;
    add_tie_columns(&mut ranked, metric)?;
    Ok(ranked)
}

/// The changes and their uncertainty from the replicas
/// ([`crate::study::analysis::changes`]), over the columns the runs alone
/// give: the reductions (mean over operators of the paired change; the
/// lowest and highest operator's), their 95 % half-widths, the rank
/// metric's, the a_hv ratio, and the verdict with the replicas an
/// unresolved change needs. Without replicas the verdict is empty.
fn add_change_columns(
    ranked: &mut DataFrame,
    changes: &std::collections::HashMap<String, crate::study::analysis::changes::VariantChanges>,
) -> Result<(), StudyError> {
    use crate::uncertainty::Verdict;
    let names = str_column(ranked, K::VARIANT)?;
    let mut set = |name: &str, f: &dyn Fn(&crate::study::analysis::changes::VariantChanges) -> Option<f64>| {
        let old = f64_column(ranked, name)?;
        let new: Vec<Option<f64>> = names
            .iter()
            .zip(old)
            .map(|(n, o)| match changes.get(n) {
                Some(c) => f(c),
                None => o,
            })
            .collect();
        ranked.with_column(f64_col(name, new))?;
        Ok::<(), StudyError>(())
    };
    let a_hv = crate::study::analysis::changes::A_HV;
    set(K::A_HV_REDUCTION_PCT, &|c| c.a_hv().map(|x| -x.over.mean.value))?;
    set(K::A_HV_REDUCTION_MIN_PCT, &|c| c.a_hv().map(|x| -x.over.max))?;
    set(K::A_HV_REDUCTION_MAX_PCT, &|c| c.a_hv().map(|x| -x.over.min))?;
    set(K::A_HV_RATIO, &|c| c.a_hv().map(|x| 1.0 + x.over.mean.value / 100.0))?;
    set(K::A_HV_REDUCTION_ERR_PCT, &|c| {
        c.values[a_hv].as_ref().map(|x| x.over.mean.half_width())
    })?;
    for k in 0..3 {
        set(K::REDUCTION_PCT[k], &|c| {
            c.values[k].as_ref().map(|x| -x.over.mean.value)
        })?;
        set(K::REDUCTION_ERR_PCT[k], &|c| {
            c.values[k].as_ref().map(|x| x.over.mean.half_width())
        })?;
    }
    set(K::RANK_METRIC_ERR_PCT, &|c| {
        c.rank_metric.map(|i| 100.0 * i.half_width() / i.value.abs())
    })?;
    let verdicts: Vec<(Option<&str>, Option<u32>)> = names
        .iter()
        .map(|n| match changes.get(n).and_then(|c| c.a_hv()).map(|c| c.verdict) {
            Some(Verdict::Changes { change, .. }) if change < 0.0 => (Some("removes"), None),
            Some(Verdict::Changes { .. }) => (Some("adds"), None),
            Some(Verdict::NoEffect { .. }) => (Some("no-effect"), None),
            // none: replicas alone cannot decide it
            Some(Verdict::Unresolved { replicas }) => (
                Some("unresolved"),
                u32::try_from(replicas).ok().filter(|n| *n < u32::MAX),
            ),
            None => (None, None),
        })
        .collect();
    ranked.with_column(Column::new(
        K::VERDICT.into(),
        verdicts.iter().map(|v| v.0).collect::<Vec<_>>(),
    ))?;
    ranked.with_column(Column::new(
        K::REPLICAS_NEEDED.into(),
        verdicts.iter().map(|v| v.1).collect::<Vec<_>>(),
    ))?;
    Ok(())
}

/// The variants in plan order with their references: the ranking's rows,
/// and the tie-break of equal metrics.
fn variant_order(plan: &Plan) -> Result<DataFrame, StudyError> {
    Ok(DataFrame::new(
        plan.variants.len(),
        vec![
            Column::new(
                K::VARIANT.into(),
                plan.variants.iter().map(|v| v.name.clone()).collect::<Vec<_>>(),
            ),
            Column::new(
                K::REFERENCE.into(),
                plan.variants.iter().map(|v| v.reference.clone()).collect::<Vec<_>>(),
            ),
            Column::new("order".into(), (0..plan.variants.len() as u32).collect::<Vec<_>>()),
        ],
    )?)
}

/// The successful runs joined with their reference's run with the same
/// hand: reductions of a_hv and of each axis (%), their error bars in
/// percentage points, and the blow-rate ratio.
fn against_reference(runs: &DataFrame) -> LazyFrame {
    let ok = runs.clone().lazy().filter(col(R::STATUS).eq(lit(STATUS_OK)));
    let base = ok.clone().select([
        col(R::VARIANT).alias("ref_variant"),
        col(R::HAND),
        col(R::A_HV).alias("base_a_hv"),
        col(R::WH_RMS[0]).alias("base_x"),
        col(R::WH_RMS[1]).alias("base_y"),
        col(R::WH_RMS[2]).alias("base_z"),
        col(R::BLOW_RATE_HZ).alias("base_blow"),
        col(R::A_HV_UNC_PCT).alias("base_a_hv_err"),
        col(R::WH_RMS_UNC_PCT[0]).alias("base_x_err"),
        col(R::WH_RMS_UNC_PCT[1]).alias("base_y_err"),
        col(R::WH_RMS_UNC_PCT[2]).alias("base_z_err"),
    ]);
    // the reduction's error bar in percentage points: (a/b)·(err_a + err_b)
    let red_err = |v: &str, b: &str, ve: &str, be: &str| col(v) / col(b) * (col(ve) + col(be));
    let reduction = |v: &str, b: &str| lit(100.0) * (lit(1.0) - col(v) / col(b));
    ok.join(
        base,
        [col(R::REFERENCE), col(R::HAND)],
        [col("ref_variant"), col(R::HAND)],
        JoinArgs::new(JoinType::Inner),
    )
    .with_columns([
        reduction(R::A_HV, "base_a_hv").alias("red"),
        reduction(R::WH_RMS[0], "base_x").alias("red_x"),
        reduction(R::WH_RMS[1], "base_y").alias("red_y"),
        reduction(R::WH_RMS[2], "base_z").alias("red_z"),
        (col(R::BLOW_RATE_HZ) / col("base_blow")).alias("blow_ratio"),
        red_err(R::A_HV, "base_a_hv", R::A_HV_UNC_PCT, "base_a_hv_err").alias("red_err"),
        red_err(R::WH_RMS[0], "base_x", R::WH_RMS_UNC_PCT[0], "base_x_err").alias("red_x_err"),
        red_err(R::WH_RMS[1], "base_y", R::WH_RMS_UNC_PCT[1], "base_y_err").alias("red_y_err"),
        red_err(R::WH_RMS[2], "base_z", R::WH_RMS_UNC_PCT[2], "base_z_err").alias("red_z_err"),
    ])
}

/// Per variant over its hands: the rank metric (`metric`, mean), the mean
/// metrics, reductions (mean, min, max), tightening quantities and ratios,
/// and the error bars.
fn per_variant_means(joined: LazyFrame, metric: &str) -> LazyFrame {
    joined.group_by([col(R::VARIANT)]).agg([
        col(R::CONCEPT).first().alias(K::CONCEPT),
        col(R::HAND).count().alias(K::N_HANDS),
        col(metric).mean().alias("rank_metric"),
        col(R::A_HV).mean().alias(K::A_HV_MEAN),
        col(R::WH_RMS[0]).mean().alias(K::WH_RMS_MEAN[0]),
        col(R::WH_RMS[1]).mean().alias(K::WH_RMS_MEAN[1]),
        col(R::WH_RMS[2]).mean().alias(K::WH_RMS_MEAN[2]),
        col("red").mean().alias(K::A_HV_REDUCTION_PCT),
        col("red").min().alias(K::A_HV_REDUCTION_MIN_PCT),
        col("red").max().alias(K::A_HV_REDUCTION_MAX_PCT),
        col("red_x").mean().alias(K::REDUCTION_PCT[0]),
        col("red_y").mean().alias(K::REDUCTION_PCT[1]),
        col("red_z").mean().alias(K::REDUCTION_PCT[2]),
        col(R::A8).mean().alias(K::A8_MEAN),
        col(R::POINTS).mean().alias(K::POINTS_MEAN),
        col(R::BLOW_RATE_HZ).mean().alias(K::BLOW_RATE_HZ_MEAN),
        col(R::MEAN_REACTION_TORQUE_NM)
            .mean()
            .alias(K::MEAN_REACTION_TORQUE_NM_MEAN),
        col(R::ENERGY_PER_BLOW_J).mean().alias(K::ENERGY_PER_BLOW_J_MEAN),
        col(R::PEAK_TORQUE_NM).mean().alias(K::PEAK_TORQUE_NM_MEAN),
        col(R::TIME_TO_TARGET_S).mean().alias(K::TIME_TO_TARGET_S_MEAN),
        col(R::TIGHTENING_RATIO).mean().alias(K::TIGHTENING_RATIO),
        col(R::TIGHTENING_RATIO).min().alias(K::TIGHTENING_RATIO_MIN),
        (col(R::TIGHTENING_RATIO) + col(R::TIGHTENING_RATIO_ERR).fill_null(lit(0.0)))
            .min()
            .alias("tightening_ratio_hi_min"),
        col("blow_ratio").mean().alias(K::BLOW_RATE_RATIO),
        col("blow_ratio").min().alias("blow_ratio_min"),
        col("red_err").mean().alias(K::A_HV_REDUCTION_ERR_PCT),
        col("red_x_err").mean().alias(K::REDUCTION_ERR_PCT[0]),
        col("red_y_err").mean().alias(K::REDUCTION_ERR_PCT[1]),
        col("red_z_err").mean().alias(K::REDUCTION_ERR_PCT[2]),
        col(R::unc_column(metric).unwrap_or(R::A_HV_UNC_PCT))
            .mean()
            .alias(K::RANK_METRIC_ERR_PCT),
    ])
}

/// The failed runs of each variant.
fn failed_counts(runs: &DataFrame) -> LazyFrame {
    runs.clone().lazy().group_by([col(R::VARIANT)]).agg([col(R::STATUS)
        .neq(lit(STATUS_OK))
        .cast(DataType::UInt32)
        .sum()
        .alias(K::N_FAILED)])
}

/// The tightening check: flagged when the worst hand's tightening ratio, or
/// (for the per-blow metrics) its blow-rate ratio, falls below
/// 1 − `tolerance_pct`/100; which criterion; the a_hv ratio; the metric's name.
fn tightening_check(plan: &Plan, tolerance_pct: f64) -> [Expr; 4] {
    let limit = 1.0 - tolerance_pct / 100.0;
    // the blow rate guards the per-blow metrics; a time to target already includes it
    let blow_guard = plan.tightening_metric != TighteningMetric::TimeToTarget;
    // a ratio within its error bar of the limit is not a loss: the worst hand's ratio plus its error
    let metric_low = col("tightening_ratio_hi_min").lt(lit(limit)).fill_null(lit(false));
    let blow_low = col("blow_ratio_min")
        .lt(lit(limit))
        .fill_null(lit(false))
        .and(lit(blow_guard));
    let metric_label = lit(crate::study::store::columns::runs::metric_column(
        plan.tightening_metric,
    ));
    [
        metric_low.clone().or(blow_low.clone()).alias(K::TIGHTENING_FLAG),
        when(metric_low.clone().and(blow_low.clone()))
            .then(metric_label.clone() + lit(" and blow rate"))
            .when(metric_low)
            .then(metric_label.clone())
            .when(blow_low)
            .then(lit("blow rate"))
            .otherwise(lit(""))
            .alias(K::TIGHTENING_CRITERION),
        (lit(1.0) - col(K::A_HV_REDUCTION_PCT) / lit(100.0)).alias(K::A_HV_RATIO),
        metric_label.alias(K::TIGHTENING_METRIC),
    ]
}

/// The columns of `ranking.csv` in their order (the rank metric named by `metric`).
fn ranking_columns(metric: &str) -> Vec<Expr> {
    vec![
        col(K::RANK),
        col(R::VARIANT),
        col(R::CONCEPT),
        col(K::REFERENCE),
        col(K::N_HANDS).fill_null(lit(0u32)),
        col(K::N_FAILED),
        col("rank_metric").alias(K::rank_metric(metric)),
        col(K::A_HV_MEAN),
        col(K::A_HV_RATIO),
        col(K::A_HV_REDUCTION_PCT),
        col(K::A_HV_REDUCTION_MIN_PCT),
        col(K::A_HV_REDUCTION_MAX_PCT),
        col(K::REDUCTION_PCT[0]),
        col(K::REDUCTION_PCT[1]),
        col(K::REDUCTION_PCT[2]),
        col(K::WH_RMS_MEAN[0]),
        col(K::WH_RMS_MEAN[1]),
        col(K::WH_RMS_MEAN[2]),
        col(K::A8_MEAN),
        col(K::POINTS_MEAN),
        col(K::BLOW_RATE_HZ_MEAN),
        col(K::MEAN_REACTION_TORQUE_NM_MEAN),
        col(K::ENERGY_PER_BLOW_J_MEAN),
        col(K::PEAK_TORQUE_NM_MEAN),
        col(K::TIME_TO_TARGET_S_MEAN),
        col(K::TIGHTENING_METRIC),
        col(K::TIGHTENING_RATIO),
        col(K::TIGHTENING_RATIO_MIN),
        col(K::BLOW_RATE_RATIO),
        col(K::TIGHTENING_FLAG),
        col(K::TIGHTENING_CRITERION),
        col(K::A_HV_REDUCTION_ERR_PCT),
        col(K::REDUCTION_ERR_PCT[0]),
        col(K::REDUCTION_ERR_PCT[1]),
        col(K::REDUCTION_ERR_PCT[2]),
        col(K::RANK_METRIC_ERR_PCT),
    ]
}

/// The Pareto column: the front of (a_hv reduction, tightening ratio), both
/// to be maximised.
fn add_pareto_column(ranked: &mut DataFrame) -> Result<(), StudyError> {
    let red = f64_column(ranked, K::A_HV_REDUCTION_PCT)?;
    let tr = f64_column(ranked, K::TIGHTENING_RATIO)?;
    let points: Vec<(f64, f64)> = red
        .iter()
        .zip(&tr)
        .map(|(a, b)| (a.unwrap_or(f64::NAN), b.unwrap_or(f64::NAN)))
        .collect();
    ranked.with_column(Column::new(
        K::PARETO.into(),
        crate::study::analysis::pareto::front(&points),
    ))?;
    Ok(())
}

/// The tie columns: a variant is within error of its reference when its
/// reduction is inside its error bar, else of the next better variant when
/// their metrics are inside the combined error.
fn add_tie_columns(ranked: &mut DataFrame, metric: &str) -> Result<(), StudyError> {
    let names = str_column(ranked, K::VARIANT)?;
    let refs = str_column(ranked, K::REFERENCE)?;
    let m = f64_column(ranked, &K::rank_metric(metric))?;
    let m_err = f64_column(ranked, K::RANK_METRIC_ERR_PCT)?;
    let (red_col, red_err_col) = match R::WH_RMS.iter().position(|c| *c == metric) {
        Some(k) => (K::REDUCTION_PCT[k], K::REDUCTION_ERR_PCT[k]),
        None => (K::A_HV_REDUCTION_PCT, K::A_HV_REDUCTION_ERR_PCT),
    };
    let (red, red_e) = (f64_column(ranked, red_col)?, f64_column(ranked, red_err_col)?);
    let mut within = vec![false; names.len()];
    let mut of: Vec<Option<String>> = vec![None; names.len()];
    for i in 0..names.len() {
        if names[i] == crate::study::expand::BASELINE || m[i].is_none() {
            continue;
        }
        if let (Some(r), Some(e)) = (red[i], red_e[i]) {
            if r.abs() <= e {
                within[i] = true;
                of[i] = Some(refs[i].clone());
                continue;
            }
        }
        if i > 0 {
            if let (Some(a), Some(ea), Some(b), Some(eb)) = (m[i], m_err[i], m[i - 1], m_err[i - 1]) {
                if (a - b).abs() <= (a * ea + b * eb) / 100.0 {
                    within[i] = true;
                    of[i] = Some(names[i - 1].clone());
                }
            }
        }
    }
    ranked.with_column(Column::new(K::WITHIN_ERROR.into(), within))?;
    ranked.with_column(Column::new(K::WITHIN_ERROR_OF.into(), of))?;
    Ok(())
}

/// Every run's amplitude spectra in long form: one row per run, axis and
/// bin (`run`, `variant`, `hand`, `axis`, `df_hz`, `bin`, `frequency_hz`,
/// `amplitude` in m/s²).
pub fn spectra_frame(results: &[RunResult]) -> Result<DataFrame, StudyError> {
    let (mut run, mut variant, mut hand, mut axis) = (vec![], vec![], vec![], vec![]);
    let mut form = vec![];
    let (mut df, mut bin, mut freq, mut amp) = (vec![], vec![], vec![], vec![]);
    for r in results {
        let Some(sp) = r.spectra() else { continue };
        for (k, a) in AXES.iter().enumerate() {
            let s = sp.axis(k);
            for (b, v) in s.amplitude.iter().enumerate() {
                run.push(r.index as u32);
                variant.push(r.variant.clone());
                hand.push(r.hand.clone());
                form.push(r.form.clone());
                axis.push(a.to_string());
                df.push(s.df);
                bin.push(b as u32);
                freq.push(s.frequency(b));
                amp.push(*v);
            }
        }
    }
    let n = run.len();
    Ok(DataFrame::new(
        n,
        vec![
            Column::new("run".into(), run),
            Column::new("variant".into(), variant),
            Column::new("hand".into(), hand),
            Column::new("form".into(), form),
            Column::new("axis".into(), axis),
            Column::new("df_hz".into(), df),
            Column::new("bin".into(), bin),
            Column::new("frequency_hz".into(), freq),
            Column::new("amplitude".into(), amp),
        ],
    )?)
}

/// Writes a frame as CSV.
pub fn write_csv(df: &mut DataFrame, path: &std::path::Path) -> Result<(), StudyError> {
    let mut f = std::fs::File::create(path).map_err(|e| write_err(path, e))?;
    CsvWriter::new(&mut f).include_header(true).finish(df)?;
    Ok(())
}

/// Writes a frame as Parquet.
pub fn write_parquet(df: &mut DataFrame, path: &std::path::Path) -> Result<(), StudyError> {
    let f = std::fs::File::create(path).map_err(|e| write_err(path, e))?;
    ParquetWriter::new(f).finish(df)?;
    Ok(())
}

fn write_err(path: &std::path::Path, e: std::io::Error) -> StudyError {
    StudyError::Write {
        path: path.display().to_string(),
        message: e.to_string(),
    }
}

/// Column of a frame as f64 options.
pub fn f64_column(df: &DataFrame, name: &str) -> Result<Vec<Option<f64>>, StudyError> {
    Ok(df.column(name)?.f64()?.iter().collect())
}

/// Column of a frame as booleans (null = false).
pub fn bool_column(df: &DataFrame, name: &str) -> Result<Vec<bool>, StudyError> {
    Ok(df.column(name)?.bool()?.iter().map(|b| b.unwrap_or(false)).collect())
}

/// Column of a frame as strings.
pub fn str_column(df: &DataFrame, name: &str) -> Result<Vec<String>, StudyError> {
    Ok(df
        .column(name)?
        .str()?
        .iter()
        .map(|s| s.unwrap_or_default().to_string())
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::expand::spec::RankBy;
    use crate::study::expand::{parse_study, plan};

    #[test]
    fn the_ranking_has_exactly_the_documented_columns() {
        let p = plan(
            parse_study(
                std::path::Path::new("t.ron"),
                r#"Study(title: "t", baseline: Baseline(preset: "fixed-anvil"), hands: [Preset("sample-1")])"#.into(),
            )
            .unwrap(),
        )
        .unwrap();
        let runs = runs_frame(&p, &[]).unwrap();
        let ranking = ranking_frame(&p, &runs, &[], RankBy::AHv, 5.0).unwrap();
        let names: Vec<String> = ranking.get_column_names().iter().map(|n| n.to_string()).collect();
        let mut expected: Vec<String> = K::ALL.iter().map(|c| c.name.to_string()).collect();
        expected.insert(6, K::rank_metric(RankBy::AHv.column()));
        assert_eq!(names, expected);
        for c in R::WH_RMS
            .iter()
            .chain([R::A_HV, R::A8, R::BLOW_RATE_HZ, R::MEAN_REACTION_TORQUE_NM, R::STATUS].iter())
        {
            assert!(runs.column(c).is_ok(), "{c}");
        }
    }
}
