//! The uncertainty of a value and of a change, from replicas: the one place
//! that says what a study's runs know.
//!
//! The blow train is chaotic: a smaller step, or a nudge of 1e-7 of a preload,
//! moves each blow's timing and gives a new sample of the same statistics. A
//! configuration is therefore run as R replicas, each with a seeded,
//! physically negligible nudge ([`replica_nudge`]); its value is the replica
//! mean and its statistical uncertainty the standard error over replicas
//! ([`of_replicas`]). A change is computed on the change: baseline and
//! variant share their nudges (common random numbers), the change is taken
//! replica by replica ([`paired_change_pct`]) and then summarised over
//! operators ([`over_operators`]), whose spread is shown apart from the error
//! (people differing is not an error of the model). A step bias is counted
//! only where a value and its check (the converged scheme at the same step,
//! or dt/2) differ by more than their own uncertainty ([`check_difference`],
//! [`StepBias`]), else bounded by it. Each change ends in one
//! of three [`Verdict`]s, and replicas that fall into distinct blow patterns
//! are said to ([`regimes`]) instead of widening a bar over both.
//!
//! Pure: no I/O, no threads.

use serde::{Deserialize, Serialize};

/// Two-sided 95 % quantiles of Student's t for 1 … 30 degrees of freedom
/// (the standard table, e.g. NIST/SEMATECH e-Handbook of Statistical
/// Methods, 1.3.6.7.2, "Critical values of the Student's t distribution",
/// column 0.975).
const T95_TABLE: [f64; 30] = [
    12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160, 2.145, 2.131, 2.120,
    2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056, 2.052, 2.048, 2.045, 2.042,
];

/// The normal distribution's two-sided 95 % quantile.
pub const Z95: f64 = 1.959_963_984_540_054;

/// The default practical threshold of "no effect", % of a_hv (a change
/// whose whole 95 % interval lies inside ±5 % is no effect worth a design).
pub const NO_EFFECT_PCT: f64 = 5.0;

/// The largest replica nudge that is still physically negligible (relative).
pub const MAX_NUDGE: f64 = 1e-4;

/// The most replicas a study may ask of one configuration.
pub const MAX_REPLICAS: usize = 1000;

/// Two-sided 95 % quantile of Student's t with `df` degrees of freedom
/// (fractional `df`, as Welch–Satterthwaite gives, is rounded down, which
/// errs wide). Beyond the table, the Cornish–Fisher expansion in 1/df
/// (Abramowitz & Stegun 26.7.5), good to 1e-4 there.
pub fn t95(df: f64) -> f64 {
    if df.is_nan() || df < 1.0 {
        return f64::INFINITY;
    }
    let k = df.floor();
    if k <= 30.0 {
        return T95_TABLE[k as usize - 1];
    }
    let z = Z95;
    let (z3, z5, z7) = (z.powi(3), z.powi(5), z.powi(7));
    let g1 = (z3 + z) / 4.0;
    let g2 = (5.0 * z5 + 16.0 * z3 + 3.0 * z) / 96.0;
    let g3 = (3.0 * z7 + 19.0 * z5 + 17.0 * z3 - 15.0 * z) / 384.0;
    z + g1 / k + g2 / (k * k) + g3 / (k * k * k)
}

/// A value with its uncertainty: the mean, its standard uncertainty and the
/// degrees of freedom that uncertainty rests on.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Interval {
    pub value: f64,
    /// Standard uncertainty (one standard error, combined).
    pub u: f64,
    /// Effective degrees of freedom of `u`.
    pub df: f64,
}

impl Interval {
    /// The 95 % half-width, t(df)·u.
    pub fn half_width(&self) -> f64 {
        if self.u == 0.0 {
            0.0
        } else {
            t95(self.df) * self.u
        }
    }

    /// The 95 % interval's ends.
    pub fn bounds(&self) -> (f64, f64) {
        let h = self.half_width();
        (self.value - h, self.value + h)
    }

    /// Whether `x` lies inside the 95 % interval.
    pub fn covers(&self, x: f64) -> bool {
        let (lo, hi) = self.bounds();
        lo <= x && x <= hi
    }
}

/// Mean and sample standard deviation of `values` (`None` with fewer than
/// two values or a non-finite one).
pub fn mean_sd(values: &[f64]) -> Option<(f64, f64)> {
    let n = values.len();
    if n < 2 || values.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let mean = values.iter().sum::<f64>() / n as f64;
    let ss: f64 = values.iter().map(|v| (v - mean) * (v - mean)).sum();
    Some((mean, (ss / (n as f64 - 1.0)).sqrt()))
}

/// A standard normal draw by Box–Muller from two uniforms in (0, 1] (the
/// first for the radius, the second for the angle).
pub fn standard_normal(rng: &mut impl rand::Rng) -> f64 {
    let (u1, u2): (f64, f64) = (1.0 - rng.random::<f64>(), rng.random::<f64>());
    (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
}

/// A configuration's value from its replicas: the mean, the standard error
/// sd/√R with R − 1 degrees of freedom.
pub fn of_replicas(values: &[f64]) -> Option<Interval> {
    let (mean, sd) = mean_sd(values)?;
    let n = values.len() as f64;
    Some(Interval {
        value: mean,
        u: sd / n.sqrt(),
        df: n - 1.0,
    })
}

/// The change of a variant against its reference, %, computed replica by
/// replica: `variant[r] / reference[r] − 1` for the replicas that share a
/// nudge (common random numbers), then their mean and standard error. The
/// two slices are paired by index; `None` when their lengths differ, fewer
/// than two pairs remain, or a reference is not positive.
pub fn paired_change_pct(reference: &[f64], variant: &[f64]) -> Option<Interval> {
    if reference.len() != variant.len() || reference.iter().any(|r| r.is_nan() || *r <= 0.0) {
        return None;
    }
    let changes: Vec<f64> = reference
        .iter()
        .zip(variant)
        .map(|(r, v)| 100.0 * (v / r - 1.0))
        .collect();
    of_replicas(&changes)
}

/// Values summarised over operators: the mean of their values with the
/// uncertainty of that mean from each operator's own (√Σu²/n, degrees of
/// freedom by Welch–Satterthwaite), and the spread over operators apart.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct OverOperators {
    pub mean: Interval,
    /// The lowest and highest operator's value.
    pub min: f64,
    pub max: f64,
    pub operators: usize,
}

/// The summary over operators of each operator's interval (`None` when
/// empty or a value is not finite).
pub fn over_operators(per_operator: &[Interval]) -> Option<OverOperators> {
    let n = per_operator.len();
    if n == 0 || per_operator.iter().any(|i| !i.value.is_finite() || !i.u.is_finite()) {
        return None;
    }
    let nf = n as f64;
    let value = per_operator.iter().map(|i| i.value).sum::<f64>() / nf;
    let var: f64 = per_operator.iter().map(|i| i.u * i.u).sum::<f64>() / (nf * nf);
    let df = welch_df(per_operator.iter().map(|i| (i.u * i.u / (nf * nf), i.df)));
    let min = per_operator.iter().map(|i| i.value).fold(f64::INFINITY, f64::min);
    let max = per_operator.iter().map(|i| i.value).fold(f64::NEG_INFINITY, f64::max);
    Some(OverOperators {
        mean: Interval {
            value,
            u: var.sqrt(),
            df,
        },
        min,
        max,
        operators: n,
    })
}

/// Intervals of several configurations of one kind (one variant's
/// operators) with their replica scatter pooled: each replica mean keeps its
/// value, its standard error becomes the pooled standard deviation
/// √(Σ df_k·sd_k² / Σ df_k) over √n_k, on Σ df_k degrees of freedom — the
/// scatter as the whole group measures it, where two replicas alone say little.
pub fn pooled(per: &[Interval]) -> Vec<Interval> {
    let df: f64 = per.iter().map(|i| i.df).sum();
    if df <= 0.0 || per.iter().any(|i| !i.u.is_finite()) {
        return per.to_vec();
    }
    // sd_k² = u_k²·n_k with n_k = df_k + 1 replicas
    let var = per.iter().map(|i| i.df * i.u * i.u * (i.df + 1.0)).sum::<f64>() / df;
    per.iter()
        .map(|i| Interval {
            value: i.value,
            u: (var / (i.df + 1.0)).sqrt(),
            df,
        })
        .collect()
}

/// Welch–Satterthwaite: the degrees of freedom of a sum of variance terms
/// (each with its own), (Σv)² / Σ(v²/df). Terms with no variance add none.
fn welch_df(terms: impl Iterator<Item = (f64, f64)>) -> f64 {
    let (mut sum, mut den) = (0.0, 0.0);
    for (v, df) in terms {
        sum += v;
        if v > 0.0 && df > 0.0 {
            den += v * v / df;
        }
    }
    if den > 0.0 {
        sum * sum / den
    } else {
        f64::INFINITY
    }
}

/// A step bias: the replica means at the study's step and of a check (at
/// dt/2, or with the converged scheme at the same step) compared.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StepBias {
    /// value(study's step) − value(check).
    pub difference: f64,
    /// The difference's standard uncertainty, √(u_dt² + u_check²).
    pub u: f64,
    pub df: f64,
    /// Whether the difference exceeds its own 95 % half-width: a bias found.
    pub found: bool,
    /// The bias at the study's step per unit of the difference: 2 for a
    /// first-order scheme against itself at dt/2
    /// ([`FIRST_ORDER_BIAS_PER_DIFFERENCE`]), 1 against a converged scheme.
    pub factor: f64,
}

/// The difference between a value and its check (value − check) whose
/// uncertainty comes from the same replica scatter: √(u² + u_check²) on the
/// value's degrees of freedom (not Welch's: the two are not independent
/// estimates of the scatter).
pub fn check_difference(value: &Interval, check: &Interval) -> Interval {
    Interval {
        value: value.value - check.value,
        u: value.u.hypot(check.u),
        df: value.df,
    }
}

/// The step bias of the coarse value from a difference between dt and
/// dt/2, per unit of that difference: a first-order scheme's error at dt is
/// twice what halving the step removes (Richardson, rᵖ/(rᵖ − 1) with r = 2, p = 1).
pub const FIRST_ORDER_BIAS_PER_DIFFERENCE: f64 = 2.0;

impl StepBias {
    /// The bias of a difference (with its uncertainty) scaled by `factor`:
    /// found where the difference exceeds its own 95 % half-width.
    pub fn from_difference(d: Interval, factor: f64) -> Self {
        StepBias {
            difference: d.value,
            u: d.u,
            df: d.df,
            found: d.value.abs() > t95(d.df) * d.u,
            factor,
        }
    }

    /// The bias of the value at the study's step.
    pub fn bias(&self) -> f64 {
        self.factor * self.difference
    }

    /// `value` with the bias counted: where it was found, it is a
    /// systematic error ([`Self::bias`], its square added to u² with the
    /// square of its own uncertainty); where it was not, it is bounded by
    /// that uncertainty alone. No safety factor either way.
    pub fn applied(&self, value: Interval) -> Interval {
        let u_bias = self.factor * self.u;
        // a found bias is a fixed systematic term (no degrees of freedom of its own)
        let systematic = if self.found { self.bias() * self.bias() } else { 0.0 };
        let u = (value.u * value.u + u_bias * u_bias + systematic).sqrt();
        let df = welch_df(
            [
                (value.u * value.u, value.df),
                (u_bias * u_bias, self.df),
                (systematic, f64::INFINITY),
            ]
            .into_iter(),
        );
        Interval {
            value: value.value,
            u,
            df,
        }
    }
}

/// What a change says.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Verdict {
    /// The 95 % interval excludes zero: the change is `change` ± `half_width` %.
    Changes { change: f64, half_width: f64 },
    /// The whole 95 % interval lies inside ±`threshold` %.
    NoEffect { threshold: f64 },
    /// Neither: about `replicas` replicas would decide it (from the observed
    /// scatter, the half-width shrinking as 1/√R).
    Unresolved { replicas: usize },
}

/// The verdict on a change interval (%), with a practical threshold (%) for
/// "no effect" and the replica count the interval rests on; `fixed_var` is
/// the part of u² more replicas do not shrink (a step bias found).
pub fn verdict(change: &Interval, threshold: f64, replicas: usize, fixed_var: f64) -> Verdict {
    let h = change.half_width();
    let m = change.value.abs();
    // a change too small to matter is no effect, even where resolved
    if m + h < threshold {
        return Verdict::NoEffect { threshold };
    }
    if m > h {
        return Verdict::Changes {
            change: change.value,
            half_width: h,
        };
    }
    Verdict::Unresolved {
        replicas: replicas_needed(change, threshold, replicas, fixed_var),
    }
}

/// The replicas an unresolved change needs: the fewest R' > R for which the
/// observed scatter would give a half-width below |mean| (zero excluded) or
/// below threshold − |mean| (no effect), the scatter's part of u² shrinking
/// as R/R' (`fixed_var` not at all) and the degrees of freedom growing as
/// R'/R. `usize::MAX` when neither is reached by [`MAX_REPLICAS`]: replicas
/// alone cannot decide it.
fn replicas_needed(change: &Interval, threshold: f64, replicas: usize, fixed_var: f64) -> usize {
    let m = change.value.abs();
    let target = m.max(threshold - m);
    let r = replicas.max(2) as f64;
    if target.is_nan() || target <= 0.0 || !change.u.is_finite() {
        return usize::MAX;
    }
    let scatter = (change.u * change.u - fixed_var).max(0.0);
    (replicas + 1..=MAX_REPLICAS)
        .find(|&n| {
            let scale = n as f64 / r;
            t95(change.df * scale) * (fixed_var + scatter / scale).sqrt() < target
        })
        .unwrap_or(usize::MAX)
}

/// Replicas that fall into two distinct blow patterns.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Regimes {
    /// Mean of the lower and of the upper group.
    pub low: f64,
    pub high: f64,
    /// Replicas in the lower and the upper group.
    pub low_count: usize,
    pub high_count: usize,
}

/// The gap between two groups of replicas, in pooled within-group standard
/// deviations, beyond which they are two regimes.
pub const REGIME_GAP_SD: f64 = 6.0;
/// ... and, relative to the mean, beyond which a gap matters at all.
pub const REGIME_GAP_REL: f64 = 0.02;

/// Two regimes among `values` when the largest gap of the sorted values
/// splits them into two groups of at least two replicas each, the gap is
/// wider than [`REGIME_GAP_SD`] pooled within-group standard deviations and
/// wider than [`REGIME_GAP_REL`] of the mean; else `None`.
pub fn regimes(values: &[f64]) -> Option<Regimes> {
    if values.len() < 4 || values.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    let (at, gap) = (2..=v.len() - 2)
        .map(|k| (k, v[k] - v[k - 1]))
        .max_by(|a, b| a.1.total_cmp(&b.1))?;
    let (lo, hi) = v.split_at(at);
    let (ml, sl) = mean_sd(lo)?;
    let (mh, sh) = mean_sd(hi)?;
    let pooled = (((lo.len() - 1) as f64 * sl * sl + (hi.len() - 1) as f64 * sh * sh) / (v.len() - 2) as f64).sqrt();
    let mean = v.iter().sum::<f64>() / v.len() as f64;
    let two = gap > REGIME_GAP_SD * pooled && gap > REGIME_GAP_REL * mean.abs();
    two.then_some(Regimes {
        low: ml,
        high: mh,
        low_count: lo.len(),
        high_count: hi.len(),
    })
}

/// The relative nudge of replica `replica` of a study seeded with `seed`:
/// zero for replica 0 (the configuration as written), else a value of
/// magnitude in [size/2, size] and either sign, drawn by SplitMix64 from
/// (seed, replica) so that it is the same for every variant and operator of
/// the study (common random numbers) and for any thread count.
pub fn replica_nudge(seed: u64, replica: usize, size: f64) -> f64 {
    if replica == 0 {
        return 0.0;
    }
    let mut x = seed ^ (replica as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    x = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = x;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    let u = (z >> 11) as f64 / (1u64 << 53) as f64; // [0, 1)
    let sign = if z & 1 == 0 { -1.0 } else { 1.0 };
    let mag = 0.5 + 0.5 * u;
    sign * size * mag
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn t_quantiles_match_the_table_and_approach_the_normal() {
        assert_eq!(t95(1.0), 12.706);
        assert_eq!(t95(4.0), 2.776);
        assert_eq!(t95(4.7), 2.776); // rounded down: errs wide
        assert!((t95(40.0) - 2.021).abs() < 1e-3);
        assert!((t95(120.0) - 1.980).abs() < 1e-3);
        assert!((t95(1e9) - Z95).abs() < 1e-6);
        assert!(t95(0.5).is_infinite());
        assert!(t95(f64::NAN).is_infinite());
        // monotone decreasing
        let mut last = f64::INFINITY;
        for df in 1..200 {
            let t = t95(df as f64);
            assert!(t < last, "df {df}");
            last = t;
        }
    }

    #[test]
    fn replicas_give_the_mean_and_its_standard_error() {
        let i = of_replicas(&[1.0, 2.0, 3.0, 4.0]).unwrap();
        assert_eq!(i.value, 2.5);
        let sd = (5.0f64 / 3.0).sqrt();
        assert!((i.u - sd / 2.0).abs() < 1e-15);
        assert_eq!(i.df, 3.0);
        assert!((i.half_width() - 3.182 * sd / 2.0).abs() < 1e-12);
        assert!(of_replicas(&[1.0]).is_none());
        assert!(of_replicas(&[1.0, f64::NAN]).is_none());
    }

    #[test]
    fn a_paired_change_cancels_the_common_scatter() {
        // the reference scatters by ±10 %, the variant is exactly 0.6 of it
        let reference = [9.0, 11.0, 10.0, 12.0, 8.0];
        let variant: Vec<f64> = reference.iter().map(|r| 0.6 * r).collect();
        let c = paired_change_pct(&reference, &variant).unwrap();
        assert!((c.value + 40.0).abs() < 1e-12);
        assert!(c.u < 1e-12);
        // unpaired, the same numbers would give a wide interval
        let r = of_replicas(&reference).unwrap();
        let v = of_replicas(&variant).unwrap();
        assert!(r.u / r.value > 0.05 && v.u / v.value > 0.05);
        assert!(paired_change_pct(&reference, &variant[..4]).is_none());
        assert!(paired_change_pct(&[0.0, 1.0], &[1.0, 1.0]).is_none());
    }

    #[test]
    fn the_spread_over_operators_is_not_an_error() {
        let ops = [
            Interval {
                value: -20.0,
                u: 1.0,
                df: 3.0,
            },
            Interval {
                value: -40.0,
                u: 1.0,
                df: 3.0,
            },
            Interval {
                value: -30.0,
                u: 1.0,
                df: 3.0,
            },
        ];
        let s = over_operators(&ops).unwrap();
        assert!((s.mean.value + 30.0).abs() < 1e-12);
        // √(3·1²)/3 = 1/√3: the operators' own errors, not their 10-point spread
        assert!((s.mean.u - 1.0 / 3f64.sqrt()).abs() < 1e-12);
        assert!((s.mean.df - 9.0).abs() < 1e-9);
        assert_eq!((s.min, s.max), (-40.0, -20.0));
        assert!(over_operators(&[]).is_none());
    }

    #[test]
    fn a_step_bias_counts_only_beyond_its_own_uncertainty() {
        let coarse = Interval {
            value: 10.0,
            u: 0.1,
            df: 7.0,
        };
        let noise = Interval {
            value: 10.05,
            u: 0.1,
            df: 7.0,
        };
        let b = StepBias::from_difference(check_difference(&coarse, &noise), FIRST_ORDER_BIAS_PER_DIFFERENCE);
        assert!(!b.found);
        // not found: bounded by its uncertainty (first order: twice the difference's)
        let v = b.applied(coarse);
        assert!((v.u - (0.01f64 + 4.0 * 0.02).sqrt()).abs() < 1e-12);
        // against a converged check, the difference is the bias
        let c = StepBias::from_difference(
            Interval {
                value: 0.05,
                u: 0.1f64.hypot(0.1),
                df: 14.0,
            },
            1.0,
        );
        assert!((c.applied(coarse).u - (0.01f64 + 0.02).sqrt()).abs() < 1e-12);
        let shifted = Interval {
            value: 11.0,
            u: 0.1,
            df: 7.0,
        };
        let b = StepBias::from_difference(check_difference(&coarse, &shifted), FIRST_ORDER_BIAS_PER_DIFFERENCE);
        assert!(b.found);
        // found: the first-order bias at dt, twice what halving removed
        assert_eq!(b.bias(), -2.0);
        let v = b.applied(coarse);
        assert!((v.u - (0.01f64 + 4.0 + 4.0 * 0.02).sqrt()).abs() < 1e-12);
        // the exact value a first-order scheme heads for, 10 + 2·1, is covered
        assert!(v.covers(12.0));
    }

    #[test]
    fn pooling_shares_the_scatter_and_adds_the_degrees_of_freedom() {
        // two operators of two replicas each: sd 1 and sd 3
        let a = Interval {
            value: 1.0,
            u: 1.0 / 2f64.sqrt(),
            df: 1.0,
        };
        let b = Interval {
            value: 2.0,
            u: 3.0 / 2f64.sqrt(),
            df: 1.0,
        };
        let p = pooled(&[a, b]);
        // pooled variance (1 + 9)/2 = 5
        assert!((p[0].u - (5.0f64 / 2.0).sqrt()).abs() < 1e-12 && p[0].df == 2.0);
        assert_eq!((p[0].value, p[1].value), (1.0, 2.0));
        assert_eq!(pooled(&[a]), vec![a]);
    }

    #[test]
    fn three_verdicts() {
        let removes = Interval {
            value: -40.0,
            u: 1.0,
            df: 10.0,
        };
        match verdict(&removes, 5.0, 4, 0.0) {
            Verdict::Changes { change, half_width } => {
                assert_eq!(change, -40.0);
                assert!((half_width - 2.228).abs() < 1e-12);
            }
            v => panic!("{v:?}"),
        }
        let none = Interval {
            value: -0.5,
            u: 1.0,
            df: 10.0,
        };
        assert_eq!(verdict(&none, 5.0, 4, 0.0), Verdict::NoEffect { threshold: 5.0 });
        // resolved, but too small to matter: no effect
        let small = Interval {
            value: -1.0,
            u: 0.2,
            df: 10.0,
        };
        assert_eq!(verdict(&small, 5.0, 4, 0.0), Verdict::NoEffect { threshold: 5.0 });
        let open = Interval {
            value: -3.0,
            u: 2.0,
            df: 10.0,
        };
        // a found bias that no replica shrinks: replicas alone cannot decide
        assert_eq!(
            verdict(&open, 5.0, 4, 3.9),
            Verdict::Unresolved { replicas: usize::MAX }
        );
        match verdict(&open, 5.0, 4, 0.0) {
            Verdict::Unresolved { replicas } => {
                // sd = 2·√4 = 4; with R' replicas u = 4/√R' and df = 10·R'/4:
                // R' = 10 gives t(25)·4/√10 = 2.060·1.265 = 2.61 < 3, R' = 9 gives
                // t(22)·4/3 = 2.074·1.333 = 2.77 < 3, R' = 8: t(20)·√2 = 2.95 < 3,
                // R' = 7: t(17)·4/√7 = 2.110·1.512 = 3.19 > 3
                assert_eq!(replicas, 8);
            }
            v => panic!("{v:?}"),
        }
    }

    #[test]
    fn two_blow_patterns_are_regimes_and_noise_is_not() {
        let two = [6.31, 6.27, 8.70, 6.33, 8.66, 6.30, 8.72, 6.29];
        let r = regimes(&two).unwrap();
        assert_eq!((r.low_count, r.high_count), (5, 3));
        assert!((r.low - 6.3).abs() < 1e-9 && (r.high - 8.693333333333333).abs() < 1e-9);
        let one = [6.31, 6.27, 6.35, 6.33, 6.26, 6.30, 6.37, 6.29];
        assert!(regimes(&one).is_none());
        // one outlier is not a regime
        assert!(regimes(&[6.3, 6.31, 6.29, 6.32, 8.7]).is_none());
    }

    #[test]
    fn nudges_are_seeded_negligible_and_shared() {
        assert_eq!(replica_nudge(7, 0, 1e-7), 0.0);
        let a: Vec<f64> = (1..50).map(|r| replica_nudge(7, r, 1e-7)).collect();
        let b: Vec<f64> = (1..50).map(|r| replica_nudge(7, r, 1e-7)).collect();
        assert_eq!(a, b);
        assert!(a.iter().all(|x| x.abs() >= 0.5e-7 && x.abs() <= 1e-7));
        assert!(a.iter().any(|x| *x > 0.0) && a.iter().any(|x| *x < 0.0));
        let mut sorted = a.clone();
        sorted.sort_by(f64::total_cmp);
        sorted.dedup();
        assert_eq!(sorted.len(), a.len(), "replicas draw distinct nudges");
        assert_ne!(replica_nudge(8, 1, 1e-7), replica_nudge(7, 1, 1e-7));
    }
}
