//! Measurements of a study: the measured Wh RMS per axis of each sample,
//! given in the study file or analysed from a measured record (read and
//! analysed once, before anything runs), with the record's spectra.

use crate::metrics::{Spectra, Spectrum};
use crate::study::expand::spec::Measurement;
use crate::study::expand::Plan;
use crate::study::StudyError;
use std::path::PathBuf;

fn record_path(plan: &Plan, rel: &str) -> PathBuf {
    plan.file
        .path
        .parent()
        .map(|d| d.join(rel))
        .unwrap_or_else(|| PathBuf::from(rel))
}

fn analyzed(plan: &Plan, rel: &str) -> Result<(crate::metrics::Metrics, crate::metrics::Spectra), StudyError> {
    let path = record_path(plan, rel);
    let s = &plan.file.study;
    crate::record::analyze(&path, Some(s.window_s), s.daily_hours, s.metrics.clone())
        .map(|(m, spectra, _)| (m, spectra))
        .map_err(|e| plan.file.error_at(rel, 0, e.to_string()))
}

/// A measured sample: its Wh RMS per axis (g, given or from its record) and,
/// when it has a record, the record's spectra.
#[derive(Debug, Clone, PartialEq)]
pub struct Measured {
    pub g: [f64; 3],
    pub spectra: Option<Spectra>,
}

fn measure(plan: &Plan, m: &Measurement) -> Result<Measured, StudyError> {
    let given = [m.x_g, m.y_g, m.z_g];
    let analysed = m.record.as_ref().map(|rel| analyzed(plan, rel)).transpose()?;
    let g = match &analysed {
        Some((metrics, _)) => {
            let w = metrics.wh_rms_g.to_array();
            [0, 1, 2].map(|k| given[k].unwrap_or(w[k]))
        }
        None if given.iter().all(Option::is_some) => given.map(|v| v.expect("checked")),
        None => {
            return Err(plan.file.error_at(
                &m.name,
                0,
                format!("measurement `{}` needs x_g, y_g and z_g, or a record", m.name),
            ))
        }
    };
    if let Some(v) = g.iter().find(|v| v.is_nan() || **v <= 0.0) {
        return Err(plan.file.error_at(
            &m.name,
            0,
            format!("measurement `{}` has a non-positive RMS {v} g", m.name),
        ));
    }
    Ok(Measured {
        g,
        spectra: analysed.map(|(_, s)| s),
    })
}

/// Reads and analyses the study's measurements (each record once), checking
/// them before anything runs.
pub fn load(plan: &Plan) -> Result<Vec<Measured>, StudyError> {
    plan.file.study.measurements.iter().map(|m| measure(plan, m)).collect()
}

/// Measured spectra (records only) for axis `k`, labelled.
pub fn measured_spectra(plan: &Plan, measured: &[Measured], k: usize) -> Vec<(String, Spectrum)> {
    plan.file
        .study
        .measurements
        .iter()
        .zip(measured)
        .filter_map(|(m, d)| {
            d.spectra
                .as_ref()
                .map(|s| (format!("measured {}", m.name), s.axis(k).clone()))
        })
        .collect()
}
