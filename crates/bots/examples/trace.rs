//! Prints one game step by step (positions, held items, pots) for debugging bots.
//!
//! `cargo run -p bots --example trace -- LAYOUT AGENT0 AGENT1 [STEPS] [SEED]`

use bots::{build, run_episode, AgentRng};
use kitchen::{Kitchen, Tile};
use rand::SeedableRng;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let layout = layouts::parse_builtin(&args[1])
        .expect("layout")
        .expect("parses");
    let kitchen = Kitchen::new(layout).expect("kitchen");
    let steps: usize = args.get(4).and_then(|s| s.parse().ok()).unwrap_or(60);
    let seed: u64 = args.get(5).and_then(|s| s.parse().ok()).unwrap_or(0);
    let mut agents = vec![
        build(&args[2], &kitchen).unwrap(),
        build(&args[3], &kitchen).unwrap(),
    ];
    let mut rng = AgentRng::seed_from_u64(seed);
    let pots = kitchen.positions(Tile::Pot).to_vec();
    let t = run_episode(
        &kitchen,
        &mut agents,
        kitchen.start_state(),
        steps,
        &mut rng,
        |t, s, a, _, _| {
            let ps: Vec<String> = s
                .players
                .iter()
                .zip(a)
                .map(|(p, a)| {
                    format!(
                        "({},{}){:?} {:<6} -> {:?}",
                        p.pos.x,
                        p.pos.y,
                        p.facing,
                        p.held.map_or("-".to_string(), |h| h.name().to_string()),
                        a
                    )
                })
                .collect();
            let pot: Vec<String> = pots
                .iter()
                .map(|p| format!("{:?}", kitchen.pot_status(s, *p)))
                .collect();
            let counters: Vec<String> = s
                .objects
                .iter()
                .filter(|o| kitchen.tile(o.pos) == Tile::Counter)
                .map(|o| format!("{}@{},{}", o.item.name(), o.pos.x, o.pos.y))
                .collect();
            println!(
                "{t:3} {} | pots {} | {}",
                ps.join(" | "),
                pot.join(","),
                counters.join(" ")
            );
        },
    );
    println!("sparse {}", t.sparse);
}
