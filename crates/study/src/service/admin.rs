//! What the admin reads and changes in the data directory: every participant's summary (a bad
//! record is listed, never fatal), the files of one participant, releasing an id (dropping its
//! browser secret) and purging ids that never played.

use super::{lock, Service, ServiceError};
use crate::participant::ParticipantId;
use crate::record::{Millis, StudyRecord};
use crate::secrets;
use crate::store::{listed_files, StoreError};
use crate::view::{RecordError, Summary};

/// A participant's record and what the admin may do with it.
#[derive(Clone, Debug, PartialEq)]
pub struct Detail {
    /// The record.
    pub record: StudyRecord,
    /// Files the admin may download (the record and the logs).
    pub files: Vec<String>,
    /// The browser secret, for a resume link; `None` when released.
    pub secret: Option<String>,
}

impl Service {
    /// Every participant's summary, sorted by id, and the participants whose record could not be
    /// loaded.
    pub fn summaries(&self, at: Millis) -> Result<(Vec<Summary>, Vec<RecordError>), ServiceError> {
        let mut out = Vec::new();
        let mut errors = Vec::new();
        let refused = self.refused_ids();
        for id in self.store.participants()? {
            match self.journey(&id, at) {
                Ok(Some(j)) => {
                    let mut s = Summary::of(&j);
                    s.device_refused = refused.contains(id.as_str());
                    out.push(s)
                }
                Ok(None) => {}
                Err(e) => errors.push(RecordError {
                    participant: id.to_string(),
                    file: format!("participants/{id}/study.json"),
                    reason: record_reason(&e),
                }),
            }
        }
        Ok((out, errors))
    }

    /// The participant's record, files and secret, if they have a directory and a record.
    pub fn detail(&self, id: &ParticipantId, at: Millis) -> Result<Option<Detail>, ServiceError> {
        let Some(j) = self.journey(id, at)? else {
            return Ok(None);
        };
        let dir = self.store.participant_dir(id);
        Ok(Some(Detail {
            record: j.record().clone(),
            files: listed_files(&dir),
            secret: secrets::read(&dir),
        }))
    }

    /// One of the participant's listed files; `Ok(None)` when `name` is not one of them. Paths are
    /// never taken from the caller: `name` must equal a listed name.
    pub fn file(&self, id: &ParticipantId, name: &str) -> Result<Option<Vec<u8>>, ServiceError> {
        let dir = self.store.participant_dir(id);
        if !listed_files(&dir).iter().any(|n| n == name) {
            return Ok(None);
        }
        let path = dir.join(name);
        std::fs::read(&path)
            .map(Some)
            .map_err(|source| StoreError::Io { path, source }.into())
    }

    /// Drops the participant's browser secret, so the next entry with the id gets a fresh one and
    /// the old browser loses access; the record stays. `Ok(false)` when the id held no browser.
    pub fn release(&self, id: &ParticipantId) -> Result<bool, ServiceError> {
        let dir = self.store.participant_dir(id);
        secrets::remove(&dir).map_err(|source| StoreError::Io { path: dir, source }.into())
    }

    /// Makes `token` the participant's one outstanding resume link (replacing an earlier one),
    /// good until `at + valid_ms`; returns that expiry, or `Ok(None)` for an id without a record.
    pub fn issue_resume(
        &self,
        id: &ParticipantId,
        token: &str,
        at: Millis,
        valid_ms: Millis,
    ) -> Result<Option<Millis>, ServiceError> {
        if self.held(id, at)?.is_none() {
            return Ok(None);
        }
        let dir = self.store.participant_dir(id);
        let expires = at.saturating_add(valid_ms);
        secrets::write_resume(&dir, token, expires)
            .map_err(|source| StoreError::Io { path: dir, source })?;
        Ok(Some(expires))
    }

    /// Uses up the participant's resume link `token` at `at`: their browser secret becomes
    /// `fresh`, so the browser that held the id until now loses it. A token that is not the
    /// outstanding one (made up, used, or the participant's own cookie secret) or has expired is
    /// [`ServiceError::BadResume`].
    pub fn redeem_resume(
        &self,
        id: &ParticipantId,
        token: &str,
        fresh: &str,
        at: Millis,
    ) -> Result<(), ServiceError> {
        let _turn = lock(&self.entering);
        if self.held(id, at)?.is_none() {
            return Err(ServiceError::BadResume(secrets::ResumeRefusal::Unknown));
        }
        let dir = self.store.participant_dir(id);
        secrets::take_resume(&dir, token, at).map_err(ServiceError::BadResume)?;
        secrets::write(&dir, fresh).map_err(|source| StoreError::Io { path: dir, source })?;
        Ok(())
    }

    /// Deletes every participant who never played: no condition assigned, no game started, and
    /// no activity for `idle_ms` before `at`. Returns who was purged. Records that cannot be read
    /// are kept (the admin sees them in the errors list).
    pub fn purge_unplayed(
        &self,
        at: Millis,
        idle_ms: Millis,
    ) -> Result<Vec<ParticipantId>, ServiceError> {
        let _turn = lock(&self.entering);
        let mut purged = Vec::new();
        // A recruit the device check refused is a fact for the study, not junk: kept.
        let refused = self.refused_ids();
        for id in self.store.participants()? {
            if refused.contains(id.as_str()) {
                continue;
            }
            let Ok(Some(held)) = self.held(&id, at) else {
                continue;
            };
            let journey = lock(&held);
            let r = journey.record();
            let last = r.stage_times.last().map_or(r.created_ms, |s| s.at);
            let never_played = r.condition.is_none()
                && r.games.iter().all(|g| g.started_ms.is_none())
                && at.saturating_sub(last) >= idle_ms;
            if !never_played {
                continue;
            }
            let dir = self.store.participant_dir(&id);
            std::fs::remove_dir_all(&dir).map_err(|source| StoreError::Io {
                path: dir.clone(),
                source,
            })?;
            lock(&self.journeys).remove(&id);
            purged.push(id);
        }
        Ok(purged)
    }
}

impl Service {
    /// The participant ids the device check refused (from `device-refusals.jsonl`; an unreadable
    /// file counts as none, and the export lists it under its errors).
    pub fn refused_ids(&self) -> std::collections::HashSet<String> {
        crate::store::read_refusals(self.store.root())
            .unwrap_or_default()
            .into_iter()
            .filter_map(|l| l.refusal.participant)
            .collect()
    }

    /// Every file of the data download ([`crate::store::data_files`]).
    pub fn data_files(&self) -> Result<Vec<crate::store::DataFile>, ServiceError> {
        Ok(crate::store::data_files(self.store.root())?)
    }
}

/// Why a participant's record could not be loaded, without the server's path to it.
fn record_reason(e: &ServiceError) -> String {
    match e {
        ServiceError::Store(StoreError::Record { reason, .. }) => reason.clone(),
        ServiceError::Store(StoreError::Io { source, .. }) => source.to_string(),
        other => other.to_string(),
    }
}
