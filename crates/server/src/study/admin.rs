//! The admin routes: who is where, condition counts, live games, and the data. Every route but
//! login needs the admin token (see `auth`); without a configured token they all answer 404.
//!
//! - `GET /admin` → `/study/admin.html` (the page; it holds no data itself)
//! - `POST /admin/api/login` `{"token": ..}` → session cookie; `POST /admin/api/logout`
//! - `GET /admin/api/overview`: counts per condition, every participant's stage, running games
//! - `GET /admin/api/participants/{id}`: the record, the files, a resume link
//! - `GET /admin/api/participants/{id}/files/{name}`: one of the listed files
//! - `GET /admin/api/participants/{id}/live`: the running game's latest state (the page polls it)
//! - `POST /admin/api/participants/{id}/release`: drop the id's browser secret (someone else took it)
//! - `GET /admin/api/data.tar`: assignments, every record and log, and the exported CSV tables
//!
//! Paths are never taken from a request: the id must be a valid participant id that has a
//! directory, and the file name must be one of the names the server lists in that directory.

use super::auth::{self, Admin};
use super::flow::{Study, StudyError};
use super::tar;
use ::study::ParticipantId;
use axum::extract::{Path as UrlPath, State};
use axum::http::{header, HeaderMap, StatusCode};
use axum::response::{IntoResponse, Redirect, Response};
use axum::routing::{get, post};
use axum::{Json, Router};
use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use std::sync::Arc;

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
        .route("/admin/api/data.tar", get(data_tar))
        .with_state(study)
}

fn refuse(admin: &Admin) -> Response {
    if admin.enabled() {
        let body = json!({"error": "unauthorized", "message": "admin token required"});
        (StatusCode::UNAUTHORIZED, Json(body)).into_response()
    } else {
        let body = json!({"error": "admin_disabled",
            "message": "no admin token configured (study file [admin] or its environment variable)"});
        (StatusCode::NOT_FOUND, Json(body)).into_response()
    }
}

fn not_found(what: &str) -> Response {
    (
        StatusCode::NOT_FOUND,
        Json(json!({"error": "not_found", "message": what})),
    )
        .into_response()
}

macro_rules! admin_only {
    ($study:expr, $headers:expr) => {
        if !$study.admin.allows(&$headers) {
            if $study.admin.enabled() && $study.admin.attempted(&$headers) {
                // Wrong Bearer tokens are slowed down like wrong logins.
                $study.admin.failed_attempt().await;
            }
            return refuse(&$study.admin);
        }
    };
}

async fn login(
    State(study): State<Arc<Study>>,
    headers: HeaderMap,
    Json(body): Json<Value>,
) -> Response {
    let token = body["token"].as_str().unwrap_or("");
    if !study.admin.enabled() || !study.admin.token_ok(token) {
        // Slow down guessing (one failed attempt at a time, server-wide); the token's length makes
        // guessing hopeless anyway.
        if study.admin.enabled() {
            study.admin.failed_attempt().await;
        }
        return refuse(&study.admin);
    }
    let set = study.admin.open_session(&headers);
    let mut res = Json(json!({"ok": true})).into_response();
    if let Ok(v) = set.parse() {
        res.headers_mut().insert(header::SET_COOKIE, v);
    }
    res
}

async fn logout(State(study): State<Arc<Study>>, headers: HeaderMap) -> Response {
    study.admin.close_session(&headers);
    Json(json!({"ok": true})).into_response()
}

async fn overview(State(study): State<Arc<Study>>, headers: HeaderMap) -> Response {
    admin_only!(study, headers);
    let counts = study.store.counts();
    let conditions: Vec<Value> = study
        .config
        .conditions
        .iter()
        .zip(&counts)
        .map(|(c, n)| json!({"name": c.name, "teacher": String::from(c.teacher), "count": n}))
        .collect();
    match study.summaries().await {
        Ok((participants, errors)) => Json(json!({
            "study": study.config.study.name,
            "conditions": conditions,
            "participants": participants,
            "errors": errors,
            "games_active": study.app.registry.active_games(),
        }))
        .into_response(),
        Err(e) => e.into_response(),
    }
}

/// The participant's directory, if `id` is a valid id that has one.
fn participant_dir(study: &Study, id: &str) -> Option<(ParticipantId, PathBuf)> {
    let id = ParticipantId::new(id).ok()?;
    let dir = study.store.participant_dir(&id);
    dir.is_dir().then_some((id, dir))
}

/// The files an admin may download from a participant's directory: the record and the logs.
fn listed_files(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .filter(|e| e.file_type().is_ok_and(|t| t.is_file()))
        .filter_map(|e| e.file_name().into_string().ok())
        .filter(|n| !n.starts_with('.') && (n == "study.json" || n.ends_with(".jsonl")))
        .collect();
    names.sort();
    names
}

async fn participant(
    State(study): State<Arc<Study>>,
    headers: HeaderMap,
    UrlPath(id): UrlPath<String>,
) -> Response {
    admin_only!(study, headers);
    let Some((id, dir)) = participant_dir(&study, &id) else {
        return not_found("no such participant");
    };
    let record = match study.record_of(&id).await {
        Ok(Some((record, _))) => record,
        Ok(None) => Value::Null,
        Err(e) => return e.into_response(),
    };
    let resume = auth::read_secret(&dir).map(|k| format!("/study/resume?p={id}&k={k}"));
    Json(json!({"record": record, "files": listed_files(&dir), "resume_link": resume}))
        .into_response()
}

/// Releases a participant id: their secret is dropped, so the next entry with the id (the real
/// person, after someone else took it) gets a fresh cookie and the old browser loses access. The
/// record and its games stay.
async fn release(
    State(study): State<Arc<Study>>,
    headers: HeaderMap,
    UrlPath(id): UrlPath<String>,
) -> Response {
    admin_only!(study, headers);
    let Some((id, dir)) = participant_dir(&study, &id) else {
        return not_found("no such participant");
    };
    match std::fs::remove_file(dir.join(auth::SECRET_FILE)) {
        Ok(()) => {
            tracing::info!(participant = %id, "participant id released by the admin");
            Json(json!({"released": true})).into_response()
        }
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            Json(json!({"released": false, "message": "the id holds no browser"})).into_response()
        }
        Err(e) => StudyError::Refused(format!("releasing {id}: {e}")).into_response(),
    }
}

async fn file(
    State(study): State<Arc<Study>>,
    headers: HeaderMap,
    UrlPath((id, name)): UrlPath<(String, String)>,
) -> Response {
    admin_only!(study, headers);
    let Some((_, dir)) = participant_dir(&study, &id) else {
        return not_found("no such participant");
    };
    let Some(name) = listed_files(&dir).into_iter().find(|n| *n == name) else {
        return not_found("no such file");
    };
    match std::fs::read(dir.join(&name)) {
        Ok(bytes) => {
            let mime = if name.ends_with(".json") {
                "application/json"
            } else {
                "application/x-ndjson"
            };
            ([(header::CONTENT_TYPE, mime)], bytes).into_response()
        }
        Err(e) => StudyError::Refused(format!("reading {name}: {e}")).into_response(),
    }
}

async fn live(
    State(study): State<Arc<Study>>,
    headers: HeaderMap,
    UrlPath(id): UrlPath<String>,
) -> Response {
    admin_only!(study, headers);
    let Some((id, _)) = participant_dir(&study, &id) else {
        return not_found("no such participant");
    };
    let running = match study.record_of(&id).await {
        Ok(Some((_, running))) => running,
        Ok(None) => None,
        Err(e) => return e.into_response(),
    };
    let Some(log) = running else {
        return Json(json!({"playing": false})).into_response();
    };
    let text = std::fs::read_to_string(study.store.log_path(&id, &log)).unwrap_or_default();
    let parsed = match sessionlog::read(&text) {
        Ok(l) => l,
        Err(e) => return StudyError::Refused(format!("reading {log}: {e}")).into_response(),
    };
    let h = &parsed.header;
    let layout = kitchen::Layout::parse("log", &h.layout.name, &h.layout.source)
        .map(|l| crate::protocol::layout_json(&l))
        .unwrap_or(Value::Null);
    let state = parsed
        .steps
        .iter()
        .rev()
        .find_map(|s| s.state.clone())
        .unwrap_or_else(|| h.start_state.clone());
    let score: f64 = parsed.steps.iter().flat_map(|s| &s.sparse_r_by_agent).sum();
    let status = study
        .summaries()
        .await
        .ok()
        .and_then(|(all, _)| {
            all.into_iter()
                .find(|p| p["participant"] == id.as_str())
                .map(|p| p["playing"]["status"].clone())
        })
        .unwrap_or(Value::Null);
    Json(json!({
        "playing": true,
        "log": log,
        "layout": layout,
        "state": state,
        "tick": parsed.steps.len(),
        "horizon": h.horizon,
        "score": score,
        "player": h.meta.get("human"),
        "roles": h.meta.get("roles"),
        "title": h.meta.get("slot"),
        "status": status,
    }))
    .into_response()
}

async fn data_tar(State(study): State<Arc<Study>>, headers: HeaderMap) -> Response {
    admin_only!(study, headers);
    let root = study.store.root().to_path_buf();
    let ids = match study.store.participants() {
        Ok(ids) => ids,
        Err(e) => return StudyError::Store(e).into_response(),
    };
    let built = tokio::task::spawn_blocking(move || build_tar(&root, &ids)).await;
    let file = match built {
        Ok(Ok(file)) => tokio::fs::File::from_std(file),
        Ok(Err(e)) => return StudyError::Refused(e).into_response(),
        Err(e) => return StudyError::Refused(e.to_string()).into_response(),
    };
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
    (
        [
            (header::CONTENT_TYPE, "application/x-tar"),
            (
                header::CONTENT_DISPOSITION,
                "attachment; filename=\"study-data.tar\"",
            ),
        ],
        axum::body::Body::from_stream(stream),
    )
        .into_response()
}

/// The archive, in an unlinked temp file open for reading: `study-data/assignments.jsonl`,
/// `study-data/participants/<id>/<file>`, and `study-data/tables/*.csv` from `study::export`.
fn build_tar(root: &Path, ids: &[ParticipantId]) -> Result<std::fs::File, String> {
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
        let mut out = std::io::BufWriter::new(file);
        let read = |p: &Path| std::fs::read(p).map_err(|e| format!("{}: {e}", p.display()));
        // A bad record or log is listed in `tables/errors.csv`; it never stops the download.
        let mut tables =
            ::study::export::tables(root).map_err(|e| report::Chain(&e).to_string())?;
        let assignments = root.join("assignments.jsonl");
        if assignments.is_file() {
            let data = read(&assignments)?;
            tar::append(&mut out, "study-data/assignments.jsonl", &data, mtime).map_err(io)?;
        }
        for id in ids {
            let dir = root.join("participants").join(id.as_str());
            for name in listed_files(&dir) {
                let path = format!("study-data/participants/{id}/{name}");
                match std::fs::read(dir.join(&name)) {
                    Ok(data) => tar::append(&mut out, &path, &data, mtime).map_err(io)?,
                    Err(e) => tables.errors.push(::study::export::ErrorRow {
                        participant: id.to_string(),
                        file: format!("participants/{id}/{name}"),
                        reason: format!("not archived: {e}"),
                    }),
                }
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
        out.flush().map_err(io)?;
        let mut file = out.into_inner().map_err(|e| e.to_string())?;
        file.rewind().map_err(io)?;
        Ok(file)
    })();
    // The open file outlives its name (unix); elsewhere the scratch dir may stay behind.
    let _ = std::fs::remove_dir_all(&scratch);
    result
}
