//! Figures with plotters, each written as PNG and SVG: amplitude spectra of
//! the baseline and the best variants per axis (the article's Figs. 16-18),
//! and per-axis reductions by variant. Text is drawn with the DejaVu Sans
//! font shipped in `assets/fonts` and embedded in the binary, so plots render
//! on machines without system fonts.

use super::StudyError;
use crate::metrics::Spectrum;
use plotters::coord::{CoordTranslate, Shift};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::Path;
use std::sync::Once;

static FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");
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
            root.fill(&WHITE).map_err(|e| e.to_string())?;
            let mut chart = ChartBuilder::on(root)
                .caption(self.title, ("sans-serif", 22))
                .margin(12)
                .x_label_area_size(45)
                .y_label_area_size(75)
                .build_cartesian_2d(0.0..self.max_hz, 0.0..self.y_max)
                .map_err(|e| e.to_string())?;
            chart
                .configure_mesh()
                .x_desc("Frequency (Hz)")
                .y_desc("Amplitude (m/s²)")
                .label_style(("sans-serif", 15))
                .axis_desc_style(("sans-serif", 17))
                .draw()
                .map_err(|e| e.to_string())?;
            for (i, s) in self.series.iter().enumerate() {
                let color = PALETTE[i % PALETTE.len()];
                let pts: Vec<(f64, f64)> = s
                    .spectrum
                    .amplitude
                    .iter()
                    .enumerate()
                    .map(|(k, a)| (s.spectrum.frequency(k), *a))
                    .filter(|(f, _)| *f <= self.max_hz)
                    .collect();
                let width = if i == 0 { 2 } else { 1 };
                chart
                    .draw_series(LineSeries::new(pts, color.stroke_width(width)))
                    .map_err(|e| e.to_string())?
                    .label(s.label.clone())
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2)));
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

/// Draws into `stem.png` and `stem.svg`.
#[allow(clippy::type_complexity)]
fn both_dyn(
    stem: &Path,
    png: &dyn Fn(&DrawingArea<BitMapBackend, Shift>) -> Result<(), String>,
    svg: &dyn Fn(&DrawingArea<SVGBackend, Shift>) -> Result<(), String>,
) -> Result<(), StudyError> {
    register_font();
    let png_path = stem.with_extension("png");
    {
        let root = BitMapBackend::new(&png_path, SIZE).into_drawing_area();
        png(&root).map_err(|e| plot_err(&png_path, e))?;
        root.present().map_err(|e| plot_err(&png_path, e))?;
    }
    let svg_path = stem.with_extension("svg");
    {
        let root = SVGBackend::new(&svg_path, SIZE).into_drawing_area();
        svg(&root).map_err(|e| plot_err(&svg_path, e))?;
        root.present().map_err(|e| plot_err(&svg_path, e))?;
    }
    Ok(())
}

/// Grouped bars of the per-axis reductions (%) of each variant.
pub fn reductions(stem: &Path, title: &str, rows: &[(String, [f64; 3])]) -> Result<(), StudyError> {
    let lo = rows.iter().flat_map(|r| r.1).fold(0.0f64, f64::min).min(0.0);
    let hi = rows.iter().flat_map(|r| r.1).fold(0.0f64, f64::max).max(1.0);
    let pad = 0.08 * (hi - lo).max(1.0);
    struct Draw<'a> {
        title: &'a str,
        rows: &'a [(String, [f64; 3])],
        lo: f64,
        hi: f64,
    }
    impl Draw<'_> {
        fn go<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
            root.fill(&WHITE).map_err(|e| e.to_string())?;
            let n = self.rows.len().max(1);
            let mut chart = ChartBuilder::on(root)
                .caption(self.title, ("sans-serif", 22))
                .margin(12)
                .x_label_area_size(210)
                .y_label_area_size(70)
                .build_cartesian_2d(0.0..n as f64, self.lo..self.hi)
                .map_err(|e| e.to_string())?;
            chart
                .configure_mesh()
                .disable_x_mesh()
                .x_labels(0)
                .y_desc("Wh RMS reduction vs baseline (%)")
                .label_style(("sans-serif", 13))
                .axis_desc_style(("sans-serif", 16))
                .draw()
                .map_err(|e| e.to_string())?;
            let names = ["x (transverse)", "y (vertical)", "z (longitudinal)"];
            for axis in 0..3 {
                let color = PALETTE[axis + 1];
                let w = 0.8 / 3.0;
                chart
                    .draw_series(self.rows.iter().enumerate().map(|(i, r)| {
                        let x0 = i as f64 + 0.1 + axis as f64 * w;
                        let v = r.1[axis];
                        Rectangle::new([(x0, 0.0f64.min(v)), (x0 + w * 0.95, 0.0f64.max(v))], color.filled())
                    }))
                    .map_err(|e| e.to_string())?
                    .label(names[axis])
                    .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 15, y + 5)], color.filled()));
            }
            chart
                .draw_series(LineSeries::new(vec![(0.0, 0.0), (n as f64, 0.0)], BLACK))
                .map_err(|e| e.to_string())?;
            // variant names under their groups, turned to read upwards
            let label_style = ("sans-serif", 12)
                .into_font()
                .transform(FontTransform::Rotate270)
                .color(&BLACK)
                .pos(Pos::new(HPos::Right, VPos::Center));
            for (i, r) in self.rows.iter().enumerate() {
                let (px, py) = chart.backend_coord(&(i as f64 + 0.5, self.lo));
                let name = if r.0.chars().count() > 36 {
                    format!("{}…", r.0.chars().take(35).collect::<String>())
                } else {
                    r.0.clone()
                };
                root.draw(&Text::new(name, (px, py + 6), label_style.clone()))
                    .map_err(|e| e.to_string())?;
            }
            draw_legend(&mut chart)
        }
    }
    let d = Draw {
        title,
        rows,
        lo: lo - pad,
        hi: hi + pad,
    };
    both_dyn(stem, &|r| d.go(r), &|r| d.go(r))
}
