//! The greedy agent against the reference: on the recorded GreedyHumanModel episodes (oracle files
//! `*__new__greedy.json`, both players greedy), every action the reference chose deterministically
//! must be ours too; where the reference unstuck at random (numpy), its action must be one our
//! unstuck rule allows. The files live in ../shared, so the test skips outside CI when it is absent.
//! It checks `GreedyOptions::reference()` (`greedy:backoff=false`): plain `greedy` also backs off
//! from a blocking chef instead of making random unsticking moves in front of them, which the
//! reference does not (`bots::backoff`), and that does change some of these choices.

use bots::{Agent, AgentRng, Greedy, GreedyOptions};
use kitchen::{Action, Kitchen, Tile};
use rand::SeedableRng;

const LAYOUTS: [&str; 4] = [
    "cramped_room",
    "asymmetric_advantages",
    "coordination_ring",
    "forced_coordination",
];

#[test]
fn greedy_matches_reference_choices() {
    for name in LAYOUTS {
        let rel = format!("overcooked_ai/oracle/{name}__new__greedy.json");
        let Some(path) = testdata::reference(&rel) else {
            return;
        };
        let text = std::fs::read_to_string(&path).expect("oracle file readable");
        let oracle: serde_json::Value = serde_json::from_str(&text).expect("oracle JSON");
        let layout = layouts::parse_builtin(name)
            .expect("builtin")
            .expect("parses");
        let kitchen = Kitchen::new(layout).expect("kitchen");
        let states: Vec<_> = oracle["states"]
            .as_array()
            .expect("states")
            .iter()
            .map(|s| kitchen.state_from_json(s).expect("oracle state"))
            .collect();
        let actions = oracle["actions"].as_array().expect("actions");
        let mut agents: Vec<Greedy> = (0..2)
            .map(|_| Greedy::new(&kitchen, GreedyOptions::reference()))
            .collect();
        let mut rng = AgentRng::seed_from_u64(0);
        let (mut checked, mut unstuck) = (0, 0);
        for (t, joint) in actions.iter().enumerate() {
            let state = &states[t];
            let stuck = t > 0
                && states[t - 1]
                    .players
                    .iter()
                    .zip(&state.players)
                    .all(|(a, b)| (a.pos, a.facing) == (b.pos, b.facing));
            for (i, agent) in agents.iter_mut().enumerate() {
                let ours = agent.act(&kitchen, state, i, &mut rng);
                let theirs = kitchen::action_from_json(&joint[i]).expect("oracle action");
                if stuck {
                    // The reference drew uniformly among moves onto free floor (STAY if none).
                    let p = state.players[i].pos;
                    let movable = |a: Action| {
                        a.direction().is_some_and(|d| {
                            let q = p.step(d);
                            kitchen.tile(q) == Tile::Floor
                                && state.players.iter().all(|o| o.pos != q)
                        })
                    };
                    let any = Action::ALL.iter().any(|a| movable(*a));
                    assert!(
                        movable(theirs) || (!any && theirs == Action::Stay),
                        "{name} step {t} player {i}: reference unstuck with {theirs:?}, not allowed by our rule"
                    );
                    assert!(movable(ours) || (!any && ours == Action::Stay));
                    unstuck += 1;
                } else {
                    assert_eq!(ours, theirs, "{name} step {t} player {i}");
                    checked += 1;
                }
            }
        }
        assert!(
            checked > 200,
            "{name}: only {checked} deterministic choices checked"
        );
        eprintln!("{name}: {checked} choices equal, {unstuck} unstuck draws allowed");
    }
}
