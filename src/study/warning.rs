//! What the study layer has to tell the user without failing: each
//! [`Warning`] a value (its `Display` is the whole line the binary prints on
//! stderr), and [`Warn`], the one callback a warning is passed through while
//! a command runs (so that it is said when it happens, e.g. a corrupt cache
//! record during a run). The library prints nothing itself.

use crate::study::store::names::MANIFEST;
use std::path::PathBuf;
use std::sync::Arc;

/// Something the user should know that does not stop the command.
#[derive(Debug, Clone, PartialEq)]
pub enum Warning {
    /// `--threads` asked for more threads than the machine has cores.
    ThreadsClamped { requested: usize, machine: usize },
    /// A cache record that cannot be read back; its run is recomputed.
    CorruptCacheRecord { hash: String, why: String },
    /// A computed run that could not be stored in the cache.
    CacheWriteFailed { hash: String, error: String },
    /// Another run holds the report target's lock; this one waits for it.
    WaitingForTarget { out: PathBuf },
    /// A run killed while swapping left the previous report aside; it was put back.
    ReportRestored { from: PathBuf, to: PathBuf },
    /// A leftover of a killed run that could not be removed.
    LeftoverKept { path: PathBuf, error: String },
    /// The staging marker of a finished report that could not be removed.
    MarkerKept { path: PathBuf, error: String },
    /// The swapped-out previous report that could not be removed.
    PreviousReportKept { path: PathBuf, error: String },
    /// A report whose manifest records no digests (only its structure was checked).
    UnsealedReport { dir: PathBuf },
    /// A report whose seal could not be checked under this user's key.
    UnauthenticatedReport { dir: PathBuf },
}

impl std::fmt::Display for Warning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Warning::ThreadsClamped { requested, machine } => write!(
                f,
                "note: --threads {requested} is more than this machine's {machine} cores; using {machine}"
            ),
            Warning::CorruptCacheRecord { hash, why } => {
                write!(f, "warning: cache record {hash} is corrupt ({why}); recomputing")
            }
            Warning::CacheWriteFailed { hash, error } => {
                write!(f, "warning: cannot write cache record {hash}: {error}")
            }
            Warning::WaitingForTarget { out } => write!(
                f,
                "waiting: another mitigate run is writing {}; this run continues when it has finished",
                out.display()
            ),
            Warning::ReportRestored { from, to } => write!(
                f,
                "note: a run killed while swapping left the previous report in {}; it is back in {}",
                from.display(),
                to.display()
            ),
            Warning::LeftoverKept { path, error } => write!(
                f,
                "warning: {} (left by a killed run) could not be removed ({error}); remove it by hand",
                path.display()
            ),
            Warning::MarkerKept { path, error } => write!(
                f,
                "warning: {} could not be removed ({error}); the next run of this target removes it",
                path.display()
            ),
            Warning::PreviousReportKept { path, error } => write!(
                f,
                "warning: the previous report, swapped out to {}, could not be removed ({error}); remove it by hand",
                path.display()
            ),
            Warning::UnsealedReport { dir } => write!(
                f,
                "warning: {}: its {MANIFEST} records no digests of the report's files (an earlier mitigate wrote it); \
                 only their structure was checked. Rerun its study to have every file checked",
                dir.display()
            ),
            Warning::UnauthenticatedReport { dir } => write!(
                f,
                "warning: {}: its {MANIFEST} is not sealed under your key (another user's report, or one written \
                 where no key could be had): its files match their digests, but an edit with the digests recomputed \
                 could not be told. Rerun its study to have it sealed (MITIGATE_KEY_FILE names the key)",
                dir.display()
            ),
        }
    }
}

/// What a warning is told to.
pub type WarnFn = dyn Fn(&Warning) + Send + Sync;

/// Where warnings go: told each one as it happens (the binary prints it on
/// stderr); by default they are dropped.
#[derive(Clone, Default)]
pub struct Warn(Option<Arc<WarnFn>>);

impl Warn {
    /// Warnings told to `f`.
    pub fn to(f: impl Fn(&Warning) + Send + Sync + 'static) -> Self {
        Warn(Some(Arc::new(f)))
    }

    /// Tells `w`.
    pub fn say(&self, w: Warning) {
        if let Some(f) = &self.0 {
            f(&w);
        }
    }
}

impl std::fmt::Debug for Warn {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(if self.0.is_some() { "Warn(to)" } else { "Warn(dropped)" })
    }
}

/// A sink that keeps what it is told, and what it kept (for tests).
#[cfg(test)]
pub(crate) fn kept() -> (Warn, Arc<std::sync::Mutex<Vec<Warning>>>) {
    let v: Arc<std::sync::Mutex<Vec<Warning>>> = Arc::default();
    let k = v.clone();
    (Warn::to(move |w| k.lock().unwrap().push(w.clone())), v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_warning_reaches_its_sink_once_and_a_default_sink_drops_it() {
        let (warn, got) = kept();
        let w = Warning::ThreadsClamped {
            requested: 9,
            machine: 2,
        };
        warn.say(w.clone());
        assert_eq!(*got.lock().unwrap(), std::slice::from_ref(&w));
        Warn::default().say(w);
    }

    #[test]
    fn a_warning_says_which_kind_of_line_it_is() {
        let w = Warning::CorruptCacheRecord {
            hash: "ab".into(),
            why: "bad JSON".into(),
        };
        assert_eq!(
            w.to_string(),
            "warning: cache record ab is corrupt (bad JSON); recomputing"
        );
        let n = Warning::ThreadsClamped {
            requested: 9,
            machine: 2,
        };
        assert!(n.to_string().starts_with("note: --threads 9 "), "{n}");
    }
}
