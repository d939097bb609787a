//! Figures with plotters, each written as PNG and SVG: amplitude spectra of
//! the baseline and the best variants per axis (the article's Figs. 16-18),
//! and per-axis reductions by variant. Text is drawn with the DejaVu Sans
//! font shipped in `assets/fonts` and embedded in the binary, so plots render
//! on machines without system fonts.

use crate::metrics::{Spectrum, AXIS_NAMES};
use crate::study::StudyError;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::Path;
use std::sync::Once;

static FONT: &[u8] = include_bytes!("../../../assets/fonts/DejaVuSans.ttf");
static REGISTER: Once = Once::new();

fn register_font() {
    REGISTER.call_once(|| {
        for style in [FontStyle::Normal, FontStyle::Bold] {
            plotters::style::register_font("sans-serif", style, FONT)
                .unwrap_or_else(|_| panic!("embedded font is valid"));
        }
    });
}

const PALETTE: [RGBColor; 8] = [
    RGBColor(0, 0, 0),
    RGBColor(214, 39, 40),
    RGBColor(31, 119, 180),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
];

const SIZE: (u32, u32) = (900, 600);

fn plot_err(path: &Path, e: impl std::fmt::Display) -> StudyError {
    StudyError::Write {
        path: path.display().to_string(),
        message: format!("plot: {e}"),
    }
}

/// How a legend entry shows its series.
#[derive(Clone, Copy)]
enum Mark {
    /// A line of the given width.
    Line(u32),
    /// A thin dashed line.
    Dashed,
    /// A filled box (bars, shaded bands).
    Box,
    /// A filled dot (scatter points).
    Dot,
}

/// One legend entry.
struct Key {
    label: String,
    color: RGBColor,
    mark: Mark,
}

impl Key {
    fn new(label: impl Into<String>, color: RGBColor, mark: Mark) -> Self {
        Key {
            label: label.into(),
            color,
            mark,
        }
    }
}

/// Legend text size, px, and the width one of its characters takes at most
/// on average (DejaVu Sans at 13 px), px.
const KEY_FONT: u32 = 13;
const KEY_CHAR_PX: u32 = 7;
/// Longest legend label, characters (the full names are in the report).
const KEY_MAX_CHARS: usize = 44;

/// A label cut to `max` characters with an ellipsis.
fn clipped(label: &str, max: usize) -> String {
    if label.chars().count() <= max {
        label.to_string()
    } else {
        format!("{}…", label.chars().take(max.saturating_sub(1)).collect::<String>())
    }
}

/// Splits `root` into the chart's area (left) and a strip on the right that
/// holds the legend, so that a legend never covers data; returns the chart's
/// area. Without keys the whole area is the chart's.
fn with_legend<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    keys: &[Key],
) -> Result<DrawingArea<DB, Shift>, String> {
    if keys.is_empty() {
        return Ok(root.clone());
    }
    let (w, _) = root.dim_in_pixel();
    let longest = keys
        .iter()
        .map(|k| k.label.chars().count())
        .max()
        .unwrap_or(0)
        .min(KEY_MAX_CHARS) as u32;
    let strip = (longest * KEY_CHAR_PX + 44).min(w * 7 / 20);
    let chars = ((strip.saturating_sub(44)) / KEY_CHAR_PX) as usize;
    let (chart, legend) = root.split_horizontally(w - strip);
    let font = ("sans-serif", KEY_FONT)
        .into_font()
        .color(&BLACK)
        .pos(Pos::new(HPos::Left, VPos::Center));
    for (i, k) in keys.iter().enumerate() {
        let (x, y) = (6, 56 + 20 * i as i32);
        let c = k.color;
        match k.mark {
            Mark::Line(width) => legend.draw(&PathElement::new(vec![(x, y), (x + 24, y)], c.stroke_width(width))),
            Mark::Dashed => legend
                .draw(&PathElement::new(vec![(x, y), (x + 8, y)], c.stroke_width(1)))
                .and_then(|_| legend.draw(&PathElement::new(vec![(x + 14, y), (x + 24, y)], c.stroke_width(1)))),
            Mark::Box => legend.draw(&Rectangle::new([(x + 4, y - 6), (x + 20, y + 6)], c.filled())),
            Mark::Dot => legend.draw(&Circle::new((x + 12, y), 5, c.filled())),
        }
        .map_err(|e| e.to_string())?;
        legend
            .draw(&Text::new(clipped(&k.label, chars), (x + 32, y), font.clone()))
            .map_err(|e| e.to_string())?;
    }
    Ok(chart)
}

/// A polyline as separate two-point segments. A thick polyline joins its
/// segments with mitres, and at the needle-sharp turns of a line spectrum a
/// mitre reaches far beyond the curve (the stray vertical strokes below the
/// axis); separate segments have no joins.
fn segments(pts: &[(f64, f64)], style: ShapeStyle) -> impl Iterator<Item = PathElement<(f64, f64)>> + '_ {
    pts.windows(2).map(move |w| PathElement::new(vec![w[0], w[1]], style))
}

/// A white canvas titled `title`, with the legend strip of `keys` on the
/// right: returns the area the chart goes in.
fn frame<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    keys: &[Key],
) -> Result<DrawingArea<DB, Shift>, String> {
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let titled = root.titled(title, ("sans-serif", 22)).map_err(|e| e.to_string())?;
    with_legend(&titled, keys)
}

/// A linear x/y chart on `area` with its labelled mesh.
#[allow(clippy::type_complexity)]
fn xy_chart<'a, DB: DrawingBackend + 'a>(
    area: &'a DrawingArea<DB, Shift>,
    x: std::ops::Range<f64>,
    y: std::ops::Range<f64>,
    x_desc: &str,
    y_desc: &str,
) -> Result<
    ChartContext<'a, DB, Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>>,
    String,
> {
    let mut chart = ChartBuilder::on(area)
        .margin(12)
        .margin_right(24)
        .x_label_area_size(45)
        .y_label_area_size(75)
        .build_cartesian_2d(x, y)
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 17))
        .draw()
        .map_err(|e| e.to_string())?;
    Ok(chart)
}

/// The points of `pts` that lie inside `lo..=hi` joined where two in a row
/// do: a value outside the axis is left out, never drawn at its edge.
fn inside(pts: &[(f64, f64)], lo: f64, hi: f64) -> Vec<[(f64, f64); 2]> {
    let ok = |p: &(f64, f64)| p.1.is_finite() && p.1 >= lo && p.1 <= hi;
    pts.windows(2)
        .filter(|w| ok(&w[0]) && ok(&w[1]))
        .map(|w| [w[0], w[1]])
        .collect()
}

/// Decades a logarithmic amplitude axis shows below its largest value.
const LOG_DECADES: f64 = 3.0;

/// A spectrum to overlay, with its legend label.
pub struct Series<'a> {
    pub label: String,
    pub spectrum: &'a Spectrum,
}

/// Amplitude spectra up to `max_hz` overlaid, for one axis, on a
/// logarithmic amplitude axis ([`LOG_DECADES`] decades below the largest
/// line): the reference (first) drawn first, beneath the variants, so no
/// variant hides under it; values below the axis are left out.
pub fn spectra(stem: &Path, title: &str, series: &[Series], max_hz: f64) -> Result<(), StudyError> {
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
    struct Draw<'a> {
        title: &'a str,
        series: &'a [Series<'a>],
        keys: Vec<Key>,
        max_hz: f64,
        y: (f64, f64),
    }
    impl Draw<'_> {
        fn go<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
            let area = frame(root, self.title, &self.keys)?;
            let mut chart = ChartBuilder::on(&area)
                .margin(12)
                .margin_right(24)
                .x_label_area_size(45)
                .y_label_area_size(75)
                .build_cartesian_2d(0.0..self.max_hz, (self.y.0..self.y.1).log_scale())
                .map_err(|e| e.to_string())?;
            chart
                .configure_mesh()
                .x_desc("Frequency (Hz)")
                .y_desc("Wh-weighted amplitude (m/s², log)")
                .label_style(("sans-serif", 15))
                .axis_desc_style(("sans-serif", 17))
                .draw()
                .map_err(|e| e.to_string())?;
            for (i, (s, key)) in self.series.iter().zip(&self.keys).enumerate() {
                let pts: Vec<(f64, f64)> = s
                    .spectrum
                    .amplitude
                    .iter()
                    .enumerate()
                    .map(|(k, a)| (s.spectrum.frequency(k), *a))
                    .filter(|(f, _)| *f <= self.max_hz)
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
    };
    both_dyn(stem, &|r| d.go(r), &|r| d.go(r))
}

/// Draws into `stem.png` and `stem.svg` at the default size.
#[allow(clippy::type_complexity)]
fn both_dyn(
    stem: &Path,
    png: &dyn Fn(&DrawingArea<BitMapBackend, Shift>) -> Result<(), String>,
    svg: &dyn Fn(&DrawingArea<SVGBackend, Shift>) -> Result<(), String>,
) -> Result<(), StudyError> {
    both_sized(stem, SIZE, png, svg)
}

/// Draws into `stem.png` and `stem.svg` at `size` pixels.
#[allow(clippy::type_complexity)]
fn both_sized(
    stem: &Path,
    size: (u32, u32),
    png: &dyn Fn(&DrawingArea<BitMapBackend, Shift>) -> Result<(), String>,
    svg: &dyn Fn(&DrawingArea<SVGBackend, Shift>) -> Result<(), String>,
) -> Result<(), StudyError> {
    register_font();
    // the extension appended (a form's stem `bands.<form>` has a dot of its own)
    let with = |ext: &str| {
        let mut p = stem.as_os_str().to_owned();
        p.push(format!(".{ext}"));
        std::path::PathBuf::from(p)
    };
    let png_path = with("png");
    {
        let root = BitMapBackend::new(&png_path, size).into_drawing_area();
        png(&root).map_err(|e| plot_err(&png_path, e))?;
        root.present().map_err(|e| plot_err(&png_path, e))?;
    }
    let svg_path = with("svg");
    {
        let root = SVGBackend::new(&svg_path, size).into_drawing_area();
        svg(&root).map_err(|e| plot_err(&svg_path, e))?;
        root.present().map_err(|e| plot_err(&svg_path, e))?;
    }
    Ok(())
}

/// Grouped bars of the per-axis change (%) of the Wh RMS of each variant
/// against the baseline: below zero is less vibration.
pub fn changes(stem: &Path, title: &str, rows: &[(String, [f64; 3])]) -> Result<(), StudyError> {
    let labels: Vec<String> = rows.iter().map(|r| r.0.clone()).collect();
    let series: Vec<IndexSeries> = (0..3)
        .map(|k| (AXIS_NAMES[k].to_string(), rows.iter().map(|r| (r.1[k], None)).collect()))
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
    struct Draw<'a> {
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
    impl Draw<'_> {
        fn go<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
            let area = frame(root, self.title, &self.keys)?;
            let n = self.labels.len().max(1);
            let mut chart = ChartBuilder::on(&area)
                .margin(12)
                .x_label_area_size(self.label_area)
                .y_label_area_size(70)
                .build_cartesian_2d(0.0..n as f64, self.lo..self.hi)
                .map_err(|e| e.to_string())?;
            chart
                .configure_mesh()
                .disable_x_mesh()
                .x_labels(0)
                .y_desc(self.y_desc)
                .label_style(("sans-serif", 13))
                .axis_desc_style(("sans-serif", 15))
                .draw()
                .map_err(|e| e.to_string())?;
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
    let d = Draw {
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

/// A point of the vibration-against-tightening scatter.
pub struct TradeOff {
    pub label: String,
    /// a_hv reduction against the reference, %.
    pub reduction_pct: f64,
    /// Tightening ratio against the reference, -.
    pub tightening_ratio: f64,
    /// On the Pareto front.
    pub front: bool,
}

/// a_hv reduction (x) against tightening ratio (y), every point labelled,
/// the front joined in order of reduction, the reference at (0, 1) marked
/// by the cross of its lines.
pub fn pareto(stem: &Path, title: &str, metric: &str, points: &[TradeOff]) -> Result<(), StudyError> {
    let span = |v: &mut dyn Iterator<Item = f64>, must: (f64, f64)| {
        let (lo, hi) = v.fold(must, |(lo, hi), x| (lo.min(x), hi.max(x)));
        let pad = 0.1 * (hi - lo).max(1e-3);
        (lo - pad, hi + pad)
    };
    let x = span(&mut points.iter().map(|p| p.reduction_pct), (0.0, 0.0));
    // room on the right for the labels written beside the points
    let x = (x.0, x.1 + 0.3 * (x.1 - x.0));
    let y = span(&mut points.iter().map(|p| p.tightening_ratio), (1.0, 1.0));
    let mut front: Vec<(f64, f64)> = points
        .iter()
        .filter(|p| p.front)
        .map(|p| (p.reduction_pct, p.tightening_ratio))
        .collect();
    front.sort_by(|a, b| a.0.total_cmp(&b.0));
    let keys = vec![
        Key::new("Pareto front (beyond the error bar)", PALETTE[1], Mark::Dot),
        Key::new("other variants", PALETTE[2], Mark::Dot),
    ];
    struct Draw<'a> {
        title: &'a str,
        metric: &'a str,
        points: &'a [TradeOff],
        front: Vec<(f64, f64)>,
        keys: Vec<Key>,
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
                "a_hv reduction against the reference (%)",
                &format!("tightening ratio ({})", self.metric),
            )?;
            let grey = RGBColor(150, 150, 150);
            chart
                .draw_series([
                    PathElement::new(vec![(0.0, self.y.0), (0.0, self.y.1)], grey.stroke_width(1)),
                    PathElement::new(vec![(self.x.0, 1.0), (self.x.1, 1.0)], grey.stroke_width(1)),
                ])
                .map_err(|e| e.to_string())?;
            chart
                .draw_series(segments(&self.front, PALETTE[1].stroke_width(2)))
                .map_err(|e| e.to_string())?;
            for p in self.points {
                let color = if p.front { PALETTE[1] } else { PALETTE[2] };
                let at = (p.reduction_pct, p.tightening_ratio);
                chart
                    .draw_series([Circle::new(at, 5, color.filled())])
                    .map_err(|e| e.to_string())?;
                chart
                    .draw_series([plotters::element::Text::new(
                        clipped(&p.label, 28),
                        at,
                        ("sans-serif", 12)
                            .into_font()
                            .color(&BLACK)
                            .pos(Pos::new(HPos::Left, VPos::Bottom)),
                    )])
                    .map_err(|e| e.to_string())?;
            }
            Ok(())
        }
    }
    let d = Draw {
        title,
        metric,
        points,
        front,
        keys,
        x,
        y,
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

/// Points of one x/y figure: each point, and whether it is marked (drawn
/// filled in the first colour) or not (in the second).
pub struct Marked {
    pub x: f64,
    pub y: f64,
    pub marked: bool,
}

/// An x/y figure: the points (joined in order when `joined`), a vertical
/// line at `limit` (a constraint's limit) when given, a legend beside it.
#[allow(clippy::too_many_arguments)]
pub fn xy_points(
    stem: &Path,
    title: &str,
    x_desc: &str,
    y_desc: &str,
    points: &[Marked],
    joined: bool,
    limit: Option<f64>,
    keys: (&str, &str),
) -> Result<(), StudyError> {
    let finite: Vec<&Marked> = points.iter().filter(|p| p.x.is_finite() && p.y.is_finite()).collect();
    if finite.is_empty() {
        return Err(plot_err(stem, "no points to draw"));
    }
    let span = |v: &mut dyn Iterator<Item = f64>| {
        let (lo, hi) = v.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| (lo.min(x), hi.max(x)));
        let pad = 0.08 * (hi - lo).max(1e-9 * hi.abs().max(1.0));
        (lo - pad, hi + pad)
    };
    let x = span(&mut finite.iter().map(|p| p.x).chain(limit));
    let y = span(&mut finite.iter().map(|p| p.y));
    // an empty label: no key for that kind of point
    let legend: Vec<Key> = [(keys.0, PALETTE[1]), (keys.1, PALETTE[2])]
        .into_iter()
        .filter(|(l, _)| !l.is_empty())
        .map(|(l, c)| Key::new(l, c, Mark::Dot))
        .collect();
    let pts: Vec<(f64, f64, bool)> = finite.iter().map(|p| (p.x, p.y, p.marked)).collect();
    struct Draw<'a> {
        title: &'a str,
        x_desc: &'a str,
        y_desc: &'a str,
        pts: Vec<(f64, f64, bool)>,
        joined: bool,
        limit: Option<f64>,
        keys: Vec<Key>,
        x: (f64, f64),
        y: (f64, f64),
    }
    impl Draw<'_> {
        fn go<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
            let area = frame(root, self.title, &self.keys)?;
            let mut chart = xy_chart(&area, self.x.0..self.x.1, self.y.0..self.y.1, self.x_desc, self.y_desc)?;
            if let Some(l) = self.limit {
                chart
                    .draw_series([PathElement::new(
                        vec![(l, self.y.0), (l, self.y.1)],
                        BLACK.stroke_width(1),
                    )])
                    .map_err(|e| e.to_string())?;
            }
            if self.joined {
                let line: Vec<(f64, f64)> = self.pts.iter().map(|p| (p.0, p.1)).collect();
                chart
                    .draw_series(segments(&line, PALETTE[1].stroke_width(2)))
                    .map_err(|e| e.to_string())?;
            }
            chart
                .draw_series(
                    self.pts
                        .iter()
                        .map(|&(x, y, m)| Circle::new((x, y), 4, if m { PALETTE[1] } else { PALETTE[2] }.filled())),
                )
                .map_err(|e| e.to_string())?;
            Ok(())
        }
    }
    let d = Draw {
        title,
        x_desc,
        y_desc,
        pts,
        joined,
        limit,
        keys: legend,
        x,
        y,
    };
    both_dyn(stem, &|r| d.go(r), &|r| d.go(r))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_value_outside_the_axis_is_left_out_not_drawn_at_its_edge() {
        let pts = [
            (0.0, 1.0),
            (1.0, 2.0),
            (2.0, 1e-9),
            (3.0, 3.0),
            (4.0, 4.0),
            (5.0, f64::NAN),
            (6.0, 50.0),
        ];
        let segs = inside(&pts, 0.5, 10.0);
        // only the pairs with both ends on the axis: 0-1 and 3-4
        assert_eq!(segs, vec![[(0.0, 1.0), (1.0, 2.0)], [(3.0, 3.0), (4.0, 4.0)]]);
    }

    #[test]
    fn a_legend_label_is_cut_with_an_ellipsis() {
        assert_eq!(clipped("short", 10), "short");
        assert_eq!(clipped("carrier-isolator[isolator_hz=40]", 10), "carrier-i…");
        assert_eq!(clipped("carrier-isolator[isolator_hz=40]", 10).chars().count(), 10);
    }

    #[test]
    fn legends_sit_beside_the_data_and_every_figure_is_written() {
        let dir = std::env::temp_dir().join(format!("mitigate-plots-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let spectrum = Spectrum {
            df: 1.0,
            amplitude: (0..300).map(|k| 1.0 / (1.0 + k as f64)).collect(),
        };
        let series = [
            Series {
                label: "baseline".into(),
                spectrum: &spectrum,
            },
            Series {
                label: "a-concept-with-a-long-name[parameter=1]".into(),
                spectrum: &spectrum,
            },
        ];
        let stem = dir.join("spectra_z.form-a");
        spectra(&stem, "t", &series, 250.0).unwrap();
        for ext in ["png", "svg"] {
            let f = dir.join(format!("spectra_z.form-a.{ext}"));
            assert!(std::fs::metadata(&f).unwrap().len() > 1000, "{f:?}");
        }
        // the legend's text lies right of the plot area: every legend label's x beyond the last tick label's
        let svg = std::fs::read_to_string(dir.join("spectra_z.form-a.svg")).unwrap();
        let x_of = |label: &str| -> f64 {
            let needle = format!(">\n{label}\n");
            let at = svg.find(&needle).unwrap_or_else(|| panic!("{label} not in the svg"));
            let tag = &svg[svg[..at].rfind("<text").unwrap()..at];
            let x = tag.split("x=\"").nth(1).unwrap();
            x[..x.find('"').unwrap()].parse().unwrap()
        };
        // the rightmost tick label sits at the plot area's right edge
        assert!(x_of("baseline") > x_of("250.0"), "{svg}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
