//! A study's design optimisation end to end: the optimum of a fine grid
//! reached within its error bar with a fifth of the grid's runs, the same
//! designs on 1 and 2 threads and from the cache, the report's answer, and
//! bad input refused before any run.

mod common;

use common::{mitigate, read, stderr_of, study};
use std::path::{Path, PathBuf};

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data").join(name)
}

/// Rows of a CSV file as header → value maps.
fn csv_rows(p: &Path) -> Vec<std::collections::HashMap<String, String>> {
    let mut r = csv::Reader::from_path(p).unwrap();
    let header: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    r.records()
        .map(|rec| {
            header
                .iter()
                .cloned()
                .zip(rec.unwrap().iter().map(String::from))
                .collect()
        })
        .collect()
}

fn num(s: &str) -> f64 {
    s.parse().unwrap_or(f64::NAN)
}

fn run(study: &Path, out: &Path, extra: &[&str]) -> String {
    let a = mitigate()
        .arg("run")
        .arg(study)
        .arg("--out")
        .arg(out)
        .arg("--quiet")
        .args(extra)
        .assert()
        .success();
    String::from_utf8_lossy(&a.get_output().stdout).to_string()
}

#[test]
fn the_optimum_matches_a_fine_grid_within_its_error_bar_with_a_fifth_of_its_runs() {
    let d = tempfile::tempdir().unwrap();
    run(&data("optimize-grid.ron"), &d.path().join("grid"), &["--no-cache"]);
    run(&data("optimize.ron"), &d.path().join("opt"), &["--no-cache"]);
    // the grid: each design's a_hv as the mean over its operators, with its error bar
    let runs = csv_rows(&d.path().join("grid/runs.csv"));
    let mut by: std::collections::BTreeMap<String, Vec<(f64, f64)>> = Default::default();
    for r in runs.iter().filter(|r| r["variant"] != "baseline") {
        let a = num(&r["a_hv"]);
        by.entry(r["variant"].clone())
            .or_default()
            .push((a, a * num(&r["a_hv_err_pct"]) / 100.0));
    }
    let grid: Vec<(f64, f64)> = by
        .values()
        .map(|v| {
            let n = v.len() as f64;
            (
                v.iter().map(|x| x.0).sum::<f64>() / n,
                v.iter().map(|x| x.1).sum::<f64>() / n,
            )
        })
        .collect();
    let grid_runs = runs.len() - 2;
    let (g, g_err) = grid.iter().copied().min_by(|a, b| a.0.total_cmp(&b.0)).unwrap();
    // the optimisation
    let designs = csv_rows(&d.path().join("opt/optimization.csv"));
    let opt_runs = 2 * designs.len();
    assert!(
        opt_runs * 5 <= grid_runs,
        "{opt_runs} runs against the grid's {grid_runs}"
    );
    let best = designs.iter().find(|r| r["best"] == "true").expect("a best design");
    let (o, o_err) = (num(&best["objective_a_hv_m_s2"]), num(&best["objective_err_m_s2"]));
    assert!(o.is_finite() && o_err > 0.0, "{best:?}");
    assert!(
        o - g <= o_err + g_err,
        "optimum {o} ± {o_err} against the grid's {g} ± {g_err}"
    );
    // every design inside its bounds, the best one tied with itself, the answer first
    for r in &designs {
        let (hz, zeta) = (num(&r["mitigation.isolator_hz"]), num(&r["mitigation.isolator_zeta"]));
        assert!((20.0..=120.0).contains(&hz) && (0.05..=0.6).contains(&zeta), "{r:?}");
    }
    assert_eq!(best["tie"], "true");
    let md = read(&d.path().join("opt/report.md"));
    assert!(md.contains("## Answer\n\nBest design of `iso`"), "{md}");
    assert!(d.path().join("opt/convergence.png").is_file() && d.path().join("opt/convergence.svg").is_file());
}

#[test]
fn the_same_seed_gives_the_same_designs_on_one_and_two_threads_and_from_the_cache() {
    let d = tempfile::tempdir().unwrap();
    let cache = d.path().join("cache");
    let c = cache.to_str().unwrap();
    run(
        &data("optimize.ron"),
        &d.path().join("a"),
        &["--threads", "1", "--cache", c],
    );
    run(
        &data("optimize.ron"),
        &d.path().join("b"),
        &["--threads", "2", "--no-cache"],
    );
    let again = run(
        &data("optimize.ron"),
        &d.path().join("c"),
        &["--threads", "2", "--cache", c],
    );
    let a = read(&d.path().join("a/optimization.csv"));
    assert_eq!(a, read(&d.path().join("b/optimization.csv")));
    assert_eq!(a, read(&d.path().join("c/optimization.csv")));
    assert!(again.contains("0 computed, 34 from cache"), "{again}");
}

#[test]
fn bad_optimisations_are_refused_before_any_run() {
    let d = tempfile::tempdir().unwrap();
    let base = read(&data("optimize.ron"));
    let cases = [
        (
            "low: 20, high: 120",
            "low: 120, high: 20",
            "give finite bounds with low < high",
        ),
        ("budget_runs: 32", "budget_runs: 0", "budget_runs = 0"),
        ("budget_runs: 32", "budget_runs: 1000000000", "budget_runs = 1000000000"),
        (
            "concept: \"iso\"",
            "concept: \"nothing\"",
            "concept `nothing` is not a variant",
        ),
        ("metric: AHv", "metric: Loudness", "Loudness"),
        (
            "over: Mean),",
            "over: Mean), constraints: [TighteningRatio(7)],",
            "constraint TighteningRatio(7.0)",
        ),
        ("low: 0.05, high: 0.6", "low: -0.1, high: 0.6", "at its bound -0.1"),
        (
            "path: \"mitigation.isolator_hz\"",
            "path: \"mitigation.nothing\"",
            "mitigation.nothing",
        ),
        ("path: \"mitigation.isolator_hz\"", "path: \"grip.z_hz\"", "belongs to the operator"),
        (
            "    error_levels: 2,",
            "    error_levels: 2, measurements: [Measurement(name: \"sample-1\", x_g: Some(0.5), y_g: Some(0.5), z_g: Some(0.5))],",
            "does not validate its forms against `measurements`",
        ),
        (
            "transforms: [AxialIsolator(hz: 40, zeta: 0.2)])",
            "transforms: [AxialIsolator(hz: 40, zeta: 0.2)], sweep: Some(Values(path: \"mitigation.isolator_zeta\", values: [0.1, 0.2])))",
            "has a sweep (2 points)",
        ),
    ];
    for (from, to, says) in cases {
        assert!(base.contains(from), "{from}");
        let f = study(d.path(), "bad.ron", &base.replace(from, to));
        let out = d.path().join("out");
        let a = mitigate()
            .arg("run")
            .arg(&f)
            .arg("--out")
            .arg(&out)
            .args(["--quiet", "--no-cache"])
            .assert()
            .code(2);
        let e = stderr_of(&a);
        assert!(e.contains(says), "{to}: {e}");
        assert!(!out.exists(), "{to}: a report was written");
        let c = mitigate().arg("check").arg(&f).assert().code(2);
        assert!(stderr_of(&c).contains(says), "check, {to}");
    }
}
