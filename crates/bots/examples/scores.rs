//! Prints mean sparse score per layout and agent pair over several seeds (400 steps each).
//!
//! `cargo run --release -p bots --example scores [-- SEEDS [A+B ...]]` (default pairs below).

use bots::{build, play_episode, AgentRng};
use kitchen::Kitchen;
use rand::SeedableRng;

const LAYOUTS: [&str; 6] = [
    "cramped_room",
    "asymmetric_advantages",
    "coordination_ring",
    "forced_coordination",
    "counter_circuit_o_1order",
    "teaching_kitchen",
];

const PAIRS: [(&str, &str); 8] = [
    ("greedy", "greedy"),
    ("expert", "expert"),
    ("expert-ingredients", "expert-delivery"),
    ("expert-delivery", "expert-ingredients"),
    ("ingredients", "delivery"),
    ("expert", "greedy"),
    ("expert", "stay"),
    ("greedy", "expert"),
];

fn main() {
    let seeds: u64 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(5);
    let asked: Vec<String> = std::env::args().skip(2).collect();
    let pairs: Vec<(&str, &str)> = if asked.is_empty() {
        PAIRS.to_vec()
    } else {
        asked.iter().filter_map(|p| p.split_once('+')).collect()
    };
    print!("{:<26}", "layout");
    for &(a, b) in &pairs {
        print!(" {:>22}", format!("{a}+{b}"));
    }
    println!();
    for name in LAYOUTS {
        let Some(Ok(layout)) = layouts::parse_builtin(name) else {
            println!("{name:<26} (not found)");
            continue;
        };
        let kitchen = Kitchen::new(layout).expect("valid kitchen");
        print!("{name:<26}");
        for &(a, b) in &pairs {
            let mut total = 0.0;
            for seed in 0..seeds {
                let mut agents = vec![build(a, &kitchen).unwrap(), build(b, &kitchen).unwrap()];
                let mut rng = AgentRng::seed_from_u64(seed);
                let t = play_episode(&kitchen, &mut agents, kitchen.start_state(), 400, &mut rng);
                total += t.sparse;
            }
            print!(" {:>22.1}", total / seeds as f64);
        }
        println!();
    }
}
