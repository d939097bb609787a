//! The study's tables with polars: one row per run, and the ranking (a
//! group-by over the hand population joined against the baseline).

use super::expand::{Plan, BASELINE};
use super::result::{RunResult, STATUS_OK};
use super::spec::RankBy;
use super::StudyError;
use crate::metrics::AXES;
use crate::metrics::{Spectra, Spectrum, Xyz};
use polars::prelude::*;

fn f64_col(name: &str, v: Vec<Option<f64>>) -> Column {
    Column::new(name.into(), v)
}

/// One row per run: identity, status, metrics (m/s² and g), exposure,
/// tightening proxy and the swept parameter values.
pub fn runs_frame(plan: &Plan, results: &[RunResult]) -> Result<DataFrame, StudyError> {
    let n = results.len();
    let mut cols: Vec<Column> = vec![
        Column::new("run".into(), results.iter().map(|r| r.index as u32).collect::<Vec<_>>()),
        Column::new(
            "variant".into(),
            results.iter().map(|r| r.variant.clone()).collect::<Vec<_>>(),
        ),
        Column::new(
            "concept".into(),
            results.iter().map(|r| r.concept.clone()).collect::<Vec<_>>(),
        ),
        Column::new(
            "hand".into(),
            results.iter().map(|r| r.hand.clone()).collect::<Vec<_>>(),
        ),
        Column::new(
            "status".into(),
            results.iter().map(|r| r.status_label().to_string()).collect::<Vec<_>>(),
        ),
        Column::new(
            "reason".into(),
            results
                .iter()
                .map(|r| r.reason().map(str::to_string))
                .collect::<Vec<_>>(),
        ),
    ];
    let metric = |f: &dyn Fn(&crate::metrics::Metrics) -> f64| -> Vec<Option<f64>> {
        results.iter().map(|r| r.metrics().map(f)).collect()
    };
    let per_axis =
        |cols: &mut Vec<Column>, prefix: &str, suffix: &str, get: &dyn Fn(&crate::metrics::Metrics) -> Xyz| {
            for (k, a) in AXES.iter().enumerate() {
                cols.push(f64_col(
                    &format!("{prefix}_{a}{suffix}"),
                    metric(&|m| get(m).to_array()[k]),
                ));
            }
        };
    per_axis(&mut cols, "wh_rms", "", &|m| m.wh_rms);
    cols.push(f64_col("a_hv", metric(&|m| m.a_hv)));
    per_axis(&mut cols, "wh_rms", "_g", &|m| m.wh_rms_g);
    cols.push(f64_col("a_hv_g", metric(&|m| m.a_hv_g)));
    per_axis(&mut cols, "unweighted_rms", "", &|m| m.unweighted_rms);
    per_axis(&mut cols, "peak", "", &|m| m.peak);
    cols.push(f64_col("a8", metric(&|m| m.exposure.a8)));
    cols.push(f64_col("points", metric(&|m| m.exposure.points)));
    cols.push(f64_col("time_to_eav_h", metric(&|m| m.exposure.time_to_eav_h)));
    cols.push(f64_col("time_to_elv_h", metric(&|m| m.exposure.time_to_elv_h)));
    for (k, a) in AXES.iter().enumerate() {
        cols.push(f64_col(
            &format!("peak_hz_{a}"),
            metric(&|m| {
                [&m.peaks_hz.x, &m.peaks_hz.y, &m.peaks_hz.z][k]
                    .first()
                    .copied()
                    .unwrap_or(f64::NAN)
            }),
        ));
    }
    cols.push(f64_col(
        "blow_rate_hz",
        results.iter().map(|r| r.tightening().map(|t| t.blow_rate_hz)).collect(),
    ));
    cols.push(f64_col(
        "anvil_impulse",
        results
            .iter()
            .map(|r| r.tightening().map(|t| t.anvil_impulse))
            .collect(),
    ));
    for path in &plan.swept_paths {
        cols.push(f64_col(
            path.as_str(),
            results
                .iter()
                .map(|r| r.swept.iter().find(|(p, _)| p == path).map(|(_, v)| *v))
                .collect(),
        ));
    }
    cols.push(Column::new(
        "hash".into(),
        results.iter().map(|r| r.hash.clone()).collect::<Vec<_>>(),
    ));
    Ok(DataFrame::new(n, cols)?)
}

/// One row per variant, ranked by the study's metric (mean over hands,
/// lower is better), with reductions against the baseline per hand and the
/// tightening check.
pub fn ranking_frame(
    plan: &Plan,
    runs: &DataFrame,
    rank_by: RankBy,
    tolerance_pct: f64,
) -> Result<DataFrame, StudyError> {
    let order = DataFrame::new(
        plan.variants.len(),
        vec![
            Column::new(
                "variant".into(),
                plan.variants.iter().map(|v| v.name.clone()).collect::<Vec<_>>(),
            ),
            Column::new("order".into(), (0..plan.variants.len() as u32).collect::<Vec<_>>()),
        ],
    )?;
    let ok = runs.clone().lazy().filter(col("status").eq(lit(STATUS_OK)));
    let base = ok.clone().filter(col("variant").eq(lit(BASELINE))).select([
        col("hand"),
        col("a_hv").alias("base_a_hv"),
        col("wh_rms_x").alias("base_x"),
        col("wh_rms_y").alias("base_y"),
        col("wh_rms_z").alias("base_z"),
        col("anvil_impulse").alias("base_impulse"),
        col("blow_rate_hz").alias("base_blow"),
    ]);
    let reduction = |v: &str, b: &str| lit(100.0) * (lit(1.0) - col(v) / col(b));
    let joined = ok
        .join(base, [col("hand")], [col("hand")], JoinArgs::new(JoinType::Inner))
        .with_columns([
            reduction("a_hv", "base_a_hv").alias("red"),
            reduction("wh_rms_x", "base_x").alias("red_x"),
            reduction("wh_rms_y", "base_y").alias("red_y"),
            reduction("wh_rms_z", "base_z").alias("red_z"),
            (col("anvil_impulse") / col("base_impulse")).alias("impulse_ratio"),
            (col("blow_rate_hz") / col("base_blow")).alias("blow_ratio"),
        ]);
    let metric = rank_by.column();
    let agg = joined.group_by([col("variant")]).agg([
        col("concept").first().alias("concept"),
        col("hand").count().alias("n_hands"),
        col(metric).mean().alias("rank_metric"),
        col("a_hv").mean().alias("a_hv_mean"),
        col("wh_rms_x").mean().alias("wh_rms_x_mean"),
        col("wh_rms_y").mean().alias("wh_rms_y_mean"),
        col("wh_rms_z").mean().alias("wh_rms_z_mean"),
        col("red").mean().alias("a_hv_reduction_pct"),
        col("red").min().alias("a_hv_reduction_min_pct"),
        col("red").max().alias("a_hv_reduction_max_pct"),
        col("red_x").mean().alias("reduction_x_pct"),
        col("red_y").mean().alias("reduction_y_pct"),
        col("red_z").mean().alias("reduction_z_pct"),
        col("a8").mean().alias("a8_mean"),
        col("points").mean().alias("points_mean"),
        col("blow_rate_hz").mean().alias("blow_rate_hz_mean"),
        col("anvil_impulse").mean().alias("anvil_impulse_mean"),
        col("impulse_ratio").mean().alias("tightening_ratio"),
        col("blow_ratio").mean().alias("blow_rate_ratio"),
    ]);
    let failed = runs.clone().lazy().group_by([col("variant")]).agg([col("status")
        .neq(lit(STATUS_OK))
        .cast(DataType::UInt32)
        .sum()
        .alias("n_failed")]);
    let limit = 1.0 - tolerance_pct / 100.0;
    let ranked = order
        .lazy()
        .join(agg, [col("variant")], [col("variant")], JoinArgs::new(JoinType::Left))
        .join(
            failed,
            [col("variant")],
            [col("variant")],
            JoinArgs::new(JoinType::Left),
        )
        .with_columns([
            col("tightening_ratio")
                .lt(lit(limit))
                .or(col("blow_rate_ratio").lt(lit(limit)))
                .fill_null(lit(false))
                .alias("tightening_flag"),
            when(
                col("tightening_ratio")
                    .lt(lit(limit))
                    .and(col("blow_rate_ratio").lt(lit(limit))),
            )
            .then(lit("anvil impulse and blow rate"))
            .when(col("tightening_ratio").lt(lit(limit)))
            .then(lit("anvil impulse"))
            .when(col("blow_rate_ratio").lt(lit(limit)))
            .then(lit("blow rate"))
            .otherwise(lit(""))
            .alias("tightening_criterion"),
            (lit(1.0) - col("a_hv_reduction_pct") / lit(100.0)).alias("a_hv_ratio"),
        ])
        .sort(
            ["rank_metric", "order"],
            SortMultipleOptions::default()
                .with_nulls_last(true)
                .with_maintain_order(true),
        )
        .with_row_index("rank", Some(1))
        .with_columns([when(col("rank_metric").is_null())
            .then(lit(NULL).cast(DataType::UInt32))
            .otherwise(col("rank").cast(DataType::UInt32))
            .alias("rank")])
        .select([
            col("rank"),
            col("variant"),
            col("concept"),
            col("n_hands").fill_null(lit(0u32)),
            col("n_failed"),
            col("rank_metric").alias(format!("{metric}_mean_rank")),
            col("a_hv_mean"),
            col("a_hv_ratio"),
            col("a_hv_reduction_pct"),
            col("a_hv_reduction_min_pct"),
            col("a_hv_reduction_max_pct"),
            col("reduction_x_pct"),
            col("reduction_y_pct"),
            col("reduction_z_pct"),
            col("wh_rms_x_mean"),
            col("wh_rms_y_mean"),
            col("wh_rms_z_mean"),
            col("a8_mean"),
            col("points_mean"),
            col("blow_rate_hz_mean"),
            col("anvil_impulse_mean"),
            col("tightening_ratio"),
            col("blow_rate_ratio"),
            col("tightening_flag"),
            col("tightening_criterion"),
        ])
        .collect()?;
    Ok(ranked)
}

/// Every run's amplitude spectra in long form: one row per run, axis and
/// bin (`run`, `variant`, `hand`, `axis`, `df_hz`, `bin`, `frequency_hz`,
/// `amplitude` in m/s²).
pub fn spectra_frame(results: &[RunResult]) -> Result<DataFrame, StudyError> {
    let (mut run, mut variant, mut hand, mut axis) = (vec![], vec![], vec![], vec![]);
    let (mut df, mut bin, mut freq, mut amp) = (vec![], vec![], vec![], vec![]);
    for r in results {
        let Some(sp) = r.spectra() else { continue };
        for (k, a) in AXES.iter().enumerate() {
            let s = sp.axis(k);
            for (b, v) in s.amplitude.iter().enumerate() {
                run.push(r.index as u32);
                variant.push(r.variant.clone());
                hand.push(r.hand.clone());
                axis.push(a.to_string());
                df.push(s.df);
                bin.push(b as u32);
                freq.push(s.frequency(b));
                amp.push(*v);
            }
        }
    }
    let n = run.len();
    Ok(DataFrame::new(
        n,
        vec![
            Column::new("run".into(), run),
            Column::new("variant".into(), variant),
            Column::new("hand".into(), hand),
            Column::new("axis".into(), axis),
            Column::new("df_hz".into(), df),
            Column::new("bin".into(), bin),
            Column::new("frequency_hz".into(), freq),
            Column::new("amplitude".into(), amp),
        ],
    )?)
}

/// Reads `spectra.parquet` back: the spectra of each run, by run index.
pub fn read_spectra(path: &std::path::Path) -> Result<std::collections::BTreeMap<usize, Spectra>, StudyError> {
    let f = std::fs::File::open(path).map_err(|e| StudyError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    })?;
    let df = ParquetReader::new(f).finish()?;
    let run: Vec<Option<u32>> = df.column("run")?.u32()?.iter().collect();
    let axis = str_column(&df, "axis")?;
    let dfs = f64_column(&df, "df_hz")?;
    let amp = f64_column(&df, "amplitude")?;
    let mut out: std::collections::BTreeMap<usize, [Spectrum; 3]> = Default::default();
    for i in 0..df.height() {
        let (Some(r), Some(d), Some(a)) = (run[i], dfs[i], amp[i]) else {
            return Err(StudyError::Merge(format!(
                "{}: row {i} has an empty cell",
                path.display()
            )));
        };
        let k = AXES
            .iter()
            .position(|x| *x == axis[i])
            .ok_or_else(|| StudyError::Merge(format!("{}: row {i} has axis `{}`", path.display(), axis[i])))?;
        let e = out.entry(r as usize).or_insert_with(|| {
            std::array::from_fn(|_| Spectrum {
                df: d,
                amplitude: vec![],
            })
        });
        e[k].df = d;
        e[k].amplitude.push(a);
    }
    Ok(out.into_iter().map(|(k, [x, y, z])| (k, Spectra { x, y, z })).collect())
}

/// Writes a frame as CSV.
pub fn write_csv(df: &mut DataFrame, path: &std::path::Path) -> Result<(), StudyError> {
    let mut f = std::fs::File::create(path).map_err(|e| write_err(path, e))?;
    CsvWriter::new(&mut f).include_header(true).finish(df)?;
    Ok(())
}

/// Writes a frame as Parquet.
pub fn write_parquet(df: &mut DataFrame, path: &std::path::Path) -> Result<(), StudyError> {
    let f = std::fs::File::create(path).map_err(|e| write_err(path, e))?;
    ParquetWriter::new(f).finish(df)?;
    Ok(())
}

fn write_err(path: &std::path::Path, e: std::io::Error) -> StudyError {
    StudyError::Write {
        path: path.display().to_string(),
        message: e.to_string(),
    }
}

/// Column of a frame as f64 options.
pub fn f64_column(df: &DataFrame, name: &str) -> Result<Vec<Option<f64>>, StudyError> {
    Ok(df.column(name)?.f64()?.iter().collect())
}

/// Column of a frame as strings.
pub fn str_column(df: &DataFrame, name: &str) -> Result<Vec<String>, StudyError> {
    Ok(df
        .column(name)?
        .str()?
        .iter()
        .map(|s| s.unwrap_or_default().to_string())
        .collect())
}
