//! The declared vibration emission of a type test, from the vibration total
//! values a_hv of each operator's runs at one hand position. Pure.
//!
//! The statistics of the ISO 28927 series, of which ISO 28927-2 (wrenches,
//! nutrunners and screwdrivers, the part for impact wrenches) is one:
//!
//! - **Validity of an operator's run series**: its coefficient of variation
//!   CV = s/ā (s the sample standard deviation, n − 1) is at most
//!   [`Rule::cv_max`] (0.15), or its standard deviation at most
//!   [`Rule::sd_max_ms2`] (0.3 m/s², for low values, where a CV says little).
//!   A series outside both is not a valid measurement: the test is to be
//!   checked and repeated, not declared.
//! - **a_hd**: the mean over the operators of each operator's mean at the
//!   hand position with the highest value (one hand position here).
//! - **K** (EN 12096): K = 1.65·σ_R, one-sided 95 % for a normally
//!   distributed emission, with σ_R, the reproducibility standard deviation,
//!   estimated by s_R, the standard deviation of the operators' means
//!   (n − 1). An optional floor `cv_r_min` keeps s_R at least `cv_r_min`·a_hd.
//!
//! The text of ISO 28927-2 and of EN 12096 was not available here: the
//! validity thresholds, the 1.65 and the estimate of σ_R are the series'
//! common rules as third-party summaries give them, and the floor of σ_R
//! is 0 unless a study sets one. Each is a field, so a reader with the
//! standard can set the values it prescribes.

/// The declaration's rules (see the module doc for their source).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rule {
    /// Largest coefficient of variation of a valid run series, -. 0.15.
    pub cv_max: f64,
    /// Largest standard deviation of a valid run series whose CV exceeds `cv_max`, m/s². 0.3.
    pub sd_max_ms2: f64,
    /// K = coverage·σ_R, -. 1.65.
    pub coverage: f64,
    /// Floor of s_R as a share of a_hd, -. 0 (none).
    pub cv_r_min: f64,
}

impl Default for Rule {
    fn default() -> Self {
        Self {
            cv_max: 0.15,
            sd_max_ms2: 0.3,
            coverage: 1.65,
            cv_r_min: 0.0,
        }
    }
}

/// One operator's run series.
#[derive(Debug, Clone, PartialEq)]
pub struct Operator {
    pub name: String,
    /// Mean of the runs' a_hv, m/s².
    pub mean_ms2: f64,
    /// Sample standard deviation of the runs (n − 1), m/s²; `None` for one run.
    pub sd_ms2: Option<f64>,
    /// Coefficient of variation sd/mean, -; `None` for one run.
    pub cv: Option<f64>,
    /// Whether the series meets the validity rule; `None` for one run (not checkable).
    pub valid: Option<bool>,
    pub runs: usize,
}

/// A declaration: a_hd and K, and whether the test behind it is valid.
#[derive(Debug, Clone, PartialEq)]
pub struct Declaration {
    pub operators: Vec<Operator>,
    /// Declared vibration emission value, m/s².
    pub a_hd_ms2: f64,
    /// Standard deviation of the operators' means (n − 1), m/s².
    pub s_r_ms2: f64,
    /// σ_R used for K (s_R, or the floor), m/s².
    pub sigma_r_ms2: f64,
    /// Whether the floor `cv_r_min` raised σ_R above s_R.
    pub floored: bool,
    /// Uncertainty K, m/s².
    pub k_ms2: f64,
}

impl Declaration {
    /// Whether every operator's run series is valid (`None` when none can be checked).
    pub fn valid(&self) -> Option<bool> {
        let checked: Vec<bool> = self.operators.iter().filter_map(|o| o.valid).collect();
        (!checked.is_empty()).then(|| checked.iter().all(|v| *v))
    }

    /// The operators whose run series fails the validity rule.
    pub fn invalid_operators(&self) -> Vec<&str> {
        self.operators
            .iter()
            .filter(|o| o.valid == Some(false))
            .map(|o| o.name.as_str())
            .collect()
    }
}

fn mean_sd(v: &[f64]) -> (f64, Option<f64>) {
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let sd = (v.len() > 1).then(|| (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt());
    (mean, sd)
}

/// The declaration of operators given as (name, a_hv of each run in m/s²).
/// `None` with fewer than two operators (no s_R), an operator without runs,
/// or a value that is not finite and positive.
pub fn declare(series: &[(String, Vec<f64>)], rule: &Rule) -> Option<Declaration> {
    if series.len() < 2
        || series
            .iter()
            .any(|(_, v)| v.is_empty() || v.iter().any(|a| !(a.is_finite() && *a > 0.0)))
    {
        return None;
    }
    let operators: Vec<Operator> = series
        .iter()
        .map(|(name, v)| {
            let (mean, sd) = mean_sd(v);
            let cv = sd.map(|s| s / mean);
            Operator {
                name: name.clone(),
                mean_ms2: mean,
                sd_ms2: sd,
                cv,
                valid: sd.zip(cv).map(|(s, c)| c <= rule.cv_max || s <= rule.sd_max_ms2),
                runs: v.len(),
            }
        })
        .collect();
    let means: Vec<f64> = operators.iter().map(|o| o.mean_ms2).collect();
    let (a_hd, s_r) = mean_sd(&means);
    let s_r = s_r.unwrap_or(0.0);
    let floor = rule.cv_r_min * a_hd;
    let sigma_r = s_r.max(floor);
    Some(Declaration {
        operators,
        a_hd_ms2: a_hd,
        s_r_ms2: s_r,
        sigma_r_ms2: sigma_r,
        floored: floor > s_r,
        k_ms2: rule.coverage * sigma_r,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64, tol: f64) {
        assert!((a - b).abs() <= tol, "{a} vs {b}");
    }

    #[test]
    fn declares_mean_and_k_as_computed_by_hand() {
        // operator means 10, 12, 14 (sd of runs 0.5, 1.0, 3.0)
        let s = vec![
            ("a".to_string(), vec![9.5, 10.0, 10.5]),
            ("b".to_string(), vec![11.0, 12.0, 13.0]),
            ("c".to_string(), vec![11.0, 14.0, 17.0]),
        ];
        let d = declare(&s, &Rule::default()).unwrap();
        close(d.a_hd_ms2, 12.0, 1e-12);
        // s_R = sd(10, 12, 14) = 2; K = 1.65·2
        close(d.s_r_ms2, 2.0, 1e-12);
        close(d.k_ms2, 3.3, 1e-12);
        assert!(!d.floored);
        // CV: 0.05, 1/12 = 0.083, 3/14 = 0.214 > 0.15 with sd 3 > 0.3: c is invalid
        close(d.operators[2].cv.unwrap(), 3.0 / 14.0, 1e-12);
        assert_eq!(
            d.operators.iter().map(|o| o.valid).collect::<Vec<_>>(),
            [Some(true), Some(true), Some(false)]
        );
        assert_eq!(d.valid(), Some(false));
        assert_eq!(d.invalid_operators(), ["c"]);
    }

    #[test]
    fn a_low_value_with_a_large_cv_is_valid_by_its_standard_deviation() {
        // mean 1.0, sd 0.2: CV 0.2 > 0.15 but sd ≤ 0.3 m/s²
        let s = vec![
            ("a".to_string(), vec![0.8, 1.0, 1.2]),
            ("b".to_string(), vec![1.0, 1.0, 1.0]),
        ];
        let d = declare(&s, &Rule::default()).unwrap();
        assert_eq!(d.operators[0].valid, Some(true));
        assert_eq!(d.valid(), Some(true));
    }

    #[test]
    fn the_floor_raises_sigma_r_when_the_operators_agree_too_well() {
        let s = vec![
            ("a".to_string(), vec![10.0, 10.2]),
            ("b".to_string(), vec![10.1, 10.1]),
            ("c".to_string(), vec![10.2, 10.0]),
        ];
        let none = declare(&s, &Rule::default()).unwrap();
        close(none.s_r_ms2, 0.0, 1e-12);
        close(none.k_ms2, 0.0, 1e-12);
        let rule = Rule {
            cv_r_min: 0.06,
            ..Rule::default()
        };
        let floored = declare(&s, &rule).unwrap();
        assert!(floored.floored);
        // σ_R = 0.06·10.1, K = 1.65·0.606
        close(floored.k_ms2, 1.65 * 0.606, 1e-12);
    }

    #[test]
    fn one_run_per_operator_cannot_be_checked_and_one_operator_gives_no_k() {
        let s = vec![("a".to_string(), vec![3.0]), ("b".to_string(), vec![5.0])];
        let d = declare(&s, &Rule::default()).unwrap();
        assert_eq!(d.valid(), None);
        close(d.a_hd_ms2, 4.0, 1e-12);
        close(d.k_ms2, 1.65 * 2f64.sqrt(), 1e-12);
        assert!(declare(&s[..1], &Rule::default()).is_none());
        assert!(declare(&[("a".into(), vec![]), ("b".into(), vec![1.0])], &Rule::default()).is_none());
        assert!(declare(
            &[("a".into(), vec![f64::NAN]), ("b".into(), vec![1.0])],
            &Rule::default()
        )
        .is_none());
    }
}
