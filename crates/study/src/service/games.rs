//! A game's start and end as the data directory sees them: the participant's name for the log
//! (a hard link to the game's log under `games/`, or a copy when linking fails), and the outcome
//! the journey records, including the least-play rule (`study.min_actions`).

use super::{Service, ServiceError};
use crate::journey::{Journey, JourneyEvent};
use crate::observe::game_outcome;
use crate::participant::ParticipantId;
use crate::record::{GameOutcome, Millis, NOT_STARTED, NOT_STARTED_SHARED};
use crate::request::GameRequest;
use crate::store::StoreError;
use kitchen::{Action, Kitchen};
use std::path::Path;
use std::sync::Arc;
use teaching::ReferenceCache;

/// How the game server says a game ended.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct GameEnd {
    /// Why the game ended.
    pub reason: sessionlog::EndReason,
    /// Steps played.
    pub steps: u32,
    /// Where the server wrote the game's log (copied into the participant's directory if the
    /// link is missing).
    pub games_log: std::path::PathBuf,
}

/// Compiles a layout by name (the server's layout directories), for reference games.
pub type KitchenSource<'a> = &'a dyn Fn(&str) -> Result<Arc<Kitchen>, String>;

/// How an aborted game's reason starts when the participant played too little for it to count.
pub const TOO_LITTLE_PLAY: &str = "too_little_play: ";

impl Service {
    /// Records that the current game `log` was spawned with its log at `games_log`: the
    /// participant's directory gets the name `log` for the same file (a hard link), and the
    /// journey the start.
    pub fn game_started(
        &self,
        id: &ParticipantId,
        log: &str,
        games_log: &Path,
        at: Millis,
    ) -> Result<Journey, ServiceError> {
        self.with(id, at, |journey| {
            let target = self.store.log_path(id, log);
            // A leftover from a crash between spawning and saving; its lines live on under games/.
            let _ = std::fs::remove_file(&target);
            // Not fatal: without the link the log is copied when the game ends.
            let _ = std::fs::hard_link(games_log, &target);
            // Who plays the other seats, as the header says (a person or a robot).
            let header = std::fs::read_to_string(games_log)
                .ok()
                .and_then(|t| sessionlog::read(&t).ok())
                .map(|l| l.header);
            if let Some(h) = header {
                let me = seat_of_header(&h, id)
                    .or_else(|| journey.game_request().map(|r| r.human))
                    .unwrap_or(0);
                journey.note_partners(log, crate::record::partners_in(&h, me));
            }
            journey.advance(
                JourneyEvent::GameStarted {
                    log: log.to_string(),
                },
                at,
            )?;
            self.store.save(journey)?;
            Ok(journey.clone())
        })
    }

    /// Records the end of game `log` (whose log is at `end.games_log`), computing its outcome: v for a
    /// training round, and `aborted` for a game never started or played too little. Does nothing
    /// when the journey has moved past `log` already (the call is idempotent).
    pub fn game_ended(
        &self,
        id: &ParticipantId,
        log: &str,
        end: &GameEnd,
        kitchens: KitchenSource<'_>,
        cache: &ReferenceCache,
        at: Millis,
    ) -> Result<Journey, ServiceError> {
        let student = self.students_outcome(id, log, at)?;
        self.with(id, at, |journey| {
            let Some(req) = journey.game_request().filter(|q| q.log == log) else {
                return Ok(journey.clone());
            };
            let path = self.store.log_path(id, log);
            let never_started = end.steps == 0 && end.reason != sessionlog::EndReason::Horizon;
            if !never_started && !path.exists() {
                std::fs::copy(&end.games_log, &path).map_err(|source| StoreError::Io {
                    path: path.clone(),
                    source,
                })?;
            }
            let outcome = if never_started {
                // The ticket was never opened, or they left before `start` (or the game could not
                // run). Its own game uses an attempt; a game of several people does not.
                let shared = shared_game(&path, &end.games_log);
                drop_empty_log(&path, &end.games_log);
                let prefix = if shared {
                    NOT_STARTED_SHARED
                } else {
                    NOT_STARTED
                };
                GameOutcome::Aborted {
                    reason: format!("{prefix}{}", end.reason),
                }
            } else {
                let own = self.outcome(id, &path, &req, end.reason, kitchens, cache);
                match student {
                    // A partner round played to its end counts as the student's round counts, so
                    // the group's attempts stay in step.
                    Some(theirs) if end.reason == sessionlog::EndReason::Horizon => {
                        follow(theirs, own)
                    }
                    _ => own,
                }
            };
            let ended = |outcome| JourneyEvent::GameEnded {
                log: log.to_string(),
                outcome,
            };
            if let Err(e) = journey.advance(ended(outcome), at) {
                // A finished round without a usable v cannot teach: record it as cut short instead.
                journey.advance(
                    ended(GameOutcome::Aborted {
                        reason: format!("outcome refused: {e}"),
                    }),
                    at,
                )?;
            }
            self.store.save(journey)?;
            Ok(journey.clone())
        })
    }

    /// In a partner round (`log` is `id`'s current game, taught to another member), the outcome
    /// the student's record has for the same round and attempt, if it has one yet.
    fn students_outcome(
        &self,
        id: &ParticipantId,
        log: &str,
        at: Millis,
    ) -> Result<Option<GameOutcome>, ServiceError> {
        let Some(mine) = self.journey(id, at)? else {
            return Ok(None);
        };
        let Some(g) = mine.record().current_game().filter(|g| g.log == log) else {
            return Ok(None);
        };
        let Some(student) = g.student.as_ref().filter(|s| *s != id) else {
            return Ok(None);
        };
        let Some(theirs) = self.journey(student, at)? else {
            return Ok(None);
        };
        Ok(theirs
            .record()
            .games
            .iter()
            .rev()
            .find(|t| t.slot == g.slot && t.attempt == g.attempt)
            .and_then(|t| t.outcome.clone()))
    }

    /// The game's outcome from its log at `path`.
    fn outcome(
        &self,
        id: &ParticipantId,
        path: &Path,
        req: &GameRequest,
        reason: sessionlog::EndReason,
        kitchens: KitchenSource<'_>,
        cache: &ReferenceCache,
    ) -> GameOutcome {
        let aborted = |reason: String| GameOutcome::Aborted { reason };
        let text = match std::fs::read_to_string(path) {
            Ok(t) => t,
            Err(e) => return aborted(format!("log unreadable: {e}")),
        };
        let log = match sessionlog::read(&text) {
            Ok(l) => l,
            Err(e) => return aborted(format!("log unreadable: {e}")),
        };
        // A partner who left for good ended the game early: not the participant's failure, so the
        // game counts as played (its log's end names who left) and the journey moves on.
        if let (sessionlog::EndReason::PartnerLeft, Some(end)) = (reason, &log.end) {
            if !matches!(req.slot, crate::record::Slot::Training { .. }) {
                return GameOutcome::Finished(crate::record::GameResult::of_end(end));
            }
            // A training round cut short teaches nothing: offered again, alone, for free.
            return aborted(format!("{}{reason}", crate::record::PARTNER_GONE));
        }
        let kitchen = match kitchens(&req.layout) {
            Ok(k) => k,
            Err(e) => return aborted(format!("outcome: {e}")),
        };
        let seeds = teaching::round::REFERENCE_SEEDS;
        let outcome = match game_outcome(&log, req, &kitchen, cache, seeds) {
            Ok(o) => o,
            Err(e) => return aborted(format!("outcome: {e}")),
        };
        let needed = self.config().study.min_actions;
        let acted = actions_of(&log, seat_of(&log, id).unwrap_or(req.human));
        match outcome {
            GameOutcome::Finished(_) if acted < needed => aborted(format!(
                "{TOO_LITTLE_PLAY}{acted} actions, study.min_actions is {needed}"
            )),
            GameOutcome::Finished(mut r) => {
                r.parts = crate::record::PlayerPart::of_log(&log);
                GameOutcome::Finished(r)
            }
            other => other,
        }
    }
}

/// Whether the game logged at `ours` (or, without that link, `games_log`) seats several people: its
/// header names them (`meta.participants`). An unreadable log counts as the participant's own.
fn shared_game(ours: &Path, games_log: &Path) -> bool {
    let text = std::fs::read_to_string(ours).or_else(|_| std::fs::read_to_string(games_log));
    text.ok()
        .and_then(|t| sessionlog::read(&t).ok())
        .is_some_and(|l| l.header.meta.contains_key("participants"))
}

/// A game never started leaves no log: the participant's name for it goes, and the server's file
/// under `games/` too once no other participant's name links to it (Unix; elsewhere it stays).
fn drop_empty_log(ours: &Path, games_log: &Path) {
    let _ = std::fs::remove_file(ours);
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        if std::fs::metadata(games_log).is_ok_and(|m| m.nlink() == 1) {
            let _ = std::fs::remove_file(games_log);
        }
    }
}

/// A partner round's outcome given the student's: finished (the team's totals, `own`'s when it
/// has them) when the student's round counted, else aborted with the student's reason.
fn follow(theirs: GameOutcome, own: GameOutcome) -> GameOutcome {
    match (theirs, own) {
        (GameOutcome::Finished(_), own @ GameOutcome::Finished(_)) => own,
        (GameOutcome::Finished(t), GameOutcome::Aborted { .. }) => {
            GameOutcome::Finished(crate::record::GameResult {
                human_output: None,
                expert_output: None,
                v: None,
                ..t
            })
        }
        (GameOutcome::Aborted { reason }, _) => GameOutcome::Aborted {
            reason: format!("{reason} (in the student's round)"),
        },
    }
}

/// The player index `id` played, from the server's header: their index in `meta.participants` (a
/// game of several people, by player index), else the game's one person (`meta.humans`).
fn seat_of(log: &sessionlog::Log, id: &ParticipantId) -> Option<usize> {
    seat_of_header(&log.header, id)
}

/// As [`seat_of`], from the header alone.
fn seat_of_header(h: &sessionlog::Header, id: &ParticipantId) -> Option<usize> {
    if h.meta.contains_key("participants") {
        return h.seat_of_participant(id.as_str());
    }
    h.meta.get("humans")?.get(0)?.as_u64().map(|h| h as usize)
}

/// Steps of `log` in which player `human` did something other than stay.
pub fn actions_of(log: &sessionlog::Log, human: usize) -> u32 {
    let n = log
        .steps
        .iter()
        .filter(|s| {
            s.joint_action
                .get(human)
                .is_some_and(|a| *a != Action::Stay)
        })
        .count();
    u32::try_from(n).unwrap_or(u32::MAX)
}
