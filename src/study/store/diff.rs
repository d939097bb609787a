//! `mitigate diff`: compares two reports number by number. Every number of
//! every run in `results.json` (metrics, exposure, bands, peaks,
//! summary with the tightening quantities), every run's spectra in `spectra.parquet`, every resolved
//! parameter in `manifest.json`, and the report-level fields (model version,
//! study hash, run count); runs are matched by (variant, hand). Both
//! reports are verified whole first (`stored::verify_report`): a damaged
//! report is bad input, never "no change"; a report without digests is
//! compared after a warning told to the caller.

use crate::metrics::AXES;
use crate::study::analysis::changes::uncertainty_pct;
use crate::study::run::result::RunResult;
use crate::study::store::output::MANIFEST;
use crate::study::store::stored::{verify_report, VerifiedReport, RESULTS_FILE};
use crate::study::warning::{Warn, Warning};
use crate::study::{ReportError, StudyError};
use serde::Serialize;
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::Path;

/// One value that moved beyond the tolerance (or a run or field that
/// appeared, disappeared or changed its text).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Change {
    /// `report`, `run` or `variant`.
    pub level: String,
    pub variant: String,
    /// Hand model (empty above run level).
    pub hand: String,
    /// Path of the value, e.g. `metrics.wh_rms.x`, `params.grip.z_hz`, `spectra.z`.
    pub metric: String,
    pub old: Option<f64>,
    pub new: Option<f64>,
    /// Relative change, %.
    pub change_pct: Option<f64>,
    /// The change's 95 % error bar, in the value's unit: the two runs'
    /// uncertainties in quadrature (`None` where the reports carry none).
    pub error: Option<f64>,
    pub note: String,
}

/// The values a designer reads first (a run's a_hv, Wh RMS and energy per
/// blow, each with its error bar): a change of one of them beyond its error
/// bar is shown by default.
const HEADLINE: [&str; 5] = [
    "metrics.a_hv",
    "metrics.wh_rms.x",
    "metrics.wh_rms.y",
    "metrics.wh_rms.z",
    "summary.energy_per_blow_j",
];

impl Change {
    /// Whether the value moved by more than its error bar (a change without
    /// one, or of a text, counts as beyond it).
    pub fn beyond_error(&self) -> bool {
        match (self.old, self.new, self.error) {
            (Some(o), Some(n), Some(e)) if o.is_finite() && n.is_finite() => (n - o).abs() > e,
            _ => true,
        }
    }

    /// Whether the change is one `diff` shows by default: a report's or a
    /// variant's, a run that appeared, vanished or changed its status, or
    /// one of a run's [`HEADLINE`] values — and beyond its error bar.
    pub fn shown_by_default(&self) -> bool {
        let headline = match self.level.as_str() {
            "run" => {
                self.metric == "run" || self.metric.starts_with("status") || HEADLINE.contains(&self.metric.as_str())
            }
            _ => true,
        };
        headline && self.beyond_error()
    }

    /// The family a detail change is counted in: a parameter by its path, a
    /// metric by its first two segments without indices (`metrics.bands`,
    /// `spectra.x`).
    pub fn family(&self) -> String {
        if self.metric.starts_with("params.") {
            return self.metric.clone();
        }
        let bare: String = self.metric.split('[').next().unwrap_or_default().to_string();
        bare.split('.').take(2).collect::<Vec<_>>().join(".")
    }
}

/// Which of [`crate::simulation::REPLICA_VALUES`] a run's value is (its
/// uncertainty is that value's), by its path in `results.json`.
fn replica_value(metric: &str) -> Option<usize> {
    Some(match metric {
        "metrics.wh_rms.x" | "metrics.wh_rms_g.x" => 0,
        "metrics.wh_rms.y" | "metrics.wh_rms_g.y" => 1,
        "metrics.wh_rms.z" | "metrics.wh_rms_g.z" => 2,
        "metrics.a_hv" | "metrics.a_hv_g" => 3,
        "summary.energy_per_blow_j" => 4,
        "summary.peak_torque_nm" => 5,
        "summary.impulse_per_blow_nms" => 6,
        "summary.time_to_target_s" => 7,
        _ => return None,
    })
}

/// Two errors in quadrature, either alone when the other is unknown.
fn quadrature(a: Option<f64>, b: Option<f64>) -> Option<f64> {
    match (a, b) {
        (None, None) => None,
        (a, b) => Some(a.unwrap_or(0.0).hypot(b.unwrap_or(0.0))),
    }
}

/// Natural order of two paths: digit runs compared as numbers, so that
/// `bands[2]` comes before `bands[10]` and `20` before `100`.
fn natural(a: &str, b: &str) -> std::cmp::Ordering {
    fn tokens(s: &str) -> Vec<(bool, &str)> {
        let mut out = vec![];
        let mut start = 0;
        let bytes = s.as_bytes();
        for i in 1..=bytes.len() {
            if i == bytes.len() || bytes[i].is_ascii_digit() != bytes[start].is_ascii_digit() {
                out.push((bytes[start].is_ascii_digit(), &s[start..i]));
                start = i;
            }
        }
        out
    }
    let (ta, tb) = (tokens(a), tokens(b));
    for (x, y) in ta.iter().zip(&tb) {
        let o = match (x, y) {
            ((true, p), (true, q)) => {
                let (p, q) = (p.trim_start_matches('0'), q.trim_start_matches('0'));
                p.len().cmp(&q.len()).then_with(|| p.cmp(q))
            }
            ((_, p), (_, q)) => p.cmp(q),
        };
        if o.is_ne() {
            return o;
        }
    }
    ta.len().cmp(&tb.len())
}

/// The order changes are listed in: the report's, the variants', then the
/// runs'; by variant and hand; paths in natural order.
fn listing_order(a: &Change, b: &Change) -> std::cmp::Ordering {
    let rank = |l: &str| match l {
        "report" => 0,
        "variant" => 1,
        _ => 2,
    };
    rank(&a.level)
        .cmp(&rank(&b.level))
        .then_with(|| natural(&a.variant, &b.variant))
        .then_with(|| natural(&a.hand, &b.hand))
        .then_with(|| natural(&a.metric, &b.metric))
}

fn moved(old: f64, new: f64, rel_tol: f64) -> bool {
    if old.is_nan() || new.is_nan() {
        return old.is_nan() != new.is_nan();
    }
    if old == new {
        return false;
    }
    let scale = old.abs().max(new.abs());
    !scale.is_finite() || (new - old).abs() > rel_tol * scale
}

fn pct(old: f64, new: f64) -> Option<f64> {
    (old != 0.0 && old.is_finite() && new.is_finite()).then(|| 100.0 * (new - old) / old.abs())
}

/// Leaves of a JSON value as (dotted path, value); array elements as `[i]`.
fn flatten(prefix: &str, v: &Value, out: &mut BTreeMap<String, Value>) {
    match v {
        Value::Object(m) => {
            for (k, x) in m {
                let p = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                flatten(&p, x, out);
            }
        }
        Value::Array(a) => {
            if a.is_empty() {
                out.insert(prefix.to_string(), Value::Array(vec![]));
            }
            for (i, x) in a.iter().enumerate() {
                flatten(&format!("{prefix}[{i}]"), x, out);
            }
        }
        leaf => {
            out.insert(prefix.to_string(), leaf.clone());
        }
    }
}

/// Fields of a run that identify it or record how it was obtained, not what it computed.
const NOT_COMPARED: [&str; 4] = ["index", "wall_s", "cached", "hash"];

struct Ctx<'a> {
    level: &'a str,
    variant: &'a str,
    hand: &'a str,
    rel_tol: f64,
}

impl Ctx<'_> {
    fn change(&self, metric: &str, old: Option<f64>, new: Option<f64>, note: String) -> Change {
        Change {
            level: self.level.into(),
            variant: self.variant.into(),
            hand: self.hand.into(),
            metric: metric.into(),
            old,
            new,
            change_pct: match (old, new) {
                (Some(o), Some(n)) => pct(o, n),
                _ => None,
            },
            error: None,
            note,
        }
    }

    /// Compares two flattened objects leaf by leaf.
    fn leaves(&self, prefix: &str, old: &Value, new: &Value, out: &mut Vec<Change>) {
        let (mut a, mut b) = (BTreeMap::new(), BTreeMap::new());
        flatten(prefix, old, &mut a);
        flatten(prefix, new, &mut b);
        for (path, o) in &a {
            match b.get(path) {
                None => out.push(self.change(path, o.as_f64(), None, "value vanished".into())),
                Some(n) => match (number(o), number(n)) {
                    (Some(x), Some(y)) if moved(x, y, self.rel_tol) => {
                        out.push(self.change(path, Some(x), Some(y), String::new()))
                    }
                    (Some(_), Some(_)) => {}
                    _ if o != n => out.push(self.change(path, None, None, format!("{o} → {n}"))),
                    _ => {}
                },
            }
        }
        for (path, n) in &b {
            if !a.contains_key(path) {
                out.push(self.change(path, None, n.as_f64(), "value appeared".into()));
            }
        }
    }
}

/// A JSON number, or null (how non-finite numbers are stored) as NaN.
fn number(v: &Value) -> Option<f64> {
    match v {
        Value::Number(n) => n.as_f64(),
        Value::Null => Some(f64::NAN),
        Value::String(t) => match t.as_str() {
            "inf" => Some(f64::INFINITY),
            "-inf" => Some(f64::NEG_INFINITY),
            "NaN" => Some(f64::NAN),
            _ => None,
        },
        _ => None,
    }
}

/// A run's identity across reports: its variant, and its hand (with the
/// model form, `hand [form]`, in a study with `forms`).
type Key = (String, String);

fn key(variant: &str, hand: &str, form: &str) -> Key {
    (
        variant.to_string(),
        if form.is_empty() {
            hand.to_string()
        } else {
            format!("{hand} [{form}]")
        },
    )
}

/// The key of a run as `results.json` and `manifest.json` hold it.
fn key_of(r: &Value) -> Key {
    let s = |k: &str| r.get(k).and_then(Value::as_str).unwrap_or_default();
    key(s("variant"), s("hand"), s("form"))
}

fn runs_by_key(v: &Value, dir: &Path) -> Result<BTreeMap<Key, Value>, StudyError> {
    let mut out = BTreeMap::new();
    for r in v.get("runs").and_then(Value::as_array).into_iter().flatten() {
        let key = key_of(r);
        if out.insert(key.clone(), r.clone()).is_some() {
            return Err(ReportError::TwoRunsOneKey {
                dir: dir.display().to_string(),
                variant: key.0,
                hand: key.1,
            }
            .into());
        }
    }
    Ok(out)
}

fn read_json(dir: &Path, file: &str) -> Result<Value, StudyError> {
    let path = dir.join(file);
    let text = std::fs::read_to_string(&path).map_err(|e| StudyError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    })?;
    serde_json::from_str(&text).map_err(|e| {
        ReportError::NotJson {
            path: path.display().to_string(),
            error: e.to_string(),
        }
        .into()
    })
}

/// Spectra of a report's computed runs by (variant, hand).
fn spectra_by_key<'a>(
    report: &'a VerifiedReport,
    runs: &BTreeMap<Key, Value>,
) -> BTreeMap<Key, [&'a crate::metrics::Spectrum; 3]> {
    let by_index: BTreeMap<usize, &crate::metrics::Spectra> = report
        .results
        .runs
        .iter()
        .filter_map(|r| Some((r.index, r.spectra()?)))
        .collect();
    runs.iter()
        .filter_map(|(k, r)| {
            let i = r.get("index")?.as_u64()? as usize;
            let s = by_index.get(&i)?;
            Some((k.clone(), [&s.x, &s.y, &s.z]))
        })
        .collect()
}

/// Resolved parameters of each run by (variant, hand), from the manifest.
fn params_by_key(dir: &Path) -> Result<BTreeMap<Key, Value>, StudyError> {
    let m = read_json(dir, MANIFEST)?;
    let mut out = BTreeMap::new();
    for r in m.get("runs").and_then(Value::as_array).into_iter().flatten() {
        out.insert(key_of(r), r.get("params").cloned().unwrap_or(Value::Null));
    }
    Ok(out)
}

/// Differences between the report in `new_dir` and the one in `old_dir`;
/// a report whose files could not be checked by their digests is told to
/// `warn`.
pub fn diff(new_dir: &Path, old_dir: &Path, rel_tol: f64, warn: &Warn) -> Result<Vec<Change>, StudyError> {
    // both must be whole reports, every file read and checked first
    let new_report = verify_report(new_dir)?;
    let old_report = verify_report(old_dir)?;
    for (dir, r) in [(new_dir, &new_report), (old_dir, &old_report)] {
        if !r.sealed {
            warn.say(Warning::UnsealedReport { dir: dir.to_path_buf() });
        } else if !r.authentic {
            warn.say(Warning::UnauthenticatedReport { dir: dir.to_path_buf() });
        }
    }
    let new = read_json(new_dir, RESULTS_FILE)?;
    let old = read_json(old_dir, RESULTS_FILE)?;
    let mut changes = Vec::new();
    let top = Ctx {
        level: "report",
        variant: "",
        hand: "",
        rel_tol,
    };
    for field in ["model_version", "study_hash", "runs_total", "shard"] {
        let (o, n) = (
            old.get(field).cloned().unwrap_or(Value::Null),
            new.get(field).cloned().unwrap_or(Value::Null),
        );
        if o != n {
            changes.push(top.change(field, number(&o), number(&n), format!("{o} → {n}")));
        }
    }
    let old_runs = runs_by_key(&old, old_dir)?;
    let new_runs = runs_by_key(&new, new_dir)?;
    let (old_spec, new_spec) = (
        spectra_by_key(&old_report, &old_runs),
        spectra_by_key(&new_report, &new_runs),
    );
    let (old_par, new_par) = (params_by_key(old_dir)?, params_by_key(new_dir)?);
    let (old_typed, new_typed) = (typed_by_key(&old_report), typed_by_key(&new_report));
    // a run's value `k`'s absolute uncertainty in the old and the new report
    let abs_err = |key: &Key, k: usize, old: Option<f64>, new: Option<f64>| {
        let of = |typed: &BTreeMap<Key, &RunResult>, v: Option<f64>| {
            let u = uncertainty_pct(typed.get(key)?, k)?;
            Some(v?.abs() * u / 100.0).filter(|e| e.is_finite())
        };
        (of(&old_typed, old), of(&new_typed, new))
    };
    for (key, o) in &old_runs {
        let ctx = Ctx {
            level: "run",
            variant: &key.0,
            hand: &key.1,
            rel_tol,
        };
        let Some(n) = new_runs.get(key) else {
            changes.push(ctx.change("run", None, None, "run missing from the new report".into()));
            continue;
        };
        let strip = |v: &Value| {
            let mut v = v.clone();
            if let Value::Object(m) = &mut v {
                for k in NOT_COMPARED {
                    m.remove(k);
                }
            }
            v
        };
        let from = changes.len();
        ctx.leaves("", &strip(o), &strip(n), &mut changes);
        for c in &mut changes[from..] {
            if let Some(k) = replica_value(&c.metric) {
                let (eo, en) = abs_err(key, k, c.old, c.new);
                c.error = quadrature(eo, en);
            }
        }
        if let (Some(po), Some(pn)) = (old_par.get(key), new_par.get(key)) {
            ctx.leaves("params", po, pn, &mut changes);
        }
        match (old_spec.get(key), new_spec.get(key)) {
            (Some(so), Some(sn)) => {
                for (k, axis) in AXES.iter().enumerate() {
                    spectrum_change(&ctx, axis, so[k], sn[k], &mut changes);
                }
            }
            (Some(_), None) | (None, Some(_)) => {
                changes.push(ctx.change("spectra", None, None, "spectra appeared or vanished".into()))
            }
            (None, None) => {}
        }
    }
    for key in new_runs.keys() {
        if !old_runs.contains_key(key) {
            let ctx = Ctx {
                level: "run",
                variant: &key.0,
                hand: &key.1,
                rel_tol,
            };
            changes.push(ctx.change("run", None, None, "run new in this report".into()));
        }
    }
    variant_changes(
        &old_runs,
        &new_runs,
        rel_tol,
        &|key, o, n| abs_err(key, 3, o, n),
        &mut changes,
    );
    changes.sort_by(listing_order);
    Ok(changes)
}

/// A report's runs by (variant, hand), as read.
fn typed_by_key(report: &VerifiedReport) -> BTreeMap<Key, &RunResult> {
    report
        .results
        .runs
        .iter()
        .map(|r| (key(&r.variant, &r.hand, &r.form), r))
        .collect()
}

/// The errors of a run's a_hv (absolute) in the old and the new report,
/// given its key and its two values.
type AHvErrors<'a> = dyn Fn(&Key, Option<f64>, Option<f64>) -> (Option<f64>, Option<f64>) + 'a;

/// The variant level: the mean a_hv over the hands both reports have, its
/// error bar the runs' errors in quadrature over the mean.
fn variant_changes(
    old_runs: &BTreeMap<Key, Value>,
    new_runs: &BTreeMap<Key, Value>,
    rel_tol: f64,
    errors: &AHvErrors,
    changes: &mut Vec<Change>,
) {
    let a_hv = |r: &Value| r.pointer("/metrics/a_hv").and_then(Value::as_f64);
    // per variant: the old and new a_hv, and the sums of squared errors (None once one is unknown)
    type Acc = (Vec<f64>, Vec<f64>, Option<f64>);
    let mut by_variant: BTreeMap<String, Acc> = BTreeMap::new();
    for (key, o) in old_runs {
        if let (Some(a), Some(b)) = (a_hv(o), new_runs.get(key).and_then(a_hv)) {
            let e = by_variant.entry(key.0.clone()).or_insert((vec![], vec![], Some(0.0)));
            e.0.push(a);
            e.1.push(b);
            let (eo, en) = errors(key, Some(a), Some(b));
            e.2 = e.2.zip(quadrature(eo, en)).map(|(s, x)| s + x * x);
        }
    }
    for (v, (a, b, ss)) in by_variant {
        let (ma, mb) = (
            a.iter().sum::<f64>() / a.len() as f64,
            b.iter().sum::<f64>() / b.len() as f64,
        );
        let ctx = Ctx {
            level: "variant",
            variant: &v,
            hand: "",
            rel_tol,
        };
        if moved(ma, mb, rel_tol) {
            let mut c = ctx.change("a_hv_mean", Some(ma), Some(mb), String::new());
            c.error = ss.map(|ss| ss.sqrt() / a.len() as f64);
            changes.push(c);
        }
    }
}

/// One change per axis when the bin spacing moved, or any bin of a
/// spectrum moved by more than the tolerance times the spectrum's peak:
/// old and new are the peaks, the note names the largest bin change.
fn spectrum_change(
    ctx: &Ctx,
    axis: &str,
    old: &crate::metrics::Spectrum,
    new: &crate::metrics::Spectrum,
    out: &mut Vec<Change>,
) {
    if moved(old.df, new.df, ctx.rel_tol) {
        out.push(ctx.change(
            &format!("spectra.{axis}.df_hz"),
            Some(old.df),
            Some(new.df),
            String::new(),
        ));
    }
    let (old, new) = (old.amplitude.as_slice(), new.amplitude.as_slice());
    let metric = format!("spectra.{axis}");
    let peak = |s: &[f64]| s.iter().copied().fold(0.0f64, f64::max);
    let (po, pn) = (peak(old), peak(new));
    if old.len() != new.len() {
        out.push(ctx.change(
            &metric,
            Some(po),
            Some(pn),
            format!("{} bins → {} bins", old.len(), new.len()),
        ));
        return;
    }
    let scale = po.max(pn);
    let (k, d) = old
        .iter()
        .zip(new)
        .map(|(a, b)| (a - b).abs())
        .enumerate()
        .fold((0, 0.0f64), |acc, (k, d)| if d > acc.1 { (k, d) } else { acc });
    if scale > 0.0 && d > ctx.rel_tol * scale {
        out.push(ctx.change(
            &metric,
            Some(po),
            Some(pn),
            format!(
                "bin {k} moved by {:.3} % of the peak ({} → {})",
                100.0 * d / scale,
                old[k],
                new[k]
            ),
        ));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn leaves_name_the_path_and_values() {
        let ctx = Ctx {
            level: "run",
            variant: "v",
            hand: "h",
            rel_tol: 0.01,
        };
        let a: Value = serde_json::json!({"metrics": {"wh_rms": {"x": 1.0, "y": 2.0}, "peaks_hz": {"x": [43.7, 87.4]}}, "status": "Ok"});
        let b: Value = serde_json::json!({"metrics": {"wh_rms": {"x": 1.005, "y": 2.5}, "peaks_hz": {"x": [43.7, 88.9]}}, "status": {"Failed": {"reason": "x"}}});
        let mut out = vec![];
        ctx.leaves("", &a, &b, &mut out);
        let paths: Vec<&str> = out.iter().map(|c| c.metric.as_str()).collect();
        assert!(paths.contains(&"metrics.wh_rms.y"), "{paths:?}");
        assert!(paths.contains(&"metrics.peaks_hz.x[1]"), "{paths:?}");
        assert!(!paths.contains(&"metrics.wh_rms.x"), "{paths:?}");
        assert!(paths.iter().any(|p| p.starts_with("status")), "{paths:?}");
        let y = out.iter().find(|c| c.metric == "metrics.wh_rms.y").unwrap();
        assert_eq!((y.old, y.new), (Some(2.0), Some(2.5)));
        assert!((y.change_pct.unwrap() - 25.0).abs() < 1e-9);
    }

    #[test]
    fn paths_sort_in_natural_order_and_errors_decide_what_is_shown() {
        let mut v = vec!["metrics.bands[10].rms.x", "metrics.bands[2].rms.x", "b100", "b20", "a"];
        v.sort_by(|a, b| natural(a, b));
        assert_eq!(
            v,
            ["a", "b20", "b100", "metrics.bands[2].rms.x", "metrics.bands[10].rms.x"]
        );
        let ctx = Ctx {
            level: "run",
            variant: "v",
            hand: "h",
            rel_tol: 0.01,
        };
        let mut c = ctx.change("metrics.a_hv", Some(10.0), Some(10.5), String::new());
        assert!(c.beyond_error() && c.shown_by_default(), "no error bar: shown");
        c.error = Some(0.6);
        assert!(!c.beyond_error() && !c.shown_by_default());
        c.error = Some(0.4);
        assert!(c.shown_by_default());
        let band = ctx.change("metrics.bands[3].rms.x", Some(1.0), Some(2.0), String::new());
        assert!(!band.shown_by_default(), "a detail");
        assert_eq!(band.family(), "metrics.bands");
        assert_eq!(
            ctx.change("params.grip.x_hz", None, None, String::new()).family(),
            "params.grip.x_hz"
        );
        assert_eq!(quadrature(Some(3.0), Some(4.0)), Some(5.0));
        assert_eq!(quadrature(None, Some(4.0)), Some(4.0));
        assert_eq!(quadrature(None, None), None);
    }

    #[test]
    fn non_finite_values_compare_sanely() {
        assert!(!moved(f64::NAN, f64::NAN, 0.01));
        assert!(moved(1.0, f64::NAN, 0.01));
        assert!(!moved(f64::INFINITY, f64::INFINITY, 0.01));
        assert!(moved(1.0, f64::INFINITY, 0.01));
    }
}
