//! What a study compares with or fits to: measured per-axis Wh RMS
//! (`Measurement`), the virtual vibration type test (`TypeTest`) with its
//! ranges, and the calibration of people (`Calibration`) with the file its
//! calibrated hands are written to.

use super::numbers::{start_factor, start_grip, start_push, target_pct, x_g, y_g, z_g};
use super::transform::Retired;
use serde::{Deserialize, Serialize};

/// Measured per-axis Wh-weighted RMS of one operator or record, g.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Measurement {
    /// Name of the sample; in a validation the hand model of the same name
    /// (or the `hand` given) is compared with it. One line of text.
    #[serde(deserialize_with = "crate::text::measurement_name")]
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
pub(super) fn default_seed() -> u64 {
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

/// Longest calibrated-hands file name, bytes.
pub const MAX_HANDS_FILE_BYTES: usize = 200;

/// Why `name` cannot be the calibration's hands file, if it cannot: it must
/// be a plain file name inside the report (no directory, not hidden), end
/// in `.ron` and not be a file the report writes itself.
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

#[cfg(test)]
mod tests {
    use super::*;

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
}
