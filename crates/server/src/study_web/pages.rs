//! The routes behind the participant's pages that are not the journey: the study's texts and the
//! device check's refusals. Neither needs the participant cookie: both are used before consent,
//! when the participant has no session yet.
//!
//! - `GET /study/api/texts`: [`study::texts::PageTexts`] (consent, instructions, role names,
//!   the device check, the computed duration)
//! - `POST /study/api/device-refusal`: a [`study::refusals::Refusal`], appended to
//!   `DATA/device-refusals.jsonl`; 204 when recorded, 400 when a field is off (the id's syntax,
//!   a length), 429 `refusals_full` past the file's cap or this address's share of it

use super::flow::{now, Study};
use axum::extract::State;
use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use axum::{Extension, Json, Router};
use std::collections::HashMap;
use std::net::IpAddr;
use std::sync::{Arc, Mutex};
use study::refusals::{record_refusal, Refusal, RefusalError, MAX_PER_ADDRESS};
use study::texts::PageTexts;

/// The texts and device-refusal routes.
pub fn routes(study: Arc<Study>) -> Router {
    let mut texts = PageTexts::of(&study.config);
    texts.start_timeout_ms = Some(study.app.config.net.start_timeout_ms);
    let texts = Arc::new(texts);
    let refusals = Arc::new(Refusals {
        study,
        written: Mutex::new(HashMap::new()),
    });
    Router::new()
        .route(
            "/study/api/texts",
            get(move || {
                let texts = Arc::clone(&texts);
                async move { Json(texts.as_ref().clone()) }
            }),
        )
        .route("/study/api/device-refusal", post(refusal))
        .with_state(refusals)
}

/// Addresses whose refusal bytes are remembered at most; past it, new addresses are refused.
const MAX_ADDRESSES: usize = 10_000;

/// The refusals route's state: the study, and the bytes each client address has added to the
/// refusals file since the server started (at most [`MAX_PER_ADDRESS`]).
struct Refusals {
    study: Arc<Study>,
    written: Mutex<HashMap<IpAddr, u64>>,
}

fn refused(status: StatusCode, code: &str, why: String) -> Response {
    let body = serde_json::json!({"error": code, "message": why});
    (status, Json(body)).into_response()
}

async fn refusal(
    State(state): State<Arc<Refusals>>,
    client: Option<Extension<crate::ClientAddr>>,
    Json(r): Json<Refusal>,
) -> Response {
    let ip = super::client_ip(client.as_ref().map(|c| &c.0));
    let line = match r.line(now()) {
        Ok(l) => l,
        Err(e) => return refused(StatusCode::BAD_REQUEST, "bad_refusal", e.to_string()),
    };
    // The line's bytes are reserved before writing (and given back if nothing was written), so
    // parallel requests cannot pass the address's cap together.
    let bytes = line.len() as u64 + 1;
    let reserved = {
        let mut w = state.written.lock().unwrap_or_else(|p| p.into_inner());
        let known = w.contains_key(&ip);
        let used = w.get(&ip).copied().unwrap_or(0);
        let ok = (known || w.len() < MAX_ADDRESSES) && used + bytes <= MAX_PER_ADDRESS;
        if ok {
            *w.entry(ip).or_insert(0) += bytes;
        }
        ok
    };
    if !reserved {
        let why = format!(
            "device refusals from this address have reached {MAX_PER_ADDRESS} bytes; no more are recorded"
        );
        return refused(StatusCode::TOO_MANY_REQUESTS, "refusals_full", why);
    }
    let give_back = |state: &Refusals| {
        let mut w = state.written.lock().unwrap_or_else(|p| p.into_inner());
        if let Some(n) = w.get_mut(&ip) {
            *n = n.saturating_sub(bytes);
        }
    };
    let root = state.study.service.store().root().to_path_buf();
    let at = now();
    let written = tokio::task::spawn_blocking(move || record_refusal(&root, &r, at)).await;
    match written {
        Ok(Ok(_)) => StatusCode::NO_CONTENT.into_response(),
        Ok(Err(RefusalError::Invalid(why))) => {
            give_back(&state);
            refused(StatusCode::BAD_REQUEST, "bad_refusal", why)
        }
        Ok(Err(RefusalError::Full(why))) => {
            give_back(&state);
            tracing::warn!("{why}");
            refused(StatusCode::TOO_MANY_REQUESTS, "refusals_full", why)
        }
        Ok(Err(e)) => {
            give_back(&state);
            tracing::error!("{e}");
            StatusCode::INTERNAL_SERVER_ERROR.into_response()
        }
        Err(e) => {
            give_back(&state);
            tracing::error!("device refusal task: {e}");
            StatusCode::INTERNAL_SERVER_ERROR.into_response()
        }
    }
}
