//! A sweep's points: all of them in expansion order (values, linear and log
//! with exact end points, grids, Latin hypercubes, designs), the `k`-th
//! without expanding, the ranges they span, the sample `check` resolves of
//! a study too large to resolve run by run, and the refusal of a point (or
//! an axis value) twice.

use crate::params::ParamPath;
use crate::study::expand::budget::sweep_points;
use crate::study::expand::designs::{check_design, check_dims, design_points, design_rows, latin_hypercube};
use crate::study::expand::read::StudyFile;
use crate::study::expand::run_list::Point;
use crate::study::expand::spec::Sweep;
use crate::study::format;
use crate::study::StudyError;

/// Largest study (runs) that `check` resolves run by run; a larger one is
/// sampled, its swept variants sharing about as many runs (resolving a run
/// costs up to 0.25 ms: `sensitivity-sobol`'s 2 049 runs are checked in
/// 0.5 s; this keeps `check` under a second).
pub const CHECK_EVERY_RUN_LIMIT: u128 = 2_500;

/// Evenly spread points `check` validates per sweep beyond its corners.
pub const SAMPLE_POINTS: usize = 16;

/// Corners of the swept ranges are all validated up to this many dimensions
/// (2^6 = 64 corners); beyond, each dimension at both ends.
const MAX_CORNER_DIMS: usize = 6;

/// Beyond this many dimensions only the all-low and all-high corners.
const MAX_FLIPPED_DIMS: usize = 64;

/// The points a sampled check resolves per swept variant: the swept
/// variants share about [`CHECK_EVERY_RUN_LIMIT`] runs (at least both
/// all-low and all-high corners each).
pub(super) fn points_per_sampled_sweep(file: &StudyFile, hands: usize) -> usize {
    let swept = file.study.variants.iter().filter(|v| v.sweep.is_some()).count().max(1) as u128;
    (CHECK_EVERY_RUN_LIMIT / (swept * hands as u128)).max(2) as usize
}

/// The `i`-th value of a one-dimensional sweep (`Values`, `Linear`, `Log`;
/// `None` for the others): linear and log spacing with exact end points.
fn value_at(sw: &Sweep, i: usize) -> Option<f64> {
    let spaced = |from: f64, to: f64, n: usize, map: fn(f64) -> f64, unmap: fn(f64) -> f64| match i {
        0 => from,
        i if i + 1 == n => to,
        i => {
            let (a, b) = (map(from), map(to));
            unmap(a + (b - a) * i as f64 / (n - 1) as f64)
        }
    };
    match sw {
        Sweep::Values { values, .. } => values.get(i).copied(),
        Sweep::Linear { from, to, steps, .. } => Some(spaced(*from, *to, *steps, |x| x, |x| x)),
        Sweep::Log { from, to, steps, .. } => Some(spaced(*from, *to, *steps, f64::ln, f64::exp)),
        _ => None,
    }
}

/// The path and every value of a one-dimensional sweep (`None` for the others).
fn axis_values(sw: &Sweep) -> Option<(&ParamPath, Vec<f64>)> {
    let (path, n) = match sw {
        Sweep::Values { path, values } => (path, values.len()),
        Sweep::Linear { path, steps, .. } | Sweep::Log { path, steps, .. } => (path, *steps),
        _ => return None,
    };
    Some((path, (0..n).filter_map(|i| value_at(sw, i)).collect()))
}

/// Points of a sweep: each a list of (path, value) assignments (its
/// settings checked by [`check_sweep`]).
pub(super) fn expand_sweep(file: &StudyFile, sw: &Sweep) -> Result<Vec<Point>, StudyError> {
    if let Some((path, values)) = axis_values(sw) {
        return Ok(values.into_iter().map(|v| vec![(path.clone(), v)]).collect());
    }
    match sw {
        Sweep::Grid(axes) => {
            let mut points: Vec<Point> = vec![vec![]];
            for axis in axes {
                let axis_points = expand_sweep(file, axis)?;
                let mut next = Vec::with_capacity(points.len() * axis_points.len());
                for p in &points {
                    for q in &axis_points {
                        let mut r = p.clone();
                        r.extend(q.iter().cloned());
                        next.push(r);
                    }
                }
                points = next;
            }
            if axes.is_empty() {
                points.clear();
            }
            Ok(points)
        }
        Sweep::LatinHypercube { dims, samples, seed } if !dims.is_empty() => Ok(latin_hypercube(dims, *samples, *seed)),
        Sweep::Morris { .. } | Sweep::Sobol { .. } => Ok(design_points(sw, &design_rows(file, sw)?)),
        _ => Ok(vec![]),
    }
}

/// The `k`-th point of a sweep in expansion order without expanding it
/// (one-dimensional sweeps and grids of them; `None` for the others).
fn point_at(sw: &Sweep, k: u128) -> Option<Point> {
    match sw {
        Sweep::Grid(axes) => {
            // the last axis varies fastest
            let mut rest = k;
            let mut parts: Vec<Point> = Vec::with_capacity(axes.len());
            for axis in axes.iter().rev() {
                let n = sweep_points(axis).max(1);
                parts.push(point_at(axis, rest % n)?);
                rest /= n;
            }
            Some(parts.into_iter().rev().flatten().collect())
        }
        _ => {
            let (path, i) = (axis_values_path(sw)?, usize::try_from(k).ok()?);
            Some(vec![(path.clone(), value_at(sw, i)?)])
        }
    }
}

fn axis_values_path(sw: &Sweep) -> Option<&ParamPath> {
    match sw {
        Sweep::Values { path, .. } | Sweep::Linear { path, .. } | Sweep::Log { path, .. } => Some(path),
        _ => None,
    }
}

/// The swept dimensions of a sweep with their lowest and highest values.
pub(super) fn swept_ranges(sw: &Sweep) -> Vec<(ParamPath, f64, f64)> {
    match sw {
        Sweep::Grid(axes) => axes.iter().flat_map(swept_ranges).collect(),
        Sweep::LatinHypercube { dims, .. } | Sweep::Morris { dims, .. } | Sweep::Sobol { dims, .. } => {
            dims.iter().map(|d| (d.path.clone(), d.low, d.high)).collect()
        }
        // the end points are exact (`value_at`): no axis needs expanding, however long
        Sweep::Linear { path, from, to, steps } | Sweep::Log { path, from, to, steps } => match steps {
            0 => vec![],
            1 => vec![(path.clone(), *from, *from)],
            _ => vec![(path.clone(), from.min(*to), from.max(*to))],
        },
        Sweep::Values { path, values } => {
            let low = values.iter().copied().fold(f64::INFINITY, f64::min);
            let high = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            vec![(path.clone(), low, high)]
        }
    }
}

/// The points `check` validates of a sweep too large to resolve run by run
/// ([`Scope::Sampled`](super::Scope::Sampled)), at most `cap` of them (never fewer than two): the
/// all-low and all-high corners of its swept ranges, its other corners
/// (each dimension at its other end beyond [`MAX_CORNER_DIMS`]) and up to
/// [`SAMPLE_POINTS`] evenly spread points of a one-dimensional or grid
/// sweep, without repeats; the repeated values of each one-dimensional axis
/// are refused as the full expansion refuses them.
pub(super) fn sampled_points(
    file: &StudyFile,
    variant: &str,
    sw: &Sweep,
    cap: usize,
) -> Result<Vec<Point>, StudyError> {
    check_axes_distinct(file, variant, sw)?;
    let ranges = swept_ranges(sw);
    let corner = |high: &dyn Fn(usize) -> bool| -> Point {
        ranges
            .iter()
            .enumerate()
            .map(|(i, (p, lo, hi))| (p.clone(), if high(i) { *hi } else { *lo }))
            .collect()
    };
    let d = ranges.len();
    let mut points = vec![corner(&|_| false), corner(&|_| true)];
    if d <= MAX_CORNER_DIMS {
        points.extend((1..(1usize << d) - 1).map(|mask| corner(&|i| mask >> i & 1 == 1)));
    } else {
        // each dimension alone at its other end, while that stays small
        for j in (0..d).filter(|_| d <= MAX_FLIPPED_DIMS) {
            points.push(corner(&|i| i == j));
            points.push(corner(&|i| i != j));
        }
    }
    let n = sweep_points(sw);
    let stride = (n.saturating_sub(1) / (SAMPLE_POINTS as u128 - 1)).max(1);
    let spread = (0..SAMPLE_POINTS as u128)
        .map(|j| (j * stride).min(n.saturating_sub(1)))
        .filter_map(|k| point_at(sw, k));
    points.extend(spread);
    let mut seen = std::collections::HashSet::new();
    points.retain(|p| seen.insert(point_key(p)));
    points.truncate(cap.max(2));
    Ok(points)
}

/// The values of a point, exactly (the paths are the same for every point of a sweep).
fn point_key(p: &Point) -> Vec<u64> {
    p.iter().map(|(_, x)| x.to_bits()).collect()
}

/// The first key that repeats an earlier one: (earlier index, index).
fn first_repeat<K: std::hash::Hash + Eq>(keys: impl IntoIterator<Item = K>) -> Option<(usize, usize)> {
    let mut seen: std::collections::HashMap<K, usize> = Default::default();
    keys.into_iter()
        .enumerate()
        .find_map(|(k, key)| seen.insert(key, k).map(|first| (first, k)))
}

/// The error for a sweep with the same point twice (0-based positions).
fn repeated_point(file: &StudyFile, variant: &str, point: &Point, (first, k): (usize, usize)) -> StudyError {
    let args: Vec<String> = point
        .iter()
        .map(|(p, x)| format!("{p} = {}", format::round_trip(*x)))
        .collect();
    file.error_at(
        variant,
        0,
        format!(
            "the sweep of variant `{variant}` has the point {} twice (points {} and {}); every point must be distinct",
            args.join(", "),
            first + 1,
            k + 1
        ),
    )
}

/// Refuses a sweep with the same point twice.
pub(super) fn check_distinct(file: &StudyFile, variant: &str, points: &[Point]) -> Result<(), StudyError> {
    match first_repeat(points.iter().map(point_key)) {
        Some(at) => Err(repeated_point(file, variant, &points[at.1], at)),
        None => Ok(()),
    }
}

/// Refuses a one-dimensional sweep, or an axis of a grid, with a value
/// twice (a grid then has each of its points twice).
fn check_axes_distinct(file: &StudyFile, variant: &str, sw: &Sweep) -> Result<(), StudyError> {
    match sw {
        Sweep::Grid(axes) => axes.iter().try_for_each(|a| check_axes_distinct(file, variant, a)),
        _ => match axis_values(sw) {
            Some((path, values)) => match first_repeat(values.iter().map(|v| v.to_bits())) {
                Some(at) => Err(repeated_point(file, variant, &vec![(path.clone(), values[at.1])], at)),
                None => Ok(()),
            },
            None => Ok(()),
        },
    }
}

/// The checks of a sweep that need no expansion: a design's settings, its
/// dimensions named once, and at least one point.
pub(super) fn check_sweep(file: &StudyFile, variant: &str, sw: &Sweep) -> Result<(), StudyError> {
    match sw {
        Sweep::Grid(axes) => axes.iter().try_for_each(|a| check_sweep(file, variant, a))?,
        Sweep::LatinHypercube { dims, .. } => check_dims(file, dims, "Latin hypercube")?,
        Sweep::Morris { .. } | Sweep::Sobol { .. } => check_design(file, sw)?,
        _ => {}
    }
    if sweep_points(sw) == 0 {
        return Err(file.error_at(variant, 0, format!("the sweep of variant `{variant}` is empty")));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::expand::read::parse_study;
    use crate::study::expand::tests::BASE;
    use std::path::Path;

    #[test]
    fn grid_points_are_indexed_in_expansion_order() {
        let src = format!(
            r#"{BASE} variants: [Variant(name: "g", sweep: Some(Grid([Values(path: "tip.hz", values: [50, 60, 70]), Log(path: "grip.z_hz", from: 10, to: 1000, steps: 4)])))])"#
        );
        let file = parse_study(Path::new("t.ron"), src).unwrap();
        let sw = file.study.variants[0].sweep.clone().unwrap();
        let all = expand_sweep(&file, &sw).unwrap();
        for (k, p) in all.iter().enumerate() {
            assert_eq!(point_at(&sw, k as u128).as_ref(), Some(p), "point {k}");
        }
    }
}
