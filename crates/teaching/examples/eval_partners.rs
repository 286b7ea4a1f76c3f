//! Which robot should be the study's evaluation partner? Every candidate plays the evaluation game
//! (teaching_kitchen, 400 steps, the student in seat 0 as the participant is) with the same
//! simulated kitchen students, and we count score and deadlocks.
//!
//! `cargo run --release -p teaching --example eval_partners -- [--students N] [--rounds R]
//! [--layout L] [--horizon H] [--human BOT ...] [PARTNER ...]`
//!
//! Students: student i is drawn from scenario i mod 5 (teacher::sim's populations) and then
//! practises R rounds (default 10, the default study's training: 5 games × 2 rounds), alternating
//! the two roles, as `KitchenStudent::learn` models it. Every partner meets the same students with
//! the same game seeds (common random numbers). Two kinds of deadlock are counted, as games with at
//! least one stretch of [`DEADLOCK_STEPS`] steps: *frozen*, the two chefs next to each other and
//! neither changing cell; *jammed*, the two at most two cells apart and neither producing any event
//! (this one also catches a robot stepping back and forth in front of someone, which is how the
//! reference greedy's random unsticking looks when a person blocks it). A partner is any `bots::build` name (parameters included,
//! e.g. `greedy:backoff=false`), so new robots (e.g. `onnx:...`) can be added on the command line.
//!
//! The simulated students are task bots and step aside for their partner, so they hardly ever
//! jam; the participant in the reported deadlock did not. `--human BOT` (repeatable) adds a table
//! with a scripted player in seat 0 instead, `N` seeds: `greedy:backoff=false` (the reference's
//! greedy, which walks its shortest path and never steps aside) stands in for such a person.

use bots::{Agent, AgentRng};
use kitchen::Kitchen;
use rand::SeedableRng;
use teacher::sim::Scenario;
use teaching::{KitchenStudent, Practice, Role};

/// Steps of a stretch that counts as a deadlock.
const DEADLOCK_STEPS: usize = 30;

/// Candidates when none are named: every built-in robot, and the reference greedy without back-off.
const DEFAULT_PARTNERS: [&str; 10] = [
    "greedy",
    "greedy:backoff=false",
    "ingredients",
    "delivery",
    "expert-ingredients",
    "expert-delivery",
    "expert",
    "random",
    "random6",
    "stay",
];

/// What one game gave.
struct Game {
    sparse: f64,
    /// Stretches of [`DEADLOCK_STEPS`] with the chefs adjacent and neither changing cell.
    frozen: usize,
    /// Stretches of [`DEADLOCK_STEPS`] with the chefs at most two cells apart and no event.
    jams: usize,
    /// The longest such stretch.
    longest_jam: usize,
}

fn play(
    kitchen: &Kitchen,
    seat0: Box<dyn Agent>,
    partner: &str,
    horizon: usize,
    seed: u64,
) -> Game {
    let mut agents: Vec<Box<dyn Agent>> = vec![
        seat0,
        bots::build(partner, kitchen).unwrap_or_else(|e| panic!("partner {partner}: {e}")),
    ];
    let mut rng = AgentRng::seed_from_u64(seed);
    let (mut frozen, mut frozen_games) = (0usize, 0usize);
    let (mut jam, mut longest, mut jams) = (0usize, 0usize, 0usize);
    let totals = bots::run_episode(
        kitchen,
        &mut agents,
        kitchen.start_state(),
        horizon,
        &mut rng,
        |_, before, _, info, after| {
            let (a, b) = (after.players[0].pos, after.players[1].pos);
            let apart = a.x.abs_diff(b.x) + a.y.abs_diff(b.y);
            let still = before.players[0].pos == a && before.players[1].pos == b;
            if apart == 1 && still {
                frozen += 1;
                frozen_games += usize::from(frozen == DEADLOCK_STEPS);
            } else {
                frozen = 0;
            }
            let idle = info.events[0].is_empty() && info.events[1].is_empty();
            if apart <= 2 && idle {
                jam += 1;
                jams += usize::from(jam == DEADLOCK_STEPS);
            } else {
                jam = 0;
            }
            longest = longest.max(jam);
        },
    );
    Game {
        sparse: totals.sparse,
        frozen: frozen_games,
        jams,
        longest_jam: longest,
    }
}

fn main() {
    let mut students = 60usize;
    let mut rounds = 10usize;
    let mut layout = "teaching_kitchen".to_string();
    let mut horizon = 400usize;
    let mut partners: Vec<String> = Vec::new();
    let mut humans: Vec<String> = Vec::new();
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut value = |what: &str| {
            args.next()
                .unwrap_or_else(|| panic!("{what} needs a value"))
        };
        match a.as_str() {
            "--students" => students = value("--students").parse().expect("a number"),
            "--rounds" => rounds = value("--rounds").parse().expect("a number"),
            "--layout" => layout = value("--layout"),
            "--horizon" => horizon = value("--horizon").parse().expect("a number"),
            "--human" => humans.push(value("--human")),
            _ => partners.push(a),
        }
    }
    if partners.is_empty() {
        partners = DEFAULT_PARTNERS.iter().map(|s| s.to_string()).collect();
    }
    let kitchen = Kitchen::new(layouts::find(&layout, &[]).unwrap_or_else(|e| panic!("{e}")))
        .expect("valid kitchen");
    // The students, trained as in the study: alternate roles, R rounds.
    let pool: Vec<KitchenStudent> = (0..students)
        .map(|i| {
            let scenario = Scenario::ALL[i % Scenario::ALL.len()];
            let mut rng = AgentRng::seed_from_u64(1_000 + i as u64);
            let mut s = KitchenStudent::sample(scenario, &mut rng);
            for r in 0..rounds {
                s.learn(Practice::Role(Role::ALL[r % 2]), &mut rng);
            }
            s
        })
        .collect();
    println!(
        "{layout}, {horizon} steps, {students} students after {rounds} practice rounds, student in seat 0"
    );
    header();
    for partner in &partners {
        let games: Vec<Game> = pool
            .iter()
            .enumerate()
            .map(|(i, s)| {
                let student = Box::new(s.full_task_agent(&kitchen));
                play(&kitchen, student, partner, horizon, 7_000 + i as u64)
            })
            .collect();
        row(partner, &games);
    }
    // The same partners beside scripted humans who never yield.
    for human in &humans {
        println!();
        println!("beside `{human}` in seat 0 (a player who never steps aside), {students} seeds");
        header();
        for partner in &partners {
            let games: Vec<Game> = (0..students)
                .map(|i| {
                    let h = bots::build(human, &kitchen).unwrap_or_else(|e| panic!("{human}: {e}"));
                    play(&kitchen, h, partner, horizon, 7_000 + i as u64)
                })
                .collect();
            row(partner, &games);
        }
    }
}

fn header() {
    println!("| partner | mean score ± s.e. | games frozen | games jammed | longest jam (steps) |");
    println!("|---|---|---|---|---|");
}

fn row(partner: &str, games: &[Game]) {
    let n = games.len() as f64;
    let mean = games.iter().map(|g| g.sparse).sum::<f64>() / n;
    let var = games.iter().map(|g| (g.sparse - mean).powi(2)).sum::<f64>() / (n - 1.0).max(1.0);
    let frozen = games.iter().filter(|g| g.frozen > 0).count();
    let jammed = games.iter().filter(|g| g.jams > 0).count();
    let longest = games.iter().map(|g| g.longest_jam).max().unwrap_or(0);
    println!(
        "| {partner} | {mean:.1} ± {:.1} | {frozen} / {n} | {jammed} / {n} | {longest} |",
        (var / n).sqrt(),
        n = games.len()
    );
}
