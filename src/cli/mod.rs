//! The command line: the commands and their flags (clap), one file per
//! command with its flags, its body and its printing. `main.rs` parses,
//! dispatches and maps errors to exit codes; everything else is here.

pub mod analyze;
pub mod check;
pub mod diff;
pub mod hands;
pub mod metrics;
pub mod presets;
pub mod run;
pub mod simulate;

use clap::{Parser, Subcommand};
use std::path::PathBuf;

use analyze::AnalyzeArgs;
use run::RunArgs;
use simulate::SimulateArgs;

/// Where the library's warnings go: each printed on stderr as it happens.
pub fn stderr_warnings() -> mitigate::study::warning::Warn {
    mitigate::study::warning::Warn::to(|w| eprintln!("{w}"))
}

pub const EXIT_CHANGED: u8 = 1;
pub const EXIT_INPUT: u8 = 2;
pub const EXIT_RUNS_FAILED: u8 = 3;
pub const EXIT_RUNTIME: u8 = 4;
pub const EXIT_DIVERGED: u8 = 5;

#[derive(Parser)]
#[command(
    name = "mitigate",
    version,
    about = "Hand-arm vibration mitigation studies on a low-order impact-wrench model"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand)]
pub enum Command {
    /// Simulate one configuration and report its metrics.
    Simulate(SimulateArgs),
    /// List the presets, hand models and (with --paths) all parameter paths.
    Presets {
        /// Also list every parameter path with its default.
        #[arg(long)]
        paths: bool,
    },
    /// Metrics of a measured (or simulated) three-axis record.
    Analyze(AnalyzeArgs),
    /// The driving-point impedance of each operator (|Z| and phase per axis and band).
    Hands(hands::HandsArgs),
    /// Run a study file and write its report.
    Run(RunArgs),
    /// Validate a study file without running it.
    Check { study: PathBuf },
    /// Compare two reports: what changed beyond its error bar, the rest
    /// counted; exit 1 when anything moved beyond the tolerance.
    Diff {
        /// The new report's directory.
        report: PathBuf,
        /// The report it is compared with (the earlier one).
        baseline: PathBuf,
        /// Relative tolerance.
        #[arg(long, default_value_t = 0.01)]
        rel_tol: f64,
        /// Every change as JSON.
        #[arg(long)]
        json: bool,
        /// List every change beyond the tolerance (default: a report's, a
        /// variant's a_hv and a run's status, a_hv, Wh RMS and energy per blow beyond their
        /// error bar; the rest counted by family).
        #[arg(long)]
        all: bool,
    },
    /// Combine partial (sharded) reports into the full report.
    Merge {
        #[arg(required = true)]
        partials: Vec<PathBuf>,
        #[arg(long)]
        out: PathBuf,
        /// Replace a partial report at --out (never one of the partials
        /// given, nor a report whose files were edited since mitigate wrote them).
        #[arg(long)]
        force: bool,
    },
}

/// A bad command-line value.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct InputError(pub String);
