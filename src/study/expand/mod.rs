//! From a study file to the list of runs: parsing with positions, checks of
//! everything that can be checked before a simulation starts, sweep
//! expansion (values, linear, log, full factorial, Latin hypercube), and the
//! resolved parameters of every (variant, hand) pair.

pub mod budget;
pub mod spec;
pub mod trials;

use crate::params::{ParamPath, Params};
use crate::presets::{self, Hand, HandModel};
use crate::study::digest::sha256_hex;
use crate::study::expand::budget::{machine_memory_bytes, machine_threads, sweep_points, Estimate, Shape};
use crate::study::expand::spec::{HandRef, LhsDim, Study, Sweep, TighteningMetric, Transform, Variant};
use crate::study::format;
use crate::study::StudyError;
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Largest study file accepted, bytes.
pub const MAX_STUDY_BYTES: u64 = 1 << 20;

/// The swept values of a sweep point, by parameter path.
pub type Point = Vec<(ParamPath, f64)>;

pub use crate::study::expand::spec::BASELINE;

/// A study file as read.
#[derive(Debug, Clone)]
pub struct StudyFile {
    pub path: PathBuf,
    pub source: String,
    /// SHA-256 of the file's bytes, hex.
    pub hash: String,
    pub study: Study,
}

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

fn baseline_name() -> String {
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
}

/// A variant that is not defined in a form (its transforms do not apply
/// there, e.g. the carrier isolator in the published form), and why.
#[derive(Debug, Clone, PartialEq)]
pub struct Undefined {
    pub variant: String,
    pub form: String,
    pub reason: String,
}

/// Everything a study will run.
#[derive(Debug, Clone)]
pub struct Plan {
    pub file: StudyFile,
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
    pub reason: &'a str,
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
            hands: form.hands.clone(),
            variants: self.variants.iter().filter(|v| defined(&v.name)).cloned().collect(),
            runs: self.runs.iter().filter(|r| r.form == form.name).cloned().collect(),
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

/// Reads and parses a study file.
pub fn read_study(path: &Path) -> Result<StudyFile, StudyError> {
    let source = read_text_file(path, "study file").map_err(|message| StudyError::Io {
        path: path.display().to_string(),
        message,
    })?;
    parse_study(path, source)
}

/// The text of a regular file of at most [`MAX_STUDY_BYTES`] (a study, a
/// hands file): a device, a pipe or a directory is refused before it is
/// opened, and no more than the limit is read.
pub fn read_text_file(path: &Path, what: &str) -> Result<String, String> {
    let meta = std::fs::metadata(path).map_err(|e| e.to_string())?;
    if !meta.is_file() {
        return Err(format!(
            "the {what} is not a regular file (a directory, device or pipe); give the path of a file"
        ));
    }
    let mut bytes = Vec::new();
    std::io::Read::read_to_end(
        &mut std::io::Read::take(
            std::fs::File::open(path).map_err(|e| e.to_string())?,
            MAX_STUDY_BYTES + 1,
        ),
        &mut bytes,
    )
    .map_err(|e| e.to_string())?;
    if bytes.len() as u64 > MAX_STUDY_BYTES {
        return Err(format!(
            "the {what} has more than the {MAX_STUDY_BYTES} bytes it may have; keep long notes in a separate document"
        ));
    }
    String::from_utf8(bytes).map_err(|_| format!("the {what} is not UTF-8 text"))
}

/// Parses a study from its text (`path` is used in messages and for relative files).
pub fn parse_study(path: &Path, source: String) -> Result<StudyFile, StudyError> {
    let study: Study = ron::Options::default().from_str(&source).map_err(|e| StudyError::At {
        file: path.display().to_string(),
        line: e.span.start.line,
        col: e.span.start.col,
        message: match e.code {
            ron::Error::ExceededRecursionLimit => {
                "the study nests too deeply (more than 128 levels, e.g. grids within grids); flatten it".into()
            }
            code => code.to_string(),
        },
    })?;
    let hash = sha256_hex(source.as_bytes());
    Ok(StudyFile {
        path: path.to_path_buf(),
        source,
        hash,
        study,
    })
}

impl StudyFile {
    /// An error located at the `nth` occurrence of `needle` in the file.
    pub fn error_at(&self, needle: &str, nth: usize, message: String) -> StudyError {
        let (line, col) = locate(&self.source, needle, nth).unwrap_or((1, 1));
        StudyError::At {
            file: self.path.display().to_string(),
            line,
            col,
            message,
        }
    }

    fn dir(&self) -> PathBuf {
        self.path.parent().map(Path::to_path_buf).unwrap_or_default()
    }
}

/// Line and column (1-based) of the `nth` (0-based) occurrence of `needle`.
fn locate(source: &str, needle: &str, nth: usize) -> Option<(usize, usize)> {
    let quoted = format!("\"{needle}\"");
    let pos = source
        .match_indices(&quoted)
        .nth(nth)
        .map(|(p, _)| p)
        .or_else(|| source.match_indices(needle).nth(nth).map(|(p, _)| p))?;
    let before = &source[..pos];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map(|l| l.chars().count()).unwrap_or(0) + 1;
    Some((line, col))
}

/// How much of a study was resolved and validated run by run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scope {
    /// Every run, as `run` does before any simulation.
    Every,
    /// The study has more than [`CHECK_EVERY_RUN_LIMIT`] runs: each
    /// variant's transforms, each swept dimension at its ends (every corner
    /// of the swept ranges, or each dimension at both ends) and up to
    /// [`SAMPLE_POINTS`] evenly spread points per sweep, with every hand;
    /// the sweeps' settings and their repeated values are checked from the
    /// file. `run` resolves and validates every run before any simulation.
    Sampled {
        /// The runs resolved and validated.
        runs: usize,
    },
}

/// A study checked without running it.
#[derive(Debug, Clone)]
pub struct Checked {
    /// The runs validated: all of them ([`Scope::Every`]) or the sampled
    /// ones; `run` expands its own plan with [`plan`].
    pub plan: Plan,
    /// Variants (with the baseline) and runs of the full study, counted.
    pub variants: u128,
    pub runs: u128,
    pub scope: Scope,
}

/// Largest study (runs) that `check` resolves run by run; a larger one is
/// sampled, its swept variants sharing about as many runs (resolving a run
/// costs up to 0.25 ms: `sensitivity-sobol`'s 2 049 runs are checked in
/// 0.5 s; this keeps `check` under a second).
pub const CHECK_EVERY_RUN_LIMIT: u128 = 2_500;
/// Evenly spread points `check` validates per sweep beyond its corners.
pub const SAMPLE_POINTS: usize = 16;
/// Corners of the swept ranges are all validated up to this many dimensions
/// (2^6 = 64 corners); beyond, each dimension at both ends.
const MAX_CORNER_DIMS: usize = 6;
/// Beyond this many dimensions only the all-low and all-high corners.
const MAX_FLIPPED_DIMS: usize = 64;

/// Expands a study into its runs, checking everything before any simulation.
pub fn plan(file: StudyFile) -> Result<Plan, StudyError> {
    expand(file, true).map(|c| c.plan)
}

/// Checks a study without expanding what is too large to resolve run by
/// run: its size comes from counts, and beyond [`CHECK_EVERY_RUN_LIMIT`]
/// runs only a sample of the runs is resolved ([`Scope::Sampled`]).
pub fn check(file: StudyFile) -> Result<Checked, StudyError> {
    expand(file, false)
}

/// The one expansion behind [`plan`] (`every`: resolve every run) and
/// [`check`] (sample a study too large to resolve run by run). Its steps
/// run in this order so that the first error a file holds is the one
/// reported.
fn expand(file: StudyFile, every: bool) -> Result<Checked, StudyError> {
    let base = baseline_params(&file)?;
    check_run_length(&file)?;
    check_forms_use(&file)?;
    check_type_test(&file)?;
    let hands = resolve_hands(&file, &file.study.hands)?;
    let hand_names = hand_names(&file, &hands)?;
    // with forms, each form's population becomes its type test's
    let mut left_out = vec![];
    let (hands, hand_names, trials) = if file.study.forms.is_empty() {
        let t = type_test_population(&file, hands, hand_names, "the study's")?;
        left_out.extend(t.left_out);
        (t.models, t.names, t.trials)
    } else {
        (hands, hand_names, vec![])
    };
    let forms = resolve_forms(&file, &base, &mut left_out)?;
    check_measured_hands(&file, &forms)?;
    let probes = variant_probes(&file, &base)?;
    let hands_total = if forms.is_empty() {
        hands.len()
    } else {
        forms.iter().map(|(f, _)| f.hands.len()).sum()
    };
    let costed: Vec<Costed> = if forms.is_empty() {
        vec![Costed {
            base: &base,
            probes,
            hands: hands.len(),
        }]
    } else {
        forms
            .iter()
            .map(|(f, p)| Costed {
                base: p,
                probes: form_probes(&file, p),
                hands: f.hands.len(),
            })
            .collect()
    };
    let cost = study_cost(&file, &costed, hands_total)?;
    let sample =
        (!every && cost.planned_runs > CHECK_EVERY_RUN_LIMIT).then(|| points_per_sampled_sweep(&file, hands_total));
    let expanded = expand_variants(&file, sample)?;
    check_variant_names_unique(&file, &expanded.variants)?;
    check_references(&file)?;
    let tightening_metric = resolve_tightening_metric(&file, &base)?;
    let (runs, undefined) = if forms.is_empty() {
        (
            run_matrix(&file, &base, &expanded, &hands, &hand_names, &trials)?,
            vec![],
        )
    } else {
        forms_matrix(&file, &expanded, &forms)?
    };
    let hand_names = if forms.is_empty() {
        hand_names
    } else {
        let mut all: Vec<String> = vec![];
        for h in forms.iter().flat_map(|(f, _)| &f.hands) {
            if !all.contains(h) {
                all.push(h.clone());
            }
        }
        all
    };
    let swept_paths = swept_paths(&expanded.variants);
    let scope = match sample {
        Some(_) => Scope::Sampled { runs: runs.len() },
        None => Scope::Every,
    };
    // every run is known: the variants a form does not define cost nothing
    let (estimate, planned_runs) = match scope {
        Scope::Every if !forms.is_empty() => (cost.estimate.for_runs(runs.len() as u128), runs.len() as u128),
        _ => (cost.estimate, cost.planned_runs),
    };
    let warnings = expanded
        .warnings
        .into_iter()
        .chain(type_test_warning(&file, &left_out))
        .collect();
    Ok(Checked {
        plan: Plan {
            file,
            hands: hand_names,
            variants: expanded.variants,
            runs,
            swept_paths,
            estimate,
            tightening_metric,
            design: expanded.design,
            warnings,
            trials: if forms.is_empty() {
                trials
            } else {
                let mut all: Vec<trials::Trial> = vec![];
                for t in forms.iter().flat_map(|(f, _)| &f.trials) {
                    if !all.iter().any(|a| a.name == t.name) {
                        all.push(t.clone());
                    }
                }
                all
            },
            forms: forms.into_iter().map(|(f, _)| f).collect(),
            undefined,
        },
        variants: cost.variant_count,
        runs: planned_runs,
        scope,
    })
}

/// The baseline's parameters: its preset, its overrides, the study's run
/// length and scheme (the study's numbers were checked when read).
fn baseline_params(file: &StudyFile) -> Result<Params, StudyError> {
    let s = &file.study;
    let mut base =
        presets::preset(&s.baseline.preset).map_err(|e| file.error_at(&s.baseline.preset, 0, e.to_string()))?;
    for t in &s.baseline.overrides {
        apply_located(file, t, &mut base)?;
    }
    base.integration.duration_s = s.duration_s;
    base.integration.window_s = s.window_s;
    base.integration.scheme = s.scheme;
    Ok(base)
}

/// Every operator of a study's populations (the study's, then each form's
/// own) with the baseline parameters it holds the tool with: (form, or
/// empty for the study's population; operator; parameters).
pub fn operators(file: &StudyFile) -> Result<Vec<(String, String, Params)>, StudyError> {
    let base = baseline_params(file)?;
    let mut out = vec![];
    let mut add = |form: &str, base: &Params, hands: &[HandRef]| -> Result<(), StudyError> {
        let models = resolve_hands(file, hands)?;
        for (name, h) in hand_names(file, &models)?.into_iter().zip(models) {
            let mut p = base.clone();
            if let Some(h) = h {
                h.apply(&mut p);
            }
            out.push((form.to_string(), name, p));
        }
        Ok(())
    };
    let s = &file.study;
    if s.forms.is_empty() || s.forms.iter().any(|f| f.hands.is_none()) {
        add("", &base, &s.hands)?;
    }
    for f in &s.forms {
        if let Some(h) = &f.hands {
            let mut p = base.clone();
            for t in &f.overrides {
                apply_located(file, t, &mut p)?;
            }
            add(&f.name, &p, h)?;
        }
    }
    Ok(out)
}

/// The error levels are 2 or 3 and the analysis window fits in the run.
fn check_run_length(file: &StudyFile) -> Result<(), StudyError> {
    let s = &file.study;
    if !(2..=3).contains(&s.error_levels) {
        return Err(file.error_at(
            "error_levels",
            0,
            format!(
                "error_levels = {}: give 3 (dt, dt/2, dt/4) or 2 (dt, dt/2)",
                s.error_levels
            ),
        ));
    }
    if s.window_s > s.duration_s {
        return Err(file.error_at(
            "window_s",
            0,
            format!(
                "window_s = {} is longer than the run (duration_s = {}); give a window of at most {} s",
                s.window_s, s.duration_s, s.duration_s
            ),
        ));
    }
    Ok(())
}

/// The names of the hand population (the preset's grip for a hand that
/// keeps it), which is not empty and names no hand twice.
fn hand_names(file: &StudyFile, hands: &[Option<Hand>]) -> Result<Vec<String>, StudyError> {
    if hands.is_empty() {
        return Err(file.error_at(
            "hands",
            0,
            "the hand population is empty; list at least one hand model".into(),
        ));
    }
    let mut hand_names: Vec<String> = Vec::new();
    for h in hands {
        let name = h
            .as_ref()
            .map(|h| h.name().to_string())
            .unwrap_or_else(|| presets::PRESET_GRIP.into());
        if hand_names.contains(&name) {
            return Err(file.error_at(
                &name,
                0,
                format!(
                    "hand model `{name}` appears twice in the population (two `People` draws with one prefix? give each its own `prefix`)"
                ),
            ));
        }
        hand_names.push(name);
    }
    Ok(hand_names)
}

/// Each variant's transforms applied once to the baseline, so that a bad
/// one is reported at its location before anything is expanded.
fn variant_probes(file: &StudyFile, base: &Params) -> Result<Vec<Params>, StudyError> {
    let mut probes: Vec<Params> = Vec::with_capacity(file.study.variants.len());
    for v in &file.study.variants {
        let mut probe = base.clone();
        for t in &v.transforms {
            apply_located(file, t, &mut probe)?;
        }
        probes.push(probe);
    }
    Ok(probes)
}

/// Each variant's transforms applied to a form's parameters, for its cost
/// (a variant the form does not take costs as the form's baseline: it does
/// not run there, which its runs' count does not know yet).
fn form_probes(file: &StudyFile, base: &Params) -> Vec<Params> {
    file.study
        .variants
        .iter()
        .map(|v| {
            let mut probe = base.clone();
            for t in &v.transforms {
                if t.apply(&mut probe).is_err() {
                    return base.clone();
                }
            }
            probe
        })
        .collect()
}

/// What a study costs, counted from its file before anything is expanded.
struct Cost {
    /// Variants with the baseline (each sweep point counts).
    variant_count: u128,
    /// Variants × hands.
    planned_runs: u128,
    estimate: Estimate,
}

/// The study's size and cost estimate, refused when it does not fit in the
/// machine's memory.
/// One population the study runs on for its cost: the base parameters (the
/// baseline's, or a form's), each variant's probe there and its hands.
struct Costed<'a> {
    base: &'a Params,
    probes: Vec<Params>,
    hands: usize,
}

fn study_cost(file: &StudyFile, costed: &[Costed], hands: usize) -> Result<Cost, StudyError> {
    let base = costed[0].base;
    let s = &file.study;
    let counts: Vec<u128> = s
        .variants
        .iter()
        .map(|v| v.sweep.as_ref().map(sweep_points).unwrap_or(1))
        .collect();
    let variant_count = counts.iter().fold(1u128, |a, b| a.saturating_add(*b));
    let planned_runs = variant_count.saturating_mul(hands as u128);
    let factor = budget::error_estimate_factor(s.error_estimate, s.error_levels);
    let mut work = budget::Work::new(crate::model::lane_width());
    let mut extra = budget::Extra::default();
    match &s.calibration {
        // every round's runs are of the baseline's structure (only the grip moves)
        Some(c) => {
            let measurements = s.measurements.len() as u128;
            work.add(
                base,
                base.steps() as f64 * factor,
                measurements.saturating_mul(c.budget_runs as u128),
            );
            extra = extra.and(calibration_grid_cost(c, measurements));
        }
        None => {
            // a run that decomposes its paths runs alone, at PATH_COST its step
            let apart = |p: &Params| p.steps() as f64 * factor * budget::PATH_COST;
            for c in costed {
                let h = c.hands as u128;
                if s.paths.decomposes(BASELINE) {
                    work.add_apart(c.base, apart(c.base), h, 1);
                } else {
                    work.add(c.base, c.base.steps() as f64 * factor, h);
                }
                for ((n, p), v) in counts.iter().zip(&c.probes).zip(&s.variants) {
                    if s.paths.decomposes(&v.name) {
                        work.add_apart(p, apart(p), n.saturating_mul(h), 1);
                    } else {
                        add_variant_runs(&mut work, v, p, *n, h, factor);
                    }
                }
            }
            for (n, v) in counts.iter().zip(&s.variants) {
                let Some(sw) = &v.sweep else { continue };
                let dims = swept_ranges(sw).len() as f64;
                let held = n.saturating_mul(hands as u128) as f64 * dims * budget::BYTES_PER_RUN_DIM;
                let design = budget::analysis_cost(sw, hands as u128);
                extra = extra
                    .and(budget::Extra {
                        bytes: held,
                        ..Default::default()
                    })
                    .and(design);
            }
        }
    }
    let estimate = Estimate::of(Shape {
        work: work.totals(),
        window_s: s.window_s,
        spectrum_max_hz: s.metrics.spectrum_max_hz.max(s.metrics.peak_max_hz),
        lowpass_hz: s.metrics.lowpass_hz,
        threads: machine_threads(),
        extra,
    });
    estimate.check_fits(machine_memory_bytes())?;
    Ok(Cost {
        variant_count,
        planned_runs,
        estimate,
    })
}

/// A variant's `points` × `hands` runs for the estimate, by its own
/// equations, scheme and step (a sweep of the step or the run length by
/// its finest step and its longest run). When the ends of its sweep differ
/// in their model structure (the step, the run length, a control switched
/// on …), its points are costed as batches of their own, one per point.
fn add_variant_runs(work: &mut budget::Work, v: &Variant, probe: &Params, points: u128, hands: u128, factor: f64) {
    let ranges = v.sweep.as_ref().map(swept_ranges).unwrap_or_default();
    let at = |end: fn(&(ParamPath, f64, f64)) -> f64| {
        let mut p = probe.clone();
        ranges.iter().all(|r| p.set(r.0.as_str(), end(r)).is_ok()).then_some(p)
    };
    let (low, high) = (at(|r| r.1), at(|r| r.2));
    let mut costliest = probe.clone();
    for (path, lo, hi) in &ranges {
        match path.as_str() {
            "integration.dt_s" if *lo > 0.0 => costliest.integration.dt_s = *lo,
            "integration.duration_s" => costliest.integration.duration_s = *hi,
            _ => {}
        }
    }
    let runs = points.saturating_mul(hands);
    match (&low, &high) {
        _ if ranges.is_empty() => work.add(probe, probe.steps() as f64 * factor, runs),
        (Some(l), Some(h))
            if budget::structure_of(l).is_some() && budget::structure_of(l) == budget::structure_of(h) =>
        {
            work.add(l, l.steps() as f64 * factor, runs)
        }
        _ => work.add_apart(&costliest, costliest.steps() as f64 * factor, points, hands),
    }
}

/// A calibration's starting grid (grip × push × subject factor, one copy
/// per measurement) is built whole before its budget is applied.
fn calibration_grid_cost(c: &spec::Calibration, measurements: u128) -> budget::Extra {
    let grid = [c.grip_force_n.len(), c.push_force_n.len(), c.subject_factor.len()]
        .iter()
        .fold(1u128, |a, n| a.saturating_mul(*n as u128));
    let bytes = grid as f64 * measurements.max(1) as f64 * 24.0;
    budget::Extra {
        cpu_s: 0.0,
        bytes,
        driver: Some(budget::Driver {
            field: "calibration starting grid (grip_force_n × push_force_n × subject_factor)",
            value: grid,
            bytes,
            cpu_s: 0.0,
            fix: "give a few starting values per property (the default grid is 3 × 3 × 3)",
        }),
    }
}

/// The points a sampled check resolves per swept variant: the swept
/// variants share about [`CHECK_EVERY_RUN_LIMIT`] runs (at least both
/// all-low and all-high corners each).
fn points_per_sampled_sweep(file: &StudyFile, hands: usize) -> usize {
    let swept = file.study.variants.iter().filter(|v| v.sweep.is_some()).count().max(1) as u128;
    (CHECK_EVERY_RUN_LIMIT / (swept * hands as u128)).max(2) as usize
}

/// The study's variants expanded: the baseline first, then each variant's
/// points in file order, with the transforms that make each.
struct Expanded {
    variants: Vec<VariantInfo>,
    /// Per variant (parallel to `variants`): its transforms, then its point's `Set`s.
    transforms: Vec<Vec<Transform>>,
    design: Option<Design>,
    warnings: Vec<String>,
}

/// Every variant expanded into its points (`sample`: at most this many per
/// sweep, for a sampled check), each sweep checked first.
fn expand_variants(file: &StudyFile, sample: Option<usize>) -> Result<Expanded, StudyError> {
    let mut out = Expanded {
        variants: vec![VariantInfo {
            name: BASELINE.into(),
            concept: BASELINE.into(),
            description: "the baseline configuration, no mitigation".into(),
            swept: vec![],
            reference: BASELINE.into(),
        }],
        transforms: vec![vec![]],
        design: None,
        warnings: vec![],
    };
    let mut design_concept: Option<&str> = None;
    for v in &file.study.variants {
        if let Some(sw) = &v.sweep {
            check_sweep(file, &v.name, sw)?;
            check_one_design(file, v, sw, &mut design_concept)?;
            out.warnings.extend(sobol_warning(v, sw));
        }
        let (points, is_design) = variant_points(file, v, sample, &mut out.design)?;
        for (k, point) in points.into_iter().enumerate() {
            let name = point_name(v, k, &point, is_design);
            let mut ts = v.transforms.clone();
            ts.extend(point.iter().map(|(path, value)| Transform::Set {
                path: path.clone(),
                value: *value,
            }));
            out.variants.push(VariantInfo {
                name,
                concept: v.name.clone(),
                description: v.description.clone(),
                swept: point,
                reference: v.reference.clone().unwrap_or_else(baseline_name),
            });
            out.transforms.push(ts);
        }
    }
    Ok(out)
}

/// A study holds one sensitivity design: `seen` is the variant that has it.
fn check_one_design<'a>(
    file: &StudyFile,
    v: &'a Variant,
    sw: &Sweep,
    seen: &mut Option<&'a str>,
) -> Result<(), StudyError> {
    if !sw.is_design() {
        return Ok(());
    }
    if let Some(d) = seen {
        return Err(file.error_at(
            &v.name,
            0,
            format!(
                "variant `{}`: a study holds one sensitivity design and `{d}` has one already; split the study",
                v.name
            ),
        ));
    }
    *seen = Some(&v.name);
    Ok(())
}

/// The warning for a Sobol' design whose size is not a power of two.
fn sobol_warning(v: &Variant, sw: &Sweep) -> Option<String> {
    match sw {
        Sweep::Sobol { n, .. } if !n.is_power_of_two() => Some(format!(
            "variant `{}`: Sobol n = {n} is not a power of two; the Sobol' sequence balances its points only at powers of two (use {})",
            v.name,
            n.next_power_of_two()
        )),
        _ => None,
    }
}

/// A variant's points (one empty point when it is not swept) and whether
/// they are a sensitivity design's rows (then `design` records it).
fn variant_points(
    file: &StudyFile,
    v: &Variant,
    sample: Option<usize>,
    design: &mut Option<Design>,
) -> Result<(Vec<Point>, bool), StudyError> {
    Ok(match (&v.sweep, sample) {
        (None, _) => (vec![vec![]], false),
        (Some(sw), Some(per_sweep)) => (sampled_points(file, &v.name, sw, per_sweep)?, false),
        (Some(sw), None) if sw.is_design() => {
            let unit = design_rows(file, sw)?;
            let points = design_points(sw, &unit);
            *design = Some(Design {
                concept: v.name.clone(),
                sweep: sw.clone(),
                unit,
                variants: (0..points.len()).map(|k| design_name(&v.name, k)).collect(),
            });
            (points, true)
        }
        (Some(sw), None) => {
            let points = expand_sweep(file, sw)?;
            check_distinct(file, &v.name, &points)?;
            (points, false)
        }
    })
}

/// The name of a variant's `k`-th point: the variant's own name when it is
/// not swept, its design row, or its swept values (`name[leaf=value,…]`).
fn point_name(v: &Variant, k: usize, point: &Point, is_design: bool) -> String {
    if is_design {
        design_name(&v.name, k)
    } else if point.is_empty() {
        v.name.clone()
    } else {
        let args: Vec<String> = point
            .iter()
            .map(|(p, x)| format!("{}={}", p.leaf(), format::round_trip(*x)))
            .collect();
        format!("{}[{}]", v.name, args.join(","))
    }
}

/// No two expanded variants share a name (a sweep point's name may collide
/// with another variant's).
fn check_variant_names_unique(file: &StudyFile, variants: &[VariantInfo]) -> Result<(), StudyError> {
    let mut names = std::collections::HashSet::new();
    for v in variants {
        if !names.insert(v.name.as_str()) {
            return Err(file.error_at(
                &v.concept,
                0,
                format!(
                    "two variants are both named `{}` (a sweep point's name collides with another variant); rename one",
                    v.name
                ),
            ));
        }
    }
    Ok(())
}

/// Each reference is the baseline or an earlier variant of a single point.
fn check_references(file: &StudyFile) -> Result<(), StudyError> {
    let s = &file.study;
    for (i, v) in s.variants.iter().enumerate() {
        let Some(r) = &v.reference else { continue };
        let earlier = s.variants[..i].iter().find(|e| &e.name == r);
        let ok = r == BASELINE || earlier.is_some_and(|e| e.sweep.is_none());
        if !ok {
            let why = if r == &v.name {
                "a variant cannot be its own reference".to_string()
            } else if earlier.is_some() {
                format!("`{r}` is swept; a reference must be one configuration")
            } else {
                format!("no earlier variant is named `{r}`")
            };
            return Err(file.error_at(
                &v.name,
                0,
                format!(
                    "variant `{}`: reference `{r}`: {why}; name `baseline` or an earlier, unswept variant",
                    v.name
                ),
            ));
        }
    }
    Ok(())
}

/// The tightening guard: the file's choice, else time to target when the
/// baseline tightens a joint and energy per blow when it does not.
fn resolve_tightening_metric(file: &StudyFile, base: &Params) -> Result<TighteningMetric, StudyError> {
    let s = &file.study;
    let has_joint = base.joint.target_torque_nm.is_some();
    Ok(match s.tightening_metric {
        Some(TighteningMetric::TimeToTarget) if !has_joint => {
            return Err(file.error_at(
                "tightening_metric",
                0,
                format!(
                    "tightening_metric = TimeToTarget needs a joint load on the baseline (preset `hard-joint` or `soft-joint`, or Set(path: \"joint.target_torque_nm\", ...)); preset `{}` has none: use EnergyPerBlow or PeakTorque",
                    s.baseline.preset
                ),
            ))
        }
        Some(m) => m,
        None if has_joint => TighteningMetric::TimeToTarget,
        None => TighteningMetric::EnergyPerBlow,
    })
}

/// The run list: variant-major, hand-minor, each run resolved and
/// validated. A new dimension of the run matrix is one more loop here.
fn run_matrix(
    file: &StudyFile,
    base: &Params,
    expanded: &Expanded,
    hands: &[Option<Hand>],
    hand_names: &[String],
    trials: &[trials::Trial],
) -> Result<Vec<RunSpec>, StudyError> {
    let mut runs = Vec::new();
    let population = Population {
        models: hands,
        names: hand_names,
        trials,
    };
    for (v, transforms) in expanded.variants.iter().zip(&expanded.transforms) {
        runs.extend(variant_runs(file, base, v, transforms, &population, "")?);
    }
    for (k, r) in runs.iter_mut().enumerate() {
        r.index = k;
    }
    Ok(runs)
}

/// A hand population of the run matrix: the hand models (`None`: the
/// preset's grip), their names and, for a type test, each one's run.
struct Population<'a> {
    models: &'a [Option<Hand>],
    names: &'a [String],
    /// Parallel to `models`, or empty.
    trials: &'a [trials::Trial],
}

/// One variant's runs with every hand of a form (indices from 0).
fn variant_runs(
    file: &StudyFile,
    base: &Params,
    v: &VariantInfo,
    transforms: &[Transform],
    population: &Population,
    form: &str,
) -> Result<Vec<RunSpec>, StudyError> {
    population
        .models
        .iter()
        .zip(population.names)
        .enumerate()
        .map(|(k, (hand, hand_name))| {
            let params = resolve_run(
                file,
                base,
                v,
                transforms,
                hand.as_ref(),
                population.trials.get(k),
                hand_name,
            )?;
            Ok(RunSpec {
                index: k,
                variant: v.name.clone(),
                concept: v.concept.clone(),
                hand: hand_name.clone(),
                form: form.to_string(),
                swept: v.swept.clone(),
                params,
                paths: file.study.paths.decomposes(&v.name),
            })
        })
        .collect()
}

/// The study's refusals and ranges of `type_test`, before anything runs.
fn check_type_test(file: &StudyFile) -> Result<(), StudyError> {
    let s = &file.study;
    let Some(tt) = &s.type_test else {
        return Ok(());
    };
    if let Some((field, value, fix)) = tt.check() {
        return Err(file.error_at(field, 0, format!("type_test.{field} = {value}: {fix}")));
    }
    if s.calibration.is_some() {
        return Err(file.error_at(
            "type_test",
            0,
            "a type test declares what a tool emits with given hands; a calibration fits the hands: run them as two studies"
                .into(),
        ));
    }
    if let Some(v) = s
        .variants
        .iter()
        .find(|v| v.sweep.as_ref().is_some_and(Sweep::is_design))
    {
        return Err(file.error_at(
            &v.name,
            0,
            format!(
                "variant `{}`: a sensitivity design and a type test do not go together; remove one",
                v.name
            ),
        ));
    }
    if !s.measurements.is_empty() {
        return Err(file.error_at(
            "measurements",
            0,
            "with `type_test`, measured operators are declared, not compared run by run: move them into `type_test.measured`"
                .into(),
        ));
    }
    if let Some(m) = tt
        .measured
        .iter()
        .find(|m| m.x_g.is_none() || m.y_g.is_none() || m.z_g.is_none())
    {
        return Err(file.error_at(
            &m.name,
            0,
            format!(
                "type_test.measured `{}`: a declaration needs a_hv, so give x_g, y_g and z_g",
                m.name
            ),
        ));
    }
    if let Some((i, m)) = tt
        .measured
        .iter()
        .enumerate()
        .find(|(i, m)| tt.measured[..*i].iter().any(|o| o.name == m.name))
    {
        return Err(file.error_at(
            &m.name,
            0,
            format!(
                "type_test.measured names `{}` twice (entry {}); give each operator once",
                m.name,
                i + 1
            ),
        ));
    }
    if tt.measured.len() == 1 {
        return Err(file.error_at(
            "measured",
            0,
            "type_test.measured holds one operator: K needs at least two; add the others or leave it out".into(),
        ));
    }
    Ok(())
}

/// A type test that leaves hands of populations out (`left_out`: each
/// such population and its size) says which it runs.
fn type_test_warning(file: &StudyFile, left_out: &[String]) -> Option<String> {
    let tt = file.study.type_test.as_ref()?;
    (!left_out.is_empty()).then(|| {
        format!(
            "type_test: the test runs the first {} hands of each population and leaves the others out (populations: {}); raise `operators` to run more",
            tt.operators,
            left_out.join(", ")
        )
    })
}

/// A hand population as a type test runs it.
struct TestPopulation {
    models: Vec<Option<Hand>>,
    names: Vec<String>,
    trials: Vec<trials::Trial>,
    /// The population and its size, when the test leaves hands of it out.
    left_out: Option<String>,
}

/// With a type test, the population becomes its first `operators` hands,
/// each `runs` times (the trials); without, it stays as it is. `whose`
/// names the population in the error of one too small.
fn type_test_population(
    file: &StudyFile,
    models: Vec<Option<Hand>>,
    names: Vec<String>,
    whose: &str,
) -> Result<TestPopulation, StudyError> {
    let Some(tt) = &file.study.type_test else {
        return Ok(TestPopulation {
            models,
            names,
            trials: vec![],
            left_out: None,
        });
    };
    if models.len() < tt.operators {
        return Err(file.error_at(
            "operators",
            0,
            format!(
                "type_test.operators = {}, but {whose} hand population holds {} hands: lower `operators` or add hands",
                tt.operators,
                models.len()
            ),
        ));
    }
    let trials = trials::trials(tt, &names[..tt.operators]);
    let left_out = (models.len() > tt.operators).then(|| format!("{whose} {}", models.len()));
    Ok(TestPopulation {
        models: trials
            .iter()
            .map(|t| models[names.iter().position(|n| *n == t.operator).unwrap_or(0)].clone())
            .collect(),
        names: trials.iter().map(|t| t.name.clone()).collect(),
        trials,
        left_out,
    })
}

/// The run matrix of a study with `forms`: form × variant × the form's
/// hands. A variant whose transforms do not apply in a form (or whose
/// reference does not) is not defined there and is said so; one defined in
/// no form, or a baseline a form cannot run, is an error.
fn forms_matrix(
    file: &StudyFile,
    expanded: &Expanded,
    forms: &[(FormInfo, Params)],
) -> Result<(Vec<RunSpec>, Vec<Undefined>), StudyError> {
    let mut runs: Vec<RunSpec> = Vec::new();
    let mut undefined: Vec<Undefined> = Vec::new();
    let mut first_error: Vec<Option<StudyError>> = (0..expanded.variants.len()).map(|_| None).collect();
    for (form, base) in forms {
        for (i, (v, transforms)) in expanded.variants.iter().zip(&expanded.transforms).enumerate() {
            let reference_missing = v.name != BASELINE
                && undefined
                    .iter()
                    .any(|u| u.form == form.name && u.variant == v.reference);
            if reference_missing {
                undefined.push(Undefined {
                    variant: v.name.clone(),
                    form: form.name.clone(),
                    reason: format!("its reference `{}` is not defined in this form", v.reference),
                });
                continue;
            }
            // refused by the form's model itself (no hand needed to see it); a refusal
            // that only some hand causes is the study's error, located by `variant_runs`
            if let Some(reason) = form_refuses(base, transforms, None) {
                if v.name == BASELINE {
                    return Err(file.error_at(
                        &form.name,
                        0,
                        format!("form `{}`: the baseline cannot run: {reason}", form.name),
                    ));
                }
                first_error[i].get_or_insert_with(|| {
                    file.error_at(
                        &v.concept,
                        0,
                        format!(
                            "variant `{}` is defined in no form; in `{}`: {reason}",
                            v.name, form.name
                        ),
                    )
                });
                undefined.push(Undefined {
                    variant: v.name.clone(),
                    form: form.name.clone(),
                    reason,
                });
                continue;
            }
            let population = Population {
                models: &form.hand_models,
                names: &form.hands,
                trials: &form.trials,
            };
            match variant_runs(file, base, v, transforms, &population, &form.name) {
                Ok(rs) => runs.extend(rs),
                Err(e) if v.name == BASELINE => {
                    return Err(file.error_at(
                        &form.name,
                        0,
                        format!("form `{}`: the baseline cannot run: {e}", form.name),
                    ))
                }
                // the form takes the variant, one of its hands does not: the study's error
                Err(e) => return Err(e),
            }
        }
    }
    for (v, e) in expanded.variants.iter().zip(first_error) {
        if let (Some(e), false) = (e, runs.iter().any(|r| r.variant == v.name)) {
            return Err(e);
        }
    }
    for (k, r) in runs.iter_mut().enumerate() {
        r.index = k;
    }
    Ok((runs, undefined))
}

/// Why a form's parameters do not take a variant's transforms (with `hand`,
/// or with the preset's grip) — the model's own refusal —, or `None`.
fn form_refuses(base: &Params, transforms: &[Transform], hand: Option<&Hand>) -> Option<String> {
    let mut p = base.clone();
    if let Some(h) = hand {
        h.apply(&mut p);
    }
    for t in transforms {
        if let Err(e) = t.apply(&mut p) {
            return Some(e.to_string());
        }
    }
    crate::model::Model::new(&p).err().map(|e| e.to_string())
}

/// Every measured operator's hand runs in at least one form.
fn check_measured_hands(file: &StudyFile, forms: &[(FormInfo, Params)]) -> Result<(), StudyError> {
    if forms.is_empty() {
        return Ok(());
    }
    for m in &file.study.measurements {
        let hand = m.hand.as_deref().unwrap_or(&m.name);
        if !forms.iter().any(|(f, _)| f.hands.iter().any(|h| h == hand)) {
            return Err(file.error_at(
                hand,
                0,
                format!(
                    "measurement `{}` is of hand `{hand}`, which no form runs ({}); name one of the forms' hands \
                     (`hand: Some(\"…\")`) or add the hand to a form",
                    m.name,
                    forms
                        .iter()
                        .map(|(f, _)| format!("{}: {}", f.name, f.hands.join(", ")))
                        .collect::<Vec<_>>()
                        .join("; ")
                ),
            ));
        }
    }
    Ok(())
}

/// A study with `forms` gives every answer per form: the forms are a
/// dimension of the run matrix, not variants, and a calibration or a
/// sensitivity design runs in one form.
fn check_forms_use(file: &StudyFile) -> Result<(), StudyError> {
    let s = &file.study;
    if s.forms.is_empty() {
        return Ok(());
    }
    if s.calibration.is_some() {
        return Err(file.error_at(
            "forms",
            0,
            "a calibration fits the hands of one form: remove `forms` and give the form as baseline overrides \
             (one calibration study per form)"
                .into(),
        ));
    }
    for v in &s.variants {
        if v.sweep.as_ref().is_some_and(Sweep::is_design) {
            return Err(file.error_at(
                &v.name,
                0,
                format!(
                    "variant `{}`: a sensitivity design runs in one form; remove `forms` or the design \
                     (give the form as baseline overrides)",
                    v.name
                ),
            ));
        }
        if v.transforms.iter().any(|t| matches!(t, Transform::Mechanism(_))) {
            return Err(file.error_at(
                &v.name,
                0,
                format!(
                    "variant `{}` changes the mechanism form, but this study lists `forms`: the form is a dimension \
                     of the run matrix, not a variant; move the change into a form's `overrides`",
                    v.name
                ),
            ));
        }
    }
    Ok(())
}

/// Each form of the study: its hands and its base parameters (the
/// baseline with the form's overrides); the populations a type test leaves
/// hands of out are added to `left_out`.
fn resolve_forms(
    file: &StudyFile,
    base: &Params,
    left_out: &mut Vec<String>,
) -> Result<Vec<(FormInfo, Params)>, StudyError> {
    let mut out = vec![];
    for f in &file.study.forms {
        let mut p = base.clone();
        for t in &f.overrides {
            apply_located(file, t, &mut p)?;
        }
        let hand_models = match &f.hands {
            Some(h) if h.is_empty() => {
                return Err(file.error_at(
                    &f.name,
                    0,
                    format!(
                        "form `{}` has an empty hand population; list its hands or leave `hands` out for the study's",
                        f.name
                    ),
                ))
            }
            Some(h) => resolve_hands(file, h)?,
            None => resolve_hands(file, &file.study.hands)?,
        };
        let hands = hand_names(file, &hand_models)?;
        let t = type_test_population(file, hand_models, hands, &format!("form `{}`'s", f.name))?;
        left_out.extend(t.left_out);
        out.push((
            FormInfo {
                name: f.name.clone(),
                description: f.description.clone(),
                hands: t.names,
                hand_models: t.models,
                trials: t.trials,
            },
            p,
        ));
    }
    Ok(out)
}

/// One run's parameters: the baseline, the hand, the variant's transforms
/// and a type test's draw of the run; validated as the model will take
/// them, the error located at the field it names when the file sets it,
/// else at the variant.
fn resolve_run(
    file: &StudyFile,
    base: &Params,
    v: &VariantInfo,
    transforms: &[Transform],
    hand: Option<&Hand>,
    trial: Option<&trials::Trial>,
    hand_name: &str,
) -> Result<Params, StudyError> {
    let mut p = base.clone();
    if let Some(h) = hand {
        h.apply(&mut p);
    }
    for t in transforms {
        t.apply(&mut p)
            .map_err(|e| file.error_at(&v.concept, 0, e.to_string()))?;
    }
    if let Some(t) = trial {
        t.apply(&mut p);
    }
    crate::model::Model::new(&p).map(|_| ()).map_err(|e| {
        let field = match &e {
            crate::error::ParamError::Invalid { field, .. } => Some(field.clone()),
            _ => None,
        };
        let needle = field
            .filter(|f| file.source.contains(&format!("\"{f}\"")))
            .unwrap_or_else(|| {
                if v.concept == BASELINE {
                    file.study.baseline.preset.clone()
                } else {
                    v.concept.clone()
                }
            });
        file.error_at(&needle, 0, format!("variant `{}` with hand `{hand_name}`: {e}", v.name))
    })?;
    Ok(p)
}

/// The swept parameter paths of all variants, in first-seen order.
fn swept_paths(variants: &[VariantInfo]) -> Vec<ParamPath> {
    let mut swept_paths: Vec<ParamPath> = Vec::new();
    for v in variants {
        for (p, _) in &v.swept {
            if !swept_paths.contains(p) {
                swept_paths.push(p.clone());
            }
        }
    }
    swept_paths
}

/// Name of the `k`-th point of a sensitivity design (its row in run order).
fn design_name(concept: &str, k: usize) -> String {
    format!("{concept}#{k:05}")
}

fn apply_located(file: &StudyFile, t: &Transform, p: &mut Params) -> Result<(), StudyError> {
    t.apply(p).map_err(|e| {
        let needle = t
            .paths()
            .first()
            .map(|s| s.to_string())
            .unwrap_or_else(|| t.name().to_string());
        file.error_at(&needle, 0, e.to_string())
    })
}

fn resolve_hands(file: &StudyFile, population: &[HandRef]) -> Result<Vec<Option<Hand>>, StudyError> {
    let mut out = Vec::new();
    for h in population {
        match h {
            HandRef::Preset(name) => out.push(Some(Hand::Springs(
                presets::hand(name).map_err(|e| file.error_at(name, 0, e.to_string()))?,
            ))),
            // checked when read
            HandRef::Custom(hm) => out.push(Some(Hand::Springs(hm.clone()))),
            HandRef::Person(p) => out.push(Some(Hand::Person(p.clone()))),
            HandRef::People(people) => out.extend(people.draw().into_iter().map(|p| Some(Hand::Person(p)))),
            HandRef::File(rel) => {
                let path = file.dir().join(rel);
                let text = read_text_file(&path, "hands file").map_err(|e| {
                    file.error_at(rel, 0, format!("cannot read hand models from {}: {e}", path.display()))
                })?;
                let list = parse_hands_file(&text).map_err(|e| StudyError::At {
                    file: path.display().to_string(),
                    line: e.span.start.line,
                    col: e.span.start.col,
                    message: e.code.to_string(),
                })?;
                for h in &list {
                    h.validate().map_err(|e| {
                        let (line, col) = locate(&text, h.name(), 0).unwrap_or((1, 1));
                        StudyError::At {
                            file: path.display().to_string(),
                            line,
                            col,
                            message: e.to_string(),
                        }
                    })?;
                }
                out.extend(list.into_iter().map(Some));
            }
            HandRef::PresetGrip => out.push(None),
        }
    }
    Ok(out)
}

/// The operators of a hands file: a list of people (`Person(name: …,
/// grip_force_n: …, …)`) or of spring hands (`(name: …, x_hz: …, …)`); the
/// error of the reading that matches what the file holds.
pub fn parse_hands_file(text: &str) -> Result<Vec<Hand>, ron::error::SpannedError> {
    match ron::from_str::<Vec<presets::Person>>(text) {
        Ok(people) => Ok(people.into_iter().map(Hand::Person).collect()),
        Err(person_error) => match ron::from_str::<Vec<HandModel>>(text) {
            Ok(hands) => Ok(hands.into_iter().map(Hand::Springs).collect()),
            Err(_) if (text.contains("grip_force_n") || text.contains("Person")) && text.contains("_hz") => {
                Err(ron::error::SpannedError {
                    code: ron::Error::Message(
                        "a hands file holds spring hands (`HandModel`) or people (`Person`), not both: split it into two files"
                            .into(),
                    ),
                    span: person_error.span,
                })
            }
            Err(_) if text.contains("grip_force_n") || text.contains("Person") => Err(person_error),
            Err(spring_error) => Err(spring_error),
        },
    }
}

/// The `i`-th value of a one-dimensional sweep (`Values`, `Linear`, `Log`;
/// `None` for the others): linear and log spacing with exact end points.
fn value_at(sw: &Sweep, i: usize) -> Option<f64> {
    let spaced = |from: f64, to: f64, n: usize, map: fn(f64) -> f64, unmap: fn(f64) -> f64| match i {
        0 => from,
        i if i + 1 == n => to,
        i => {
            let (a, b) = (map(from), map(to));
            unmap(a + (b - a) * i as f64 / (n - 1) as f64)
        }
    };
    match sw {
        Sweep::Values { values, .. } => values.get(i).copied(),
        Sweep::Linear { from, to, steps, .. } => Some(spaced(*from, *to, *steps, |x| x, |x| x)),
        Sweep::Log { from, to, steps, .. } => Some(spaced(*from, *to, *steps, f64::ln, f64::exp)),
        _ => None,
    }
}

/// The path and every value of a one-dimensional sweep (`None` for the others).
fn axis_values(sw: &Sweep) -> Option<(&ParamPath, Vec<f64>)> {
    let (path, n) = match sw {
        Sweep::Values { path, values } => (path, values.len()),
        Sweep::Linear { path, steps, .. } | Sweep::Log { path, steps, .. } => (path, *steps),
        _ => return None,
    };
    Some((path, (0..n).filter_map(|i| value_at(sw, i)).collect()))
}

/// Points of a sweep: each a list of (path, value) assignments (its
/// settings checked by [`check_sweep`]).
fn expand_sweep(file: &StudyFile, sw: &Sweep) -> Result<Vec<Point>, StudyError> {
    if let Some((path, values)) = axis_values(sw) {
        return Ok(values.into_iter().map(|v| vec![(path.clone(), v)]).collect());
    }
    match sw {
        Sweep::Grid(axes) => {
            let mut points: Vec<Point> = vec![vec![]];
            for axis in axes {
                let axis_points = expand_sweep(file, axis)?;
                let mut next = Vec::with_capacity(points.len() * axis_points.len());
                for p in &points {
                    for q in &axis_points {
                        let mut r = p.clone();
                        r.extend(q.iter().cloned());
                        next.push(r);
                    }
                }
                points = next;
            }
            if axes.is_empty() {
                points.clear();
            }
            Ok(points)
        }
        Sweep::LatinHypercube { dims, samples, seed } if !dims.is_empty() => Ok(latin_hypercube(dims, *samples, *seed)),
        Sweep::Morris { .. } | Sweep::Sobol { .. } => Ok(design_points(sw, &design_rows(file, sw)?)),
        _ => Ok(vec![]),
    }
}

/// The `k`-th point of a sweep in expansion order without expanding it
/// (one-dimensional sweeps and grids of them; `None` for the others).
fn point_at(sw: &Sweep, k: u128) -> Option<Point> {
    match sw {
        Sweep::Grid(axes) => {
            // the last axis varies fastest
            let mut rest = k;
            let mut parts: Vec<Point> = Vec::with_capacity(axes.len());
            for axis in axes.iter().rev() {
                let n = sweep_points(axis).max(1);
                parts.push(point_at(axis, rest % n)?);
                rest /= n;
            }
            Some(parts.into_iter().rev().flatten().collect())
        }
        _ => {
            let (path, i) = (axis_values_path(sw)?, usize::try_from(k).ok()?);
            Some(vec![(path.clone(), value_at(sw, i)?)])
        }
    }
}

fn axis_values_path(sw: &Sweep) -> Option<&ParamPath> {
    match sw {
        Sweep::Values { path, .. } | Sweep::Linear { path, .. } | Sweep::Log { path, .. } => Some(path),
        _ => None,
    }
}

/// The swept dimensions of a sweep with their lowest and highest values.
fn swept_ranges(sw: &Sweep) -> Vec<(ParamPath, f64, f64)> {
    match sw {
        Sweep::Grid(axes) => axes.iter().flat_map(swept_ranges).collect(),
        Sweep::LatinHypercube { dims, .. } | Sweep::Morris { dims, .. } | Sweep::Sobol { dims, .. } => {
            dims.iter().map(|d| (d.path.clone(), d.low, d.high)).collect()
        }
        // the end points are exact (`value_at`): no axis needs expanding, however long
        Sweep::Linear { path, from, to, steps } | Sweep::Log { path, from, to, steps } => match steps {
            0 => vec![],
            1 => vec![(path.clone(), *from, *from)],
            _ => vec![(path.clone(), from.min(*to), from.max(*to))],
        },
        Sweep::Values { path, values } => {
            let low = values.iter().copied().fold(f64::INFINITY, f64::min);
            let high = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            vec![(path.clone(), low, high)]
        }
    }
}

/// The points `check` validates of a sweep too large to resolve run by run
/// ([`Scope::Sampled`]), at most `cap` of them (never fewer than two): the
/// all-low and all-high corners of its swept ranges, its other corners
/// (each dimension at its other end beyond [`MAX_CORNER_DIMS`]) and up to
/// [`SAMPLE_POINTS`] evenly spread points of a one-dimensional or grid
/// sweep, without repeats; the repeated values of each one-dimensional axis
/// are refused as the full expansion refuses them.
fn sampled_points(file: &StudyFile, variant: &str, sw: &Sweep, cap: usize) -> Result<Vec<Point>, StudyError> {
    check_axes_distinct(file, variant, sw)?;
    let ranges = swept_ranges(sw);
    let corner = |high: &dyn Fn(usize) -> bool| -> Point {
        ranges
            .iter()
            .enumerate()
            .map(|(i, (p, lo, hi))| (p.clone(), if high(i) { *hi } else { *lo }))
            .collect()
    };
    let d = ranges.len();
    let mut points = vec![corner(&|_| false), corner(&|_| true)];
    if d <= MAX_CORNER_DIMS {
        points.extend((1..(1usize << d) - 1).map(|mask| corner(&|i| mask >> i & 1 == 1)));
    } else {
        // each dimension alone at its other end, while that stays small
        for j in (0..d).filter(|_| d <= MAX_FLIPPED_DIMS) {
            points.push(corner(&|i| i == j));
            points.push(corner(&|i| i != j));
        }
    }
    let n = sweep_points(sw);
    let stride = (n.saturating_sub(1) / (SAMPLE_POINTS as u128 - 1)).max(1);
    let spread = (0..SAMPLE_POINTS as u128)
        .map(|j| (j * stride).min(n.saturating_sub(1)))
        .filter_map(|k| point_at(sw, k));
    points.extend(spread);
    let mut seen = std::collections::HashSet::new();
    points.retain(|p| seen.insert(point_key(p)));
    points.truncate(cap.max(2));
    Ok(points)
}

/// The values of a point, exactly (the paths are the same for every point of a sweep).
fn point_key(p: &Point) -> Vec<u64> {
    p.iter().map(|(_, x)| x.to_bits()).collect()
}

/// The first key that repeats an earlier one: (earlier index, index).
fn first_repeat<K: std::hash::Hash + Eq>(keys: impl IntoIterator<Item = K>) -> Option<(usize, usize)> {
    let mut seen: std::collections::HashMap<K, usize> = Default::default();
    keys.into_iter()
        .enumerate()
        .find_map(|(k, key)| seen.insert(key, k).map(|first| (first, k)))
}

/// The error for a sweep with the same point twice (0-based positions).
fn repeated_point(file: &StudyFile, variant: &str, point: &Point, (first, k): (usize, usize)) -> StudyError {
    let args: Vec<String> = point
        .iter()
        .map(|(p, x)| format!("{p} = {}", format::round_trip(*x)))
        .collect();
    file.error_at(
        variant,
        0,
        format!(
            "the sweep of variant `{variant}` has the point {} twice (points {} and {}); every point must be distinct",
            args.join(", "),
            first + 1,
            k + 1
        ),
    )
}

/// Refuses a sweep with the same point twice.
fn check_distinct(file: &StudyFile, variant: &str, points: &[Point]) -> Result<(), StudyError> {
    match first_repeat(points.iter().map(point_key)) {
        Some(at) => Err(repeated_point(file, variant, &points[at.1], at)),
        None => Ok(()),
    }
}

/// Refuses a one-dimensional sweep, or an axis of a grid, with a value
/// twice (a grid then has each of its points twice).
fn check_axes_distinct(file: &StudyFile, variant: &str, sw: &Sweep) -> Result<(), StudyError> {
    match sw {
        Sweep::Grid(axes) => axes.iter().try_for_each(|a| check_axes_distinct(file, variant, a)),
        _ => match axis_values(sw) {
            Some((path, values)) => match first_repeat(values.iter().map(|v| v.to_bits())) {
                Some(at) => Err(repeated_point(file, variant, &vec![(path.clone(), values[at.1])], at)),
                None => Ok(()),
            },
            None => Ok(()),
        },
    }
}

/// The checks of a sweep that need no expansion: a design's settings, its
/// dimensions named once, and at least one point.
fn check_sweep(file: &StudyFile, variant: &str, sw: &Sweep) -> Result<(), StudyError> {
    match sw {
        Sweep::Grid(axes) => axes.iter().try_for_each(|a| check_sweep(file, variant, a))?,
        Sweep::LatinHypercube { dims, .. } => check_dims(file, dims, "Latin hypercube")?,
        Sweep::Morris { .. } | Sweep::Sobol { .. } => check_design(file, sw)?,
        _ => {}
    }
    if sweep_points(sw) == 0 {
        return Err(file.error_at(variant, 0, format!("the sweep of variant `{variant}` is empty")));
    }
    Ok(())
}

/// The physical points of a design's unit-cube rows.
fn design_points(sw: &Sweep, rows: &[Vec<f64>]) -> Vec<Point> {
    let dims = sw.dims();
    rows.iter()
        .map(|u| dims.iter().zip(u).map(|(d, &x)| (d.path.clone(), d.at(x))).collect())
        .collect()
}

/// Refuses a dimension named twice (each dimension's range, low < high and
/// low > 0 in log space, was checked when read).
fn check_dims(file: &StudyFile, dims: &[LhsDim], what: &str) -> Result<(), StudyError> {
    for (i, d) in dims.iter().enumerate() {
        if dims[..i].iter().any(|e| e.path == d.path) {
            return Err(file.error_at(
                d.path.as_str(),
                0,
                format!("{what}: the dimension `{}` appears twice", d.path),
            ));
        }
    }
    Ok(())
}

/// Checks the settings of a Morris or Sobol design (nothing for other sweeps).
fn check_design(file: &StudyFile, sw: &Sweep) -> Result<(), StudyError> {
    use crate::sensitivity as sa;
    let err = |field: &str, msg: String| file.error_at(field, 0, msg);
    let what = match sw {
        Sweep::Morris { .. } => "Morris",
        Sweep::Sobol { .. } => "Sobol",
        _ => return Ok(()),
    };
    let dims = sw.dims();
    check_dims(file, dims, what)?;
    if dims.is_empty() {
        return Err(file.error_at(what, 0, format!("a {what} design needs at least one dimension")));
    }
    match sw {
        Sweep::Morris {
            trajectories, levels, ..
        } => {
            if *levels < 2 || levels % 2 == 1 {
                return Err(err(
                    "levels",
                    format!(
                        "Morris levels = {levels}: give an even number of grid levels (SALib warns that odd ones bias the design; 4 is usual)"
                    ),
                ));
            }
            if *trajectories < 2 {
                return Err(err(
                    "trajectories",
                    format!("Morris trajectories = {trajectories}: give at least 2 (10-50 is usual) so that σ and the interval exist"),
                ));
            }
        }
        Sweep::Sobol { n, .. } => {
            if *n < 2 || *n > sa::SOBOL_MAX_POINTS {
                return Err(err(
                    "Sobol",
                    format!(
                        "Sobol n = {n}: give a number of base points from 2 to {} (a power of two)",
                        sa::SOBOL_MAX_POINTS
                    ),
                ));
            }
            if 2 * dims.len() > sa::SOBOL_MAX_DIMS {
                return Err(err(
                    "Sobol",
                    format!(
                        "Sobol: {} dimensions need a {}-dimensional sequence; at most {} are available",
                        dims.len(),
                        2 * dims.len(),
                        sa::SOBOL_MAX_DIMS / 2
                    ),
                ));
            }
        }
        _ => {}
    }
    Ok(())
}

/// The unit-cube rows of a Morris or Sobol design, in run order, after
/// checking its settings; empty for other sweeps.
pub fn design_rows(file: &StudyFile, sw: &Sweep) -> Result<Vec<Vec<f64>>, StudyError> {
    use crate::sensitivity as sa;
    check_design(file, sw)?;
    Ok(match sw {
        Sweep::Morris {
            dims,
            trajectories,
            levels,
            seed,
            ..
        } => sa::morris_design(dims.len(), *trajectories, *levels, *seed),
        Sweep::Sobol {
            dims,
            n,
            second_order,
            seed,
            ..
        } => sa::saltelli_design(dims.len(), *n, *second_order, *seed),
        _ => vec![],
    })
}

/// A Latin hypercube: each dimension's range cut into `n` equal strata, one
/// sample per stratum at a random position, strata shuffled per dimension.
/// Deterministic for a given seed (ChaCha8).
pub fn latin_hypercube(dims: &[LhsDim], n: usize, seed: u64) -> Vec<Point> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut columns: Vec<Vec<f64>> = Vec::new();
    for d in dims {
        let mut strata: Vec<usize> = (0..n).collect();
        strata.shuffle(&mut rng);
        let col = strata
            .into_iter()
            .map(|k| d.at((k as f64 + rng.random::<f64>()) / n as f64))
            .collect();
        columns.push(col);
    }
    (0..n)
        .map(|i| dims.iter().zip(&columns).map(|(d, c)| (d.path.clone(), c[i])).collect())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::MechanismForm;

    fn parse(src: &str) -> Result<Plan, StudyError> {
        plan(parse_study(Path::new("t.ron"), src.to_string())?)
    }

    const BASE: &str = r#"Study(title: "t", baseline: Baseline(preset: "fixed-anvil"), duration_s: 0.02, window_s: 0.01, hands: [Preset("sample-1"), Preset("sample-2")],"#;

    #[test]
    fn expands_variants_times_hands() {
        let p = parse(&format!(
            r#"{BASE} variants: [
                Variant(name: "no-z", transforms: [RemoveAxialImpact]),
                Variant(name: "iso", transforms: [Mechanism(Consistent)], sweep: Some(Values(path: "mitigation.isolator_hz", values: [20, 40]))),
                Variant(name: "grid", sweep: Some(Grid([Linear(path: "control.kp_wcg", from: 0, to: 1, steps: 3), Log(path: "grip.roll_hz", from: 10, to: 1000, steps: 3)]))),
            ])"#
        ))
        .unwrap();
        assert_eq!(p.variants.len(), 1 + 1 + 2 + 9);
        assert_eq!(p.runs.len(), p.variants.len() * 2);
        assert!(
            p.runs.iter().enumerate().all(|(k, r)| r.index == k),
            "indices are the run order"
        );
        assert_eq!(p.variants[2].name, "iso[isolator_hz=20]");
        assert_eq!(p.runs[2].params.mitigation.axial_transmission, 0.0);
        assert_eq!(p.runs[4].params.mitigation.isolator_hz, 20.0);
        let g = &p.variants[4 + 4].swept;
        assert_eq!(g[0], (ParamPath::new("control.kp_wcg").unwrap(), 0.5));
        assert!((g[1].1 - 100.0).abs() < 1e-9);
        assert_eq!(p.swept_paths.len(), 3);
        // hands are applied, baseline duration overrides the preset
        assert_eq!(p.runs[1].params.grip.x_hz, 2.0);
        assert_eq!(p.runs[0].params.integration.duration_s, 0.02);
    }

    #[test]
    fn latin_hypercube_is_stratified_and_reproducible() {
        let dims = vec![
            LhsDim {
                path: ParamPath::new("grip.x_hz").unwrap(),
                low: 0.0,
                high: 1.0,
                log: false,
            },
            LhsDim {
                path: ParamPath::new("grip.y_hz").unwrap(),
                low: 1.0,
                high: 100.0,
                log: true,
            },
        ];
        let a = latin_hypercube(&dims, 10, 7);
        assert_eq!(a, latin_hypercube(&dims, 10, 7));
        assert_ne!(a, latin_hypercube(&dims, 10, 8));
        let mut strata: Vec<usize> = a.iter().map(|p| (p[0].1 * 10.0) as usize).collect();
        strata.sort();
        assert_eq!(strata, (0..10).collect::<Vec<_>>());
        let mut log_strata: Vec<usize> = a.iter().map(|p| (p[1].1.log10() / 2.0 * 10.0) as usize).collect();
        log_strata.sort();
        assert_eq!(log_strata, (0..10).collect::<Vec<_>>());
    }

    #[test]
    fn check_counts_large_sweeps_and_samples_their_runs() {
        let src = format!(
            r#"{BASE} variants: [
                Variant(name: "lhs", sweep: Some(LatinHypercube(dims: [LhsDim(path: "grip.z_hz", low: 60, high: 130), LhsDim(path: "tip.hz", low: 50, high: 150)], samples: 100000, seed: 1))),
                Variant(name: "grid", sweep: Some(Grid([Values(path: "tip.hz", values: [50, 60]), Linear(path: "grip.z_hz", from: 60, to: 130, steps: 40000)]))),
            ])"#
        );
        let c = check(parse_study(Path::new("t.ron"), src).unwrap()).unwrap();
        assert_eq!(c.variants, 1 + 100_000 + 80_000);
        assert_eq!(c.runs, 2 * c.variants);
        let Scope::Sampled { runs } = c.scope else {
            panic!("not sampled")
        };
        assert_eq!(runs, c.plan.runs.len());
        assert!(runs < 200, "{runs} runs resolved");
        // the corners and the grid's ends are among them
        let z: Vec<f64> = c.plan.runs.iter().map(|r| r.params.grip.z_hz).collect();
        assert!(z.contains(&60.0) && z.contains(&130.0), "{z:?}");
        let grid_points: Vec<&Point> = c
            .plan
            .variants
            .iter()
            .filter(|v| v.concept == "grid")
            .map(|v| &v.swept)
            .collect();
        assert!(
            grid_points.iter().any(|p| p[0].1 == 60.0 && p[1].1 == 130.0),
            "{grid_points:?}"
        );
        // a small study is checked run by run, as `run` plans it
        let small = format!(
            r#"{BASE} variants: [Variant(name: "a", sweep: Some(Values(path: "grip.z_hz", values: [50, 60])))])"#
        );
        let c = check(parse_study(Path::new("t.ron"), small.clone()).unwrap()).unwrap();
        assert_eq!(c.scope, Scope::Every);
        assert_eq!(c.plan.runs, parse(&small).unwrap().runs);
    }

    #[test]
    fn grid_points_are_indexed_in_expansion_order() {
        let src = format!(
            r#"{BASE} variants: [Variant(name: "g", sweep: Some(Grid([Values(path: "tip.hz", values: [50, 60, 70]), Log(path: "grip.z_hz", from: 10, to: 1000, steps: 4)])))])"#
        );
        let file = parse_study(Path::new("t.ron"), src).unwrap();
        let sw = file.study.variants[0].sweep.clone().unwrap();
        let all = expand_sweep(&file, &sw).unwrap();
        for (k, p) in all.iter().enumerate() {
            assert_eq!(point_at(&sw, k as u128).as_ref(), Some(p), "point {k}");
        }
    }

    #[test]
    fn the_estimate_costs_each_variant_by_its_form() {
        let p = parse(&format!(
            r#"{BASE} variants: [Variant(name: "c", transforms: [Mechanism(Consistent)]), Variant(name: "z", transforms: [RemoveAxialImpact])])"#
        ))
        .unwrap();
        let steps = p.runs[0].params.steps() as f64;
        // each by its form, in the batches the executor forms on this CPU:
        // the baseline's and `z`'s four runs share one structure, `c`'s two another
        let (published, extended) = (&p.runs[0].params, &p.runs[2].params);
        assert!(!published.uses_extended_model() && extended.uses_extended_model());
        assert_eq!(budget::structure_of(published), budget::structure_of(&p.runs[4].params));
        let batch = |runs: usize, q: &Params| {
            let lanes = budget::lanes_for(runs, crate::model::lane_width());
            lanes as f64 / budget::lane_speedup(lanes, q.uses_extended_model()) * budget::scalar_ns_per_step(q)
        };
        let expected = steps * (batch(4, published) + batch(2, extended)) * 1e-9;
        assert!(budget::scalar_ns_per_step(extended) / budget::scalar_ns_per_step(published) > 1.0);
        assert!(
            (p.estimate.cpu_s - expected).abs() < 1e-12 * expected,
            "{} vs {expected}",
            p.estimate.cpu_s
        );
    }

    #[test]
    fn bad_inputs_are_located() {
        let e = parse(&format!(
            r#"{BASE} variants: [Variant(name: "a", transforms: [Set(path: "grip.zhz", value: 1)])])"#
        ))
        .unwrap_err()
        .to_string();
        assert!(e.contains("t.ron:1:") && e.contains("grip.z_hz"), "{e}");
        let e = parse(&format!(
            "{BASE}\n variants: [Variant(name: \"a\"),\n Variant(name: \"a\")])"
        ))
        .unwrap_err()
        .to_string();
        assert!(e.contains("t.ron:3:") && e.contains("duplicate"), "{e}");
        let e = parse(&format!(
            r#"{BASE} variants: [Variant(name: "a", sweep: Some(Values(path: "grip.z_hz", values: [])))])"#
        ))
        .unwrap_err()
        .to_string();
        assert!(e.contains("empty"), "{e}");
        let e = parse(&format!(
            r#"{BASE} variants: [Variant(name: "a", transforms: [Explode])])"#
        ))
        .unwrap_err()
        .to_string();
        assert!(e.contains("Explode") && e.contains("RemoveAxialImpact"), "{e}");
        let e = parse(&format!(r#"{BASE} colour: "red")"#)).unwrap_err().to_string();
        assert!(e.contains("colour"), "{e}");
        let e = parse(&format!(
            r#"{BASE} variants: [Variant(name: "a", transforms: [Set(path: "hammer.mass_kg", value: -1)])])"#
        ))
        .unwrap_err()
        .to_string();
        assert!(e.contains("hammer.mass_kg") && e.contains("-1"), "{e}");
    }

    const FORMS: &str = r#"forms: [
        Form(name: "pub", overrides: [Mechanism(Published)]),
        Form(name: "cons", overrides: [Mechanism(Consistent)], hands: Some([Preset("sample-3")])),
        Form(name: "float", overrides: [Mechanism(FloatingAnvil)]),
    ],"#;

    #[test]
    fn forms_multiply_the_run_matrix_with_their_own_hands() {
        let p = parse(&format!(
            r#"{BASE} {FORMS} variants: [
                Variant(name: "cut", transforms: [RemoveAxialImpact]),
                Variant(name: "iso", transforms: [AxialIsolator(hz: 30, zeta: 0.2)]),
                Variant(name: "soft", transforms: [Scale(path: "grip.z_hz", factor: 0.5)]),
            ])"#
        ))
        .unwrap();
        assert_eq!(p.forms.len(), 3);
        assert_eq!(p.forms[1].hands, ["sample-3"]);
        let count = |form: &str| p.runs.iter().filter(|r| r.form == form).count();
        // pub: baseline, cut, soft (iso needs the consistent carrier) × 2 hands
        assert_eq!(count("pub"), 3 * 2);
        // cons: all four × its one hand
        assert_eq!(count("cons"), 4);
        // float: baseline, iso, soft (the ideal cut is refused) × 2 hands
        assert_eq!(count("float"), 3 * 2);
        let undefined: Vec<(&str, &str)> = p
            .undefined
            .iter()
            .map(|u| (u.variant.as_str(), u.form.as_str()))
            .collect();
        assert_eq!(undefined, [("iso", "pub"), ("cut", "float")]);
        // the form's overrides reach every run, after the baseline and before the hand
        for r in &p.runs {
            let want = match r.form.as_str() {
                "pub" => MechanismForm::Published,
                "cons" => MechanismForm::Consistent,
                _ => MechanismForm::FloatingAnvil,
            };
            assert_eq!(r.params.mechanism.form, want, "{}", r.variant);
        }
        // indices are the run order
        assert!(p.runs.iter().enumerate().all(|(k, r)| r.index == k));
        // a form's part keeps its runs and the variants defined there
        let part = p.for_form(&p.forms[2]);
        assert_eq!(part.runs.len(), 6);
        assert_eq!(
            part.variants.iter().map(|v| v.name.as_str()).collect::<Vec<_>>(),
            ["baseline", "iso", "soft"]
        );
    }

    #[test]
    fn forms_refuse_what_would_make_the_form_a_variant() {
        let err = |src: String| {
            parse(&src)
                .err()
                .unwrap_or_else(|| panic!("accepted: {src}"))
                .to_string()
        };
        // a variant that changes the mechanism
        let e = err(format!(
            r#"{BASE} {FORMS} variants: [Variant(name: "m", transforms: [Mechanism(Consistent)])])"#
        ));
        assert!(
            e.contains("variant `m` changes the mechanism form") && e.contains("overrides"),
            "{e}"
        );
        // a variant no form can run
        let e = err(format!(
            r#"{BASE} forms: [Form(name: "a"), Form(name: "b")], variants: [Variant(name: "iso", transforms: [AxialIsolator(hz: 30, zeta: 0.2)])])"#
        ));
        assert!(e.contains("defined in no form") && e.contains("isolator_hz"), "{e}");
        // duplicate and malformed names
        let e = err(format!(r#"{BASE} forms: [Form(name: "a"), Form(name: "a")])"#));
        assert!(e.contains("duplicate form name `a`"), "{e}");
        let e = err(format!(r#"{BASE} forms: [Form(name: "a b")])"#));
        assert!(e.contains("form name \"a b\""), "{e}");
        // a calibration fits one form
        let e = err(format!(
            r#"{BASE} forms: [Form(name: "a")], measurements: [Measurement(name: "sample-1", x_g: Some(0.5), y_g: Some(0.4), z_g: Some(0.8))], calibration: Some(Calibration())"#
        ) + ")");
        assert!(e.contains("a calibration fits the hands of one form"), "{e}");
        // a form whose overrides break the baseline is located at the form
        let e = err(format!(
            r#"{BASE} forms: [Form(name: "bad", overrides: [Set(path: "mitigation.isolator_hz", value: 30)])])"#
        ));
        assert!(e.contains("form `bad`: the baseline cannot run"), "{e}");
        // a form without hands
        let e = err(format!(r#"{BASE} forms: [Form(name: "empty", hands: Some([]))])"#));
        assert!(e.contains("form `empty` has an empty hand population"), "{e}");
        // a form named like the baseline
        let e = err(format!(r#"{BASE} forms: [Form(name: "baseline")])"#));
        assert!(e.contains("form name `baseline`"), "{e}");
        // a measured operator whose hand no form runs
        let e = err(format!(
            r#"{BASE} forms: [Form(name: "a")], measurements: [Measurement(name: "op", hand: Some("sample-4"), x_g: Some(0.5), y_g: Some(0.4), z_g: Some(0.8))])"#
        ));
        assert!(e.contains("hand `sample-4`, which no form runs"), "{e}");
        // a refusal one hand causes is the study's error, not a form without the hardware
        let e = err(format!(
            r#"{BASE} forms: [Form(name: "a"), Form(name: "b", hands: Some([Custom(HandModel(name: "stiff", x_hz: 10, y_hz: 30, z_hz: 200))]))],
               variants: [Variant(name: "stiff-grip", transforms: [Scale(path: "grip.z_hz", factor: 250)])])"#
        ));
        assert!(e.contains("stiff-grip") && e.contains("integration.dt_s"), "{e}");
    }
}
