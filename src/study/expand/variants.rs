//! The study's variants expanded: the baseline first, then each variant's
//! points in file order (its sweep's values, its design's rows, or the
//! variant alone), each named and with the transforms that make it; the one
//! sensitivity design a study may hold; the swept parameter paths.

use crate::params::ParamPath;
use crate::study::expand::designs::{design_points, design_rows};
use crate::study::expand::read::StudyFile;
use crate::study::expand::run_list::{baseline_name, Design, Point, VariantInfo};
use crate::study::expand::spec::{Sweep, Transform, Variant, BASELINE};
use crate::study::expand::sweeps::{check_distinct, check_sweep, expand_sweep, sampled_points};
use crate::study::format;
use crate::study::StudyError;

/// The study's variants expanded: the baseline first, then each variant's
/// points in file order, with the transforms that make each.
pub(super) struct Expanded {
    pub(super) variants: Vec<VariantInfo>,
    /// Per variant (parallel to `variants`): its transforms, then its point's `Set`s.
    pub(super) transforms: Vec<Vec<Transform>>,
    pub(super) design: Option<Design>,
    pub(super) warnings: Vec<String>,
}

/// Every variant expanded into its points (`sample`: at most this many per
/// sweep, for a sampled check), each sweep checked first.
pub(super) fn expand_variants(file: &StudyFile, sample: Option<usize>) -> Result<Expanded, StudyError> {
    let mut out = Expanded {
        variants: vec![VariantInfo {
            name: BASELINE.into(),
            concept: BASELINE.into(),
            description: "the baseline configuration, no mitigation".into(),
            swept: vec![],
            reference: BASELINE.into(),
        }],
        transforms: vec![vec![]],
        design: None,
        warnings: vec![],
    };
    let mut design_concept: Option<&str> = None;
    for v in &file.study.variants {
        if let Some(sw) = &v.sweep {
            check_sweep(file, &v.name, sw)?;
            check_one_design(file, v, sw, &mut design_concept)?;
            out.warnings.extend(sobol_warning(v, sw));
        }
        let (points, is_design) = variant_points(file, v, sample, &mut out.design)?;
        for (k, point) in points.into_iter().enumerate() {
            let name = point_name(v, k, &point, is_design);
            let mut ts = v.transforms.clone();
            ts.extend(point.iter().map(|(path, value)| Transform::Set {
                path: path.clone(),
                value: *value,
            }));
            out.variants.push(VariantInfo {
                name,
                concept: v.name.clone(),
                description: v.description.clone(),
                swept: point,
                reference: v.reference.clone().unwrap_or_else(baseline_name),
            });
            out.transforms.push(ts);
        }
    }
    Ok(out)
}

/// A study holds one sensitivity design: `seen` is the variant that has it.
fn check_one_design<'a>(
    file: &StudyFile,
    v: &'a Variant,
    sw: &Sweep,
    seen: &mut Option<&'a str>,
) -> Result<(), StudyError> {
    if !sw.is_design() {
        return Ok(());
    }
    if let Some(d) = seen {
        return Err(file.error_at(
            &v.name,
            0,
            format!(
                "variant `{}`: a study holds one sensitivity design and `{d}` has one already; split the study",
                v.name
            ),
        ));
    }
    *seen = Some(&v.name);
    Ok(())
}

/// The warning for a Sobol' design whose size is not a power of two.
fn sobol_warning(v: &Variant, sw: &Sweep) -> Option<String> {
    match sw {
        Sweep::Sobol { n, .. } if !n.is_power_of_two() => Some(format!(
            "variant `{}`: Sobol n = {n} is not a power of two; the Sobol' sequence balances its points only at powers of two (use {})",
            v.name,
            n.next_power_of_two()
        )),
        _ => None,
    }
}

/// A variant's points (one empty point when it is not swept) and whether
/// they are a sensitivity design's rows (then `design` records it).
fn variant_points(
    file: &StudyFile,
    v: &Variant,
    sample: Option<usize>,
    design: &mut Option<Design>,
) -> Result<(Vec<Point>, bool), StudyError> {
    Ok(match (&v.sweep, sample) {
        (None, _) => (vec![vec![]], false),
        (Some(sw), Some(per_sweep)) => (sampled_points(file, &v.name, sw, per_sweep)?, false),
        (Some(sw), None) if sw.is_design() => {
            let unit = design_rows(file, sw)?;
            let points = design_points(sw, &unit);
            *design = Some(Design {
                concept: v.name.clone(),
                sweep: sw.clone(),
                unit,
                variants: (0..points.len()).map(|k| design_name(&v.name, k)).collect(),
            });
            (points, true)
        }
        (Some(sw), None) => {
            let points = expand_sweep(file, sw)?;
            check_distinct(file, &v.name, &points)?;
            (points, false)
        }
    })
}

/// The name of a variant's `k`-th point: the variant's own name when it is
/// not swept, its design row, or its swept values (`name[leaf=value,…]`).
fn point_name(v: &Variant, k: usize, point: &Point, is_design: bool) -> String {
    if is_design {
        design_name(&v.name, k)
    } else if point.is_empty() {
        v.name.clone()
    } else {
        let args: Vec<String> = point
            .iter()
            .map(|(p, x)| format!("{}={}", p.leaf(), format::round_trip(*x)))
            .collect();
        format!("{}[{}]", v.name, args.join(","))
    }
}

/// The swept parameter paths of all variants, in first-seen order.
pub(super) fn swept_paths(variants: &[VariantInfo]) -> Vec<ParamPath> {
    let mut swept_paths: Vec<ParamPath> = Vec::new();
    for v in variants {
        for (p, _) in &v.swept {
            if !swept_paths.contains(p) {
                swept_paths.push(p.clone());
            }
        }
    }
    swept_paths
}

/// Name of the `k`-th point of a sensitivity design (its row in run order).
fn design_name(concept: &str, k: usize) -> String {
    format!("{concept}#{k:05}")
}
