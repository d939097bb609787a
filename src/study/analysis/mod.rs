//! Measuring a study: the measurements it is compared with, validation and
//! the calibration search, the sensitivity analysis of a design, the
//! Pareto front of vibration against tightening, and where the vibration
//! comes from (the transfer paths).

pub mod calibrate;
pub mod changes;
pub mod global;
pub mod measure;
pub mod mechanism;
pub mod minimize;
pub mod optimize;
pub mod pareto;
pub mod sensitivity;
pub mod surrogate;
pub mod transfer;
