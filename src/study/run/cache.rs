//! Run cache: one zstd-compressed record per finished run
//! (`<hash>.json.zst`), keyed by the run's content hash, written atomically
//! (temporary file, fsync, rename) the moment the run finishes. A record is
//! a JSON header line (hash, model version, checksum, the result without
//! its spectra, the spectra's bin spacing and length per axis) followed by
//! the spectra as little-endian f64 — exact, and about half the size of the
//! same numbers as JSON text. The checksum covers the result and the
//! spectra; a record that does not parse or whose checksum is wrong is
//! reported and recomputed.

use crate::metrics::{Spectra, Spectrum};
use crate::study::digest::hex;
use crate::study::run::result::{RunResult, MODEL_VERSION};
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::io::Write;
use std::sync::atomic::{AtomicU64, Ordering};

static STORE_SEQ: AtomicU64 = AtomicU64::new(0);

/// File ending of a cache record.
pub const RECORD_EXT: &str = "json.zst";
use std::path::{Path, PathBuf};

/// A cache folder.
#[derive(Debug, Clone)]
pub struct Cache {
    dir: PathBuf,
}

/// What a lookup found.
#[derive(Debug)]
pub enum Lookup {
    Hit(Box<RunResult>),
    Miss,
    Corrupt(String),
}

#[derive(Serialize, Deserialize)]
struct Record {
    hash: String,
    model_version: String,
    checksum: String,
    /// The result as JSON, without its spectra.
    payload: String,
    /// Bin spacing (Hz) and number of bins of the x, y, z spectra that follow the header.
    spectra: Option<[(f64, usize); 3]>,
    /// The checksum sealed under the user's key (`digest::user_key`), as
    /// `KEY_ID:HMAC`: a record edited with its checksum recomputed is not
    /// served. `None` where no key could be had.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    seal: Option<String>,
}

/// A record's seal of `checksum` under `key`.
fn seal_of(key: &crate::study::digest::UserKey, checksum: &str) -> String {
    format!("{}:{}", key.id, key.seal(checksum.as_bytes()))
}

fn spectra_bytes(s: &Spectra) -> Vec<u8> {
    [&s.x, &s.y, &s.z]
        .iter()
        .flat_map(|a| a.amplitude.iter().flat_map(|v| v.to_le_bytes()))
        .collect()
}

fn spectra_from(meta: [(f64, usize); 3], bytes: &[u8]) -> Option<Spectra> {
    let total: usize = meta.iter().map(|m| m.1).sum();
    if bytes.len() != 8 * total {
        return None;
    }
    let mut values = bytes
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes")));
    let [x, y, z] = meta.map(|(df, n)| Spectrum {
        df,
        amplitude: values.by_ref().take(n).collect(),
    });
    Some(Spectra { x, y, z })
}

/// Whether `name` is a cache record's file name: 64 lowercase hex digits
/// (a run's hash) and [`RECORD_EXT`] (or `json`, an uncompressed record of
/// an earlier version).
pub fn is_record_name(name: &str) -> bool {
    let hash = name
        .strip_suffix(&format!(".{RECORD_EXT}"))
        .or_else(|| name.strip_suffix(".json"));
    hash.is_some_and(is_hash)
}

fn is_hash(s: &str) -> bool {
    s.len() == 64 && s.bytes().all(|b| b.is_ascii_digit() || (b'a'..=b'f').contains(&b))
}

/// The process id of a cache temporary's name (`.HASH.PID-N.tmp`, written
/// by [`Cache::store`]), or `None` for any other name.
pub fn temporary_pid(name: &str) -> Option<u32> {
    let rest = name.strip_prefix('.')?.strip_suffix(".tmp")?;
    let (hash, tail) = rest.split_once('.')?;
    let (pid, seq) = tail.split_once('-')?;
    let digits = |t: &str| !t.is_empty() && t.bytes().all(|b| b.is_ascii_digit());
    if !is_hash(hash) || !digits(pid) || !digits(seq) {
        return None;
    }
    pid.parse().ok()
}

impl Cache {
    /// Opens (creating when missing) the cache folder `dir` and removes the
    /// temporaries that runs killed while storing left behind: those whose
    /// process is gone. A live process's temporary is never touched (nor
    /// one with this process's id: another thread may be storing it).
    pub fn new(dir: impl Into<PathBuf>) -> std::io::Result<Self> {
        let dir = dir.into();
        std::fs::create_dir_all(&dir)?;
        let c = Self { dir };
        c.remove_stale_temporaries();
        Ok(c)
    }

    /// Removes the temporaries of dead processes (see [`Cache::new`]);
    /// returns how many.
    fn remove_stale_temporaries(&self) -> usize {
        let Ok(rd) = std::fs::read_dir(&self.dir) else { return 0 };
        let mut removed = 0;
        for e in rd.filter_map(Result::ok) {
            let name = e.file_name().to_string_lossy().to_string();
            let Some(pid) = temporary_pid(&name) else { continue };
            let is_file = e.file_type().is_ok_and(|t| t.is_file());
            if is_file && !crate::process::alive(pid) && std::fs::remove_file(e.path()).is_ok() {
                removed += 1;
            }
        }
        removed
    }

    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Where the record of the run `hash` lives.
    pub(crate) fn record_path(&self, hash: &str) -> PathBuf {
        self.dir.join(format!("{hash}.{RECORD_EXT}"))
    }

    /// Looks a run up by its hash.
    pub fn load(&self, hash: &str) -> Lookup {
        let bytes = match std::fs::read(self.record_path(hash)) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Lookup::Miss,
            Err(e) => return Lookup::Corrupt(e.to_string()),
        };
        let text = match zstd::decode_all(bytes.as_slice()) {
            Ok(t) => t,
            Err(e) => return Lookup::Corrupt(format!("not a compressed record: {e}")),
        };
        let split = text.iter().position(|b| *b == b'\n').unwrap_or(text.len());
        let (head, bin) = (&text[..split], text.get(split + 1..).unwrap_or_default());
        let rec: Record = match serde_json::from_slice(head) {
            Ok(r) => r,
            Err(e) => return Lookup::Corrupt(format!("unreadable record: {e}")),
        };
        if rec.hash != hash || rec.model_version != MODEL_VERSION {
            return Lookup::Corrupt("record is for another run or model version".into());
        }
        if checksum(&rec.payload, bin) != rec.checksum {
            return Lookup::Corrupt("checksum mismatch".into());
        }
        if let Some(key) = crate::study::digest::user_key() {
            if rec.seal.as_deref() != Some(seal_of(key, &rec.checksum).as_str()) {
                return Lookup::Corrupt(
                    "not sealed under your key (another user's record, or edited with its checksum recomputed)".into(),
                );
            }
        }
        let spectra = match rec.spectra {
            None => None,
            Some(meta) => match spectra_from(meta, bin) {
                Some(s) => Some(s),
                None => return Lookup::Corrupt("spectra of the wrong length".into()),
            },
        };
        match serde_json::from_str::<RunResult>(&rec.payload) {
            Ok(r) if r.hash == hash => match r.inconsistency() {
                // a record edited with its checksum recomputed is still caught by what its numbers derive
                Some(why) => Lookup::Corrupt(format!("edited: {why}")),
                None => {
                    let spectra = spectra.or_else(|| r.spectra().cloned());
                    Lookup::Hit(Box::new(r.with_spectra(spectra)))
                }
            },
            Ok(_) => Lookup::Corrupt("payload hash mismatch".into()),
            Err(e) => Lookup::Corrupt(format!("unreadable payload: {e}")),
        }
    }

    /// Persists a finished run atomically.
    pub fn store(&self, r: &RunResult) -> std::io::Result<()> {
        let bin = r.spectra().map(spectra_bytes).unwrap_or_default();
        let payload = serde_json::to_string(&r.clone().with_spectra(None)).expect("result serialises");
        let sum = checksum(&payload, &bin);
        let rec = Record {
            hash: r.hash.clone(),
            model_version: MODEL_VERSION.into(),
            seal: crate::study::digest::user_key().map(|k| seal_of(k, &sum)),
            checksum: sum,
            payload,
            spectra: r
                .spectra()
                .map(|s| [&s.x, &s.y, &s.z].map(|a| (a.df, a.amplitude.len()))),
        };
        // unique per process and store, so two writers never share a temporary
        let seq = STORE_SEQ.fetch_add(1, Ordering::Relaxed);
        let tmp = self.dir.join(format!(".{}.{}-{seq}.tmp", r.hash, std::process::id()));
        let written = (|| {
            let mut f = std::fs::File::create(&tmp)?;
            let mut content = serde_json::to_vec(&rec).expect("record serialises");
            content.push(b'\n');
            content.extend_from_slice(&bin);
            f.write_all(&zstd::encode_all(content.as_slice(), 3)?)?;
            f.sync_all()?;
            std::fs::rename(&tmp, self.record_path(&r.hash))
        })();
        if written.is_err() {
            // a partial temporary would keep a full disk full
            let _ = std::fs::remove_file(&tmp);
        }
        written
    }
}

fn checksum(payload: &str, spectra: &[u8]) -> String {
    let mut h = Sha256::new();
    h.update(payload.as_bytes());
    h.update(spectra);
    hex(&h.finalize())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::run::result::Outcome;

    /// A record whose numbers were edited and its checksum recomputed (as
    /// `store` computes it) is not served: its a_hv no longer derives from
    /// its Wh RMS.
    #[test]
    fn an_edited_record_with_a_recomputed_checksum_is_not_served() {
        let d = tempfile::tempdir().unwrap();
        let cache = Cache::new(d.path()).unwrap();
        let plan = crate::study::testutil::plan();
        let r = crate::study::testutil::results(&plan).remove(0);
        cache.store(&r).unwrap();
        assert!(matches!(cache.load(&r.hash), Lookup::Hit(_)));
        let mut forged = r.clone();
        if let Outcome::Computed(c) = &mut forged.outcome {
            c.metrics.a_hv *= 0.5;
        }
        cache.store(&forged).unwrap();
        match cache.load(&r.hash) {
            Lookup::Corrupt(why) => assert!(why.contains("root-sum-square"), "{why}"),
            other => panic!("served an edited record: {}", matches!(other, Lookup::Hit(_))),
        }
        // a forger without the key: the payload edited consistently, the checksum recomputed, the seal kept
        cache.store(&r).unwrap();
        let path = cache.record_path(&r.hash);
        let text = zstd::decode_all(std::fs::read(&path).unwrap().as_slice()).unwrap();
        let split = text.iter().position(|b| *b == b'\n').unwrap();
        let mut rec: Record = serde_json::from_slice(&text[..split]).unwrap();
        let bin = text[split + 1..].to_vec();
        rec.payload = rec.payload.replace("\"cached\":false", "\"cached\":true");
        rec.checksum = checksum(&rec.payload, &bin);
        let mut content = serde_json::to_vec(&rec).unwrap();
        content.push(b'\n');
        content.extend_from_slice(&bin);
        std::fs::write(&path, zstd::encode_all(content.as_slice(), 3).unwrap()).unwrap();
        if crate::study::digest::user_key().is_some() {
            assert!(matches!(cache.load(&r.hash), Lookup::Corrupt(w) if w.contains("not sealed under your key")));
        }
    }

    #[test]
    fn records_and_temporaries_are_known_by_their_names() {
        let h = "0123456789abcdef".repeat(4);
        assert!(is_record_name(&format!("{h}.json.zst")) && is_record_name(&format!("{h}.json")));
        for bad in [
            format!("{h}.json.zst.bak"),
            format!("{}.json.zst", &h[1..]),
            format!("{}.json.zst", h.to_uppercase()),
            "report.md".to_string(),
            format!(".{h}.12-0.tmp"),
        ] {
            assert!(!is_record_name(&bad), "{bad}");
        }
        assert_eq!(temporary_pid(&format!(".{h}.4242-17.tmp")), Some(4242));
        for bad in [
            format!(".{h}.4242.tmp"),
            format!(".{h}.x-1.tmp"),
            format!("{h}.4242-1.tmp"),
            format!(".{}.4242-1.tmp", &h[2..]),
            ".notes.1-1.tmp".to_string(),
        ] {
            assert_eq!(temporary_pid(&bad), None, "{bad}");
        }
    }

    #[test]
    fn a_dead_process_s_temporaries_are_removed_and_a_live_one_s_kept() {
        let d = tempfile::tempdir().unwrap();
        let h = "ab".repeat(32);
        // a process that has exited: its id is free (until reused)
        let mut child = std::process::Command::new("true").spawn().unwrap();
        let dead = child.id();
        child.wait().unwrap();
        let parent = std::os::unix::process::parent_id();
        let dead_tmp = d.path().join(format!(".{h}.{dead}-0.tmp"));
        let live_tmp = d.path().join(format!(".{h}.{parent}-3.tmp"));
        let record = d.path().join(format!("{h}.{RECORD_EXT}"));
        for p in [&dead_tmp, &live_tmp, &record] {
            std::fs::write(p, "x").unwrap();
        }
        assert!(!crate::process::alive(dead), "process {dead} has exited");
        Cache::new(d.path()).unwrap();
        assert!(!dead_tmp.exists());
        assert!(live_tmp.exists() && record.exists());
    }
}
