//! The orchestrator: one place that resolves what a `mitigate run` or
//! `mitigate merge` does — cache mode, shard, run settings, threads, the
//! size guard and the output target — runs the plan (plain, validation or
//! calibration) through the executor and hands the results to the report
//! writer.

pub mod cache;
pub mod exec;
pub mod result;

use crate::study::analysis::calibrate;
use crate::study::analysis::measure::{self, Measured};
use crate::study::expand::{parse_study, plan, Plan, RunSpec};
use crate::study::report::{write_report, TopRow};
use crate::study::run::cache::Cache;
use crate::study::run::exec::{execute, ExecOptions, OnComputed};
use crate::study::run::result::{run_hash, ExecStats, RunResult, RunSettings, MODEL_VERSION};
use crate::study::store::output::{self, default_cache_dir, default_report_dir, Target};
use crate::study::store::stored::{is_valid_shard, partial_shard, shard_indices, verify_report, VerifiedReport};
use crate::study::StudyError;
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

/// Options of `mitigate run`.
#[derive(Clone)]
pub struct RunOptions {
    /// Report directory; default `reports/<study stem>`.
    pub out: Option<PathBuf>,
    pub threads: Option<usize>,
    pub progress: bool,
    pub cache: CacheMode,
    /// Run only slice I of N (1-based) and write a partial report.
    pub shard: Option<(usize, usize)>,
    /// Told after every computed run (see `exec::OnComputed`).
    pub on_computed: Option<OnComputed>,
    /// Run even beyond the confirmation limits of `budget` (`--yes`).
    pub confirm_large: bool,
    /// SIMD lanes per batch (`--lanes`); `None` = the widest this CPU runs.
    pub lanes: Option<usize>,
}

impl Default for RunOptions {
    fn default() -> Self {
        Self {
            out: None,
            threads: None,
            progress: false,
            cache: CacheMode::Default,
            shard: None,
            on_computed: None,
            confirm_large: false,
            lanes: None,
        }
    }
}

/// Worker threads for a request: all cores by default, never more than the
/// machine has (more only slow the runs down); a clamp is said on stderr.
pub fn clamp_threads(requested: Option<usize>) -> usize {
    let machine = crate::study::expand::budget::machine_threads();
    match requested {
        Some(t) if t > machine => {
            eprintln!("note: --threads {t} is more than this machine's {machine} cores; using {machine}");
            machine
        }
        Some(t) => t.max(1),
        None => machine,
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
    /// The run cache the study used (`None`: without a cache, or a merge).
    pub cache: Option<PathBuf>,
}

/// Runs a planned study and writes its report.
pub fn run_study(plan: Plan, opts: &RunOptions) -> Result<StudyOutcome, StudyError> {
    if plan.file.study.calibration.is_some() && opts.shard.is_some() {
        return Err(plan.file.error_at(
            "calibration",
            0,
            "a calibration runs in rounds and cannot be sharded; run it whole".into(),
        ));
    }
    if let Some((i, n)) = opts.shard {
        check_shard(i, n)?;
    }
    if opts.threads == Some(0) {
        return Err(StudyError::Usage("--threads 0: give at least one thread".into()));
    }
    if let Some(w) = opts.lanes {
        if !crate::model::batch::supports(w) {
            let widths: Vec<String> = crate::model::batch::supported_widths().map(|w| w.to_string()).collect();
            let listed = match widths.split_last() {
                Some((last, rest)) if !rest.is_empty() => format!("{} or {last}", rest.join(", ")),
                _ => widths.join(""),
            };
            return Err(StudyError::Usage(format!(
                "--lanes {w}: this CPU runs {listed} lanes; give one of those"
            )));
        }
    }
    let confirmed = opts.confirm_large || plan.file.study.confirm_large;
    // an optimisation: the runs of one design, checked once here
    let per_design = match &plan.file.study.optimize {
        // an optimisation's runs are its budget (and the baseline's), not the variants as written
        Some(opt) => {
            if opts.shard.is_some() {
                return Err(plan.file.error_at(
                    "optimize",
                    0,
                    "an optimisation runs design after design and cannot be sharded; run it whole".into(),
                ));
            }
            let per_design = crate::study::expand::optimize::check(&plan, opt)?;
            crate::study::expand::optimize::estimate(&plan, opt, per_design).check_confirmed(confirmed)?;
            per_design
        }
        None => {
            plan.estimate.check_confirmed(confirmed)?;
            0
        }
    };
    // measurements (records read and analysed once) and calibration settings
    // are checked before anything runs
    let measured = measure::load(&plan)?;
    if let Some(cal) = &plan.file.study.calibration {
        calibrate::check_calibration(&plan, cal, &measured)?;
    }
    let threads = clamp_threads(opts.threads);
    let out = opts.out.clone().unwrap_or_else(|| default_report_dir(&plan.file.path));
    // refuse a target we may not replace before anything runs: one that
    // holds an input of the study or the cache, or that is not ours
    check_outside(&out, &study_inputs(&plan), "an input of the study")?;
    let cache_dir = cache_dir(&opts.cache, &plan.file.path);
    if let Some(d) = &cache_dir {
        check_outside(&out, std::slice::from_ref(d), "the run cache")?;
        check_cache_dir(d)?;
    }
    let target = output::claim(&out, hands_file(&plan))?;
    let cache = open_cache(cache_dir.clone())?;
    let settings = settings_of(&plan);
    let exec_opts = ExecOptions {
        threads: Some(threads),
        progress: opts.progress,
        cache,
        on_computed: opts.on_computed.clone(),
        lane_width: opts.lanes,
    };
    let t0 = Instant::now();
    let (plan, results, stats) = match (&plan.file.study.calibration, &plan.file.study.optimize) {
        (None, Some(opt)) => {
            let mut run = |specs: &[RunSpec]| execute(specs, &settings, &exec_opts);
            // a study without an error estimate reruns its best design and the baseline with one
            let with_errors = RunSettings {
                error_levels: Some(plan.file.study.error_levels),
                ..settings.clone()
            };
            let mut rerun = |specs: &[RunSpec]| execute(specs, &with_errors, &exec_opts);
            let rerun: Option<&mut crate::study::analysis::calibrate::Executor> =
                (!plan.file.study.error_estimate).then_some(&mut rerun);
            let searched = crate::study::analysis::optimize::search(&plan, opt, per_design, &mut run, rerun)?;
            let hands = plan.hands.clone();
            let paths = opt.variables.iter().map(|v| v.path.clone()).collect();
            let evaluated = Plan {
                forms: plan.forms.clone(),
                ..plan.with_runs(searched.variants, searched.runs, hands, paths)
            };
            (evaluated, searched.results, searched.stats)
        }
        (Some(cal), _) => {
            let mut run = |specs: &[RunSpec]| execute(specs, &settings, &exec_opts);
            let searched = calibrate::search(&plan, cal, &measured, &mut run)?;
            let hands = vec![calibrate::CALIBRATED_HAND.to_string()];
            let paths = calibrate::calibrated_paths();
            let evaluated = plan.with_runs(searched.variants, searched.runs, hands, paths);
            (evaluated, searched.results, searched.stats)
        }
        (None, None) => {
            let selected: Vec<RunSpec> = shard_indices(plan.runs.len(), opts.shard)
                .into_iter()
                .map(|k| plan.runs[k].clone())
                .collect();
            let (results, stats) = execute(&selected, &settings, &exec_opts);
            (plan, results, stats)
        }
    };
    let wall_s = t0.elapsed().as_secs_f64();
    let outcome = finish(&plan, &results, &measured, &target, opts.shard, threads, stats, wall_s)?;
    Ok(StudyOutcome {
        cache: cache_dir,
        ..outcome
    })
}

/// Everything `mitigate check` verifies beyond the plan: an optimisation,
/// the measurements (records read and analysed) and the calibration
/// settings. Returns the runs of one design when the study optimises.
pub fn check_inputs(plan: &Plan) -> Result<Option<usize>, StudyError> {
    let per_design = match &plan.file.study.optimize {
        Some(opt) => Some(crate::study::expand::optimize::check(plan, opt)?),
        None => None,
    };
    let measured = measure::load(plan)?;
    if let Some(cal) = &plan.file.study.calibration {
        calibrate::check_calibration(plan, cal, &measured)?;
    }
    Ok(per_design)
}

/// Parses a shard `I/N` (1 ≤ I ≤ N), as `--shard` takes it.
pub fn parse_shard(s: &str) -> Result<(usize, usize), StudyError> {
    let bad = |message: String| StudyError::Usage(format!("--shard {s}: {message}"));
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
        return Err(StudyError::Usage(format!("--shard {i}/{n}: give I/N with 1 ≤ I ≤ N")));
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
    let refuse = |why: String| {
        StudyError::Usage(format!(
            "the cache {} {why}; give --cache a cache folder (new, empty, or holding only cache records), \
             or --no-cache; nothing was run or written",
            dir.display()
        ))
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
    Cache::new(&dir).map(Some).map_err(|e| StudyError::Write {
        path: dir.display().to_string(),
        message: format!("cannot open the run cache: {e}"),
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
    let measured = s.type_test.iter().flat_map(|t| &t.measured);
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
        cache: None,
    })
}

/// Combines partial (sharded) reports into the full report in `out`.
/// Refused before anything is read: an `out` that is one of the partials
/// or lies inside one (an input is never replaced, `force` or not), and an
/// `out` that is itself a partial report (merge writes a full one; `force`
/// replaces it). Every partial is verified whole; partials of different
/// studies or models, a run given twice and a missing run are refused.
pub fn merge(partials: &[PathBuf], out: &Path, force: bool) -> Result<StudyOutcome, StudyError> {
    if partials.is_empty() {
        return Err(StudyError::Merge("give at least one partial report directory".into()));
    }
    check_merge_target(partials, out, force)?;
    let reports: Vec<VerifiedReport> = partials.iter().map(|d| verify_report(d)).collect::<Result<_, _>>()?;
    // a merged report carries digests of its own: it takes no file it cannot check
    if let Some((dir, _)) = partials.iter().zip(&reports).find(|(_, r)| !r.sealed) {
        return Err(StudyError::Merge(format!(
            "{}: its {} records no digests of the report's files (an earlier mitigate wrote it), so they cannot \
             be checked and merge does not take it: rerun its shard with this mitigate",
            dir.display(),
            output::MANIFEST
        )));
    }
    let (first_dir, first) = (&partials[0], &reports[0].manifest);
    for (dir, r) in partials.iter().zip(&reports) {
        let m = &r.manifest;
        if m.study_hash != first.study_hash {
            return Err(StudyError::Merge(format!(
                "{} is a report of {} (study hash {}) but {} is one of {} (study hash {}): merge the shards of one study",
                first_dir.display(),
                first.study_file,
                first.study_hash,
                dir.display(),
                m.study_file,
                m.study_hash
            )));
        }
        if m.model_version != MODEL_VERSION {
            return Err(StudyError::Merge(format!(
                "{} was computed by model {}, this is {MODEL_VERSION}: rerun its shard",
                dir.display(),
                m.model_version
            )));
        }
    }
    let file = parse_study(Path::new(&first.study_file), first.study_source.clone())?;
    let threads = first.threads;
    let plan = plan(file)?;
    let measured = measure::load(&plan)?;
    let settings = settings_of(&plan);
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
                return Err(StudyError::Merge(format!(
                    "{}: run {k} does not match the study's run list: the shard was run with other parameters \
                     (a hands file or record the study reads, or mitigate's model, changed since); rerun the shards",
                    dir.display()
                )));
            }
            let spec = &plan.runs[k];
            if (&run.variant, &run.hand, &run.form) != (&spec.variant, &spec.hand, &spec.form) {
                return Err(StudyError::Merge(format!(
                    "{}: run {k} is variant `{}` with hand `{}` where the study names it variant `{}` with hand `{}`: \
                     the report and its study disagree; rerun the shard",
                    dir.display(),
                    run.variant,
                    run.hand,
                    spec.variant,
                    spec.hand
                )));
            }
            if let Some((_, other)) = &slots[k] {
                return Err(StudyError::Merge(format!(
                    "run {k} is in both {} and {}: give each shard once",
                    other.display(),
                    dir.display()
                )));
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
        return Err(StudyError::Merge(format!(
            "the partial reports miss {} of {} runs (first missing: run {}); merge every shard",
            missing.len(),
            slots.len(),
            missing[0]
        )));
    }
    let results: Vec<RunResult> = slots.into_iter().map(|s| s.expect("checked").0).collect();
    // the merged report replaces its directory whole, as a run's does
    check_outside(out, &study_inputs(&plan), "an input of the study")?;
    let target = output::claim(out, hands_file(&plan))?;
    finish(&plan, &results, &measured, &target, None, threads, stats, wall)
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
    plan.file.study.calibration.as_ref().map(|c| c.write_hands.as_str())
}

fn settings_of(plan: &Plan) -> RunSettings {
    RunSettings {
        metrics: plan.file.study.metrics.clone(),
        daily_hours: plan.file.study.daily_hours,
        error_levels: plan.file.study.error_estimate.then_some(plan.file.study.error_levels),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::expand::parse_study;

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
