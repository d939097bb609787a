//! Run cache: one zstd-compressed JSON record per finished run
//! (`<hash>.json.zst`, about a third of the JSON's size), keyed by the run's
//! content hash, written atomically (temporary file, fsync, rename) the
//! moment the run finishes. Records carry a checksum of their payload; a record that
//! does not parse or whose checksum is wrong is reported and recomputed.

use super::exec::{RunResult, MODEL_VERSION};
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
    payload: String,
}

impl Cache {
    pub fn new(dir: impl Into<PathBuf>) -> std::io::Result<Self> {
        let dir = dir.into();
        std::fs::create_dir_all(&dir)?;
        Ok(Self { dir })
    }

    pub fn dir(&self) -> &Path {
        &self.dir
    }

    fn path(&self, hash: &str) -> PathBuf {
        self.dir.join(format!("{hash}.{RECORD_EXT}"))
    }

    /// Looks a run up by its hash.
    pub fn load(&self, hash: &str) -> Lookup {
        let bytes = match std::fs::read(self.path(hash)) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Lookup::Miss,
            Err(e) => return Lookup::Corrupt(e.to_string()),
        };
        let text = match zstd::decode_all(bytes.as_slice()) {
            Ok(t) => t,
            Err(e) => return Lookup::Corrupt(format!("not a compressed record: {e}")),
        };
        let rec: Record = match serde_json::from_slice(&text) {
            Ok(r) => r,
            Err(e) => return Lookup::Corrupt(format!("unreadable record: {e}")),
        };
        if rec.hash != hash || rec.model_version != MODEL_VERSION {
            return Lookup::Corrupt("record is for another run or model version".into());
        }
        if checksum(&rec.payload) != rec.checksum {
            return Lookup::Corrupt("checksum mismatch".into());
        }
        match serde_json::from_str::<RunResult>(&rec.payload) {
            Ok(r) if r.hash == hash => Lookup::Hit(Box::new(r)),
            Ok(_) => Lookup::Corrupt("payload hash mismatch".into()),
            Err(e) => Lookup::Corrupt(format!("unreadable payload: {e}")),
        }
    }

    /// Persists a finished run atomically.
    pub fn store(&self, r: &RunResult) -> std::io::Result<()> {
        let payload = serde_json::to_string(r).expect("result serialises");
        let rec = Record {
            hash: r.hash.clone(),
            model_version: MODEL_VERSION.into(),
            checksum: checksum(&payload),
            payload,
        };
        // unique per process and store, so two writers never share a temporary
        let seq = STORE_SEQ.fetch_add(1, Ordering::Relaxed);
        let tmp = self.dir.join(format!(".{}.{}-{seq}.tmp", r.hash, std::process::id()));
        let written = (|| {
            let mut f = std::fs::File::create(&tmp)?;
            let json = serde_json::to_vec(&rec).expect("record serialises");
            f.write_all(&zstd::encode_all(json.as_slice(), 3)?)?;
            f.sync_all()?;
            std::fs::rename(&tmp, self.path(&r.hash))
        })();
        if written.is_err() {
            // a partial temporary would keep a full disk full
            let _ = std::fs::remove_file(&tmp);
        }
        written
    }
}

fn checksum(payload: &str) -> String {
    super::expand::hex(&Sha256::digest(payload.as_bytes()))
}
