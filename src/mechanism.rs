//! Why a concept works, from a run: the sensor's vibration and each
//! transfer path's contribution by order of the blow rate (the paths of
//! [`crate::model::transfer`] projected on the sensor's signal in each
//! half-order band, so that at every order they sum to the sensor's own Wh
//! RMS there), and each mount's forces by order
//! ([`crate::model::mounts`]): its force into the housing, the force that
//! drives it, its transmissibility against a single-degree-of-freedom
//! estimate from its stiffness and the inertia it carries, and its
//! stiffness, inertia and resonance fitted to its measured dynamic
//! stiffness (drive over deflection). Pure: computed from the streams a run kept
//! ([`crate::metrics::MetricsStream::channel_spectra`]).

use crate::metrics::filters::wh;
use crate::metrics::orders::{
    centroid_hz, fit_mount, h1, line_range, order_bands, projections, range_rms, sdof_transmissibility,
    ComplexSpectrum, MountFit, OrderBand,
};
use crate::metrics::{MetricsStream, Xyz};
use crate::model::mounts::{NamedMount, CARRIER_ISOLATOR, MOUNT_INFO};
use serde::{Deserialize, Serialize};

/// Highest line analysed, Hz (the Wh weighting falls by 3 dB an octave
/// above 16 Hz; beyond 500 Hz the orders carry little of a_hv).
pub const MAX_ORDER_HZ: f64 = 500.0;
/// The band a mount's dynamic stiffness is fitted in, × its named frequency.
pub const FIT_BAND: (f64, f64) = (0.25, 4.0);

/// A run's vibration by order of its blow rate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunOrders {
    /// The run's blow rate in the window, Hz (the orders' unit).
    pub blow_rate_hz: f64,
    /// The half-order bands, 0.5, 1, 1.5, … × the blow rate.
    pub bands: Vec<OrderBand>,
    /// The sensor's Wh-weighted RMS in each band per axis, m/s², from its own signal.
    pub sensor: Vec<Xyz>,
    /// Each path's contribution in each band per axis, m/s²: its
    /// projection on the sensor's signal there; the paths sum to `sensor`.
    pub paths: Vec<PathOrders>,
    /// The mounts the configuration has, by order.
    pub mounts: Vec<MountOrders>,
    /// The largest relative miss of the paths' sum against the sensor's RMS
    /// over the bands and axes with vibration (the decomposition's check).
    pub closure: f64,
}

/// One path's contribution by order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PathOrders {
    pub path: String,
    /// Per band of [`RunOrders::bands`], per axis, m/s² (below 0 where it cancels others).
    pub wh_rms: Vec<Xyz>,
}

/// A mount's forces, transmissibility and resonance from a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MountOrders {
    /// Its name ([`MOUNT_INFO`]).
    pub mount: String,
    /// The frequency it is named by, Hz, and the field that names it.
    pub named_hz: f64,
    pub field: String,
    pub zeta: f64,
    /// The damping ratio on the inertia carried (the tuned damping
    /// 2ζ·ω·m over 2·√(k·carried)): ζ·√(inertia / carried).
    pub zeta_carried: f64,
    /// Its stiffness, N/m (N m/rad), the inertia its named frequency is
    /// tuned with and the inertia it carries, kg (kg m²).
    pub stiffness: f64,
    pub inertia: f64,
    pub carried: f64,
    /// √(stiffness / carried) / 2π, Hz: the single-degree-of-freedom estimate.
    pub sdof_hz: f64,
    /// Stiffness, inertia and damping fitted to the dynamic stiffness
    /// (drive over deflection) measured at the lines from [`FIT_BAND`] ×
    /// `named_hz`: the element's own law, read back from the run.
    pub fitted: Option<MountFit>,
    /// The fitted undamped natural frequency, Hz: the measured resonance.
    pub resonance_hz: Option<f64>,
    /// Per band of [`RunOrders::bands`] with a line in its drive.
    pub orders: Vec<MountOrder>,
}

/// A mount at one order of the blow rate.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MountOrder {
    pub order: f64,
    /// The drive's line in the band (its power-weighted mean frequency
    /// within [`LINE_HALF_WIDTH_HZ`] of its strongest bin), Hz.
    pub hz: f64,
    /// RMS at the line of the drive, the force into the housing and the
    /// blocked force, N (N m).
    pub drive_rms: f64,
    pub mount_rms: f64,
    pub blocked_rms: f64,
    /// Force into the housing over the drive: the mount's transmissibility
    /// (its own law: the drive includes the body's inertia, so this is the
    /// single-degree-of-freedom value of the element as built).
    pub transmissibility: f64,
    /// The single-degree-of-freedom transmissibility at `hz`, from the
    /// stiffness, the inertia carried and `zeta_carried`.
    pub sdof: f64,
    /// The carrier isolator's force into the housing over its blocked force
    /// (what the mechanism pushes the carrier with): what it passes in
    /// operation, where the housing moves too; `None` for the other mounts.
    pub operating: Option<f64>,
}

/// A mount's kept signals: [mount force, drive, blocked force] and [deflection, 0, 0].
pub struct MountStreams {
    pub named: NamedMount,
    pub forces: MetricsStream,
    pub deflection: MetricsStream,
}

/// The spectra of a stream with its low-pass undone where the low-pass
/// keeps at least [`crate::metrics::CHANNEL_GAIN_FLOOR`] (weight 0 beyond,
/// as the one-third-octave bands do).
fn spectra(s: &MetricsStream) -> ([ComplexSpectrum; 3], Box<dyn Fn(f64) -> f64>) {
    let (x, gain) = s.channel_spectra();
    (
        x,
        Box::new(move |f| {
            let g = gain(f);
            if g >= crate::metrics::CHANNEL_GAIN_FLOOR {
                1.0 / g
            } else {
                0.0
            }
        }),
    )
}

/// A run's orders from its sensor's stream, its paths' streams (in the
/// order of [`crate::model::transfer::PATHS`]) and its mounts' streams.
pub fn run_orders(
    blow_rate_hz: f64,
    sensor: &MetricsStream,
    paths: &[MetricsStream],
    mounts: &[MountStreams],
) -> RunOrders {
    let (total, unfilter) = spectra(sensor);
    let weight = |f: f64| wh::analog_magnitude(f) * unfilter(f);
    // up to the channel's Nyquist frequency
    let max_hz = MAX_ORDER_HZ.min(total[0].df * total[0].bins.len().saturating_sub(1) as f64);
    let bands = order_bands(blow_rate_hz, max_hz);
    let parts: Vec<[ComplexSpectrum; 3]> = paths.iter().map(|p| p.channel_spectra().0).collect();
    let mut sensor_rms = vec![[0.0; 3]; bands.len()];
    let mut path_rms = vec![vec![[0.0; 3]; bands.len()]; parts.len()];
    for (b, band) in bands.iter().enumerate() {
        for k in 0..3 {
            let of: Vec<&ComplexSpectrum> = parts.iter().map(|p| &p[k]).collect();
            let (rms, each) = projections(&total[k], &of, band, &weight);
            sensor_rms[b][k] = rms;
            for (p, v) in each.into_iter().enumerate() {
                path_rms[p][b][k] = v;
            }
        }
    }
    let mut orders = RunOrders {
        blow_rate_hz,
        sensor: sensor_rms.into_iter().map(Xyz::from_array).collect(),
        paths: path_rms
            .into_iter()
            .zip(crate::model::transfer::PATHS)
            .map(|(v, info)| PathOrders {
                path: info.name.to_string(),
                wh_rms: v.into_iter().map(Xyz::from_array).collect(),
            })
            .collect(),
        mounts: mounts.iter().map(|m| mount_orders(m, &bands)).collect(),
        bands,
        closure: 0.0,
    };
    orders.closure = orders.miss();
    orders
}

/// Half-width of a line's window around its strongest bin, Hz: a blow
/// train's lines are a few tenths of a hertz wide (its rate wanders).
pub const LINE_HALF_WIDTH_HZ: f64 = 1.0;

fn mount_orders(m: &MountStreams, bands: &[OrderBand]) -> MountOrders {
    let n = m.named;
    let (f, unfilter) = spectra(&m.forces);
    let [mount, drive, blocked] = &f;
    let (q, _) = m.deflection.channel_spectra();
    let sdof_hz = (n.stiffness() / n.carried).sqrt() / (2.0 * std::f64::consts::PI);
    // the damping the tuning gives (2ζ·ω·m) on the inertia carried
    let zeta_carried = n.zeta * (n.inertia / n.carried).sqrt();
    let mut points = vec![];
    let orders = bands
        .iter()
        .filter_map(|band| {
            // at the drive's line in the band
            let line = line_range(drive, band, LINE_HALF_WIDTH_HZ);
            let hz = centroid_hz(drive, line.clone())?;
            let (d, t, bl) = (
                range_rms(drive, line.clone(), &*unfilter),
                range_rms(mount, line.clone(), &*unfilter),
                range_rms(blocked, line.clone(), &*unfilter),
            );
            if d.is_nan() || d <= 0.0 {
                return None;
            }
            if (FIT_BAND.0 * n.hz..=FIT_BAND.1 * n.hz).contains(&hz) {
                if let Some(z) = h1(drive, &q[0], line) {
                    points.push((hz, z));
                }
            }
            Some(MountOrder {
                order: band.order,
                hz,
                drive_rms: d,
                mount_rms: t,
                blocked_rms: bl,
                transmissibility: t / d,
                sdof: sdof_transmissibility(hz, sdof_hz, zeta_carried),
                // only the carrier has a source of its own (the mechanism):
                // an absorber's blocked force is zero, a handle's is the hand's pull
                operating: (n.index == CARRIER_ISOLATOR && bl > 0.0).then(|| t / bl),
            })
        })
        .collect();
    let fitted = fit_mount(&points);
    MountOrders {
        mount: MOUNT_INFO[n.index].name.to_string(),
        named_hz: n.hz,
        field: n.field.to_string(),
        zeta: n.zeta,
        zeta_carried,
        stiffness: n.stiffness(),
        inertia: n.inertia,
        carried: n.carried,
        sdof_hz,
        fitted,
        resonance_hz: fitted.map(|f| f.natural_hz()).filter(|f| f.is_finite()),
        orders,
    }
}

impl RunOrders {
    /// The largest relative miss, over bands and axes with vibration, of
    /// the paths' sum against the sensor's own RMS.
    fn miss(&self) -> f64 {
        let mut worst: f64 = 0.0;
        for (b, s) in self.sensor.iter().enumerate() {
            for k in 0..3 {
                let total = s.to_array()[k];
                if total > 0.0 {
                    let sum: f64 = self.paths.iter().map(|p| p.wh_rms[b].to_array()[k]).sum();
                    worst = worst.max((sum - total).abs() / total);
                }
            }
        }
        worst
    }

    /// The band of `order`.
    pub fn band(&self, order: f64) -> Option<usize> {
        self.bands.iter().position(|b| b.order == order)
    }
}
