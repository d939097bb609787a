//! Figures with plotters, each written as PNG and SVG: amplitude spectra of
//! the baseline and the best variants per axis (the article's Figs. 16-18),
//! and per-axis reductions by variant. Text is drawn with the DejaVu Sans
//! font shipped in `assets/fonts` and embedded in the binary, so plots render
//! on machines without system fonts.

use crate::metrics::{Spectrum, AXIS_NAMES};
use crate::study::StudyError;
use plotters::coord::{CoordTranslate, Shift};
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

/// The legend box of a chart, upper right.
fn draw_legend<'a, DB: DrawingBackend + 'a, CT: CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
) -> Result<(), String> {
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(|e| e.to_string())
}

/// A polyline as separate two-point segments. A thick polyline joins its
/// segments with mitres, and at the needle-sharp turns of a line spectrum a
/// mitre reaches far beyond the curve (the stray vertical strokes below the
/// axis); separate segments have no joins.
fn segments(pts: &[(f64, f64)], style: ShapeStyle) -> impl Iterator<Item = PathElement<(f64, f64)>> + '_ {
    pts.windows(2).map(move |w| PathElement::new(vec![w[0], w[1]], style))
}

/// A white canvas with a titled linear x/y chart and its labelled mesh.
#[allow(clippy::type_complexity)]
fn xy_chart<'a, DB: DrawingBackend + 'a>(
    root: &'a DrawingArea<DB, Shift>,
    title: &str,
    x: std::ops::Range<f64>,
    y: std::ops::Range<f64>,
    x_desc: &str,
    y_desc: &str,
) -> Result<
    ChartContext<'a, DB, Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>>,
    String,
> {
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let mut chart = ChartBuilder::on(root)
        .caption(title, ("sans-serif", 22))
        .margin(12)
        .margin_right(40)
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

/// A spectrum to overlay, with its legend label.
pub struct Series<'a> {
    pub label: String,
    pub spectrum: &'a Spectrum,
}

/// Amplitude spectra up to `max_hz` overlaid, for one axis.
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
        .fold(0.0f64, f64::max)
        .max(1e-12)
        * 1.08;
    struct Draw<'a> {
        title: &'a str,
        series: &'a [Series<'a>],
        max_hz: f64,
        y_max: f64,
    }
    impl Draw<'_> {
        fn go<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
            let mut chart = xy_chart(
                root,
                self.title,
                0.0..self.max_hz,
                0.0..self.y_max,
                "Frequency (Hz)",
                "Wh-weighted amplitude (m/s²)",
            )?;
            for (i, s) in self.series.iter().enumerate().rev() {
                let color = PALETTE[i % PALETTE.len()];
                let pts: Vec<(f64, f64)> = s
                    .spectrum
                    .amplitude
                    .iter()
                    .enumerate()
                    .map(|(k, a)| (s.spectrum.frequency(k), *a))
                    .filter(|(f, _)| *f <= self.max_hz)
                    .collect();
                // drawn last first: the variants wide and translucent, the
                // reference (first) on top, narrow and opaque, so that a line
                // hidden under another still shows at its edges
                let style = if i == 0 {
                    color.stroke_width(2)
                } else {
                    color.mix(0.65).stroke_width(4)
                };
                chart
                    .draw_series(segments(&pts, style))
                    .map_err(|e| e.to_string())?
                    .label(s.label.clone())
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(3)));
            }
            draw_legend(&mut chart)
        }
    }
    let d = Draw {
        title,
        series,
        max_hz,
        y_max,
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
    let png_path = stem.with_extension("png");
    {
        let root = BitMapBackend::new(&png_path, size).into_drawing_area();
        png(&root).map_err(|e| plot_err(&png_path, e))?;
        root.present().map_err(|e| plot_err(&png_path, e))?;
    }
    let svg_path = stem.with_extension("svg");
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
    // headroom for the legend above the tallest bar
    let (lo, hi) = (lo - pad, hi + 0.25 * span + pad);
    // room for the longest name, drawn in full
    let longest = labels.iter().map(|r| r.chars().count()).max().unwrap_or(0);
    let label_font = if longest > 40 { 10 } else { 12 };
    let label_area = (longest as f64 * label_font as f64 * 0.5) as u32 + 20;
    let size = (SIZE.0, SIZE.1 + label_area.saturating_sub(200));
    struct Draw<'a> {
        title: &'a str,
        y_desc: &'a str,
        labels: &'a [String],
        series: &'a [IndexSeries],
        lo: f64,
        hi: f64,
        label_area: u32,
        label_font: u32,
    }
    impl Draw<'_> {
        fn go<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
            root.fill(&WHITE).map_err(|e| e.to_string())?;
            let n = self.labels.len().max(1);
            let mut chart = ChartBuilder::on(root)
                .caption(self.title, ("sans-serif", 22))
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
            for (s, (name, vals)) in self.series.iter().enumerate() {
                let color = PALETTE[(s + 1) % PALETTE.len()];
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
                    .map_err(|e| e.to_string())?
                    .label(name.clone())
                    .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 15, y + 5)], color.filled()));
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
            draw_legend(&mut chart)
        }
    }
    let d = Draw {
        title,
        y_desc,
        labels,
        series,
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
    let y = span(&mut points.iter().map(|p| p.tightening_ratio), (1.0, 1.0));
    let mut front: Vec<(f64, f64)> = points
        .iter()
        .filter(|p| p.front)
        .map(|p| (p.reduction_pct, p.tightening_ratio))
        .collect();
    front.sort_by(|a, b| a.0.total_cmp(&b.0));
    struct Draw<'a> {
        title: &'a str,
        metric: &'a str,
        points: &'a [TradeOff],
        front: Vec<(f64, f64)>,
        x: (f64, f64),
        y: (f64, f64),
    }
    impl Draw<'_> {
        fn go<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
            let mut chart = xy_chart(
                root,
                self.title,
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
                .map_err(|e| e.to_string())?
                .label("Pareto front")
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], PALETTE[1].stroke_width(3)));
            for p in self.points {
                let color = if p.front { PALETTE[1] } else { PALETTE[2] };
                let at = (p.reduction_pct, p.tightening_ratio);
                chart
                    .draw_series([Circle::new(at, 5, color.filled())])
                    .map_err(|e| e.to_string())?;
                chart
                    .draw_series([plotters::element::Text::new(
                        p.label.clone(),
                        at,
                        ("sans-serif", 12)
                            .into_font()
                            .color(&BLACK)
                            .pos(Pos::new(HPos::Left, VPos::Bottom)),
                    )])
                    .map_err(|e| e.to_string())?;
            }
            draw_legend(&mut chart)
        }
    }
    let d = Draw {
        title,
        metric,
        points,
        front,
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
    // three decades below the strongest band are enough to read
    let y_lo = lo.max(hi * 1e-3) * 0.7;
    // headroom above the strongest band for the legend
    let y_hi = hi * 20.0;
    let n_bands = series.iter().map(|s| s.centres.len()).max().unwrap_or(0);
    let centres: Vec<f64> = series
        .iter()
        .max_by_key(|s| s.centres.len())
        .map(|s| s.centres.clone())
        .unwrap_or_default();
    struct Draw<'a> {
        title: &'a str,
        series: &'a [BandSeries],
        y: (f64, f64),
        n: usize,
        centres: &'a [f64],
    }
    impl Draw<'_> {
        fn go<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
            root.fill(&WHITE).map_err(|e| e.to_string())?;
            let root = root.titled(self.title, ("sans-serif", 22)).map_err(|e| e.to_string())?;
            let panels = root.split_evenly((3, 1));
            for (axis, area) in panels.iter().enumerate() {
                let mut chart = ChartBuilder::on(area)
                    .caption(AXIS_NAMES[axis], ("sans-serif", 15))
                    .margin(6)
                    .margin_right(30)
                    .x_label_area_size(if axis == 2 { 42 } else { 22 })
                    .y_label_area_size(70)
                    .build_cartesian_2d(-0.5..self.n as f64 - 0.5, (self.y.0..self.y.1).log_scale())
                    .map_err(|e| e.to_string())?;
                let centres = self.centres;
                chart
                    .configure_mesh()
                    .x_labels(self.n)
                    .x_label_formatter(&|v| {
                        let i = v.round();
                        if (v - i).abs() < 1e-6
                            && i >= 0.0
                            && (i as usize) < centres.len()
                            && (i as usize).is_multiple_of(2)
                        {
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
                for (i, s) in self.series.iter().enumerate() {
                    let color = PALETTE[i % PALETTE.len()];
                    let clip = |v: f64| v.max(self.y.0);
                    let w: Vec<(f64, f64)> = s.weighted[axis]
                        .iter()
                        .enumerate()
                        .map(|(k, v)| (k as f64, clip(*v)))
                        .collect();
                    let u: Vec<(f64, f64)> = s.unweighted[axis]
                        .iter()
                        .enumerate()
                        .map(|(k, v)| (k as f64, clip(*v)))
                        .collect();
                    let width = if i == 0 { 3 } else { 2 };
                    let series = chart
                        .draw_series(segments(&w, color.stroke_width(width)))
                        .map_err(|e| e.to_string())?;
                    if axis == 0 {
                        series
                            .label(format!("{} (Wh)", s.label))
                            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(3)));
                    }
                    chart
                        .draw_series(w.iter().map(|p| Circle::new(*p, 3, color.filled())))
                        .map_err(|e| e.to_string())?;
                    let dashed = chart
                        .draw_series(DashedLineSeries::new(u, 6, 4, color.mix(0.7).stroke_width(1)))
                        .map_err(|e| e.to_string())?;
                    if axis == 0 && i == 0 {
                        dashed
                            .label("dashed: unweighted")
                            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(1)));
                    }
                }
                if axis == 0 {
                    draw_legend(&mut chart)?;
                }
            }
            Ok(())
        }
    }
    let d = Draw {
        title,
        series,
        y: (y_lo, y_hi),
        n: n_bands,
        centres: &centres,
    };
    both_sized(stem, (SIZE.0, 900), &|r| d.go(r), &|r| d.go(r))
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
    struct Draw<'a> {
        title: &'a str,
        y_desc: &'a str,
        labels: Vec<&'a str>,
        pts: Vec<Vec<(f64, f64)>>,
        band: &'a Option<(f64, f64, String)>,
        x: (f64, f64),
        y: (f64, f64),
    }
    impl Draw<'_> {
        fn go<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
            let mut chart = xy_chart(
                root,
                self.title,
                self.x.0..self.x.1,
                self.y.0..self.y.1,
                "log₂(dt / 1 µs): 0 = the published 1 µs, −5 = 0.03 µs",
                self.y_desc,
            )?;
            if let Some((lo, hi, label)) = self.band {
                let grey = RGBColor(120, 120, 120);
                chart
                    .draw_series([Rectangle::new(
                        [(self.x.0, *lo), (self.x.1, *hi)],
                        grey.mix(0.2).filled(),
                    )])
                    .map_err(|e| e.to_string())?
                    .label(label.clone())
                    .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 20, y + 5)], grey.mix(0.3).filled()));
            }
            for (i, (label, pts)) in self.labels.iter().zip(&self.pts).enumerate() {
                let color = PALETTE[(i + 1) % PALETTE.len()];
                chart
                    .draw_series(segments(pts, color.stroke_width(2)))
                    .map_err(|e| e.to_string())?
                    .label(label.to_string())
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(3)));
                chart
                    .draw_series(pts.iter().map(|&p| Circle::new(p, 4, color.filled())))
                    .map_err(|e| e.to_string())?;
            }
            draw_legend(&mut chart)
        }
    }
    let d = Draw {
        title,
        y_desc,
        labels: series.iter().map(|s| s.label.as_str()).collect(),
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
