//! A study game's life on the server: spawned from the journey's [`GameRequest`] when the page
//! asks (`play`), its log named in the participant's directory by the service, and its end
//! recorded by a watcher task (or by the next page request, whichever comes first).

use super::flow::{now, Live, Running, Study, StudyError, STUDY_LABEL};
use crate::game::{GameHandle, Status};
use crate::spec::GameSpec;
use ::study::{GameEnd, GameRequest, ParticipantId};
use serde::Serialize;
use std::path::PathBuf;
use std::sync::atomic::Ordering::SeqCst;
use std::sync::Arc;
use std::time::Duration;

/// What the play page needs to open the game's websocket.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct PlayTicket {
    /// The registry token for `/ws`.
    pub token: String,
    /// The game's id.
    pub game_id: String,
    /// The game's log name in the participant's directory.
    pub log: String,
}

impl Study {
    /// Starts (or finds) the current game; returns the token and game id for the play page.
    pub async fn play(self: &Arc<Self>, id: &ParticipantId) -> Result<PlayTicket, StudyError> {
        let slot = self.live_slot(id);
        let mut live = slot.lock().await;
        self.settle(&mut live, id).await?;
        let pid = id.clone();
        let (req, spec) = self
            .blocking(move |s| {
                let j = s
                    .service
                    .journey(&pid, now())?
                    .ok_or(StudyError::NoSession)?;
                let Some(req) = j.game_request() else {
                    return Err(StudyError::Refused(format!(
                        "there is no game at stage {}",
                        j.stage().name()
                    )));
                };
                let spec = s.spec_for(&req)?;
                Ok((req, spec))
            })
            .await?;
        if let Some(r) = &live.game {
            if r.log == req.log {
                return Ok(PlayTicket {
                    token: live.token.clone().unwrap_or_default(),
                    game_id: r.handle.id.clone(),
                    log: r.log.clone(),
                });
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
                    .map_err(|e| StudyError::Game(report::Chain(&e).to_string()))?;
                live.token = Some(t.clone());
                t
            }
        };
        let handle = self
            .app
            .registry
            .assign(&token, spec)
            .await
            .map_err(|e| StudyError::Game(report::Chain(&e).to_string()))?;
        let (pid, log, games_log) = (id.clone(), req.log.clone(), self.games_log(&handle.id));
        self.blocking(move |s| Ok(s.service.game_started(&pid, &log, &games_log, now())?))
            .await?;
        live.game = Some(Running {
            log: req.log.clone(),
            handle: handle.clone(),
        });
        self.watch(id.clone(), handle.clone());
        Ok(PlayTicket {
            token,
            game_id: handle.id,
            log: req.log,
        })
    }

    /// The game server's spec for a study game: the study's layout, robot, seed, roles and meta.
    fn spec_for(&self, req: &GameRequest) -> Result<GameSpec, StudyError> {
        let kitchen = self.kitchen(&req.layout)?;
        Ok(GameSpec {
            kitchen,
            horizon: req.horizon,
            tick: Duration::from_millis(req.tick_ms),
            humans: vec![req.human],
            robots: req.robots(),
            seed: Some(req.seed),
            // Every state in the log: the export's steps table reads them.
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

    fn games_log(&self, game_id: &str) -> PathBuf {
        self.app
            .registry
            .env()
            .games_dir
            .join(format!("{game_id}.jsonl"))
    }

    /// Records the game's end once it has ended.
    fn watch(self: &Arc<Self>, id: ParticipantId, handle: GameHandle) {
        self.watchers.fetch_add(1, SeqCst);
        let study = Arc::clone(self);
        tokio::spawn(async move {
            handle.ended().await;
            let slot = study.live_slot(&id);
            let mut live = slot.lock().await;
            if let Err(e) = study.settle(&mut live, &id).await {
                tracing::error!(participant = %id, "recording the game's end: {}", report::Chain(&e));
            }
            drop(live);
            study.watchers.fetch_sub(1, SeqCst);
            study.watchers_done.notify_waiters();
        });
    }

    /// If the participant's game has ended, has the service record it (reading its log, computing
    /// the outcome; the service does nothing if the journey is past it already).
    pub(crate) async fn settle(
        self: &Arc<Self>,
        live: &mut Live,
        id: &ParticipantId,
    ) -> Result<(), StudyError> {
        let Some(r) = &live.game else {
            return Ok(());
        };
        if !matches!(r.handle.status(), Status::Ended(_)) {
            return Ok(());
        }
        let ending = r.handle.ended().await;
        let (log, games_log) = (r.log.clone(), self.games_log(&r.handle.id));
        live.game = None;
        let pid = id.clone();
        let end = GameEnd {
            reason: ending.reason,
            steps: ending.steps,
            games_log,
        };
        self.blocking(move |s| {
            let kitchens = |name: &str| s.kitchen(name).map_err(|e| e.to_string());
            s.service
                .game_ended(&pid, &log, &end, &kitchens, &s.cache, now())?;
            Ok(())
        })
        .await
    }
}
