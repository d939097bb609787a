//! The `mitigate` command line: a thin layer over the library.
//!
//! Exit codes: 0 success; 1 `diff` found changes; 2 bad input (usage, study
//! file, parameters, record); 3 some runs of a study failed (the report is
//! written); 4 failure while running or writing; 5 the simulation diverged.

mod cli;

use anyhow::Result;
use clap::Parser;
use cli::{Cli, Command, InputError, EXIT_DIVERGED, EXIT_INPUT, EXIT_RUNTIME};
use mitigate::error::{MetricsError, ParamError, SimError};
use mitigate::record::RecordError;
use mitigate::study::StudyError;
use mitigate::trajectory::TrajectoryError;
use std::process::ExitCode;

fn main() -> ExitCode {
    // a closed pipe (`mitigate … | head`) ends the program quietly, as it
    // does any Unix filter, instead of a panic on the next write
    #[cfg(unix)]
    // SAFETY: restoring the default disposition of SIGPIPE before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let cli = Cli::parse();
    match dispatch(cli.command) {
        Ok(code) => ExitCode::from(code),
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(classify(&e))
        }
    }
}

fn classify(e: &anyhow::Error) -> u8 {
    for cause in e.chain() {
        if let Some(s) = cause.downcast_ref::<StudyError>() {
            return if s.is_input() { EXIT_INPUT } else { EXIT_RUNTIME };
        }
        if let Some(t) = cause.downcast_ref::<TrajectoryError>() {
            return match t {
                TrajectoryError::Refused { .. } => EXIT_INPUT,
                TrajectoryError::Io { .. } => EXIT_RUNTIME,
            };
        }
        if let Some(s) = cause.downcast_ref::<SimError>() {
            return match s {
                SimError::Params(_) => EXIT_INPUT,
                SimError::Diverged { .. } => EXIT_DIVERGED,
            };
        }
        if cause.downcast_ref::<ParamError>().is_some()
            || cause.downcast_ref::<RecordError>().is_some()
            || cause.downcast_ref::<MetricsError>().is_some()
            || cause.downcast_ref::<InputError>().is_some()
        {
            return EXIT_INPUT;
        }
    }
    EXIT_RUNTIME
}

/// One function per command, in `cli::<command>`.
fn dispatch(cmd: Command) -> Result<u8> {
    match cmd {
        Command::Simulate(a) => cli::simulate::simulate(a),
        Command::Presets { paths } => {
            cli::presets::list_presets(paths);
            Ok(0)
        }
        Command::Analyze(a) => cli::analyze::analyze(a),
        Command::Hands(a) => cli::hands::hands(a),
        Command::Run(a) => cli::run::run(a),
        Command::Check { study } => cli::check::check(study),
        Command::Diff {
            report,
            baseline,
            rel_tol,
            json,
            all,
        } => cli::diff::diff(report, baseline, rel_tol, json, all),
        Command::Merge { partials, out, force } => cli::run::merge(&partials, &out, force),
    }
}
