//! A study's design optimisation (`optimize:`): the concept whose hardware
//! is designed, its variables with their bounds, the objective over the
//! operators and the forms, the constraints, the method and the budget —
//! and the checks made before any run.

use crate::params::ParamPath;
use crate::study::expand::{Plan, BASELINE};
use crate::study::StudyError;
use serde::{Deserialize, Serialize};

/// Largest budget of runs an optimisation may ask for.
pub const MAX_BUDGET_RUNS: usize = 1_000_000;
/// Most variables (COBYLA's simplex has one more vertex than variables).
pub const MAX_VARIABLES: usize = 8;
/// Most starts of the search.
pub const MAX_STARTS: usize = 50;

/// The design of one concept optimised over its parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Optimize {
    /// The variant (of `variants`) whose hardware is designed: its
    /// transforms fit the hardware, the variables then set its parameters.
    pub concept: String,
    /// The parameters optimised, each with its bounds (continuous).
    pub variables: Vec<Variable>,
    /// What is minimised. Default: a_hv, the worst operator, the worst form.
    #[serde(default)]
    pub objective: Objective,
    /// What every design must satisfy (all operators, all forms). Default none.
    #[serde(default)]
    pub constraints: Vec<Constraint>,
    /// The optimiser. Default (and only) `Cobyla`.
    #[serde(default)]
    pub method: Method,
    /// Most simulation runs the search may spend (each design runs every
    /// operator of every form; the baseline's runs are not counted).
    pub budget_runs: usize,
    /// Seed of the search's starts after the first (the box's centre). Default 0.
    #[serde(default)]
    pub seed: u64,
    /// Number of starts the budget is shared among. Default 2.
    #[serde(default = "default_starts")]
    pub starts: usize,
}

fn default_starts() -> usize {
    2
}

/// One optimised parameter: its dotted path and bounds (in its own unit).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Variable {
    pub path: ParamPath,
    pub low: f64,
    pub high: f64,
}

/// The objective: a vibration metric over the operators (mean or worst),
/// then the worst over the study's forms.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Objective {
    #[serde(default)]
    pub metric: Metric,
    #[serde(default)]
    pub over: Over,
}

/// The vibration metric minimised, m/s².
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Metric {
    /// The vibration total value a_hv.
    #[default]
    AHv,
    /// One axis' Wh-weighted RMS.
    WhRmsX,
    WhRmsY,
    WhRmsZ,
}

impl Metric {
    pub fn label(self) -> &'static str {
        match self {
            Metric::AHv => "a_hv",
            Metric::WhRmsX => "wh_rms_x",
            Metric::WhRmsY => "wh_rms_y",
            Metric::WhRmsZ => "wh_rms_z",
        }
    }
}

/// How the operators' values combine.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Over {
    Mean,
    #[default]
    Worst,
}

/// A constraint every design must satisfy, for every operator in every form.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Constraint {
    /// Energy per blow against the baseline's of the same operator and
    /// form at least this ratio, -.
    TighteningRatio(f64),
    /// Peak torque per blow against the baseline's at least this ratio, -.
    PeakTorqueRatio(f64),
    /// Blow rate at least this, Hz.
    BlowRateHz(f64),
    /// The carrier isolator's travel at most this, mm.
    IsolatorTravelMm(f64),
    /// Mass added to the tool (isolated handle and axial absorber) at most this, kg.
    AddedMassKg(f64),
}

impl Constraint {
    /// The constraint's name and limit as the report writes them.
    pub fn describe(&self) -> String {
        match self {
            Constraint::TighteningRatio(r) => format!("energy per blow ≥ {r} × the baseline's"),
            Constraint::PeakTorqueRatio(r) => format!("peak torque ≥ {r} × the baseline's"),
            Constraint::BlowRateHz(b) => format!("blow rate ≥ {b} Hz"),
            Constraint::IsolatorTravelMm(t) => format!("isolator travel ≤ {t} mm"),
            Constraint::AddedMassKg(m) => format!("added mass ≤ {m} kg"),
        }
    }

    /// A column name for the constraint's margin.
    pub fn column(&self) -> &'static str {
        match self {
            Constraint::TighteningRatio(_) => "margin_energy_ratio",
            Constraint::PeakTorqueRatio(_) => "margin_peak_torque_ratio",
            Constraint::BlowRateHz(_) => "margin_blow_rate_hz",
            Constraint::IsolatorTravelMm(_) => "margin_isolator_travel_mm",
            Constraint::AddedMassKg(_) => "margin_added_mass_kg",
        }
    }
}

/// The optimiser.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Method {
    /// Powell's COBYLA (the `cobyla` crate), restarted from seeded starts.
    #[default]
    Cobyla,
}

/// Checks an optimisation against its plan before anything runs: the
/// concept, the variables and bounds, the constraints' limits, the budget.
/// Returns the number of runs one design costs (operators × forms).
pub fn check(plan: &Plan, opt: &Optimize) -> Result<usize, StudyError> {
    let err = |needle: &str, message: String| plan.file.error_at(needle, 0, format!("optimize: {message}"));
    let s = &plan.file.study;
    if s.calibration.is_some() || s.type_test.is_some() || plan.design.is_some() {
        return Err(err(
            "optimize",
            "a study optimises, calibrates, declares or samples a design, one at a time; \
             give the optimisation its own study"
                .into(),
        ));
    }
    let template: Vec<_> = plan.runs.iter().filter(|r| r.concept == opt.concept).collect();
    if opt.concept == BASELINE || template.is_empty() {
        let names: Vec<&str> = plan
            .variants
            .iter()
            .filter(|v| v.name != BASELINE)
            .map(|v| v.concept.as_str())
            .collect();
        return Err(err(
            "concept",
            format!(
                "concept `{}` is not a variant of the study (or not defined in any form); name one of: {}",
                opt.concept,
                if names.is_empty() {
                    "(none: add the concept to `variants`)".to_string()
                } else {
                    names.join(", ")
                }
            ),
        ));
    }
    if opt.variables.is_empty() || opt.variables.len() > MAX_VARIABLES {
        return Err(err(
            "variables",
            format!(
                "{} variables; give 1 to {MAX_VARIABLES} (e.g. Variable(path: \"mitigation.isolator_hz\", low: 20, high: 120))",
                opt.variables.len()
            ),
        ));
    }
    for (i, v) in opt.variables.iter().enumerate() {
        if !(v.low.is_finite() && v.high.is_finite() && v.low < v.high) {
            return Err(plan.file.error_at(
                "Variable(",
                i,
                format!(
                    "optimize: variable `{}`: bounds low = {}, high = {}: give finite bounds with low < high",
                    v.path, v.low, v.high
                ),
            ));
        }
        if opt.variables[..i].iter().any(|w| w.path == v.path) {
            return Err(err(
                "variables",
                format!("variable `{}` is listed twice; list it once", v.path),
            ));
        }
        // both bounds must be valid hardware for every run of the concept
        for x in [v.low, v.high] {
            for r in &template {
                let mut p = r.params.clone();
                p.set(v.path.as_str(), x).and_then(|_| p.validate()).map_err(|e| {
                    plan.file.error_at(
                        "Variable(",
                        i,
                        format!("optimize: variable `{}` at its bound {x}: {e}", v.path),
                    )
                })?;
            }
        }
    }
    for c in &opt.constraints {
        let (v, ok) = match *c {
            Constraint::TighteningRatio(r) | Constraint::PeakTorqueRatio(r) => (r, r > 0.0 && r <= 2.0),
            Constraint::BlowRateHz(b) => (b, b > 0.0 && b < 1000.0),
            Constraint::IsolatorTravelMm(t) => (t, t > 0.0 && t < 1000.0),
            Constraint::AddedMassKg(m) => (m, (0.0..100.0).contains(&m)),
        };
        if !(v.is_finite() && ok) {
            return Err(err(
                "constraints",
                format!(
                    "constraint {c:?}: limit {v} is out of range; give a ratio in (0, 2], a blow rate in Hz, a travel in mm or a mass in kg"
                ),
            ));
        }
    }
    if opt.starts == 0 || opt.starts > MAX_STARTS {
        return Err(err(
            "starts",
            format!("starts = {}; give 1 to {MAX_STARTS}", opt.starts),
        ));
    }
    let per_design = template.len();
    let least = per_design * (opt.variables.len() + 2);
    if opt.budget_runs < least || opt.budget_runs > MAX_BUDGET_RUNS {
        return Err(err(
            "budget_runs",
            format!(
                "budget_runs = {}: a design costs {per_design} runs (every operator of every form) and the search \
                 needs at least {} designs; give {least} to {MAX_BUDGET_RUNS}",
                opt.budget_runs,
                opt.variables.len() + 2
            ),
        ));
    }
    Ok(per_design)
}

/// The cost of an optimisation: the plan's estimate scaled from its runs as
/// written to the baseline's runs and the budget's.
pub fn estimate(plan: &Plan, opt: &Optimize, per_design: usize) -> crate::study::expand::budget::Estimate {
    let base = plan.runs.iter().filter(|r| r.variant == BASELINE).count();
    let designs = opt.budget_runs / per_design.max(1);
    let runs = (base + designs * per_design) as f64;
    let scale = runs / plan.runs.len().max(1) as f64;
    let e = plan.estimate;
    crate::study::expand::budget::Estimate {
        runs: runs as u128,
        steps: (e.steps as f64 * scale) as u128,
        cpu_s: e.cpu_s * scale,
        wall_s: e.wall_s * scale,
        ..e
    }
}
