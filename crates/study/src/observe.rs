//! From a finished game's session log to the [`GameOutcome`] the journey records: totals, and for a
//! training round the participant's output in the round's role and the teacher's observation v
//! (the participant's output over what the role's expert achieves beside the same robot, as the
//! teaching crate defines it for simulated students).

use crate::record::{GameOutcome, GameResult, Slot};
use crate::request::GameRequest;
use kitchen::Kitchen;
use teaching::{observation_v, role_output, ReferenceCache, Role};

/// Why a log cannot be turned into an outcome.
#[derive(Debug, thiserror::Error)]
pub enum ObserveError {
    /// The request's observed role is not a role.
    #[error("game {log}: {reason}")]
    Role {
        /// The request's log name.
        log: String,
        /// Why.
        reason: String,
    },
    /// The expert reference games could not be played.
    #[error("game {log}: reference games")]
    Reference {
        /// The request's log name.
        log: String,
        /// The teaching crate's error.
        source: teaching::TeachingError,
    },
}

/// The outcome of the game `request` asked for, from its log: `Aborted` with the end reason when the
/// log has no end record or did not reach the horizon, `Finished` otherwise. `kitchen` is the
/// request's layout, compiled; `cache` holds the expert reference games (`reference_seeds` of them).
pub fn game_outcome(
    log: &sessionlog::Log,
    request: &GameRequest,
    kitchen: &Kitchen,
    cache: &ReferenceCache,
    reference_seeds: u32,
) -> Result<GameOutcome, ObserveError> {
    let Some(end) = &log.end else {
        return Ok(GameOutcome::Aborted {
            reason: "no end record".into(),
        });
    };
    if end.reason != sessionlog::EndReason::Horizon {
        return Ok(GameOutcome::Aborted {
            reason: end.reason.to_string(),
        });
    }
    let mut result = GameResult::of_end(end);
    if request.slot == Slot::Tutorial {
        result.tasks_done = crate::tutorial::tasks_done(
            &request.tasks,
            log.steps.iter().map(|s| s.events_by_agent.as_slice()),
            request.human,
        );
    }
    if let (Slot::Training { .. }, Some(role)) = (request.slot, &request.observed_role) {
        let role: Role = role.parse().map_err(|reason| ObserveError::Role {
            log: request.log.clone(),
            reason,
        })?;
        let human = role_output(
            role,
            log.steps.iter().map(|s| s.events_by_agent.as_slice()),
            request.human,
        );
        let expert = cache
            .mean_output(
                kitchen,
                teaching::Reference {
                    agent: role.expert_name(),
                    partner: &request.robot,
                    seat: request.human,
                    horizon: request.horizon as usize,
                    seeds: reference_seeds,
                },
                role,
            )
            .map_err(|source| ObserveError::Reference {
                log: request.log.clone(),
                source,
            })?;
        result.human_output = Some(human);
        result.expert_output = Some(expert);
        result.v = Some(observation_v(f64::from(human), expert));
    }
    Ok(GameOutcome::Finished(result))
}
