//! What a report says: its document (question, baseline, headline,
//! ranking, per-hand table, validation or calibration section, figures,
//! failed runs, per-run results, how to rerun), built from the plan, the
//! results and the ranking. The renderers turn it into Markdown and HTML.

use crate::metrics::G;
use crate::params::MechanismForm;
use crate::presets::PRESET_GRIP;
use crate::study::expand::spec::{HandRef, TighteningMetric, Transform};
use crate::study::expand::{Plan, BASELINE};
use crate::study::format as fmt;
use crate::study::report::document::{Align, Block, Document, Section, Table, Text};
pub(crate) use crate::study::report::rows::{rank_rows, RankRow};
use crate::study::run::result::{RunResult, MODEL_VERSION};
use crate::study::store::output::default_report_dir;
use crate::study::store::stored::SPECTRA_FILE;
use crate::study::StudyError;
use polars::prelude::DataFrame;
use std::fmt::Write as _;
use std::path::Path;

/// Longest ranking and hardware tables of a report (the CSV files hold all).
const MAX_TABLE_ROWS: usize = 100;

/// Figures of the report, as (file stem, caption), in order.
pub struct Figures {
    pub items: Vec<(String, String)>,
}

fn describe_transform(t: &Transform) -> Text {
    match t {
        Transform::Set { path, value } => Text::new().code(path.as_str()).plain(format!(" = {value}")),
        Transform::Scale { path, factor } => Text::new().code(path.as_str()).plain(format!(" × {factor}")),
        other => Text::new().code(format!("{other:?}")),
    }
}

/// The report as a document: what it says, in which order.
#[allow(clippy::too_many_arguments)]
pub fn document(
    plan: &Plan,
    results: &[RunResult],
    ranking: Option<&DataFrame>,
    validation: Option<Section>,
    calibration: Option<Section>,
    sensitivity: Option<&crate::study::analysis::sensitivity::Analysis>,
    figures: &Figures,
    out: &Path,
) -> Result<Document, StudyError> {
    let mut sections = vec![];
    if let Some(ranking) = ranking {
        sections.extend(ranking_sections(plan, ranking, results)?);
    }
    sections.push(hardware_section(plan, results));
    sections.extend(sensitivity.map(|a| sensitivity_section(plan, a)));
    sections.extend(validation);
    sections.extend(calibration);
    Ok(framed(plan, results, sections, figures, out))
}

/// A document of `body`: the question and the baseline before it, the
/// figures, failed runs, per-run results and how to rerun after it.
pub(crate) fn framed(
    plan: &Plan,
    results: &[RunResult],
    body: Vec<Section>,
    figures: &Figures,
    out: &Path,
) -> Document {
    let mut sections = vec![];
    sections.extend(question_section(plan));
    sections.push(baseline_section(plan));
    sections.extend(body);
    sections.push(figures_section(figures));
    sections.push(failed_runs_section(results));
    sections.push(per_run_section(results));
    sections.push(rerun_section(plan, out));
    Document {
        title: plan.file.study.title.clone(),
        sections,
    }
}

/// The document of a study with `forms`: the answer first (the supported
/// forms only), then the question, the baseline, every variant in the
/// supported forms and the forms' validation, each supported form's ranking
/// and hardware (headings naming the form), the rejected forms in a section
/// of their own, the hammer per form, the figures and the runs.
pub(crate) fn forms_document(
    plan: &Plan,
    results: &[RunResult],
    parts: &[crate::study::report::forms::Part],
    figures: &Figures,
    out: &Path,
) -> Result<Document, StudyError> {
    use crate::study::report::forms;
    let supported = forms::admissible(parts);
    let mut sections = vec![forms::answer_section(plan, parts)];
    sections.extend(forms::validation_section(plan, parts));
    // a form with only its baseline has nothing to rank: the validation and hammer sections say what it does
    for p in supported.iter().filter(|p| p.plan.variants.len() > 1) {
        let mut own = ranking_sections(&p.plan, &p.ranking, &p.results)?;
        own.push(hardware_section(&p.plan, &p.results));
        for s in &mut own {
            s.heading = format!("{} — form `{}`", s.heading, p.form.name);
        }
        sections.extend(own);
    }
    sections.extend(rejected_section(parts, &supported));
    sections.push(forms::hammer_section(parts));
    let mut doc = framed(plan, results, sections, figures, out);
    doc.sections
        .insert(0, crate::study::report::answer::first_screen(plan, parts));
    Ok(doc)
}

/// The forms the measurements reject, each with its ranking for comparison
/// (`None` when every form is supported).
fn rejected_section(
    parts: &[crate::study::report::forms::Part],
    supported: &[&crate::study::report::forms::Part],
) -> Option<Section> {
    let rejected = crate::study::report::forms::rejected(parts, supported);
    if rejected.is_empty() {
        return None;
    }
    let mut sec = Section::new(REJECTED_HEADING);
    sec.push(Block::Paragraph(Text::from(
        "The measurements reject these forms (section \"Which forms the measurements support\"): their answers are \
         not counted anywhere above. Each one's ranking against its own baseline, for comparison; every column is in \
         `ranking.csv`, every run in `runs.csv`, its transfer paths (a study with `paths`) in `paths.csv`.",
    )));
    for p in rejected {
        let worst = p
            .validation
            .as_ref()
            .and_then(|v| v.worst_pct())
            .map(|w| {
                format!(
                    " (its largest comparison error: {} of the measured value)",
                    fmt::num(Some(w), 0) + " %"
                )
            })
            .unwrap_or_default();
        sec.push(Block::Paragraph(
            Text::new()
                .plain("Form ")
                .code(p.form.name.as_str())
                .plain(format!("{worst}:")),
        ));
        if p.plan.variants.len() > 1 {
            sec.blocks.extend(
                ranking_section(&p.plan, &p.rows)
                    .blocks
                    .into_iter()
                    .filter(|b| matches!(b, Block::Table(_))),
            );
        } else {
            sec.push(Block::Paragraph(Text::from("Only its baseline was run.")));
        }
    }
    Some(sec)
}

/// The heading of the rejected forms' section.
pub(crate) const REJECTED_HEADING: &str = "Forms the measurements reject";

/// The study's purpose as written (cut at 2 000 characters), if it has one.
fn question_section(plan: &Plan) -> Option<Section> {
    let s = &plan.file.study;
    if s.purpose.trim().is_empty() {
        return None;
    }
    const MAX_PURPOSE: usize = 2000;
    let purpose = s.purpose.trim();
    let shown: String = purpose.chars().take(MAX_PURPOSE).collect();
    let cut = purpose.chars().count() - shown.chars().count();
    let mut q = Section::new("Question");
    q.push(Block::Paragraph(Text::from(format!(
        "{shown}{}",
        if cut > 0 {
            format!(" … ({cut} more characters in the study file)")
        } else {
            String::new()
        }
    ))));
    Some(q)
}

/// The baseline: preset and overrides, the hand population, the run length
/// and the size of the study.
fn baseline_section(plan: &Plan) -> Section {
    let s = &plan.file.study;
    let mut base = vec![Text::new().plain("preset ").code(s.baseline.preset.as_str())];
    for t in &s.baseline.overrides {
        base.push(Text::new().plain("override ").then(describe_transform(t)));
    }
    let mut hands = Text::new().plain("hand population: ");
    for (i, h) in s.hands.iter().enumerate() {
        if i > 0 {
            hands = hands.plain(", ");
        }
        hands = match h {
            HandRef::Preset(n) => hands.plain(n.as_str()),
            HandRef::Custom(h) => hands.plain(format!("{} ({}/{}/{} Hz)", h.name, h.x_hz, h.y_hz, h.z_hz)),
            HandRef::Person(p) => hands.plain(format!(
                "{} (a person: grip {} N, push {} N, ×{})",
                p.name,
                crate::study::format::round_trip(p.grip_force_n),
                crate::study::format::round_trip(p.push_force_n),
                crate::study::format::round_trip(p.subject_factor)
            )),
            HandRef::People(p) => hands.plain(format!(
                "{} people drawn with seed {} (grip {}–{} N, push {}–{} N)",
                p.count, p.seed, p.grip_force_n.0, p.grip_force_n.1, p.push_force_n.0, p.push_force_n.1
            )),
            HandRef::File(f) => hands.plain("hands from ").code(f.as_str()),
            HandRef::PresetGrip => hands.plain(PRESET_GRIP),
        };
    }
    // with forms, the study's population is that of the forms without hands of their own
    let own = s
        .forms
        .iter()
        .find(|f| f.hands.is_none())
        .and_then(|f| plan.forms.iter().find(|i| i.name == f.name));
    // a type test's population: its operators, each run `runs` times
    let population = |n: usize| match &s.type_test {
        Some(tt) => format!("{} of the type test", tt.population()),
        None => format!("{n} hand models"),
    };
    match own {
        Some(f) => base.push(hands.plain(format!(" ({})", population(f.hands.len())))),
        None if s.forms.is_empty() => base.push(hands.plain(format!(" ({})", population(plan.hands.len())))),
        None => {}
    }
    for f in &s.forms {
        let mut t = Text::new().plain("form ").code(f.name.as_str());
        if !f.description.is_empty() {
            t = t.plain(format!(" ({})", f.description));
        }
        for o in &f.overrides {
            t = t.plain(", ").then(describe_transform(o));
        }
        let hands = plan
            .forms
            .iter()
            .find(|i| i.name == f.name)
            .map_or(0, |i| i.hands.len());
        t = match &f.hands {
            Some(h) => {
                let files: Vec<&str> = h
                    .iter()
                    .filter_map(|r| match r {
                        HandRef::File(f) => Some(f.as_str()),
                        _ => None,
                    })
                    .collect();
                let own = match &s.type_test {
                    Some(tt) => format!(", its own hands ({} of the type test)", tt.population()),
                    None => format!(", its own {hands} hands"),
                };
                t.plain(own).plain(if files.is_empty() {
                    String::new()
                } else {
                    format!(" (from {})", files.join(", "))
                })
            }
            None => t.plain(", the study's hands"),
        };
        base.push(t);
    }
    let matrix = if s.forms.is_empty() {
        population(plan.hands.len()).replace(" hand models", " hands")
    } else {
        format!("{} forms × their hands", plan.forms.len())
    };
    base.push(Text::from(format!(
        "{} s simulated per run, metrics over the last {} s, daily exposure {} h; {} variants × {matrix} = {} runs",
        s.duration_s,
        s.window_s,
        s.daily_hours,
        plan.variants.len(),
        plan.runs.len()
    )));
    let mut b = Section::new("Baseline");
    b.push(Block::List(base));
    b
}

/// The figures the writer drew, with their captions.
fn figures_section(figures: &Figures) -> Section {
    let mut f = Section::new("Figures");
    for (stem, caption) in &figures.items {
        f.push(Block::Figure {
            stem: stem.clone(),
            caption: caption.clone(),
        });
    }
    f
}

/// The failed runs with their reasons, or that there were none.
fn failed_runs_section(results: &[RunResult]) -> Section {
    let failed: Vec<&RunResult> = results.iter().filter(|r| !r.is_ok()).collect();
    let mut fs = Section::new("Failed runs");
    if failed.is_empty() {
        fs.push(Block::Paragraph(Text::from(format!(
            "None: all {} runs finished.",
            results.len()
        ))));
    } else {
        let mut t = Table::new(&["variant", "hand", "reason"], &[Align::Left, Align::Left, Align::Left]);
        for r in failed {
            t.row(vec![
                with_form(r),
                r.hand.clone(),
                r.reason().unwrap_or_default().to_string(),
            ]);
        }
        fs.push(Block::Table(t));
    }
    fs
}

/// A run's variant, with its form in a study with `forms`.
fn with_form(r: &RunResult) -> String {
    if r.form.is_empty() {
        r.variant.clone()
    } else {
        format!("{} [{}]", r.variant, r.form)
    }
}

/// The first 400 runs' Wh RMS, a_hv and tightening quantities.
fn per_run_section(results: &[RunResult]) -> Section {
    let mut pr = Section::new("Per-run results (Wh RMS, g)");
    let mut t = Table::new(
        &[
            "variant",
            "hand",
            "x",
            "y",
            "z",
            "a_hv (m/s²)",
            "blow rate (Hz)",
            "energy per blow (J)",
            "peak torque (N m)",
            "mean reaction torque (N m)",
            "time to target (s)",
        ],
        &Align::columns("llrrrrrrrrr"),
    );
    for r in results.iter().take(400) {
        let m = r.metrics();
        t.row(vec![
            with_form(r),
            r.hand.clone(),
            fmt::num(m.map(|m| m.wh_rms.x / G), 3),
            fmt::num(m.map(|m| m.wh_rms.y / G), 3),
            fmt::num(m.map(|m| m.wh_rms.z / G), 3),
            fmt::num(m.map(|m| m.a_hv), 3),
            fmt::num(r.tightening().map(|t| t.blow_rate_hz), 1),
            fmt::num(r.tightening().and_then(|t| t.energy_per_blow_j), 3),
            fmt::num(r.tightening().and_then(|t| t.peak_torque_nm), 1),
            fmt::num(r.tightening().map(|t| t.mean_reaction_torque_nm), 3),
            fmt::num(r.tightening().and_then(|t| t.time_to_target_s), 3),
        ]);
    }
    pr.push(Block::Table(t));
    pr
}

/// The command that reruns the study (with `--out` when the report is not
/// in its default place), the study file's hash, the model and tool
/// versions and the files that hold the data.
fn rerun_section(plan: &Plan, out: &Path) -> Section {
    let mut rerun = format!(
        "mitigate run {}",
        fmt::shell_quote(&plan.file.path.display().to_string())
    );
    if out != default_report_dir(&plan.file.path) {
        let _ = write!(rerun, " --out {}", fmt::shell_quote(&out.display().to_string()));
    }
    let mut h = Section::new("How to rerun");
    h.push(Block::Code(rerun));
    h.push(Block::Paragraph(
        Text::new()
            .plain("Study file SHA-256 ")
            .code(plan.file.hash.as_str())
            .plain(", model ")
            .code(MODEL_VERSION)
            .plain(format!(", mitigate {}. Tables: ", env!("CARGO_PKG_VERSION")))
            .code("runs.csv")
            .plain(", ")
            .code("runs.parquet")
            .plain(", ")
            .code("ranking.csv")
            .plain(", spectra of every run in ")
            .code(SPECTRA_FILE)
            .plain("; resolved parameters of every run in ")
            .code("manifest.json")
            .plain("."),
    ));
    h
}

/// The sensitivity analysis: per hand and output, the parameters ranked by
/// μ* (Morris) or ST (Sobol), with notes where the design is too small.
fn sensitivity_section(plan: &Plan, a: &crate::study::analysis::sensitivity::Analysis) -> Section {
    let mut sec = Section::new("Sensitivity");
    let d = plan.design.as_ref();
    let runs = d.map_or(0, |d| d.variants.len());
    sec.push(Block::Paragraph(
        Text::new()
            .plain(format!(
                "{} design of `{}`: {runs} runs per hand over {} parameters. ",
                a.method,
                d.map_or("", |d| d.concept.as_str()),
                d.map_or(0, |d| d.dims().len())
            ))
            .plain(if a.method == "Morris" {
                "μ* (mean absolute elementary effect, in the output's unit per step of Δ of the parameter's range) ranks influence; σ large against μ* means interaction or non-linearity, |μ| close to μ* a monotone effect. "
            } else {
                "S1 is the share of the output's variance a parameter causes alone (Saltelli 2010), ST with all its interactions (Jansen 1999). "
            })
            .plain("Intervals are bootstrap 95 % intervals; every index is in ")
            .code("sensitivity.csv")
            .plain(", the design in ")
            .code("samples.csv")
            .plain("."),
    ));
    let mut notes = vec![];
    for skipped in &a.skipped {
        notes.push(format!("not computed: {skipped}"));
    }
    let mut keys: Vec<(String, String)> = vec![];
    for r in &a.rows {
        let k = (r.hand.clone(), r.output.clone());
        if !keys.contains(&k) {
            keys.push(k);
        }
    }
    for (hand, output) in keys {
        let of = |index: &str| -> Vec<&crate::study::analysis::sensitivity::Row> {
            a.rows
                .iter()
                .filter(|r| r.hand == hand && r.output == output && r.index == index)
                .collect()
        };
        let mut ranked = of(a.rank_index);
        ranked.sort_by(|x, y| y.value.total_cmp(&x.value));
        let (header, second): (&[&str], &str) = if a.method == "Morris" {
            (&["parameter", "μ*", "95 % interval", "μ", "σ"], "mu")
        } else {
            (&["parameter", "ST", "95 % interval", "S1", "S1 interval"], "S1")
        };
        let mut t = Table::new(header, &Align::columns("lrrrr"));
        let interval = |ci: Option<(f64, f64)>| {
            ci.map_or(String::new(), |(l, h)| {
                format!("{} … {}", fmt::num(Some(l), 3), fmt::num(Some(h), 3))
            })
        };
        for r in &ranked {
            let other = of(second).into_iter().find(|x| x.parameter == r.parameter);
            let third = if a.method == "Morris" {
                of("sigma")
                    .into_iter()
                    .find(|x| x.parameter == r.parameter)
                    .map(|x| fmt::num(Some(x.value), 3))
                    .unwrap_or_default()
            } else {
                interval(other.and_then(|x| x.ci))
            };
            t.row(vec![
                r.parameter.clone(),
                fmt::num(Some(r.value), 3),
                interval(r.ci),
                fmt::num(other.map(|x| x.value), 3),
                third,
            ]);
        }
        for r in a.rows.iter().filter(|r| r.hand == hand && r.output == output) {
            if let Some((lo, hi)) = r.ci {
                let half = 0.5 * (hi - lo);
                if half > r.value.abs() && r.index != "S2" {
                    notes.push(format!(
                        "{output} ({hand}): {} of `{}` = {} has an interval wider than itself (±{}): too few runs to tell it from zero",
                        r.index,
                        r.parameter,
                        fmt::num(Some(r.value), 3),
                        fmt::num(Some(half), 3)
                    ));
                }
                if hi < 0.0 {
                    notes.push(format!(
                        "{output} ({hand}): {} of `{}` = {} is negative beyond its interval: the estimator's sampling error dominates; add base points",
                        r.index,
                        r.parameter,
                        fmt::num(Some(r.value), 3)
                    ));
                }
            }
        }
        sec.push(Block::Paragraph(
            Text::new()
                .strong(output.to_string())
                .plain(format!(" ({hand}), ranked by {}:", a.rank_index)),
        ));
        sec.push(Block::Table(t));
    }
    if !notes.is_empty() {
        const MAX_NOTES: usize = 30;
        let n = notes.len();
        let mut items: Vec<Text> = notes.into_iter().take(MAX_NOTES).map(Text::from).collect();
        if n > MAX_NOTES {
            items.push(Text::from(format!("… and {} more", n - MAX_NOTES)));
        }
        sec.push(Block::List(items));
    }
    sec
}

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

/// Per form and variant: the mechanism's form, its mean axial force on the
/// housing, the travel of the isolating elements (largest over the hands)
/// and whether the axial ones fit the tool's axial stroke.
fn hardware_section(plan: &Plan, results: &[RunResult]) -> Section {
    let mut sec = Section::new("Mechanism and hardware");
    let stroke_mm = plan.runs.first().map(|r| r.params.mitigation.axial_stroke_m * 1e3);
    sec.push(Block::Paragraph(Text::from(format!(
        "Mean net axial force of the striking mechanism on the housing (mean over the hands; in the published form the hand carries it, in the consistent form it is the mechanism's momentum exchange and ≈ 0), and the largest travel over the hands of the carrier's mount, the axial absorber, the floating anvil in its thrust faces (the span of its positions) and the isolated handle: the stroke a designer has to provide. An axial element that travels further than the axial stroke the tool has ({} mm, `mitigation.axial_stroke_m`: an assumption, half the hammer's lift) is flagged: the concept needs a longer gear case.",
        fmt::num(stroke_mm, 1)
    ))));
    // a form column when the table spans forms
    let with_forms = results.iter().any(|r| r.form != results[0].form);
    let mut header = vec![
        "variant",
        "mechanism",
        "axial force on housing (N)",
        "isolator travel (mm)",
        "absorber travel (mm)",
        "anvil travel (mm)",
        "handle travel (mm)",
        "stroke",
    ];
    if with_forms {
        header.insert(0, "form");
    }
    let align = if with_forms { "lllrrrrrl" } else { "llrrrrrl" };
    let mut t = Table::new(&header, &Align::columns(align));
    let max = |v: &mut dyn Iterator<Item = f64>| v.fold(None, |m: Option<f64>, x| Some(m.map_or(x, |m| m.max(x))));
    // one pass over the results and the plan, not one per variant; the
    // rows in the order the runs come (form, then variant)
    let mut order: Vec<(&str, &str)> = Vec::new();
    let mut summaries: std::collections::HashMap<(&str, &str), Vec<crate::model::SimSummary>> = Default::default();
    let mut strokes: std::collections::HashMap<(&str, &str), f64> = Default::default();
    let mechanism: std::collections::HashMap<usize, String> = plan
        .runs
        .iter()
        .map(|r| (r.index, format!("{:?}", r.params.mechanism.form)))
        .collect();
    let stroke_of: std::collections::HashMap<usize, f64> = plan
        .runs
        .iter()
        .map(|r| (r.index, r.params.mitigation.axial_stroke_m * 1e3))
        .collect();
    let mut forms: std::collections::HashMap<(&str, &str), String> = Default::default();
    for r in results {
        let key = (r.form.as_str(), r.variant.as_str());
        if !order.contains(&key) {
            order.push(key);
        }
        if let Some(m) = mechanism.get(&r.index) {
            forms.entry(key).or_insert_with(|| m.clone());
        }
        if let Some(st) = stroke_of.get(&r.index) {
            strokes.insert(key, *st);
        }
        if let Some(c) = r.computed() {
            summaries.entry(key).or_default().push(c.summary);
        }
    }
    if order.len() > MAX_TABLE_ROWS {
        sec.push(Block::Paragraph(Text::from(format!(
            "The first {MAX_TABLE_ROWS} of {} rows (every run's values in runs.csv).",
            order.len()
        ))));
    }
    for key in order.into_iter().take(MAX_TABLE_ROWS) {
        let sums = summaries.get(&key).map_or(&[][..], Vec::as_slice);
        let force = (!sums.is_empty())
            .then(|| sums.iter().map(|s| s.housing_axial_force_mean_n).sum::<f64>() / sums.len() as f64);
        let axial = max(&mut sums.iter().filter_map(|s| s.axial_travel_mm()));
        let stroke = match (axial, strokes.get(&key)) {
            (Some(a), Some(st)) if a > *st => {
                format!("needs {} mm > {} mm", fmt::num(Some(a), 2), fmt::num(Some(*st), 1))
            }
            (Some(_), Some(_)) => "fits".into(),
            _ => String::new(),
        };
        let mut row = vec![
            key.1.to_string(),
            forms.get(&key).cloned().unwrap_or_default(),
            fmt::num(force, 1),
            fmt::num(max(&mut sums.iter().filter_map(|s| s.isolator_travel_mm)), 2),
            fmt::num(max(&mut sums.iter().filter_map(|s| s.axial_absorber_travel_mm)), 2),
            fmt::num(max(&mut sums.iter().filter_map(|s| s.anvil_span_mm())), 2),
            fmt::num(max(&mut sums.iter().filter_map(|s| s.handle_travel_mm)), 2),
            stroke,
        ];
        if with_forms {
            row.insert(0, key.0.to_string());
        }
        t.row(row);
    }
    sec.push(Block::Table(t));
    sec
}

/// Which form of the striking mechanism the runs use.
fn mechanism_sentence(plan: &Plan) -> String {
    let describe = |f: MechanismForm| {
        match f {
        MechanismForm::Published => "published (the article's equations: the hammer spring and floor push the housing, the cam's axial reaction does not)",
        MechanismForm::Consistent => "consistent (the cam's axial reaction reaches the housing: the mechanism loads it only through its own momentum changes)",
        MechanismForm::FloatingAnvil => "floating anvil (consistent, with the anvil an axial body of its own: the floor blow lands on it and leaves through the housing's thrust faces or the work)",
    }
    };
    match plan.mechanism_forms().as_slice() {
        [(f, _)] => format!("Striking mechanism: {} in every run.", describe(*f)),
        forms => {
            let parts: Vec<String> = forms
                .iter()
                .map(|(f, vs)| format!("{} for {}", describe(*f), vs.join(", ")))
                .collect();
            format!("Striking mechanism: {}.", parts.join("; "))
        }
    }
}

fn ranking_sections(plan: &Plan, ranking: &DataFrame, results: &[RunResult]) -> Result<Vec<Section>, StudyError> {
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
fn ranking_section(plan: &Plan, rows: &[RankRow]) -> Section {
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
             and `error_estimate: true` for an error bar on each number."
        ),
        IntegrationScheme::Converged => format!(
            "The runs use {scheme} at dt = {dt:e} s, whose Wh RMS changes by less than 0.5 % when the step is halved \
             (what still changes is mostly the window's statistics: the blows are chaotic, so each step gives another sample of them); \
             `error_estimate: true` gives each number its error bar."
        ),
    };
    sec.push(Block::Paragraph(Text::from(story)));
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
