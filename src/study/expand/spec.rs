//! The study file (RON): a baseline, a hand population and mitigation
//! variants declared as transformations of the baseline model, optionally
//! swept. Unknown fields are rejected everywhere.

use crate::metrics::MetricsConfig;
use crate::params::{ContactLaw, IntegrationScheme, MechanismForm, ParamPath, Params};
use crate::presets::{HandModel, Person};
pub use crate::simulation::TighteningMetric;
use crate::study::format::round_trip;
use serde::{Deserialize, Serialize};

/// A study: what question, on which baseline, for which hands, which variants.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Study {
    /// Short title of the report.
    pub title: String,
    /// The question the study answers.
    #[serde(default)]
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

fn known_hand<'de, D: serde::Deserializer<'de>>(d: D) -> Result<String, D::Error> {
    let s = String::deserialize(d)?;
    crate::presets::hand(&s).map_err(serde::de::Error::custom)?;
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
    if s.chars().any(char::is_control) {
        return Err(serde::de::Error::custom(format!(
            "variant name {s:?} holds a control character (a line break, tab …); a variant name is one line of text"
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
    #[serde(default)]
    pub description: String,
    /// Applied in order after the baseline's overrides, before the hand
    /// model (e.g. `[Mechanism(FloatingAnvil)]`).
    #[serde(default)]
    pub overrides: Vec<Transform>,
    /// The form's hand population (e.g. `[File("hands/floating-anvil.ron")]`,
    /// the hands calibrated for it). Default: the study's `hands`.
    #[serde(default)]
    pub hands: Option<Vec<HandRef>>,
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

/// Longest analysis window, s: a run keeps its window's low-passed
/// spectral channel (three axes at 8-16× `metrics.lowpass_hz`), about
/// 0.9 GB per thread for ten minutes at the default 1 kHz; the article's
/// window is 5 s. (A long run is not capped: its time is estimated and
/// needs confirmation.)
pub const MAX_WINDOW_S: f64 = 600.0;

/// The interval a number of the study file must lie in.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Range {
    pub low: f64,
    /// Whether `low` itself is excluded.
    pub low_open: bool,
    pub high: f64,
    /// Whether `high` itself is excluded.
    pub high_open: bool,
}

impl Range {
    /// Any finite number.
    pub const FINITE: Range = Range::new(f64::NEG_INFINITY, true, f64::INFINITY, true);
    /// Greater than zero: frequencies, masses, inertias, times, measured RMS.
    pub const POSITIVE: Range = Range::new(0.0, true, f64::INFINITY, true);
    /// Zero or more: damping ratios, gains that only oppose.
    pub const NON_NEGATIVE: Range = Range::new(0.0, false, f64::INFINITY, true);
    /// A tolerated drop, %: from 0 up to (not including) 100.
    pub const PERCENT: Range = Range::new(0.0, false, 100.0, true);
    /// A damping ratio: no element one builds is damped a hundred times
    /// critically (the published return spring has ζ = 4), and beyond that
    /// the explicit step of the damper diverges.
    pub const DAMPING_RATIO: Range = Range::new(0.0, false, crate::presets::MAX_DAMPING_RATIO, false);
    /// A damping ratio that must damp.
    pub const POSITIVE_DAMPING_RATIO: Range = Range::new(0.0, true, crate::presets::MAX_DAMPING_RATIO, false);
    /// A daily trigger time, h.
    pub const DAY_HOURS: Range = Range::new(0.0, true, 24.0, false);
    /// An analysis window, s.
    pub const WINDOW_SECONDS: Range = Range::new(0.0, true, MAX_WINDOW_S, false);

    const fn new(low: f64, low_open: bool, high: f64, high_open: bool) -> Self {
        Self {
            low,
            low_open,
            high,
            high_open,
        }
    }

    /// Whether `v` lies in the range (never NaN or infinite).
    pub fn admits(&self, v: f64) -> bool {
        let above = if self.low_open { v > self.low } else { v >= self.low };
        let below = if self.high_open { v < self.high } else { v <= self.high };
        v.is_finite() && above && below
    }

    /// What to give instead, in words.
    pub fn fix(&self) -> String {
        let mut bounds = vec![];
        if self.low.is_finite() {
            let word = if self.low_open { "greater than" } else { "at least" };
            bounds.push(format!("{word} {}", self.low));
        }
        if self.high.is_finite() {
            let word = if self.high_open { "below" } else { "at most" };
            bounds.push(format!("{word} {}", self.high));
        }
        if bounds.is_empty() {
            "give a finite number".into()
        } else {
            format!("give a finite number {}", bounds.join(" and "))
        }
    }

    /// `value` of `field`, or the error naming both and the fix.
    pub fn check(&self, field: &str, value: f64) -> Result<f64, String> {
        if self.admits(value) {
            Ok(value)
        } else {
            Err(format!("`{field}` = {}: {}", round_trip(value), self.fix()))
        }
    }
}

/// The numbers of a study file's field (a number, an optional one, a list
/// or a triple), each checked against the field's range as it is read, so
/// that the parser reports a bad one at its own position.
trait Numbers: Sized {
    fn checked(self, field: &str, range: Range) -> Result<Self, String>;
}

impl Numbers for f64 {
    fn checked(self, field: &str, range: Range) -> Result<Self, String> {
        range.check(field, self)
    }
}

impl Numbers for Option<f64> {
    fn checked(self, field: &str, range: Range) -> Result<Self, String> {
        self.map(|v| range.check(field, v)).transpose()
    }
}

impl Numbers for Vec<f64> {
    fn checked(self, field: &str, range: Range) -> Result<Self, String> {
        for (k, v) in self.iter().enumerate() {
            range.check(&format!("{field}[{k}]"), *v)?;
        }
        Ok(self)
    }
}

impl Numbers for (f64, f64, f64) {
    fn checked(self, field: &str, range: Range) -> Result<Self, String> {
        for (axis, v) in ["x", "y", "z"].into_iter().zip([self.0, self.1, self.2]) {
            range.check(&format!("{field}.{axis}"), v)?;
        }
        Ok(self)
    }
}

fn read_checked<'de, D, T>(d: D, field: &str, range: Range) -> Result<T, D::Error>
where
    D: serde::Deserializer<'de>,
    T: Numbers + Deserialize<'de>,
{
    T::deserialize(d)?
        .checked(field, range)
        .map_err(serde::de::Error::custom)
}

/// One `deserialize_with` function per numeric field of the format: its name
/// in messages and its range.
macro_rules! checked_numbers {
    ($($name:ident: $ty:ty = $field:literal in $range:ident;)*) => {$(
        fn $name<'de, D: serde::Deserializer<'de>>(d: D) -> Result<$ty, D::Error> {
            read_checked(d, $field, Range::$range)
        }
    )*};
}

checked_numbers! {
    duration_s: f64 = "duration_s" in POSITIVE;
    window_s: f64 = "window_s" in WINDOW_SECONDS;
    daily_hours: f64 = "daily_hours" in DAY_HOURS;
    tightening_tolerance_pct: f64 = "tightening_tolerance_pct" in PERCENT;
    measurement_uncertainty_pct: f64 = "measurement_uncertainty_pct" in PERCENT;
    isolator_hz: f64 = "AxialIsolator.hz" in POSITIVE;
    isolator_zeta: f64 = "AxialIsolator.zeta" in DAMPING_RATIO;
    carrier_mass_kg: Option<f64> = "AxialIsolator.carrier_mass_kg" in POSITIVE;
    absorber_inertia_kgm2: f64 = "RollAbsorber.inertia_kgm2" in POSITIVE;
    thrust_stiffness: f64 = "ThrustFaces.stiffness_n_per_m" in POSITIVE;
    thrust_damping_ratio: Option<f64> = "ThrustFaces.damping_ratio" in DAMPING_RATIO;
    axial_absorber_mass_kg: f64 = "AxialAbsorber.mass_kg" in POSITIVE;
    axial_absorber_hz: f64 = "AxialAbsorber.hz" in POSITIVE;
    axial_absorber_zeta: f64 = "AxialAbsorber.zeta" in DAMPING_RATIO;
    absorber_hz: f64 = "RollAbsorber.hz" in POSITIVE;
    absorber_zeta: f64 = "RollAbsorber.zeta" in DAMPING_RATIO;
    contact_damping_ratio: Option<f64> = "ContactModel.damping_ratio" in DAMPING_RATIO;
    kp_wcg: f64 = "MotorTorqueControl.kp_wcg" in FINITE;
    kp_dwcg: f64 = "MotorTorqueControl.kp_dwcg" in FINITE;
    torque_limit_nm: Option<f64> = "MotorTorqueControl.torque_limit_nm" in POSITIVE;
    speed_gain_nms: Option<f64> = "MotorTorqueControl.speed_gain_nms" in NON_NEGATIVE;
    handle_mass_kg: f64 = "IsolatedHandle.mass_kg" in POSITIVE;
    handle_hz: (f64, f64, f64) = "IsolatedHandle.hz" in POSITIVE;
    handle_zeta: f64 = "IsolatedHandle.zeta" in DAMPING_RATIO;
    set_value: f64 = "Set.value" in FINITE;
    scale_factor: f64 = "Scale.factor" in FINITE;
    sweep_values: Vec<f64> = "Values.values" in FINITE;
    linear_from: f64 = "Linear.from" in FINITE;
    linear_to: f64 = "Linear.to" in FINITE;
    log_from: f64 = "Log.from" in POSITIVE;
    log_to: f64 = "Log.to" in POSITIVE;
    dim_low: f64 = "LhsDim.low" in FINITE;
    dim_high: f64 = "LhsDim.high" in FINITE;
    x_g: Option<f64> = "Measurement.x_g" in POSITIVE;
    y_g: Option<f64> = "Measurement.y_g" in POSITIVE;
    z_g: Option<f64> = "Measurement.z_g" in POSITIVE;
    target_pct: f64 = "Calibration.target_pct" in POSITIVE;
    start_grip: Vec<f64> = "Calibration.grip_force_n" in POSITIVE;
    start_push: Vec<f64> = "Calibration.push_force_n" in POSITIVE;
    start_factor: Vec<f64> = "Calibration.subject_factor" in POSITIVE;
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

fn person<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Person, D::Error> {
    let p = Person::deserialize(d)?;
    p.validate().map_err(serde::de::Error::custom)?;
    Ok(p)
}

fn people<'de, D: serde::Deserializer<'de>>(d: D) -> Result<People, D::Error> {
    let p = People::deserialize(d)?;
    if let Some((field, value, fix)) = p.check() {
        return Err(serde::de::Error::custom(format!(
            "People.{field} = {}: {fix}",
            round_trip(value)
        )));
    }
    Ok(p)
}

/// A population of people drawn with a seed: `count` persons named
/// `PREFIX-1` …, each with a grip force and a push force drawn uniformly
/// from the given ranges and a subject factor drawn log-normally (σ of its
/// log 0.3, the spread between subjects of the KIT study) and kept within
/// its bounds. The same seed draws the same people on every machine.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct People {
    /// How many, 1 to 100.
    pub count: usize,
    /// Seed of the draws. Default 1.
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// Name prefix. Default `person`.
    #[serde(default = "default_people_prefix")]
    pub prefix: String,
    /// Grip force range, N. Default the chains' whole range (70, 95).
    #[serde(default = "default_grip_range")]
    pub grip_force_n: (f64, f64),
    /// Push force range, N. Default the chains' whole range (30, 65).
    #[serde(default = "default_push_range")]
    pub push_force_n: (f64, f64),
}

/// Most people a drawn population may have.
pub const MAX_PEOPLE: usize = 100;

fn default_people_prefix() -> String {
    "person".into()
}
fn default_grip_range() -> (f64, f64) {
    crate::arm::GRIP_FORCE_N
}
fn default_push_range() -> (f64, f64) {
    crate::arm::PUSH_FORCE_N
}

impl People {
    /// The field out of range, its value and the fix, if any.
    pub fn check(&self) -> Option<(&'static str, f64, String)> {
        if !(1..=MAX_PEOPLE).contains(&self.count) {
            return Some(("count", self.count as f64, format!("draw 1 to {MAX_PEOPLE} people")));
        }
        for (field, (lo, hi), (blo, bhi)) in [
            ("grip_force_n", self.grip_force_n, crate::arm::GRIP_FORCE_N),
            ("push_force_n", self.push_force_n, crate::arm::PUSH_FORCE_N),
        ] {
            for v in [lo, hi] {
                if !(v >= blo && v <= bhi) {
                    return Some((
                        field,
                        v,
                        format!(
                            "give a range inside {blo}–{bhi} N (the range every KIT hand-arm chain was fitted over)"
                        ),
                    ));
                }
            }
            if lo > hi {
                return Some((field, lo, format!("the low end must not exceed the high end ({hi})")));
            }
        }
        if self.prefix.trim().is_empty() {
            return Some((
                "prefix",
                0.0,
                "the name prefix is empty; give one (the people are named PREFIX-1, …)".into(),
            ));
        }
        None
    }

    /// The people, in order.
    pub fn draw(&self) -> Vec<Person> {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(self.seed);
        let (lo, hi) = crate::arm::SUBJECT_FACTOR;
        (1..=self.count)
            .map(|k| {
                let mut u = |(a, b): (f64, f64)| if a == b { a } else { rng.random_range(a..=b) };
                let grip = u(self.grip_force_n);
                let push = u(self.push_force_n);
                // a standard normal by Box–Muller from two uniforms in (0, 1]
                let (u1, u2): (f64, f64) = (1.0 - rng.random::<f64>(), rng.random::<f64>());
                let normal = (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos();
                let factor = (crate::arm::SUBJECT_SIGMA_LN * normal).exp().clamp(lo, hi);
                // rounded (forces to 0.01 N, the factor to 1e-4), so that a
                // platform's last digit of ln, cos and exp does not change the
                // people drawn, nor the runs' hashes
                let round = |v: f64, q: f64| (v / q).round() * q;
                let (grip, push) = (round(grip, 0.01), round(push, 0.01));
                let factor = round(factor, 1e-4).clamp(lo, hi);
                Person {
                    name: format!("{}-{k}", self.prefix),
                    grip_force_n: grip,
                    push_force_n: push,
                    subject_factor: factor,
                }
            })
            .collect()
    }
}

fn custom_hand<'de, D: serde::Deserializer<'de>>(d: D) -> Result<HandModel, D::Error> {
    let h = HandModel::deserialize(d)?;
    h.validate().map_err(serde::de::Error::custom)?;
    Ok(h)
}

/// Why `name` cannot be the calibration's hands file, if it cannot: it must
/// be a plain file name inside the report (no directory, not hidden), end
/// in `.ron` and not be a file the report writes itself.
/// Longest calibrated-hands file name, bytes.
pub const MAX_HANDS_FILE_BYTES: usize = 200;

pub fn hands_file_problem(name: &str) -> Option<String> {
    if name.is_empty() || name == "." || name == ".." {
        Some("is not a file name".into())
    } else if name.contains(['/', '\\']) || std::path::Path::new(name).is_absolute() {
        Some("names a directory; the calibrated hands are written inside the report, so give a plain file name".into())
    } else if name.starts_with('.') {
        Some("is hidden (starts with `.`); give a visible file name".into())
    } else if name.chars().any(char::is_control) {
        Some("holds a control character".into())
    } else if !name.ends_with(".ron") {
        Some("must end in `.ron` (the hand models are written as RON)".into())
    } else if name.len() > MAX_HANDS_FILE_BYTES {
        Some(format!(
            "has {} bytes; the file system takes at most 255 and mitigate keeps it to {MAX_HANDS_FILE_BYTES}",
            name.len()
        ))
    } else if crate::study::store::names::is_report_file(name) {
        Some("is a file the report writes itself".into())
    } else {
        None
    }
}

fn hands_file_name<'de, D: serde::Deserializer<'de>>(d: D) -> Result<String, D::Error> {
    let name = String::deserialize(d)?;
    match hands_file_problem(&name) {
        None => Ok(name),
        Some(why) => Err(serde::de::Error::custom(format!(
            "write_hands = {name:?} {why}: the hands file is written inside the report, for example `{}`",
            crate::study::store::names::CALIBRATED_HANDS
        ))),
    }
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

/// A hand model of the population.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum HandRef {
    /// A built-in hand model (`sample-1` … `sample-5`, Table 3), checked when read.
    Preset(#[serde(deserialize_with = "known_hand")] String),
    /// A hand model given inline, checked when read.
    Custom(#[serde(deserialize_with = "custom_hand")] HandModel),
    /// A person given inline (grip and push force, subject factor), checked when read.
    Person(#[serde(deserialize_with = "person")] Person),
    /// A seeded population of people drawn from the ranges of the hand-arm
    /// chains (see [`People`]).
    People(#[serde(deserialize_with = "people")] People),
    /// All operators of a RON file (a list of `HandModel`s, or of `Person`s),
    /// relative to the study file.
    File(String),
    /// The baseline's own grip, unchanged (named `preset-grip`).
    PresetGrip,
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
    /// Unique, not empty, not `baseline`; checked when read.
    #[serde(deserialize_with = "variant_name")]
    pub name: String,
    #[serde(default)]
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

/// A transformation of the model. Every mitigation is an element a
/// designer could build; the published model's hooks stay reachable with
/// `Set` / `Scale`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Transform {
    /// The form of the striking mechanism: `Mechanism(Published)` (the
    /// article's equations, default) or `Mechanism(Consistent)` (the cam's
    /// axial reaction reaches the housing; momentum-consistent).
    Mechanism(MechanismForm),
    /// Cuts the mechanism's axial force path into the housing
    /// (`mitigation.axial_transmission = 0`): the article's main
    /// recommendation, since the z impact does not tighten the bolt. The
    /// ideal; `AxialIsolator` is the hardware. Published form: the spring's
    /// and floor's push on the housing removed; consistent form: the
    /// mechanism on a free carrier of unbounded mass. With a floating anvil
    /// it has no physical meaning (the blow reaches the housing through
    /// hardware, the faces and the seat) and is not defined: the path
    /// contributions (`paths`) give the axial blow's share instead.
    RemoveAxialImpact,
    /// Mounts the carrier (spindle, cam, return-spring seat and floor, mass
    /// `carrier_mass_kg`, default 0.25 kg) with the hammer on an axial
    /// spring-damper in the housing: natural frequency `hz` of carrier plus
    /// hammer on the mount, damping ratio `zeta`. Needs a momentum-consistent
    /// form, `Mechanism(Consistent)` or `Mechanism(FloatingAnvil)` (there the
    /// floor is on the anvil, the spindle's rear thrust face on the carrier,
    /// and the mount is preloaded with the hammer spring's preload).
    AxialIsolator {
        #[serde(deserialize_with = "isolator_hz")]
        hz: f64,
        #[serde(deserialize_with = "isolator_zeta")]
        zeta: f64,
        #[serde(default, deserialize_with = "carrier_mass_kg")]
        carrier_mass_kg: Option<f64>,
    },
    /// Compliant thrust faces for the floating anvil: the housing's front
    /// face (nose bushing) and the spindle's rear face as axial
    /// spring-dampers of `stiffness_n_per_m` (N/m, compressive only; built
    /// 2e8) with damping ratio `damping_ratio` on the anvil's mass (built
    /// 0.5). Needs `Mechanism(FloatingAnvil)`; elsewhere the anvil is fixed
    /// in the housing and the concept is not defined.
    ThrustFaces {
        #[serde(deserialize_with = "thrust_stiffness")]
        stiffness_n_per_m: f64,
        #[serde(default, deserialize_with = "thrust_damping_ratio")]
        damping_ratio: Option<f64>,
    },
    /// A tuned axial absorber: a mass (`mass_kg`, added to the tool) on an
    /// axial spring-damper on the housing's spindle axis, natural frequency
    /// `hz` with the housing held, damping ratio `zeta`. Defined in every form.
    AxialAbsorber {
        #[serde(deserialize_with = "axial_absorber_mass_kg")]
        mass_kg: f64,
        #[serde(deserialize_with = "axial_absorber_hz")]
        hz: f64,
        #[serde(deserialize_with = "axial_absorber_zeta")]
        zeta: f64,
    },
    /// A tuned roll absorber: an inertia (`inertia_kgm2`, kg m²) on a
    /// torsional spring-damper (`hz` with the housing held, damping ratio
    /// `zeta`) about the housing's roll axis, reacting on the housing.
    RollAbsorber {
        #[serde(deserialize_with = "absorber_inertia_kgm2")]
        inertia_kgm2: f64,
        #[serde(deserialize_with = "absorber_hz")]
        hz: f64,
        #[serde(deserialize_with = "absorber_zeta")]
        zeta: f64,
    },
    /// The hammer/anvil contact law (`Published`, `ClampedLinear`,
    /// `HuntCrossley`) and optionally its damping ratio (published 0.03).
    ContactModel {
        law: ContactLaw,
        #[serde(default, deserialize_with = "contact_damping_ratio")]
        damping_ratio: Option<f64>,
    },
    /// Additive motor torque from the housing roll rate (`kp_wcg`, N m s/rad)
    /// and roll acceleration (`kp_dwcg`, N m s²/rad, solved within the
    /// step), positive gains opposing housing roll; optionally a motor torque
    /// limit (N m) and the speed-loop gain (N m s/rad, published 2).
    MotorTorqueControl {
        #[serde(deserialize_with = "kp_wcg")]
        kp_wcg: f64,
        #[serde(deserialize_with = "kp_dwcg")]
        kp_dwcg: f64,
        #[serde(default, deserialize_with = "torque_limit_nm")]
        torque_limit_nm: Option<f64>,
        #[serde(default, deserialize_with = "speed_gain_nms")]
        speed_gain_nms: Option<f64>,
    },
    /// A handle body of `mass_kg` (taken out of the tool) on a spring-damper
    /// per axis between housing and hand, natural frequencies `hz` (x, y, z)
    /// of the handle on its mount, damping ratio `zeta`; the operator holds
    /// the handle and the sensor sits on it.
    IsolatedHandle {
        #[serde(deserialize_with = "handle_mass_kg")]
        mass_kg: f64,
        #[serde(deserialize_with = "handle_hz")]
        hz: (f64, f64, f64),
        #[serde(deserialize_with = "handle_zeta")]
        zeta: f64,
    },
    /// Retired: damped the housing roll against the ground. Reading it is an
    /// error that names the replacement (`RollAbsorber`, `ContactModel`).
    RotationalDamping(#[serde(deserialize_with = "retired_rotational_damping")] Retired),
    /// Retired: scaled the operator's own hand. Reading it is an error that
    /// names the replacement (`IsolatedHandle`, or `Scale` on `grip.*` for
    /// another operator).
    HandleImpedance(#[serde(deserialize_with = "retired_handle_impedance")] Retired),
    /// Sets any parameter by its documented path.
    Set {
        path: ParamPath,
        #[serde(deserialize_with = "set_value")]
        value: f64,
    },
    /// Multiplies any parameter by a factor.
    Scale {
        path: ParamPath,
        #[serde(deserialize_with = "scale_factor")]
        factor: f64,
    },
}

/// A retired transformation: no value of it exists.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum Retired {}

fn retired_rotational_damping<'de, D: serde::Deserializer<'de>>(_: D) -> Result<Retired, D::Error> {
    Err(serde::de::Error::custom(
        "RotationalDamping is retired: its roll damper reacted against the ground, which a hand-held tool cannot do. \
         Use RollAbsorber(inertia_kgm2: …, hz: …, zeta: …) for the housing roll, and \
         ContactModel(law: ClampedLinear, damping_ratio: Some(…)) for the hammer/anvil contact",
    ))
}

fn retired_handle_impedance<'de, D: serde::Deserializer<'de>>(_: D) -> Result<Retired, D::Error> {
    Err(serde::de::Error::custom(
        "HandleImpedance is retired: it scaled the operator's own hand, i.e. modelled a different operator, not a different tool. \
         Use IsolatedHandle(mass_kg: …, hz: (x, y, z), zeta: …) for a handle on a mount, \
         Scale(path: \"grip.x_hz\", factor: …) for another operator, and Set(path: \"grip.horizontal_m\", …) to move the grip",
    ))
}

/// Expansion of one variant into many.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Sweep {
    /// The listed values of one parameter.
    Values {
        path: ParamPath,
        #[serde(deserialize_with = "sweep_values")]
        values: Vec<f64>,
    },
    /// `steps` evenly spaced values from `from` to `to` (inclusive).
    Linear {
        path: ParamPath,
        #[serde(deserialize_with = "linear_from")]
        from: f64,
        #[serde(deserialize_with = "linear_to")]
        to: f64,
        steps: usize,
    },
    /// `steps` logarithmically spaced values from `from` to `to` (inclusive, both > 0).
    Log {
        path: ParamPath,
        #[serde(deserialize_with = "log_from")]
        from: f64,
        #[serde(deserialize_with = "log_to")]
        to: f64,
        steps: usize,
    },
    /// Full factorial grid over one-dimensional sweeps.
    Grid(Vec<Sweep>),
    /// Latin hypercube sample of `samples` points over the dimensions, with a fixed seed.
    LatinHypercube {
        dims: Vec<LhsDim>,
        samples: usize,
        seed: u64,
    },
    /// Morris screening: `trajectories` one-at-a-time trajectories (r) on a
    /// grid of `levels` (p, even; default 4) over the dimensions, step
    /// Δ = p/(2(p − 1)) of each range: r·(D + 1) runs. The report gives μ,
    /// μ* and σ of the elementary effects per output, with a bootstrap
    /// interval of μ* (`resamples`, default 100).
    Morris {
        dims: Vec<LhsDim>,
        trajectories: usize,
        #[serde(default = "default_morris_levels")]
        levels: usize,
        seed: u64,
        #[serde(default = "default_resamples")]
        resamples: usize,
    },
    /// Sobol' indices: Saltelli's design from an Owen-scrambled Sobol'
    /// sequence (seeded) with `n` base points (N, a power of two): N·(D + 2)
    /// runs, N·(2D + 2) with `second_order`. The report gives S1 and ST (and
    /// S2) per output with bootstrap intervals (`resamples`, default 100).
    Sobol {
        dims: Vec<LhsDim>,
        n: usize,
        #[serde(default)]
        second_order: bool,
        seed: u32,
        #[serde(default = "default_resamples")]
        resamples: usize,
    },
}

fn default_morris_levels() -> usize {
    4
}
fn default_resamples() -> usize {
    100
}

impl Sweep {
    /// Whether the sweep is a sensitivity design (Morris or Sobol): its
    /// points are named by their position and may repeat.
    pub fn is_design(&self) -> bool {
        matches!(self, Sweep::Morris { .. } | Sweep::Sobol { .. })
    }

    /// The dimensions of a Latin hypercube or a design (none for the others).
    pub fn dims(&self) -> &[LhsDim] {
        match self {
            Sweep::LatinHypercube { dims, .. } | Sweep::Morris { dims, .. } | Sweep::Sobol { dims, .. } => dims,
            _ => &[],
        }
    }
}

/// One dimension of a Latin hypercube or a sensitivity design; low < high
/// (and low > 0 for `log`), checked when read.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, try_from = "LhsDimFields")]
pub struct LhsDim {
    pub path: ParamPath,
    pub low: f64,
    pub high: f64,
    /// Sample uniformly in log space.
    #[serde(default)]
    pub log: bool,
}

/// An `LhsDim` as written, before its range is checked.
#[derive(Deserialize)]
#[serde(deny_unknown_fields, rename = "LhsDim")]
struct LhsDimFields {
    path: ParamPath,
    #[serde(deserialize_with = "dim_low")]
    low: f64,
    #[serde(deserialize_with = "dim_high")]
    high: f64,
    #[serde(default)]
    log: bool,
}

impl TryFrom<LhsDimFields> for LhsDim {
    type Error = String;
    fn try_from(d: LhsDimFields) -> Result<Self, String> {
        if d.low >= d.high {
            return Err(format!(
                "LhsDim `{}`: low = {} is not below high = {}; give low < high",
                d.path, d.low, d.high
            ));
        }
        if d.log && d.low <= 0.0 {
            return Err(format!(
                "LhsDim `{}`: low = {} with log: true; a log dimension needs low > 0 (or set log: false)",
                d.path, d.low
            ));
        }
        Ok(LhsDim {
            path: d.path,
            low: d.low,
            high: d.high,
            log: d.log,
        })
    }
}

impl LhsDim {
    /// The physical value at unit coordinate `u` (linear, or in log space).
    pub fn at(&self, u: f64) -> f64 {
        if self.log {
            (self.low.ln() + u * (self.high.ln() - self.low.ln())).exp()
        } else {
            self.low + u * (self.high - self.low)
        }
    }
}

/// Measured per-axis Wh-weighted RMS of one operator or record, g.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Measurement {
    /// Name of the sample; in a validation the hand model of the same name
    /// (or the `hand` given) is compared with it.
    pub name: String,
    /// Hand model that models this operator (validation). Default: `name`.
    #[serde(default)]
    pub hand: Option<String>,
    /// Measured Wh RMS per axis, g (as Table 2), > 0.
    #[serde(default, deserialize_with = "x_g")]
    pub x_g: Option<f64>,
    #[serde(default, deserialize_with = "y_g")]
    pub y_g: Option<f64>,
    #[serde(default, deserialize_with = "z_g")]
    pub z_g: Option<f64>,
    /// A measured record (CSV/Parquet with `t, accel_x, accel_y, accel_z`),
    /// relative to the study file; its metrics and spectra are used.
    #[serde(default)]
    pub record: Option<String>,
}

/// A virtual vibration type test after ISO 28927-2: the run matrix becomes
/// variant × operator × run. The operators are the first `operators` hands
/// of the population (of each form's, with forms). Between the runs of one
/// operator the test varies what varies between real runs, each drawn
/// uniformly within ± its range from a seeded generator (the same draws
/// for every variant and form, so that their comparison is paired): the
/// hammer's start angle, the motor speed (the battery's charge), the feed
/// force and the operator's grip (the same person does not hold the tool
/// quite the same way twice). The sample is the study's `window_s`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TypeTest {
    /// Operators, 2 to 100; the standard asks for 3. Default 3.
    #[serde(default = "default_operators")]
    pub operators: usize,
    /// Runs per operator, 2 to 100; the standard asks for 5. Default 5.
    #[serde(default = "default_type_runs")]
    pub runs: usize,
    /// Seed of the run-to-run draws. Default 1.
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// Start angle of the hammer against the anvil: ± this many degrees
    /// about the configuration's. Default 90 (a real run starts anywhere).
    #[serde(default = "default_start_angle")]
    pub start_angle_deg: f64,
    /// Motor speed: ± this share of the configuration's, %. Default 5 (a
    /// battery's voltage between full and its working end).
    #[serde(default = "default_speed_pct")]
    pub motor_speed_pct: f64,
    /// Feed force: ± this share, %. Default 20 (an operator's push varies
    /// that much from run to run; it acts on the tool with a floating anvil
    /// only, and sets a person's hand-arm impedance in every form).
    #[serde(default = "default_feed_pct")]
    pub feed_force_pct: f64,
    /// The operator's grip: the grip frequencies x, y, z of a spring hand
    /// (one factor for all three), a person's grip force: ± this share, %. Default 5.
    #[serde(default = "default_grip_pct")]
    pub grip_pct: f64,
    /// Largest coefficient of variation of a valid run series, -. Default 0.15.
    #[serde(default = "default_cv_max")]
    pub cv_max: f64,
    /// Largest standard deviation of a valid run series whose CV is larger, m/s². Default 0.3.
    #[serde(default = "default_sd_max")]
    pub sd_max_ms2: f64,
    /// K = coverage·σ_R (EN 12096), -. Default 1.65.
    #[serde(default = "default_coverage")]
    pub coverage: f64,
    /// Floor of σ_R as a share of a_hd, -. Default 0 (none).
    #[serde(default)]
    pub cv_r_min: f64,
    /// The declaration a concept must reach: a_hd at most this, m/s². Default none.
    #[serde(default)]
    pub declare_at_most_ms2: Option<f64>,
    /// Measured operators to declare from the same way (per-axis Wh RMS in
    /// g, one value per operator, as Table 2), shown beside the virtual
    /// declaration of the baseline. Default none.
    #[serde(default)]
    pub measured: Vec<Measurement>,
}

/// Most operators, and most runs per operator, a type test may have (a
/// real one has 3 and 5; the bound keeps the run list a size a check can hold).
pub const MAX_TYPE_TEST_COUNT: usize = 100;

fn default_operators() -> usize {
    3
}
fn default_type_runs() -> usize {
    5
}
fn default_seed() -> u64 {
    1
}
fn default_start_angle() -> f64 {
    90.0
}
fn default_speed_pct() -> f64 {
    5.0
}
fn default_feed_pct() -> f64 {
    20.0
}
fn default_grip_pct() -> f64 {
    5.0
}
fn default_cv_max() -> f64 {
    0.15
}
fn default_sd_max() -> f64 {
    0.3
}
fn default_coverage() -> f64 {
    1.65
}

impl TypeTest {
    /// The field that is out of range, its value and the fix, if any.
    pub fn check(&self) -> Option<(&'static str, f64, String)> {
        let counts = [("operators", self.operators), ("runs", self.runs)];
        for (field, n) in counts {
            if !(2..=MAX_TYPE_TEST_COUNT).contains(&n) {
                return Some((
                    field,
                    n as f64,
                    format!("give 2 to {MAX_TYPE_TEST_COUNT} (the standard asks for 3 operators, 5 runs each)"),
                ));
            }
        }
        let pct = [
            ("motor_speed_pct", self.motor_speed_pct),
            ("feed_force_pct", self.feed_force_pct),
            ("grip_pct", self.grip_pct),
        ];
        for (field, v) in pct {
            if !(v.is_finite() && (0.0..100.0).contains(&v)) {
                return Some((field, v, "give a range from 0 up to (not including) 100 %".into()));
            }
        }
        let positive = [
            ("start_angle_deg", self.start_angle_deg, 0.0, 360.0),
            ("sd_max_ms2", self.sd_max_ms2, 0.0, 1e6),
            ("cv_r_min", self.cv_r_min, 0.0, 10.0),
        ];
        for (field, v, lo, hi) in positive {
            if !(v.is_finite() && v >= lo && v <= hi) {
                return Some((field, v, format!("give a value from {lo} to {hi}")));
            }
        }
        for (field, v) in [("cv_max", self.cv_max), ("coverage", self.coverage)] {
            if !(v.is_finite() && v > 0.0 && v <= 10.0) {
                return Some((field, v, "give a value above 0 and at most 10".into()));
            }
        }
        if let Some(t) = self.declare_at_most_ms2.filter(|t| !(t.is_finite() && *t > 0.0)) {
            return Some((
                "declare_at_most_ms2",
                t,
                "give a positive target in m/s², or leave it out".into(),
            ));
        }
        None
    }

    /// How a population reads as the test runs it: "3 operators × 5 runs".
    pub fn population(&self) -> String {
        format!("{} operators × {} runs", self.operators, self.runs)
    }

    /// The declaration's rules.
    pub fn rule(&self) -> crate::declaration::Rule {
        crate::declaration::Rule {
            cv_max: self.cv_max,
            sd_max_ms2: self.sd_max_ms2,
            coverage: self.coverage,
            cv_r_min: self.cv_r_min,
        }
    }
}

/// Calibration settings: operators fitted to measurements as people — their
/// grip force, push force and subject factor inside the ranges the hand-arm
/// chains were fitted over ([`crate::presets::PERSON_BOUNDS`]), never a
/// free per-axis frequency.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Calibration {
    /// Target error per axis, %. Default 5.
    #[serde(default = "default_target", deserialize_with = "target_pct")]
    pub target_pct: f64,
    /// Largest number of runs per measurement. Default 200.
    #[serde(default = "default_budget")]
    pub budget_runs: usize,
    /// How the people are searched: `Grid` (the starting grid, then grids
    /// of half the spacing around each sample's best points) or `Cobyla`
    /// (the starting grid, then Powell's derivative-free COBYLA per sample
    /// from its best grid person, on the worst axis's error). Default `Grid`.
    #[serde(default)]
    pub method: CalibrationMethod,
    /// `Cobyla` only: searches per sample, 1 to 50: the first from the
    /// sample's best person of the starting grid, the others from a Latin
    /// hypercube drawn with `seed` (each start has an equal share of the
    /// evaluations; a start that ends early leaves its runs to the next).
    /// Default 1.
    #[serde(default = "default_calibration_starts")]
    pub starts: usize,
    /// `Cobyla` with `starts` > 1 only: seed of the starts after the first,
    /// e.g. `Some(7)`. Default none (seed 1).
    #[serde(default)]
    pub seed: Option<u64>,
    /// Starting grid of grip forces, N. Default 70, 82.5, 95 (the range's ends and middle).
    #[serde(default = "default_start_grip", deserialize_with = "start_grip")]
    pub grip_force_n: Vec<f64>,
    /// Starting grid of push forces, N. Default 30, 47.5, 65.
    #[serde(default = "default_start_push", deserialize_with = "start_push")]
    pub push_force_n: Vec<f64>,
    /// Starting grid of subject factors, -. Default 0.55, 1, 1.8.
    #[serde(default = "default_start_factor", deserialize_with = "start_factor")]
    pub subject_factor: Vec<f64>,
    /// The file of the report the calibrated operators (RON, a list of
    /// `Person`s) are written to: a plain file name ending in `.ron`, not one
    /// the report writes itself (checked when read). Default `calibrated-hands.ron`.
    #[serde(default = "default_hands_file", deserialize_with = "hands_file_name")]
    pub write_hands: String,
    /// Retired: the free per-axis grip frequencies of the spring hands.
    #[serde(default, deserialize_with = "retired_free_frequency", skip_serializing)]
    pub x_hz: Option<Retired>,
    #[serde(default, deserialize_with = "retired_free_frequency", skip_serializing)]
    pub y_hz: Option<Retired>,
    #[serde(default, deserialize_with = "retired_free_frequency", skip_serializing)]
    pub z_hz: Option<Retired>,
    #[serde(default, deserialize_with = "retired_free_frequency", skip_serializing)]
    pub damping_ratios: Option<Retired>,
    #[serde(default, deserialize_with = "retired_free_frequency", skip_serializing)]
    pub bounds: Option<Retired>,
}

fn retired_free_frequency<'de, D: serde::Deserializer<'de>>(_: D) -> Result<Option<Retired>, D::Error> {
    Err(serde::de::Error::custom(
        "the free-frequency calibration of spring hands is retired: with four free numbers per operator any model form \
         fits the three measured ones, and the hands it fits present 5–100× a human hand-arm's impedance. A calibration \
         now fits people: give `grip_force_n`, `push_force_n` and `subject_factor` starting grids (or none, for the \
         defaults) inside the ranges of the KIT hand-arm chains (grip 70–95 N, push 30–65 N, factor 0.55–1.82)",
    ))
}

/// Default calibration target: every axis within ±5 % of the measurement.
pub const DEFAULT_TARGET_PCT: f64 = 5.0;

/// How a calibration searches the people of its measured samples.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum CalibrationMethod {
    /// A starting grid, then grids of half the spacing around each sample's
    /// three best points, round after round.
    #[default]
    Grid,
    /// COBYLA per sample (the `cobyla` crate, as `optimize` uses it) on the
    /// worst axis's relative error, stopped at the target.
    Cobyla,
}

fn default_calibration_starts() -> usize {
    1
}

fn default_target() -> f64 {
    DEFAULT_TARGET_PCT
}
fn default_budget() -> usize {
    200
}
fn default_start_grip() -> Vec<f64> {
    vec![70.0, 82.5, 95.0]
}
fn default_start_push() -> Vec<f64> {
    vec![30.0, 47.5, 65.0]
}
fn default_start_factor() -> Vec<f64> {
    vec![0.55, 1.0, 1.8]
}
fn default_hands_file() -> String {
    crate::study::store::names::CALIBRATED_HANDS.into()
}

impl Transform {
    /// Applies the transformation to `p`.
    pub fn apply(&self, p: &mut Params) -> Result<(), crate::error::ParamError> {
        match self {
            Transform::Mechanism(form) => p.mechanism.form = *form,
            Transform::RemoveAxialImpact => p.mitigation.axial_transmission = 0.0,
            Transform::AxialIsolator {
                hz,
                zeta,
                carrier_mass_kg,
            } => {
                p.mitigation.isolator_hz = *hz;
                p.mitigation.isolator_zeta = *zeta;
                if let Some(m) = carrier_mass_kg {
                    p.mitigation.carrier_mass_kg = *m;
                }
            }
            Transform::ThrustFaces {
                stiffness_n_per_m,
                damping_ratio,
            } => {
                p.anvil.thrust_stiffness_n_per_m = *stiffness_n_per_m;
                if let Some(z) = damping_ratio {
                    p.anvil.thrust_damping_ratio = *z;
                }
            }
            Transform::AxialAbsorber { mass_kg, hz, zeta } => {
                p.mitigation.axial_absorber_mass_kg = *mass_kg;
                p.mitigation.axial_absorber_hz = *hz;
                p.mitigation.axial_absorber_zeta = *zeta;
            }
            Transform::RollAbsorber { inertia_kgm2, hz, zeta } => {
                p.mitigation.absorber_inertia_kgm2 = *inertia_kgm2;
                p.mitigation.absorber_hz = *hz;
                p.mitigation.absorber_zeta = *zeta;
            }
            Transform::ContactModel { law, damping_ratio } => {
                p.impact.law = *law;
                if let Some(z) = damping_ratio {
                    p.impact.damping_ratio = *z;
                }
            }
            Transform::MotorTorqueControl {
                kp_wcg,
                kp_dwcg,
                torque_limit_nm,
                speed_gain_nms,
            } => {
                p.control.kp_wcg = *kp_wcg;
                p.control.kp_dwcg = *kp_dwcg;
                if torque_limit_nm.is_some() {
                    p.control.torque_limit_nm = *torque_limit_nm;
                }
                if let Some(k) = speed_gain_nms {
                    p.control.speed_gain_nms = *k;
                }
            }
            Transform::IsolatedHandle { mass_kg, hz, zeta } => {
                let m = &mut p.mitigation;
                m.handle_mass_kg = *mass_kg;
                (m.handle_x_hz, m.handle_y_hz, m.handle_z_hz) = *hz;
                m.handle_zeta = *zeta;
            }
            Transform::RotationalDamping(r) | Transform::HandleImpedance(r) => match *r {},
            Transform::Set { path, value } => p.set(path.as_str(), *value)?,
            Transform::Scale { path, factor } => p.scale(path.as_str(), *factor)?,
        }
        Ok(())
    }

    /// The transformation's name as the study file writes it.
    pub fn name(&self) -> &'static str {
        match self {
            Transform::Mechanism(_) => "Mechanism",
            Transform::RemoveAxialImpact => "RemoveAxialImpact",
            Transform::AxialIsolator { .. } => "AxialIsolator",
            Transform::RollAbsorber { .. } => "RollAbsorber",
            Transform::ThrustFaces { .. } => "ThrustFaces",
            Transform::AxialAbsorber { .. } => "AxialAbsorber",
            Transform::ContactModel { .. } => "ContactModel",
            Transform::MotorTorqueControl { .. } => "MotorTorqueControl",
            Transform::IsolatedHandle { .. } => "IsolatedHandle",
            Transform::RotationalDamping(_) => "RotationalDamping",
            Transform::HandleImpedance(_) => "HandleImpedance",
            Transform::Set { .. } => "Set",
            Transform::Scale { .. } => "Scale",
        }
    }

    /// Parameter paths the transformation names (for error locations).
    pub fn paths(&self) -> Vec<&str> {
        match self {
            Transform::Set { path, .. } | Transform::Scale { path, .. } => vec![path.as_str()],
            _ => vec![],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_admit_finite_values_inside_and_say_what_to_give() {
        assert!(Range::POSITIVE.admits(1e-300) && !Range::POSITIVE.admits(0.0));
        assert!(Range::NON_NEGATIVE.admits(0.0) && Range::NON_NEGATIVE.admits(-0.0));
        for r in [Range::FINITE, Range::POSITIVE, Range::NON_NEGATIVE, Range::PERCENT] {
            for v in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                assert!(!r.admits(v), "{r:?} admits {v}");
            }
        }
        assert!(!Range::PERCENT.admits(100.0) && Range::DAY_HOURS.admits(24.0));
        assert_eq!(
            Range::WINDOW_SECONDS.check("window_s", 1e308).unwrap_err(),
            "`window_s` = 1e308: give a finite number greater than 0 and at most 600"
        );
        assert_eq!(Range::FINITE.fix(), "give a finite number");
    }

    #[test]
    fn the_hands_file_is_a_plain_ron_name() {
        for bad in [
            "",
            ".",
            "..",
            "../thesis.txt",
            "/abs/path.ron",
            "sub/h.ron",
            "a\\b.ron",
            ".h.ron",
            "h.txt",
            "h\n.ron",
        ] {
            assert!(hands_file_problem(bad).is_some(), "{bad:?} accepted");
        }
        for good in ["calibrated-hands.ron", "operators 2026.ron", "名前.ron"] {
            assert_eq!(hands_file_problem(good), None, "{good:?}");
        }
    }

    #[test]
    fn numbers_are_refused_at_their_position() {
        let e = ron::from_str::<Transform>("RollAbsorber(inertia_kgm2: 0.003,\n hz: NaN, zeta: 0.1)").unwrap_err();
        assert_eq!(e.span.start.line, 2, "{e}");
        assert!(e.code.to_string().contains("`RollAbsorber.hz` = NaN"), "{e}");
        let e = ron::from_str::<Transform>("IsolatedHandle(mass_kg: 0.3, hz: (1, 2, inf), zeta: 0)").unwrap_err();
        assert!(e.code.to_string().contains("`IsolatedHandle.hz.z` = inf"), "{e}");
        let e = ron::from_str::<LhsDim>("LhsDim(path: \"tip.hz\", low: 5, high: 5)").unwrap_err();
        assert!(e.code.to_string().contains("low < high"), "{e}");
        let ok: Transform = ron::from_str("MotorTorqueControl(kp_wcg: -1, kp_dwcg: 0.01)").unwrap();
        assert_eq!(ok.name(), "MotorTorqueControl");
    }
}
