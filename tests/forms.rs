//! A study with model forms end to end: the run matrix per form, each
//! form's ranking against its own baseline, the V&V 20 comparison per form
//! and the answer in every supported form (first); deterministic over thread
//! counts, and `diff` tells the forms' runs apart.

mod common;

use common::{mitigate, read};
use std::path::{Path, PathBuf};

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data").join(name)
}

fn run(out: &Path, threads: &str) {
    mitigate()
        .arg("run")
        .arg(data("forms.ron"))
        .arg("--out")
        .arg(out)
        .args(["--quiet", "--no-cache", "--threads", threads])
        .assert()
        .success();
}

fn csv(p: &Path) -> Vec<Vec<String>> {
    read(p)
        .lines()
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect()
}

#[test]
fn a_study_with_forms_answers_in_every_form() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    run(&a, "2");

    // runs: pub 3 variants × 2 hands, float 2 (the ideal cut is not defined there) × 2 hands
    let runs = csv(&a.join("runs.csv"));
    let col = |name: &str| {
        runs[0]
            .iter()
            .position(|c| c == name)
            .unwrap_or_else(|| panic!("{name}"))
    };
    let (form, variant, reference) = (col("form"), col("variant"), col("reference"));
    let count = |f: &str| runs[1..].iter().filter(|r| r[form] == f).count();
    assert_eq!((count("pub"), count("float")), (6, 4));
    assert!(!runs[1..].iter().any(|r| r[form] == "float" && r[variant] == "cut"));
    assert!(runs[1..].iter().all(|r| r[reference] == "baseline"));

    // each run's tightening ratio carries the error of its energy per blow and its reference's
    let (hand, ratio, ratio_err, e_err) = (
        col("hand"),
        col("tightening_ratio"),
        col("tightening_ratio_err"),
        col("energy_per_blow_err_pct"),
    );
    let num = |r: &Vec<String>, k: usize| -> f64 { r[k].parse().unwrap_or_else(|_| panic!("{k}: {r:?}")) };
    for r in &runs[1..] {
        let base = runs[1..]
            .iter()
            .find(|b| b[variant] == "baseline" && b[hand] == r[hand] && b[form] == r[form])
            .unwrap();
        let want = num(r, ratio) * (num(r, e_err) + num(base, e_err)) / 100.0;
        assert!((num(r, ratio_err) - want).abs() <= 1e-9 * want.max(1.0), "{r:?}");
        // the window's statistical error is there, and the uncertainty holds both
        let (stat, unc, err) = (col("a_hv_stat_pct"), col("a_hv_unc_pct"), col("a_hv_err_pct"));
        if !r[stat].is_empty() {
            let want = (num(r, err).powi(2) + (2.0 * num(r, stat)).powi(2)).sqrt();
            assert!((num(r, unc) - want).abs() < 1e-9 * want.max(1.0));
        }
    }

    // ranking: form first, each form ranked on its own, its baseline its reference
    let ranking = csv(&a.join("ranking.csv"));
    assert_eq!(ranking[0][0], "form");
    let rank = ranking[0].iter().position(|c| c == "rank").unwrap();
    let rv = ranking[0].iter().position(|c| c == "variant").unwrap();
    for f in ["pub", "float"] {
        let rows: Vec<&Vec<String>> = ranking[1..].iter().filter(|r| r[0] == f).collect();
        let mut ranks: Vec<u32> = rows.iter().map(|r| r[rank].parse().unwrap()).collect();
        ranks.sort();
        assert_eq!(ranks, (1..=rows.len() as u32).collect::<Vec<_>>(), "{f}");
        assert_eq!(rows.iter().filter(|r| r[rv] == "baseline").count(), 1, "{f}");
    }

    // validation: forms × operators × axes, with E and u_val
    let v = csv(&a.join("validation.csv"));
    assert_eq!(v.len() - 1, 2 * 2 * 3);
    let (e, u, w) = (
        v[0].iter().position(|c| c == "error_g").unwrap(),
        v[0].iter().position(|c| c == "u_val_g").unwrap(),
        v[0].iter().position(|c| c == "within_2u_val").unwrap(),
    );
    for r in &v[1..] {
        let (e, u): (f64, f64) = (r[e].parse().unwrap(), r[u].parse().unwrap());
        assert!(u > 0.0);
        assert_eq!(r[w] == "true", e.abs() <= 2.0 * u, "{r:?}");
    }

    let md = read(&a.join("report.md"));
    for s in [
        "## Every variant in the supported forms",
        "## Which forms the measurements support",
        "## Forms the measurements reject",
        "## The hammer in each form",
        "`cut` is not defined in `float`",
    ] {
        assert!(md.contains(s), "{s} missing from the report");
    }
    // the answer first; the measurements reject both forms (spring hands): no answer, and the
    // rejected forms' rankings only in their own section
    let first = md.find("\n## ").map(|i| &md[i + 1..]).unwrap();
    assert!(
        first.starts_with("## Answer\n\nNo form of the model is supported"),
        "{first}"
    );
    assert!(
        !md.contains("## Ranking — form"),
        "a rejected form has ranking sections of its own"
    );
    let rejected = &md[md.find("## Forms the measurements reject").unwrap()..];
    let rejected = &rejected[..rejected[3..].find("\n## ").unwrap()];
    assert!(
        rejected.contains("Form `pub`") && rejected.contains("Form `float`"),
        "{rejected}"
    );
    assert!(rejected.contains("| soft-grip |"), "{rejected}");
    assert!(a.join("forms.png").is_file() && a.join("validation_errors.svg").is_file());

    // the same numbers on one thread, and diff sees no change
    run(&b, "1");
    assert_eq!(read(&a.join("results.json")), read(&b.join("results.json")));
    assert_eq!(read(&a.join("ranking.csv")), read(&b.join("ranking.csv")));
    let d = mitigate().arg("diff").arg(&b).arg(&a).assert().code(0);
    let _ = d;
}

#[test]
fn check_lists_the_forms_and_what_they_do_not_define() {
    let a = mitigate().arg("check").arg(data("forms.ron")).assert().success();
    let out = String::from_utf8_lossy(&a.get_output().stdout).to_string();
    assert!(
        out.contains("3 variants × 2 forms (pub: 2 hands, float: 2 hands) with their hands = 10 runs"),
        "{out}"
    );
    // valid, but not "ok": the concept the floating anvil does not define is a note
    assert!(out.contains("valid, 1 note below") && !out.contains(": ok;"), "{out}");
    assert!(
        out.contains("notes:\n  - `cut` is not defined in form `float` and is not run there"),
        "{out}"
    );
    // a study with nothing to note is ok
    let a = mitigate().arg("check").arg(data("small.ron")).assert().success();
    let out = String::from_utf8_lossy(&a.get_output().stdout).to_string();
    assert!(out.contains(": ok;") && !out.contains("notes:"), "{out}");
}
