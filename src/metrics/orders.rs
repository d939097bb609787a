//! Spectra by order of the blow rate: a channel's complex spectrum (Hann
//! window, power-normalised), the half-order bands of a blow train, the
//! projection of parts on their total in each band (parts that sum to the
//! total in time project to the total's RMS, to rounding), the RMS ratio of
//! two signals at a band's line, and a mount's stiffness, inertia and
//! damping fitted to its dynamic stiffness measured at the lines.
//!
//! A blow train at f_b has its lines at the whole orders k·f_b; in the
//! regime where every second blow differs, also at the half orders. The
//! bands are centred on the half orders j·f_b/2 and are f_b/2 wide, so they
//! tile the spectrum from f_b/4 up and each line falls in the middle of one.

use rustfft::{num_complex::Complex, FftPlanner};
use serde::{Deserialize, Serialize};

/// A channel's one-sided complex spectrum, mean removed, Hann-windowed and
/// scaled so that the sum of |X_k|² over the bins is the channel's mean
/// square (Parseval with the window's power): the mean square in a band is
/// the sum over its bins.
#[derive(Debug, Clone, PartialEq)]
pub struct ComplexSpectrum {
    /// Bin spacing, Hz.
    pub df: f64,
    pub bins: Vec<Complex<f64>>,
}

impl ComplexSpectrum {
    /// The spectrum of `x` sampled at `fs` Hz.
    pub fn of(x: &[f64], fs: f64) -> Self {
        let n = x.len();
        if n < 4 {
            return Self { df: fs, bins: vec![] };
        }
        let mean = x.iter().sum::<f64>() / n as f64;
        let denom = (n - 1) as f64;
        let mut wsq = 0.0;
        let mut buf: Vec<Complex<f64>> = x
            .iter()
            .enumerate()
            .map(|(i, &v)| {
                let w = 0.5 - 0.5 * (2.0 * std::f64::consts::PI * i as f64 / denom).cos();
                wsq += w * w;
                Complex::new((v - mean) * w, 0.0)
            })
            .collect();
        FftPlanner::new().plan_fft_forward(n).process(&mut buf);
        // one-sided: the positive bins carry the negative ones' power too
        let scale = (2.0 / (n as f64 * wsq)).sqrt();
        buf.truncate(n / 2 + 1);
        for c in buf.iter_mut() {
            *c *= scale;
        }
        buf[0] = Complex::new(0.0, 0.0);
        Self {
            df: fs / n as f64,
            bins: buf,
        }
    }

    fn range(&self, band: &OrderBand) -> std::ops::Range<usize> {
        let lo = ((band.lo_hz / self.df).ceil() as usize).min(self.bins.len());
        let hi = ((band.hi_hz / self.df).ceil() as usize).clamp(lo, self.bins.len());
        lo..hi
    }
}

/// One band of a blow train's spectrum: order j/2 of the blow rate, from
/// `lo_hz` (included) to `hi_hz` (excluded).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct OrderBand {
    /// The order: 0.5, 1, 1.5, 2, … times the blow rate.
    pub order: f64,
    /// Its line, order × blow rate, Hz.
    pub hz: f64,
    pub lo_hz: f64,
    pub hi_hz: f64,
}

/// The half-order bands of a blow train at `blow_hz` whose lines lie at
/// or below `max_hz` (none for a rate that is not positive).
pub fn order_bands(blow_hz: f64, max_hz: f64) -> Vec<OrderBand> {
    if !(blow_hz > 0.0 && blow_hz.is_finite()) {
        return vec![];
    }
    let half = 0.5 * blow_hz;
    (1..)
        .map(|j| (0.5 * j as f64, j as f64 * half))
        .take_while(|(_, hz)| *hz <= max_hz)
        .map(|(order, hz)| OrderBand {
            // exact halves, so that bands of runs at other rates match by order
            order,
            hz,
            lo_hz: hz - 0.5 * half,
            hi_hz: hz + 0.5 * half,
        })
        .collect()
}

/// The RMS of `x` in `band`, each bin weighted by `weight(f)`.
pub fn band_rms(x: &ComplexSpectrum, band: &OrderBand, weight: &dyn Fn(f64) -> f64) -> f64 {
    x.range(band)
        .map(|k| x.bins[k].norm_sqr() * weight(k as f64 * x.df).powi(2))
        .sum::<f64>()
        .sqrt()
}

/// The total's weighted RMS in `band` and each part's projection on it:
/// Σ_k w_k²·Re(P_k·conj(X_k)) / RMS, so that parts whose sum is the total
/// project to the total's RMS (a part that cancels others projects below 0).
pub fn projections(
    total: &ComplexSpectrum,
    parts: &[&ComplexSpectrum],
    band: &OrderBand,
    weight: &dyn Fn(f64) -> f64,
) -> (f64, Vec<f64>) {
    let rms = band_rms(total, band, weight);
    let range = total.range(band);
    let parts = parts
        .iter()
        .map(|p| {
            if rms == 0.0 {
                return 0.0;
            }
            range
                .clone()
                .map(|k| weight(k as f64 * total.df).powi(2) * (p.bins[k] * total.bins[k].conj()).re)
                .sum::<f64>()
                / rms
        })
        .collect();
    (rms, parts)
}

/// The bins of `x`'s line in `band`: its strongest bin there and the bins
/// within `half_width_hz` of it, inside the band (empty for an empty band).
pub fn line_range(x: &ComplexSpectrum, band: &OrderBand, half_width_hz: f64) -> std::ops::Range<usize> {
    let r = x.range(band);
    let Some(peak) = r
        .clone()
        .max_by(|a, b| x.bins[*a].norm_sqr().total_cmp(&x.bins[*b].norm_sqr()))
    else {
        return r;
    };
    let w = (half_width_hz / x.df).round() as usize;
    peak.saturating_sub(w).max(r.start)..(peak + w + 1).min(r.end)
}

/// The RMS of `x` over `bins`, each weighted by `weight(f)`.
pub fn range_rms(x: &ComplexSpectrum, bins: std::ops::Range<usize>, weight: &dyn Fn(f64) -> f64) -> f64 {
    bins.map(|k| x.bins[k].norm_sqr() * weight(k as f64 * x.df).powi(2))
        .sum::<f64>()
        .sqrt()
}

/// The power-weighted mean frequency of `x` over `bins`, Hz (`None` without power).
pub fn centroid_hz(x: &ComplexSpectrum, bins: std::ops::Range<usize>) -> Option<f64> {
    let (mut p, mut pf) = (0.0, 0.0);
    for k in bins {
        let w = x.bins[k].norm_sqr();
        p += w;
        pf += w * k as f64 * x.df;
    }
    (p > 0.0).then(|| pf / p)
}

/// The H1 estimate of `output / input` over `bins`: Σ Y·conj(U) / Σ |U|²
/// (`None` without input).
pub fn h1(output: &ComplexSpectrum, input: &ComplexSpectrum, bins: std::ops::Range<usize>) -> Option<Complex<f64>> {
    let (mut cross, mut auto) = (Complex::new(0.0, 0.0), 0.0);
    for k in bins {
        cross += output.bins[k] * input.bins[k].conj();
        auto += input.bins[k].norm_sqr();
    }
    (auto > 0.0).then(|| cross / auto)
}

/// A mount's stiffness, inertia and damping fitted to its dynamic
/// stiffness Z = drive / deflection measured at some frequencies (Hz):
/// for a body of inertia m on a spring-damper (k, b), Z = k − ω²m + jωb;
/// its real part is fitted in ω² and its imaginary part in ω by ordinary
/// least squares, each frequency one equation. `None` with fewer than
/// three frequencies or all at one.
pub fn fit_mount(points: &[(f64, Complex<f64>)]) -> Option<MountFit> {
    if points.len() < 3 {
        return None;
    }
    let (mut sx, mut sxx, mut sy, mut sxy, mut sim, mut sww) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    for (hz, z) in points {
        let om = 2.0 * std::f64::consts::PI * hz;
        let u = om * om;
        sx += u;
        sxx += u * u;
        sy += z.re;
        sxy += u * z.re;
        sim += om * z.im;
        sww += om * om;
    }
    let n = points.len() as f64;
    let det = n * sxx - sx * sx;
    if det <= 1e-9 * n * sxx {
        return None;
    }
    let slope = (n * sxy - sx * sy) / det;
    Some(MountFit {
        stiffness: (sy - slope * sx) / n,
        inertia: -slope,
        damping: sim / sww,
    })
}

/// A mount's fitted stiffness (N/m or N m/rad), inertia (kg or kg m²) and
/// damping (N s/m or N m s/rad).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MountFit {
    pub stiffness: f64,
    pub inertia: f64,
    pub damping: f64,
}

impl MountFit {
    /// Its undamped natural frequency √(k/m)/2π, Hz (NaN unless both are positive).
    pub fn natural_hz(&self) -> f64 {
        if self.stiffness > 0.0 && self.inertia > 0.0 {
            (self.stiffness / self.inertia).sqrt() / (2.0 * std::f64::consts::PI)
        } else {
            f64::NAN
        }
    }
}

/// The force transmissibility of a mass m on a spring-damper of undamped
/// natural frequency `fn_hz` and damping ratio `zeta` driven by a force at
/// `f_hz` (force into the base over the force on the mass; Den Hartog,
/// Mechanical Vibrations, 1956, §2.8): √(1 + (2ζr)²) / √((1 − r²)² + (2ζr)²), r = f/f_n.
pub fn sdof_transmissibility(f_hz: f64, fn_hz: f64, zeta: f64) -> f64 {
    let r = f_hz / fn_hz;
    let d = 2.0 * zeta * r;
    ((1.0 + d * d) / ((1.0 - r * r).powi(2) + d * d)).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn the_bands_tile_the_spectrum_and_centre_the_lines() {
        let b = order_bands(40.0, 200.0);
        assert_eq!(b.len(), 10);
        assert_eq!(b[1].order, 1.0);
        assert_eq!(b[1].hz, 40.0);
        for w in b.windows(2) {
            assert_eq!(w[0].hi_hz, w[1].lo_hz);
        }
        assert_eq!(b[0].lo_hz, 10.0);
        assert!(order_bands(0.0, 200.0).is_empty() && order_bands(f64::NAN, 200.0).is_empty());
    }

    #[test]
    fn a_band_holds_its_line_power_and_parts_project_to_the_total() {
        let fs = 2000.0;
        let n = 20_000;
        let t = |i: usize| i as f64 / fs;
        let a: Vec<f64> = (0..n).map(|i| 3.0 * (2.0 * PI * 40.0 * t(i)).sin()).collect();
        let b: Vec<f64> = (0..n)
            .map(|i| -(2.0 * PI * 40.0 * t(i)).sin() + 2.0 * (2.0 * PI * 80.0 * t(i) + 0.3).cos())
            .collect();
        let total: Vec<f64> = a.iter().zip(&b).map(|(x, y)| x + y).collect();
        let [sa, sb, st] = [&a, &b, &total].map(|x| ComplexSpectrum::of(x, fs));
        let bands = order_bands(40.0, 100.0);
        let one = |_: f64| 1.0;
        // a sine of amplitude A has RMS A/√2 in its band (the Hann leakage stays in it)
        let (rms1, p1) = projections(&st, &[&sa, &sb], &bands[1], &one);
        assert!((rms1 - 2.0 / 2f64.sqrt()).abs() < 1e-3, "{rms1}");
        assert!((p1[0] - 3.0 / 2f64.sqrt()).abs() < 2e-3 && (p1[1] + 1.0 / 2f64.sqrt()).abs() < 2e-3);
        for band in &bands {
            let (rms, p) = projections(&st, &[&sa, &sb], band, &one);
            // (a band without a line holds the leakage alone, at rounding)
            assert!((p.iter().sum::<f64>() - rms).abs() <= 1e-12 * rms + 1e-15, "{band:?}");
        }
        let (rms2, _) = projections(&st, &[&sa, &sb], &bands[3], &one);
        assert!((rms2 - 2.0 / 2f64.sqrt()).abs() < 1e-3);
        let line = line_range(&st, &bands[3], 1.0);
        assert!((centroid_hz(&st, line.clone()).unwrap() - 80.0).abs() < 0.01);
        assert!((range_rms(&st, line, &one) - 2.0 / 2f64.sqrt()).abs() < 2e-3);
        assert_eq!(bands[2].order, 1.5);
    }

    /// A mass on a spring-damper driven by a broadband force, stepped in
    /// time: the RMS ratio per band is the SDOF transmissibility and the
    /// fit to its dynamic stiffness finds its stiffness, mass and damping.
    #[test]
    fn a_stepped_mass_on_a_mount_shows_its_transmissibility_and_resonance() {
        let (m, fn_hz, zeta) = (0.43, 40.0, 0.2);
        let w = 2.0 * PI * fn_hz;
        let (k, b) = (m * w * w, 2.0 * zeta * w * m);
        let dt = 1e-5;
        let fs_out: f64 = 5000.0;
        let every = (1.0 / (fs_out * dt)).round() as usize;
        let (mut q, mut v) = (0.0, 0.0);
        let (mut drive, mut mount, mut defl) = (vec![], vec![], vec![]);
        // a blow train's lines at 25 Hz and its harmonics, over a weak
        // broadband force (lines every 1.3 Hz) that shows the resonance
        let lines: Vec<(f64, f64, f64)> = (1..=8)
            .map(|j| (25.0 * j as f64, 1.0, j as f64 * 0.9))
            .chain((1..=300).map(|j| (0.4 + 1.3 * j as f64, 0.05, (j * j) as f64 * 0.7)))
            .collect();
        for i in 0..(12.0 / dt) as usize {
            let t = i as f64 * dt;
            let f: f64 = lines.iter().map(|(h, a, ph)| a * (2.0 * PI * h * t + ph).sin()).sum();
            let f_mount = k * q + b * v;
            let acc = (f - f_mount) / m;
            if i % every == 0 && t >= 2.0 {
                drive.push(f);
                mount.push(f_mount);
                defl.push(q);
            }
            // semi-implicit Euler (stable at this step)
            v += acc * dt;
            q += v * dt;
        }
        let [sd, sm, sq] = [&drive, &mount, &defl].map(|x| ComplexSpectrum::of(x, fs_out));
        for band in order_bands(25.0, 200.0).iter().filter(|b| b.order.fract() == 0.0) {
            let one = |_: f64| 1.0;
            let line = line_range(&sd, band, 1.0);
            let t = range_rms(&sm, line.clone(), &one) / range_rms(&sd, line, &one);
            let want = sdof_transmissibility(band.hz, fn_hz, zeta);
            assert!((t / want - 1.0).abs() < 0.03, "{} Hz: {t} against {want}", band.hz);
        }
        // the dynamic stiffness at the blow train's lines
        let points: Vec<(f64, Complex<f64>)> = order_bands(25.0, 160.0)
            .iter()
            .filter(|b| b.order.fract() == 0.0)
            .map(|b| {
                let line = line_range(&sd, b, 1.0);
                (centroid_hz(&sd, line.clone()).unwrap(), h1(&sd, &sq, line).unwrap())
            })
            .collect();
        let fit = fit_mount(&points).unwrap();
        assert!((fit.natural_hz() / fn_hz - 1.0).abs() < 0.01, "{fit:?}");
        assert!(
            (fit.stiffness / k - 1.0).abs() < 0.02 && (fit.inertia / m - 1.0).abs() < 0.02,
            "{fit:?}"
        );
        assert!((fit.damping / b - 1.0).abs() < 0.05, "{fit:?}");
    }
}
