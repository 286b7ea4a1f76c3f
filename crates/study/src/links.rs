//! Signed study links and per-participant completion codes: HMAC-SHA256 keyed with the study's
//! secret (`[links]` of docs/study-config.md).
//!
//! A participant id is not a secret, so anyone who knows or guesses one can enter with it first.
//! With `signed = true` the entry link must also carry `sig`, the HMAC of the id (made by
//! `coach study link ID`, e.g. one link per participant for a recruiting platform's URL list), so
//! only the holder of the link can enter. With `per_participant_codes = true` the completion code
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
    /// Entry needs `sig`, the HMAC of the participant id.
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

/// The `sig` of participant `id`'s link: 32 hex digits (128 bits of HMAC-SHA256).
pub fn sign(secret: &str, id: &str) -> String {
    mac(secret, "coach-link", id)[..32].to_string()
}

/// Whether `sig` is the signature of `id`'s link.
pub fn verify_link(secret: &str, id: &str, sig: &str) -> bool {
    ct_eq(&sign(secret, id), sig.trim())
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
        assert_eq!(sign(s, "alice").len(), 32);
        assert_ne!(sign(s, "alice"), sign(s, "bob"));
        assert_ne!(sign(s, "alice"), sign("another-secret-0000000", "alice"));
        assert!(verify_link(s, "alice", &sign(s, "alice")));
        assert!(!verify_link(s, "bob", &sign(s, "alice")));
        let c = completion_code("DONE", s, "alice");
        assert!(c.starts_with("DONE-") && c.len() == 17, "{c}");
        assert!(verify_code("DONE", s, "alice", &c));
        assert!(!verify_code("DONE", s, "bob", &c));
        assert_ne!(
            sign(s, "alice")[..12],
            c[5..],
            "link and code use different purposes"
        );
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
