//! Validation as ASME V&V 20-2009 frames it: the comparison error of a
//! simulated value S against a measured one D, `E = S − D`, and the
//! validation uncertainty `u_val = √(u_num² + u_input² + u_D²)` from the
//! numerical uncertainty (the discretization error estimate), the input
//! uncertainty (how far the simulated value moves over the inputs that fit
//! the data as well) and the measurement's own uncertainty. The model error
//! lies in `E ± k·u_val` (k = 2 for about 95 % when the uncertainties are
//! near normal); a comparison with `|E| ≤ k·u_val` does not show a model
//! error the data can see.
//!
//! All quantities of one comparison share one unit (the callers use g of
//! Wh-weighted RMS). Pure: no I/O.

/// The coverage factor of the admissibility rule: |E| ≤ 2·u_val.
pub const COVERAGE: f64 = 2.0;

/// One comparison of a simulated with a measured value, with its standard
/// uncertainties (same unit as the values).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Comparison {
    /// Simulated value S.
    pub simulated: f64,
    /// Measured value D.
    pub measured: f64,
    /// Numerical (discretization) standard uncertainty of S.
    pub u_num: f64,
    /// Input standard uncertainty of S (from the inputs' spread).
    pub u_input: f64,
    /// Standard uncertainty of D.
    pub u_d: f64,
}

impl Comparison {
    /// The comparison error E = S − D.
    pub fn error(&self) -> f64 {
        self.simulated - self.measured
    }

    /// E relative to D, %.
    pub fn error_pct(&self) -> f64 {
        100.0 * self.error() / self.measured
    }

    /// The validation uncertainty √(u_num² + u_input² + u_D²).
    pub fn u_val(&self) -> f64 {
        (self.u_num.powi(2) + self.u_input.powi(2) + self.u_d.powi(2)).sqrt()
    }

    /// Whether |E| ≤ k·u_val (a NaN anywhere fails).
    pub fn within(&self, k: f64) -> bool {
        self.error().abs() <= k * self.u_val()
    }
}

/// The input uncertainty of a simulated value from its values over the
/// input points that fit the data as well as the chosen one: their sample
/// standard deviation (n − 1). With a single point there is no spread to
/// see: `None` (the caller says so instead of reporting zero).
pub fn input_uncertainty(values: &[f64]) -> Option<f64> {
    let n = values.len();
    if n < 2 {
        return None;
    }
    let mean = values.iter().sum::<f64>() / n as f64;
    let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
    Some(var.sqrt())
}

/// A standard uncertainty from a relative one, %: `pct/100 · |value|`.
pub fn from_pct(value: f64, pct: f64) -> f64 {
    value.abs() * pct / 100.0
}

/// Fewest people a prediction band is drawn from: with fewer, the 5 % and
/// 95 % quantiles lie within half an order statistic of the sample's
/// extremes and say little of the tails.
pub const MIN_PREDICTION_PEOPLE: usize = 10;

/// The quantile `q` (0–1) of `values` (sorted in place), linear between
/// order statistics (Hyndman & Fan type 7, the default of R and NumPy);
/// `None` when there are none or any is NaN.
pub fn quantile(values: &mut [f64], q: f64) -> Option<f64> {
    if values.is_empty() || values.iter().any(|v| v.is_nan()) {
        return None;
    }
    values.sort_by(f64::total_cmp);
    let h = (values.len() - 1) as f64 * q.clamp(0.0, 1.0);
    let (lo, hi) = (h.floor() as usize, h.ceil() as usize);
    Some(values[lo] + (h - lo as f64) * (values[hi] - values[lo]))
}

/// A model's prediction of one measured quantity over a population: the
/// median and the central 90 % of the values simulated for people drawn
/// from it, and the numerical uncertainty of one simulated value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PredictionBand {
    pub median: f64,
    /// The 5 % and 95 % quantiles.
    pub q05: f64,
    pub q95: f64,
    /// Numerical standard uncertainty of a simulated value (0 when not estimated).
    pub u_num: f64,
    /// How many people it was drawn from.
    pub people: usize,
}

impl PredictionBand {
    /// The band of `values` (one per person), `None` with fewer than
    /// [`MIN_PREDICTION_PEOPLE`] or a NaN among them.
    pub fn of(values: &[f64], u_num: f64) -> Option<Self> {
        if values.len() < MIN_PREDICTION_PEOPLE {
            return None;
        }
        let mut v = values.to_vec();
        Some(PredictionBand {
            median: quantile(&mut v, 0.5)?,
            q05: quantile(&mut v, 0.05)?,
            q95: quantile(&mut v, 0.95)?,
            u_num,
            people: values.len(),
        })
    }

    /// The band a measured value `measured` with standard uncertainty `u_d`
    /// is judged against: the central 90 % widened on each side by k·u with
    /// u = √(u_num² + u_D²) (V&V 20's coverage, [`COVERAGE`]).
    pub fn widened(&self, u_d: f64) -> (f64, f64) {
        let u = (self.u_num.powi(2) + u_d.powi(2)).sqrt();
        (self.q05 - COVERAGE * u, self.q95 + COVERAGE * u)
    }

    /// Whether `measured` (standard uncertainty `u_d`) lies inside the widened band.
    pub fn admits(&self, measured: f64, u_d: f64) -> bool {
        let (lo, hi) = self.widened(u_d);
        measured >= lo && measured <= hi
    }
}

/// The share of a population outside its central 90 % band, -: the chance
/// that one measured value lies outside its axis's band when the form
/// predicts the population (before the band is widened by the
/// uncertainties, which only lowers it).
pub const BAND_OUTSIDE: f64 = 0.10;

/// The level at which a form is rejected by prediction, -: the measured
/// operators outside their bands are more than chance explains at 5 %.
pub const REJECT_ALPHA: f64 = 0.05;

/// P(X ≥ k) for X ~ Binomial(n, p): the chance of at least `k` successes in
/// `n` independent trials of chance `p` (summed exactly; n is a handful of
/// operators).
pub fn binomial_tail(k: usize, n: usize, p: f64) -> f64 {
    if k == 0 {
        return 1.0;
    }
    if k > n {
        return 0.0;
    }
    let p = p.clamp(0.0, 1.0);
    let mut choose = 1.0f64;
    let mut below = 0.0;
    for j in 0..k {
        // C(n, j) p^j (1−p)^(n−j), C built up term by term
        if j > 0 {
            choose *= (n - j + 1) as f64 / j as f64;
        }
        below += choose * p.powi(j as i32) * (1.0 - p).powi((n - j) as i32);
    }
    (1.0 - below).max(0.0)
}

/// The chance, when a form predicts the population, that at least
/// `outside` of `operators` measured operators lie outside their band on
/// at least one of `axes` axes: each operator is a person of the
/// population, independent of the others; one operator is outside with a
/// chance of at most `axes`·[`BAND_OUTSIDE`] (the union bound, whatever the
/// correlation between its axes), so the count is bounded by a binomial.
/// A form is rejected by prediction when this is below [`REJECT_ALPHA`].
pub fn operators_outside_p(outside: usize, operators: usize, axes: usize) -> f64 {
    binomial_tail(outside, operators, axes as f64 * BAND_OUTSIDE)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn binomial_tails_match_their_sums() {
        // scipy.stats.binom.sf(k - 1, n, p)
        assert!((binomial_tail(4, 15, 0.1) - 0.055_555_63).abs() < 1e-8);
        assert!((binomial_tail(5, 15, 0.1) - 0.012_720_48).abs() < 1e-8);
        assert!((binomial_tail(3, 5, 0.3) - 0.163_08).abs() < 1e-9);
        assert!((binomial_tail(4, 5, 0.3) - 0.030_78).abs() < 1e-9);
        assert_eq!(binomial_tail(0, 5, 0.3), 1.0);
        assert_eq!(binomial_tail(6, 5, 0.3), 0.0);
        assert!((binomial_tail(5, 5, 0.3) - 0.3f64.powi(5)).abs() < 1e-15);
        // five operators on three axes: three outside is chance, four is not
        assert!(operators_outside_p(3, 5, 3) >= REJECT_ALPHA);
        assert!(operators_outside_p(4, 5, 3) < REJECT_ALPHA);
        assert_eq!(operators_outside_p(0, 5, 3), 1.0);
    }

    #[test]
    fn quantiles_and_bands_follow_their_definitions() {
        // type 7 on 1..=11: the 5 % quantile is 1 + 0.05·10 = 1.5
        let v: Vec<f64> = (1..=11).map(f64::from).collect();
        assert_eq!(quantile(&mut v.clone(), 0.05), Some(1.5));
        assert_eq!(quantile(&mut v.clone(), 0.5), Some(6.0));
        assert_eq!(quantile(&mut v.clone(), 0.95), Some(10.5));
        assert_eq!(quantile(&mut [], 0.5), None);
        assert_eq!(quantile(&mut [1.0, f64::NAN], 0.5), None);
        let b = PredictionBand::of(&v, 0.3).unwrap();
        // widened by 2·√(0.3² + 0.4²) = 1.0 on each side
        let (lo, hi) = b.widened(0.4);
        assert!((lo - 0.5).abs() < 1e-12 && (hi - 11.5).abs() < 1e-12);
        assert!(b.admits(11.5, 0.4) && !b.admits(11.51, 0.4) && b.admits(0.5, 0.4));
        assert!(PredictionBand::of(&v[..9], 0.0).is_none());
    }

    #[test]
    fn error_and_uncertainty_follow_v_and_v_20() {
        let c = Comparison {
            simulated: 0.60,
            measured: 0.50,
            u_num: 0.03,
            u_input: 0.04,
            u_d: 0.0,
        };
        assert!((c.error() - 0.10).abs() < 1e-15);
        assert!((c.error_pct() - 20.0).abs() < 1e-12);
        assert!((c.u_val() - 0.05).abs() < 1e-15);
        // |E| = 0.10 = 2·u_val: on the edge, admitted
        assert!(c.within(COVERAGE));
        let worse = Comparison { simulated: 0.61, ..c };
        assert!(!worse.within(COVERAGE));
        // the sign of E does not matter
        let low = Comparison { simulated: 0.40, ..c };
        assert!(low.within(COVERAGE));
        let nan = Comparison { u_num: f64::NAN, ..c };
        assert!(!nan.within(COVERAGE));
    }

    #[test]
    fn input_uncertainty_is_the_sample_spread() {
        assert_eq!(input_uncertainty(&[1.0]), None);
        assert_eq!(input_uncertainty(&[]), None);
        let s = input_uncertainty(&[1.0, 2.0, 3.0, 4.0]).unwrap();
        // var = (2.25 + 0.25 + 0.25 + 2.25) / 3 = 5/3
        assert!((s - (5.0f64 / 3.0).sqrt()).abs() < 1e-15);
        assert!((from_pct(-0.5, 15.0) - 0.075).abs() < 1e-15);
    }
}
