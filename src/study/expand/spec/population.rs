//! The hand population of a study (`HandRef`): built-in hand models,
//! inline hand models and persons, seeded populations of people
//! (`People`), files of operators and the preset's own grip, each checked
//! when read.

use super::measured::default_seed;
use crate::presets::{HandModel, Person};
use crate::study::format::round_trip;
use serde::{Deserialize, Serialize};

fn known_hand<'de, D: serde::Deserializer<'de>>(d: D) -> Result<String, D::Error> {
    let s = String::deserialize(d)?;
    crate::presets::hand(&s).map_err(serde::de::Error::custom)?;
    Ok(s)
}

fn person<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Person, D::Error> {
    let p = Person::deserialize(d)?;
    p.validate().map_err(serde::de::Error::custom)?;
    Ok(p)
}

fn checked<E: serde::de::Error>(p: People) -> Result<People, E> {
    if let Some((field, value, fix)) = p.check() {
        return Err(E::custom(format!("People.{field} = {}: {fix}", round_trip(value))));
    }
    Ok(p)
}

fn people<'de, D: serde::Deserializer<'de>>(d: D) -> Result<People, D::Error> {
    checked(People::deserialize(d)?)
}

/// A form's `population: Some(People(…))`, checked as a `People` of the hands is.
pub(super) fn optional_people<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<People>, D::Error> {
    Option::<People>::deserialize(d)?.map(checked).transpose()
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
    /// Name prefix, one line of text. Default `person`.
    #[serde(default = "default_people_prefix", deserialize_with = "crate::text::people_prefix")]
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
                let normal = crate::uncertainty::standard_normal(&mut rng);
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
