//! What a study costs, counted from its file before anything is expanded:
//! each variant's transforms probed once, its runs costed in the batches the
//! executor forms (by their model structure), and what sizes memory or time
//! beyond the runs (a design's analysis, a calibration's starting grid, the
//! swept dimensions); refused when it does not fit in the machine.

use crate::params::{ParamPath, Params};
use crate::study::expand::budget::{machine_memory_bytes, machine_threads, sweep_points, Estimate, Shape};
use crate::study::expand::hands::apply_located;
use crate::study::expand::read::StudyFile;
use crate::study::expand::run_list::StudyKind;
use crate::study::expand::spec::{Variant, BASELINE};
use crate::study::expand::sweeps::swept_ranges;
use crate::study::expand::{budget, spec};
use crate::study::StudyError;

/// Each variant's transforms applied once to the baseline, so that a bad
/// one is reported at its location before anything is expanded.
pub(super) fn variant_probes(file: &StudyFile, base: &Params) -> Result<Vec<Params>, StudyError> {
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
pub(super) fn form_probes(file: &StudyFile, base: &Params) -> Vec<Params> {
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
pub(super) struct Cost {
    /// Variants with the baseline (each sweep point counts).
    pub(super) variant_count: u128,
    /// Variants × hands.
    pub(super) planned_runs: u128,
    pub(super) estimate: Estimate,
}

/// One population the study runs on for its cost: the base parameters (the
/// baseline's, or a form's), each variant's probe there and its hands.
pub(super) struct Costed<'a> {
    pub(super) base: &'a Params,
    pub(super) probes: Vec<Params>,
    pub(super) hands: usize,
    /// A form's population: people who run its baseline only (no paths,
    /// no step-bias check).
    pub(super) population: usize,
}

/// The study's size and cost estimate, refused when it does not fit in the
/// machine's memory.
pub(super) fn study_cost(
    file: &StudyFile,
    kind: &StudyKind,
    costed: &[Costed],
    hands: usize,
) -> Result<Cost, StudyError> {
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
    // steps of a configuration per step of one run: its replicas (and their
    // dt/2 reruns where the step bias is checked), or the error estimate's levels
    let factor_of = |p: &Params, variant: &str| match &s.replicas {
        Some(r) => budget::replica_factor(r, p, variant),
        None => factor,
    };
    let mut work = budget::Work::new(crate::model::lane_width());
    let mut extra = budget::Extra::default();
    match kind.calibration() {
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
            // (replicated: replica 0 alone, the other replicas in lanes)
            let apart = |p: &Params, variant: &str| match &s.replicas {
                Some(_) => p.steps() as f64 * (budget::PATH_COST + factor_of(p, variant) - 1.0),
                None => p.steps() as f64 * factor * budget::PATH_COST,
            };
            for c in costed {
                let h = c.hands as u128;
                if s.paths.decomposes(BASELINE) {
                    work.add_apart(c.base, apart(c.base, BASELINE), h, 1);
                } else {
                    work.add(c.base, c.base.steps() as f64 * factor_of(c.base, BASELINE), h);
                }
                for ((n, p), v) in counts.iter().zip(&c.probes).zip(&s.variants) {
                    if s.paths.decomposes(&v.name) {
                        work.add_apart(p, apart(p, &v.name), n.saturating_mul(h), 1);
                    } else {
                        add_variant_runs(&mut work, v, p, *n, h, factor_of(p, &v.name));
                    }
                }
                if c.population > 0 {
                    // in the baseline's batches where they share its structure
                    let replicas = s.replicas.as_ref().map_or(factor, |r| r.count as f64);
                    work.add(c.base, c.base.steps() as f64 * replicas, c.population as u128);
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::expand::tests::{parse, BASE};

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
}
