//! The headers every response carries (issue 22): a content security policy allowing only this
//! origin's scripts, styles and connections (no inline script, no `eval`), `nosniff`,
//! `Referrer-Policy: no-referrer` (the participant's ids in the address bar never leak to a
//! linked site), and `frame-ancestors` from `server.frame_ancestors` (`'none'` by default, for
//! platforms that embed the study in a frame). The admin pages (`/admin...`, `/study/admin...`)
//! are never framed: `frame-ancestors 'none'` and `X-Frame-Options: DENY`, whatever the config.
//! The web pages hold no inline script, handler or style attribute, so the policy costs them
//! nothing (`tests/it/edge.rs` `the_web_pages_hold_no_inline_script_or_style` checks the files).

use axum::http::{HeaderMap, HeaderValue};

/// Whether `path` is one of the admin's pages or routes.
pub fn is_admin(path: &str) -> bool {
    path.starts_with("/admin") || path.starts_with("/study/admin")
}

/// The content security policy with `frame_ancestors` as its `frame-ancestors`.
pub fn csp(frame_ancestors: &str) -> String {
    format!(
        "default-src 'self'; script-src 'self'; style-src 'self'; img-src 'self' data:; \
         connect-src 'self'; object-src 'none'; base-uri 'none'; form-action 'self'; \
         frame-ancestors {frame_ancestors}"
    )
}

/// Adds the headers to a response for `path` (those the handler set itself are kept).
pub fn add(headers: &mut HeaderMap, path: &str, frame_ancestors: &str) {
    let admin = is_admin(path);
    let policy = csp(if admin { "'none'" } else { frame_ancestors });
    let mut set = |name: &'static str, value: &str| {
        if !headers.contains_key(name) {
            if let Ok(v) = HeaderValue::from_str(value) {
                headers.insert(name, v);
            }
        }
    };
    set("content-security-policy", &policy);
    set("x-content-type-options", "nosniff");
    set("referrer-policy", "no-referrer");
    if admin {
        set("x-frame-options", "DENY");
    }
}
