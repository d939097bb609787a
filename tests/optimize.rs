//! A study's design optimisation end to end: the optimum of a fine grid
//! reached within its error bar with a fifth of the grid's runs, the same
//! designs on 1 and 2 threads and from the cache, the report's answer, and
//! bad input refused before any run.

mod common;

use common::{mitigate, read, run_fresh, stderr_of, study};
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

/// The grid's best design: the lowest a_hv of a design as the mean over
/// its operators, with its error bar (the operators' mean).
fn grid_best(runs: &[std::collections::HashMap<String, String>]) -> (f64, f64) {
    let mut by: std::collections::BTreeMap<String, Vec<(f64, f64)>> = Default::default();
    for r in runs.iter().filter(|r| r["variant"] != "baseline") {
        let a = num(&r["a_hv"]);
        by.entry(r["variant"].clone())
            .or_default()
            .push((a, a * num(&r["a_hv_err_pct"]) / 100.0));
    }
    by.values()
        .map(|v| {
            let n = v.len() as f64;
            (
                v.iter().map(|x| x.0).sum::<f64>() / n,
                v.iter().map(|x| x.1).sum::<f64>() / n,
            )
        })
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .unwrap()
}

#[test]
fn the_optimum_matches_a_fine_grid_within_its_error_bar_with_a_fifth_of_its_runs() {
    let d = tempfile::tempdir().unwrap();
    run(&data("optimize-grid.ron"), &d.path().join("grid"), &["--no-cache"]);
    let printed = run(&data("optimize.ron"), &d.path().join("opt"), &["--no-cache"]);
    // `run` prints the optimum as the report's first screen states it
    let answer = printed
        .find("Answer\n======")
        .unwrap_or_else(|| panic!("no Answer in {printed}"));
    assert!(printed[answer..].contains("Best design of `iso`"), "{printed}");
    // the grid: each design's a_hv as the mean over its operators, with its error bar
    let runs = csv_rows(&d.path().join("grid/runs.csv"));
    let grid_runs = runs.len() - 2;
    let (g, g_err) = grid_best(&runs);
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
fn the_global_search_matches_the_fine_grid_within_its_error_bar_with_a_fifth_of_its_runs() {
    let d = tempfile::tempdir().unwrap();
    run(&data("optimize-grid.ron"), &d.path().join("grid"), &["--no-cache"]);
    let body = read(&data("optimize.ron"))
        .replace("starts: 1,", "starts: 1, method: Global,")
        .replace(
            "over: Mean),",
            "over: Mean), constraints: [BlowRateHz(30), IsolatorTravelMm(2.0)],",
        );
    let f = study(d.path(), "global.ron", &body);
    let printed = run(&f, &d.path().join("opt"), &["--no-cache", "--threads", "2"]);
    assert!(printed.contains("Best design of `iso`"), "{printed}");
    assert!(printed.contains("its surrogate"), "{printed}");
    // the same designs, map and answer on one thread
    run(&f, &d.path().join("one"), &["--no-cache", "--threads", "1"]);
    for file in ["optimization.csv", "design_map.csv"] {
        assert_eq!(
            read(&d.path().join("opt").join(file)),
            read(&d.path().join("one").join(file)),
            "{file}"
        );
    }
    // the grid's best design (the mean over its operators) with its error bar
    let runs = csv_rows(&d.path().join("grid/runs.csv"));
    let (g, g_err) = grid_best(&runs);
    let designs = csv_rows(&d.path().join("opt/optimization.csv"));
    assert!(5 * 2 * designs.len() <= runs.len() - 2, "{} designs", designs.len());
    let best: Vec<_> = designs.iter().filter(|r| r["best"] == "true").collect();
    assert_eq!(best.len(), 1);
    let (o, o_err) = (
        num(&best[0]["objective_a_hv_m_s2"]),
        num(&best[0]["objective_err_m_s2"]),
    );
    assert!(o.is_finite() && o_err > 0.0, "{:?}", best[0]);
    assert_eq!(best[0]["feasible"], "true");
    assert!(
        o - g <= o_err + g_err,
        "optimum {o} ± {o_err} against the grid's {g} ± {g_err}"
    );
    // every design carries its operators' blow regimes
    assert!(designs.iter().all(|r| r["regimes"].contains("sample-1")), "{designs:?}");
    // the design map: a grid of the surrogates' predictions, the objective near the designs' range,
    // feasible where every constraint holds with probability 1/2 or more
    let map = csv_rows(&d.path().join("opt/design_map.csv"));
    assert_eq!(map.len(), 30 * 24);
    let objectives: Vec<f64> = designs.iter().map(|r| num(&r["objective_a_hv_m_s2"])).collect();
    let (lo, hi) = objectives
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| (l.min(*v), h.max(*v)));
    for r in &map {
        let p = num(&r["predicted_a_hv_m_s2"]);
        assert!(
            p > lo - 0.5 * (hi - lo) && p < hi + 0.5 * (hi - lo),
            "{p} outside {lo} … {hi}"
        );
        let pf = num(&r["probability_feasible"]);
        assert!((0.0..=1.0).contains(&pf));
        assert_eq!(r["feasible"] == "true", pf >= 0.5, "{r:?}");
        assert!(num(&r["predicted_blow_rate_hz"]).is_finite());
        assert!(num(&r["predicted_isolator_travel_mm"]).is_finite());
    }
    for stem in ["design_map", "design_map.blow_rate_hz", "design_map.isolator_travel_mm"] {
        for ext in ["png", "svg"] {
            assert!(d.path().join(format!("opt/{stem}.{ext}")).is_file(), "{stem}.{ext}");
        }
    }
    // refused before any run, naming the field, no report written
    for (from, to, says) in [
        (
            "budget_runs: 32",
            "budget_runs: 20",
            "the global search runs an initial design of 10 designs",
        ),
        ("budget_runs: 32", "budget_runs: 700", "give at most 300 designs"),
        (
            "error_estimate: true",
            "error_estimate: false",
            "method: Global reads each design's uncertainty",
        ),
        (
            "low: 20, high: 120",
            "low: 0, high: 120",
            "at 0 Hz there is no isolator",
        ),
    ] {
        assert_refused(d.path(), &body, from, to, says);
    }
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
    // every run of the third from the cache
    let total = a.lines().count() - 1;
    assert!(total > 0 && again.contains("(0 computed, "), "{again}");
    assert!(!again.contains(" 0 from cache"), "{again}");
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
            "metric: AHv, over: Mean",
            "metric: AHdPlusK, over: Worst",
            "over: Worst has no meaning for it",
        ),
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
            "path: \"mitigation.isolator_hz\"",
            "path: \"mitigation.axial_absorber_hz\"",
            "is a parameter of an axial absorber (AxialAbsorber), which concept `iso` does not have",
        ),
        (
            "over: Mean),",
            "over: Mean), constraints: [TighteningRatio(0.8), BlowRateHz(30), TighteningRatio(0.9)],",
            "listed twice",
        ),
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
        assert_refused(d.path(), &base, from, to, says);
    }
}

/// The study `base` with `from` replaced by `to` is refused by `run` (exit
/// 2, no report written) and by `check`, both saying `says`.
fn assert_refused(dir: &Path, base: &str, from: &str, to: &str, says: &str) {
    assert!(base.contains(from), "{from}");
    let f = study(dir, "bad.ron", &base.replace(from, to));
    let out = dir.join("refused");
    let a = run_fresh(&f, &out).code(2);
    let e = stderr_of(&a);
    assert!(e.contains(says), "{to}: {e}");
    assert!(!out.exists(), "{to}: a report was written");
    let c = mitigate().arg("check").arg(&f).assert().code(2);
    assert!(stderr_of(&c).contains(says), "check, {to}: {}", stderr_of(&c));
}

#[test]
fn without_an_error_estimate_the_best_design_and_the_baseline_are_rerun_with_it() {
    let d = tempfile::tempdir().unwrap();
    let body = read(&data("optimize.ron")).replace("error_estimate: true", "error_estimate: false");
    let plain = study(d.path(), "plain.ron", &body);
    run(&data("optimize.ron"), &d.path().join("with"), &["--no-cache"]);
    run(&plain, &d.path().join("without"), &["--no-cache"]);
    let with = csv_rows(&d.path().join("with/optimization.csv"));
    let without = csv_rows(&d.path().join("without/optimization.csv"));
    assert_eq!(with.len(), without.len());
    // the error estimate adds reruns and changes no value: the same search, design by design
    for (a, b) in with.iter().zip(&without) {
        assert_eq!(a["design"], b["design"]);
        assert_eq!(a["objective_a_hv_m_s2"], b["objective_a_hv_m_s2"], "{}", a["design"]);
    }
    // only the best design carries an error bar, the one the estimate gives it
    let best: Vec<&std::collections::HashMap<String, String>> =
        without.iter().filter(|r| r["best"] == "true").collect();
    assert_eq!(best.len(), 1);
    let with_best = with.iter().find(|r| r["design"] == best[0]["design"]).unwrap();
    assert_eq!(best[0]["objective_err_m_s2"], with_best["objective_err_m_s2"]);
    assert!(num(&best[0]["objective_err_m_s2"]) > 0.0);
    assert!(without
        .iter()
        .filter(|r| r["best"] != "true")
        .all(|r| r["objective_err_m_s2"].is_empty()));
    let report = read(&d.path().join("without/report.md"));
    assert!(report.contains("run again with it (2 levels)"), "{report}");
    // the manifest says which levels the reruns used
    let m: serde_json::Value = serde_json::from_str(&read(&d.path().join("without/manifest.json"))).unwrap();
    assert_eq!(m["error_levels"], serde_json::Value::Null);
    assert_eq!(m["rerun_error_levels"], 2);
    let m: serde_json::Value = serde_json::from_str(&read(&d.path().join("with/manifest.json"))).unwrap();
    assert!(m.get("rerun_error_levels").is_none());
}

/// The Wh RMS (g) per axis of the fixed-anvil model with a person, 0.3 s.
fn person_g(person: &str) -> [f64; 3] {
    let a = mitigate()
        .args([
            "simulate",
            "--preset",
            "fixed-anvil",
            "--duration",
            "0.3",
            "--window",
            "0.25",
            "--json",
            // as the calibration study runs it (a study's default orientation)
            "--orientation",
            "spindle-down",
            "--operator",
            person,
        ])
        .assert()
        .success();
    let v: serde_json::Value = serde_json::from_slice(&a.get_output().stdout).unwrap();
    ["x", "y", "z"].map(|k| v["wh_rms_g"][k].as_f64().unwrap())
}

#[test]
fn cobyla_calibrates_as_well_as_the_grid_with_under_two_fifths_of_its_runs() {
    let d = tempfile::tempdir().unwrap();
    // two people off the starting grid (the metrics the model gives them)
    let mut measured = String::new();
    for (name, person) in [("a", "77,52,1.3"), ("b", "90,36,0.8")] {
        let g = person_g(person);
        measured.push_str(&format!(
            "Measurement(name: \"{name}\", x_g: Some({:?}), y_g: Some({:?}), z_g: Some({:?})), ",
            g[0], g[1], g[2]
        ));
    }
    let cal = |method: &str| {
        format!(
            "Study(title: \"cal\", baseline: Baseline(preset: \"fixed-anvil\"), hands: [PresetGrip], duration_s: 0.3,
             window_s: 0.25, measurements: [{measured}],
             calibration: Some(Calibration(target_pct: 0.01, budget_runs: 150, method: {method})))"
        )
    };
    let grid = study(d.path(), "grid.ron", &cal("Grid"));
    let cobyla = study(d.path(), "cobyla.ron", &cal("Cobyla"));
    run(&grid, &d.path().join("grid"), &["--no-cache"]);
    run(&cobyla, &d.path().join("c1"), &["--no-cache", "--threads", "1"]);
    run(&cobyla, &d.path().join("c2"), &["--no-cache", "--threads", "2"]);
    let worst = |dir: &str| -> Vec<f64> {
        csv_rows(&d.path().join(dir).join("calibration.csv"))
            .iter()
            .map(|r| num(&r["worst_error_pct"]))
            .collect()
    };
    let runs = |dir: &str| csv_rows(&d.path().join(dir).join("runs.csv")).len();
    let (g, c) = (worst("grid"), worst("c1"));
    eprintln!(
        "grid: {} runs, worst {g:?}; cobyla: {} runs, worst {c:?}",
        runs("grid"),
        runs("c1")
    );
    for k in 0..2 {
        assert!(
            c[k] <= g[k],
            "sample {k}: cobyla {} % against the grid's {} %",
            c[k],
            g[k]
        );
    }
    // (a third of the grid's runs before the postural hold; 109 against 300
    // with it, each sample then fitted four to eight times closer)
    assert!(
        5 * runs("c1") <= 2 * runs("grid"),
        "{} against {}",
        runs("c1"),
        runs("grid")
    );
    // the same persons on 1 and 2 threads
    assert_eq!(
        read(&d.path().join("c1/calibration.csv")),
        read(&d.path().join("c2/calibration.csv"))
    );
    assert_eq!(read(&d.path().join("c1/runs.csv")), read(&d.path().join("c2/runs.csv")));
    let report = read(&d.path().join("c1/report.md"));
    assert!(report.contains("COBYLA per sample"), "{report}");
}

#[test]
fn bad_cobyla_calibrations_are_refused_before_any_run() {
    let d = tempfile::tempdir().unwrap();
    let head =
        "Study(title: \"cal\", baseline: Baseline(preset: \"fixed-anvil\"), hands: [PresetGrip], duration_s: 0.3,
         window_s: 0.25, measurements: [Measurement(name: \"a\", x_g: Some(1.0), y_g: Some(0.9), z_g: Some(1.6))],";
    let cases = [
        ("method: Cobyla, starts: 0", "starts = 0; give 1 to 50"),
        ("method: Cobyla, starts: 3689348814741910324", "give 1 to 50"),
        ("method: Grid, starts: 2", "applies to method: Cobyla only"),
        ("seed: Some(5)", "applies to method: Cobyla only"),
        ("method: Cobyla, seed: Some(5)", "give starts > 1 or leave seed out"),
        ("method: Cobyla, budget_runs: 30", "budget_runs = 30"),
    ];
    for (k, (fields, want)) in cases.iter().enumerate() {
        let s = study(
            d.path(),
            &format!("bad{k}.ron"),
            &format!("{head} calibration: Some(Calibration({fields})))"),
        );
        for cmd in ["check", "run"] {
            let out = d.path().join(format!("r{k}"));
            let mut c = mitigate();
            c.arg(cmd).arg(&s);
            if cmd == "run" {
                c.arg("--out").arg(&out);
            }
            let a = c.assert().code(2);
            let e = stderr_of(&a);
            assert!(e.contains(want), "{fields}: {e}");
            assert!(!out.exists(), "{fields}: {cmd} wrote {}", out.display());
        }
    }
}

#[test]
fn the_objective_a_hd_plus_k_is_the_declared_emission_of_each_design_s_operators() {
    let d = tempfile::tempdir().unwrap();
    let body = read(&data("optimize.ron")).replace("metric: AHv", "metric: AHdPlusK");
    let f = study(d.path(), "ahd.ron", &body);
    run(&f, &d.path().join("r"), &["--no-cache"]);
    let runs = csv_rows(&d.path().join("r/runs.csv"));
    let designs = csv_rows(&d.path().join("r/optimization.csv"));
    assert!(designs.len() >= 4);
    for row in &designs {
        // the design's two operators: a_hd their mean a_hv, K = 1.65 times their standard deviation
        let a: Vec<f64> = runs
            .iter()
            .filter(|r| r["variant"] == row["design"])
            .map(|r| num(&r["a_hv"]))
            .collect();
        assert_eq!(a.len(), 2, "{}", row["design"]);
        let mean = (a[0] + a[1]) / 2.0;
        let sd = ((a[0] - mean).powi(2) + (a[1] - mean).powi(2)).sqrt();
        let want = mean + 1.65 * sd;
        let got = num(&row["objective_a_hd_plus_k_m_s2"]);
        assert!(
            (got - want).abs() <= 1e-9 * want,
            "{}: {got} against {want}",
            row["design"]
        );
    }
    let report = read(&d.path().join("r/report.md"));
    assert!(report.contains("K = 1.65·s_R"), "{report}");
    // K needs two operators
    let one = body.replace(
        "hands: [Preset(\"sample-1\"), Preset(\"sample-4\")]",
        "hands: [Preset(\"sample-1\")]",
    );
    assert_ne!(one, body);
    let f = study(d.path(), "one.ron", &one);
    let c = mitigate().arg("check").arg(&f).assert().code(2);
    assert!(
        stderr_of(&c).contains("needs at least 2 operators in form `float`"),
        "{}",
        stderr_of(&c)
    );
}

/// a_hd + K of values with error bars, and the bound on its error (as the
/// tool documents it: the smaller of the joint and the separate bounds).
fn declared(v: &[(f64, f64)]) -> (f64, f64) {
    let n = v.len() as f64;
    let mean = v.iter().map(|x| x.0).sum::<f64>() / n;
    let sd = (v.iter().map(|x| (x.0 - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    let norm = v.iter().map(|x| x.1 * x.1).sum::<f64>().sqrt();
    let joint = norm * (1.0 / n + 1.65 * 1.65 / (n - 1.0)).sqrt();
    let apart = v.iter().map(|x| x.1).sum::<f64>() / n + 1.65 * norm / (n - 1.0).sqrt();
    (mean + 1.65 * sd, joint.min(apart))
}

#[test]
fn a_hd_plus_k_takes_the_worst_form_and_the_highest_upper_end_of_the_forms() {
    let d = tempfile::tempdir().unwrap();
    let body = read(&data("optimize.ron"))
        .replace("metric: AHv", "metric: AHdPlusK")
        .replace(
            "forms: [Form(name: \"float\", overrides: [Mechanism(FloatingAnvil)])],",
            "forms: [Form(name: \"float\", overrides: [Mechanism(FloatingAnvil)]),
                 Form(name: \"float3\", overrides: [Mechanism(FloatingAnvil)],
                      hands: Some([Preset(\"sample-2\"), Preset(\"sample-3\"), Preset(\"sample-5\")]))],",
        );
    assert!(body.contains("float3"));
    let f = study(d.path(), "two.ron", &body.replace("budget_runs: 32", "budget_runs: 40"));
    run(&f, &d.path().join("r"), &["--no-cache"]);
    let runs = csv_rows(&d.path().join("r/runs.csv"));
    let designs = csv_rows(&d.path().join("r/optimization.csv"));
    assert!(designs.len() >= 5);
    for row in &designs {
        let per_form: Vec<(f64, f64)> = ["float", "float3"]
            .iter()
            .map(|form| {
                let v: Vec<(f64, f64)> = runs
                    .iter()
                    .filter(|r| r["variant"] == row["design"] && r["form"] == *form)
                    .map(|r| {
                        let a = num(&r["a_hv"]);
                        (a, (a * num(&r["a_hv_err_pct"]) / 100.0).abs())
                    })
                    .collect();
                assert_eq!(v.len(), if *form == "float" { 2 } else { 3 });
                declared(&v)
            })
            .collect();
        let worst = per_form.iter().map(|x| x.0).fold(f64::NAN, f64::max);
        let upper = per_form.iter().map(|x| x.0 + x.1).fold(f64::NAN, f64::max);
        let (got, err) = (num(&row["objective_a_hd_plus_k_m_s2"]), num(&row["objective_err_m_s2"]));
        assert!(
            (got - worst).abs() <= 1e-9 * worst,
            "{}: {got} against {worst}",
            row["design"]
        );
        assert!(
            (err - (upper - worst)).abs() <= 1e-9 * worst,
            "{}: ± {err} against {}",
            row["design"],
            upper - worst
        );
    }
}

/// A variable that sets the step is costed at its dearest corner, as a
/// sweep's points are: `check` says so and `run` is refused without --yes.
#[test]
fn an_optimiser_variable_that_sets_the_step_is_costed_at_its_dearest_corner() {
    let d = tempfile::tempdir().unwrap();
    let body = read(&data("optimize.ron")).replace(
        "Variable(path: \"mitigation.isolator_zeta\", low: 0.05, high: 0.6)",
        "Variable(path: \"integration.dt_s\", low: 1e-11, high: 1e-6)",
    );
    let f = study(d.path(), "dt.ron", &body);
    let c = mitigate().arg("check").arg(&f).assert();
    let out = String::from_utf8_lossy(&c.get_output().stdout).to_string();
    // 16 designs × 2 runs of 0.3 s at 10 ps: about 1e12 steps for the designs alone (3e5 as written),
    // days of computing
    let steps: f64 = out
        .lines()
        .find_map(|l| l.strip_prefix("estimate: "))
        .and_then(|l| l.split(" Euler steps").next())
        .and_then(|l| l.rsplit(", ").next())
        .and_then(|n| n.trim().parse().ok())
        .unwrap_or_else(|| panic!("no step count in {out}"));
    assert!(steps > 5e11, "{out}");
    let out_dir = d.path().join("r");
    let a = mitigate()
        .arg("run")
        .arg(&f)
        .arg("--out")
        .arg(&out_dir)
        .assert()
        .code(2);
    assert!(stderr_of(&a).contains("--yes"), "{}", stderr_of(&a));
    assert!(!out_dir.exists());
}
