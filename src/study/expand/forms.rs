//! The model forms of a study with `forms`: each form resolved (the baseline
//! with the form's overrides, its hands, its type test's operators) and the
//! run matrix form × variant × the form's hands, with the variants a form
//! does not define and why.

use crate::error::ParamError;
use crate::params::Params;
use crate::presets::Hand;
use crate::study::expand::hands::{apply_located, hand_names, resolve_hands, type_test_population};
use crate::study::expand::matrix::{variant_runs, Population};
use crate::study::expand::read::StudyFile;
use crate::study::expand::run_list::{FormInfo, RunSpec, Undefined, UndefinedWhy};
use crate::study::expand::spec::{Transform, BASELINE};
use crate::study::expand::variants::Expanded;
use crate::study::StudyError;

/// Each form of the study: its hands and its base parameters (the
/// baseline with the form's overrides); the populations a type test leaves
/// hands of out are added to `left_out`.
pub(super) fn resolve_forms(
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
        let (population, population_models) = population_of(file, f, &t.names)?;
        out.push((
            FormInfo {
                name: f.name.clone(),
                description: f.description.clone(),
                hands: t.names,
                hand_models: t.models,
                trials: t.trials,
                population,
                population_models,
            },
            p,
        ));
    }
    Ok(out)
}

/// The people of form `f`'s `population`: names and models, refused when
/// the study has no measurements to judge them against, with a type test or
/// a calibration, or when a name is one of the form's operators'.
fn population_of(
    file: &StudyFile,
    f: &crate::study::expand::spec::Form,
    operators: &[String],
) -> Result<(Vec<String>, Vec<Option<Hand>>), StudyError> {
    let Some(people) = &f.population else {
        return Ok((vec![], vec![]));
    };
    let s = &file.study;
    let refuse = |why: String| Err(file.error_at(&f.name, 0, format!("form `{}`: population: {why}", f.name)));
    if s.measurements.is_empty() {
        return refuse(
            "a population judges the form against the study's measurements, and the study has none; add `measurements` or leave `population` out"
                .into(),
        );
    }
    if s.type_test.is_some() || s.calibration.is_some() {
        return refuse(
            "a population judges a ranking's forms; a type test or a calibration has its own operators; leave `population` out"
                .into(),
        );
    }
    // the test draws the operators' number of pseudo-operators from the people
    // and builds the band from the rest (crate::validation::prediction_p_value)
    let least = crate::validation::MIN_PREDICTION_PEOPLE + s.measurements.len();
    if people.count < least {
        return refuse(format!(
            "People.count = {}: the prediction needs at least {least} people ({} for the band and one per measured \
             operator for the test's own calibration); draw more",
            people.count,
            crate::validation::MIN_PREDICTION_PEOPLE
        ));
    }
    let drawn = people.draw();
    let names: Vec<String> = drawn.iter().map(|p| p.name.clone()).collect();
    if let Some(n) = names.iter().find(|n| operators.contains(n)) {
        return refuse(format!(
            "person `{n}` has the name of one of the form's operators; give the population its own `prefix`"
        ));
    }
    Ok((names, drawn.into_iter().map(|p| Some(Hand::Person(p))).collect()))
}

/// The run matrix of a study with `forms`: form × variant × the form's
/// hands. A variant whose transforms do not apply in a form (or whose
/// reference does not) is not defined there and is said so; one defined in
/// no form, or a baseline a form cannot run, is an error.
pub(super) fn forms_matrix(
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
                    reason: UndefinedWhy::Reference(v.reference.clone()),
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
                    reason: UndefinedWhy::Refused(reason),
                });
                continue;
            }
            let population = Population {
                models: &form.hand_models,
                names: &form.hands,
                trials: &form.trials,
            };
            match variant_runs(file, base, v, transforms, &population, &form.name) {
                Ok(rs) => {
                    runs.extend(rs);
                    if v.name == BASELINE {
                        runs.extend(population_runs(file, base, v, transforms, form)?);
                    }
                }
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

/// The baselines of the form's population (they judge the form by
/// prediction): no transfer paths, no step-bias check (the form's
/// operators' baselines check the step; a person's u_num is its replicas'
/// scatter).
fn population_runs(
    file: &StudyFile,
    base: &Params,
    v: &crate::study::expand::run_list::VariantInfo,
    transforms: &[Transform],
    form: &FormInfo,
) -> Result<Vec<RunSpec>, StudyError> {
    let population = Population {
        models: &form.population_models,
        names: &form.population,
        trials: &[],
    };
    let mut runs = variant_runs(file, base, v, transforms, &population, &form.name).map_err(|e| {
        file.error_at(
            &form.name,
            0,
            format!("form `{}`: its population's baseline cannot run: {e}", form.name),
        )
    })?;
    for r in &mut runs {
        r.paths = false;
        r.step_bias = false;
    }
    Ok(runs)
}

/// Why a form's parameters do not take a variant's transforms (with `hand`,
/// or with the preset's grip) — the model's own refusal —, or `None`.
fn form_refuses(base: &Params, transforms: &[Transform], hand: Option<&Hand>) -> Option<ParamError> {
    let mut p = base.clone();
    if let Some(h) = hand {
        h.apply(&mut p);
    }
    for t in transforms {
        if let Err(e) = t.apply(&mut p) {
            return Some(e);
        }
    }
    crate::model::Model::new(&p).err()
}

#[cfg(test)]
mod tests {
    use crate::params::MechanismForm;
    use crate::study::expand::tests::{parse, BASE};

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

    #[test]
    fn a_population_runs_the_baseline_only_and_is_not_among_the_operators() {
        let measured =
            r#"measurements: [Measurement(name: "sample-1", x_g: Some(0.5), y_g: Some(0.4), z_g: Some(0.6))],"#;
        let p = parse(&format!(
            r#"{BASE} {measured} forms: [
                Form(name: "a", overrides: [Mechanism(Consistent)], population: Some(People(count: 11, seed: 2))),
                Form(name: "b", overrides: [Mechanism(FloatingAnvil)]),
            ], paths: Baseline, replicas: Some(Replicas(count: 2)),
            variants: [Variant(name: "iso", transforms: [AxialIsolator(hz: 30, zeta: 0.2)])])"#
        ))
        .unwrap();
        let a = &p.forms[0];
        assert_eq!(a.population.len(), 11);
        assert_eq!(a.population[..3], ["person-1", "person-2", "person-3"]);
        assert_eq!(a.hands, ["sample-1", "sample-2"]);
        assert!(p.forms[1].population.is_empty());
        let people: Vec<_> = p.runs.iter().filter(|r| a.in_population(&r.hand)).collect();
        // eleven people × the baseline, in form a alone, without paths or a step-bias check
        assert_eq!(people.len(), 11);
        assert!(people
            .iter()
            .all(|r| r.variant == crate::study::expand::spec::BASELINE && r.form == "a" && !r.paths && !r.step_bias));
        assert!(people.iter().all(|r| r.params.operator.is_person()));
        // the form's own plan (its ranking) holds its operators' runs only: baseline and iso × 2
        let sub = p.for_form(a);
        assert_eq!(sub.runs.len(), 4);
        assert!(sub.runs.iter().all(|r| !a.in_population(&r.hand)));
        // indices stay the run order
        assert!(p.runs.iter().enumerate().all(|(k, r)| r.index == k));
    }

    #[test]
    fn a_population_is_refused_where_it_judges_nothing() {
        let e = |src: String| parse(&src).unwrap_err().to_string();
        // no measurements to judge the form against
        let msg = e(format!(
            r#"{BASE} forms: [Form(name: "a", population: Some(People(count: 3)))], variants: [])"#
        ));
        assert!(msg.contains("population") && msg.contains("measurements"), "{msg}");
        // its people named as an operator
        let msg = e(format!(
            r#"{BASE} measurements: [Measurement(name: "m", x_g: Some(0.5))], forms: [Form(name: "a",
               hands: Some([Person(Person(name: "person-1", grip_force_n: 80, push_force_n: 50, subject_factor: 1))]),
               population: Some(People(count: 11)))], variants: [])"#
        ));
        assert!(msg.contains("person-1") && msg.contains("prefix"), "{msg}");
        // a bad draw, checked when read
        let msg = e(format!(
            r#"{BASE} measurements: [Measurement(name: "m", x_g: Some(0.5))], forms: [Form(name: "a",
               population: Some(People(count: 0)))], variants: [])"#
        ));
        assert!(msg.contains("People.count"), "{msg}");
        // too few for the band and the test
        let msg = e(format!(
            r#"{BASE} measurements: [Measurement(name: "m", x_g: Some(0.5))], forms: [Form(name: "a",
               population: Some(People(count: 9)))], variants: [])"#
        ));
        assert!(msg.contains("People.count = 9") && msg.contains("at least 11"), "{msg}");
        assert!(!msg.contains("  "), "{msg}");
    }

    #[test]
    fn design_constraints_are_checked_before_anything_runs() {
        let e = |extra: &str| {
            parse(&format!(
                r#"{BASE} {extra} variants: [Variant(name: "iso", transforms: [AxialIsolator(hz: 30, zeta: 0.2)])])"#
            ))
            .map(|_| ())
            .unwrap_err()
            .to_string()
        };
        let msg = e("design_constraints: [BlowRateHz(30), BlowRateHz(20)],");
        assert!(
            msg.contains("design_constraints") && msg.contains("listed twice"),
            "{msg}"
        );
        let msg = e("design_constraints: [TighteningRatio(3)],");
        assert!(
            msg.contains("design_constraints") && msg.contains("out of range"),
            "{msg}"
        );
        let msg = e("design_constraints: [IsolatorTravelMm(-1)],");
        assert!(msg.contains("out of range"), "{msg}");
        let ok = parse(&format!(
            r#"{BASE} design_constraints: [TighteningRatio(0.8), BlowRateHz(30), IsolatorTravelMm(2.0)], variants: [])"#
        ))
        .unwrap();
        assert_eq!(ok.file.study.design_constraints.len(), 3);
    }
}
