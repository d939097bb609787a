//! A form judged by prediction, not by fit: people drawn from the
//! population the literature states (`People`: grip and push uniform over
//! the forces the KIT chains were fitted over, the subject factor
//! log-normal with the spread between the KIT subjects), none fitted to a
//! measured operator — the form's `population` beside its operators, or its
//! operators themselves when they are such people — give, from the form's
//! baseline, per axis a predicted distribution of the Table 2 quantity (Wh
//! RMS, g): its median and central 90 %. A measured value counts as inside
//! when it lies within that band widened by 2·√(u_num² + u_D²)
//! ([`crate::validation::PredictionBand`]); an operator is outside when one
//! of its axes is. The form is rejected when more operators are outside
//! than chance explains ([`crate::validation::prediction_p_value`] below
//! [`crate::validation::REJECT_ALPHA`]), else supported. The per-operator
//! fit stays the second view, in [`super::forms`].

use crate::metrics::G;
use crate::study::analysis::calibrate::numerical_uncertainty;
use crate::study::analysis::measure::Measured;
use crate::study::expand::{Plan, BASELINE};
use crate::study::report::document::{Align, Block, Table, Text};
use crate::study::run::result::RunResult;
use crate::validation::{from_pct, prediction_p_value, PredictionBand, PREDICTION_TEST_DRAWS, REJECT_ALPHA};

/// A form's prediction over its population and the measured operators against it.
#[derive(Debug, Clone)]
pub struct FormPrediction {
    /// Per axis x, y, z; `None` with too few successful people.
    pub bands: [Option<PredictionBand>; 3],
    /// Per measured operator: its name, the measured Wh RMS per axis (g)
    /// and whether each lies inside the widened band.
    pub measured: Vec<(String, [f64; 3], [bool; 3])>,
    /// u_D, % of the measured value.
    pub u_d_pct: f64,
    /// The chance of as many operators outside or more if the form predicts
    /// the population ([`prediction_p_value`]); `None`: too few people.
    pub p: Option<f64>,
    /// The people whose baseline failed or gave no finite value.
    pub failed: usize,
}

impl FormPrediction {
    /// How many measured operators lie outside the band on some axis, of how many.
    pub fn operators_outside(&self) -> (usize, usize) {
        let out = self
            .measured
            .iter()
            .filter(|(_, _, inside)| inside.iter().any(|i| !*i))
            .count();
        (out, self.measured.len())
    }

    /// The chance that as many operators as are outside (or more) are so
    /// when the form predicts the population ([`prediction_p_value`]; NaN
    /// when not decided).
    pub fn p_value(&self) -> f64 {
        self.p.unwrap_or(f64::NAN)
    }

    /// The test's p as the report writes it: `p < 0.001`, or `p = 0.048 ±
    /// 0.002` with the Monte Carlo's own 95 % half-width.
    pub fn p_text(&self) -> String {
        let p = self.p_value();
        if p < 1e-3 {
            return "p < 0.001".into();
        }
        let half = 1.96 * (p * (1.0 - p) / PREDICTION_TEST_DRAWS as f64).sqrt();
        format!("p = {p:.3} ± {half:.3}")
    }

    /// Whether every axis has its band and the test its p (enough people ran).
    pub fn decided(&self) -> bool {
        self.bands.iter().all(Option::is_some) && self.p.is_some()
    }

    /// Supported: decided, and no more operators outside than chance
    /// explains at [`REJECT_ALPHA`].
    pub fn supports(&self) -> bool {
        self.decided() && self.p_value() >= REJECT_ALPHA
    }

    /// How many of the measured operators' axes lie inside, of how many.
    pub fn inside_count(&self) -> (usize, usize) {
        let inside = self
            .measured
            .iter()
            .flat_map(|(_, _, i)| i.iter())
            .filter(|i| **i)
            .count();
        (inside, 3 * self.measured.len())
    }

    /// The axes predicted off by more than u_D on average, `x +36 %`.
    pub fn off_axes(&self) -> Vec<String> {
        self.bias()
            .iter()
            .zip(["x", "y", "z"])
            .filter_map(|(b, axis)| {
                b.filter(|b| 100.0 * b.abs() > self.u_d_pct)
                    .map(|b| format!("{axis} {:+.0} %", 100.0 * b))
            })
            .collect()
    }

    /// Per axis, the population's median over the measured operators' mean,
    /// less one (positive: the form predicts more than was measured).
    pub fn bias(&self) -> [Option<f64>; 3] {
        std::array::from_fn(|k| {
            let b = self.bands[k]?;
            if self.measured.is_empty() {
                return None;
            }
            let mean = self.measured.iter().map(|(_, g, _)| g[k]).sum::<f64>() / self.measured.len() as f64;
            (mean > 0.0).then(|| b.median / mean - 1.0)
        })
    }
}

/// The prediction of a form by its `population`'s baselines, or, without
/// one, by its operators' when they are drawn people none of whom is named
/// after a measured operator; `None` otherwise (a form of fitted operators
/// or spring hands alone), or without measurements.
pub fn of(
    plan: &Plan,
    operators: &[RunResult],
    population: &[RunResult],
    measured: &[Measured],
) -> Option<FormPrediction> {
    let study = &plan.file.study;
    if study.measurements.is_empty() {
        return None;
    }
    let results = if population.is_empty() {
        let fitted = study
            .measurements
            .iter()
            .any(|m| plan.hands.contains(m.hand.as_ref().unwrap_or(&m.name)));
        let people = plan
            .runs
            .iter()
            .filter(|r| r.variant == BASELINE)
            .all(|r| r.params.operator.is_person());
        if fitted || !people {
            return None;
        }
        operators
    } else {
        population
    };
    // each person's Wh RMS per axis, g (a failed run or a non-finite value leaves the person out)
    let mut people: Vec<[f64; 3]> = vec![];
    let mut u_num: [Vec<f64>; 3] = Default::default();
    let baselines: Vec<&RunResult> = results.iter().filter(|r| r.variant == BASELINE).collect();
    for c in baselines.iter().filter_map(|r| r.computed()) {
        let wh = c.metrics.wh_rms.to_array().map(|v| v / G);
        if wh.iter().any(|v| !v.is_finite()) {
            continue;
        }
        people.push(wh);
        for k in 0..3 {
            if let Some(u) = numerical_uncertainty(c, k, wh[k]) {
                u_num[k].push(u);
            }
        }
    }
    let failed = baselines.len() - people.len();
    // one person's numerical uncertainty: the median over the people (0 when not estimated)
    let u: [f64; 3] = std::array::from_fn(|k| crate::validation::quantile(&mut u_num[k].clone(), 0.5).unwrap_or(0.0));
    let bands: [Option<PredictionBand>; 3] = std::array::from_fn(|k| {
        let values: Vec<f64> = people.iter().map(|p| p[k]).collect();
        PredictionBand::of(&values, u[k])
    });
    let measured: Vec<(String, [f64; 3], [bool; 3])> = study
        .measurements
        .iter()
        .zip(measured)
        .map(|(m, d)| {
            let inside = std::array::from_fn(|k| {
                bands[k].is_some_and(|b| b.admits(d.g[k], from_pct(d.g[k], study.measurement_uncertainty_pct)))
            });
            (m.name.clone(), d.g, inside)
        })
        .collect();
    let mut prediction = FormPrediction {
        bands,
        measured,
        u_d_pct: study.measurement_uncertainty_pct,
        p: None,
        failed,
    };
    let (outside, operators) = prediction.operators_outside();
    prediction.p = prediction_p_value(
        &people,
        u,
        study.measurement_uncertainty_pct,
        operators,
        outside,
        PREDICTION_TEST_DRAWS,
        1,
    );
    Some(prediction)
}

/// The table of the forms' predictions: per form and axis the median, the
/// central 90 %, the band widened by the uncertainties and the measured
/// operators inside it.
pub fn table(forms: &[(&str, &FormPrediction)]) -> Table {
    let mut t = Table::new(
        &[
            "form",
            "axis",
            "people",
            "median (g)",
            "90 % of people (g)",
            "measured values admitted (g)",
            "median vs measured mean",
            "measured inside",
        ],
        &Align::columns("llrrrrrl"),
    );
    for (form, p) in forms {
        for (k, axis) in ["x", "y", "z"].into_iter().enumerate() {
            let Some(b) = p.bands[k] else {
                t.row(vec![
                    form.to_string(),
                    axis.into(),
                    "—".into(),
                    "too few people ran".into(),
                    String::new(),
                    String::new(),
                    String::new(),
                    String::new(),
                ]);
                continue;
            };
            // the measured values admitted, each with its own u_D
            let (lo, hi) = b.admitted(p.u_d_pct);
            let inside: Vec<String> = p
                .measured
                .iter()
                .map(|(n, g, i)| format!("{n} {:.2}{}", g[k], if i[k] { "" } else { " (outside)" }))
                .collect();
            t.row(vec![
                form.to_string(),
                axis.into(),
                b.people.to_string(),
                format!("{:.3}", b.median),
                format!("{:.3}–{:.3}", b.q05, b.q95),
                if hi.is_finite() {
                    format!("{lo:.3}–{hi:.3}")
                } else {
                    format!("from {lo:.3}")
                },
                p.bias()[k].map_or("—".into(), |b| format!("{:+.0} %", 100.0 * b)),
                inside.join(", "),
            ]);
        }
    }
    t
}

/// The sentence on one form's prediction.
pub fn verdict(form: &str, p: &FormPrediction) -> String {
    let (inside, of) = p.inside_count();
    let (out, n) = p.operators_outside();
    let failed = if p.failed > 0 {
        format!(" ({} of the people's baselines failed)", p.failed)
    } else {
        String::new()
    };
    if !p.decided() {
        return format!(
            "`{form}`: not decided: fewer than {} people ran{failed}",
            crate::validation::MIN_PREDICTION_PEOPLE + p.measured.len()
        );
    }
    let counts = format!(
        "{out} of {n} measured operators outside the population's band on some axis ({inside} of {of} values \
         inside); as many or more by chance: {}{failed}",
        p.p_text()
    );
    // an axis predicted off by more than u_D on average, said beside the verdict
    let off = p.off_axes();
    let off = if off.is_empty() {
        String::new()
    } else {
        format!(
            "; the population's median against the operators' mean, beyond u_D = {} %: {}",
            crate::study::format::shortest(p.u_d_pct),
            off.join(", ")
        )
    };
    if p.supports() {
        format!("`{form}`: supported by prediction ({counts}){off}")
    } else {
        format!("`{form}`: not supported by prediction ({counts}, below {REJECT_ALPHA}){off}")
    }
}

/// The paragraph that says how the bands are made.
pub fn method(u_d_pct: f64, source: &str) -> Block {
    Block::Paragraph(Text::from(format!(
        "Judged by prediction, not by fit: each form's baseline runs with people drawn from the population the \
         literature states (grip and push force uniform over the forces the KIT hand-arm chains were fitted over, \
         70–95 N and 30–65 N; subject factor log-normal with σ_ln = 0.3, the spread between the KIT subjects, kept \
         within its bounds), none fitted to a measured operator. Per axis the baseline's Wh RMS over them gives a \
         median and a central 90 % (5 % to 95 % quantiles); a measured value of Table 2 counts as inside when it \
         lies within that band widened on each side by 2·√(u_num² + u_D²), u_D = {} % of the measured value \
         ({source}), u_num the median over the people of one run's numerical uncertainty (0 when not estimated); the \
         table gives the measured values admitted, each with its own u_D. An operator is outside when one of its \
         axes is. The chance of as many operators outside or more if the form predicts the population is found by \
         Monte Carlo from the simulated people themselves ({PREDICTION_TEST_DRAWS} draws, seeded): each draw takes \
         as many people as there are measured operators as pseudo-operators, measures them with the error u_D, \
         builds the band from the other people as above and counts the pseudo-operators outside, so the band's own \
         sampling error, the correlation between a person's axes and the band the operators share enter as they \
         do in the test. The form is rejected when that chance is below {REJECT_ALPHA}, else supported. A handful \
         of operators makes this a weak test: a form it supports is not rejected, not proven; the column \
         \"median vs measured mean\" shows an axis the form predicts off on average.",
        crate::study::format::shortest(u_d_pct)
    )))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn prediction(outside: &[[bool; 3]], p: f64) -> FormPrediction {
        let band = PredictionBand::of(&(1..=20).map(|k| 0.5 + 0.01 * k as f64).collect::<Vec<_>>(), 0.0);
        FormPrediction {
            bands: [band; 3],
            measured: outside
                .iter()
                .enumerate()
                .map(|(k, o)| (format!("m{k}"), [0.5; 3], o.map(|o| !o)))
                .collect(),
            u_d_pct: 15.0,
            p: Some(p),
            failed: 0,
        }
    }

    #[test]
    fn a_form_is_rejected_only_when_more_operators_are_outside_than_chance_explains() {
        let inside = [false; 3];
        let one = [true, false, false];
        let all = [true; 3];
        // the verdict follows the test's p
        let p = prediction(&[all, one, one, inside, inside], 0.2);
        assert_eq!(p.operators_outside(), (3, 5));
        assert_eq!(p.inside_count(), (10, 15));
        assert!(p.supports());
        assert!(verdict("f", &p).contains("supported by prediction (3 of 5"));
        let p = prediction(&[one, one, one, one, inside], 0.01);
        assert!(!p.supports());
        assert!(verdict("f", &p).starts_with("`f`: not supported by prediction (4 of 5"));
        // without a band on every axis, or a p, nothing is decided
        let mut p = prediction(&[inside; 5], 1.0);
        p.bands[1] = None;
        assert!(!p.supports() && verdict("f", &p).contains("not decided"));
        let mut p = prediction(&[inside; 5], 1.0);
        p.p = None;
        p.failed = 3;
        assert!(!p.supports() && verdict("f", &p).contains("3 of the people's baselines failed"));
    }

    #[test]
    fn the_bias_is_the_median_against_the_measured_mean() {
        let p = prediction(&[[false; 3]; 5], 1.0);
        // median of 0.51 … 0.70 is 0.605, every operator measured 0.5
        let b = p.bias()[0].unwrap();
        assert!((b - (0.605 / 0.5 - 1.0)).abs() < 1e-12, "{b}");
        // beyond u_D (15 %): said in the verdict
        assert!(verdict("f", &p).contains("x +21 %"), "{}", verdict("f", &p));
    }
}
