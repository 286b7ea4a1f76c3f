//! The waiting room's record: every [`LobbyEvent`] about a participant (their waits, the group they
//! joined, leaving, a fallback) appended as one JSON line to `<participant dir>/lobby.jsonl`, and
//! read back for the page and the export. The room itself is [`crate::lobby`]; the server drives it.

use super::{Service, ServiceError};
use crate::lobby::{read_events, LobbyEvent, LOBBY_LOG};
use crate::participant::ParticipantId;
use crate::store::StoreError;

impl Service {
    /// Appends each event to the file of every participant it names (flushed to disk).
    pub fn log_lobby(&self, events: &[LobbyEvent]) -> Result<(), ServiceError> {
        for event in events {
            let line = serde_json::to_string(event).unwrap_or_default();
            for id in event.participants() {
                let path = self.store.participant_dir(id).join(LOBBY_LOG);
                crate::append::append_line(&path, &line, true)
                    .map_err(|source| StoreError::Io { path, source })?;
            }
        }
        Ok(())
    }

    /// The participant's waiting-room events, oldest first (none when they never waited). A line
    /// cut off by a crash is skipped.
    pub fn lobby_events(&self, id: &ParticipantId) -> Result<Vec<LobbyEvent>, ServiceError> {
        let path = self.store.participant_dir(id).join(LOBBY_LOG);
        match crate::append::read_text(&path) {
            Ok(text) => Ok(read_events(&text.unwrap_or_default())),
            Err(source) => Err(StoreError::Io { path, source }.into()),
        }
    }
}
