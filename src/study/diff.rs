//! `mitigate diff`: compares two reports run by run and variant by variant.

use super::exec::RunResult;
use super::report::read_results;
use super::StudyError;
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::Path;

/// One number that moved beyond the tolerance (or a run that appeared,
/// disappeared, changed status or parameters).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Change {
    /// `run` or `variant`.
    pub level: String,
    pub variant: String,
    /// Hand model (empty at variant level).
    pub hand: String,
    pub metric: String,
    pub old: Option<f64>,
    pub new: Option<f64>,
    /// Relative change, %.
    pub change_pct: Option<f64>,
    pub note: String,
}

fn metrics_of(r: &RunResult) -> Vec<(&'static str, Option<f64>)> {
    let m = r.metrics.as_ref();
    let t = r.tightening.as_ref();
    vec![
        ("wh_rms_x", m.map(|m| m.wh_rms.x)),
        ("wh_rms_y", m.map(|m| m.wh_rms.y)),
        ("wh_rms_z", m.map(|m| m.wh_rms.z)),
        ("a_hv", m.map(|m| m.a_hv)),
        ("unweighted_rms_x", m.map(|m| m.unweighted_rms.x)),
        ("unweighted_rms_y", m.map(|m| m.unweighted_rms.y)),
        ("unweighted_rms_z", m.map(|m| m.unweighted_rms.z)),
        ("blow_rate_hz", t.map(|t| t.blow_rate_hz)),
        ("anvil_impulse", t.map(|t| t.anvil_impulse)),
    ]
}

fn moved(old: f64, new: f64, rel_tol: f64) -> bool {
    let scale = old.abs().max(new.abs());
    (new - old).abs() > rel_tol * scale
}

fn pct(old: f64, new: f64) -> Option<f64> {
    (old != 0.0).then(|| 100.0 * (new - old) / old.abs())
}

/// Differences between the report in `new_dir` and the one in `old_dir`.
pub fn diff(new_dir: &Path, old_dir: &Path, rel_tol: f64) -> Result<Vec<Change>, StudyError> {
    let new = read_results(new_dir)?;
    let old = read_results(old_dir)?;
    let key = |r: &RunResult| (r.variant.clone(), r.hand.clone());
    let old_runs: BTreeMap<_, _> = old.runs.iter().map(|r| (key(r), r)).collect();
    let new_runs: BTreeMap<_, _> = new.runs.iter().map(|r| (key(r), r)).collect();
    let mut changes = Vec::new();
    let change = |level: &str, v: &str, h: &str, metric: &str, o: Option<f64>, n: Option<f64>, note: &str| Change {
        level: level.into(),
        variant: v.into(),
        hand: h.into(),
        metric: metric.into(),
        old: o,
        new: n,
        change_pct: match (o, n) {
            (Some(o), Some(n)) => pct(o, n),
            _ => None,
        },
        note: note.into(),
    };
    for ((v, h), o) in &old_runs {
        let Some(n) = new_runs.get(&(v.clone(), h.clone())) else {
            changes.push(change(
                "run",
                v,
                h,
                "run",
                None,
                None,
                "run missing from the new report",
            ));
            continue;
        };
        if o.status != n.status {
            changes.push(change(
                "run",
                v,
                h,
                "status",
                None,
                None,
                &format!("status {} → {}", o.status.label(), n.status.label()),
            ));
        }
        if o.hash != n.hash {
            changes.push(change(
                "run",
                v,
                h,
                "parameters",
                None,
                None,
                "resolved parameters or model version changed",
            ));
        }
        for ((name, a), (_, b)) in metrics_of(o).into_iter().zip(metrics_of(n)) {
            match (a, b) {
                (Some(a), Some(b)) if moved(a, b, rel_tol) => {
                    changes.push(change("run", v, h, name, Some(a), Some(b), ""))
                }
                (Some(_), None) | (None, Some(_)) => {
                    changes.push(change("run", v, h, name, a, b, "value appeared or vanished"))
                }
                _ => {}
            }
        }
    }
    for (v, h) in new_runs.keys() {
        if !old_runs.contains_key(&(v.clone(), h.clone())) {
            changes.push(change("run", v, h, "run", None, None, "run new in this report"));
        }
    }
    // variant level: mean a_hv over the hands both reports have
    let mut by_variant: BTreeMap<String, (Vec<f64>, Vec<f64>)> = BTreeMap::new();
    for ((v, h), o) in &old_runs {
        if let (Some(n), Some(om)) = (new_runs.get(&(v.clone(), h.clone())), o.metrics.as_ref()) {
            if let Some(nm) = n.metrics.as_ref() {
                let e = by_variant.entry(v.clone()).or_default();
                e.0.push(om.a_hv);
                e.1.push(nm.a_hv);
            }
        }
    }
    for (v, (a, b)) in by_variant {
        let (ma, mb) = (
            a.iter().sum::<f64>() / a.len() as f64,
            b.iter().sum::<f64>() / b.len() as f64,
        );
        if moved(ma, mb, rel_tol) {
            changes.push(change("variant", &v, "", "a_hv_mean", Some(ma), Some(mb), ""));
        }
    }
    Ok(changes)
}
