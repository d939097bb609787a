//! Studies: one folder per stage of the pipeline a study file goes through.
//!
//! - [`expand`]: reading a study — the RON format ([`expand::spec`]), its
//!   cost ([`expand::budget`]), every check and the run list ([`expand::plan`]).
//! - [`run`]: running it — the executor ([`run::exec`]), the cache
//!   ([`run::cache`]), what a run produced ([`run::result`]) and the
//!   orchestrator ([`run::run_study`], [`run::merge`]).
//! - [`analysis`]: measuring it — measurements, validation and calibration,
//!   sensitivity, the Pareto front.
//! - [`report`]: writing the report — tables, figures, content, document
//!   and renderers.
//! - [`store`]: a report on disk — its file names and columns, the output
//!   directory, reading a report back, comparing two.
//!
//! [`digest`] and [`format`] serve every stage, [`warning`] holds what it
//! tells without failing. This layer does the I/O and the threading (it
//! prints nothing: warnings are values); the physics and metrics it calls
//! are pure.

pub mod analysis;
pub mod digest;
pub mod expand;
pub mod format;
pub mod report;
pub mod run;
pub mod store;
#[cfg(test)]
pub(crate) mod testutil;
pub mod warning;

use crate::error::ParamError;
use crate::study::store::names::MANIFEST;
use thiserror::Error;

/// Errors of the study layer.
#[derive(Debug, Error)]
pub enum StudyError {
    /// Bad input located in a file.
    #[error("{file}:{line}:{col}: {message}")]
    At {
        file: String,
        line: usize,
        col: usize,
        message: String,
    },
    /// A file that cannot be read.
    #[error("cannot read {path}: {message}")]
    Io { path: String, message: String },
    /// A report that cannot be written.
    #[error("cannot write the report {path}: {message}")]
    Write { path: String, message: String },
    /// Tables could not be computed.
    #[error("table computation failed: {0}")]
    Table(polars::error::PolarsError),
    /// Reports that cannot be read back, merged or compared (boxed: the
    /// largest payload, kept off every `Result`'s happy path).
    #[error("{0}")]
    Merge(Box<ReportError>),
    /// A path the tool will not write to or replace.
    #[error("refusing to write the report to {path}: {reason}")]
    Refused { path: String, reason: String },
    /// A bad command-line value: the option, the value given and the fix.
    #[error("{option} {value}: {fix}")]
    Usage {
        option: &'static str,
        value: String,
        fix: String,
    },
    /// A cache folder a run does not take (`--cache`).
    #[error(
        "the cache {path} {why}; give --cache a cache folder (new, empty, or holding only cache records), \
         or --no-cache; nothing was run or written"
    )]
    Cache { path: String, why: String },
    /// A design an optimisation's search proposed that the model refuses.
    #[error("optimize: design {design}: {error}")]
    Design { design: String, error: ParamError },
    /// A study that does not fit in the machine's memory, whatever the confirmation.
    #[error("the study needs {needs}{fix}; nothing was run")]
    TooLarge { needs: String, fix: String },
    /// A study beyond the confirmation limits, run without `--yes`.
    #[error(
        "the study would need {estimate} ({why}); nothing was run. Rerun with --yes \
         (or set `confirm_large: true` in the study) if that is intended"
    )]
    Unconfirmed { estimate: String, why: String },
}

/// Not a `#[from]`: the polars message is printed once, as the error's own
/// text, not again as its source.
impl From<polars::error::PolarsError> for StudyError {
    fn from(e: polars::error::PolarsError) -> Self {
        StudyError::Table(e)
    }
}

impl From<ReportError> for StudyError {
    fn from(e: ReportError) -> Self {
        StudyError::Merge(Box::new(e))
    }
}

impl StudyError {
    /// True for bad input (exit code 2), false for failures while running or writing.
    pub fn is_input(&self) -> bool {
        matches!(
            self,
            StudyError::At { .. }
                | StudyError::Io { .. }
                | StudyError::Merge(_)
                | StudyError::Refused { .. }
                | StudyError::Usage { .. }
                | StudyError::Cache { .. }
                | StudyError::Design { .. }
                | StudyError::TooLarge { .. }
                | StudyError::Unconfirmed { .. }
        )
    }
}

/// Why reports cannot be read back, merged or compared (bad input).
#[derive(Debug, Error)]
pub enum ReportError {
    #[error("give at least one partial report directory")]
    NoPartials,
    /// A partial without digests: merge takes no file it cannot check.
    #[error(
        "{dir}: its {MANIFEST} records no digests of the report's files (an earlier mitigate wrote it), so they cannot \
         be checked and merge does not take it: rerun its shard with this mitigate"
    )]
    Unsealed { dir: String },
    #[error(
        "{first} is a report of {first_study} (study hash {first_hash}) but {dir} is one of {study} (study hash {hash}): \
         merge the shards of one study"
    )]
    OtherStudy {
        first: String,
        first_study: String,
        first_hash: String,
        dir: String,
        study: String,
        hash: String,
    },
    #[error("{dir} was computed by model {model}, this is {this}: rerun its shard")]
    OtherModel {
        dir: String,
        model: String,
        this: &'static str,
    },
    #[error(
        "{dir}: run {run} does not match the study's run list: the shard was run with other parameters \
         (a hands file or record the study reads, or mitigate's model, changed since); rerun the shards"
    )]
    OtherRun { dir: String, run: usize },
    #[error(
        "{dir}: run {run} is variant `{variant}` with hand `{hand}` where the study names it variant `{want_variant}` \
         with hand `{want_hand}`: the report and its study disagree; rerun the shard"
    )]
    RunRenamed {
        dir: String,
        run: usize,
        variant: String,
        hand: String,
        want_variant: String,
        want_hand: String,
    },
    #[error("run {run} is in both {first} and {second}: give each shard once")]
    RunTwice { run: usize, first: String, second: String },
    #[error("the partial reports miss {missing} of {total} runs (first missing: run {first}); merge every shard")]
    RunsMissing { missing: usize, total: usize, first: usize },
    /// A file of a report that is not what the report wrote.
    #[error("{path}: {what}; the report is damaged: rerun the study")]
    Damaged { path: String, what: String },
    #[error("{dir} is not a mitigate report: it has no {MANIFEST}; give the directory of a report")]
    NoManifest { dir: String },
    #[error("{path}: not written by mitigate (its `tool` is {tool}); give the directory of a mitigate report")]
    NotOurs { path: String, tool: String },
    #[error("{dir} is not a report directory; give the directory of a mitigate report")]
    NotADirectory { dir: String },
    #[error(
        "{dir}: two runs are both variant `{variant}` with hand `{hand}`; the report cannot be compared run by run"
    )]
    TwoRunsOneKey { dir: String, variant: String, hand: String },
    #[error("{path} is not JSON: {error}")]
    NotJson { path: String, error: String },
    /// A partial whose seal cannot be checked under this user's key.
    #[error(
        "{dir}: its {MANIFEST} is not sealed under your key (another user's shard, or one written where no key \
         could be had), so an edit with its digests recomputed could not be told and merge does not take it: rerun \
         its shard as this user, or set MITIGATE_KEY_FILE to the key that sealed it"
    )]
    Unauthenticated { dir: String },
    /// A search's report given to merge: its runs are decided by the search.
    #[error(
        "{dir} is the report of {kind}, whose runs its search decides one after the other: it is never sharded, so \
         there is nothing to merge; run it whole (`mitigate run` without --shard)"
    )]
    NotMergeable { dir: String, kind: &'static str },
}
