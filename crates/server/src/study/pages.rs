//! The routes behind the participant's pages that are not the journey: the study's texts and the
//! device check's refusals. Neither needs the participant cookie: both are used before consent,
//! when the participant has no session yet.
//!
//! - `GET /study/api/texts`: [`study::texts::PageTexts`] (consent, instructions, role names,
//!   the device check, the computed duration)
//! - `POST /study/api/device-refusal`: a [`study::refusals::Refusal`], appended to
//!   `DATA/device-refusals.jsonl`; 204 when recorded

use super::flow::{now, Study};
use ::study::refusals::{record_refusal, Refusal, RefusalError};
use ::study::texts::PageTexts;
use axum::extract::State;
use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use axum::{Json, Router};
use std::sync::Arc;

/// The texts and device-refusal routes.
pub fn routes(study: Arc<Study>) -> Router {
    let mut texts = PageTexts::of(&study.config);
    texts.start_timeout_ms = Some(study.app.config.net.start_timeout_ms);
    let texts = Arc::new(texts);
    Router::new()
        .route(
            "/study/api/texts",
            get(move || {
                let texts = Arc::clone(&texts);
                async move { Json(texts.as_ref().clone()) }
            }),
        )
        .route("/study/api/device-refusal", post(refusal))
        .with_state(study)
}

async fn refusal(State(study): State<Arc<Study>>, Json(r): Json<Refusal>) -> Response {
    let root = study.service.store().root().to_path_buf();
    let at = now();
    let written = tokio::task::spawn_blocking(move || record_refusal(&root, &r, at)).await;
    match written {
        Ok(Ok(())) => StatusCode::NO_CONTENT.into_response(),
        Ok(Err(RefusalError::Invalid(why))) => (
            StatusCode::BAD_REQUEST,
            Json(serde_json::json!({"error": "bad_refusal", "message": why})),
        )
            .into_response(),
        Ok(Err(e)) => {
            tracing::error!("{e}");
            StatusCode::INTERNAL_SERVER_ERROR.into_response()
        }
        Err(e) => {
            tracing::error!("device refusal task: {e}");
            StatusCode::INTERNAL_SERVER_ERROR.into_response()
        }
    }
}
