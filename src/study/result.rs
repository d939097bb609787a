//! What a run is and what it produced: the model version, the run's
//! content hash, its result and the counts of an execution. The lowest layer
//! of the study code: the cache, the executor, the tables and the report
//! all speak these types.

use super::digest::hex;
use super::expand::RunSpec;
use crate::metrics::{Metrics, MetricsConfig, Spectra};
use crate::model::SimSummary;
use crate::simulation::Tightening;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

/// Version of the model equations; part of every run's hash, bumped whenever
/// a change of the physics or metrics would change a number.
pub const MODEL_VERSION: &str = "mitigate-model-2";

/// Outcome of one run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum RunStatus {
    Ok,
    Failed { reason: String },
}

impl RunStatus {
    pub fn label(&self) -> &'static str {
        match self {
            RunStatus::Ok => "ok",
            RunStatus::Failed { .. } => "failed",
        }
    }
    pub fn is_ok(&self) -> bool {
        matches!(self, RunStatus::Ok)
    }
    pub fn reason(&self) -> Option<&str> {
        match self {
            RunStatus::Ok => None,
            RunStatus::Failed { reason } => Some(reason),
        }
    }
}

/// Everything a study keeps of one run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunResult {
    pub index: usize,
    pub variant: String,
    pub concept: String,
    pub hand: String,
    pub swept: Vec<(String, f64)>,
    /// Content hash of the resolved parameters, metric settings and model version.
    pub hash: String,
    pub status: RunStatus,
    pub metrics: Option<Metrics>,
    /// Amplitude spectra (kept in the cache and in a report's `spectra.parquet`,
    /// not in `results.json`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub spectra: Option<Spectra>,
    pub tightening: Option<Tightening>,
    pub summary: Option<SimSummary>,
    /// Wall time of the computation, s (not part of the results' identity).
    pub wall_s: f64,
    /// True when taken from the cache.
    #[serde(default)]
    pub cached: bool,
}

/// How the runs of a study are computed.
#[derive(Debug, Clone)]
pub struct RunSettings {
    pub metrics: MetricsConfig,
    pub daily_hours: f64,
}

/// Content hash of one run: model version, resolved parameters, metric settings.
pub fn run_hash(spec: &RunSpec, settings: &RunSettings) -> String {
    let mut h = Sha256::new();
    h.update(MODEL_VERSION.as_bytes());
    h.update(serde_json::to_vec(&spec.params).expect("params serialise"));
    h.update(serde_json::to_vec(&settings.metrics).expect("config serialises"));
    h.update(settings.daily_hours.to_bits().to_le_bytes());
    hex(&h.finalize())
}

/// Counts of an execution.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct ExecStats {
    pub computed: usize,
    pub cached: usize,
    pub corrupt_cache_records: usize,
}

impl std::ops::Add for ExecStats {
    type Output = Self;
    fn add(self, o: Self) -> Self {
        Self {
            computed: self.computed + o.computed,
            cached: self.cached + o.cached,
            corrupt_cache_records: self.corrupt_cache_records + o.corrupt_cache_records,
        }
    }
}

impl std::ops::AddAssign for ExecStats {
    fn add_assign(&mut self, o: Self) {
        *self = *self + o;
    }
}
