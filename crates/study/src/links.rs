//! Signed study links and per-participant completion codes: HMAC-SHA256 keyed with the study's
//! secret (`[links]` of docs/study-config.md).
//!
//! A participant id is not a secret, so anyone who knows or guesses one can enter with it first.
//! With `signed = true` the entry link must also carry `sig`, made by `coach study link ID` (e.g.
//! one link per participant for a recruiting platform's URL list), so only the holder of the link
//! can enter. The signature ([`sign_entry`]) covers the study's name and every platform parameter
//! the link carries (`participant`, `PROLIFIC_PID`, `STUDY_ID`, `SESSION_ID`), so a link neither
//! replays in another study that shares the secret nor takes forged `STUDY_ID`/`SESSION_ID`. It
//! is written `v2-<32 hex digits>`; a link of the first format (32 hex digits over the id alone) is
//! refused with a message saying to make new links ([`LinkError::OldFormat`]).
//! With `per_participant_codes = true` the completion code
//! is `<completion.code>-<HMAC of the id>`, so a code shared on a forum is worth one participant
//! and `coach study verify-code ID CODE` (or [`verify_code`]) tells whose it is.
//! Pure functions: the secret is passed in (the server reads it from the environment at start).

use hmac::{Hmac, Mac};
use serde::{Deserialize, Serialize};
use sha2::Sha256;

/// `[links]`: the study secret and what it signs.
#[derive(Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LinksSection {
    /// Environment variable holding the study secret.
    pub secret_env: String,
    /// The secret itself (at least 16 characters; prefer the variable). Never serialised.
    #[serde(skip_serializing)]
    pub secret: String,
    /// Entry needs `sig`, the HMAC of the study and the link's platform parameters ([`sign_entry`]).
    pub signed: bool,
    /// The completion code is per participant: `<completion.code>-<12 hex digits>`.
    pub per_participant_codes: bool,
}

impl std::fmt::Debug for LinksSection {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LinksSection")
            .field("secret_env", &self.secret_env)
            .field("secret", &if self.secret.is_empty() { "" } else { "<set>" })
            .field("signed", &self.signed)
            .field("per_participant_codes", &self.per_participant_codes)
            .finish()
    }
}

impl Default for LinksSection {
    fn default() -> Self {
        LinksSection {
            secret_env: "COACH_STUDY_SECRET".into(),
            secret: String::new(),
            signed: false,
            per_participant_codes: false,
        }
    }
}

/// Shortest secret accepted.
pub const MIN_SECRET: usize = 16;

impl LinksSection {
    /// Whether anything needs the secret.
    pub fn needs_secret(&self) -> bool {
        self.signed || self.per_participant_codes
    }

    /// The secret: `secret` if set, else the variable `secret_env` names (read through `env`).
    pub fn resolve_secret(&self, env: impl Fn(&str) -> Option<String>) -> Option<String> {
        if !self.secret.is_empty() {
            return Some(self.secret.clone());
        }
        env(&self.secret_env).filter(|s| !s.is_empty())
    }

    /// `Err(reason)` if the secret is needed but missing or too short.
    pub fn check_secret(&self, secret: Option<&str>) -> Result<(), String> {
        match secret {
            _ if !self.needs_secret() => Ok(()),
            None => Err(format!(
                "signed links or per-participant codes need the study secret: set links.secret or the variable {}",
                self.secret_env
            )),
            Some(s) if s.len() < MIN_SECRET => Err(format!(
                "the study secret has {} characters; use at least {MIN_SECRET}",
                s.len()
            )),
            Some(_) => Ok(()),
        }
    }
}

fn mac(secret: &str, purpose: &str, id: &str) -> String {
    let mut m = <Hmac<Sha256> as Mac>::new_from_slice(secret.as_bytes())
        .expect("HMAC takes a key of any length");
    m.update(purpose.as_bytes());
    m.update(b"\0");
    m.update(id.as_bytes());
    m.finalize()
        .into_bytes()
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

use crate::secrets::ct_eq;

/// The entry parameters a signature covers, in the order they are signed.
pub const SIGNED_PARAMS: [&str; 4] = ["participant", "PROLIFIC_PID", "STUDY_ID", "SESSION_ID"];

/// How a signature of the current format starts.
pub const SIG_PREFIX: &str = "v2-";

/// Why an entry link's `sig` was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum LinkError {
    /// No `sig` at all.
    #[error("this study link has no signature: open the exact link you were given, or contact the researchers")]
    Missing,
    /// A signature of the first format, over the participant id alone.
    #[error("this study link was made for an older version of the study's links and is no longer accepted: ask the researchers for a new link (they make them with `coach study link`)")]
    OldFormat,
    /// Not this link's signature.
    #[error("this study link is not valid: open the exact link you were given, or contact the researchers")]
    Wrong,
}

/// The signed message: the study's name and each of [`SIGNED_PARAMS`] the link carries (its first
/// value), as `name=value`, NUL-separated.
fn entry_message<'a>(study: &str, params: impl IntoIterator<Item = (&'a str, &'a str)>) -> String {
    let params: Vec<(&str, &str)> = params.into_iter().collect();
    let mut m = format!("study={study}");
    for key in SIGNED_PARAMS {
        if let Some((_, v)) = params.iter().find(|(k, _)| *k == key) {
            m.push('\0');
            m.push_str(&format!("{key}={v}"));
        }
    }
    m
}

/// The `sig` of an entry link of study `study` carrying `params` (the other parameters, such as
/// `sig` itself, are ignored): `v2-` and 32 hex digits (128 bits of HMAC-SHA256).
pub fn sign_entry<'a>(
    secret: &str,
    study: &str,
    params: impl IntoIterator<Item = (&'a str, &'a str)>,
) -> String {
    let tag = &mac(secret, "coach-link-v2", &entry_message(study, params))[..32];
    format!("{SIG_PREFIX}{tag}")
}

/// Checks the `sig` of an entry link of study `study` carrying `params`.
pub fn verify_entry<'a>(
    secret: &str,
    study: &str,
    params: impl IntoIterator<Item = (&'a str, &'a str)>,
    sig: Option<&str>,
) -> Result<(), LinkError> {
    let sig = sig.map(str::trim).ok_or(LinkError::Missing)?;
    if !sig.starts_with(SIG_PREFIX) {
        let old = sig.len() == 32 && sig.bytes().all(|b| b.is_ascii_hexdigit());
        return Err(if old {
            LinkError::OldFormat
        } else {
            LinkError::Wrong
        });
    }
    if ct_eq(&sign_entry(secret, study, params), sig) {
        Ok(())
    } else {
        Err(LinkError::Wrong)
    }
}

/// Participant `id`'s completion code: `<base>-<12 hex digits>` (`base` alone when empty).
pub fn completion_code(base: &str, secret: &str, id: &str) -> String {
    let tag = &mac(secret, "coach-done", id)[..12];
    if base.is_empty() {
        tag.to_string()
    } else {
        format!("{base}-{tag}")
    }
}

/// Whether `code` is participant `id`'s completion code.
pub fn verify_code(base: &str, secret: &str, id: &str, code: &str) -> bool {
    ct_eq(&completion_code(base, secret, id), code.trim())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn signatures_and_codes_are_per_participant_and_verify() {
        let s = "a-study-secret-0123456789";
        let alice = [("participant", "alice")];
        let sig = sign_entry(s, "st", alice);
        assert_eq!(sig.len(), 35);
        assert_ne!(sig, sign_entry(s, "st", [("participant", "bob")]));
        assert_ne!(sig, sign_entry("another-secret-0000000", "st", alice));
        assert_eq!(verify_entry(s, "st", alice, Some(&sig)), Ok(()));
        assert_eq!(
            verify_entry(s, "st", [("participant", "bob")], Some(&sig)),
            Err(LinkError::Wrong)
        );
        let c = completion_code("DONE", s, "alice");
        assert!(c.starts_with("DONE-") && c.len() == 17, "{c}");
        assert!(verify_code("DONE", s, "alice", &c));
        assert!(!verify_code("DONE", s, "bob", &c));
        assert_ne!(sig[3..15], c[5..], "link and code use different purposes");
    }

    #[test]
    fn a_signature_covers_the_study_and_every_platform_parameter() {
        let s = "a-study-secret-0123456789";
        let link = [
            ("PROLIFIC_PID", "p1"),
            ("STUDY_ID", "s1"),
            ("SESSION_ID", "x1"),
        ];
        let sig = sign_entry(s, "study-a", link);
        assert_eq!(verify_entry(s, "study-a", link, Some(&sig)), Ok(()));
        // Another study sharing the secret, a forged STUDY_ID or SESSION_ID, a dropped one.
        assert_eq!(
            verify_entry(s, "study-b", link, Some(&sig)),
            Err(LinkError::Wrong)
        );
        let forged = [
            ("PROLIFIC_PID", "p1"),
            ("STUDY_ID", "s2"),
            ("SESSION_ID", "x1"),
        ];
        assert_eq!(
            verify_entry(s, "study-a", forged, Some(&sig)),
            Err(LinkError::Wrong)
        );
        let forged = [
            ("PROLIFIC_PID", "p1"),
            ("STUDY_ID", "s1"),
            ("SESSION_ID", "x2"),
        ];
        assert_eq!(
            verify_entry(s, "study-a", forged, Some(&sig)),
            Err(LinkError::Wrong)
        );
        let dropped = [("PROLIFIC_PID", "p1"), ("STUDY_ID", "s1")];
        assert_eq!(
            verify_entry(s, "study-a", dropped, Some(&sig)),
            Err(LinkError::Wrong)
        );
        // The order of the query does not matter; other parameters are not signed.
        let reordered = [
            ("SESSION_ID", "x1"),
            ("sig", "z"),
            ("PROLIFIC_PID", "p1"),
            ("STUDY_ID", "s1"),
        ];
        assert_eq!(verify_entry(s, "study-a", reordered, Some(&sig)), Ok(()));
        // A first-format link (HMAC of the id alone, 32 hex digits) is told apart.
        let old = &mac(s, "coach-link", "p1")[..32];
        assert_eq!(
            verify_entry(s, "study-a", link, Some(old)),
            Err(LinkError::OldFormat)
        );
        assert_eq!(
            verify_entry(s, "study-a", link, None),
            Err(LinkError::Missing)
        );
        assert!(LinkError::OldFormat.to_string().contains("new link"));
    }

    #[test]
    fn the_secret_is_needed_only_when_used() {
        let mut l = LinksSection::default();
        assert!(l.check_secret(None).is_ok());
        l.signed = true;
        assert!(l
            .check_secret(None)
            .unwrap_err()
            .contains("COACH_STUDY_SECRET"));
        assert!(l.check_secret(Some("short")).is_err());
        assert!(l.check_secret(Some("long-enough-secret")).is_ok());
        l.secret = "from-the-file-0123".into();
        assert_eq!(
            l.resolve_secret(|_| None).as_deref(),
            Some("from-the-file-0123")
        );
        assert!(!format!("{l:?}").contains("from-the-file"));
    }
}
