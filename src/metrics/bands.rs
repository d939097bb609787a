//! One-third-octave band spectrum of the Wh range (ISO 5349-1 Annex A,
//! IEC 61260 base-10 bands, nominal 6.3 Hz to 1250 Hz), unweighted and
//! Wh-weighted, computed from a Hann amplitude spectrum: a band's mean
//! square is the sum of its bins' squared amplitudes over 2 × 1.5 (the sine
//! peak-to-RMS factor and the Hann window's noise bandwidth in bins).

use super::filters::wh;
use super::spectrum::Spectrum;
use super::Xyz;
use serde::{Deserialize, Serialize};

/// Nominal centre frequencies of the bands, Hz (exact centres are 10^(n/10), n = 8 … 31).
pub const NOMINAL_HZ: [f64; 24] = [
    6.3, 8.0, 10.0, 12.5, 16.0, 20.0, 25.0, 31.5, 40.0, 50.0, 63.0, 80.0, 100.0, 125.0, 160.0, 200.0, 250.0, 315.0,
    400.0, 500.0, 630.0, 800.0, 1000.0, 1250.0,
];

/// One band: RMS per axis, unweighted and Wh-weighted, m/s².
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Band {
    /// Nominal centre frequency, Hz.
    pub centre_hz: f64,
    /// Unweighted RMS in the band, m/s².
    pub rms: Xyz,
    /// Wh-weighted RMS in the band, m/s².
    pub wh_rms: Xyz,
}

/// Exact lower and upper edges of band `i` (0 = 6.3 Hz), Hz.
pub fn band_edges(i: usize) -> (f64, f64) {
    let centre = 10f64.powf((8 + i) as f64 / 10.0);
    (centre * 10f64.powf(-0.05), centre * 10f64.powf(0.05))
}

/// The bands whose upper edge lies at or below `valid_hz`, from the three
/// axis spectra; `gain(f)` is the magnitude of any filter the spectra went
/// through (it is divided out).
pub fn third_octave_bands(spectra: [&Spectrum; 3], gain: impl Fn(f64) -> f64, valid_hz: f64) -> Vec<Band> {
    let n_bands = (0..NOMINAL_HZ.len())
        .take_while(|&i| band_edges(i).1 <= valid_hz)
        .count();
    let mut sq = vec![[0.0f64; 3]; n_bands];
    let mut wsq = vec![[0.0f64; 3]; n_bands];
    let top = band_edges(n_bands.max(1) - 1).1;
    let bins = spectra.iter().map(|s| s.amplitude.len()).min().unwrap_or(0);
    for k in 0..bins {
        let f = spectra[0].frequency(k);
        if f < band_edges(0).0 || f >= top || n_bands == 0 {
            continue;
        }
        // band i spans 10^((7.5 + i)/10) … 10^((8.5 + i)/10)
        let i = ((10.0 * f.log10() - 7.5).floor() as usize).min(n_bands - 1);
        let g = gain(f);
        let w = wh::analog_magnitude(f);
        for c in 0..3 {
            let v = spectra[c].amplitude[k] / g;
            sq[i][c] += v * v / 3.0;
            wsq[i][c] += (w * v) * (w * v) / 3.0;
        }
    }
    (0..n_bands)
        .map(|i| Band {
            centre_hz: NOMINAL_HZ[i],
            rms: Xyz::from_array(sq[i].map(f64::sqrt)),
            wh_rms: Xyz::from_array(wsq[i].map(f64::sqrt)),
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metrics::amplitude_spectrum;

    #[test]
    fn edges_are_contiguous_and_centred_on_the_nominal_values() {
        for i in 0..NOMINAL_HZ.len() {
            let (lo, hi) = band_edges(i);
            assert!(((lo * hi).sqrt() / NOMINAL_HZ[i] - 1.0).abs() < 0.03, "{i}");
            if i > 0 {
                assert!((band_edges(i - 1).1 - lo).abs() < 1e-9);
            }
        }
        assert!((band_edges(23).1 - 1412.5).abs() < 1.0);
    }

    #[test]
    fn a_sine_lands_in_its_band_with_its_rms_and_weight() {
        let fs = 8000.0;
        let n = 40_000;
        let (f, a) = (100.0, 3.0);
        let x: Vec<f64> = (0..n)
            .map(|i| a * (2.0 * std::f64::consts::PI * f * i as f64 / fs).sin())
            .collect();
        let s = amplitude_spectrum(&x, fs, 2000.0);
        let bands = third_octave_bands([&s, &s, &s], |_| 1.0, 1500.0);
        assert_eq!(bands.len(), 24);
        let b = bands.iter().find(|b| b.centre_hz == 100.0).unwrap();
        let rms = a / 2f64.sqrt();
        assert!((b.rms.x / rms - 1.0).abs() < 0.01, "{}", b.rms.x);
        assert!((b.wh_rms.x / (rms * wh::analog_magnitude(100.0)) - 1.0).abs() < 0.01);
        // the other bands hold (almost) nothing
        let rest: f64 = bands
            .iter()
            .filter(|b| b.centre_hz != 100.0)
            .map(|b| b.rms.x.powi(2))
            .sum();
        assert!(rest.sqrt() < 0.01 * rms, "{rest}");
        // a gain is divided out; bands above the valid range are left out
        let halved = third_octave_bands([&s, &s, &s], |_| 0.5, 300.0);
        assert_eq!(halved.len(), 17);
        assert!((halved[12].rms.x / (2.0 * rms) - 1.0).abs() < 0.01);
    }
}
