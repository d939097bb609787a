//! Discretization error from runs at dt, dt/2 (and dt/4): Richardson
//! extrapolation with the observed order where that order is sane, else the
//! scheme's formal order with a safety factor, as Roache's grid convergence
//! index does (F_s = 1.25 with three levels and a sane observed order, 3
//! otherwise). The error is that of the value at the coarsest step — the
//! number a study reports. Pure.

use serde::{Deserialize, Serialize};

/// Formal order of both schemes (explicit and semi-implicit Euler).
pub const FORMAL_ORDER: f64 = 1.0;
/// Step refinement ratio between levels.
pub const REFINEMENT: f64 = 2.0;
/// Safety factor with a sane observed order (three levels).
pub const FS_OBSERVED: f64 = 1.25;
/// Safety factor with the formal order (two levels, or an order not sane).
pub const FS_FORMAL: f64 = 3.0;
/// Observed orders accepted as sane: the solutions converge monotonically at
/// an order within this range around the formal one.
pub const SANE_ORDER: (f64, f64) = (0.5, 3.0);

/// How an error was estimated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Method {
    /// Richardson with the observed order, F_s = 1.25.
    Richardson,
    /// The formal order with F_s = 3 (two levels, or the observed order not sane).
    FormalOrder,
    /// Propagated from the errors of the quantities it is made of (a_hv
    /// from its axes), where that is larger than its own estimate.
    Propagated,
}

/// The estimated error of one value.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Estimate {
    /// Estimated discretization error of the value at the coarsest step, % of it.
    pub err_pct: f64,
    /// The observed order, when three levels gave one (sane or not).
    pub observed_order: Option<f64>,
    pub method: Method,
}

/// The error of `values[0]` (at dt) from `values` at dt, dt/2[, dt/4].
/// `None` with fewer than two values or a non-finite one.
pub fn estimate(values: &[f64]) -> Option<Estimate> {
    if values.len() < 2 || values.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let (f_dt, f_half) = (values[0], values[1]);
    let scale = f_dt.abs().max(f64::MIN_POSITIVE);
    let d1 = f_dt - f_half;
    let observed = values.get(2).and_then(|&f_quarter| {
        let d2 = f_half - f_quarter;
        // monotone convergence only: both differences of one sign
        (d1 != 0.0 && d2 != 0.0 && d1.signum() == d2.signum()).then(|| (d1 / d2).ln() / REFINEMENT.ln())
    });
    let sane = observed.filter(|p| *p >= SANE_ORDER.0 && *p <= SANE_ORDER.1);
    let (p, fs, method) = match sane {
        Some(p) => (p, FS_OBSERVED, Method::Richardson),
        None => (FORMAL_ORDER, FS_FORMAL, Method::FormalOrder),
    };
    // f_dt − f_exact ≈ (f_dt − f_dt/2)·rᵖ/(rᵖ − 1)
    let rp = REFINEMENT.powf(p);
    let err = fs * d1.abs() * rp / (rp - 1.0);
    Some(Estimate {
        err_pct: 100.0 * err / scale,
        observed_order: observed,
        method,
    })
}

/// The error of a_hv = √(x² + y² + z²) at least as large as its axes'
/// errors imply: to first order, with the axis errors of one sign,
/// δa/a = Σ (v_k/a)²·(δv_k/v_k), the axes weighted by their share of a².
/// a_hv's own estimate can be far smaller (its three values may happen to
/// lie close together while an axis moves); the larger of the two is kept,
/// marked [`Method::Propagated`] when it is the axes'. Without every axis's
/// estimate, a_hv's own.
pub fn a_hv_bound(axes: [f64; 3], errs: [Option<Estimate>; 3], own: Option<Estimate>) -> Option<Estimate> {
    let errs: Option<Vec<f64>> = errs.iter().map(|e| e.map(|e| e.err_pct)).collect();
    let (Some(errs), Some(own)) = (errs, own) else {
        return own;
    };
    let sq: f64 = axes.iter().map(|v| v * v).sum();
    if sq.is_nan() || sq <= 0.0 {
        return Some(own);
    }
    let propagated: f64 = axes.iter().zip(&errs).map(|(v, e)| v * v / sq * e).sum();
    Some(if propagated > own.err_pct {
        Estimate {
            err_pct: propagated,
            observed_order: own.observed_order,
            method: Method::Propagated,
        }
    } else {
        own
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_hv_is_never_more_certain_than_its_axes() {
        let e = |pct: f64| {
            Some(Estimate {
                err_pct: pct,
                observed_order: Some(1.0),
                method: Method::Richardson,
            })
        };
        // the case: x ±7.75 %, a_hv's own ±0.17 %
        let (x, y, z) = (5.9, 4.0, 6.0);
        let b = a_hv_bound([x, y, z], [e(7.75), e(1.0), e(1.0)], e(0.17)).unwrap();
        let want = (x * x * 7.75 + y * y + z * z) / (x * x + y * y + z * z);
        assert_eq!(b.method, Method::Propagated);
        assert!((b.err_pct - want).abs() < 1e-12, "{b:?}");
        // perturb x by its error alone: a_hv moves by no more than the bound
        let a = (x * x + y * y + z * z).sqrt();
        let moved = ((x * 1.0775f64).powi(2) + y * y + z * z).sqrt();
        assert!(100.0 * (moved / a - 1.0) <= b.err_pct);
        // a larger own estimate stays
        assert_eq!(a_hv_bound([x, y, z], [e(1.0), e(1.0), e(1.0)], e(5.0)), e(5.0));
        // an axis without estimate: a_hv's own
        assert_eq!(a_hv_bound([x, y, z], [None, e(1.0), e(1.0)], e(0.17)), e(0.17));
        assert_eq!(a_hv_bound([x, y, z], [e(1.0), e(1.0), e(1.0)], None), None);
    }

    #[test]
    fn first_order_data_gives_the_exact_error() {
        // f(h) = 10 + 3h: f(1) = 13, f(1/2) = 11.5, f(1/4) = 10.75; error of f(1) = 3
        let e = estimate(&[13.0, 11.5, 10.75]).unwrap();
        assert_eq!(e.method, Method::Richardson);
        assert!((e.observed_order.unwrap() - 1.0).abs() < 1e-12);
        assert!((e.err_pct - 1.25 * 100.0 * 3.0 / 13.0).abs() < 1e-9, "{e:?}");
        // second order: f(h) = 10 + 4h²: 14, 11, 10.25; error 4
        let e = estimate(&[14.0, 11.0, 10.25]).unwrap();
        assert!((e.observed_order.unwrap() - 2.0).abs() < 1e-12);
        assert!((e.err_pct - 1.25 * 100.0 * 4.0 / 14.0).abs() < 1e-9, "{e:?}");
    }

    #[test]
    fn oscillating_or_two_level_data_fall_back_to_the_formal_order() {
        let e = estimate(&[10.0, 10.2, 10.1]).unwrap();
        assert_eq!(e.method, Method::FormalOrder);
        assert!((e.err_pct - 3.0 * 100.0 * 0.2 * 2.0 / 10.0).abs() < 1e-9);
        let e = estimate(&[10.0, 10.2]).unwrap();
        assert_eq!((e.method, e.observed_order), (Method::FormalOrder, None));
        // an observed order of 6 is not sane
        let e = estimate(&[1.0 + 64.0, 1.0 + 1.0, 1.0 + 1.0 / 64.0]).unwrap();
        assert_eq!(e.method, Method::FormalOrder);
        assert!(estimate(&[1.0]).is_none() && estimate(&[1.0, f64::NAN]).is_none());
        // converged to the last bit: no error
        let e = estimate(&[2.0, 2.0, 2.0]).unwrap();
        assert_eq!(e.err_pct, 0.0);
    }
}
