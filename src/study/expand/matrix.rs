//! The run matrix: variant × hand (variant-major, hand-minor), each run's
//! parameters resolved (the baseline, the hand, the variant's transforms, a
//! type test's draw) and validated as the model will take them, the error
//! located in the file. A study with forms runs each form's part through
//! [`variant_runs`] too (`forms::forms_matrix`).

use crate::params::Params;
use crate::presets::Hand;
use crate::study::expand::read::StudyFile;
use crate::study::expand::run_list::{RunSpec, VariantInfo};
use crate::study::expand::spec::{Transform, BASELINE};
use crate::study::expand::trials;
use crate::study::expand::variants::Expanded;
use crate::study::StudyError;

/// The run list: variant-major, hand-minor, each run resolved and
/// validated. A new dimension of the run matrix is one more loop here.
pub(super) fn run_matrix(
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
pub(super) struct Population<'a> {
    pub(super) models: &'a [Option<Hand>],
    pub(super) names: &'a [String],
    /// Parallel to `models`, or empty.
    pub(super) trials: &'a [trials::Trial],
}

/// One variant's runs with every hand of a form (indices from 0).
pub(super) fn variant_runs(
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
                step_bias: step_bias_checked(file, &v.name),
            })
        })
        .collect()
}

/// Whether a variant's runs are checked for a step bias at dt/2
/// (`replicas.step_bias`: the baselines, or every configuration).
fn step_bias_checked(file: &StudyFile, variant: &str) -> bool {
    file.study
        .replicas
        .as_ref()
        .is_some_and(|r| r.checks_step_bias(variant))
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
