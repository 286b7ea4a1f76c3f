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
    on_step: impl FnMut(usize, &State, &[Action], &StepInfo, &State),
) -> EpisodeTotals {
    episode(kitchen, agents, start, horizon, rng, true, on_step)
}

/// Plays `horizon` steps from `start` for the totals alone: the same game as [`run_episode`], with
/// no per-step copy of the state for a callback.
///
/// Panics as [`run_episode`] does.
pub fn play_episode(
    kitchen: &Kitchen,
    agents: &mut [Box<dyn Agent>],
    start: State,
    horizon: usize,
    rng: &mut AgentRng,
) -> EpisodeTotals {
    episode(
        kitchen,
        agents,
        start,
        horizon,
        rng,
        false,
        |_, _, _, _, _| {},
    )
}

/// The loop of both runners; `keep_before` copies the state before each step for `on_step` (without
/// it `on_step` sees the state after the step in both places).
fn episode(
    kitchen: &Kitchen,
    agents: &mut [Box<dyn Agent>],
    start: State,
    horizon: usize,
    rng: &mut AgentRng,
    keep_before: bool,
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
    let mut before = keep_before.then(|| state.clone());
    let mut joint = vec![Action::Stay; n];
    let mut info = StepInfo::default();
    for t in 0..horizon {
        for (i, agent) in agents.iter_mut().enumerate() {
            joint[i] = agent.act(kitchen, &state, i, rng);
        }
        if let Some(b) = before.as_mut() {
            b.clone_from(&state); // reuses `before`'s buffers: no allocation
        }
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
        on_step(t, before.as_ref().unwrap_or(&state), &joint, &info, &state);
    }
    totals
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    /// Both runners play the same game: the same totals and the same agents' memory after it.
    #[test]
    fn play_episode_plays_the_game_run_episode_plays() {
        for layout in [
            "cramped_room",
            "coordination_ring",
            "counter_circuit_o_1order",
        ] {
            let k = Kitchen::new(layouts::parse_builtin(layout).unwrap().unwrap()).unwrap();
            let agents = || -> Vec<Box<dyn Agent>> {
                vec![
                    crate::build("greedy", &k).unwrap(),
                    crate::build("random", &k).unwrap(),
                ]
            };
            let (mut a, mut b) = (agents(), agents());
            let (mut ra, mut rb) = (AgentRng::seed_from_u64(9), AgentRng::seed_from_u64(9));
            let mut befores = 0;
            let logged = run_episode(
                &k,
                &mut a,
                k.start_state(),
                400,
                &mut ra,
                |t, before, _, _, after| {
                    befores += usize::from(
                        before.timestep + 1 == after.timestep && t + 1 == after.timestep as usize,
                    );
                },
            );
            let plain = play_episode(&k, &mut b, k.start_state(), 400, &mut rb);
            assert_eq!(plain, logged, "{layout}");
            assert_eq!(
                befores, 400,
                "{layout}: run_episode hands on the state before each step"
            );
            assert!(
                logged.sparse > 0.0,
                "{layout}: a game that scores shows the runners agree"
            );
            assert_eq!(ra, rb, "{layout}: the same draws from the episode's RNG");
        }
    }
}
