//! The study file (RON): a baseline, a hand population and mitigation
//! variants declared as transformations of the baseline model, optionally
//! swept. Unknown fields are rejected everywhere. This file holds the study
//! and its top-level fields (baseline, variants, forms, ranking); the
//! transformations are in `transform`, the sweep kinds in `sweep`, the hand
//! population in `population`, measurements, type test and calibration in
//! `measured`, and the checked numbers (each numeric field's range, the
//! parameters' own where the field sets one) in `numbers`.

mod measured;
mod numbers;
mod population;
mod sweep;
mod transform;

pub use crate::params::Range;
pub use crate::simulation::TighteningMetric;
pub use measured::{
    hands_file_problem, Calibration, CalibrationMethod, Measurement, TypeTest, DEFAULT_TARGET_PCT,
    MAX_HANDS_FILE_BYTES, MAX_TYPE_TEST_COUNT,
};
pub use numbers::MAX_WINDOW_S;
pub use population::{HandRef, People, MAX_PEOPLE};
pub use sweep::{LhsDim, Sweep};
pub use transform::{ConceptFamily, Retired, Transform, RETIRED};

use crate::metrics::MetricsConfig;
use crate::params::IntegrationScheme;
use crate::study::format::round_trip;
use numbers::{daily_hours, duration_s, measurement_uncertainty_pct, tightening_tolerance_pct, window_s};
use serde::{Deserialize, Serialize};

/// A study: what question, on which baseline, for which hands, which variants.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Study {
    /// Short title of the report: one line of at most 200 characters.
    #[serde(deserialize_with = "crate::text::study_title")]
    pub title: String,
    /// The question the study answers (at most 4 000 characters).
    #[serde(default, deserialize_with = "crate::text::study_purpose")]
    pub purpose: String,
    /// The configuration every variant starts from.
    pub baseline: Baseline,
    /// Which runs decompose their vibration into its transfer paths (where
    /// it enters the housing: `paths.csv` and the report's "Where the
    /// vibration comes from"): `None` (default), `Baseline` (the baseline's
    /// runs) or `All`. Such runs go one at a time, several times slower.
    #[serde(default)]
    pub paths: PathRuns,
    /// Hand population; every variant runs with every hand. Default: `sample-1` … `sample-5`.
    #[serde(default = "default_hands")]
    pub hands: Vec<HandRef>,
    /// Simulated time per run, s (overrides the preset). Default 5.5.
    #[serde(default = "default_duration", deserialize_with = "duration_s")]
    pub duration_s: f64,
    /// Analysis window at the end of each run, s. Default 5.
    #[serde(default = "default_window", deserialize_with = "window_s")]
    pub window_s: f64,
    /// Daily trigger time for A(8) and exposure points, h. Default 1.
    #[serde(default = "default_daily_hours", deserialize_with = "daily_hours")]
    pub daily_hours: f64,
    /// Metric the ranking sorts by (lower is better). Default `AHv`.
    #[serde(default)]
    pub rank_by: RankBy,
    /// Signal processing settings (checked when read).
    #[serde(default, deserialize_with = "metrics_config")]
    pub metrics: MetricsConfig,
    /// How many of the best concepts (each at its best-ranked point) are
    /// overlaid on the baseline's spectra and bands. Default 3.
    #[serde(default = "default_top")]
    pub top_spectra: usize,
    /// Time stepping of every run: `PublishedEuler` (default, the article's)
    /// or `Converged` (semi-implicit Euler with the contacts located in the step).
    #[serde(default)]
    pub scheme: IntegrationScheme,
    /// Rerun every run at dt/2 (and dt/4) and give each Wh RMS and a_hv an
    /// estimated discretization error (`*_err_pct`), each reduction an error
    /// bar and the ranking its ties. Costs 3× (two levels) or 7× (three). Default false.
    #[serde(default)]
    pub error_estimate: bool,
    /// Step levels of the error estimate: 3 (dt, dt/2, dt/4: Richardson with
    /// the observed order) or 2 (dt, dt/2: formal order, F_s = 3). Default 3.
    #[serde(default = "default_error_levels")]
    pub error_levels: u8,
    /// Replicas: every configuration (variant × operator × form) run
    /// `count` times with seeded, physically negligible nudges of the
    /// return spring's preload, so that every value carries its scatter and
    /// every change its paired uncertainty ([`crate::uncertainty`]). One of
    /// `replicas` and `error_estimate`. Default: none.
    #[serde(default)]
    pub replicas: Option<Replicas>,
    /// How the tool hangs in the gravity field for every run of the study:
    /// `SpindleDown` (the default, `None`: the article's test, z vertical,
    /// the socket down, so the weight adds to the push on the work),
    /// `HandleDown`, `Weightless` (the published code, as the presets and
    /// `mitigate simulate` run) or `Down(x, y, z)`, a unit vector in tool axes.
    #[serde(default)]
    pub orientation: Option<crate::params::Orientation>,
    /// What says whether a variant still tightens (its ratio to the
    /// reference's is `tightening_ratio`). Default: `EnergyPerBlow`, or
    /// `TimeToTarget` when the baseline carries a joint load.
    #[serde(default)]
    pub tightening_metric: Option<TighteningMetric>,
    /// Largest tolerated drop of the tightening metric (and of the blow
    /// rate, for the per-blow metrics) against the reference, %. Default 5.
    #[serde(
        default = "default_tightening_tolerance",
        deserialize_with = "tightening_tolerance_pct"
    )]
    pub tightening_tolerance_pct: f64,
    /// The mitigation concepts (names unique).
    #[serde(default, deserialize_with = "unique_variants")]
    pub variants: Vec<Variant>,
    /// The model forms the answer is given in (names unique): every
    /// variant runs in every form, with the form's own hands, and is
    /// measured against its reference in the same form. A form is never a
    /// ranked variant. Default: none (one form, the baseline's).
    #[serde(default, deserialize_with = "unique_forms")]
    pub forms: Vec<Form>,
    /// Measured per-axis Wh RMS to compare with (validation) or to calibrate against.
    #[serde(default)]
    pub measurements: Vec<Measurement>,
    /// Calibration of hand models against `measurements`, instead of a comparison.
    #[serde(default)]
    pub calibration: Option<Calibration>,
    /// The constraints a concept must meet to be an admissible design (the
    /// design study's own, e.g. `[TighteningRatio(0.8), BlowRateHz(30),
    /// IsolatorTravelMm(2.0)]`): each concept's best point in a ranking is
    /// checked against them, for every operator in the supported forms, and
    /// one that breaks any is marked in the Answer. Default: none. Not with
    /// `optimize` (its `constraints` are the design's).
    #[serde(default)]
    pub design_constraints: Vec<crate::study::expand::optimize_spec::Constraint>,
    /// A design optimisation of one concept's parameters, instead of a
    /// ranking of the variants as written. Default: none.
    #[serde(default)]
    pub optimize: Option<crate::study::expand::optimize_spec::Optimize>,
    /// A virtual vibration type test (ISO 28927-2): every variant runs with
    /// `operators` operators of the hand population, `runs` runs each, and
    /// is declared as a_hd ± K (`declaration.csv`, the report's
    /// "Declaration"). Default: none.
    #[serde(default)]
    pub type_test: Option<TypeTest>,
    /// Run even beyond the confirmation limits (more than 20 000 runs or an
    /// estimated hour of wall time), as `mitigate run --yes` does. Default false.
    #[serde(default)]
    pub confirm_large: bool,
    /// Standard uncertainty u_D of every measured Wh RMS value of
    /// `measurements`, % of the value (the validation's u_D). Default 15.
    #[serde(
        default = "default_measurement_uncertainty_pct",
        deserialize_with = "measurement_uncertainty_pct"
    )]
    pub measurement_uncertainty_pct: f64,
    /// Where `measurement_uncertainty_pct` comes from (said in the report).
    /// Default: [`DEFAULT_MEASUREMENT_UNCERTAINTY_SOURCE`].
    #[serde(default = "default_measurement_uncertainty_source")]
    pub measurement_uncertainty_source: String,
}

/// Which runs of a study decompose their vibration into transfer paths.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum PathRuns {
    #[default]
    None,
    Baseline,
    All,
}

impl PathRuns {
    /// Whether the runs of `variant` decompose.
    pub fn decomposes(self, variant: &str) -> bool {
        match self {
            PathRuns::None => false,
            PathRuns::Baseline => variant == BASELINE,
            PathRuns::All => true,
        }
    }
}

/// Default standard uncertainty of a measured Wh RMS value, %.
pub const DEFAULT_MEASUREMENT_UNCERTAINTY_PCT: f64 = 15.0;

/// Why 15 % when a study says nothing: the article gives no uncertainty for
/// Table 2, so the default is an explicit assumption.
pub const DEFAULT_MEASUREMENT_UNCERTAINTY_SOURCE: &str =
    "assumed: the article gives no uncertainty for Table 2; 15 % is the run-to-run coefficient of variation \
     that the ISO 28927 vibration test codes accept for one operator's runs, as we read their validity rule \
     (to be checked against the standard's text); a type test's declared uncertainty K is often 40 % of the value \
     and more (UK HSE guidance), which would admit more";

fn default_measurement_uncertainty_pct() -> f64 {
    DEFAULT_MEASUREMENT_UNCERTAINTY_PCT
}
fn default_measurement_uncertainty_source() -> String {
    DEFAULT_MEASUREMENT_UNCERTAINTY_SOURCE.into()
}

/// Name of the implicit baseline variant (reserved).
pub const BASELINE: &str = "baseline";

// Checks made while the file is parsed, so that the parser reports them at
// their own position in the file.

fn known_preset<'de, D: serde::Deserializer<'de>>(d: D) -> Result<String, D::Error> {
    let s = String::deserialize(d)?;
    crate::presets::preset(&s).map_err(serde::de::Error::custom)?;
    Ok(s)
}

fn variant_name<'de, D: serde::Deserializer<'de>>(d: D) -> Result<String, D::Error> {
    let s = String::deserialize(d)?;
    if s.trim().is_empty() {
        return Err(serde::de::Error::custom(
            "a variant has an empty name; give it a unique name",
        ));
    }
    if s == BASELINE {
        return Err(serde::de::Error::custom(
            "the variant name `baseline` is reserved for the implicit baseline; rename the variant",
        ));
    }
    if let Some(why) = crate::text::name_problem(&s) {
        return Err(serde::de::Error::custom(format!(
            "`Variant.name` = {}: {why}",
            crate::text::shown(&s)
        )));
    }
    Ok(s)
}

fn unique_variants<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Vec<Variant>, D::Error> {
    struct Unique;
    impl<'de> serde::de::Visitor<'de> for Unique {
        type Value = Vec<Variant>;
        fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
            f.write_str("a list of variants")
        }
        fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<Vec<Variant>, A::Error> {
            let mut out: Vec<Variant> = vec![];
            while let Some(v) = seq.next_element::<Variant>()? {
                if out.iter().any(|o| o.name == v.name) {
                    return Err(serde::de::Error::custom(format!(
                        "duplicate variant name `{}`; variant names must be unique",
                        v.name
                    )));
                }
                out.push(v);
            }
            Ok(out)
        }
    }
    d.deserialize_seq(Unique)
}

/// A form of the model (e.g. of the striking mechanism) in which a study
/// gives its answer, with the hand models calibrated for it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Form {
    /// Unique, a plain name (letters, digits, `-`, `_`); checked when read.
    #[serde(deserialize_with = "form_name")]
    pub name: String,
    /// At most 4 000 characters.
    #[serde(default, deserialize_with = "crate::text::form_description")]
    pub description: String,
    /// Applied in order after the baseline's overrides, before the hand
    /// model (e.g. `[Mechanism(FloatingAnvil)]`).
    #[serde(default)]
    pub overrides: Vec<Transform>,
    /// The form's hand population (e.g. `[File("hands/floating-anvil.ron")]`,
    /// the hands calibrated for it). Default: the study's `hands`.
    #[serde(default)]
    pub hands: Option<Vec<HandRef>>,
    /// People drawn from the population the literature states (`People`),
    /// none fitted to a measured operator, whose baselines judge the form by
    /// prediction against the study's `measurements`
    /// ([`crate::validation::PredictionBand`]): they run the baseline only,
    /// never a variant, and are not among the form's operators. Default none
    /// (the form is judged by its operators' fit).
    #[serde(default, deserialize_with = "population::optional_people")]
    pub population: Option<People>,
}

/// Longest form name, bytes.
pub const MAX_FORM_NAME: usize = 40;

fn form_name<'de, D: serde::Deserializer<'de>>(d: D) -> Result<String, D::Error> {
    let s = String::deserialize(d)?;
    let plain = !s.is_empty()
        && s.len() <= MAX_FORM_NAME
        && s.chars().all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_');
    if !plain {
        return Err(serde::de::Error::custom(format!(
            "form name {s:?}: give 1-{MAX_FORM_NAME} letters, digits, `-` or `_` (e.g. \"floating-anvil\")"
        )));
    }
    if s == BASELINE {
        return Err(serde::de::Error::custom(
            "the form name `baseline` would read as the baseline variant; name the form after its model (e.g. \"published\")",
        ));
    }
    Ok(s)
}

fn unique_forms<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Vec<Form>, D::Error> {
    let forms = Vec::<Form>::deserialize(d)?;
    for (i, f) in forms.iter().enumerate() {
        if forms[..i].iter().any(|o| o.name == f.name) {
            return Err(serde::de::Error::custom(format!(
                "duplicate form name `{}`; form names must be unique",
                f.name
            )));
        }
    }
    Ok(forms)
}

fn metrics_config<'de, D: serde::Deserializer<'de>>(d: D) -> Result<MetricsConfig, D::Error> {
    let m = MetricsConfig::deserialize(d)?;
    m.validate().map_err(|e| match e {
        crate::error::MetricsError::Invalid { field, value, fix } => {
            serde::de::Error::custom(format!("`{field}` = {}: {fix}", round_trip(value)))
        }
        other => serde::de::Error::custom(other),
    })?;
    Ok(m)
}

fn default_hands() -> Vec<HandRef> {
    crate::presets::TABLE3
        .iter()
        .map(|h| HandRef::Preset(h.0.to_string()))
        .collect()
}
fn default_duration() -> f64 {
    5.5
}
fn default_window() -> f64 {
    5.0
}
fn default_daily_hours() -> f64 {
    1.0
}
fn default_top() -> usize {
    3
}
fn default_error_levels() -> u8 {
    3
}
fn default_tightening_tolerance() -> f64 {
    5.0
}

/// How a study replicates its configurations ([`crate::uncertainty`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Replicas {
    /// Runs per configuration, at least 2 (an uncertainty needs a scatter).
    pub count: usize,
    /// Largest relative nudge of the return spring's preload
    /// (`hammer.spring_preload_n`), in (0, 1e-4]: each replica but the
    /// first (the configuration as written) moves it by a seeded share of
    /// itself between nudge/2 and nudge, of either sign. Default 1e-7.
    #[serde(default = "default_nudge")]
    pub nudge: f64,
    /// Seed of the nudges: part of every run's identity (cache, hash);
    /// baseline and variants share it (common random numbers). Default 1.
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// Which configurations are checked for a step bias, so that it is
    /// counted where it is found: their first `bias_replicas` replicas run
    /// again with the converged scheme at the same step (a study on the
    /// published Euler), or at dt/2 (a study on the converged scheme).
    /// Default `All`.
    #[serde(default)]
    pub step_bias: StepBiasCheck,
    /// Replicas of the step-bias check, 1 ..= `count`. Default 1.
    #[serde(default = "default_bias_replicas")]
    pub bias_replicas: usize,
}

/// Which configurations a study checks for a step bias.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum StepBiasCheck {
    /// None: the values carry their replica scatter only.
    Off,
    /// The baseline of every form (every operator): the absolute values a
    /// validation compares with measurements.
    Baselines,
    /// Every configuration: the changes' step bias too.
    #[default]
    All,
}

impl Replicas {
    /// Whether a variant's configurations are also run at dt/2.
    pub fn checks_step_bias(&self, variant: &str) -> bool {
        match self.step_bias {
            StepBiasCheck::Off => false,
            StepBiasCheck::Baselines => variant == BASELINE,
            StepBiasCheck::All => true,
        }
    }

    /// What the executor runs.
    pub fn plan(&self) -> crate::simulation::ReplicaPlan {
        crate::simulation::ReplicaPlan {
            count: self.count,
            nudge: self.nudge,
            seed: self.seed,
            check_replicas: self.bias_replicas,
        }
    }
}

fn default_bias_replicas() -> usize {
    1
}
fn default_nudge() -> f64 {
    1e-7
}
fn default_seed() -> u64 {
    1
}

/// The baseline: a named preset plus transformations.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Baseline {
    /// Preset name (`mitigate presets`), checked when read.
    #[serde(deserialize_with = "known_preset")]
    pub preset: String,
    /// Applied in order to the preset before the hand model.
    #[serde(default)]
    pub overrides: Vec<Transform>,
}

/// What the ranking sorts by; lower is better.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum RankBy {
    /// Vibration total value a_hv.
    #[default]
    AHv,
    /// Wh-weighted RMS on one axis.
    WhX,
    WhY,
    WhZ,
}

impl RankBy {
    pub fn column(self) -> &'static str {
        match self {
            RankBy::AHv => "a_hv",
            RankBy::WhX => "wh_rms_x",
            RankBy::WhY => "wh_rms_y",
            RankBy::WhZ => "wh_rms_z",
        }
    }
}

/// A mitigation concept: transformations of the baseline, optionally swept.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Variant {
    /// Unique, not empty, not `baseline`, one line of at most 100
    /// characters; checked when read.
    #[serde(deserialize_with = "variant_name")]
    pub name: String,
    /// At most 4 000 characters.
    #[serde(default, deserialize_with = "crate::text::variant_description")]
    pub description: String,
    /// The variant its changes are measured against (reductions, tightening
    /// ratio): `baseline` (default) or an earlier, unswept variant — e.g. the
    /// same concept on another joint, or the consistent mechanism alone.
    #[serde(default)]
    pub reference: Option<String>,
    /// Applied in order after the hand model.
    #[serde(default)]
    pub transforms: Vec<Transform>,
    /// Expands the variant into one variant per point.
    #[serde(default)]
    pub sweep: Option<Sweep>,
}
