//! The report writer: given the plan and its results, writes the report
//! directory — `runs.csv`, `runs.parquet`, `ranking.csv`, `results.json`,
//! `spectra.parquet`, the figures, `report.md`, a self-contained
//! `report.html` and `manifest.json` — into a staging sibling of the
//! claimed target and swaps it into place, so a failure never leaves a half
//! report and never destroys the previous one. It runs nothing.

use super::columns::ranking as K;
use super::document::{Align, Block, Document, Section, Table, Text};
use super::expand::{Plan, BASELINE};
use super::format as fmt;
use super::measure::{self, Measured};
use super::output::{default_report_dir, Staging, Target};
use super::plots::{self, Series};
use super::render::{Html, Markdown, Renderer};
use super::result::{ExecStats, RunResult, MODEL_VERSION};
use super::spec::{HandRef, Transform};
use super::stored::{Manifest, ManifestRun, StoredResults, SPECTRA_FILE};
use super::tables::{self, f64_column, str_column};
use super::StudyError;
use crate::metrics::{Spectrum, AXES, AXIS_NAMES, G};
use crate::presets::PRESET_GRIP;
use polars::prelude::DataFrame;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// One row of the ranking as printed by `mitigate run`.
#[derive(Debug, Clone, PartialEq)]
pub struct TopRow {
    pub rank: Option<u32>,
    pub variant: String,
    pub a_hv_mean: Option<f64>,
    pub reduction_pct: Option<f64>,
    pub tightening_flag: bool,
    /// Which tightening criterion fired (empty when none).
    pub tightening_criterion: String,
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
    let top = fill_report(plan, results, measured, staging.dir(), target.path(), shard)?;
    write_manifest(plan, results, &staging, shard, threads, stats, wall_s)?;
    Ok(Written {
        dir: staging.commit()?,
        top,
    })
}

/// What the writer wrote.
#[derive(Debug, Clone)]
pub struct Written {
    /// The report directory.
    pub dir: PathBuf,
    /// The ranking's rows, best first (empty for partial and calibration reports).
    pub top: Vec<TopRow>,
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

fn fill_report(
    plan: &Plan,
    results: &[RunResult],
    measured: &[Measured],
    dir: &Path,
    out: &Path,
    shard: Option<(usize, usize)>,
) -> Result<Vec<TopRow>, StudyError> {
    let study = &plan.file.study;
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
        &dir.join("results.json"),
        &serde_json::to_string_pretty(&stored).expect("results serialise"),
    )?;
    tables::write_parquet(&mut tables::spectra_frame(results)?, &dir.join(SPECTRA_FILE))?;
    let mut runs = tables::runs_frame(plan, results)?;
    tables::write_csv(&mut runs, &dir.join("runs.csv"))?;
    tables::write_parquet(&mut runs, &dir.join("runs.parquet"))?;
    if shard.is_some() {
        return Ok(vec![]);
    }
    if let Some(cal) = &study.calibration {
        let (mut table, hands, best) = super::calibrate::calibration_table(plan, results, measured)?;
        tables::write_csv(&mut table, &dir.join("calibration.csv"))?;
        let hands_text =
            ron::ser::to_string_pretty(&hands, ron::ser::PrettyConfig::default()).expect("hands serialise");
        write_text(
            &dir.join(&cal.write_hands),
            &format!(
                "// Hand models calibrated by `mitigate run {}`\n{hands_text}\n",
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
        draw_axis_spectra(plan, dir, &mut figures, |k| {
            let mut v: Vec<(String, Spectrum)> = labelled
                .iter()
                .filter_map(|(l, r)| r.spectra().map(|s| (l.clone(), s.axis(k).clone())))
                .collect();
            v.extend(measure::measured_spectra(plan, measured, k));
            Ok(v)
        })?;
        let section = super::calibrate::calibration_section(plan, &best, results.len(), &cal.write_hands);
        let doc = document(plan, results, None, None, Some(section), &figures, out)?;
        write_documents(&doc, dir)?;
        return Ok(vec![]);
    }
    let mut ranking = tables::ranking_frame(plan, &runs, study.rank_by, study.tightening_tolerance_pct)?;
    tables::write_csv(&mut ranking, &dir.join("ranking.csv"))?;
    let validation = super::calibrate::validation_table(plan, results, measured)?;
    if let Some(v) = &validation {
        let mut v = v.clone();
        tables::write_csv(&mut v, &dir.join("validation.csv"))?;
    }
    let figures = draw_figures(plan, results, measured, &ranking, dir)?;
    let top = top_rows(&ranking)?;
    let section = validation
        .as_ref()
        .map(super::calibrate::validation_section)
        .transpose()?;
    let doc = document(plan, results, Some(&ranking), section, None, &figures, out)?;
    write_documents(&doc, dir)?;
    Ok(top)
}

/// Renders the document as `report.md` and as `report.html` with its
/// figures (already written beside it) embedded.
fn write_documents(doc: &Document, dir: &Path) -> Result<(), StudyError> {
    write_text(&dir.join("report.md"), &Markdown.render(doc))?;
    let mut images = std::collections::HashMap::new();
    for stem in doc.figures() {
        let png = dir.join(format!("{stem}.png"));
        images.insert(stem.to_string(), std::fs::read(&png).map_err(|e| werr(&png, e))?);
    }
    write_text(&dir.join("report.html"), &Html { images }.render(doc))
}

/// Writes `manifest.json` last, listing every file the report holds.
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
    let manifest = Manifest {
        tool: super::output::TOOL.into(),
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
        runs: results
            .iter()
            .map(|r| ManifestRun {
                index: r.index,
                variant: r.variant.clone(),
                hand: r.hand.clone(),
                hash: r.hash.clone(),
                status: r.status_label().into(),
                wall_s: r.wall_s,
                cached: r.cached,
                params: plan.runs[r.index].params.clone(),
            })
            .collect(),
    };
    write_text(
        &dir.join("manifest.json"),
        &serde_json::to_string_pretty(&manifest).expect("manifest serialises"),
    )?;
    Ok(())
}

fn top_rows(ranking: &DataFrame) -> Result<Vec<TopRow>, StudyError> {
    let ranks: Vec<Option<u32>> = ranking.column(K::RANK)?.u32()?.iter().collect();
    let names = str_column(ranking, K::VARIANT)?;
    let a = f64_column(ranking, K::A_HV_MEAN)?;
    let red = f64_column(ranking, K::A_HV_REDUCTION_PCT)?;
    let flag: Vec<bool> = ranking
        .column("tightening_flag")?
        .bool()?
        .iter()
        .map(|b| b.unwrap_or(false))
        .collect();
    let criterion = str_column(ranking, K::TIGHTENING_CRITERION)?;
    Ok((0..names.len())
        .map(|i| TopRow {
            rank: ranks[i],
            variant: names[i].clone(),
            a_hv_mean: a[i],
            reduction_pct: red[i],
            tightening_flag: flag[i],
            tightening_criterion: criterion[i].clone(),
        })
        .collect())
}

/// Hand-averaged amplitude spectrum of a variant's successful runs.
fn mean_spectrum(results: &[RunResult], variant: &str, axis: usize) -> Option<Spectrum> {
    let specs: Vec<&Spectrum> = results
        .iter()
        .filter(|r| r.variant == variant)
        .filter_map(|r| r.spectra().map(|s| s.axis(axis)))
        .collect();
    let first = specs.first()?;
    let len = specs.iter().map(|s| s.amplitude.len()).min()?;
    let amplitude = (0..len)
        .map(|k| specs.iter().map(|s| s.amplitude[k]).sum::<f64>() / specs.len() as f64)
        .collect();
    Some(Spectrum {
        df: first.df,
        amplitude,
    })
}

/// Band levels of a variant, power-averaged over its successful runs.
fn mean_bands(results: &[RunResult], variant: &str) -> Option<plots::BandSeries> {
    let bands: Vec<&Vec<crate::metrics::Band>> = results
        .iter()
        .filter(|r| r.variant == variant)
        .filter_map(|r| r.metrics().map(|m| &m.bands))
        .filter(|b| !b.is_empty())
        .collect();
    let n = bands.iter().map(|b| b.len()).min()?;
    let mean = |get: &dyn Fn(&crate::metrics::Band) -> f64| -> Vec<f64> {
        (0..n)
            .map(|k| (bands.iter().map(|b| get(&b[k]).powi(2)).sum::<f64>() / bands.len() as f64).sqrt())
            .collect()
    };
    Some(plots::BandSeries {
        label: variant.to_string(),
        centres: bands[0][..n].iter().map(|b| b.centre_hz).collect(),
        weighted: [mean(&|b| b.wh_rms.x), mean(&|b| b.wh_rms.y), mean(&|b| b.wh_rms.z)],
        unweighted: [mean(&|b| b.rms.x), mean(&|b| b.rms.y), mean(&|b| b.rms.z)],
    })
}

/// A spectrum weighted by |Wh(f)| (ISO 8041 analog definition).
fn wh_weighted(s: &Spectrum) -> Spectrum {
    Spectrum {
        df: s.df,
        amplitude: s
            .amplitude
            .iter()
            .enumerate()
            .map(|(k, a)| a * crate::metrics::filters::wh::analog_magnitude(s.frequency(k)))
            .collect(),
    }
}

/// Figures written, as (file stem, caption).
struct Figures {
    items: Vec<(String, String)>,
}

fn draw_figures(
    plan: &Plan,
    results: &[RunResult],
    measured: &[Measured],
    ranking: &DataFrame,
    dir: &Path,
) -> Result<Figures, StudyError> {
    let study = &plan.file.study;
    let names = str_column(ranking, K::VARIANT)?;
    let ranks: Vec<Option<u32>> = ranking.column(K::RANK)?.u32()?.iter().collect();
    let ranked: Vec<&String> = names
        .iter()
        .zip(&ranks)
        .filter(|(n, r)| r.is_some() && n.as_str() != BASELINE)
        .map(|(n, _)| n)
        .collect();
    let mut figures = Figures { items: vec![] };
    draw_axis_spectra(plan, dir, &mut figures, |k| {
        let mut owned: Vec<(String, Spectrum)> = Vec::new();
        if let Some(s) = mean_spectrum(results, BASELINE, k) {
            owned.push((BASELINE.to_string(), s));
        }
        for v in ranked.iter().take(study.top_spectra) {
            if let Some(s) = mean_spectrum(results, v, k) {
                owned.push((v.to_string(), s));
            }
        }
        owned.extend(measure::measured_spectra(plan, measured, k));
        Ok(owned)
    })?;
    let reductions: Vec<(String, [f64; 3])> = {
        let rx = f64_column(ranking, K::REDUCTION_PCT[0])?;
        let ry = f64_column(ranking, K::REDUCTION_PCT[1])?;
        let rz = f64_column(ranking, K::REDUCTION_PCT[2])?;
        (0..names.len())
            .filter(|&i| names[i] != BASELINE && ranks[i].is_some())
            .take(16)
            .map(|i| {
                (
                    names[i].clone(),
                    [rx[i].unwrap_or(0.0), ry[i].unwrap_or(0.0), rz[i].unwrap_or(0.0)],
                )
            })
            .collect()
    };
    if !reductions.is_empty() {
        let changes: Vec<(String, [f64; 3])> = reductions.into_iter().map(|(n, r)| (n, r.map(|v| -v))).collect();
        plots::changes(
            &dir.join("reductions"),
            "Per-axis Wh RMS change by variant (best first)",
            &changes,
        )?;
        figures.items.push((
            "reductions".into(),
            "Per-axis change of the Wh-weighted RMS against the baseline, mean over hands (below zero = less vibration)"
                .into(),
        ));
    }
    // one-third-octave bands of the baseline and the best variants
    let mut band_series = vec![];
    for v in std::iter::once(&BASELINE.to_string()).chain(ranked.iter().take(study.top_spectra).copied()) {
        if let Some(b) = mean_bands(results, v) {
            band_series.push(b);
        }
    }
    if !band_series.is_empty() {
        plots::bands(
            &dir.join("bands"),
            "One-third-octave band spectrum at the sensor",
            &band_series,
        )?;
        figures.items.push((
            "bands".into(),
            "One-third-octave band RMS (ISO 5349-1 bands 6.3-1250 Hz), Wh-weighted (solid) and unweighted (dashed), \
             power mean over hands"
                .into(),
        ));
    }
    Ok(figures)
}

/// Draws one spectra figure per axis from the series `series(k)` gives.
fn draw_axis_spectra(
    plan: &Plan,
    dir: &Path,
    figures: &mut Figures,
    series: impl Fn(usize) -> Result<Vec<(String, Spectrum)>, StudyError>,
) -> Result<(), StudyError> {
    let study = &plan.file.study;
    let axis_names = AXIS_NAMES;
    // the whole kept range, so that no line near the peak search limit is cut
    let max_hz = study.metrics.spectrum_max_hz.max(study.metrics.peak_max_hz);
    for (k, axis) in AXES.iter().enumerate() {
        let owned: Vec<(String, Spectrum)> = series(k)?.into_iter().map(|(l, s)| (l, wh_weighted(&s))).collect();
        if owned.is_empty() {
            continue;
        }
        let series: Vec<Series> = owned
            .iter()
            .map(|(l, s)| Series {
                label: l.clone(),
                spectrum: s,
            })
            .collect();
        let stem = format!("spectra_{axis}");
        let caption = format!(
            "Wh-weighted amplitude spectrum (the weighting the ranking uses), {} axis, {} Hz low-pass, mean over hands, up to {max_hz} Hz",
            axis_names[k], study.metrics.lowpass_hz
        );
        plots::spectra(
            &dir.join(&stem),
            &format!("Wh-weighted sensor acceleration, {} axis", axis_names[k]),
            &series,
            max_hz,
        )?;
        figures.items.push((stem, caption));
    }
    Ok(())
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
fn document(
    plan: &Plan,
    results: &[RunResult],
    ranking: Option<&DataFrame>,
    validation: Option<Section>,
    calibration: Option<Section>,
    figures: &Figures,
    out: &Path,
) -> Result<Document, StudyError> {
    let s = &plan.file.study;
    let mut sections = vec![];
    if !s.purpose.trim().is_empty() {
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
        sections.push(q);
    }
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
            HandRef::File(f) => hands.plain("hands from ").code(f.as_str()),
            HandRef::PresetGrip => hands.plain(PRESET_GRIP),
        };
    }
    base.push(hands.plain(format!(" ({} hand models)", plan.hands.len())));
    base.push(Text::from(format!(
        "{} s simulated per run, metrics over the last {} s, daily exposure {} h; {} variants × {} hands = {} runs",
        s.duration_s,
        s.window_s,
        s.daily_hours,
        plan.variants.len(),
        plan.hands.len(),
        plan.runs.len()
    )));
    let mut b = Section::new("Baseline");
    b.push(Block::List(base));
    sections.push(b);
    if let Some(ranking) = ranking {
        sections.extend(ranking_sections(plan, ranking, results)?);
    }
    sections.extend(validation);
    sections.extend(calibration);
    let mut f = Section::new("Figures");
    for (stem, caption) in &figures.items {
        f.push(Block::Figure {
            stem: stem.clone(),
            caption: caption.clone(),
        });
    }
    sections.push(f);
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
                r.variant.clone(),
                r.hand.clone(),
                r.reason().unwrap_or_default().to_string(),
            ]);
        }
        fs.push(Block::Table(t));
    }
    sections.push(fs);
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
            "anvil impulse (N m)",
        ],
        &[
            Align::Left,
            Align::Left,
            Align::Right,
            Align::Right,
            Align::Right,
            Align::Right,
            Align::Right,
            Align::Right,
        ],
    );
    for r in results.iter().take(400) {
        let m = r.metrics();
        t.row(vec![
            r.variant.clone(),
            r.hand.clone(),
            fmt::num(m.map(|m| m.wh_rms.x / G), 3),
            fmt::num(m.map(|m| m.wh_rms.y / G), 3),
            fmt::num(m.map(|m| m.wh_rms.z / G), 3),
            fmt::num(m.map(|m| m.a_hv), 3),
            fmt::num(r.tightening().map(|t| t.blow_rate_hz), 1),
            fmt::num(r.tightening().map(|t| t.anvil_impulse), 3),
        ]);
    }
    pr.push(Block::Table(t));
    sections.push(pr);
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
    sections.push(h);
    Ok(Document {
        title: s.title.clone(),
        sections,
    })
}

/// The ranking's rows as the report reads them.
struct RankRow {
    rank: Option<u32>,
    variant: String,
    concept: String,
    a_hv: Option<f64>,
    red: Option<f64>,
    red_min: Option<f64>,
    red_max: Option<f64>,
    red_axes: [Option<f64>; 3],
    a8: Option<f64>,
    blow: Option<f64>,
    tightening_ratio: Option<f64>,
    flag: bool,
    criterion: String,
}

fn rank_rows(ranking: &DataFrame) -> Result<Vec<RankRow>, StudyError> {
    let ranks: Vec<Option<u32>> = ranking.column(K::RANK)?.u32()?.iter().collect();
    let names = str_column(ranking, K::VARIANT)?;
    let concepts = str_column(ranking, K::CONCEPT)?;
    let criteria = str_column(ranking, K::TIGHTENING_CRITERION)?;
    let col = |n: &str| f64_column(ranking, n);
    let (a, red, rmin, rmax) = (
        col(K::A_HV_MEAN)?,
        col(K::A_HV_REDUCTION_PCT)?,
        col(K::A_HV_REDUCTION_MIN_PCT)?,
        col(K::A_HV_REDUCTION_MAX_PCT)?,
    );
    let (rx, ry, rz) = (
        col(K::REDUCTION_PCT[0])?,
        col(K::REDUCTION_PCT[1])?,
        col(K::REDUCTION_PCT[2])?,
    );
    let (a8, blow, tr) = (col(K::A8_MEAN)?, col(K::BLOW_RATE_HZ_MEAN)?, col(K::TIGHTENING_RATIO)?);
    let flags: Vec<bool> = ranking
        .column("tightening_flag")?
        .bool()?
        .iter()
        .map(|b| b.unwrap_or(false))
        .collect();
    Ok((0..names.len())
        .map(|i| RankRow {
            rank: ranks[i],
            variant: names[i].clone(),
            concept: concepts[i].clone(),
            a_hv: a[i],
            red: red[i],
            red_min: rmin[i],
            red_max: rmax[i],
            red_axes: [rx[i], ry[i], rz[i]],
            a8: a8[i],
            blow: blow[i],
            tightening_ratio: tr[i],
            flag: flags[i],
            criterion: criteria[i].clone(),
        })
        .collect())
}

/// Trigger time to reach the exposure action value at `a_hv`, h.
fn hours_to_eav(a_hv: f64) -> f64 {
    crate::metrics::exposure(a_hv, 1.0).time_to_eav_h
}

/// One sentence per best concept: the change of a_hv over the operators and
/// what it means for the daily time to the exposure action value.
fn headline_section(plan: &Plan, rows: &[RankRow]) -> Section {
    let base = rows.iter().find(|r| r.variant == BASELINE).and_then(|r| r.a_hv);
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
        let (Some(a), Some(b)) = (r.a_hv, base) else { continue };
        let spread = match (r.red_min, r.red_max) {
            (Some(lo), Some(hi)) if n_hands > 1 => format!(
                ", {} … {} over the {n_hands} operators",
                fmt::signed_pct(-hi),
                fmt::signed_pct(-lo)
            ),
            _ => String::new(),
        };
        let (t0, t1) = (hours_to_eav(b), hours_to_eav(a));
        let verb = if t1 >= t0 { "rises" } else { "falls" };
        let tight = if r.flag {
            format!(
                " ⚠ Tightening may suffer: {} below the baseline's (tightening ratio {}).",
                r.criterion,
                fmt::num(r.tightening_ratio, 2)
            )
        } else {
            String::new()
        };
        items.push(Text::new().strong(r.variant.as_str()).plain(format!(
            ": a_hv {} → {} m/s², {}{spread}; the daily trigger time to the exposure action value (2.5 m/s² A(8)) {verb} from {} to {}.{tight}",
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
    s
}

fn ranking_sections(plan: &Plan, ranking: &DataFrame, results: &[RunResult]) -> Result<Vec<Section>, StudyError> {
    let s = &plan.file.study;
    let rows = rank_rows(ranking)?;
    let mut sec = Section::new("Ranking");
    sec.push(Block::Paragraph(Text::from(format!(
        "Ranked by the mean {} over the hand population (lower is better). Changes are per hand against the baseline with the same hand, then averaged: \
         −50 % (×0.50) means half the baseline's vibration, +190 % (×2.90) almost three times as much; the range is over the hands. \
         Wh-weighted RMS after ISO 5349-1; a_hv in m/s². The tightening proxy is the mean angular impulse delivered to the anvil per second; \
         ⚠ marks a variant whose proxy or blow rate drops more than {}% below the baseline's, naming the criterion that fired.",
        s.rank_by.column(),
        s.tightening_tolerance_pct
    ))));
    let mut t = Table::new(
        &[
            "rank",
            "variant",
            "a_hv (m/s²)",
            "a_hv change (range over hands)",
            "x change",
            "y change",
            "z change",
            "A(8) (m/s²)",
            "blow rate (Hz)",
            "tightening ratio",
            "tightening check",
        ],
        &[
            Align::Right,
            Align::Left,
            Align::Right,
            Align::Right,
            Align::Right,
            Align::Right,
            Align::Right,
            Align::Right,
            Align::Right,
            Align::Right,
            Align::Left,
        ],
    );
    for r in &rows {
        let is_base = r.variant == BASELINE;
        let range = match (r.red_min, r.red_max) {
            (Some(lo), Some(hi)) if !is_base => format!(" ({} … {})", fmt::signed_pct(-hi), fmt::signed_pct(-lo)),
            _ => String::new(),
        };
        let change = |v: Option<f64>| {
            if is_base {
                "reference".to_string()
            } else {
                fmt::change_of_reduction(v)
            }
        };
        t.row(vec![
            r.rank.map(|r| r.to_string()).unwrap_or_else(|| "–".into()),
            r.variant.clone(),
            fmt::num(r.a_hv, 3),
            format!("{}{range}", change(r.red)),
            change(r.red_axes[0]),
            change(r.red_axes[1]),
            change(r.red_axes[2]),
            fmt::num(r.a8, 3),
            fmt::num(r.blow, 1),
            fmt::num(r.tightening_ratio, 3),
            if is_base {
                "reference".to_string()
            } else if r.flag {
                format!("⚠ {} below tolerance", r.criterion)
            } else if r.tightening_ratio.is_some() {
                "ok".to_string()
            } else {
                "–".to_string()
            },
        ]);
    }
    sec.push(Block::Table(t));
    Ok(vec![
        headline_section(plan, &rows),
        sec,
        per_hand_section(plan, &rows, results),
    ])
}

/// a_hv of every ranked variant for every hand, with its change.
fn per_hand_section(plan: &Plan, rows: &[RankRow], results: &[RunResult]) -> Section {
    const MAX_ROWS: usize = 40;
    let mut sec = Section::new("Per hand");
    let mut p = Text::new().plain(
        "a_hv (m/s²) of each variant with each hand model, and its change against the baseline with the same hand",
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
                .map(|h| match (a_hv(&r.variant, h), a_hv(BASELINE, h)) {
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
