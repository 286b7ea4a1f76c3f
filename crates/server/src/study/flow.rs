//! The participant's journey on the server: one [`Journey`] per participant behind its own lock,
//! games spawned from the journey's [`GameRequest`]s, and each game's log turned into its outcome.
//!
//! Every change goes through the same steps under the participant's lock: apply the event to the
//! journey, save the record (atomically, `study::StudyStore::save`), then answer. A game is spawned
//! only when the participant's page asks for it (`play`); its log is written under `<data>/games/`
//! by the game task and hard-linked into the participant's directory under the journey's log name
//! at spawn, so both names see every line as it is written. When the game ends a watcher task reads
//! the log, computes the outcome (v for training rounds, through `study::game_outcome`) and
//! advances the journey; a page asking for its game before the watcher got there does the same
//! work itself (it is idempotent), so a participant never sees a finished game offered again.

use super::auth;
use crate::app::App;
use crate::game::{GameHandle, Status};
use crate::spec::GameSpec;
use ::study::{
    Entry, Event, GameOutcome, GameRequest, Journey, Millis, ParticipantId, Stage, StudyStore,
};
use kitchen::Kitchen;
use serde_json::{json, Value};
use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering::SeqCst};
use std::sync::{Arc, Mutex};
use std::time::Duration;
use teaching::ReferenceCache;
use tokio::sync::{Mutex as AsyncMutex, Notify};

/// Registry sessions made for study games carry this prefix in their participant label, so the
/// server's game source never hands them a game of its own.
pub(crate) const STUDY_LABEL: &str = "study:";

/// What a participant-facing request can fail with; each maps to an HTTP status in `routes`.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// The entry URL is unusable (no id, bad id, Prolific required...).
    #[error(transparent)]
    Entry(#[from] ::study::EntryError),
    /// This participant id already started in another browser (no matching secret).
    #[error("this participant id has already started the study in another browser; please continue there, or contact the researchers")]
    InUse,
    /// No valid participant cookie.
    #[error("no study session: open the study from the link you were given")]
    NoSession,
    /// The study needs signed links and this one's `sig` is missing or wrong.
    #[error("this study link is not valid: open the exact link you were given, or contact the researchers")]
    BadLink,
    /// The event is not one a page may send, or not now.
    #[error("{0}")]
    Refused(String),
    /// The journey refused the event.
    #[error(transparent)]
    Journey(#[from] ::study::JourneyError),
    /// The data directory failed.
    #[error(transparent)]
    Store(#[from] ::study::StoreError),
    /// The game could not be started.
    #[error("the game could not be started: {0}")]
    Game(String),
}

/// The game spawned for the participant's current game record.
struct Running {
    log: String,
    handle: GameHandle,
}

/// One participant in memory.
struct Live {
    journey: Journey,
    /// The registry session their games are played in (made on first `play`).
    token: Option<String>,
    game: Option<Running>,
}

/// The study layer's shared state.
pub struct Study {
    /// The game server underneath.
    pub app: Arc<App>,
    /// The study file.
    pub config: Arc<::study::Config>,
    /// The study's data directory.
    pub store: Arc<StudyStore>,
    pub(crate) admin: auth::Admin,
    kitchens: Mutex<HashMap<String, Arc<Kitchen>>>,
    cache: Arc<ReferenceCache>,
    live: Mutex<HashMap<ParticipantId, Arc<AsyncMutex<Live>>>>,
    entering: AsyncMutex<()>,
    watchers: AtomicUsize,
    watchers_done: Notify,
}

/// Runs a store write (it fsyncs) without holding up the worker's other tasks, game ticks among
/// them: on a multi-thread runtime the worker hands its queue to another thread meanwhile.
fn durable<T>(f: impl FnOnce() -> T) -> T {
    use tokio::runtime::{Handle, RuntimeFlavor};
    match Handle::try_current().map(|h| h.runtime_flavor()) {
        Ok(RuntimeFlavor::MultiThread) => tokio::task::block_in_place(f),
        _ => f(),
    }
}

/// Wall clock in whole milliseconds (the study records' clock).
pub(crate) fn now() -> Millis {
    crate::protocol::now_ms() as Millis
}

impl Study {
    /// The study layer over `app`, with its data in `store`; `admin_token` enables `/admin`.
    pub fn new(app: Arc<App>, store: StudyStore, admin_token: Option<String>) -> Arc<Study> {
        Arc::new(Study {
            config: Arc::clone(store.config()),
            store: Arc::new(store),
            app,
            admin: auth::Admin::new(admin_token),
            kitchens: Mutex::new(HashMap::new()),
            // Reference games against `onnx:`/`plan:` robots read their files like the games do.
            cache: Arc::new(ReferenceCache::with_files(Arc::new(
                crate::spec::ServerFiles,
            ))),
            live: Mutex::new(HashMap::new()),
            entering: AsyncMutex::new(()),
            watchers: AtomicUsize::new(0),
            watchers_done: Notify::new(),
        })
    }

    /// Whether the admin pages are enabled (an admin token is configured).
    pub fn admin_enabled(&self) -> bool {
        self.admin.enabled()
    }

    /// Waits until every game-end watcher has recorded its game (after the server stopped).
    pub async fn settled(&self) {
        loop {
            let notified = self.watchers_done.notified();
            if self.watchers.load(SeqCst) == 0 {
                return;
            }
            notified.await;
        }
    }

    fn live_map(&self) -> std::sync::MutexGuard<'_, HashMap<ParticipantId, Arc<AsyncMutex<Live>>>> {
        self.live.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// The participant's in-memory slot, loading their record on first use. A record whose game was
    /// started by an earlier server process is resumed with `interrupted` (that game is over).
    fn slot(&self, id: &ParticipantId) -> Result<Option<Arc<AsyncMutex<Live>>>, StudyError> {
        let mut map = self.live_map();
        if let Some(s) = map.get(id) {
            return Ok(Some(Arc::clone(s)));
        }
        let Some(mut journey) = self.store.load(id)? else {
            return Ok(None);
        };
        let before = journey.record().clone();
        journey.interrupted(now())?;
        if *journey.record() != before {
            durable(|| self.store.save(&journey))?;
        }
        let slot = Arc::new(AsyncMutex::new(Live {
            journey,
            token: None,
            game: None,
        }));
        map.insert(id.clone(), Arc::clone(&slot));
        Ok(Some(slot))
    }

    /// A participant arriving with the entry URL's parameters. Returns their id and, for a first
    /// visit, the secret to set as their cookie. `secret` is the one their browser sent, if any.
    pub async fn enter(
        &self,
        params: &[(String, String)],
        secret: Option<&str>,
    ) -> Result<(ParticipantId, Option<String>), StudyError> {
        let entry = Entry::from_query(
            params.iter().map(|(k, v)| (k.as_str(), v.as_str())),
            &self.config.prolific,
        )?;
        let id = entry.participant.clone();
        if self.config.links.signed {
            let sig = params
                .iter()
                .find(|(k, _)| k == "sig")
                .map(|(_, v)| v.as_str());
            if !sig.is_some_and(|s| {
                ::study::links::verify_link(&self.config.links.secret, id.as_str(), s)
            }) {
                return Err(StudyError::BadLink);
            }
        }
        let _guard = self.entering.lock().await;
        let dir = self.store.participant_dir(&id);
        let known = self.slot(&id)?.is_some();
        if known {
            match auth::read_secret(&dir) {
                Some(stored) if secret.is_some_and(|s| auth::ct_eq(s, &stored)) => {
                    return Ok((id, None))
                }
                Some(_) => return Err(StudyError::InUse),
                None => {} // the record was saved but the secret never written: a crash; issue one
            }
        } else {
            let journey = durable(|| self.store.enter(&entry, now()))?;
            self.live_map().insert(
                id.clone(),
                Arc::new(AsyncMutex::new(Live {
                    journey,
                    token: None,
                    game: None,
                })),
            );
        }
        let fresh = auth::write_secret(&dir).map_err(|e| {
            StudyError::Store(::study::StoreError::Io {
                path: dir.clone(),
                source: e,
            })
        })?;
        Ok((id, Some(fresh)))
    }

    /// The participant a cookie value (`<id>.<secret>`) names, if the secret matches.
    pub fn authenticate(&self, cookie: Option<&str>) -> Result<ParticipantId, StudyError> {
        let (id, secret) = cookie
            .and_then(|c| c.split_once('.'))
            .ok_or(StudyError::NoSession)?;
        let id = ParticipantId::new(id).map_err(|_| StudyError::NoSession)?;
        let stored =
            auth::read_secret(&self.store.participant_dir(&id)).ok_or(StudyError::NoSession)?;
        if auth::ct_eq(secret, &stored) {
            Ok(id)
        } else {
            Err(StudyError::NoSession)
        }
    }

    async fn locked(
        &self,
        id: &ParticipantId,
    ) -> Result<tokio::sync::OwnedMutexGuard<Live>, StudyError> {
        let slot = self.slot(id)?.ok_or(StudyError::NoSession)?;
        Ok(slot.lock_owned().await)
    }

    /// What the participant's page shows now.
    pub async fn state(self: &Arc<Self>, id: &ParticipantId) -> Result<Value, StudyError> {
        let mut live = self.locked(id).await?;
        self.settle(&mut live).await?;
        Ok(self.view(&live))
    }

    /// Applies a page's event (begin, consent, instructions-done, survey-submitted).
    pub async fn advance(
        self: &Arc<Self>,
        id: &ParticipantId,
        event: Event,
    ) -> Result<Value, StudyError> {
        let mut live = self.locked(id).await?;
        self.settle(&mut live).await?;
        let at = now();
        match &event {
            Event::GameStarted { .. } | Event::GameEnded { .. } => {
                return Err(StudyError::Refused(format!(
                    "{} is the server's event, not the page's",
                    event.name()
                )))
            }
            Event::Consent { agreed: true } if *live.journey.stage() == Stage::Consent => {
                // Assignment (append + fsync to the assignment log) happens before consent is recorded.
                durable(|| self.store.assign(&mut live.journey, at))?;
            }
            _ => {}
        }
        live.journey.advance(event, at)?;
        durable(|| self.store.save(&live.journey))?;
        Ok(self.view(&live))
    }

    /// Starts (or finds) the current game; returns the token and game id for the play page.
    pub async fn play(self: &Arc<Self>, id: &ParticipantId) -> Result<Value, StudyError> {
        let mut live = self.locked(id).await?;
        self.settle(&mut live).await?;
        let Some(req) = live.journey.game_request() else {
            return Err(StudyError::Refused(format!(
                "there is no game at stage {}",
                live.journey.stage().name()
            )));
        };
        if let Some(r) = &live.game {
            if r.log == req.log {
                let token = live.token.clone().unwrap_or_default();
                return Ok(json!({"token": token, "game_id": r.handle.id, "log": r.log}));
            }
        }
        let token = match &live.token {
            Some(t) if self.app.registry.session(t).await.is_some() => t.clone(),
            _ => {
                let label = format!("{STUDY_LABEL}{id}");
                let t = self
                    .app
                    .registry
                    .create_reserved_session(label)
                    .map_err(|e| StudyError::Game(e.to_string()))?;
                live.token = Some(t.clone());
                t
            }
        };
        let spec = self.spec_for(&req)?;
        let handle = self
            .app
            .registry
            .assign(&token, spec)
            .await
            .map_err(|e| StudyError::Game(e.to_string()))?;
        self.link_log(id, &handle.id, &req.log);
        live.journey.advance(
            Event::GameStarted {
                log: req.log.clone(),
            },
            now(),
        )?;
        durable(|| self.store.save(&live.journey))?;
        live.game = Some(Running {
            log: req.log.clone(),
            handle: handle.clone(),
        });
        self.watch(id.clone(), req.log.clone(), handle.clone());
        Ok(json!({"token": token, "game_id": handle.id, "log": req.log}))
    }

    /// The game server's spec for a study game: the study's layout, robot, seed, roles and meta.
    fn spec_for(&self, req: &GameRequest) -> Result<GameSpec, StudyError> {
        let kitchen = self.kitchen(&req.layout)?;
        Ok(GameSpec {
            kitchen,
            horizon: req.horizon,
            tick: Duration::from_millis(req.tick_ms),
            human: req.human,
            robots: req.robots(),
            seed: Some(req.seed),
            // Every state in the log: the admin's live view and the export's steps table read them.
            state_every: 1,
            grace: self.app.config.net.grace(),
            start_timeout: self.app.config.net.start_timeout(),
            roles: Some(crate::protocol::Roles {
                labels: req.roles.clone(),
                title: Some(req.title.clone()),
                instruction: Some(req.instruction.clone()),
            }),
            meta: req.meta.clone(),
        })
    }

    /// The compiled layout `name`, compiled once per server.
    pub(crate) fn kitchen(&self, name: &str) -> Result<Arc<Kitchen>, StudyError> {
        let mut k = self.kitchens.lock().unwrap_or_else(|p| p.into_inner());
        if let Some(kitchen) = k.get(name) {
            return Ok(Arc::clone(kitchen));
        }
        let layout = layouts::find(name, &self.app.config.server.layout_dirs)
            .map_err(|e| StudyError::Game(format!("layout {name:?}: {e}")))?;
        layouts::check_served_size(&layout).map_err(StudyError::Game)?;
        let kitchen = Arc::new(
            Kitchen::new(layout).map_err(|e| StudyError::Game(format!("layout {name:?}: {e}")))?,
        );
        k.insert(name.to_string(), Arc::clone(&kitchen));
        Ok(kitchen)
    }

    fn games_log(&self, game_id: &str) -> PathBuf {
        self.app
            .registry
            .env()
            .games_dir
            .join(format!("{game_id}.jsonl"))
    }

    /// Makes the participant's `<log>` name for the game's log (a hard link: same file, two names).
    fn link_log(&self, id: &ParticipantId, game_id: &str, log: &str) {
        let target = self.store.log_path(id, log);
        // A leftover from a crash between spawning and saving; its lines live on under games/.
        let _ = std::fs::remove_file(&target);
        if let Err(e) = std::fs::hard_link(self.games_log(game_id), &target) {
            tracing::warn!(
                "cannot link {}: {e}; the log is copied when the game ends",
                target.display()
            );
        }
    }

    /// Records the game's end once it has ended.
    fn watch(self: &Arc<Self>, id: ParticipantId, log: String, handle: GameHandle) {
        self.watchers.fetch_add(1, SeqCst);
        let study = Arc::clone(self);
        tokio::spawn(async move {
            handle.ended().await;
            match study.locked(&id).await {
                Ok(mut live) => {
                    if let Err(e) = study.settle(&mut live).await {
                        tracing::error!(participant = %id, log, "recording the game's end: {e}");
                    }
                }
                Err(e) => tracing::error!(participant = %id, "recording the game's end: {e}"),
            }
            study.watchers.fetch_sub(1, SeqCst);
            study.watchers_done.notify_waiters();
        });
    }

    /// If the participant's game has ended, reads its log and advances the journey past it.
    async fn settle(&self, live: &mut Live) -> Result<(), StudyError> {
        let Some(r) = &live.game else {
            return Ok(());
        };
        if !matches!(r.handle.status(), Status::Ended(_)) {
            return Ok(());
        }
        let (log, game_id) = (r.log.clone(), r.handle.id.clone());
        let handle = r.handle.clone();
        live.game = None;
        let Some(req) = live.journey.game_request().filter(|q| q.log == log) else {
            return Ok(()); // already recorded
        };
        let id = live.journey.record().participant.clone();
        let path = self.store.log_path(&id, &log);
        if !path.exists() {
            std::fs::copy(self.games_log(&game_id), &path).map_err(|e| {
                StudyError::Store(::study::StoreError::Io {
                    path: path.clone(),
                    source: e,
                })
            })?;
        }
        let kitchen = self.kitchen(&req.layout)?;
        let ending = handle.ended().await;
        let outcome = if ending.steps == 0 && ending.reason != sessionlog::EndReason::Horizon {
            // Left before `start` (or the game could not run): not an attempt at playing.
            GameOutcome::Aborted {
                reason: format!("{}{}", ::study::record::NOT_STARTED, ending.reason),
            }
        } else {
            self.outcome(path, req, kitchen).await
        };
        let at = now();
        let ended = |outcome| Event::GameEnded {
            log: log.clone(),
            outcome,
        };
        if let Err(e) = live.journey.advance(ended(outcome), at) {
            // A finished round without a usable v cannot teach: record it as cut short instead.
            tracing::error!(participant = %id, log, "game outcome refused: {e}");
            live.journey.advance(
                ended(GameOutcome::Aborted {
                    reason: format!("outcome refused: {e}"),
                }),
                at,
            )?;
        }
        durable(|| self.store.save(&live.journey))?;
        Ok(())
    }

    /// The game's outcome from its log (off the async workers: reference games may be simulated).
    async fn outcome(&self, path: PathBuf, req: GameRequest, kitchen: Arc<Kitchen>) -> GameOutcome {
        let text = match std::fs::read_to_string(&path) {
            Ok(t) => t,
            Err(e) => {
                return GameOutcome::Aborted {
                    reason: format!("log unreadable: {e}"),
                }
            }
        };
        let log = match sessionlog::read(&text) {
            Ok(l) => l,
            Err(e) => {
                return GameOutcome::Aborted {
                    reason: format!("log unreadable: {e}"),
                }
            }
        };
        let seeds = teaching::round::REFERENCE_SEEDS;
        let cache = Arc::clone(&self.cache);
        let result = tokio::task::spawn_blocking(move || {
            ::study::game_outcome(&log, &req, &kitchen, &cache, seeds).map_err(|e| e.to_string())
        })
        .await
        .unwrap_or_else(|e| Err(format!("panicked: {e}")));
        result.unwrap_or_else(|e| GameOutcome::Aborted {
            reason: format!("outcome: {e}"),
        })
    }

    /// The page's view of a participant: stage, the current game's title and roles, the survey,
    /// the completion. The condition's name is not shown (participants are blind to it).
    fn view(&self, live: &Live) -> Value {
        let j = &live.journey;
        let r = j.record();
        let stage = j.stage();
        let mut v = json!({
            "participant": r.participant.as_str(),
            "stage": stage.name(),
            "detail": stage,
            "progress": progress(&self.config, r),
        });
        if let Some(req) = j.game_request() {
            v["game"] = json!({
                "title": req.title,
                "instruction": req.instruction,
                "roles": req.roles,
                "you": req.human,
                "kind": req.slot.kind(),
                "attempt": req.attempt,
                "steps": req.horizon,
                "running": live.game.as_ref().is_some_and(|g| g.log == req.log),
            });
        }
        if *stage == Stage::Survey {
            v["survey"] = json!(self.config.survey);
        }
        if let Some(c) = j.completion() {
            v["completion"] = json!({"code": c.code, "redirect_url": c.redirect_url});
        }
        v["played"] = r
            .games
            .iter()
            .filter_map(|g| match &g.outcome {
                Some(GameOutcome::Finished(res)) => Some(json!({
                    "slot": g.slot.name(), "soups": res.soups, "score": res.sparse_total,
                })),
                _ => None,
            })
            .collect();
        v
    }

    /// Every known participant's summary, for the admin pages, and the participants whose record
    /// could not be loaded (`{"participant", "file", "reason"}`): one bad record hides only itself.
    pub(crate) async fn summaries(&self) -> Result<(Vec<Value>, Vec<Value>), StudyError> {
        let mut out = Vec::new();
        let mut errors = Vec::new();
        for id in self.store.participants()? {
            let slot = match self.slot(&id) {
                Ok(Some(slot)) => slot,
                Ok(None) => continue,
                Err(e) => {
                    errors.push(json!({
                        "participant": id.as_str(),
                        "file": format!("participants/{id}/study.json"),
                        "reason": record_reason(&e),
                    }));
                    continue;
                }
            };
            let live = slot.lock().await;
            let r = live.journey.record();
            out.push(json!({
                "participant": id.as_str(),
                "stage": live.journey.stage().name(),
                "detail": live.journey.stage(),
                "condition": r.condition.as_ref().map(|a| a.condition.clone()),
                "games_done": r.games.iter().filter(|g| g.outcome.is_some()).count(),
                "created_ms": r.created_ms,
                "last_ms": r.stage_times.last().map(|s| s.at),
                "playing": live.game.as_ref().map(|g| json!({
                    "log": g.log, "game_id": g.handle.id, "status": status_json(&g.handle.status()),
                })),
            }));
        }
        Ok((out, errors))
    }

    /// The participant's record and the log name of their running game, for the admin pages.
    pub(crate) async fn record_of(
        &self,
        id: &ParticipantId,
    ) -> Result<Option<(Value, Option<String>)>, StudyError> {
        let Some(slot) = self.slot(id)? else {
            return Ok(None);
        };
        let live = slot.lock().await;
        let record = serde_json::to_value(live.journey.record()).unwrap_or(Value::Null);
        Ok(Some((record, live.game.as_ref().map(|g| g.log.clone()))))
    }
}

/// Why a participant's record could not be loaded, without the server's path to it.
fn record_reason(e: &StudyError) -> String {
    match e {
        StudyError::Store(::study::StoreError::Record { reason, .. }) => reason.clone(),
        StudyError::Store(::study::StoreError::Io { source, .. }) => source.to_string(),
        other => other.to_string(),
    }
}

/// Games finished and games in the whole schedule (first attempts), for a progress bar.
fn progress(config: &::study::Config, r: &::study::StudyRecord) -> Value {
    let total =
        u32::from(config.tutorial.enabled) + config.training_rounds() + config.evaluation.games;
    let done = r
        .games
        .iter()
        .filter(|g| g.outcome.is_some())
        .map(|g| g.slot)
        .collect::<std::collections::HashSet<_>>()
        .len();
    json!({"done": done, "total": total})
}

/// A game status as JSON.
pub(crate) fn status_json(s: &Status) -> Value {
    match s {
        Status::Waiting => json!({"state": "waiting"}),
        Status::Running { step } => json!({"state": "running", "step": step}),
        Status::Paused { step } => json!({"state": "paused", "step": step}),
        Status::Ended(e) => {
            json!({"state": "ended", "reason": e.reason, "steps": e.steps, "score": e.score})
        }
    }
}
