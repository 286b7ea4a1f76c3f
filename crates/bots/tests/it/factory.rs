//! Building agents by name: every listed name builds and plays, parameters are checked, errors name
//! the problem, and a fixed plan replays then stays.

use bots::{build, play_episode, run_episode, Agent, AgentRng, BotError, FixedPlan, NAMES};
use kitchen::{Action, Kitchen};
use rand::SeedableRng;

fn kitchen() -> Kitchen {
    Kitchen::new(layouts::parse_builtin("cramped_room").unwrap().unwrap()).unwrap()
}

#[test]
fn every_name_builds_and_plays() {
    let k = kitchen();
    for name in NAMES {
        let mut agents = vec![build(name, &k).unwrap(), build(name, &k).unwrap()];
        let mut rng = AgentRng::seed_from_u64(1);
        let t = play_episode(&k, &mut agents, k.start_state(), 50, &mut rng);
        assert_eq!(t.steps, 50, "{name}");
    }
}

#[test]
fn bad_names_and_params_are_errors() {
    let k = kitchen();
    assert!(matches!(
        build("chef", &k),
        Err(BotError::UnknownAgent { .. })
    ));
    for bad in [
        "greedy:hl_temp=x",
        "greedy:speed=2",
        "greedy:ll_temp=-1",
        "stay:x=1",
        "greedy:unstuck=maybe",
    ] {
        let err = build(bad, &k)
            .err()
            .unwrap_or_else(|| panic!("{bad} should fail"));
        assert!(matches!(err, BotError::BadParam { .. }), "{bad}: {err}");
    }
    assert!(build("greedy:hl_temp=0.5,ll_temp=2,unstuck=false", &k).is_ok());
}

/// Boltzmann noise changes play: with rationality 0 the goal is uniform over all valid goals.
#[test]
fn boltzmann_greedy_differs_from_greedy() {
    let k = kitchen();
    let play = |name: &str| {
        let mut agents = vec![build(name, &k).unwrap(), build(name, &k).unwrap()];
        let mut rng = AgentRng::seed_from_u64(3);
        let mut actions = Vec::new();
        run_episode(
            &k,
            &mut agents,
            k.start_state(),
            100,
            &mut rng,
            |_, _, j, _, _| actions.push(j.to_vec()),
        );
        actions
    };
    assert_ne!(play("greedy"), play("greedy:hl_temp=0,ll_temp=0"));
}

#[test]
fn fixed_plan_replays_then_stays_and_rewinds() {
    let k = kitchen();
    let plan = bots::parse_plan(r#"[[0,-1],"interact",[1,0]]"#).unwrap();
    let mut agent = FixedPlan::new(plan.clone());
    let mut rng = AgentRng::seed_from_u64(0);
    let s = k.start_state();
    let got: Vec<Action> = (0..5).map(|_| agent.act(&k, &s, 0, &mut rng)).collect();
    assert_eq!(
        got,
        vec![
            Action::North,
            Action::Interact,
            Action::East,
            Action::Stay,
            Action::Stay
        ]
    );
    agent.reset();
    assert_eq!(agent.act(&k, &s, 0, &mut rng), plan[0]);
}
