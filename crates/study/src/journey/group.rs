//! How a waiting room's group shapes one member's journey: the group recorded for training in
//! turn, the shared game's real settings, a partner leaving for good, and the `end:<code>`
//! fallback when nobody came. The rules of the room itself are [`crate::lobby`]'s.

use super::{Journey, JourneyError};
use crate::pairing::Pairing;
use crate::participant::ParticipantId;
use crate::record::*;

impl Journey {
    /// Ends the journey with the waiting room's `end:<code>` fallback: the pending game is recorded
    /// aborted ([`NO_PARTNER`]) and the participant goes to the completion page with `code`, without
    /// the survey.
    pub(super) fn no_partner(&mut self, code: String, at: Millis) -> Result<(), JourneyError> {
        let refuse = |why: &str| JourneyError::Record {
            participant: self.record.participant.to_string(),
            reason: why.to_string(),
        };
        if code.trim().is_empty() {
            return Err(refuse("a no-partner end needs a completion code"));
        }
        let Some(g) = self.record.games.last_mut().filter(|g| g.outcome.is_none()) else {
            return Err(refuse("no game is pending"));
        };
        if g.started_ms.is_some() {
            return Err(refuse(
                "the game is being played; a no-partner end is only for a game nobody started",
            ));
        }
        let fallback = crate::pairing::Fallback::End(code.clone()).to_string();
        g.ended_ms = Some(at);
        g.outcome = Some(GameOutcome::Aborted {
            reason: format!("{NO_PARTNER}nobody came in time; the fallback is {fallback}"),
        });
        self.enter(Stage::Complete, at)?;
        if let Some(c) = self.record.completion.as_mut() {
            c.code = code;
            // `{code}` in the redirect is the fallback's code; a redirect without `{code}` would hand
            // over the study's own code, so the page shows the fallback's code and sends nobody.
            let url = &self.config.completion.redirect_url;
            c.redirect_url = if url.contains("{code}") {
                url.replace("{code}", &c.code)
            } else {
                String::new()
            };
            c.fallback = Some(fallback);
        }
        Ok(())
    }

    /// The pending game, refused when there is none or it is being played (`what` is refused).
    pub(super) fn unstarted(&mut self, what: &str) -> Result<&mut GameRecord, JourneyError> {
        let participant = self.record.participant.to_string();
        let refuse = |reason: String| JourneyError::Record {
            participant: participant.clone(),
            reason,
        };
        match self.record.games.last_mut() {
            Some(g) if g.outcome.is_none() && g.started_ms.is_none() => Ok(g),
            Some(g) if g.outcome.is_none() => {
                Err(refuse(format!("{what}: game {:?} is being played", g.log)))
            }
            _ => Err(refuse(format!("{what}: no game is pending"))),
        }
    }

    /// Prepares the pending game again (its attempt unchanged) after the group changed.
    pub(super) fn reprepare(&mut self, what: &str) -> Result<(), JourneyError> {
        let (slot, attempt) = {
            let g = self.unstarted(what)?;
            (g.slot, g.attempt)
        };
        let again = self.prepare(slot, attempt)?;
        if let Some(g) = self.record.games.last_mut() {
            *g = again;
        }
        Ok(())
    }

    /// Records the in-turn group the room formed; the pending round becomes the group's.
    pub(super) fn grouped(
        &mut self,
        members: Vec<ParticipantId>,
        seats: Vec<usize>,
        at: Millis,
    ) -> Result<(), JourneyError> {
        let refuse = |reason: String| JourneyError::Record {
            participant: self.record.participant.to_string(),
            reason,
        };
        if let Some(g) = &self.record.group {
            if g.members == members && g.seats == seats {
                return Ok(()); // told twice
            }
            return Err(refuse("already has a group to train with".into()));
        }
        if !self.pairing().is_some_and(|p| p.in_turn()) {
            return Err(refuse(
                "the condition does not train in turn (pairing.training is not \"in-turn\")".into(),
            ));
        }
        let Some(index) = members.iter().position(|m| *m == self.record.participant) else {
            return Err(refuse("the group does not include this participant".into()));
        };
        if seats.len() != members.len() {
            return Err(refuse(format!(
                "{} seats for a group of {}",
                seats.len(),
                members.len()
            )));
        }
        self.unstarted("grouping")?;
        self.record.group = Some(GroupRecord {
            members,
            seats,
            index,
            formed_ms: at,
            left_ms: None,
            left_reason: None,
        });
        self.reprepare("grouping")
    }

    /// The group broke up: the participant trains alone from now on (their pending round too).
    pub(super) fn partner_gone(&mut self, reason: String, at: Millis) -> Result<(), JourneyError> {
        let Some(g) = self.record.group.as_mut().filter(|g| g.active()) else {
            return Ok(());
        };
        g.left_ms = Some(at);
        g.left_reason = Some(reason);
        let pending = self
            .record
            .current_game()
            .is_some_and(|g| g.started_ms.is_none() && matches!(g.slot, Slot::Training { .. }));
        if pending {
            self.reprepare("a partner leaving")?;
        }
        Ok(())
    }

    /// The condition's pairing, if it has one.
    pub(super) fn pairing(&self) -> Option<&Pairing> {
        self.condition()?.pairing.as_ref()
    }

    /// The player indices people play in the current game as planned: the participant's own,
    /// or every `"human"` seat when the condition pairs people for it (empty with no game).
    pub fn people(&self) -> Vec<usize> {
        let Some(g) = self.record.current_game() else {
            return Vec::new();
        };
        let paired = match g.slot {
            Slot::Evaluation { .. } => self.pairing().filter(|p| p.group_size() >= 2),
            Slot::Training { .. } => self.training_group().and(self.pairing()),
            Slot::Tutorial => None,
        };
        paired.map_or_else(|| vec![g.human], |p| p.human_seats())
    }

    /// The group this participant trains with in turn now, if any (a group whose seats do not fit
    /// its members, as no journey records, counts as none).
    pub fn training_group(&self) -> Option<&GroupRecord> {
        let fits = |g: &&GroupRecord| g.index < g.members.len() && g.seats.len() == g.members.len();
        let g = self
            .record
            .group
            .as_ref()
            .filter(|g| g.active())
            .filter(fits)?;
        self.pairing().filter(|p| p.in_turn()).map(|_| g)
    }
}
