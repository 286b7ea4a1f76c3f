//! Examples from a decoded game: for every step and every chosen player, that player's
//! `featurize_state` vector of the state before the step, and the action they took.
//!
//! Every step counts, "stay" included: human_aware_rl keeps every step of every human player
//! (`joint_state_trajectory_to_single`); its only filter drops whole games with fewer than 0.25
//! button presses per step when it cleans the raw data, which the published data already went through.

use encodings::Featurizer;
use kitchen::{Action, State};

use crate::{BcError, Dataset};

/// Adds one example per (step, player in `players`) of a game given as the state before each
/// step and each step's joint action; returns how many were added.
pub fn add_episode(
    data: &mut Dataset,
    featurizer: &Featurizer,
    states: &[State],
    actions: &[Vec<Action>],
    players: &[usize],
) -> Result<usize, BcError> {
    let mut obs = vec![0f32; featurizer.len()];
    let mut added = 0;
    for (t, (state, joint)) in states.iter().zip(actions).enumerate() {
        for &p in players {
            let action = *joint.get(p).ok_or(BcError::Player {
                player: p,
                players: joint.len(),
            })?;
            featurizer
                .encode_player(state, p, &mut obs)
                .map_err(|source| BcError::Encode {
                    step: t,
                    player: p,
                    source,
                })?;
            data.push(&obs, action)?;
            added += 1;
        }
    }
    Ok(added)
}
