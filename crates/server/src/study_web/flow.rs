//! The participant's journey on the server: a thin adapter from HTTP handlers to the synchronous
//! [`study::Service`], which owns the data directory. Every call into the service runs on a
//! blocking thread (`spawn_blocking`): it reads and fsyncs files, and may wait for the same
//! participant's other request. No lock is held across a file operation on an async worker: the
//! maps here are locked only to look up an entry, and the per-participant async lock only orders
//! one participant's requests (play, settle) while the service does the I/O elsewhere.
//!
//! Games (`games` module): spawned when the participant's page asks (`play`); a watcher task
//! records the end through the service, and a page asking before the watcher got there does the
//! same (it is idempotent), so a participant never sees a finished game offered again.

use super::auth;
use crate::app::App;
use crate::game::GameHandle;
use crate::limiter::Limiter;
use axum::http::StatusCode;
use kitchen::Kitchen;
use std::collections::HashMap;
use std::net::IpAddr;
use std::sync::atomic::AtomicUsize;
use std::sync::{Arc, Mutex, MutexGuard};
use study::view::ParticipantView;
use study::{Entry, JourneyEvent, Millis, ParticipantId, Service, ServiceError};
use teaching::ReferenceCache;
use tokio::sync::{Mutex as AsyncMutex, Notify};

/// Registry sessions made for study games carry this prefix in their participant label, so the
/// server's game source never hands them a game of its own.
pub(crate) const STUDY_LABEL: &str = "study:";

/// What a participant-facing request can fail with; each maps to an HTTP status in one place,
/// [`StudyError::status`].
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// The study's service refused the request or failed (its data directory, the journey).
    #[error(transparent)]
    Service(#[from] ServiceError),
    /// The entry URL is unusable (no id, bad id, Prolific required...).
    #[error(transparent)]
    Entry(#[from] study::EntryError),
    /// No valid participant cookie.
    #[error("no study session: open the study from the link you were given")]
    NoSession,
    /// The study needs signed links and this one's `sig` is missing, wrong, or of the old format.
    #[error(transparent)]
    BadLink(#[from] study::links::LinkError),
    /// A resume request the server refuses before asking the service (a malformed link).
    #[error("{0}")]
    BadResume(String),
    /// The `[full]` page of a full study (the service's [`ServiceError::Full`], filled in by
    /// `Study::full`).
    #[error("this study is full: thank you for your interest")]
    Full {
        /// `[full] code`.
        code: String,
        /// `[full] redirect_url` with `{code}` replaced.
        redirect_url: String,
    },
    /// Too many new participant ids from this address (`study.new_ids_per_ip_per_minute`).
    #[error("too many new participants from your network in the last minute; please wait a minute and try again")]
    Throttled,
    /// The server refuses the request: not one a page may send, or not now.
    #[error("{0}")]
    Refused(String),
    /// The participant repeats something too often (the waiting room's joins and leaves).
    #[error("{0}")]
    TooFast(String),
    /// The game could not be started.
    #[error("the game could not be started: {0}")]
    Game(String),
    /// The server failed inside (a worker panicked): logged in full, answered with no detail.
    #[error("internal error: {0}")]
    Internal(String),
}

impl From<study::StoreError> for StudyError {
    fn from(e: study::StoreError) -> Self {
        StudyError::Service(e.into())
    }
}

impl StudyError {
    /// The HTTP status and the body's `error` code.
    pub(crate) fn status(&self) -> (StatusCode, &'static str) {
        use study::links::LinkError;
        match self {
            StudyError::Service(e) => match e {
                ServiceError::InUse => (StatusCode::CONFLICT, "id_in_use"),
                ServiceError::Full => (StatusCode::FORBIDDEN, "study_full"),
                ServiceError::Unknown => (StatusCode::UNAUTHORIZED, "no_session"),
                ServiceError::Refused(_) | ServiceError::Journey(_) => {
                    (StatusCode::CONFLICT, "refused")
                }
                ServiceError::Store(_) => (StatusCode::INTERNAL_SERVER_ERROR, "store_error"),
                ServiceError::BadResume(_) => (StatusCode::FORBIDDEN, "bad_resume"),
            },
            StudyError::Entry(_) => (StatusCode::BAD_REQUEST, "bad_entry"),
            StudyError::Full { .. } => (StatusCode::FORBIDDEN, "study_full"),
            StudyError::NoSession => (StatusCode::UNAUTHORIZED, "no_session"),
            StudyError::BadLink(LinkError::OldFormat) => (StatusCode::FORBIDDEN, "old_link"),
            StudyError::BadLink(_) => (StatusCode::FORBIDDEN, "bad_link"),
            StudyError::BadResume(_) => (StatusCode::FORBIDDEN, "bad_resume"),
            StudyError::Throttled | StudyError::TooFast(_) => {
                (StatusCode::TOO_MANY_REQUESTS, "throttled")
            }
            StudyError::Refused(_) => (StatusCode::CONFLICT, "refused"),
            StudyError::Internal(_) => (StatusCode::INTERNAL_SERVER_ERROR, "internal_error"),
            StudyError::Game(_) => (StatusCode::SERVICE_UNAVAILABLE, "game_error"),
        }
    }

    /// The message the participant is shown: the error itself, except where it would name the
    /// server's insides (the data directory's paths, a panic), which stay in the server's log.
    pub(crate) fn public_message(&self) -> String {
        match self {
            StudyError::Service(ServiceError::Store(_)) => {
                "the server could not read or save your progress; please try again in a moment, \
                 or contact the researchers"
                    .to_string()
            }
            StudyError::Internal(_) => {
                "the server failed; please try again in a moment, or contact the researchers"
                    .to_string()
            }
            other => report::Chain(other).to_string(),
        }
    }

    /// The `[full]` page's code and redirect, for a full study's error (empty until
    /// `Study::full` fills them in).
    pub(crate) fn full_page(&self) -> Option<(&str, &str)> {
        match self {
            StudyError::Full { code, redirect_url } => Some((code, redirect_url)),
            StudyError::Service(ServiceError::Full) => Some(("", "")),
            _ => None,
        }
    }
}

/// A blocking worker's result: a panicked (or cancelled) worker is the server's fault, an
/// [`StudyError::Internal`], never a refusal of the participant's request.
pub(crate) fn joined<T>(
    r: Result<Result<T, StudyError>, tokio::task::JoinError>,
) -> Result<T, StudyError> {
    r.map_err(|e| StudyError::Internal(format!("the study's worker failed: {e}")))?
}

/// The game spawned for the participant's current game record.
pub(crate) struct Running {
    pub(crate) log: String,
    pub(crate) handle: GameHandle,
    /// The player index the participant plays in it.
    pub(crate) seat: usize,
    /// The registry token the participant plays it with.
    pub(crate) token: String,
    /// In an in-turn round: the member taught in it.
    pub(crate) student: Option<super::room::Taught>,
    /// When the ticket was handed out.
    pub(crate) issued: std::time::Instant,
}

/// What the server keeps per participant beside the service's journey.
#[derive(Default)]
pub(crate) struct Live {
    /// The registry session their games are played in (made on first `play`).
    pub(crate) token: Option<String>,
    pub(crate) game: Option<Running>,
}

/// The study layer's shared state.
pub struct Study {
    /// The game server underneath.
    pub app: Arc<App>,
    /// The study file.
    pub config: Arc<study::StudyConfig>,
    /// The study's data directory and journeys (call it on a blocking thread).
    pub service: Arc<Service>,
    pub(crate) admin: auth::Admin,
    /// Compiled layouts; locked only on blocking threads (compiling reads files).
    kitchens: Mutex<HashMap<String, Arc<Kitchen>>>,
    pub(crate) cache: Arc<ReferenceCache>,
    live: Mutex<HashMap<ParticipantId, Arc<AsyncMutex<Live>>>>,
    /// New ids per client address (`study.new_ids_per_ip_per_minute`).
    throttle: Limiter,
    pub(crate) watchers: AtomicUsize,
    pub(crate) watchers_done: Notify,
    /// Told (`notify_waiters`) each time the server moved a journey on: a game's end recorded, a
    /// page's event, a room event. An in-turn round's first member waits on it for the others.
    pub(crate) journeys_moved: Notify,
    /// The waiting room of conditions whose games need several people.
    pub(crate) room: super::room::Room,
}

/// Wall clock in whole milliseconds (the study records' clock).
pub(crate) fn now() -> Millis {
    crate::protocol::now_ms() as Millis
}

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

impl Study {
    /// The study layer over `app`, with its data directory in `service`; `admin_token` enables
    /// `/admin`.
    pub fn new(app: Arc<App>, service: Service, admin_token: Option<String>) -> Arc<Study> {
        let config = Arc::clone(service.config());
        if let Some(token) = admin_token.clone() {
            // `/metrics` takes the admin token too (`server.metrics`); a copy of the token, not
            // the study, so the app holds no reference to the study.
            let check: crate::app::AdminCheck = Box::new(move |h| auth::bearer_is(h, &token));
            let _ = app.admin_check.set(check);
        }
        let study = Arc::new(Study {
            room: super::room::Room::new(&config),
            throttle: Limiter::per_minute(config.study.new_ids_per_ip_per_minute),
            config,
            service: Arc::new(service),
            app,
            admin: auth::Admin::new(admin_token),
            kitchens: Mutex::new(HashMap::new()),
            // Reference games against `onnx:`/`plan:` robots read their files like the games do.
            cache: Arc::new(ReferenceCache::with_files(Arc::new(
                crate::spec::ServerFiles,
            ))),
            live: Mutex::new(HashMap::new()),
            watchers: AtomicUsize::new(0),
            watchers_done: Notify::new(),
            journeys_moved: Notify::new(),
        });
        study.start_room_timer();
        study
    }

    /// `err` with the `[full]` page's code and redirect filled in, when it is the full study's.
    pub(crate) fn full(&self, err: StudyError) -> StudyError {
        match err {
            StudyError::Full { .. } | StudyError::Service(ServiceError::Full) => {
                let f = &self.config.full;
                StudyError::Full {
                    code: f.code.clone(),
                    redirect_url: f.redirect_url.replace("{code}", &f.code),
                }
            }
            other => other,
        }
    }

    /// Whether the admin pages are enabled (an admin token is configured).
    pub fn admin_enabled(&self) -> bool {
        self.admin.enabled()
    }

    /// Waits until every game-end watcher has recorded its game (after the server stopped).
    pub async fn settled(&self) {
        loop {
            let notified = self.watchers_done.notified();
            if self.watchers.load(std::sync::atomic::Ordering::SeqCst) == 0 {
                return;
            }
            notified.await;
        }
    }

    /// Runs `f` with the service on a blocking thread.
    pub(crate) async fn blocking<T: Send + 'static>(
        self: &Arc<Self>,
        f: impl FnOnce(&Study) -> Result<T, StudyError> + Send + 'static,
    ) -> Result<T, StudyError> {
        let me = Arc::clone(self);
        joined(tokio::task::spawn_blocking(move || f(&me)).await)
    }

    /// The participant's server-side slot (made on first use; no I/O).
    pub(crate) fn live_slot(&self, id: &ParticipantId) -> Arc<AsyncMutex<Live>> {
        Arc::clone(lock(&self.live).entry(id.clone()).or_default())
    }

    /// Forgets the server-side slots of `ids` (after a purge).
    pub(crate) fn forget(&self, ids: &[ParticipantId]) {
        let mut map = lock(&self.live);
        for id in ids {
            map.remove(id);
        }
    }

    /// The running game of every participant that has one: (participant, log, handle).
    pub(crate) fn running(&self) -> Vec<(ParticipantId, String, GameHandle)> {
        let slots: Vec<_> = lock(&self.live)
            .iter()
            .map(|(id, s)| (id.clone(), Arc::clone(s)))
            .collect();
        slots
            .into_iter()
            .filter_map(|(id, s)| {
                // A slot busy with a request is skipped this time; the page polls again.
                let live = s.try_lock().ok()?;
                let r = live.game.as_ref()?;
                Some((id, r.log.clone(), r.handle.clone()))
            })
            .collect()
    }

    /// The games of participants other than `me` still waiting for their first `start` whose
    /// ticket was handed out at least `older_than` ago: the ones a full server may expire (a
    /// game ignores it once a socket is open on it).
    pub(crate) fn unopened_tickets(
        &self,
        me: &ParticipantId,
        older_than: std::time::Duration,
    ) -> Vec<GameHandle> {
        let slots: Vec<_> = lock(&self.live)
            .iter()
            .filter(|(id, _)| *id != me)
            .map(|(_, s)| Arc::clone(s))
            .collect();
        slots
            .into_iter()
            .filter_map(|s| {
                let live = s.try_lock().ok()?;
                let r = live.game.as_ref()?;
                let waiting = matches!(r.handle.status(), crate::game::Status::Waiting);
                (waiting && r.issued.elapsed() >= older_than).then(|| r.handle.clone())
            })
            .collect()
    }

    /// A participant arriving from `ip` with the entry URL's parameters. Returns their id, for a
    /// first visit the secret to set as their cookie, and whether the browser holds their
    /// session (see [`study::Entered::session`]). `secret` is the one their browser sent.
    pub async fn enter(
        self: &Arc<Self>,
        ip: Option<IpAddr>,
        params: &[(String, String)],
        secret: Option<&str>,
    ) -> Result<(ParticipantId, Option<String>, bool), StudyError> {
        let entry = Entry::from_query(
            params.iter().map(|(k, v)| (k.as_str(), v.as_str())),
            &self.config.prolific,
        )?;
        if self.config.links.signed {
            let sig = params
                .iter()
                .find(|(k, _)| k == "sig")
                .map(|(_, v)| v.as_str());
            study::links::verify_entry(
                &self.config.links.secret,
                &self.config.study.name,
                params.iter().map(|(k, v)| (k.as_str(), v.as_str())),
                sig,
            )?;
        }
        let presented = secret.map(str::to_string);
        let fresh = auth::random_secret();
        let issued = fresh.clone();
        let entered = self
            .blocking(move |s| {
                // Only a new id spends the address's budget; known ids are answered as before.
                if let Some(ip) = ip {
                    let known = s
                        .service
                        .store()
                        .participant_dir(&entry.participant)
                        .is_dir();
                    if !known && !s.throttle.allow(ip, std::time::Instant::now()) {
                        return Err(StudyError::Throttled);
                    }
                }
                Ok(s.service
                    .enter(&entry, presented.as_deref(), &fresh, now())?)
            })
            .await
            .map_err(|e| self.full(e))?;
        Ok((
            entered.id,
            entered.issued.then_some(issued),
            entered.session,
        ))
    }

    /// Makes a resume link for participant `id`, good once within `valid_ms`: the path and its
    /// expiry (ms since the epoch), or `None` for an id without a record.
    pub async fn resume_link(
        self: &Arc<Self>,
        id: &ParticipantId,
        valid_ms: Millis,
    ) -> Result<Option<(String, Millis)>, StudyError> {
        let token = auth::random_secret();
        let (pid, t) = (id.clone(), token.clone());
        let expires = self
            .blocking(move |s| Ok(s.service.issue_resume(&pid, &t, now(), valid_ms)?))
            .await?;
        Ok(expires.map(|e| (format!("/study/resume?p={id}&r={token}"), e)))
    }

    /// Uses up participant `id`'s resume link `token`: returns the browser secret to set as the
    /// cookie (a fresh one; the browser that held the id before loses it).
    pub async fn redeem_resume(
        self: &Arc<Self>,
        id: &ParticipantId,
        token: &str,
    ) -> Result<String, StudyError> {
        let fresh = auth::random_secret();
        let (pid, t, f) = (id.clone(), token.to_string(), fresh.clone());
        self.blocking(move |s| Ok(s.service.redeem_resume(&pid, &t, &f, now())?))
            .await?;
        Ok(fresh)
    }

    /// The participant a cookie value (`<id>.<secret>`) names, if the secret matches.
    pub async fn authenticate(
        self: &Arc<Self>,
        cookie: Option<&str>,
    ) -> Result<ParticipantId, StudyError> {
        let (id, secret) = cookie
            .and_then(|c| c.split_once('.'))
            .ok_or(StudyError::NoSession)?;
        let id = ParticipantId::new(id).map_err(|_| StudyError::NoSession)?;
        let secret = secret.to_string();
        self.blocking(move |s| {
            if s.service.authenticate(&id, &secret) {
                Ok(id)
            } else {
                Err(StudyError::NoSession)
            }
        })
        .await
    }

    /// What the participant's page shows now.
    pub async fn state(
        self: &Arc<Self>,
        id: &ParticipantId,
    ) -> Result<ParticipantView, StudyError> {
        let slot = self.live_slot(id);
        let mut live = slot.lock().await;
        self.settle(&mut live, id).await?;
        self.view(&live, id).await
    }

    /// Applies a page's event (begin, consent, instructions-done, survey-submitted).
    pub async fn advance(
        self: &Arc<Self>,
        id: &ParticipantId,
        event: JourneyEvent,
    ) -> Result<ParticipantView, StudyError> {
        let slot = self.live_slot(id);
        let mut live = slot.lock().await;
        self.settle(&mut live, id).await?;
        let pid = id.clone();
        let running = live.game.is_some();
        let view = self
            .blocking(move |s| {
                let j = s.service.advance(&pid, event, now())?;
                Ok(ParticipantView::of(
                    &j,
                    running && j.game_request().is_some(),
                ))
            })
            .await;
        self.journeys_moved.notify_waiters();
        view
    }

    /// The page's view of the participant, with whether their current game is running.
    pub(crate) async fn view(
        self: &Arc<Self>,
        live: &Live,
        id: &ParticipantId,
    ) -> Result<ParticipantView, StudyError> {
        let pid = id.clone();
        let running_log = live.game.as_ref().map(|g| g.log.clone());
        self.blocking(move |s| {
            let j = s
                .service
                .journey(&pid, now())?
                .ok_or(StudyError::NoSession)?;
            let running = j
                .game_request()
                .is_some_and(|r| running_log.as_deref() == Some(r.log.as_str()));
            Ok(ParticipantView::of(&j, running))
        })
        .await
    }

    /// The compiled layout `name`, compiled once per server. Blocking threads only.
    pub(crate) fn kitchen(&self, name: &str) -> Result<Arc<Kitchen>, StudyError> {
        let mut k = lock(&self.kitchens);
        if let Some(kitchen) = k.get(name) {
            return Ok(Arc::clone(kitchen));
        }
        let layout = layouts::find(name, &self.app.config.server.layout_dirs)
            .map_err(|e| StudyError::Game(format!("layout {name:?}: {}", report::Chain(&e))))?;
        layouts::check_served_size(&layout).map_err(StudyError::Game)?;
        let kitchen = Arc::new(
            Kitchen::new(layout).map_err(|e| StudyError::Game(format!("layout {name:?}: {e}")))?,
        );
        k.insert(name.to_string(), Arc::clone(&kitchen));
        Ok(kitchen)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use axum::response::IntoResponse;

    /// Every event's fields, as text: the server's log, for a test to read.
    #[derive(Clone, Default)]
    struct Captured(Arc<Mutex<Vec<String>>>);

    impl tracing::Subscriber for Captured {
        fn enabled(&self, _: &tracing::Metadata<'_>) -> bool {
            true
        }
        fn new_span(&self, _: &tracing::span::Attributes<'_>) -> tracing::span::Id {
            tracing::span::Id::from_u64(1)
        }
        fn record(&self, _: &tracing::span::Id, _: &tracing::span::Record<'_>) {}
        fn record_follows_from(&self, _: &tracing::span::Id, _: &tracing::span::Id) {}
        fn event(&self, event: &tracing::Event<'_>) {
            struct Text(String);
            impl tracing::field::Visit for Text {
                fn record_debug(&mut self, f: &tracing::field::Field, v: &dyn std::fmt::Debug) {
                    self.0.push_str(&format!("{}={v:?} ", f.name()));
                }
            }
            let mut text = Text(String::new());
            event.record(&mut text);
            self.0.lock().unwrap().push(text.0);
        }
        fn enter(&self, _: &tracing::span::Id) {}
        fn exit(&self, _: &tracing::span::Id) {}
    }

    /// A panicked worker is a 500 that names nothing of the panic (issue 25): the participant is
    /// not told their request was refused, and the panic's text stays in the server's log, which
    /// has it.
    #[tokio::test]
    async fn a_panicked_worker_is_an_internal_error_with_no_detail() {
        let r: Result<Result<(), StudyError>, _> =
            tokio::task::spawn_blocking(|| panic!("secret detail /srv/data")).await;
        let e = joined(r).unwrap_err();
        assert!(matches!(e, StudyError::Internal(_)), "{e:?}");
        let log = Captured::default();
        let res = tracing::subscriber::with_default(log.clone(), || e.into_response());
        assert_eq!(res.status(), axum::http::StatusCode::INTERNAL_SERVER_ERROR);
        // The server's log has it in full.
        let logged = log.0.lock().unwrap().clone();
        assert!(
            logged
                .iter()
                .any(|l| l.contains("the study's worker failed") && l.contains("panicked")),
            "{logged:?}"
        );
        let body = axum::body::to_bytes(res.into_body(), 1 << 16)
            .await
            .unwrap();
        let body = String::from_utf8_lossy(&body);
        assert!(body.contains("internal_error"), "{body}");
        assert!(
            !body.contains("secret detail") && !body.contains("/srv"),
            "{body}"
        );
    }
}
