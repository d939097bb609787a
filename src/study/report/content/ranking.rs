//! The report's ranking sections: the headline (each best concept's change
//! of a_hv and of the time to the exposure action value), the forms, the
//! ranking table and how to read it, the Pareto front, the error estimates
//! and the per-hand table.

use super::{mechanism_sentence, MAX_TABLE_ROWS};
use crate::params::MechanismForm;
use crate::study::expand::spec::{TighteningMetric, Transform};
use crate::study::expand::{Plan, BASELINE};
use crate::study::format as fmt;
use crate::study::report::document::{Align, Block, Section, Table, Text};
use crate::study::report::rows::{rank_rows, RankRow};
use crate::study::run::result::RunResult;
use crate::study::StudyError;
use polars::prelude::DataFrame;

/// Trigger time to reach the exposure action value at `a_hv`, h.
fn hours_to_eav(a_hv: f64) -> f64 {
    crate::metrics::exposure(a_hv, 1.0).time_to_eav_h
}

/// One sentence per best concept: the change of a_hv over the operators and
/// what it means for the daily time to the exposure action value.
fn headline_section(plan: &Plan, rows: &[RankRow]) -> Section {
    let a_hv_of = |name: &str| rows.iter().find(|r| r.variant == name).and_then(|r| r.a_hv);
    let mut concepts: Vec<&str> = vec![];
    let mut best: Vec<&RankRow> = vec![];
    for r in rows.iter().filter(|r| r.rank.is_some() && r.variant != BASELINE) {
        if !concepts.contains(&r.concept.as_str()) {
            concepts.push(&r.concept);
            best.push(r);
        }
    }
    let n_hands = plan.hands.len();
    let mut items = vec![];
    for r in best.iter().take(plan.file.study.top_spectra.max(1)) {
        let (Some(a), Some(b)) = (r.a_hv, a_hv_of(&r.reference)) else {
            continue;
        };
        let against = if r.reference == BASELINE {
            String::new()
        } else {
            format!(" (against `{}`)", r.reference)
        };
        let spread = match (r.red_min, r.red_max) {
            (Some(lo), Some(hi)) if n_hands > 1 => format!(
                ", {} … {} over the {n_hands} {}",
                fmt::signed_pct(-hi),
                fmt::signed_pct(-lo),
                if plan.trials.is_empty() {
                    "operators"
                } else {
                    "runs of the type test"
                }
            ),
            _ => String::new(),
        };
        let (t0, t1) = (hours_to_eav(b), hours_to_eav(a));
        let verb = if t1 >= t0 { "rises" } else { "falls" };
        let tight = if r.flag {
            format!(
                " ⚠ Tightening may suffer: {} below the reference's (tightening ratio {}, {} for the worst hand).",
                r.criterion,
                fmt::num(r.tightening_ratio, 2),
                fmt::num(r.tightening_ratio_min, 2)
            )
        } else {
            String::new()
        };
        items.push(Text::new().strong(r.variant.as_str()).plain(format!(
            "{against}: a_hv {} → {} m/s², {}{spread}; the daily trigger time to the exposure action value (2.5 m/s² A(8)) {verb} from {} to {}.{tight}",
            fmt::num(Some(b), 2),
            fmt::num(Some(a), 2),
            fmt::change_of_reduction(r.red),
            fmt::hours(t0),
            fmt::hours(t1),
        )));
    }
    if best.is_empty() {
        items.push(Text::from("No variant finished with a result to compare."));
    }
    let mut s = Section::new("Headline");
    s.push(Block::List(items));
    s.push(Block::Paragraph(Text::from(mechanism_sentence(plan))));
    s
}

pub(super) fn ranking_sections(
    plan: &Plan,
    ranking: &DataFrame,
    results: &[RunResult],
) -> Result<Vec<Section>, StudyError> {
    let rows = rank_rows(ranking)?;
    let mut out = vec![headline_section(plan, &rows)];
    out.extend(forms_section(plan, &rows));
    out.push(ranking_section(plan, &rows));
    out.push(front_section(plan, &rows));
    out.push(error_section(plan, &rows, results));
    out.push(per_hand_section(plan, &rows, results));
    Ok(out)
}

/// The ranking table (the best rows and the baseline; every row is in
/// `ranking.csv`) with how to read it.
pub(super) fn ranking_section(plan: &Plan, rows: &[RankRow]) -> Section {
    let metric = plan.tightening_metric;
    let references = named_references(rows);
    let with_against = !references.is_empty();
    let mut sec = Section::new("Ranking");
    sec.push(Block::Paragraph(how_to_read_ranking(plan, &references)));
    let align = if with_against {
        "rllrrrrrrrrrlcl"
    } else {
        "rlrrrrrrrrrlcl"
    };
    let mut t = Table::new(&ranking_header(metric, with_against), &Align::columns(align));
    let shown: Vec<&RankRow> = rows
        .iter()
        .enumerate()
        .filter(|(i, r)| *i < MAX_TABLE_ROWS || r.variant == BASELINE)
        .map(|(_, r)| r)
        .collect();
    if rows.len() > shown.len() {
        sec.push(Block::Paragraph(
            Text::new()
                .plain(format!(
                    "The best {MAX_TABLE_ROWS} of {} variants and the baseline; all in ",
                    rows.len()
                ))
                .code("ranking.csv")
                .plain("."),
        ));
    }
    for r in shown {
        t.row(ranking_row(r, metric, with_against));
    }
    sec.push(Block::Table(t));
    sec
}

/// The references other than the baseline that the variants name, sorted.
fn named_references(rows: &[RankRow]) -> Vec<&str> {
    let mut v: Vec<&str> = rows
        .iter()
        .map(|r| r.reference.as_str())
        .filter(|r| *r != BASELINE)
        .collect();
    v.sort_unstable();
    v.dedup();
    v
}

/// What the ranking is ranked by, what a change is measured against, and
/// what the tightening check, ⚠ and ◆ mean.
fn how_to_read_ranking(plan: &Plan, references: &[&str]) -> Text {
    let s = &plan.file.study;
    let metric = plan.tightening_metric;
    let against = if references.is_empty() {
        "against the baseline with the same hand".to_string()
    } else {
        format!(
            "against each variant's reference with the same hand (the baseline, or the variant named in the `against` column: {})",
            references.join(", ")
        )
    };
    Text::from(format!(
        "Ranked by the mean {} over the hand population (lower is better). Changes are per hand {against}, then averaged: \
         −50 % (×0.50) means half the reference's vibration, +190 % (×2.90) almost three times as much; the range is over the hands. \
         Wh-weighted RMS after ISO 5349-1; a_hv in m/s². Tightening is measured by {}; the tightening ratio is it against the reference with the same hand \
         (mean over hands, worst hand in brackets); ⚠ marks a variant for which, with some hand, it{} drops more than {}% below the reference's, naming the criterion that fired. \
         ◆ marks the Pareto front of a_hv reduction against tightening ratio.",
        s.rank_by.column(),
        metric.describe(),
        if metric == TighteningMetric::TimeToTarget { "" } else { " or the blow rate" },
        s.tightening_tolerance_pct
    ))
}

/// The ranking table's header: `against` only when a variant names a
/// reference other than the baseline, the tightening value by its metric.
fn ranking_header(metric: TighteningMetric, with_against: bool) -> Vec<&'static str> {
    let value_header = match metric {
        TighteningMetric::EnergyPerBlow => "energy per blow (J)",
        TighteningMetric::PeakTorque => "peak torque (N m)",
        TighteningMetric::TimeToTarget => "time to target (s)",
    };
    let mut header = vec!["rank", "variant"];
    if with_against {
        header.push("against");
    }
    header.extend([
        "a_hv (m/s²)",
        "a_hv change (range over hands)",
        "x change",
        "y change",
        "z change",
        "A(8) (m/s²)",
        "blow rate (Hz)",
        value_header,
        "tightening ratio (worst hand)",
        "tightening check",
        "front",
        "within error of",
    ]);
    header
}

/// One variant's cells of the ranking table (the baseline reads `reference`).
fn ranking_row(r: &RankRow, metric: TighteningMetric, with_against: bool) -> Vec<String> {
    let is_base = r.variant == BASELINE;
    let range = match (r.red_min, r.red_max) {
        (Some(lo), Some(hi)) if !is_base => format!(" ({} … {})", fmt::signed_pct(-hi), fmt::signed_pct(-lo)),
        _ => String::new(),
    };
    let bar = match fmt::error_bar(r.red_err) {
        b if is_base || b.is_empty() => String::new(),
        b => format!(" {b}"),
    };
    let change = |v: Option<f64>| {
        if is_base {
            "reference".to_string()
        } else {
            fmt::change_of_reduction(v)
        }
    };
    let mut cells = vec![
        r.rank.map(|r| r.to_string()).unwrap_or_else(|| "–".into()),
        r.variant.clone(),
    ];
    if with_against {
        cells.push(if is_base { String::new() } else { r.reference.clone() });
    }
    let value = match metric {
        TighteningMetric::EnergyPerBlow => fmt::num(r.energy, 3),
        TighteningMetric::PeakTorque => fmt::num(r.peak_torque, 1),
        TighteningMetric::TimeToTarget => fmt::num(r.time_to_target, 3),
    };
    cells.extend([
        fmt::num(r.a_hv, 3),
        format!("{}{bar}{range}", change(r.red)),
        change(r.red_axes[0]),
        change(r.red_axes[1]),
        change(r.red_axes[2]),
        fmt::num(r.a8, 3),
        fmt::num(r.blow, 1),
        value,
        format!(
            "{} ({})",
            fmt::num(r.tightening_ratio, 3),
            fmt::num(r.tightening_ratio_min, 3)
        ),
        if is_base {
            "reference".to_string()
        } else if r.flag {
            format!("⚠ {} below tolerance", r.criterion)
        } else if r.tightening_ratio.is_some() {
            "ok".to_string()
        } else {
            "–".to_string()
        },
        if r.pareto { "◆".to_string() } else { String::new() },
        r.within_error_of.as_ref().map(|o| format!("≈ {o}")).unwrap_or_default(),
    ]);
    cells
}

/// What the time step does to the numbers: the default story, or the
/// study's own error estimates, the method used and the ties.
fn error_section(plan: &Plan, rows: &[RankRow], results: &[RunResult]) -> Section {
    use crate::convergence::{Method, FS_FORMAL, FS_OBSERVED};
    use crate::params::IntegrationScheme;
    let s = &plan.file.study;
    let dt = plan.runs.first().map_or(1e-6, |r| r.params.integration.dt_s);
    let mut sec = Section::new("Numerical error");
    let scheme = match s.scheme {
        IntegrationScheme::PublishedEuler => "the published explicit Euler",
        IntegrationScheme::Converged => "the converged scheme (semi-implicit Euler, contacts located inside the step)",
    };
    let story = match s.scheme {
        IntegrationScheme::PublishedEuler => format!(
            "The runs use {scheme} at dt = {dt:e} s, which is not converged on every axis: on the held anvil its x axis lies up to 6 % \
             from the converged value (low or high, by a different amount for each hand) and y and z within about 1.5 %; it reaches \
             the converged scheme's value only at steps about 64 times finer. \
             For converged numbers set `scheme: Converged` (its Wh RMS changes by less than 0.5 % when the step is halved), \
             and `replicas: Some(Replicas(count: 3))` for an error bar on each number{}.",
            if s.replicas.is_some() { " (this study has them, below)" } else { "" }
        ),
        IntegrationScheme::Converged => format!(
            "The runs use {scheme} at dt = {dt:e} s, whose Wh RMS changes by less than 0.5 % when the step is halved \
             (what still changes is mostly the window's statistics: the blows are chaotic, so each step gives another sample of them); \
             `replicas: Some(Replicas(count: 3))` gives each number its error bar{}.",
            if s.replicas.is_some() { " (this study has them, below)" } else { "" }
        ),
    };
    sec.push(Block::Paragraph(Text::from(story)));
    if let Some(text) = replica_paragraph(plan, results) {
        sec.push(Block::Paragraph(Text::from(text)));
    }
    let bars: Vec<&crate::simulation::ErrorBars> = results
        .iter()
        .filter_map(|r| r.computed())
        .filter_map(|c| c.errors.as_ref())
        .collect();
    if bars.is_empty() {
        return sec;
    }
    let estimates: Vec<crate::convergence::Estimate> = bars
        .iter()
        .flat_map(|b| b.wh_rms.iter().chain([&b.a_hv]).flatten().copied())
        .collect();
    let richardson = estimates.iter().filter(|e| e.method == Method::Richardson).count();
    let propagated = estimates.iter().filter(|e| e.method == Method::Propagated).count();
    let worst = |k: usize| {
        bars.iter()
            .filter_map(|b| if k < 3 { b.wh_rms[k] } else { b.a_hv })
            .map(|e| e.err_pct)
            .fold(None, |m: Option<f64>, x| Some(m.map_or(x, |m| m.max(x))))
    };
    sec.push(Block::Paragraph(Text::from(format!(
        "Each run was rerun at dt/2{} (error_levels = {}). Of the {} estimated values (Wh RMS x, y, z and a_hv per run), {richardson} use Richardson \
         extrapolation with the observed order (safety factor {FS_OBSERVED}), {} the formal order 1 with safety factor {FS_FORMAL} \
         (two levels, or an observed order outside 0.5-3: non-monotone, as event timing makes it), as Roache's grid convergence index does{}. \
         Largest estimated error over the runs: x {} %, y {} %, z {} %, a_hv {} % (per run in `runs.csv`, `*_err_pct`; error bars of the reductions in `ranking.csv`).",
        if s.error_levels == 3 { " and dt/4" } else { "" },
        s.error_levels,
        estimates.len(),
        estimates.len() - richardson - propagated,
        if propagated > 0 {
            format!(
                "; {propagated} a_hv errors are the ones its axes imply (δa/a = Σ (v_k/a)²·δv_k/v_k), larger than a_hv's own estimate"
            )
        } else {
            String::new()
        },
        fmt::num(worst(0), 2),
        fmt::num(worst(1), 2),
        fmt::num(worst(2), 2),
        fmt::num(worst(3), 2),
    ))));
    let stat: Vec<f64> = results.iter().filter_map(|r| r.metrics()?.a_hv_stat_pct).collect();
    if let Some(worst) = stat.iter().copied().reduce(f64::max) {
        sec.push(Block::Paragraph(Text::from(format!(
            "A window of finite length has a statistical error of its own (the blows vary from cycle to cycle): \
             one standard error of the mean square by batch means over blocks of whole blows (merged pairwise \
             until the estimate levels off), at most {worst:.2} % of a_hv here (per run and axis `*_stat_pct`). \
             The error bars and ties combine it with the discretization error as √(err² + (2·stat)²) (`*_unc_pct`)."
        ))));
    }
    let ties: Vec<String> = rows
        .iter()
        .filter_map(|r| r.within_error_of.as_ref().map(|o| format!("`{}` and `{o}`", r.variant)))
        .collect();
    sec.push(Block::Paragraph(Text::from(if ties.is_empty() {
        "Every ranked difference (from the reference and from the next better variant) is larger than the combined error.".to_string()
    } else {
        format!(
            "Not distinguishable at this time step (the difference lies inside the combined error): {}.",
            ties.join("; ")
        )
    })));
    sec
}

/// The Pareto front of vibration against tightening, in a sentence.
fn front_section(plan: &Plan, rows: &[RankRow]) -> Section {
    let mut sec = Section::new("Vibration against tightening");
    let front: Vec<&RankRow> = rows.iter().filter(|r| r.pareto).collect();
    let describe = |r: &&RankRow| {
        format!(
            "`{}` ({} a_hv, tightening ratio {})",
            r.variant,
            fmt::change_of_reduction(r.red),
            fmt::num(r.tightening_ratio, 2)
        )
    };
    let text = if front.is_empty() {
        "No variant has both an a_hv reduction and a tightening ratio, so there is no front.".to_string()
    } else {
        let only_base = front.iter().all(|r| r.variant == BASELINE);
        format!(
            "The front of a_hv reduction against tightening ratio (tightening by {}; figure `pareto`): {}. {}",
            plan.tightening_metric.describe(),
            front.iter().map(describe).collect::<Vec<_>>().join("; "),
            if only_base {
                "No variant lowers the vibration without tightening worse: the baseline alone is on the front."
            } else {
                "Every other variant is dominated: some variant on the front removes at least as much vibration and tightens at least as well."
            }
        )
    };
    sec.push(Block::Paragraph(Text::from(text)));
    sec
}

/// When a study cuts the axial path in both forms of the mechanism, the
/// share of a_hv the cut removes in each form, each against its own form's
/// reference (the baseline; the variant that only switches the form), and
/// whether the article's conclusion — the axial blow dominates — survives.
fn forms_section(plan: &Plan, rows: &[RankRow]) -> Option<Section> {
    let variants = &plan.file.study.variants;
    let is = |v: &&crate::study::expand::spec::Variant, want: &[Transform]| v.sweep.is_none() && v.transforms == want;
    let consistent = Transform::Mechanism(MechanismForm::Consistent);
    let cut_pub = variants.iter().find(|v| is(v, &[Transform::RemoveAxialImpact]))?;
    let cons = variants.iter().find(|v| is(v, std::slice::from_ref(&consistent)))?;
    let cut_cons = variants.iter().find(|v| {
        is(v, &[consistent.clone(), Transform::RemoveAxialImpact])
            || is(v, &[Transform::RemoveAxialImpact, consistent.clone()])
    })?;
    let a = |name: &str| rows.iter().find(|r| r.variant == name).and_then(|r| r.a_hv);
    let (b, cp, c, cc) = (a(BASELINE)?, a(&cut_pub.name)?, a(&cons.name)?, a(&cut_cons.name)?);
    let share_pub = 100.0 * (1.0 - cp / b);
    let share_cons = 100.0 * (1.0 - cc / c);
    let holds = share_cons >= 0.5 * share_pub;
    let mut sec = Section::new("The two forms of the striking mechanism");
    sec.push(Block::Paragraph(Text::from(format!(
        "In the published form, cutting the axial force path removes {share_pub:.1} % of a_hv ({} → {} m/s², `{}` against the baseline). \
         In the momentum-consistent form, where the cam's axial reaction reaches the housing and the preload no longer loads the hand, \
         the same cut removes {share_cons:.1} % ({} → {} m/s², `{}` against `{}`); switching the form alone changes a_hv from {} to {} m/s². {}",
        fmt::num(Some(b), 2),
        fmt::num(Some(cp), 2),
        cut_pub.name,
        fmt::num(Some(c), 2),
        fmt::num(Some(cc), 2),
        cut_cons.name,
        cons.name,
        fmt::num(Some(b), 2),
        fmt::num(Some(c), 2),
        if holds {
            "The article's conclusion that the axial blow is a dominant contributor holds in both forms."
        } else {
            "The forms disagree, so this study states no conclusion on the axial blow: it depends on the model form. \
             In the consistent form most of what the published form attributes to the blow is the mechanism's unbalanced \
             spring force on the housing. Which form the measurements support is decided by calibrating each form to them \
             with human hands (`studies/form-calibration-*.ron`); the measurement that would settle it on the tool is the \
             housing's mean axial force (the published form's preload on the hand) or the z-axis Wh RMS with the axial path cut. \
             Compare the axial isolators of the consistent form with the consistent form alone, not with the published baseline."
        }
    ))));
    Some(sec)
}

/// a_hv of every ranked variant for every hand, with its change.
fn per_hand_section(plan: &Plan, rows: &[RankRow], results: &[RunResult]) -> Section {
    const MAX_ROWS: usize = 40;
    let mut sec = Section::new("Per hand");
    let mut p = Text::new().plain(
        "a_hv (m/s²) of each variant with each hand model, and its change against its reference (the baseline unless named) with the same hand",
    );
    if rows.len() > MAX_ROWS {
        p = p
            .plain(format!(" (the best {MAX_ROWS} of {} variants; all in ", rows.len()))
            .code("runs.csv")
            .plain(")");
    }
    sec.push(Block::Paragraph(p.plain(".")));
    let a_hv = |v: &str, h: &str| {
        results
            .iter()
            .find(|r| r.variant == v && r.hand == h)
            .and_then(|r| r.metrics())
            .map(|m| m.a_hv)
    };
    let mut header = vec!["variant"];
    header.extend(plan.hands.iter().map(String::as_str));
    let mut align = vec![Align::Left];
    align.extend(plan.hands.iter().map(|_| Align::Right));
    let mut t = Table::new(&header, &align);
    for r in rows.iter().take(MAX_ROWS) {
        let mut cells = vec![r.variant.clone()];
        cells.extend(
            plan.hands
                .iter()
                .map(|h| match (a_hv(&r.variant, h), a_hv(&r.reference, h)) {
                    (Some(a), Some(b)) if r.variant != BASELINE && b > 0.0 => {
                        format!("{} ({})", fmt::num(Some(a), 2), fmt::signed_pct(100.0 * (a / b - 1.0)))
                    }
                    (a, _) => fmt::num(a, 2),
                }),
        );
        t.row(cells);
    }
    sec.push(Block::Table(t));
    sec
}

/// What the replicas measured: their count and nudges, the scatter of a_hv
/// over them, and the step bias where it was checked (`None` without replicas).
fn replica_paragraph(plan: &Plan, results: &[RunResult]) -> Option<String> {
    let spec = plan.file.study.replicas.as_ref()?;
    let a_hv = crate::study::analysis::changes::A_HV;
    let reps: Vec<&crate::simulation::Replicas> = results.iter().filter_map(RunResult::replicas).collect();
    if reps.is_empty() {
        return None;
    }
    let mut sd: Vec<f64> = reps
        .iter()
        .filter_map(|r| crate::uncertainty::mean_sd(&r.at_dt(a_hv)).map(|(m, s)| 100.0 * s / m.abs()))
        .collect();
    sd.sort_by(f64::total_cmp);
    // each checked configuration's a_hv bias, with its replica mean
    let biases: Vec<(crate::uncertainty::StepBias, f64)> = reps
        .iter()
        .filter_map(|r| Some((crate::study::analysis::changes::value_of(r, a_hv)?.1?, r.mean(a_hv))))
        .collect();
    let found: Vec<f64> = biases
        .iter()
        .filter(|(b, _)| b.found)
        .map(|(b, m)| 100.0 * b.bias() / m.abs())
        .collect();
    let check = match plan.file.study.scheme {
        crate::params::IntegrationScheme::PublishedEuler => "the converged scheme at the same step",
        crate::params::IntegrationScheme::Converged => "the same scheme at dt/2",
    };
    let mut text = format!(
        "Each configuration (variant × operator{}) was run {} times: replica 0 as written, the others with the return spring's \
         preload moved by up to {:e} of itself (seed {}; the blow train is chaotic, so each replica is a new sample of the same \
         statistics). The value is the replica mean; a_hv scatters over the replicas by {} % of it (standard deviation; median \
         over the configurations, largest {} %, `a_hv_replica_sd_pct` in `runs.csv`). Every change is taken replica by replica \
         against its reference, which shares the nudges (common random numbers), then summarised over the operators as mean ± \
         the 95 % half-width of that mean; the operators' spread is shown apart.",
        if plan.forms.is_empty() { "" } else { " × form" },
        spec.count,
        spec.nudge,
        spec.seed,
        fmt::num(sd.get(sd.len() / 2).copied(), 2),
        fmt::num(sd.last().copied(), 2),
    );
    if !biases.is_empty() {
        text.push_str(&format!(
            " The step bias was checked on {} configurations against {check} ({} replica{} each): a_hv's bias was found \
             (beyond its own 95 % uncertainty) in {}{}, and is otherwise bounded by that uncertainty. Where a variant and its \
             reference were both checked, a change's bias is the mean over its operators of the difference between its \
             change and the check's, counted where found and otherwise bounded by its uncertainty.",
            biases.len(),
            spec.bias_replicas,
            if spec.bias_replicas == 1 { "" } else { "s" },
            found.len(),
            if found.is_empty() {
                String::new()
            } else {
                let lo = found.iter().copied().fold(f64::INFINITY, f64::min);
                let hi = found.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                format!(" ({} … {} % of the value)", fmt::num(Some(lo), 2), fmt::num(Some(hi), 2))
            }
        ));
    }
    let mut regimes: Vec<String> = crate::study::analysis::changes::changes(plan, results, a_hv)
        .into_iter()
        .flat_map(|(v, c)| {
            c.regimes.into_iter().map(move |(hand, r)| {
                format!(
                    "`{v}` with {hand}: two regimes, {} / {} m/s², {} of {} replicas in the second",
                    fmt::num(Some(r.low), 2),
                    fmt::num(Some(r.high), 2),
                    r.high_count,
                    r.low_count + r.high_count
                )
            })
        })
        .collect();
    regimes.sort();
    if !regimes.is_empty() {
        text.push_str(&format!(
            " Replicas that fall into two blow patterns (a gap wider than {} within-group standard deviations): {}; the \
             value is their mean, and its bar says how well that mean is known, not where one run lands.",
            crate::uncertainty::REGIME_GAP_SD,
            regimes.join("; ")
        ));
    } else if spec.count >= 4 {
        text.push_str(" No configuration's replicas fall into two blow patterns.");
    }
    Some(text)
}
