//! `mitigate run` and `mitigate merge`: a study's report written, and the
//! summary of its outcome printed.

use super::EXIT_RUNS_FAILED;
use anyhow::{Context, Result};
use clap::Args;
use mitigate::study::expand::BASELINE;
use mitigate::study::expand::{plan, read_study};
use mitigate::study::format as fmt;
use mitigate::study::report::render::Terminal;
use mitigate::study::run::exec::{OnProgress, Progress};
use mitigate::study::run::{run_study, CacheMode, RunOptions, StudyOutcome};
use mitigate::study::store::names;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};

#[derive(Args)]
pub struct RunArgs {
    study: PathBuf,
    /// Report directory (default reports/<study stem>).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// SIMD lanes a batch of runs steps in: 1 (one run at a time), 4 (AVX2)
    /// or 8 (AVX-512); default the widest this CPU runs. The numbers do not
    /// depend on it.
    #[arg(long)]
    lanes: Option<usize>,
    /// No progress (a bar on a terminal, else a line every 5 s on stderr)
    /// and no rankings on stdout; the summary and the Answer are printed.
    #[arg(long)]
    quiet: bool,
    /// Recompute every run.
    #[arg(long)]
    no_cache: bool,
    /// Cache folder (default `.mitigate-cache` beside the study file, found by every rerun whatever its --out).
    #[arg(long, conflicts_with = "no_cache")]
    cache: Option<PathBuf>,
    /// Run only slice I of N, e.g. 2/4, and write a partial report.
    #[arg(long, value_parser = parse_shard)]
    shard: Option<(usize, usize)>,
    /// Run even when the study exceeds the confirmation limits (more than
    /// 20 000 runs or about an hour); `mitigate check` shows the estimate.
    #[arg(long)]
    yes: bool,
    /// Replace the report at --out even where its files were edited since
    /// mitigate wrote them (without it such a report is refused, naming them).
    #[arg(long)]
    force: bool,
}

fn parse_shard(s: &str) -> Result<(usize, usize), String> {
    mitigate::study::run::parse_shard(s).map_err(|e| e.to_string())
}

fn load_plan(
    file: mitigate::study::expand::StudyFile,
    study: &std::path::Path,
) -> Result<mitigate::study::expand::Plan> {
    let plan = plan(file)?;
    for w in &plan.warnings {
        eprintln!("warning: {}: {w}", study.display());
    }
    Ok(plan)
}

pub fn run(a: RunArgs) -> Result<u8> {
    // a study beyond the confirmation limits is refused from its counts,
    // before it is expanded run by run
    let file = read_study(&a.study)?;
    let confirmed = a.yes || file.study.confirm_large;
    mitigate::study::expand::check(file.clone())?
        .plan
        .estimate
        .check_confirmed(confirmed)?;
    let plan = load_plan(file, &a.study)?;
    // crash test (tests/cli.rs): abort, as a kill -9 would, after N computed runs
    let abort_after: Option<usize> = std::env::var("MITIGATE_ABORT_AFTER").ok().and_then(|v| v.parse().ok());
    let on_computed: Option<mitigate::study::run::exec::OnComputed> = abort_after.map(|k| {
        std::sync::Arc::new(move |n: usize| {
            if n == k {
                eprintln!("MITIGATE_ABORT_AFTER={n} reached: aborting as a kill would");
                std::process::abort();
            }
        }) as mitigate::study::run::exec::OnComputed
    });
    let opts = RunOptions {
        out: a.out.clone(),
        threads: a.threads,
        progress: !a.quiet,
        on_progress: (!a.quiet && !std::io::stderr().is_terminal()).then(progress_lines),
        progress_every: progress_every()?,
        cache: if a.no_cache {
            CacheMode::Off
        } else if let Some(d) = &a.cache {
            CacheMode::Dir(d.clone())
        } else {
            CacheMode::Default
        },
        shard: a.shard,
        on_computed,
        confirm_large: a.yes,
        force: a.force,
        lanes: a.lanes,
        warn: super::stderr_warnings(),
    };
    let o = run_study(plan, &opts).with_context(|| format!("running {}", a.study.display()))?;
    print_outcome(&o, !a.quiet);
    Ok(if o.failed > 0 { EXIT_RUNS_FAILED } else { 0 })
}

pub fn merge(partials: &[PathBuf], out: &Path, force: bool) -> Result<u8> {
    let o = mitigate::study::run::merge(partials, out, force, &super::stderr_warnings())
        .context("merging partial reports")?;
    print_outcome(&o, true);
    Ok(if o.failed > 0 { EXIT_RUNS_FAILED } else { 0 })
}

/// The progress of a run as lines on stderr, where no bar can be drawn (a
/// log, a pipe): runs done of the total, elapsed time and the time left.
fn progress_lines() -> OnProgress {
    std::sync::Arc::new(|p: &Progress| {
        // a reader that went away (`2>&1 | head`) gets no more lines: a write
        // would end the study with SIGPIPE
        if stderr_closed() {
            return;
        }
        let time = |s: f64| humantime::format_duration(std::time::Duration::from_secs(s.round() as u64)).to_string();
        let cached = if p.cached > 0 {
            format!(" ({} from the cache)", p.cached)
        } else {
            String::new()
        };
        if p.writing {
            eprintln!(
                "progress: {}/{} runs done, {} elapsed, writing the report",
                p.done,
                p.total,
                time(p.elapsed_s)
            );
            return;
        }
        let left = if p.finished {
            "done".to_string()
        } else {
            match p.remaining_s() {
                Some(s) => format!("about {} left", time(s)),
                // the runs go in batches on SIMD lanes: nothing is done before the first batch is
                None => "time left known when the first batch of runs is done".into(),
            }
        };
        eprintln!(
            "progress: {}/{} runs{cached}, {} elapsed, {left}",
            p.done,
            p.total,
            time(p.elapsed_s)
        );
    })
}

/// Whether stderr is a pipe or socket whose reader has gone (a write to it
/// would raise SIGPIPE).
fn stderr_closed() -> bool {
    let mut fd = libc::pollfd {
        fd: 2,
        events: libc::POLLOUT,
        revents: 0,
    };
    // SAFETY: one valid pollfd, no wait.
    let n = unsafe { libc::poll(&mut fd, 1, 0) };
    n > 0 && fd.revents & (libc::POLLERR | libc::POLLHUP) != 0
}

/// The period of the progress lines: 5 s, or `MITIGATE_PROGRESS_EVERY_S`
/// (seconds, > 0; the CLI tests use a short one).
fn progress_every() -> Result<Option<std::time::Duration>> {
    let Ok(v) = std::env::var("MITIGATE_PROGRESS_EVERY_S") else {
        return Ok(None);
    };
    match v.trim().parse::<f64>() {
        Ok(s) if s > 0.0 && s <= 3600.0 => Ok(Some(std::time::Duration::from_secs_f64(s))),
        _ => Err(super::InputError(format!(
            "MITIGATE_PROGRESS_EVERY_S = `{v}`: give the seconds between progress lines, more than 0 and at most 3600"
        ))
        .into()),
    }
}

fn print_outcome(o: &StudyOutcome, verbose: bool) {
    println!(
        "{} runs ({} computed, {} from cache, {} failed) in {:.1} s; report in {}",
        o.runs,
        o.stats.computed,
        o.stats.cached,
        o.failed,
        o.wall_s,
        o.report_dir.display()
    );
    if let Some(c) = &o.cache {
        println!(
            "cache: {} ({} of these runs served from it; --cache DIR elsewhere, --no-cache to recompute)",
            c.display(),
            o.stats.cached
        );
    }
    if verbose && !o.top.is_empty() {
        print_top(&o.top);
    }
    if let Some(answer) = &o.answer {
        println!();
        print!("{}", Terminal { width: 100 }.section(answer));
        println!(
            "\n(the Answer as the report's first screen shows it: {})",
            o.report_dir.join(names::REPORT_HTML).display()
        );
    }
}

/// Width of the variant column of the summary: the longest name's, at
/// least the header's (names are never cut).
fn name_width(rows: &[&mitigate::study::report::TopRow]) -> usize {
    rows.iter()
        .map(|r| r.variant.chars().count())
        .max()
        .unwrap_or(0)
        .max("variant".len())
}

/// The best ten of each form (of the study, when it lists no forms), under a
/// header naming the form and whether the measurements support it.
fn print_top(top: &[mitigate::study::report::TopRow]) {
    let declared = top.iter().any(|r| r.declared.is_some());
    let mut forms: Vec<&str> = vec![];
    for r in top {
        if !forms.contains(&r.form.as_str()) {
            forms.push(&r.form);
        }
    }
    for form in forms {
        let rows: Vec<_> = top.iter().filter(|r| r.form == form).take(10).collect();
        let width = name_width(&rows);
        if !form.is_empty() {
            let status = match rows.first().and_then(|r| r.form_supported) {
                Some(true) => "supported by the measurements",
                Some(false) => "rejected by the measurements: shown, not counted",
                None => "not compared with measurements",
            };
            println!("form `{form}` ({status}):");
        }
        println!(
            "  {:>4}  {:<w$} {:>11}  {:<38} {}tightening",
            "rank",
            "variant",
            "a_hv (m/s²)",
            "a_hv change ± error vs reference",
            if declared { "a_hd ± K (m/s²)   " } else { "" },
            w = width
        );
        for row in rows {
            let reference = row.variant == BASELINE;
            let change = if reference {
                "reference".to_string()
            } else {
                let err = row.reduction_err_pct.map(|e| format!(" ± {e:.1}")).unwrap_or_default();
                format!(
                    "{}{err} vs {}",
                    fmt::change_of_reduction(row.reduction_pct),
                    row.reference
                )
            };
            let decl = if declared {
                let d = row
                    .declared
                    .map(|(a, k)| format!("{a:.2} ± {k:.2}"))
                    .unwrap_or_else(|| "–".into());
                format!("{d:<18}")
            } else {
                String::new()
            };
            let tightening = if reference {
                "reference".to_string()
            } else if row.tightening_flag {
                format!("⚠ {} below tolerance", row.tightening_criterion)
            } else {
                "ok".into()
            };
            println!(
                "  {:>4}  {:<w$} {:>11}  {:<38} {decl}{tightening}",
                row.rank.map(|r| r.to_string()).unwrap_or_else(|| "-".into()),
                row.variant,
                fmt::num(row.a_hv_mean, 3),
                change,
                w = width
            );
        }
    }
}
