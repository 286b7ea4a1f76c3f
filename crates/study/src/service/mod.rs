//! The study as one synchronous service over its data directory: [`Service`] owns every file in it
//! (records, browser secrets, the participants' log names, the assignment log; the layout is in
//! [`crate::store`]'s module doc) and the in-memory cache of journeys.
//!
//! Every method may read or write files and may wait for another participant's operation to
//! finish, so callers on an async runtime run it on a blocking thread (the server does, through
//! `spawn_blocking`). Inside, one mutex per participant serialises that participant's changes
//! (apply the event, save the record, answer); the map of participants is locked only to find or
//! insert an entry, never across a file operation.
//!
//! - this file: entering, authenticating, page events, the cache;
//! - `games`: a game's start (its log name) and end (its outcome, the least-play rule);
//! - `admin`: summaries, the participant's files, releasing and purging ids;
//! - `lobby`: the waiting room's events in each participant's `lobby.jsonl`.

mod admin;
mod games;
mod lobby;

pub use admin::Detail;
pub use games::{actions_of, GameEnd, KitchenSource, TOO_LITTLE_PLAY};

use crate::journey::{Journey, JourneyError, JourneyEvent};
use crate::participant::{Entry, ParticipantId};
use crate::record::{Millis, Stage};
use crate::secrets;
use crate::store::{StoreError, StudyStore};
use crate::StudyConfig;
use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::{Arc, Mutex, MutexGuard};

/// What a service call can fail with.
#[derive(Debug, thiserror::Error)]
pub enum ServiceError {
    /// This participant id already started in another browser (no matching secret).
    #[error("this participant id has already started the study in another browser; please continue there, or contact the researchers")]
    InUse,
    /// No such participant (or no record for them).
    #[error("no study session: open the study from the link you were given")]
    Unknown,
    /// Every condition has its `study.target_per_condition` participants (the refusal is recorded).
    #[error("this study is full: thank you for your interest")]
    Full,
    /// The event is not one a page may send, or not now.
    #[error("{0}")]
    Refused(String),
    /// The journey refused the event.
    #[error(transparent)]
    Journey(#[from] JourneyError),
    /// The data directory failed.
    #[error(transparent)]
    Store(#[from] StoreError),
    /// A resume link that is not the researcher's outstanding one for the id, or has expired.
    #[error("{}", match .0 {
        secrets::ResumeRefusal::Unknown => "this resume link is not valid (it may have been used already): ask the researchers for a new one",
        secrets::ResumeRefusal::Expired => "this resume link has expired: ask the researchers for a new one",
    })]
    BadResume(secrets::ResumeRefusal),
}

/// One participant's journey in memory.
type HeldJourney = Arc<Mutex<Journey>>;

/// The study's data directory and its participants, for one process.
pub struct Service {
    store: StudyStore,
    journeys: Mutex<HashMap<ParticipantId, HeldJourney>>,
    entering: Mutex<()>,
}

impl std::fmt::Debug for Service {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Service")
            .field("store", &self.store)
            .finish_non_exhaustive()
    }
}

/// A poisoned mutex still guards consistent data here (a journey is replaced whole or not at all),
/// so recover the guard rather than panic.
fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

/// A stage with its game numbers, for the server's log (`training g2 r1`).
fn stage_label(s: &Stage) -> String {
    match s {
        Stage::Training { game, round } => format!("training g{game} r{round}"),
        Stage::Evaluation { game } => format!("evaluation g{game}"),
        other => other.name().to_string(),
    }
}

/// How an entry went.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Entered {
    /// The participant.
    pub id: ParticipantId,
    /// Whether the offered secret was stored (the caller sets it as the browser's cookie).
    pub issued: bool,
    /// Whether this entry created the participant's record.
    pub created: bool,
    /// Whether the browser holds the participant's session (its secret matched, or was just
    /// issued); `false` for a finished participant's link opened in another browser.
    pub session: bool,
}

impl Service {
    /// Opens the data directory `root` for the study `config` (see [`StudyStore::open`]).
    pub fn open(root: impl Into<PathBuf>, config: Arc<StudyConfig>) -> Result<Service, StoreError> {
        Ok(Service::over(StudyStore::open(root, config)?))
    }

    /// The service over an open store.
    pub fn over(store: StudyStore) -> Service {
        Service {
            store,
            journeys: Mutex::new(HashMap::new()),
            entering: Mutex::new(()),
        }
    }

    /// The study file.
    pub fn config(&self) -> &Arc<StudyConfig> {
        self.store.config()
    }

    /// The data directory underneath.
    pub fn store(&self) -> &StudyStore {
        &self.store
    }

    /// The participant's journey in memory, loading their record on first use. A record whose game was started
    /// by an earlier process is resumed with `interrupted` (that game is over).
    fn held(&self, id: &ParticipantId, at: Millis) -> Result<Option<HeldJourney>, ServiceError> {
        if let Some(s) = lock(&self.journeys).get(id) {
            return Ok(Some(Arc::clone(s)));
        }
        let Some(mut journey) = self.store.load(id)? else {
            return Ok(None);
        };
        let before = journey.record().clone();
        journey.interrupted(at)?;
        if *journey.record() != before {
            self.store.save(&journey)?;
        }
        // Two loaders of the same id: the first one in wins, the other's copy is dropped.
        let mut map = lock(&self.journeys);
        let held = map
            .entry(id.clone())
            .or_insert_with(|| Arc::new(Mutex::new(journey)));
        Ok(Some(Arc::clone(held)))
    }

    /// Runs `f` on the participant's journey under their lock.
    fn with<T>(
        &self,
        id: &ParticipantId,
        at: Millis,
        f: impl FnOnce(&mut Journey) -> Result<T, ServiceError>,
    ) -> Result<T, ServiceError> {
        let held = self.held(id, at)?.ok_or(ServiceError::Unknown)?;
        let mut journey = lock(&held);
        let before = journey.stage().clone();
        let out = f(&mut journey);
        if *journey.stage() != before {
            // One line per stage change, naming nobody but the id.
            tracing::info!(
                "study: participant {id}: {} -> {}",
                stage_label(&before),
                stage_label(journey.stage())
            );
        }
        out
    }

    /// A participant arriving with `entry`. `presented` is the secret their browser sent, if any;
    /// `fresh` is stored as their secret when they have none yet (a first visit), in which case
    /// [`Entered::issued`] is set. Another browser's entry with a taken id is [`ServiceError::InUse`],
    /// unless that participant has completed the study (the entry is answered with no secret
    /// issued and [`Entered::session`] unset: the caller shows only that the id has finished,
    /// unless the entry link was signed) or has not consented yet (the id moves to the new browser:
    /// `fresh` replaces the old browser's secret).
    pub fn enter(
        &self,
        entry: &Entry,
        presented: Option<&str>,
        fresh: &str,
        at: Millis,
    ) -> Result<Entered, ServiceError> {
        let _turn = lock(&self.entering);
        let id = entry.participant.clone();
        let dir = self.store.participant_dir(&id);
        let created = match self.held(&id, at)? {
            Some(held) => {
                match secrets::read(&dir) {
                    Some(stored) if presented.is_some_and(|s| secrets::ct_eq(s, &stored)) => {
                        return Ok(Entered {
                            id,
                            issued: false,
                            created: false,
                            session: true,
                        })
                    }
                    // A finished participant in another browser: the entry (a signed link when
                    // the study signs them, checked before this call) is shown their completion,
                    // without a session; nothing is left to change.
                    Some(_) if *lock(&held).stage() == Stage::Complete => {
                        return Ok(Entered {
                            id,
                            issued: false,
                            created: false,
                            session: false,
                        })
                    }
                    // Nothing done yet but perhaps a device check's refusal (a phone, then the
                    // computer): no consent, so nothing to protect; the id moves to this browser
                    // and the old one loses access. The refusal stays recorded.
                    Some(_) if lock(&held).record().consent.is_none() => {}
                    Some(_) => return Err(ServiceError::InUse),
                    None => {} // a record without a secret: a crash before it was written, or released
                }
                false
            }
            None => {
                if self.store.is_full() {
                    self.refuse_full(&id, "enter", at)?;
                    return Err(ServiceError::Full);
                }
                let journey = self.store.enter(entry, at)?;
                tracing::info!("study: participant {id}: new, at landing");
                lock(&self.journeys).insert(id.clone(), Arc::new(Mutex::new(journey)));
                true
            }
        };
        secrets::write(&dir, fresh).map_err(|source| StoreError::Io {
            path: dir.clone(),
            source,
        })?;
        Ok(Entered {
            id,
            issued: true,
            created,
            session: true,
        })
    }

    /// Ends the participant's journey with the waiting room's `end:<code>` fallback (see
    /// [`JourneyEvent::NoPartner`]) and saves it.
    pub fn no_partner(
        &self,
        id: &ParticipantId,
        code: &str,
        at: Millis,
    ) -> Result<Journey, ServiceError> {
        let code = code.to_string();
        self.server_event(id, JourneyEvent::NoPartner { code }, at)
    }

    /// Applies one of the server's group events (`no-partner`, `grouped`, `shared-game`,
    /// `partner-gone`) and saves it; a game's start and end have their own calls.
    pub fn server_event(
        &self,
        id: &ParticipantId,
        event: JourneyEvent,
        at: Millis,
    ) -> Result<Journey, ServiceError> {
        let ours = matches!(
            event,
            JourneyEvent::NoPartner { .. }
                | JourneyEvent::Grouped { .. }
                | JourneyEvent::SharedGame { .. }
                | JourneyEvent::PartnerGone { .. }
        );
        if !ours {
            return Err(ServiceError::Refused(format!(
                "{} is not one of the server's group events",
                event.name()
            )));
        }
        self.with(id, at, |journey| {
            journey.advance(event, at)?;
            self.store.save(journey)?;
            Ok(journey.clone())
        })
    }

    /// Records that `id` was turned away at `stage` because the study is full.
    fn refuse_full(&self, id: &ParticipantId, stage: &str, at: Millis) -> Result<(), ServiceError> {
        let refusal = crate::full::FullRefusal {
            at,
            participant: id.clone(),
            stage: stage.to_string(),
        };
        let root = self.store.root();
        crate::store::record_full_refusal(root, &refusal).map_err(|source| {
            ServiceError::Store(StoreError::Io {
                path: root.join(crate::full::FULL_FILE),
                source,
            })
        })
    }

    /// Whether `secret` is participant `id`'s.
    pub fn authenticate(&self, id: &ParticipantId, secret: &str) -> bool {
        secrets::read(&self.store.participant_dir(id))
            .is_some_and(|stored| secrets::ct_eq(secret, &stored))
    }

    /// The participant's journey now (a copy), if they have a record.
    pub fn journey(&self, id: &ParticipantId, at: Millis) -> Result<Option<Journey>, ServiceError> {
        Ok(self.held(id, at)?.map(|held| lock(&held).clone()))
    }

    /// Applies a page's event (begin, consent, instructions-done, survey-submitted) and saves it.
    /// Agreeing to consent assigns the condition first (appended to the assignment log).
    pub fn advance(
        &self,
        id: &ParticipantId,
        event: JourneyEvent,
        at: Millis,
    ) -> Result<Journey, ServiceError> {
        if let JourneyEvent::GameStarted { .. }
        | JourneyEvent::GameEnded { .. }
        | JourneyEvent::NoPartner { .. }
        | JourneyEvent::Grouped { .. }
        | JourneyEvent::SharedGame { .. }
        | JourneyEvent::PartnerGone { .. } = &event
        {
            return Err(ServiceError::Refused(format!(
                "{} is the server's event, not the page's",
                event.name()
            )));
        }
        self.with(id, at, |journey| {
            if matches!(event, JourneyEvent::Consent { agreed: true })
                && *journey.stage() == Stage::Consent
            {
                match self.store.assign(journey, at) {
                    Err(StoreError::Full(_)) => {
                        self.refuse_full(id, "consent", at)?;
                        return Err(ServiceError::Full);
                    }
                    other => {
                        other?;
                    }
                }
            }
            journey.advance(event, at)?;
            self.store.save(journey)?;
            Ok(journey.clone())
        })
    }
}
