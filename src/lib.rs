//! `mitigate`: hand-arm vibration mitigation studies on the low-order
//! bond-graph impact-wrench model. See ARCHITECTURE.md for the layers.

// Index loops over the three axes (and two anvil teeth) read like the
// equations they implement; iterator chains over zipped arrays would not.
#![allow(clippy::needless_range_loop)]

pub mod arm;
pub mod convergence;
pub mod declaration;
pub mod error;
pub mod hold;
pub mod lanes;
pub mod mechanism;
pub mod metrics;
pub mod model;
pub mod params;
pub mod parquet_check;
pub mod presets;
pub mod process;
pub mod record;
pub mod sensitivity;
pub mod simulation;
pub mod study;
pub mod text;
pub mod trajectory;
pub mod uncertainty;
pub mod validation;
