//! Scatter figures: vibration (a_hv change, with its error bar) against
//! tightening with its Pareto front, and x/y points with marked points and a
//! limit line.

use super::{both_dyn, frame, plot_err, segments, xy_chart, Key, Mark, PALETTE};
use crate::study::StudyError;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::Path;

/// A point of the vibration-against-tightening scatter.
pub struct TradeOff {
    pub label: String,
    /// a_hv change against the reference, % (negative: less vibration, as
    /// the tables sign it).
    pub change_pct: f64,
    /// Its 95 % error bar, percentage points.
    pub change_err_pct: Option<f64>,
    /// Tightening ratio against the reference, -.
    pub tightening_ratio: f64,
    /// On the Pareto front.
    pub front: bool,
}

/// a_hv change (x, with its error bar) against tightening ratio (y), every
/// point labelled with its whole name, the front joined in order of change,
/// the reference at (0, 1) marked by the cross of its lines.
pub fn pareto(stem: &Path, title: &str, metric: &str, points: &[TradeOff]) -> Result<(), StudyError> {
    let span = |v: &mut dyn Iterator<Item = f64>, must: (f64, f64)| {
        let (lo, hi) = v.fold(must, |(lo, hi), x| (lo.min(x), hi.max(x)));
        let pad = 0.1 * (hi - lo).max(1e-3);
        (lo - pad, hi + pad)
    };
    let x = span(
        &mut points.iter().flat_map(|p| {
            let e = p.change_err_pct.unwrap_or(0.0);
            [p.change_pct - e, p.change_pct + e]
        }),
        (0.0, 0.0),
    );
    // room on the right for the labels written beside the points
    let x = (x.0, x.1 + 0.3 * (x.1 - x.0));
    let y = span(&mut points.iter().map(|p| p.tightening_ratio), (1.0, 1.0));
    let mut front: Vec<(f64, f64)> = points
        .iter()
        .filter(|p| p.front)
        .map(|p| (p.change_pct, p.tightening_ratio))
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
                "a_hv change against the reference (%), below 0 = less vibration",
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
                let at = (p.change_pct, p.tightening_ratio);
                if let Some(e) = p.change_err_pct.filter(|e| *e > 0.0) {
                    let (lo, hi) = (at.0 - e, at.0 + e);
                    chart
                        .draw_series([PathElement::new(vec![(lo, at.1), (hi, at.1)], color.stroke_width(1))])
                        .map_err(|e| e.to_string())?;
                }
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
