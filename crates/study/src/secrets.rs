//! Each participant's browser secret (`participants/<id>/access.key`): the file the study's data
//! directory keeps so that only the browser that entered first (or the admin's resume link) can act
//! as the participant. The secret itself is drawn by the caller (the server, from the OS RNG), so
//! this crate stays free of unseeded randomness.

use std::io::Write;
use std::path::Path;

/// The file holding a participant's secret (never listed or served).
pub const SECRET_FILE: &str = "access.key";

/// Equality whose time depends only on the lengths, not on where the strings differ.
pub fn ct_eq(a: &str, b: &str) -> bool {
    let (a, b) = (a.as_bytes(), b.as_bytes());
    let mut diff = u8::from(a.len() != b.len());
    for (i, x) in a.iter().enumerate() {
        diff |= x ^ b.get(i).copied().unwrap_or(!x);
    }
    diff == 0
}

/// The participant's stored secret in `dir`, if there is one.
pub(crate) fn read(dir: &Path) -> Option<String> {
    let s = std::fs::read_to_string(dir.join(SECRET_FILE)).ok()?;
    let s = s.trim();
    (!s.is_empty()).then(|| s.to_string())
}

/// Writes `secret` as the participant's (temp file, fsync, rename).
pub(crate) fn write(dir: &Path, secret: &str) -> std::io::Result<()> {
    std::fs::create_dir_all(dir)?;
    let tmp = dir.join(format!(".{SECRET_FILE}.tmp"));
    let written = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(secret.as_bytes())?;
        f.sync_all()?;
        std::fs::rename(&tmp, dir.join(SECRET_FILE))
    })();
    if written.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    written
}

/// Removes the participant's secret; `Ok(false)` when there was none.
pub(crate) fn remove(dir: &Path) -> std::io::Result<bool> {
    match std::fs::remove_file(dir.join(SECRET_FILE)) {
        Ok(()) => Ok(true),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(false),
        Err(e) => Err(e),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ct_eq_compares_whole_strings() {
        assert!(ct_eq("abc", "abc"));
        assert!(!ct_eq("abc", "abd"));
        assert!(!ct_eq("abc", "ab"));
        assert!(!ct_eq("ab", "abc"));
        assert!(!ct_eq("", "a"));
        assert!(ct_eq("", ""));
    }
}
