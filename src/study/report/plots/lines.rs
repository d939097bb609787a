//! Line figures: amplitude spectra per axis on logarithmic frequency and
//! amplitude axes with the blow rate's orders marked,
//! one-third-octave band spectra (one panel per axis, Wh-weighted and
//! unweighted), and a quantity against the time step (convergence).

use super::{both_dyn, both_sized, frame, inside, plot_err, segments, xy_chart, Key, Mark, PALETTE, SIZE};
use crate::metrics::{Spectrum, AXIS_NAMES};
use crate::study::StudyError;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// Decades a logarithmic amplitude axis shows below its largest value.
const LOG_DECADES: f64 = 3.0;

/// A spectrum to overlay, with its legend label.
pub struct Series<'a> {
    pub label: String,
    pub spectrum: &'a Spectrum,
}

/// Lowest frequency of a spectrum figure, Hz (the lowest band ISO 5349-1's
/// Wh weighting counts, 6.3 Hz, lies above it).
pub const SPECTRA_MIN_HZ: f64 = 5.0;

/// The orders of `blow_rate_hz` up to `max_hz` that are labelled: 1× to 5×,
/// then every fifth (the others are marked without a label).
fn labelled_order(n: usize) -> bool {
    n <= 5 || n.is_multiple_of(5)
}

/// Amplitude spectra from [`SPECTRA_MIN_HZ`] to `max_hz` overlaid, for one
/// axis, on logarithmic frequency and amplitude axes ([`LOG_DECADES`]
/// decades below the largest line), the orders of the blow rate (1×, 2×, …
/// `blow_rate_hz`) marked by dashed lines: the reference (first) drawn
/// first, beneath the variants, so no variant hides under it; values below
/// the axis are left out.
pub fn spectra(
    stem: &Path,
    title: &str,
    series: &[Series],
    max_hz: f64,
    blow_rate_hz: Option<f64>,
) -> Result<(), StudyError> {
    // a log axis needs room above its lowest frequency
    let max_hz = max_hz.max(2.0 * SPECTRA_MIN_HZ);
    let y_max = series
        .iter()
        .flat_map(|s| {
            s.spectrum
                .amplitude
                .iter()
                .enumerate()
                .filter(|(k, _)| s.spectrum.frequency(*k) <= max_hz)
                .map(|(_, a)| *a)
        })
        .filter(|a| a.is_finite())
        .fold(0.0f64, f64::max)
        .max(1e-12);
    let y = (y_max * 10f64.powf(-LOG_DECADES), y_max * 1.6);
    let color = |i: usize| {
        if i == 0 {
            RGBColor(90, 90, 90)
        } else {
            PALETTE[i % PALETTE.len()]
        }
    };
    let keys: Vec<Key> = series
        .iter()
        .enumerate()
        .map(|(i, s)| Key::new(s.label.clone(), color(i), Mark::Line(if i == 0 { 3 } else { 2 })))
        .collect();
    let orders: Vec<(usize, f64)> = blow_rate_hz
        .filter(|f| *f > 0.0 && f.is_finite())
        .map(|f| {
            (1..)
                .map(|n| (n, n as f64 * f))
                .take_while(|(_, h)| *h <= max_hz)
                .filter(|(_, h)| *h >= SPECTRA_MIN_HZ)
                .collect()
        })
        .unwrap_or_default();
    let mut keys = keys;
    if let Some(f) = blow_rate_hz.filter(|_| !orders.is_empty()) {
        keys.push(Key::new(
            format!("orders of the blow rate {f:.1} Hz"),
            RGBColor(120, 120, 120),
            Mark::Dashed,
        ));
    }
    struct Draw<'a> {
        title: &'a str,
        series: &'a [Series<'a>],
        keys: Vec<Key>,
        max_hz: f64,
        y: (f64, f64),
        orders: Vec<(usize, f64)>,
    }
    impl Draw<'_> {
        fn go<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
            let area = frame(root, self.title, &self.keys)?;
            let mut chart = ChartBuilder::on(&area)
                .margin(12)
                .margin_right(24)
                .x_label_area_size(45)
                .y_label_area_size(75)
                .build_cartesian_2d(
                    (SPECTRA_MIN_HZ..self.max_hz).log_scale(),
                    (self.y.0..self.y.1).log_scale(),
                )
                .map_err(|e| e.to_string())?;
            // only the round frequencies labelled: a log axis's every key point would collide
            let round = |f: &f64| {
                [5.0, 10.0, 20.0, 50.0, 100.0, 200.0, 500.0, 1000.0, 2000.0, 5000.0]
                    .iter()
                    .any(|r| (f / r - 1.0).abs() < 1e-6)
            };
            chart
                .configure_mesh()
                .x_label_formatter(&|f| if round(f) { format!("{f:.0}") } else { String::new() })
                .x_desc("Frequency (Hz, log)")
                .y_desc("Wh-weighted amplitude (m/s², log)")
                .label_style(("sans-serif", 15))
                .axis_desc_style(("sans-serif", 17))
                .draw()
                .map_err(|e| e.to_string())?;
            let grey = RGBColor(120, 120, 120);
            for &(n, f) in &self.orders {
                // dashed: short strokes, each a decade's twentieth
                let steps = (LOG_DECADES + 1.0) * 20.0;
                let ratio = (self.y.1 / self.y.0).powf(1.0 / steps);
                let dashes = (0..steps as usize).step_by(2).map(|k| {
                    let lo = self.y.0 * ratio.powi(k as i32);
                    PathElement::new(vec![(f, lo), (f, lo * ratio)], grey.stroke_width(1))
                });
                chart.draw_series(dashes).map_err(|e| e.to_string())?;
                if labelled_order(n) {
                    chart
                        .draw_series([Text::new(
                            format!("{n}×"),
                            (f * 1.02, self.y.1 / 1.25),
                            ("sans-serif", 12).into_font().color(&grey),
                        )])
                        .map_err(|e| e.to_string())?;
                }
            }
            for (i, (s, key)) in self.series.iter().zip(&self.keys).enumerate() {
                let pts: Vec<(f64, f64)> = s
                    .spectrum
                    .amplitude
                    .iter()
                    .enumerate()
                    .map(|(k, a)| (s.spectrum.frequency(k), *a))
                    .filter(|(f, _)| *f >= SPECTRA_MIN_HZ && *f <= self.max_hz)
                    .collect();
                // the reference wide and grey beneath, the variants narrow above it
                let style = if i == 0 {
                    key.color.stroke_width(3)
                } else {
                    key.color.mix(0.85).stroke_width(1)
                };
                chart
                    .draw_series(
                        inside(&pts, self.y.0, self.y.1)
                            .into_iter()
                            .map(|w| PathElement::new(w.to_vec(), style)),
                    )
                    .map_err(|e| e.to_string())?;
            }
            Ok(())
        }
    }
    let d = Draw {
        title,
        series,
        keys,
        max_hz,
        y,
        orders,
    };
    both_dyn(stem, &|r| d.go(r), &|r| d.go(r))
}

/// One-third-octave band levels of one configuration, per axis.
pub struct BandSeries {
    pub label: String,
    /// Nominal band centres, Hz.
    pub centres: Vec<f64>,
    /// Wh-weighted band RMS per axis, m/s².
    pub weighted: [Vec<f64>; 3],
    /// Unweighted band RMS per axis, m/s².
    pub unweighted: [Vec<f64>; 3],
}

/// One-third-octave band spectra, one panel per axis: Wh-weighted (solid,
/// with markers) and unweighted (dashed), logarithmic level axis.
pub fn bands(stem: &Path, title: &str, series: &[BandSeries]) -> Result<(), StudyError> {
    let all = series
        .iter()
        .flat_map(|s| s.weighted.iter().chain(s.unweighted.iter()).flatten().copied())
        .filter(|v| *v > 0.0 && v.is_finite());
    let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
    for v in all {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if hi <= 0.0 {
        lo = 1e-3;
        hi = 1.0;
    }
    // three decades below the strongest band are enough to read; a band below is left out
    let y_lo = lo.max(hi * 10f64.powf(-LOG_DECADES)) * 0.7;
    let y_hi = hi * 1.6;
    let color = |i: usize| {
        if i == 0 {
            RGBColor(90, 90, 90)
        } else {
            PALETTE[i % PALETTE.len()]
        }
    };
    let mut keys: Vec<Key> = series
        .iter()
        .enumerate()
        .map(|(i, s)| {
            Key::new(
                format!("{} (Wh)", s.label),
                color(i),
                Mark::Line(if i == 0 { 4 } else { 2 }),
            )
        })
        .collect();
    keys.push(Key::new("dashed: unweighted", BLACK, Mark::Dashed));
    let n_bands = series.iter().map(|s| s.centres.len()).max().unwrap_or(0);
    let centres: Vec<f64> = series
        .iter()
        .max_by_key(|s| s.centres.len())
        .map(|s| s.centres.clone())
        .unwrap_or_default();
    let d = BandsDraw {
        title,
        series,
        keys,
        y: (y_lo, y_hi),
        n: n_bands,
        centres: &centres,
    };
    both_sized(stem, (SIZE.0, 900), &|r| d.go(r), &|r| d.go(r))
}

/// What the band figure draws.
struct BandsDraw<'a> {
    title: &'a str,
    series: &'a [BandSeries],
    keys: Vec<Key>,
    y: (f64, f64),
    n: usize,
    centres: &'a [f64],
}

impl BandsDraw<'_> {
    fn go<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let area = frame(root, self.title, &self.keys)?;
        let panels = area.split_evenly((3, 1));
        for (axis, area) in panels.iter().enumerate() {
            band_panel(self, axis, area)?;
        }
        Ok(())
    }
}

/// One axis' panel of the band figure: the reference first, beneath the
/// variants; a band off the level axis is left out.
fn band_panel<DB: DrawingBackend>(d: &BandsDraw, axis: usize, area: &DrawingArea<DB, Shift>) -> Result<(), String> {
    let mut chart = ChartBuilder::on(area)
        .caption(AXIS_NAMES[axis], ("sans-serif", 15))
        .margin(6)
        .margin_right(30)
        .x_label_area_size(if axis == 2 { 42 } else { 22 })
        .y_label_area_size(70)
        .build_cartesian_2d(-0.5..d.n as f64 - 0.5, (d.y.0..d.y.1).log_scale())
        .map_err(|e| e.to_string())?;
    let centres = d.centres;
    chart
        .configure_mesh()
        .x_labels(d.n)
        .x_label_formatter(&|v| {
            let i = v.round();
            if (v - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < centres.len() && (i as usize).is_multiple_of(2) {
                format!("{}", centres[i as usize])
            } else {
                String::new()
            }
        })
        .y_desc("band RMS (m/s²)")
        .x_desc(if axis == 2 {
            "one-third-octave band, nominal centre (Hz)"
        } else {
            ""
        })
        .label_style(("sans-serif", 12))
        .axis_desc_style(("sans-serif", 13))
        .draw()
        .map_err(|e| e.to_string())?;
    // the reference first, beneath the variants
    for (s, key) in d.series.iter().zip(&d.keys) {
        let color = key.color;
        let width = if let Mark::Line(w) = key.mark { w } else { 2 };
        let at = |v: &[f64]| -> Vec<(f64, f64)> { v.iter().enumerate().map(|(k, v)| (k as f64, *v)).collect() };
        let (w, u) = (at(&s.weighted[axis]), at(&s.unweighted[axis]));
        let shown = |p: &(f64, f64)| p.1.is_finite() && p.1 >= d.y.0 && p.1 <= d.y.1;
        chart
            .draw_series(
                inside(&w, d.y.0, d.y.1)
                    .into_iter()
                    .map(|seg| PathElement::new(seg.to_vec(), color.stroke_width(width))),
            )
            .map_err(|e| e.to_string())?;
        chart
            .draw_series(
                w.iter()
                    .filter(|p| shown(p))
                    .map(|p| Circle::new(*p, 3, color.filled())),
            )
            .map_err(|e| e.to_string())?;
        // dashes joined only where both ends are on the axis
        for seg in inside(&u, d.y.0, d.y.1) {
            chart
                .draw_series(DashedLineSeries::new(seg, 6, 4, color.mix(0.7).stroke_width(1)))
                .map_err(|e| e.to_string())?;
        }
    }
    Ok(())
}

/// One line of a quantity against the time step: its legend label and
/// (dt in s, value) points.
pub struct StepSeries {
    pub label: String,
    pub points: Vec<(f64, f64)>,
}

/// A quantity against the time step on a log₂ step axis, one line with
/// markers per series, and a shaded horizontal band `(low, high, label)`
/// (for example the converged value ± twice the window's statistical error).
pub fn step_convergence(
    stem: &Path,
    title: &str,
    y_desc: &str,
    series: &[StepSeries],
    band: Option<(f64, f64, String)>,
) -> Result<(), StudyError> {
    let log_dt = |dt: f64| (dt / 1e-6).log2();
    let pts: Vec<Vec<(f64, f64)>> = series
        .iter()
        .map(|s| s.points.iter().map(|&(dt, v)| (log_dt(dt), v)).collect())
        .collect();
    let all = pts.iter().flatten();
    let (x_lo, x_hi) = all.clone().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
        (lo.min(p.0), hi.max(p.0))
    });
    let (mut y_lo, mut y_hi) = all.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
        (lo.min(p.1), hi.max(p.1))
    });
    if let Some((lo, hi, _)) = &band {
        (y_lo, y_hi) = (y_lo.min(*lo), y_hi.max(*hi));
    }
    if !(x_lo.is_finite() && y_lo.is_finite()) {
        return Err(plot_err(stem, "no points to draw"));
    }
    let pad = 0.15 * (y_hi - y_lo).max(1e-9 * y_hi.abs().max(1.0));
    let mut keys: Vec<Key> = vec![];
    if let Some((_, _, label)) = &band {
        keys.push(Key::new(label.clone(), RGBColor(200, 200, 200), Mark::Box));
    }
    for (i, s) in series.iter().enumerate() {
        keys.push(Key::new(
            s.label.clone(),
            PALETTE[(i + 1) % PALETTE.len()],
            Mark::Line(3),
        ));
    }
    struct Draw<'a> {
        title: &'a str,
        y_desc: &'a str,
        keys: Vec<Key>,
        pts: Vec<Vec<(f64, f64)>>,
        band: &'a Option<(f64, f64, String)>,
        x: (f64, f64),
        y: (f64, f64),
    }
    impl Draw<'_> {
        fn go<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
            let area = frame(root, self.title, &self.keys)?;
            let mut chart = xy_chart(
                &area,
                self.x.0..self.x.1,
                self.y.0..self.y.1,
                "log₂(dt / 1 µs): 0 = the published 1 µs, −5 = 0.03 µs",
                self.y_desc,
            )?;
            if let Some((lo, hi, _)) = self.band {
                let grey = RGBColor(120, 120, 120);
                chart
                    .draw_series([Rectangle::new(
                        [(self.x.0, *lo), (self.x.1, *hi)],
                        grey.mix(0.2).filled(),
                    )])
                    .map_err(|e| e.to_string())?;
            }
            for (i, pts) in self.pts.iter().enumerate() {
                let color = PALETTE[(i + 1) % PALETTE.len()];
                chart
                    .draw_series(segments(pts, color.stroke_width(2)))
                    .map_err(|e| e.to_string())?;
                chart
                    .draw_series(pts.iter().map(|&p| Circle::new(p, 4, color.filled())))
                    .map_err(|e| e.to_string())?;
            }
            Ok(())
        }
    }
    let d = Draw {
        title,
        y_desc,
        keys,
        pts: pts
            .into_iter()
            .map(|mut p| {
                p.sort_by(|a, b| a.0.total_cmp(&b.0));
                p
            })
            .collect(),
        band: &band,
        x: (x_lo - 0.5, x_hi + 0.5),
        y: (y_lo - pad, y_hi + pad),
    };
    both_dyn(stem, &|r| d.go(r), &|r| d.go(r))
}
