//! The report's figures, drawn from the ranking and the runs: per axis the
//! Wh-weighted spectra of the baseline, the best concepts and the
//! measurements, the per-axis changes, vibration against tightening, the
//! one-third-octave bands, and the sensitivity figure. What each figure
//! shows is decided here; [`super::plots`] draws it.

use crate::metrics::{Spectrum, AXIS_NAMES};
use crate::study::analysis::measure::{self, Measured};
use crate::study::expand::{Plan, BASELINE};
use crate::study::report::content::Figures;
use crate::study::report::plots::{self, Series};
use crate::study::report::tables::{bool_column, f64_column, str_column};
use crate::study::run::result::RunResult;
use crate::study::store::columns::ranking as K;
use crate::study::store::names;
use crate::study::StudyError;
use polars::prelude::DataFrame;
use std::path::Path;

/// The figures of one ranking: spectra per axis, per-axis changes, vibration
/// against tightening and the band spectra. `form` names the model form the
/// ranking belongs to (its figures' stems end in `.<form>`, their captions
/// begin with it); `None` for a study without forms.
pub(super) fn draw_figures(
    plan: &Plan,
    results: &[RunResult],
    measured: &[Measured],
    ranking: &DataFrame,
    dir: &Path,
    form: Option<&str>,
) -> Result<Figures, StudyError> {
    let study = &plan.file.study;
    let ranked = best_per_concept(ranking)?;
    let stem = |base: &str| form.map_or(base.to_string(), |f| names::form_figure(base, f));
    let mut figures = Figures { items: vec![] };
    draw_axis_spectra(
        plan,
        dir,
        form,
        mean_blow_rate(results.iter().filter(|r| r.variant == BASELINE)),
        &mut figures,
        |k| {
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
        },
    )?;
    draw_reductions(ranking, dir, &stem(names::REDUCTIONS_FIGURE), &mut figures)?;
    draw_pareto(plan, ranking, dir, &stem(names::PARETO_FIGURE), &mut figures)?;
    let shown: Vec<&String> = ranked.iter().take(study.top_spectra).collect();
    draw_bands(results, &shown, dir, &stem(names::BANDS_FIGURE), &mut figures)?;
    if let Some(f) = form {
        for (_, caption) in &mut figures.items {
            *caption = format!("Form `{f}`: {caption}");
        }
    }
    Ok(figures)
}

/// The per-axis change of the Wh RMS of the ranked variants (the best 16)
/// against their references, as figure `stem`.
fn draw_reductions(ranking: &DataFrame, dir: &Path, stem: &str, figures: &mut Figures) -> Result<(), StudyError> {
    let names = str_column(ranking, K::VARIANT)?;
    let ranks: Vec<Option<u32>> = ranking.column(K::RANK)?.u32()?.iter().collect();
    let red: Vec<Vec<Option<f64>>> = K::REDUCTION_PCT
        .iter()
        .map(|c| f64_column(ranking, c))
        .collect::<Result<_, _>>()?;
    let err: Vec<Vec<Option<f64>>> = K::REDUCTION_ERR_PCT
        .iter()
        .map(|c| f64_column(ranking, c))
        .collect::<Result<_, _>>()?;
    // changes (the negated reductions), each with its error bar
    let changes: Vec<plots::AxisChanges> = (0..names.len())
        .filter(|&i| names[i] != BASELINE && ranks[i].is_some())
        .take(16)
        .map(|i| {
            let axis = |k: usize| (-red[k][i].unwrap_or(0.0), err[k][i].filter(|e| e.is_finite()));
            (names[i].clone(), [axis(0), axis(1), axis(2)])
        })
        .collect();
    if !changes.is_empty() {
        plots::changes(
            &dir.join(stem),
            "Per-axis Wh RMS change by variant (best first)",
            &changes,
        )?;
        figures.items.push((
            stem.to_string(),
            "Per-axis change of the Wh-weighted RMS against each variant's reference (the baseline unless named), mean over hands (below zero = less vibration), with its 95 % error bar where the study estimates one"
                .into(),
        ));
    }
    Ok(())
}

/// Vibration against tightening of every ranked variant (the best 30) and
/// the baseline, the front marked, as figure `stem` (when more than one point).
fn draw_pareto(
    plan: &Plan,
    ranking: &DataFrame,
    dir: &Path,
    stem: &str,
    figures: &mut Figures,
) -> Result<(), StudyError> {
    let names = str_column(ranking, K::VARIANT)?;
    // vibration against tightening: every ranked variant (the best 30) and the baseline
    let red = f64_column(ranking, K::A_HV_REDUCTION_PCT)?;
    let tr = f64_column(ranking, K::TIGHTENING_RATIO)?;
    let front = bool_column(ranking, K::PARETO)?;
    let red_err = f64_column(ranking, K::A_HV_REDUCTION_ERR_PCT)?;
    let trade: Vec<plots::TradeOff> = (0..names.len())
        .filter_map(|i| {
            Some(plots::TradeOff {
                label: names[i].clone(),
                change_pct: -red[i]?,
                change_err_pct: red_err[i],
                tightening_ratio: tr[i]?,
                // marked only where it differs from its reference beyond its error bar
                front: front[i] && beyond_error(red[i], red_err[i]),
            })
        })
        .take(30)
        .collect();
    if trade.len() > 1 {
        let metric = crate::study::store::columns::runs::metric_column(plan.tightening_metric);
        plots::pareto(&dir.join(stem), "Vibration against tightening", metric, &trade)?;
        figures.items.push((
            stem.to_string(),
            format!(
                "a_hv change (%, below 0 = less vibration, with its 95 % error bar) against tightening ratio \
                 ({metric}), both against the reference, mean over hands; the reference at (0, 1), the Pareto \
                 front joined (its points marked only where the change lies beyond its error bar)"
            ),
        ));
    }
    Ok(())
}

/// One-third-octave bands of the baseline and the variants `shown`, as
/// figure `stem` (when any has bands).
fn draw_bands(
    results: &[RunResult],
    shown: &[&String],
    dir: &Path,
    stem: &str,
    figures: &mut Figures,
) -> Result<(), StudyError> {
    // one-third-octave bands of the baseline and the best variants
    let mut band_series = vec![];
    for v in std::iter::once(&BASELINE.to_string()).chain(shown.iter().copied()) {
        if let Some(b) = mean_bands(results, v) {
            band_series.push(b);
        }
    }
    if !band_series.is_empty() {
        plots::bands(
            &dir.join(stem),
            "One-third-octave band spectrum at the sensor",
            &band_series,
        )?;
        figures.items.push((
            stem.to_string(),
            "One-third-octave band RMS (ISO 5349-1 bands 6.3-1250 Hz), Wh-weighted (solid) and unweighted (dashed), \
             power mean over hands; the baseline (grey) beneath the variants; bands more than three decades below \
             the strongest are left out"
                .into(),
        ));
    }
    Ok(())
}

/// Each concept at its best-ranked point, best concept first.
fn best_per_concept(ranking: &DataFrame) -> Result<Vec<String>, StudyError> {
    let names = str_column(ranking, K::VARIANT)?;
    let concepts = str_column(ranking, K::CONCEPT)?;
    let ranks: Vec<Option<u32>> = ranking.column(K::RANK)?.u32()?.iter().collect();
    let mut seen: Vec<&str> = vec![];
    let mut out = vec![];
    for i in 0..names.len() {
        if ranks[i].is_some() && names[i] != BASELINE && !seen.contains(&concepts[i].as_str()) {
            seen.push(&concepts[i]);
            out.push(names[i].clone());
        }
    }
    Ok(out)
}

/// Whether a reduction lies beyond its error bar (or no error bar is known).
fn beyond_error(red: Option<f64>, err: Option<f64>) -> bool {
    match (red, err) {
        (Some(r), Some(e)) => r.abs() > e,
        _ => true,
    }
}

/// Draws one spectra figure per axis from the series `series(k)` gives.
pub(super) fn draw_axis_spectra(
    plan: &Plan,
    dir: &Path,
    form: Option<&str>,
    blow_rate_hz: Option<f64>,
    figures: &mut Figures,
    series: impl Fn(usize) -> Result<Vec<(String, Spectrum)>, StudyError>,
) -> Result<(), StudyError> {
    let study = &plan.file.study;
    let axis_names = AXIS_NAMES;
    // the whole kept range, so that no line near the peak search limit is cut
    let max_hz = study.metrics.spectrum_max_hz.max(study.metrics.peak_max_hz);
    for (k, base) in names::SPECTRA_FIGURES.iter().enumerate() {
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
        let stem = form.map_or(base.to_string(), |f| names::form_figure(base, f));
        let orders = blow_rate_hz.map_or(String::new(), |f| {
            format!("; dashed: the orders of the baseline's blow rate (n × {f:.1} Hz)")
        });
        let caption = format!(
            "Wh-weighted narrow-band amplitude spectrum (the weighting the ranking uses), {} axis, on logarithmic \
             frequency and amplitude axes from {} to {max_hz} Hz, {} Hz low-pass, mean over hands; the baseline \
             (grey, wide) beneath the variants{orders}",
            axis_names[k],
            plots::SPECTRA_MIN_HZ,
            study.metrics.lowpass_hz
        );
        plots::spectra(
            &dir.join(&stem),
            &format!("Wh-weighted sensor acceleration, {} axis", axis_names[k]),
            &series,
            max_hz,
            blow_rate_hz,
        )?;
        figures.items.push((stem, caption));
    }
    Ok(())
}

/// The mean blow rate of the successful runs `runs` that hammer, Hz.
pub(super) fn mean_blow_rate<'a>(runs: impl IntoIterator<Item = &'a RunResult>) -> Option<f64> {
    let rates: Vec<f64> = runs
        .into_iter()
        .filter_map(|r| r.computed().map(|c| c.summary.tightening.blow_rate_hz))
        .filter(|f| *f > 0.0 && f.is_finite())
        .collect();
    (!rates.is_empty()).then(|| rates.iter().sum::<f64>() / rates.len() as f64)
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

/// The sensitivity figure: the rank index (μ* or ST) of every parameter for
/// every output, first hand, with its interval.
pub(super) fn draw_sensitivity(
    plan: &Plan,
    a: &crate::study::analysis::sensitivity::Analysis,
    dir: &Path,
    figures: &mut Figures,
) -> Result<(), StudyError> {
    let Some(hand) = plan.hands.first() else {
        return Ok(());
    };
    let params: Vec<String> = plan
        .design
        .as_ref()
        .map(|d| d.dims().iter().map(|x| x.path.to_string()).collect())
        .unwrap_or_default();
    let mut outputs: Vec<String> = vec![];
    for r in a.rows.iter().filter(|r| &r.hand == hand) {
        if !outputs.contains(&r.output) {
            outputs.push(r.output.clone());
        }
    }
    // the Wh outputs share their unit; the tightening metric has its own (Sobol indices have none)
    let comparable: Vec<&String> = outputs
        .iter()
        .filter(|o| a.method == "Sobol" || o.starts_with("wh_rms") || o.as_str() == "a_hv")
        .collect();
    let series: Vec<plots::IndexSeries> = comparable
        .iter()
        .map(|o| {
            let vals = params
                .iter()
                .map(|p| {
                    a.rows
                        .iter()
                        .find(|r| &r.hand == hand && &r.output == *o && &r.parameter == p && r.index == a.rank_index)
                        .map_or((f64::NAN, None), |r| (r.value, r.ci))
                })
                .collect();
            (o.to_string(), vals)
        })
        .collect();
    if series.is_empty() || params.is_empty() {
        return Ok(());
    }
    let label = if a.method == "Morris" {
        "μ* (mean |elementary effect|, m/s² per unit-cube step)"
    } else {
        "total-order index ST"
    };
    plots::sensitivity(
        &dir.join(names::SENSITIVITY_FIGURE),
        &format!("{} sensitivity ({hand})", a.method),
        label,
        &params,
        &series,
    )?;
    figures.items.push((
        names::SENSITIVITY_FIGURE.into(),
        format!(
            "{} by parameter and output ({hand}), with the bootstrap 95 % interval",
            if a.method == "Morris" {
                "Morris μ*"
            } else {
                "Sobol' total-order index ST"
            }
        ),
    ));
    Ok(())
}
