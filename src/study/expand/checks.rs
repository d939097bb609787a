//! The checks of a study that need no expansion, made before any run: the
//! run length and error levels, a type test's refusals, what a study with
//! forms may hold and whose hands its measurements are, the references; the
//! expanded variants' names unique; and the tightening guard resolved.

use crate::params::Params;
use crate::study::expand::read::StudyFile;
use crate::study::expand::run_list::{FormInfo, StudyKind, VariantInfo};
use crate::study::expand::spec::{HandRef, Sweep, TighteningMetric, Transform, TypeTest, BASELINE};
use crate::study::StudyError;

/// The error levels are 2 or 3 and the analysis window fits in the run.
pub(super) fn check_run_length(file: &StudyFile) -> Result<(), StudyError> {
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
    if let Some(r) = &s.replicas {
        check_replicas(file, r)?;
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

/// Replicas give an uncertainty (two at least) from negligible nudges (a
/// relative size in (0, 1e-4]), and replace the step-halving estimate.
fn check_replicas(file: &StudyFile, r: &crate::study::expand::spec::Replicas) -> Result<(), StudyError> {
    if r.count < 2 {
        return Err(file.error_at(
            "replicas",
            0,
            format!(
                "replicas.count = {}: an uncertainty needs the scatter of at least 2 replicas; give 3 or more (or drop `replicas` for no uncertainty)",
                r.count
            ),
        ));
    }
    if r.count > crate::uncertainty::MAX_REPLICAS {
        return Err(file.error_at(
            "replicas",
            0,
            format!(
                "replicas.count = {}: at most {} replicas per configuration; give fewer (3 to 10 decide most changes)",
                r.count,
                crate::uncertainty::MAX_REPLICAS
            ),
        ));
    }
    if !(1..=r.count).contains(&r.bias_replicas) {
        return Err(file.error_at(
            "bias_replicas",
            0,
            format!(
                "replicas.bias_replicas = {}: the step-bias check reruns 1 to count = {} of the replicas; give 1",
                r.bias_replicas, r.count
            ),
        ));
    }
    if !(r.nudge > 0.0 && r.nudge <= crate::uncertainty::MAX_NUDGE) {
        return Err(file.error_at(
            "nudge",
            0,
            format!(
                "replicas.nudge = {:e}: a replica's nudge must be physically negligible, a relative size in (0, {:e}]; give 1e-7",
                r.nudge,
                crate::uncertainty::MAX_NUDGE
            ),
        ));
    }
    for (field, set) in [
        ("calibration", file.study.calibration.is_some()),
        ("type_test", file.study.type_test.is_some()),
    ] {
        if set {
            return Err(file.error_at(
                field,
                0,
                format!(
                    "replicas with `{field}`: a {} takes each run as one sample (replica means would hide the run-to-run scatter it measures); drop `replicas`",
                    if field == "type_test" { "type test's declaration" } else { "calibration's search" }
                ),
            ));
        }
    }
    if file.study.error_estimate {
        return Err(file.error_at(
            "error_estimate",
            0,
            "error_estimate: true and replicas both estimate the numerical error; keep `replicas` (the step-halving estimate reads chaotic scatter as a step error) and drop `error_estimate`".into(),
        ));
    }
    Ok(())
}

/// No two expanded variants share a name (a sweep point's name may collide
/// with another variant's).
pub(super) fn check_variant_names_unique(file: &StudyFile, variants: &[VariantInfo]) -> Result<(), StudyError> {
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
pub(super) fn check_references(file: &StudyFile) -> Result<(), StudyError> {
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
pub(super) fn resolve_tightening_metric(file: &StudyFile, base: &Params) -> Result<TighteningMetric, StudyError> {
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

/// The study's refusals and ranges of `type_test`, before anything runs.
/// (A type test with a calibration is refused where the study's kind is decided.)
pub(super) fn check_type_test(file: &StudyFile, tt: &TypeTest) -> Result<(), StudyError> {
    let s = &file.study;
    if let Some((field, value, fix)) = tt.check() {
        return Err(file.error_at(field, 0, format!("type_test.{field} = {value}: {fix}")));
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

/// The measurements name each operator once (a calibration writes one
/// hand per name; a validation compares one value per operator).
pub(super) fn check_measurements_unique(file: &StudyFile) -> Result<(), StudyError> {
    let ms = &file.study.measurements;
    match ms
        .iter()
        .enumerate()
        .find(|(i, m)| ms[..*i].iter().any(|o| o.name == m.name))
    {
        Some((i, m)) => Err(file.error_at(
            &m.name,
            1,
            format!(
                "measurements names `{}` twice (entries {} and {}); give each operator once (another record of the \
                 same operator: another name, e.g. `{}-2`)",
                m.name,
                ms.iter().position(|o| o.name == m.name).unwrap_or(0) + 1,
                i + 1,
                m.name
            ),
        )),
        None => Ok(()),
    }
}

/// Every measured operator's hand runs in at least one form.
pub(super) fn check_measured_hands(file: &StudyFile, forms: &[(FormInfo, Params)]) -> Result<(), StudyError> {
    if forms.is_empty() {
        return Ok(());
    }
    // judged by prediction: every form's operators are drawn populations and
    // no measurement names a hand (none is fitted to a measured operator;
    // `report::prediction` compares the measurements with each form's band)
    let s = &file.study;
    let drawn = |hands: &Option<Vec<HandRef>>| {
        hands
            .as_ref()
            .unwrap_or(&s.hands)
            .iter()
            .all(|h| matches!(h, HandRef::People(_)))
    };
    if s.forms.iter().all(|f| drawn(&f.hands)) && s.measurements.iter().all(|m| m.hand.is_none()) {
        let names: Vec<&str> = s.measurements.iter().map(|m| m.name.as_str()).collect();
        if !forms
            .iter()
            .any(|(f, _)| f.hands.iter().any(|h| names.contains(&h.as_str())))
        {
            return Ok(());
        }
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
pub(super) fn check_forms_use(file: &StudyFile, kind: &StudyKind) -> Result<(), StudyError> {
    let s = &file.study;
    if s.forms.is_empty() {
        return Ok(());
    }
    if let StudyKind::Calibration(_) = kind {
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
