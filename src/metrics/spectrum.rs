//! One-sided amplitude spectra (Hann window, rustfft) and their dominant peaks.

use rustfft::{num_complex::Complex, FftPlanner};
use serde::{Deserialize, Serialize};

/// One-sided amplitude spectrum: `amplitude[k]` at `k·df` Hz, scaled so that
/// a sine of amplitude A shows a peak of A.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Spectrum {
    /// Bin spacing, Hz.
    pub df: f64,
    /// Amplitude per bin, in the unit of the signal (m/s²).
    pub amplitude: Vec<f64>,
}

impl Spectrum {
    pub fn frequency(&self, k: usize) -> f64 {
        k as f64 * self.df
    }
}

/// A spectral peak.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Peak {
    pub frequency_hz: f64,
    pub amplitude: f64,
}

/// Amplitude spectrum of `x` sampled at `fs`, mean removed, Hann-windowed,
/// kept up to `max_hz`.
pub fn amplitude_spectrum(x: &[f64], fs: f64, max_hz: f64) -> Spectrum {
    let n = x.len();
    if n < 2 {
        return Spectrum {
            df: fs,
            amplitude: vec![],
        };
    }
    let mean = x.iter().sum::<f64>() / n as f64;
    let denom = (n - 1) as f64;
    let mut wsum = 0.0;
    let mut buf: Vec<Complex<f64>> = x
        .iter()
        .enumerate()
        .map(|(i, &v)| {
            let w = 0.5 - 0.5 * (2.0 * std::f64::consts::PI * i as f64 / denom).cos();
            wsum += w;
            Complex::new((v - mean) * w, 0.0)
        })
        .collect();
    FftPlanner::new().plan_fft_forward(n).process(&mut buf);
    let df = fs / n as f64;
    let keep = ((max_hz / df).floor() as usize + 1).min(n / 2 + 1);
    let amplitude = buf[..keep]
        .iter()
        .enumerate()
        .map(|(k, c)| c.norm() * if k == 0 { 1.0 } else { 2.0 } / wsum)
        .collect();
    Spectrum { df, amplitude }
}

/// Peaks weaker than this share of the strongest bin in range are ignored.
pub const PEAK_FLOOR: f64 = 0.02;

/// The `n` strongest local maxima between `min_hz` and `max_hz` (a maximum
/// must dominate ±2 Hz around it), strongest first, with the frequency
/// refined by parabolic interpolation.
pub fn dominant_peaks(s: &Spectrum, min_hz: f64, max_hz: f64, n: usize) -> Vec<Peak> {
    let a = &s.amplitude;
    if a.len() < 3 {
        return vec![];
    }
    let half = ((2.0 / s.df).ceil() as usize).max(1);
    let lo = ((min_hz / s.df).ceil() as usize).max(1);
    let hi = ((max_hz / s.df).floor() as usize).min(a.len() - 2);
    let floor = PEAK_FLOOR * a[lo.min(hi)..=hi].iter().cloned().fold(0.0, f64::max);
    let mut peaks = Vec::new();
    for k in lo..=hi {
        let from = k.saturating_sub(half);
        let to = (k + half).min(a.len() - 1);
        let is_max = (from..=to).all(|j| j == k || a[j] < a[k] || (a[j] == a[k] && j > k));
        if !is_max || a[k] <= floor {
            continue;
        }
        let (l, c, r) = (a[k - 1], a[k], a[k + 1]);
        let d = l - 2.0 * c + r;
        let off = if d != 0.0 {
            (0.5 * (l - r) / d).clamp(-0.5, 0.5)
        } else {
            0.0
        };
        peaks.push(Peak {
            frequency_hz: (k as f64 + off) * s.df,
            amplitude: c - 0.25 * (l - r) * off,
        });
    }
    peaks.sort_by(|p, q| q.amplitude.total_cmp(&p.amplitude));
    peaks.truncate(n);
    peaks
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hann_amplitude_is_calibrated() {
        let fs = 1000.0;
        let x: Vec<f64> = (0..10_000)
            .map(|i| 1.0 + 3.0 * (2.0 * std::f64::consts::PI * 50.0 * i as f64 / fs).cos())
            .collect();
        let s = amplitude_spectrum(&x, fs, 200.0);
        assert!((s.df - 0.1).abs() < 1e-12);
        assert!((s.amplitude[500] - 3.0).abs() < 1e-3, "{}", s.amplitude[500]);
        assert!(s.amplitude[0] < 1e-3, "mean removed: {}", s.amplitude[0]);
        let p = dominant_peaks(&s, 2.0, 200.0, 3);
        assert_eq!(p.len(), 1);
        assert!((p[0].frequency_hz - 50.0).abs() < 1e-6);
    }
}
