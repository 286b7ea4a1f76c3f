//! The admin routes: who is where, condition counts, live games, and the data. Every route but
//! login needs the admin token (see `auth`); without a configured token they all answer 404.
//!
//! - `GET /admin` → `/study/admin.html` (the page; it holds no data itself)
//! - `POST /admin/api/login` `{"token": ..}` → session cookie; `POST /admin/api/logout`
//! - `GET /admin/api/overview`: counts per condition, every participant's stage, running games
//! - `GET /admin/api/participants/{id}`: the record and the files
//! - `POST /admin/api/participants/{id}/resume-link`: a resume link for the participant (good once,
//!   for [`RESUME_VALID_MS`]; a new one replaces the last)
//! - `GET /admin/api/participants/{id}/files/{name}`: one of the listed files
//! - `GET /admin/api/participants/{id}/live`: the running game's latest state (the page polls it)
//! - `POST /admin/api/participants/{id}/release`: drop the id's browser secret (someone else took it)
//! - `POST /admin/api/purge` `{"idle_minutes": 10}`: delete ids that never played (no condition, no
//!   game started) and were idle that long, so a flood of junk entries does not stay in the list;
//!   at most `auth::PURGES_PER_MINUTE` a minute server-wide (429 `throttled` past it)
//! - the live view reads the running game's `watch` (`GameHandle::live`), never the log
//! - `GET /admin/api/data.tar`: assignments, every record and log, and the exported CSV tables
//! - `GET /admin/api/tables?rows=N`: the first N rows (default 8, at most
//!   `study::export::PREVIEW_ROWS`) of each exported table, as cells (`study::export::TablePreview`)
//!
//! Every `POST` (login aside, which needs the token itself) must send a JSON content type and come
//! from the admin page's own origin (`auth::admin_write_ok`): the admin cookie is `SameSite`, and a
//! page on another port of the same host is the same site, so the cookie alone proves nothing.
//!
//! Paths are never taken from a request: the id must be a valid participant id, and the file
//! name must be one of the names the study service lists in that participant's directory. Every
//! file operation runs in the service, on a blocking thread.

pub use super::auth::PURGES_PER_MINUTE;
use super::auth::{self, Admin};
use super::flow::{now, Study, StudyError};
use super::routes::ErrorBody;
use super::tar;
use crate::game::Status;
use axum::extract::{FromRequestParts, Path as UrlPath, State};
use axum::http::request::Parts;
use axum::http::{header, HeaderMap, StatusCode};
use axum::response::{IntoResponse, Redirect, Response};
use axum::routing::{get, post};
use axum::{Json, Router};
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::collections::HashMap;
use std::path::Path;
use std::sync::Arc;
use study::store::DataFile;
use study::view::{ConditionCount, GameStatus, Playing, RecordError, Seeds, Summary};
use study::ParticipantId;

/// The admin routes.
pub fn routes(study: Arc<Study>) -> Router {
    Router::new()
        .route(
            "/admin",
            get(|| async { Redirect::to("/study/admin.html") }),
        )
        .route("/admin/api/login", post(login))
        .route("/admin/api/logout", post(logout))
        .route("/admin/api/overview", get(overview))
        .route("/admin/api/participants/{id}", get(participant))
        .route("/admin/api/participants/{id}/files/{name}", get(file))
        .route("/admin/api/participants/{id}/live", get(live))
        .route("/admin/api/participants/{id}/release", post(release))
        .route(
            "/admin/api/participants/{id}/resume-link",
            post(resume_link),
        )
        .route("/admin/api/purge", post(purge))
        .route("/admin/api/data.tar", get(data_tar))
        .route("/admin/api/tables", get(tables_preview))
        .route("/admin/api/report.html", get(report_html))
        .layer(axum::middleware::from_fn_with_state(
            Arc::clone(&study),
            slow_failures,
        ))
        .with_state(study)
}

/// A refused login, Bearer token or stale admin cookie waits [`auth::FAIL_PAUSE`], after the
/// earlier failures of the same client address ([`crate::ClientAddr`]): guessing is slow, and a
/// flood of wrong tokens from one address does not delay the admin's request from another.
async fn slow_failures(
    State(study): State<Arc<Study>>,
    req: axum::extract::Request,
    next: axum::middleware::Next,
) -> Response {
    let tried = req.uri().path() == "/admin/api/login" || study.admin.attempted(req.headers());
    let client = req.extensions().get::<crate::ClientAddr>().map(|c| c.0);
    let res = next.run(req).await;
    if tried && study.admin.enabled() && res.status() == StatusCode::UNAUTHORIZED {
        let client = client.unwrap_or(std::net::Ipv4Addr::UNSPECIFIED.into());
        study.admin.failed_attempt(client).await;
    }
    res
}

/// An admin request refused or failed, as its answer: an [`ErrorBody`] with its status, or the
/// study's own error.
struct Refusal(Response);

impl From<StudyError> for Refusal {
    fn from(e: StudyError) -> Self {
        Refusal(e.into_response())
    }
}

impl IntoResponse for Refusal {
    fn into_response(self) -> Response {
        self.0
    }
}

/// What an admin handler answers.
type Answer = Result<Response, Refusal>;

/// `{"error": code, "message": ..}` with `status`.
fn refusal(status: StatusCode, error: &'static str, message: impl Into<String>) -> Refusal {
    let body = ErrorBody {
        error,
        message: message.into(),
        full: None,
    };
    Refusal((status, Json(body)).into_response())
}

/// No admin token (401), or none configured (404).
fn refuse(admin: &Admin) -> Refusal {
    if admin.enabled() {
        refusal(
            StatusCode::UNAUTHORIZED,
            "unauthorized",
            "admin token required",
        )
    } else {
        refusal(
            StatusCode::NOT_FOUND,
            "admin_disabled",
            "no admin token configured (study file [admin] or its environment variable)",
        )
    }
}

fn not_found(what: &str) -> Refusal {
    refusal(StatusCode::NOT_FOUND, "not_found", what)
}

/// How long a resume link made on the admin page stays good (if not used first): 24 hours.
pub const RESUME_VALID_MS: u64 = 24 * 60 * 60 * 1000;

/// An admin request that may read: the admin's token (Bearer or session cookie) checked, the
/// study for the handler.
struct Reads(Arc<Study>);

/// An admin request that may change things (a `POST`): the token checked as for [`Reads`], and
/// the admin page's own origin.
struct Writes(Arc<Study>);

/// The admin's token, Bearer or session cookie.
fn admin_only(study: &Study, headers: &HeaderMap) -> Result<(), Refusal> {
    if study.admin.allows(headers) {
        Ok(())
    } else {
        // Wrong Bearer tokens are slowed down like wrong logins (`slow_failures`).
        Err(refuse(&study.admin))
    }
}

impl FromRequestParts<Arc<Study>> for Reads {
    type Rejection = Refusal;

    async fn from_request_parts(parts: &mut Parts, study: &Arc<Study>) -> Result<Self, Refusal> {
        admin_only(study, &parts.headers)?;
        Ok(Reads(Arc::clone(study)))
    }
}

impl FromRequestParts<Arc<Study>> for Writes {
    type Rejection = Refusal;

    async fn from_request_parts(parts: &mut Parts, study: &Arc<Study>) -> Result<Self, Refusal> {
        admin_only(study, &parts.headers)?;
        same_origin_only(&parts.headers)?;
        Ok(Writes(Arc::clone(study)))
    }
}

/// A state-changing admin request from anywhere but the admin page itself: 403 `cross_origin`.
fn same_origin_only(headers: &HeaderMap) -> Result<(), Refusal> {
    auth::admin_write_ok(headers).map_err(|why| refusal(StatusCode::FORBIDDEN, "cross_origin", why))
}

/// `{"ok": true}`: done.
#[derive(Serialize)]
struct Done {
    ok: bool,
}

async fn login(
    State(study): State<Arc<Study>>,
    headers: HeaderMap,
    Json(body): Json<Value>,
) -> Answer {
    let token = body["token"].as_str().unwrap_or("");
    if !study.admin.enabled() || !study.admin.token_ok(token) {
        // Slowed down per client address (`slow_failures`); the token's length makes guessing
        // hopeless anyway.
        return Err(refuse(&study.admin));
    }
    let set = study.admin.open_session(&headers);
    let mut res = Json(Done { ok: true }).into_response();
    if let Ok(v) = set.parse() {
        res.headers_mut().insert(header::SET_COOKIE, v);
    }
    Ok(res)
}

async fn logout(State(study): State<Arc<Study>>, headers: HeaderMap) -> Answer {
    same_origin_only(&headers)?;
    study.admin.close_session(&headers);
    Ok(Json(Done { ok: true }).into_response())
}

/// `GET /admin/api/overview`.
#[derive(Serialize)]
struct Overview {
    study: String,
    conditions: Vec<ConditionCount>,
    participants: Vec<Summary>,
    errors: Vec<RecordError>,
    games_active: usize,
    /// Recruits the device check turned away (`device-refusals.jsonl` lines).
    device_refusals: usize,
}

/// A game status as the admin's JSON.
pub(crate) fn game_status(s: &Status) -> GameStatus {
    match s {
        Status::Waiting => GameStatus::Waiting,
        Status::Running { step } => GameStatus::Running { step: *step },
        Status::Paused { step } => GameStatus::Paused { step: *step },
        Status::Ended(e) => GameStatus::Ended {
            reason: e.reason,
            steps: e.steps,
            score: e.score,
        },
    }
}

async fn overview(Reads(study): Reads) -> Answer {
    let (counts, mut participants, errors, device_refusals) = study
        .blocking(|s| {
            let counts = s.service.store().counts();
            let (participants, errors) = s.service.summaries(now())?;
            let refusals =
                study::refusals::read_refusals(s.service.store().root()).map_or(0, |r| r.len());
            Ok((counts, participants, errors, refusals))
        })
        .await?;
    let running: HashMap<ParticipantId, (String, crate::game::GameHandle)> = study
        .running()
        .into_iter()
        .map(|(id, log, h)| (id, (log, h)))
        .collect();
    for p in &mut participants {
        if let Some((log, h)) = running.get(&p.participant) {
            p.playing = Some(Playing {
                log: log.clone(),
                game_id: h.id.clone(),
                status: game_status(&h.status()),
            });
        }
    }
    let conditions = study
        .config
        .conditions
        .iter()
        .zip(&counts)
        .map(|(c, n)| ConditionCount {
            name: c.name.clone(),
            teacher: String::from(c.teacher),
            count: *n,
            target: study.config.study.target_per_condition,
        })
        .collect();
    Ok(Json(Overview {
        study: study.config.study.name.clone(),
        conditions,
        participants,
        errors,
        games_active: study.app.registry.active_games(),
        device_refusals,
    })
    .into_response())
}

/// `GET /admin/api/participants/{id}`.
#[derive(Serialize)]
struct ParticipantDetail {
    record: study::StudyRecord,
    /// The record's 64-bit seeds as strings (the record's numbers lose digits in JavaScript).
    seeds: Seeds,
    files: Vec<String>,
}

/// A valid participant id from the URL (404 if not).
fn participant_id(id: &str) -> Result<ParticipantId, Refusal> {
    ParticipantId::new(id).map_err(|_| not_found("no such participant"))
}

async fn participant(Reads(study): Reads, UrlPath(id): UrlPath<String>) -> Answer {
    let id = participant_id(&id)?;
    let d = study
        .blocking(move |s| Ok(s.service.detail(&id, now())?))
        .await?
        .ok_or_else(|| not_found("no such participant"))?;
    Ok(Json(ParticipantDetail {
        seeds: Seeds::of(&d.record),
        record: d.record,
        files: d.files,
    })
    .into_response())
}

/// Releases a participant id: their secret is dropped, so the next entry with the id (the real
/// person, after someone else took it) gets a fresh cookie and the old browser loses access. The
/// record and its games stay.
async fn release(Writes(study): Writes, UrlPath(id): UrlPath<String>) -> Answer {
    let id = participant_id(&id)?;
    let pid = id.clone();
    let released = study
        .blocking(move |s| Ok(s.service.release(&pid)?))
        .await?;
    if released {
        tracing::info!(participant = %id, "participant id released by the admin");
    }
    Ok(Json(Released {
        released,
        message: (!released).then_some("the id holds no browser"),
    })
    .into_response())
}

/// `POST /admin/api/participants/{id}/release`: whether the id held a browser's secret.
#[derive(Serialize)]
struct Released {
    released: bool,
    #[serde(skip_serializing_if = "Option::is_none")]
    message: Option<&'static str>,
}

/// Makes a resume link for the participant: `{"resume_link": "/study/resume?p=..&r=..",
/// "expires_ms": ..}`. Only the newest link is good, once, for [`RESUME_VALID_MS`]; using it
/// gives the browser a fresh session and the browser that held the id loses it.
async fn resume_link(Writes(study): Writes, UrlPath(id): UrlPath<String>) -> Answer {
    let id = participant_id(&id)?;
    let (resume_link, expires_ms) = study
        .resume_link(&id, RESUME_VALID_MS)
        .await?
        .ok_or_else(|| not_found("no such participant"))?;
    tracing::info!(participant = %id, "resume link made by the admin");
    Ok(Json(ResumeLink {
        resume_link,
        expires_ms,
    })
    .into_response())
}

/// `POST /admin/api/participants/{id}/resume-link`: the link's path and its expiry.
#[derive(Serialize)]
struct ResumeLink {
    resume_link: String,
    /// Milliseconds since the epoch.
    expires_ms: study::Millis,
}

/// `POST /admin/api/purge` `{"idle_minutes": n}` (default 10).
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PurgeRequest {
    #[serde(default = "default_idle_minutes")]
    idle_minutes: u64,
}

fn default_idle_minutes() -> u64 {
    10
}

/// Deletes participants who never played (no condition, no game started) and were idle for
/// `idle_minutes`: junk ids from a flood of entries, or visitors who left at the landing page.
async fn purge(Writes(study): Writes, Json(body): Json<PurgeRequest>) -> Answer {
    if !study.admin.allow_purge(std::time::Instant::now()) {
        return Err(refusal(
            StatusCode::TOO_MANY_REQUESTS,
            "throttled",
            format!(
                "at most {} purges a minute; try again in a moment",
                auth::PURGES_PER_MINUTE
            ),
        ));
    }
    let idle_ms = body.idle_minutes.saturating_mul(60_000);
    let ids = study
        .blocking(move |s| Ok(s.service.purge_unplayed(now(), idle_ms)?))
        .await?;
    study.forget(&ids);
    tracing::info!(
        purged = ids.len(),
        "participants who never played purged by the admin"
    );
    Ok(Json(Purged {
        purged: ids.len(),
        participants: ids,
    })
    .into_response())
}

/// `POST /admin/api/purge`: how many ids were deleted, and which.
#[derive(Serialize)]
struct Purged {
    purged: usize,
    participants: Vec<ParticipantId>,
}

async fn file(Reads(study): Reads, UrlPath((id, name)): UrlPath<(String, String)>) -> Answer {
    let id = participant_id(&id)?;
    let n = name.clone();
    let bytes = study
        .blocking(move |s| Ok(s.service.file(&id, &n)?))
        .await?
        .ok_or_else(|| not_found("no such file"))?;
    let mime = if name.ends_with(".json") {
        "application/json"
    } else {
        "application/x-ndjson"
    };
    Ok(([(header::CONTENT_TYPE, mime)], bytes).into_response())
}

/// `GET /admin/api/participants/{id}/live`: the running game's latest state, from the game's
/// own watch (nothing is read from disk).
#[derive(Serialize)]
struct LiveView {
    playing: bool,
    #[serde(flatten)]
    game: Option<LiveGame>,
}

#[derive(Serialize)]
struct LiveGame {
    log: String,
    layout: Value,
    #[serde(serialize_with = "shared_value")]
    state: Arc<Value>,
    tick: u32,
    horizon: u32,
    #[serde(serialize_with = "sessionlog::num::scalar::serialize")]
    score: f64,
    player: usize,
    /// Every seat a person plays in this game (the watched one included); the others are robots.
    people: Vec<LivePerson>,
    roles: Vec<String>,
    title: String,
    status: GameStatus,
}

/// A person at the watched game: their seat and participant id.
#[derive(Serialize)]
struct LivePerson {
    player: usize,
    participant: String,
}

/// The game's shared state JSON, serialised without a copy.
fn shared_value<S: serde::Serializer>(v: &Arc<Value>, s: S) -> Result<S::Ok, S::Error> {
    v.as_ref().serialize(s)
}

const NOT_PLAYING: LiveView = LiveView {
    playing: false,
    game: None,
};

async fn live(Reads(study): Reads, UrlPath(id): UrlPath<String>) -> Answer {
    let id = participant_id(&id)?;
    let running = study.running();
    let Some((_, log, handle)) = running.iter().find(|(p, _, _)| *p == id).cloned() else {
        return Ok(Json(NOT_PLAYING).into_response());
    };
    // Everyone playing the same game (its log): a game of several people has one entry each.
    let together: Vec<ParticipantId> = running
        .into_iter()
        .filter(|(_, l, _)| *l == log)
        .map(|(p, _, _)| p)
        .collect();
    let found = study
        .blocking(move |s| {
            let at = now();
            let Some(j) = s.service.journey(&id, at)? else {
                return Ok(None);
            };
            let Some(req) = j.game_request().filter(|r| r.log == log) else {
                return Ok(None);
            };
            let mut people = Vec::new();
            for p in &together {
                let seat = s
                    .service
                    .journey(p, at)?
                    .and_then(|j| j.game_request().filter(|r| r.log == log))
                    .map(|r| r.human);
                if let Some(player) = seat {
                    people.push(LivePerson {
                        player,
                        participant: p.to_string(),
                    });
                }
            }
            people.sort_by_key(|p| p.player);
            let kitchen = s.kitchen(&req.layout)?;
            let layout = crate::protocol::layout_json(kitchen.layout());
            Ok(Some((req, people, layout, kitchen)))
        })
        .await?;
    let Some((req, people, layout, kitchen)) = found else {
        return Ok(Json(NOT_PLAYING).into_response());
    };
    let now = handle.live();
    Ok(Json(LiveView {
        playing: true,
        game: Some(LiveGame {
            log: req.log,
            layout,
            state: Arc::new(kitchen.state_to_json(&now.state)),
            tick: now.tick,
            horizon: req.horizon,
            score: now.score,
            player: req.human,
            people,
            roles: req.roles,
            title: req.title,
            status: game_status(&handle.status()),
        }),
    })
    .into_response())
}

/// `GET /admin/api/report.html`: `coach study report`'s page from the live data directory (the
/// admin's Results section). Read on demand: it reads every log (`?check=1` only answers whether
/// the admin may, 204, and reads nothing). Served sandboxed with a policy of its own: the page has
/// no script and the header keeps it from running any; its inline styles are allowed, and only
/// this site's admin page may frame it.
async fn report_html(
    Reads(study): Reads,
    axum::extract::RawQuery(query): axum::extract::RawQuery,
) -> Answer {
    if query.as_deref() == Some("check=1") {
        return Ok(StatusCode::NO_CONTENT.into_response());
    }
    let html = study
        .blocking(|s| {
            let root = s.service.store().root().to_path_buf();
            study::results::read(&root)
                .map(|r| r.files().html)
                .map_err(StudyError::from)
        })
        .await?;
    Ok((
        [
            (header::CONTENT_TYPE, "text/html; charset=utf-8"),
            (
                header::CONTENT_SECURITY_POLICY,
                "sandbox; default-src 'none'; style-src 'unsafe-inline'; img-src data:; \
                     frame-ancestors 'self'",
            ),
            (header::X_FRAME_OPTIONS, "SAMEORIGIN"),
            (header::CACHE_CONTROL, "no-store"),
        ],
        html,
    )
        .into_response())
}

/// `GET /admin/api/tables?rows=N`: the CSV preview, typed rows from `study::export` (the same
/// safe cells as the download's tables), so the page never splits CSV text itself.
#[derive(Serialize)]
struct TablesView {
    tables: Vec<study::export::TablePreview>,
}

/// `?rows=N` of the preview; anything else in the query is refused.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PreviewQuery {
    rows: Option<usize>,
}

async fn tables_preview(
    Reads(study): Reads,
    query: Result<axum::extract::Query<PreviewQuery>, axum::extract::rejection::QueryRejection>,
) -> Answer {
    let rows = match query {
        Ok(q) => q.rows.unwrap_or(8),
        Err(e) => {
            return Err(refusal(
                StatusCode::BAD_REQUEST,
                "bad_request",
                e.body_text(),
            ))
        }
    };
    let tables = study
        .blocking(move |s| {
            let root = s.service.store().root().to_path_buf();
            let tables = study::export::tables(&root)
                .map_err(|e| StudyError::Refused(report::Chain(&e).to_string()))?;
            tables.preview(rows).map_err(StudyError::Refused)
        })
        .await?;
    Ok((
        [(header::CACHE_CONTROL, "no-store")],
        Json(TablesView { tables }),
    )
        .into_response())
}

async fn data_tar(Reads(study): Reads) -> Answer {
    let file = study
        .blocking(|s| {
            let root = s.service.store().root().to_path_buf();
            let files = s.service.data_files()?;
            build_tar(&root, &files).map_err(StudyError::Refused)
        })
        .await?;
    let file = tokio::fs::File::from_std(file);
    // Streamed from the (already unlinked) temp file, so a big study is not held in memory.
    let stream = futures_util::stream::unfold(file, |mut f| async move {
        use tokio::io::AsyncReadExt;
        let mut buf = vec![0u8; 64 * 1024];
        match f.read(&mut buf).await {
            Ok(0) => None,
            Ok(n) => {
                buf.truncate(n);
                Some((Ok::<_, std::io::Error>(buf), f))
            }
            Err(e) => Some((Err(e), f)),
        }
    });
    Ok((
        [
            (header::CONTENT_TYPE, "application/x-tar"),
            (
                header::CONTENT_DISPOSITION,
                "attachment; filename=\"study-data.tar\"",
            ),
        ],
        axum::body::Body::from_stream(stream),
    )
        .into_response())
}

/// The archive, in an unlinked temp file open for reading: `study-data/<file>` for every file the
/// service lists (assignments, records, logs), and `study-data/tables/*.csv` from `study::export`.
fn build_tar(root: &Path, files: &[DataFile]) -> Result<std::fs::File, String> {
    use std::io::{Seek, Write};
    let mtime = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let scratch = std::env::temp_dir().join(format!("coach-export-{}", auth::random_secret()));
    std::fs::create_dir_all(&scratch).map_err(|e| format!("{}: {e}", scratch.display()))?;
    let result = (|| {
        let io = |e: std::io::Error| e.to_string();
        let tar_path = scratch.join("study-data.tar");
        let file = std::fs::OpenOptions::new()
            .create_new(true)
            .read(true)
            .write(true)
            .open(&tar_path)
            .map_err(io)?;
        let mut out = tar::Archive::new(std::io::BufWriter::new(file));
        let read = |p: &Path| std::fs::read(p).map_err(|e| format!("{}: {e}", p.display()));
        // A bad record or log is listed in `tables/errors.csv`; it never stops the download.
        let mut tables = study::export::tables(root).map_err(|e| report::Chain(&e).to_string())?;
        for f in files {
            match std::fs::read(&f.path) {
                Ok(data) => tar::append(&mut out, &format!("study-data/{}", f.rel), &data, mtime)
                    .map_err(io)?,
                Err(e) => tables.errors.push(study::export::ErrorRow {
                    participant: f
                        .participant
                        .as_ref()
                        .map_or("", |p| p.as_str())
                        .to_string(),
                    file: f.rel.clone(),
                    reason: format!("not archived: {e}"),
                }),
            }
        }
        let csv_dir = scratch.join("tables");
        for p in tables
            .write_csv(&csv_dir)
            .map_err(|e| report::Chain(&e).to_string())?
        {
            let name = p
                .file_name()
                .and_then(|n| n.to_str())
                .unwrap_or("table.csv");
            let path = format!("study-data/tables/{name}");
            tar::append(&mut out, &path, &read(&p)?, mtime).map_err(io)?;
        }
        tar::finish(&mut out).map_err(io)?;
        let mut out = out.into_inner().map_err(io)?;
        out.flush().map_err(io)?;
        let mut file = out.into_inner().map_err(|e| e.to_string())?;
        file.rewind().map_err(io)?;
        Ok(file)
    })();
    // The open file outlives its name (unix); elsewhere the scratch dir may stay behind.
    let _ = std::fs::remove_dir_all(&scratch);
    result
}
