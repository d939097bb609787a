//! The report's first screen: one short paragraph and one table that answer
//! the study's question per concept — a sweep summarised by its best point
//! and its range — in every form the measurements support, with each
//! change's error bar, the tightening verdict and the answer. Rejected
//! forms are not shown here (they have their own section); the measurement
//! that would decide between the supported forms is named once.

use crate::study::expand::{Plan, VariantInfo, BASELINE};
use crate::study::format as fmt;
use crate::study::report::document::{Align, Block, Section, Table, Text};
use crate::study::report::forms::{admissible, form_names, rejected, verdict, Part, Verdict};
use crate::study::report::rows::RankRow;

/// The heading of the first screen.
pub const HEADING: &str = "Answer";

/// A concept in one form: its best point's row, and the range of the
/// change (%) over its points with a result.
type InForm<'a> = (Option<&'a RankRow>, Option<(f64, f64)>);

/// One concept's summary over the supported forms.
struct ConceptAnswer<'a> {
    concept: &'a str,
    /// The sweep point the answer is given for (the best mean change over
    /// the supported forms); its swept values, empty for a single variant.
    best: &'a VariantInfo,
    /// The number of points of the concept.
    points: usize,
    /// Per supported form: the best point's row, and the range of the
    /// change (%) over the concept's points with a result.
    forms: Vec<InForm<'a>>,
    verdict: Verdict,
    /// The study's design constraints the best point breaks in the
    /// supported forms (`None`: the study has none).
    breaks: Option<Vec<String>>,
}

impl ConceptAnswer<'_> {
    /// The best point's mean change over the forms that have it (%).
    fn mean_change(&self) -> Option<f64> {
        let v: Vec<f64> = self.forms.iter().filter_map(|(r, _)| r.and_then(|r| r.red)).collect();
        (!v.is_empty()).then(|| -v.iter().sum::<f64>() / v.len() as f64)
    }

    fn flagged(&self) -> bool {
        self.forms.iter().any(|(r, _)| r.is_some_and(|r| r.flag))
    }
}

/// A signed change without its unit, `−38.4`.
fn signed(change_pct: f64) -> String {
    fmt::signed_pct(change_pct).trim_end_matches(" %").to_string()
}

/// The a_hv change of `r` against its reference with its error bar, `−38.4 ± 16.8 %`.
fn change_cell(r: Option<&RankRow>) -> String {
    match r.map(|r| (r.red, r.red_err)) {
        None => "not defined".into(),
        Some((Some(red), Some(e))) => match r.and_then(|r| Some((r.red_min?, r.red_max?))) {
            // the spread over operators apart from the uncertainty of their mean
            Some((lo, hi)) if r.is_some_and(|r| r.verdict.is_some()) && lo != hi => format!(
                "{} ± {e:.1} % (operators {} … {})",
                signed(-red),
                signed(-hi),
                signed(-lo)
            ),
            _ => format!("{} ± {e:.1} %", signed(-red)),
        },
        Some((Some(red), None)) => format!("{} (no error estimate)", fmt::signed_pct(-red)),
        Some((None, _)) => "no result".into(),
    }
}

/// What the tightening metric is, in words.
fn metric_words(m: crate::simulation::TighteningMetric) -> &'static str {
    use crate::simulation::TighteningMetric as T;
    match m {
        T::EnergyPerBlow => "energy per blow",
        T::PeakTorque => "peak torque",
        T::TimeToTarget => "time to the target torque, inverted",
    }
}

/// The swept values of a sweep point, `isolator_hz = 40`.
fn point_label(v: &VariantInfo) -> String {
    fmt::point(v.swept.iter().map(|(p, x)| (p.as_str(), *x)))
}

/// The study's design constraints variant `variant` breaks in `forms`, for
/// its worst operator (each against the baseline of the same operator and
/// form, as the optimiser reads them), as "limit (value)"; a constraint on
/// hardware the variant does not have (an isolator's travel without one)
/// does not apply; a failed run leaves the variant unchecked, said so.
/// `None` without constraints.
fn design_breaks(plan: &Plan, variant: &str, forms: &[&Part]) -> Option<Vec<String>> {
    use crate::study::expand::optimize_spec::Constraint;
    let constraints = &plan.file.study.design_constraints;
    if constraints.is_empty() {
        return None;
    }
    let mut out = vec![];
    for p in forms {
        let paired = crate::study::analysis::optimize::paired(&p.plan, &p.results);
        let pairs = |v: &str| -> Vec<(&crate::study::expand::RunSpec, &crate::study::run::result::RunResult)> {
            paired.iter().copied().filter(|(s, _)| s.variant == v).collect()
        };
        let runs = pairs(variant);
        if runs.is_empty() {
            continue;
        }
        let base = pairs(BASELINE);
        let form = if forms.len() > 1 {
            format!(" in `{}`", p.form.name)
        } else {
            String::new()
        };
        if runs.iter().chain(&base).any(|(_, r)| !r.is_ok()) {
            out.push(format!("not checked{form}: a run of it or of the baseline failed"));
            continue;
        }
        let values = crate::study::analysis::optimize::constraint_values(constraints, &runs, &base);
        for (c, (value, margin)) in constraints.iter().zip(values) {
            let applies = !matches!(c, Constraint::IsolatorTravelMm(_)) || has_isolator(plan, variant);
            if !applies || margin >= 0.0 {
                continue;
            }
            let at = match c {
                Constraint::TighteningRatio(_) | Constraint::PeakTorqueRatio(_) => format!("×{value:.2}"),
                Constraint::BlowRateHz(_) => format!("{value:.1} Hz"),
                Constraint::IsolatorTravelMm(_) => format!("{value:.2} mm"),
                Constraint::AddedMassKg(_) => format!("{value:.2} kg"),
            };
            out.push(format!("{} ({at}, worst operator{form})", c.describe()));
        }
    }
    Some(out)
}

/// Whether variant `variant`'s runs have a carrier isolator.
fn has_isolator(plan: &Plan, variant: &str) -> bool {
    plan.runs
        .iter()
        .any(|s| s.variant == variant && s.params.mitigation.isolator_hz > 0.0)
}

/// Every concept of the plan (in plan order) summarised over `forms`.
fn concepts<'a>(plan: &'a Plan, forms: &[&'a Part]) -> Vec<ConceptAnswer<'a>> {
    let mut names: Vec<&str> = vec![];
    for v in plan.variants.iter().filter(|v| v.name != BASELINE) {
        if !names.contains(&v.concept.as_str()) {
            names.push(&v.concept);
        }
    }
    let row = |p: &'a Part, variant: &str| p.rows.iter().find(|r| r.variant == variant);
    names
        .into_iter()
        .map(|concept| {
            let points: Vec<&VariantInfo> = plan.variants.iter().filter(|v| v.concept == concept).collect();
            // the best point: the lowest mean change over the forms where it has a result
            let mean = |v: &VariantInfo| {
                let c: Vec<f64> = forms
                    .iter()
                    .filter_map(|p| row(p, &v.name).and_then(|r| r.red))
                    .collect();
                (!c.is_empty()).then(|| -c.iter().sum::<f64>() / c.len() as f64)
            };
            // with design constraints, the best point that meets them (if one does); each point checked once
            let breaks: Vec<Option<Vec<String>>> = points.iter().map(|v| design_breaks(plan, &v.name, forms)).collect();
            let ranked = |only: bool| {
                (0..points.len())
                    .filter(|k| !only || breaks[*k].as_ref().is_none_or(|b| b.is_empty()))
                    .filter_map(|k| mean(points[k]).map(|m| (k, m)))
                    .min_by(|a, b| a.1.total_cmp(&b.1))
                    .map(|(k, _)| k)
            };
            let best_k = ranked(true).or_else(|| ranked(false)).unwrap_or(0);
            let best = points[best_k];
            let per_form = forms
                .iter()
                .map(|p| {
                    let changes: Vec<f64> = points
                        .iter()
                        .filter_map(|v| row(p, &v.name).and_then(|r| r.red).map(|r| -r))
                        .collect();
                    let range = (!changes.is_empty()).then(|| {
                        (
                            changes.iter().copied().fold(f64::INFINITY, f64::min),
                            changes.iter().copied().fold(f64::NEG_INFINITY, f64::max),
                        )
                    });
                    (row(p, &best.name), range)
                })
                .collect();
            ConceptAnswer {
                concept,
                best,
                points: points.len(),
                forms: per_form,
                verdict: verdict(&best.name, forms),
                breaks: breaks[best_k].clone(),
            }
        })
        .collect()
}

/// The tightening verdict of a concept's best point over the forms: the
/// mean ratio, and for a flagged point what fell below the tolerance and
/// the worst operator's ratio.
fn tightening_cell(plan: &Plan, a: &ConceptAnswer) -> String {
    let rows: Vec<&RankRow> = a.forms.iter().filter_map(|(r, _)| *r).collect();
    let min = |v: &mut dyn Iterator<Item = f64>| v.fold(None, |m: Option<f64>, x| Some(m.map_or(x, |m| m.min(x))));
    let Some(mean) = min(&mut rows.iter().filter_map(|r| r.tightening_ratio)) else {
        return "–".into();
    };
    let flagged: Vec<&&RankRow> = rows.iter().filter(|r| r.flag).collect();
    if flagged.is_empty() {
        return format!("ok (×{mean:.2})");
    }
    let metric = crate::study::store::columns::runs::metric_column(plan.tightening_metric);
    let words = metric_words(plan.tightening_metric);
    let what = flagged[0].criterion.replace(metric, words);
    let worst = min(&mut flagged.iter().filter_map(|r| r.tightening_ratio_min));
    match worst {
        // the metric itself fell: its mean and worst operator's ratio
        Some(w) if flagged[0].criterion.contains(metric) => format!("⚠ {what}: ×{mean:.2}, worst operator ×{w:.2}"),
        // only the blow rate fell (its ratio is in ranking.csv)
        _ => format!("⚠ {what} fell ({words} ×{mean:.2})"),
    }
}

/// The answer for a concept in words.
fn answer_cell(plan: &Plan, a: &ConceptAnswer, forms: &[&Part]) -> String {
    if a.forms.iter().all(|(r, _)| r.is_none()) && !forms.is_empty() {
        // an ideal cut of the axial path has no hardware where the blow reaches the housing through hardware
        let cut = plan
            .undefined
            .iter()
            .any(|u| u.variant == a.best.name && u.reason.refuses(crate::params::AXIAL_TRANSMISSION));
        let shares: Vec<String> = forms
            .iter()
            .filter_map(|p| {
                crate::study::analysis::transfer::baseline_axial_share(&p.results, &p.form.name)
                    .map(|sh| format!("{:.1} %", 100.0 * sh[3]))
            })
            .collect();
        return if cut && !shares.is_empty() {
            format!(
                "an ideal cut, no hardware here: the axial blow carries {} of a_hv² (section \"Where the vibration comes from\")",
                shares.join(" / ")
            )
        } else {
            "not defined in the supported forms".into()
        };
    }
    match &a.verdict {
        Verdict::NoForm => "no conclusion: no supported form".into(),
        Verdict::Agree { low, high } => {
            let what = if *high < 0.0 {
                "removes vibration"
            } else {
                "adds vibration"
            };
            let range = if forms.len() > 1 {
                format!(
                    " ({} … {} over the forms)",
                    fmt::signed_pct(*low),
                    fmt::signed_pct(*high)
                )
            } else {
                String::new()
            };
            let cost = if a.flagged() { ", but a weaker blow" } else { "" };
            format!("{what}{range}{cost}")
        }
        Verdict::NoEffect { threshold } => format!("no effect larger than {threshold} %"),
        Verdict::Unresolved { replicas: Some(n), .. } => format!("unresolved: needs about {n} replicas"),
        Verdict::Unresolved { replicas: None, .. } if plan.file.study.replicas.is_some() => {
            "unresolved: more replicas alone would not decide it (its step bias, or forms that disagree)".into()
        }
        Verdict::Unresolved { replicas: None, .. } => {
            "unresolved: no replicas (`replicas: Some(Replicas(count: 3))`)".into()
        }
        Verdict::Depends { .. } => "depends on the form".into(),
    }
}

/// The first screen of a study with forms: the paragraph, the answer table.
pub fn first_screen(plan: &Plan, parts: &[Part]) -> Section {
    let supported = admissible(parts);
    let mut answers = concepts(plan, &supported);
    // the concepts that reduce most first; those without a result keep their order at the end
    answers.sort_by(|a, b| match (a.mean_change(), b.mean_change()) {
        (Some(x), Some(y)) => x.total_cmp(&y),
        (Some(_), None) => std::cmp::Ordering::Less,
        (None, Some(_)) => std::cmp::Ordering::Greater,
        (None, None) => std::cmp::Ordering::Equal,
    });
    let mut sec = Section::new(HEADING);
    sec.push(Block::Paragraph(intro(parts, &supported, &answers)));
    if supported.is_empty() || answers.is_empty() {
        return sec;
    }
    sec.push(Block::Table(table(plan, &answers, &supported)));
    if let Some(v) = validity(plan, &supported) {
        sec.push(Block::Paragraph(v));
    }
    sec
}

/// What the answer's validity rests on, beside it: the form it is given in,
/// how its operators were chosen, what was validated against which
/// measurement and within what, and what was not; `None` without
/// measurements (then nothing was validated, as the intro says).
fn validity(plan: &Plan, supported: &[&Part]) -> Option<Text> {
    let study = &plan.file.study;
    let (part, v) = supported.iter().find_map(|p| p.validation.as_ref().map(|v| (*p, v)))?;
    let baselines: Vec<&crate::study::expand::RunSpec> =
        part.plan.runs.iter().filter(|r| r.variant == BASELINE).collect();
    let people = baselines.iter().filter(|r| r.params.operator.is_person()).count();
    let held = baselines
        .iter()
        .filter(|r| r.params.operator.is_person() && r.params.posture.gravity_m_per_s2 > 0.0)
        .count();
    let lift_mm: Vec<f64> = part
        .results
        .iter()
        .filter(|r| r.variant == BASELINE && r.is_ok())
        .filter_map(|r| r.computed().map(|c| c.summary.max_hammer_lift_m * 1e3))
        .collect();
    let operators =
        if people == baselines.len() && people > 0 && v.prediction.is_some() && v.samples.is_empty() {
            format!(
                "its {people} operators are people drawn from a population (the KIT hand-arm chains with the postural \
             hold{})",
                if held == people {
                    ", the tool hung in gravity"
                } else {
                    ""
                },
            )
        } else if people == baselines.len() && people > 0 {
            format!(
            "its {people} operators are people (the KIT hand-arm chains with the postural hold{}), each fitted to one \
             measured operator by grip force, push force and subject factor ({} of them with a fitted property on a \
             bound of its range)",
            if held == people { ", the tool hung in gravity" } else { "" },
            v.on_bound.len()
        )
        } else {
            format!(
                "its {} operators are the article's spring hands (Table 3), not people",
                baselines.len()
            )
        };
    let lift = match (
        lift_mm.iter().copied().reduce(f64::min),
        lift_mm.iter().copied().reduce(f64::max),
    ) {
        (Some(lo), Some(hi)) => format!(
            "; the hammer lifts {} mm in the baseline, where the article's Fig. 10 shows just over 1 mm",
            if (hi - lo) < 0.05 {
                format!("{hi:.1}")
            } else {
                format!("{lo:.1}–{hi:.1}")
            }
        ),
        _ => String::new(),
    };
    let validated = match &v.prediction {
        Some(p) => {
            let (inside, of) = p.inside_count();
            let (out, n) = p.operators_outside();
            let people = p.bands.iter().flatten().map(|b| b.people).max().unwrap_or(0);
            let off: Vec<String> = p
                .bias()
                .iter()
                .zip(["x", "y", "z"])
                .filter_map(|(b, axis)| b.map(|b| format!("{axis} {:+.0} %", 100.0 * b)))
                .collect();
            format!(
                "its baseline's Wh RMS per axis predicted over {people} people drawn as the literature states them \
                 (none fitted), against the {n} measured operators (Table 2): {out} of {n} operators outside the \
                 population's central 90 % widened by 2·√(u_num² + u_D²) on some axis ({inside} of {of} values \
                 inside), as many as chance explains ({}; rejected below {}, a weak test with {n} \
                 operators); the population's median against the operators' mean: {}",
                p.p_text(),
                crate::validation::REJECT_ALPHA,
                off.join(", ")
            )
        }
        None => format!(
            "its baseline's Wh RMS per axis against the {} measured operators (Table 2), within {} of each \
             measured value at most (ASME V&V 20: |E| ≤ 2·u_val)",
            v.samples.len(),
            v.worst_pct().map_or("—".to_string(), |w| format!("{w:.0} %")),
        ),
    };
    Some(Text::new().strong("What this rests on. ").plain(format!(
        "The answer is the form {}'s: {operators}. Validated: {validated}, u_D assumed {} % of the measured value \
         ({}). Not validated: no mitigation concept has been measured — every change above is the model's \
         prediction{lift}.",
        if part.form.name.is_empty() {
            "model"
        } else {
            part.form.name.as_str()
        },
        fmt::shortest(study.measurement_uncertainty_pct),
        study.measurement_uncertainty_source
    )))
}

/// The first screen's paragraph: what is compared in which forms, the most
/// effective concept, and the measurement that decides where the forms disagree.
fn intro(parts: &[Part], supported: &[&Part], answers: &[ConceptAnswer]) -> Text {
    let has_measurements = parts.iter().any(|p| p.validation.is_some());
    let code = form_names;
    let rejected = rejected(parts, supported);
    let n_hands = supported.first().map_or(0, |p| p.plan.hands.len());
    let mut para = String::new();
    let mut text = Text::new();
    if supported.is_empty() {
        para.push_str(
            "No form of the model is supported by the measurements (section \"Which forms the measurements \
             support\"), so the study gives no answer; the forms' numbers are in section \"Forms the measurements \
             reject\".",
        );
        if let Some(c) = crate::study::report::forms::closest(parts) {
            let why = c
                .validation
                .as_ref()
                .and_then(|v| v.prediction.as_ref())
                .filter(|p| p.decided())
                .map(|p| {
                    let (out, n) = p.operators_outside();
                    let off = p.off_axes();
                    format!(
                        " ({out} of {n} measured operators outside its predicted band, {}{})",
                        p.p_text(),
                        if off.is_empty() {
                            String::new()
                        } else {
                            format!("; its people's median against the operators' mean: {}", off.join(", "))
                        }
                    )
                })
                .unwrap_or_default();
            para.push_str(&format!(
                " The closest form is `{}`{why}: its sections below are shown for orientation only.",
                c.form.name
            ));
        }
    } else {
        // a study without forms has one unnamed part: the model
        let unnamed = supported.len() == 1 && supported[0].form.name.is_empty();
        para.push_str(&format!(
            "Change of the vibration total value a_hv at the handle (ISO 5349-1) of each concept against the baseline, \
             mean over the {n_hands} operators, ± its error bar (percentage points: with replicas, the 95 % half-width of \
             that mean from each operator's change taken replica by replica; the operators' own spread in brackets), \
             in {}{}{}. A change counts only beyond its error bar{}; one whose whole interval lies inside \
             ±{} % has no effect. ",
            if unnamed {
                "the model"
            } else if supported.len() == 1 {
                "the form"
            } else {
                "each form"
            },
            if unnamed {
                String::new()
            } else {
                format!(" {}", code(supported))
            },
            if unnamed {
                String::new()
            } else if !has_measurements {
                " (the study has no measurements to choose a form with: every form counts)".to_string()
            } else if rejected.is_empty() {
                ", which the measurements support".to_string()
            } else {
                format!(
                    ", which the measurements support; they reject {} (section \"Forms the measurements reject\")",
                    code(&rejected)
                )
            },
            if supported.len() > 1 {
                ", and a conclusion only where the forms agree"
            } else {
                ""
            },
            crate::uncertainty::NO_EFFECT_PCT
        ));
        if unnamed && !supported[0].plan.file.study.measurements.is_empty() {
            para.push_str(
                "The study lists no model forms, so its measurements do not choose one: how far the model lies from \
                 them is in its validation section, and the answer holds only as far as they agree. ",
            );
        }
        if let Some(best) = answers
            .iter()
            .find(|a| matches!(a.verdict, Verdict::Agree { high, .. } if high < 0.0))
        {
            let at = if best.points > 1 {
                format!(" at {}", point_label(best.best))
            } else {
                String::new()
            };
            text = text
                .plain(para.clone())
                .plain("Most effective: ")
                .strong(best.concept)
                .plain(format!(
                    "{at}{}{}.",
                    if best.flagged() {
                        ", at the cost of a weaker blow (tightening column)"
                    } else {
                        ", without weakening the blow"
                    },
                    match &best.breaks {
                        Some(b) if !b.is_empty() => format!(
                            "; it breaks the design constraints ({}), and none of its points meets them",
                            b.join("; ")
                        ),
                        Some(_) => "; it meets the design constraints".to_string(),
                        None => String::new(),
                    }
                ));
            para.clear();
            // a most effective concept that breaks the design constraints: the best one that meets them
            let breaks = |a: &ConceptAnswer| a.breaks.as_ref().is_some_and(|b| !b.is_empty());
            if breaks(best) {
                let admissible = answers.iter().find(|a| {
                    a.breaks.as_ref().is_some_and(|b| b.is_empty())
                        && matches!(a.verdict, Verdict::Agree { high, .. } if high < 0.0)
                });
                para.push_str(&match admissible {
                    Some(a) => format!(
                        " The most effective concept that meets them: {}{} ({} % a_hv).",
                        a.concept,
                        if a.points > 1 {
                            format!(" at {}", point_label(a.best))
                        } else {
                            String::new()
                        },
                        a.mean_change().map_or("–".into(), signed)
                    ),
                    None => " No concept that meets them reduces a_hv beyond its error bar.".into(),
                });
            }
        } else {
            para.push_str(if unnamed {
                "No concept reduces a_hv beyond its error bar."
            } else {
                "No concept reduces a_hv beyond its error bar in every supported form."
            });
        }
        // the forms disagree only where there are two
        let defined = |a: &ConceptAnswer| supported.len() > 1 && a.forms.iter().all(|(r, _)| r.is_some());
        if let Some(settle) = answers.iter().filter(|a| defined(a)).find_map(|a| match &a.verdict {
            Verdict::Depends { settle, .. } => Some(settle.as_str()),
            _ => None,
        }) {
            para.push_str(&format!(
                " Where the answer depends on the form, the measurement that decides: {settle}."
            ));
        }
    }
    let answered: Vec<&str> = answers
        .iter()
        .filter(|a| a.forms.iter().any(|(r, _)| r.is_some()))
        .map(|a| a.concept)
        .collect();
    if let Some(f) = families(supported.first().map(|p| &p.plan), &answered) {
        para.push_str(&f);
    }
    text.plain(para)
}

/// The sentence naming the concept families the study answers, each with
/// its concepts (by their transforms) among `answered` (those with a result
/// in a supported form), or `None` when none has one.
fn families(plan: Option<&Plan>, answered: &[&str]) -> Option<String> {
    use crate::study::expand::spec::ConceptFamily;
    let study = &plan?.file.study;
    let mut by: Vec<(ConceptFamily, Vec<&str>)> = vec![];
    for v in study.variants.iter().filter(|v| answered.contains(&v.name.as_str())) {
        let mut fs: Vec<ConceptFamily> = v.transforms.iter().filter_map(|t| t.family()).collect();
        fs.sort();
        fs.dedup();
        for f in fs {
            match by.iter_mut().find(|(g, _)| *g == f) {
                Some((_, names)) => names.push(&v.name),
                None => by.push((f, vec![&v.name])),
            }
        }
    }
    if by.is_empty() {
        return None;
    }
    by.sort_by_key(|(f, _)| *f);
    let list: Vec<String> = by
        .iter()
        .map(|(f, names)| format!("{} ({})", f.name(), names.join(", ")))
        .collect();
    Some(format!(" Concept families this study answers: {}.", list.join("; ")))
}

/// The answer table: per concept its best point, the change ± error and the
/// sweep's range in each supported form, the tightening verdict, the answer.
fn table(plan: &Plan, answers: &[ConceptAnswer], supported: &[&Part]) -> Table {
    let swept = answers.iter().any(|a| a.points > 1);
    let mut header: Vec<String> = vec!["concept".into()];
    if swept {
        header.push("best point".into());
    }
    let of = |p: &Part| {
        if p.form.name.is_empty() {
            String::new()
        } else {
            format!(", {}", p.form.name)
        }
    };
    for p in supported {
        header.push(format!("a_hv change ± error{}", of(p)));
        if swept {
            header.push(format!("range over the sweep{}", of(p)));
        }
    }
    header.push(format!(
        "tightening ({} vs baseline)",
        metric_words(plan.tightening_metric)
    ));
    let constrained = !plan.file.study.design_constraints.is_empty();
    if constrained {
        header.push("design constraints".into());
    }
    header.push("answer".into());
    let mut align = String::from("l");
    if swept {
        align.push('l');
    }
    align.push_str(&if swept { "rr" } else { "r" }.repeat(supported.len()));
    align.push_str(if constrained { "lll" } else { "ll" });
    let header_refs: Vec<&str> = header.iter().map(String::as_str).collect();
    let mut table = Table::new(&header_refs, &Align::columns(&align));
    for a in answers {
        let mut cells = vec![a.concept.to_string()];
        if swept {
            cells.push(if a.points > 1 {
                format!("{} ({} points)", point_label(a.best), a.points)
            } else {
                "–".into()
            });
        }
        for (r, range) in &a.forms {
            cells.push(change_cell(*r));
            if swept {
                cells.push(match range {
                    Some((lo, hi)) if a.points > 1 => format!("{} … {} %", signed(*lo), signed(*hi)),
                    _ => "–".into(),
                });
            }
        }
        cells.push(tightening_cell(plan, a));
        if constrained {
            cells.push(match &a.breaks {
                _ if a.forms.iter().all(|(r, _)| r.is_none()) => "–".into(),
                Some(b) if b.iter().any(|b| b.starts_with("not checked")) => b.join("; "),
                Some(b) if !b.is_empty() => format!("⚠ breaks {}", b.join("; ")),
                _ => {
                    let n = plan.file.study.design_constraints.len();
                    let travel = plan
                        .file
                        .study
                        .design_constraints
                        .iter()
                        .any(|c| matches!(c, crate::study::expand::optimize_spec::Constraint::IsolatorTravelMm(_)));
                    if travel && !a.best.name.is_empty() && !has_isolator(plan, &a.best.name) {
                        format!(
                            "meets the {} that apply (no carrier isolator: its travel does not)",
                            n - 1
                        )
                    } else {
                        format!("meets all {n}")
                    }
                }
            });
        }
        cells.push(answer_cell(plan, a, supported));
        table.row(cells);
    }
    table
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_point_reads_as_its_swept_leaves() {
        let path = crate::params::ParamPath::new("mitigation.isolator_hz").unwrap();
        let v = VariantInfo {
            name: "iso[isolator_hz=40]".into(),
            concept: "iso".into(),
            description: String::new(),
            swept: vec![(path, 40.0)],
            reference: BASELINE.into(),
        };
        assert_eq!(point_label(&v), "isolator_hz = 40");
    }
}

#[cfg(test)]
mod screen_tests {
    use super::*;
    use crate::study::expand::FormInfo;
    use crate::study::report::forms::FormValidation;
    use crate::study::report::render::{Markdown, Renderer};
    use polars::prelude::DataFrame;

    /// A plan with a two-point sweep `iso` and a single variant `cut`.
    fn plan() -> Plan {
        let file = crate::study::expand::parse_study(
            std::path::Path::new("t.ron"),
            "Study(title: \"t\", baseline: Baseline(preset: \"fixed-anvil\"), duration_s: 0.02, window_s: 0.01, \
             variants: [Variant(name: \"iso\", transforms: [], sweep: Some(Values(path: \"grip.z_hz\", values: [20, 40]))), \
             Variant(name: \"cut\", transforms: [RemoveAxialImpact])])"
                .into(),
        )
        .unwrap();
        crate::study::expand::plan(file).unwrap()
    }

    /// A form with the given (variant, change %, error pp) rows; `supported`
    /// decides its validation (none of its operators outside or missing).
    fn part(plan: &Plan, name: &str, supported: bool, rows: &[(&str, f64, f64)]) -> Part {
        let concept = |v: &str| plan.variants.iter().find(|x| x.name == v).unwrap().concept.clone();
        Part {
            form: FormInfo {
                name: name.into(),
                description: String::new(),
                hands: vec!["h".into()],
                hand_models: vec![],
                trials: vec![],
                population: vec![],
                population_models: vec![],
            },
            plan: plan.clone(),
            results: vec![],
            ranking: DataFrame::default(),
            rows: rows
                .iter()
                .map(|&(v, change, err)| RankRow {
                    variant: v.into(),
                    concept: concept(v),
                    red: Some(-change),
                    red_err: Some(err),
                    red_axes: [Some(-change); 3],
                    tightening_ratio: Some(1.0),
                    ..RankRow::default()
                })
                .collect(),
            validation: Some(FormValidation {
                samples: vec![],
                outside: if supported {
                    vec![]
                } else {
                    vec![("op".into(), vec!["x"])]
                },
                on_bound: vec![],
                u_num_estimated: true,
                missing: vec![],
                prediction: None,
            }),
        }
    }

    #[test]
    fn the_first_screen_answers_in_the_supported_forms_only() {
        let plan = plan();
        let iso = |hz: &str| plan.variants.iter().find(|v| v.name.contains(hz)).unwrap().name.clone();
        let (i20, i40) = (iso("=20"), iso("=40"));
        let good = part(
            &plan,
            "good",
            true,
            &[(&i20, -10.0, 2.0), (&i40, -30.0, 5.0), ("cut", -1.0, 4.0)],
        );
        let bad = part(
            &plan,
            "bad",
            false,
            &[(&i20, -90.0, 1.0), (&i40, -80.0, 1.0), ("cut", -70.0, 1.0)],
        );
        let sec = first_screen(&plan, &[bad, good]);
        let md = Markdown.render(&crate::study::report::document::Document {
            title: "t".into(),
            sections: vec![sec],
        });
        // the rejected form is named once, its numbers nowhere
        assert!(md.contains("they reject `bad`"), "{md}");
        assert!(
            !md.contains("−90.0") && !md.contains("−80.0") && !md.contains("−70.0"),
            "{md}"
        );
        // the sweep by its best point and range, the best concept first, each change with its error bar
        let table: Vec<&str> = md.lines().filter(|l| l.starts_with("| ")).collect();
        assert_eq!(table.len(), 3, "{md}");
        assert!(
            table[0].contains("a_hv change ± error, good") && !table[0].contains("bad"),
            "{md}"
        );
        assert!(
            table[1].starts_with(
                "| iso | z_hz = 40 (2 points) | −30.0 ± 5.0 % | −30.0 … −10.0 % | ok (×1.00) | removes vibration |"
            ),
            "{md}"
        );
        assert!(
            table[2].contains("| cut | – | −1.0 ± 4.0 % |") && table[2].contains("unresolved: no replicas"),
            "{md}"
        );
        assert!(
            md.contains("Most effective: **iso** at z_hz = 40, without weakening the blow."),
            "{md}"
        );
    }

    #[test]
    fn forms_that_disagree_name_the_deciding_measurement_once() {
        let plan = plan();
        let names: Vec<String> = plan.variants.iter().skip(1).map(|v| v.name.clone()).collect();
        let rows_a: Vec<(&str, f64, f64)> = names.iter().map(|n| (n.as_str(), -30.0, 2.0)).collect();
        let rows_b: Vec<(&str, f64, f64)> = names.iter().map(|n| (n.as_str(), 20.0, 2.0)).collect();
        let a = part(&plan, "a", true, &rows_a);
        let b = part(&plan, "b", true, &rows_b);
        let md = Markdown.render(&crate::study::report::document::Document {
            title: "t".into(),
            sections: vec![first_screen(&plan, &[a, b])],
        });
        assert_eq!(md.matches("the measurement that decides").count(), 1, "{md}");
        assert_eq!(md.matches("| depends on the form |").count(), 2, "{md}");
        assert!(
            md.contains("No concept reduces a_hv beyond its error bar in every supported form."),
            "{md}"
        );
    }

    #[test]
    fn a_concept_that_breaks_a_design_constraint_is_marked() {
        // 20 ms runs strike no blow: a blow rate of 0 Hz breaks a 30 Hz limit
        let plan = crate::study::testutil::plan_of(&crate::study::testutil::STUDY.replace(
            "hands: [",
            "design_constraints: [BlowRateHz(30), AddedMassKg(1)], hands: [",
        ));
        let results = crate::study::testutil::results(&plan);
        let mut p = part(&plan, "", true, &[("cut", -10.0, 1.0)]);
        p.results = results;
        let b = design_breaks(&plan, "cut", &[&p]).unwrap();
        assert_eq!(b.len(), 1, "{b:?}");
        assert!(b[0].starts_with("blow rate ≥ 30 Hz (0.0 Hz, worst operator"), "{b:?}");
        // without design constraints nothing is checked
        let none = crate::study::testutil::plan();
        assert!(design_breaks(&none, "cut", &[&p]).is_none());
        // the Answer's table says it
        let answers = concepts(&plan, &[&p]);
        let t = table(&plan, &answers, &[&p]);
        let text = Markdown.render(&crate::study::report::document::Document {
            title: String::new(),
            sections: vec![{
                let mut s = Section::new("x");
                s.push(Block::Table(t));
                s
            }],
        });
        assert!(
            text.contains("design constraints") && text.contains("⚠ breaks blow rate ≥ 30 Hz"),
            "{text}"
        );
    }
}
