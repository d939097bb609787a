//! Grouped bar figures: per-axis Wh RMS changes by variant, a_hv changes by
//! variant and form, validation errors by operator and axis, and
//! sensitivity indices by parameter, each bar with its whisker where it has
//! an interval.

use super::{both_sized, frame, group_chart, Key, Mark, PALETTE, SIZE};
use crate::metrics::AXIS_NAMES;
use crate::study::StudyError;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::Path;

/// One variant's per-axis changes (%), each with its 95 % error bar
/// (percentage points) where the study estimates one.
pub type AxisChanges = (String, [(f64, Option<f64>); 3]);

/// Grouped bars of the per-axis change (%) of the Wh RMS of each variant
/// against the baseline, each with its error bar as a whisker: below zero
/// is less vibration.
pub fn changes(stem: &Path, title: &str, rows: &[AxisChanges]) -> Result<(), StudyError> {
    let labels: Vec<String> = rows.iter().map(|r| r.0.clone()).collect();
    let series: Vec<IndexSeries> = (0..3)
        .map(|k| {
            let bars = rows
                .iter()
                .map(|r| {
                    let (v, e) = r.1[k];
                    (v, e.map(|e| (v - e, v + e)))
                })
                .collect();
            (AXIS_NAMES[k].to_string(), bars)
        })
        .collect();
    grouped_bars(
        stem,
        title,
        "Wh RMS change vs reference (%), below 0 = less vibration",
        &labels,
        &series,
    )
}

/// Grouped bars of the a_hv change (%) of each variant (group) in each
/// form (bar), each with its error bar as a whisker.
pub fn form_changes(stem: &Path, title: &str, variants: &[String], forms: &[IndexSeries]) -> Result<(), StudyError> {
    grouped_bars(
        stem,
        title,
        "a_hv change vs reference (%), below 0 = less vibration",
        variants,
        forms,
    )
}

/// Grouped bars of the comparison error E (g) of each operator of each
/// form (group), one bar per axis, whiskers E ± 2·u_val.
pub fn validation_errors(stem: &Path, title: &str, labels: &[String], axes: &[IndexSeries]) -> Result<(), StudyError> {
    grouped_bars(
        stem,
        title,
        "E = model − measured (g), whiskers ± 2·u_val",
        labels,
        axes,
    )
}

/// One output's bars: its name and, per parameter, the index with its interval.
pub type IndexSeries = (String, Vec<(f64, Option<(f64, f64)>)>);

/// Bars of one index per parameter, one bar per output, each with its
/// confidence interval as a whisker.
pub fn sensitivity(
    stem: &Path,
    title: &str,
    index: &str,
    parameters: &[String],
    series: &[IndexSeries],
) -> Result<(), StudyError> {
    grouped_bars(stem, title, index, parameters, series)
}

/// Grouped bars: one group per label (its name drawn in full below it,
/// turned to read upwards), one bar per series with its interval as a
/// whisker where it has one, a zero line, and headroom for the legend.
fn grouped_bars(
    stem: &Path,
    title: &str,
    y_desc: &str,
    labels: &[String],
    series: &[IndexSeries],
) -> Result<(), StudyError> {
    let ends = |v: &(f64, Option<(f64, f64)>)| match v.1 {
        Some((l, h)) => [v.0.min(l), v.0.max(h)],
        None => [v.0, v.0],
    };
    let all = || {
        series
            .iter()
            .flat_map(|s| s.1.iter().flat_map(ends))
            .filter(|x| x.is_finite())
    };
    let lo = all().fold(0.0f64, f64::min);
    let hi = all().fold(0.0f64, f64::max);
    let span = (hi - lo).max(1e-9);
    let pad = 0.08 * span;
    let (lo, hi) = (lo - pad, hi + pad);
    // room for the longest name, drawn in full
    let longest = labels.iter().map(|r| r.chars().count()).max().unwrap_or(0);
    let label_font = if longest > 40 { 10 } else { 12 };
    let label_area = (longest as f64 * label_font as f64 * 0.5) as u32 + 20;
    let size = (SIZE.0, SIZE.1 + label_area.saturating_sub(200));
    let bar_color = |s: usize| PALETTE[(s + 1) % PALETTE.len()];
    let keys: Vec<Key> = series
        .iter()
        .enumerate()
        .map(|(s, (name, _))| Key::new(name.clone(), bar_color(s), Mark::Box))
        .collect();
    let d = BarsDraw {
        title,
        y_desc,
        labels,
        series,
        keys,
        lo,
        hi,
        label_area,
        label_font,
    };
    both_sized(stem, size, &|r| d.go(r), &|r| d.go(r))
}

/// What the grouped bars figure draws: its texts, groups and bars, the
/// value axis and the room for the group names.
struct BarsDraw<'a> {
    title: &'a str,
    y_desc: &'a str,
    labels: &'a [String],
    series: &'a [IndexSeries],
    keys: Vec<Key>,
    lo: f64,
    hi: f64,
    label_area: u32,
    label_font: u32,
}
impl BarsDraw<'_> {
    /// Draws the figure on `root`.
    fn go<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let area = frame(root, self.title, &self.keys)?;
        let n = self.labels.len().max(1);
        let mut chart = group_chart(&area, n, self.label_area, self.lo, self.hi, self.y_desc)?;
        let w = 0.8 / self.series.len().max(1) as f64;
        for (s, ((_, vals), key)) in self.series.iter().zip(&self.keys).enumerate() {
            let color = key.color;
            let x0 = |i: usize| i as f64 + 0.1 + s as f64 * w;
            chart
                .draw_series(
                    vals.iter()
                        .enumerate()
                        .filter(|(_, v)| v.0.is_finite())
                        .map(|(i, (v, _))| {
                            Rectangle::new(
                                [(x0(i), 0.0f64.min(*v)), (x0(i) + w * 0.95, 0.0f64.max(*v))],
                                color.filled(),
                            )
                        }),
                )
                .map_err(|e| e.to_string())?;
            chart
                .draw_series(vals.iter().enumerate().filter_map(|(i, (_, ci))| {
                    let xc = x0(i) + w * 0.475;
                    ci.map(|(a, b)| PathElement::new(vec![(xc, a), (xc, b)], BLACK.stroke_width(1)))
                }))
                .map_err(|e| e.to_string())?;
        }
        chart
            .draw_series(LineSeries::new(vec![(0.0, 0.0), (n as f64, 0.0)], BLACK))
            .map_err(|e| e.to_string())?;
        // names in full under their groups, turned to read upwards
        let label_style = ("sans-serif", self.label_font)
            .into_font()
            .transform(FontTransform::Rotate270)
            .color(&BLACK)
            .pos(Pos::new(HPos::Right, VPos::Center));
        for (i, r) in self.labels.iter().enumerate() {
            let (px, py) = chart.backend_coord(&(i as f64 + 0.5, self.lo));
            root.draw(&Text::new(r.clone(), (px, py + 6), label_style.clone()))
                .map_err(|e| e.to_string())?;
        }
        Ok(())
    }
}
