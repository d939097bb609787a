//! Named configurations of the article and the tuned hand models of Table 3.

use crate::error::ParamError;
use crate::params::Params;
use serde::{Deserialize, Serialize};

/// Name of the hand "model" that keeps the preset's own grip.
pub const PRESET_GRIP: &str = "preset-grip";

/// A named configuration.
pub struct Preset {
    pub name: &'static str,
    pub description: &'static str,
    build: fn() -> Params,
}

impl Preset {
    pub fn params(&self) -> Params {
        (self.build)()
    }
}

/// Anvil inertia standing for "held" (J_anv → ∞), as the code's comment `J_anv=1.e20`.
pub const HELD_ANVIL_INERTIA: f64 = 1.0e20;

fn appendix() -> Params {
    Params::default()
}

fn fixed_anvil() -> Params {
    let mut p = Params::default();
    p.motor.speed_rpm = 13500.0;
    p.anvil.inertia_kgm2 = HELD_ANVIL_INERTIA;
    p.tip.hz = 100.0;
    p
}

fn appendix_loaded() -> Params {
    let mut p = Params::default();
    p.anvil.load_time_constant_s = 0.0005;
    p
}

fn free_spin() -> Params {
    let mut p = Params::default();
    p.anvil.inertia_kgm2 = 10.5e-6;
    // spinning in the air: no work under the socket and nothing to push on
    // (these act in the floating-anvil form only)
    p.work.stiffness_n_per_m = 0.0;
    p.grip.feed_force_n = 0.0;
    p
}

/// Target torque of the joint presets, N m. The article's tool is a ½"
/// cordless impact wrench (Milwaukee M18FHIWF12, Hilti SIW 6AT-A22 class),
/// but its published hammer (J_ham = 70e-6 kg m²) carries only about 0.6 J
/// per blow at 13 500 RPM: its peak impact torque on the held anvil is about
/// 72 N m (fixed-anvil, sample-1), and through the 5 kN m/rad socket it
/// drives the hard joint to about 72 N m before its blows stall (measured
/// over 6 s). A target of 50 N m — the tightening torque of an M10 8.8 bolt
/// (VDI 2230, µ = 0.14: 49 N m) — is about 70 % of that, the margin at which
/// a tool is rated for a joint.
pub const JOINT_TARGET_TORQUE_NM: f64 = 50.0;
/// Joint rates after the convention of ISO 5393:2017: the angle of the rise
/// from 10 % to 100 % of the target on a hard and on a soft joint, degrees.
/// ISO 5393 itself excludes impact wrenches, so these joints borrow its
/// convention; they are not an ISO 5393 test.
pub const HARD_JOINT_DEG: f64 = 27.0;
pub const SOFT_JOINT_DEG: f64 = 324.0;
/// Anvil with a ½" impact socket on its drive, kg m²: the article's anvil
/// (10.5e-6) and the drive end of a 30 mm socket (≈ 20e-6).
pub const SOCKETED_ANVIL_INERTIA: f64 = 30.5e-6;

fn joint(rate_deg: f64) -> Params {
    let mut p = fixed_anvil();
    p.anvil.inertia_kgm2 = SOCKETED_ANVIL_INERTIA;
    // bearing drag only: the joint is the load
    p.anvil.load_time_constant_s = 1.0;
    p.joint.target_torque_nm = Some(JOINT_TARGET_TORQUE_NM);
    p.joint.rate_deg = rate_deg;
    p
}

/// Friction torque of the `brake` preset, N m: the output of the test
/// condition's tool then turns at about 4 min⁻¹ (measured with
/// `mitigate simulate --preset brake`), below the 10 min⁻¹ that ISO 28927-2
/// allows an impact wrench's output on its brake.
pub const BRAKE_TORQUE_NM: f64 = 50.0;

/// The vibration type test's loading device (ISO 28927-2): the test
/// condition of §5 with the anvil's socket (J = 30.5e-6 kg m²) on a friction
/// brake of [`BRAKE_TORQUE_NM`] instead of a held anvil.
fn brake() -> Params {
    let mut p = fixed_anvil();
    p.anvil.inertia_kgm2 = SOCKETED_ANVIL_INERTIA;
    p.anvil.load_time_constant_s = 1.0;
    p.joint.brake_torque_nm = Some(BRAKE_TORQUE_NM);
    p
}

fn hard_joint() -> Params {
    joint(HARD_JOINT_DEG)
}

fn soft_joint() -> Params {
    joint(SOFT_JOINT_DEG)
}

/// The presets, in the order `mitigate presets` lists them.
pub const PRESETS: &[Preset] = &[
    Preset {
        name: "appendix",
        description: "Appendix A exactly as published: 18 000 RPM, loaded anvil (J_anv = 1.5·10.5e-6 kg m², τ_load = 5 ms), tip free, grip 70/55/120 Hz",
        build: appendix,
    },
    Preset {
        name: "fixed-anvil",
        description: "test condition of §5: as appendix, 13 500 RPM, anvil held (J_anv = 1e20 kg m²), tip restrained at 100 Hz (free in rotation)",
        build: fixed_anvil,
    },
    Preset {
        name: "appendix-loaded",
        description: "as appendix with the code's commented load bttau_load = J_anv/0.0005: the load torque exceeds the cam's breakaway and the hammer strikes (Figs. 9-13)",
        build: appendix_loaded,
    },
    Preset {
        name: "free-spin",
        description: "no load: as appendix, J_anv = 10.5e-6 kg m², τ_load = 5 ms; no work under the socket, no feed force",
        build: free_spin,
    },
    Preset {
        name: "brake",
        description: "vibration type test (ISO 28927-2): as fixed-anvil, the anvil with a socket (J = 30.5e-6 kg m²) on a friction brake that slips above 50 N m, so the output turns at about 4 min⁻¹ (the standard allows at most 10)",
        build: brake,
    },
    Preset {
        name: "hard-joint",
        description: "tightening (joint rates after the ISO 5393:2017 convention; not an ISO 5393 test, which excludes impact wrenches): as fixed-anvil, the anvil with a socket (J = 30.5e-6 kg m²) drives a hard joint (10 % → 100 % of 50 N m within 27°) through 5 kN m/rad",
        build: hard_joint,
    },
    Preset {
        name: "soft-joint",
        description: "tightening (ISO 5393:2017 joint-rate convention): as hard-joint on a soft joint (10 % → 100 % of 50 N m over 324°)",
        build: soft_joint,
    },
];

/// Looks up a preset by name.
pub fn preset(name: &str) -> Result<Params, ParamError> {
    PRESETS
        .iter()
        .find(|p| p.name == name)
        .map(Preset::params)
        .ok_or_else(|| ParamError::UnknownPreset {
            name: name.to_string(),
            known: PRESETS.iter().map(|p| p.name).collect::<Vec<_>>().join(", "),
        })
}

/// A hand (grip restraint) model: the frequencies of eq. (1)-(4).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HandModel {
    /// One line of text ([`crate::text::name_problem`]).
    #[serde(deserialize_with = "crate::text::hand_name")]
    pub name: String,
    /// Transverse (x) grip frequency, Hz.
    pub x_hz: f64,
    /// Vertical (y) grip frequency, Hz.
    pub y_hz: f64,
    /// Longitudinal (z) grip frequency, Hz.
    pub z_hz: f64,
    /// Translational damping ratio, -; `None` keeps the configuration's (0.7).
    #[serde(default)]
    pub damping_ratio: Option<f64>,
}

impl HandModel {
    /// Rejects grip frequencies and damping ratios that are not finite or
    /// are negative, naming the hand, the field and the value.
    pub fn validate(&self) -> Result<(), ParamError> {
        let given = [
            ("x_hz", Some(self.x_hz)),
            ("y_hz", Some(self.y_hz)),
            ("z_hz", Some(self.z_hz)),
            ("damping_ratio", self.damping_ratio),
        ];
        for (field, value) in given {
            if let Some(value) = value.filter(|v| !(v.is_finite() && *v >= 0.0)) {
                return Err(ParamError::Invalid {
                    field: format!("{}.{field}", self.name),
                    value,
                    fix: "give a finite number, zero or more (a grip frequency in Hz, a damping ratio)".into(),
                });
            }
        }
        if let Some(z) = self.damping_ratio.filter(|z| *z > MAX_DAMPING_RATIO) {
            return Err(ParamError::Invalid {
                field: format!("{}.damping_ratio", self.name),
                value: z,
                fix: format!("give a damping ratio of at most {MAX_DAMPING_RATIO} (a human hand is 0.2-1.0)"),
            });
        }
        Ok(())
    }

    /// Applies the hand to a configuration's grip.
    pub fn apply(&self, p: &mut Params) {
        p.grip.x_hz = self.x_hz;
        p.grip.y_hz = self.y_hz;
        p.grip.z_hz = self.z_hz;
        if let Some(z) = self.damping_ratio {
            p.grip.damping_ratio = z;
        }
    }
}

/// A person holding the tool: the KIT hand-arm with mass of [`crate::arm`],
/// set by their grip and push forces and how their impedance compares with
/// the population's at those forces.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Person {
    /// One line of text ([`crate::text::name_problem`]).
    #[serde(deserialize_with = "crate::text::person_name")]
    pub name: String,
    /// Grip force on the handle, N (70–95: the range of the KIT fits).
    #[serde(default = "default_grip_force")]
    pub grip_force_n: f64,
    /// Push force along the spindle, N (30–65). Default 50, the push of the
    /// standardised hand-tool coupling of ISO 10819:2013.
    #[serde(default = "default_push_force")]
    pub push_force_n: f64,
    /// Impedance relative to the population's at the same forces, -
    /// (0.55–1.82: ±2σ of the spread between subjects). Default 1.
    #[serde(default = "default_subject_factor")]
    pub subject_factor: f64,
}

fn default_grip_force() -> f64 {
    crate::arm::DEFAULT_GRIP_FORCE_N
}
fn default_push_force() -> f64 {
    50.0
}
fn default_subject_factor() -> f64 {
    1.0
}

/// The properties of a person, in the order of a calibration's point.
pub const PERSON_PARAMETERS: [&str; 3] = ["grip_force_n", "push_force_n", "subject_factor"];

/// Share of a property's range within which a person counts as at its edge.
pub const EDGE_SHARE: f64 = 0.01;

/// The properties of `point` (in the order of [`PERSON_PARAMETERS`]) that
/// lie within [`EDGE_SHARE`] of their range's ends, with the side.
pub fn edges(point: &[f64; 3]) -> Vec<(&'static str, &'static str)> {
    (0..3)
        .filter_map(|k| {
            let (lo, hi) = PERSON_BOUNDS[k];
            let near = EDGE_SHARE * (hi - lo);
            if point[k] - lo <= near {
                Some((PERSON_PARAMETERS[k], "lower"))
            } else if hi - point[k] <= near {
                Some((PERSON_PARAMETERS[k], "upper"))
            } else {
                None
            }
        })
        .collect()
}

/// Whether any property of `point` lies at the edge of its range ([`edges`]).
pub fn at_edge(point: &[f64; 3]) -> bool {
    !edges(point).is_empty()
}

/// The range a person's properties may take, in the order of [`PERSON_PARAMETERS`].
pub const PERSON_BOUNDS: [(f64, f64); 3] = [
    crate::arm::GRIP_FORCE_N,
    crate::arm::PUSH_FORCE_N,
    crate::arm::SUBJECT_FACTOR,
];

impl Person {
    /// The person's properties in the order of [`PERSON_PARAMETERS`].
    pub fn point(&self) -> [f64; 3] {
        [self.grip_force_n, self.push_force_n, self.subject_factor]
    }

    /// Rejects properties outside their human range, naming the person, the field, the value and the range.
    pub fn validate(&self) -> Result<(), ParamError> {
        if self.name.trim().is_empty() {
            return Err(ParamError::Invalid {
                field: "Person.name".into(),
                value: 0.0,
                fix: "give the person a name (a study's measurements find their operator by it)".into(),
            });
        }
        for ((field, value), (lo, hi)) in PERSON_PARAMETERS.iter().zip(self.point()).zip(PERSON_BOUNDS) {
            if !(value >= lo && value <= hi) {
                let why = match *field {
                    "subject_factor" => "the central 95 % of the spread between subjects (σ = 0.3 on its log)",
                    _ => "the range every KIT hand-arm chain was fitted over",
                };
                return Err(ParamError::Invalid {
                    field: format!("{}.{field}", self.name),
                    value,
                    fix: format!("give {} to {} ({why})", trim3(lo), trim3(hi)),
                });
            }
        }
        Ok(())
    }

    /// The person of the command line's `--operator GRIP,PUSH,FACTOR`, named
    /// `operator`, checked.
    pub fn operator([grip, push, factor]: [f64; 3]) -> Result<Person, ParamError> {
        let person = Person {
            name: "operator".into(),
            grip_force_n: grip,
            push_force_n: push,
            subject_factor: factor,
        };
        person.validate()?;
        Ok(person)
    }

    /// Makes the configuration's operator this person.
    pub fn apply(&self, p: &mut Params) {
        p.operator.hand_arm = crate::params::HandArmModel::Kit;
        p.operator.grip_force_n = self.grip_force_n;
        p.grip.feed_force_n = self.push_force_n;
        p.operator.subject_factor = self.subject_factor;
    }

    /// The person's hand-arm.
    pub fn hand_arm(&self) -> crate::arm::HandArm {
        crate::arm::HandArm::kit(self.grip_force_n, self.push_force_n, self.subject_factor)
    }
}

/// A number at three significant digits, whole numbers as they are.
fn trim3(v: f64) -> String {
    if v.fract() == 0.0 {
        format!("{v}")
    } else {
        format!("{v:.3}")
    }
}

/// An operator of a study's population: one of the article's spring hands
/// (its Table 3 operators, or hands tuned the same way) or a person.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Hand {
    Springs(HandModel),
    Person(Person),
}

impl Hand {
    pub fn name(&self) -> &str {
        match self {
            Hand::Springs(h) => &h.name,
            Hand::Person(p) => &p.name,
        }
    }

    pub fn validate(&self) -> Result<(), ParamError> {
        match self {
            Hand::Springs(h) => h.validate(),
            Hand::Person(p) => p.validate(),
        }
    }

    /// Applies the operator to a configuration.
    pub fn apply(&self, p: &mut Params) {
        match self {
            Hand::Springs(h) => h.apply(p),
            Hand::Person(person) => person.apply(p),
        }
    }

    /// The person, if the operator is one.
    pub fn person(&self) -> Option<&Person> {
        match self {
            Hand::Person(p) => Some(p),
            Hand::Springs(_) => None,
        }
    }

    /// The same operator under another name.
    pub fn renamed(&self, name: String) -> Hand {
        match self {
            Hand::Springs(h) => Hand::Springs(HandModel { name, ..h.clone() }),
            Hand::Person(p) => Hand::Person(Person { name, ..p.clone() }),
        }
    }
}

/// Table 3 of the article: grip frequencies (x, y, z) tuned to the five operators.
pub const TABLE3: [(&str, f64, f64, f64); 5] = [
    ("sample-1", 17.0, 30.0, 60.0),
    ("sample-2", 2.0, 42.0, 90.0),
    ("sample-3", 2.0, 34.0, 95.0),
    ("sample-4", 9.0, 38.0, 132.0),
    ("sample-5", 17.0, 38.0, 132.0),
];

/// The five tuned hand models of Table 3.
pub fn table3_hands() -> Vec<HandModel> {
    TABLE3
        .iter()
        .map(|&(name, x_hz, y_hz, z_hz)| HandModel {
            name: name.to_string(),
            x_hz,
            y_hz,
            z_hz,
            damping_ratio: None,
        })
        .collect()
}

/// Looks up a built-in hand model by name.
pub fn hand(name: &str) -> Result<HandModel, ParamError> {
    table3_hands()
        .into_iter()
        .find(|h| h.name == name)
        .ok_or_else(|| ParamError::UnknownHand {
            name: name.to_string(),
            known: TABLE3.iter().map(|h| h.0).collect::<Vec<_>>().join(", "),
        })
}

/// Largest damping ratio any element may have (decided in the parameters' bounds).
pub use crate::params::MAX_DAMPING_RATIO;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn people_are_checked_against_their_range_and_apply_as_a_hand_arm() {
        let ok = Person {
            name: "a".into(),
            grip_force_n: 80.0,
            push_force_n: 50.0,
            subject_factor: 1.2,
        };
        ok.validate().unwrap();
        let mut p = preset("fixed-anvil").unwrap();
        Hand::Person(ok.clone()).apply(&mut p);
        assert!(p.operator.is_person());
        assert_eq!(
            (p.operator.grip_force_n, p.grip.feed_force_n, p.operator.subject_factor),
            (80.0, 50.0, 1.2)
        );
        p.validate().unwrap();
        for (bad, field) in [
            (
                Person {
                    grip_force_n: -1.0,
                    ..ok.clone()
                },
                "a.grip_force_n",
            ),
            (
                Person {
                    grip_force_n: 30.0,
                    ..ok.clone()
                },
                "a.grip_force_n",
            ),
            (
                Person {
                    push_force_n: 100.0,
                    ..ok.clone()
                },
                "a.push_force_n",
            ),
            (
                Person {
                    subject_factor: 3.0,
                    ..ok.clone()
                },
                "a.subject_factor",
            ),
            (
                Person {
                    subject_factor: f64::NAN,
                    ..ok.clone()
                },
                "a.subject_factor",
            ),
        ] {
            let e = bad.validate().unwrap_err().to_string();
            assert!(e.contains(field) && e.contains(" to "), "{e}");
        }
        // the parameters refuse it too, before any run
        let mut q = preset("fixed-anvil").unwrap();
        Hand::Person(ok).apply(&mut q);
        q.operator.grip_force_n = 120.0;
        let e = q.validate().unwrap_err().to_string();
        assert!(e.contains("operator.grip_force_n") && e.contains("70 to 95"), "{e}");
    }

    #[test]
    fn presets_differ_where_the_article_says() {
        let a = preset("appendix").unwrap();
        let f = preset("fixed-anvil").unwrap();
        let s = preset("free-spin").unwrap();
        assert_eq!(a, Params::default());
        assert_eq!(f.motor.speed_rpm, 13500.0);
        assert_eq!(f.tip.hz, 100.0);
        assert_eq!(f.anvil.inertia_kgm2, 1e20);
        assert_eq!(s.anvil.inertia_kgm2, 10.5e-6);
        assert_eq!(preset("appendix-loaded").unwrap().anvil.load_time_constant_s, 0.0005);
        for p in PRESETS {
            p.params().validate().unwrap();
        }
        assert!(preset("nope").unwrap_err().to_string().contains("fixed-anvil"));
    }

    #[test]
    fn hands_apply_table3() {
        let mut p = preset("fixed-anvil").unwrap();
        hand("sample-4").unwrap().apply(&mut p);
        assert_eq!((p.grip.x_hz, p.grip.y_hz, p.grip.z_hz), (9.0, 38.0, 132.0));
        assert!(hand("sample-9").is_err());
    }

    #[test]
    fn hand_models_refuse_impossible_grips() {
        let mut h = hand("sample-1").unwrap();
        h.validate().unwrap();
        h.damping_ratio = Some(f64::INFINITY);
        let e = h.validate().unwrap_err().to_string();
        assert!(e.contains("sample-1.damping_ratio") && e.contains("inf"), "{e}");
        h.damping_ratio = None;
        h.y_hz = -2.0;
        assert!(h.validate().unwrap_err().to_string().contains("y_hz"));
    }
}

/// One configuration as `mitigate simulate` describes it: a preset, an
/// optional hand model or grip frequencies, parameter overrides and the run
/// length. The rules that combine them live here, once.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Setup {
    pub preset: String,
    /// A Table 3 hand model (`sample-1` …).
    pub hand: Option<String>,
    /// Grip frequencies x, y, z, Hz.
    pub grip_hz: Option<[f64; 3]>,
    /// A person: grip force, push force (N) and subject factor.
    pub person: Option<[f64; 3]>,
    /// The striking mechanism's form (default: the preset's, `Published`).
    pub mechanism: Option<crate::params::MechanismForm>,
    /// The time-stepping scheme (default: the preset's, `PublishedEuler`).
    pub scheme: Option<crate::params::IntegrationScheme>,
    /// The tool in gravity (default: the preset's, weightless as the published code).
    pub orientation: Option<crate::params::Orientation>,
    /// Overrides by parameter path, applied in order after the hand.
    pub sets: Vec<(String, f64)>,
    /// Simulated time, s.
    pub duration_s: Option<f64>,
    /// Analysis window at the end, s. Default: the preset's (5 s), at most
    /// 10/11 of a shorter `duration_s` (so the first tenth, where the tool
    /// spins up, is left out).
    pub window_s: Option<f64>,
}

/// Share of a shortened run that the default window covers.
pub const DEFAULT_WINDOW_SHARE: f64 = 10.0 / 11.0;

impl Setup {
    /// The resolved, validated parameters and the hand's name.
    pub fn resolve(&self) -> Result<(Params, String), ParamError> {
        let mut p = preset(&self.preset)?;
        let mut name = PRESET_GRIP.to_string();
        if let Some(h) = &self.hand {
            hand(h)?.apply(&mut p);
            name = h.clone();
        }
        if let Some([x, y, z]) = self.grip_hz {
            HandModel {
                name: "custom".into(),
                x_hz: x,
                y_hz: y,
                z_hz: z,
                damping_ratio: None,
            }
            .apply(&mut p);
            name = format!("grip {x}/{y}/{z} Hz");
        }
        if let Some(point) = self.person {
            Person::operator(point)?.apply(&mut p);
            let [grip, push, factor] = point;
            name = format!("person grip {grip} N, push {push} N, ×{factor}");
        }
        if let Some(form) = self.mechanism {
            p.mechanism.form = form;
        }
        if let Some(scheme) = self.scheme {
            p.integration.scheme = scheme;
        }
        if let Some(o) = self.orientation {
            o.apply(&mut p.posture);
        }
        for (path, v) in &self.sets {
            p.set(path, *v)?;
        }
        if let Some(d) = self.duration_s {
            p.integration.duration_s = d;
            if self.window_s.is_none() {
                p.integration.window_s = p.integration.window_s.min(d * DEFAULT_WINDOW_SHARE);
            }
        }
        if let Some(w) = self.window_s {
            p.integration.window_s = w;
        }
        p.validate()?;
        Ok((p, name))
    }
}
