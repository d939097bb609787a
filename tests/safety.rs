//! The tool never destroys what it did not write, refuses what cannot
//! finish, and reads at a glance: `--out` safety, locking, sweep names,
//! size guard, thread clamp, record checks, diff, disk use, small defects
//! and the report's sign convention.

mod common;

use common::{mitigate, read, run_fresh as run, stderr_of, study, HEAD};
use serde_json::Value;
use std::fs;
use std::path::{Path, PathBuf};

fn stdout_of(a: &assert_cmd::assert::Assert) -> String {
    String::from_utf8_lossy(&a.get_output().stdout).to_string()
}

fn small(dir: &Path) -> PathBuf {
    study(
        dir,
        "s.ron",
        &format!("{HEAD} variants: [Variant(name: \"no-z\", transforms: [RemoveAxialImpact])])"),
    )
}

/// Names in `dir` starting with `prefix`.
fn entries(dir: &Path, prefix: &str) -> Vec<String> {
    let mut v: Vec<String> = fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().to_string())
        .filter(|n| n.starts_with(prefix))
        .collect();
    v.sort();
    v
}

// ------------------------------------------------------------- data loss

#[test]
fn a_foreign_directory_survives_out() {
    let d = tempfile::tempdir().unwrap();
    let s = small(d.path());
    let u = d.path().join("u");
    fs::create_dir_all(u.join("docs")).unwrap();
    fs::write(u.join("docs/thesis.txt"), "x").unwrap();
    for target in [u.clone(), u.join("docs"), d.path().to_path_buf()] {
        let a = run(&s, &target).code(2);
        let e = stderr_of(&a);
        assert!(
            e.contains("refusing") && e.contains(&target.display().to_string()),
            "{e}"
        );
        assert_eq!(read(&u.join("docs/thesis.txt")), "x");
    }
    assert!(s.exists());
    // a report directory with something else in it is refused too
    let rep = d.path().join("rep");
    run(&s, &rep).success();
    fs::write(rep.join("notes.txt"), "mine").unwrap();
    let a = run(&s, &rep).code(2);
    assert!(stderr_of(&a).contains("notes.txt"));
    assert_eq!(read(&rep.join("notes.txt")), "mine");
    // a folder of reports (with its cache) is not a report
    let reports = d.path().join("reports");
    run(&s, reports.join("one")).success();
    fs::create_dir_all(reports.join(".cache")).unwrap();
    run(&s, &reports).code(2);
    assert!(reports.join("one/report.md").exists() && reports.join(".cache").exists());
}

#[test]
fn a_file_at_out_is_refused_untouched() {
    let d = tempfile::tempdir().unwrap();
    let s = small(d.path());
    let f = d.path().join("report");
    fs::write(&f, "precious").unwrap();
    let a = run(&s, &f).code(2);
    assert!(stderr_of(&a).contains("is a file"), "{}", stderr_of(&a));
    assert_eq!(read(&f), "precious");
    assert!(entries(d.path(), ".report").is_empty());
}

#[test]
fn a_previous_report_is_replaced_and_an_empty_directory_accepted() {
    let d = tempfile::tempdir().unwrap();
    let s = small(d.path());
    let rep = d.path().join("rep");
    fs::create_dir(&rep).unwrap();
    run(&s, &rep).success();
    run(&s, &rep).success();
    let m: Value = serde_json::from_str(&read(&rep.join("manifest.json"))).unwrap();
    let files: Vec<&str> = m["files"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    for f in [
        "report.md",
        "report.html",
        "results.json",
        "spectra.parquet",
        "runs.csv",
        "ranking.csv",
    ] {
        assert!(files.contains(&f), "{f} not listed in {files:?}");
    }
    assert!(entries(d.path(), ".rep").is_empty(), "{:?}", entries(d.path(), ".rep"));
}

#[test]
fn concurrent_runs_into_one_target_all_finish_and_leave_nothing_behind() {
    let d = tempfile::tempdir().unwrap();
    let s = small(d.path());
    let rep = d.path().join("rep");
    let bin = assert_cmd::cargo::cargo_bin("mitigate");
    let children: Vec<_> = (0..4)
        .map(|_| {
            std::process::Command::new(&bin)
                .arg("run")
                .arg(&s)
                .arg("--out")
                .arg(&rep)
                .args(["--quiet", "--no-cache"])
                .stdout(std::process::Stdio::null())
                .stderr(std::process::Stdio::piped())
                .spawn()
                .unwrap()
        })
        .collect();
    for c in children {
        let o = c.wait_with_output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    assert!(rep.join("report.md").exists());
    assert!(entries(d.path(), ".rep").is_empty(), "{:?}", entries(d.path(), ".rep"));
}

#[test]
fn leftovers_of_a_killed_run_are_cleaned_and_foreign_ones_kept() {
    let d = tempfile::tempdir().unwrap();
    let s = small(d.path());
    let staged = d.path().join(".rep.tmp-424242");
    fs::create_dir(&staged).unwrap();
    fs::write(staged.join(".mitigate-staging"), "").unwrap();
    fs::write(staged.join("runs.csv"), "partial").unwrap();
    let foreign = d.path().join(".rep.tmp-7");
    fs::create_dir(&foreign).unwrap();
    fs::write(foreign.join("mine.txt"), "x").unwrap();
    run(&s, d.path().join("rep")).success();
    assert!(!staged.exists());
    assert!(foreign.join("mine.txt").exists());
}

// ------------------------------------------------------------ sweep names

#[test]
fn sweep_points_get_faithful_unique_names_and_duplicates_are_rejected() {
    let d = tempfile::tempdir().unwrap();
    let s = study(
        d.path(),
        "log.ron",
        &format!(
            "{HEAD} variants: [Variant(name: \"k\", transforms: [MotorTorqueControl(kp_wcg: 0, kp_dwcg: 0)], \
             sweep: Some(Log(path: \"control.kp_dwcg\", from: 1e-8, to: 1e-6, steps: 3)))])"
        ),
    );
    let out = d.path().join("log");
    run(&s, &out).success();
    let ranking = read(&out.join("ranking.csv"));
    for name in ["k[kp_dwcg=1e-8]", "k[kp_dwcg=1e-6]"] {
        assert!(ranking.contains(name), "{name} not in {ranking}");
    }
    let rows = ranking.lines().count() - 1;
    assert_eq!(rows, 4, "{ranking}");
    let dup = study(
        d.path(),
        "dup.ron",
        &format!(
            "{HEAD} variants: [Variant(name: \"z\", sweep: Some(Values(path: \"grip.z_hz\", values: [10, 10])))])"
        ),
    );
    let a = mitigate().arg("check").arg(&dup).assert().code(2);
    let e = stderr_of(&a);
    assert!(
        e.contains("twice") && e.contains("grip.z_hz = 10") && e.contains("dup.ron:"),
        "{e}"
    );
    // a sweep point's name colliding with another variant's name
    let clash = study(
        d.path(),
        "clash.ron",
        &format!(
            "{HEAD} variants: [Variant(name: \"z[z_hz=10]\"), Variant(name: \"z\", sweep: Some(Values(path: \"grip.z_hz\", values: [10])))])"
        ),
    );
    let a = mitigate().arg("check").arg(&clash).assert().code(2);
    assert!(stderr_of(&a).contains("both named"), "{}", stderr_of(&a));
}

#[test]
fn linear_sweeps_end_exactly_at_their_end_points() {
    let d = tempfile::tempdir().unwrap();
    let s = study(
        d.path(),
        "lin.ron",
        &format!(
            "{HEAD} variants: [Variant(name: \"t\", sweep: Some(Linear(path: \"mitigation.axial_transmission\", from: 0.1, to: 1, steps: 100)))])"
        ),
    );
    let a = mitigate().arg("check").arg(&s).assert().success();
    assert!(stdout_of(&a).contains("101 variants"), "{}", stdout_of(&a));
}

// ------------------------------------------------------- refuse the impossible

#[test]
fn the_size_guard_refuses_with_numbers_before_allocating() {
    let d = tempfile::tempdir().unwrap();
    let lhs = study(
        d.path(),
        "lhs.ron",
        &format!(
            "{HEAD} variants: [Variant(name: \"l\", sweep: Some(LatinHypercube(dims: [LhsDim(path: \"grip.z_hz\", low: 50, high: 150)], samples: 1000000000, seed: 1)))])"
        ),
    );
    let a = mitigate().arg("check").arg(&lhs).assert().code(2);
    let e = stderr_of(&a);
    assert!(e.contains("1000000001 runs") && e.contains("memory"), "{e}");
    // many runs: check states the estimate, run refuses without --yes
    let grid = study(
        d.path(),
        "grid.ron",
        &format!(
            "{HEAD} variants: [Variant(name: \"g\", sweep: Some(Grid([Linear(path: \"grip.z_hz\", from: 50, to: 150, steps: 300), Linear(path: \"grip.y_hz\", from: 20, to: 60, steps: 100)])))])"
        ),
    );
    let a = mitigate().arg("check").arg(&grid).assert().success();
    let o = stdout_of(&a);
    assert!(
        o.contains("30001 runs") && o.contains("--yes") && o.contains("memory"),
        "{o}"
    );
    let out = d.path().join("grid-out");
    let a = mitigate()
        .arg("run")
        .arg(&grid)
        .arg("--out")
        .arg(&out)
        .arg("--quiet")
        .assert()
        .code(2);
    let e = stderr_of(&a);
    assert!(
        e.contains("30001 runs") && e.contains("--yes") && e.contains("nothing was run"),
        "{e}"
    );
    assert!(!out.exists());
    // a run that would take forever
    let long = study(
        d.path(),
        "long.ron",
        "Study(title: \"t\", baseline: Baseline(preset: \"fixed-anvil\"), duration_s: 1e9, window_s: 1, hands: [Preset(\"sample-1\")])",
    );
    let a = mitigate().arg("check").arg(&long).assert().success();
    assert!(stdout_of(&a).contains("--yes"), "{}", stdout_of(&a));
    let a = mitigate()
        .arg("run")
        .arg(&long)
        .arg("--out")
        .arg(d.path().join("long-out"))
        .assert()
        .code(2);
    let e = stderr_of(&a);
    // 1e15 steps of one run, which cannot fill the lanes: 70 ns a step,
    // 2.2 years
    let p = mitigate::presets::preset("fixed-anvil").unwrap();
    let cpu_s = 1.0e15 * mitigate::study::expand::budget::scalar_ns_per_step(&p) * 1e-9;
    let said = if cpu_s >= 2.0 * 365.0 * 86400.0 {
        format!("{:.1} years", cpu_s / (365.25 * 86400.0))
    } else {
        format!("{:.0} days", cpu_s / 86400.0)
    };
    assert!(
        e.contains("1.00e15 Euler steps") && e.contains(&said),
        "{e} (expected {said})"
    );
}

#[test]
fn threads_beyond_the_machine_are_clamped_and_said() {
    let d = tempfile::tempdir().unwrap();
    let s = small(d.path());
    let a = mitigate()
        .arg("run")
        .arg(&s)
        .arg("--out")
        .arg(d.path().join("r"))
        .args(["--quiet", "--no-cache", "--threads", "10000"])
        .assert()
        .success();
    assert!(stderr_of(&a).contains("using"), "{}", stderr_of(&a));
}

fn record(dir: &Path, name: &str, fs_hz: f64, n: usize, f: impl Fn(f64) -> f64) -> PathBuf {
    let mut text = String::from("t,accel_x,accel_y,accel_z\n");
    for i in 0..n {
        let t = i as f64 / fs_hz;
        let v = f(t);
        text.push_str(&format!("{t},{v},{v},{v}\n"));
    }
    study(dir, name, &text)
}

#[test]
fn analyze_refuses_records_below_the_wh_band_and_overflowing_values() {
    let d = tempfile::tempdir().unwrap();
    let slow = record(d.path(), "slow.csv", 100.0, 1000, |t| {
        (2.0 * std::f64::consts::PI * t).sin()
    });
    let a = mitigate()
        .arg("analyze")
        .arg(&slow)
        .args(["--window", "5"])
        .assert()
        .code(2);
    let e = stderr_of(&a);
    assert!(e.contains("2806") && e.contains("sample rate"), "{e}");
    let huge = record(d.path(), "huge.csv", 5000.0, 10_000, |_| 1e300);
    let a = mitigate()
        .arg("analyze")
        .arg(&huge)
        .args(["--window", "1"])
        .assert()
        .code(2);
    assert!(stderr_of(&a).contains("overflow"), "{}", stderr_of(&a));
    let a = mitigate()
        .arg("analyze")
        .arg(&huge)
        .args(["--window", "0"])
        .assert()
        .code(2);
    assert!(stderr_of(&a).contains("positive window"), "{}", stderr_of(&a));
    // a still record: infinite time to the action value, spelt out
    let still = record(d.path(), "still.csv", 5000.0, 10_000, |_| 0.0);
    let a = mitigate()
        .arg("analyze")
        .arg(&still)
        .args(["--window", "1", "--json"])
        .assert()
        .success();
    let v: Value = serde_json::from_slice(&a.get_output().stdout).unwrap();
    assert_eq!(v["exposure"]["time_to_eav_h"], "inf");
}

#[test]
fn a_closed_pipe_ends_quietly() {
    let bin = assert_cmd::cargo::cargo_bin("mitigate");
    let o = std::process::Command::new("sh")
        .arg("-c")
        .arg(format!("'{}' presets --paths | head -n 1", bin.display()))
        .output()
        .unwrap();
    assert!(o.status.success());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(!e.contains("panicked") && e.trim().is_empty(), "{e}");
}

// ---------------------------------------------------------------- diff, disk

#[test]
fn diff_names_every_number_that_moved() {
    let d = tempfile::tempdir().unwrap();
    let s = small(d.path());
    let a = d.path().join("a");
    run(&s, &a).success();
    let r: Value = serde_json::from_str(&read(&a.join("results.json"))).unwrap();
    assert!(
        r["runs"][0].get("spectra").is_none(),
        "spectra belong in spectra.parquet"
    );
    assert!(a.join("spectra.parquet").exists());
    let s2 = study(
        d.path(),
        "s2.ron",
        &read(&s).replace(
            "baseline: Baseline(preset: \"fixed-anvil\")",
            "baseline: Baseline(preset: \"fixed-anvil\", overrides: [Set(path: \"motor.speed_rpm\", value: 12000)])",
        ),
    );
    let b = d.path().join("b");
    run(&s2, &b).success();
    let o = mitigate().arg("diff").arg(&b).arg(&a).arg("--json").assert().code(1);
    let v: Value = serde_json::from_slice(&o.get_output().stdout).unwrap();
    let changes = v["changes"].as_array().unwrap();
    let find = |m: &str| changes.iter().find(|c| c["metric"] == m);
    let p = find("params.motor.speed_rpm").expect("the parameter change is named");
    assert_eq!(p["new"], 12000.0);
    assert!(find("metrics.wh_rms.z").is_some(), "{changes:?}");
    assert!(
        changes
            .iter()
            .any(|c| c["metric"].as_str().unwrap().starts_with("spectra.")),
        "{changes:?}"
    );
    assert!(find("report.study_hash").is_none() && find("study_hash").is_some());
    mitigate().arg("diff").arg(&a).arg(&a).assert().success();
}

// ---------------------------------------------------------- small defects

#[test]
fn small_defects_are_fixed() {
    let d = tempfile::tempdir().unwrap();
    // an empty name is located at its own variant
    let s = study(
        d.path(),
        "empty.ron",
        &format!("{HEAD} variants: [Variant(name: \"a\"),\n\n Variant(name: \"\")])"),
    );
    let a = mitigate().arg("check").arg(&s).assert().code(2);
    assert!(stderr_of(&a).contains("empty.ron:4:"), "{}", stderr_of(&a));
    // a bad dt in a baseline Set is located at the Set
    let s = study(
        d.path(),
        "dt.ron",
        "Study(title: \"t\",\n baseline: Baseline(preset: \"fixed-anvil\",\n overrides: [Set(path: \"integration.dt_s\", value: 0.001)]),\n duration_s: 0.5, window_s: 0.2)",
    );
    let a = mitigate().arg("check").arg(&s).assert().code(2);
    assert!(stderr_of(&a).contains("dt.ron:3:"), "{}", stderr_of(&a));
    // deep nesting: our own advice
    let deep = format!(
        "{HEAD} variants: [Variant(name: \"a\", sweep: Some({}Values(path: \"grip.z_hz\", values: [1]){})))])",
        "Grid([".repeat(200),
        "])".repeat(200)
    );
    let s = study(d.path(), "deep.ron", &deep);
    let a = mitigate().arg("check").arg(&s).assert().code(2);
    let e = stderr_of(&a);
    assert!(e.contains("flatten") && !e.contains("serde_stacker"), "{e}");
    // rerun names --out, quoted
    let s = small(d.path());
    let out = d.path().join("my reports/a b");
    run(&s, &out).success();
    let md = read(&out.join("report.md"));
    assert!(md.contains(&format!("--out '{}'", out.display())), "{md}");
    // a purpose beyond its limit is refused, naming the field and the limit
    let s = study(
        d.path(),
        "long.ron",
        &format!("Study(title: \"t\", purpose: \"{}\", baseline: Baseline(preset: \"fixed-anvil\"), duration_s: 0.02, window_s: 0.01, hands: [Preset(\"sample-1\")])", "x".repeat(50_000)),
    );
    let out = d.path().join("long");
    let e = stderr_of(&run(&s, &out).code(2));
    assert!(e.contains("`Study.purpose`") && e.contains("at most 4000"), "{e}");
    assert!(!out.exists());
    // a study file beyond 1 MiB is refused
    let s = study(d.path(), "big.ron", &format!("// {}\n{HEAD})", "x".repeat(2 << 20)));
    mitigate().arg("check").arg(&s).assert().code(2);
}

// ------------------------------------------------------------- at a glance

#[test]
fn the_report_reads_at_a_glance() {
    let d = tempfile::tempdir().unwrap();
    let s = study(
        d.path(),
        "g.ron",
        &format!(
            "{HEAD} variants: [Variant(name: \"no-z\", transforms: [RemoveAxialImpact]), Variant(name: \"iso\", transforms: [Mechanism(Consistent)], sweep: Some(Values(path: \"mitigation.isolator_hz\", values: [120])))])"
        ),
    );
    let out = d.path().join("g");
    let a = mitigate()
        .arg("run")
        .arg(&s)
        .arg("--out")
        .arg(&out)
        .arg("--no-cache")
        .assert()
        .success();
    let cli = stdout_of(&a);
    assert!(
        cli.contains("a_hv change ± error vs reference") && cli.contains("×"),
        "{cli}"
    );
    let md = read(&out.join("report.md"));
    assert!(
        md.contains("## Headline") && md.contains("exposure action value"),
        "{md}"
    );
    assert!(md.contains("## Per hand"), "{md}");
    assert!(md.contains("| tightening check |"), "{md}");
    assert!(md.contains("iso[isolator_hz=120]"), "{md}");
    for f in ["bands.png", "bands.svg", "spectra_x.png", "reductions.svg"] {
        assert!(out.join(f).exists(), "{f}");
    }
    let svg = read(&out.join("reductions.svg"));
    assert!(svg.contains("iso[isolator_hz=120]"), "the full name is drawn");
    let ranking = read(&out.join("ranking.csv"));
    let header = ranking.lines().next().unwrap();
    assert!(
        header.contains("tightening_criterion") && header.contains("a_hv_ratio"),
        "{header}"
    );
    // every change reads with its sign and ratio
    let row = md
        .lines()
        .find(|l| l.contains("| no-z |") && l.matches('|').count() > 10)
        .expect("a ranking row");
    assert!(row.matches('×').count() >= 4, "{row}");
}

// ------------------------------------------------ damaged reports, merge

/// Every file of a flat directory with its bytes.
fn snapshot(dir: &Path) -> std::collections::BTreeMap<String, Vec<u8>> {
    fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let e = e.unwrap();
            (e.file_name().to_string_lossy().to_string(), fs::read(e.path()).unwrap())
        })
        .collect()
}

fn copy_report(from: &Path, to: &Path) {
    fs::create_dir(to).unwrap();
    for (name, bytes) in snapshot(from) {
        fs::write(to.join(name), bytes).unwrap();
    }
}

/// Records the digests of a report's files anew (the files it still has).
fn reseal(dir: &Path) {
    use sha2::{Digest, Sha256};
    let p = dir.join("manifest.json");
    let mut m: Value = serde_json::from_str(&read(&p)).unwrap();
    let mut digests = serde_json::Map::new();
    for f in m["files"].as_array().unwrap().iter().map(|f| f.as_str().unwrap()) {
        if let Ok(bytes) = fs::read(dir.join(f)) {
            let hex: String = Sha256::digest(bytes).iter().map(|b| format!("{b:02x}")).collect();
            digests.insert(f.to_string(), hex.into());
        }
    }
    m["digests"] = digests.into();
    fs::write(&p, serde_json::to_string_pretty(&m).unwrap()).unwrap();
}

fn truncate(path: &Path, keep: impl Fn(usize) -> usize) {
    let bytes = fs::read(path).unwrap();
    fs::write(path, &bytes[..keep(bytes.len())]).unwrap();
}

#[test]
fn diff_refuses_a_damaged_report_naming_the_file() {
    let d = tempfile::tempdir().unwrap();
    let s = small(d.path());
    let good = d.path().join("good");
    run(&s, &good).success();
    type Damage = fn(&Path);
    let damages: [(&str, &str, Damage); 7] = [
        ("runs.parquet", "Parquet", |r| {
            truncate(&r.join("runs.parquet"), |n| n / 2)
        }),
        ("runs.csv", "damaged", |r| truncate(&r.join("runs.csv"), |n| n / 2)),
        // the last row cut inside its hash
        ("runs.csv", "row 2 has run 1 with hash", |r| {
            truncate(&r.join("runs.csv"), |n| n - 10)
        }),
        ("manifest.json", "lists 1 runs", |r| {
            let p = r.join("manifest.json");
            let mut m: Value = serde_json::from_str(&read(&p)).unwrap();
            m["runs"].as_array_mut().unwrap().truncate(1);
            fs::write(&p, serde_json::to_string_pretty(&m).unwrap()).unwrap();
        }),
        ("spectra.parquet", "missing", |r| {
            fs::remove_file(r.join("spectra.parquet")).unwrap()
        }),
        ("spectra.parquet", "Parquet", |r| {
            fs::write(r.join("spectra.parquet"), "").unwrap()
        }),
        ("spectra.parquet", "Parquet", |r| {
            truncate(&r.join("spectra.parquet"), |n| n / 2)
        }),
    ];
    for (k, (file, what, damage)) in damages.iter().enumerate() {
        // as damaged (its digest in the manifest tells), and with the
        // digests recorded anew after the damage (its structure tells)
        for resealed in [false, true] {
            let broken = d.path().join(format!("broken-{k}-{resealed}"));
            copy_report(&good, &broken);
            damage(&broken);
            let what = if resealed || *file == "manifest.json" || *what == "missing" {
                if resealed {
                    reseal(&broken);
                }
                *what
            } else {
                "is not the file the report wrote"
            };
            for (new, old) in [(&broken, &good), (&good, &broken)] {
                let a = mitigate().arg("diff").arg(new).arg(old).assert().code(2);
                let e = stderr_of(&a);
                let named = broken.join(file).display().to_string();
                assert!(
                    e.contains(&named) && e.contains(what) && e.contains("damaged"),
                    "{file} ({what}, resealed {resealed}): {e}"
                );
                assert!(stdout_of(&a).is_empty(), "{}", stdout_of(&a));
            }
        }
    }
    mitigate().arg("diff").arg(&good).arg(&good).assert().success();
}

/// `mitigate run STUDY --out OUT --shard I/N` of the small study.
fn shard(study: &Path, out: &Path, i: usize, n: usize) {
    mitigate()
        .arg("run")
        .arg(study)
        .arg("--out")
        .arg(out)
        .args(["--quiet", "--no-cache", "--shard", &format!("{i}/{n}")])
        .assert()
        .success();
}

fn merge_into(partials: &[&Path], out: &Path, extra: &[&str]) -> assert_cmd::assert::Assert {
    let mut cmd = mitigate();
    cmd.arg("merge");
    for p in partials {
        cmd.arg(p);
    }
    cmd.arg("--out").arg(out).args(extra).assert()
}

#[test]
fn merge_refuses_a_shard_given_twice_and_shards_of_two_studies() {
    let d = tempfile::tempdir().unwrap();
    let s = small(d.path());
    let (p1, p2) = (d.path().join("p1"), d.path().join("p2"));
    shard(&s, &p1, 1, 2);
    shard(&s, &p2, 2, 2);
    let out = d.path().join("m");
    let a = merge_into(&[&p1, &p2, &p1], &out, &[]).code(2);
    let e = stderr_of(&a);
    assert!(
        e.contains("run 0 is in both") && e.contains(&p1.display().to_string()) && e.contains("each shard once"),
        "{e}"
    );
    assert!(!out.exists());
    // a shard of another study
    let other = study(d.path(), "other.ron", &read(&s).replace("no-z", "cut-z"));
    let q2 = d.path().join("q2");
    shard(&other, &q2, 2, 2);
    let a = merge_into(&[&p1, &q2], &out, &[]).code(2);
    let e = stderr_of(&a);
    let hash = |p: &Path| {
        let m: Value = serde_json::from_str(&read(&p.join("manifest.json"))).unwrap();
        m["study_hash"].as_str().unwrap().to_string()
    };
    for needle in [
        s.display().to_string(),
        other.display().to_string(),
        hash(&p1),
        hash(&q2),
    ] {
        assert!(e.contains(&needle), "{needle} not in {e}");
    }
    assert!(!out.exists());
    // the right shards: the counts add up
    let a = merge_into(&[&p1, &p2], &out, &[]).success();
    assert!(
        stdout_of(&a).contains("2 runs (2 computed, 0 from cache, 0 failed)"),
        "{}",
        stdout_of(&a)
    );
}

#[test]
fn merge_never_replaces_an_input_and_replaces_a_partial_only_with_force() {
    let d = tempfile::tempdir().unwrap();
    let s = small(d.path());
    let (p1, p2) = (d.path().join("p1"), d.path().join("p2"));
    shard(&s, &p1, 1, 2);
    shard(&s, &p2, 2, 2);
    let before = snapshot(&p1);
    for extra in [&[][..], &["--force"][..]] {
        for out in [p1.clone(), p1.join("inside"), d.path().join("p1/../p1")] {
            let a = merge_into(&[&p1, &p2], &out, extra).code(2);
            let e = stderr_of(&a);
            assert!(
                e.contains("never replaced") && e.contains(&p1.display().to_string()),
                "{e}"
            );
            assert_eq!(snapshot(&p1), before, "{extra:?} {}", out.display());
        }
    }
    // a partial report that is not an input: only with --force
    let other_partial = d.path().join("q");
    shard(&s, &other_partial, 1, 2);
    let kept = snapshot(&other_partial);
    let a = merge_into(&[&p1, &p2], &other_partial, &[]).code(2);
    let e = stderr_of(&a);
    assert!(e.contains("partial report (shard 1/2)") && e.contains("--force"), "{e}");
    assert_eq!(snapshot(&other_partial), kept);
    merge_into(&[&p1, &p2], &other_partial, &["--force"]).success();
    assert!(other_partial.join("ranking.csv").exists());
    // a full report of the study is replaced by the merged one, as a rerun would
    let full = d.path().join("full");
    run(&s, &full).success();
    let unsharded = read(&full.join("runs.csv"));
    merge_into(&[&p1, &p2], &full, &[]).success();
    assert_eq!(read(&full.join("runs.csv")), unsharded);
    assert_eq!(snapshot(&p1), before);
    // a damaged partial is refused naming its file
    truncate(&p2.join("spectra.parquet"), |_| 0);
    let a = merge_into(&[&p1, &p2], &d.path().join("m"), &[]).code(2);
    assert!(
        stderr_of(&a).contains(&p2.join("spectra.parquet").display().to_string()),
        "{}",
        stderr_of(&a)
    );
}
