//! Mutated study files never panic, hang or blow up `check`: the shipped
//! studies with tokens deleted, duplicated and swapped, numbers replaced by
//! NaN, ±inf, −0, 1e308 and huge counts, strings replaced by unicode and
//! long names, the text truncated or salted with binary garbage. Each case
//! runs the library's check path in-process (`parse_study`, `check`,
//! `check_inputs`) under `catch_unwind` and a time bound; a failure prints
//! the mutated source. `MITIGATE_FUZZ_CASES` sets the number of cases
//! (default 300); `MITIGATE_FUZZ_SEED` the first seed.

mod common;

use mitigate::study::expand::{check, parse_study};
use mitigate::study::run::check_inputs;
use rand::seq::IndexedRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// Longest a case may take, release build.
const CASE_BOUND: Duration = Duration::from_secs(2);

fn studies() -> Vec<(PathBuf, String)> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("studies");
    let mut out: Vec<(PathBuf, String)> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "ron"))
        .map(|p| {
            let text = std::fs::read_to_string(&p).unwrap();
            (p, text)
        })
        .collect();
    out.sort();
    assert!(out.len() >= 5, "the shipped studies are missing");
    out
}

/// Byte ranges of the tokens of a RON text: words and numbers, strings,
/// single punctuation characters.
fn tokens(s: &str) -> Vec<(usize, usize)> {
    let b = s.as_bytes();
    let mut out = vec![];
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        let start = i;
        if c.is_ascii_whitespace() {
            i += 1;
            continue;
        } else if c == b'"' {
            i += 1;
            while i < b.len() && b[i] != b'"' {
                i += if b[i] == b'\\' { 2 } else { 1 };
            }
            i = (i + 1).min(b.len());
        } else if c.is_ascii_alphanumeric() || c == b'_' || c == b'.' || c == b'-' || c == b'+' {
            while i < b.len() && (b[i].is_ascii_alphanumeric() || b"_.-+".contains(&b[i])) {
                i += 1;
            }
        } else {
            i += s[i..].chars().next().map(char::len_utf8).unwrap_or(1);
        }
        out.push((start, i));
    }
    out
}

const NUMBERS: &[&str] = &[
    "NaN",
    "inf",
    "-inf",
    "-0",
    "-0.0",
    "0",
    "1e308",
    "-1e308",
    "1e-320",
    "5e-324",
    "1000000",
    "1000000000",
    "18446744073709551615",
    "4294967295",
    "-1",
    "1e3000",
    "0x10",
    "1_000",
];
const STRINGS: &[&str] = &[
    "\"\"",
    "\".\"",
    "\"..\"",
    "\"../thesis.txt\"",
    "\"/abs/path.ron\"",
    "\"sub/h.ron\"",
    "\"名前\u{202e}🦀\"",
    "\"baseline\"",
    "\"grip.z_hz\"",
    "\"\\u{0}\"",
];

/// One mutation of `src`.
fn mutate(src: &str, rng: &mut ChaCha8Rng) -> String {
    let toks = tokens(src);
    if toks.is_empty() {
        return src.to_string();
    }
    let (a, b) = toks[rng.random_range(0..toks.len())];
    let tok = &src[a..b];
    let splice = |with: &str| format!("{}{with}{}", &src[..a], &src[b..]);
    match rng.random_range(0..10) {
        0 => splice(""),
        1 => splice(&format!("{tok} {tok}")),
        2 => {
            let (c, d) = toks[rng.random_range(0..toks.len())];
            if c >= b {
                format!("{}{}{}{}{}", &src[..a], &src[c..d], &src[b..c], tok, &src[d..])
            } else {
                splice(&src[c..d])
            }
        }
        3 | 4 => {
            // a number (of the file, or anywhere) replaced
            let nums: Vec<&(usize, usize)> = toks
                .iter()
                .filter(|(c, _)| src.as_bytes()[*c].is_ascii_digit() || src.as_bytes()[*c] == b'-')
                .collect();
            let &(c, d) = nums.choose(rng).copied().unwrap_or(&(a, b));
            format!("{}{}{}", &src[..c], NUMBERS.choose(rng).unwrap(), &src[d..])
        }
        5 => {
            let strs: Vec<&(usize, usize)> = toks.iter().filter(|(c, _)| src.as_bytes()[*c] == b'"').collect();
            let &(c, d) = strs.choose(rng).copied().unwrap_or(&(a, b));
            let with = if rng.random_bool(0.3) {
                format!("\"{}\"", "long-name-".repeat(rng.random_range(100..3000)))
            } else {
                STRINGS.choose(rng).unwrap().to_string()
            };
            format!("{}{with}{}", &src[..c], &src[d..])
        }
        6 => {
            // a huge sweep as a new variant
            let huge = [
                "LatinHypercube(dims: [LhsDim(path: \"grip.z_hz\", low: 60, high: 130)], samples: 2000000, seed: 1)",
                "Linear(path: \"grip.z_hz\", from: 60, to: 130, steps: 3000000)",
                "Grid([Linear(path: \"tip.hz\", from: 50, to: 150, steps: 100000), Values(path: \"grip.x_hz\", values: [1, 2, 3])])",
                "Morris(dims: [LhsDim(path: \"tip.hz\", low: 50, high: 150)], trajectories: 100000000, seed: 1)",
                "Sobol(dims: [LhsDim(path: \"tip.hz\", low: 50, high: 150)], n: 1048576, seed: 1)",
                "Log(path: \"grip.z_hz\", from: 1e-300, to: 1e300, steps: 18446744073709551615)",
                // bootstrap resamples size the analysis's memory and time (issue 32)
                "Morris(dims: [LhsDim(path: \"tip.hz\", low: 50, high: 150)], trajectories: 4, seed: 1, resamples: 1000000000)",
                "Morris(dims: [LhsDim(path: \"tip.hz\", low: 50, high: 150)], trajectories: 18446744073709551615, seed: 1, resamples: 18446744073709551615)",
                "Sobol(dims: [LhsDim(path: \"tip.hz\", low: 50, high: 150)], n: 1024, seed: 1, resamples: 10000000000)",
            ];
            let pick = huge.choose(rng).unwrap();
            match src.find("variants: [") {
                Some(p) => {
                    let q = p + "variants: [".len();
                    format!(
                        "{}Variant(name: \"huge\", sweep: Some({pick})), {}",
                        &src[..q],
                        &src[q..]
                    )
                }
                None => splice(pick),
            }
        }
        7 => {
            let mut at = rng.random_range(0..=src.len());
            while !src.is_char_boundary(at) {
                at -= 1;
            }
            src[..at].to_string()
        }
        8 => {
            let garbage: String = (0..rng.random_range(1..64))
                .map(|_| char::from_u32(rng.random_range(0..0x11_0000)).unwrap_or('\u{fffd}'))
                .collect();
            splice(&format!("{tok}{garbage}"))
        }
        _ => splice(&format!("{tok}{tok}{tok}")),
    }
}

/// What went wrong with one mutated source, if anything.
fn check_case(path: &Path, source: String) -> Result<(), String> {
    let t = Instant::now();
    let outcome = std::panic::catch_unwind(|| {
        let file = parse_study(path, source)?;
        let checked = check(file)?;
        check_inputs(&checked.plan).map(|_| ())
    });
    let took = t.elapsed();
    match outcome {
        Err(_) => Err("check panicked".into()),
        Ok(_) if took > CASE_BOUND => Err(format!("check took {took:?}, more than {CASE_BOUND:?}")),
        Ok(Err(e)) if e.to_string().is_empty() => Err("an empty error".into()),
        Ok(_) => Ok(()),
    }
}

fn env_number(name: &str, default: u64) -> u64 {
    std::env::var(name).ok().and_then(|v| v.parse().ok()).unwrap_or(default)
}

/// Peak resident memory of this process, bytes (Linux; 0 elsewhere).
fn peak_rss_bytes() -> u64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM:"))
                .and_then(|l| l.split_whitespace().nth(1)?.parse::<u64>().ok())
        })
        .map(|kb| kb * 1024)
        .unwrap_or(0)
}

#[test]
fn mutated_studies_never_panic_hang_or_blow_up_check() {
    let cases = env_number("MITIGATE_FUZZ_CASES", 300);
    let first_seed = env_number("MITIGATE_FUZZ_SEED", 0);
    let studies = studies();
    // the shipped files themselves pass
    for (path, text) in &studies {
        check_case(path, text.clone()).unwrap();
    }
    std::panic::set_hook(Box::new(|_| {}));
    let mut failures = vec![];
    for seed in first_seed..first_seed + cases {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let (path, text) = &studies[rng.random_range(0..studies.len())];
        let mut source = text.clone();
        for _ in 0..rng.random_range(1..=3) {
            source = mutate(&source, &mut rng);
        }
        if let Err(why) = check_case(path, source.clone()) {
            failures.push(format!(
                "seed {seed} ({}): {why}\n--- mutated source ---\n{source}\n---",
                path.display()
            ));
        }
    }
    let _ = std::panic::take_hook();
    assert!(
        failures.is_empty(),
        "{} of {cases} cases failed:\n{}",
        failures.len(),
        failures.join("\n")
    );
    let peak = peak_rss_bytes();
    assert!(peak < 4 << 30, "check's memory peaked at {} MB", peak >> 20);
}

#[test]
fn the_command_line_check_of_a_mutated_study_answers_cleanly() {
    let studies = studies();
    let (path, text) = &studies[0];
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let dir = tempfile::tempdir().unwrap();
    for k in 0..4 {
        let mutated = mutate(text, &mut rng);
        let p = dir.path().join(format!("mutated-{k}.ron"));
        std::fs::write(&p, &mutated).unwrap();
        let t = Instant::now();
        let out = common::mitigate().arg("check").arg(&p).output().unwrap();
        assert!(t.elapsed() < Duration::from_secs(10), "{}", path.display());
        let code = out.status.code();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(matches!(code, Some(0) | Some(2)), "exit {code:?}: {err}\n{mutated}");
        assert!(!err.contains("panicked"), "{err}\n{mutated}");
        if code == Some(2) {
            assert!(
                err.contains(&format!("mutated-{k}.ron")),
                "the error names no file: {err}"
            );
        }
    }
}
