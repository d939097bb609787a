//! A Gaussian-process surrogate of an expensive, noisy function over the
//! unit box: the global optimiser's model of the objective and of each
//! constraint margin ([`crate::study::analysis::global`]). Matérn 5/2
//! kernel with one length scale per variable, a constant mean (the data's
//! mean), each observation's own noise (its error bar, known) plus a nugget
//! (fitted: the scatter no error bar explains, such as a jump between two
//! blow regimes), the hyperparameters by maximum marginal likelihood
//! (Rasmussen & Williams 2006, *Gaussian Processes for Machine Learning*,
//! eq. 2.30 and 4.17; a seeded random search refined by a pattern search,
//! deterministic). Pure: no I/O, no threads.
//!
//! Why by hand: the `egobox` crates do this (and more) but bring ndarray,
//! linfa and argmin into a build that already takes most of the CI's time;
//! a GP over a few tens of designs is a Cholesky factorisation of a few
//! tens of rows (nalgebra, already a dependency) and its likelihood.

use nalgebra::{DMatrix, DVector};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Bounds of the hyperparameters' logarithms: length scale (unit box),
/// signal variance and nugget (of the standardised data).
const LOG_LENGTH: (f64, f64) = (-4.0, 1.5);
const LOG_SIGNAL: (f64, f64) = (-3.0, 3.0);
const LOG_NUGGET: (f64, f64) = (-13.8, 0.7);
/// Random hyperparameter candidates before the pattern search.
const CANDIDATES: usize = 200;

/// A fitted surrogate: predicts the function's mean and its standard
/// deviation (of the noise-free function) anywhere in the unit box.
#[derive(Debug, Clone)]
pub struct Gp {
    x: Vec<Vec<f64>>,
    lengths: Vec<f64>,
    signal: f64,
    nugget: f64,
    /// The data's mean and standard deviation (the standardisation).
    mean: f64,
    scale: f64,
    /// K⁻¹·y (standardised).
    alpha: DVector<f64>,
    /// The Cholesky factor of K.
    chol: nalgebra::Cholesky<f64, nalgebra::Dyn>,
}

/// Matérn 5/2 correlation at scaled distance r.
fn matern52(r: f64) -> f64 {
    let s = 5f64.sqrt() * r;
    (1.0 + s + s * s / 3.0) * (-s).exp()
}

fn distance(a: &[f64], b: &[f64], lengths: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .zip(lengths)
        .map(|((p, q), l)| ((p - q) / l).powi(2))
        .sum::<f64>()
        .sqrt()
}

/// Hyperparameters: log length scales, log signal variance, log nugget.
type Theta = Vec<f64>;

struct Data<'a> {
    x: &'a [Vec<f64>],
    y: Vec<f64>,
    /// Each observation's known noise variance (standardised).
    noise: Vec<f64>,
}

impl Data<'_> {
    fn covariance(&self, theta: &Theta) -> DMatrix<f64> {
        let d = self.x[0].len();
        let lengths: Vec<f64> = theta[..d].iter().map(|v| v.exp()).collect();
        let signal = theta[d].exp();
        let nugget = theta[d + 1].exp();
        let n = self.x.len();
        DMatrix::from_fn(n, n, |i, j| {
            let k = signal * matern52(distance(&self.x[i], &self.x[j], &lengths));
            if i == j {
                k + nugget + self.noise[i]
            } else {
                k
            }
        })
    }

    /// The log marginal likelihood (less its constant), −∞ when K is not
    /// positive definite.
    fn likelihood(&self, theta: &Theta) -> f64 {
        let Some(chol) = self.covariance(theta).cholesky() else {
            return f64::NEG_INFINITY;
        };
        let y = DVector::from_column_slice(&self.y);
        let alpha = chol.solve(&y);
        let log_det: f64 = chol.l().diagonal().iter().map(|v| v.ln()).sum::<f64>() * 2.0;
        -0.5 * y.dot(&alpha) - 0.5 * log_det
    }
}

fn bounds(d: usize) -> Vec<(f64, f64)> {
    let mut b = vec![LOG_LENGTH; d];
    b.push(LOG_SIGNAL);
    b.push(LOG_NUGGET);
    b
}

impl Gp {
    /// Fits the surrogate to values `y` at points `x` of the unit box, each
    /// with its known noise standard deviation (`None`: none known, the
    /// nugget only). `None` for fewer than two points, a non-finite value
    /// or a point outside the box's dimension.
    pub fn fit(x: &[Vec<f64>], y: &[f64], noise_sd: &[Option<f64>], seed: u64) -> Option<Gp> {
        let n = x.len();
        if n < 2 || y.len() != n || noise_sd.len() != n || y.iter().any(|v| !v.is_finite()) {
            return None;
        }
        let d = x[0].len();
        if d == 0 || x.iter().any(|p| p.len() != d) {
            return None;
        }
        let mean = y.iter().sum::<f64>() / n as f64;
        let var = y.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n as f64;
        let scale = if var > 0.0 { var.sqrt() } else { 1.0 };
        let data = Data {
            x,
            y: y.iter().map(|v| (v - mean) / scale).collect(),
            noise: noise_sd
                .iter()
                .map(|s| s.filter(|s| s.is_finite()).map_or(0.0, |s| (s / scale).powi(2)))
                .collect(),
        };
        let b = bounds(d);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        // start: length a quarter of the box, unit signal, small nugget
        let mut best: Theta = vec![(0.25f64).ln(); d];
        best.push(0.0);
        best.push((1e-3f64).ln());
        let mut best_l = data.likelihood(&best);
        for _ in 0..CANDIDATES {
            let t: Theta = b.iter().map(|(lo, hi)| rng.random_range(*lo..*hi)).collect();
            let l = data.likelihood(&t);
            if l > best_l {
                best_l = l;
                best = t;
            }
        }
        // pattern search: halve the step when no move along an axis improves
        let mut step = 0.5;
        while step > 0.01 {
            let mut moved = false;
            for k in 0..best.len() {
                for s in [step, -step] {
                    let mut t = best.clone();
                    t[k] = (t[k] + s).clamp(b[k].0, b[k].1);
                    let l = data.likelihood(&t);
                    if l > best_l + 1e-12 {
                        best_l = l;
                        best = t;
                        moved = true;
                    }
                }
            }
            if !moved {
                step *= 0.5;
            }
        }
        let chol = data.covariance(&best).cholesky()?;
        let alpha = chol.solve(&DVector::from_column_slice(&data.y));
        Some(Gp {
            x: x.to_vec(),
            lengths: best[..d].iter().map(|v| v.exp()).collect(),
            signal: best[d].exp(),
            nugget: best[d + 1].exp(),
            mean,
            scale,
            alpha,
            chol,
        })
    }

    /// The predicted mean and standard deviation of the (noise-free)
    /// function at `x`, in the data's unit.
    pub fn predict(&self, x: &[f64]) -> (f64, f64) {
        let k = DVector::from_iterator(
            self.x.len(),
            self.x
                .iter()
                .map(|p| self.signal * matern52(distance(p, x, &self.lengths))),
        );
        let m = k.dot(&self.alpha);
        let v = self.chol.solve(&k);
        let var = (self.signal - k.dot(&v)).max(0.0);
        (self.mean + self.scale * m, self.scale * var.sqrt())
    }

    /// The fitted nugget's standard deviation, in the data's unit: the
    /// scatter between neighbouring observations that their error bars do
    /// not explain.
    pub fn nugget_sd(&self) -> f64 {
        self.scale * self.nugget.sqrt()
    }

    /// The fitted length scales (unit box).
    pub fn lengths(&self) -> &[f64] {
        &self.lengths
    }
}

/// The standard normal's cumulative distribution.
pub fn normal_cdf(z: f64) -> f64 {
    0.5 * libm::erfc(-z / std::f64::consts::SQRT_2)
}

/// The standard normal's density.
pub fn normal_pdf(z: f64) -> f64 {
    (-0.5 * z * z).exp() / (2.0 * std::f64::consts::PI).sqrt()
}

/// Expected improvement below `target` of a normal prediction (mean, sd).
pub fn expected_improvement(mean: f64, sd: f64, target: f64) -> f64 {
    if sd <= 0.0 {
        return (target - mean).max(0.0);
    }
    let z = (target - mean) / sd;
    (target - mean) * normal_cdf(z) + sd * normal_pdf(z)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_normal_distribution_matches_its_tables() {
        // Abramowitz & Stegun Table 26.1: Φ(1) = 0.8413447461, Φ(1.96) = 0.9750021049
        assert!((normal_cdf(0.0) - 0.5).abs() < 1e-15);
        assert!((normal_cdf(1.0) - 0.841_344_746_1).abs() < 1e-10);
        assert!((normal_cdf(1.96) - 0.975_002_104_9).abs() < 1e-10);
        assert!((normal_cdf(-1.96) - 0.024_997_895_1).abs() < 1e-10);
        assert!((normal_pdf(0.0) - 0.398_942_280_4).abs() < 1e-10);
    }

    #[test]
    fn expected_improvement_limits() {
        // no uncertainty: the plain improvement
        assert_eq!(expected_improvement(1.0, 0.0, 3.0), 2.0);
        assert_eq!(expected_improvement(4.0, 0.0, 3.0), 0.0);
        // at the target: sd·φ(0)
        assert!((expected_improvement(3.0, 2.0, 3.0) - 2.0 * normal_pdf(0.0)).abs() < 1e-15);
        // far below the target: the improvement; far above: nothing
        assert!((expected_improvement(-10.0, 1.0, 0.0) - 10.0).abs() < 1e-12);
        assert!(expected_improvement(10.0, 1.0, 0.0) < 1e-20);
    }

    fn grid(n: usize) -> Vec<Vec<f64>> {
        let mut x = vec![];
        for i in 0..n {
            for j in 0..n {
                x.push(vec![i as f64 / (n - 1) as f64, j as f64 / (n - 1) as f64]);
            }
        }
        x
    }

    #[test]
    fn a_smooth_function_is_interpolated_and_its_data_reproduced() {
        let f = |p: &[f64]| (3.0 * p[0]).sin() + (2.0 * p[1]).cos() * p[0];
        let x = grid(6);
        let y: Vec<f64> = x.iter().map(|p| f(p)).collect();
        let gp = Gp::fit(&x, &y, &vec![None; x.len()], 1).unwrap();
        // at the data: the value, with little uncertainty
        for (p, v) in x.iter().zip(&y) {
            let (m, s) = gp.predict(p);
            assert!((m - v).abs() < 1e-3, "{m} against {v}");
            assert!(s < 1e-2, "{s}");
        }
        // between the data: close, and the truth within three standard deviations
        for p in [[0.1, 0.3], [0.55, 0.45], [0.9, 0.7]] {
            let (m, s) = gp.predict(&p);
            assert!((m - f(&p)).abs() < 0.02, "{m} against {}", f(&p));
            assert!((m - f(&p)).abs() <= 3.0 * s + 1e-3, "{m} ± {s} against {}", f(&p));
        }
    }

    #[test]
    fn noise_is_averaged_not_interpolated() {
        // a constant 1 observed with ±0.2 (seeded) noise of known sd 0.2: the prediction is near 1
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let x = grid(5);
        let y: Vec<f64> = x
            .iter()
            .map(|_| 1.0 + 0.2 * (rng.random::<f64>() * 2.0 - 1.0) * 1.7)
            .collect();
        let gp = Gp::fit(&x, &y, &vec![Some(0.2); x.len()], 1).unwrap();
        for p in [[0.3, 0.3], [0.5, 0.9]] {
            let (m, _) = gp.predict(&p);
            assert!((m - 1.0).abs() < 0.12, "{m}");
        }
        // the same data without their error bars: the nugget takes the scatter
        let gp = Gp::fit(&x, &y, &vec![None; x.len()], 1).unwrap();
        assert!(gp.nugget_sd() > 0.05, "{}", gp.nugget_sd());
    }

    #[test]
    fn bad_data_fits_nothing() {
        assert!(Gp::fit(&[vec![0.5]], &[1.0], &[None], 1).is_none());
        assert!(Gp::fit(&[vec![0.5], vec![0.6]], &[1.0, f64::NAN], &[None, None], 1).is_none());
        assert!(Gp::fit(&[vec![0.5], vec![0.6, 0.1]], &[1.0, 2.0], &[None, None], 1).is_none());
    }
}
