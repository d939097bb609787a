//! One run: the model integrated with the metrics streamed alongside.
//! Pure: no I/O, no threads; the caller may add its own [`Observer`] (a
//! trajectory writer, say) to see every step.

use crate::error::SimError;
use crate::metrics::{Metrics, MetricsConfig, MetricsStream, Spectra};
use crate::model::{simulate, Model, Observer, SimSummary, StepRecord};
use crate::params::Params;
use serde::{Deserialize, Serialize};

/// Feeds the sensor accelerations of each step to a [`MetricsStream`].
pub struct MetricsObserver {
    pub stream: MetricsStream,
}

impl Observer for MetricsObserver {
    #[inline(always)]
    fn observe(&mut self, i: u64, rec: &StepRecord) {
        self.stream.push(i, rec.accel);
    }
}

/// Tightening proxy and strike statistics of a run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Tightening {
    /// Strikes per second in the window, Hz (one per impact event).
    pub blow_rate_hz: f64,
    /// Mean angular impulse delivered to the anvil per second, r_ham·∫(F_p1+F_p2)dt / T, N m.
    pub anvil_impulse: f64,
}

/// Everything one run computes.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    pub summary: SimSummary,
    pub metrics: Metrics,
    pub spectra: Spectra,
}

impl Outcome {
    pub fn tightening(&self) -> Tightening {
        Tightening {
            blow_rate_hz: self.summary.blow_rate_hz,
            anvil_impulse: self.summary.anvil_impulse,
        }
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
    let fs = 1.0 / model.dt;
    let stream = MetricsStream::new(fs, model.steps, model.steps - model.window_start, cfg.clone()).map_err(|e| {
        SimError::Params(crate::error::ParamError::Invalid {
            field: "integration.window_s".into(),
            value: params.integration.window_s,
            fix: e.to_string(),
        })
    })?;
    let mut obs = (MetricsObserver { stream }, extra);
    let summary = simulate(&model, &mut obs)?;
    let (metrics, spectra) = obs.0.stream.finish(daily_hours).map_err(|e| {
        SimError::Params(crate::error::ParamError::Invalid {
            field: "integration.window_s".into(),
            value: params.integration.window_s,
            fix: e.to_string(),
        })
    })?;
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
    })
}

/// Runs `params` to the end with metrics.
pub fn run(params: &Params, cfg: &MetricsConfig, daily_hours: f64) -> Result<Outcome, SimError> {
    run_with(params, cfg, daily_hours, &mut ())
}
