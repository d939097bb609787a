//! What the tool may replace, and how it says no: a manifest that lists a
//! foreign file, `--out` spelled through `..` or `.`, a user's file named
//! like the lock, over-long names, existing trajectory files, bad
//! command-line values, streamed records, and the CLI summary's reference.

mod common;

use common::{mitigate, read, run_fresh as run, stderr_of, study, HEAD};
use std::fs;
use std::path::{Path, PathBuf};

fn tiny(dir: &Path) -> PathBuf {
    study(
        dir,
        "tiny.ron",
        &format!("{HEAD} variants: [Variant(name: \"no-z\", transforms: [RemoveAxialImpact])])"),
    )
}

/// Every name in `dir`, sorted.
fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().to_string())
        .collect();
    v.sort();
    v
}

#[test]
fn a_manifest_listing_a_foreign_file_does_not_get_it_deleted() {
    let d = tempfile::tempdir().unwrap();
    let s = tiny(d.path());
    let m1 = d.path().join("m1");
    run(&s, &m1).success();
    fs::write(m1.join("thesis.txt"), "notes").unwrap();
    let mpath = m1.join("manifest.json");
    let mut manifest: serde_json::Value = serde_json::from_str(&read(&mpath)).unwrap();
    manifest["files"].as_array_mut().unwrap().push("thesis.txt".into());
    fs::write(&mpath, serde_json::to_string_pretty(&manifest).unwrap()).unwrap();
    let a = run(&s, &m1).code(2);
    let err = stderr_of(&a);
    assert!(err.contains("thesis.txt") && err.contains("does not write"), "{err}");
    assert_eq!(read(&m1.join("thesis.txt")), "notes");
    // a manifest naming a path outside the report is refused the same way
    manifest["files"] = serde_json::json!(["../outside.txt"]);
    fs::write(&mpath, serde_json::to_string_pretty(&manifest).unwrap()).unwrap();
    fs::remove_file(m1.join("thesis.txt")).unwrap();
    fs::write(d.path().join("outside.txt"), "keep").unwrap();
    run(&s, &m1).code(2);
    assert_eq!(read(&d.path().join("outside.txt")), "keep");
}

#[test]
fn out_through_dot_dot_or_dot_is_the_same_target() {
    let d = tempfile::tempdir().unwrap();
    let s = tiny(d.path());
    let x = d.path().join("x");
    run(&s, &x).success();
    let before = read(&x.join("runs.csv"));
    // ./x/../x: the report is replaced in place, nothing left beside it
    let via = d.path().join("x").join("..").join("x");
    let a = run(&s, &via);
    let a = a.success();
    assert!(stderr_of(&a).is_empty() || !stderr_of(&a).contains("error"));
    assert_eq!(read(&x.join("runs.csv")), before);
    assert_eq!(names(d.path()), vec!["tiny.ron".to_string(), "x".into()]);
    // an empty directory given as `e/.`
    let e = d.path().join("e");
    fs::create_dir(&e).unwrap();
    run(&s, e.join(".")).success();
    assert!(e.join("report.md").is_file());
    assert_eq!(names(d.path()), vec!["e".to_string(), "tiny.ron".into(), "x".into()]);
}

#[test]
fn a_users_file_named_like_the_lock_survives() {
    let d = tempfile::tempdir().unwrap();
    let s = tiny(d.path());
    let lock = d.path().join(".rep.lock");
    fs::write(&lock, "my notes").unwrap();
    let a = run(&s, d.path().join("rep")).code(2);
    assert!(stderr_of(&a).contains(".rep.lock"), "{}", stderr_of(&a));
    assert_eq!(read(&lock), "my notes");
    assert!(!d.path().join("rep").exists());
    // an empty file of that name is the user's too
    fs::write(&lock, "").unwrap();
    run(&s, d.path().join("rep")).code(2);
    assert!(lock.is_file());
    // mitigate's own lock is removed when the run ends
    fs::remove_file(&lock).unwrap();
    run(&s, d.path().join("rep")).success();
    assert!(!lock.exists());
}

#[test]
fn an_over_long_out_name_is_refused_before_any_run() {
    let d = tempfile::tempdir().unwrap();
    let s = tiny(d.path());
    let long = d.path().join("r".repeat(250));
    let a = run(&s, &long).code(2);
    let err = stderr_of(&a);
    assert!(err.contains("250 bytes") && err.contains("at most"), "{err}");
    assert_eq!(names(d.path()), vec!["tiny.ron".to_string()]);
}

#[test]
fn a_killed_swap_gets_the_previous_report_back() {
    let d = tempfile::tempdir().unwrap();
    let s = tiny(d.path());
    let rep = d.path().join("rep");
    run(&s, &rep).success();
    // what a run killed between its two renames leaves: the report swapped out
    fs::rename(&rep, d.path().join(".rep.old-4242")).unwrap();
    let bad = study(d.path(), "bad.ron", "Study(title: ");
    // a failing run of the target does not lose it: the next claim puts it back
    mitigate().arg("run").arg(&bad).arg("--out").arg(&rep).assert().code(2);
    assert!(d.path().join(".rep.old-4242").is_dir(), "bad input touches nothing");
    let a = run(&s, &rep).success();
    assert!(stderr_of(&a).contains("it is back"), "{}", stderr_of(&a));
    assert!(rep.join("report.md").is_file());
    assert!(!d.path().join(".rep.old-4242").exists());
}

#[test]
fn an_existing_trajectory_file_is_replaced_only_when_it_is_ours() {
    let d = tempfile::tempdir().unwrap();
    let sim = |path: &Path, force: bool| {
        let mut c = mitigate();
        c.args([
            "simulate",
            "--preset",
            "fixed-anvil",
            "--duration",
            "0.002",
            "--every",
            "100",
        ])
        .arg("--trajectory")
        .arg(path);
        if force {
            c.arg("--force");
        }
        c.assert()
    };
    let mine = d.path().join("notes.csv");
    fs::write(&mine, "a,b\n1,2\n").unwrap();
    let a = sim(&mine, false).code(2);
    assert!(
        stderr_of(&a).contains("not a trajectory written by mitigate"),
        "{}",
        stderr_of(&a)
    );
    assert_eq!(read(&mine), "a,b\n1,2\n");
    // our own trajectory is replaced, and so is the user's file with --force
    let traj = d.path().join("t.csv");
    sim(&traj, false).success();
    let first = read(&traj);
    assert!(first.starts_with("t,accel_x,accel_y,accel_z"));
    sim(&traj, false).success();
    assert_eq!(read(&traj), first);
    sim(&mine, true).success();
    assert!(read(&mine).starts_with("t,accel_x"));
    // Parquet the same way; a directory is never replaced
    let pq = d.path().join("t.parquet");
    sim(&pq, false).success();
    sim(&pq, false).success();
    let dir = d.path().join("dir.csv");
    fs::create_dir(&dir).unwrap();
    sim(&dir, true).code(2);
    // no temporaries are left behind
    assert!(
        names(d.path()).iter().all(|n| !n.starts_with('.')),
        "{:?}",
        names(d.path())
    );
}

#[test]
fn bad_option_values_name_the_option_without_a_file_prefix() {
    let d = tempfile::tempdir().unwrap();
    let s = tiny(d.path());
    for (args, expect) in [
        (vec!["--threads", "0"], "--threads 0: give at least one thread"),
        (vec!["--shard", "4/3"], "--shard 4/3: give I/N"),
        (vec!["--shard", "x/3"], "--shard x/3: shard index `x` is not a number"),
    ] {
        let a = mitigate()
            .arg("run")
            .arg(&s)
            .arg("--out")
            .arg(d.path().join("o"))
            .args(&args)
            .assert()
            .code(2);
        let err = stderr_of(&a);
        assert!(err.contains(expect), "{args:?}: {err}");
        assert!(!err.contains(":1:1:"), "{args:?}: {err}");
    }
}

fn parquet_record(path: &Path, t: polars::prelude::Column, accel: Vec<polars::prelude::Column>) {
    use polars::prelude::*;
    let mut cols = vec![t];
    cols.extend(accel);
    let height = cols[0].len();
    let mut df = DataFrame::new(height, cols).unwrap();
    ParquetWriter::new(fs::File::create(path).unwrap())
        .finish(&mut df)
        .unwrap();
}

#[test]
fn parquet_records_with_text_or_list_columns_are_refused_clearly() {
    use polars::prelude::*;
    let d = tempfile::tempdir().unwrap();
    let n = 20_000usize;
    let t: Vec<f64> = (0..n).map(|k| k as f64 / 10_000.0).collect();
    let zeros = || vec![0.0f64; n];
    let text = d.path().join("text.parquet");
    parquet_record(
        &text,
        Column::new("t".into(), t.clone()),
        vec![
            Column::new("accel_x".into(), zeros()),
            Column::new("accel_y".into(), (0..n).map(|_| "0.0").collect::<Vec<_>>()),
            Column::new("accel_z".into(), zeros()),
        ],
    );
    let a = mitigate()
        .arg("analyze")
        .arg(&text)
        .args(["--window", "1"])
        .assert()
        .code(2);
    let err = stderr_of(&a);
    assert!(err.contains("`accel_y`") && err.contains("one number per row"), "{err}");
    let list = d.path().join("list.parquet");
    let lists: Vec<Series> = (0..n).map(|_| Series::new("".into(), [0.0f64, 1.0])).collect();
    parquet_record(
        &list,
        Column::new("t".into(), t.clone()),
        vec![
            Column::new("accel_x".into(), lists),
            Column::new("accel_y".into(), zeros()),
            Column::new("accel_z".into(), zeros()),
        ],
    );
    let a = mitigate()
        .arg("analyze")
        .arg(&list)
        .args(["--window", "1"])
        .assert()
        .code(2);
    let err = stderr_of(&a);
    assert!(err.contains("`accel_x`") && err.contains("list"), "{err}");
    // integer accelerations are numbers: accepted
    let ints = d.path().join("ints.parquet");
    parquet_record(
        &ints,
        Column::new("t".into(), t),
        vec![
            Column::new("accel_x".into(), (0..n as i64).map(|k| k % 7).collect::<Vec<_>>()),
            Column::new("accel_y".into(), zeros()),
            Column::new("accel_z".into(), zeros()),
        ],
    );
    mitigate()
        .arg("analyze")
        .arg(&ints)
        .args(["--window", "1"])
        .assert()
        .success();
}

#[test]
fn the_summary_names_each_variants_reference() {
    let d = tempfile::tempdir().unwrap();
    let s = study(
        d.path(),
        "refs.ron",
        &format!(
            "{HEAD} variants: [Variant(name: \"consistent\", transforms: [Mechanism(Consistent)]), \
             Variant(name: \"iso|40\", reference: Some(\"consistent\"), transforms: [Mechanism(Consistent), AxialIsolator(hz: 40, zeta: 0.2)])])"
        ),
    );
    let out = d.path().join("r");
    let a = mitigate()
        .arg("run")
        .arg(&s)
        .arg("--out")
        .arg(&out)
        .arg("--no-cache")
        .assert()
        .success();
    let stdout = String::from_utf8_lossy(&a.get_output().stdout).to_string();
    assert!(stdout.contains("a_hv change ± error vs reference"), "{stdout}");
    assert!(stdout.contains("vs consistent"), "{stdout}");
    assert!(stdout.contains("vs baseline"), "{stdout}");
    // a `|` in a name does not break the Markdown tables: every row of a
    // table has as many cell separators as its header
    let md = read(&out.join("report.md"));
    assert!(md.contains("iso\\|40"), "{md}");
    let seps = |l: &str| l.replace("\\|", "").matches('|').count();
    let mut header: Option<usize> = None;
    for line in md.lines() {
        if !line.starts_with('|') {
            header = None;
            continue;
        }
        match header {
            None => header = Some(seps(line)),
            Some(h) => assert_eq!(seps(line), h, "{line}"),
        }
    }
}

/// Puts a calibrated-hands file into the report `rep` (listed in its
/// manifest, as a calibration writes it) and a study in `dir` that reads its
/// hands from it; returns the file's text and the study.
fn hands_in_report(dir: &Path, rep: &Path) -> (&'static str, PathBuf) {
    let hands = "[Person(name: \"h\", grip_force_n: 80.0, push_force_n: 50.0, subject_factor: 1.0)]";
    fs::write(rep.join("calibrated-hands.ron"), hands).unwrap();
    let mpath = rep.join("manifest.json");
    let mut manifest: serde_json::Value = serde_json::from_str(&read(&mpath)).unwrap();
    manifest["files"]
        .as_array_mut()
        .unwrap()
        .push("calibrated-hands.ron".into());
    fs::write(&mpath, serde_json::to_string_pretty(&manifest).unwrap()).unwrap();
    let uses = study(
        dir,
        "uses.ron",
        "Study(title: \"t\", baseline: Baseline(preset: \"fixed-anvil\"), duration_s: 0.02, window_s: 0.01, hands: [File(\"rep/calibrated-hands.ron\")])",
    );
    (hands, uses)
}

#[test]
fn a_target_holding_an_input_of_the_study_or_its_cache_is_refused_before_any_run() {
    let d = tempfile::tempdir().unwrap();
    let rep = d.path().join("rep");
    let s = tiny(d.path());
    run(&s, &rep).success();
    // a hands file the next study reads from inside that report
    let (hands, uses) = hands_in_report(d.path(), &rep);
    let a = run(&uses, &rep).code(2);
    assert!(stderr_of(&a).contains("an input of the study"), "{}", stderr_of(&a));
    assert_eq!(read(&rep.join("calibrated-hands.ron")), hands);
    // the cache inside the target, or a file as the cache
    let cached = |out: &Path, cache: &Path| {
        mitigate()
            .arg("run")
            .arg(&s)
            .arg("--out")
            .arg(out)
            .arg("--cache")
            .arg(cache)
            .arg("--quiet")
            .assert()
    };
    let cx = d.path().join("cx");
    let a = cached(&cx, &cx.join("inner")).code(2);
    assert!(stderr_of(&a).contains("the run cache"), "{}", stderr_of(&a));
    assert!(!cx.exists());
    let cfile = d.path().join("cfile");
    fs::write(&cfile, "x").unwrap();
    let a = cached(&d.path().join("cy"), &cfile).code(2);
    assert!(stderr_of(&a).contains("not a directory"), "{}", stderr_of(&a));
    assert!(!d.path().join("cy").exists());
}

#[test]
fn a_failed_simulation_keeps_the_earlier_trajectory_and_foreign_columns_are_the_users() {
    let d = tempfile::tempdir().unwrap();
    let traj = d.path().join("good.csv");
    let sim = |extra: &[&str]| {
        mitigate()
            .args([
                "simulate",
                "--preset",
                "fixed-anvil",
                "--duration",
                "0.01",
                "--window",
                "0.005",
            ])
            .arg("--trajectory")
            .arg(&traj)
            .args(extra)
            .assert()
    };
    sim(&[]).success();
    let good = read(&traj);
    sim(&["--set", "control.kp_wcg=1e300"]).code(5);
    assert_eq!(read(&traj), good, "a diverged run must not replace the trajectory");
    // mitigate's columns plus one of the user's: not ours
    let mut lines = good.lines();
    let annotated = format!("{},my_notes\n{},keep\n", lines.next().unwrap(), lines.next().unwrap());
    fs::write(&traj, &annotated).unwrap();
    sim(&[]).code(2);
    assert_eq!(read(&traj), annotated);
    assert!(
        names(d.path()).iter().all(|n| !n.starts_with('.')),
        "{:?}",
        names(d.path())
    );
    // a killed run's temporary is removed by the next run of that file
    let stale = d.path().join(".good.csv.tmp-999999999");
    fs::write(&stale, good.lines().next().unwrap()).unwrap();
    sim(&["--force"]).success();
    assert!(!stale.exists());
}

#[test]
fn a_study_beyond_the_limits_is_refused_from_its_counts() {
    let d = tempfile::tempdir().unwrap();
    let s = study(
        d.path(),
        "big.ron",
        &format!(
            "{HEAD} variants: [Variant(name: \"lhs\", sweep: Some(LatinHypercube(dims: [LhsDim(path: \"grip.z_hz\", low: 30, high: 200)], samples: 1000000, seed: 1)))])"
        ),
    );
    let t0 = std::time::Instant::now();
    let a = run(&s, d.path().join("o")).code(2);
    assert!(stderr_of(&a).contains("--yes"), "{}", stderr_of(&a));
    // counted, not expanded (expanding a million runs takes tens of seconds)
    assert!(t0.elapsed().as_secs_f64() < 10.0, "{:?}", t0.elapsed());
}

#[test]
fn variant_names_stay_on_one_line_and_inside_their_cell() {
    let d = tempfile::tempdir().unwrap();
    let bad = study(
        d.path(),
        "nl.ron",
        &format!("{HEAD} variants: [Variant(name: \"a\\nb\", transforms: [RemoveAxialImpact])])"),
    );
    let a = mitigate().arg("check").arg(&bad).assert().code(2);
    assert!(stderr_of(&a).contains("control character"), "{}", stderr_of(&a));
    let s = study(
        d.path(),
        "bs.ron",
        &format!("{HEAD} variants: [Variant(name: \"x\\\\|<b>y\", transforms: [RemoveAxialImpact])])"),
    );
    let out = d.path().join("r");
    run(&s, &out).success();
    let md = read(&out.join("report.md"));
    assert!(md.contains("x\\\\\\|&lt;b>y"), "{md}");
    assert!(!md.contains("<b>"), "{md}");
}

#[test]
fn damping_ratios_beyond_any_element_are_refused_where_they_are_read() {
    let d = tempfile::tempdir().unwrap();
    for (body, field) in [
        (
            format!("{HEAD} variants: [Variant(name: \"r\", transforms: [RollAbsorber(inertia_kgm2: 0.003, hz: 50, zeta: 1e308)])])"),
            "RollAbsorber.zeta",
        ),
        (
            "Study(title: \"t\", baseline: Baseline(preset: \"fixed-anvil\"), duration_s: 0.02, window_s: 0.01, hands: [Custom(HandModel(name: \"op\", x_hz: 9, y_hz: 30, z_hz: 60, damping_ratio: Some(1e5)))])".to_string(),
            "op.damping_ratio",
        ),
    ] {
        let s = study(d.path(), "z.ron", &body);
        let a = mitigate().arg("check").arg(&s).assert().code(2);
        assert!(stderr_of(&a).contains(field), "{}", stderr_of(&a));
    }
}

#[test]
fn a_study_path_without_a_size_or_a_directory_name_is_handled() {
    // a device reports no size: read no more than a study may have
    let t0 = std::time::Instant::now();
    let a = mitigate().args(["check", "/dev/urandom"]).assert().code(2);
    assert!(stderr_of(&a).contains("not a regular file"), "{}", stderr_of(&a));
    assert!(t0.elapsed().as_secs_f64() < 10.0);
    // a study named `..ron` gets the report directory `reports/study`
    let d = tempfile::tempdir().unwrap();
    let s = study(
        d.path(),
        "..ron",
        &format!("{HEAD} variants: [Variant(name: \"no-z\", transforms: [RemoveAxialImpact])])"),
    );
    mitigate()
        .current_dir(d.path())
        .arg("run")
        .arg(&s)
        .args(["--quiet", "--no-cache"])
        .assert()
        .success();
    assert!(d.path().join("reports").join("study").join("report.md").is_file());
}

#[test]
fn dot_dot_spellings_and_special_files_do_not_slip_past_the_checks() {
    let d = tempfile::tempdir().unwrap();
    let s = tiny(d.path());
    let rep = d.path().join("rep");
    run(&s, &rep).success();
    let (hands, uses) = hands_in_report(d.path(), &rep);
    // `..` after a directory that does not exist names the same target
    let via = d.path().join("nonexist").join("..").join("rep");
    run(&uses, &via).code(2);
    assert_eq!(read(&rep.join("calibrated-hands.ron")), hands);
    assert!(!d.path().join("nonexist").exists());
    // the same for the cache
    let a = mitigate()
        .arg("run")
        .arg(&s)
        .arg("--out")
        .arg(&rep)
        .arg("--cache")
        .arg(d.path().join("nx2").join("..").join("rep").join("c"))
        .arg("--quiet")
        .assert()
        .code(2);
    assert!(stderr_of(&a).contains("the run cache"), "{}", stderr_of(&a));
    assert!(!rep.join("c").exists() && !d.path().join("nx2").exists());
    // a device as a hands file or a record, a pipe as the study: refused at once
    let zero_hands = study(
        d.path(),
        "zero.ron",
        "Study(title: \"t\", baseline: Baseline(preset: \"fixed-anvil\"), duration_s: 0.02, window_s: 0.01, hands: [File(\"/dev/zero\")])",
    );
    let a = mitigate().arg("check").arg(&zero_hands).assert().code(2);
    assert!(stderr_of(&a).contains("not a regular file"), "{}", stderr_of(&a));
    let zero_record = study(
        d.path(),
        "zrec.ron",
        "Study(title: \"t\", baseline: Baseline(preset: \"fixed-anvil\"), duration_s: 0.02, window_s: 0.01, hands: [Preset(\"sample-1\")], measurements: [Measurement(name: \"sample-1\", record: Some(\"/dev/zero\"))])",
    );
    let a = mitigate().arg("check").arg(&zero_record).assert().code(2);
    assert!(stderr_of(&a).contains("not a regular file"), "{}", stderr_of(&a));
    let fifo = d.path().join("pipe.ron");
    assert!(std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap()
        .success());
    let a = mitigate()
        .arg("check")
        .arg(&fifo)
        .timeout(std::time::Duration::from_secs(20))
        .assert()
        .code(2);
    assert!(stderr_of(&a).contains("not a regular file"), "{}", stderr_of(&a));
}

#[test]
fn the_title_stays_one_line_without_raw_html() {
    let d = tempfile::tempdir().unwrap();
    let s = study(
        d.path(),
        "t.ron",
        "Study(title: \"t\\n| a | b |\\n<img src=x>\", baseline: Baseline(preset: \"fixed-anvil\"), duration_s: 0.02, window_s: 0.01, hands: [Preset(\"sample-1\")])",
    );
    let out = d.path().join("r");
    // a title is one line: a line break in it is refused before anything runs
    let a = run(&s, &out).code(2);
    let e = stderr_of(&a);
    assert!(e.contains("`Study.title`") && e.contains("U+000A"), "{e}");
    assert!(!out.exists());
    // on one line, raw HTML and a link are written as text
    let s = study(
        d.path(),
        "t2.ron",
        "Study(title: \"t <img src=x> [x](javascript:y)\", baseline: Baseline(preset: \"fixed-anvil\"), duration_s: 0.02, window_s: 0.01, hands: [Preset(\"sample-1\")])",
    );
    run(&s, &out).success();
    let md = read(&out.join("report.md"));
    let first = md.lines().next().unwrap();
    assert!(first.starts_with("# t ") && first.contains("&lt;img"), "{first}");
    assert!(
        !md.contains("<img") && !md.contains("[x](javascript") && md.contains("[x\\](javascript"),
        "{md}"
    );
}
