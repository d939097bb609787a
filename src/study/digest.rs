//! Content digests: SHA-256 as lowercase hex.

use sha2::{Digest, Sha256};

/// Lowercase hex of `bytes`.
pub fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// SHA-256 of `bytes`, hex.
pub fn sha256_hex(bytes: &[u8]) -> String {
    hex(&Sha256::digest(bytes))
}

/// SHA-256 of the file at `path`, hex, read in a stream.
pub fn sha256_file(path: &std::path::Path) -> std::io::Result<String> {
    let mut h = Sha256::new();
    std::io::copy(&mut std::fs::File::open(path)?, &mut h)?;
    Ok(hex(&h.finalize()))
}

/// HMAC-SHA256 of `text` under `key`, hex (the `hmac` crate).
pub fn keyed_hex(key: &[u8], text: &[u8]) -> String {
    use hmac::Mac;
    let mut m = hmac::Hmac::<Sha256>::new_from_slice(key).expect("HMAC takes a key of any length");
    m.update(text);
    hex(&m.finalize().into_bytes())
}

/// The user's key, by which mitigate seals what it writes (a report's
/// manifest, a cache record) so that an edit whose plain digests were
/// recomputed is found: 32 random bytes, hex, in the file
/// `$MITIGATE_KEY_FILE`, else `$XDG_CONFIG_HOME/mitigate/key`, else
/// `$HOME/.config/mitigate/key` — outside every report and cache. Created
/// (mode 0600, never replaced) the first time it is needed; `None` when no
/// such file can be read or made (a read-only home): then nothing is
/// sealed, and what was sealed cannot be authenticated.
pub fn user_key() -> Option<&'static UserKey> {
    static KEY: std::sync::OnceLock<Option<UserKey>> = std::sync::OnceLock::new();
    KEY.get_or_init(|| {
        let path = key_path()?;
        let bytes = load_or_create(&path).ok()?;
        Some(UserKey {
            id: sha256_hex(&bytes)[..16].to_string(),
            bytes,
        })
    })
    .as_ref()
}

/// A user's key and its public id (the first 16 hex digits of its SHA-256),
/// which tells whose key sealed a report without giving the key away.
pub struct UserKey {
    pub id: String,
    bytes: Vec<u8>,
}

impl UserKey {
    /// The seal of `text` under this key.
    pub fn seal(&self, text: &[u8]) -> String {
        keyed_hex(&self.bytes, text)
    }
}

fn key_path() -> Option<std::path::PathBuf> {
    use std::path::PathBuf;
    let var = |k: &str| std::env::var_os(k).filter(|v| !v.is_empty()).map(PathBuf::from);
    var("MITIGATE_KEY_FILE")
        .or_else(|| var("XDG_CONFIG_HOME").map(|d| d.join("mitigate").join("key")))
        .or_else(|| var("HOME").map(|d| d.join(".config").join("mitigate").join("key")))
}

/// The key in `path`, created when there is none: written to a temporary
/// and linked into place, so that two processes creating it at once end
/// with one key, and an existing key is never replaced.
fn load_or_create(path: &std::path::Path) -> std::io::Result<Vec<u8>> {
    use std::io::{Read, Write};
    let parse = |t: &str| -> std::io::Result<Vec<u8>> {
        let t = t.trim();
        if t.len() != 64 || !t.bytes().all(|b| b.is_ascii_hexdigit()) {
            return Err(std::io::Error::new(
                std::io::ErrorKind::InvalidData,
                "not a mitigate key",
            ));
        }
        Ok((0..32)
            .map(|i| u8::from_str_radix(&t[2 * i..2 * i + 2], 16).expect("hex"))
            .collect())
    };
    match std::fs::read_to_string(path) {
        Ok(t) => return parse(&t),
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => return Err(e),
        Err(_) => {}
    }
    let dir = path
        .parent()
        .ok_or_else(|| std::io::Error::other("the key file has no folder"))?;
    std::fs::create_dir_all(dir)?;
    let mut key = [0u8; 32];
    std::fs::File::open("/dev/urandom")?.read_exact(&mut key)?;
    let tmp = dir.join(format!(".key.{}.tmp", std::process::id()));
    let written = (|| {
        use std::os::unix::fs::OpenOptionsExt;
        let mut f = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .mode(0o600)
            .open(&tmp)?;
        f.write_all(hex(&key).as_bytes())?;
        f.sync_all()?;
        std::fs::hard_link(&tmp, path)
    })();
    let _ = std::fs::remove_file(&tmp);
    match written {
        Ok(()) => Ok(key.to_vec()),
        // another process made it first: theirs is the key
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => parse(&std::fs::read_to_string(path)?),
        Err(e) => Err(e),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_key_is_made_once_and_read_back_and_seals_depend_on_it() {
        let d = tempfile::tempdir().unwrap();
        let path = d.path().join("sub").join("key");
        let a = load_or_create(&path).unwrap();
        let b = load_or_create(&path).unwrap();
        assert_eq!(a, b, "an existing key is read, never replaced");
        assert_eq!(a.len(), 32);
        use std::os::unix::fs::PermissionsExt;
        assert_eq!(std::fs::metadata(&path).unwrap().permissions().mode() & 0o777, 0o600);
        std::fs::write(d.path().join("bad"), "not hex").unwrap();
        assert!(load_or_create(&d.path().join("bad")).is_err());
        assert_ne!(keyed_hex(&a, b"report"), keyed_hex(&[0u8; 32], b"report"));
        assert_ne!(keyed_hex(&a, b"report"), keyed_hex(&a, b"rep0rt"));
        // RFC 4231 test case 2
        assert_eq!(
            keyed_hex(b"Jefe", b"what do ya want for nothing?"),
            "5bdcc146bf60754e6a042426089575c75a003f089d2739839dec58b964ec3843"
        );
    }
}
