//! One run: the model integrated with the metrics streamed alongside.
//! Pure: no I/O, no threads; the caller may add its own [`Observer`] (a
//! trajectory writer, say) to see every step.

use crate::convergence::{estimate, Estimate};
use crate::error::MetricsError;
use crate::error::SimError;
use crate::lanes::Mask;
use crate::metrics::{Metrics, MetricsConfig, MetricsStream, Spectra};
pub use crate::model::Tightening;
use crate::model::{
    simulate, simulate_batch, LaneObserver, Model, Observer, Observers, Real, SimSummary, StepRecord, Structure,
};
use crate::params::Params;
use serde::{Deserialize, Serialize};

/// Feeds the sensor accelerations of each step to a [`MetricsStream`], and
/// marks each blow's start — the first hammer/anvil contact with the hammer
/// seated (lift below [`BLOW_ONSET_LIFT_M`]) after it had lifted clear; the
/// later contacts of the same blow, at millimetres of lift, and a contact's
/// chatter do not start one — so that the window's statistical error is
/// taken over whole blows. With `T` = [`crate::lanes::Lanes`] it observes a
/// batch's lanes at once, each lane as its own run's observer would.
pub struct MetricsObserver<T: Real = f64> {
    pub stream: MetricsStream<T>,
    /// The hammer has lifted clear since the last blow started (per lane).
    pub armed: T::Mask,
}

/// Largest hammer lift at which a contact starts a blow, m: the first
/// contact of every blow of the test condition starts with the hammer
/// seated (lift ≈ 0); its second contact comes at 0.8-2.4 mm of lift.
pub const BLOW_ONSET_LIFT_M: f64 = 0.5e-3;

impl<T: Real> MetricsObserver<T> {
    pub fn new(stream: MetricsStream<T>) -> Self {
        Self {
            stream,
            armed: T::Mask::splat(true),
        }
    }

    /// One step: the sensor accelerations, the impact forces and the hammer's lift.
    #[inline(always)]
    fn step(&mut self, i: u64, accel: [T; 3], f_impact: [T; 2], y_ham: T) {
        let z = T::zero();
        let touching = f_impact[0].ne(z) | f_impact[1].ne(z);
        // lifted clear: the next seated contact starts a blow
        let lifted = y_ham.gt(T::splat(BLOW_ONSET_LIFT_M));
        let starts = !lifted & touching & self.armed;
        self.armed = lifted | (self.armed & !starts);
        if starts.any() {
            self.stream.mark_cycles(starts);
        }
        self.stream.push(i, accel);
    }
}

impl Observer for MetricsObserver {
    #[inline(always)]
    fn observe(&mut self, i: u64, rec: &StepRecord) {
        self.step(i, rec.accel, rec.f_impact, rec.y_ham);
    }

    #[inline(always)]
    fn observe_lane<U: Real>(&mut self, i: u64, rec: &StepRecord<U>, l: usize) {
        self.step(
            i,
            rec.accel.map(|a| a.lane(l)),
            rec.f_impact.map(|f| f.lane(l)),
            rec.y_ham.lane(l),
        );
    }
}

impl<T: Real> LaneObserver<T> for MetricsObserver<T> {
    /// Every lane, live or not: the lanes do not mix, and a lane that
    /// diverged is reported by its run's error, not by its metrics.
    #[inline(always)]
    fn observe_lanes(&mut self, i: u64, rec: &StepRecord<T>, _live: T::Mask) {
        self.step(i, rec.accel, rec.f_impact, rec.y_ham);
    }
}

/// The metrics of a batch's runs (all of one [`Structure`], so of one
/// record layout), observed lanes at a time: the lanes' stream in lane
/// vectors, each run's metrics taken out of its lane when its lanes end.
struct MetricsRuns<'p> {
    /// The record's rate, length and window, and the settings.
    layout: (f64, u64, u64, &'p MetricsConfig),
    daily_hours: f64,
    metrics: Vec<Option<Result<(Metrics, Spectra), MetricsError>>>,
}

/// A [`MetricsRuns`]' lanes.
struct MetricsLanes<'a, T: Real> {
    obs: MetricsObserver<T>,
    daily_hours: f64,
    out: &'a mut [Option<Result<(Metrics, Spectra), MetricsError>>],
}

impl<T: Real> LaneObserver<T> for MetricsLanes<'_, T> {
    #[inline(always)]
    fn observe_lanes(&mut self, i: u64, rec: &StepRecord<T>, live: T::Mask) {
        self.obs.observe_lanes(i, rec, live);
    }

    fn close(self) {
        for (l, out) in self.out.iter_mut().enumerate() {
            *out = Some(self.obs.stream.finish_lane(l, self.daily_hours));
        }
    }
}

impl<'p> MetricsRuns<'p> {
    /// The metrics of `runs` runs of `model`'s structure.
    fn new(model: &Model, cfg: &'p MetricsConfig, daily_hours: f64, runs: usize) -> Self {
        let (fs, total, window) = layout(model);
        Self {
            layout: (fs, total, window, cfg),
            daily_hours,
            metrics: (0..runs).map(|_| None).collect(),
        }
    }
}

impl Observers for MetricsRuns<'_> {
    type Lanes<'a, T: Real>
        = MetricsLanes<'a, T>
    where
        Self: 'a;

    fn runs(&self) -> usize {
        self.metrics.len()
    }

    fn lanes<T: Real>(&mut self, range: std::ops::Range<usize>) -> MetricsLanes<'_, T> {
        let (fs, total, window, cfg) = self.layout;
        let stream =
            MetricsStream::new_lanes(fs, total, window, cfg.clone()).expect("the layout each run's stream took");
        MetricsLanes {
            obs: MetricsObserver::new(stream),
            daily_hours: self.daily_hours,
            out: &mut self.metrics[range],
        }
    }
}

/// The quantity that says whether a variant still tightens.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum TighteningMetric {
    /// Mean hammer kinetic energy relative to the anvil at impact onset, J
    /// (the default on the held anvil).
    EnergyPerBlow,
    /// Mean peak impact torque per blow, N m.
    PeakTorque,
    /// Time until the joint holds its target torque, s (the default when the
    /// baseline carries a joint load; shorter is better).
    TimeToTarget,
}

impl TighteningMetric {
    /// Its value in a run (`None` when the run has none: no blow in the
    /// window, or the target not reached).
    pub fn value(self, t: &Tightening) -> Option<f64> {
        match self {
            Self::EnergyPerBlow => t.energy_per_blow_j,
            Self::PeakTorque => t.peak_torque_nm,
            Self::TimeToTarget => t.time_to_target_s,
        }
    }

    /// A variant's tightening against its reference: the metric's ratio,
    /// oriented so that 1 = as good and below 1 = worse (the inverse ratio of
    /// times). A variant without the value (no blow; target not reached)
    /// scores 0; `None` when the reference has none.
    pub fn ratio(self, variant: Option<f64>, reference: Option<f64>) -> Option<f64> {
        let r = reference.filter(|r| *r > 0.0)?;
        Some(match (self, variant) {
            (_, None) => 0.0,
            (Self::TimeToTarget, Some(v)) => r / v,
            (_, Some(v)) => v / r,
        })
    }

    /// What it is, for a sentence.
    pub fn describe(self) -> &'static str {
        match self {
            Self::EnergyPerBlow => {
                "the mean hammer kinetic energy relative to the anvil at impact onset (energy per blow)"
            }
            Self::PeakTorque => "the mean peak impact torque per blow",
            Self::TimeToTarget => {
                "the time until the joint holds its target torque (ratio = reference time / variant time)"
            }
        }
    }
}

/// Everything one run computes.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    pub summary: SimSummary,
    pub metrics: Metrics,
    pub spectra: Spectra,
    /// Where the vibration comes from (when the run decomposed it, [`run_paths`]).
    pub paths: Option<Vec<PathContribution>>,
    /// Its vibration, paths and mounts by order of the blow rate (with `paths`).
    pub orders: Option<crate::mechanism::RunOrders>,
}

/// One transfer path's contribution to the sensor's Wh-weighted vibration
/// over the window ([`crate::model::transfer`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PathContribution {
    /// The path's name ([`crate::model::transfer::PATHS`]).
    pub path: String,
    /// Wh RMS of the contribution alone per axis, m/s².
    pub wh_rms: crate::metrics::Xyz,
    /// Its share of each axis' Wh mean square: the projection of its
    /// weighted contribution on the weighted total, Σ w_p·w / Σ w²; the
    /// shares of all paths sum to 1 (a share is negative where a path
    /// cancels part of the others).
    pub share: crate::metrics::Xyz,
    /// Its share of a_hv² (the axes' projections summed over their sum).
    pub share_a_hv: f64,
    /// One-third-octave Wh bands of the contribution alone.
    pub bands: Vec<crate::metrics::Band>,
}

/// The path contributions of a run, streamed: the run's own metrics (whose
/// weighted signal is the total) and each path's, with the projections
/// accumulated as they come.
struct PathsObserver {
    total: MetricsObserver,
    paths: Vec<MetricsStream>,
    mounts: Vec<crate::mechanism::MountStreams>,
    dot: [[f64; 3]; crate::model::transfer::NPATHS],
    total_sq: [f64; 3],
    seen: u64,
}

impl Observer for PathsObserver {
    #[inline(always)]
    fn observe(&mut self, i: u64, rec: &StepRecord) {
        self.total.observe(i, rec);
    }

    #[inline(always)]
    fn observe_paths(&mut self, i: u64, c: &[[f64; 3]; crate::model::transfer::NPATHS]) {
        for (s, a) in self.paths.iter_mut().zip(c) {
            s.push(i, *a);
        }
        let n = self.total.stream.window_samples_processed();
        if n != self.seen {
            self.seen = n;
            let w = self.total.stream.last_weighted();
            for k in 0..3 {
                self.total_sq[k] += w[k] * w[k];
            }
            for (d, s) in self.dot.iter_mut().zip(&self.paths) {
                let wp = s.last_weighted();
                for k in 0..3 {
                    d[k] += wp[k] * w[k];
                }
            }
        }
    }

    #[inline(always)]
    fn observe_mounts(&mut self, i: u64, signals: &crate::model::MountSignals) {
        for m in &mut self.mounts {
            let [force, drive, blocked, q] = signals[m.named.index];
            m.forces.push(i, [force, drive, blocked]);
            m.deflection.push(i, [q, 0.0, 0.0]);
        }
    }
}

impl PathsObserver {
    /// Each path's contribution (the run's own metrics are `self.total`'s).
    fn contributions(
        &self,
        paths: Vec<MetricsStream>,
        daily_hours: f64,
    ) -> Result<Vec<PathContribution>, MetricsError> {
        let all_sq: f64 = self.total_sq.iter().sum();
        let ratio = |d: f64, t: f64| if t > 0.0 { d / t } else { 0.0 };
        paths
            .into_iter()
            .zip(self.dot)
            .zip(crate::model::transfer::PATHS)
            .map(|((s, d), info)| {
                let (m, _) = s.finish(daily_hours)?;
                Ok(PathContribution {
                    path: info.name.to_string(),
                    wh_rms: m.wh_rms,
                    share: crate::metrics::Xyz::from_array(std::array::from_fn(|k| ratio(d[k], self.total_sq[k]))),
                    share_a_hv: ratio(d.iter().sum(), all_sq),
                    bands: m.bands,
                })
            })
            .collect()
    }
}

/// Runs `params` to the end with metrics and the path contributions
/// ([`crate::model::transfer`]): one run at a time (the receivers' cost grows
/// with the paths; such runs are analyses, not sweeps).
pub fn run_paths(params: &Params, cfg: &MetricsConfig, daily_hours: f64) -> Result<Outcome, SimError> {
    let model = Model::new(params)?.with_paths();
    let total = MetricsObserver::new(stream_for(params, &model, cfg)?);
    if !total.stream.at_most_one_per_sample() {
        return Err(window_error(
            params,
            "the path contributions need a record at least as fast as the weighting runs (integration.dt_s at most 1e-4 s)",
        ));
    }
    let paths = (0..crate::model::transfer::NPATHS)
        .map(|_| stream_for(params, &model, cfg))
        .collect::<Result<Vec<_>, _>>()?;
    let mounts = crate::model::mounts::NamedMount::of(params)
        .into_iter()
        .map(|named| {
            Ok(crate::mechanism::MountStreams {
                named,
                forces: stream_for(params, &model, cfg)?,
                deflection: stream_for(params, &model, cfg)?,
            })
        })
        .collect::<Result<Vec<_>, SimError>>()?;
    let mut obs = PathsObserver {
        total,
        paths,
        mounts,
        dot: [[0.0; 3]; crate::model::transfer::NPATHS],
        total_sq: [0.0; 3],
        seen: 0,
    };
    let summary = simulate(&model, &mut obs)?;
    let orders = crate::mechanism::run_orders(
        summary.tightening.blow_rate_hz,
        &obs.total.stream,
        &obs.paths,
        &obs.mounts,
    );
    let paths = std::mem::take(&mut obs.paths);
    // the run's own metrics first, as before: their error is the one to report
    let contributions = obs.contributions(paths, daily_hours);
    let mut outcome = finish(params, summary, obs.total.stream.finish(daily_hours))?;
    outcome.paths = Some(contributions.map_err(|e| window_error(params, e))?);
    outcome.orders = Some(orders);
    Ok(outcome)
}

impl Outcome {
    pub fn tightening(&self) -> Tightening {
        self.summary.tightening
    }
}

/// Runs `params` to the end with metrics; `extra` sees every step too.
pub fn run_with<O: Observer>(
    params: &Params,
    cfg: &MetricsConfig,
    daily_hours: f64,
    extra: &mut O,
) -> Result<Outcome, SimError> {
    let model = Model::new(params)?;
    let mut obs = (MetricsObserver::new(stream_for(params, &model, cfg)?), extra);
    let summary = simulate(&model, &mut obs)?;
    finish(params, summary, obs.0.stream.finish(daily_hours))
}

/// The metrics stream of a run of `model`.
fn stream_for(params: &Params, model: &Model, cfg: &MetricsConfig) -> Result<MetricsStream, SimError> {
    let (fs, total, window) = layout(model);
    MetricsStream::new(fs, total, window, cfg.clone()).map_err(|e| window_error(params, e))
}

/// A run's record for the metrics: rate, samples, window.
fn layout(model: &Model) -> (f64, u64, u64) {
    (1.0 / model.dt, model.steps, model.steps - model.window_start)
}

fn window_error(params: &Params, e: impl std::fmt::Display) -> SimError {
    SimError::Params(crate::error::ParamError::Invalid {
        field: "integration.window_s".into(),
        value: params.integration.window_s,
        fix: e.to_string(),
    })
}

/// A finished run's outcome from its summary and metrics stream.
fn finish(
    params: &Params,
    summary: SimSummary,
    metrics: Result<(Metrics, Spectra), MetricsError>,
) -> Result<Outcome, SimError> {
    let (metrics, spectra) = metrics.map_err(|e| window_error(params, e))?;
    for v in metrics
        .wh_rms
        .to_array()
        .iter()
        .chain(metrics.unweighted_rms.to_array().iter())
    {
        if !v.is_finite() {
            return Err(SimError::Diverged {
                t_s: params.integration.duration_s,
                what: "sensor acceleration",
                value: *v,
            });
        }
    }
    Ok(Outcome {
        summary,
        metrics,
        spectra,
        paths: None,
        orders: None,
    })
}

/// Runs every `params` with metrics, those that share a [`Structure`] in
/// SIMD lanes of `width` ([`crate::model::batch`]) with their metrics
/// streamed in lanes too; the outcomes in the order of `params`, each
/// equal to [`run`]'s.
pub fn run_batch(
    params: &[&Params],
    cfg: &MetricsConfig,
    daily_hours: f64,
    width: usize,
) -> Vec<Result<Outcome, SimError>> {
    let mut out: Vec<Option<Result<Outcome, SimError>>> = params.iter().map(|_| None).collect();
    // the runs that can start (model and metrics layout valid), by
    // structure in the order they come
    let mut groups: Vec<(Structure, Vec<(usize, Model)>)> = Vec::new();
    for (k, p) in params.iter().enumerate() {
        let ready = Model::new(p).map_err(SimError::from).and_then(|m| {
            let (fs, total, window) = layout(&m);
            crate::metrics::check_layout(fs, total, window, cfg).map_err(|e| window_error(p, e))?;
            Ok(m)
        });
        match ready {
            Err(e) => out[k] = Some(Err(e)),
            Ok(m) => {
                let s = m.structure();
                match groups.iter_mut().find(|g| g.0 == s) {
                    Some(g) => g.1.push((k, m)),
                    None => groups.push((s, vec![(k, m)])),
                }
            }
        }
    }
    for (_, runs) in groups {
        let (ks, models): (Vec<usize>, Vec<Model>) = runs.into_iter().unzip();
        let mut metrics = MetricsRuns::new(&models[0], cfg, daily_hours, ks.len());
        let refs: Vec<&Model> = models.iter().collect();
        let summaries = simulate_batch(&refs, &mut metrics, width);
        for ((k, summary), m) in ks.into_iter().zip(summaries).zip(metrics.metrics) {
            let m = m.expect("every lane closed");
            out[k] = Some(summary.and_then(|s| finish(params[k], s, m)));
        }
    }
    out.into_iter().map(|o| o.expect("every run computed")).collect()
}

/// [`run_batch`] with each run's error bars from `levels` step levels
/// ([`run_estimated`]) when given.
pub fn run_batch_estimated(
    params: &[&Params],
    cfg: &MetricsConfig,
    daily_hours: f64,
    levels: Option<u8>,
    width: usize,
) -> Vec<Result<(Outcome, Option<ErrorBars>), SimError>> {
    let base = run_batch(params, cfg, daily_hours, width);
    let Some(levels) = levels else {
        return base.into_iter().map(|r| r.map(|o| (o, None))).collect();
    };
    let mut series: Vec<Result<Vec<[f64; 8]>, SimError>> = base
        .iter()
        .map(|r| r.as_ref().map(|o| vec![bar_values(o)]).map_err(Clone::clone))
        .collect();
    let mut halved: Vec<Params> = params.iter().map(|p| (*p).clone()).collect();
    for _ in 1..levels.clamp(2, 3) {
        for p in &mut halved {
            p.integration.dt_s /= 2.0;
        }
        // only the runs still standing are run again
        let live: Vec<usize> = (0..params.len()).filter(|k| series[*k].is_ok()).collect();
        let refs: Vec<&Params> = live.iter().map(|k| &halved[*k]).collect();
        for (k, r) in live.into_iter().zip(run_batch(&refs, cfg, daily_hours, width)) {
            match r {
                Ok(o) => series[k].as_mut().expect("live").push(bar_values(&o)),
                Err(e) => series[k] = Err(e),
            }
        }
    }
    base.into_iter()
        .zip(series)
        .map(|(b, s)| {
            let (b, s) = (b?, s?);
            let bars = bars_of(&s, &b);
            Ok((b, Some(bars)))
        })
        .collect()
}

/// Estimated discretization errors of a run's Wh RMS per axis and a_hv,
/// and of what it delivers to the bolt (see [`crate::convergence`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ErrorBars {
    /// Step levels used: 2 (dt, dt/2) or 3 (dt, dt/2, dt/4).
    pub levels: u8,
    pub wh_rms: [Option<Estimate>; 3],
    pub a_hv: Option<Estimate>,
    /// Mean energy per blow (the published step reads it about 6 % low).
    #[serde(default)]
    pub energy_per_blow: Option<Estimate>,
    /// Mean peak torque per blow.
    #[serde(default)]
    pub peak_torque: Option<Estimate>,
    /// Mean angular impulse per blow.
    #[serde(default)]
    pub impulse_per_blow: Option<Estimate>,
    /// Time to the joint's target torque.
    #[serde(default)]
    pub time_to_target: Option<Estimate>,
}

impl ErrorBars {
    /// The estimate of a tightening metric's value.
    pub fn of_tightening(&self, m: TighteningMetric) -> Option<Estimate> {
        match m {
            TighteningMetric::EnergyPerBlow => self.energy_per_blow,
            TighteningMetric::PeakTorque => self.peak_torque,
            TighteningMetric::TimeToTarget => self.time_to_target,
        }
    }
}

/// Runs `params` at its step and at `levels − 1` halvings of it: the run at
/// the given step with the error of its metrics. `levels` is 2 or 3.
pub fn run_estimated(
    params: &Params,
    cfg: &MetricsConfig,
    daily_hours: f64,
    levels: u8,
) -> Result<(Outcome, ErrorBars), SimError> {
    let base = run(params, cfg, daily_hours)?;
    let bars = error_bars(params, cfg, daily_hours, levels, &base)?;
    Ok((base, bars))
}

/// The error bars of a run whose metrics at its own step are `base`: the
/// same run at dt/2 (and dt/4), then [`estimate`].
pub fn error_bars(
    params: &Params,
    cfg: &MetricsConfig,
    daily_hours: f64,
    levels: u8,
    base: &Outcome,
) -> Result<ErrorBars, SimError> {
    let mut series: Vec<[f64; 8]> = vec![bar_values(base)];
    let mut p = params.clone();
    for _ in 1..levels.clamp(2, 3) {
        p.integration.dt_s /= 2.0;
        series.push(bar_values(&run(&p, cfg, daily_hours)?));
    }
    Ok(bars_of(&series, base))
}

/// The values the error bars are taken of: Wh RMS x, y, z, a_hv, and the
/// per-blow values (a value the run lacks — no blow, target not reached —
/// is NaN, which `estimate` refuses).
fn bar_values(o: &Outcome) -> [f64; 8] {
    let (m, t) = (&o.metrics, &o.summary.tightening);
    let v = |x: Option<f64>| x.unwrap_or(f64::NAN);
    [
        m.wh_rms.x,
        m.wh_rms.y,
        m.wh_rms.z,
        m.a_hv,
        v(t.energy_per_blow_j),
        v(t.peak_torque_nm),
        v(t.impulse_per_blow_nms),
        v(t.time_to_target_s),
    ]
}

/// The error bars of a run from its [`bar_values`] at dt, dt/2 (, dt/4).
fn bars_of(series: &[[f64; 8]], base: &Outcome) -> ErrorBars {
    let of = |k: usize| estimate(&series.iter().map(|v| v[k]).collect::<Vec<_>>());
    let wh_rms = [of(0), of(1), of(2)];
    ErrorBars {
        levels: series.len() as u8,
        wh_rms,
        a_hv: crate::convergence::a_hv_bound(base.metrics.wh_rms.to_array(), wh_rms, of(3)),
        energy_per_blow: of(4),
        peak_torque: of(5),
        impulse_per_blow: of(6),
        time_to_target: of(7),
    }
}

/// How a configuration is replicated: `count` runs, replica r with the
/// return spring's preload moved by [`crate::uncertainty::replica_nudge`]
/// (seed, r, nudge) of itself; a configuration whose step bias is checked
/// also runs its first `check_replicas` replicas as [`BiasCheck`] says.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ReplicaPlan {
    pub count: usize,
    /// Largest relative nudge of the preload.
    pub nudge: f64,
    pub seed: u64,
    /// Replicas of the step-bias check, 1 ..= `count`.
    pub check_replicas: usize,
}

/// How a step bias is checked: the published Euler against the converged
/// scheme at the same step (the converged scheme changes by less than
/// 0.5 % when its step is halved, so the difference is the published
/// step's bias), the converged scheme against itself at dt/2.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum BiasCheck {
    /// The same step, the converged scheme: the difference is the bias.
    Converged,
    /// Half the step, the same scheme: the first-order bias at dt is twice the difference.
    HalfStep,
}

impl BiasCheck {
    /// The check of a run of `scheme`.
    pub fn of(scheme: crate::params::IntegrationScheme) -> Self {
        match scheme {
            crate::params::IntegrationScheme::PublishedEuler => Self::Converged,
            crate::params::IntegrationScheme::Converged => Self::HalfStep,
        }
    }

    /// The check run of `p`.
    pub fn params(self, p: &Params) -> Params {
        let mut q = p.clone();
        match self {
            Self::Converged => q.integration.scheme = crate::params::IntegrationScheme::Converged,
            Self::HalfStep => q.integration.dt_s /= 2.0,
        }
        q
    }

    /// The bias of the value at the study's step per unit of the
    /// difference between it and the check.
    pub fn bias_per_difference(self) -> f64 {
        match self {
            Self::Converged => 1.0,
            Self::HalfStep => crate::uncertainty::FIRST_ORDER_BIAS_PER_DIFFERENCE,
        }
    }
}

impl ReplicaPlan {
    /// Replica `r`'s parameters: the preload nudged (replica 0 is `params` as written).
    pub fn params(&self, params: &Params, r: usize) -> Params {
        let mut p = params.clone();
        p.hammer.spring_preload_n *= 1.0 + crate::uncertainty::replica_nudge(self.seed, r, self.nudge);
        p
    }

    /// The runs of a configuration: its replicas, then (when `checked`) the
    /// step-bias check of its first `check_replicas`.
    fn runs(&self, params: &Params, checked: bool) -> Vec<Params> {
        let r = self.count.max(1);
        let mut runs: Vec<Params> = (0..r).map(|k| self.params(params, k)).collect();
        if checked {
            let check = BiasCheck::of(params.integration.scheme);
            runs.extend((0..self.check_replicas.clamp(1, r)).map(|k| check.params(&self.params(params, k))));
        }
        runs
    }

    /// The replicas of a configuration from the values of its [`Self::runs`].
    fn replicas(&self, params: &Params, mut values: Vec<[f64; 8]>) -> Replicas {
        let r = self.count.max(1);
        let check = (values.len() > r).then(|| StepCheck {
            kind: BiasCheck::of(params.integration.scheme),
            values: values.split_off(r),
        });
        Replicas {
            nudges: (0..r)
                .map(|k| crate::uncertainty::replica_nudge(self.seed, k, self.nudge))
                .collect(),
            at_dt: values,
            check,
        }
    }
}

/// The values of a configuration's replicas ([`REPLICA_VALUES`] each): at
/// its step, and its step-bias check where it was run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Replicas {
    /// Each replica's relative preload nudge (0 for replica 0).
    pub nudges: Vec<f64>,
    #[serde(with = "nan_as_null")]
    pub at_dt: Vec<[f64; 8]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub check: Option<StepCheck>,
}

/// Replica values as JSON stores them: a value a run lacks (NaN) as null,
/// read back as NaN (JSON has no NaN).
mod nan_as_null {
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    pub fn serialize<S: Serializer>(v: &[[f64; 8]], s: S) -> Result<S::Ok, S::Error> {
        let opt: Vec<[Option<f64>; 8]> = v.iter().map(|r| r.map(|x| x.is_finite().then_some(x))).collect();
        opt.serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<[f64; 8]>, D::Error> {
        let opt: Vec<[Option<f64>; 8]> = Vec::deserialize(d)?;
        Ok(opt.into_iter().map(|r| r.map(|x| x.unwrap_or(f64::NAN))).collect())
    }
}

/// A step-bias check's runs: how, and each one's values (the first replicas').
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StepCheck {
    pub kind: BiasCheck,
    #[serde(with = "nan_as_null")]
    pub values: Vec<[f64; 8]>,
}

/// What each replica records, in this order: Wh RMS x, y, z, a_hv (m/s²),
/// energy per blow (J), peak torque per blow (N m), angular impulse per
/// blow (N m s), time to target (s); a value the run lacks is NaN.
pub const REPLICA_VALUES: [&str; 8] = [
    "wh_rms_x",
    "wh_rms_y",
    "wh_rms_z",
    "a_hv",
    "energy_per_blow_j",
    "peak_torque_nm",
    "impulse_per_blow_nms",
    "time_to_target_s",
];

impl Replicas {
    /// Value `k` ([`REPLICA_VALUES`]) of every replica at dt.
    pub fn at_dt(&self, k: usize) -> Vec<f64> {
        self.at_dt.iter().map(|v| v[k]).collect()
    }
    /// Value `k` of every check run, when checked.
    pub fn checked(&self, k: usize) -> Option<Vec<f64>> {
        self.check.as_ref().map(|c| c.values.iter().map(|v| v[k]).collect())
    }
    /// The replica mean of value `k` at dt (NaN when a replica lacks it).
    pub fn mean(&self, k: usize) -> f64 {
        self.at_dt.iter().map(|v| v[k]).sum::<f64>() / self.at_dt.len().max(1) as f64
    }

    /// What in a configuration's metrics `m` (its replicas' means,
    /// [`Replicas::with_means`]) or in its replicas is not derived as they
    /// derive it, if anything (a record edited by hand): each replica's
    /// a_hv against the root-sum-square of its Wh RMS, the metrics' Wh RMS
    /// and a_hv against the replicas' means.
    pub fn inconsistency(&self, m: &crate::metrics::Metrics) -> Option<String> {
        use crate::metrics::same;
        let checks = self.check.iter().flat_map(|c| &c.values);
        for (r, v) in self.at_dt.iter().chain(checks).enumerate() {
            let total = crate::metrics::vibration_total_value(crate::metrics::Xyz::from_array([v[0], v[1], v[2]]));
            if !same(v[3], total) {
                return Some(format!(
                    "replica {r}'s a_hv {} is not the root-sum-square {total} of its Wh RMS",
                    v[3]
                ));
            }
        }
        let means = m.wh_rms.to_array();
        if let Some(k) = (0..3).find(|&k| !same(means[k], self.mean(k))) {
            return Some(format!(
                "the Wh RMS {} is not the mean {} of its replicas",
                means[k],
                self.mean(k)
            ));
        }
        (!same(m.a_hv, self.mean(3)))
            .then(|| format!("a_hv {} is not the mean {} of its replicas", m.a_hv, self.mean(3)))
    }

    /// `o` (replica 0's outcome) with the configuration's values: the
    /// replicas' means of the Wh RMS per axis and a_hv (in m/s² and g, and
    /// the exposure from that a_hv) and of the per-blow values (none when a
    /// replica lacks one). Its bands, peaks, spectra and the rest of its
    /// summary stay replica 0's.
    pub fn with_means(&self, mut o: Outcome, daily_hours: f64) -> Outcome {
        let m = &mut o.metrics;
        m.wh_rms = crate::metrics::Xyz::from_array(std::array::from_fn(|k| self.mean(k)));
        m.wh_rms_g = crate::metrics::Xyz::from_array(m.wh_rms.to_array().map(|v| v / crate::metrics::G));
        m.a_hv = self.mean(3);
        m.a_hv_g = m.a_hv / crate::metrics::G;
        m.exposure = crate::metrics::exposure(m.a_hv, daily_hours);
        let t = &mut o.summary.tightening;
        let mean = |k: usize| Some(self.mean(k)).filter(|v| v.is_finite());
        t.energy_per_blow_j = mean(4);
        t.peak_torque_nm = mean(5);
        t.impulse_per_blow_nms = mean(6);
        t.time_to_target_s = mean(7);
        o
    }
}

/// Runs every configuration of `params` as `plan`'s replicas in SIMD lanes
/// (all runs of all configurations in one [`run_batch`]), those with
/// `checked[k]` with their step-bias check, those with `paths[k]` with
/// replica 0 decomposed into its transfer paths ([`run_paths`], one at a
/// time): replica 0's outcome (the configuration as written, its spectra
/// and summary) with the replicas' means ([`Replicas::with_means`]) and
/// every replica's values. A configuration fails when any of its runs fails.
pub fn run_batch_replicated(
    params: &[&Params],
    checked: &[bool],
    paths: &[bool],
    cfg: &MetricsConfig,
    daily_hours: f64,
    plan: &ReplicaPlan,
    width: usize,
) -> Vec<Result<(Outcome, Replicas), SimError>> {
    let per: Vec<Vec<Params>> = params.iter().zip(checked).map(|(p, c)| plan.runs(p, *c)).collect();
    // replica 0 of a decomposed configuration runs alone, the rest in lanes
    let decomposed: Vec<Option<Result<Outcome, SimError>>> = params
        .iter()
        .zip(paths)
        .map(|(p, d)| d.then(|| run_paths(p, cfg, daily_hours)))
        .collect();
    let all: Vec<&Params> = per
        .iter()
        .zip(paths)
        .flat_map(|(runs, d)| runs.iter().skip(usize::from(*d)))
        .collect();
    let mut outs = run_batch(&all, cfg, daily_hours, width).into_iter();
    params
        .iter()
        .zip(&per)
        .zip(decomposed)
        .map(|((p, runs), first)| {
            let mut outcomes: Vec<Result<Outcome, SimError>> = first.into_iter().collect();
            let rest = runs.len() - outcomes.len();
            outcomes.extend(outs.by_ref().take(rest));
            let mut first = None;
            let mut values = Vec::with_capacity(runs.len());
            for o in outcomes {
                let o = o?;
                values.push(bar_values(&o));
                first.get_or_insert(o);
            }
            let replicas = plan.replicas(p, values);
            Ok((
                replicas.with_means(first.expect("at least one run"), daily_hours),
                replicas,
            ))
        })
        .collect()
}

/// Runs `params` to the end with metrics.
pub fn run(params: &Params, cfg: &MetricsConfig, daily_hours: f64) -> Result<Outcome, SimError> {
    run_with(params, cfg, daily_hours, &mut ())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A configuration's metrics are its replicas' means, so its a_hv is
    /// not the root-sum-square of its mean Wh RMS, yet consistent; an edit
    /// of a replica or of a mean is found.
    #[test]
    fn replica_means_are_consistent_and_an_edit_of_either_is_found() {
        let row = |x: f64, y: f64, z: f64| [x, y, z, (x * x + y * y + z * z).sqrt(), 1.0, 2.0, 3.0, f64::NAN];
        let reps = Replicas {
            nudges: vec![0.0, 1e-7],
            at_dt: vec![row(3.0, 1.0, 2.0), row(1.0, 2.0, 2.5)],
            check: None,
        };
        let x = crate::metrics::Xyz::from_array([2.0, 1.5, 2.25]);
        let fs = 20_000.0;
        let sig: Vec<f64> = (0..40_000).map(|i| (i as f64 / fs * 250.0).sin()).collect();
        let (mut m, _) = crate::metrics::analyze_record(&sig, &sig, &sig, fs, 1.0, 1.0, Default::default()).unwrap();
        m.wh_rms = x;
        m.a_hv = reps.mean(3);
        assert_eq!(reps.inconsistency(&m), None);
        assert!(
            m.a_hv != crate::metrics::vibration_total_value(x),
            "the mean of a_hv is not the a_hv of the means"
        );
        let mut edited = reps.clone();
        edited.at_dt[1][3] *= 1.01;
        assert!(edited.inconsistency(&m).unwrap().contains("replica 1"));
        let mut m2 = m.clone();
        m2.a_hv *= 0.5;
        assert!(reps.inconsistency(&m2).unwrap().contains("mean"));
    }
    use crate::model::batch::supported_widths;
    use crate::params::MechanismForm;
    use crate::presets::{hand, preset};

    /// A run that diverges in a batch whose metrics stream in lanes fails
    /// as it fails alone; its neighbours' outcomes are their own, bit for
    /// bit (the diverged lane's garbage stays in its lane).
    #[test]
    fn a_diverging_lane_leaves_its_neighbours_metrics_alone() {
        let params: Vec<Params> = ["sample-1", "sample-2", "sample-3", "sample-4", "sample-5"]
            .iter()
            .map(|h| {
                let mut p = preset("fixed-anvil").unwrap();
                hand(h).unwrap().apply(&mut p);
                p.integration.duration_s = 0.7;
                p.integration.window_s = 0.6;
                p
            })
            .collect();
        let cfg = MetricsConfig::default();
        let models: Vec<Model> = params
            .iter()
            .enumerate()
            .map(|(k, p)| {
                let mut m = Model::new(p).unwrap();
                if k == 2 {
                    m.stiffen_grip_for_tests(1e8);
                }
                m
            })
            .collect();
        let alone: Vec<String> = models
            .iter()
            .zip(&params)
            .map(|(m, p)| {
                let mut obs = MetricsObserver::new(stream_for(p, m, &cfg).unwrap());
                let out = simulate(m, &mut obs).and_then(|s| finish(p, s, obs.stream.finish(2.0)));
                format!("{out:?}")
            })
            .collect();
        assert!(
            alone[2].contains("Diverged") && alone[1].contains("wh_rms_stat_pct: Some"),
            "{}",
            alone[2]
        );
        for width in supported_widths() {
            let mut metrics = MetricsRuns::new(&models[0], &cfg, 2.0, models.len());
            let refs: Vec<&Model> = models.iter().collect();
            let summaries = simulate_batch(&refs, &mut metrics, width);
            for (k, (summary, m)) in summaries.into_iter().zip(metrics.metrics).enumerate() {
                let out = summary.and_then(|s| finish(&params[k], s, m.unwrap()));
                assert!(format!("{out:?}") == alone[k], "width {width}, run {k}: {out:?}");
            }
        }
    }

    /// Replica values a run lacks (NaN: no joint, no time to target) are
    /// stored as null and read back as NaN: a replicated run survives the
    /// cache and `results.json`.
    #[test]
    fn replicas_round_trip_through_json_with_missing_values() {
        let r = Replicas {
            nudges: vec![0.0, 5e-8],
            at_dt: vec![[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, f64::NAN]; 2],
            check: Some(StepCheck {
                kind: BiasCheck::Converged,
                values: vec![[1.5, 2.0, 3.0, 4.0, f64::NAN, 6.0, 7.0, f64::NAN]],
            }),
        };
        let text = serde_json::to_string(&r).unwrap();
        assert!(text.contains("null") && !text.contains("NaN"), "{text}");
        let back: Replicas = serde_json::from_str(&text).unwrap();
        assert_eq!(format!("{back:?}"), format!("{r:?}"));
    }

    /// Runs in lanes, their metrics streamed in lanes too, give each run's
    /// own outcome to the bit: over a window long enough for the blow
    /// statistics (blocks closing on each lane's own blows), in the
    /// published and the consistent form, with a run that cannot start.
    #[test]
    fn a_batch_gives_each_run_its_own_outcome() {
        let mut params = Vec::new();
        for form in [MechanismForm::Published, MechanismForm::Consistent] {
            for (k, h) in ["sample-1", "sample-2", "sample-3", "sample-4", "sample-5"]
                .iter()
                .enumerate()
            {
                let mut p = preset("fixed-anvil").unwrap();
                hand(h).unwrap().apply(&mut p);
                p.mechanism.form = form;
                p.motor.speed_rpm *= 1.0 + 0.02 * k as f64;
                p.integration.duration_s = 0.7;
                p.integration.window_s = 0.6;
                params.push(p);
            }
        }
        // a window longer than the run: refused before any step, alone
        params[3].integration.window_s = 0.9;
        let refs: Vec<&Params> = params.iter().collect();
        let cfg = MetricsConfig::default();
        let alone: Vec<String> = refs.iter().map(|p| format!("{:?}", run(p, &cfg, 2.0))).collect();
        assert!(alone[3].contains("window_s"), "{}", alone[3]);
        assert!(alone[0].contains("wh_rms_stat_pct: Some"), "{}", alone[0]);
        for width in supported_widths() {
            let batch = run_batch(&refs, &cfg, 2.0, width);
            for (k, b) in batch.iter().enumerate() {
                assert!(format!("{b:?}") == alone[k], "width {width}, run {k}: {b:?}");
            }
        }
    }
}
