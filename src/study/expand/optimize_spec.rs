//! The fields of a study's design optimisation (`optimize:`): the concept
//! whose hardware is designed, its variables with their bounds, the
//! objective over the operators and the forms, the constraints, the method
//! and the budget. A leaf below the study format (`spec`); the checks are in
//! `optimize`.

use crate::params::ParamPath;
use serde::{Deserialize, Serialize};

/// Largest budget of runs an optimisation may ask for.
pub const MAX_BUDGET_RUNS: usize = 1_000_000;
/// Most variables (COBYLA's simplex has one more vertex than variables;
/// the global search's initial design has 4·variables + 2 designs).
pub const MAX_VARIABLES: usize = 8;
/// Most designs of a global search (its surrogates are refitted to every
/// design each round: a Cholesky factorisation of that many rows, a few
/// hundred times).
pub const MAX_GLOBAL_DESIGNS: usize = 300;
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
    /// The optimiser: `Cobyla` (default, local) or `Global` (surrogate-based, noise-aware).
    #[serde(default)]
    pub method: Method,
    /// Most simulation runs the search may spend (each design runs every
    /// operator of every form; the baseline's runs are not counted).
    pub budget_runs: usize,
    /// Seed of the search's starts after the first (the box's centre). Default 0.
    #[serde(default)]
    pub seed: u64,
    /// Number of starts the budget is shared among (COBYLA; the global
    /// search has one Latin hypercube). Default 2.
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
    /// The declared emission with its uncertainty over the operators,
    /// a_hd + K ([`crate::declaration::declare`]: a_hd the operators' mean
    /// a_hv, K = 1.65·s_R with s_R their standard deviation; one run per
    /// operator). Needs `over: Mean` and at least 2 operators per form.
    AHdPlusK,
}

impl Metric {
    pub fn label(self) -> &'static str {
        match self {
            Metric::AHv => "a_hv",
            Metric::WhRmsX => "wh_rms_x",
            Metric::WhRmsY => "wh_rms_y",
            Metric::WhRmsZ => "wh_rms_z",
            Metric::AHdPlusK => "a_hd_plus_k",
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
    /// The constraint's value from its margin (the margin is value − limit
    /// for a lower bound, limit − value for an upper one).
    pub fn value_of_margin(&self, margin: f64) -> f64 {
        match self {
            Constraint::IsolatorTravelMm(_) | Constraint::AddedMassKg(_) => self.limit() - margin,
            _ => self.limit() + margin,
        }
    }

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

    /// The constraint's limit (its unit: ratio, Hz, mm or kg).
    pub fn limit(&self) -> f64 {
        match *self {
            Constraint::TighteningRatio(v)
            | Constraint::PeakTorqueRatio(v)
            | Constraint::BlowRateHz(v)
            | Constraint::IsolatorTravelMm(v)
            | Constraint::AddedMassKg(v) => v,
        }
    }

    /// What is wrong with the constraint's limit, if anything.
    pub fn limit_problem(&self) -> Option<String> {
        let (v, ok) = match *self {
            Constraint::TighteningRatio(r) | Constraint::PeakTorqueRatio(r) => (r, r > 0.0 && r <= 2.0),
            Constraint::BlowRateHz(b) => (b, b > 0.0 && b < 1000.0),
            Constraint::IsolatorTravelMm(t) => (t, t > 0.0 && t < 1000.0),
            Constraint::AddedMassKg(m) => (m, (0.0..100.0).contains(&m)),
        };
        (!(v.is_finite() && ok)).then(|| {
            format!(
                "constraint {self:?}: limit {v} is out of range; give a ratio in (0, 2], a blow rate in Hz, a travel in mm or a mass in kg"
            )
        })
    }

    /// The first constraint of `list` whose kind is listed before it, with the message.
    pub fn listed_twice(list: &[Constraint]) -> Option<String> {
        list.iter().enumerate().find_map(|(i, c)| {
            list[..i]
                .iter()
                .any(|d| std::mem::discriminant(d) == std::mem::discriminant(c))
                .then(|| {
                    format!(
                        "constraint {c:?}: a constraint of this kind is listed twice; keep one (the stricter limit)"
                    )
                })
        })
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
    /// Powell's COBYLA (the `cobyla` crate), restarted from seeded starts:
    /// local, reads no error bars.
    #[default]
    Cobyla,
    /// Efficient global optimisation on Gaussian-process surrogates of the
    /// objective and the constraints, each design's error bar its noise
    /// ([`crate::study::analysis::global`]): global, noise-aware, the
    /// answer the design with the lowest predicted objective.
    Global,
}

impl Method {
    /// The designs the method runs before it chooses one itself: COBYLA's
    /// simplex (variables + 2), the global search's Latin hypercube
    /// (4·variables + 2) and one design it chooses.
    pub fn least_designs(self, variables: usize) -> usize {
        match self {
            Method::Cobyla => variables + 2,
            Method::Global => 4 * variables + 3,
        }
    }

    /// The method's name as the report writes it.
    pub fn label(self) -> &'static str {
        match self {
            Method::Cobyla => "Cobyla",
            Method::Global => "Global",
        }
    }
}
