//! The orchestrator: one place that resolves what a `mitigate run` or
//! `mitigate merge` does — the options checked against the plan before
//! anything runs ([`RunOptions::resolve`]: shard, threads, lanes, the size
//! guard, the inputs, the output target and the cache) — runs the plan as
//! its kind runs (plain, optimisation or calibration) through the executor
//! and hands the results to the report writer.

pub mod cache;
pub mod exec;
pub mod result;

use crate::study::analysis::calibrate;
use crate::study::analysis::measure::{self, Measured};
use crate::study::expand::{parse_study, plan, Plan, RunSpec, StudyKind};
use crate::study::report::document::Section;
use crate::study::report::{write_report, TopRow};
use crate::study::run::cache::Cache;
use crate::study::run::exec::{execute, with_heartbeat, ExecOptions, OnComputed, OnProgress, Progress, PROGRESS_EVERY};
use crate::study::run::result::{run_hash, ExecStats, RunResult, RunSettings, MODEL_VERSION};
use crate::study::store::output::{self, default_cache_dir, default_report_dir, Target};
use crate::study::store::stored::{is_valid_shard, partial_shard, shard_indices, verify_report, VerifiedReport};
use crate::study::warning::{Warn, Warning};
use crate::study::{ReportError, StudyError};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Where the run cache lives.
#[derive(Debug, Clone, PartialEq)]
pub enum CacheMode {
    /// `.mitigate-cache/` beside the study file (named so as not to take a
    /// folder of another tool; shared by the studies of its folder,
    /// found by every rerun whatever its `--out`).
    Default,
    Dir(PathBuf),
    Off,
}

/// Options of `mitigate run`, as given.
#[derive(Clone)]
pub struct RunOptions {
    /// Report directory; default `reports/<study stem>`.
    pub out: Option<PathBuf>,
    pub threads: Option<usize>,
    /// A progress bar on a terminal.
    pub progress: bool,
    /// Told how far the runs have got (see `exec::OnProgress`).
    pub on_progress: Option<OnProgress>,
    /// Its period; `None` = `exec::PROGRESS_EVERY`.
    pub progress_every: Option<std::time::Duration>,
    pub cache: CacheMode,
    /// Run only slice I of N (1-based) and write a partial report.
    pub shard: Option<(usize, usize)>,
    /// Told after every computed run (see `exec::OnComputed`).
    pub on_computed: Option<OnComputed>,
    /// Run even beyond the confirmation limits of `budget` (`--yes`).
    pub confirm_large: bool,
    /// Replace a report at `out` whose files were edited since mitigate
    /// wrote them (`--force`; without it such a report is refused).
    pub force: bool,
    /// SIMD lanes per batch (`--lanes`); `None` = the widest this CPU runs.
    pub lanes: Option<usize>,
    /// Told every warning as it happens (default: dropped).
    pub warn: Warn,
}

impl Default for RunOptions {
    fn default() -> Self {
        Self {
            out: None,
            threads: None,
            progress: false,
            on_progress: None,
            progress_every: None,
            cache: CacheMode::Default,
            shard: None,
            on_computed: None,
            confirm_large: false,
            force: false,
            lanes: None,
            warn: Warn::default(),
        }
    }
}

/// The options of a run resolved against its plan and checked: what
/// [`run_study`] executes, decided before anything runs or is written.
#[derive(Debug, Clone)]
pub struct Resolved {
    /// Worker threads (clamped to the machine's cores).
    pub threads: usize,
    pub shard: Option<(usize, usize)>,
    /// The report directory.
    pub out: PathBuf,
    /// The run cache's directory (`None`: without a cache).
    pub cache_dir: Option<PathBuf>,
    pub inputs: Inputs,
}

/// What a study reads beyond its plan, checked before anything runs.
#[derive(Debug, Clone)]
pub struct Inputs {
    /// The measurements (records read and analysed once).
    pub measured: Vec<Measured>,
    /// The runs of one design, when the study optimises.
    pub per_design: Option<usize>,
}

impl RunOptions {
    /// The options checked against `plan` and resolved, before anything
    /// runs: the shard (refused for a calibration and an optimisation),
    /// threads and lanes, the size guard, the inputs ([`check_inputs`]),
    /// the output target and the cache. Warnings are told to `self.warn`.
    pub fn resolve(&self, plan: &Plan) -> Result<Resolved, StudyError> {
        self.check_values(plan)?;
        let confirmed = self.confirm_large || plan.file.study.confirm_large;
        let inputs = checked_inputs(plan, Some(confirmed))?;
        let (threads, clamped) = clamp_threads(self.threads);
        if let Some(w) = clamped {
            self.warn.say(w);
        }
        let out = self.out.clone().unwrap_or_else(|| default_report_dir(&plan.file.path));
        // refuse a target we may not replace before anything runs: one that
        // holds an input of the study or the cache, or that is not ours
        check_outside(&out, &study_inputs(plan), "an input of the study")?;
        let cache_dir = cache_dir(&self.cache, &plan.file.path);
        if let Some(d) = &cache_dir {
            check_outside(&out, std::slice::from_ref(d), "the run cache")?;
            check_cache_dir(d)?;
        }
        Ok(Resolved {
            threads,
            shard: self.shard,
            out,
            cache_dir,
            inputs,
        })
    }

    /// The shard (a study run in rounds or design after design is not
    /// sharded), the thread count and the lane width.
    fn check_values(&self, plan: &Plan) -> Result<(), StudyError> {
        if let (StudyKind::Calibration(_), Some(_)) = (&plan.kind, self.shard) {
            return Err(plan.file.error_at(
                "calibration",
                0,
                "a calibration runs in rounds and cannot be sharded; run it whole".into(),
            ));
        }
        if let Some((i, n)) = self.shard {
            check_shard(i, n)?;
        }
        if self.threads == Some(0) {
            return Err(StudyError::Usage {
                option: "--threads",
                value: "0".into(),
                fix: "give at least one thread".into(),
            });
        }
        if let Some(w) = self.lanes {
            check_lanes(w)?;
        }
        if let (StudyKind::Optimization(_), Some(_)) = (&plan.kind, self.shard) {
            return Err(plan.file.error_at(
                "optimize",
                0,
                "an optimisation runs design after design and cannot be sharded; run it whole".into(),
            ));
        }
        Ok(())
    }
}

/// A lane width this CPU runs.
fn check_lanes(w: usize) -> Result<(), StudyError> {
    if crate::model::batch::supports(w) {
        return Ok(());
    }
    let widths: Vec<String> = crate::model::batch::supported_widths().map(|w| w.to_string()).collect();
    let listed = match widths.split_last() {
        Some((last, rest)) if !rest.is_empty() => format!("{} or {last}", rest.join(", ")),
        _ => widths.join(""),
    };
    Err(StudyError::Usage {
        option: "--lanes",
        value: w.to_string(),
        fix: format!("this CPU runs {listed} lanes; give one of those"),
    })
}

/// Worker threads for a request: all cores by default, never more than the
/// machine has (more only slow the runs down); a clamp comes with its warning.
pub fn clamp_threads(requested: Option<usize>) -> (usize, Option<Warning>) {
    clamp_to(requested, crate::study::expand::budget::machine_threads())
}

fn clamp_to(requested: Option<usize>, machine: usize) -> (usize, Option<Warning>) {
    match requested {
        Some(t) if t > machine => (machine, Some(Warning::ThreadsClamped { requested: t, machine })),
        Some(t) => (t.max(1), None),
        None => (machine, None),
    }
}

/// What a study run produced.
#[derive(Debug, Clone)]
pub struct StudyOutcome {
    pub report_dir: PathBuf,
    pub runs: usize,
    pub failed: usize,
    pub stats: ExecStats,
    pub wall_s: f64,
    /// The ranking's rows, best first.
    pub top: Vec<TopRow>,
    /// The report's first screen (the Answer; an optimisation's best
    /// design), as the report shows it.
    pub answer: Option<Section>,
    /// The run cache the study used (`None`: without a cache, or a merge).
    pub cache: Option<PathBuf>,
}

/// Runs a planned study and writes its report: the options resolved, the
/// target claimed, the plan executed as its kind runs, the report written.
pub fn run_study(plan: Plan, opts: &RunOptions) -> Result<StudyOutcome, StudyError> {
    let r = opts.resolve(&plan)?;
    // the cache opened (created) first: one that cannot be is refused before the target is claimed
    let cache = open_cache(r.cache_dir.clone())?;
    let target = output::claim_replacing(&r.out, hands_file(&plan), opts.force, &opts.warn)?;
    let exec_opts = ExecOptions {
        threads: Some(r.threads),
        progress: opts.progress,
        on_progress: opts.on_progress.clone(),
        progress_every: opts.progress_every,
        cache,
        on_computed: opts.on_computed.clone(),
        lane_width: opts.lanes,
        warn: opts.warn.clone(),
    };
    let t0 = Instant::now();
    let (plan, results, stats) = execute_plan(plan, &r, &exec_opts)?;
    let wall_s = t0.elapsed().as_secs_f64();
    let measured = &r.inputs.measured;
    // the report is written while the progress goes on being told (its figures take a while)
    let write = || finish(&plan, &results, measured, &target, r.shard, r.threads, stats, wall_s);
    let outcome = match &opts.on_progress {
        Some(tell) => {
            let done = results.len();
            let told = || {
                tell(&Progress {
                    done,
                    total: done,
                    cached: stats.cached,
                    elapsed_s: t0.elapsed().as_secs_f64(),
                    finished: false,
                    writing: true,
                })
            };
            with_heartbeat(opts.progress_every.unwrap_or(PROGRESS_EVERY), &told, write)
        }
        None => write(),
    }?;
    Ok(StudyOutcome {
        cache: r.cache_dir,
        ..outcome
    })
}

/// Runs the plan as its kind runs: an optimisation's search, a
/// calibration's rounds, or the planned runs (of the shard). Returns the
/// plan of the runs evaluated, their results and the executor's counts.
fn execute_plan(
    plan: Plan,
    r: &Resolved,
    exec_opts: &ExecOptions,
) -> Result<(Plan, Vec<RunResult>, ExecStats), StudyError> {
    let settings = settings_of(&plan);
    let mut run = |specs: &[RunSpec]| execute(specs, &settings, exec_opts);
    match &plan.kind {
        StudyKind::Optimization(opt) => {
            // a study without an error estimate reruns its best design and the baseline with one
            let with_errors = RunSettings {
                error_levels: Some(plan.file.study.error_levels),
                ..settings.clone()
            };
            let mut rerun = |specs: &[RunSpec]| execute(specs, &with_errors, exec_opts);
            // (replicated runs carry their uncertainty already)
            let bare = !plan.file.study.error_estimate && plan.file.study.replicas.is_none();
            let rerun: Option<&mut calibrate::Executor> = bare.then_some(&mut rerun);
            let per_design = r
                .inputs
                .per_design
                .expect("an optimisation's design is checked in resolve");
            let searched = crate::study::analysis::optimize::search(&plan, opt, per_design, &mut run, rerun)?;
            let hands = plan.hands.clone();
            let paths = opt.variables.iter().map(|v| v.path.clone()).collect();
            let evaluated = Plan {
                forms: plan.forms.clone(),
                ..plan.with_runs(searched.variants, searched.runs, hands, paths)
            };
            Ok((evaluated, searched.results, searched.stats))
        }
        StudyKind::Calibration(cal) => {
            let searched = calibrate::search(&plan, cal, &r.inputs.measured, &mut run)?;
            let hands = vec![calibrate::CALIBRATED_HAND.to_string()];
            let paths = calibrate::calibrated_paths();
            let evaluated = plan.with_runs(searched.variants, searched.runs, hands, paths);
            Ok((evaluated, searched.results, searched.stats))
        }
        StudyKind::Ranking | StudyKind::TypeTest(_) => {
            let selected: Vec<RunSpec> = shard_indices(plan.runs.len(), r.shard)
                .into_iter()
                .map(|k| plan.runs[k].clone())
                .collect();
            let (results, stats) = run(&selected);
            Ok((plan, results, stats))
        }
    }
}

/// Everything `mitigate check` verifies beyond the plan, as a run checks
/// it: an optimisation, the measurements (records read and analysed) and
/// the calibration settings. Returns the runs of one design when the study
/// optimises.
pub fn check_inputs(plan: &Plan) -> Result<Option<usize>, StudyError> {
    checked_inputs(plan, None).map(|i| i.per_design)
}

/// The inputs checked, in this order: an optimisation's design, the cost
/// confirmed (when `confirmed` is given: a run, not a check), the
/// measurements loaded, the calibration settings.
fn checked_inputs(plan: &Plan, confirmed: Option<bool>) -> Result<Inputs, StudyError> {
    let per_design = match &plan.kind {
        StudyKind::Optimization(opt) => Some(crate::study::expand::optimize::check(plan, opt)?),
        _ => None,
    };
    if let Some(confirmed) = confirmed {
        // an optimisation's runs are its budget (and the baseline's), not the variants as written
        match (&plan.kind, per_design) {
            (StudyKind::Optimization(opt), Some(n)) => {
                crate::study::expand::optimize::estimate(plan, opt, n).check_confirmed(confirmed)?
            }
            _ => plan.estimate.check_confirmed(confirmed)?,
        }
    }
    let measured = measure::load(plan)?;
    if let StudyKind::Calibration(cal) = &plan.kind {
        calibrate::check_calibration(plan, cal, &measured)?;
    }
    Ok(Inputs { measured, per_design })
}

/// Parses a shard `I/N` (1 ≤ I ≤ N), as `--shard` takes it.
pub fn parse_shard(s: &str) -> Result<(usize, usize), StudyError> {
    let bad = |fix: String| StudyError::Usage {
        option: "--shard",
        value: s.to_string(),
        fix,
    };
    let (i, n) = s.split_once('/').ok_or_else(|| bad("give I/N, e.g. 1/3".into()))?;
    let i: usize = i
        .trim()
        .parse()
        .map_err(|_| bad(format!("shard index `{i}` is not a number")))?;
    let n: usize = n
        .trim()
        .parse()
        .map_err(|_| bad(format!("shard count `{n}` is not a number")))?;
    check_shard(i, n)?;
    Ok((i, n))
}

/// Checks a shard I/N.
pub fn check_shard(i: usize, n: usize) -> Result<(), StudyError> {
    if !is_valid_shard(i, n) {
        return Err(StudyError::Usage {
            option: "--shard",
            value: format!("{i}/{n}"),
            fix: "give I/N with 1 ≤ I ≤ N".into(),
        });
    }
    Ok(())
}

/// The cache of a run, or none.
/// The cache directory of a run, or none.
fn cache_dir(mode: &CacheMode, study: &Path) -> Option<PathBuf> {
    match mode {
        CacheMode::Off => None,
        CacheMode::Default => Some(default_cache_dir(study)),
        CacheMode::Dir(d) => Some(d.clone()),
    }
}

/// A cache folder is accepted when it is new, or a directory that holds
/// nothing but cache records and their temporaries (`cache::is_record_name`,
/// `cache::temporary_pid`), and when it lies in no mitigate report (which
/// could then no longer be rerun into). Anything else is bad input.
fn check_cache_dir(dir: &Path) -> Result<(), StudyError> {
    let refuse = |why: String| StudyError::Cache {
        path: dir.display().to_string(),
        why,
    };
    let resolved = output::resolved(dir);
    if let Some(report) = resolved.ancestors().find(|a| output::is_mitigate_report(a)) {
        return Err(refuse(format!("lies in the mitigate report {}", report.display())));
    }
    match std::fs::metadata(dir) {
        Err(_) => return Ok(()),
        Ok(m) if !m.is_dir() => return Err(refuse("is not a directory".into())),
        Ok(_) => {}
    }
    let entries = std::fs::read_dir(dir).map_err(|e| refuse(format!("cannot be listed ({e})")))?;
    let mut foreign: Vec<String> = entries
        .filter_map(Result::ok)
        .filter(|e| {
            let name = e.file_name().to_string_lossy().to_string();
            let named = cache::is_record_name(&name) || cache::temporary_pid(&name).is_some();
            !(named && e.file_type().is_ok_and(|t| t.is_file()))
        })
        .map(|e| e.file_name().to_string_lossy().to_string())
        .collect();
    if foreign.is_empty() {
        return Ok(());
    }
    foreign.sort();
    let more = foreign.len().saturating_sub(5);
    foreign.truncate(5);
    Err(refuse(format!(
        "holds what is not a cache record: {}{}",
        foreign.join(", "),
        if more > 0 {
            format!(" and {more} more")
        } else {
            String::new()
        }
    )))
}

/// The cache in `dir`, or none (checked with [`check_cache_dir`] before the
/// target is claimed).
fn open_cache(dir: Option<PathBuf>) -> Result<Option<Cache>, StudyError> {
    let Some(dir) = dir else { return Ok(None) };
    Cache::new(&dir).map(Some).map_err(|e| StudyError::Cache {
        path: dir.display().to_string(),
        why: format!("cannot be created or opened ({e})"),
    })
}

/// Refuses a report target `out` that holds (or is) one of `paths`: the
/// report replaces its directory whole, so it would destroy them.
fn check_outside(out: &Path, paths: &[PathBuf], what: &str) -> Result<(), StudyError> {
    let target = output::resolved(out);
    match paths.iter().find(|p| output::resolved(p).starts_with(&target)) {
        Some(p) => Err(StudyError::Refused {
            path: out.display().to_string(),
            reason: format!(
                "it holds {what} ({}), which the report would replace; choose another --out \
                 (or move the file); nothing was run or written",
                p.display()
            ),
        }),
        None => Ok(()),
    }
}

/// Every file a study names, relative to its own folder: the study file,
/// the hands files of its population and of each form, the records of its
/// measurements and of its type test's measured operators. A report target
/// that holds one of them is refused (the report replaces its directory).
pub fn study_inputs(plan: &Plan) -> Vec<PathBuf> {
    use crate::study::expand::spec::HandRef;
    let s = &plan.file.study;
    let dir = plan.file.path.parent().map(Path::to_path_buf).unwrap_or_default();
    let hands_files = |hands: &[HandRef]| -> Vec<PathBuf> {
        hands
            .iter()
            .filter_map(|h| match h {
                HandRef::File(rel) => Some(dir.join(rel)),
                _ => None,
            })
            .collect()
    };
    let mut v = vec![plan.file.path.clone()];
    v.extend(hands_files(&s.hands));
    for f in &s.forms {
        v.extend(hands_files(f.hands.as_deref().unwrap_or_default()));
    }
    let measured = plan.kind.type_test().into_iter().flat_map(|t| &t.measured);
    v.extend(
        s.measurements
            .iter()
            .chain(measured)
            .filter_map(|m| m.record.as_ref().map(|r| dir.join(r))),
    );
    v
}

/// Writes the report and sums up what happened.
#[allow(clippy::too_many_arguments)]
fn finish(
    plan: &Plan,
    results: &[RunResult],
    measured: &[Measured],
    target: &Target,
    shard: Option<(usize, usize)>,
    threads: usize,
    stats: ExecStats,
    wall_s: f64,
) -> Result<StudyOutcome, StudyError> {
    let written = write_report(plan, results, measured, target, shard, threads, stats, wall_s)?;
    Ok(StudyOutcome {
        report_dir: written.dir,
        runs: results.len(),
        failed: results.iter().filter(|r| !r.is_ok()).count(),
        stats,
        wall_s,
        top: written.top,
        answer: written.answer,
        cache: None,
    })
}

/// Combines partial (sharded) reports into the full report in `out`.
/// Refused before anything is read: an `out` that is one of the partials
/// or lies inside one (an input is never replaced, `force` or not), and an
/// `out` that is itself a partial report (merge writes a full one; `force`
/// replaces it). Every partial is verified whole; partials of different
/// studies or models, a run given twice and a missing run are refused.
pub fn merge(partials: &[PathBuf], out: &Path, force: bool, warn: &Warn) -> Result<StudyOutcome, StudyError> {
    if partials.is_empty() {
        return Err(ReportError::NoPartials.into());
    }
    check_merge_target(partials, out, force)?;
    let reports: Vec<VerifiedReport> = partials.iter().map(|d| verify_report(d)).collect::<Result<_, _>>()?;
    check_partials(partials, &reports)?;
    let first = &reports[0].manifest;
    let file = parse_study(Path::new(&first.study_file), first.study_source.clone())?;
    let threads = first.threads;
    let plan = plan(file)?;
    let search = match plan.kind {
        StudyKind::Optimization(_) => Some("an optimisation"),
        StudyKind::Calibration(_) => Some("a calibration"),
        StudyKind::Ranking | StudyKind::TypeTest(_) => None,
    };
    if let Some(kind) = search {
        return Err(ReportError::NotMergeable {
            dir: partials[0].display().to_string(),
            kind,
        }
        .into());
    }
    let measured = measure::load(&plan)?;
    let (results, stats, wall) = merged_runs(partials, reports, &plan)?;
    // the merged report replaces its directory whole, as a run's does
    check_outside(out, &study_inputs(&plan), "an input of the study")?;
    // `force` replaces a partial report at `out`, never files the user edited
    let target = output::claim(out, hands_file(&plan), warn)?;
    finish(&plan, &results, &measured, &target, None, threads, stats, wall)
}

/// The partials belong together: each sealed (a merged report carries
/// digests of its own: it takes no file it cannot check), all of one study
/// and of this model.
fn check_partials(partials: &[PathBuf], reports: &[VerifiedReport]) -> Result<(), StudyError> {
    if let Some((dir, _)) = partials.iter().zip(reports).find(|(_, r)| !r.sealed) {
        let dir = dir.display().to_string();
        return Err(ReportError::Unsealed { dir }.into());
    }
    if let Some((dir, _)) = partials.iter().zip(reports).find(|(_, r)| !r.authentic) {
        let dir = dir.display().to_string();
        return Err(ReportError::Unauthenticated { dir }.into());
    }
    let (first_dir, first) = (&partials[0], &reports[0].manifest);
    for (dir, r) in partials.iter().zip(reports) {
        let m = &r.manifest;
        if m.study_hash != first.study_hash {
            return Err(ReportError::OtherStudy {
                first: first_dir.display().to_string(),
                first_study: first.study_file.clone(),
                first_hash: first.study_hash.clone(),
                dir: dir.display().to_string(),
                study: m.study_file.clone(),
                hash: m.study_hash.clone(),
            }
            .into());
        }
        if m.model_version != MODEL_VERSION {
            return Err(ReportError::OtherModel {
                dir: dir.display().to_string(),
                model: m.model_version.clone(),
                this: MODEL_VERSION,
            }
            .into());
        }
    }
    Ok(())
}

/// Every run of `plan` from the partials, each once, with its timing from
/// its partial's manifest; the executor counts and wall times summed.
fn merged_runs(
    partials: &[PathBuf],
    reports: Vec<VerifiedReport>,
    plan: &Plan,
) -> Result<(Vec<RunResult>, ExecStats, f64), StudyError> {
    let settings = settings_of(plan);
    let mut slots: Vec<Option<(RunResult, &Path)>> = vec![None; plan.runs.len()];
    let mut stats = ExecStats::default();
    let mut wall = 0.0;
    for (dir, report) in partials.iter().zip(reports) {
        let m = report.manifest;
        stats += m.stats;
        wall += m.total_wall_s;
        let timing: std::collections::HashMap<usize, (f64, bool)> =
            m.runs.iter().map(|x| (x.index, (x.wall_s, x.cached))).collect();
        for mut run in report.results.runs {
            let k = run.index;
            if k >= slots.len() || run.hash != run_hash(&plan.runs[k], &settings) {
                let dir = dir.display().to_string();
                return Err(ReportError::OtherRun { dir, run: k }.into());
            }
            let spec = &plan.runs[k];
            if (&run.variant, &run.hand, &run.form) != (&spec.variant, &spec.hand, &spec.form) {
                return Err(ReportError::RunRenamed {
                    dir: dir.display().to_string(),
                    run: k,
                    variant: run.variant,
                    hand: run.hand,
                    want_variant: spec.variant.clone(),
                    want_hand: spec.hand.clone(),
                }
                .into());
            }
            if let Some((_, other)) = &slots[k] {
                return Err(ReportError::RunTwice {
                    run: k,
                    first: other.display().to_string(),
                    second: dir.display().to_string(),
                }
                .into());
            }
            if let Some((w, c)) = timing.get(&k) {
                run.wall_s = *w;
                run.cached = *c;
            }
            slots[k] = Some((run, dir.as_path()));
        }
    }
    let missing: Vec<usize> = slots
        .iter()
        .enumerate()
        .filter(|(_, s)| s.is_none())
        .map(|(k, _)| k)
        .collect();
    if !missing.is_empty() {
        return Err(ReportError::RunsMissing {
            missing: missing.len(),
            total: slots.len(),
            first: missing[0],
        }
        .into());
    }
    let results = slots.into_iter().map(|s| s.expect("checked").0).collect();
    Ok((results, stats, wall))
}

/// Refuses a merge target that is one of the partial reports or lies inside
/// one, whatever `force` says, and one that is a partial report itself
/// unless `force`. Reads only the target's manifest and the inputs' metadata.
fn check_merge_target(partials: &[PathBuf], out: &Path, force: bool) -> Result<(), StudyError> {
    use std::os::unix::fs::MetadataExt;
    let refuse = |reason: String, fix: &str| StudyError::Refused {
        path: out.display().to_string(),
        reason: format!("{reason}; nothing was read or written: {fix}"),
    };
    let id = |p: &Path| std::fs::metadata(p).ok().map(|m| (m.dev(), m.ino()));
    // the nearest existing directory of `out`, resolved, and its ancestors
    let existing = out
        .ancestors()
        .map(|a| if a.as_os_str().is_empty() { Path::new(".") } else { a })
        .find(|a| a.exists())
        .unwrap_or(Path::new("."));
    if let Ok(resolved) = existing.canonicalize() {
        for place in resolved.ancestors() {
            let Some(place_id) = id(place) else { continue };
            if let Some(input) = partials.iter().find(|p| id(p) == Some(place_id)) {
                let how = if place == resolved.as_path() && existing == out {
                    "it is"
                } else {
                    "it lies inside"
                };
                return Err(refuse(
                    format!(
                        "{how} the partial report {} given to merge, and an input is never replaced (not even with --force)",
                        input.display()
                    ),
                    "give a new --out",
                ));
            }
        }
    }
    if let (Some((i, n)), false) = (partial_shard(out), force) {
        return Err(refuse(
            format!("it is a partial report (shard {i}/{n}) and merge writes the full report"),
            "give another --out, or --force to replace that partial report",
        ));
    }
    Ok(())
}

/// The calibrated-hands file the study declares (a name its report may hold).
fn hands_file(plan: &Plan) -> Option<&str> {
    plan.kind.calibration().map(|c| c.write_hands.as_str())
}

fn settings_of(plan: &Plan) -> RunSettings {
    RunSettings {
        metrics: plan.file.study.metrics.clone(),
        daily_hours: plan.file.study.daily_hours,
        error_levels: plan.file.study.error_estimate.then_some(plan.file.study.error_levels),
        replicas: plan.file.study.replicas.as_ref().map(|r| r.plan()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::expand::parse_study;

    #[test]
    fn too_many_threads_are_clamped_with_a_warning() {
        assert_eq!(
            clamp_to(Some(9), 4),
            (
                4,
                Some(Warning::ThreadsClamped {
                    requested: 9,
                    machine: 4
                })
            )
        );
        assert_eq!(clamp_to(Some(3), 4), (3, None));
        assert_eq!(clamp_to(Some(0), 4).0, 1);
        assert_eq!(clamp_to(None, 4), (4, None));
    }

    #[test]
    fn every_file_a_study_names_is_an_input() {
        let d = tempfile::tempdir().unwrap();
        let hands = "[(name: \"h\", x_hz: 11.0, y_hz: 45.0, z_hz: 115.0, damping_ratio: Some(0.45))]";
        for f in ["own.ron", "form.ron"] {
            std::fs::write(d.path().join(f), hands).unwrap();
        }
        let study = d.path().join("s.ron");
        let src = r#"Study(title: "t", baseline: Baseline(preset: "fixed-anvil"), duration_s: 0.02, window_s: 0.01,
            hands: [Preset("sample-1"), File("own.ron")],
            forms: [Form(name: "a", overrides: [Mechanism(Published)]),
                    Form(name: "b", overrides: [Mechanism(Published)], hands: Some([File("form.ron")]))],
            measurements: [Measurement(name: "sample-1", record: Some("m/rec.csv"))])"#;
        let p = crate::study::expand::plan(parse_study(&study, src.into()).unwrap()).unwrap();
        let got = study_inputs(&p);
        for want in ["s.ron", "own.ron", "form.ron", "m/rec.csv"] {
            assert!(got.contains(&d.path().join(want)), "{want} not in {got:?}");
        }
        // a type test's measured operators may name records too
        let src = r#"Study(title: "t", baseline: Baseline(preset: "fixed-anvil"), duration_s: 0.02, window_s: 0.01,
            hands: [Preset("sample-1"), Preset("sample-2")],
            type_test: Some(TypeTest(operators: 2, runs: 2, measured: [
                Measurement(name: "o1", x_g: Some(0.5), y_g: Some(0.4), z_g: Some(0.8), record: Some("o1.csv")),
                Measurement(name: "o2", x_g: Some(0.5), y_g: Some(0.4), z_g: Some(0.8))])))"#;
        let p = crate::study::expand::plan(parse_study(&study, src.into()).unwrap()).unwrap();
        assert!(study_inputs(&p).contains(&d.path().join("o1.csv")));
    }
}
