//! What a run is and what it produced: the model version, the run's
//! content hash, its result and the counts of an execution. The lowest layer
//! of the study code: the cache, the executor, the tables and the report
//! all speak these types.

use crate::metrics::{Metrics, MetricsConfig, Spectra};
use crate::model::SimSummary;
use crate::simulation::{ErrorBars, ReplicaPlan, Replicas, Tightening};
use crate::study::digest::hex;
use crate::study::expand::{Point, RunSpec};
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

/// Version of the model equations; part of every run's hash, bumped whenever
/// a change of the physics or metrics would change a number.
pub const MODEL_VERSION: &str = "mitigate-model-13";

/// Status of a run as stored (`"Ok"` or `{"Failed": {"reason": …}}`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
enum StoredStatus {
    Ok,
    Failed { reason: String },
}

/// What a run produced.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// The run finished: its metrics, tightening proxy and summary.
    Computed(Box<Computed>),
    /// The run could not finish (diverged, rejected parameters), and why.
    Failed { reason: String },
}

/// The results of a run that finished.
#[derive(Debug, Clone, PartialEq)]
pub struct Computed {
    pub metrics: Metrics,
    /// Amplitude spectra; kept in the cache and in a report's
    /// `spectra.parquet`, absent when read back from `results.json` alone.
    pub spectra: Option<Spectra>,
    /// The run's summary, with what it delivers to the bolt (`summary.tightening`).
    pub summary: SimSummary,
    /// Discretization errors, when the study asked for them.
    pub errors: Option<ErrorBars>,
    /// Every replica's values, when the study replicates its configurations
    /// (`metrics`, `spectra` and `summary` are replica 0's: the
    /// configuration as written).
    pub replicas: Option<Replicas>,
    /// Where the vibration comes from, when the study asked (`paths: true`).
    pub paths: Option<Vec<crate::simulation::PathContribution>>,
    /// Its vibration, paths and mounts by order of the blow rate (with `paths`).
    pub orders: Option<crate::mechanism::RunOrders>,
}

/// Everything a study keeps of one run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(into = "StoredRun", try_from = "StoredRun")]
pub struct RunResult {
    pub index: usize,
    pub variant: String,
    pub concept: String,
    pub hand: String,
    /// The model form (empty when the study lists no forms).
    pub form: String,
    pub swept: Point,
    /// Content hash of the resolved parameters, metric settings and model version.
    pub hash: String,
    pub outcome: Outcome,
    /// Wall time of the computation, s (not part of the results' identity).
    pub wall_s: f64,
    /// True when taken from the cache.
    pub cached: bool,
}

impl RunResult {
    /// The results when the run finished.
    pub fn computed(&self) -> Option<&Computed> {
        match &self.outcome {
            Outcome::Computed(c) => Some(c),
            Outcome::Failed { .. } => None,
        }
    }
    pub fn metrics(&self) -> Option<&Metrics> {
        self.computed().map(|c| &c.metrics)
    }
    pub fn spectra(&self) -> Option<&Spectra> {
        self.computed().and_then(|c| c.spectra.as_ref())
    }
    /// Every replica's values, when the study replicates its configurations.
    pub fn replicas(&self) -> Option<&Replicas> {
        self.computed().and_then(|c| c.replicas.as_ref())
    }

    /// What in the run's numbers is not derived as the run derives them, if
    /// anything (an edit): its metrics ([`crate::metrics::Metrics::inconsistency`]),
    /// and with replicas each replica and their means (`Replicas::inconsistency`).
    pub fn inconsistency(&self) -> Option<String> {
        let c = self.computed()?;
        match &c.replicas {
            None => c.metrics.inconsistency(true),
            Some(r) => c.metrics.inconsistency(false).or_else(|| r.inconsistency(&c.metrics)),
        }
    }
    pub fn tightening(&self) -> Option<Tightening> {
        self.computed().map(|c| c.summary.tightening)
    }
    pub fn is_ok(&self) -> bool {
        self.computed().is_some()
    }
    /// Why the run failed.
    pub fn reason(&self) -> Option<&str> {
        match &self.outcome {
            Outcome::Failed { reason } => Some(reason),
            Outcome::Computed(_) => None,
        }
    }
    /// `ok` or `failed`, as the tables write it.
    pub fn status_label(&self) -> &'static str {
        if self.is_ok() {
            STATUS_OK
        } else {
            STATUS_FAILED
        }
    }
    /// The same result with its spectra replaced.
    pub fn with_spectra(mut self, spectra: Option<Spectra>) -> Self {
        if let Outcome::Computed(c) = &mut self.outcome {
            c.spectra = spectra;
        }
        self
    }
}

/// Status label of a finished run in the tables.
pub const STATUS_OK: &str = "ok";
/// Status label of a failed run in the tables.
pub const STATUS_FAILED: &str = "failed";

/// The stored layout of a run (`results.json`, cache records): a status and
/// the results as optional fields, checked on reading so that a result
/// marked ok always has its metrics.
#[derive(Serialize, Deserialize)]
struct StoredRun {
    index: usize,
    variant: String,
    concept: String,
    hand: String,
    #[serde(default, skip_serializing_if = "String::is_empty")]
    form: String,
    swept: Point,
    hash: String,
    status: StoredStatus,
    metrics: Option<Metrics>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    spectra: Option<Spectra>,
    summary: Option<SimSummary>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    errors: Option<ErrorBars>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    replicas: Option<Replicas>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    paths: Option<Vec<crate::simulation::PathContribution>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    orders: Option<crate::mechanism::RunOrders>,
    wall_s: f64,
    #[serde(default)]
    cached: bool,
}

impl From<RunResult> for StoredRun {
    fn from(r: RunResult) -> Self {
        let (status, metrics, spectra, summary, errors, replicas, paths, orders) = match r.outcome {
            Outcome::Computed(c) => {
                let c = *c;
                (
                    StoredStatus::Ok,
                    Some(c.metrics),
                    c.spectra,
                    Some(c.summary),
                    c.errors,
                    c.replicas,
                    c.paths,
                    c.orders,
                )
            }
            Outcome::Failed { reason } => (
                StoredStatus::Failed { reason },
                None,
                None,
                None,
                None,
                None,
                None,
                None,
            ),
        };
        StoredRun {
            index: r.index,
            variant: r.variant,
            concept: r.concept,
            hand: r.hand,
            form: r.form,
            swept: r.swept,
            hash: r.hash,
            status,
            metrics,
            spectra,
            summary,
            errors,
            replicas,
            paths,
            orders,
            wall_s: r.wall_s,
            cached: r.cached,
        }
    }
}

impl TryFrom<StoredRun> for RunResult {
    type Error = String;
    fn try_from(s: StoredRun) -> Result<Self, String> {
        let outcome = match s.status {
            StoredStatus::Ok => match (s.metrics, s.summary) {
                (Some(metrics), Some(summary)) => Outcome::Computed(Box::new(Computed {
                    metrics,
                    spectra: s.spectra,
                    summary,
                    errors: s.errors,
                    replicas: s.replicas,
                    paths: s.paths,
                    orders: s.orders,
                })),
                _ => return Err(format!("run {} is marked ok but lacks its metrics", s.index)),
            },
            StoredStatus::Failed { reason } => Outcome::Failed { reason },
        };
        Ok(RunResult {
            index: s.index,
            variant: s.variant,
            concept: s.concept,
            hand: s.hand,
            form: s.form,
            swept: s.swept,
            hash: s.hash,
            outcome,
            wall_s: s.wall_s,
            cached: s.cached,
        })
    }
}

/// How the runs of a study are computed.
#[derive(Debug, Clone)]
pub struct RunSettings {
    pub metrics: MetricsConfig,
    pub daily_hours: f64,
    /// Step levels of the error estimate (2 or 3); `None` = no estimate.
    pub error_levels: Option<u8>,
    /// How each configuration is replicated; `None` = one run each.
    pub replicas: Option<ReplicaPlan>,
}

/// Content hash of one run: model version, resolved parameters, metric settings.
pub fn run_hash(spec: &RunSpec, settings: &RunSettings) -> String {
    let mut h = Sha256::new();
    h.update(MODEL_VERSION.as_bytes());
    h.update(serde_json::to_vec(&spec.params).expect("params serialise"));
    h.update(serde_json::to_vec(&settings.metrics).expect("config serialises"));
    h.update(settings.daily_hours.to_bits().to_le_bytes());
    if let Some(levels) = settings.error_levels {
        h.update(b"error-levels");
        h.update([levels]);
    }
    if let Some(r) = &settings.replicas {
        h.update(b"replicas-v1");
        h.update((r.count as u64).to_le_bytes());
        h.update(r.nudge.to_bits().to_le_bytes());
        h.update(r.seed.to_le_bytes());
        if spec.step_bias {
            h.update(b"step-bias");
            h.update((r.check_replicas as u64).to_le_bytes());
        }
    }
    if spec.paths {
        // v3: with the orders and the mounts (`crate::mechanism`)
        h.update(b"paths-v3");
    }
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
