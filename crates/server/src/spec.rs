//! [`GameSpec`]: everything that defines one game, checked before the game exists.
//!
//! This is the seam for the study flow: a study decides layouts, roles, robots and round labels, builds a
//! `GameSpec` per round, and hands it to [`crate::spawn_game`]. The server's default (one game per
//! session from the `[game]` config) is just one such spec.

use crate::config::{ConfigError, ServerConfig, FALLBACK_LAYOUT};
use bots::Agent;
use kitchen::Kitchen;
use std::sync::{Arc, LazyLock};
use std::time::Duration;

/// A robot seat: its player index and its agent.
pub type Seat = (usize, Box<dyn Agent>);

/// Free-form JSON object copied into the log header's `meta`.
pub type Meta = serde_json::Map<String, serde_json::Value>;

/// One game's definition.
#[derive(Clone, Debug)]
pub struct GameSpec {
    /// The compiled layout, shared by every game on it.
    pub kitchen: Arc<Kitchen>,
    /// Game length in steps.
    pub horizon: u32,
    /// Tick period (one step per tick).
    pub tick: Duration,
    /// Player indices people control, ascending, at least one; each person has their own session.
    pub humans: Vec<usize>,
    /// Agent names for the other indices, in index order (`bots::build` names).
    pub robots: Vec<String>,
    /// Seed of the robots' random choices; `None` draws one at spawn (the log records it).
    pub seed: Option<u64>,
    /// Steps between full states in the log.
    pub state_every: u32,
    /// How long a disconnected player has to come back.
    pub grace: Duration,
    /// How long the game waits for its player's `start` before it ends unplayed.
    pub start_timeout: Duration,
    /// What each player does this round, shown to the client in `welcome` (a study's teacher sets it).
    pub roles: Option<crate::protocol::Roles>,
    /// Facts for the log header's `meta` (participant, condition, round...).
    pub meta: Meta,
}

/// Why a spec cannot be played.
#[derive(Debug, thiserror::Error)]
pub enum SpecError {
    /// The human index is not a player of the layout.
    #[error("{0}")]
    Human(String),
    /// The numbers of players and agents disagree.
    #[error("{0}")]
    Players(String),
    /// A robot name that `bots::build` does not know or cannot build on this layout.
    #[error("robot {index} ({name:?}): {reason}")]
    Robot {
        /// Player index.
        index: usize,
        /// Agent name.
        name: String,
        /// The bots crate's reason.
        reason: String,
    },
}

/// Reads a `plan:`/`onnx:` file named by a robot, relative to the working directory.
fn read_file(path: &str) -> Result<Vec<u8>, String> {
    std::fs::read(path).map_err(|e| e.to_string())
}

/// The server's files named by robots: each ONNX policy is parsed once per process and shared by
/// every game (parsed again only when the file's bytes change).
pub static FILES: LazyLock<bots::Cached<bots::FileReader>> =
    LazyLock::new(|| bots::Cached::new(read_file as bots::FileReader));

/// [`FILES`] as a value, for holders of an `Arc<dyn Resources>` (the study's reference games).
pub struct ServerFiles;

impl bots::Resources for ServerFiles {
    fn read(&self, path: &str) -> Result<Vec<u8>, String> {
        FILES.read(path)
    }

    fn policy(&self, path: &str) -> Result<Arc<bots::OnnxPolicy>, bots::BotError> {
        FILES.policy(path)
    }

    fn planner(
        &self,
        layout: &kitchen::Layout,
        kind: bots::PlannerKind,
    ) -> Arc<bots::MotionPlanner> {
        FILES.planner(layout, kind)
    }

    fn greedy(&self, kitchen: &Kitchen) -> Arc<bots::GreedyShared> {
        FILES.greedy(kitchen)
    }
}

impl GameSpec {
    /// Checks player counts and that every robot builds.
    pub fn validate(&self) -> Result<(), SpecError> {
        self.check_players()?;
        self.build_robots().map(|_| ())
    }

    /// Checks that the human indices and the robot count fit the layout.
    pub fn check_players(&self) -> Result<(), SpecError> {
        let n = self.kitchen.num_players();
        let name = &self.kitchen.layout().name;
        if self.humans.is_empty() {
            return Err(SpecError::Human("no player index is a person".into()));
        }
        if let Some(h) = self.humans.iter().find(|&&h| h >= n) {
            return Err(SpecError::Human(format!(
                "human index {h} but layout {name:?} has {n} players"
            )));
        }
        if self.humans.windows(2).any(|w| w[0] >= w[1]) {
            return Err(SpecError::Human(format!(
                "human indices {:?} must be ascending without repeats",
                self.humans
            )));
        }
        if self.robots.len() + self.humans.len() != n {
            return Err(SpecError::Players(format!(
                "{} robot(s) given but layout {name:?} has {n} players ({} of them people)",
                self.robots.len(),
                self.humans.len()
            )));
        }
        Ok(())
    }

    /// Whether player index `i` is a person.
    pub fn is_human(&self, i: usize) -> bool {
        self.humans.contains(&i)
    }

    /// The number of players.
    pub fn players(&self) -> usize {
        self.robots.len() + self.humans.len()
    }

    /// Player indices of the robots, in order.
    pub fn robot_indices(&self) -> impl Iterator<Item = usize> + '_ {
        (0..self.players()).filter(move |&i| !self.is_human(i))
    }

    /// Who plays each index, for the log header: `"human"` or the robot's agent name.
    pub fn agent_names(&self) -> Vec<String> {
        let mut names = Vec::with_capacity(self.players());
        let mut robots = self.robots.iter();
        for i in 0..self.players() {
            if self.is_human(i) {
                names.push("human".to_string());
            } else if let Some(r) = robots.next() {
                names.push(r.clone());
            }
        }
        names
    }

    /// Builds fresh robot agents, paired with their player index.
    pub fn build_robots(&self) -> Result<Vec<Seat>, SpecError> {
        self.robot_indices()
            .zip(&self.robots)
            .map(|(index, name)| {
                bots::build_with(name, &self.kitchen, self.horizon, &*FILES)
                    .map(|a| (index, a))
                    .map_err(|e| SpecError::Robot {
                        index,
                        name: name.clone(),
                        reason: e.to_string(),
                    })
            })
            .collect()
    }

    /// The default game from a config's `[game]` section.
    ///
    /// When the config asks for the built-in default layout and this build does not have it yet, the
    /// fallback layout is used and a warning is logged; any other missing layout is an error.
    pub fn from_config(config: &ServerConfig) -> Result<GameSpec, ConfigError> {
        let g = &config.game;
        let dirs = &config.server.layout_dirs;
        let layout = match layouts::find(&g.layout, dirs) {
            Ok(l) => l,
            Err(e) if *g == crate::config::GameSection::default() => {
                tracing::warn!(
                    "default layout {:?} unavailable ({}); using {FALLBACK_LAYOUT:?}",
                    g.layout,
                    report::Chain(&e)
                );
                layouts::find(FALLBACK_LAYOUT, dirs).map_err(|e| {
                    ConfigError::invalid("game.layout", report::Chain(&e).to_string())
                })?
            }
            Err(e) => {
                return Err(ConfigError::invalid(
                    "game.layout",
                    report::Chain(&e).to_string(),
                ))
            }
        };
        layouts::check_served_size(&layout).map_err(|e| ConfigError::invalid("game.layout", e))?;
        let kitchen =
            Kitchen::new(layout).map_err(|e| ConfigError::invalid("game.layout", e.to_string()))?;
        let spec = GameSpec {
            kitchen: Arc::new(kitchen),
            horizon: g.horizon,
            tick: config.tick(),
            humans: if g.humans.is_empty() {
                vec![g.human]
            } else {
                g.humans.clone()
            },
            robots: g.robots.clone(),
            seed: g.seed,
            state_every: g.state_every,
            grace: config.net.grace(),
            start_timeout: config.net.start_timeout(),
            roles: None,
            meta: Meta::new(),
        };
        if !g.humans.is_empty() && g.human != 0 {
            return Err(ConfigError::invalid(
                "game.humans",
                "give either `human` (one person) or `humans` (a list), not both",
            ));
        }
        spec.validate().map_err(|e| {
            let field = match e {
                SpecError::Human(_) if !g.humans.is_empty() => "game.humans",
                SpecError::Human(_) => "game.human",
                SpecError::Players(_) | SpecError::Robot { .. } => "game.robots",
            };
            ConfigError::invalid(field, e.to_string())
        })?;
        Ok(spec)
    }
}
