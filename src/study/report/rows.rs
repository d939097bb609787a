//! The ranking's rows as the report's sections read them (from
//! `ranking.csv`'s frame): one place for the column-to-field mapping, below
//! the writers of one-form and many-form reports alike.

use crate::study::report::tables::{bool_column, f64_column, str_column};
use crate::study::store::columns::ranking as K;
use crate::study::StudyError;
use polars::prelude::DataFrame;

/// The ranking's rows as the report reads them.
#[derive(Debug, Clone, Default)]
pub(crate) struct RankRow {
    pub(crate) rank: Option<u32>,
    pub(crate) variant: String,
    pub(crate) concept: String,
    pub(crate) reference: String,
    pub(crate) a_hv: Option<f64>,
    pub(crate) red: Option<f64>,
    pub(crate) red_min: Option<f64>,
    pub(crate) red_max: Option<f64>,
    pub(crate) red_axes: [Option<f64>; 3],
    pub(crate) a8: Option<f64>,
    pub(crate) blow: Option<f64>,
    pub(crate) tightening_ratio: Option<f64>,
    pub(crate) tightening_ratio_min: Option<f64>,
    pub(crate) energy: Option<f64>,
    pub(crate) peak_torque: Option<f64>,
    pub(crate) time_to_target: Option<f64>,
    pub(crate) flag: bool,
    pub(crate) criterion: String,
    pub(crate) pareto: bool,
    /// Error bar of the a_hv reduction, percentage points.
    pub(crate) red_err: Option<f64>,
    /// The variant it cannot be told from at this step.
    pub(crate) within_error_of: Option<String>,
    /// What the a_hv change says, with replicas (`removes`, `adds`,
    /// `no-effect`, `unresolved`), and the replicas an unresolved one needs.
    pub(crate) verdict: Option<String>,
    pub(crate) replicas_needed: Option<u32>,
}

pub(crate) fn rank_rows(ranking: &DataFrame) -> Result<Vec<RankRow>, StudyError> {
    let ranks: Vec<Option<u32>> = ranking.column(K::RANK)?.u32()?.iter().collect();
    let names = str_column(ranking, K::VARIANT)?;
    let concepts = str_column(ranking, K::CONCEPT)?;
    let references = str_column(ranking, K::REFERENCE)?;
    let criteria = str_column(ranking, K::TIGHTENING_CRITERION)?;
    let col = |n: &str| f64_column(ranking, n);
    let (a, red, rmin, rmax) = (
        col(K::A_HV_MEAN)?,
        col(K::A_HV_REDUCTION_PCT)?,
        col(K::A_HV_REDUCTION_MIN_PCT)?,
        col(K::A_HV_REDUCTION_MAX_PCT)?,
    );
    let (rx, ry, rz) = (
        col(K::REDUCTION_PCT[0])?,
        col(K::REDUCTION_PCT[1])?,
        col(K::REDUCTION_PCT[2])?,
    );
    let (a8, blow, tr) = (col(K::A8_MEAN)?, col(K::BLOW_RATE_HZ_MEAN)?, col(K::TIGHTENING_RATIO)?);
    let flags = bool_column(ranking, K::TIGHTENING_FLAG)?;
    let pareto = bool_column(ranking, K::PARETO)?;
    let red_err = col(K::A_HV_REDUCTION_ERR_PCT)?;
    let within = bool_column(ranking, K::WITHIN_ERROR)?;
    let within_of = str_column(ranking, K::WITHIN_ERROR_OF)?;
    let verdicts: Vec<Option<String>> = ranking
        .column(K::VERDICT)?
        .str()?
        .iter()
        .map(|s| s.map(str::to_string))
        .collect();
    let needed: Vec<Option<u32>> = ranking.column(K::REPLICAS_NEEDED)?.u32()?.iter().collect();
    let (trmin, energy, peak, ttt) = (
        col(K::TIGHTENING_RATIO_MIN)?,
        col(K::ENERGY_PER_BLOW_J_MEAN)?,
        col(K::PEAK_TORQUE_NM_MEAN)?,
        col(K::TIME_TO_TARGET_S_MEAN)?,
    );
    Ok((0..names.len())
        .map(|i| RankRow {
            rank: ranks[i],
            variant: names[i].clone(),
            concept: concepts[i].clone(),
            reference: references[i].clone(),
            a_hv: a[i],
            red: red[i],
            red_min: rmin[i],
            red_max: rmax[i],
            red_axes: [rx[i], ry[i], rz[i]],
            a8: a8[i],
            blow: blow[i],
            tightening_ratio: tr[i],
            tightening_ratio_min: trmin[i],
            energy: energy[i],
            peak_torque: peak[i],
            time_to_target: ttt[i],
            flag: flags[i],
            criterion: criteria[i].clone(),
            pareto: pareto[i],
            red_err: red_err[i],
            within_error_of: within[i].then(|| within_of[i].clone()),
            verdict: verdicts[i].clone(),
            replicas_needed: needed[i],
        })
        .collect())
}
