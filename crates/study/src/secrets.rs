//! Each participant's browser secret (`participants/<id>/access.key`): the file the study's data
//! directory keeps so that only the browser that entered first (or the admin's resume link) can act
//! as the participant; and the researcher's resume link for them (`participants/<id>/resume.key`:
//! one 128-bit token and its expiry, good for one use). Secrets and tokens are drawn by the caller
//! (the server, from the OS RNG), so this crate stays free of unseeded randomness.

use std::io::Write;
use std::path::Path;

/// The file holding a participant's secret (never listed or served).
pub const SECRET_FILE: &str = "access.key";

/// The file holding a participant's outstanding resume token and its expiry (never listed or
/// served): `<token> <expires ms>`.
pub const RESUME_FILE: &str = "resume.key";

/// Why a resume link was not honoured.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ResumeRefusal {
    /// No link is outstanding for the id, or the token is not its (made up, or already used).
    Unknown,
    /// The link's time ran out.
    Expired,
}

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
    write_file(dir, SECRET_FILE, secret)
}

/// Writes `text` as `dir/name` (temp file, fsync, rename).
fn write_file(dir: &Path, name: &str, text: &str) -> std::io::Result<()> {
    std::fs::create_dir_all(dir)?;
    let tmp = dir.join(format!(".{name}.tmp"));
    let written = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(text.as_bytes())?;
        f.sync_all()?;
        std::fs::rename(&tmp, dir.join(name))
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

/// Writes `token` as the participant's one outstanding resume token, valid until `expires`
/// (replacing any earlier one).
pub(crate) fn write_resume(dir: &Path, token: &str, expires: u64) -> std::io::Result<()> {
    write_file(dir, RESUME_FILE, &format!("{token} {expires}"))
}

/// Uses up the participant's resume token if `token` is it and it has not expired at `now`; a
/// matching token is removed either way (good for one use, even a late one).
pub(crate) fn take_resume(dir: &Path, token: &str, now: u64) -> Result<(), ResumeRefusal> {
    let path = dir.join(RESUME_FILE);
    let text = std::fs::read_to_string(&path).map_err(|_| ResumeRefusal::Unknown)?;
    let mut parts = text.split_whitespace();
    let (Some(stored), Some(expires)) = (parts.next(), parts.next()) else {
        return Err(ResumeRefusal::Unknown);
    };
    if !ct_eq(token, stored) {
        return Err(ResumeRefusal::Unknown);
    }
    // Removed before anything else happens: a second use finds nothing.
    std::fs::remove_file(&path).map_err(|_| ResumeRefusal::Unknown)?;
    match expires.parse::<u64>() {
        Ok(e) if now < e => Ok(()),
        _ => Err(ResumeRefusal::Expired),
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

    #[test]
    fn a_resume_token_is_good_once_and_only_before_it_expires() {
        let dir = std::env::temp_dir().join(format!("coach-resume-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        assert_eq!(take_resume(&dir, "t", 0), Err(ResumeRefusal::Unknown));
        write_resume(&dir, "token-a", 100).unwrap();
        assert_eq!(
            take_resume(&dir, "token-b", 50),
            Err(ResumeRefusal::Unknown)
        );
        assert_eq!(take_resume(&dir, "token-a", 50), Ok(()));
        assert_eq!(
            take_resume(&dir, "token-a", 50),
            Err(ResumeRefusal::Unknown),
            "used"
        );
        write_resume(&dir, "token-c", 100).unwrap();
        assert_eq!(
            take_resume(&dir, "token-c", 100),
            Err(ResumeRefusal::Expired)
        );
        assert_eq!(
            take_resume(&dir, "token-c", 10),
            Err(ResumeRefusal::Unknown)
        );
        let _ = std::fs::remove_dir_all(&dir);
    }
}
