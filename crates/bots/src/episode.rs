//! The episode runner every crate reuses: agents act, the kitchen steps, a callback sees each step.
//!
//! Determinism: there is one RNG per episode. Each step, agents are asked for their actions in player
//! order 0, 1, …, and each draws whatever it needs from that same RNG, so a seed fixes the whole game
//! (given the same agents). Agents are `reset` at the start of every episode.

use crate::{Agent, AgentRng};
use kitchen::{Action, Event, Kitchen, State, StepInfo};

/// What an episode added up to.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct EpisodeTotals {
    /// Steps played.
    pub steps: usize,
    /// Sum of sparse (delivery) rewards over all agents.
    pub sparse: f64,
    /// Number of `soup_delivery` events.
    pub soups: u32,
    /// Sparse reward by agent.
    pub sparse_by_agent: Vec<f64>,
    /// Shaped reward by agent.
    pub shaped_by_agent: Vec<f64>,
}

/// Plays `horizon` steps from `start`. `on_step(t, before, joint, info, after)` runs after each step.
///
/// Panics unless `agents.len()` equals the kitchen's number of players (a caller bug: build one
/// agent per player, as [`crate::build`] callers check against [`Kitchen::num_players`]).
pub fn run_episode(
    kitchen: &Kitchen,
    agents: &mut [Box<dyn Agent>],
    start: State,
    horizon: usize,
    rng: &mut AgentRng,
    mut on_step: impl FnMut(usize, &State, &[Action], &StepInfo, &State),
) -> EpisodeTotals {
    let n = agents.len();
    assert_eq!(n, kitchen.num_players(), "one agent per player");
    for a in agents.iter_mut() {
        a.reset();
    }
    let mut totals = EpisodeTotals {
        sparse_by_agent: vec![0.0; n],
        shaped_by_agent: vec![0.0; n],
        ..EpisodeTotals::default()
    };
    let mut state = start;
    let mut before = state.clone();
    let mut joint = vec![Action::Stay; n];
    let mut info = StepInfo::default();
    for t in 0..horizon {
        for (i, agent) in agents.iter_mut().enumerate() {
            joint[i] = agent.act(kitchen, &state, i, rng);
        }
        before.clone_from(&state); // reuses `before`'s buffers: no allocation
        kitchen.step(&mut state, &joint, &mut info);
        for i in 0..n {
            totals.sparse += info.sparse[i];
            totals.sparse_by_agent[i] += info.sparse[i];
            totals.shaped_by_agent[i] += info.shaped[i];
            if info.events[i].contains(Event::SoupDelivery) {
                totals.soups += 1;
            }
        }
        totals.steps = t + 1;
        on_step(t, &before, &joint, &info, &state);
    }
    totals
}
