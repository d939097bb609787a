//! `mitigate analyze`: the metrics of a measured (or simulated) record.

use super::metrics::{metrics_config, print_metrics, MetricArgs};
use anyhow::Result;
use clap::Args;
use mitigate::metrics::Metrics;
use std::path::PathBuf;

#[derive(Args)]
pub struct AnalyzeArgs {
    /// Record with columns t, accel_x, accel_y, accel_z (CSV or Parquet).
    file: PathBuf,
    /// Window at the end of the record, s (default: the record after its
    /// first 0.5 s, the model's settling time; a record shorter than 1 s,
    /// its second half).
    #[arg(long)]
    window: Option<f64>,
    #[command(flatten)]
    metrics: MetricArgs,
}

/// `analyze --json`: the record, then its metrics.
#[derive(serde::Serialize)]
struct AnalyzeJson<'a> {
    file: String,
    samples: u64,
    #[serde(flatten)]
    metrics: &'a Metrics,
}

pub fn analyze(a: AnalyzeArgs) -> Result<u8> {
    let cfg = metrics_config(&a.metrics)?;
    let (m, _, info) = mitigate::record::analyze(&a.file, a.window, a.metrics.daily_hours, cfg)?;
    let fs = info.sample_rate();
    if a.metrics.json {
        let v = AnalyzeJson {
            file: a.file.display().to_string(),
            samples: info.samples,
            metrics: &m,
        };
        println!("{}", serde_json::to_string(&v)?);
    } else {
        println!("{}: {} samples at {:.0} Hz", a.file.display(), info.samples, fs);
        let why = match a.window {
            Some(_) => "as --window gave".to_string(),
            None => format!("{}; --window to choose", mitigate::record::default_window(&info).1),
        };
        println!("window: the last {:.3} s, {why}", m.window_s);
        print_metrics(&m);
    }
    Ok(0)
}
