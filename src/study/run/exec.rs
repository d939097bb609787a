//! The executor: every (variant, hand) run in parallel on a rayon pool, in a
//! deterministic order, with an optional cache and progress bar.

use crate::simulation;
use crate::study::expand::RunSpec;
use crate::study::run::cache::{Cache, Lookup};
pub use crate::study::run::result::{run_hash, Computed, ExecStats, Outcome, RunResult, RunSettings, MODEL_VERSION};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use std::io::IsTerminal;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

/// Computes one run (pure apart from the clock).
pub fn compute(spec: &RunSpec, settings: &RunSettings) -> RunResult {
    compute_hashed(spec, settings, run_hash(spec, settings))
}

/// Computes one run whose hash is already known.
fn compute_hashed(spec: &RunSpec, settings: &RunSettings, hash: String) -> RunResult {
    let t0 = Instant::now();
    let outcome = match settings.error_levels {
        None => simulation::run(&spec.params, &settings.metrics, settings.daily_hours).map(|o| (o, None)),
        Some(levels) => simulation::run_estimated(&spec.params, &settings.metrics, settings.daily_hours, levels)
            .map(|(o, e)| (o, Some(e))),
    };
    let wall_s = t0.elapsed().as_secs_f64();
    RunResult {
        index: spec.index,
        variant: spec.variant.clone(),
        concept: spec.concept.clone(),
        hand: spec.hand.clone(),
        form: spec.form.clone(),
        swept: spec.swept.clone(),
        hash,
        outcome: match outcome {
            Ok((o, errors)) => Outcome::Computed(Box::new(Computed {
                summary: o.summary,
                metrics: o.metrics,
                spectra: Some(o.spectra),
                errors,
            })),
            Err(e) => Outcome::Failed { reason: e.to_string() },
        },
        wall_s,
        cached: false,
    }
}

/// Called with the number of runs computed so far, each time a run has
/// been computed and stored (progress reporting; a crash test aborts here).
pub type OnComputed = std::sync::Arc<dyn Fn(usize) + Send + Sync>;

/// Options of an execution.
#[derive(Clone, Default)]
pub struct ExecOptions {
    /// Worker threads; `None` = all cores.
    pub threads: Option<usize>,
    /// Show a progress bar (only on a terminal).
    pub progress: bool,
    /// Where finished runs are persisted and looked up.
    pub cache: Option<Cache>,
    /// Told after every computed (not cached) run.
    pub on_computed: Option<OnComputed>,
}

/// Runs `specs` and returns their results in the order of `specs`; the
/// numbers do not depend on the thread count.
pub fn execute(specs: &[RunSpec], settings: &RunSettings, opts: &ExecOptions) -> (Vec<RunResult>, ExecStats) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(opts.threads.unwrap_or(0))
        .build()
        .expect("thread pool");
    let bar = if opts.progress && std::io::stderr().is_terminal() {
        let b = ProgressBar::new(specs.len() as u64);
        b.set_style(
            ProgressStyle::with_template("{spinner} [{elapsed_precise}] {bar:40} {pos}/{len} runs, ETA {eta}")
                .expect("progress template"),
        );
        b
    } else {
        ProgressBar::hidden()
    };
    let computed = AtomicUsize::new(0);
    let cached = AtomicUsize::new(0);
    let corrupt = AtomicUsize::new(0);
    let results = pool.install(|| {
        specs
            .par_iter()
            .with_max_len(1)
            .map(|spec| {
                let r = run_one(spec, settings, opts, &computed, &cached, &corrupt);
                bar.inc(1);
                r
            })
            .collect::<Vec<_>>()
    });
    bar.finish_and_clear();
    (
        results,
        ExecStats {
            computed: computed.into_inner(),
            cached: cached.into_inner(),
            corrupt_cache_records: corrupt.into_inner(),
        },
    )
}

fn run_one(
    spec: &RunSpec,
    settings: &RunSettings,
    opts: &ExecOptions,
    computed: &AtomicUsize,
    cached: &AtomicUsize,
    corrupt: &AtomicUsize,
) -> RunResult {
    let hash = run_hash(spec, settings);
    if let Some(cache) = &opts.cache {
        match cache.load(&hash) {
            Lookup::Hit(mut r) => {
                cached.fetch_add(1, Ordering::Relaxed);
                r.index = spec.index;
                r.variant = spec.variant.clone();
                r.concept = spec.concept.clone();
                r.hand = spec.hand.clone();
                r.form = spec.form.clone();
                r.swept = spec.swept.clone();
                r.cached = true;
                return *r;
            }
            Lookup::Corrupt(why) => {
                corrupt.fetch_add(1, Ordering::Relaxed);
                eprintln!("warning: cache record {hash} is corrupt ({why}); recomputing");
            }
            Lookup::Miss => {}
        }
    }
    let r = compute_hashed(spec, settings, hash);
    if let Some(cache) = &opts.cache {
        if let Err(e) = cache.store(&r) {
            eprintln!("warning: cannot write cache record {}: {e}", r.hash);
        }
    }
    let n = computed.fetch_add(1, Ordering::SeqCst) + 1;
    if let Some(f) = &opts.on_computed {
        f(n);
    }
    r
}
