//! The report directory as a target the tool may write: claimed before any
//! run starts, locked against concurrent runs, assembled in a staging
//! sibling and swapped into place at the end.
//!
//! The tool deletes or replaces only what it can prove it created:
//! - an existing target directory only when it is empty, or when its
//!   `manifest.json` says `"tool": "mitigate"` and lists every entry of the
//!   directory among the files that report wrote (anything else, a regular
//!   file or a link at the target included, is refused before any run);
//! - staging (`.NAME.tmp-PID`) and swap (`.NAME.old-PID`) siblings of the
//!   same target left by a killed run, and only under the target's lock and
//!   when they carry the staging marker or are a proven report themselves.
//!
//! The lock is an advisory lock on `.NAME.lock` beside the target; a second
//! run of the same target waits for the first to finish.

use super::StudyError;
use std::fs::File;
use std::path::{Path, PathBuf};

/// File created first in every staging directory; its presence proves the
/// directory was made by `mitigate`.
pub const STAGING_MARKER: &str = ".mitigate-staging";
/// File of a report that records what the report holds.
pub const MANIFEST: &str = "manifest.json";
/// Value of the manifest's `tool` field.
pub const TOOL: &str = "mitigate";

/// Default report directory of a study file.
pub fn default_report_dir(study: &Path) -> PathBuf {
    let stem = study
        .file_stem()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_else(|| "study".into());
    PathBuf::from("reports").join(stem)
}

/// The cache folder used when none is given.
pub fn default_cache_dir(report_dir: &Path) -> PathBuf {
    report_dir
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_default()
        .join(".cache")
}

/// The files a report of the first version (whose manifest has no file
/// list) may hold.
const LEGACY_FILES: [&str; 19] = [
    "results.json",
    "runs.csv",
    "runs.parquet",
    "ranking.csv",
    "validation.csv",
    "calibration.csv",
    "calibrated-hands.ron",
    "report.md",
    "report.html",
    "spectra_x.png",
    "spectra_x.svg",
    "spectra_y.png",
    "spectra_y.svg",
    "spectra_z.png",
    "spectra_z.svg",
    "reductions.png",
    "reductions.svg",
    "bands.png",
    "bands.svg",
];

/// A claimed, locked report target.
#[derive(Debug)]
pub struct Target {
    out: PathBuf,
    parent: PathBuf,
    name: String,
    lock_path: PathBuf,
    _lock: File,
}

/// Opens and locks `path`, waiting for another holder. The holder removes
/// the file when it is done, so a lock taken on a file that has meanwhile
/// been removed or replaced is retried on the current one.
fn lock_file(path: &Path, out: &Path) -> Result<File, StudyError> {
    use std::os::unix::fs::MetadataExt;
    let mut said = false;
    loop {
        let f = File::options()
            .create(true)
            .truncate(false)
            .write(true)
            .open(path)
            .map_err(|e| werr(path, e))?;
        match f.try_lock() {
            Ok(()) => {}
            Err(std::fs::TryLockError::WouldBlock) => {
                if !said {
                    eprintln!(
                        "waiting: another mitigate run is writing {}; this run continues when it has finished",
                        out.display()
                    );
                    said = true;
                }
                f.lock().map_err(|e| werr(path, e))?;
            }
            Err(std::fs::TryLockError::Error(e)) => return Err(werr(path, e)),
        }
        let held = f.metadata().map_err(|e| werr(path, e))?;
        match std::fs::metadata(path) {
            Ok(now) if now.ino() == held.ino() && now.dev() == held.dev() => return Ok(f),
            _ => continue,
        }
    }
}

impl Drop for Target {
    fn drop(&mut self) {
        // removed while still held, so a waiting run retries on a new file
        let _ = std::fs::remove_file(&self.lock_path);
    }
}

/// An open staging directory of a target.
#[derive(Debug)]
pub struct Staging<'a> {
    target: &'a Target,
    dir: PathBuf,
    committed: bool,
}

fn refused(path: &Path, reason: String) -> StudyError {
    StudyError::Refused {
        path: path.display().to_string(),
        reason,
    }
}

fn werr(path: &Path, e: impl std::fmt::Display) -> StudyError {
    StudyError::Write {
        path: path.display().to_string(),
        message: e.to_string(),
    }
}

/// Why `dir` may not be replaced, or `None` when it may (it does not exist,
/// is empty, or is a complete mitigate report holding nothing else).
pub fn why_not_replaceable(dir: &Path) -> Option<String> {
    let meta = match std::fs::symlink_metadata(dir) {
        Ok(m) => m,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return None,
        Err(e) => return Some(format!("cannot inspect it ({e})")),
    };
    if meta.file_type().is_symlink() {
        return Some("it is a symbolic link; give the path of a new or report directory".into());
    }
    if !meta.is_dir() {
        return Some("it is a file, not a report directory; give a new directory path".into());
    }
    let entries = match list_entries(dir) {
        Ok(e) => e,
        Err(e) => return Some(format!("cannot list it ({e})")),
    };
    if entries.is_empty() {
        return None;
    }
    let listed = match manifest_files(dir) {
        Ok(files) => files,
        Err(why) => {
            return Some(format!(
                "it is not a mitigate report ({why}) and holds {}",
                sample(&entries)
            ))
        }
    };
    let foreign: Vec<String> = entries
        .iter()
        .filter(|(name, is_file)| !(*is_file && listed.iter().any(|l| l == name)))
        .map(|(n, _)| n.clone())
        .collect();
    if foreign.is_empty() {
        None
    } else {
        Some(format!(
            "it is a mitigate report but also holds what the report did not write: {}",
            sample(&foreign.into_iter().map(|n| (n, true)).collect::<Vec<_>>())
        ))
    }
}

fn sample(entries: &[(String, bool)]) -> String {
    let names: Vec<&str> = entries.iter().take(5).map(|(n, _)| n.as_str()).collect();
    let more = entries.len().saturating_sub(5);
    if more > 0 {
        format!("{} and {more} more", names.join(", "))
    } else {
        names.join(", ")
    }
}

/// Entries of a directory as (name, is a regular file), sorted.
fn list_entries(dir: &Path) -> std::io::Result<Vec<(String, bool)>> {
    let mut v = Vec::new();
    for e in std::fs::read_dir(dir)? {
        let e = e?;
        let ft = e.file_type()?;
        v.push((e.file_name().to_string_lossy().to_string(), ft.is_file()));
    }
    v.sort();
    Ok(v)
}

/// The files a report's manifest says the report wrote (the manifest included).
fn manifest_files(dir: &Path) -> Result<Vec<String>, String> {
    let text = std::fs::read_to_string(dir.join(MANIFEST)).map_err(|_| format!("no readable {MANIFEST}"))?;
    let v: serde_json::Value = serde_json::from_str(&text).map_err(|_| format!("{MANIFEST} is not JSON"))?;
    if v.get("tool").and_then(|t| t.as_str()) != Some(TOOL) {
        return Err(format!("{MANIFEST} was not written by mitigate"));
    }
    let mut out: Vec<String> = match v.get("files").and_then(|f| f.as_array()) {
        Some(files) => files.iter().filter_map(|f| f.as_str().map(str::to_string)).collect(),
        // a report of mitigate 0.1 before manifests listed their files:
        // the files that version wrote
        None => LEGACY_FILES.iter().map(|f| f.to_string()).collect(),
    };
    out.push(MANIFEST.into());
    Ok(out)
}

/// Claims `out` as the target of a report: refuses (bad input, nothing
/// written) anything the tool may not replace, takes the target's lock
/// (waiting for another run of the same target) and removes what killed
/// runs of this target left behind.
pub fn claim(out: &Path) -> Result<Target, StudyError> {
    let name = out
        .file_name()
        .map(|s| s.to_string_lossy().to_string())
        .filter(|n| n != "." && n != "..")
        .ok_or_else(|| refused(out, "give a directory name for the report, not a root or `.`".into()))?;
    // refuse before creating anything
    if let Some(why) = why_not_replaceable(out) {
        return Err(refused(out, format!("{why}; nothing was run or written")));
    }
    let parent = out
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."))
        .to_path_buf();
    std::fs::create_dir_all(&parent).map_err(|e| werr(&parent, e))?;
    let lock_path = parent.join(format!(".{name}.lock"));
    let lock = lock_file(&lock_path, out)?;
    // the target may have changed while we waited
    if let Some(why) = why_not_replaceable(out) {
        return Err(refused(out, format!("{why}; nothing was run or written")));
    }
    let t = Target {
        out: out.to_path_buf(),
        parent,
        name,
        lock_path,
        _lock: lock,
    };
    t.clean_leftovers()?;
    Ok(t)
}

impl Target {
    /// The report directory.
    pub fn path(&self) -> &Path {
        &self.out
    }

    /// Staging and swap siblings left by killed runs of this target that
    /// provably belong to mitigate.
    fn leftovers(&self) -> Vec<PathBuf> {
        let tmp = format!(".{}.tmp-", self.name);
        let old = format!(".{}.old-", self.name);
        let Ok(rd) = std::fs::read_dir(&self.parent) else {
            return vec![];
        };
        let mut v: Vec<PathBuf> = rd
            .filter_map(Result::ok)
            .filter(|e| e.file_type().map(|t| t.is_dir()).unwrap_or(false))
            .filter(|e| {
                let n = e.file_name().to_string_lossy().to_string();
                let pid_suffix = |p: &str| {
                    n.strip_prefix(p)
                        .is_some_and(|s| !s.is_empty() && s.chars().all(|c| c.is_ascii_digit()))
                };
                pid_suffix(&tmp) || pid_suffix(&old)
            })
            .map(|e| e.path())
            .filter(|p| p.join(STAGING_MARKER).is_file() || why_not_replaceable(p).is_none())
            .collect();
        v.sort();
        v
    }

    fn clean_leftovers(&self) -> Result<(), StudyError> {
        for p in self.leftovers() {
            std::fs::remove_dir_all(&p).map_err(|e| werr(&p, e))?;
        }
        Ok(())
    }

    /// Opens a fresh staging directory beside the target.
    pub fn stage(&self) -> Result<Staging<'_>, StudyError> {
        let dir = self.parent.join(format!(".{}.tmp-{}", self.name, std::process::id()));
        std::fs::create_dir(&dir).map_err(|e| werr(&dir, e))?;
        let marker = dir.join(STAGING_MARKER);
        std::fs::write(&marker, b"a report being written by mitigate\n").map_err(|e| werr(&marker, e))?;
        Ok(Staging {
            target: self,
            dir,
            committed: false,
        })
    }
}

impl Staging<'_> {
    /// Where the report's files are written.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Names of the files written so far (without the marker), sorted.
    pub fn files(&self) -> Result<Vec<String>, StudyError> {
        let mut v: Vec<String> = list_entries(&self.dir)
            .map_err(|e| werr(&self.dir, e))?
            .into_iter()
            .map(|(n, _)| n)
            .filter(|n| n != STAGING_MARKER)
            .collect();
        v.sort();
        Ok(v)
    }

    /// Moves the finished report into place, replacing the previous report.
    pub fn commit(mut self) -> Result<PathBuf, StudyError> {
        let out = &self.target.out;
        if let Some(why) = why_not_replaceable(out) {
            return Err(refused(
                out,
                format!("{why} (it changed while the study ran); the previous content is untouched"),
            ));
        }
        let marker = self.dir.join(STAGING_MARKER);
        std::fs::remove_file(&marker).map_err(|e| werr(&marker, e))?;
        let old = self
            .target
            .parent
            .join(format!(".{}.old-{}", self.target.name, std::process::id()));
        let had_old = out.exists();
        if had_old {
            std::fs::rename(out, &old).map_err(|e| werr(out, e))?;
        }
        if let Err(e) = std::fs::rename(&self.dir, out) {
            if had_old {
                let _ = std::fs::rename(&old, out);
            }
            return Err(werr(out, e));
        }
        self.committed = true;
        if had_old {
            std::fs::remove_dir_all(&old).map_err(|e| werr(&old, e))?;
        }
        Ok(out.clone())
    }
}

impl Drop for Staging<'_> {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_dir_all(&self.dir);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn report_in(dir: &Path, extra: &[&str]) {
        std::fs::create_dir_all(dir).unwrap();
        std::fs::write(dir.join("report.md"), "# r").unwrap();
        std::fs::write(dir.join(MANIFEST), r#"{"tool":"mitigate","files":["report.md"]}"#).unwrap();
        for e in extra {
            std::fs::write(dir.join(e), "x").unwrap();
        }
    }

    #[test]
    fn only_empty_dirs_and_pure_reports_are_replaceable() {
        let d = tempfile::tempdir().unwrap();
        assert!(why_not_replaceable(&d.path().join("new")).is_none());
        let empty = d.path().join("empty");
        std::fs::create_dir(&empty).unwrap();
        assert!(why_not_replaceable(&empty).is_none());
        let r = d.path().join("r");
        report_in(&r, &[]);
        assert!(why_not_replaceable(&r).is_none());
        let r2 = d.path().join("r2");
        report_in(&r2, &["thesis.txt"]);
        assert!(why_not_replaceable(&r2).unwrap().contains("thesis.txt"));
        let f = d.path().join("file");
        std::fs::write(&f, "x").unwrap();
        assert!(why_not_replaceable(&f).unwrap().contains("file"));
        let legacy = d.path().join("legacy");
        std::fs::create_dir(&legacy).unwrap();
        std::fs::write(legacy.join(MANIFEST), r#"{"tool":"mitigate"}"#).unwrap();
        std::fs::write(legacy.join("runs.csv"), "x").unwrap();
        assert!(why_not_replaceable(&legacy).is_none());
        std::fs::write(legacy.join("notes.txt"), "x").unwrap();
        assert!(why_not_replaceable(&legacy).is_some());
        let foreign = d.path().join("docs");
        std::fs::create_dir(&foreign).unwrap();
        std::fs::write(foreign.join("manifest.json"), r#"{"tool":"other","files":[]}"#).unwrap();
        assert!(why_not_replaceable(&foreign).unwrap().contains("not a mitigate report"));
    }

    #[test]
    fn leftovers_are_removed_only_when_proven() {
        let d = tempfile::tempdir().unwrap();
        let out = d.path().join("rep");
        let staged = d.path().join(".rep.tmp-123");
        std::fs::create_dir(&staged).unwrap();
        std::fs::write(staged.join(STAGING_MARKER), "").unwrap();
        let old = d.path().join(".rep.old-77");
        report_in(&old, &[]);
        let users = d.path().join(".rep.tmp-9");
        std::fs::create_dir(&users).unwrap();
        std::fs::write(users.join("mine.txt"), "").unwrap();
        let t = claim(&out).unwrap();
        assert!(!staged.exists() && !old.exists());
        assert!(users.join("mine.txt").exists());
        let s = t.stage().unwrap();
        std::fs::write(s.dir().join("report.md"), "x").unwrap();
        assert_eq!(s.files().unwrap(), vec!["report.md".to_string()]);
        s.commit().unwrap();
        assert!(out.join("report.md").exists() && !out.join(STAGING_MARKER).exists());
    }
}
