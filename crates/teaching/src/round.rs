//! One teaching round: the student plays one role beside a robot for a fixed number of steps, and
//! the round's observation v compares the student's output with what that role's expert achieves
//! beside the same robot over the same steps.
//!
//! The expert's output is simulated, not assumed: the mean over `reference_seeds` games of the role
//! expert with the same robot, each cached per (layout, agents, horizon, seed, seat) in a
//! [`ReferenceCache`] so a session simulates every reference game once.

use crate::role::Role;
use crate::TeachingError;
use bots::{Agent, AgentRng};
use kitchen::{Kitchen, Tile};
use rand::SeedableRng;
use std::collections::HashMap;
use std::sync::{Arc, Mutex};

/// Reference games averaged in the denominator of v when a round does not say otherwise.
pub const REFERENCE_SEEDS: u32 = 5;

/// The robot's bot name when the student plays `role` in a partially assistive round: the plain
/// bot of the other role, or that role's expert.
pub fn partner_for(role: Role, expert: bool) -> &'static str {
    if expert {
        role.other().expert_name()
    } else {
        role.other().bot_name()
    }
}

/// The seat that suits `role` on a two-player kitchen: ingredients goes to the seat whose start
/// cell is relatively nearer the ingredient dispensers (compared with the dish dispensers),
/// delivery to the other. On teaching_kitchen that puts the ingredients player on the onion side
/// and the delivery player on the pot side, as the lesson intends; ties give ingredients seat 0.
pub fn natural_seat(kitchen: &Kitchen, role: Role) -> usize {
    let starts = &kitchen.layout().start_positions;
    if starts.len() != 2 {
        return 0;
    }
    let nearest = |from: kitchen::Pos, tiles: &[Tile]| -> i64 {
        tiles
            .iter()
            .flat_map(|t| kitchen.positions(*t))
            .map(|p| {
                (i64::from(p.x) - i64::from(from.x)).abs()
                    + (i64::from(p.y) - i64::from(from.y)).abs()
            })
            .min()
            .unwrap_or(0)
    };
    let lean = |seat: usize| {
        nearest(starts[seat], &[Tile::OnionDispenser, Tile::TomatoDispenser])
            - nearest(starts[seat], &[Tile::DishDispenser])
    };
    let ingredients_seat = usize::from(lean(1) < lean(0));
    match role {
        Role::Ingredients => ingredients_seat,
        Role::Delivery => 1 - ingredients_seat,
    }
}

/// What a round is: who does what for how long.
#[derive(Clone, Debug, PartialEq)]
pub struct TeachingRound {
    /// The role whose output is observed (the student's role).
    pub role: Role,
    /// The robot's `bots` agent name (e.g. `delivery`, `expert`, `random6`).
    pub robot: String,
    /// Steps in the round.
    pub horizon: usize,
    /// The student's player index (the robot takes the other seat of a two-player kitchen).
    pub student_seat: usize,
    /// Reference games in the expert's mean (at least 1).
    pub reference_seeds: u32,
}

impl TeachingRound {
    /// A partially assistive round: the student plays `role`, the robot the other role's bot
    /// (`robot_expert` picks the expert version); student in seat 0.
    pub fn partially_assistive(role: Role, robot_expert: bool, horizon: usize) -> TeachingRound {
        TeachingRound {
            role,
            robot: partner_for(role, robot_expert).to_string(),
            horizon,
            student_seat: 0,
            reference_seeds: REFERENCE_SEEDS,
        }
    }

    /// A round with an arbitrary robot; `role` is the role whose output is observed.
    pub fn with_robot(role: Role, robot: &str, horizon: usize) -> TeachingRound {
        TeachingRound {
            role,
            robot: robot.to_string(),
            horizon,
            student_seat: 0,
            reference_seeds: REFERENCE_SEEDS,
        }
    }
}

/// What one game added up to, per seat and role.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct GameTotals {
    /// `outputs[seat][role.index()]`: events counted by [`Role::output_in`].
    pub outputs: Vec<[u32; 2]>,
    /// Team sparse (delivery) reward.
    pub sparse: f64,
    /// Soups delivered by the team.
    pub soups: u32,
}

impl GameTotals {
    /// Output of `seat` in `role`.
    pub fn output(&self, seat: usize, role: Role) -> u32 {
        self.outputs.get(seat).map_or(0, |o| o[role.index()])
    }
}

/// The result of one round.
#[derive(Clone, Debug, PartialEq)]
pub struct RoundOutcome {
    /// The observation v ∈ [0, 1].
    pub v: f64,
    /// The student's output in its role.
    pub student_output: u32,
    /// The role expert's mean output beside the same robot over the same steps.
    pub expert_output: f64,
    /// Team sparse reward of the round.
    pub sparse: f64,
    /// The whole game, per seat and role (the robot's own output included).
    pub game: GameTotals,
}

/// v = student_output / expert_output clipped to [0, 1]. A zero denominator (the expert achieves
/// nothing beside this robot) gives 1 if the student did anything and 0 otherwise: there is no
/// evidence of a shortfall, and no credit for doing nothing.
pub fn observation_v(student_output: f64, expert_output: f64) -> f64 {
    if !student_output.is_finite() || student_output <= 0.0 {
        return 0.0;
    }
    if !expert_output.is_finite() || expert_output <= 0.0 {
        return 1.0;
    }
    (student_output / expert_output).clamp(0.0, 1.0)
}

/// Cache key of one reference game.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
struct RefKey {
    layout: String,
    agents: [String; 2],
    horizon: usize,
    seed: u64,
}

/// Reference games by (layout, agents per seat, horizon, seed); shareable across threads.
#[derive(Default)]
pub struct ReferenceCache {
    games: Mutex<HashMap<RefKey, GameTotals>>,
    /// Reads the files of `plan:`/`onnx:` robots (none without [`ReferenceCache::with_files`]).
    files: Option<Arc<dyn bots::Resources + Send>>,
}

impl std::fmt::Debug for ReferenceCache {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ReferenceCache")
            .field("games", &self.len())
            .field("files", &self.files.is_some())
            .finish()
    }
}

impl ReferenceCache {
    /// An empty cache; its robots are `bots` names only.
    pub fn new() -> ReferenceCache {
        ReferenceCache::default()
    }

    /// An empty cache whose robots may also be `plan:FILE` / `onnx:PATH`, read through `files`.
    pub fn with_files(files: Arc<dyn bots::Resources + Send>) -> ReferenceCache {
        ReferenceCache {
            files: Some(files),
            ..ReferenceCache::default()
        }
    }

    /// Number of cached games.
    pub fn len(&self) -> usize {
        self.games.lock().map_or(0, |g| g.len())
    }

    /// Whether nothing is cached yet.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The game of bots `agents[0]` (seat 0) and `agents[1]` (seat 1), seeded with `seed`,
    /// simulated once and then served from the cache.
    pub fn game(
        &self,
        kitchen: &Kitchen,
        agents: [&str; 2],
        horizon: usize,
        seed: u64,
    ) -> Result<GameTotals, TeachingError> {
        let key = RefKey {
            layout: layout_key(kitchen),
            agents: [agents[0].to_string(), agents[1].to_string()],
            horizon,
            seed,
        };
        if let Some(g) = self.games.lock().ok().and_then(|g| g.get(&key).cloned()) {
            return Ok(g);
        }
        let mut bots: Vec<Box<dyn Agent>> = agents
            .iter()
            .map(|n| match &self.files {
                Some(files) if n.starts_with("plan:") || n.starts_with("onnx:") => {
                    bots::build_with(n, kitchen, horizon as u32, files.as_ref()).map_err(|e| {
                        TeachingError::Bot {
                            name: n.to_string(),
                            why: e.to_string(),
                        }
                    })
                }
                _ => build_bot(n, kitchen),
            })
            .collect::<Result<_, _>>()?;
        let mut rng = AgentRng::seed_from_u64(seed);
        let totals = play(kitchen, &mut bots, horizon, &mut rng)?;
        if let Ok(mut g) = self.games.lock() {
            g.insert(key, totals.clone());
        }
        Ok(totals)
    }

    /// Mean output in `role` of the reference games' `agent`.
    pub fn mean_output(
        &self,
        kitchen: &Kitchen,
        games: Reference<'_>,
        role: Role,
    ) -> Result<f64, TeachingError> {
        let seat = games.seat;
        self.mean_over_seeds(kitchen, games, |g| f64::from(g.output(seat, role)))
    }

    /// Mean team soups of the reference games.
    pub fn mean_soups(
        &self,
        kitchen: &Kitchen,
        games: Reference<'_>,
    ) -> Result<f64, TeachingError> {
        self.mean_over_seeds(kitchen, games, |g| f64::from(g.soups))
    }

    /// Mean of `measure` over the reference games.
    fn mean_over_seeds(
        &self,
        kitchen: &Kitchen,
        games: Reference<'_>,
        measure: impl Fn(&GameTotals) -> f64,
    ) -> Result<f64, TeachingError> {
        let Reference {
            agent,
            partner,
            seat,
            horizon,
            seeds,
        } = games;
        let seeds = seeds.max(1);
        let agents = seat_agents(agent, partner, seat);
        let mut sum = 0.0;
        for s in 0..seeds {
            sum += measure(&self.game(kitchen, agents, horizon, u64::from(s))?);
        }
        Ok(sum / f64::from(seeds))
    }
}

/// The reference games a mean is taken over: bot `agent` in seat `seat` beside bot `partner`,
/// `horizon` steps, seeds `0..seeds` (at least one game).
#[derive(Clone, Copy, Debug)]
pub struct Reference<'a> {
    /// The bot measured.
    pub agent: &'a str,
    /// The bot beside it.
    pub partner: &'a str,
    /// `agent`'s player index.
    pub seat: usize,
    /// Steps per game.
    pub horizon: usize,
    /// How many seeds (games).
    pub seeds: u32,
}

fn seat_agents<'a>(agent: &'a str, partner: &'a str, seat: usize) -> [&'a str; 2] {
    if seat == 0 {
        [agent, partner]
    } else {
        [partner, agent]
    }
}

/// Identifies a kitchen in the cache: its name and grid (two files of one name stay apart).
fn layout_key(kitchen: &Kitchen) -> String {
    let l = kitchen.layout();
    format!("{}\n{}", l.name, l.grid_string())
}

/// Name of the reference player that is a simulated student who has mastered both roles (no
/// noise, both insights): the ceiling the evaluation score is normalised by.
pub const MASTERED_STUDENT: &str = "mastered-student";

/// Builds a bot by name ([`MASTERED_STUDENT`] or a `bots` name), naming it in the error.
pub(crate) fn build_bot(name: &str, kitchen: &Kitchen) -> Result<Box<dyn Agent>, TeachingError> {
    if name == MASTERED_STUDENT {
        return Ok(Box::new(crate::student::FullTaskStudent::mastered(kitchen)));
    }
    bots::build(name, kitchen).map_err(|e| TeachingError::Bot {
        name: name.to_string(),
        why: e.to_string(),
    })
}

/// Plays one game from the kitchen's start state and counts outputs per seat and role.
pub fn play(
    kitchen: &Kitchen,
    agents: &mut [Box<dyn Agent>],
    horizon: usize,
    rng: &mut AgentRng,
) -> Result<GameTotals, TeachingError> {
    let n = kitchen.num_players();
    if agents.len() != n {
        return Err(TeachingError::Players {
            layout: kitchen.layout().name.clone(),
            players: n,
            agents: agents.len(),
        });
    }
    let mut outputs = vec![[0u32; 2]; n];
    let totals = bots::run_episode(
        kitchen,
        agents,
        kitchen.start_state(),
        horizon,
        rng,
        |_, _, _, info, _| {
            for (seat, out) in outputs.iter_mut().enumerate() {
                for role in Role::ALL {
                    out[role.index()] += role.output_in(info.events[seat]);
                }
            }
        },
    );
    Ok(GameTotals {
        outputs,
        sparse: totals.sparse,
        soups: totals.soups,
    })
}

/// Plays a round: `student` in `spec.student_seat`, the robot bot `spec.robot` in the other seat,
/// `spec.horizon` steps drawn from `rng`; v compares the student's output in `spec.role` with the
/// cached mean of the role's expert beside the same robot.
pub fn run_round(
    kitchen: &Kitchen,
    cache: &ReferenceCache,
    student: Box<dyn Agent>,
    spec: &TeachingRound,
    rng: &mut AgentRng,
) -> Result<RoundOutcome, TeachingError> {
    if kitchen.num_players() != 2 {
        return Err(TeachingError::Players {
            layout: kitchen.layout().name.clone(),
            players: kitchen.num_players(),
            agents: 2,
        });
    }
    if spec.student_seat > 1 {
        return Err(TeachingError::Seat(spec.student_seat));
    }
    if spec.horizon == 0 {
        return Err(TeachingError::Horizon);
    }
    let robot = build_bot(&spec.robot, kitchen)?;
    let mut agents = if spec.student_seat == 0 {
        vec![student, robot]
    } else {
        vec![robot, student]
    };
    let game = play(kitchen, &mut agents, spec.horizon, rng)?;
    let reference = Reference {
        agent: spec.role.expert_name(),
        partner: &spec.robot,
        seat: spec.student_seat,
        horizon: spec.horizon,
        seeds: spec.reference_seeds,
    };
    let expert_output = cache.mean_output(kitchen, reference, spec.role)?;
    let student_output = game.output(spec.student_seat, spec.role);
    Ok(RoundOutcome {
        v: observation_v(f64::from(student_output), expert_output),
        student_output,
        expert_output,
        sparse: game.sparse,
        game,
    })
}
