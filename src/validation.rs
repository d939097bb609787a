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

    /// The measured values the band admits when each carries u_D = `pct` %
    /// of itself: the m with m + k·√(u_num² + (pct/100·m)²) ≥ q05 and
    /// m − k·√(…) ≤ q95 (by bisection; the upper one infinite when
    /// k·pct/100 ≥ 1, where every large value is admitted).
    pub fn admitted(&self, pct: f64) -> (f64, f64) {
        let c = pct / 100.0;
        let spread = |m: f64| COVERAGE * (self.u_num.powi(2) + (c * m).powi(2)).sqrt();
        let root = |f: &dyn Fn(f64) -> f64, mut a: f64, mut b: f64| {
            for _ in 0..200 {
                let mid = 0.5 * (a + b);
                if f(mid) < 0.0 {
                    a = mid
                } else {
                    b = mid
                }
            }
            0.5 * (a + b)
        };
        let low = |m: f64| m + spread(m) - self.q05;
        let lo = if low(0.0) >= 0.0 {
            0.0
        } else {
            root(&low, 0.0, self.q05.max(0.0))
        };
        if COVERAGE * c >= 1.0 {
            return (lo, f64::INFINITY);
        }
        let high = |m: f64| m - spread(m) - self.q95;
        let mut top = self.q95.max(1e-12) * 2.0;
        while high(top) < 0.0 {
            top *= 2.0;
        }
        (lo, root(&high, self.q95.min(top), top))
    }

    /// Whether `measured` (standard uncertainty `u_d`) lies inside the widened band.
    pub fn admits(&self, measured: f64, u_d: f64) -> bool {
        let (lo, hi) = self.widened(u_d);
        measured >= lo && measured <= hi
    }
}

/// The level at which a form is rejected by prediction, -: the measured
/// operators outside their bands are more than chance explains at 5 %.
pub const REJECT_ALPHA: f64 = 0.05;

/// Draws of the prediction test's distribution under its hypothesis.
/// 40 000 draws put the Monte Carlo's own 95 % half-width at p = 0.05 near
/// 0.002 (1.96·√(p(1 − p)/draws)).
pub const PREDICTION_TEST_DRAWS: usize = 40_000;

/// The chance, if the form predicts the population, that `outside` or more
/// of `operators` measured operators lie outside their band on some axis,
/// by Monte Carlo from the simulated `people` (one [x, y, z] per person)
/// themselves. Each draw takes `operators` of the people (without
/// replacement) as pseudo-operators, measures each of their axes with an
/// error N(0, u_D) (u_D = `u_d_pct` % of the value), builds each axis's
/// band from the other people exactly as the test builds it from all of
/// them ([`PredictionBand`], widened with `u_num`), and counts the
/// pseudo-operators outside on some axis. So the band's own sampling error,
/// the correlation between a person's axes and the band the operators share
/// enter as they do in the test itself (the band from fewer people makes it
/// conservative). p = (1 + #{count ≥ outside}) / (1 + `draws`), seeded:
/// the same on every machine. `None` with fewer than
/// [`MIN_PREDICTION_PEOPLE`] + `operators` people or no operator.
pub fn prediction_p_value(
    people: &[[f64; 3]],
    u_num: [f64; 3],
    u_d_pct: f64,
    operators: usize,
    outside: usize,
    draws: usize,
    seed: u64,
) -> Option<f64> {
    use rand::{Rng, SeedableRng};
    let n = people.len();
    if operators == 0 || n < MIN_PREDICTION_PEOPLE + operators || people.iter().flatten().any(|v| !v.is_finite()) {
        return None;
    }
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut order: Vec<usize> = (0..n).collect();
    let mut rest: Vec<f64> = Vec::with_capacity(n);
    let mut hits = 0usize;
    let mut out = vec![false; operators];
    for _ in 0..draws {
        for i in 0..operators {
            let j = rng.random_range(i..n);
            order.swap(i, j);
        }
        out.fill(false);
        for k in 0..3 {
            rest.clear();
            rest.extend(order[operators..].iter().map(|&p| people[p][k]));
            let band = PredictionBand::of(&rest, u_num[k])?;
            for (o, &p) in order[..operators].iter().enumerate() {
                let z = crate::uncertainty::standard_normal(&mut rng);
                let m = people[p][k] * (1.0 + u_d_pct / 100.0 * z);
                out[o] |= !band.admits(m, from_pct(m, u_d_pct));
            }
        }
        if out.iter().filter(|o| **o).count() >= outside {
            hits += 1;
        }
    }
    Some((1 + hits) as f64 / (1 + draws) as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_prediction_test_holds_its_level_and_finds_a_form_that_is_off() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        fn draw(rng: &mut rand_chacha::ChaCha8Rng, scale: f64) -> [f64; 3] {
            std::array::from_fn(|k| scale * (0.5 + 0.1 * k as f64) * (0.2 * (rng.random::<f64>() - 0.5)).exp())
        }
        // each axis's band of `people`, without u_num
        fn bands_of(people: &[[f64; 3]]) -> [PredictionBand; 3] {
            std::array::from_fn(|k| PredictionBand::of(&people.iter().map(|p| p[k]).collect::<Vec<_>>(), 0.0).unwrap())
        }
        // nobody outside: p = 1; the same seed, the same p
        let people: Vec<[f64; 3]> = (0..24).map(|_| draw(&mut rng, 1.0)).collect();
        assert_eq!(prediction_p_value(&people, [0.0; 3], 15.0, 5, 0, 500, 1), Some(1.0));
        let a = prediction_p_value(&people, [0.0; 3], 15.0, 5, 2, 500, 1);
        assert_eq!(a, prediction_p_value(&people, [0.0; 3], 15.0, 5, 2, 500, 1));
        // five of five outside is far beyond chance
        let p = prediction_p_value(&people, [0.0; 3], 15.0, 5, 5, 2000, 1).unwrap();
        assert!(p < 0.01, "{p}");
        // too few people, or a NaN among them: no test
        assert_eq!(prediction_p_value(&people[..14], [0.0; 3], 15.0, 5, 1, 100, 1), None);
        let mut nan = people.clone();
        nan[3][1] = f64::NAN;
        assert_eq!(prediction_p_value(&nan, [0.0; 3], 15.0, 5, 1, 100, 1), None);
        // its level: a form that predicts its population (operators drawn from
        // it, measured with the error u_D) is rejected in at most about 5 % of
        // trials (200 trials: 5 % ± 3·1.5 %)
        let mut rejected = 0;
        for t in 0..200u64 {
            let people: Vec<[f64; 3]> = (0..24).map(|_| draw(&mut rng, 1.0)).collect();
            let bands = bands_of(&people);
            let outside = (0..5)
                .filter(|_| {
                    let truth = draw(&mut rng, 1.0);
                    (0..3).any(|k| {
                        let z: f64 = (0..12).map(|_| rng.random::<f64>()).sum::<f64>() - 6.0;
                        let m = truth[k] * (1.0 + 0.15 * z);
                        !bands[k].admits(m, from_pct(m, 15.0))
                    })
                })
                .count();
            let p = prediction_p_value(&people, [0.0; 3], 15.0, 5, outside, 400, t).unwrap();
            if p < REJECT_ALPHA {
                rejected += 1;
            }
        }
        assert!(rejected <= 20, "{rejected} of 200 rejected");
        // and its power: a form 60 % high on every axis is rejected
        let high: Vec<[f64; 3]> = (0..24).map(|_| draw(&mut rng, 1.6)).collect();
        let bands = bands_of(&high);
        let outside = (0..5)
            .filter(|_| {
                let truth = draw(&mut rng, 1.0);
                (0..3).any(|k| !bands[k].admits(truth[k], from_pct(truth[k], 15.0)))
            })
            .count();
        let p = prediction_p_value(&high, [0.0; 3], 15.0, 5, outside, 2000, 1).unwrap();
        assert!(p < REJECT_ALPHA, "{outside} outside, p = {p}");
    }

    #[test]
    fn the_admitted_range_is_where_the_test_admits_a_measured_value() {
        let v: Vec<f64> = (1..=24).map(|k| 0.5 + 0.01 * k as f64).collect();
        let b = PredictionBand::of(&v, 0.01).unwrap();
        let (lo, hi) = b.admitted(15.0);
        for m in [lo * 0.999, lo * 1.001, hi * 0.999, hi * 1.001] {
            let inside = m >= lo && m <= hi;
            assert_eq!(b.admits(m, from_pct(m, 15.0)), inside, "{m} in {lo}–{hi}");
        }
        // u_D at least half the value: every large value is admitted
        assert_eq!(b.admitted(50.0).1, f64::INFINITY);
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
