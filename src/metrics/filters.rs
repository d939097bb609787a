//! Digital filters for the metrics: biquads from analog prototypes by the
//! pre-warped bilinear transform, the ISO 8041 Wh weighting, Butterworth
//! low-passes, and the rate changers that keep the weighting accurate at any
//! sampling rate (CIC-2 decimation above, windowed-sinc interpolation below).

use crate::lanes::Real;
use std::f64::consts::PI;

/// A second-order section in transposed direct form II.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Biquad {
    b: [f64; 3],
    a: [f64; 2],
    z: [f64; 2],
}

impl Biquad {
    /// Discretises H(s) = (n0 + n1 s + n2 s²)/(d0 + d1 s + d2 s²) at `fs` Hz
    /// with the bilinear transform pre-warped at `f_warp` Hz.
    pub fn bilinear(num: [f64; 3], den: [f64; 3], fs: f64, f_warp: f64) -> Self {
        let w = 2.0 * PI * f_warp;
        let c = w / (w / (2.0 * fs)).tan();
        let c2 = c * c;
        let bz = [
            num[0] + num[1] * c + num[2] * c2,
            2.0 * num[0] - 2.0 * num[2] * c2,
            num[0] - num[1] * c + num[2] * c2,
        ];
        let az = [
            den[0] + den[1] * c + den[2] * c2,
            2.0 * den[0] - 2.0 * den[2] * c2,
            den[0] - den[1] * c + den[2] * c2,
        ];
        Self {
            b: [bz[0] / az[0], bz[1] / az[0], bz[2] / az[0]],
            a: [az[1] / az[0], az[2] / az[0]],
            z: [0.0; 2],
        }
    }

    /// Filters one sample.
    #[inline(always)]
    pub fn process(&mut self, x: f64) -> f64 {
        let y = self.b[0] * x + self.z[0];
        self.z[0] = self.b[1] * x - self.a[0] * y + self.z[1];
        self.z[1] = self.b[2] * x - self.a[1] * y;
        y
    }

    /// |H(e^{jωT})| at `f` Hz for sampling rate `fs`.
    pub fn magnitude(&self, f: f64, fs: f64) -> f64 {
        let w = 2.0 * PI * f / fs;
        let (c1, s1) = (w.cos(), -w.sin());
        let (c2, s2) = ((2.0 * w).cos(), -(2.0 * w).sin());
        let nr = self.b[0] + self.b[1] * c1 + self.b[2] * c2;
        let ni = self.b[1] * s1 + self.b[2] * s2;
        let dr = 1.0 + self.a[0] * c1 + self.a[1] * c2;
        let di = self.a[0] * s1 + self.a[1] * s2;
        ((nr * nr + ni * ni) / (dr * dr + di * di)).sqrt()
    }
}

/// One biquad applied to the three axes (same coefficients, a state per
/// axis), in any number type [`Real`]: with [`crate::lanes::Lanes`] the
/// axes of several runs at once. Each axis of each lane computes exactly
/// what [`Biquad::process`] computes (products are commutative in IEEE
/// arithmetic, so `x·b` is `b·x` to the bit).
#[derive(Debug, Clone, PartialEq)]
pub struct BiquadBank<T: Real = f64> {
    b: [f64; 3],
    a: [f64; 2],
    z0: [T; 3],
    z1: [T; 3],
}

impl<T: Real> BiquadBank<T> {
    pub fn new(q: &Biquad) -> Self {
        Self {
            b: q.b,
            a: q.a,
            z0: [T::zero(); 3],
            z1: [T::zero(); 3],
        }
    }

    #[inline(always)]
    pub fn process(&mut self, x: [T; 3]) -> [T; 3] {
        let mut y = [T::zero(); 3];
        for c in 0..3 {
            y[c] = x[c] * self.b[0] + self.z0[c];
            self.z0[c] = x[c] * self.b[1] - y[c] * self.a[0] + self.z1[c];
            self.z1[c] = x[c] * self.b[2] - y[c] * self.a[1];
        }
        y
    }
}

/// A cascade of biquads applied to the three axes.
#[derive(Debug, Clone, PartialEq)]
pub struct Cascade<const N: usize, T: Real = f64> {
    sections: [BiquadBank<T>; N],
}

impl<const N: usize, T: Real> Cascade<N, T> {
    pub fn new(sections: &[Biquad; N]) -> Self {
        Self {
            sections: std::array::from_fn(|k| BiquadBank::new(&sections[k])),
        }
    }

    #[inline(always)]
    pub fn process(&mut self, mut x: [T; 3]) -> [T; 3] {
        for s in self.sections.iter_mut() {
            x = s.process(x);
        }
        x
    }
}

/// ISO 8041 / ISO 5349-1 Wh: band limits and a-v transition.
pub mod wh {
    /// High-pass band limit f1 = 10^0.8 Hz.
    pub fn f1() -> f64 {
        10f64.powf(0.8)
    }
    /// Low-pass band limit f2 = 10^3.1 Hz.
    pub fn f2() -> f64 {
        10f64.powf(3.1)
    }
    /// a-v transition f3 = f4 = 100/(2π) Hz.
    pub fn f4() -> f64 {
        100.0 / (2.0 * std::f64::consts::PI)
    }
    /// Resonance quality of the a-v transition.
    pub const Q4: f64 = 0.64;
    /// Band-limiting quality factor 1/√2.
    pub const Q_BAND: f64 = std::f64::consts::FRAC_1_SQRT_2;

    /// |Wh(j2πf)| of the analog definition.
    pub fn analog_magnitude(f: f64) -> f64 {
        let s = |w: f64| num_complex(0.0, w);
        let w = 2.0 * std::f64::consts::PI * f;
        let w1 = 2.0 * std::f64::consts::PI * f1();
        let w2 = 2.0 * std::f64::consts::PI * f2();
        let w4 = 2.0 * std::f64::consts::PI * f4();
        let jw = s(w);
        let hh = div(
            mul(jw, jw),
            add(add(mul(jw, jw), scale(jw, w1 / Q_BAND)), (w1 * w1, 0.0)),
        );
        let hl = div(
            (w2 * w2, 0.0),
            add(add(mul(jw, jw), scale(jw, w2 / Q_BAND)), (w2 * w2, 0.0)),
        );
        let ht = div(
            add((1.0, 0.0), scale(jw, 1.0 / w4)),
            add(
                add((1.0, 0.0), scale(jw, 1.0 / (Q4 * w4))),
                scale(mul(jw, jw), 1.0 / (w4 * w4)),
            ),
        );
        abs(mul(mul(hh, hl), ht))
    }

    type C = (f64, f64);
    fn num_complex(re: f64, im: f64) -> C {
        (re, im)
    }
    fn add(a: C, b: C) -> C {
        (a.0 + b.0, a.1 + b.1)
    }
    fn mul(a: C, b: C) -> C {
        (a.0 * b.0 - a.1 * b.1, a.0 * b.1 + a.1 * b.0)
    }
    fn scale(a: C, k: f64) -> C {
        (a.0 * k, a.1 * k)
    }
    fn div(a: C, b: C) -> C {
        let d = b.0 * b.0 + b.1 * b.1;
        ((a.0 * b.0 + a.1 * b.1) / d, (a.1 * b.0 - a.0 * b.1) / d)
    }
    fn abs(a: C) -> f64 {
        (a.0 * a.0 + a.1 * a.1).sqrt()
    }
}

/// The Wh weighting as three biquads at sampling rate `fs` (each section
/// pre-warped at its own corner).
#[derive(Debug, Clone, PartialEq)]
pub struct WhFilter {
    sections: [Biquad; 3],
}

impl WhFilter {
    pub fn new(fs: f64) -> Self {
        let w1 = 2.0 * PI * wh::f1();
        let w2 = 2.0 * PI * wh::f2();
        let w4 = 2.0 * PI * wh::f4();
        let q = wh::Q_BAND;
        let hp = Biquad::bilinear([0.0, 0.0, 1.0], [w1 * w1, w1 / q, 1.0], fs, wh::f1());
        let lp = Biquad::bilinear([w2 * w2, 0.0, 0.0], [w2 * w2, w2 / q, 1.0], fs, wh::f2());
        let av = Biquad::bilinear(
            [1.0, 1.0 / w4, 0.0],
            [1.0, 1.0 / (wh::Q4 * w4), 1.0 / (w4 * w4)],
            fs,
            wh::f4(),
        );
        Self { sections: [hp, lp, av] }
    }

    #[inline(always)]
    pub fn process(&mut self, x: f64) -> f64 {
        let y = self.sections[0].process(x);
        let y = self.sections[1].process(y);
        self.sections[2].process(y)
    }

    pub fn magnitude(&self, f: f64, fs: f64) -> f64 {
        self.sections.iter().map(|s| s.magnitude(f, fs)).product()
    }

    /// The same filter for the three axes.
    pub fn bank<T: Real>(&self) -> Cascade<3, T> {
        Cascade::new(&self.sections)
    }
}

/// A 4th-order Butterworth low-pass (two biquads) at `fc` Hz.
#[derive(Debug, Clone, PartialEq)]
pub struct Butterworth4 {
    sections: [Biquad; 2],
}

impl Butterworth4 {
    pub fn new(fc: f64, fs: f64) -> Self {
        let w = 2.0 * PI * fc;
        let q1 = 1.0 / (2.0 * (PI / 8.0).cos());
        let q2 = 1.0 / (2.0 * (3.0 * PI / 8.0).cos());
        let sec = |q: f64| Biquad::bilinear([w * w, 0.0, 0.0], [w * w, w / q, 1.0], fs, fc);
        Self {
            sections: [sec(q1), sec(q2)],
        }
    }

    #[inline(always)]
    pub fn process(&mut self, x: f64) -> f64 {
        let y = self.sections[0].process(x);
        self.sections[1].process(y)
    }

    /// |H(e^{j2πf/fs})| of the digital filter at `f` Hz.
    pub fn magnitude(&self, f: f64, fs: f64) -> f64 {
        self.sections.iter().map(|s| s.magnitude(f, fs)).product()
    }

    /// The same filter for the three axes.
    pub fn bank<T: Real>(&self) -> Cascade<2, T> {
        Cascade::new(&self.sections)
    }
}

/// Lowest and highest rate at which the weighting filters run; inputs above
/// are decimated into this band, inputs below interpolated.
pub const PROC_RATE_MIN_HZ: f64 = 40_000.0;

/// Largest decimation factor (block length of the CIC-2 stage).
pub const MAX_BLOCK: usize = 128;

/// 0, 1, 2, … as floats: the CIC-2 position weights.
static BLOCK_INDEX: [f64; MAX_BLOCK] = {
    let mut a = [0.0; MAX_BLOCK];
    let mut k = 0;
    while k < MAX_BLOCK {
        a[k] = k as f64;
        k += 1;
    }
    a
};

/// How an input rate is brought to the processing rate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RateChange {
    /// Decimate by this factor (CIC-2, i.e. two cascaded block averages).
    Decimate(usize),
    /// Run at the input rate.
    None,
    /// Interpolate by this factor (Kaiser-windowed sinc).
    Interpolate(usize),
}

impl RateChange {
    pub fn for_rate(fs: f64) -> Self {
        if fs >= 2.0 * PROC_RATE_MIN_HZ {
            RateChange::Decimate(((fs / PROC_RATE_MIN_HZ).floor() as usize).min(MAX_BLOCK))
        } else if fs >= PROC_RATE_MIN_HZ {
            RateChange::None
        } else {
            RateChange::Interpolate((PROC_RATE_MIN_HZ / fs).ceil() as usize)
        }
    }

    /// The processing rate for input rate `fs`.
    pub fn output_rate(&self, fs: f64) -> f64 {
        match *self {
            RateChange::Decimate(m) => fs / m as f64,
            RateChange::None => fs,
            RateChange::Interpolate(l) => fs * l as f64,
        }
    }
}

/// CIC-2 decimator for three channels: the output is the triangular-weighted
/// mean of the last 2M-1 inputs, emitted once every M inputs. Sums restart
/// every block, so there is no floating-point drift.
#[derive(Debug, Clone, PartialEq)]
pub struct Cic2<T: Real = f64> {
    m: usize,
    k: usize,
    s: [T; 3],
    t: [T; 3],
    prev_tail: [T; 3],
    norm: f64,
}

impl<T: Real> Cic2<T> {
    pub fn new(m: usize) -> Self {
        Self {
            m,
            k: 0,
            s: [T::zero(); 3],
            t: [T::zero(); 3],
            prev_tail: [T::zero(); 3],
            norm: 1.0 / (m as f64 * m as f64),
        }
    }

    /// Reduces one whole block of `n` = M samples per channel (channel-major)
    /// to the decimated sample.
    #[inline(always)]
    pub fn push_block(&mut self, blk: &[[T; MAX_BLOCK]; 3], n: usize) -> [T; 3] {
        debug_assert_eq!(n, self.m);
        let m = self.m as f64;
        let w = &BLOCK_INDEX[..n];
        let mut out = [T::zero(); 3];
        for c in 0..3 {
            let (mut s, mut t) = ([T::zero(); 4], [T::zero(); 4]);
            let x = &blk[c][..n];
            let (xc, wc) = (x.chunks_exact(4), w.chunks_exact(4));
            let (xr, wr) = (xc.remainder(), wc.remainder());
            for (xs, ws) in xc.zip(wc) {
                for j in 0..4 {
                    s[j] += xs[j];
                    t[j] += xs[j] * ws[j];
                }
            }
            for (xv, wv) in xr.iter().zip(wr) {
                s[0] += *xv;
                t[0] += *xv * *wv;
            }
            let s = (s[0] + s[1]) + (s[2] + s[3]);
            let t = (t[0] + t[1]) + (t[2] + t[3]);
            out[c] = (s * m - t + self.prev_tail[c]) * self.norm;
            self.prev_tail[c] = t;
        }
        out
    }

    /// Pushes one sample; returns the decimated sample at the end of a block.
    #[inline(always)]
    pub fn push(&mut self, x: [T; 3]) -> Option<[T; 3]> {
        let kf = self.k as f64;
        for c in 0..3 {
            self.s[c] += x[c];
            self.t[c] += x[c] * kf;
        }
        self.k += 1;
        if self.k < self.m {
            return None;
        }
        let mut out = [T::zero(); 3];
        let m = self.m as f64;
        for c in 0..3 {
            // triangular weights: M-k on this block, k on the previous one
            out[c] = (self.s[c] * m - self.t[c] + self.prev_tail[c]) * self.norm;
            self.prev_tail[c] = self.t[c];
            self.s[c] = T::zero();
            self.t[c] = T::zero();
        }
        self.k = 0;
        Some(out)
    }
}

/// Symmetric 3-tap equaliser y = -a·x[n-2] + (1+2a)·x[n-1] - a·x[n] with
/// a = 1/6, for three channels: unit gain at DC, gain 1 + (ωT)²/6 + O(ω⁴),
/// which cancels the 2·(ωT)²/6… droop of the CIC-2 stage to second order.
/// Delays by one sample.
#[derive(Debug, Clone, PartialEq)]
pub struct DroopCompensator<T: Real = f64> {
    x1: [T; 3],
    x2: [T; 3],
}

const DROOP_A: f64 = 1.0 / 6.0;

impl<T: Real> DroopCompensator<T> {
    pub fn new() -> Self {
        Self {
            x1: [T::zero(); 3],
            x2: [T::zero(); 3],
        }
    }

    #[inline(always)]
    pub fn process(&mut self, x: [T; 3]) -> [T; 3] {
        let mut y = [T::zero(); 3];
        for c in 0..3 {
            y[c] = self.x1[c] * (1.0 + 2.0 * DROOP_A) - (self.x2[c] + x[c]) * DROOP_A;
            self.x2[c] = self.x1[c];
            self.x1[c] = x[c];
        }
        y
    }
}

impl<T: Real> Default for DroopCompensator<T> {
    fn default() -> Self {
        Self::new()
    }
}

/// Polyphase interpolator by an integer factor for three channels
/// (Kaiser-windowed sinc, cut-off at the input Nyquist frequency).
#[derive(Debug, Clone, PartialEq)]
pub struct Interpolator<T: Real = f64> {
    l: usize,
    taps_per_phase: usize,
    /// phase-major coefficients: h[p * taps + j]
    h: Vec<f64>,
    /// ring buffer of the last `taps_per_phase` inputs per channel
    hist: [Vec<T>; 3],
    pos: usize,
}

/// Input samples on each side of the interpolation kernel.
const INTERP_HALF: usize = 24;
const KAISER_BETA: f64 = 9.0;

impl<T: Real> Interpolator<T> {
    pub fn new(l: usize) -> Self {
        let taps = 2 * INTERP_HALF;
        let n = taps * l;
        let center = (n as f64 - 1.0) / 2.0;
        let i0b = bessel_i0(KAISER_BETA);
        let mut proto = vec![0.0; n];
        for (i, v) in proto.iter_mut().enumerate() {
            let x = (i as f64 - center) / l as f64; // in input samples
            let sinc = if x.abs() < 1e-12 {
                1.0
            } else {
                (PI * x).sin() / (PI * x)
            };
            let r = (i as f64 - center) / center;
            let win = bessel_i0(KAISER_BETA * (1.0 - r * r).max(0.0).sqrt()) / i0b;
            *v = sinc * win;
        }
        // normalise each phase to unit DC gain (exact DC, no ripple at DC)
        let mut h = vec![0.0; n];
        for p in 0..l {
            let sum: f64 = (0..taps).map(|j| proto[p + j * l]).sum();
            for j in 0..taps {
                h[p * taps + j] = proto[p + j * l] / sum;
            }
        }
        Self {
            l,
            taps_per_phase: taps,
            h,
            hist: std::array::from_fn(|_| vec![T::zero(); taps]),
            pos: 0,
        }
    }

    /// Pushes one input sample and hands the `l` output samples to `out`.
    #[inline]
    pub fn push(&mut self, x: [T; 3], mut out: impl FnMut([T; 3])) {
        let taps = self.taps_per_phase;
        for (c, hist) in self.hist.iter_mut().enumerate() {
            hist[self.pos] = x[c];
        }
        self.pos = (self.pos + 1) % taps;
        // oldest-first ordering of a symmetric kernel: phase p is the output
        // at fraction (l-1-p)/l, so walk the phases backwards
        for p in (0..self.l).rev() {
            let coef = &self.h[p * taps..(p + 1) * taps];
            let mut y = [T::zero(); 3];
            // newest sample pairs with the highest-index tap of the phase
            for (j, &cj) in coef.iter().enumerate() {
                let idx = (self.pos + j) % taps;
                for c in 0..3 {
                    y[c] += self.hist[c][idx] * cj;
                }
            }
            out(y);
        }
    }
}

fn bessel_i0(x: f64) -> f64 {
    let mut sum = 1.0;
    let mut term = 1.0;
    let q = x * x / 4.0;
    for k in 1..200 {
        term *= q / (k as f64 * k as f64);
        sum += term;
        if term < sum * 1e-17 {
            break;
        }
    }
    sum
}

#[cfg(test)]
mod tests {
    use super::*;

    /// ISO 5349-1:2001 Table A.2, Wh weighting factors at the one-third-octave
    /// band centres 10^(n/10) Hz, n = 8 (6.3 Hz) … 31 (1250 Hz).
    const ISO_WH_TABLE: [(i32, f64); 24] = [
        (8, 0.727),
        (9, 0.873),
        (10, 0.951),
        (11, 0.958),
        (12, 0.896),
        (13, 0.782),
        (14, 0.647),
        (15, 0.519),
        (16, 0.411),
        (17, 0.324),
        (18, 0.256),
        (19, 0.202),
        (20, 0.160),
        (21, 0.127),
        (22, 0.101),
        (23, 0.0799),
        (24, 0.0634),
        (25, 0.0503),
        (26, 0.0398),
        (27, 0.0314),
        (28, 0.0245),
        (29, 0.0186),
        (30, 0.0135),
        (31, 0.00894),
    ];

    #[test]
    fn analog_wh_matches_the_iso_table() {
        assert!((wh::analog_magnitude(500.0 / (2.0 * PI)) - 0.2020).abs() < 5e-5);
        for (n, v) in ISO_WH_TABLE {
            let f = 10f64.powf(n as f64 / 10.0);
            let m = wh::analog_magnitude(f);
            assert!((m - v).abs() / v < 0.006, "band {n} ({f:.2} Hz): {m} vs table {v}");
        }
    }

    #[test]
    fn digital_wh_follows_the_analog_definition() {
        for fs in [PROC_RATE_MIN_HZ, 50_000.0, 79_000.0] {
            let w = WhFilter::new(fs);
            assert!((w.magnitude(500.0 / (2.0 * PI), fs) - 0.2020).abs() < 2e-4);
            for (n, _) in ISO_WH_TABLE {
                let f = 10f64.powf(n as f64 / 10.0);
                let (d, a) = (w.magnitude(f, fs), wh::analog_magnitude(f));
                assert!((d - a).abs() / a < 0.004, "fs {fs}, {f} Hz: {d} vs {a}");
            }
        }
    }

    #[test]
    fn butterworth_is_minus_3db_at_cutoff_and_flat_below() {
        let fs = 80_000.0;
        let b = Butterworth4::new(1000.0, fs);
        let m = b.sections.iter().map(|s| s.magnitude(1000.0, fs)).product::<f64>();
        assert!((m - std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-9);
        let m = b.sections.iter().map(|s| s.magnitude(200.0, fs)).product::<f64>();
        assert!((m - 1.0).abs() < 1e-4);
    }

    #[test]
    fn a_bank_computes_what_the_scalar_filter_computes() {
        let fs = 40_000.0;
        let mut scalar = [WhFilter::new(fs), WhFilter::new(fs), WhFilter::new(fs)];
        let mut bank = WhFilter::new(fs).bank::<f64>();
        for i in 0..5000 {
            let t = i as f64 / fs;
            let x = [(300.0 * t).sin(), (31.0 * t).cos(), ((i * 7919) % 97) as f64];
            let y = bank.process(x);
            for c in 0..3 {
                assert_eq!(y[c], scalar[c].process(x[c]));
            }
        }
    }

    #[test]
    fn cic2_passes_dc_and_a_ramp_exactly() {
        let mut c = Cic2::new(10);
        let mut outs = vec![];
        for i in 0..100 {
            if let Some(o) = c.push([1.0, i as f64, -2.0]) {
                outs.push(o);
            }
        }
        assert_eq!(outs.len(), 10);
        for o in &outs[1..] {
            assert!((o[0] - 1.0).abs() < 1e-12 && (o[2] + 2.0).abs() < 1e-12);
        }
        // a ramp is delayed by (M-1) samples (centre of the 2M-1 window)
        assert!((outs[5][1] - (59.0 - 9.0)).abs() < 1e-9, "{:?}", outs[5]);
    }

    #[test]
    fn interpolator_preserves_a_sine_below_a_quarter_of_the_rate() {
        let fs = 10_000.0;
        let l = 8;
        let mut ip = Interpolator::new(l);
        let f = 1250.0;
        let mut out = vec![];
        for i in 0..4000 {
            let x = (2.0 * PI * f * i as f64 / fs).sin();
            ip.push([x, 0.0, 1.0], |y| out.push(y));
        }
        let tail = &out[out.len() / 2..];
        let rms = (tail.iter().map(|y| y[0] * y[0]).sum::<f64>() / tail.len() as f64).sqrt();
        assert!((rms * 2f64.sqrt() - 1.0).abs() < 1e-3, "rms {rms}");
        assert!(tail.iter().all(|y| (y[2] - 1.0).abs() < 1e-12));
    }
}
