//! What a study will run: the [`Plan`] (its kind, variants, hands, runs,
//! forms, design, trials, warnings and cost estimate), the [`StudyKind`]
//! `expand` decides once, one [`RunSpec`] per run, the variants a form does
//! not define and why ([`Undefined`], [`UndefinedWhy`]), and the plan's
//! views (the concepts a form does not define, the variants per mechanism
//! form, the runs a search evaluated, one form's part).

use crate::error::ParamError;
use crate::params::{ParamPath, Params};
use crate::presets::Hand;
use crate::study::expand::budget::Estimate;
use crate::study::expand::optimize_spec::Optimize;
use crate::study::expand::read::StudyFile;
use crate::study::expand::spec::{Calibration, LhsDim, Sweep, TighteningMetric, TypeTest, BASELINE};
use crate::study::expand::trials;
use serde::{Deserialize, Serialize};

/// The swept values of a sweep point, by parameter path.
pub type Point = Vec<(ParamPath, f64)>;

/// One expanded variant.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct VariantInfo {
    /// Unique name (with the swept values for a sweep point).
    pub name: String,
    /// Name of the variant in the study file.
    pub concept: String,
    pub description: String,
    /// Swept parameter values of this point.
    pub swept: Point,
    /// The variant its changes are measured against.
    #[serde(default = "baseline_name")]
    pub reference: String,
}

pub(super) fn baseline_name() -> String {
    BASELINE.to_string()
}

/// One run: a variant with a hand, fully resolved.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunSpec {
    /// Position in the study's deterministic run order.
    pub index: usize,
    pub variant: String,
    pub concept: String,
    pub hand: String,
    /// The model form of the run (empty when the study lists no forms).
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub form: String,
    pub swept: Point,
    pub params: Params,
    /// Whether the run decomposes its vibration into its transfer paths
    /// (the study's `paths`).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub paths: bool,
    /// Whether the run's replicas are also run at dt/2, to check the step
    /// bias (the study's `replicas.step_bias`).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub step_bias: bool,
}

/// One model form of a study with `forms`, as expanded.
#[derive(Debug, Clone, PartialEq)]
pub struct FormInfo {
    pub name: String,
    pub description: String,
    /// The form's hand population, by name.
    pub hands: Vec<String>,
    /// The form's hand models (`None`: the preset's grip), parallel to `hands`.
    pub hand_models: Vec<Option<Hand>>,
    /// A type test's run of each of `hands` (empty without `type_test`).
    pub trials: Vec<trials::Trial>,
    /// The people of the form's `population` (none fitted; baseline runs
    /// only, judging the form by prediction), by name; not among `hands`.
    pub population: Vec<String>,
    /// Their hand models, parallel to `population`.
    pub population_models: Vec<Option<Hand>>,
}

impl FormInfo {
    /// Whether `hand` is one of the form's population (not an operator).
    pub fn in_population(&self, hand: &str) -> bool {
        self.population.iter().any(|p| p == hand)
    }
}

/// What a study does, decided once by `expand` from its file; the kinds
/// exclude each other (a study ranks, declares, calibrates or optimises).
/// Model forms and a sensitivity design are not kinds: forms go with a
/// ranking, a type test or an optimisation ([`Plan::forms`]), a design with
/// a ranking ([`Plan::design`]).
#[derive(Debug, Clone, PartialEq)]
pub enum StudyKind {
    /// The variants ranked against their references (and validated against
    /// measurements when the study has them).
    Ranking,
    /// A type test: each variant's declared emission a_hd ± K.
    TypeTest(TypeTest),
    /// Hand models fitted to the measurements.
    Calibration(Calibration),
    /// A design searched within bounds instead of the variants as written.
    Optimization(Optimize),
}

impl StudyKind {
    /// The type test, when the study declares one.
    pub fn type_test(&self) -> Option<&TypeTest> {
        match self {
            StudyKind::TypeTest(t) => Some(t),
            _ => None,
        }
    }

    /// The calibration, when the study calibrates.
    pub fn calibration(&self) -> Option<&Calibration> {
        match self {
            StudyKind::Calibration(c) => Some(c),
            _ => None,
        }
    }

    /// The optimisation, when the study optimises.
    pub fn optimization(&self) -> Option<&Optimize> {
        match self {
            StudyKind::Optimization(o) => Some(o),
            _ => None,
        }
    }
}

/// A variant that is not defined in a form (its transforms do not apply
/// there, e.g. the carrier isolator in the published form), and why.
#[derive(Debug, Clone, PartialEq)]
pub struct Undefined {
    pub variant: String,
    pub form: String,
    pub reason: UndefinedWhy,
}

/// Why a variant is not defined in a form.
#[derive(Debug, Clone, PartialEq)]
pub enum UndefinedWhy {
    /// Its reference (named) is not defined in the form.
    Reference(String),
    /// The form's model refuses the variant's parameters.
    Refused(ParamError),
}

impl UndefinedWhy {
    /// Whether the form's model refuses the parameter `field` (e.g.
    /// [`crate::params::AXIAL_TRANSMISSION`]: an ideal cut of the axial path
    /// where the form has no hardware for it).
    pub fn refuses(&self, field: &str) -> bool {
        matches!(self, UndefinedWhy::Refused(ParamError::Invalid { field: f, .. }) if f == field)
    }
}

impl std::fmt::Display for UndefinedWhy {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            UndefinedWhy::Reference(r) => write!(f, "its reference `{r}` is not defined in this form"),
            UndefinedWhy::Refused(e) => write!(f, "{e}"),
        }
    }
}

/// Everything a study will run.
#[derive(Debug, Clone)]
pub struct Plan {
    pub file: StudyFile,
    /// What the study does (decided once, from `file`).
    pub kind: StudyKind,
    pub hands: Vec<String>,
    pub variants: Vec<VariantInfo>,
    pub runs: Vec<RunSpec>,
    /// Paths of all swept parameters, in first-seen order.
    pub swept_paths: Vec<ParamPath>,
    /// What the study will cost (made before any expansion).
    pub estimate: Estimate,
    /// The tightening guard (the study's, or its default for the baseline).
    pub tightening_metric: TighteningMetric,
    /// The study's sensitivity design (Morris or Sobol), if it has one.
    pub design: Option<Design>,
    /// What the study may want to change, though it can run as it is.
    pub warnings: Vec<String>,
    /// The model forms of a study with `forms` (empty otherwise).
    pub forms: Vec<FormInfo>,
    /// The variants not defined in a form, and why.
    pub undefined: Vec<Undefined>,
    /// A type test's runs, every form's (empty without `type_test`).
    pub trials: Vec<trials::Trial>,
}

/// A Morris or Sobol design: its sweep, the unit-cube rows in run order and
/// the variant of each row.
#[derive(Debug, Clone)]
pub struct Design {
    /// Name of the variant in the study file.
    pub concept: String,
    pub sweep: Sweep,
    pub unit: Vec<Vec<f64>>,
    pub variants: Vec<String>,
}

impl Design {
    /// The design's dimensions.
    pub fn dims(&self) -> &[LhsDim] {
        self.sweep.dims()
    }
}

/// A concept not defined in a form: its first undefined variant's reason
/// and how many of its points (a sweep's) are not defined there.
#[derive(Debug, Clone, PartialEq)]
pub struct UndefinedConcept<'a> {
    pub concept: &'a str,
    pub form: &'a str,
    pub points: usize,
    pub reason: &'a UndefinedWhy,
}

impl Plan {
    /// The variants not defined in a form, one entry per concept and form
    /// (a sweep's points share their reason but for the value), in the
    /// order they were found.
    pub fn undefined_concepts(&self) -> Vec<UndefinedConcept<'_>> {
        let concept_of = |variant: &'_ str| -> &str {
            self.variants
                .iter()
                .find(|v| v.name == variant)
                .map_or("", |v| v.concept.as_str())
        };
        let mut out: Vec<UndefinedConcept> = vec![];
        for u in &self.undefined {
            // a variant outside the plan's list names itself
            let concept = match concept_of(&u.variant) {
                "" => u.variant.as_str(),
                c => c,
            };
            match out.iter_mut().find(|c| c.concept == concept && c.form == u.form) {
                Some(c) => c.points += 1,
                None => out.push(UndefinedConcept {
                    concept,
                    form: &u.form,
                    points: 1,
                    reason: &u.reason,
                }),
            }
        }
        out
    }

    /// The variants per mechanism form, forms in first-seen order (the
    /// baseline's first), variants in plan order.
    pub fn mechanism_forms(&self) -> Vec<(crate::params::MechanismForm, Vec<String>)> {
        let mut out: Vec<(crate::params::MechanismForm, Vec<String>)> = vec![];
        let mut seen = std::collections::HashSet::new();
        for r in &self.runs {
            if !seen.insert(r.variant.as_str()) {
                continue;
            }
            let form = r.params.mechanism.form;
            let k = match out.iter().position(|(f, _)| *f == form) {
                Some(k) => k,
                None => {
                    out.push((form, vec![]));
                    out.len() - 1
                }
            };
            out[k].1.push(r.variant.clone());
        }
        out
    }

    /// The same study with the runs a search evaluated instead of the
    /// planned ones (a calibration decides its runs as it goes).
    pub fn with_runs(
        &self,
        variants: Vec<VariantInfo>,
        runs: Vec<RunSpec>,
        hands: Vec<String>,
        swept_paths: Vec<ParamPath>,
    ) -> Plan {
        Plan {
            file: self.file.clone(),
            kind: self.kind.clone(),
            hands,
            variants,
            runs,
            swept_paths,
            estimate: self.estimate,
            tightening_metric: self.tightening_metric,
            design: None,
            warnings: self.warnings.clone(),
            forms: vec![],
            undefined: vec![],
            trials: vec![],
        }
    }

    /// The part of a study with `forms` that runs in `form`: its hands, the
    /// variants defined there and their runs (indices kept).
    pub fn for_form(&self, form: &FormInfo) -> Plan {
        let defined = |v: &str| !self.undefined.iter().any(|u| u.variant == v && u.form == form.name);
        Plan {
            file: self.file.clone(),
            kind: self.kind.clone(),
            hands: form.hands.clone(),
            variants: self.variants.iter().filter(|v| defined(&v.name)).cloned().collect(),
            // the form's operators' runs (its population's baselines judge it, in `validate`)
            runs: self
                .runs
                .iter()
                .filter(|r| r.form == form.name && !form.in_population(&r.hand))
                .cloned()
                .collect(),
            swept_paths: self.swept_paths.clone(),
            estimate: self.estimate,
            tightening_metric: self.tightening_metric,
            design: None,
            warnings: vec![],
            forms: vec![],
            undefined: vec![],
            trials: form.trials.clone(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::AXIAL_TRANSMISSION;

    #[test]
    fn a_reason_says_why_and_is_told_apart_by_its_field_not_its_text() {
        let r = UndefinedWhy::Reference("iso".into());
        assert_eq!(r.to_string(), "its reference `iso` is not defined in this form");
        assert!(!r.refuses(AXIAL_TRANSMISSION));
        let e = ParamError::Invalid {
            field: AXIAL_TRANSMISSION.into(),
            value: 0.0,
            fix: "no hardware for the cut here".into(),
        };
        let cut = UndefinedWhy::Refused(e.clone());
        assert_eq!(cut.to_string(), e.to_string());
        assert!(cut.refuses(AXIAL_TRANSMISSION));
        // a fix that names the field does not make another field's refusal a cut
        let other = UndefinedWhy::Refused(ParamError::Invalid {
            field: "mitigation.isolator_hz".into(),
            value: 1.0,
            fix: format!("set {AXIAL_TRANSMISSION} instead"),
        });
        assert!(!other.refuses(AXIAL_TRANSMISSION));
    }
}
