//! Hand-arm vibration metrics as ISO 5349-1 / ISO 8041 define them: Wh
//! weighting, per-axis RMS, vibration total value a_hv, daily exposure A(8),
//! HSE exposure points, amplitude spectra and their dominant peaks.
//!
//! [`MetricsStream`] takes one three-axis sample at a time (from a running
//! simulation or a measured record), so no full-rate history is ever kept:
//! from 80 kHz up the signal is decimated (CIC-2 anti-aliasing with a droop
//! equaliser) into the 40-80 kHz band where the weighting runs; below 40 kHz
//! it is interpolated into it, so that the bilinear Wh filter stays within
//! 0.5 % of its analog definition up to 1250 Hz at any input rate. Only the low-passed spectral
//! channel of the window is stored, at a few kHz.
//!
//! Units: m/s² inside; g = 9.81 m/s² only in the `*_g` fields.

pub mod bands;
pub mod batch_means;
pub mod filters;
pub mod orders;
pub mod spectrum;

use crate::error::MetricsError;
use crate::lanes::{Mask, Real};
pub use bands::Band;
use filters::{Butterworth4, Cascade, Cic2, DroopCompensator, Interpolator, RateChange, WhFilter, MAX_BLOCK};
use serde::{Deserialize, Serialize};
pub use spectrum::{amplitude_spectrum, dominant_peaks, Peak, Spectrum};

/// Standard gravity used where results are given in g, m/s².
pub const G: f64 = 9.81;
/// Exposure action value of Directive 2002/44/EC, m/s² A(8).
pub const EAV: f64 = 2.5;
/// Exposure limit value, m/s² A(8).
pub const ELV: f64 = 5.0;

/// Lowest sample rate a record may have, Hz: its Nyquist frequency must
/// reach the upper edge of the highest one-third-octave band of the Wh
/// weighting (1250 Hz · 2^(1/6) = 1403 Hz, ISO 5349-1 Annex A), so that the
/// whole band the weighting counts is in the record.
pub const MIN_SAMPLE_RATE_HZ: f64 = 2.0 * 1403.08;

/// Lowest gain of the spectral channel's low-pass at which a spectrum is
/// read (its gain undone): the bands stop below it, and so do the orders
/// ([`crate::mechanism`]).
pub const CHANNEL_GAIN_FLOOR: f64 = 0.05;

/// Settings of the metrics pipeline.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MetricsConfig {
    /// Low-pass applied before spectra and for `lowpass_rms`, Hz (4th-order Butterworth). Default 1000.
    pub lowpass_hz: f64,
    /// Peaks are searched below this frequency, Hz. Default 200.
    pub peak_max_hz: f64,
    /// Peaks are searched above this frequency (excludes the DC region), Hz. Default 2.
    pub peak_min_hz: f64,
    /// Number of dominant peaks reported per axis. Default 6.
    pub n_peaks: usize,
    /// Spectra are kept up to this frequency, Hz. Default 250.
    pub spectrum_max_hz: f64,
}

impl Default for MetricsConfig {
    fn default() -> Self {
        Self {
            lowpass_hz: 1000.0,
            peak_max_hz: 200.0,
            peak_min_hz: 2.0,
            n_peaks: 6,
            spectrum_max_hz: 250.0,
        }
    }
}

/// Highest frequency a metrics setting may name, Hz: the processing rate is
/// 40-80 kHz and the Wh weighting ends at 1 400 Hz, so nothing above 20 kHz
/// is in a signal the metrics see.
pub const MAX_METRICS_HZ: f64 = 20_000.0;

impl MetricsConfig {
    /// Rejects settings the pipeline cannot honour, naming the field, the
    /// value given and the range to give instead.
    pub fn validate(&self) -> Result<(), MetricsError> {
        let bad = |field: &str, value: f64, fix: String| {
            Err(MetricsError::Invalid {
                field: field.into(),
                value,
                fix,
            })
        };
        let in_band = |v: f64| v.is_finite() && v > 0.0 && v <= MAX_METRICS_HZ;
        if !in_band(self.lowpass_hz) {
            return bad(
                "metrics.lowpass_hz",
                self.lowpass_hz,
                format!("give a cut-off greater than 0 and at most {MAX_METRICS_HZ} Hz (default 1000)"),
            );
        }
        if !(self.peak_min_hz.is_finite() && self.peak_min_hz >= 0.0) {
            return bad(
                "metrics.peak_min_hz",
                self.peak_min_hz,
                "give a finite frequency of 0 Hz or more (default 2, which leaves out the DC region)".into(),
            );
        }
        if !(in_band(self.peak_max_hz) && self.peak_max_hz > self.peak_min_hz) {
            return bad(
                "metrics.peak_max_hz",
                self.peak_max_hz,
                format!(
                    "give a frequency above metrics.peak_min_hz ({} Hz) and at most {MAX_METRICS_HZ} Hz (default 200)",
                    self.peak_min_hz
                ),
            );
        }
        if !in_band(self.spectrum_max_hz) {
            return bad(
                "metrics.spectrum_max_hz",
                self.spectrum_max_hz,
                format!("give a frequency greater than 0 and at most {MAX_METRICS_HZ} Hz (default 250)"),
            );
        }
        Ok(())
    }
}

/// Axis labels as columns and files name them (`wh_rms_x`, `spectra_x`).
pub const AXES: [&str; 3] = ["x", "y", "z"];
/// Axis names as figures and tables spell them out.
pub const AXIS_NAMES: [&str; 3] = ["x (transverse)", "y (vertical)", "z (longitudinal)"];

/// A value per axis: x = transverse, y = vertical, z = longitudinal.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Xyz {
    pub x: f64,
    pub y: f64,
    pub z: f64,
}

impl Xyz {
    pub fn from_array(a: [f64; 3]) -> Self {
        Self {
            x: a[0],
            y: a[1],
            z: a[2],
        }
    }
    pub fn to_array(self) -> [f64; 3] {
        [self.x, self.y, self.z]
    }
    pub fn map(self, f: impl Fn(f64) -> f64) -> Self {
        Self::from_array(self.to_array().map(f))
    }
}

/// Daily exposure figures for one a_hv.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Exposure {
    /// Daily trigger time, h.
    pub daily_hours: f64,
    /// A(8) = a_hv·√(T/8 h), m/s².
    pub a8: f64,
    /// HSE exposure points 2·a_hv²·T (100 = EAV, 400 = ELV).
    pub points: f64,
    /// Trigger time to reach the action value 2.5 m/s² A(8), h (`"inf"`
    /// in JSON when the tool does not vibrate).
    #[serde(with = "non_finite")]
    pub time_to_eav_h: f64,
    /// Trigger time to reach the limit value 5 m/s² A(8), h (`"inf"` in JSON
    /// when the tool does not vibrate).
    #[serde(with = "non_finite")]
    pub time_to_elv_h: f64,
}

/// JSON has no infinity: finite numbers are written as numbers, the others
/// as the strings `"inf"`, `"-inf"` and `"NaN"` (read back exactly; a
/// plain `null` reads as NaN).
pub mod non_finite {
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
        match *v {
            v if v.is_finite() => s.serialize_f64(v),
            v if v.is_nan() => s.serialize_str("NaN"),
            v if v > 0.0 => s.serialize_str("inf"),
            _ => s.serialize_str("-inf"),
        }
    }

    #[derive(Deserialize)]
    #[serde(untagged)]
    enum Repr {
        Number(f64),
        Text(String),
        Null(()),
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        match Repr::deserialize(d)? {
            Repr::Number(v) => Ok(v),
            Repr::Null(()) => Ok(f64::NAN),
            Repr::Text(t) => match t.as_str() {
                "inf" => Ok(f64::INFINITY),
                "-inf" => Ok(f64::NEG_INFINITY),
                "NaN" => Ok(f64::NAN),
                other => Err(serde::de::Error::custom(format!(
                    "`{other}` is not a number (expected a number, \"inf\", \"-inf\" or \"NaN\")"
                ))),
            },
        }
    }
}

/// Exposure of an operator using a tool of vibration total value `a_hv` (m/s²)
/// for `daily_hours` hours a day.
pub fn exposure(a_hv: f64, daily_hours: f64) -> Exposure {
    let to_reach = |limit: f64| {
        if a_hv > 0.0 {
            8.0 * (limit / a_hv).powi(2)
        } else {
            f64::INFINITY
        }
    };
    Exposure {
        daily_hours,
        a8: a_hv * (daily_hours / 8.0).sqrt(),
        points: 2.0 * a_hv * a_hv * daily_hours,
        time_to_eav_h: to_reach(EAV),
        time_to_elv_h: to_reach(ELV),
    }
}

/// Vibration total value a_hv = √(a_hwx² + a_hwy² + a_hwz²).
pub fn vibration_total_value(wh: Xyz) -> f64 {
    (wh.x * wh.x + wh.y * wh.y + wh.z * wh.z).sqrt()
}

/// Two derived numbers the same to a relative 1e-9: far above the
/// round-off of a JSON round trip or of a different order of summation,
/// far below any edit that means something (NaN equals NaN).
pub fn same(a: f64, b: f64) -> bool {
    (a.is_nan() && b.is_nan()) || a == b || (a - b).abs() <= 1e-9 * a.abs().max(b.abs())
}

impl Metrics {
    /// What in these metrics is not derived from the rest as the metrics
    /// derive it, if anything (a record edited by hand): a_hv against its
    /// per-axis Wh RMS (when `rss`; a configuration's replica means are
    /// checked replica by replica instead, `simulation::Replicas`), every
    /// value in g against its m/s², the exposure against a_hv, each to a
    /// relative 1e-9 ([`same`]).
    pub fn inconsistency(&self, rss: bool) -> Option<String> {
        let close = same;
        let total = vibration_total_value(self.wh_rms);
        if rss && !close(self.a_hv, total) {
            return Some(format!(
                "a_hv {} is not the root-sum-square {total} of its Wh RMS x, y, z",
                self.a_hv
            ));
        }
        if !close(self.a_hv_g, self.a_hv / G) {
            return Some(format!("a_hv_g {} is not a_hv / g = {}", self.a_hv_g, self.a_hv / G));
        }
        let (g, m) = (self.wh_rms_g.to_array(), self.wh_rms.to_array());
        if let Some(k) = (0..3).find(|&k| !close(g[k], m[k] / G)) {
            return Some(format!(
                "wh_rms_g.{} {} is not wh_rms / g = {}",
                AXES[k],
                g[k],
                m[k] / G
            ));
        }
        let e = exposure(self.a_hv, self.exposure.daily_hours);
        if !close(self.exposure.a8, e.a8) || !close(self.exposure.points, e.points) {
            return Some(format!(
                "the exposure A(8) {} is not a_hv·√(T/8 h) = {} for T = {} h",
                self.exposure.a8, e.a8, self.exposure.daily_hours
            ));
        }
        None
    }
}

/// The metrics of one record, in the JSON layout of `simulate --json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    /// Wh-weighted RMS per axis over the window, m/s².
    pub wh_rms: Xyz,
    /// The same in g.
    pub wh_rms_g: Xyz,
    /// Unweighted RMS per axis over the processing band (0 to at least
    /// 20 kHz, after anti-aliasing, like a lab record), m/s².
    pub unweighted_rms: Xyz,
    /// RMS after the low-pass of `lowpass_hz`, m/s².
    pub lowpass_rms: Xyz,
    /// Largest |a| per axis in the window (processing band), m/s².
    pub peak: Xyz,
    /// Vibration total value, m/s².
    pub a_hv: f64,
    /// Vibration total value, g.
    pub a_hv_g: f64,
    /// Dominant spectral peaks per axis (frequency, Hz), strongest first.
    pub peaks_hz: PeaksXyz,
    /// Daily exposure.
    pub exposure: Exposure,
    /// Input sampling rate, Hz.
    pub sample_rate_hz: f64,
    /// Window length, s.
    pub window_s: f64,
    /// Low-pass before spectra, Hz.
    pub lowpass_hz: f64,
    /// One-third-octave bands 6.3-1250 Hz (as far as the spectral channel
    /// reaches), unweighted and Wh-weighted RMS per axis.
    #[serde(default)]
    pub bands: Vec<Band>,
    /// Statistical (sampling) error of the Wh RMS per axis over this window,
    /// % of the value, one standard error ([`batch_means`]: batch means with
    /// blocking); `None` for a window of fewer than 8 blocks of 1/16 s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wh_rms_stat_pct: Option<Xyz>,
    /// The same for a_hv (from the blocks of x² + y² + z²), %.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub a_hv_stat_pct: Option<f64>,
}

/// Peak frequencies per axis.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct PeaksXyz {
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub z: Vec<f64>,
}

/// Amplitude spectra per axis (low-passed signal, Hann window).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Spectra {
    pub x: Spectrum,
    pub y: Spectrum,
    pub z: Spectrum,
}

impl Spectra {
    pub fn axis(&self, k: usize) -> &Spectrum {
        [&self.x, &self.y, &self.z][k]
    }
}

/// Streaming metrics of a three-axis record, in any number type [`Real`]:
/// `f64` for one record, [`crate::lanes::Lanes`] for the records of runs
/// stepped together in SIMD lanes (one record a lane, every lane's numbers
/// the ones its own `f64` stream computes: the same operations in the same
/// order).
#[derive(Debug, Clone)]
pub struct MetricsStream<T: Real = f64> {
    cfg: MetricsConfig,
    fs: f64,
    proc_fs: f64,
    window_start: u64,
    window_len: u64,
    rate: RateChange,
    block: usize,
    fill: usize,
    blk: Box<[[T; MAX_BLOCK]; 3]>,
    cic: Option<Cic2<T>>,
    droop: DroopCompensator<T>,
    interp: Option<Interpolator<T>>,
    wh: Cascade<3, T>,
    lp: Cascade<2, T>,
    spec_decim: usize,
    spec_phase: usize,
    spec: [Vec<T>; 3],
    raw_sumsq: [T; 3],
    raw_peak: [T; 3],
    wh_sumsq: [T; 3],
    lp_sumsq: [T; 3],
    proc_n: u64,
    /// The last Wh-weighted sample of the window (for a projection on it).
    last_wh: [T; 3],
    /// Processing samples per statistics block, each lane's samples in its
    /// open block (a count, exact in f64) and running sums of the squared
    /// Wh signal, and each lane's block means (capacity fixed at `new`).
    stat_len: u64,
    stat_fill: T,
    stat_acc: [T; 3],
    stat_blocks: Vec<[Vec<f64>; 3]>,
    /// Whether the record marks its cycles ([`MetricsStream::mark_cycle`]),
    /// and whether a mark waits for the block to close.
    cycles_marked: T::Mask,
    cycle_pending: T::Mask,
}

impl<T: Real> MetricsStream<T> {
    /// A stream for records of `total` samples at `fs` Hz whose window is
    /// the last `window_len` samples, one record a lane ([`MetricsStream::new`]
    /// for one record).
    pub fn new_lanes(fs: f64, total: u64, window_len: u64, cfg: MetricsConfig) -> Result<Self, MetricsError> {
        let (rate, proc_fs) = check_layout(fs, total, window_len, &cfg)?;
        let spec_decim = ((proc_fs / (8.0 * cfg.lowpass_hz)).floor() as usize).max(1);
        let proc_per_input = proc_fs / fs;
        let cap = (window_len as f64 * proc_per_input / spec_decim as f64).ceil() as usize + 8;
        let stat_len = ((batch_means::BASE_BLOCK_S * proc_fs).round() as u64).max(1);
        let stat_cap = (window_len as f64 * proc_per_input / stat_len as f64).ceil() as usize + 2;
        let z = T::zero();
        Ok(Self {
            fs,
            proc_fs,
            window_start: total - window_len,
            window_len,
            rate,
            block: match rate {
                RateChange::Decimate(m) => m,
                _ => 1,
            },
            fill: 0,
            blk: Box::new([[z; MAX_BLOCK]; 3]),
            cic: match rate {
                RateChange::Decimate(m) => Some(Cic2::new(m)),
                _ => None,
            },
            droop: DroopCompensator::new(),
            interp: match rate {
                RateChange::Interpolate(l) => Some(Interpolator::new(l)),
                _ => None,
            },
            wh: WhFilter::new(proc_fs).bank(),
            lp: Butterworth4::new(cfg.lowpass_hz, proc_fs).bank(),
            spec_decim,
            spec_phase: 0,
            spec: std::array::from_fn(|_| Vec::with_capacity(cap)),
            raw_sumsq: [z; 3],
            raw_peak: [z; 3],
            wh_sumsq: [z; 3],
            lp_sumsq: [z; 3],
            proc_n: 0,
            last_wh: [z; 3],
            stat_len,
            stat_fill: z,
            stat_acc: [z; 3],
            stat_blocks: (0..T::LANES)
                .map(|_| std::array::from_fn(|_| Vec::with_capacity(stat_cap)))
                .collect(),
            cycles_marked: T::Mask::splat(false),
            cycle_pending: T::Mask::splat(false),
            cfg,
        })
    }

    /// Marks the start of a cycle of the record (a blow) on the lanes of
    /// `lanes`: the statistics blocks then close on cycle starts only, so
    /// that each holds whole blows (a block of a fixed length holds 2 or 3
    /// blows in turn, and that alternation is not sampling error). A record
    /// that never marks is cut into blocks of fixed length.
    #[inline(always)]
    pub fn mark_cycles(&mut self, lanes: T::Mask) {
        self.cycles_marked = self.cycles_marked | lanes;
        // only a block that holds its length closes, at the first cycle start after
        let full = self.stat_fill.ge(T::splat(self.stat_len as f64));
        self.cycle_pending = (lanes & full) | (!lanes & self.cycle_pending);
    }

    /// Rate at which the weighting runs, Hz.
    pub fn processing_rate(&self) -> f64 {
        self.proc_fs
    }

    /// Whether each input sample gives at most one processed sample (the
    /// record is decimated or taken as it is, not interpolated).
    pub fn at_most_one_per_sample(&self) -> bool {
        !matches!(self.rate, RateChange::Interpolate(_))
    }

    /// How many Wh-weighted samples of the window were processed so far.
    pub fn window_samples_processed(&self) -> u64 {
        self.proc_n
    }

    /// The last Wh-weighted sample of the window, m/s² per axis.
    pub fn last_weighted(&self) -> [T; 3] {
        self.last_wh
    }

    /// Feeds sample `i` (0-based) of the record, one value a lane. Samples
    /// are gathered in blocks of the decimation factor and reduced block by
    /// block, which keeps the per-sample cost to three stores.
    #[inline(always)]
    pub fn push(&mut self, i: u64, a: [T; 3]) {
        let k = self.fill;
        self.blk[0][k] = a[0];
        self.blk[1][k] = a[1];
        self.blk[2][k] = a[2];
        self.fill = k + 1;
        if self.fill == self.block {
            self.flush_block(i);
        }
    }

    /// Reduces the full block (compiled for the CPU's vector unit through
    /// `pulp`: the same operations in the same order, so the same bits).
    #[inline(never)]
    fn flush_block(&mut self, last: u64) {
        pulp::Arch::new().dispatch(Flush(self, last))
    }

    #[inline(always)]
    fn flush_block_here(&mut self, last: u64) {
        let n = self.fill;
        self.fill = 0;
        let in_window = last >= self.window_start;
        let first = [self.blk[0][0], self.blk[1][0], self.blk[2][0]];
        match self.rate {
            RateChange::Decimate(_) => {
                let y = self.cic.as_mut().expect("decimator").push_block(&self.blk, n);
                let y = self.droop.process(y);
                self.process(y, in_window);
            }
            RateChange::None => self.process(first, in_window),
            RateChange::Interpolate(_) => {
                let mut ip = self.interp.take().expect("interpolator");
                ip.push(first, |y| self.process(y, in_window));
                self.interp = Some(ip);
            }
        }
    }

    #[inline(always)]
    fn process(&mut self, y: [T; 3], in_window: bool) {
        let w = self.wh.process(y);
        let lp = self.lp.process(y);
        if !in_window {
            return;
        }
        for c in 0..3 {
            self.wh_sumsq[c] += w[c] * w[c];
            self.stat_acc[c] += w[c] * w[c];
            self.lp_sumsq[c] += lp[c] * lp[c];
            self.raw_sumsq[c] += y[c] * y[c];
            self.raw_peak[c] = self.raw_peak[c].max(y[c].abs());
        }
        self.proc_n += 1;
        self.last_wh = w;
        self.stat_fill += T::splat(1.0);
        // a block closes once it holds its length: at once for a plain
        // record, at the next cycle mark for one that marks its cycles
        let full = self.stat_fill.ge(T::splat(self.stat_len as f64));
        let close = full & (!self.cycles_marked | self.cycle_pending);
        if close.any() {
            for (l, blocks) in self.stat_blocks.iter_mut().enumerate() {
                if !close.lane(l) {
                    continue;
                }
                let n = self.stat_fill.lane(l);
                for c in 0..3 {
                    // within the capacity reserved for the window: no allocation
                    if blocks[c].len() < blocks[c].capacity() {
                        blocks[c].push(self.stat_acc[c].lane(l) / n);
                    }
                }
            }
            let z = T::zero();
            for c in 0..3 {
                self.stat_acc[c] = T::select(close, z, self.stat_acc[c]);
            }
            self.stat_fill = T::select(close, z, self.stat_fill);
            self.cycle_pending = self.cycle_pending & !close;
        }
        if self.spec_phase == 0 {
            for (c, v) in lp.iter().enumerate() {
                self.spec[c].push(*v);
            }
        }
        self.spec_phase += 1;
        if self.spec_phase == self.spec_decim {
            self.spec_phase = 0;
        }
    }

    /// Lane `l`'s record closed: its RMS values, a_hv, exposure for
    /// `daily_hours`, spectra and peaks.
    #[inline(never)]
    pub fn finish_lane(&self, l: usize, daily_hours: f64) -> Result<(Metrics, Spectra), MetricsError> {
        let lane = |v: [T; 3]| v.map(|x| x.lane(l));
        let (wh_sumsq, raw_sumsq, lp_sumsq, raw_peak) = (
            lane(self.wh_sumsq),
            lane(self.raw_sumsq),
            lane(self.lp_sumsq),
            lane(self.raw_peak),
        );
        let expected = (self.window_len as f64 * self.proc_fs / self.fs).floor() as u64;
        if self.proc_n + 2 < expected || self.proc_n < 2 {
            return Err(MetricsError::TooShort {
                have: (self.proc_n as f64 * self.fs / self.proc_fs) as usize,
                need: self.window_len as usize,
            });
        }
        let rms = |s: [f64; 3], n: u64| Xyz::from_array(s.map(|v| (v / n as f64).sqrt()));
        let sums = [wh_sumsq, raw_sumsq, lp_sumsq, raw_peak];
        if let Some(v) = sums.iter().flatten().find(|v| !v.is_finite()) {
            return Err(MetricsError::Invalid {
                field: "acceleration".into(),
                value: *v,
                fix: "the squared accelerations overflow (values beyond about 1e150 m/s²); \
                      check the record's units (m/s² expected)"
                    .into(),
            });
        }
        let wh_rms = rms(wh_sumsq, self.proc_n);
        let a_hv = vibration_total_value(wh_rms);
        let (wh_rms_stat_pct, a_hv_stat_pct) = statistical_errors(&self.stat_blocks[l]);
        let spec_fs = self.proc_fs / self.spec_decim as f64;
        let cfg = &self.cfg;
        // the whole spectral channel for the bands, then kept up to spectrum_max_hz
        let mut spectra: [Spectrum; 3] = std::array::from_fn(|c| {
            let channel: Vec<f64> = self.spec[c].iter().map(|v| v.lane(l)).collect();
            amplitude_spectrum(&channel, spec_fs, spec_fs)
        });
        let lp = Butterworth4::new(cfg.lowpass_hz, self.proc_fs);
        // bands are given where the low-pass keeps at least 5 % and below 45 % of the channel's rate
        let mut valid_hz = (0.45 * spec_fs).min(crate::metrics::bands::band_edges(23).1);
        while lp.magnitude(valid_hz, self.proc_fs) < CHANNEL_GAIN_FLOOR {
            valid_hz *= 0.9;
        }
        let bands = bands::third_octave_bands(
            [&spectra[0], &spectra[1], &spectra[2]],
            |f| lp.magnitude(f, self.proc_fs),
            valid_hz,
        );
        let max_hz = cfg.spectrum_max_hz.max(cfg.peak_max_hz);
        for s in spectra.iter_mut() {
            let keep = ((max_hz / s.df).floor() as usize + 1).min(s.amplitude.len());
            s.amplitude.truncate(keep);
        }
        let peaks: [Vec<f64>; 3] = std::array::from_fn(|c| {
            dominant_peaks(&spectra[c], cfg.peak_min_hz, cfg.peak_max_hz, cfg.n_peaks)
                .into_iter()
                .map(|p| p.frequency_hz)
                .collect()
        });
        let [sx, sy, sz] = spectra;
        let [px, py, pz] = peaks;
        Ok((
            Metrics {
                wh_rms,
                wh_rms_g: wh_rms.map(|v| v / G),
                unweighted_rms: rms(raw_sumsq, self.proc_n),
                lowpass_rms: rms(lp_sumsq, self.proc_n),
                peak: Xyz::from_array(raw_peak),
                a_hv,
                a_hv_g: a_hv / G,
                peaks_hz: PeaksXyz { x: px, y: py, z: pz },
                exposure: exposure(a_hv, daily_hours),
                sample_rate_hz: self.fs,
                window_s: self.window_len as f64 / self.fs,
                lowpass_hz: self.cfg.lowpass_hz,
                bands,
                wh_rms_stat_pct,
                a_hv_stat_pct,
            },
            Spectra { x: sx, y: sy, z: sz },
        ))
    }
}

/// Refuses a record layout the stream cannot honour (settings, rate,
/// window) with the error [`MetricsStream::new`] would give, before
/// anything is allocated; the rate change and the processing rate of one
/// it can.
pub fn check_layout(
    fs: f64,
    total: u64,
    window_len: u64,
    cfg: &MetricsConfig,
) -> Result<(RateChange, f64), MetricsError> {
    cfg.validate()?;
    if !(fs.is_finite() && fs > 0.0) {
        return Err(MetricsError::Invalid {
            field: "sample rate".into(),
            value: fs,
            fix: "the time column must increase".into(),
        });
    }
    if fs < MIN_SAMPLE_RATE_HZ {
        return Err(MetricsError::Invalid {
            field: "sample rate (Hz)".into(),
            value: fs,
            fix: format!(
                "the Wh weighting covers 6.3-1250 Hz (bands up to 1403 Hz), so a record needs at least \
                     {MIN_SAMPLE_RATE_HZ:.0} samples per second; resample or record faster"
            ),
        });
    }
    if window_len < 2 || window_len > total {
        return Err(MetricsError::TooShort {
            have: total as usize,
            need: window_len.max(2) as usize,
        });
    }
    let rate = RateChange::for_rate(fs);
    let proc_fs = rate.output_rate(fs);
    if cfg.lowpass_hz >= 0.4 * proc_fs {
        return Err(MetricsError::Invalid {
            field: "metrics.lowpass_hz".into(),
            value: cfg.lowpass_hz,
            fix: format!("must stay below 40 % of the processing rate {proc_fs:.0} Hz"),
        });
    }
    Ok((rate, proc_fs))
}

/// A block's reduction as `pulp` runs it inside its target-feature entry
/// point (a type, not a closure: a closure's body is compiled apart from
/// the entry point, for the baseline instruction set).
struct Flush<'a, T: Real>(&'a mut MetricsStream<T>, u64);

impl<T: Real> pulp::WithSimd for Flush<'_, T> {
    type Output = ();

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _: S) {
        self.0.flush_block_here(self.1)
    }
}

impl MetricsStream {
    /// A stream for a record of `total` samples at `fs` Hz whose window is the
    /// last `window_len` samples.
    pub fn new(fs: f64, total: u64, window_len: u64, cfg: MetricsConfig) -> Result<Self, MetricsError> {
        Self::new_lanes(fs, total, window_len, cfg)
    }

    /// Marks the start of a cycle of the record (see [`MetricsStream::mark_cycles`]).
    #[inline(always)]
    pub fn mark_cycle(&mut self) {
        self.mark_cycles(true);
    }

    /// The window's low-passed channel per axis, as the spectra read it, as
    /// complex spectra ([`orders::ComplexSpectrum`]), with the low-pass's
    /// gain at a frequency (to undo it).
    pub fn channel_spectra(&self) -> ([orders::ComplexSpectrum; 3], impl Fn(f64) -> f64) {
        let fs = self.proc_fs / self.spec_decim as f64;
        let lp = Butterworth4::new(self.cfg.lowpass_hz, self.proc_fs);
        let proc_fs = self.proc_fs;
        (
            std::array::from_fn(|c| orders::ComplexSpectrum::of(&self.spec[c], fs)),
            move |f| lp.magnitude(f, proc_fs),
        )
    }

    /// Closes the record: RMS values, a_hv, exposure for `daily_hours`,
    /// spectra and peaks.
    pub fn finish(self, daily_hours: f64) -> Result<(Metrics, Spectra), MetricsError> {
        self.finish_lane(0, daily_hours)
    }
}

/// The window's statistical errors of the Wh RMS per axis and of a_hv, %
/// (one standard error), from the block means of the squared signal.
fn statistical_errors(stat_blocks: &[Vec<f64>; 3]) -> (Option<Xyz>, Option<f64>) {
    let pct = |blocks: &[f64]| {
        let ms = blocks.iter().sum::<f64>() / blocks.len().max(1) as f64;
        batch_means::standard_error(blocks).and_then(|se| batch_means::rms_error_pct(se, ms))
    };
    let axes: Option<Vec<f64>> = stat_blocks.iter().map(|b| pct(b)).collect();
    let total: Vec<f64> = (0..stat_blocks[0].len())
        .map(|i| stat_blocks.iter().map(|b| b[i]).sum())
        .collect();
    (axes.map(|a| Xyz::from_array([a[0], a[1], a[2]])), pct(&total))
}

/// The samples of a window of `window_s` seconds at `fs` in a record of `n`
/// samples: positive and finite, at most the record.
pub fn window_samples(n: u64, fs: f64, window_s: f64) -> Result<u64, MetricsError> {
    if !(window_s > 0.0 && window_s.is_finite()) {
        return Err(MetricsError::Invalid {
            field: "window (s)".into(),
            value: window_s,
            fix: format!(
                "give a positive window, at most the record's length {:.3} s",
                n as f64 / fs
            ),
        });
    }
    let window = (window_s * fs).round() as u64;
    if window > n {
        return Err(MetricsError::TooShort {
            have: n as usize,
            need: window as usize,
        });
    }
    Ok(window)
}

/// Metrics of a whole in-memory record (columns x, y, z at `fs`), window =
/// the last `window_s` seconds.
pub fn analyze_record(
    x: &[f64],
    y: &[f64],
    z: &[f64],
    fs: f64,
    window_s: f64,
    daily_hours: f64,
    cfg: MetricsConfig,
) -> Result<(Metrics, Spectra), MetricsError> {
    let n = x.len();
    let window = window_samples(n as u64, fs, window_s)?;
    let mut s = MetricsStream::new(fs, n as u64, window, cfg)?;
    for i in 0..n {
        s.push(i as u64, [x[i], y[i], z[i]]);
    }
    s.finish(daily_hours)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn edited_metrics_are_found_by_what_they_derive() {
        let fs = 20_000.0;
        let x: Vec<f64> = (0..40_000)
            .map(|i| (2.0 * std::f64::consts::PI * 40.0 * i as f64 / fs).sin())
            .collect();
        let (m, _) = analyze_record(&x, &x, &x, fs, 1.0, 1.0, MetricsConfig::default()).unwrap();
        assert_eq!(m.inconsistency(true), None);
        let mut forged = m.clone();
        forged.a_hv *= 0.5;
        assert!(forged.inconsistency(true).unwrap().contains("root-sum-square"));
        let mut forged = m.clone();
        forged.wh_rms.x *= 2.0;
        assert!(forged.inconsistency(true).is_some());
        let mut forged = m.clone();
        forged.exposure.a8 += 1.0;
        assert!(forged.inconsistency(false).unwrap().contains("A(8)"));
        // a JSON round trip keeps them consistent
        let back: Metrics = serde_json::from_str(&serde_json::to_string(&m).unwrap()).unwrap();
        assert_eq!(back.inconsistency(true), None);
    }
    use std::f64::consts::PI;

    fn sine_ratio(f: f64, fs: f64) -> f64 {
        // a whole number of periods in the window, 2 s of settling first
        let periods = (4.0 * f).ceil().max(40.0);
        let window_s = periods / f;
        let total_s = window_s + 2.0;
        let n = (total_s * fs).round() as u64;
        let w = (window_s * fs).round() as u64;
        let mut s = MetricsStream::new(fs, n, w, MetricsConfig::default()).unwrap();
        for i in 0..n {
            let v = (2.0 * PI * f * i as f64 / fs).sin();
            s.push(i, [v, 0.5 * v, 2.0 * v]);
        }
        let (m, _) = s.finish(1.0).unwrap();
        assert!((m.wh_rms.y / m.wh_rms.x - 0.5).abs() < 1e-9);
        m.wh_rms.x / m.unweighted_rms.x
    }

    #[test]
    fn settings_are_refused_with_field_value_and_range() {
        MetricsConfig::default().validate().unwrap();
        let refused = |cfg: MetricsConfig| cfg.validate().unwrap_err().to_string();
        let e = refused(MetricsConfig {
            spectrum_max_hz: 1e308,
            ..Default::default()
        });
        assert!(
            e.contains("metrics.spectrum_max_hz = 1000") && e.contains("at most 20000"),
            "{e}"
        );
        let e = refused(MetricsConfig {
            peak_min_hz: f64::NAN,
            ..Default::default()
        });
        assert!(e.contains("metrics.peak_min_hz = NaN"), "{e}");
        let e = refused(MetricsConfig {
            peak_max_hz: 1.0,
            ..Default::default()
        });
        assert!(
            e.contains("metrics.peak_max_hz = 1") && e.contains("peak_min_hz (2 Hz)"),
            "{e}"
        );
    }

    #[test]
    fn weighted_to_unweighted_ratio_of_a_sine_is_wh() {
        for fs in [10_000.0, 48_000.0, 100_000.0, 500_000.0, 1_000_000.0] {
            for f in [6.3, 8.0, 16.0, 31.5, 79.577, 160.0, 400.0, 800.0, 1000.0, 1250.0] {
                if f > 0.2 * fs {
                    continue;
                }
                let r = sine_ratio(f, fs);
                let a = filters::wh::analog_magnitude(f);
                assert!(
                    (r / a - 1.0).abs() < 0.01,
                    "fs {fs} Hz, f {f} Hz: ratio {r} vs |Wh| {a}"
                );
            }
        }
    }

    #[test]
    fn rms_and_a_hv_of_hand_computed_cases() {
        // constant accelerations: unweighted RMS is the value itself
        let fs = 100_000.0;
        let n = 20_000;
        let mut s = MetricsStream::new(fs, n, 10_000, MetricsConfig::default()).unwrap();
        for i in 0..n {
            s.push(i, [3.0, -4.0, 0.0]);
        }
        let (m, _) = s.finish(8.0).unwrap();
        assert!((m.unweighted_rms.x - 3.0).abs() < 1e-12 && (m.unweighted_rms.y - 4.0).abs() < 1e-12);
        assert!((m.peak.y - 4.0).abs() < 1e-12);
        // Wh blocks DC
        assert!(m.wh_rms.x < 0.05 * 3.0);
        assert_eq!(vibration_total_value(Xyz { x: 1.0, y: 2.0, z: 2.0 }), 3.0);
    }

    #[test]
    fn exposure_matches_the_hse_examples() {
        let e = exposure(2.5, 8.0);
        assert!((e.points - 100.0).abs() < 1e-12 && (e.a8 - 2.5).abs() < 1e-12);
        assert!((e.time_to_eav_h - 8.0).abs() < 1e-12 && (e.time_to_elv_h - 32.0).abs() < 1e-12);
        let e = exposure(5.0, 3.0);
        assert!((e.points - 150.0).abs() < 1e-12);
        assert!((e.a8 - 5.0 * (3.0f64 / 8.0).sqrt()).abs() < 1e-12);
        assert!((exposure(10.0, 1.0).time_to_elv_h - 2.0).abs() < 1e-12);
        assert_eq!(exposure(0.0, 1.0).time_to_eav_h, f64::INFINITY);
    }

    #[test]
    fn spectrum_of_a_sine_peaks_at_its_frequency_and_amplitude() {
        let fs = 200_000.0;
        let n = 400_000u64;
        let mut s = MetricsStream::new(fs, n, 300_000, MetricsConfig::default()).unwrap();
        for i in 0..n {
            let t = i as f64 / fs;
            // on-bin frequencies of the 1.5 s window (df = 2/3 Hz)
            let v = 2.0 * (2.0 * PI * 44.0 * t).sin() + 0.5 * (2.0 * PI * 88.0 * t).sin();
            s.push(i, [v, v, v]);
        }
        let (m, sp) = s.finish(1.0).unwrap();
        assert!((m.peaks_hz.z[0] - 44.0).abs() < 0.05, "{:?}", m.peaks_hz.z);
        assert!((m.peaks_hz.z[1] - 88.0).abs() < 0.05, "{:?}", m.peaks_hz.z);
        let top = sp.z.amplitude.iter().cloned().fold(0.0, f64::max);
        assert!((top - 2.0).abs() < 0.01, "amplitude {top}");
    }

    /// Each lane of a lane stream computes what its own stream computes,
    /// bit for bit (every field as printed: −0 told from 0), with its own
    /// signal and its own cycle marks, at a decimating, a plain and an
    /// interpolating rate.
    #[test]
    fn a_lane_stream_is_its_lanes_own_streams() {
        use crate::lanes::{LaneMask, Lanes};
        for fs in [1_000_000.0, 50_000.0, 10_000.0] {
            let n = (1.2 * fs) as u64;
            let window = (0.9 * fs) as u64;
            let cfg = MetricsConfig::default();
            let mut lanes = MetricsStream::<Lanes<4>>::new_lanes(fs, n, window, cfg.clone()).unwrap();
            let mut alone: Vec<MetricsStream> = (0..4)
                .map(|_| MetricsStream::new(fs, n, window, cfg.clone()).unwrap())
                .collect();
            // lane l: a blow train at 40 + 3l Hz marked at each blow (lane 3
            // never marks: fixed blocks), sines and a ramp
            let period = |l: usize| (fs / (40.0 + 3.0 * l as f64)).round() as u64;
            for i in 0..n {
                let t = i as f64 / fs;
                let a: [[f64; 3]; 4] = std::array::from_fn(|l| {
                    let ph = (i % period(l)) as f64 / fs;
                    let blow = 50.0 * (-ph * 900.0).exp() * (2.0 * PI * 700.0 * ph).sin();
                    [
                        blow + (l as f64) * (2.0 * PI * 9.0 * t).sin(),
                        -blow * 0.3 + t,
                        0.1 * blow,
                    ]
                });
                let marks: [bool; 4] = std::array::from_fn(|l| l < 3 && i % period(l) == 0);
                lanes.mark_cycles(LaneMask::from_bools(marks));
                for l in 0..4 {
                    if marks[l] {
                        alone[l].mark_cycle();
                    }
                    alone[l].push(i, a[l]);
                }
                lanes.push(i, std::array::from_fn(|c| Lanes(std::array::from_fn(|l| a[l][c]))));
            }
            for (l, s) in alone.into_iter().enumerate() {
                let own = format!("{:?}", s.finish(2.0).unwrap());
                let lane = format!("{:?}", lanes.finish_lane(l, 2.0).unwrap());
                assert!(own == lane, "fs {fs}, lane {l}: {lane} vs {own}");
                assert!(own.contains("wh_rms_stat_pct: Some"), "{own}");
            }
        }
    }

    #[test]
    fn short_records_are_rejected() {
        assert!(MetricsStream::new(1000.0, 10, 20, MetricsConfig::default()).is_err());
        let e = analyze_record(
            &[0.0; 5],
            &[0.0; 5],
            &[0.0; 5],
            1000.0,
            1.0,
            1.0,
            MetricsConfig::default(),
        );
        assert!(matches!(e, Err(MetricsError::TooShort { .. })));
    }
}
