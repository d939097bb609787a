//! Damaged reports never panic, hang or pass for whole: a small report's
//! files truncated, bytes flipped, lines dropped, doubled or swapped, and
//! garbage inserted, one file at a time, then read back as `diff` and
//! `merge` read them (`stored::verify_report`, in-process under
//! `catch_unwind`). A damaged file is refused naming it; with the digests
//! recorded anew after the damage (a forger's report), the structure alone
//! must find it or the report read as one whose numbers changed.
//! `MITIGATE_FUZZ_CASES` sets the number of cases (default 200),
//! `MITIGATE_FUZZ_SEED` the first seed.

mod common;

use common::{run_fresh, study, HEAD};
use mitigate::study::store::stored::verify_report;
use rand::seq::IndexedRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::fs;
use std::path::Path;
use std::time::{Duration, Instant};

/// Longest a case may take, release build.
const CASE_BOUND: Duration = Duration::from_secs(2);

fn reseal(dir: &Path) {
    use sha2::{Digest, Sha256};
    let p = dir.join("manifest.json");
    let Ok(mut m) = serde_json::from_slice::<serde_json::Value>(&fs::read(&p).unwrap()) else {
        return;
    };
    let Some(files) = m["files"].as_array().cloned() else {
        return;
    };
    let mut digests = serde_json::Map::new();
    for f in files.iter().filter_map(|f| f.as_str()) {
        let Ok(bytes) = fs::read(dir.join(f)) else { continue };
        let hex: String = Sha256::digest(bytes).iter().map(|b| format!("{b:02x}")).collect();
        digests.insert(f.to_string(), hex.into());
    }
    m["digests"] = digests.into();
    fs::write(&p, serde_json::to_string_pretty(&m).unwrap()).unwrap();
}

/// One damage of `bytes`.
fn damage(bytes: &[u8], rng: &mut ChaCha8Rng) -> Vec<u8> {
    let mut b = bytes.to_vec();
    if b.is_empty() {
        return b"x".to_vec();
    }
    let at = rng.random_range(0..b.len());
    match rng.random_range(0..6) {
        0 => b.truncate(at),
        1 => b[at] ^= 1 << rng.random_range(0..8),
        2 => {
            let garbage: Vec<u8> = (0..rng.random_range(1..32)).map(|_| rng.random()).collect();
            b.splice(at..at, garbage);
        }
        3 | 4 => {
            // a line dropped, doubled or moved (text files)
            let text = String::from_utf8_lossy(&b).to_string();
            let mut lines: Vec<&str> = text.split_inclusive('\n').collect();
            if lines.len() > 1 {
                let k = rng.random_range(0..lines.len());
                match rng.random_range(0..3) {
                    0 => {
                        lines.remove(k);
                    }
                    1 => lines.insert(k, lines[k]),
                    _ => {
                        let j = rng.random_range(0..lines.len());
                        lines.swap(k, j);
                    }
                }
            }
            b = lines.concat().into_bytes();
        }
        _ => b[at] = *b"0123456789.,-e\"{}[]".choose(rng).unwrap(),
    }
    b
}

#[test]
fn damaged_reports_are_refused_naming_the_file_and_never_panic() {
    let env = |name: &str, default: u64| std::env::var(name).ok().and_then(|v| v.parse().ok()).unwrap_or(default);
    let (cases, first_seed) = (env("MITIGATE_FUZZ_CASES", 200), env("MITIGATE_FUZZ_SEED", 0));
    let d = tempfile::tempdir().unwrap();
    let s = study(
        d.path(),
        "s.ron",
        &format!("{HEAD} variants: [Variant(name: \"no-z\", transforms: [RemoveAxialImpact])])"),
    );
    let good = d.path().join("good");
    run_fresh(&s, &good).success();
    verify_report(&good).expect("a fresh report is whole");
    let mut files: Vec<String> = fs::read_dir(&good)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .collect();
    files.sort();
    let mut failures = vec![];
    for seed in first_seed..first_seed + cases {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let dir = d.path().join(format!("case-{seed}"));
        fs::create_dir(&dir).unwrap();
        for f in &files {
            fs::copy(good.join(f), dir.join(f)).unwrap();
        }
        let file = files.choose(&mut rng).unwrap().clone();
        let before = fs::read(dir.join(&file)).unwrap();
        let after = damage(&before, &mut rng);
        if after == before {
            continue;
        }
        fs::write(dir.join(&file), &after).unwrap();
        let resealed = rng.random_bool(0.5);
        if resealed {
            reseal(&dir);
        }
        if std::env::var_os("MITIGATE_FUZZ_VERBOSE").is_some() {
            eprintln!("seed {seed}: {file}, resealed {resealed}: {}", dir.display());
            std::thread::sleep(Duration::from_millis(50));
        }
        let t = Instant::now();
        if std::env::var_os("MITIGATE_FUZZ_VERBOSE").is_none() {
            std::panic::set_hook(Box::new(|_| {}));
        }
        let outcome = std::panic::catch_unwind(|| verify_report(&dir));
        let _ = std::panic::take_hook();
        let took = t.elapsed();
        let why = match outcome {
            Err(_) => Some("verify_report panicked".to_string()),
            Ok(_) if took > CASE_BOUND => Some(format!("took {took:?}")),
            Ok(Err(e)) if !e.is_input() => Some(format!("not bad input: {e}")),
            // a file damaged under its digest is refused by name
            Ok(Ok(_)) if !resealed && file != "manifest.json" => Some("accepted a damaged file".into()),
            Ok(Err(e)) if !resealed && file != "manifest.json" && !e.to_string().contains(&file) => {
                Some(format!("the error names another file: {e}"))
            }
            _ => None,
        };
        if let Some(why) = why {
            failures.push(format!("seed {seed}: {file} (resealed {resealed}): {why}"));
        }
        fs::remove_dir_all(&dir).unwrap();
    }
    assert!(
        failures.is_empty(),
        "{} cases failed:\n{}",
        failures.len(),
        failures.join("\n")
    );
}
