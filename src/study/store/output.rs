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
//! The target is resolved once to a canonical path (its parent directory
//! canonicalised, the name kept), and the lock, the staging directory and the
//! swap all use that path, so `./x/../x` or `x/.` is the same target as `x`.
//!
//! The lock is an advisory lock on `.NAME.lock` beside the target, a file
//! that starts with [`LOCK_MARKER`] from the moment it is created; a second
//! run of the same target waits for the first to finish. A `.NAME.lock`
//! without the marker is the user's file: the target is refused and the file
//! left alone.
//!
//! What the upkeep cannot finish (a leftover kept, a wait for another run,
//! a restored report) is told as a [`Warning`] to the claim's [`Warn`].

use crate::study::store::names;
use crate::study::warning::{Warn, Warning};
use crate::study::StudyError;
use std::fs::File;
use std::path::{Path, PathBuf};

/// File created first in every staging directory; its presence proves the
/// directory was made by `mitigate`.
pub const STAGING_MARKER: &str = ".mitigate-staging";
/// File of a report that records what the report holds.
pub const MANIFEST: &str = names::MANIFEST;
/// Value of the manifest's `tool` field.
pub const TOOL: &str = "mitigate";

/// Default report directory of a study file.
pub fn default_report_dir(study: &Path) -> PathBuf {
    // a stem that is no directory name of its own (`..ron`, `.ron`) is `study`
    let stem = study
        .file_stem()
        .map(|s| s.to_string_lossy().to_string())
        .filter(|s| !s.is_empty() && s != "." && s != "..")
        .unwrap_or_else(|| "study".into());
    PathBuf::from("reports").join(stem)
}

/// The cache folder used when none is given: `.mitigate-cache` beside the study
/// file, so that every rerun of the study finds it, whatever its `--out`.
pub fn default_cache_dir(study: &Path) -> PathBuf {
    study
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_default()
        .join(".mitigate-cache")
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

/// Whether `name` is a file that mitigate writes into a report: a table or
/// document of the writer, a figure, the default calibrated-hands file, or
/// `hands`, the calibrated-hands file the study being written declares.
/// Only such names in a manifest let a run replace a report.
pub fn is_own_file(name: &str, hands: Option<&str>) -> bool {
    if name.is_empty() {
        return false;
    }
    names::is_report_file(name)
        || LEGACY_FILES.contains(&name)
        || name == names::CALIBRATED_HANDS
        || hands == Some(name)
}

/// What a lock file made by mitigate starts with.
pub const LOCK_MARKER: &[u8] = b"mitigate: lock of a report directory being written; removed when the run ends\n";

/// Longest report directory name: the staging (`.NAME.tmp-PID`) and swap
/// (`.NAME.old-PID`) siblings must still fit the file system's 255 bytes.
const MAX_NAME_BYTES: usize = 200;

/// A claimed, locked report target.
#[derive(Debug)]
pub struct Target {
    /// The canonical path of the report directory.
    out: PathBuf,
    parent: PathBuf,
    name: String,
    /// The calibrated-hands file the study declares.
    hands: Option<String>,
    /// Whether files the user edited since mitigate wrote them are replaced (`--force`).
    replace_edited: bool,
    lock_path: PathBuf,
    _lock: File,
    /// Told what the target's upkeep could not finish (a leftover kept).
    warn: Warn,
}

/// Opens and locks the lock file `path`, waiting for another holder. A new
/// lock file is created with [`LOCK_MARKER`] in it; an existing one is used
/// only when it carries the marker (a file of the user's that happens to
/// have the name is refused, untouched). The holder removes the file when it
/// is done, so a lock taken on a file that has meanwhile been removed or
/// replaced is retried on the current one.
fn lock_file(path: &Path, out: &Path, warn: &Warn) -> Result<File, StudyError> {
    use std::io::Write;
    use std::os::unix::fs::MetadataExt;
    let mut said = false;
    let mut unmarked_seen = 0u32;
    loop {
        let f = match File::options().create_new(true).write(true).open(path) {
            Ok(mut f) => {
                f.write_all(LOCK_MARKER).map_err(|e| werr(path, e))?;
                f
            }
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                let meta = match std::fs::symlink_metadata(path) {
                    Ok(m) => m,
                    Err(e) if e.kind() == std::io::ErrorKind::NotFound => continue,
                    Err(e) => return Err(werr(path, e)),
                };
                if !meta.is_file() {
                    return Err(refused(
                        out,
                        format!(
                            "{} exists and is not a lock file of mitigate; move it away; nothing was run or written",
                            path.display()
                        ),
                    ));
                }
                let content = match std::fs::read(path) {
                    Ok(c) => c,
                    Err(e) if e.kind() == std::io::ErrorKind::NotFound => continue,
                    Err(e) => return Err(werr(path, e)),
                };
                if content != LOCK_MARKER {
                    // another run may be between creating the file and writing the marker
                    if LOCK_MARKER.starts_with(&content) && unmarked_seen < 100 {
                        unmarked_seen += 1;
                        std::thread::sleep(std::time::Duration::from_millis(10));
                        continue;
                    }
                    return Err(refused(
                        out,
                        format!(
                            "{} exists and was not made by mitigate (it does not hold mitigate's lock marker); \
                             move it away or choose another --out; nothing was run or written",
                            path.display()
                        ),
                    ));
                }
                match File::options().write(true).open(path) {
                    Ok(f) => f,
                    Err(e) if e.kind() == std::io::ErrorKind::NotFound => continue,
                    Err(e) => return Err(werr(path, e)),
                }
            }
            Err(e) => return Err(werr(path, e)),
        };
        match f.try_lock() {
            Ok(()) => {}
            Err(std::fs::TryLockError::WouldBlock) => {
                if !said {
                    warn.say(Warning::WaitingForTarget { out: out.to_path_buf() });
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
        // removed while still held (so a waiting run retries on a new file),
        // and only while the path still names the file this run holds
        use std::os::unix::fs::MetadataExt;
        let ours = match (self._lock.metadata(), std::fs::symlink_metadata(&self.lock_path)) {
            (Ok(held), Ok(now)) => held.ino() == now.ino() && held.dev() == now.dev(),
            _ => false,
        };
        if ours {
            let _ = std::fs::remove_file(&self.lock_path);
        }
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
/// is empty, or is a complete mitigate report holding nothing else). `hands`
/// is the calibrated-hands file the study being written declares.
pub fn why_not_replaceable(dir: &Path, hands: Option<&str>) -> Option<String> {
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
    // a manifest is a claim, not a proof: only names mitigate writes count
    let claimed: Vec<(String, bool)> = listed
        .iter()
        .filter(|l| !is_own_file(l, hands))
        .map(|l| (l.clone(), true))
        .collect();
    if !claimed.is_empty() {
        return Some(format!(
            "its {MANIFEST} lists files mitigate does not write ({}); a manifest does not prove ownership, \
             so nothing is replaced: move those files away or choose another --out",
            sample(&claimed)
        ));
    }
    // the staging marker is still inside a report whose swap a killed run
    // did not finish (the next run of the target removes it)
    let foreign: Vec<String> = entries
        .iter()
        .filter(|(name, is_file)| !(*is_file && (listed.iter().any(|l| l == name) || name == STAGING_MARKER)))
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

/// Removes a directory mitigate proved its own by the file `proof` in it
/// (the staging marker, or a report's manifest), that file last: a kill
/// part-way leaves a directory that still proves itself, so the next run
/// of the target removes the rest.
fn remove_owned_dir(dir: &Path, proof: &str) -> std::io::Result<()> {
    for e in std::fs::read_dir(dir)? {
        let e = e?;
        if e.file_name() == proof {
            continue;
        }
        if e.file_type()?.is_dir() {
            std::fs::remove_dir_all(e.path())?;
        } else {
            std::fs::remove_file(e.path())?;
        }
    }
    match std::fs::remove_file(dir.join(proof)) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => return Err(e),
        _ => {}
    }
    std::fs::remove_dir(dir)
}

/// Whether `dir` holds a report of mitigate's (a manifest that says so).
pub fn is_mitigate_report(dir: &Path) -> bool {
    manifest_files(dir).is_ok()
}

/// The files a report's manifest says the report wrote (the manifest included).
/// The manifest in `dir` as JSON, or why there is none to read.
fn manifest_json(dir: &Path) -> Result<serde_json::Value, String> {
    let text = std::fs::read_to_string(dir.join(MANIFEST)).map_err(|_| format!("no readable {MANIFEST}"))?;
    serde_json::from_str(&text).map_err(|_| format!("{MANIFEST} is not JSON"))
}

fn manifest_files(dir: &Path) -> Result<Vec<String>, String> {
    let v = manifest_json(dir)?;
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

/// `p` made absolute and resolved component by component: every prefix
/// that exists is canonicalised (links, `.`), and `..` steps back from what
/// the path has reached so far, whether that exists or not. Two spellings of
/// one place give one path, created or not.
pub fn resolved(p: &Path) -> PathBuf {
    use std::path::Component;
    let abs = if p.is_absolute() {
        p.to_path_buf()
    } else {
        std::env::current_dir().unwrap_or_default().join(p)
    };
    let mut cur = PathBuf::new();
    for c in abs.components() {
        match c {
            Component::Prefix(_) | Component::RootDir => cur.push(c.as_os_str()),
            Component::CurDir => {}
            Component::ParentDir => {
                cur.pop();
            }
            Component::Normal(n) => {
                cur.push(n);
                if let Ok(real) = std::fs::canonicalize(&cur) {
                    cur = real;
                }
            }
        }
    }
    cur
}

/// `out` as one canonical path: its parent directory canonicalised (and
/// created when missing), its last component kept as the report's name.
/// Refuses a root, `.`/`..` and a name too long for the staging siblings.
fn resolve(out: &Path) -> Result<(PathBuf, PathBuf, String), StudyError> {
    use std::path::Component;
    let name = match out.components().next_back() {
        Some(Component::Normal(n)) => n.to_string_lossy().to_string(),
        _ => {
            return Err(refused(
                out,
                "give a directory name for the report, not a root, `.` or `..`".into(),
            ))
        }
    };
    if name.len() > MAX_NAME_BYTES {
        return Err(refused(
            out,
            format!(
                "the report directory's name has {} bytes; give at most {MAX_NAME_BYTES} \
                 (mitigate writes `.NAME.tmp-PID` beside it); nothing was run or written",
                name.len()
            ),
        ));
    }
    let given = out
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    // `..` after a missing directory is resolved, not created
    let parent = resolved(given);
    if std::fs::symlink_metadata(&parent).is_err() {
        std::fs::create_dir_all(&parent).map_err(|e| werr(given, e))?;
    }
    let parent = std::fs::canonicalize(&parent).map_err(|e| werr(given, e))?;
    if !parent.is_dir() {
        return Err(refused(
            out,
            format!("{} is not a directory; nothing was run or written", parent.display()),
        ));
    }
    Ok((parent.join(&name), parent, name))
}

/// Claims `out` as the target of a report: resolves it to one canonical
/// path, refuses (bad input, nothing written) anything the tool may not
/// replace, takes the target's lock (waiting for another run of the same
/// target) and deals with what killed runs of this target left behind.
/// `hands` is the calibrated-hands file the study declares (a name the
/// report may hold). Warnings (a wait for another run, a leftover kept)
/// are told to `warn`, as they happen.
/// A report whose files were edited since mitigate wrote them is refused
/// (they are the user's; see [`claim_replacing`]).
pub fn claim(out: &Path, hands: Option<&str>, warn: &Warn) -> Result<Target, StudyError> {
    claim_replacing(out, hands, false, warn)
}

/// The files of the report in `dir` whose content no longer matches the
/// digest its manifest recorded when mitigate wrote them: edited since, so
/// the user's. Empty for a directory that is no report, or a report of an
/// earlier mitigate that recorded no digests.
pub fn edited_files(dir: &Path) -> Vec<String> {
    let Ok(v) = manifest_json(dir) else {
        return vec![];
    };
    let Some(digests) = v.get("digests").and_then(|d| d.as_object()) else {
        return vec![];
    };
    digests
        .iter()
        .filter(|(name, want)| {
            let p = dir.join(name.as_str());
            // a file that is gone holds nothing to lose; one that cannot be read is not proven the same
            std::fs::symlink_metadata(&p).is_ok_and(|m| m.is_file())
                && crate::study::digest::sha256_file(&p).ok().as_deref() != want.as_str()
        })
        .map(|(name, _)| name.clone())
        .collect()
}

/// Refuses (unless `replace_edited`) a report at `out` holding files the
/// user edited since mitigate wrote them; `then` says what was done.
fn refuse_edited(out: &Path, replace_edited: bool, then: &str) -> Result<(), StudyError> {
    if replace_edited {
        return Ok(());
    }
    let edited = edited_files(out);
    if edited.is_empty() {
        return Ok(());
    }
    Err(refused(
        out,
        format!(
            "these of its files were changed since mitigate wrote them (their content no longer matches the digests \
             in its {MANIFEST}), so they are yours: {}. Copy what you need elsewhere, choose another --out, or give \
             --force to replace them; {then}",
            sample(&edited.into_iter().map(|n| (n, true)).collect::<Vec<_>>())
        ),
    ))
}

/// [`claim`], and with `replace_edited` a report whose files were edited
/// since mitigate wrote them is replaced as well (`--force`).
pub fn claim_replacing(
    out: &Path,
    hands: Option<&str>,
    replace_edited: bool,
    warn: &Warn,
) -> Result<Target, StudyError> {
    // refuse before creating anything
    if let Some(why) = why_not_replaceable(out, hands) {
        return Err(refused(out, format!("{why}; nothing was run or written")));
    }
    refuse_edited(out, replace_edited, "nothing was run or written")?;
    let (canonical, parent, name) = resolve(out)?;
    if let Some(why) = why_not_replaceable(&canonical, hands) {
        return Err(refused(out, format!("{why}; nothing was run or written")));
    }
    let lock_path = parent.join(format!(".{name}.lock"));
    let lock = lock_file(&lock_path, out, warn)?;
    // the target may have changed while we waited
    if let Some(why) = why_not_replaceable(&canonical, hands) {
        return Err(refused(out, format!("{why}; nothing was run or written")));
    }
    refuse_edited(&canonical, replace_edited, "nothing was run or written")?;
    let t = Target {
        out: canonical,
        parent,
        name,
        hands: hands.map(str::to_string),
        replace_edited,
        lock_path,
        _lock: lock,
        warn: warn.clone(),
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
    /// provably belong to mitigate, as (path, is a swapped-out report).
    fn leftovers(&self) -> Vec<(PathBuf, bool)> {
        let tmp = format!(".{}.tmp-", self.name);
        let old = format!(".{}.old-", self.name);
        let Ok(rd) = std::fs::read_dir(&self.parent) else {
            return vec![];
        };
        let pid_suffix = |n: &str, p: &str| {
            n.strip_prefix(p)
                .is_some_and(|s| !s.is_empty() && s.chars().all(|c| c.is_ascii_digit()))
        };
        let mut v: Vec<(PathBuf, bool)> = rd
            .filter_map(Result::ok)
            .filter(|e| e.file_type().map(|t| t.is_dir()).unwrap_or(false))
            .filter_map(|e| {
                let n = e.file_name().to_string_lossy().to_string();
                let p = e.path();
                if pid_suffix(&n, &tmp) && p.join(STAGING_MARKER).is_file() {
                    Some((p, false))
                } else if pid_suffix(&n, &old) && why_not_replaceable(&p, self.hands.as_deref()).is_none() {
                    Some((p, true))
                } else {
                    None
                }
            })
            .collect();
        v.sort();
        v
    }

    /// Removes the staging directories of killed runs. A run killed during
    /// the swap leaves the previous report in `.NAME.old-PID`: when the
    /// target is missing (killed between its two renames), the newest such
    /// report is put back in its place (said on stderr); swapped-out
    /// reports of a finished swap are removed. A run killed after its new
    /// report was moved into place left the staging marker in it: the
    /// marker is removed, which finishes that swap.
    fn clean_leftovers(&self) -> Result<(), StudyError> {
        let leftovers = self.leftovers();
        let mut restore = None;
        let in_place = self.out.join(STAGING_MARKER);
        if std::fs::symlink_metadata(&in_place).is_ok_and(|m| m.is_file()) {
            std::fs::remove_file(&in_place).map_err(|e| werr(&in_place, e))?;
        }
        if std::fs::symlink_metadata(&self.out).is_err() {
            restore = leftovers
                .iter()
                .filter(|(_, is_old)| *is_old)
                .max_by_key(|(p, _)| std::fs::metadata(p).and_then(|m| m.modified()).ok())
                .map(|(p, _)| p.clone());
        }
        if let Some(p) = &restore {
            std::fs::rename(p, &self.out).map_err(|e| werr(p, e))?;
            self.warn.say(Warning::ReportRestored {
                from: p.clone(),
                to: self.out.clone(),
            });
        }
        for (p, is_old) in leftovers.iter().filter(|(p, _)| Some(p) != restore.as_ref()) {
            // a leftover that cannot be removed does not block this run
            let proof = if *is_old { MANIFEST } else { STAGING_MARKER };
            if let Err(e) = remove_owned_dir(p, proof) {
                self.warn.say(Warning::LeftoverKept {
                    path: p.clone(),
                    error: e.to_string(),
                });
            }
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
    /// When the new report cannot be moved in, the previous one is put back;
    /// if even that fails, the error says where it is.
    ///
    /// The staging marker stays in the new report until it is in place, so
    /// that whatever a kill at any point leaves is recognised by the next
    /// run of the target ([`Target::clean_leftovers`]): before the first
    /// rename, a marked staging directory; between the two, a missing
    /// target, the previous report in `.NAME.old-PID` (put back) and the
    /// marked staging directory (removed); after the second, the new report
    /// with the marker in it (removed) beside the previous one (removed).
    pub fn commit(mut self) -> Result<PathBuf, StudyError> {
        let out = &self.target.out;
        if let Some(why) = why_not_replaceable(out, self.target.hands.as_deref()) {
            return Err(refused(
                out,
                format!("{why} (it changed while the study ran); the previous content is untouched"),
            ));
        }
        // a file edited while the study ran is the user's too
        refuse_edited(
            out,
            self.target.replace_edited,
            "they were edited while the study ran; the previous content is untouched (the runs are in the cache)",
        )?;
        let old = self
            .target
            .parent
            .join(format!(".{}.old-{}", self.target.name, std::process::id()));
        let had_old = std::fs::symlink_metadata(out).is_ok();
        if had_old {
            std::fs::rename(out, &old).map_err(|e| werr(out, e))?;
        }
        if let Err(e) = std::fs::rename(&self.dir, out) {
            if had_old {
                if let Err(back) = std::fs::rename(&old, out) {
                    return Err(werr(
                        out,
                        format!(
                            "{e}; the previous report could not be put back ({back}) and is kept in {}: \
                             move it back by hand (the next run of this target restores it)",
                            old.display()
                        ),
                    ));
                }
            }
            return Err(werr(out, format!("{e}; the previous report is untouched")));
        }
        self.committed = true;
        let marker = out.join(STAGING_MARKER);
        if let Err(e) = std::fs::remove_file(&marker) {
            // the report is whole and the next run of the target removes it
            self.target.warn.say(Warning::MarkerKept {
                path: marker.clone(),
                error: e.to_string(),
            });
        }
        if had_old {
            // the new report is in place: a previous one that cannot be
            // removed is said, not an error (the next run tries again)
            if let Err(e) = remove_owned_dir(&old, MANIFEST) {
                self.target.warn.say(Warning::PreviousReportKept {
                    path: old.clone(),
                    error: e.to_string(),
                });
            }
        }
        Ok(out.clone())
    }
}

impl Drop for Staging<'_> {
    fn drop(&mut self) {
        if !self.committed {
            let _ = remove_owned_dir(&self.dir, STAGING_MARKER);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn why_not_replaceable_t(dir: &Path) -> Option<String> {
        why_not_replaceable(dir, None)
    }

    fn report_in(dir: &Path, extra: &[&str]) {
        std::fs::create_dir_all(dir).unwrap();
        std::fs::write(dir.join("report.md"), "# r").unwrap();
        std::fs::write(dir.join(MANIFEST), r#"{"tool":"mitigate","files":["report.md"]}"#).unwrap();
        for e in extra {
            std::fs::write(dir.join(e), "x").unwrap();
        }
    }

    #[test]
    fn a_report_file_edited_since_it_was_written_is_not_replaced_without_force() {
        let d = tempfile::tempdir().unwrap();
        let r = d.path().join("r");
        std::fs::create_dir_all(&r).unwrap();
        std::fs::write(r.join("report.md"), "# r").unwrap();
        let digest = crate::study::digest::sha256_hex(b"# r");
        std::fs::write(
            r.join(MANIFEST),
            format!(r#"{{"tool":"mitigate","files":["report.md"],"digests":{{"report.md":"{digest}"}}}}"#),
        )
        .unwrap();
        assert!(edited_files(&r).is_empty());
        drop(claim(&r, None, &Warn::default()).unwrap());
        std::fs::write(r.join("report.md"), "# r\n\nmy notes").unwrap();
        assert_eq!(edited_files(&r), ["report.md"]);
        let e = claim(&r, None, &Warn::default()).unwrap_err().to_string();
        assert!(e.contains("report.md") && e.contains("--force"), "{e}");
        assert_eq!(std::fs::read_to_string(r.join("report.md")).unwrap(), "# r\n\nmy notes");
        drop(claim_replacing(&r, None, true, &Warn::default()).unwrap());
    }

    #[test]
    fn only_empty_dirs_and_pure_reports_are_replaceable() {
        let d = tempfile::tempdir().unwrap();
        assert!(why_not_replaceable_t(&d.path().join("new")).is_none());
        let empty = d.path().join("empty");
        std::fs::create_dir(&empty).unwrap();
        assert!(why_not_replaceable_t(&empty).is_none());
        let r = d.path().join("r");
        report_in(&r, &[]);
        assert!(why_not_replaceable_t(&r).is_none());
        let r2 = d.path().join("r2");
        report_in(&r2, &["thesis.txt"]);
        assert!(why_not_replaceable_t(&r2).unwrap().contains("thesis.txt"));
        let f = d.path().join("file");
        std::fs::write(&f, "x").unwrap();
        assert!(why_not_replaceable_t(&f).unwrap().contains("file"));
        let legacy = d.path().join("legacy");
        std::fs::create_dir(&legacy).unwrap();
        std::fs::write(legacy.join(MANIFEST), r#"{"tool":"mitigate"}"#).unwrap();
        std::fs::write(legacy.join("runs.csv"), "x").unwrap();
        assert!(why_not_replaceable_t(&legacy).is_none());
        std::fs::write(legacy.join("notes.txt"), "x").unwrap();
        assert!(why_not_replaceable_t(&legacy).is_some());
        let foreign = d.path().join("docs");
        std::fs::create_dir(&foreign).unwrap();
        std::fs::write(foreign.join("manifest.json"), r#"{"tool":"other","files":[]}"#).unwrap();
        assert!(why_not_replaceable_t(&foreign)
            .unwrap()
            .contains("not a mitigate report"));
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
        let t = claim(&out, None, &Warn::default()).unwrap();
        assert!(!staged.exists() && !old.exists());
        assert!(users.join("mine.txt").exists());
        let s = t.stage().unwrap();
        std::fs::write(s.dir().join("report.md"), "x").unwrap();
        assert_eq!(s.files().unwrap(), vec!["report.md".to_string()]);
        s.commit().unwrap();
        assert!(out.join("report.md").exists() && !out.join(STAGING_MARKER).exists());
    }

    /// A staging directory with the marker and a report in it, as a run
    /// killed during its swap leaves it.
    fn staged_report(dir: &Path) {
        report_in(dir, &[]);
        std::fs::write(dir.join(STAGING_MARKER), "").unwrap();
    }

    #[test]
    fn a_swap_killed_at_any_point_is_recognised_by_the_next_run() {
        // killed before the first rename: the marked staging directory goes
        let d = tempfile::tempdir().unwrap();
        let out = d.path().join("rep");
        report_in(&out, &[]);
        let staged = d.path().join(".rep.tmp-4242");
        staged_report(&staged);
        drop(claim(&out, None, &Warn::default()).unwrap());
        assert!(!staged.exists() && out.join("report.md").exists());

        // killed between the renames: the previous report is put back, the
        // staging directory removed
        let d = tempfile::tempdir().unwrap();
        let out = d.path().join("rep");
        let old = d.path().join(".rep.old-4242");
        report_in(&old, &[]);
        std::fs::write(old.join("report.md"), "# previous").unwrap();
        let staged = d.path().join(".rep.tmp-4242");
        staged_report(&staged);
        let (warn, told) = crate::study::warning::kept();
        drop(claim(&out, None, &warn).unwrap());
        assert_eq!(std::fs::read_to_string(out.join("report.md")).unwrap(), "# previous");
        // the restore is told as a warning value, not printed
        assert!(
            matches!(told.lock().unwrap().as_slice(), [Warning::ReportRestored { .. }]),
            "{told:?}"
        );
        assert!(!staged.exists() && !old.exists());

        // killed after the new report is in place: its marker and the
        // previous report go, the new report stays and can be replaced
        let d = tempfile::tempdir().unwrap();
        let out = d.path().join("rep");
        staged_report(&out);
        assert!(
            why_not_replaceable(&out, None).is_none(),
            "a marker in a report is ours"
        );
        let old = d.path().join(".rep.old-4242");
        report_in(&old, &[]);
        let t = claim(&out, None, &Warn::default()).unwrap();
        assert!(!out.join(STAGING_MARKER).exists() && out.join("report.md").exists());
        assert!(!old.exists());
        // a commit leaves no marker in the report and nothing beside it
        let s = t.stage().unwrap();
        std::fs::write(s.dir().join("report.md"), "# new").unwrap();
        std::fs::write(s.dir().join(MANIFEST), r#"{"tool":"mitigate","files":["report.md"]}"#).unwrap();
        s.commit().unwrap();
        drop(t);
        let left: Vec<_> = std::fs::read_dir(d.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(left, vec![std::ffi::OsString::from("rep")]);
        assert!(!out.join(STAGING_MARKER).exists());
        // a marker does not make a directory of the user's replaceable
        let users = d.path().join("users");
        std::fs::create_dir(&users).unwrap();
        std::fs::write(users.join(STAGING_MARKER), "").unwrap();
        std::fs::write(users.join("thesis.txt"), "").unwrap();
        assert!(why_not_replaceable(&users, None).is_some());
    }

    #[test]
    fn a_manifest_names_only_files_mitigate_writes() {
        let d = tempfile::tempdir().unwrap();
        let r = d.path().join("r");
        std::fs::create_dir(&r).unwrap();
        std::fs::write(r.join("thesis.txt"), "x").unwrap();
        std::fs::write(r.join(MANIFEST), r#"{"tool":"mitigate","files":["thesis.txt"]}"#).unwrap();
        let why = why_not_replaceable(&r, None).unwrap();
        assert!(why.contains("thesis.txt") && why.contains("does not write"), "{why}");
        // the study's own hands file and the figures are mitigate's
        for (name, hands) in [
            ("my-hands.ron", Some("my-hands.ron")),
            ("pareto.svg", None),
            ("spectra_z.png", None),
            ("calibrated-hands.ron", None),
        ] {
            std::fs::write(r.join(name), "x").unwrap();
            let files = format!(r#"{{"tool":"mitigate","files":["{name}"]}}"#);
            std::fs::write(r.join(MANIFEST), files).unwrap();
            std::fs::remove_file(r.join("thesis.txt")).ok();
            assert!(why_not_replaceable(&r, hands).is_none(), "{name}");
            std::fs::remove_file(r.join(name)).unwrap();
        }
        assert!(!is_own_file("my-hands.ron", None));
        assert!(!is_own_file("../x", Some("x")));
        assert!(!is_own_file("pareto.txt", None));
        assert!(!is_own_file("", None));
    }

    #[test]
    fn the_lock_is_ours_or_refused() {
        let d = tempfile::tempdir().unwrap();
        let out = d.path().join("rep");
        let lock = d.path().join(".rep.lock");
        std::fs::write(&lock, "user").unwrap();
        let e = claim(&out, None, &Warn::default()).unwrap_err().to_string();
        assert!(e.contains("not made by mitigate"), "{e}");
        assert_eq!(std::fs::read_to_string(&lock).unwrap(), "user");
        std::fs::remove_file(&lock).unwrap();
        {
            let _t = claim(&out, None, &Warn::default()).unwrap();
            assert_eq!(std::fs::read(&lock).unwrap(), LOCK_MARKER);
        }
        assert!(!lock.exists());
        // a lock file left by a killed run (it has the marker) is reused
        std::fs::write(&lock, LOCK_MARKER).unwrap();
        drop(claim(&out, None, &Warn::default()).unwrap());
        assert!(!lock.exists());
    }

    #[test]
    fn targets_resolve_to_one_canonical_path() {
        let d = tempfile::tempdir().unwrap();
        let x = d.path().join("x");
        std::fs::create_dir(&x).unwrap();
        let t = claim(&x.join("..").join("x"), None, &Warn::default()).unwrap();
        assert_eq!(t.path(), std::fs::canonicalize(&x).unwrap());
        drop(t);
        let t = claim(&x.join("."), None, &Warn::default()).unwrap();
        assert_eq!(t.path(), std::fs::canonicalize(&x).unwrap());
        drop(t);
        for bad in [Path::new("/"), Path::new("."), &x.join("..")] {
            assert!(claim(bad, None, &Warn::default()).is_err(), "{}", bad.display());
        }
        let long = d.path().join("n".repeat(MAX_NAME_BYTES + 1));
        assert!(claim(&long, None, &Warn::default())
            .unwrap_err()
            .to_string()
            .contains("bytes"));
    }
}
