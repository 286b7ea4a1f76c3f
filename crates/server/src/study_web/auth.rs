//! Who may see what: the participant's secret cookie and the admin token.
//!
//! A participant id is not a secret (it is in the recruiter's link, and Prolific ids are visible to
//! the researchers), so it never authenticates anyone. On a participant's first entry the server
//! draws a 128-bit secret, has the study service store it (`access.key`, see `study::secrets`) and sets the cookie
//! `coach_study=<id>.<secret>` (HttpOnly, SameSite=Lax). Every participant request must carry it;
//! entering again with the same id from another browser is refused unless the cookie matches (the
//! admin pages offer a resume link that sets it, for a participant who changed device). The game
//! websocket is opened with a per-participant registry token that only the cookie-holder is given.
//!
//! The admin token comes from the study file or its environment variable; it is compared in constant
//! time, sent as `Authorization: Bearer`, or exchanged once on the login form for a random session id
//! kept in memory (cookie `coach_admin`, Path=/admin, HttpOnly, SameSite=Strict).

use axum::http::HeaderMap;
use std::collections::HashSet;
use std::sync::Mutex;

/// The participant cookie's name.
pub const PARTICIPANT_COOKIE: &str = "coach_study";
/// The admin session cookie's name.
pub const ADMIN_COOKIE: &str = "coach_admin";
pub use study::secrets::ct_eq;

/// 32 hex digits from the OS-seeded CSPRNG.
pub fn random_secret() -> String {
    format!("{:032x}", rand::random::<u128>())
}

/// The value of cookie `name` in the request.
pub fn cookie<'a>(headers: &'a HeaderMap, name: &str) -> Option<&'a str> {
    headers
        .get_all(axum::http::header::COOKIE)
        .iter()
        .filter_map(|v| v.to_str().ok())
        .flat_map(|v| v.split(';'))
        .filter_map(|kv| kv.trim().split_once('='))
        .find(|(k, _)| *k == name)
        .map(|(_, v)| v)
}

/// `Secure` when the request came through an HTTPS proxy, so the cookie never leaks to plain HTTP.
fn secure(headers: &HeaderMap) -> &'static str {
    let https = headers
        .get("x-forwarded-proto")
        .and_then(|v| v.to_str().ok())
        .is_some_and(|v| v.eq_ignore_ascii_case("https"));
    if https {
        "; Secure"
    } else {
        ""
    }
}

/// The `Set-Cookie` value giving a participant their session (30 days).
pub fn participant_cookie(headers: &HeaderMap, id: &str, secret: &str) -> String {
    format!(
        "{PARTICIPANT_COOKIE}={id}.{secret}; Path=/; HttpOnly; SameSite=Lax; Max-Age=2592000{}",
        secure(headers)
    )
}

/// Whether the request comes from a page of this same origin: its `Origin` names the `Host` it was
/// sent to (any scheme: behind a TLS proxy the server sees plain HTTP), or the browser says
/// `Sec-Fetch-Site: same-origin`. A page on another port or another name of the same site is not
/// the same origin, even though its requests carry the site's `SameSite` cookies.
pub fn same_origin(headers: &HeaderMap) -> bool {
    let get = |name: &str| headers.get(name).and_then(|v| v.to_str().ok());
    if let Some(site) = get("sec-fetch-site") {
        if !site.eq_ignore_ascii_case("same-origin") {
            return false;
        }
        if get("origin").is_none() {
            return true;
        }
    }
    let (Some(origin), Some(host)) = (get("origin"), get("host")) else {
        return false;
    };
    origin
        .split_once("://")
        .is_some_and(|(_, authority)| authority.eq_ignore_ascii_case(host.trim()))
}

/// Whether the request says its body is JSON (`Content-Type: application/json`, parameters
/// allowed). A cross-site HTML form cannot send that without a CORS preflight, which the server
/// never answers.
pub fn json_body(headers: &HeaderMap) -> bool {
    headers
        .get(axum::http::header::CONTENT_TYPE)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.split(';').next())
        .is_some_and(|m| m.trim().eq_ignore_ascii_case("application/json"))
}

/// Whether a state-changing admin request may go on: a JSON body, and either the same origin
/// ([`same_origin`]) or no browser involved (a `Bearer` token with neither `Origin` nor
/// `Sec-Fetch-Site`: a script, which no other page can make a browser send). `Err` says why not.
pub fn admin_write_ok(headers: &HeaderMap) -> Result<(), &'static str> {
    if !json_body(headers) {
        return Err("state-changing admin requests must send Content-Type: application/json");
    }
    let browser = headers.contains_key("origin") || headers.contains_key("sec-fetch-site");
    let bearer = headers
        .get(axum::http::header::AUTHORIZATION)
        .and_then(|v| v.to_str().ok())
        .is_some_and(|v| v.starts_with("Bearer "));
    if same_origin(headers) || (!browser && bearer) {
        Ok(())
    } else {
        Err("state-changing admin requests must come from the admin page itself (same origin)")
    }
}

/// The admin side: the token and the sessions opened with it.
pub struct Admin {
    token: Option<String>,
    sessions: Mutex<HashSet<String>>,
    /// Failed attempts by client address: each waits its address's turn, 4 a second at most per
    /// address however many connections make them, while other addresses (the real admin's)
    /// and the right token never wait for them.
    failures: crate::limiter::Limiter,
    /// The purge button's budget, one for the whole server ([`PURGES_PER_MINUTE`]).
    purges: crate::limiter::Limiter,
}

/// Whether the request's `Authorization: Bearer` is `token` (compared in constant time).
pub fn bearer_is(headers: &HeaderMap, token: &str) -> bool {
    headers
        .get(axum::http::header::AUTHORIZATION)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.strip_prefix("Bearer "))
        .is_some_and(|t| ct_eq(t.trim(), token))
}

/// Purges the admin may start per minute: each walks every participant's directory.
pub const PURGES_PER_MINUTE: u32 = 3;

/// How long each failed admin attempt (login, Bearer token, stale cookie) holds the gate.
pub const FAIL_PAUSE: std::time::Duration = std::time::Duration::from_millis(250);

impl Admin {
    /// Admin access with `token`; `None` disables the admin pages.
    pub fn new(token: Option<String>) -> Admin {
        Admin {
            token,
            sessions: Mutex::new(HashSet::new()),
            failures: crate::limiter::Limiter::new(1.0 / FAIL_PAUSE.as_secs_f64(), 1.0),
            purges: crate::limiter::Limiter::per_minute(PURGES_PER_MINUTE),
        }
    }

    /// Whether a purge may start at `now` (spending one of the minute's [`PURGES_PER_MINUTE`]).
    pub fn allow_purge(&self, now: std::time::Instant) -> bool {
        // One budget for the whole server, kept under a fixed key of the per-address buckets.
        self.purges
            .allow(std::net::Ipv4Addr::UNSPECIFIED.into(), now)
    }

    /// Whether an admin token is configured.
    pub fn enabled(&self) -> bool {
        self.token.is_some()
    }

    /// Whether `candidate` is the admin token.
    pub fn token_ok(&self, candidate: &str) -> bool {
        self.token.as_deref().is_some_and(|t| ct_eq(candidate, t))
    }

    /// Opens an admin session; returns its `Set-Cookie` value (12 hours).
    pub fn open_session(&self, headers: &HeaderMap) -> String {
        let id = random_secret();
        let mut s = self.sessions.lock().unwrap_or_else(|p| p.into_inner());
        if s.len() > 1000 {
            s.clear(); // bounded: a flood of logins only logs everyone out
        }
        s.insert(id.clone());
        format!(
            "{ADMIN_COOKIE}={id}; Path=/admin; HttpOnly; SameSite=Strict; Max-Age=43200{}",
            secure(headers)
        )
    }

    /// Closes the request's admin session, if any.
    pub fn close_session(&self, headers: &HeaderMap) {
        if let Some(c) = cookie(headers, ADMIN_COOKIE) {
            let mut s = self.sessions.lock().unwrap_or_else(|p| p.into_inner());
            s.retain(|x| !ct_eq(x, c));
        }
    }

    /// Whether the request presents admin credentials at all (a Bearer token or an admin cookie).
    pub fn attempted(&self, headers: &HeaderMap) -> bool {
        headers.contains_key(axum::http::header::AUTHORIZATION)
            || cookie(headers, ADMIN_COOKIE).is_some()
    }

    /// The pause of a failed attempt from `client`: [`FAIL_PAUSE`], after the address's earlier
    /// failures (one a [`FAIL_PAUSE`] per address; other addresses are not delayed).
    pub async fn failed_attempt(&self, client: std::net::IpAddr) {
        loop {
            match self
                .failures
                .check(client, tokio::time::Instant::now().into_std())
            {
                Ok(()) => break,
                Err(wait) => tokio::time::sleep(wait).await,
            }
        }
        tokio::time::sleep(FAIL_PAUSE).await;
    }

    /// Whether the request is an admin's: a bearer token or an admin session cookie.
    pub fn allows(&self, headers: &HeaderMap) -> bool {
        if !self.enabled() {
            return false;
        }
        let bearer = headers
            .get(axum::http::header::AUTHORIZATION)
            .and_then(|v| v.to_str().ok())
            .and_then(|v| v.strip_prefix("Bearer "));
        if let Some(t) = bearer {
            return self.token_ok(t.trim());
        }
        match cookie(headers, ADMIN_COOKIE) {
            Some(c) => {
                let s = self.sessions.lock().unwrap_or_else(|p| p.into_inner());
                // Constant time per comparison; the set is small.
                s.iter().fold(false, |hit, x| hit | ct_eq(x, c))
            }
            None => false,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cookies_are_found_by_name() {
        let mut h = HeaderMap::new();
        h.insert("cookie", "a=1; coach_study=p1.xyz; b=2".parse().unwrap());
        assert_eq!(cookie(&h, PARTICIPANT_COOKIE), Some("p1.xyz"));
        assert_eq!(cookie(&h, "missing"), None);
    }

    #[test]
    fn only_same_origin_json_writes_pass() {
        let h = |pairs: &[(&str, &str)]| {
            let mut h = HeaderMap::new();
            for (k, v) in pairs {
                h.insert(
                    axum::http::HeaderName::from_bytes(k.as_bytes()).unwrap(),
                    v.parse().unwrap(),
                );
            }
            h
        };
        let json = ("content-type", "application/json");
        let host = ("host", "127.0.0.1:8080");
        assert!(admin_write_ok(&h(&[json, host, ("origin", "http://127.0.0.1:8080")])).is_ok());
        assert!(admin_write_ok(&h(&[json, host, ("origin", "https://127.0.0.1:8080")])).is_ok());
        assert!(admin_write_ok(&h(&[json, host, ("sec-fetch-site", "same-origin")])).is_ok());
        // Another port of the same host, another name, a null origin, a same-site fetch.
        for bad in [
            vec![json, host, ("origin", "http://127.0.0.1:9090")],
            vec![json, host, ("origin", "http://127.0.0.2:8080")],
            vec![json, host, ("origin", "null")],
            vec![json, host, ("sec-fetch-site", "same-site")],
            vec![
                json,
                host,
                ("sec-fetch-site", "same-site"),
                ("origin", "http://127.0.0.1:8080"),
            ],
            vec![json, host],
            vec![
                ("content-type", "text/plain"),
                host,
                ("origin", "http://127.0.0.1:8080"),
            ],
        ] {
            assert!(admin_write_ok(&h(&bad)).is_err(), "{bad:?}");
        }
        // A script with the token (no browser headers) may write; a browser page with it may not.
        let bearer = ("authorization", "Bearer x");
        assert!(admin_write_ok(&h(&[json, host, bearer])).is_ok());
        assert!(admin_write_ok(&h(&[json, host, bearer, ("origin", "http://evil:1")])).is_err());
    }

    #[test]
    fn admin_needs_the_token_or_a_session() {
        let admin = Admin::new(Some("0123456789abcdef".into()));
        let mut h = HeaderMap::new();
        assert!(!admin.allows(&h));
        h.insert("authorization", "Bearer 0123456789abcdef".parse().unwrap());
        assert!(admin.allows(&h));
        h.insert("authorization", "Bearer 0123456789abcdeX".parse().unwrap());
        assert!(!admin.allows(&h));
        let set = admin.open_session(&HeaderMap::new());
        let value = set.split(';').next().unwrap().to_string();
        let mut h = HeaderMap::new();
        h.insert("cookie", value.parse().unwrap());
        assert!(admin.allows(&h));
        admin.close_session(&h);
        assert!(!admin.allows(&h));
        assert!(!Admin::new(None).allows(&h));
    }
}
