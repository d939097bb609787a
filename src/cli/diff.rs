//! `mitigate diff`: every number of two reports compared; by default the
//! changes a designer reads first (beyond their error bars), the rest
//! counted by family; `--all` lists every one.

use super::{InputError, EXIT_CHANGED};
use anyhow::Result;
use mitigate::study::store::diff::Change;
use std::collections::BTreeMap;
use std::path::PathBuf;

/// `diff --json`.
#[derive(serde::Serialize)]
struct DiffJson<'a> {
    changed: bool,
    rel_tol: f64,
    changes: &'a [Change],
}

/// At most this many changes are listed by default; the rest are counted.
const LISTED: usize = 100;
/// At most this many families of the rest are counted by name (so that the
/// default output stays under 160 lines whatever changed).
const FAMILIES: usize = 50;

pub fn diff(report: PathBuf, baseline: PathBuf, rel_tol: f64, json: bool, all: bool) -> Result<u8> {
    if !(rel_tol >= 0.0 && rel_tol.is_finite()) {
        return Err(InputError(format!("--rel-tol {rel_tol}: give a non-negative number")).into());
    }
    let changes = mitigate::study::store::diff::diff(&report, &baseline, rel_tol, &super::stderr_warnings())?;
    if json {
        println!(
            "{}",
            serde_json::to_string(&DiffJson {
                changed: !changes.is_empty(),
                rel_tol,
                changes: &changes
            })?
        );
    } else if changes.is_empty() {
        println!(
            "no change beyond {rel_tol} between {} and {}",
            report.display(),
            baseline.display()
        );
    } else if all {
        println!("{} changes beyond {rel_tol}:", changes.len());
        for c in &changes {
            println!("{}", line(c));
        }
    } else {
        print_default(&changes, rel_tol);
    }
    Ok(if changes.is_empty() { 0 } else { EXIT_CHANGED })
}

/// The changes beyond their error bars (at most [`LISTED`]), then the
/// others counted by family.
fn print_default(changes: &[Change], rel_tol: f64) {
    let (shown, rest): (Vec<&Change>, Vec<&Change>) = changes.iter().partition(|c| c.shown_by_default());
    println!(
        "{} changes beyond the tolerance {rel_tol}; {} of them in a report's or a variant's a_hv, or a run's status, \
         a_hv, Wh RMS or energy per blow, beyond its error bar (the runs' 95 % uncertainties in quadrature, where \
         the reports carry them):",
        changes.len(),
        shown.len()
    );
    for c in shown.iter().take(LISTED) {
        println!("{}", line(c));
    }
    if shown.len() > LISTED {
        println!("  … and {} more of these (--all lists them)", shown.len() - LISTED);
    }
    if rest.is_empty() {
        return;
    }
    let within = rest.iter().filter(|c| !c.beyond_error()).count();
    println!(
        "not listed: {} changes ({within} of them within their error bar), by family (--all lists every one, --json gives them as data):",
        rest.len()
    );
    let mut families: BTreeMap<String, (usize, Vec<&Change>)> = BTreeMap::new();
    for c in &rest {
        let f = families.entry(c.family()).or_default();
        f.0 += 1;
        f.1.push(c);
    }
    let mut families: Vec<(String, (usize, Vec<&Change>))> = families.into_iter().collect();
    families.sort_by(|a, b| b.1 .0.cmp(&a.1 .0).then_with(|| a.0.cmp(&b.0)));
    for (family, (n, members)) in families.iter().take(FAMILIES) {
        // a parameter changed alike in every run: its values once
        let alike = members
            .windows(2)
            .all(|w| (w[0].old, w[0].new, &w[0].note) == (w[1].old, w[1].new, &w[1].note));
        let values = if alike && family.starts_with("params.") {
            format!(" ({} → {} in each)", value(members[0].old), value(members[0].new))
        } else {
            String::new()
        };
        println!("  {n:>6} × {family}{values}");
    }
    if families.len() > FAMILIES {
        println!("  … and {} more families", families.len() - FAMILIES);
    }
}

fn value(x: Option<f64>) -> String {
    x.map(|v| format!("{v:.6}")).unwrap_or_else(|| "-".into())
}

/// One change as a line: where, what, old → new, the change and its error bar.
fn line(c: &Change) -> String {
    let err = match (c.error, c.old, c.new) {
        (Some(e), Some(o), Some(_)) if o != 0.0 => format!(" ± {:.2} %", 100.0 * e / o.abs()),
        (Some(e), ..) => format!(" ± {e:.6}"),
        _ => String::new(),
    };
    let at = format!(
        "  {:<7} {} {} {}",
        c.level,
        if c.variant.is_empty() { "-" } else { &c.variant },
        if c.hand.is_empty() { "-" } else { &c.hand },
        c.metric
    );
    if c.old.is_none() && c.new.is_none() {
        // a text that changed, or a run that appeared or vanished: what the note says
        return format!("{at}: {}", c.note);
    }
    format!(
        "{at}: {} → {} {}{err}{}",
        value(c.old),
        value(c.new),
        c.change_pct.map(|p| format!("{p:+.2} %")).unwrap_or_default(),
        if c.note.is_empty() {
            String::new()
        } else {
            format!("  ({})", c.note)
        }
    )
}
