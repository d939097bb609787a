//! The executor: every (variant, hand) run in parallel on a rayon pool, in a
//! deterministic order, with an optional cache, progress bar (on a
//! terminal) or progress reports (told every [`PROGRESS_EVERY`] while it
//! runs); a cache record it cannot read or write is told as a warning while
//! it runs.

use crate::simulation;
use crate::study::expand::RunSpec;
use crate::study::run::cache::{Cache, Lookup};
pub use crate::study::run::result::{run_hash, Computed, ExecStats, Outcome, RunResult, RunSettings, MODEL_VERSION};
use crate::study::warning::{Warn, Warning};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use std::io::IsTerminal;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Condvar, Mutex};
use std::time::{Duration, Instant};

/// Computes one run (pure apart from the clock).
pub fn compute(spec: &RunSpec, settings: &RunSettings) -> RunResult {
    compute_hashed(spec, settings, run_hash(spec, settings), crate::model::lane_width())
}

/// Computes one run whose hash is already known (its replicas in lanes of `width`).
fn compute_hashed(spec: &RunSpec, settings: &RunSettings, hash: String, width: usize) -> RunResult {
    let t0 = Instant::now();
    let (p, cfg, hours) = (&spec.params, &settings.metrics, settings.daily_hours);
    if let Some(plan) = &settings.replicas {
        let mut out = simulation::run_batch_replicated(&[p], &[spec.step_bias], &[spec.paths], cfg, hours, plan, width);
        let outcome = out.pop().expect("one configuration").map(|(o, r)| (o, None, Some(r)));
        return result(spec, hash, outcome, t0.elapsed().as_secs_f64());
    }
    let outcome = match (settings.error_levels, spec.paths) {
        (None, false) => simulation::run(p, cfg, hours).map(|o| (o, None)),
        (Some(levels), false) => simulation::run_estimated(p, cfg, hours, levels).map(|(o, e)| (o, Some(e))),
        // the path contributions at the run's step, the error bars from reruns without them
        (levels, true) => simulation::run_paths(p, cfg, hours).and_then(|o| match levels {
            None => Ok((o, None)),
            Some(l) => simulation::error_bars(p, cfg, hours, l, &o).map(|e| (o, Some(e))),
        }),
    };
    let outcome = outcome.map(|(o, e)| (o, e, None));
    result(spec, hash, outcome, t0.elapsed().as_secs_f64())
}

/// Computes runs in SIMD lanes of `width` ([`simulation::run_batch`]);
/// each run's wall time is its share of the batch's.
fn compute_batch(batch: &[(&RunSpec, String)], settings: &RunSettings, width: usize) -> Vec<RunResult> {
    if settings.replicas.is_none() && batch.iter().any(|(spec, _)| spec.paths) {
        // the path contributions run one at a time (replicated, only replica 0's)
        return batch
            .iter()
            .map(|(spec, hash)| compute_hashed(spec, settings, hash.clone(), width))
            .collect();
    }
    let t0 = Instant::now();
    let params: Vec<&crate::params::Params> = batch.iter().map(|(spec, _)| &spec.params).collect();
    if let Some(plan) = &settings.replicas {
        let checked: Vec<bool> = batch.iter().map(|(spec, _)| spec.step_bias).collect();
        let paths: Vec<bool> = batch.iter().map(|(spec, _)| spec.paths).collect();
        let outcomes = simulation::run_batch_replicated(
            &params,
            &checked,
            &paths,
            &settings.metrics,
            settings.daily_hours,
            plan,
            width,
        );
        let wall_s = t0.elapsed().as_secs_f64() / batch.len().max(1) as f64;
        return batch
            .iter()
            .zip(outcomes)
            .map(|((spec, hash), o)| result(spec, hash.clone(), o.map(|(o, r)| (o, None, Some(r))), wall_s))
            .collect();
    }
    let outcomes = simulation::run_batch_estimated(
        &params,
        &settings.metrics,
        settings.daily_hours,
        settings.error_levels,
        width,
    );
    let wall_s = t0.elapsed().as_secs_f64() / batch.len().max(1) as f64;
    batch
        .iter()
        .zip(outcomes)
        .map(|((spec, hash), o)| result(spec, hash.clone(), o.map(|(o, e)| (o, e, None)), wall_s))
        .collect()
}

/// What a computation gives: replica 0's outcome (or the single run's),
/// its error bars (step-halving estimate) and its replicas.
type Computation = (
    simulation::Outcome,
    Option<simulation::ErrorBars>,
    Option<simulation::Replicas>,
);

fn result(
    spec: &RunSpec,
    hash: String,
    outcome: Result<Computation, crate::error::SimError>,
    wall_s: f64,
) -> RunResult {
    RunResult {
        index: spec.index,
        variant: spec.variant.clone(),
        concept: spec.concept.clone(),
        hand: spec.hand.clone(),
        form: spec.form.clone(),
        swept: spec.swept.clone(),
        hash,
        outcome: match outcome {
            Ok((o, errors, replicas)) => Outcome::Computed(Box::new(Computed {
                summary: o.summary,
                metrics: o.metrics,
                spectra: Some(o.spectra),
                errors,
                replicas,
                paths: o.paths,
                orders: o.orders,
            })),
            Err(e) => Outcome::Failed { reason: e.to_string() },
        },
        wall_s,
        cached: false,
    }
}

/// The batches the runs not in the cache are computed in, each with its
/// lane width: runs of one structure ([`crate::model::Structure`]) in the
/// order they come, split into as few batches of at most `width` as hold
/// them, of even size (10 runs on 8 lanes: 5 + 5, not 8 + 2), each on the
/// narrowest supported width that holds it (a batch of 3 on 4 lanes, not
/// 8). A run whose parameters the model refuses goes alone, to fail as it
/// would on its own. The costliest batches come first, so that the last
/// ones to finish are short; the numbers do not depend on any of this.
/// The cost estimate counts the same batches (`expand::budget::batch_shape`).
pub fn batches(specs: &[RunSpec], todo: &[usize], width: usize) -> Vec<(Vec<usize>, usize)> {
    /// A batch's key: the structure, and whether its runs decompose paths.
    type Key = Option<(crate::model::Structure, bool)>;
    let mut groups: Vec<(Key, f64, Vec<usize>)> = Vec::new();
    for &k in todo {
        let p = &specs[k].params;
        // the runs that decompose their paths batch apart (each is then
        // computed on its own, see `compute_batch`)
        let key = crate::model::Model::new(p)
            .ok()
            .map(|m| (m.structure(), specs[k].paths));
        match groups.iter_mut().find(|g| key.is_some() && g.0 == key) {
            Some(g) => g.2.push(k),
            None => groups.push((
                key,
                p.steps() as f64 * crate::study::expand::budget::ns_per_step(p),
                vec![k],
            )),
        }
    }
    let width = width.max(1);
    let mut out: Vec<(f64, Vec<usize>, usize)> = Vec::new();
    for (_, step_cost, ks) in groups {
        let n = ks.len().div_ceil(width);
        let (size, extra) = (ks.len() / n, ks.len() % n);
        let mut start = 0;
        for b in 0..n {
            let len = size + usize::from(b < extra);
            let lanes = crate::study::expand::budget::lanes_for(len, width);
            out.push((step_cost * lanes as f64, ks[start..start + len].to_vec(), lanes));
            start += len;
        }
    }
    // costliest first; among equals, in the order they came
    out.sort_by(|a, b| b.0.total_cmp(&a.0));
    out.into_iter().map(|(_, ks, lanes)| (ks, lanes)).collect()
}

/// Called with the number of runs computed so far, each time a run has
/// been computed and stored (progress reporting; a crash test aborts here).
pub type OnComputed = std::sync::Arc<dyn Fn(usize) + Send + Sync>;

/// How far an execution has got, as [`ExecOptions::on_progress`] is told it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Progress {
    /// Runs finished (computed or served from the cache), of `total`.
    pub done: usize,
    pub total: usize,
    /// Of `done`, the runs served from the cache.
    pub cached: usize,
    /// Since the execution started, s.
    pub elapsed_s: f64,
    /// The last report of the runs: every run is done.
    pub finished: bool,
    /// The runs are done and the report is being written.
    pub writing: bool,
}

impl Progress {
    /// The time left, s, extrapolated from the runs computed so far (`None`
    /// before the first computed run, or when nothing is left).
    pub fn remaining_s(&self) -> Option<f64> {
        let computed = self.done - self.cached;
        (computed > 0 && self.done < self.total)
            .then(|| self.elapsed_s / computed as f64 * (self.total - self.done) as f64)
    }
}

/// Told how far an execution has got: every [`PROGRESS_EVERY`] while it
/// runs (even when no run finished in between), and once at its end.
pub type OnProgress = std::sync::Arc<dyn Fn(&Progress) + Send + Sync>;

/// The period of the progress reports.
pub const PROGRESS_EVERY: Duration = Duration::from_secs(5);

/// Options of an execution.
#[derive(Clone, Default)]
pub struct ExecOptions {
    /// Worker threads; `None` = all cores.
    pub threads: Option<usize>,
    /// Show a progress bar (only on a terminal).
    pub progress: bool,
    /// Told the progress every `progress_every` (default [`PROGRESS_EVERY`])
    /// and at the end (a log's progress, where no bar can be drawn).
    pub on_progress: Option<OnProgress>,
    /// The period of `on_progress`; `None` = [`PROGRESS_EVERY`].
    pub progress_every: Option<Duration>,
    /// Where finished runs are persisted and looked up.
    pub cache: Option<Cache>,
    /// Told after every computed (not cached) run.
    pub on_computed: Option<OnComputed>,
    /// SIMD lanes a batch of runs steps in; `None` = the widest this CPU
    /// runs ([`crate::model::lane_width`]), `Some(1)` = one run at a time
    /// (a width the CPU does not run: the widest it runs below it). The
    /// numbers do not depend on it.
    pub lane_width: Option<usize>,
    /// Told a cache record that cannot be read or written, as it happens.
    pub warn: Warn,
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
    let t0 = Instant::now();
    let progress = || Progress {
        done: computed.load(Ordering::SeqCst) + cached.load(Ordering::SeqCst),
        total: specs.len(),
        cached: cached.load(Ordering::SeqCst),
        elapsed_s: t0.elapsed().as_secs_f64(),
        finished: false,
        writing: false,
    };
    let run = || run_all(specs, settings, opts, &pool, &bar, [&computed, &cached, &corrupt]);
    let results = match &opts.on_progress {
        Some(tell) => with_heartbeat(
            opts.progress_every.unwrap_or(PROGRESS_EVERY),
            &|| tell(&progress()),
            run,
        ),
        None => run(),
    };
    if let Some(tell) = &opts.on_progress {
        tell(&Progress {
            finished: true,
            ..progress()
        });
    }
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

/// Runs `work` while `tell` is called every `every` (from a thread of its
/// own, so that it is told even while `work` takes long).
pub(crate) fn with_heartbeat<T>(every: Duration, tell: &(dyn Fn() + Sync), work: impl FnOnce() -> T) -> T {
    /// Stops the heartbeat when dropped: when `work` returns, and when it
    /// panics (else the scope would wait for the heartbeat for ever).
    struct Stop<'a>(&'a (Mutex<bool>, Condvar));
    impl Drop for Stop<'_> {
        fn drop(&mut self) {
            // a poisoned lock still holds the flag
            *self.0 .0.lock().unwrap_or_else(|p| p.into_inner()) = true;
            self.0 .1.notify_all();
        }
    }
    let stop = (Mutex::new(false), Condvar::new());
    std::thread::scope(|s| {
        s.spawn(|| heartbeat(every, &stop, tell));
        let _stop = Stop(&stop);
        work()
    })
}

/// Calls `tell` every `every` until `stop` holds true.
fn heartbeat(every: Duration, stop: &(Mutex<bool>, Condvar), tell: &dyn Fn()) {
    let (lock, cv) = stop;
    let mut stopped = lock.lock().unwrap_or_else(|p| p.into_inner());
    loop {
        let (s, timeout) = cv.wait_timeout(stopped, every).unwrap_or_else(|p| p.into_inner());
        stopped = s;
        if *stopped {
            return;
        }
        if timeout.timed_out() {
            tell();
        }
    }
}

/// Every run of `specs`: those the cache holds looked up, the others
/// computed in batches on `pool`; counted in `[computed, cached, corrupt]`.
fn run_all(
    specs: &[RunSpec],
    settings: &RunSettings,
    opts: &ExecOptions,
    pool: &rayon::ThreadPool,
    bar: &ProgressBar,
    [computed, cached, corrupt]: [&AtomicUsize; 3],
) -> Vec<RunResult> {
    // a width this CPU does not run: the widest it runs below it
    let width = match opts.lane_width {
        None => crate::model::lane_width(),
        Some(w) => crate::model::batch::supported_widths()
            .filter(|l| *l <= w.max(1))
            .last()
            .unwrap_or(1),
    };
    let hashes: Vec<String> = pool.install(|| specs.par_iter().map(|spec| run_hash(spec, settings)).collect());
    let mut results: Vec<Option<RunResult>> = pool.install(|| {
        specs
            .par_iter()
            .zip(&hashes)
            .map(|(spec, hash)| {
                let hit = lookup(spec, hash, opts, cached, corrupt);
                if hit.is_some() {
                    bar.inc(1);
                }
                hit
            })
            .collect()
    });
    let todo: Vec<usize> = (0..specs.len()).filter(|k| results[*k].is_none()).collect();
    let batches = batches(specs, &todo, width);
    let fresh = pool.install(|| {
        batches
            .par_iter()
            .with_max_len(1)
            .map(|(ks, lanes)| {
                let batch: Vec<(&RunSpec, String)> = ks.iter().map(|&k| (&specs[k], hashes[k].clone())).collect();
                let rs = compute_batch(&batch, settings, *lanes);
                for r in &rs {
                    keep(r, opts, computed);
                    bar.inc(1);
                }
                ks.iter().copied().zip(rs).collect::<Vec<_>>()
            })
            .collect::<Vec<_>>()
    });
    for (k, r) in fresh.into_iter().flatten() {
        results[k] = Some(r);
    }
    results.into_iter().map(|r| r.expect("every run")).collect()
}

/// The cached result of `spec` (whose hash is `hash`), when the cache holds a sound one.
fn lookup(
    spec: &RunSpec,
    hash: &str,
    opts: &ExecOptions,
    cached: &AtomicUsize,
    corrupt: &AtomicUsize,
) -> Option<RunResult> {
    let cache = opts.cache.as_ref()?;
    match cache.load(hash) {
        Lookup::Hit(mut r) => {
            cached.fetch_add(1, Ordering::Relaxed);
            r.index = spec.index;
            r.variant = spec.variant.clone();
            r.concept = spec.concept.clone();
            r.hand = spec.hand.clone();
            r.form = spec.form.clone();
            r.swept = spec.swept.clone();
            r.cached = true;
            Some(*r)
        }
        Lookup::Corrupt(why) => {
            corrupt.fetch_add(1, Ordering::Relaxed);
            opts.warn.say(Warning::CorruptCacheRecord {
                hash: hash.to_string(),
                why,
            });
            None
        }
        Lookup::Miss => None,
    }
}

/// Stores a computed run in the cache and tells `on_computed`.
fn keep(r: &RunResult, opts: &ExecOptions, computed: &AtomicUsize) {
    if let Some(cache) = &opts.cache {
        if let Err(e) = cache.store(r) {
            opts.warn.say(Warning::CacheWriteFailed {
                hash: r.hash.clone(),
                error: e.to_string(),
            });
        }
    }
    let n = computed.fetch_add(1, Ordering::SeqCst) + 1;
    if let Some(f) = &opts.on_computed {
        f(n);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::expand::budget::batch_shape;
    use crate::study::expand::{parse_study, plan};

    /// The heartbeat tells at its period while nothing else happens, and
    /// stops as soon as it is told to.
    #[test]
    fn the_heartbeat_tells_at_its_period_until_stopped() {
        let stop = (Mutex::new(false), Condvar::new());
        let ticks = AtomicUsize::new(0);
        let t0 = Instant::now();
        std::thread::scope(|s| {
            s.spawn(|| {
                heartbeat(Duration::from_millis(10), &stop, &|| {
                    ticks.fetch_add(1, Ordering::SeqCst);
                })
            });
            std::thread::sleep(Duration::from_millis(120));
            *stop.0.lock().unwrap() = true;
            stop.1.notify_all();
        });
        let n = ticks.into_inner();
        assert!((3..=13).contains(&n), "{n} ticks in {:?}", t0.elapsed());
        let p = Progress {
            done: 4,
            total: 10,
            cached: 2,
            elapsed_s: 20.0,
            finished: false,
            writing: false,
        };
        // a panic in the work stops the heartbeat (the panic goes on, nothing hangs)
        let t1 = Instant::now();
        let caught =
            std::panic::catch_unwind(|| with_heartbeat(Duration::from_millis(5), &|| {}, || panic!("work failed")));
        assert!(caught.is_err() && t1.elapsed() < Duration::from_secs(5));
        // two computed in 20 s: six more take 60 s
        assert_eq!(p.remaining_s(), Some(60.0));
        assert_eq!(Progress { cached: 4, ..p }.remaining_s(), None);
    }

    #[test]
    fn a_corrupt_cache_record_is_a_warning_and_a_miss() {
        let d = tempfile::tempdir().unwrap();
        let src = r#"Study(title: "t", baseline: Baseline(preset: "fixed-anvil"), duration_s: 0.02, window_s: 0.01, hands: [Preset("sample-1")])"#;
        let p = plan(parse_study(std::path::Path::new("t.ron"), src.into()).unwrap()).unwrap();
        let settings = RunSettings {
            metrics: p.file.study.metrics.clone(),
            daily_hours: p.file.study.daily_hours,
            error_levels: None,
            replicas: None,
        };
        let cache = Cache::new(d.path()).unwrap();
        let hash = run_hash(&p.runs[0], &settings);
        std::fs::write(cache.record_path(&hash), b"not a record").unwrap();
        let (warn, told) = crate::study::warning::kept();
        let opts = ExecOptions {
            cache: Some(cache),
            warn,
            ..ExecOptions::default()
        };
        let (cached, corrupt) = (AtomicUsize::new(0), AtomicUsize::new(0));
        assert!(lookup(&p.runs[0], &hash, &opts, &cached, &corrupt).is_none());
        assert_eq!(corrupt.into_inner(), 1);
        let told = told.lock().unwrap();
        assert!(
            matches!(told.as_slice(), [Warning::CorruptCacheRecord { hash: h, .. }] if *h == hash),
            "{told:?}"
        );
    }

    #[test]
    fn the_estimate_counts_the_batches_the_executor_forms() {
        for points in [0usize, 2, 3, 7, 9, 16, 20] {
            let values: Vec<String> = (0..points).map(|k| format!("{}", 60 + k)).collect();
            let sweep = if points == 0 {
                String::new()
            } else {
                format!(
                    r#"Variant(name: "z", sweep: Some(Values(path: "grip.z_hz", values: [{}])))"#,
                    values.join(", ")
                )
            };
            let src = format!(
                r#"Study(title: "t", baseline: Baseline(preset: "fixed-anvil"), duration_s: 0.02, window_s: 0.01, hands: [Preset("sample-1")], variants: [{sweep}])"#
            );
            let p = plan(parse_study(std::path::Path::new("t.ron"), src).unwrap()).unwrap();
            let all: Vec<usize> = (0..p.runs.len()).collect();
            for width in crate::model::batch::supported_widths() {
                let mut formed: Vec<(usize, usize)> = batches(&p.runs, &all, width)
                    .iter()
                    .map(|(ks, l)| (ks.len(), *l))
                    .collect();
                formed.sort();
                let mut counted: Vec<(usize, usize)> = batch_shape(p.runs.len() as u128, width)
                    .iter()
                    .flat_map(|&(n, len, lanes)| std::iter::repeat_n((len as usize, lanes), n as usize))
                    .collect();
                counted.sort();
                assert_eq!(formed, counted, "{} runs on {width} lanes", p.runs.len());
            }
        }
    }
}
