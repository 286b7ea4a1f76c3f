//! A study game's life on the server: spawned from the journey's [`GameRequest`] when the page
//! asks (`play`), its log named in the participant's directory by the service, and its end
//! recorded by a watcher task (or by the next page request, whichever comes first).

use super::flow::{now, Live, Running, Study, StudyError, STUDY_LABEL};
use super::room::{robots_for, Place};
use crate::game::{GameHandle, Status};
use crate::spec::GameSpec;
use ::study::pairing::{Fallback, Pairing};
use ::study::{GameEnd, GameRequest, ParticipantId};
use serde::Serialize;
use std::path::PathBuf;
use std::sync::atomic::Ordering::SeqCst;
use std::sync::Arc;
use std::time::Duration;

/// A game the registry could not start or seat.
fn game_error(e: crate::registry::RegistryError) -> StudyError {
    StudyError::Game(report::Chain(&e).to_string())
}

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
    /// Starts (or finds) the current game; returns the token and game id for the play page. A game
    /// played with a partner needs the participant to have been grouped in the waiting room (or
    /// given a robot fallback there); the group's first member to ask spawns the one game.
    pub async fn play(self: &Arc<Self>, id: &ParticipantId) -> Result<PlayTicket, StudyError> {
        let slot = self.live_slot(id);
        let mut live = slot.lock().await;
        self.settle(&mut live, id).await?;
        let pid = id.clone();
        let (req, spec, pairing) = self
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
                Ok((req, spec, super::room::pairing_for(s, &pid)?))
            })
            .await?;
        if let Some(r) = &live.game {
            if r.log == req.log {
                return Ok(PlayTicket {
                    token: r.token.clone(),
                    game_id: r.handle.id.clone(),
                    log: r.log.clone(),
                });
            }
        }
        let (handle, token, seat) = match pairing {
            None => self.solo(id, &mut live, spec).await?,
            Some(p) => self.with_partners(id, &mut live, &req, spec, &p).await?,
        };
        self.room.clear(id);
        let (pid, log, games_log) = (id.clone(), req.log.clone(), self.games_log(&handle.id));
        self.blocking(move |s| Ok(s.service.game_started(&pid, &log, &games_log, now())?))
            .await?;
        live.game = Some(Running {
            log: req.log.clone(),
            handle: handle.clone(),
            seat,
            token: token.clone(),
        });
        self.watch(id.clone(), handle.clone());
        Ok(PlayTicket {
            token,
            game_id: handle.id,
            log: req.log,
        })
    }

    /// Spawns `spec` in the participant's own registry session: (game, token, seat).
    async fn solo(
        &self,
        id: &ParticipantId,
        live: &mut Live,
        spec: GameSpec,
    ) -> Result<(GameHandle, String, usize), StudyError> {
        let token = match &live.token {
            Some(t) if self.app.registry.session(t).await.is_some() => t.clone(),
            _ => {
                let t = self.reserved_session(id)?;
                live.token = Some(t.clone());
                t
            }
        };
        let seat = spec.humans.first().copied().unwrap_or(0);
        let handle = self
            .app
            .registry
            .assign(&token, spec)
            .await
            .map_err(game_error)?;
        Ok((handle, token, seat))
    }

    fn reserved_session(&self, id: &ParticipantId) -> Result<String, StudyError> {
        self.app
            .registry
            .create_reserved_session(format!("{STUDY_LABEL}{id}"))
            .map_err(game_error)
    }

    /// The game of a pairing condition: the group's shared game at this member's seat, or the
    /// robot fallback's game; refused while the participant has neither.
    async fn with_partners(
        &self,
        id: &ParticipantId,
        live: &mut Live,
        req: &GameRequest,
        mut spec: GameSpec,
        p: &Pairing,
    ) -> Result<(GameHandle, String, usize), StudyError> {
        let humans = p.human_seats();
        match self.room.place(id) {
            Some(Place::Grouped { group, index }) => {
                let mut game = group.game.lock().await;
                if game.is_none() {
                    spec.humans = humans.clone();
                    spec.robots = robots_for(p, &humans, "");
                    // By player index, as the human-trials export reads it (null for a robot).
                    let mut by_seat = vec![serde_json::Value::Null; p.seats.len()];
                    for (&seat, m) in humans.iter().zip(&group.members) {
                        by_seat[seat] = serde_json::json!(m);
                    }
                    spec.meta
                        .insert("participants".into(), serde_json::Value::Array(by_seat));
                    let tokens = group
                        .members
                        .iter()
                        .map(|m| self.reserved_session(m))
                        .collect::<Result<Vec<_>, _>>()?;
                    let handle = self
                        .app
                        .registry
                        .assign_group(&tokens, spec)
                        .await
                        .map_err(game_error)?;
                    *game = Some((handle, tokens));
                }
                let (handle, tokens) = game
                    .as_ref()
                    .ok_or_else(|| StudyError::Game("the group's game is gone".into()))?;
                let token = tokens.get(index).cloned().unwrap_or_default();
                Ok((handle.clone(), token, humans[index.min(humans.len() - 1)]))
            }
            Some(Place::Fallback {
                fallback: Fallback::Robot(name),
                ..
            }) => {
                let me = if humans.contains(&req.human) {
                    req.human
                } else {
                    humans[0]
                };
                spec.humans = vec![me];
                spec.robots = robots_for(p, &[me], &name);
                spec.meta.insert(
                    "fallback".into(),
                    serde_json::json!(format!("robot:{name}")),
                );
                self.solo(id, live, spec).await
            }
            Some(Place::Fallback {
                fallback: Fallback::End(code),
                ..
            }) => Err(StudyError::Refused(format!(
                "no partner could be found in time; thank you for taking part. Your completion \
                 code is {code}"
            ))),
            _ => Err(StudyError::Refused(
                "this game is played with a partner: wait for one in the waiting room first".into(),
            )),
        }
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
        let ending = r.handle.ended().await.for_player(r.seat);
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
