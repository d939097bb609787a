//! Figures with plotters, each written as PNG and SVG: amplitude spectra of
//! the baseline and the best variants per axis (the article's Figs. 16-18),
//! band spectra and convergence lines ([`lines`]), grouped bars of changes,
//! errors and indices ([`bars`]), scatter figures ([`scatter`]), stacked
//! contributions ([`stacked`]) and the design map ([`map`]). This
//! module holds what they share: the embedded font, the palette, the legend
//! strip, the frame and the PNG/SVG writer. Text is drawn with the DejaVu
//! Sans font shipped in `assets/fonts` and embedded in the binary, so plots
//! render on machines without system fonts.

use crate::study::StudyError;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::Path;
use std::sync::Once;

pub mod bars;
pub mod lines;
pub mod map;
pub mod scatter;
pub mod stacked;

pub use bars::{changes, form_changes, sensitivity, validation_errors, AxisChanges, IndexSeries};
pub use lines::{bands, spectra, step_convergence, BandSeries, Series, StepSeries, SPECTRA_MIN_HZ};
pub use map::{design_map, MapGrid, MapMark};
pub use scatter::{pareto, xy_points, Marked, TradeOff};
pub use stacked::{stacked, Stacks};

static FONT: &[u8] = include_bytes!("../../../../assets/fonts/DejaVuSans.ttf");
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
/// Widest legend line, characters: a longer label goes on more lines.
const KEY_MAX_CHARS: usize = 44;

/// A label in lines of at most `max` characters (at least 8), broken after
/// a `[`, `,`, `]`, space or `_` where one falls in the line's second half,
/// else at `max`: every character is kept.
fn wrapped(label: &str, max: usize) -> Vec<String> {
    let max = max.max(8);
    let mut lines = vec![];
    let mut rest: Vec<char> = label.chars().collect();
    while rest.len() > max {
        let cut = (max / 2..max)
            .rev()
            .find(|&k| matches!(rest[k - 1], '[' | ',' | ']' | ' ' | '_'))
            .unwrap_or(max);
        lines.push(rest[..cut].iter().collect::<String>().trim_end().to_string());
        rest.drain(..cut);
    }
    lines.push(rest.into_iter().collect());
    lines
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
    let mut y = 56;
    for k in keys {
        let x = 6;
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
        for line in wrapped(&k.label, chars) {
            legend
                .draw(&Text::new(line, (x + 32, y), font.clone()))
                .map_err(|e| e.to_string())?;
            y += 16;
        }
        y += 4;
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

/// A chart with linear axes in f64 on both.
type Chart<'a, DB> =
    ChartContext<'a, DB, Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>>;

/// A chart of `groups` side by side (x from 0 to `groups`, one unit each,
/// no x labels: the caller writes its own under the groups) over `lo..hi`,
/// with its y mesh described by `y_desc` and `label_area` pixels below it.
fn group_chart<'a, DB: DrawingBackend + 'a>(
    area: &'a DrawingArea<DB, Shift>,
    groups: usize,
    label_area: u32,
    lo: f64,
    hi: f64,
    y_desc: &str,
) -> Result<Chart<'a, DB>, String> {
    let mut chart = ChartBuilder::on(area)
        .margin(12)
        .x_label_area_size(label_area)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..groups.max(1) as f64, lo..hi)
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(0)
        .y_desc(y_desc)
        .label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 15))
        .draw()
        .map_err(|e| e.to_string())?;
    Ok(chart)
}

/// A linear x/y chart on `area` with its labelled mesh.
fn xy_chart<'a, DB: DrawingBackend + 'a>(
    area: &'a DrawingArea<DB, Shift>,
    x: std::ops::Range<f64>,
    y: std::ops::Range<f64>,
    x_desc: &str,
    y_desc: &str,
) -> Result<Chart<'a, DB>, String> {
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metrics::Spectrum;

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
    fn a_legend_label_is_wrapped_whole() {
        assert_eq!(wrapped("short", 10), ["short"]);
        let long = "carrier-isolator[isolator_hz=40,zeta=0.2]";
        let lines = wrapped(long, 20);
        assert_eq!(lines, ["carrier-isolator[", "isolator_hz=40,", "zeta=0.2]"]);
        assert!(lines.iter().all(|l| l.chars().count() <= 20));
        assert_eq!(lines.concat(), long, "every character kept");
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
        spectra(&stem, "t", &series, 250.0, Some(43.8)).unwrap();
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
        // the rightmost tick label (a round frequency of the log axis) lies left of the legend
        assert!(x_of("baseline") > x_of("200"), "{svg}");
        // the blow rate's orders up to 250 Hz, the first five labelled
        assert!(
            svg.contains(">\n1×\n") && svg.contains(">\n5×\n") && !svg.contains(">\n6×\n"),
            "{svg}"
        );
        assert!(!svg.contains(">\n30\n"), "only round frequencies are labelled");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
