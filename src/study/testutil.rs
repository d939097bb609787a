//! In-crate fixtures for the study layer's unit tests: a small plan built
//! from a study text in code (one hand, 20 ms runs, a baseline, a two-point
//! sweep `iso` and a single variant `cut`), its results from very short
//! runs computed in the test, a failed run, and helpers to read a built
//! section (its tables, its text), so that tests of the analysis and the
//! report need neither the binary nor files.

use crate::study::expand::{parse_study, plan as expand, Plan, RunSpec};
use crate::study::report::document::{Block, Document, Section, Table};
use crate::study::report::render::{Markdown, Renderer};
use crate::study::run::exec::compute;
use crate::study::run::result::{Outcome, RunResult, RunSettings};

/// The study of [`plan`]: one hand, 20 ms runs (10 ms window), the
/// baseline, a sweep of `grip.z_hz` over 20 and 40 Hz and one variant.
pub(crate) const STUDY: &str = "Study(title: \"t\", baseline: Baseline(preset: \"fixed-anvil\"), duration_s: 0.02, \
     window_s: 0.01, hands: [Preset(\"sample-1\")], \
     variants: [Variant(name: \"iso\", transforms: [], sweep: Some(Values(path: \"grip.z_hz\", values: [20, 40]))), \
     Variant(name: \"cut\", transforms: [RemoveAxialImpact])])";

/// The plan of a study text.
pub(crate) fn plan_of(text: &str) -> Plan {
    expand(parse_study(std::path::Path::new("t.ron"), text.into()).expect("the fixture parses")).expect("it expands")
}

/// The plan of [`STUDY`]: four runs (baseline, two sweep points, `cut`).
pub(crate) fn plan() -> Plan {
    plan_of(STUDY)
}

/// The run settings the study asks for.
pub(crate) fn settings(plan: &Plan) -> RunSettings {
    RunSettings {
        metrics: plan.file.study.metrics.clone(),
        daily_hours: plan.file.study.daily_hours,
        error_levels: plan.file.study.error_estimate.then_some(plan.file.study.error_levels),
        replicas: plan.file.study.replicas.as_ref().map(|r| r.plan()),
    }
}

/// Every run of `plan` computed (short runs: a fraction of a second each).
pub(crate) fn results(plan: &Plan) -> Vec<RunResult> {
    let s = settings(plan);
    plan.runs.iter().map(|r| compute(r, &s)).collect()
}

/// A run of `spec` that failed with `reason`.
pub(crate) fn failed(spec: &RunSpec, reason: &str) -> RunResult {
    RunResult {
        index: spec.index,
        variant: spec.variant.clone(),
        concept: spec.concept.clone(),
        hand: spec.hand.clone(),
        form: spec.form.clone(),
        swept: spec.swept.clone(),
        hash: String::new(),
        outcome: Outcome::Failed { reason: reason.into() },
        wall_s: 0.0,
        cached: false,
    }
}

/// The tables of a section, in order.
pub(crate) fn tables(sec: &Section) -> Vec<&Table> {
    sec.blocks
        .iter()
        .filter_map(|b| match b {
            Block::Table(t) => Some(t),
            _ => None,
        })
        .collect()
}

/// A section rendered as Markdown.
pub(crate) fn markdown(sec: Section) -> String {
    Markdown.render(&Document {
        title: "t".into(),
        sections: vec![sec],
    })
}

/// The plain text of a table cell.
pub(crate) fn cell(t: &Table, row: usize, col: usize) -> String {
    t.rows[row][col]
        .0
        .iter()
        .map(|s| match s {
            crate::study::report::document::Span::Plain(s)
            | crate::study::report::document::Span::Code(s)
            | crate::study::report::document::Span::Strong(s) => s.as_str(),
        })
        .collect()
}
