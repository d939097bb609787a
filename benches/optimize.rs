//! What the optimiser saves, measured: the two-variable isolator problem of
//! `tests/data/optimize.ron` (COBYLA and the global search, 16 designs each)
//! against the fine grid of
//! `tests/data/optimize-grid.ron` (80 designs), and the calibration of
//! `tests/data/calibration.ron` by its grid search against `method: Cobyla`
//! — whole studies (runs, analysis and report), every run computed (no
//! cache), on all cores. Prints each study's run count before criterion's
//! wall times. `cargo bench --bench optimize` (about 4 minutes on 2 cores).

use criterion::{criterion_group, criterion_main, BatchSize, Criterion};
use mitigate::study::expand::{parse_study, plan, Plan};
use mitigate::study::run::{run_study, CacheMode, RunOptions};
use std::path::{Path, PathBuf};

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data").join(name)
}

/// The study `name` of tests/data, its text changed by `edit`.
fn study(name: &str, edit: &dyn Fn(String) -> String) -> Plan {
    let path = data(name);
    let text = edit(std::fs::read_to_string(&path).expect("fixture"));
    plan(parse_study(&path, text).expect("study")).expect("plan")
}

/// Runs `p` into a fresh directory; returns its run count.
fn run(p: &Plan) -> usize {
    let dir = tempfile::tempdir().expect("temp dir");
    let opts = RunOptions {
        out: Some(dir.path().join("report")),
        cache: CacheMode::Off,
        progress: false,
        ..RunOptions::default()
    };
    run_study(p.clone(), &opts).expect("study runs").runs
}

fn optimize(c: &mut Criterion) {
    let same = |s: String| s;
    let studies = [
        ("isolator: fine grid", study("optimize-grid.ron", &same)),
        ("isolator: COBYLA", study("optimize.ron", &same)),
        (
            "isolator: global",
            study("optimize.ron", &|s| {
                s.replace("starts: 1,", "starts: 1, method: Global,")
            }),
        ),
        ("calibration: grid", study("calibration.ron", &same)),
        (
            "calibration: COBYLA",
            study("calibration.ron", &|s| s.replace("method: Grid", "method: Cobyla")),
        ),
    ];
    for (name, p) in &studies {
        println!("{name}: {} runs", run(p));
    }
    let mut g = c.benchmark_group("optimize");
    g.sample_size(10);
    for (name, p) in &studies {
        g.bench_function(*name, |b| {
            b.iter_batched(|| p.clone(), |p| run(&p), BatchSize::PerIteration)
        });
    }
    g.finish();
}

criterion_group!(benches, optimize);
criterion_main!(benches);
