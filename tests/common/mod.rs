//! Helpers shared by the CLI test files (each test file uses a subset).
#![allow(dead_code)]

use assert_cmd::Command;
use std::path::Path;

/// The `mitigate` binary under test.
pub fn mitigate() -> Command {
    Command::cargo_bin("mitigate").unwrap()
}

pub fn stderr_of(a: &assert_cmd::assert::Assert) -> String {
    String::from_utf8_lossy(&a.get_output().stderr).to_string()
}

pub fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// `mitigate run STUDY --out OUT --quiet --no-cache`.
pub fn run_fresh(study: impl AsRef<std::ffi::OsStr>, out: impl AsRef<std::ffi::OsStr>) -> assert_cmd::assert::Assert {
    mitigate()
        .arg("run")
        .arg(study)
        .arg("--out")
        .arg(out)
        .args(["--quiet", "--no-cache"])
        .assert()
}
