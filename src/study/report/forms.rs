//! The report of a study that lists `forms`: each form's ranking against its
//! own reference (the form is never a ranked variant), the V&V 20
//! comparison of every form's baseline with the measurements (ASME V&V 20:
//! E = S − D, u_val = √(u_num² + u_input² + u_D²), admissible when
//! |E| ≤ 2·u_val on every axis with operators who are people), the
//! hammer of each form against the article, and the answer in every
//! admissible form: a conclusion only where those forms agree in sign and
//! their spread lies within the numerical error.

use crate::metrics::{AXES, G};
use crate::study::analysis::calibrate::numerical_uncertainty;
use crate::study::analysis::measure::Measured;
use crate::study::expand::{FormInfo, Plan, BASELINE};
use crate::study::format as fmt;
use crate::study::report::document::{Align, Block, Section, Table, Text};
use crate::study::report::rows::{rank_rows, RankRow};
use crate::study::report::tables;
use crate::study::run::result::RunResult;
use crate::study::store::columns::runs as R;
use crate::study::StudyError;
use crate::validation::{Comparison, COVERAGE};
use polars::prelude::*;

/// One form's part of the study.
pub struct Part {
    pub form: FormInfo,
    /// The form's runs and the variants defined in it.
    pub plan: Plan,
    pub results: Vec<RunResult>,
    /// The form's ranking (its own reference), without the form column.
    pub ranking: DataFrame,
    pub(crate) rows: Vec<RankRow>,
    /// The comparison of the form's baseline with the measurements.
    pub validation: Option<FormValidation>,
}

/// One measured operator against the form's baseline run of its hand.
pub struct SampleComparison {
    pub sample: String,
    pub hand: String,
    /// Per axis; `None` when the form has no successful baseline run of the hand.
    pub axes: [Option<Comparison>; 3],
}

/// The V&V 20 comparison of a form's baseline with the measurements.
pub struct FormValidation {
    pub samples: Vec<SampleComparison>,
    /// Operators who are not people (|Z| at the blow rate outside people's range), with the axes.
    pub outside: Vec<(String, Vec<&'static str>)>,
    /// People with a property on a bound of its range.
    pub on_bound: Vec<String>,
    /// Whether the runs carried an error estimate (u_num).
    pub u_num_estimated: bool,
    /// Measured operators whose hand has no successful baseline run in the form.
    pub missing: Vec<String>,
    /// The form's prediction over a drawn population of people, when its
    /// operators are that population (none fitted to a measured operator):
    /// it decides the form ([`super::prediction`]).
    pub prediction: Option<super::prediction::FormPrediction>,
}

impl FormValidation {
    /// |E| ≤ 2·u_val on every axis of every operator, hands inside the bounds.
    pub fn admissible(&self) -> bool {
        if let Some(p) = &self.prediction {
            return self.outside.is_empty() && p.supports();
        }
        self.outside.is_empty()
            && self.missing.is_empty()
            && self
                .samples
                .iter()
                .all(|s| s.axes.iter().all(|c| c.is_some_and(|c| c.within(COVERAGE))))
    }

    /// The largest |E| relative to the measured value, %.
    pub fn worst_pct(&self) -> Option<f64> {
        self.samples
            .iter()
            .flat_map(|s| s.axes.iter().flatten())
            .map(|c| c.error_pct().abs())
            .fold(None, |m: Option<f64>, x| Some(m.map_or(x, |m| m.max(x))))
    }
}

/// Splits the study into its forms: each form's runs, ranking and validation.
pub fn parts(
    plan: &Plan,
    results: &[RunResult],
    measured: &[Measured],
    runs: &DataFrame,
) -> Result<Vec<Part>, StudyError> {
    let study = &plan.file.study;
    plan.forms
        .iter()
        .map(|form| {
            let sub = plan.for_form(form);
            // the form's operators rank; its population's baselines judge it
            let (population, results_f): (Vec<RunResult>, Vec<RunResult>) = results
                .iter()
                .filter(|r| r.form == form.name)
                .cloned()
                .partition(|r| form.in_population(&r.hand));
            let runs_f = runs
                .clone()
                .lazy()
                .filter(col(R::FORM).eq(lit(form.name.as_str())))
                .collect()?
                .drop(R::FORM)?;
            let operator: BooleanChunked = runs_f
                .column(R::HAND)?
                .str()?
                .iter()
                .map(|h| Some(!h.is_some_and(|h| form.in_population(h))))
                .collect();
            let runs_f = runs_f.filter(&operator)?;
            let ranking =
                tables::ranking_frame(&sub, &runs_f, &results_f, study.rank_by, study.tightening_tolerance_pct)?;
            let rows = rank_rows(&ranking)?;
            let validation = validate(&sub, &results_f, &population, measured);
            Ok(Part {
                form: form.clone(),
                plan: sub,
                results: results_f,
                ranking,
                rows,
                validation,
            })
        })
        .collect()
}

/// The form's baseline runs against the measurements (`None` without any):
/// by prediction over its population's baselines (`population`) or over its
/// operators when they are drawn people none fitted to a measured operator,
/// with its operators' fit as the second view.
fn validate(
    plan: &Plan,
    results: &[RunResult],
    population: &[RunResult],
    measured: &[Measured],
) -> Option<FormValidation> {
    let study = &plan.file.study;
    if study.measurements.is_empty() {
        return None;
    }
    let base = |hand: &str| {
        results
            .iter()
            .find(|r| r.variant == BASELINE && r.hand == hand && r.is_ok())
    };
    let mut u_num_estimated = false;
    let prediction = super::prediction::of(plan, results, population, measured);
    let samples: Vec<SampleComparison> = if prediction.is_some() && population.is_empty() {
        // judged by prediction over its operators: none is fitted to a measured one
        vec![]
    } else {
        study
            .measurements
            .iter()
            .zip(measured)
            .map(|(m, d)| {
                let hand = m.hand.clone().unwrap_or_else(|| m.name.clone());
                let run = base(&hand);
                let axes = std::array::from_fn(|k| {
                    let c = run?.computed()?;
                    let s = c.metrics.wh_rms.to_array()[k] / G;
                    let u_num = numerical_uncertainty(c, k, s);
                    u_num_estimated |= u_num.is_some();
                    Some(Comparison {
                        simulated: s,
                        measured: d.g[k],
                        u_num: u_num.unwrap_or(0.0),
                        u_input: 0.0,
                        u_d: crate::validation::from_pct(d.g[k], study.measurement_uncertainty_pct),
                    })
                });
                SampleComparison {
                    sample: m.name.clone(),
                    hand,
                    axes,
                }
            })
            .collect()
    };
    u_num_estimated |= prediction
        .as_ref()
        .is_some_and(|p| p.bands.iter().flatten().any(|b| b.u_num > 0.0));
    let missing = samples
        .iter()
        .filter(|s: &&SampleComparison| s.axes.iter().any(Option::is_none))
        .map(|s| format!("{} (hand `{}`)", s.sample, s.hand))
        .collect();
    let mut outside = vec![];
    let mut on_bound = vec![];
    for hand in &plan.hands {
        let Some(spec) = plan.runs.iter().find(|r| r.variant == BASELINE && &r.hand == hand) else {
            continue;
        };
        let (out, bound) = humanity(&spec.params);
        if !out.is_empty() {
            outside.push((hand.clone(), out));
        } else if bound {
            on_bound.push(hand.clone());
        }
    }
    Some(FormValidation {
        samples,
        outside,
        on_bound,
        u_num_estimated,
        missing,
        prediction,
    })
}

/// Whether the operator of `p` is a person: the axes on which its
/// driving-point impedance at the blow rate lies outside the range people
/// present ([`crate::arm::human_impedance_range`]; a spring hand's is its
/// spring-damper's on the whole tool), and whether a person's grip, push or
/// subject factor sits on a bound of its range.
pub fn humanity(p: &crate::params::Params) -> (Vec<&'static str>, bool) {
    use crate::arm::{human_impedance_range, BLOW_RATE_HZ};
    let mut out: Vec<&'static str> = vec![];
    if !p.operator.is_person() {
        // a massless spring to ground is no person, whatever its |Z|
        out.push("a spring hand, not a hand-arm with mass");
    }
    out.extend(
        (0..3)
            .filter(|&k| {
                let (lo, hi) = human_impedance_range(k, BLOW_RATE_HZ);
                let z = p.hand_impedance(k, BLOW_RATE_HZ).norm();
                !(z >= lo && z <= hi)
            })
            .map(|k| ["|Z| on x", "|Z| on y", "|Z| on z"][k]),
    );
    let point = [p.operator.grip_force_n, p.grip.feed_force_n, p.operator.subject_factor];
    let bound = p.operator.is_person() && crate::presets::at_edge(&point);
    (out, bound)
}

/// Form names as code, `` `a`, `b` ``.
pub fn form_names(ps: &[&Part]) -> String {
    ps.iter()
        .map(|p| format!("`{}`", p.form.name))
        .collect::<Vec<_>>()
        .join(", ")
}

/// When no form is supported: of the forms judged by prediction that rank
/// variants, the one the measurements reject least (the largest p), shown
/// in detail for orientation only; `None` when no form was judged so (a
/// form of spring hands, rejected for not being people, is not shown).
pub fn closest(parts: &[Part]) -> Option<&Part> {
    let p_of = |p: &Part| {
        p.validation
            .as_ref()
            .and_then(|v| v.prediction.as_ref())
            .filter(|pr| pr.decided() && p.validation.as_ref().is_some_and(|v| v.outside.is_empty()))
            .map(|pr| pr.p_value())
    };
    parts
        .iter()
        .filter(|p| p.plan.variants.len() > 1)
        .filter_map(|p| p_of(p).map(|v| (p, v)))
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(p, _)| p)
}

/// The parts not among `supported`: the forms the measurements reject.
pub fn rejected<'a>(parts: &'a [Part], supported: &[&Part]) -> Vec<&'a Part> {
    parts
        .iter()
        .filter(|p| !supported.iter().any(|s| s.form.name == p.form.name))
        .collect()
}

/// The forms the answer counts in: those the measurements support, or every
/// form when the study has no measurements to decide.
pub fn admissible(parts: &[Part]) -> Vec<&Part> {
    parts
        .iter()
        .filter(|p| p.validation.as_ref().is_none_or(FormValidation::admissible))
        .collect()
}

/// `ranking.csv` of a study with forms: every form's ranking, form first.
pub fn ranking_table(parts: &[Part]) -> Result<DataFrame, StudyError> {
    let mut out: Option<DataFrame> = None;
    for p in parts {
        let h = p.ranking.height();
        let mut cols = vec![Column::new(R::FORM.into(), vec![p.form.name.clone(); h])];
        cols.extend(p.ranking.columns().iter().cloned());
        let df = DataFrame::new(h, cols)?;
        match &mut out {
            None => out = Some(df),
            Some(o) => {
                o.vstack_mut(&df)?;
            }
        }
    }
    Ok(out.unwrap_or_default())
}

/// `validation.csv` of a study with forms: per form, operator and axis,
/// E and its uncertainties (g), and the admissibility of the comparison.
pub fn validation_table(parts: &[Part]) -> Result<Option<DataFrame>, StudyError> {
    let mut c: [Vec<String>; 4] = Default::default();
    let mut v: [Vec<Option<f64>>; 7] = Default::default();
    let mut within: Vec<Option<bool>> = vec![];
    for p in parts {
        let Some(val) = &p.validation else { continue };
        for s in &val.samples {
            for (k, cmp) in s.axes.iter().enumerate() {
                c[0].push(p.form.name.clone());
                c[1].push(s.sample.clone());
                c[2].push(s.hand.clone());
                c[3].push(AXES[k].to_string());
                let get = |f: &dyn Fn(&Comparison) -> f64| cmp.map(|c| f(&c));
                for (col, f) in v.iter_mut().zip([
                    &(|c: &Comparison| c.measured) as &dyn Fn(&Comparison) -> f64,
                    &|c| c.simulated,
                    &|c| c.error(),
                    &|c| c.error_pct(),
                    &|c| c.u_num,
                    &|c| c.u_d,
                    &|c| c.u_val(),
                ]) {
                    col.push(get(f));
                }
                within.push(cmp.map(|c| c.within(COVERAGE)));
            }
        }
    }
    if c[0].is_empty() {
        return Ok(None);
    }
    let n = c[0].len();
    let mut cols: Vec<Column> = ["form", "sample", "hand", "axis"]
        .iter()
        .zip(c)
        .map(|(name, v)| Column::new((*name).into(), v))
        .collect();
    for (name, v) in [
        "measured_g",
        "model_g",
        "error_g",
        "error_pct",
        "u_num_g",
        "u_d_g",
        "u_val_g",
    ]
    .iter()
    .zip(v)
    {
        cols.push(Column::new((*name).into(), v));
    }
    cols.push(Column::new("within_2u_val".into(), within));
    Ok(Some(DataFrame::new(n, cols)?))
}

/// The E ± 2·u_val of every form's operators, per axis, for the figure:
/// (label, per axis (E, (E − 2u_val, E + 2u_val))).
pub fn validation_series(parts: &[Part]) -> (Vec<String>, Vec<crate::study::report::plots::IndexSeries>) {
    let mut labels = vec![];
    let mut series: Vec<crate::study::report::plots::IndexSeries> =
        AXES.iter().map(|a| (format!("{a} axis"), vec![])).collect();
    for p in parts {
        let Some(val) = &p.validation else { continue };
        for s in &val.samples {
            labels.push(format!("{} · {}", p.form.name, s.sample));
            for (k, cmp) in s.axes.iter().enumerate() {
                series[k].1.push(match cmp {
                    Some(c) => (
                        c.error(),
                        Some((c.error() - COVERAGE * c.u_val(), c.error() + COVERAGE * c.u_val())),
                    ),
                    None => (f64::NAN, None),
                });
            }
        }
    }
    (labels, series)
}

/// The a_hv change (%) of every concept variant in every form, with its
/// error bar, for the figure: (variant labels, one series per form that has
/// a bar, a rejected form's name marked so).
pub fn change_series(plan: &Plan, parts: &[Part]) -> (Vec<String>, Vec<crate::study::report::plots::IndexSeries>) {
    let supported = admissible(parts);
    let variants: Vec<&str> = plan
        .variants
        .iter()
        .filter(|v| v.name != BASELINE)
        .map(|v| v.name.as_str())
        .take(16)
        .collect();
    let series = parts
        .iter()
        .map(|p| {
            let vals = variants
                .iter()
                .map(|v| {
                    match p
                        .rows
                        .iter()
                        .find(|r| r.variant == *v)
                        .and_then(|r| r.red.map(|x| (x, r.red_err)))
                    {
                        Some((red, err)) => (-red, err.map(|e| (-red - e, -red + e))),
                        None => (f64::NAN, None),
                    }
                })
                .collect();
            let rejected = !supported.iter().any(|a| a.form.name == p.form.name);
            let name = if rejected {
                format!("{} (rejected)", p.form.name)
            } else {
                p.form.name.clone()
            };
            (name, vals)
        })
        .filter(|(_, vals): &crate::study::report::plots::IndexSeries| vals.iter().any(|v| v.0.is_finite()))
        .collect();
    (variants.iter().map(|v| v.to_string()).collect(), series)
}

/// What the admissible forms say of one variant.
#[derive(Debug, Clone, PartialEq)]
pub enum Verdict {
    /// No form is supported by the measurements.
    NoForm,
    /// Every admissible form agrees in sign and within the numerical error:
    /// the a_hv change's range (%), low to high.
    Agree { low: f64, high: f64 },
    /// The change's whole 95 % interval lies inside ±`threshold` % in every
    /// admissible form: no effect worth a design.
    NoEffect { threshold: f64 },
    /// The change lies within its own error bar in some form: not even its
    /// sign is resolved; why, what would settle it, and about how many
    /// replicas per configuration would (with replicas).
    Unresolved {
        why: String,
        settle: String,
        replicas: Option<u32>,
    },
    /// The forms disagree (or the variant is not defined in one, or a number
    /// is missing): why, and the measurement that would settle it.
    Depends { why: String, settle: String },
}

/// A variant's change in one form: the form, the a_hv change (%), its error
/// bar (percentage points) and the per-axis changes (%).
type FormChange<'a> = (&'a str, f64, Option<f64>, [Option<f64>; 3]);

/// One variant's answer over the admissible forms.
pub fn verdict(variant: &str, admissible: &[&Part]) -> Verdict {
    if admissible.is_empty() {
        return Verdict::NoForm;
    }
    let mut changes: Vec<FormChange> = vec![];
    let mut missing: Vec<String> = vec![];
    // each form's replica verdict and the replicas it would need
    let mut replica_verdicts: Vec<(Option<&str>, Option<u32>)> = vec![];
    for p in admissible {
        let row = p.rows.iter().find(|r| r.variant == variant);
        if let Some(r) = row {
            replica_verdicts.push((r.verdict.as_deref(), r.replicas_needed));
        }
        match row.and_then(|r| r.red.map(|red| (red, r.red_err, r.red_axes))) {
            Some((red, err, axes)) => changes.push((&p.form.name, -red, err, axes.map(|a| a.map(|x| -x)))),
            None => {
                let why = if row.is_none() { "not defined" } else { "no result" };
                missing.push(format!("{why} in {}", p.form.name));
            }
        }
    }
    let listed = changes
        .iter()
        .map(|(f, c, e, _)| match e {
            Some(e) => format!("{} ± {:.1} in {f}", fmt::signed_pct(*c), e),
            None => format!("{} in {f}", fmt::signed_pct(*c)),
        })
        .chain(missing.iter().cloned())
        .collect::<Vec<_>>()
        .join(", ");
    let settle = if missing.is_empty() {
        settling_measurement(&changes)
    } else {
        format!(
            "none yet: the concept lacks a result in some supported form ({}); give it its hardware there, \
             then {}",
            missing.join(", "),
            settling_measurement(&changes)
        )
    };
    if !missing.is_empty() {
        return Verdict::Depends {
            why: format!("depends on the model form: {listed}"),
            settle,
        };
    }
    let low = changes.iter().map(|c| c.1).fold(f64::INFINITY, f64::min);
    let high = changes.iter().map(|c| c.1).fold(f64::NEG_INFINITY, f64::max);
    let same_sign = changes.iter().all(|c| c.1 < 0.0) || changes.iter().all(|c| c.1 > 0.0);
    let errors: Option<Vec<f64>> = changes.iter().map(|c| c.2).collect();
    let Some(errors) = errors else {
        return Verdict::Unresolved {
            why: format!(
                "{listed}: without replicas (`replicas: Some(Replicas(count: 3))`) the change cannot be told from the numerical scatter"
            ),
            settle,
            replicas: None,
        };
    };
    // the change must stand out of its own error bar in every form, or its sign is not known
    let unresolved: Vec<&str> = changes
        .iter()
        .zip(&errors)
        .filter(|(c, e)| c.1.abs() <= **e)
        .map(|(c, _)| c.0)
        .collect();
    if !unresolved.is_empty() {
        if replica_verdicts.iter().all(|(v, _)| *v == Some("no-effect")) {
            return Verdict::NoEffect {
                threshold: crate::uncertainty::NO_EFFECT_PCT,
            };
        }
        let replicas = replica_verdicts.iter().filter_map(|(_, n)| *n).max();
        return Verdict::Unresolved {
            why: format!(
                "{listed}: within its numerical error in {}, so not even its sign is resolved",
                unresolved.join(", ")
            ),
            settle: match (replicas, replica_verdicts.iter().any(|(v, _)| v.is_some())) {
                (Some(n), _) => format!("about {n} replicas per configuration (`replicas.count`), then {settle}"),
                (None, true) => {
                    format!("a finer step (`scheme: Converged`): more replicas alone would not, then {settle}")
                }
                (None, false) => format!("replicas (`replicas: Some(Replicas(count: 3))`), then {settle}"),
            },
            replicas,
        };
    }
    // the spread against the combined error bar of the two extreme forms
    let (lo_i, hi_i) = (
        changes.iter().position(|c| c.1 == low).unwrap_or(0),
        changes.iter().position(|c| c.1 == high).unwrap_or(0),
    );
    let tolerance = errors[lo_i] + errors[hi_i];
    if same_sign && high - low <= tolerance {
        Verdict::Agree { low, high }
    } else {
        Verdict::Depends {
            why: format!(
                "depends on the model form: {listed} (spread {:.1} percentage points{})",
                high - low,
                if same_sign {
                    format!(", beyond the numerical error of {tolerance:.1}")
                } else {
                    ", opposite signs".to_string()
                }
            ),
            settle,
        }
    }
}

/// The measurement that tells the forms apart for a concept: the axis on
/// which their predicted changes differ most, measured with the concept
/// fitted.
fn settling_measurement(changes: &[FormChange]) -> String {
    let spread = |k: usize| {
        let v: Vec<f64> = changes.iter().filter_map(|c| c.3[k]).collect();
        let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        (v.len() >= 2).then_some(hi - lo)
    };
    let best = (0..3)
        .filter_map(|k| spread(k).map(|s| (k, s)))
        .max_by(|a, b| a.1.total_cmp(&b.1));
    match best {
        Some((k, _)) => format!(
            "the {}-axis Wh RMS at the handle with the concept fitted ({})",
            AXES[k],
            changes
                .iter()
                .filter_map(|c| c.3[k].map(|x| format!("{} predicts {}", c.0, fmt::signed_pct(x))))
                .collect::<Vec<_>>()
                .join(", ")
        ),
        None => "the per-axis Wh RMS at the handle with the concept fitted, and the housing's mean axial force \
                 (the published form's preload on the hand)"
            .into(),
    }
}

/// Which forms count and how a conclusion is drawn.
fn answer_intro(parts: &[Part], admissible: &[&Part]) -> Text {
    let has_measurements = parts.iter().any(|p| p.validation.is_some());
    let names = form_names;
    let rejected = rejected(parts, admissible);
    let predicted = parts
        .iter()
        .any(|p| p.validation.as_ref().is_some_and(|v| v.prediction.is_some()));
    let rule = if predicted {
        "by prediction over a population of people none fitted: no more measured operators outside the \
         population's band than chance explains"
    } else {
        "every operator within 2·u_val on every axis, every operator a person"
    };
    Text::from(if has_measurements {
        format!(
            "Forms the measurements support ({rule}; \
             section \"Which forms the measurements support\"): {}.{} Each concept is measured against its reference in the \
             same form; a conclusion is stated only where all admissible forms agree in sign and their spread lies within \
             the numerical error (the sum of the error bars of the two extreme forms).",
            if admissible.is_empty() {
                "none".to_string()
            } else {
                names(admissible)
            },
            if rejected.is_empty() {
                String::new()
            } else {
                format!(
                    " Rejected, not counted (their numbers in section \"Forms the measurements reject\"): {}.",
                    names(&rejected)
                )
            }
        )
    } else {
        "The study has no measurements to validate the forms with (a type test's measured operators are declared, \
         not compared run by run), so it cannot tell the forms apart: every listed form counts. Each concept is \
         measured against its reference in the same form; a conclusion is stated only where all forms agree in sign and \
         their spread lies within the numerical error (the sum of the error bars of the two extreme forms)."
            .to_string()
    })
}

/// A variant's answer over the admissible forms: the table's cell and the sentence.
fn variant_answer(
    plan: &Plan,
    v: &crate::study::expand::VariantInfo,
    verdict: &Verdict,
    admissible: &[&Part],
) -> (String, Text) {
    let names = form_names;
    let (short, long) = match verdict {
        Verdict::NoForm => (
            "no conclusion: no admissible form".to_string(),
            Text::new()
                .strong(v.name.as_str())
                .plain(": no conclusion, no form is supported by the measurements."),
        ),
        // one form: its change (the error bar is in the table), else the range over the forms
        Verdict::Agree { low, high } if low == high => (
            fmt::signed_pct(*low),
            Text::new().strong(v.name.as_str()).plain(format!(
                ": a_hv {} in {}, beyond its error bar.",
                fmt::signed_pct(*low),
                names(admissible)
            )),
        ),
        Verdict::Agree { low, high } => (
            format!("{} … {}", fmt::signed_pct(*low), fmt::signed_pct(*high)),
            Text::new().strong(v.name.as_str()).plain(format!(
                ": a_hv {} … {} in every admissible form ({}).",
                fmt::signed_pct(*low),
                fmt::signed_pct(*high),
                names(admissible)
            )),
        ),
        Verdict::NoEffect { threshold } => (
            format!("no effect larger than {threshold} %"),
            Text::new().strong(v.name.as_str()).plain(format!(
                ": no effect larger than {threshold} % on a_hv in {}: its whole 95 % interval lies inside ±{threshold} %.",
                names(admissible)
            )),
        ),
        Verdict::Unresolved { why, settle, replicas } => (
            match replicas {
                Some(n) => format!("unresolved: needs about {n} replicas"),
                None if plan.file.study.replicas.is_some() => "unresolved: replicas alone would not decide it".to_string(),
                None => "unresolved: no replicas".to_string(),
            },
            Text::new()
                .strong(v.name.as_str())
                .plain(format!(": {why}. What would settle it: {settle}.")),
        ),
        Verdict::Depends { why, settle } => (
            "depends on the form".to_string(),
            Text::new()
                .strong(v.name.as_str())
                .plain(format!(": {why}. The measurement that would settle it: {settle}.")),
        ),
    };
    // the ideal cut where it has no physical meaning: the path contribution answers instead
    let cut_undefined: Vec<&str> = admissible
        .iter()
        .filter(|a| {
            plan.undefined.iter().any(|u| {
                u.variant == v.name && u.form == a.form.name && u.reason.refuses(crate::params::AXIAL_TRANSMISSION)
            })
        })
        .map(|a| a.form.name.as_str())
        .collect();
    let (short, long) = if cut_undefined.is_empty() {
        (short, long)
    } else {
        (
            "an ideal cut, not hardware here: its path contribution answers".to_string(),
        Text::new().strong(v.name.as_str()).plain(format!(
                ": an ideal cut, with no physical meaning in {} (the blow reaches the housing through hardware there); \
                 its path contribution answers instead (the axial blow's share, below), its hardware the axial concepts.",
                cut_undefined.iter().map(|f| format!("`{f}`")).collect::<Vec<_>>().join(", ")
            )),
        )
    };
    (short, long)
}

/// The study's answer in every admissible form: which forms count, and per
/// variant the range of its a_hv change over them, or why there is none.
pub fn answer_section(plan: &Plan, parts: &[Part]) -> Section {
    let admissible = admissible(parts);
    let mut sec = Section::new("Every variant in the supported forms");
    sec.push(Block::Paragraph(answer_intro(parts, &admissible)));
    let mut items = vec![];
    let mut table = Table::new(
        &std::iter::once("variant")
            .chain(admissible.iter().map(|p| p.form.name.as_str()))
            .chain(["answer"])
            .collect::<Vec<_>>(),
        &Align::columns(&format!("l{}l", "r".repeat(admissible.len()))),
    );
    for v in plan.variants.iter().filter(|v| v.name != BASELINE) {
        let verdict = verdict(&v.name, &admissible);
        let mut cells = vec![v.name.clone()];
        for p in &admissible {
            cells.push(match p.rows.iter().find(|r| r.variant == v.name) {
                None => "not defined".into(),
                Some(r) => match (r.red, r.red_err) {
                    (Some(red), Some(e)) => format!("{} ± {e:.1}", fmt::signed_pct(-red)),
                    (Some(red), None) => fmt::signed_pct(-red),
                    _ => "–".into(),
                },
            });
        }
        let (short, long) = variant_answer(plan, v, &verdict, &admissible);
        cells.push(short);
        table.row(cells);
        items.push(long);
    }
    // the article's claim: the axial blow's share of the vibration in each admissible form
    let mut claim = vec![];
    for a in &admissible {
        if let Some(sh) = crate::study::analysis::transfer::baseline_axial_share(&a.results, &a.form.name) {
            claim.push(format!(
                "in `{}` the axial blow (spring seat and thrust faces together, from the path contributions) carries {} of the baseline's a_hv² ({} of x, {} of y, {} of z, each axis' Wh mean square)",
                a.form.name,
                share_pct(sh[3]),
                share_pct(sh[0]),
                share_pct(sh[1]),
                share_pct(sh[2])
            ));
        }
    }
    if !claim.is_empty() {
        items.push(Text::from(format!(
            "Where the vibration comes from (section \"Where the vibration comes from\"): {}.",
            claim.join("; ")
        )));
    }
    if items.is_empty() {
        items.push(Text::from("The study has no variants: only the forms' baselines."));
    }
    let any = !table.rows.is_empty();
    sec.push(Block::List(items));
    if any {
        sec.push(Block::Paragraph(Text::from(
            "a_hv change of each variant against its reference per form (mean over that form's hands, ± its error bar in \
             percentage points where the study estimates one):",
        )));
        sec.push(Block::Table(table));
    }
    // one line per concept and form (a sweep's points share their reason but for the value)
    let mut undefined: Vec<Text> = vec![];
    for u in plan.undefined_concepts() {
        let what = if u.points > 1 {
            format!(" ({} points; the reason of the first)", u.points)
        } else {
            String::new()
        };
        undefined.push(
            Text::new()
                .code(u.concept)
                .plain(format!(" is not defined in `{}`{what}: {}", u.form, u.reason)),
        );
    }
    if !undefined.is_empty() {
        sec.push(Block::Paragraph(Text::from(
            "Variants whose hardware the form does not have:",
        )));
        sec.push(Block::List(undefined));
    }
    sec
}

/// A share (fraction) as a percentage with one decimal.
fn share_pct(v: f64) -> String {
    format!("{} %", fmt::num(Some(100.0 * v), 1))
}

/// The V&V 20 comparison of every form's baseline with the measurements,
/// with the sentence saying which forms they support.
pub fn validation_section(plan: &Plan, parts: &[Part]) -> Option<Section> {
    if parts.iter().all(|p| p.validation.is_none()) {
        return None;
    }
    let s = &plan.file.study;
    let mut sec = Section::new("Which forms the measurements support");
    sec.push(Block::Paragraph(Text::from(format!(
        "Validation as ASME V&V 20 frames it, for each form's baseline with its own hands: E = model − measured, \
         u_val = √(u_num² + u_input² + u_D²), admissible when |E| ≤ 2·u_val on every axis of every operator and the \
         operators are people: each one's driving-point impedance |Z| at the blow rate (42 Hz) lies within the range \
         the KIT hand-arm chains give people on every axis (grip 70–95 N, push 30–65 N, subject factor 0.55–1.82). \
         u_D = {} % of the measured value ({}). u_num: the run's discretization error estimate read as a 95 % bound \
         (k = 2), with the window's statistical error (one standard error, batch means over whole blows) in quadrature{}. u_input is not estimated here (counts as 0, which makes the test stricter): the calibration \
         studies estimate it from the spread of the people that fit as well. A form with a population of people \
         drawn and none fitted is judged by prediction over them instead (below); its operators' fit is then the \
         second view.",
        s.measurement_uncertainty_pct,
        s.measurement_uncertainty_source,
        if parts
            .iter()
            .any(|p| p.validation.as_ref().is_some_and(|v| v.u_num_estimated))
        {
            ""
        } else {
            "; the study has no error estimate, so u_num counts as 0"
        }
    ))));
    let mut t = Table::new(
        &[
            "form",
            "sample",
            "hand",
            "x: E ± u_val (g)",
            "y: E ± u_val (g)",
            "z: E ± u_val (g)",
            "worst |E| (%)",
            "within 2·u_val",
        ],
        &Align::columns("lllrrrrl"),
    );
    let mut sentences = vec![];
    let mut predicted = vec![];
    for p in parts {
        let Some(val) = &p.validation else { continue };
        for smp in &val.samples {
            t.row(comparison_row(&p.form.name, smp));
        }
        match &val.prediction {
            Some(pr) => {
                let mut v = super::prediction::verdict(&p.form.name, pr);
                if !val.samples.is_empty() {
                    v.push_str(&format!("; its operators' fit, the second view: {}", fit_summary(val)));
                }
                sentences.push(v);
                predicted.push((p.form.name.as_str(), pr));
            }
            None => sentences.push(form_verdict(&p.form.name, val)),
        }
    }
    if !predicted.is_empty() {
        sec.push(super::prediction::method(
            s.measurement_uncertainty_pct,
            &s.measurement_uncertainty_source,
        ));
        sec.push(Block::Table(super::prediction::table(&predicted)));
    }
    if parts
        .iter()
        .any(|p| p.validation.as_ref().is_some_and(|v| !v.samples.is_empty()))
    {
        sec.push(Block::Table(t));
    }
    sec.push(Block::Paragraph(Text::from(format!("{}.", sentences.join("; ")))));
    Some(sec)
}

/// One operator's row of the V&V 20 table: form, sample, hand, E ± u_val
/// per axis, the worst |E| and whether every axis is within 2·u_val.
fn comparison_row(form: &str, smp: &SampleComparison) -> Vec<String> {
    let mut cells = vec![form.to_string(), smp.sample.clone(), smp.hand.clone()];
    for c in &smp.axes {
        cells.push(match c {
            Some(c) => format!("{:+.3} ± {:.3}", c.error(), c.u_val()),
            None => "no run".into(),
        });
    }
    let worst = smp
        .axes
        .iter()
        .flatten()
        .map(|c| c.error_pct().abs())
        .fold(0.0, f64::max);
    cells.push(format!("{worst:.1}"));
    cells.push(
        if smp.axes.iter().all(|c| c.is_some_and(|c| c.within(COVERAGE))) {
            "yes"
        } else {
            "no"
        }
        .into(),
    );
    cells
}

/// The per-operator fit in one clause: how many operators lie within
/// 2·u_val, the worst |E| and how many sit on a bound of the people's range.
fn fit_summary(val: &FormValidation) -> String {
    let within = val
        .samples
        .iter()
        .filter(|s| s.axes.iter().all(|c| c.is_some_and(|c| c.within(COVERAGE))))
        .count();
    format!(
        "{within} of {} operators within 2·u_val (worst |E| {} %), {} of them with grip, push or subject factor on a \
         bound of the people's range{}",
        val.samples.len(),
        fmt::num(val.worst_pct(), 1),
        val.on_bound.len(),
        if val.on_bound.is_empty() {
            String::new()
        } else {
            format!(" ({})", val.on_bound.join(", "))
        }
    )
}

/// What the measurements say about one form: supported (and whether its
/// operators sit on a bound), not decided, or not supported and why.
fn form_verdict(form: &str, val: &FormValidation) -> String {
    let worst = fmt::num(val.worst_pct(), 1);
    if val.admissible() {
        format!(
            "`{form}`: supported (worst |E| {worst} %){}",
            if val.on_bound.is_empty() {
                String::new()
            } else {
                format!(
                    "; but the operators {} sit on a bound of the people's range (grip, push or subject factor), so the form needs people at its edge",
                    val.on_bound.join(", ")
                )
            }
        )
    } else if !val.missing.is_empty() {
        format!(
            "`{form}`: not decided: no baseline run of {} in this form",
            val.missing.join(", ")
        )
    } else if !val.outside.is_empty() {
        format!(
            "`{form}`: not supported: its operators are not people ({})",
            val.outside
                .iter()
                .map(|(h, ps)| format!("{h}: {}", ps.join(", ")))
                .collect::<Vec<_>>()
                .join("; ")
        )
    } else {
        format!("`{form}`: not supported (worst |E| {worst} %, beyond 2·u_val)")
    }
}

/// The hammer of each form against the article: blow rate, lift, the floor
/// force against the return spring's, energy per blow (baseline runs, mean
/// over the hands).
pub fn hammer_section(parts: &[Part]) -> Section {
    let mut sec = Section::new("The hammer in each form");
    sec.push(Block::Paragraph(Text::from(
        "The baseline's hammer in each form, mean over its hands, against what the article shows: a blow rate of \
         42 Hz in the test (32 Hz under load, §5), a hammer lift of just over 1 mm (Fig. 10) with an overshoot (Fig. 14), \
         and floor forces much larger than the return spring's (Fig. 11). Peak floor force: the floor's stiffness \
         (preload / floor penetration) times the largest penetration; peak spring force: preload + stiffness × largest lift.",
    )));
    let mut against = vec![];
    let mut far = false;
    let mut t = Table::new(
        &[
            "form",
            "blow rate (Hz)",
            "largest lift (mm)",
            "peak floor force (kN)",
            "peak spring force (kN)",
            "energy per blow (J)",
            "contacts per blow",
            "later contacts' energy (J per blow)",
        ],
        &Align::columns("lrrrrrrr"),
    );
    for p in parts {
        let runs: Vec<(&RunResult, &crate::study::expand::RunSpec)> = p
            .results
            .iter()
            .filter(|r| r.variant == BASELINE && r.is_ok())
            .filter_map(|r| p.plan.runs.iter().find(|s| s.index == r.index).map(|s| (r, s)))
            .collect();
        let mean = |f: &dyn Fn(&RunResult, &crate::params::Params) -> Option<f64>| {
            let v: Vec<f64> = runs.iter().filter_map(|(r, s)| f(r, &s.params)).collect();
            (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
        };
        let summary = |r: &RunResult| r.computed().map(|c| c.summary);
        let rate = mean(&|r, _| r.tightening().map(|t| t.blow_rate_hz));
        let lift = mean(&|r, _| summary(r).map(|s| s.max_hammer_lift_m * 1e3));
        let floor = mean(&|r, q| {
            summary(r)
                .map(|s| q.hammer.spring_preload_n / q.hammer.floor_penetration_m * s.max_floor_penetration_m / 1e3)
        });
        let spring = mean(&|r, q| {
            summary(r)
                .map(|s| (q.hammer.spring_preload_n + q.hammer.spring_stiffness_n_per_m * s.max_hammer_lift_m) / 1e3)
        });
        t.row(vec![
            p.form.name.clone(),
            fmt::num(rate, 1),
            fmt::num(lift, 2),
            fmt::num(floor, 2),
            fmt::num(spring, 2),
            fmt::num(mean(&|r, _| r.tightening().and_then(|t| t.energy_per_blow_j)), 3),
            fmt::num(mean(&|r, _| r.tightening().and_then(|t| t.contacts_per_blow)), 2),
            fmt::num(mean(&|r, _| r.tightening().and_then(|t| t.later_contact_energy_j)), 3),
        ]);
        if let (Some(rate), Some(lift), Some(floor), Some(spring)) = (rate, lift, floor, spring) {
            far |= lift > 2.0 * ARTICLE_LIFT_MM;
            against.push(format!(
                "`{}`: blow rate {} against the article's {ARTICLE_BLOW_RATE_HZ} Hz, lift {:.1}× its ≈ {ARTICLE_LIFT_MM} mm, \
                 floor force {:.1}× the spring's",
                p.form.name,
                fmt::signed_pct(100.0 * (rate / ARTICLE_BLOW_RATE_HZ - 1.0)),
                lift / ARTICLE_LIFT_MM,
                floor / spring
            ));
        }
    }
    sec.push(Block::Table(t));
    if !against.is_empty() {
        sec.push(Block::Paragraph(Text::from(format!(
            "{}.{}",
            against.join("; "),
            if far {
                " A lift more than twice the article's means the model's hammer travels further than the tool's: \
                 the vibration it matches is not evidence that it reproduces the hammer's motion."
            } else {
                ""
            }
        ))));
    }
    sec
}

/// The blow rate of the article's test (§5, anvil held, 13 500 RPM), Hz.
pub const ARTICLE_BLOW_RATE_HZ: f64 = 42.0;
/// The hammer lift of the article's Fig. 10 ("just over 1 mm"), mm.
pub const ARTICLE_LIFT_MM: f64 = 1.0;

#[cfg(test)]
mod tests {
    use super::*;

    fn part(name: &str, rows: Vec<(&str, f64, Option<f64>)>) -> Part {
        let file = crate::study::expand::parse_study(
            std::path::Path::new("t.ron"),
            "Study(title: \"t\", baseline: Baseline(preset: \"fixed-anvil\"), duration_s: 0.02, window_s: 0.01)".into(),
        )
        .unwrap();
        let plan = crate::study::expand::plan(file).unwrap();
        Part {
            form: FormInfo {
                name: name.into(),
                description: String::new(),
                hands: vec![],
                hand_models: vec![],
                trials: vec![],
                population: vec![],
                population_models: vec![],
            },
            plan,
            results: vec![],
            ranking: DataFrame::default(),
            rows: rows
                .into_iter()
                .map(|(v, change, err)| RankRow {
                    variant: v.into(),
                    red: Some(-change),
                    red_err: err,
                    red_axes: [Some(-change), Some(-change / 2.0), Some(-change * 2.0)],
                    ..RankRow::default()
                })
                .collect(),
            validation: None,
        }
    }

    #[test]
    fn a_conclusion_needs_every_form_to_agree_within_the_error() {
        let a = part("a", vec![("cut", -50.0, Some(1.0)), ("iso", -10.0, Some(0.5))]);
        let b = part("b", vec![("cut", -49.0, Some(0.5)), ("iso", 4.0, Some(0.5))]);
        let both = [&a, &b];
        assert_eq!(
            verdict("cut", &both),
            Verdict::Agree {
                low: -50.0,
                high: -49.0
            }
        );
        // opposite signs
        assert!(matches!(verdict("iso", &both), Verdict::Depends { .. }));
        // same sign, spread beyond the combined error
        let c = part("c", vec![("cut", -40.0, Some(0.5))]);
        match verdict("cut", &[&a, &c]) {
            Verdict::Depends { why, settle } => {
                assert!(why.contains("spread 10.0") && why.contains("in c"), "{why}");
                // z differs most (changes × 2)
                assert!(settle.starts_with("the z-axis"), "{settle}");
            }
            v => panic!("{v:?}"),
        }
        // not defined in one form
        assert!(matches!(verdict("iso", &[&a, &c]), Verdict::Depends { why, .. } if why.contains("not defined in c")));
        // no error estimate: no conclusion
        let d = part("d", vec![("cut", -50.0, None)]);
        assert!(matches!(verdict("cut", &[&a, &d]), Verdict::Unresolved { .. }));
        // one form: its own answer
        assert_eq!(
            verdict("cut", &[&a]),
            Verdict::Agree {
                low: -50.0,
                high: -50.0
            }
        );
        assert_eq!(verdict("cut", &[]), Verdict::NoForm);
        // a change inside its own error bar has no sign, even where the forms agree
        let e = part("e", vec![("cut", -1.0, Some(5.0))]);
        let f = part("f", vec![("cut", -2.0, Some(5.0))]);
        match verdict("cut", &[&e, &f]) {
            Verdict::Unresolved { why, .. } => assert!(why.contains("within its numerical error in e, f"), "{why}"),
            v => panic!("{v:?}"),
        }
    }

    fn validation(outside: Vec<(String, Vec<&'static str>)>, missing: Vec<String>) -> FormValidation {
        FormValidation {
            samples: vec![],
            outside,
            on_bound: vec![],
            u_num_estimated: false,
            missing,
            prediction: None,
        }
    }

    #[test]
    fn a_form_verdict_says_why_the_form_is_not_supported() {
        let not_people = form_verdict("a", &validation(vec![("op".into(), vec!["x", "z"])], vec![]));
        assert!(
            not_people.starts_with("`a`: not supported: its operators are not people"),
            "{not_people}"
        );
        assert!(not_people.contains("op: x, z"), "{not_people}");
        let undecided = form_verdict("b", &validation(vec![], vec!["s1".into()]));
        assert!(
            undecided.contains("not decided") && undecided.contains("s1"),
            "{undecided}"
        );
        assert!(!undecided.contains("supported (worst"), "{undecided}");
    }

    #[test]
    fn a_comparison_row_has_the_form_sample_hand_three_axes_the_worst_and_the_verdict() {
        let smp = SampleComparison {
            sample: "s".into(),
            hand: "h".into(),
            axes: [None, None, None],
        };
        let row = comparison_row("f", &smp);
        assert_eq!(row.len(), 8);
        assert_eq!(&row[..3], ["f", "s", "h"]);
        assert!(row[3..6].iter().all(|c| c == "no run"));
        assert_eq!(row[7], "no", "an axis without a run is not within 2·u_val");
    }
}
