//! What a report says: its document (question, baseline, headline,
//! ranking, per-hand table, validation or calibration section, figures,
//! failed runs, per-run results, how to rerun), built from the plan, the
//! results and the ranking. The renderers turn it into Markdown and HTML.
//! This module assembles the document and holds the framing sections (the
//! question, the baseline, the hardware, the figures and the runs); the
//! ranking sections are in [`ranking`], the sensitivity section in
//! [`sensitivity`].

use crate::metrics::G;
use crate::params::MechanismForm;
use crate::presets::PRESET_GRIP;
use crate::study::expand::spec::{HandRef, Transform};
use crate::study::expand::Plan;
use crate::study::format as fmt;
use crate::study::report::document::{Align, Block, Document, Section, Table, Text};
pub(crate) use crate::study::report::rows::rank_rows;
use crate::study::run::result::{RunResult, MODEL_VERSION};
use crate::study::store::output::default_report_dir;
use crate::study::store::stored::SPECTRA_FILE;
use crate::study::StudyError;
use polars::prelude::DataFrame;
use std::fmt::Write as _;
use std::path::Path;

mod ranking;
mod sensitivity;

use ranking::{ranking_section, ranking_sections};
use sensitivity::sensitivity_section;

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
    // no form supported: the closest one in detail, for orientation only, said so in each section
    let orientation = supported.is_empty().then(|| forms::closest(parts)).flatten();
    let detailed: Vec<&forms::Part> = match orientation {
        Some(p) => vec![p],
        None => supported
            .iter()
            .copied()
            .filter(|p| p.plan.variants.len() > 1)
            .collect(),
    };
    for p in detailed {
        let mut own = ranking_sections(&p.plan, &p.ranking, &p.results)?;
        own.push(hardware_section(&p.plan, &p.results));
        for s in &mut own {
            s.heading = format!("{} — form `{}`", s.heading, p.form.name);
            if orientation.is_some() {
                s.blocks.insert(
                    0,
                    Block::Paragraph(Text::from(format!(
                        "Form `{}` is rejected by the measurements, as every form is (section \"Which forms the \
                         measurements support\"); it is the closest of them, shown here for orientation only: none \
                         of its numbers is validated.",
                        p.form.name
                    ))),
                );
            }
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
        let population = plan
            .forms
            .iter()
            .find(|i| i.name == f.name)
            .map_or(0, |i| i.population.len());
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
        if let Some(p) = &f.population {
            t = t.plain(format!(
                "; judged by the baselines of {population} people drawn (seed {}, grip {}–{} N, push {}–{} N, none \
                 fitted), who run no variant",
                p.seed, p.grip_force_n.0, p.grip_force_n.1, p.push_force_n.0, p.push_force_n.1
            ));
        }
        base.push(t);
    }
    let people: usize = plan.forms.iter().map(|f| f.population.len()).sum();
    let matrix = if s.forms.is_empty() {
        population(plan.hands.len()).replace(" hand models", " hands")
    } else if people > 0 {
        format!(
            "{} forms × their hands, and {people} people's baselines",
            plan.forms.len()
        )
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::report::tables::{ranking_frame, runs_frame};
    use crate::study::testutil::{self, cell, tables};

    /// The fixture's plan, its results and its ranking.
    fn ranked() -> (Plan, Vec<RunResult>, DataFrame) {
        let plan = testutil::plan();
        let results = testutil::results(&plan);
        let runs = runs_frame(&plan, &results).unwrap();
        let s = &plan.file.study;
        let ranking = ranking_frame(&plan, &runs, &results, s.rank_by, s.tightening_tolerance_pct).unwrap();
        (plan, results, ranking)
    }

    #[test]
    fn the_ranking_and_per_hand_tables_have_one_row_per_ranked_variant() {
        let (plan, results, ranking) = ranked();
        let sections = ranking_sections(&plan, &ranking, &results).unwrap();
        let heading = |h: &str| {
            sections
                .iter()
                .find(|s| s.heading == h)
                .unwrap_or_else(|| panic!("{h}"))
        };
        let t = tables(heading("Ranking"))[0];
        assert_eq!(t.rows.len(), rank_rows(&ranking).unwrap().len());
        let shown = |name: &str| (0..t.rows.len()).any(|i| (0..t.header.len()).any(|c| cell(t, i, c).contains(name)));
        for v in plan
            .variants
            .iter()
            .filter(|v| v.name != crate::study::expand::BASELINE)
        {
            assert!(shown(&v.name), "{}", v.name);
        }
        let per_hand = tables(heading("Per hand"))[0];
        assert_eq!(per_hand.rows.len(), t.rows.len(), "a row per ranked variant");
        assert_eq!(per_hand.header.len(), 1 + plan.hands.len(), "a column per hand");
    }

    #[test]
    fn the_failed_runs_section_lists_each_failed_run_with_its_reason() {
        let (plan, mut results, _) = ranked();
        let none = failed_runs_section(&results);
        assert!(tables(&none).is_empty());
        assert!(testutil::markdown(none).contains(&format!("all {} runs finished", results.len())));
        results[1] = testutil::failed(&plan.runs[1], "diverged at 3 ms");
        let sec = failed_runs_section(&results);
        let t = tables(&sec)[0];
        assert_eq!(t.rows.len(), 1);
        assert_eq!(cell(t, 0, 0), plan.runs[1].variant);
        assert_eq!(cell(t, 0, 2), "diverged at 3 ms");
    }

    #[test]
    fn the_per_run_section_has_one_row_per_run() {
        let (_, results, _) = ranked();
        let sec = per_run_section(&results);
        assert_eq!(tables(&sec)[0].rows.len(), results.len());
    }
}
