//! Lose nothing with forms, kills and merges; refuse what cannot fit in
//! memory; trust no damaged or forged report (issue 32). Each test is one
//! of the audit's reproducers, checked as the user sees it: the exit code,
//! the message naming the file and the fix, and the files left untouched.

mod common;

use common::{dead_pid, mitigate, read, run_fresh as run, stderr_of, study, write_parquet, PqColumn, HEAD};
use serde_json::Value;
use std::fs;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

fn stdout_of(a: &assert_cmd::assert::Assert) -> String {
    String::from_utf8_lossy(&a.get_output().stdout).to_string()
}

/// A study of two variants, one hand: four 20 ms runs.
fn small(dir: &Path) -> PathBuf {
    study(
        dir,
        "s.ron",
        &format!(
            "{HEAD} variants: [Variant(name: \"no-z\", transforms: [RemoveAxialImpact]), \
             Variant(name: \"soft\", transforms: [Scale(path: \"grip.z_hz\", factor: 0.8)]), \
             Variant(name: \"stiff\", transforms: [Scale(path: \"grip.z_hz\", factor: 1.2)])])"
        ),
    )
}

/// Names in `dir` starting with `prefix`, sorted.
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

fn manifest(dir: &Path) -> Value {
    serde_json::from_str(&read(&dir.join("manifest.json"))).unwrap()
}

fn write_manifest(dir: &Path, m: &Value) {
    fs::write(dir.join("manifest.json"), serde_json::to_string_pretty(m).unwrap()).unwrap();
}

/// Records the digests of a damaged report's files anew, as a forger
/// would: what is left to find the damage is the report's structure.
fn reseal(dir: &Path) {
    use sha2::{Digest, Sha256};
    let mut m = manifest(dir);
    let files: Vec<String> = m["files"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f.as_str().unwrap().to_string())
        .collect();
    let digests: serde_json::Map<String, Value> = files
        .iter()
        .map(|f| {
            let d = Sha256::digest(fs::read(dir.join(f)).unwrap());
            let hex: String = d.iter().map(|b| format!("{b:02x}")).collect();
            (f.clone(), Value::String(hex))
        })
        .collect();
    m["digests"] = Value::Object(digests);
    write_manifest(dir, &m);
}

/// Seals a report's manifest anew under the user's key, as only the key's
/// owner could: what is left to find a forgery is the report's structure.
fn reseal_with_the_key(dir: &Path) {
    reseal(dir);
    let path = dir.join("manifest.json");
    let mut m: mitigate::study::store::stored::Manifest = serde_json::from_str(&read(&path)).unwrap();
    let key = mitigate::study::digest::user_key().expect("the tests run where a key can be made");
    m.seal = Some(m.seal_under(key));
    fs::write(&path, serde_json::to_string_pretty(&m).unwrap()).unwrap();
}

fn merge_into(partials: &[&Path], out: &Path) -> assert_cmd::assert::Assert {
    let mut cmd = mitigate();
    cmd.arg("merge");
    for p in partials {
        cmd.arg(p);
    }
    cmd.arg("--out").arg(out).assert()
}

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

/// `diff` (both ways) and `merge` refuse the damaged report `broken`
/// (exit 2) naming `file` and `what`; `merge` writes nothing.
fn refused_everywhere(good: &Path, broken: &Path, file: &str, what: &str) {
    let named = broken.join(file).display().to_string();
    for (new, old) in [(broken, good), (good, broken)] {
        let a = mitigate().arg("diff").arg(new).arg(old).assert().code(2);
        let e = stderr_of(&a);
        assert!(e.contains(&named) && e.contains(what), "diff, {file} ({what}): {e}");
        assert!(stdout_of(&a).is_empty(), "{}", stdout_of(&a));
    }
    let out = broken.with_extension("merged");
    let a = merge_into(&[broken], &out).code(2);
    let e = stderr_of(&a);
    assert!(e.contains(&named) && e.contains(what), "merge, {file} ({what}): {e}");
    assert!(!out.exists());
}

// ------------------------------------------------ 1, 2: inputs in the target

/// A calibration report `r/cal` holding its calibrated hands, and a study
/// in `study/` whose form reads them.
fn study_reading_a_report_s_hands(d: &Path) -> (PathBuf, PathBuf, PathBuf) {
    let cal = d.join("r/cal");
    run(small(d), &cal).success();
    let hands = cal.join("calibrated-hands.ron");
    fs::write(
        &hands,
        "[(name: \"sample-1\", x_hz: 11.0, y_hz: 45.0, z_hz: 115.0, damping_ratio: Some(0.45))]",
    )
    .unwrap();
    let mut m = manifest(&cal);
    m["files"].as_array_mut().unwrap().push("calibrated-hands.ron".into());
    write_manifest(&cal, &m);
    reseal(&cal);
    fs::create_dir_all(d.join("study")).unwrap();
    let s = study(
        &d.join("study"),
        "forms.ron",
        &format!(
            "{HEAD} forms: [Form(name: \"pub\", overrides: [Mechanism(Published)], \
             hands: Some([File(\"../r/cal/calibrated-hands.ron\")]))], \
             variants: [Variant(name: \"no-z\", transforms: [RemoveAxialImpact])])"
        ),
    );
    (s, cal, hands)
}

#[test]
fn a_form_s_hands_file_in_the_target_is_refused_untouched() {
    let d = tempfile::tempdir().unwrap();
    let (s, cal, hands) = study_reading_a_report_s_hands(d.path());
    let before = read(&hands);
    let a = run(&s, &cal).code(2);
    let e = stderr_of(&a);
    assert!(
        e.contains("calibrated-hands.ron") && e.contains("an input of the study") && e.contains("another --out"),
        "{e}"
    );
    assert_eq!(read(&hands), before);
    // the study still runs elsewhere
    run(&s, d.path().join("elsewhere")).success();
}

#[test]
fn merge_refuses_a_target_that_holds_an_input_of_the_study() {
    let d = tempfile::tempdir().unwrap();
    let (s, cal, hands) = study_reading_a_report_s_hands(d.path());
    let (p1, p2) = (d.path().join("p1"), d.path().join("p2"));
    shard(&s, &p1, 1, 2);
    shard(&s, &p2, 2, 2);
    let before = snapshot(&cal);
    let a = merge_into(&[&p1, &p2], &cal).code(2);
    let e = stderr_of(&a);
    assert!(
        e.contains("calibrated-hands.ron") && e.contains("an input of the study"),
        "{e}"
    );
    assert_eq!(snapshot(&cal), before);
    assert!(hands.exists());
    merge_into(&[&p1, &p2], &d.path().join("merged")).success();
}

// ---------------------------------------- 3, 6: the trajectory and its temporaries

/// `simulate --trajectory path` of a run long enough to be interrupted.
fn long_simulate(path: &Path) -> std::process::Child {
    std::process::Command::new(assert_cmd::cargo::cargo_bin("mitigate"))
        .args([
            "simulate",
            "--preset",
            "fixed-anvil",
            "--duration",
            "5",
            "--every",
            "1000",
        ])
        .arg("--trajectory")
        .arg(path)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap()
}

/// Waits until the temporary of `child` for `path` appears.
fn wait_for_temporary(path: &Path, child: &std::process::Child) -> PathBuf {
    let name = path.file_name().unwrap().to_string_lossy();
    let tmp = path.with_file_name(format!(".{name}.tmp-{}", child.id()));
    let t0 = Instant::now();
    while !tmp.exists() {
        assert!(t0.elapsed() < Duration::from_secs(20), "no temporary {}", tmp.display());
        std::thread::sleep(Duration::from_millis(1));
    }
    tmp
}

#[test]
fn what_appears_at_the_trajectory_while_it_runs_is_kept_and_so_is_the_trajectory() {
    let d = tempfile::tempdir().unwrap();
    // a file written into the path while the run writes its trajectory
    let t = d.path().join("t.csv");
    let mut child = long_simulate(&t);
    wait_for_temporary(&t, &child);
    fs::write(&t, "MY THESIS").unwrap();
    assert!(
        child.try_wait().unwrap().is_none(),
        "the run ended before the file appeared"
    );
    let o = child.wait_with_output().unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert_eq!(read(&t), "MY THESIS");
    let kept_named = entries(d.path(), "t.kept-");
    assert_eq!(kept_named.len(), 1, "{kept_named:?}");
    let kept = d.path().join(&kept_named[0]);
    assert!(e.contains(&kept.display().to_string()) && e.contains("appeared"), "{e}");
    assert!(read(&kept).starts_with("t,accel_x"), "the trajectory is kept whole");
    assert!(entries(d.path(), ".t.csv.tmp-").is_empty());

    // a link that appears: neither it nor what it points to is touched
    let precious = d.path().join("precious.txt");
    fs::write(&precious, "mine").unwrap();
    let t2 = d.path().join("t2.parquet");
    let mut child = long_simulate(&t2);
    wait_for_temporary(&t2, &child);
    std::os::unix::fs::symlink(&precious, &t2).unwrap();
    assert!(
        child.try_wait().unwrap().is_none(),
        "the run ended before the link appeared"
    );
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(fs::symlink_metadata(&t2).unwrap().file_type().is_symlink());
    assert_eq!(read(&precious), "mine");
    assert_eq!(entries(d.path(), "t2.kept-").len(), 1);

    // mitigate's own trajectory, rewritten by someone else while the run goes
    let t3 = d.path().join("t3.csv");
    mitigate()
        .args([
            "simulate",
            "--preset",
            "fixed-anvil",
            "--duration",
            "0.02",
            "--trajectory",
        ])
        .arg(&t3)
        .assert()
        .success();
    let child = long_simulate(&t3);
    wait_for_temporary(&t3, &child);
    fs::write(&t3, "t,accel_x\nmy own numbers\n").unwrap();
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(read(&t3), "t,accel_x\nmy own numbers\n");
}

#[test]
fn temporaries_of_killed_simulations_are_removed_and_foreign_ones_kept() {
    let d = tempfile::tempdir().unwrap();
    // a simulation killed before its first write: an empty Parquet temporary
    let t = d.path().join("t.parquet");
    let mut child = long_simulate(&t);
    let killed = wait_for_temporary(&t, &child);
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(killed.exists());
    // an empty CSV temporary, a Parquet one cut after its first row group,
    // and a user's file that happens to have a temporary's name
    let (a, b, c) = (dead_pid(), dead_pid(), dead_pid());
    let csv_tmp = d.path().join(format!(".t.csv.tmp-{a}"));
    fs::write(&csv_tmp, "").unwrap();
    let cut = d.path().join(format!(".t.parquet.tmp-{b}"));
    fs::write(&cut, b"PAR1\x15\x00\x15").unwrap();
    let users = d.path().join(format!(".t.csv.tmp-{c}"));
    fs::write(&users, "my notes").unwrap();
    for path in [d.path().join("t.parquet"), d.path().join("t.csv")] {
        mitigate()
            .args([
                "simulate",
                "--preset",
                "fixed-anvil",
                "--duration",
                "0.02",
                "--trajectory",
            ])
            .arg(&path)
            .assert()
            .success();
        assert!(path.exists());
    }
    assert!(!killed.exists() && !csv_tmp.exists() && !cut.exists());
    assert_eq!(read(&users), "my notes");
}

// ------------------------------------------------- 4: a kill during the swap

/// strace, when this machine has it and may trace (it kills a run at a
/// chosen system call); `None` otherwise.
fn strace() -> Option<&'static str> {
    let ok = std::process::Command::new("strace")
        .args(["-f", "-o", "/dev/null", "true"])
        .status()
        .is_ok_and(|s| s.success());
    ok.then_some("strace")
}

#[test]
fn a_run_killed_at_any_step_of_its_swap_leaves_what_the_next_run_cleans() {
    let Some(strace) = strace() else {
        eprintln!("skipped: strace is not available (the clean-up is tested in output.rs)");
        return;
    };
    let d = tempfile::tempdir().unwrap();
    let s = small(d.path());
    let rep = d.path().join("rep");
    let good = d.path().join("good");
    run(&s, &good).success();
    // each system call of the swap, the first to the last: the two
    // renames, the removal of the staging marker, of the previous report's
    // files (its manifest last) and of its directory
    for (call, when) in [
        ("rename", 1),
        ("rename", 2),
        ("unlink", 1),
        ("unlink", 2),
        ("unlink", 10),
        ("rmdir", 1),
    ] {
        run(&s, &rep).success();
        let o = std::process::Command::new(strace)
            .args(["-f", "-o", "/dev/null", "-e"])
            .arg(format!("inject={call}:signal=KILL:when={when}"))
            .arg(assert_cmd::cargo::cargo_bin("mitigate"))
            .arg("run")
            .arg(&s)
            .arg("--out")
            .arg(&rep)
            .args(["--quiet", "--no-cache"])
            .output()
            .unwrap();
        assert!(!o.status.success(), "{call} {when}: the run was not killed");
        // the next run recognises every leftover: a whole report in place,
        // nothing beside it
        let a = run(&s, &rep).success();
        assert!(rep.join("report.md").exists(), "{call} {when}: {}", stderr_of(&a));
        assert!(
            entries(d.path(), ".rep").is_empty(),
            "{call} {when}: {:?} left",
            entries(d.path(), ".rep")
        );
        assert!(!rep.join(".mitigate-staging").exists());
        mitigate().arg("diff").arg(&rep).arg(&good).assert().success();
    }
    // the cache's own rename: a temporary left by a kill goes with the next run
    let cache = d.path().join("cache");
    let o = std::process::Command::new(strace)
        .args(["-f", "-o", "/dev/null", "-e", "inject=rename:signal=KILL:when=1"])
        .arg(assert_cmd::cargo::cargo_bin("mitigate"))
        .arg("run")
        .arg(&s)
        .arg("--out")
        .arg(d.path().join("c"))
        .arg("--cache")
        .arg(&cache)
        .args(["--quiet", "--threads", "1"])
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert_eq!(entries(&cache, ".").len(), 1, "{:?}", entries(&cache, ""));
    mitigate()
        .arg("run")
        .arg(&s)
        .arg("--out")
        .arg(d.path().join("c"))
        .arg("--cache")
        .arg(&cache)
        .arg("--quiet")
        .assert()
        .success();
    assert!(entries(&cache, ".").is_empty(), "{:?}", entries(&cache, "."));
}

// ------------------------------------------------------ 5: the cache folder

#[test]
fn a_dead_run_s_cache_temporaries_go_and_only_a_cache_folder_is_a_cache() {
    let d = tempfile::tempdir().unwrap();
    let s = small(d.path());
    let cache = d.path().join("cache");
    fs::create_dir(&cache).unwrap();
    let hash = "0123456789abcdef".repeat(4);
    let dead = cache.join(format!(".{hash}.{}-0.tmp", dead_pid()));
    let live = cache.join(format!(".{hash}.{}-0.tmp", std::process::id()));
    fs::write(&dead, "half a record").unwrap();
    fs::write(&live, "a record being written").unwrap();
    let cached_run = |out: &Path, cache: &Path| {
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
    cached_run(&d.path().join("r"), &cache).success();
    assert!(!dead.exists(), "a dead process's temporary is removed");
    assert_eq!(read(&live), "a record being written", "a live one is kept");
    // another report, or a folder with anything else in it, is no cache
    let other = d.path().join("other");
    run(&s, &other).success();
    let before = snapshot(&other);
    let notes = d.path().join("notes");
    fs::create_dir(&notes).unwrap();
    fs::write(notes.join("thesis.txt"), "mine").unwrap();
    for (bad, why) in [
        (other.clone(), "lies in the mitigate report"),
        (other.join(".cache"), "lies in the mitigate report"),
        (notes.clone(), "thesis.txt"),
    ] {
        let a = cached_run(&d.path().join("r2"), &bad).code(2);
        let e = stderr_of(&a);
        assert!(e.contains(why) && e.contains("cache folder"), "{e}");
        assert!(!d.path().join("r2").exists());
    }
    assert_eq!(snapshot(&other), before);
    // and so the other report can still be rerun into
    run(&s, &other).success();
    assert_eq!(read(&notes.join("thesis.txt")), "mine");
}

// --------------------------------------------------- 7: the size guard

fn design(dir: &Path, name: &str, sweep: &str) -> PathBuf {
    study(
        dir,
        name,
        &format!("{HEAD} variants: [Variant(name: \"d\", sweep: Some({sweep}))])"),
    )
}

const DIM: &str = "dims: [LhsDim(path: \"grip.z_hz\", low: 50, high: 150)]";

#[test]
fn bootstrap_resamples_are_in_the_estimate_and_what_cannot_fit_is_refused_before_any_run() {
    let d = tempfile::tempdir().unwrap();
    // a billion resamples: 8 GB the estimate now says
    let s = design(
        d.path(),
        "morris.ron",
        &format!("Morris({DIM}, trajectories: 2, seed: 1, resamples: 1000000000)"),
    );
    let a = mitigate().arg("check").arg(&s).assert();
    let o = format!("{}{}", stdout_of(&a), stderr_of(&a));
    let gb: f64 = o
        .split("about ")
        .filter_map(|p| p.strip_suffix(" of memory").or_else(|| p.split(" of memory").next()))
        .filter_map(|p| p.trim().strip_suffix("GB"))
        .filter_map(|p| p.trim().parse().ok())
        .next()
        .unwrap_or_else(|| panic!("no memory in GB: {o}"));
    assert!(gb >= 8.0, "{o}");
    // counts that cannot fit anywhere: refused by check and by run (exit 2,
    // no panic), naming the field, its value, the estimate and the fix
    for (name, sweep, value) in [
        (
            "max.ron",
            format!("Morris({DIM}, trajectories: 2, seed: 1, resamples: 18446744073709551615)"),
            "18446744073709551615",
        ),
        (
            "sobol.ron",
            format!("Sobol({DIM}, n: 1024, seed: 1, resamples: 10000000000)"),
            "10000000000",
        ),
    ] {
        let s = design(d.path(), name, &sweep);
        let out = d.path().join(format!("{name}.out"));
        for cmd in [
            mitigate().arg("check").arg(&s).assert(),
            mitigate()
                .arg("run")
                .arg(&s)
                .arg("--out")
                .arg(&out)
                .arg("--yes")
                .assert(),
        ] {
            let a = cmd.code(2);
            let e = stderr_of(&a);
            assert!(
                e.contains(&format!("`resamples` = {value}")) && e.contains("memory") && e.contains("give `resamples`"),
                "{name}: {e}"
            );
            assert!(!e.contains("panicked"), "{e}");
        }
        assert!(!out.exists());
    }
    // a calibration's starting grid is built whole: 8·10⁹ points do not fit
    let values = |from: f64, step: f64| {
        (0..2000)
            .map(|k| format!("{}", from + k as f64 * step))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let (grip, push, factor) = (values(70.0, 0.0125), values(30.0, 0.0175), values(0.55, 0.0006));
    let cal = study(
        d.path(),
        "cal.ron",
        &format!(
            "{HEAD} measurements: [Measurement(name: \"sample-1\", x_g: Some(0.5), y_g: Some(0.4), z_g: Some(0.8))], \
             calibration: Some(Calibration(budget_runs: 2, grip_force_n: [{grip}], push_force_n: [{push}], subject_factor: [{factor}])))"
        ),
    );
    let a = mitigate().arg("check").arg(&cal).assert().code(2);
    assert!(stderr_of(&a).contains("calibration starting grid"), "{}", stderr_of(&a));
}

#[test]
fn simulate_has_run_s_size_guard() {
    for args in [
        &["--set", "integration.dt_s=1e-300"][..],
        &["--duration", "1e308"][..],
        &["--duration", "1e6", "--error-estimate"][..],
    ] {
        let t = d_trajectory();
        let a = mitigate()
            .args(["simulate", "--preset", "fixed-anvil"])
            .args(args)
            .arg("--trajectory")
            .arg(t.path().join("t.csv"))
            .timeout(Duration::from_secs(30))
            .assert()
            .code(2);
        let e = stderr_of(&a);
        assert!(e.contains("the run") && e.contains("nothing was run"), "{args:?}: {e}");
        assert!(
            e.contains("--yes") || e.contains("memory"),
            "{args:?}: the fix is named: {e}"
        );
        assert!(fs::read_dir(t.path()).unwrap().next().is_none(), "nothing written");
    }
    // a run beyond an hour is the user's to confirm
    let a = mitigate()
        .args(["simulate", "--preset", "fixed-anvil", "--duration", "1e5"])
        .assert()
        .code(2);
    assert!(stderr_of(&a).contains("--yes"), "{}", stderr_of(&a));
}

fn d_trajectory() -> tempfile::TempDir {
    tempfile::tempdir().unwrap()
}

#[test]
fn a_lone_run_is_estimated_without_the_lanes_it_cannot_use() {
    let d = tempfile::tempdir().unwrap();
    // one run of 6·10¹⁰ steps: 70 minutes at the scalar step, 24 on eight lanes
    let s = study(
        d.path(),
        "one.ron",
        "Study(title: \"t\", baseline: Baseline(preset: \"fixed-anvil\"), duration_s: 60000, window_s: 1, hands: [Preset(\"sample-1\")])",
    );
    let a = mitigate().arg("check").arg(&s).assert().success();
    let o = stdout_of(&a);
    let p = mitigate::presets::preset("fixed-anvil").unwrap();
    let minutes = 6.0e10 * mitigate::study::expand::budget::scalar_ns_per_step(&p) * 1e-9 / 60.0;
    assert!(
        o.contains(&format!(
            "about {minutes:.0} min of computing ({minutes:.0} min on 1 thread)"
        )),
        "{o}"
    );
    assert!(o.contains("needs --yes") && !o.contains("SIMD"), "{o}");
}

// ------------------------------------------- 8-11: damaged or forged reports

fn good_report(d: &Path) -> (PathBuf, PathBuf) {
    let s = small(d);
    let good = d.join("good");
    run(&s, &good).success();
    (s, good)
}

#[test]
fn a_ranking_whose_last_row_is_cut_is_refused_by_diff_and_merge() {
    let d = tempfile::tempdir().unwrap();
    let (_, good) = good_report(d.path());
    let ranking = read(&good.join("ranking.csv"));
    let last = ranking.trim_end().rsplit('\n').next().unwrap().to_string();
    let body = &ranking[..ranking.len() - last.len() - 1];
    let first_cell = last.split(',').next().unwrap();
    let without_last_cell = &last[..last.rfind(',').unwrap()];
    let cuts: [(&str, String); 4] = [
        ("the final line break", format!("{body}{last}")),
        ("inside the last cell", format!("{body}{}", &last[..last.len() - 2])),
        ("the last cell", format!("{body}{without_last_cell}\n")),
        ("all but the first cell", format!("{body}{first_cell}\n")),
    ];
    for (k, (how, text)) in cuts.iter().enumerate() {
        for resealed in [false, true] {
            let broken = d.path().join(format!("cut-{k}-{resealed}"));
            copy_report(&good, &broken);
            fs::write(broken.join("ranking.csv"), text).unwrap();
            let what = match (resealed, k) {
                (false, _) => "is not the file the report wrote",
                (true, 0 | 1) => "its last row is cut",
                (true, _) => "cells where the header has",
            };
            if resealed {
                reseal(&broken);
            }
            eprintln!("cut {how}, resealed {resealed}");
            refused_everywhere(&good, &broken, "ranking.csv", what);
        }
    }
}

/// `spectra.parquet` of `dir` rewritten by `f` (polars, as a user would).
fn rewrite_spectra(dir: &Path, f: impl FnOnce(polars::prelude::DataFrame) -> polars::prelude::DataFrame) {
    use polars::prelude::*;
    let path = dir.join("spectra.parquet");
    let df = ParquetReader::new(fs::File::open(&path).unwrap()).finish().unwrap();
    let mut df = f(df);
    ParquetWriter::new(fs::File::create(&path).unwrap())
        .finish(&mut df)
        .unwrap();
}

fn map_f64(df: polars::prelude::DataFrame, name: &str, f: impl Fn(usize, f64) -> f64) -> polars::prelude::DataFrame {
    use polars::prelude::*;
    let mut df = df;
    let v: Vec<f64> = df
        .column(name)
        .unwrap()
        .f64()
        .unwrap()
        .iter()
        .enumerate()
        .map(|(i, x)| f(i, x.unwrap()))
        .collect();
    df.with_column(Column::new(name.into(), v)).unwrap();
    df
}

#[test]
fn a_shortened_or_altered_spectrum_is_refused_by_diff_and_merge() {
    let d = tempfile::tempdir().unwrap();
    // a window of 0.1 s: 26 bins an axis, so five rows are a part of the last one
    let s = study(
        d.path(),
        "w.ron",
        "Study(title: \"t\", baseline: Baseline(preset: \"fixed-anvil\"), duration_s: 0.12, window_s: 0.1, \
         hands: [Preset(\"sample-1\")], variants: [Variant(name: \"no-z\", transforms: [RemoveAxialImpact])])",
    );
    let good = d.path().join("good");
    run(&s, &good).success();
    type Damage = fn(polars::prelude::DataFrame) -> polars::prelude::DataFrame;
    let damages: [(&str, &str, Damage); 4] = [
        ("short", "bins on x, y and z", |df| {
            let h = df.height();
            df.slice(0, h - 5)
        }),
        ("nan", "amplitude NaN", |df| {
            map_f64(df, "amplitude", |i, x| if i == 7 { f64::NAN } else { x })
        }),
        ("df", "frequency_hz", |df| map_f64(df, "df_hz", |_, x| 2.0 * x)),
        ("df-and-frequency", "its window of", |df| {
            map_f64(map_f64(df, "df_hz", |_, x| 2.0 * x), "frequency_hz", |_, x| 2.0 * x)
        }),
    ];
    for (name, what, damage) in damages {
        for resealed in [false, true] {
            let broken = d.path().join(format!("{name}-{resealed}"));
            copy_report(&good, &broken);
            rewrite_spectra(&broken, damage);
            let what = if resealed {
                reseal(&broken);
                what
            } else {
                "is not the file the report wrote"
            };
            refused_everywhere(&good, &broken, "spectra.parquet", what);
        }
    }
}

/// A shard's manifest with two variant names swapped in its study source.
fn swap_names(dir: &Path, hash_too: bool) {
    use sha2::{Digest, Sha256};
    let mut m = manifest(dir);
    let src = m["study_source"]
        .as_str()
        .unwrap()
        .replace("\"soft\"", "\"@\"")
        .replace("\"stiff\"", "\"soft\"")
        .replace("\"@\"", "\"stiff\"");
    m["study_source"] = src.clone().into();
    if hash_too {
        let h: String = Sha256::digest(src.as_bytes())
            .iter()
            .map(|b| format!("{b:02x}"))
            .collect();
        m["study_hash"] = h.clone().into();
        let rp = dir.join("results.json");
        let mut r: Value = serde_json::from_str(&read(&rp)).unwrap();
        r["study_hash"] = h.into();
        fs::write(&rp, serde_json::to_string_pretty(&r).unwrap()).unwrap();
    }
    write_manifest(dir, &m);
    reseal(dir);
}

#[test]
fn a_forged_study_source_or_an_edited_number_is_refused() {
    let d = tempfile::tempdir().unwrap();
    let s = small(d.path());
    let (p1, p2) = (d.path().join("p1"), d.path().join("p2"));
    shard(&s, &p1, 1, 2);
    shard(&s, &p2, 2, 2);
    let out = d.path().join("m");
    // the source alone forged: its hash says so
    let (f1, f2) = (d.path().join("f1"), d.path().join("f2"));
    copy_report(&p1, &f1);
    copy_report(&p2, &f2);
    swap_names(&f2, false);
    let a = merge_into(&[&p1, &f2], &out).code(2);
    let e = stderr_of(&a);
    assert!(
        e.contains("manifest.json") && e.contains("not the SHA-256 of its study_source"),
        "{e}"
    );
    // source and hashes forged in both shards, the plain digests recomputed: the seal tells
    fs::remove_dir_all(&f2).unwrap();
    copy_report(&p2, &f2);
    swap_names(&f1, true);
    swap_names(&f2, true);
    let a = merge_into(&[&f1, &f2], &out).code(2);
    let e = stderr_of(&a);
    assert!(e.contains("its seal under your key does not match"), "{e}");
    // and sealed anew with the user's key (by its owner): the runs do not match the study
    reseal_with_the_key(&f1);
    reseal_with_the_key(&f2);
    let a = merge_into(&[&f1, &f2], &out).code(2);
    let e = stderr_of(&a);
    assert!(
        e.contains("where the study names it") && e.contains("rerun the shard"),
        "{e}"
    );
    assert!(!out.exists());
    // an edited number in runs.csv
    fs::create_dir(d.path().join("g")).unwrap();
    let (_, good) = good_report(&d.path().join("g"));
    for resealed in [false, true] {
        let broken = d.path().join(format!("oops-{resealed}"));
        copy_report(&good, &broken);
        let csv = read(&broken.join("runs.csv"));
        let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
        let col = header.iter().position(|h| *h == "a_hv").unwrap();
        let mut lines: Vec<String> = csv.lines().map(str::to_string).collect();
        let mut cells: Vec<String> = lines[1].split(',').map(str::to_string).collect();
        cells[col] = "oops".into();
        lines[1] = cells.join(",");
        fs::write(broken.join("runs.csv"), lines.join("\n") + "\n").unwrap();
        let what = if resealed {
            reseal(&broken);
            "column a_hv holds `oops`"
        } else {
            "is not the file the report wrote"
        };
        refused_everywhere(&good, &broken, "runs.csv", what);
    }
}

/// A run's a_hv edited in `results.json`, the digests recomputed: what the
/// numbers derive shows the edit before any table is compared with
/// another (so editing `runs.csv` and `runs.parquet` alike would not hide
/// it), and diff and merge refuse the report.
#[test]
fn a_consistent_forgery_of_a_run_s_a_hv_is_found_by_what_it_derives() {
    let d = tempfile::tempdir().unwrap();
    let (_, good) = good_report(d.path());
    let broken = d.path().join("forged");
    copy_report(&good, &broken);
    let mut v: Value = serde_json::from_str(&read(&broken.join("results.json"))).unwrap();
    let a = v["runs"][0]["metrics"]["a_hv"].as_f64().unwrap();
    v["runs"][0]["metrics"]["a_hv"] = serde_json::json!(a / 2.0);
    fs::write(broken.join("results.json"), serde_json::to_string_pretty(&v).unwrap()).unwrap();
    reseal(&broken);
    refused_everywhere(&good, &broken, "results.json", "root-sum-square");
}

/// A derived table edited with care (a number changed, its structure kept)
/// and the plain digests recomputed: the manifest's seal under the user's
/// key no longer holds, so diff and merge refuse the report.
#[test]
fn a_derived_table_edited_with_its_digests_recomputed_is_refused_by_the_seal() {
    let d = tempfile::tempdir().unwrap();
    let (_, good) = good_report(d.path());
    assert!(
        manifest(&good).get("seal").is_some(),
        "a fresh report is sealed under the user's key"
    );
    let broken = d.path().join("edited");
    copy_report(&good, &broken);
    let ranking = read(&broken.join("ranking.csv"));
    let header: Vec<&str> = ranking.lines().next().unwrap().split(',').collect();
    let col = header.iter().position(|h| *h == "a_hv_mean").unwrap();
    let mut lines: Vec<String> = ranking.lines().map(str::to_string).collect();
    let mut cells: Vec<String> = lines[1].split(',').map(str::to_string).collect();
    let v: f64 = cells[col].parse().unwrap();
    cells[col] = format!("{}", v * 0.5);
    lines[1] = cells.join(",");
    fs::write(broken.join("ranking.csv"), lines.join("\n") + "\n").unwrap();
    reseal(&broken);
    refused_everywhere(
        &good,
        &broken,
        "manifest.json",
        "its seal under your key does not match",
    );
    // a report sealed under another key (or none) is compared with a warning, never merged
    let other = d.path().join("other");
    copy_report(&good, &other);
    let mut m = manifest(&other);
    m["seal"]["key_id"] = Value::String("0000000000000000".into());
    write_manifest(&other, &m);
    let a = mitigate().arg("diff").arg(&other).arg(&good).assert().success();
    assert!(stderr_of(&a).contains("not sealed under your key"), "{}", stderr_of(&a));
    let a = merge_into(&[&other], &d.path().join("m")).code(2);
    assert!(stderr_of(&a).contains("not sealed under your key"), "{}", stderr_of(&a));
}

#[test]
fn a_report_without_digests_is_diffed_with_a_warning_and_not_merged() {
    let d = tempfile::tempdir().unwrap();
    let (_, good) = good_report(d.path());
    let old = d.path().join("old");
    copy_report(&good, &old);
    let mut m = manifest(&old);
    // as an earlier mitigate wrote it: no digests, no seal
    m.as_object_mut().unwrap().remove("digests");
    m.as_object_mut().unwrap().remove("seal");
    write_manifest(&old, &m);
    let a = mitigate().arg("diff").arg(&good).arg(&old).assert().success();
    let e = stderr_of(&a);
    assert!(
        e.contains("records no digests") && e.contains(&old.display().to_string()),
        "{e}"
    );
    let a = merge_into(&[&old], &d.path().join("m")).code(2);
    let e = stderr_of(&a);
    assert!(e.contains("records no digests") && e.contains("rerun its shard"), "{e}");
    // the digests of a fresh report are all there
    let m = manifest(&good);
    let files = m["files"].as_array().unwrap();
    assert_eq!(m["digests"].as_object().unwrap().len(), files.len());
}

// ------------------------------------------------------ 12: Parquet records

#[test]
fn parquet_columns_of_types_mitigate_does_not_read_are_refused_by_name() {
    let d = tempfile::tempdir().unwrap();
    let n = 4000;
    let t: Vec<f64> = (0..n).map(|i| i as f64 / 5000.0).collect();
    let sine: Vec<f64> = t
        .iter()
        .map(|t| (2.0 * std::f64::consts::PI * 80.0 * t).sin())
        .collect();
    let good = d.path().join("good.parquet");
    write_parquet(
        &good,
        &[
            PqColumn::Double("t", t.clone()),
            PqColumn::Double("accel_x", sine.clone()),
            PqColumn::Double("accel_y", sine.clone()),
            PqColumn::Double("accel_z", sine.clone()),
        ],
    );
    mitigate()
        .arg("analyze")
        .arg(&good)
        .args(["--window", "0.5"])
        .assert()
        .success();
    let cents: Vec<i64> = sine.iter().map(|v| (v * 100.0).round() as i64).collect();
    let bits: Vec<bool> = sine.iter().map(|v| *v > 0.0).collect();
    let cases: Vec<(&str, Vec<PqColumn>, &str)> = vec![
        (
            "decimal",
            vec![
                PqColumn::Double("t", t.clone()),
                PqColumn::Double("accel_x", sine.clone()),
                PqColumn::Double("accel_y", sine.clone()),
                PqColumn::Decimal("accel_z", cents.clone(), 2),
            ],
            "column `accel_z` holds decimal(18, 2) values",
        ),
        (
            "decimal-extra",
            vec![
                PqColumn::Double("t", t.clone()),
                PqColumn::Double("accel_x", sine.clone()),
                PqColumn::Double("accel_y", sine.clone()),
                PqColumn::Double("accel_z", sine.clone()),
                PqColumn::Decimal("price", cents.clone(), 2),
            ],
            "column `price` holds decimal(18, 2) values, a type mitigate does not read",
        ),
        (
            "boolean",
            vec![
                PqColumn::Double("t", t.clone()),
                PqColumn::Boolean("accel_x", bits),
                PqColumn::Double("accel_y", sine.clone()),
                PqColumn::Double("accel_z", sine.clone()),
            ],
            "column `accel_x` holds boolean values",
        ),
        (
            "twice",
            vec![
                PqColumn::Double("t", t.clone()),
                PqColumn::Double("accel_x", sine.clone()),
                PqColumn::Double("accel_x", sine.clone()),
                PqColumn::Double("accel_y", sine.clone()),
                PqColumn::Double("accel_z", sine.clone()),
            ],
            "column `accel_x` appears twice",
        ),
    ];
    for (name, columns, what) in cases {
        let p = d.path().join(format!("{name}.parquet"));
        write_parquet(&p, &columns);
        let a = mitigate()
            .arg("analyze")
            .arg(&p)
            .args(["--window", "0.5"])
            .assert()
            .code(2);
        let e = stderr_of(&a);
        assert!(e.contains(&p.display().to_string()) && e.contains(what), "{name}: {e}");
        // and a study that measures it
        let s = study(
            d.path(),
            &format!("{name}.ron"),
            &format!("{HEAD} measurements: [Measurement(name: \"sample-1\", record: Some(\"{name}.parquet\"))])"),
        );
        for cmd in ["check", "run"] {
            let a = mitigate()
                .arg(cmd)
                .arg(&s)
                .args(if cmd == "run" {
                    &["--no-cache", "--quiet"][..]
                } else {
                    &[][..]
                })
                .current_dir(d.path())
                .assert()
                .code(2);
            let e = stderr_of(&a);
            assert!(e.contains(what) && !e.contains("panicked"), "{name} {cmd}: {e}");
        }
    }
    // a CSV record that names a column twice
    let csv = study(d.path(), "twice.csv", "t,accel_x,accel_y,accel_z,accel_x\n0,1,1,1,2\n");
    let a = mitigate().arg("analyze").arg(&csv).assert().code(2);
    assert!(
        stderr_of(&a).contains("column `accel_x` appears twice"),
        "{}",
        stderr_of(&a)
    );
}

// ------------------------------------------- what holds: kills, concurrency, determinism

#[test]
fn random_kills_leave_the_previous_or_the_complete_new_report_and_nothing_else() {
    use rand::{Rng, SeedableRng};
    let d = tempfile::tempdir().unwrap();
    let s = small(d.path());
    let good = d.path().join("good");
    run(&s, &good).success();
    let rep = d.path().join("rep");
    let cache = d.path().join("cache");
    let bin = assert_cmd::cargo::cargo_bin("mitigate");
    let spawn = || {
        std::process::Command::new(&bin)
            .arg("run")
            .arg(&s)
            .arg("--out")
            .arg(&rep)
            .arg("--cache")
            .arg(&cache)
            .args(["--quiet", "--threads", "1"])
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap()
    };
    // how long a whole run takes here, to kill within it
    let t0 = Instant::now();
    assert!(spawn().wait().unwrap().success());
    let whole = t0.elapsed();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(32);
    for k in 0..8 {
        if k % 3 == 0 {
            // a fresh cache now and then, so that runs are computed again
            let _ = fs::remove_dir_all(&cache);
        }
        let mut child = spawn();
        std::thread::sleep(whole.mul_f64(rng.random_range(0.0..1.2)));
        let _ = child.kill();
        child.wait().unwrap();
        // the target is the previous report or the complete new one: both
        // whole, with the same numbers
        if rep.exists() {
            mitigate().arg("diff").arg(&rep).arg(&good).assert().success();
        }
    }
    let a = mitigate()
        .arg("run")
        .arg(&s)
        .arg("--out")
        .arg(&rep)
        .arg("--cache")
        .arg(&cache)
        .arg("--quiet")
        .assert()
        .success();
    assert!(entries(d.path(), ".rep").is_empty(), "{:?}", entries(d.path(), ".rep"));
    assert!(entries(&cache, ".").is_empty(), "{:?}", entries(&cache, "."));
    assert_eq!(
        read(&rep.join("results.json")),
        read(&good.join("results.json")),
        "{}",
        stderr_of(&a)
    );
}

#[test]
fn concurrent_runs_sharing_a_cache_corrupt_nothing() {
    let d = tempfile::tempdir().unwrap();
    let s = small(d.path());
    let cache = d.path().join("cache");
    let bin = assert_cmd::cargo::cargo_bin("mitigate");
    let targets: Vec<PathBuf> = (0..4).map(|k| d.path().join(format!("r{}", k % 2))).collect();
    let children: Vec<_> = targets
        .iter()
        .map(|out| {
            std::process::Command::new(&bin)
                .arg("run")
                .arg(&s)
                .arg("--out")
                .arg(out)
                .arg("--cache")
                .arg(&cache)
                .arg("--quiet")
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
    let fresh = d.path().join("fresh");
    run(&s, &fresh).success();
    for t in &targets[..2] {
        assert_eq!(read(&t.join("results.json")), read(&fresh.join("results.json")));
    }
    assert!(entries(&cache, ".").is_empty(), "{:?}", entries(&cache, "."));
    assert_eq!(entries(&cache, "").len(), 4, "one record per run");
    assert!(entries(d.path(), ".r").is_empty(), "{:?}", entries(d.path(), ".r"));
}

#[test]
fn cached_reruns_and_every_lane_width_give_the_same_files() {
    let d = tempfile::tempdir().unwrap();
    let s = small(d.path());
    let fresh = d.path().join("fresh");
    run(&s, &fresh).success();
    let cache = d.path().join("cache");
    let cached = |out: &Path, extra: &[&str]| {
        mitigate()
            .arg("run")
            .arg(&s)
            .arg("--out")
            .arg(out)
            .arg("--cache")
            .arg(&cache)
            .arg("--quiet")
            .args(extra)
            .assert()
            .success()
    };
    cached(&d.path().join("first"), &[]);
    let second = d.path().join("second");
    let a = cached(&second, &[]);
    assert!(stdout_of(&a).contains("0 computed, 4 from cache"), "{}", stdout_of(&a));
    let one_lane = d.path().join("one-lane");
    mitigate()
        .arg("run")
        .arg(&s)
        .arg("--out")
        .arg(&one_lane)
        .args(["--quiet", "--no-cache", "--lanes", "1"])
        .assert()
        .success();
    for f in [
        "results.json",
        "runs.csv",
        "runs.parquet",
        "spectra.parquet",
        "ranking.csv",
    ] {
        let want = fs::read(fresh.join(f)).unwrap();
        assert!(
            fs::read(second.join(f)).unwrap() == want,
            "{f}: cached differs from --no-cache"
        );
        assert!(fs::read(one_lane.join(f)).unwrap() == want, "{f}: --lanes 1 differs");
    }
}
