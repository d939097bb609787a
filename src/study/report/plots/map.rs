//! The design map: a value over two design variables as coloured cells,
//! the cells where the design is infeasible greyed, the designs run as
//! dots, the optimum as a ring and named designs (a study's concepts as
//! written) as labelled crosses.

use super::{both_dyn, frame, plot_err, xy_chart, Key, Mark, PALETTE};
use crate::study::StudyError;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::Path;

/// A value on a grid of two variables: `values[j][i]` at `(xs[i], ys[j])`.
pub struct MapGrid {
    pub xs: Vec<f64>,
    pub ys: Vec<f64>,
    pub values: Vec<Vec<f64>>,
    /// Whether the design at each cell is feasible (same layout).
    pub feasible: Vec<Vec<bool>>,
}

/// A named design on the map.
pub struct MapMark {
    pub x: f64,
    pub y: f64,
    pub label: String,
}

/// Colours from low to high (a perceptually ordered blue–green–yellow ramp).
const RAMP: [(u8, u8, u8); 5] = [
    (68, 1, 84),
    (59, 82, 139),
    (33, 145, 140),
    (94, 201, 98),
    (253, 231, 37),
];

fn ramp(t: f64) -> RGBColor {
    let t = t.clamp(0.0, 1.0) * (RAMP.len() - 1) as f64;
    let k = (t.floor() as usize).min(RAMP.len() - 2);
    let f = t - k as f64;
    let mix = |a: u8, b: u8| (a as f64 + f * (b as f64 - a as f64)).round() as u8;
    let (a, b) = (RAMP[k], RAMP[k + 1]);
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// Cell edges: half-way between neighbouring centres, the outer edges as far out.
fn edges(c: &[f64]) -> Vec<f64> {
    let n = c.len();
    if n == 1 {
        return vec![c[0] - 0.5, c[0] + 0.5];
    }
    let mut e = vec![c[0] - 0.5 * (c[1] - c[0])];
    e.extend(c.windows(2).map(|w| 0.5 * (w[0] + w[1])));
    e.push(c[n - 1] + 0.5 * (c[n - 1] - c[n - 2]));
    e
}

/// Draws the map into `stem.png` and `stem.svg`.
#[allow(clippy::too_many_arguments)]
pub fn design_map(
    stem: &Path,
    title: &str,
    x_desc: &str,
    y_desc: &str,
    value_desc: &str,
    grid: &MapGrid,
    designs: &[(f64, f64)],
    optimum: Option<(f64, f64)>,
    marks: &[MapMark],
) -> Result<(), StudyError> {
    let finite = grid.values.iter().flatten().copied().filter(|v| v.is_finite());
    let (lo, hi) = finite.fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| (l.min(v), h.max(v)));
    if !lo.is_finite() || grid.xs.is_empty() || grid.ys.is_empty() {
        return Err(plot_err(stem, "no values to draw"));
    }
    let fmt = |v: f64| crate::study::format::num(Some(v), 3);
    let keys = vec![
        Key::new(format!("{value_desc} {} (low)", fmt(lo)), ramp(0.0), Mark::Box),
        Key::new(format!("{value_desc} {} (high)", fmt(hi)), ramp(1.0), Mark::Box),
        Key::new(
            "infeasible (a constraint predicted broken)",
            RGBColor(200, 200, 200),
            Mark::Box,
        ),
        Key::new("design run", PALETTE[0], Mark::Dot),
        Key::new("optimum (ring)", PALETTE[1], Mark::Dot),
        Key::new("concept as written (cross)", PALETTE[4], Mark::Dot),
    ];
    struct Draw<'a> {
        title: &'a str,
        x_desc: &'a str,
        y_desc: &'a str,
        grid: &'a MapGrid,
        designs: &'a [(f64, f64)],
        optimum: Option<(f64, f64)>,
        marks: &'a [MapMark],
        keys: Vec<Key>,
        lo: f64,
        hi: f64,
    }
    impl Draw<'_> {
        fn go<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
            let area = frame(root, self.title, &self.keys)?;
            let (ex, ey) = (edges(&self.grid.xs), edges(&self.grid.ys));
            let mut chart = xy_chart(
                &area,
                ex[0]..ex[ex.len() - 1],
                ey[0]..ey[ey.len() - 1],
                self.x_desc,
                self.y_desc,
            )?;
            let span = (self.hi - self.lo).max(1e-12);
            let mut cells = vec![];
            for (j, row) in self.grid.values.iter().enumerate() {
                for (i, v) in row.iter().enumerate() {
                    let c = if !self.grid.feasible[j][i] {
                        // greyed: the colour mixed three parts in four with light grey
                        let c = ramp((v - self.lo) / span);
                        let g = |a: u8| ((a as u32 + 3 * 210) / 4) as u8;
                        RGBColor(g(c.0), g(c.1), g(c.2))
                    } else if v.is_finite() {
                        ramp((v - self.lo) / span)
                    } else {
                        WHITE
                    };
                    cells.push(Rectangle::new([(ex[i], ey[j]), (ex[i + 1], ey[j + 1])], c.filled()));
                }
            }
            chart.draw_series(cells).map_err(|e| e.to_string())?;
            chart
                .draw_series(
                    self.designs
                        .iter()
                        .map(|&(x, y)| Circle::new((x, y), 3, BLACK.filled())),
                )
                .map_err(|e| e.to_string())?;
            let label = ("sans-serif", 13)
                .into_font()
                .color(&BLACK)
                .pos(Pos::new(HPos::Left, VPos::Center));
            for m in self.marks {
                chart
                    .draw_series([Cross::new((m.x, m.y), 7, PALETTE[4].stroke_width(3))])
                    .map_err(|e| e.to_string())?;
                chart
                    .draw_series([Text::new(format!("  {}", m.label), (m.x, m.y), label.clone())])
                    .map_err(|e| e.to_string())?;
            }
            if let Some((x, y)) = self.optimum {
                chart
                    .draw_series([Circle::new((x, y), 9, PALETTE[1].stroke_width(3))])
                    .map_err(|e| e.to_string())?;
            }
            Ok(())
        }
    }
    let d = Draw {
        title,
        x_desc,
        y_desc,
        grid,
        designs,
        optimum,
        marks,
        keys,
        lo,
        hi,
    };
    both_dyn(stem, &|r| d.go(r), &|r| d.go(r))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cell_edges_lie_half_way_between_centres() {
        assert_eq!(edges(&[1.0, 2.0, 4.0]), vec![0.5, 1.5, 3.0, 5.0]);
        assert_eq!(edges(&[3.0]), vec![2.5, 3.5]);
    }

    #[test]
    fn the_ramp_runs_from_its_first_colour_to_its_last() {
        assert_eq!(ramp(0.0), RGBColor(68, 1, 84));
        assert_eq!(ramp(1.0), RGBColor(253, 231, 37));
        assert_eq!(ramp(-1.0), ramp(0.0));
        assert_eq!(ramp(0.5), RGBColor(33, 145, 140));
    }
}
