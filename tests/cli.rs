//! End-to-end tests of the `mitigate` binary: simulate, analyze, studies,
//! bad input, cache and resume, diff, shards and merge, calibration.

mod common;

use common::{mitigate, read, run_fresh, stderr_of};
use serde_json::Value;
use std::fs;
use std::path::{Path, PathBuf};

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data").join(name)
}

fn json_of(out: &[u8]) -> Value {
    serde_json::from_slice(out).unwrap_or_else(|e| panic!("not JSON ({e}): {}", String::from_utf8_lossy(out)))
}

/// `mitigate analyze FILE --window W --json`, parsed.
fn analyze_json(file: &Path, window: &str) -> Value {
    let a = mitigate()
        .arg("analyze")
        .arg(file)
        .args(["--window", window, "--json"])
        .assert()
        .success();
    json_of(&a.get_output().stdout)
}

// ---------------------------------------------------------------- simulate

#[test]
fn simulate_json_reports_steps_blow_rate_and_metrics() {
    let out = mitigate()
        .args([
            "simulate",
            "--preset",
            "fixed-anvil",
            "--hand",
            "sample-1",
            "--duration",
            "0.5",
            "--window",
            "0.4",
            "--json",
        ])
        .assert()
        .success();
    let v = json_of(&out.get_output().stdout);
    assert_eq!(v["steps"], 500_001);
    let blow = v["blow_rate_hz"].as_f64().unwrap();
    assert!((blow - 43.7).abs() < 2.0, "blow rate {blow}");
    for k in [
        "wall_s",
        "a_hv",
        "mean_reaction_torque_nm",
        "energy_per_blow_j",
        "peak_torque_nm",
    ] {
        assert!(v[k].as_f64().unwrap() > 0.0, "{k}");
    }
    for axis in ["x", "y", "z"] {
        let wh = v["wh_rms"][axis].as_f64().unwrap();
        let g = v["wh_rms_g"][axis].as_f64().unwrap();
        assert!((wh / 9.81 - g).abs() < 1e-12);
        // of the order of the article's measurements (0.4-1.2 g)
        assert!(g > 0.3 && g < 1.5, "{axis}: {g} g");
        assert!(v["unweighted_rms"][axis].as_f64().unwrap() > wh);
        assert!(!v["peaks_hz"][axis].as_array().unwrap().is_empty());
    }
    // the dominant z peaks sit at multiples (and halves) of the strike rate,
    // two strikes per shaft revolution
    let strike = 13500.0 / 10.29 / 60.0 * 2.0;
    let z: Vec<f64> = v["peaks_hz"]["z"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p.as_f64().unwrap())
        .collect();
    for f in &z[..3] {
        let ratio = f / strike;
        assert!(
            (ratio - ratio.round()).abs() < 0.02 || (2.0 * ratio - (2.0 * ratio).round()).abs() < 0.02,
            "{f} Hz vs {strike}"
        );
    }
    assert_eq!(v["exposure"]["daily_hours"], 1.0);
}

#[test]
fn simulate_trajectory_csv_rows_and_analyze_agree() {
    let dir = tempfile::tempdir().unwrap();
    let traj = dir.path().join("t.csv");
    let sim = mitigate()
        .args([
            "simulate",
            "--preset",
            "fixed-anvil",
            "--hand",
            "sample-2",
            "--duration",
            "0.05",
            "--window",
            "0.04",
            "--json",
            "--trajectory",
        ])
        .arg(&traj)
        .assert()
        .success();
    let sim = json_of(&sim.get_output().stdout);
    let text = read(&traj);
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "t,accel_x,accel_y,accel_z,y_ham,f_impact_1,f_impact_2,phi_ham,phi_anv,f_floor,w_mot,\
         f_spring,f_mech_axial,f_hand_axial,f_tip_axial,f_work_axial,p_axial,anvil_z,anvil_vz,f_body_axial,\
         roll,pitch,yaw,sensor_dx,sensor_dy,sensor_dz,f_gravity_axial"
    );
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 50_001);
    let row10: Vec<f64> = rows[10].split(',').map(|c| c.parse().unwrap()).collect();
    assert!((row10[0] - 10e-6).abs() < 1e-15);
    // the anvil is held: its angle stays at 20°
    assert!((row10[8] - 20f64.to_radians()).abs() < 1e-12);
    // analyze the written record: same pipeline, same numbers
    let an = analyze_json(&traj, "0.04");
    for axis in ["x", "y", "z"] {
        let (a, b) = (
            an["wh_rms"][axis].as_f64().unwrap(),
            sim["wh_rms"][axis].as_f64().unwrap(),
        );
        assert!((a - b).abs() / b < 1e-6, "{axis}: analyze {a} vs simulate {b}");
    }
    assert!(an["a_hv"].as_f64().is_some());
    // every 10th step
    let traj10 = dir.path().join("t10.parquet");
    mitigate()
        .args([
            "simulate",
            "--preset",
            "fixed-anvil",
            "--duration",
            "0.02",
            "--window",
            "0.01",
            "--every",
            "10",
            "--trajectory",
        ])
        .arg(&traj10)
        .assert()
        .success();
    let an = analyze_json(&traj10, "0.01");
    assert_eq!(an["samples"], 2001);
    assert!((an["sample_rate_hz"].as_f64().unwrap() - 1e5).abs() < 1e-3);
}

#[test]
fn simulate_rejects_bad_parameters_before_running() {
    let a = mitigate()
        .args(["simulate", "--set", "hammer.mass_kg=0"])
        .assert()
        .code(2);
    assert!(stderr_of(&a).contains("hammer.mass_kg"), "{}", stderr_of(&a));
    let a = mitigate().args(["simulate", "--set", "grip.zhz=60"]).assert().code(2);
    assert!(stderr_of(&a).contains("grip.z_hz"), "{}", stderr_of(&a));
    let a = mitigate()
        .args(["simulate", "--set", "integration.dt_s=1e-4"])
        .assert()
        .code(2);
    assert!(stderr_of(&a).contains("integration.dt_s"));
    let a = mitigate().args(["simulate", "--preset", "nope"]).assert().code(2);
    assert!(stderr_of(&a).contains("fixed-anvil"));
    mitigate().args(["simulate", "--grip-hz", "1,2"]).assert().code(2);
    let a = mitigate()
        .args(["simulate", "--duration", "1", "--window", "2"])
        .assert()
        .code(2);
    assert!(stderr_of(&a).contains("integration.window_s"));
}

#[test]
fn presets_are_listed() {
    let a = mitigate().args(["presets", "--paths"]).assert().success();
    let out = String::from_utf8_lossy(&a.get_output().stdout).to_string();
    for name in [
        "appendix",
        "fixed-anvil",
        "free-spin",
        "sample-5",
        "grip.z_hz = 120",
        "control.kp_wcg = 0",
    ] {
        assert!(out.contains(name), "{name} missing from\n{out}");
    }
}

// ----------------------------------------------------------------- analyze

#[test]
fn analyze_names_the_defect_and_its_line() {
    let cases = [
        ("bad_cell.csv", "bad_cell.csv:3"),
        ("bad_time.csv", "bad_time.csv:4"),
        ("nan.csv", "nan.csv:3"),
        ("missing_col.csv", "accel_y"),
    ];
    for (file, expect) in cases {
        let a = mitigate().arg("analyze").arg(data(file)).assert().code(2);
        let err = stderr_of(&a);
        assert!(err.contains(expect), "{file}: {err}");
    }
    let a = mitigate()
        .arg("analyze")
        .arg(data("short.csv"))
        .args(["--window", "5"])
        .assert()
        .code(2);
    assert!(stderr_of(&a).contains("window"), "{}", stderr_of(&a));
    mitigate().arg("analyze").arg(data("absent.csv")).assert().code(2);
}

/// A record shorter than the 5 s the model's runs keep: without --window
/// the window is the record after its 0.5 s settling time, and says so.
#[test]
fn analyze_defaults_to_the_record_after_its_settling_time() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("short-run.csv");
    let fs = 5000.0;
    let mut text = String::from("t,accel_x,accel_y,accel_z\n");
    for i in 0..=5500 {
        let t = i as f64 / fs;
        let a = (2.0 * std::f64::consts::PI * 40.0 * t).sin();
        text.push_str(&format!("{t},{},{},{}\n", 3.0 * a, 2.0 * a, a));
    }
    std::fs::write(&p, text).unwrap();
    let a = mitigate().arg("analyze").arg(&p).assert().success();
    let out = String::from_utf8_lossy(&a.get_output().stdout).to_string();
    assert!(
        out.contains("window: the last 0.600 s") && out.contains("settling time"),
        "{out}"
    );
    let v = json_of(
        &mitigate()
            .arg("analyze")
            .arg(&p)
            .arg("--json")
            .assert()
            .success()
            .get_output()
            .stdout,
    );
    assert!((v["window_s"].as_f64().unwrap() - 0.6).abs() < 1e-3, "{v}");
    // a 40 Hz sine of amplitude 3 m/s² on x: its RMS, Wh-weighted (ISO 5349-1 Table A.2: 0.405 in the 40 Hz band)
    let x = v["wh_rms"]["x"].as_f64().unwrap();
    let rms = 3.0 / 2f64.sqrt();
    assert!(x > 0.38 * rms && x < 0.43 * rms, "{v}");
}

// ----------------------------------------------------------------- studies

/// Not on a terminal (a log, CI): progress lines on stderr while it runs
/// and a last one when done; on stdout the rankings, then the Answer as
/// the report's first screen has it, names whole.
#[test]
fn run_prints_progress_lines_off_a_terminal_and_the_answer() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("r");
    let a = mitigate()
        .env("MITIGATE_PROGRESS_EVERY_S", "0.02")
        .arg("run")
        .arg(data("small.ron"))
        .arg("--out")
        .arg(&out)
        .arg("--no-cache")
        .assert()
        .success();
    let err = stderr_of(&a);
    let lines: Vec<&str> = err.lines().filter(|l| l.starts_with("progress: ")).collect();
    assert!(!lines.is_empty(), "{err}");
    // the runs' last line, then (while the report is written) lines that say so
    let last_run = lines.iter().rposition(|l| !l.ends_with("writing the report")).unwrap();
    assert!(
        lines[last_run].starts_with("progress: 8/8 runs") && lines[last_run].ends_with("done"),
        "{err}"
    );
    assert!(
        lines[last_run + 1..]
            .iter()
            .all(|l| l.starts_with("progress: 8/8 runs done")),
        "{err}"
    );
    for l in &lines {
        assert!(l.contains(" runs") && l.contains(" elapsed, "), "{l}");
    }
    let stdout = String::from_utf8_lossy(&a.get_output().stdout).to_string();
    let answer = stdout
        .find("Answer\n======")
        .unwrap_or_else(|| panic!("no Answer in\n{stdout}"));
    assert!(stdout[answer..].contains("no-axial-impact"), "{stdout}");
    assert!(
        stdout[answer..].contains(&out.join("report.html").display().to_string()),
        "{stdout}"
    );
    // the same Answer as report.md's first section
    let md = read(&out.join("report.md"));
    assert!(md.contains("## Answer"), "{md}");
    // --quiet: no progress, the Answer still printed
    let q = mitigate()
        .env("MITIGATE_PROGRESS_EVERY_S", "0.02")
        .arg("run")
        .arg(data("small.ron"))
        .arg("--out")
        .arg(&out)
        .args(["--no-cache", "--quiet"])
        .assert()
        .success();
    assert!(!stderr_of(&q).contains("progress: "), "{}", stderr_of(&q));
    assert!(String::from_utf8_lossy(&q.get_output().stdout).contains("Answer\n======"));
    // a bad period is refused before anything runs
    let bad = mitigate()
        .env("MITIGATE_PROGRESS_EVERY_S", "0")
        .arg("run")
        .arg(data("small.ron"))
        .arg("--out")
        .arg(d.path().join("never"))
        .assert()
        .code(2);
    assert!(
        stderr_of(&bad).contains("MITIGATE_PROGRESS_EVERY_S"),
        "{}",
        stderr_of(&bad)
    );
    assert!(!d.path().join("never").exists());
}

/// A report file the user edited after mitigate wrote it is theirs: a rerun
/// into the same --out is refused, naming it, until --force.
#[test]
fn a_rerun_keeps_report_files_the_user_edited() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("r");
    run_small(&out, &[]).success();
    let md = out.join("report.md");
    let notes = format!("{}\n\nMy notes on the isolator.\n", read(&md));
    fs::write(&md, &notes).unwrap();
    let a = run_small(&out, &[]).code(2);
    let e = stderr_of(&a);
    assert!(
        e.contains("report.md") && e.contains("--force") && e.contains("nothing was run"),
        "{e}"
    );
    assert_eq!(read(&md), notes);
    run_small(&out, &["--force"]).success();
    assert!(!read(&md).contains("My notes"));
}

/// A misspelt field or transform gets the nearest name that can be used.
#[test]
fn a_misspelt_study_name_gets_the_nearest_usable_one() {
    let d = tempfile::tempdir().unwrap();
    let src = read(&data("small.ron")).replace("duration_s:", "duraton_s:");
    let s = study_with(d.path(), "typo.ron", &src);
    let a = mitigate().arg("check").arg(&s).assert().code(2);
    let e = stderr_of(&a);
    assert!(
        e.contains("did you mean `duration_s`?") && !e.contains("window_s"),
        "{e}"
    );
    let src = read(&data("small.ron")).replace("AxialIsolator(", "AxialIsolater(");
    let s = study_with(d.path(), "typo2.ron", &src);
    let e = stderr_of(&mitigate().arg("run").arg(&s).assert().code(2));
    assert!(e.contains("did you mean `AxialIsolator`?"), "{e}");
    assert!(
        !e.contains("RotationalDamping") && !e.contains("HandleImpedance"),
        "{e}"
    );
}

/// Under an address-space limit (`ulimit -v`) a study that cannot fit is
/// refused before it runs (exit 2, naming the limit), not aborted by the
/// allocator; one that fits runs.
#[test]
fn a_study_beyond_the_address_space_limit_is_refused_before_it_runs() {
    let d = tempfile::tempdir().unwrap();
    let bin = assert_cmd::cargo::cargo_bin("mitigate");
    let run = |limit_kb: u32, out: &str| {
        std::process::Command::new("bash")
            .arg("-c")
            .arg(format!(
                "ulimit -v {limit_kb} && exec \"$0\" run \"$1\" --out \"$2\" --no-cache --quiet --threads 2"
            ))
            .arg(&bin)
            .arg(data("small.ron"))
            .arg(d.path().join(out))
            .output()
            .unwrap()
    };
    let o = run(450_000, "tight");
    let e = String::from_utf8_lossy(&o.stderr).to_string();
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(e.contains("ulimit -v"), "{e}");
    assert!(!d.path().join("tight").exists());
    let o = run(1_500_000, "room");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// Names are bounded one-line texts, and an operator is measured once.
#[test]
fn names_are_bounded_and_an_operator_is_measured_once() {
    let d = tempfile::tempdir().unwrap();
    let long = "v".repeat(101);
    let src = read(&data("small.ron")).replace("name: \"no-axial-impact\"", &format!("name: \"{long}\""));
    let e = stderr_of(
        &mitigate()
            .arg("check")
            .arg(study_with(d.path(), "long.ron", &src))
            .assert()
            .code(2),
    );
    assert!(e.contains("101 characters") && e.contains("at most 100"), "{e}");
    let src = read(&data("small.ron")).replace("purpose: \"integration tests\"", "purpose: \"a\u{1}b\"");
    let e = stderr_of(
        &mitigate()
            .arg("check")
            .arg(study_with(d.path(), "ctl.ron", &src))
            .assert()
            .code(2),
    );
    assert!(e.contains("U+0001"), "{e}");
    let src = read(&data("small.ron")).replace(
        "    window_s: 0.1,",
        "    window_s: 0.1,\n    measurements: [Measurement(name: \"sample-1\", x_g: Some(0.5)), Measurement(name: \"sample-1\", x_g: Some(0.6))],",
    );
    let e = stderr_of(
        &mitigate()
            .arg("check")
            .arg(study_with(d.path(), "twice.ron", &src))
            .assert()
            .code(2),
    );
    assert!(e.contains("names `sample-1` twice"), "{e}");
}

/// `simulate` says what its defaults chose: the published code, which does not hammer.
#[test]
fn simulate_says_what_its_defaults_chose() {
    let a = mitigate()
        .args(["simulate", "--duration", "0.02", "--window", "0.01"])
        .assert()
        .success();
    let e = stderr_of(&a);
    assert!(
        e.contains("--preset appendix (the default)") && e.contains("--preset fixed-anvil"),
        "{e}"
    );
    assert!(
        e.contains("published equations") && e.contains("--mechanism floating-anvil"),
        "{e}"
    );
    let a = mitigate()
        .args(["simulate", "--preset", "fixed-anvil", "--mechanism", "consistent"])
        .args(["--duration", "0.02", "--window", "0.01"])
        .assert()
        .success();
    assert!(!stderr_of(&a).contains("note:"), "{}", stderr_of(&a));
}

fn run_small(out: &Path, extra: &[&str]) -> assert_cmd::assert::Assert {
    mitigate()
        .arg("run")
        .arg(data("small.ron"))
        .arg("--out")
        .arg(out)
        .arg("--quiet")
        .args(extra)
        .assert()
}

fn csv_rows(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = read(path);
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(str::to_string).collect();
    let rows = lines.map(|l| l.split(',').map(str::to_string).collect()).collect();
    (header, rows)
}

fn cell<'a>(header: &[String], row: &'a [String], col: &str) -> &'a str {
    &row[header
        .iter()
        .position(|h| h == col)
        .unwrap_or_else(|| panic!("no column {col}"))]
}

#[test]
fn a_small_study_writes_the_whole_report() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("small");
    run_small(&out, &["--no-cache"]).success();
    for f in [
        "runs.csv",
        "runs.parquet",
        "ranking.csv",
        "results.json",
        "manifest.json",
        "report.md",
        "report.html",
        "spectra_x.png",
        "spectra_y.svg",
        "spectra_z.png",
        "reductions.png",
        "reductions.svg",
    ] {
        assert!(out.join(f).exists(), "{f} missing");
    }
    let (h, rows) = csv_rows(&out.join("runs.csv"));
    for c in [
        "variant",
        "hand",
        "status",
        "wh_rms_x",
        "wh_rms_y",
        "wh_rms_z",
        "a_hv",
        "wh_rms_x_g",
        "wh_rms_y_g",
        "wh_rms_z_g",
        "a8",
        "points",
        "blow_rate_hz",
        "mean_reaction_torque_nm",
        "energy_per_blow_j",
        "peak_torque_nm",
        "impulse_per_blow_nms",
        "tightening_ratio",
        "reference",
        "mitigation.isolator_hz",
    ] {
        assert!(h.contains(&c.to_string()), "runs.csv lacks {c}: {h:?}");
    }
    assert_eq!(rows.len(), 4 * 2);
    for r in &rows {
        assert_eq!(cell(&h, r, "status"), "ok");
        let x: f64 = cell(&h, r, "wh_rms_x").parse().unwrap();
        let xg: f64 = cell(&h, r, "wh_rms_x_g").parse().unwrap();
        assert!((x / 9.81 - xg).abs() < 1e-12);
    }
    let iso90 = rows
        .iter()
        .find(|r| cell(&h, r, "variant") == "iso[isolator_hz=90]")
        .unwrap();
    assert_eq!(cell(&h, iso90, "mitigation.isolator_hz"), "90.0");
    let (h, rows) = csv_rows(&out.join("ranking.csv"));
    for c in [
        "rank",
        "variant",
        "a_hv_mean",
        "a_hv_reduction_pct",
        "a_hv_reduction_min_pct",
        "a_hv_reduction_max_pct",
        "reduction_x_pct",
        "reduction_y_pct",
        "reduction_z_pct",
        "tightening_ratio",
        "tightening_flag",
    ] {
        assert!(h.contains(&c.to_string()), "ranking.csv lacks {c}");
    }
    assert_eq!(rows.len(), 4);
    assert_eq!(cell(&h, &rows[0], "rank"), "1");
    let top = rows
        .iter()
        .find(|r| cell(&h, r, "variant") == "no-axial-impact")
        .unwrap();
    let red_z: f64 = cell(&h, top, "reduction_z_pct").parse().unwrap();
    assert!(red_z > 50.0, "z reduction {red_z}");
    let tr: f64 = cell(&h, top, "tightening_ratio").parse().unwrap();
    let base = rows.iter().find(|r| cell(&h, r, "variant") == "baseline").unwrap();
    // cutting the axial path does not weaken the blow (energy per blow)
    assert!(
        tr > 0.95 && cell(&h, top, "tightening_flag") == "false",
        "tightening {tr}"
    );
    assert_eq!(cell(&h, top, "tightening_metric"), "energy_per_blow_j");
    assert!(!cell(&h, base, "pareto").is_empty());
    assert_eq!(cell(&h, base, "a_hv_reduction_pct"), "0.0");
    // the report tells how to rerun and embeds its plots
    let md = read(&out.join("report.md"));
    assert!(md.contains("mitigate run") && md.contains("no-axial-impact"));
    let html = read(&out.join("report.html"));
    assert!(html.contains("data:image/png;base64,") && !html.contains("src=\"spectra"));
    let m: Value = serde_json::from_str(&read(&out.join("manifest.json"))).unwrap();
    assert_eq!(m["runs"].as_array().unwrap().len(), 8);
    assert!(m["runs"][0]["params"]["grip"]["z_hz"].as_f64().is_some());
    assert_eq!(m["study_hash"].as_str().unwrap().len(), 64);
}

#[test]
fn serial_and_parallel_runs_give_identical_numbers() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("one"), dir.path().join("two"));
    run_small(&a, &["--no-cache", "--threads", "1"]).success();
    run_small(&b, &["--no-cache", "--threads", "2"]).success();
    for f in ["runs.csv", "ranking.csv", "results.json"] {
        assert_eq!(
            read(&a.join(f)),
            read(&b.join(f)),
            "{f} differs between 1 and 2 threads"
        );
    }
}

#[test]
fn failed_runs_are_reported_and_the_others_go_on() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("u");
    run_fresh(data("unstable.ron"), &out).code(3);
    let (h, rows) = csv_rows(&out.join("runs.csv"));
    let unstable = rows.iter().find(|r| cell(&h, r, "variant") == "unstable").unwrap();
    assert_eq!(cell(&h, unstable, "status"), "failed");
    assert!(cell(&h, unstable, "reason").contains("diverged"));
    let stable = rows.iter().find(|r| cell(&h, r, "variant") == "stable").unwrap();
    assert_eq!(cell(&h, stable, "status"), "ok");
    assert!(read(&out.join("report.md")).contains("diverged"));
}

fn study_with(dir: &Path, name: &str, body: &str) -> PathBuf {
    let p = dir.join(name);
    fs::write(&p, body).unwrap();
    p
}

const HEAD: &str =
    "Study(title: \"t\", baseline: Baseline(preset: \"fixed-anvil\"), duration_s: 0.02, window_s: 0.01,\n";

#[test]
fn bad_studies_fail_with_location_and_exit_2_before_running() {
    let dir = tempfile::tempdir().unwrap();
    let cases: [(&str, String, &[&str]); 21] = [
        (
            "one-replica",
            format!("{HEAD} replicas: Some(Replicas(count: 1)))"),
            &["replicas.count = 1", "at least 2"],
        ),
        (
            "no-replica",
            format!("{HEAD} replicas: Some(Replicas(count: 0)))"),
            &["replicas.count = 0", "at least 2"],
        ),
        (
            "big-nudge",
            format!("{HEAD} replicas: Some(Replicas(count: 3, nudge: 1e-3)))"),
            &["replicas.nudge = 1e-3", "physically negligible", "1e-4"],
        ),
        (
            "bias-replicas",
            format!("{HEAD} replicas: Some(Replicas(count: 2, bias_replicas: 3)))"),
            &["replicas.bias_replicas = 3", "count = 2"],
        ),
        (
            "replicas-and-estimate",
            format!("{HEAD} replicas: Some(Replicas(count: 2)), error_estimate: true)"),
            &["error_estimate", "replicas", "drop"],
        ),
        (
            "error-levels",
            format!("{HEAD} error_estimate: true, error_levels: 4)"),
            &["error_levels = 4", "give 3"],
        ),
        (
            "time-without-joint",
            format!("{HEAD} tightening_metric: Some(TimeToTarget))"),
            &["tightening_metric", "joint", "hard-joint", "EnergyPerBlow"],
        ),
        (
            "unknown-reference",
            format!("{HEAD} variants: [Variant(name: \"a\", reference: Some(\"b\"))])"),
            &["reference `b`", "no earlier variant"],
        ),
        (
            "swept-reference",
            format!("{HEAD} variants: [Variant(name: \"a\", sweep: Some(Values(path: \"grip.z_hz\", values: [50, 60]))),\nVariant(name: \"b\", reference: Some(\"a\"))])"),
            &["reference `a`", "swept"],
        ),
        ("malformed", format!("{HEAD} variants: [Variant(name: \"a\"\n)"), &["malformed.ron:"]),
        ("unknown-field", format!("{HEAD} colour: 3)"), &["unknown-field.ron:2:", "colour"]),
        (
            "unknown-transform",
            format!("{HEAD} variants: [Variant(name: \"a\", transforms: [Explode])])"),
            &["Explode", "RemoveAxialImpact"],
        ),
        (
            "unknown-path",
            format!("{HEAD} variants: [Variant(name: \"a\", transforms: [Set(path: \"grip.zhz\", value: 1)])])"),
            &["unknown-path.ron:2:", "grip.zhz", "grip.z_hz"],
        ),
        (
            "empty-sweep",
            format!("{HEAD} variants: [Variant(name: \"a\", sweep: Some(Values(path: \"grip.z_hz\", values: [])))])"),
            &["empty"],
        ),
        (
            "duplicate",
            format!("{HEAD} variants: [Variant(name: \"a\"),\nVariant(name: \"a\")])"),
            &["duplicate.ron:3:", "duplicate variant name"],
        ),
        (
            "impossible",
            format!("{HEAD} variants: [Variant(name: \"a\", transforms: [Set(path: \"body.roll_inertia_kgm2\", value: -2)])])"),
            &["body.roll_inertia_kgm2", "-2"],
        ),
        (
            "ground-damper",
            format!("{HEAD} variants: [Variant(name: \"a\", transforms: [RotationalDamping(roll_nms: Some(5.0))])])"),
            &["ground-damper.ron:2:", "RotationalDamping is retired", "RollAbsorber"],
        ),
        (
            "hand-scaling",
            format!("{HEAD} variants: [Variant(name: \"a\", transforms: [HandleImpedance(damping_scale: Some((2, 2, 2)))])])"),
            &["HandleImpedance is retired", "IsolatedHandle"],
        ),
        (
            "isolator-published",
            format!("{HEAD} variants: [Variant(name: \"a\", transforms: [AxialIsolator(hz: 30, zeta: 0.2)])])"),
            &["mitigation.isolator_hz", "Mechanism(Consistent)"],
        ),
        (
            "orientation-not-unit",
            format!("{HEAD} orientation: Some(Down(0, 0, 0.5)), variants: [Variant(name: \"a\", transforms: [RemoveAxialImpact])])"),
            &["posture.down_z", "not a unit vector"],
        ),
        (
            "ill-posed-feedback",
            format!("{HEAD} variants: [Variant(name: \"a\", transforms: [MotorTorqueControl(kp_wcg: 0, kp_dwcg: -0.05)])])"),
            &["control.kp_dwcg", "-0.026"],
        ),
    ];
    for (name, body, expects) in cases {
        let study = study_with(dir.path(), &format!("{name}.ron"), &body);
        let out = dir.path().join(format!("out-{name}"));
        let a = mitigate().arg("check").arg(&study).assert().code(2);
        let err = stderr_of(&a);
        for e in expects {
            assert!(err.contains(e), "{name}: `{e}` not in: {err}");
        }
        mitigate()
            .arg("run")
            .arg(&study)
            .arg("--out")
            .arg(&out)
            .arg("--quiet")
            .assert()
            .code(2);
        assert!(!out.exists(), "{name}: a report was written for bad input");
    }
}

#[test]
fn a_bad_rerun_keeps_the_previous_report() {
    let dir = tempfile::tempdir().unwrap();
    let good = study_with(dir.path(), "s.ron", &format!("{HEAD} hands: [Preset(\"sample-1\")])"));
    let out = dir.path().join("rep");
    run_fresh(&good, &out).success();
    let before = read(&out.join("results.json"));
    fs::write(&good, format!("{HEAD} hands: [Preset(\"sample-9\")])")).unwrap();
    let a = mitigate()
        .arg("run")
        .arg(&good)
        .arg("--out")
        .arg(&out)
        .arg("--quiet")
        .assert()
        .code(2);
    assert!(stderr_of(&a).contains("sample-9"));
    assert_eq!(read(&out.join("results.json")), before);
    let leftovers: Vec<_> = fs::read_dir(dir.path())
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().starts_with(".rep"))
        .collect();
    assert!(leftovers.is_empty(), "temporary report directories left behind");
}

#[test]
fn check_counts_the_runs() {
    let a = mitigate().arg("check").arg(data("small.ron")).assert().success();
    assert!(String::from_utf8_lossy(&a.get_output().stdout).contains("4 variants × 2 hands = 8 runs"));
    for s in [
        "z-decoupling",
        "rotational-damping",
        "motor-control",
        "handle-impedance",
        "all-concepts",
        "paper-validation",
        "paper-calibration",
    ] {
        let p = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("studies")
            .join(format!("{s}.ron"));
        mitigate().arg("check").arg(&p).assert().success();
    }
}

// ------------------------------------------------- cache, resume, diff, shards

fn computed_cached(a: &assert_cmd::assert::Assert) -> (usize, usize) {
    let out = String::from_utf8_lossy(&a.get_output().stdout).to_string();
    let num = |key: &str| -> usize {
        let i = out.find(key).unwrap_or_else(|| panic!("`{key}` not in {out}"));
        out[..i]
            .trim_end()
            .rsplit(|c: char| !c.is_ascii_digit())
            .next()
            .unwrap()
            .parse()
            .unwrap()
    };
    (num(" computed"), num(" from cache"))
}

#[test]
fn an_interrupted_study_resumes_and_a_corrupt_record_is_recomputed() {
    let dir = tempfile::tempdir().unwrap();
    let cache = dir.path().join("cache");
    let full = dir.path().join("full");
    run_small(&full, &["--no-cache"]).success();

    // killed after 3 runs (abort, as kill -9 would): no report, 3 records kept
    let out = dir.path().join("resumed");
    let mut cmd = mitigate();
    cmd.arg("run")
        .arg(data("small.ron"))
        .arg("--out")
        .arg(&out)
        .arg("--quiet")
        .arg("--threads")
        .arg("1")
        .arg("--cache")
        .arg(&cache);
    cmd.env("MITIGATE_ABORT_AFTER", "3").assert().failure();
    assert!(!out.exists());
    let records = fs::read_dir(&cache)
        .unwrap()
        .filter(|e| e.as_ref().unwrap().path().to_string_lossy().ends_with(".json.zst"))
        .count();
    assert_eq!(records, 3);

    // resume: only the 5 missing runs are computed, the report is identical
    let a = run_small(&out, &["--cache", cache.to_str().unwrap()]).success();
    assert_eq!(computed_cached(&a), (5, 3));
    for f in ["runs.csv", "ranking.csv", "results.json"] {
        assert_eq!(read(&out.join(f)), read(&full.join(f)), "{f} differs after resume");
    }

    // a rerun computes nothing
    let a = run_small(&out, &["--cache", cache.to_str().unwrap()]).success();
    assert_eq!(computed_cached(&a), (0, 8));

    // corrupt one record (truncate) and flip a digit in another: both recomputed
    let mut files: Vec<PathBuf> = fs::read_dir(&cache).unwrap().map(|e| e.unwrap().path()).collect();
    files.sort();
    let t = fs::read(&files[0]).unwrap();
    fs::write(&files[0], &t[..t.len() / 2]).unwrap();
    let mut bytes = zstd::decode_all(fs::read(&files[1]).unwrap().as_slice()).unwrap();
    let needle = b"\\\"a_hv\\\":";
    let pos = bytes
        .windows(needle.len())
        .position(|w| w == needle)
        .expect("a_hv in payload")
        + 12;
    bytes[pos] = if bytes[pos] == b'1' { b'2' } else { b'1' };
    fs::write(&files[1], zstd::encode_all(bytes.as_slice(), 3).unwrap()).unwrap();
    let a = run_small(&out, &["--cache", cache.to_str().unwrap()]).success();
    assert_eq!(computed_cached(&a), (2, 6));
    assert!(stderr_of(&a).contains("corrupt"));
    assert_eq!(read(&out.join("results.json")), read(&full.join("results.json")));

    // --no-cache recomputes everything
    let a = run_small(&out, &["--no-cache"]).success();
    assert_eq!(computed_cached(&a), (8, 0));
}

#[test]
fn diff_is_silent_on_a_rerun_and_detects_a_changed_parameter() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    run_small(&a, &["--no-cache"]).success();
    run_small(&b, &["--no-cache"]).success();
    let d = mitigate().arg("diff").arg(&b).arg(&a).assert().code(0);
    assert!(String::from_utf8_lossy(&d.get_output().stdout).contains("no change"));

    let src = read(&data("small.ron")).replace(
        "preset: \"fixed-anvil\")",
        "preset: \"fixed-anvil\", overrides: [Set(path: \"motor.speed_rpm\", value: 12000)])",
    );
    let changed = study_with(dir.path(), "small.ron", &src);
    let c = dir.path().join("c");
    run_fresh(&changed, &c).success();
    let d = mitigate().arg("diff").arg(&c).arg(&a).assert().code(1);
    let text = String::from_utf8_lossy(&d.get_output().stdout).to_string();
    assert!(
        text.contains("summary.blow_rate_hz") && text.contains("params.motor.speed_rpm"),
        "{text}"
    );
    // by default the headline and the families; --all every change, in natural order
    let all = mitigate().arg("diff").arg(&c).arg(&a).arg("--all").assert().code(1);
    let all = String::from_utf8_lossy(&all.get_output().stdout).to_string();
    assert!(text.lines().count() * 3 < all.lines().count(), "{text}\n---\n{all}");
    assert!(
        text.contains("× metrics.bands") && !text.contains("metrics.bands["),
        "{text}"
    );
    let at = |needle: &str| all.find(needle).unwrap_or_else(|| panic!("{needle} in {all}"));
    assert!(at("metrics.bands[2].") < at("metrics.bands[10]."), "{all}");
    let d = mitigate().arg("diff").arg(&c).arg(&a).arg("--json").assert().code(1);
    let v = json_of(&d.get_output().stdout);
    assert_eq!(v["changed"], true);
    assert!(v["changes"]
        .as_array()
        .unwrap()
        .iter()
        .any(|c| c["metric"] == "summary.blow_rate_hz" && c["change_pct"].as_f64().unwrap() < -5.0));
}

#[test]
fn shards_merge_into_the_unsharded_report() {
    let dir = tempfile::tempdir().unwrap();
    // the merged report is written where the unsharded one was, so that
    // even its rerun command (which names --out) is the same
    let target = dir.path().join("target");
    let full = dir.path().join("full");
    run_small(&target, &["--no-cache"]).success();
    fs::rename(&target, &full).unwrap();
    for n in 1..=3usize {
        let parts: Vec<PathBuf> = (1..=n).map(|i| dir.path().join(format!("part-{n}-{i}"))).collect();
        for (i, p) in parts.iter().enumerate() {
            run_small(p, &["--no-cache", "--shard", &format!("{}/{n}", i + 1)]).success();
            assert!(!p.join("ranking.csv").exists(), "a partial report has no ranking");
        }
        let merged = &target;
        let mut cmd = mitigate();
        cmd.arg("merge");
        for p in &parts {
            cmd.arg(p);
        }
        cmd.arg("--out").arg(merged).assert().success();
        for f in [
            "runs.csv",
            "ranking.csv",
            "results.json",
            "report.md",
            "spectra.parquet",
        ] {
            let (a, b) = (fs::read(merged.join(f)).unwrap(), fs::read(full.join(f)).unwrap());
            assert_eq!(a, b, "{f} of {n} merged shards differs");
        }
    }
    // a missing shard is refused
    let a = mitigate()
        .arg("merge")
        .arg(dir.path().join("part-3-1"))
        .arg("--out")
        .arg(dir.path().join("m"))
        .assert()
        .code(2);
    assert!(stderr_of(&a).contains("miss"));
    mitigate()
        .arg("run")
        .arg(data("small.ron"))
        .args(["--shard", "4/3"])
        .assert()
        .code(2);
}

// ------------------------------------------------------------- calibration

#[test]
fn calibration_recovers_a_known_person_and_its_people_load_elsewhere() {
    let dir = tempfile::tempdir().unwrap();
    // metrics the model itself produces for a person on the search's grid
    let truth = [82.5, 47.5, 1.0];
    let sim = mitigate()
        .args([
            "simulate",
            "--preset",
            "fixed-anvil",
            "--duration",
            "0.3",
            "--window",
            "0.25",
            "--json",
            "--operator",
        ])
        .arg(format!("{},{},{}", truth[0], truth[1], truth[2]))
        .assert()
        .success();
    let v = json_of(&sim.get_output().stdout);
    let g: Vec<f64> = ["x", "y", "z"]
        .iter()
        .map(|a| v["wh_rms_g"][*a].as_f64().unwrap())
        .collect();
    let study = study_with(
        dir.path(),
        "cal.ron",
        &format!(
            "Study(title: \"cal\", baseline: Baseline(preset: \"fixed-anvil\"), hands: [PresetGrip], duration_s: 0.3, window_s: 0.25,
             measurements: [Measurement(name: \"op\", x_g: Some({:?}), y_g: Some({:?}), z_g: Some({:?}))],
             calibration: Some(Calibration(target_pct: 0.001, budget_runs: 40, grip_force_n: [70, 82.5, 95], push_force_n: [30, 47.5], subject_factor: [1.0, 1.5])))",
            g[0], g[1], g[2]
        ),
    );
    let out = dir.path().join("cal");
    mitigate()
        .arg("run")
        .arg(&study)
        .arg("--out")
        .arg(&out)
        .arg("--quiet")
        .assert()
        .success();
    let (h, rows) = csv_rows(&out.join("calibration.csv"));
    let row = &rows[0];
    for (k, a) in ["grip_force_n", "push_force_n", "subject_factor"].iter().enumerate() {
        let f: f64 = cell(&h, row, a).parse().unwrap();
        assert!((f - truth[k]).abs() < 1e-9, "{a}: found {f}, truth {}", truth[k]);
    }
    let worst: f64 = cell(&h, row, "worst_error_pct").parse().unwrap();
    assert!(worst < 1e-6, "worst error {worst} %");
    // the person's |Z| at the blow rate is reported, in the range people present
    let zx: f64 = cell(&h, row, "impedance_x_42hz_nspm").parse().unwrap();
    assert!(zx > 30.0 && zx < 300.0, "{zx}");
    let hands = out.join("calibrated-hands.ron");
    let text = read(&hands);
    assert!(
        text.contains("Person(") && text.contains("cal-op") && !text.contains("x_hz"),
        "{text}"
    );
    // the calibrated people form the population of another study
    let other = study_with(
        dir.path(),
        "uses.ron",
        &format!(
            "{HEAD} hands: [File({:?}), Preset(\"sample-1\")])",
            hands.display().to_string()
        ),
    );
    let a = mitigate().arg("check").arg(&other).assert().success();
    assert!(String::from_utf8_lossy(&a.get_output().stdout).contains("1 variants × 2 hands"));
}

#[test]
fn hands_prints_each_operator_s_impedance_per_axis_and_band() {
    let dir = tempfile::tempdir().unwrap();
    // the article's spring hands and the default person
    let a = mitigate().args(["hands", "--json"]).assert().success();
    let v = json_of(&a.get_output().stdout);
    let ops = v["operators"].as_array().unwrap();
    assert_eq!(ops.len(), 6);
    assert_eq!(ops[0]["name"], "sample-1");
    assert_eq!(ops[0]["kind"], "springs");
    assert_eq!(ops[0]["human"], false);
    assert_eq!(ops[5]["kind"], "person");
    assert_eq!(ops[5]["human"], true);
    let bands = ops[5]["bands"].as_array().unwrap();
    assert_eq!(bands.len(), 18);
    assert_eq!(bands[0]["f_hz"], 10.0);
    assert_eq!(bands[17]["f_hz"], 500.0);
    // a person's xh is mass-like at 16 Hz; the spring hand's phase is negative (spring-like)
    assert!(bands[2]["phase_deg"][0].as_f64().unwrap() > 0.0);
    assert!(ops[0]["bands"][2]["phase_deg"][0].as_f64().unwrap() < 0.0);
    assert_eq!(v["basicentric"], serde_json::json!(["xh", "yh", "zh"]));
    // where the chains were measured, and where they extrapolate (yh above 100 Hz)
    assert_eq!(
        v["measured_hz"],
        serde_json::json!([[10.0, 500.0], [10.0, 100.0], [10.0, 500.0]])
    );
    let at = |f: f64| bands.iter().find(|b| b["f_hz"] == f).unwrap()["extrapolated"].clone();
    assert_eq!(at(100.0), serde_json::json!([false, false, false]));
    assert_eq!(at(125.0), serde_json::json!([false, true, false]));
    assert!(
        ops[0]["bands"][0].get("extrapolated").is_none(),
        "a spring hand is no fit"
    );
    // one person, as a table
    let a = mitigate().args(["hands", "--operator", "80,50,1"]).assert().success();
    let text = String::from_utf8_lossy(&a.get_output().stdout).to_string();
    assert!(
        text.contains("person: grip 80 N, push 50 N") && text.contains("|Z| z") && text.contains("  500 "),
        "{text}"
    );
    assert!(text.contains("y 10–100 Hz") && text.contains("marked *"), "{text}");
    let row = |f: &str| {
        text.lines()
            .find(|l| l.trim_start().starts_with(&format!("{f} ")))
            .unwrap()
            .to_string()
    };
    assert_eq!(row("100").matches('*').count(), 0, "{text}");
    assert_eq!(row("125").matches('*').count(), 1, "{text}");
    // a study's populations, its forms' too, and a drawn population
    let s = study_with(
        dir.path(),
        "pop.ron",
        &format!(
            "{HEAD} forms: [Form(name: \"a\"), Form(name: \"b\", hands: Some([People(People(count: 2, seed: 3)), Person(Person(name: \"ann\", grip_force_n: 90, push_force_n: 40, subject_factor: 1.2))]))])"
        ),
    );
    let a = mitigate().arg("hands").arg(&s).arg("--json").assert().success();
    let v = json_of(&a.get_output().stdout);
    let names: Vec<(String, String)> = v["operators"]
        .as_array()
        .unwrap()
        .iter()
        .map(|o| {
            (
                o["form"].as_str().unwrap().to_string(),
                o["name"].as_str().unwrap().to_string(),
            )
        })
        .collect();
    let expect: Vec<(String, String)> = [
        ("", "sample-1"),
        ("", "sample-2"),
        ("", "sample-3"),
        ("", "sample-4"),
        ("", "sample-5"),
        ("b", "person-1"),
        ("b", "person-2"),
        ("b", "ann"),
    ]
    .iter()
    .map(|(f, n)| (f.to_string(), n.to_string()))
    .collect();
    assert_eq!(names, expect);
    // the same seed draws the same people
    let again = json_of(
        &mitigate()
            .arg("hands")
            .arg(&s)
            .arg("--json")
            .assert()
            .success()
            .get_output()
            .stdout,
    );
    assert_eq!(v, again);
    // drawn at rounded values (forces to 0.01 N, the factor to 1e-4): no
    // platform's last digit of ln, cos or exp changes them
    for o in &v["operators"].as_array().unwrap()[5..7] {
        let g = o["grip_force_n"].as_f64().unwrap() * 100.0;
        let f = o["subject_factor"].as_f64().unwrap() * 1e4;
        assert!((g - g.round()).abs() < 1e-6 && (f - f.round()).abs() < 1e-6, "{o}");
    }
    // a hands file of both kinds is refused, saying so
    let mixed = dir.path().join("mixed.ron");
    std::fs::write(
        &mixed,
        "[HandModel(name: \"a\", x_hz: 9, y_hz: 30, z_hz: 60), Person(name: \"b\", grip_force_n: 80)]",
    )
    .unwrap();
    let m = study_with(
        dir.path(),
        "mixed-study.ron",
        &format!("{HEAD} hands: [File(\"mixed.ron\")])"),
    );
    let a = mitigate().arg("check").arg(&m).assert().code(2);
    assert!(stderr_of(&a).contains("not both"), "{}", stderr_of(&a));
    // bad input
    let a = mitigate().args(["hands", "--operator", "80,500"]).assert().code(2);
    assert!(stderr_of(&a).contains("push_force_n"), "{}", stderr_of(&a));
}

#[test]
fn validation_study_reports_errors_per_axis() {
    let dir = tempfile::tempdir().unwrap();
    let study = study_with(
        dir.path(),
        "val.ron",
        "Study(title: \"v\", baseline: Baseline(preset: \"fixed-anvil\"), hands: [Preset(\"sample-1\")], duration_s: 0.12, window_s: 0.1,
         measurements: [Measurement(name: \"sample-1\", x_g: Some(0.58), y_g: Some(0.51), z_g: Some(0.88))])",
    );
    let out = dir.path().join("val");
    run_fresh(&study, &out).success();
    let (h, rows) = csv_rows(&out.join("validation.csv"));
    assert_eq!(rows.len(), 3);
    for r in &rows {
        let (m, e, p): (f64, f64, f64) = (
            cell(&h, r, "model_g").parse().unwrap(),
            cell(&h, r, "error_g").parse().unwrap(),
            cell(&h, r, "error_pct").parse().unwrap(),
        );
        let meas: f64 = cell(&h, r, "measured_g").parse().unwrap();
        assert!((m - meas - e).abs() < 1e-12 && (100.0 * e / meas - p).abs() < 1e-9);
        assert_eq!(cell(&h, r, "within_15pct") == "true", p.abs() <= 15.0);
    }
    let md = read(&out.join("report.md"));
    assert!(md.contains("as Table 5") && md.contains("±15 %"));
}

// ------------------------------------------------------------ Slurm script

#[test]
fn slurm_array_script_shards_and_merges_like_an_unsharded_run() {
    let dir = tempfile::tempdir().unwrap();
    let full = dir.path().join("full");
    run_small(&full, &["--no-cache"]).success();
    let out = dir.path().join("array");
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/slurm-array.sh");
    let bin = assert_cmd::cargo::cargo_bin("mitigate");
    // the array tasks as Slurm would start them (here one after the other)
    for i in 1..=3 {
        let status = std::process::Command::new("bash")
            .arg(&script)
            .arg(data("small.ron"))
            .arg(&out)
            .env("SLURM_ARRAY_TASK_ID", i.to_string())
            .env("SLURM_ARRAY_TASK_COUNT", "3")
            .env("SLURM_CPUS_PER_TASK", "1")
            .env("MITIGATE", &bin)
            .status()
            .unwrap();
        assert!(status.success(), "array task {i}");
        assert_eq!(
            out.join("report").exists(),
            i == 3,
            "merged only by the task that completes the set"
        );
    }
    for f in ["runs.csv", "ranking.csv", "results.json"] {
        assert_eq!(read(&out.join("report").join(f)), read(&full.join(f)), "{f}");
    }
}

#[test]
fn a_measured_record_feeds_validation_and_its_spectra_are_overlaid() {
    let dir = tempfile::tempdir().unwrap();
    // a "measured" record: the model itself, written at 100 kHz
    let rec = dir.path().join("op1.csv");
    mitigate()
        .args([
            "simulate",
            "--preset",
            "fixed-anvil",
            "--hand",
            "sample-1",
            "--duration",
            "0.12",
            "--window",
            "0.1",
            "--every",
            "10",
            "--trajectory",
        ])
        .arg(&rec)
        .assert()
        .success();
    let an = analyze_json(&rec, "0.1");
    let study = study_with(
        dir.path(),
        "val.ron",
        "Study(title: \"v\", baseline: Baseline(preset: \"fixed-anvil\"), hands: [Preset(\"sample-1\")], duration_s: 0.12, window_s: 0.1,
         measurements: [Measurement(name: \"op1\", hand: Some(\"sample-1\"), record: Some(\"op1.csv\"))])",
    );
    let out = dir.path().join("val");
    run_fresh(&study, &out).success();
    let (h, rows) = csv_rows(&out.join("validation.csv"));
    for (r, axis) in rows.iter().zip(["x", "y", "z"]) {
        let measured: f64 = cell(&h, r, "measured_g").parse().unwrap();
        let from_record = an["wh_rms_g"][axis].as_f64().unwrap();
        assert!(
            (measured - from_record).abs() < 1e-12,
            "{axis}: {measured} vs {from_record}"
        );
        // the record is the model at a tenth of its rate: close, not equal
        let pct: f64 = cell(&h, r, "error_pct").parse().unwrap();
        assert!(pct.abs() < 15.0, "{axis}: {pct} %");
    }
    let svg = read(&out.join("spectra_z.svg"));
    assert!(svg.contains("measured op1"), "measured spectrum not in the legend");
    // a missing record is bad input, found before anything runs
    fs::remove_file(&rec).unwrap();
    let a = mitigate()
        .arg("run")
        .arg(&study)
        .arg("--out")
        .arg(dir.path().join("v2"))
        .arg("--quiet")
        .assert()
        .code(2);
    assert!(stderr_of(&a).contains("op1.csv"));
}

#[test]
fn simulate_names_the_mechanism_and_its_axial_force() {
    let json = |extra: &[&str]| -> Value {
        let a = mitigate()
            .args([
                "simulate",
                "--preset",
                "fixed-anvil",
                "--hand",
                "sample-1",
                "--duration",
                "0.1",
                "--json",
            ])
            .args(extra)
            .assert()
            .success();
        serde_json::from_slice(&a.get_output().stdout).unwrap()
    };
    let published = json(&[]);
    assert_eq!(published["mechanism"], "Published");
    assert!(published["housing_axial_force_mean_n"].as_f64().unwrap() > 100.0);
    assert!(published.get("isolator_travel_mm").is_none());
    let isolated = json(&["--mechanism", "consistent", "--set", "mitigation.isolator_hz=40"]);
    assert_eq!(isolated["mechanism"], "Consistent");
    assert!(isolated["housing_axial_force_mean_n"].as_f64().unwrap().abs() < 10.0);
    let travel = isolated["isolator_travel_mm"].as_f64().unwrap();
    assert!(travel > 0.0 && travel < 10.0, "{travel}");
    let a = mitigate()
        .args([
            "simulate",
            "--preset",
            "fixed-anvil",
            "--set",
            "mitigation.isolator_hz=40",
        ])
        .assert()
        .code(2);
    assert!(stderr_of(&a).contains("Mechanism(Consistent)"));
}

#[test]
fn reductions_and_tightening_are_measured_against_the_named_reference() {
    let dir = tempfile::tempdir().unwrap();
    let study = study_with(
        dir.path(),
        "ref.ron",
        r#"Study(title: "t", baseline: Baseline(preset: "hard-joint"), hands: [Preset("sample-1"), Preset("sample-4")],
            duration_s: 0.8, window_s: 0.3,
            variants: [
                Variant(name: "consistent", transforms: [Mechanism(Consistent)]),
                Variant(name: "iso", reference: Some("consistent"), transforms: [Mechanism(Consistent), AxialIsolator(hz: 60, zeta: 0.2)]),
            ])"#,
    );
    let out = dir.path().join("out");
    run_fresh(&study, &out).success();
    let (rh, runs) = csv_rows(&out.join("runs.csv"));
    let value = |v: &str, hand: &str, col: &str| -> f64 {
        let r = runs
            .iter()
            .find(|r| cell(&rh, r, "variant") == v && cell(&rh, r, "hand") == hand)
            .unwrap();
        cell(&rh, r, col).parse().unwrap()
    };
    let (h, rows) = csv_rows(&out.join("ranking.csv"));
    let iso = rows.iter().find(|r| cell(&h, r, "variant") == "iso").unwrap();
    assert_eq!(cell(&h, iso, "reference"), "consistent");
    assert_eq!(cell(&h, iso, "tightening_metric"), "time_to_target_s");
    let hands = ["sample-1", "sample-4"];
    let red: f64 = hands
        .iter()
        .map(|hd| 100.0 * (1.0 - value("iso", hd, "a_hv") / value("consistent", hd, "a_hv")))
        .sum::<f64>()
        / 2.0;
    let got: f64 = cell(&h, iso, "a_hv_reduction_pct").parse().unwrap();
    assert!((got - red).abs() < 1e-9, "{got} vs {red}");
    // time to target: reference time over the variant's, per hand, then the mean and the worst
    let ratios: Vec<f64> = hands
        .iter()
        .map(|hd| value("consistent", hd, "time_to_target_s") / value("iso", hd, "time_to_target_s"))
        .collect();
    for (hd, r) in hands.iter().zip(&ratios) {
        assert!((value("iso", hd, "tightening_ratio") - r).abs() < 1e-12);
    }
    let mean: f64 = cell(&h, iso, "tightening_ratio").parse().unwrap();
    let min: f64 = cell(&h, iso, "tightening_ratio_min").parse().unwrap();
    assert!((mean - (ratios[0] + ratios[1]) / 2.0).abs() < 1e-12);
    assert!((min - ratios[0].min(ratios[1])).abs() < 1e-12);
    assert_eq!(cell(&h, iso, "tightening_flag") == "true", min < 0.95);
    let md = read(&out.join("report.md"));
    assert!(md.contains("Vibration against tightening") && md.contains("(against `consistent`)"));
    assert!(out.join("pareto.png").exists() && out.join("pareto.svg").exists());
}

#[test]
fn error_estimates_give_error_bars_and_ties() {
    let dir = tempfile::tempdir().unwrap();
    let study = study_with(
        dir.path(),
        "err.ron",
        r#"Study(title: "t", baseline: Baseline(preset: "fixed-anvil"), hands: [Preset("sample-1")],
            duration_s: 0.3, window_s: 0.2, error_estimate: true, error_levels: 2,
            variants: [
                Variant(name: "no-axial-impact", transforms: [RemoveAxialImpact]),
                Variant(name: "same", transforms: [Scale(path: "grip.damping_ratio", factor: 1.0001)]),
            ])"#,
    );
    let out = dir.path().join("out");
    run_fresh(&study, &out).success();
    let (rh, runs) = csv_rows(&out.join("runs.csv"));
    for r in &runs {
        for c in [
            "wh_rms_x_err_pct",
            "wh_rms_y_err_pct",
            "wh_rms_z_err_pct",
            "a_hv_err_pct",
        ] {
            let e: f64 = cell(&rh, r, c).parse().unwrap();
            assert!(e > 0.0 && e < 100.0, "{c} = {e}");
        }
        assert!(cell(&rh, r, "err_method").ends_with("-2"));
    }
    let (h, rows) = csv_rows(&out.join("ranking.csv"));
    let row = |v: &str| rows.iter().find(|r| cell(&h, r, "variant") == v).unwrap();
    assert_eq!(cell(&h, row("same"), "within_error"), "true");
    assert_eq!(cell(&h, row("same"), "within_error_of"), "baseline");
    let cut = row("no-axial-impact");
    assert_eq!(cell(&h, cut, "within_error"), "false");
    let (red, err): (f64, f64) = (
        cell(&h, cut, "a_hv_reduction_pct").parse().unwrap(),
        cell(&h, cut, "a_hv_reduction_err_pct").parse().unwrap(),
    );
    assert!(red > err && err > 0.0, "{red} ± {err}");
    let manifest: Value = serde_json::from_str(&read(&out.join("manifest.json"))).unwrap();
    assert_eq!(manifest["error_levels"], 2);
    assert_eq!(manifest["scheme"], "PublishedEuler");
    let md = read(&out.join("report.md"));
    assert!(md.contains("## Numerical error") && md.contains("Not distinguishable at this time step"));
    assert!(md.contains("`same` and `baseline`") && md.contains("formal order 1"));
    // a study without the estimate leaves the columns empty and says how to get them
    let plain = dir.path().join("plain");
    run_small(&plain, &["--no-cache"]).success();
    let md = read(&plain.join("report.md"));
    assert!(md.contains("scheme: Converged") && md.contains("replicas: Some(Replicas(count: 3))"));
}

#[test]
fn sensitivity_designs_write_their_samples_and_indices() {
    let dir = tempfile::tempdir().unwrap();
    let dims = r#"dims: [LhsDim(path: "grip.z_hz", low: 55, high: 135), LhsDim(path: "tip.hz", low: 50, high: 150, log: true)]"#;
    let morris = study_with(
        dir.path(),
        "morris.ron",
        &format!(
            r#"Study(title: "m", baseline: Baseline(preset: "fixed-anvil"), hands: [Preset("sample-1")], duration_s: 0.06, window_s: 0.05,
                variants: [Variant(name: "m", sweep: Some(Morris({dims}, trajectories: 3, levels: 4, seed: 5)))])"#
        ),
    );
    let out = dir.path().join("morris-out");
    run_fresh(&morris, &out).success();
    let (sh, samples) = csv_rows(&out.join("samples.csv"));
    assert_eq!(samples.len(), 3 * (2 + 1), "r(D+1) runs");
    let (rh, runs) = csv_rows(&out.join("runs.csv"));
    assert_eq!(runs.len(), 1 + 3 * 3, "the design and the baseline");
    // trajectories consecutive: each step changes one coordinate by Δ = 2/3
    for t in 0..3 {
        for j in 0..2 {
            let (a, b) = (&samples[t * 3 + j], &samples[t * 3 + j + 1]);
            let moved: Vec<f64> = ["u_grip.z_hz", "u_tip.hz"]
                .iter()
                .map(|c| cell(&sh, b, c).parse::<f64>().unwrap() - cell(&sh, a, c).parse::<f64>().unwrap())
                .filter(|d| d.abs() > 1e-12)
                .collect();
            assert_eq!(moved.len(), 1);
            assert!((moved[0].abs() - 2.0 / 3.0).abs() < 1e-12);
        }
    }
    // the physical value is the one the run used (runs.csv's swept column)
    for s in &samples {
        let run = runs
            .iter()
            .find(|r| cell(&rh, r, "run") == cell(&sh, s, "run"))
            .unwrap();
        assert_eq!(cell(&rh, run, "tip.hz"), cell(&sh, s, "tip.hz"));
        let u: f64 = cell(&sh, s, "u_tip.hz").parse().unwrap();
        let x: f64 = cell(&sh, s, "tip.hz").parse().unwrap();
        assert!((x - (50f64.ln() + u * (150f64.ln() - 50f64.ln())).exp()).abs() < 1e-9);
    }
    let (h, idx) = csv_rows(&out.join("sensitivity.csv"));
    assert_eq!(
        h,
        ["hand", "output", "parameter", "index", "value", "ci_low", "ci_high"]
    );
    assert_eq!(idx.len(), 5 * 2 * 3, "5 outputs × 2 parameters × (μ, μ*, σ)");
    let md = read(&out.join("report.md"));
    assert!(md.contains("## Sensitivity") && md.contains("ranked by mu_star"));
    assert!(out.join("sensitivity.png").exists() && out.join("sensitivity.svg").exists());
    // same seed, same numbers
    let again = dir.path().join("morris-again");
    run_fresh(&morris, &again).success();
    assert_eq!(read(&out.join("sensitivity.csv")), read(&again.join("sensitivity.csv")));

    let sobol = study_with(
        dir.path(),
        "sobol.ron",
        &format!(
            r#"Study(title: "s", baseline: Baseline(preset: "fixed-anvil"), hands: [Preset("sample-1")], duration_s: 0.06, window_s: 0.05,
                variants: [Variant(name: "s", sweep: Some(Sobol({dims}, n: 6, second_order: true, seed: 3)))])"#
        ),
    );
    let out = dir.path().join("sobol-out");
    let a = run_fresh(&sobol, &out).success();
    assert!(stderr_of(&a).contains("not a power of two"), "{}", stderr_of(&a));
    let (sh, samples) = csv_rows(&out.join("samples.csv"));
    assert_eq!(samples.len(), 6 * (2 * 2 + 2), "N(2D+2) runs");
    // SALib's layout per base point: A, AB_1, AB_2, BA_1, BA_2, B
    let u = |r: &[String], c: &str| cell(&sh, r, c).to_string();
    for i in 0..6 {
        let p = &samples[i * 6..(i + 1) * 6];
        let (a, b) = (&p[0], &p[5]);
        assert_eq!(
            (u(&p[1], "u_grip.z_hz"), u(&p[1], "u_tip.hz")),
            (u(b, "u_grip.z_hz"), u(a, "u_tip.hz"))
        );
        assert_eq!(
            (u(&p[2], "u_grip.z_hz"), u(&p[2], "u_tip.hz")),
            (u(a, "u_grip.z_hz"), u(b, "u_tip.hz"))
        );
        assert_eq!(
            (u(&p[3], "u_grip.z_hz"), u(&p[3], "u_tip.hz")),
            (u(a, "u_grip.z_hz"), u(b, "u_tip.hz"))
        );
        assert_eq!(
            (u(&p[4], "u_grip.z_hz"), u(&p[4], "u_tip.hz")),
            (u(b, "u_grip.z_hz"), u(a, "u_tip.hz"))
        );
    }
    let (_, idx) = csv_rows(&out.join("sensitivity.csv"));
    assert_eq!(
        idx.len(),
        5 * (2 * 2 + 1),
        "5 outputs × (S1, ST per parameter + one S2)"
    );

    // odd levels are refused before any run
    let odd = study_with(
        dir.path(),
        "odd.ron",
        &format!(
            r#"Study(title: "o", baseline: Baseline(preset: "fixed-anvil"), duration_s: 0.02, window_s: 0.01,
                variants: [Variant(name: "m", sweep: Some(Morris({dims}, trajectories: 3, levels: 5, seed: 5)))])"#
        ),
    );
    let a = mitigate().arg("check").arg(&odd).assert().code(2);
    assert!(stderr_of(&a).contains("levels = 5") && stderr_of(&a).contains("even"));
}

// ------------------------------------------------- why the concepts work

/// The single-degree-of-freedom force transmissibility (Den Hartog 1956, §2.8).
fn sdof(f: f64, fn_hz: f64, zeta: f64) -> f64 {
    let r = f / fn_hz;
    let d = 2.0 * zeta * r;
    ((1.0 + d * d) / ((1.0 - r * r).powi(2) + d * d)).sqrt()
}

#[test]
fn the_orders_and_the_mounts_reach_the_report_and_agree_with_a_single_degree_of_freedom() {
    let dir = tempfile::tempdir().unwrap();
    fs::copy(data("orders.ron"), dir.path().join("orders.ron")).unwrap();
    let out = dir.path().join("orders");
    run_fresh(dir.path().join("orders.ron"), &out).success();
    // at every run, band and axis the paths sum to the sensor's own Wh RMS
    let (h, rows) = csv_rows(&out.join("orders.csv"));
    let mut sensor: std::collections::BTreeMap<(String, String, String), f64> = Default::default();
    let mut sums: std::collections::BTreeMap<(String, String, String), f64> = Default::default();
    for r in &rows {
        let key = (
            cell(&h, r, "variant").to_string(),
            cell(&h, r, "order").to_string(),
            cell(&h, r, "axis").to_string(),
        );
        let v: f64 = cell(&h, r, "wh_ms2").parse().unwrap();
        if cell(&h, r, "source") == "sensor" {
            sensor.insert(key, v);
        } else {
            *sums.entry(key).or_default() += v;
        }
    }
    assert!(sensor.len() > 40, "{}", sensor.len());
    for (k, total) in &sensor {
        let sum = sums[k];
        assert!(
            (sum - total).abs() <= 1e-9 * total.abs().max(1e-12),
            "{k:?}: paths {sum}, sensor {total}"
        );
    }
    // each mount: the transmissibility by order and the fitted resonance
    // against the estimate from its stiffness and the inertia it carries
    let two_pi = 2.0 * std::f64::consts::PI;
    let carried = [
        ("carrier isolator", 0.25 + 0.18, 40.0, 0.2),
        ("axial absorber", 0.2, 42.0, 0.1),
        ("roll absorber", 3e-3, 40.0, 0.1),
        // the spring hand has no skin on the handle: it carries the handle alone
        ("isolated handle x", 0.3, 60.0, 0.2),
        ("isolated handle y", 0.3, 50.0, 0.2),
        ("isolated handle z", 0.3, 70.0, 0.2),
    ];
    let (h, rows) = csv_rows(&out.join("mounts.csv"));
    for (mount, m, hz, zeta) in carried {
        let k = m * (two_pi * hz).powi(2);
        let fn_hz = (k / m).sqrt() / two_pi;
        let of: Vec<&Vec<String>> = rows.iter().filter(|r| cell(&h, r, "mount") == mount).collect();
        assert!(!of.is_empty(), "{mount}");
        let num = |r: &Vec<String>, c: &str| cell(&h, r, c).parse::<f64>().unwrap();
        for r in &of {
            assert!((num(r, "stiffness") / k - 1.0).abs() < 1e-9, "{mount}");
            let f = num(r, "fitted_resonance_hz");
            assert!(
                (f / fn_hz - 1.0).abs() < 0.05,
                "{mount}: resonance {f} Hz against {fn_hz}"
            );
            if num(r, "order").fract() == 0.0 && num(r, "order") <= 3.0 {
                let t = num(r, "transmissibility");
                let want = sdof(num(r, "line_hz"), fn_hz, zeta);
                assert!(
                    (t / want - 1.0).abs() < 0.05,
                    "{mount} at {}: {t} against {want}",
                    num(r, "line_hz")
                );
            }
        }
    }
    let md = read(&out.join("report.md"));
    assert!(md.contains("## Why the concepts work"), "{md}");
    assert!(
        md.contains("The carrier isolator (`mitigation.isolator_hz` = 40 Hz"),
        "{md}"
    );
    assert!(md.contains("transmissibility") && md.contains("blocked force"));
    // the decomposition's check is quoted, and no number is missing
    assert!(md.contains("paths sum to the sensor's own (here within "), "{md}");
    let section = &md[md.find("## Why the concepts work").unwrap()..];
    let section = &section[..section[3..].find("\n## ").map_or(section.len(), |i| i + 3)];
    assert!(!section.contains("NaN"), "{section}");
    // a figure of the paths by order per concept, both formats, shown in the section
    for i in 1..=4 {
        assert!(section.contains(&format!("](orders.{i}.png)")), "{i}: {section}");
        for ext in ["png", "svg"] {
            let f = out.join(format!("orders.{i}.{ext}"));
            assert!(fs::metadata(&f).is_ok_and(|m| m.len() > 1000), "{}", f.display());
        }
    }
    assert!(!out.join("orders.5.png").exists());
    let svg = read(&out.join("orders.1.svg"));
    assert!(svg.contains("other paths") && svg.contains("total") && svg.contains("Paths by order: carrier"));
}

// ------------------------------------------------- where the vibration comes from

#[test]
fn path_contributions_and_the_axial_hardware_reach_the_report() {
    let dir = tempfile::tempdir().unwrap();
    for f in ["paths.ron", "forms-hands.ron"] {
        fs::copy(data(f), dir.path().join(f)).unwrap();
    }
    let out = dir.path().join("paths");
    run_fresh(dir.path().join("paths.ron"), &out).success();
    // the shares of each decomposed run sum to 100 % per axis and of a_hv
    let (h, rows) = csv_rows(&out.join("paths.csv"));
    let mut sums: std::collections::BTreeMap<(String, String, String), f64> = Default::default();
    for r in &rows {
        assert_eq!(cell(&h, r, "variant"), "baseline", "only the baselines decompose");
        let key = (
            cell(&h, r, "form").to_string(),
            cell(&h, r, "hand").to_string(),
            cell(&h, r, "axis").to_string(),
        );
        *sums.entry(key).or_default() += cell(&h, r, "share").parse::<f64>().unwrap();
    }
    // one operator in `cons`, two in `float`, each with x, y, z and a_hv
    assert_eq!(sums.len(), (1 + 2) * 4, "{sums:?}");
    for (k, s) in &sums {
        assert!((s - 1.0).abs() < 1e-9, "{k:?}: shares sum to {s}");
    }
    let (hb, bands) = csv_rows(&out.join("path_bands.csv"));
    assert!(!bands.is_empty() && hb.iter().any(|c| c == "band_hz"));
    let md = read(&out.join("report.md"));
    assert!(md.contains("## Where the vibration comes from"), "{md}");
    assert!(md.contains("thrust-faces") && md.contains("axial blow's share"));
    // the ideal cut has no meaning with a floating anvil, the faces none without it
    assert!(
        md.contains("`cut` is not defined in `float`") && md.contains("path contribution"),
        "{md}"
    );
    assert!(md.contains("`faces` is not defined in `cons`") && md.contains("Mechanism(FloatingAnvil)"));
    // the carrier and the absorber are hardware in both forms, with their travel
    let (h, rows) = csv_rows(&out.join("runs.csv"));
    for r in &rows {
        let (form, variant) = (cell(&h, r, "form"), cell(&h, r, "variant"));
        let travel = |c: &str| cell(&h, r, c).parse::<f64>().ok();
        match variant {
            "carrier" => assert!(travel("isolator_travel_mm").is_some_and(|t| t > 0.0), "{form}"),
            "absorber" => assert!(travel("axial_absorber_travel_mm").is_some_and(|t| t > 0.0), "{form}"),
            _ => {}
        }
        assert_eq!(travel("anvil_travel_mm").is_some(), form == "float", "{form} {variant}");
        assert!(["true", "false", ""].contains(&cell(&h, r, "stroke_flag")));
    }
    assert!(rows
        .iter()
        .any(|r| cell(&h, r, "variant") == "faces" && cell(&h, r, "form") == "float"));
}

#[test]
fn simulate_splits_the_acceleration_into_its_paths() {
    let out = mitigate()
        .args([
            "simulate",
            "--preset",
            "fixed-anvil",
            "--mechanism",
            "floating-anvil",
            "--duration",
            "0.12",
            "--window",
            "0.1",
            "--paths",
            "--json",
        ])
        .assert()
        .success();
    let v = json_of(&out.get_output().stdout);
    let paths = v["paths"].as_array().expect("the paths in the JSON");
    assert_eq!(paths.len(), mitigate::model::transfer::NPATHS);
    for axis in ["x", "y", "z"] {
        let sum: f64 = paths.iter().map(|p| p["share"][axis].as_f64().unwrap()).sum();
        assert!((sum - 1.0).abs() < 1e-9, "{axis}: {sum}");
    }
}

#[test]
fn a_rerun_to_another_out_finds_the_default_cache_beside_the_study() {
    let dir = tempfile::tempdir().unwrap();
    let study = dir.path().join("studies").join("small.ron");
    fs::create_dir_all(study.parent().unwrap()).unwrap();
    fs::copy(data("small.ron"), &study).unwrap();
    let run = |out: &Path| {
        mitigate()
            .arg("run")
            .arg(&study)
            .arg("--out")
            .arg(out)
            .arg("--quiet")
            .assert()
            .success()
    };
    let first = run(&dir.path().join("a"));
    let (computed, cached) = computed_cached(&first);
    assert!(computed > 0 && cached == 0);
    let cache = dir.path().join("studies").join(".mitigate-cache");
    assert!(cache.is_dir(), "the cache beside the study");
    let stdout = String::from_utf8_lossy(&first.get_output().stdout).to_string();
    assert!(stdout.contains(&format!("cache: {}", cache.display())), "{stdout}");
    // another --out, elsewhere: every run from the cache
    let second = run(&dir.path().join("elsewhere").join("b"));
    assert_eq!(computed_cached(&second), (0, computed));
    assert!(!dir.path().join(".cache").exists() && !dir.path().join("elsewhere/.cache").exists());
}
