//! The points of a sensitivity design and of a Latin hypercube: a Morris or
//! Sobol design's settings checked and its unit-cube rows (in run order)
//! mapped onto the swept ranges; a Latin hypercube, seeded (ChaCha8).

use crate::study::expand::read::StudyFile;
use crate::study::expand::run_list::Point;
use crate::study::expand::spec::{LhsDim, Sweep};
use crate::study::StudyError;
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The physical points of a design's unit-cube rows.
pub(super) fn design_points(sw: &Sweep, rows: &[Vec<f64>]) -> Vec<Point> {
    let dims = sw.dims();
    rows.iter()
        .map(|u| dims.iter().zip(u).map(|(d, &x)| (d.path.clone(), d.at(x))).collect())
        .collect()
}

/// Refuses a dimension named twice (each dimension's range, low < high and
/// low > 0 in log space, was checked when read).
pub(super) fn check_dims(file: &StudyFile, dims: &[LhsDim], what: &str) -> Result<(), StudyError> {
    for (i, d) in dims.iter().enumerate() {
        if dims[..i].iter().any(|e| e.path == d.path) {
            return Err(file.error_at(
                d.path.as_str(),
                0,
                format!("{what}: the dimension `{}` appears twice", d.path),
            ));
        }
    }
    Ok(())
}

/// Checks the settings of a Morris or Sobol design (nothing for other sweeps).
pub(super) fn check_design(file: &StudyFile, sw: &Sweep) -> Result<(), StudyError> {
    use crate::sensitivity as sa;
    let err = |field: &str, msg: String| file.error_at(field, 0, msg);
    let what = match sw {
        Sweep::Morris { .. } => "Morris",
        Sweep::Sobol { .. } => "Sobol",
        _ => return Ok(()),
    };
    let dims = sw.dims();
    check_dims(file, dims, what)?;
    if dims.is_empty() {
        return Err(file.error_at(what, 0, format!("a {what} design needs at least one dimension")));
    }
    match sw {
        Sweep::Morris {
            trajectories, levels, ..
        } => {
            if *levels < 2 || levels % 2 == 1 {
                return Err(err(
                    "levels",
                    format!(
                        "Morris levels = {levels}: give an even number of grid levels (SALib warns that odd ones bias the design; 4 is usual)"
                    ),
                ));
            }
            if *trajectories < 2 {
                return Err(err(
                    "trajectories",
                    format!("Morris trajectories = {trajectories}: give at least 2 (10-50 is usual) so that σ and the interval exist"),
                ));
            }
        }
        Sweep::Sobol { n, .. } => {
            if *n < 2 || *n > sa::SOBOL_MAX_POINTS {
                return Err(err(
                    "Sobol",
                    format!(
                        "Sobol n = {n}: give a number of base points from 2 to {} (a power of two)",
                        sa::SOBOL_MAX_POINTS
                    ),
                ));
            }
            if 2 * dims.len() > sa::SOBOL_MAX_DIMS {
                return Err(err(
                    "Sobol",
                    format!(
                        "Sobol: {} dimensions need a {}-dimensional sequence; at most {} are available",
                        dims.len(),
                        2 * dims.len(),
                        sa::SOBOL_MAX_DIMS / 2
                    ),
                ));
            }
        }
        _ => {}
    }
    Ok(())
}

/// The unit-cube rows of a Morris or Sobol design, in run order, after
/// checking its settings; empty for other sweeps.
pub fn design_rows(file: &StudyFile, sw: &Sweep) -> Result<Vec<Vec<f64>>, StudyError> {
    use crate::sensitivity as sa;
    check_design(file, sw)?;
    Ok(match sw {
        Sweep::Morris {
            dims,
            trajectories,
            levels,
            seed,
            ..
        } => sa::morris_design(dims.len(), *trajectories, *levels, *seed),
        Sweep::Sobol {
            dims,
            n,
            second_order,
            seed,
            ..
        } => sa::saltelli_design(dims.len(), *n, *second_order, *seed),
        _ => vec![],
    })
}

/// A Latin hypercube: each dimension's range cut into `n` equal strata, one
/// sample per stratum at a random position, strata shuffled per dimension.
/// Deterministic for a given seed (ChaCha8).
pub fn latin_hypercube(dims: &[LhsDim], n: usize, seed: u64) -> Vec<Point> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut columns: Vec<Vec<f64>> = Vec::new();
    for d in dims {
        let mut strata: Vec<usize> = (0..n).collect();
        strata.shuffle(&mut rng);
        let col = strata
            .into_iter()
            .map(|k| d.at((k as f64 + rng.random::<f64>()) / n as f64))
            .collect();
        columns.push(col);
    }
    (0..n)
        .map(|i| dims.iter().zip(&columns).map(|(d, c)| (d.path.clone(), c[i])).collect())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::ParamPath;

    #[test]
    fn latin_hypercube_is_stratified_and_reproducible() {
        let dims = vec![
            LhsDim {
                path: ParamPath::new("grip.x_hz").unwrap(),
                low: 0.0,
                high: 1.0,
                log: false,
            },
            LhsDim {
                path: ParamPath::new("grip.y_hz").unwrap(),
                low: 1.0,
                high: 100.0,
                log: true,
            },
        ];
        let a = latin_hypercube(&dims, 10, 7);
        assert_eq!(a, latin_hypercube(&dims, 10, 7));
        assert_ne!(a, latin_hypercube(&dims, 10, 8));
        let mut strata: Vec<usize> = a.iter().map(|p| (p[0].1 * 10.0) as usize).collect();
        strata.sort();
        assert_eq!(strata, (0..10).collect::<Vec<_>>());
        let mut log_strata: Vec<usize> = a.iter().map(|p| (p[1].1.log10() / 2.0 * 10.0) as usize).collect();
        log_strata.sort();
        assert_eq!(log_strata, (0..10).collect::<Vec<_>>());
    }
}
