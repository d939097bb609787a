//! The report writer: given the plan and its results, writes the report
//! directory — `runs.csv`, `runs.parquet`, `ranking.csv`, `results.json`,
//! `spectra.parquet`, the figures, `report.md`, a self-contained
//! `report.html` and `manifest.json` — into a staging sibling of the
//! claimed target and swaps it into place, so a failure never leaves a half
//! report and never destroys the previous one. It runs nothing.

pub mod answer;
pub mod calibration;
pub mod content;
pub mod declaration;
pub mod design_map;
pub mod document;
mod figures;
pub mod forms;
pub mod mechanism;
pub mod optimization;
pub mod plots;
pub mod prediction;
pub mod render;
pub mod rows;
pub mod tables;
pub mod transfer;

use crate::metrics::Spectrum;
use crate::study::analysis::measure::{self, Measured};
use crate::study::expand::{Plan, StudyKind};
use crate::study::report::content::{document, rank_rows, Figures};
use crate::study::report::document::{Block, Document, Section, Text};
use crate::study::report::figures::{draw_axis_spectra, draw_figures, draw_sensitivity, mean_blow_rate};
use crate::study::report::render::{Html, Markdown, Renderer};
use crate::study::run::result::{ExecStats, RunResult, MODEL_VERSION};
use crate::study::store::output::{Staging, Target};
use crate::study::store::stored::{Manifest, ManifestRun, StoredResults, SPECTRA_FILE};
use crate::study::store::{names, stored};
use crate::study::StudyError;
use polars::prelude::DataFrame;
use std::path::{Path, PathBuf};

/// One row of the ranking as printed by `mitigate run`.
#[derive(Debug, Clone, PartialEq)]
pub struct TopRow {
    pub rank: Option<u32>,
    pub variant: String,
    /// The variant its changes are measured against.
    pub reference: String,
    pub a_hv_mean: Option<f64>,
    pub reduction_pct: Option<f64>,
    pub tightening_flag: bool,
    /// Which tightening criterion fired (empty when none).
    pub tightening_criterion: String,
    /// The model form of the row (empty when the study lists no forms).
    pub form: String,
    /// Error bar of the a_hv change, percentage points (with `error_estimate`).
    pub reduction_err_pct: Option<f64>,
    /// Whether the measurements support the row's form (`None`: nothing to
    /// tell the forms apart with, or no forms).
    pub form_supported: Option<bool>,
    /// A type test's declared a_hd and its uncertainty K, m/s².
    pub declared: Option<(f64, f64)>,
}

/// Writes the report of `results` (all runs, or one shard's) into the
/// claimed `target`: assembled in a staging sibling, then swapped into place.
#[allow(clippy::too_many_arguments)]
pub fn write_report(
    plan: &Plan,
    results: &[RunResult],
    measured: &[Measured],
    target: &Target,
    shard: Option<(usize, usize)>,
    threads: usize,
    stats: ExecStats,
    wall_s: f64,
) -> Result<Written, StudyError> {
    let staging = target.stage()?;
    let (top, answer) = fill_report(plan, results, measured, staging.dir(), target.path(), shard)?;
    write_manifest(plan, results, &staging, shard, threads, stats, wall_s)?;
    Ok(Written {
        dir: staging.commit()?,
        top,
        answer,
    })
}

/// What the writer wrote.
#[derive(Debug, Clone)]
pub struct Written {
    /// The report directory.
    pub dir: PathBuf,
    /// The ranking's rows, best first (empty for partial and calibration reports).
    pub top: Vec<TopRow>,
    /// The report's first screen, when it has one (the Answer; an
    /// optimisation's best design).
    pub answer: Option<Section>,
}

fn werr(path: &Path, e: impl std::fmt::Display) -> StudyError {
    StudyError::Write {
        path: path.display().to_string(),
        message: e.to_string(),
    }
}

fn write_text(path: &Path, text: &str) -> Result<(), StudyError> {
    std::fs::write(path, text).map_err(|e| werr(path, e))
}

/// What kind of report the results make.
enum Kind<'a> {
    /// One shard's runs: the tables only, for `merge`.
    Partial,
    /// A calibration search: calibrated hands, the calibration table and section.
    Calibration(&'a crate::study::expand::spec::Calibration),
    /// An optimisation: the best design, the search, its figures.
    Optimization(&'a crate::study::expand::optimize::Optimize),
    /// A study: the ranking (with a type test's declaration when it declares
    /// one), and the validation against measurements when it has them.
    Ranking,
}

fn fill_report(
    plan: &Plan,
    results: &[RunResult],
    measured: &[Measured],
    dir: &Path,
    out: &Path,
    shard: Option<(usize, usize)>,
) -> Result<(Vec<TopRow>, Option<Section>), StudyError> {
    let kind = match (shard, &plan.kind) {
        (Some(_), _) => Kind::Partial,
        (None, StudyKind::Calibration(cal)) => Kind::Calibration(cal),
        (None, StudyKind::Optimization(opt)) => Kind::Optimization(opt),
        (None, StudyKind::Ranking | StudyKind::TypeTest(_)) => Kind::Ranking,
    };
    let runs = write_run_tables(plan, results, dir, shard)?;
    match kind {
        Kind::Partial => Ok((vec![], None)),
        Kind::Calibration(cal) => Ok((vec![], calibration_report(plan, results, measured, cal, dir, out)?)),
        Kind::Optimization(opt) => Ok((vec![], optimization_report(plan, opt, results, dir, out)?)),
        Kind::Ranking if !plan.forms.is_empty() => forms_report(plan, results, measured, &runs, dir, out),
        Kind::Ranking => ranking_report(plan, results, measured, &runs, dir, out),
    }
}

/// `results.json`, `spectra.parquet`, `runs.csv` and `runs.parquet`: the
/// files every report has. Returns the runs frame.
fn write_run_tables(
    plan: &Plan,
    results: &[RunResult],
    dir: &Path,
    shard: Option<(usize, usize)>,
) -> Result<DataFrame, StudyError> {
    let stored = StoredResults {
        study_hash: plan.file.hash.clone(),
        model_version: MODEL_VERSION.into(),
        runs_total: plan.runs.len(),
        shard,
        runs: results
            .iter()
            .map(|r| {
                RunResult {
                    wall_s: 0.0,
                    cached: false,
                    ..r.clone()
                }
                .with_spectra(None)
            })
            .collect(),
    };
    write_text(
        &dir.join(names::RESULTS),
        &serde_json::to_string_pretty(&stored).expect("results serialise"),
    )?;
    tables::write_parquet(&mut tables::spectra_frame(results)?, &dir.join(SPECTRA_FILE))?;
    let mut runs = tables::runs_frame(plan, results)?;
    tables::write_csv(&mut runs, &dir.join(names::RUNS_CSV))?;
    tables::write_parquet(&mut runs, &dir.join(names::RUNS_PARQUET))?;
    if let Some((mut paths, mut bands)) = crate::study::analysis::transfer::frames(results)? {
        tables::write_csv(&mut paths, &dir.join(names::PATHS_CSV))?;
        tables::write_csv(&mut bands, &dir.join(names::PATH_BANDS_CSV))?;
    }
    if let Some((mut orders, mut mounts)) = crate::study::analysis::mechanism::frames(results)? {
        tables::write_csv(&mut orders, &dir.join(names::ORDERS_CSV))?;
        tables::write_csv(&mut mounts, &dir.join(names::MOUNTS_CSV))?;
    }
    Ok(runs)
}

/// The calibrated hands, `calibration.csv`, spectra of the best points
/// against the measured ones, and the document.
fn calibration_report(
    plan: &Plan,
    results: &[RunResult],
    measured: &[Measured],
    cal: &crate::study::expand::spec::Calibration,
    dir: &Path,
    out: &Path,
) -> Result<Option<Section>, StudyError> {
    let (mut table, hands, best) = crate::study::analysis::calibrate::calibration_table(plan, results, measured)?;
    tables::write_csv(&mut table, &dir.join(names::CALIBRATION))?;
    let hands_text = ron::ser::to_string_pretty(&hands, ron::ser::PrettyConfig::default().struct_names(true))
        .expect("people serialise");
    write_text(
        &dir.join(&cal.write_hands),
        &format!(
            "// Operators (people: grip force, push force, subject factor of the KIT hand-arm) calibrated by `mitigate run {}`\n{hands_text}\n",
            plan.file.path.display()
        ),
    )?;
    let mut figures = Figures { items: vec![] };
    let labelled: Vec<(String, &RunResult)> = best
        .iter()
        .filter_map(|b| {
            results
                .iter()
                .find(|r| r.index == b.run)
                .map(|r| (format!("model cal-{}", b.name), r))
        })
        .collect();
    let blow_rate = mean_blow_rate(labelled.iter().map(|(_, r)| *r));
    draw_axis_spectra(plan, dir, None, blow_rate, &mut figures, |k| {
        let mut v: Vec<(String, Spectrum)> = labelled
            .iter()
            .filter_map(|(l, r)| r.spectra().map(|s| (l.clone(), s.axis(k).clone())))
            .collect();
        v.extend(measure::measured_spectra(plan, measured, k));
        Ok(v)
    })?;
    let section = calibration::calibration_section(plan, &best, results.len(), &cal.write_hands);
    let doc = document(plan, results, None, None, Some(section), None, &figures, out)?;
    write_documents(&doc, dir)
}

/// `optimization.csv`, the figures and the document of an optimisation.
fn optimization_report(
    plan: &Plan,
    opt: &crate::study::expand::optimize::Optimize,
    results: &[RunResult],
    dir: &Path,
    out: &Path,
) -> Result<Option<Section>, StudyError> {
    let found = optimization::searched(plan, opt, results);
    tables::write_csv(&mut optimization::frame(opt, &found)?, &dir.join(names::OPTIMIZATION))?;
    let mut figures = optimization::figures(opt, &found, dir)?;
    // the design map first: it is the figure a designer reads the answer from
    if let Some(m) = design_map::map(opt, &found) {
        tables::write_csv(&mut design_map::frame(opt, &m)?, &dir.join(names::DESIGN_MAP))?;
        let mut map = design_map::figures(plan, opt, &found, &m, dir)?;
        map.items.append(&mut figures.items);
        figures = map;
    }
    let mut doc = content::framed(
        plan,
        results,
        vec![optimization::search_section(opt, &found)],
        &figures,
        out,
    );
    doc.sections.insert(0, optimization::best_section(plan, opt, &found));
    write_documents(&doc, dir)
}

/// `ranking.csv`, `validation.csv` when measured, the figures and the
/// document. Returns the ranking's rows.
fn ranking_report(
    plan: &Plan,
    results: &[RunResult],
    measured: &[Measured],
    runs: &DataFrame,
    dir: &Path,
    out: &Path,
) -> Result<(Vec<TopRow>, Option<Section>), StudyError> {
    let study = &plan.file.study;
    let mut ranking = tables::ranking_frame(plan, runs, results, study.rank_by, study.tightening_tolerance_pct)?;
    tables::write_csv(&mut ranking, &dir.join(names::RANKING))?;
    let validation = crate::study::analysis::calibrate::validation_table(plan, results, measured)?;
    if let Some(v) = &validation {
        let mut v = v.clone();
        tables::write_csv(&mut v, &dir.join(names::VALIDATION))?;
    }
    let mut figures = draw_figures(plan, results, measured, &ranking, dir, None)?;
    let analysis = crate::study::analysis::sensitivity::analyze(plan, results);
    if let Some(a) = &analysis {
        tables::write_csv(
            &mut crate::study::analysis::sensitivity::sensitivity_frame(a)?,
            &dir.join(names::SENSITIVITY),
        )?;
        draw_sensitivity(plan, a, dir, &mut figures)?;
    }
    if let Some(mut samples) = crate::study::analysis::sensitivity::samples_frame(plan)? {
        tables::write_csv(&mut samples, &dir.join(names::SAMPLES))?;
    }
    let top = with_declared(top_rows(&ranking)?, plan, results);
    let section = validation.as_ref().map(calibration::validation_section).transpose()?;
    let declared = declaration_part(plan, results, dir)?;
    let mut doc = document(
        plan,
        results,
        Some(&ranking),
        section,
        None,
        analysis.as_ref(),
        &figures,
        out,
    )?;
    insert_declaration(&mut doc, declared);
    insert_paths(&mut doc, plan, results, &|_| true, None, dir)?;
    // the answer first, for a study that compares concepts (a sensitivity study's design points are not concepts)
    if plan.design.is_none() && plan.variants.len() > 1 {
        let model = forms::Part {
            form: crate::study::expand::FormInfo {
                name: String::new(),
                description: String::new(),
                hands: plan.hands.clone(),
                hand_models: vec![],
                trials: vec![],
                population: vec![],
                population_models: vec![],
            },
            plan: plan.clone(),
            results: results.to_vec(),
            rows: rows::rank_rows(&ranking)?,
            ranking,
            validation: None,
        };
        doc.sections
            .insert(0, answer::first_screen(plan, std::slice::from_ref(&model)));
        figure_to_answer(&mut doc, names::REDUCTIONS_FIGURE);
    }
    let answer = write_documents(&doc, dir)?;
    Ok((top, answer))
}

/// `declaration.csv` of a study with a type test, and its section.
fn declaration_part(plan: &Plan, results: &[RunResult], dir: &Path) -> Result<Option<Section>, StudyError> {
    if plan.kind.type_test().is_none() {
        return Ok(None);
    }
    let rows = declaration::rows(plan, results);
    tables::write_csv(&mut declaration::frame(plan, &rows)?, &dir.join(names::DECLARATION))?;
    Ok(declaration::section(plan, &rows, declaration::measured(plan).as_ref()))
}

/// Where the vibration comes from, for the forms `shown` keeps, goes after
/// the baseline and the declaration.
fn insert_paths(
    doc: &mut Document,
    plan: &Plan,
    results: &[RunResult],
    shown: &dyn Fn(&str) -> bool,
    note: Option<&str>,
    dir: &Path,
) -> Result<(), StudyError> {
    if let Some(mut s) = transfer::section(plan, results, shown) {
        if let Some(n) = note {
            s.blocks.insert(0, Block::Paragraph(Text::from(n)));
        }
        let at = ["Declaration", "Baseline"]
            .iter()
            .find_map(|h| doc.sections.iter().position(|s| s.heading == *h))
            .map_or(0, |i| i + 1);
        doc.sections.insert(at, s);
        // why the concepts work, right after where the vibration comes from
        if let Some((m, figures)) = mechanism::section(results, shown) {
            for f in &figures {
                plots::stacked(
                    &dir.join(&f.stem),
                    &f.title,
                    &f.y_desc,
                    &plots::Stacks {
                        groups: &f.groups,
                        bars: &f.bars,
                        parts: &f.parts,
                        slots: &f.slots,
                        values: &f.values,
                        totals: &f.totals,
                    },
                )?;
            }
            doc.sections.insert(at + 1, m);
        }
    }
    Ok(())
}

/// The declaration goes right after the baseline (first when there is none).
fn insert_declaration(doc: &mut Document, section: Option<Section>) {
    if let Some(s) = section {
        let at = doc
            .sections
            .iter()
            .position(|s| s.heading == "Baseline")
            .map_or(0, |i| i + 1);
        doc.sections.insert(at, s);
    }
}

/// The report of a study with `forms`: `ranking.csv` (every form's ranking,
/// form first), `validation.csv` (V&V 20 per form) when measured, the
/// figures (those of one form drawn as for a one-form study, then the
/// forms side by side) and the document. Returns every form's ranking rows.
fn forms_report(
    plan: &Plan,
    results: &[RunResult],
    measured: &[Measured],
    runs: &DataFrame,
    dir: &Path,
    out: &Path,
) -> Result<(Vec<TopRow>, Option<Section>), StudyError> {
    let parts = forms::parts(plan, results, measured, runs)?;
    tables::write_csv(&mut forms::ranking_table(&parts)?, &dir.join(names::RANKING))?;
    if let Some(mut v) = forms::validation_table(&parts)? {
        tables::write_csv(&mut v, &dir.join(names::VALIDATION))?;
    }
    // the one-form figures of every admissible form that ranks a variant (else of the first form that ranks one)
    let admissible = forms::admissible(&parts);
    let ranks = |p: &&forms::Part| p.plan.variants.len() > 1;
    let mut shown: Vec<&forms::Part> = admissible.iter().copied().filter(ranks).collect();
    if shown.is_empty() {
        shown.extend(
            forms::closest(&parts)
                .or_else(|| parts.iter().find(ranks))
                .or(admissible.first().copied())
                .or(parts.first()),
        );
    }
    let mut figures = Figures { items: vec![] };
    for p in shown {
        let mut f = draw_figures(&p.plan, &p.results, measured, &p.ranking, dir, Some(&p.form.name))?;
        // a rejected form's figures (no form is supported) say so
        if !admissible.iter().any(|a| a.form.name == p.form.name) {
            let from = format!("Form `{}`:", p.form.name);
            let to = format!(
                "Form `{}` (rejected by the measurements, for orientation only):",
                p.form.name
            );
            for (_, caption) in &mut f.items {
                *caption = caption.replacen(&from, &to, 1);
            }
        }
        figures.items.extend(f.items);
    }
    let (labels, series) = forms::change_series(plan, &parts);
    if !labels.is_empty() {
        plots::form_changes(
            &dir.join(names::FORMS_FIGURE),
            "a_hv change by variant in each form",
            &labels,
            &series,
        )?;
        figures.items.push((
            names::FORMS_FIGURE.into(),
            "a_hv change of each variant (the first 16) against its reference in each form (mean over the form's hands), \
             with its error bar where the study estimates one; a missing bar: not defined in that form"
                .into(),
        ));
    }
    let (labels, series) = forms::validation_series(&parts);
    if !labels.is_empty() {
        plots::validation_errors(
            &dir.join(names::VALIDATION_FIGURE),
            "Model − measured per operator and axis (E ± 2·u_val)",
            &labels,
            &series,
        )?;
        figures.items.push((
            names::VALIDATION_FIGURE.into(),
            "Comparison error E = model − measured of each form's baseline per operator and axis (g), whiskers \
             E ± 2·u_val: a whisker that crosses zero is within the admissibility rule |E| ≤ 2·u_val"
                .into(),
        ));
    }
    let declared = declaration_part(plan, results, dir)?;
    let mut doc = content::forms_document(plan, results, &parts, &figures, out)?;
    insert_declaration(&mut doc, declared);
    // where the vibration comes from, in the supported forms (the rejected ones' paths are in paths.csv)
    // (no form supported: every form's, for orientation, said so)
    let none = admissible.is_empty();
    insert_paths(
        &mut doc,
        plan,
        results,
        &|form| none || admissible.iter().any(|a| a.form.name == form),
        none.then_some(
            "No form of the model is supported by the measurements: the paths of every form are shown for \
             orientation only; none of them is validated.",
        ),
        dir,
    )?;
    figure_to_answer(&mut doc, names::FORMS_FIGURE);
    let answer = write_documents(&doc, dir)?;
    let mut top = vec![];
    for p in &parts {
        let supported = p.validation.as_ref().map(forms::FormValidation::admissible);
        top.extend(top_rows(&p.ranking)?.into_iter().map(|t| TopRow {
            form: p.form.name.clone(),
            form_supported: supported,
            ..t
        }));
    }
    Ok((with_declared(top, plan, results), answer))
}

/// Moves the figure `stem` (when the document has it) into its Answer (when
/// it comes first), right after the Answer's table (or its first paragraph,
/// when it has no table): the first figure a reader sees is the answer's.
fn figure_to_answer(doc: &mut Document, stem: &str) {
    if doc.sections.first().is_none_or(|s| s.heading != answer::HEADING) {
        return;
    }
    let found = doc.sections.iter().enumerate().find_map(|(i, s)| {
        s.blocks
            .iter()
            .position(|b| matches!(b, Block::Figure { stem: f, .. } if f == stem))
            .map(|k| (i, k))
    });
    let Some((i, k)) = found else {
        return;
    };
    let figure = doc.sections[i].blocks.remove(k);
    let answer = &mut doc.sections[0];
    let at = answer
        .blocks
        .iter()
        .position(|b| matches!(b, Block::Table(_)))
        .or_else(|| answer.blocks.iter().position(|b| matches!(b, Block::Paragraph(_))))
        .map_or(answer.blocks.len(), |p| p + 1);
    answer.blocks.insert(at, figure);
}

/// Renders the document as `report.md` and as `report.html` with its
/// figures (already written beside it) embedded. Returns its first screen
/// (the section headed [`answer::HEADING`], when it comes first).
fn write_documents(doc: &Document, dir: &Path) -> Result<Option<Section>, StudyError> {
    write_text(&dir.join(names::REPORT_MD), &Markdown.render(doc))?;
    let mut images = std::collections::HashMap::new();
    for stem in doc.figures() {
        let png = dir.join(format!("{stem}.png"));
        images.insert(stem.to_string(), std::fs::read(&png).map_err(|e| werr(&png, e))?);
    }
    write_text(&dir.join(names::REPORT_HTML), &Html { images }.render(doc))?;
    Ok(doc.sections.first().filter(|s| s.heading == answer::HEADING).cloned())
}

/// Writes `manifest.json` last, listing every file the report holds with
/// its SHA-256 (checked whenever the report is read back).
#[allow(clippy::too_many_arguments)]
fn write_manifest(
    plan: &Plan,
    results: &[RunResult],
    staging: &Staging,
    shard: Option<(usize, usize)>,
    threads: usize,
    stats: ExecStats,
    wall_s: f64,
) -> Result<(), StudyError> {
    let dir = staging.dir();
    let files = staging.files()?;
    let digests = stored::file_digests(dir, &files).map_err(|e| werr(dir, e))?;
    let mut manifest = Manifest {
        tool: crate::study::store::output::TOOL.into(),
        tool_version: env!("CARGO_PKG_VERSION").into(),
        model_version: MODEL_VERSION.into(),
        study_file: plan.file.path.display().to_string(),
        study_hash: plan.file.hash.clone(),
        study_source: plan.file.source.clone(),
        date: humantime::format_rfc3339_seconds(std::time::SystemTime::now()).to_string(),
        threads,
        total_wall_s: wall_s,
        runs_total: plan.runs.len(),
        shard,
        stats,
        files,
        digests: Some(digests),
        mechanism: plan.mechanism_forms(),
        scheme: plan.file.study.scheme,
        error_levels: plan.file.study.error_estimate.then_some(plan.file.study.error_levels),
        rerun_error_levels: (plan.kind.optimization().is_some()
            && !plan.file.study.error_estimate
            && results.iter().any(|r| r.computed().is_some_and(|c| c.errors.is_some())))
        .then_some(plan.file.study.error_levels),
        runs: results
            .iter()
            .map(|r| ManifestRun {
                index: r.index,
                variant: r.variant.clone(),
                hand: r.hand.clone(),
                form: r.form.clone(),
                hash: r.hash.clone(),
                status: r.status_label().into(),
                wall_s: r.wall_s,
                cached: r.cached,
                params: plan.runs[r.index].params.clone(),
            })
            .collect(),
        seal: None,
    };
    manifest.seal = crate::study::digest::user_key().map(|k| manifest.seal_under(k));
    write_text(
        &dir.join(names::MANIFEST),
        &serde_json::to_string_pretty(&manifest).expect("manifest serialises"),
    )?;
    Ok(())
}

fn top_rows(ranking: &DataFrame) -> Result<Vec<TopRow>, StudyError> {
    Ok(rank_rows(ranking)?
        .into_iter()
        .map(|r| TopRow {
            rank: r.rank,
            variant: r.variant,
            reference: r.reference,
            a_hv_mean: r.a_hv,
            reduction_pct: r.red,
            tightening_flag: r.flag,
            tightening_criterion: r.criterion,
            form: String::new(),
            reduction_err_pct: r.red_err,
            form_supported: None,
            declared: None,
        })
        .collect())
}

/// The rows with their type test's a_hd ± K, when the study declares one.
fn with_declared(mut top: Vec<TopRow>, plan: &Plan, results: &[RunResult]) -> Vec<TopRow> {
    if plan.kind.type_test().is_none() {
        return top;
    }
    let rows = declaration::rows(plan, results);
    for t in &mut top {
        t.declared = rows
            .iter()
            .find(|r| r.form == t.form && r.variant == t.variant)
            .and_then(|r| r.declaration.as_ref())
            .map(|d| (d.a_hd_ms2, d.k_ms2));
    }
    top
}
