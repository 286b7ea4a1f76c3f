//! Scores of bot pairs on the classic kitchens and the teaching kitchen: 400 steps, a few seeds,
//! thresholds set below what the bots reach (the full table is in the bots report; the `scores`
//! example prints it). The greedy pair must match the reference's greedy pair; the full-task expert
//! pair must beat it clearly, forced_coordination included; a role-expert pair must score well
//! wherever one player can reach both roles' tiles.

use bots::{build, play_episode, run_episode, AgentRng};
use kitchen::Kitchen;
use rand::SeedableRng;

const SEEDS: u64 = 4;

fn kitchen(name: &str) -> Kitchen {
    let layout = layouts::parse_builtin(name)
        .expect("embedded layout")
        .expect("parses");
    Kitchen::new(layout).expect("valid kitchen")
}

/// Mean sparse score of `a` (player 0) and `b` (player 1) over `SEEDS` seeds.
fn mean_score(k: &Kitchen, a: &str, b: &str) -> f64 {
    let mut total = 0.0;
    let mut each = Vec::new();
    for seed in 0..SEEDS {
        let mut agents = vec![build(a, k).unwrap(), build(b, k).unwrap()];
        let mut rng = AgentRng::seed_from_u64(seed);
        let t = play_episode(k, &mut agents, k.start_state(), 400, &mut rng);
        each.push(t.sparse);
        total += t.sparse;
    }
    let mean = total / SEEDS as f64;
    eprintln!("{}: {a}+{b} mean {mean:.1} {each:?}", k.layout().name);
    mean
}

/// The reference greedy pair's score from its oracle episode, or the documented value when the
/// shared data is absent (kitchen-rules.md 3.3).
fn reference_greedy(name: &str, documented: f64) -> f64 {
    let Some(path) = testdata::reference(&format!("overcooked_ai/oracle/{name}__new__greedy.json"))
    else {
        return documented;
    };
    let text = std::fs::read_to_string(path).expect("oracle readable");
    let v: serde_json::Value = serde_json::from_str(&text).expect("oracle JSON");
    v["total_sparse"].as_f64().expect("total_sparse")
}

#[test]
fn greedy_pair_matches_the_reference() {
    for (name, documented) in [
        ("cramped_room", 180.0),
        ("asymmetric_advantages", 240.0),
        ("coordination_ring", 0.0),
        ("forced_coordination", 0.0),
    ] {
        let k = kitchen(name);
        let reference = reference_greedy(name, documented);
        let ours = mean_score(&k, "greedy", "greedy");
        assert!(
            ours >= reference,
            "{name}: greedy pair {ours} < reference {reference}"
        );
    }
}

#[test]
fn expert_pair_beats_greedy_clearly() {
    for (name, floor) in [
        ("cramped_room", 200.0),
        ("asymmetric_advantages", 320.0),
        ("coordination_ring", 200.0),
        ("forced_coordination", 160.0),
        ("counter_circuit_o_1order", 80.0),
        ("teaching_kitchen", 100.0),
    ] {
        let k = kitchen(name);
        let expert = mean_score(&k, "expert", "expert");
        let greedy = mean_score(&k, "greedy", "greedy");
        assert!(expert >= floor, "{name}: expert pair {expert} < {floor}");
        assert!(
            expert >= greedy + 20.0,
            "{name}: expert pair {expert} not clearly above greedy {greedy}"
        );
    }
}

#[test]
fn role_experts_score_where_one_player_reaches_both_roles() {
    for (name, floor) in [
        ("cramped_room", 180.0),
        ("asymmetric_advantages", 300.0),
        ("coordination_ring", 120.0),
        ("counter_circuit_o_1order", 100.0),
        ("teaching_kitchen", 90.0),
    ] {
        let k = kitchen(name);
        let score = mean_score(&k, "expert-ingredients", "expert-delivery");
        assert!(
            score >= floor,
            "{name}: expert-ingredients + expert-delivery {score} < {floor}"
        );
    }
}

/// Swapped seats on the teaching kitchen: the delivery expert starts on the onion side and, once
/// across, waits on the pot side facing the ingredients expert's path. A chef standing idle facing
/// a cell is no press and no reason to give way (`bots::backoff`); when it was, the ingredients
/// expert backed off from it twice per soup and the pair fell from 100 to 80.
#[test]
fn role_experts_in_swapped_seats_on_the_teaching_kitchen() {
    let k = kitchen("teaching_kitchen");
    let score = mean_score(&k, "expert-delivery", "expert-ingredients");
    assert!(
        score >= 90.0,
        "teaching_kitchen: expert-delivery + expert-ingredients {score} < 90"
    );
}

#[test]
fn role_bots_cooperate() {
    for (name, floor) in [("cramped_room", 160.0), ("asymmetric_advantages", 300.0)] {
        let k = kitchen(name);
        let score = mean_score(&k, "ingredients", "delivery");
        assert!(
            score >= floor,
            "{name}: ingredients + delivery {score} < {floor}"
        );
    }
}

#[test]
fn same_seed_same_game() {
    let k = kitchen("cramped_room");
    for pair in [
        ("greedy", "greedy"),
        ("expert", "random6"),
        ("random", "expert-delivery"),
    ] {
        let play = |seed: u64| {
            let mut agents = vec![build(pair.0, &k).unwrap(), build(pair.1, &k).unwrap()];
            let mut rng = AgentRng::seed_from_u64(seed);
            let mut trace = Vec::new();
            run_episode(
                &k,
                &mut agents,
                k.start_state(),
                200,
                &mut rng,
                |_, _, joint, _, after| {
                    trace.push((joint.to_vec(), after.clone()));
                },
            );
            trace
        };
        assert!(play(7) == play(7), "{pair:?}: same seed, different game");
        // Greedy pairs draw only when stuck, random agents every step: the seed must matter.
        assert!(play(7) != play(8), "{pair:?}: the seed has no effect");
    }
}
