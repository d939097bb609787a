//! Stacked bars of contributions: one group per label, a few bars per
//! group (the configurations compared), each bar the signed contributions
//! of its parts stacked from zero (positive upwards, negative downwards) in
//! one colour per part, with a black tick at the bar's total — the view of
//! transfer path analysis by order.

use super::{both_sized, frame, group_chart, Key, Mark, PALETTE, SIZE};
use crate::study::StudyError;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::Path;

/// What a stacked-bars figure shows: per group (`groups`, each named in two
/// lines drawn below it) one bar per entry of `bars` (their short names
/// drawn under each bar), each bar the
/// contributions of `parts` (`values[group][bar][part]`) and its total
/// (`totals[group][bar]`, ticked); each part drawn in the palette's colour
/// of its slot in `slots` (grey for `None`).
pub struct Stacks<'a> {
    pub groups: &'a [(String, String)],
    pub bars: &'a [String],
    pub parts: &'a [String],
    pub slots: &'a [Option<usize>],
    pub values: &'a [Vec<Vec<f64>>],
    pub totals: &'a [Vec<f64>],
}

/// The stacked bars of `s` as figure `stem`.
pub fn stacked(stem: &Path, title: &str, y_desc: &str, s: &Stacks) -> Result<(), StudyError> {
    // the stacks' ends: the sums of the positive and of the negative parts
    let ends = s.values.iter().flatten().flat_map(|bar| {
        let up: f64 = bar.iter().filter(|v| **v > 0.0).sum();
        let down: f64 = bar.iter().filter(|v| **v < 0.0).sum();
        [up, down]
    });
    let all: Vec<f64> = ends
        .chain(s.totals.iter().flatten().copied())
        .filter(|v| v.is_finite())
        .collect();
    let lo = all.iter().copied().fold(0.0f64, f64::min);
    let hi = all.iter().copied().fold(0.0f64, f64::max);
    let pad = (0.08 * (hi - lo)).max(1e-3);
    let keys: Vec<Key> = s
        .parts
        .iter()
        .enumerate()
        .map(|(p, name)| Key::new(name.clone(), s.color(p), Mark::Box))
        .chain(std::iter::once(Key::new("total", BLACK, Mark::Line(2))))
        .collect();
    let d = StackDraw {
        title,
        y_desc,
        s,
        keys,
        lo: lo - pad,
        hi: hi + pad,
    };
    both_sized(stem, SIZE, &|r| d.go(r), &|r| d.go(r))
}

/// Grey: the parts without a slot.
const UNSLOTTED: RGBColor = RGBColor(160, 160, 160);

impl Stacks<'_> {
    /// Part `p`'s colour: its slot's in the palette without its black (which
    /// marks the totals), grey without a slot.
    fn color(&self, p: usize) -> RGBColor {
        match self.slots.get(p).copied().flatten() {
            Some(k) => PALETTE[1 + k % (PALETTE.len() - 1)],
            None => UNSLOTTED,
        }
    }
}

struct StackDraw<'a> {
    title: &'a str,
    y_desc: &'a str,
    s: &'a Stacks<'a>,
    keys: Vec<Key>,
    lo: f64,
    hi: f64,
}

impl StackDraw<'_> {
    fn go<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let area = frame(root, self.title, &self.keys)?;
        let n = self.s.groups.len().max(1);
        let mut chart = group_chart(&area, n, 64, self.lo, self.hi, self.y_desc)?;
        let per = self.s.bars.len().max(1);
        let w = 0.8 / per as f64;
        let x0 = |g: usize, b: usize| g as f64 + 0.1 + b as f64 * w;
        for (g, bars) in self.s.values.iter().enumerate() {
            for (b, parts) in bars.iter().enumerate() {
                let (mut up, mut down) = (0.0f64, 0.0f64);
                for (p, v) in parts.iter().enumerate().filter(|(_, v)| v.is_finite()) {
                    let (from, to) = if *v >= 0.0 {
                        up += v;
                        (up - v, up)
                    } else {
                        down += v;
                        (down - v, down)
                    };
                    chart
                        .draw_series(std::iter::once(Rectangle::new(
                            [(x0(g, b), from), (x0(g, b) + 0.92 * w, to)],
                            self.s.color(p).filled(),
                        )))
                        .map_err(|e| e.to_string())?;
                }
                if let Some(t) = self.s.totals.get(g).and_then(|t| t.get(b)).filter(|t| t.is_finite()) {
                    chart
                        .draw_series(std::iter::once(PathElement::new(
                            vec![(x0(g, b) - 0.04 * w, *t), (x0(g, b) + 0.96 * w, *t)],
                            BLACK.stroke_width(2),
                        )))
                        .map_err(|e| e.to_string())?;
                }
            }
        }
        chart
            .draw_series(LineSeries::new(vec![(0.0, 0.0), (n as f64, 0.0)], BLACK))
            .map_err(|e| e.to_string())?;
        // each bar's name under it, the group's two lines under the names
        let small = ("sans-serif", 11)
            .into_font()
            .color(&BLACK)
            .pos(Pos::new(HPos::Center, VPos::Top));
        let big = ("sans-serif", 12)
            .into_font()
            .color(&BLACK)
            .pos(Pos::new(HPos::Center, VPos::Top));
        for (g, (first, second)) in self.s.groups.iter().enumerate() {
            for (b, name) in self.s.bars.iter().enumerate() {
                let (px, py) = chart.backend_coord(&(x0(g, b) + 0.46 * w, self.lo));
                root.draw(&Text::new(name.clone(), (px, py + 4), small.clone()))
                    .map_err(|e| e.to_string())?;
            }
            let (px, py) = chart.backend_coord(&(g as f64 + 0.5, self.lo));
            for (k, line) in [first, second].into_iter().enumerate() {
                root.draw(&Text::new(line.clone(), (px, py + 20 + 15 * k as i32), big.clone()))
                    .map_err(|e| e.to_string())?;
            }
        }
        Ok(())
    }
}
