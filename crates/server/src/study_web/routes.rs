//! The participant's HTTP routes. Pages are static files under `web/study/`; these JSON endpoints are
//! all they talk to, and every one but `enter` needs the participant cookie (see `auth`).
//!
//! - `GET /` → `/study/` (keeping the query string: the entry link's ids)
//! - `POST /study/api/enter` `{"participant": ..}` or Prolific's `PROLIFIC_PID`, `STUDY_ID`, `SESSION_ID`;
//!   a new id spends one of the address's `study.new_ids_per_ip_per_minute` (429 `throttled` past it)
//! - `GET /study/api/state`: stage, current game, survey items, completion
//! - `POST /study/api/advance` a `study::JourneyEvent`: `begin`, `consent` `{agreed}`, `instructions-done`,
//!   `survey-submitted` `{answers}`
//! - `POST /study/api/play`: starts (or finds) the current game; `{token, game_id}` for `/ws`
//! - `POST /study/api/wait` `{"leave": bool}`: joins (or leaves) the waiting room of a game played
//!   with a partner; `GET /study/api/wait`: where the participant stands there (the page polls)
//! - `GET /study/resume?p=ID&r=TOKEN`: the researcher's resume link for a participant on a new
//!   device (made on the admin page; good once, until it expires). A browser that holds another
//!   participant's session is asked first (a page whose form posts the same to
//!   `POST /study/resume`, same origin only); the old `k=<the participant's secret>` links are
//!   refused, so nobody can hand a victim their own session (session fixation).
//! - a finished participant's link in a browser without their session answers only that the id has
//!   finished (`ParticipantView::finished_only`), unless the study signs its links

use super::auth;
use super::flow::{Study, StudyError};
use super::games::PlayTicket;
use axum::extract::{Query, RawQuery, State};
use axum::http::{header, HeaderMap, StatusCode};
use axum::response::{IntoResponse, Redirect, Response};
use axum::routing::{get, post};
use axum::{Json, Router};
use serde_json::Value;
use std::collections::HashMap;
use std::sync::Arc;
use study::view::ParticipantView;

/// The participant routes.
pub fn routes(study: Arc<Study>) -> Router {
    Router::new()
        .route("/", get(root))
        .route("/study/api/enter", post(enter))
        .route("/study/api/state", get(state))
        .route("/study/api/advance", post(advance))
        .route("/study/api/play", post(play))
        .route("/study/api/wait", get(wait_state).post(wait))
        .route("/study/resume", get(resume).post(resume_confirmed))
        .with_state(study)
}

impl IntoResponse for StudyError {
    fn into_response(self) -> Response {
        let (status, code) = self.status();
        if status.is_server_error() {
            tracing::error!("study request failed: {}", report::Chain(&self));
        }
        let body = ErrorBody {
            error: code,
            message: self.public_message(),
            full: self
                .full_page()
                .map(|(code, redirect_url)| FullPage { code, redirect_url }),
        };
        (status, Json(body)).into_response()
    }
}

/// A refused or failed request's body: `{"error": code, "message": ..}`, and for a full study
/// the `[full]` page's `full`.
#[derive(serde::Serialize)]
pub(super) struct ErrorBody<'a> {
    pub(super) error: &'static str,
    pub(super) message: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(super) full: Option<FullPage<'a>>,
}

/// The `[full]` page's completion code and redirect.
#[derive(serde::Serialize)]
pub(super) struct FullPage<'a> {
    pub(super) code: &'a str,
    pub(super) redirect_url: &'a str,
}

async fn root(RawQuery(q): RawQuery) -> Redirect {
    match q {
        Some(q) if !q.is_empty() => Redirect::to(&format!("/study/?{q}")),
        _ => Redirect::to("/study/"),
    }
}

async fn participant(
    study: &Arc<Study>,
    headers: &HeaderMap,
) -> Result<study::ParticipantId, StudyError> {
    study
        .authenticate(auth::cookie(headers, auth::PARTICIPANT_COOKIE))
        .await
}

async fn enter(
    State(study): State<Arc<Study>>,
    client: Option<axum::Extension<crate::ClientAddr>>,
    headers: HeaderMap,
    Json(params): Json<HashMap<String, Value>>,
) -> Result<Response, StudyError> {
    let pairs: Vec<(String, String)> = params
        .into_iter()
        .filter_map(|(k, v)| match v {
            Value::String(s) => Some((k, s)),
            _ => None,
        })
        .collect();
    // A cookie of this same participant is their proof of having started here.
    let cookie = auth::cookie(&headers, auth::PARTICIPANT_COOKIE);
    let (id, fresh, session) = study
        .enter(
            client.map(|c| c.0 .0),
            &pairs,
            cookie.and_then(|c| c.split_once('.')).map(|(_, s)| s),
        )
        .await?;
    let mut view = study.state(&id).await?;
    // A finished id in a browser without its session: the code goes only through a signed link.
    if !session && !study.config.links.signed {
        view = view.finished_only();
    }
    let mut res = Json(view).into_response();
    if let Some(secret) = fresh {
        let set = auth::participant_cookie(&headers, id.as_str(), &secret);
        if let Ok(v) = set.parse() {
            res.headers_mut().insert(header::SET_COOKIE, v);
        }
    }
    Ok(res)
}

async fn state(
    State(study): State<Arc<Study>>,
    headers: HeaderMap,
) -> Result<Json<ParticipantView>, StudyError> {
    let id = participant(&study, &headers).await?;
    Ok(Json(study.state(&id).await?))
}

async fn advance(
    State(study): State<Arc<Study>>,
    headers: HeaderMap,
    Json(event): Json<study::JourneyEvent>,
) -> Result<Json<ParticipantView>, StudyError> {
    let id = participant(&study, &headers).await?;
    let view = study.advance(&id, event).await.map_err(|e| study.full(e))?;
    Ok(Json(view))
}

async fn play(
    State(study): State<Arc<Study>>,
    headers: HeaderMap,
) -> Result<Json<PlayTicket>, StudyError> {
    let id = participant(&study, &headers).await?;
    Ok(Json(study.play(&id).await?))
}

/// `POST /study/api/wait`'s body.
#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct WaitRequest {
    /// Leave the room instead of joining it.
    #[serde(default)]
    leave: bool,
}

async fn wait(
    State(study): State<Arc<Study>>,
    headers: HeaderMap,
    Json(req): Json<WaitRequest>,
) -> Result<Json<super::WaitView>, StudyError> {
    let id = participant(&study, &headers).await?;
    Ok(Json(study.wait(&id, req.leave).await?))
}

async fn wait_state(
    State(study): State<Arc<Study>>,
    headers: HeaderMap,
) -> Result<Json<super::WaitView>, StudyError> {
    let id = participant(&study, &headers).await?;
    Ok(Json(study.wait_state(&id).await?))
}

async fn resume(
    State(study): State<Arc<Study>>,
    headers: HeaderMap,
    Query(q): Query<HashMap<String, String>>,
) -> Result<Response, StudyError> {
    let (id, token) = resume_params(&q)?;
    // Another participant's session in this browser: ask before replacing it.
    if let Ok(current) = participant(&study, &headers).await {
        if current != id {
            return Ok(confirm_switch(&current, &id, &token));
        }
    }
    switched(&study, &headers, &id, &token).await
}

/// `POST /study/resume` (the confirmation page's form): the switch, from this origin only.
async fn resume_confirmed(
    State(study): State<Arc<Study>>,
    headers: HeaderMap,
    axum::Form(q): axum::Form<HashMap<String, String>>,
) -> Result<Response, StudyError> {
    if !auth::same_origin(&headers) {
        return Err(StudyError::BadResume(
            "a resume link can only be confirmed on this study's own page".into(),
        ));
    }
    let (id, token) = resume_params(&q)?;
    switched(&study, &headers, &id, &token).await
}

/// The participant and token of a resume link; the old `k=` links are refused with a message.
fn resume_params(
    q: &HashMap<String, String>,
) -> Result<(study::ParticipantId, String), StudyError> {
    let bad = |m: &str| StudyError::BadResume(m.to_string());
    if q.contains_key("k") && !q.contains_key("r") {
        return Err(bad(
            "this resume link is of an old kind that is no longer accepted: ask the \
                        researchers for a new one",
        ));
    }
    let (Some(p), Some(r)) = (q.get("p"), q.get("r")) else {
        return Err(bad(
            "this resume link is incomplete: open the exact link you were given",
        ));
    };
    let id = study::ParticipantId::new(p).map_err(|_| bad("this resume link is not valid"))?;
    if r.len() != 32 || !r.bytes().all(|b| b.is_ascii_hexdigit()) {
        return Err(bad("this resume link is not valid"));
    }
    Ok((id, r.clone()))
}

/// Uses up the resume link and gives the browser the participant's (fresh) session.
async fn switched(
    study: &Arc<Study>,
    headers: &HeaderMap,
    id: &study::ParticipantId,
    token: &str,
) -> Result<Response, StudyError> {
    let secret = study.redeem_resume(id, token).await?;
    tracing::info!(participant = %id, "resume link used");
    let set = auth::participant_cookie(headers, id.as_str(), &secret);
    let mut res = Redirect::to("/study/").into_response();
    if let Ok(v) = set.parse() {
        res.headers_mut().insert(header::SET_COOKIE, v);
    }
    Ok(res)
}

/// The page asking a browser that takes part as `current` whether to become `id` (no script: a
/// form that posts the link back, and a link to stay). Ids and the token are `[A-Za-z0-9_-]`.
fn confirm_switch(
    current: &study::ParticipantId,
    id: &study::ParticipantId,
    token: &str,
) -> Response {
    let page = format!(
        "<!doctype html><html lang=\"en\"><head><meta charset=\"utf-8\"><title>Switch participant?</title>\
         <link rel=\"stylesheet\" href=\"/study/study.css\"></head><body><main>\
         <h1>Switch participant?</h1>\
         <p>This browser is taking part in the study as <code>{current}</code>. The link you opened \
         moves the session of <code>{id}</code> here; <code>{current}</code> would then no longer be \
         open in this browser.</p>\
         <form method=\"post\" action=\"/study/resume\">\
         <input type=\"hidden\" name=\"p\" value=\"{id}\"><input type=\"hidden\" name=\"r\" value=\"{token}\">\
         <p><button type=\"submit\">Continue as {id}</button> or <a href=\"/study/\">stay {current}</a></p>\
         </form></main></body></html>"
    );
    (
        StatusCode::OK,
        [(header::CONTENT_TYPE, "text/html; charset=utf-8")],
        page,
    )
        .into_response()
}
