//! Recorded games in the reference's two exchange formats, as plain data (kitchen-rules.md 3.2, 3.3).
//!
//! - The trajectory JSON of `AgentEvaluator.save_traj_as_json`: one list per key, one entry per
//!   episode; states are s_0..s_{T-1} (the final state is not stored).
//! - The human-trials CSV of `human_aware_rl` (one row per step, games grouped by `trial_id`, `state`
//!   JSON, `joint_action` JSON or a Python literal, `layout` a Python list of rows), read as the real
//!   2019 files are, quirks included ([`Kitchen::episode_from_human_game`]; `tests/human_trials.rs`).
//!
//! Reading is two-stage: text to raw data ([`TrajectoryFile`], [`HumanGame`]) with JSON values left
//! as they are, then raw data to typed [`Episode`]s against a [`Kitchen`], which validates every state
//! and action and names the failing one (`ep_states[0][12].players[1].position: ...`).

use serde::{Deserialize, Serialize, Serializer};
use serde_json::{json, Value};

use crate::geom::Action;
use crate::json::{joint_action_from_json, joint_action_to_json, number_to_json, recipe_to_json};
use crate::kitchen::Kitchen;
use crate::state::State;
use crate::tile::Tile;
use crate::Error;

/// One decoded episode: states before each action, the actions, and the sparse reward sums.
#[derive(Clone, Debug, PartialEq)]
pub struct Episode {
    /// s_0..s_{T-1}: the state before each joint action.
    pub states: Vec<State>,
    /// One joint action per step.
    pub actions: Vec<Vec<Action>>,
    /// Sparse reward summed over agents, per step.
    pub rewards: Vec<f64>,
    /// Whether each step ended the episode (the last one does).
    pub dones: Vec<bool>,
}

/// The reference's trajectory JSON, key by key, with states and actions still raw JSON.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrajectoryFile {
    /// `ep_states[e][t]`: `to_dict` states s_0..s_{T-1}.
    pub ep_states: Vec<Vec<Value>>,
    /// `ep_actions[e][t]`: joint actions in reference form.
    pub ep_actions: Vec<Vec<Value>>,
    /// `ep_rewards[e][t]`: sparse reward sums.
    #[serde(serialize_with = "ser_nested")]
    pub ep_rewards: Vec<Vec<f64>>,
    /// `ep_dones[e][t]`.
    pub ep_dones: Vec<Vec<bool>>,
    /// `ep_returns[e]`: the episode's total sparse reward.
    #[serde(serialize_with = "ser_flat")]
    pub ep_returns: Vec<f64>,
    /// `ep_lengths[e]`: number of steps.
    pub ep_lengths: Vec<u64>,
    /// `mdp_params[e]`: layout name, terrain, start positions, orders and shaping (no recipe values).
    pub mdp_params: Vec<Value>,
    /// `env_params[e]`: `{start_state_fn, horizon, info_level, num_mdp}`.
    pub env_params: Vec<Value>,
}

fn ser_flat<S: Serializer>(xs: &[f64], s: S) -> Result<S::Ok, S::Error> {
    Value::Array(xs.iter().map(|x| number_to_json(*x)).collect()).serialize(s)
}

fn ser_nested<S: Serializer>(xs: &[Vec<f64>], s: S) -> Result<S::Ok, S::Error> {
    Value::Array(
        xs.iter()
            .map(|row| Value::Array(row.iter().map(|x| number_to_json(*x)).collect()))
            .collect(),
    )
    .serialize(s)
}

impl TrajectoryFile {
    /// Parses trajectory JSON text.
    pub fn from_json_str(text: &str) -> Result<TrajectoryFile, Error> {
        serde_json::from_str(text).map_err(|e| Error::Syntax {
            what: "trajectory JSON".into(),
            message: e.to_string(),
        })
    }

    /// The file as JSON (integral rewards written as integers, like the reference).
    pub fn to_json(&self) -> Value {
        serde_json::to_value(self).unwrap_or(Value::Null)
    }

    /// Number of episodes (the length of `ep_states`).
    pub fn num_episodes(&self) -> usize {
        self.ep_states.len()
    }
}

impl Kitchen {
    /// Decodes episode `e` of a trajectory file, checking every state and action against this kitchen
    /// and that the per-episode lists agree in length.
    pub fn episode_from_trajectory(
        &self,
        file: &TrajectoryFile,
        e: usize,
    ) -> Result<Episode, Error> {
        let states_v = file
            .ep_states
            .get(e)
            .ok_or_else(|| Error::invalid("ep_states", format!("no episode {e}")))?;
        let actions_v = file
            .ep_actions
            .get(e)
            .ok_or_else(|| Error::invalid("ep_actions", format!("no episode {e}")))?;
        let states = states_v
            .iter()
            .enumerate()
            .map(|(t, v)| {
                self.state_from_json(v)
                    .map_err(|err| err.within(&format!("ep_states[{e}][{t}]")))
            })
            .collect::<Result<Vec<_>, _>>()?;
        let actions = actions_v
            .iter()
            .enumerate()
            .map(|(t, v)| {
                joint_action_from_json(v, self.num_players())
                    .map_err(|err| err.within(&format!("ep_actions[{e}][{t}]")))
            })
            .collect::<Result<Vec<_>, _>>()?;
        let rewards = file.ep_rewards.get(e).cloned().unwrap_or_default();
        let dones = file.ep_dones.get(e).cloned().unwrap_or_default();
        for (key, len) in [
            ("ep_actions", actions.len()),
            ("ep_rewards", rewards.len()),
            ("ep_dones", dones.len()),
        ] {
            if len != states.len() {
                return Err(Error::invalid(
                    format!("{key}[{e}]"),
                    format!("{len} entries for {} states", states.len()),
                ));
            }
        }
        Ok(Episode {
            states,
            actions,
            rewards,
            dones,
        })
    }

    /// The reference's `mdp_params` for this layout (it has no recipe values or dynamics flag).
    pub fn mdp_params(&self) -> Value {
        let l = self.layout();
        let terrain: Vec<Vec<String>> = l
            .tiles
            .chunks(l.width.max(1))
            .map(|row| row.iter().map(|t: &Tile| t.to_char().to_string()).collect())
            .collect();
        let starts: Vec<Value> = l
            .start_positions
            .iter()
            .map(|p| json!([p.x, p.y]))
            .collect();
        let all = if l.all_orders.is_empty() {
            self.all_recipes().to_vec()
        } else {
            l.all_orders.clone()
        };
        let sh = &l.shaping;
        json!({
            "layout_name": l.name,
            "terrain": terrain,
            "start_player_positions": starts,
            "start_bonus_orders": l.bonus_orders.iter().map(|r| recipe_to_json(*r)).collect::<Vec<_>>(),
            "rew_shaping_params": {
                "PLACEMENT_IN_POT_REW": number_to_json(sh.placement_in_pot),
                "DISH_PICKUP_REWARD": number_to_json(sh.dish_pickup),
                "SOUP_PICKUP_REWARD": number_to_json(sh.soup_pickup),
                "DISH_DISP_DISTANCE_REW": number_to_json(sh.dish_disp_distance),
                "POT_DISTANCE_REW": number_to_json(sh.pot_distance),
                "SOUP_DISTANCE_REW": number_to_json(sh.soup_distance),
            },
            "start_all_orders": all.iter().map(|r| recipe_to_json(*r)).collect::<Vec<_>>(),
        })
    }

    /// Writes episodes in the reference's trajectory form (`horizon` goes into `env_params`).
    pub fn trajectory_from_episodes(&self, episodes: &[Episode], horizon: u64) -> TrajectoryFile {
        let mut f = TrajectoryFile {
            ep_states: Vec::new(),
            ep_actions: Vec::new(),
            ep_rewards: Vec::new(),
            ep_dones: Vec::new(),
            ep_returns: Vec::new(),
            ep_lengths: Vec::new(),
            mdp_params: Vec::new(),
            env_params: Vec::new(),
        };
        for ep in episodes {
            f.ep_states
                .push(ep.states.iter().map(|s| self.state_to_json(s)).collect());
            f.ep_actions
                .push(ep.actions.iter().map(|a| joint_action_to_json(a)).collect());
            f.ep_rewards.push(ep.rewards.clone());
            f.ep_dones.push(ep.dones.clone());
            f.ep_returns.push(ep.rewards.iter().sum());
            f.ep_lengths.push(ep.actions.len() as u64);
            f.mdp_params.push(self.mdp_params());
            f.env_params.push(json!({
                "start_state_fn": null, "horizon": horizon, "info_level": 0, "num_mdp": 1
            }));
        }
        f
    }
}

/// One row of the human-trials CSV: one step of one game.
#[derive(Clone, Debug, PartialEq)]
pub struct HumanStep {
    /// The CSV line the row starts on (the header is line 1), for error messages.
    pub row: u64,
    /// The `state` cell, parsed JSON in `to_dict` form.
    pub state: Value,
    /// The `joint_action` cell, parsed (single-quoted Python lists are accepted).
    pub joint_action: Value,
    /// Sparse reward of this step.
    pub reward: f64,
    /// Seconds left in the game.
    pub time_left: f64,
    /// Score so far.
    pub score: f64,
    /// Seconds since the game began.
    pub time_elapsed: f64,
    /// The demo server's game-loop counter.
    pub cur_gameloop: i64,
    /// Player ids (worker ids or agent names).
    pub player_ids: [String; 2],
    /// Whether each player was a human.
    pub player_is_human: [bool; 2],
}

/// One game of the human-trials CSV: all rows with one `trial_id`, in file order.
#[derive(Clone, Debug, PartialEq)]
pub struct HumanGame {
    /// The `trial_id` column.
    pub trial_id: String,
    /// The `layout_name` column.
    pub layout_name: String,
    /// The `layout` column as written (the grid, in Python list form).
    pub layout: String,
    /// The game's steps.
    pub steps: Vec<HumanStep>,
}

/// Parses the human-trials CSV (header row required; extra columns such as a pandas index are
/// ignored). `state`, `joint_action`, `reward`, `trial_id` and `layout_name` are required; the other
/// listed columns default to 0 / empty / false when absent. Games come out in order of first row.
pub fn human_trials_from_csv(text: &str) -> Result<Vec<HumanGame>, Error> {
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(true)
        .from_reader(text.as_bytes());
    let syntax = |e: csv::Error| Error::Syntax {
        what: "human-trials CSV".into(),
        message: e.to_string(),
    };
    let headers = reader.headers().map_err(syntax)?.clone();
    let col = |name: &str| headers.iter().position(|h| h == name);
    let need = |name: &str| {
        col(name).ok_or_else(|| Error::invalid("header", format!("missing column {name:?}")))
    };
    let (c_state, c_action) = (need("state")?, need("joint_action")?);
    need("reward")?;
    let (c_trial, c_name) = (need("trial_id")?, need("layout_name")?);
    let mut games: Vec<HumanGame> = Vec::new();
    for rec in reader.records() {
        let rec = rec.map_err(syntax)?;
        // The line the record starts on (the header is line 1).
        let row = rec.position().map_or(0, |p| p.line());
        let at = |column: &str, problem: String| {
            Error::invalid(format!("row {row}, column {column}"), problem)
        };
        let cell = |c: Option<usize>| c.and_then(|c| rec.get(c)).unwrap_or("");
        let number = |name: &str| -> Result<f64, Error> {
            let s = cell(col(name)).trim();
            if s.is_empty() && col(name).is_none() {
                return Ok(0.0);
            }
            s.parse::<f64>()
                .map_err(|_| at(name, format!("expected a number, got {s:?}")))
        };
        let boolean = |name: &str| -> Result<bool, Error> {
            match cell(col(name)).trim() {
                "True" | "true" | "1" | "1.0" => Ok(true),
                "False" | "false" | "0" | "0.0" | "" => Ok(false),
                s => Err(at(name, format!("expected True or False, got {s:?}"))),
            }
        };
        let state: Value = serde_json::from_str(cell(Some(c_state)))
            .map_err(|e| at("state", format!("invalid JSON: {e}")))?;
        let joint_action =
            parse_joint_action_cell(cell(Some(c_action))).map_err(|e| at("joint_action", e))?;
        let step = HumanStep {
            row,
            state,
            joint_action,
            reward: number("reward")?,
            time_left: number("time_left")?,
            score: number("score")?,
            time_elapsed: number("time_elapsed")?,
            cur_gameloop: number("cur_gameloop")? as i64,
            player_ids: [
                cell(col("player_0_id")).to_string(),
                cell(col("player_1_id")).to_string(),
            ],
            player_is_human: [boolean("player_0_is_human")?, boolean("player_1_is_human")?],
        };
        let trial = cell(Some(c_trial)).to_string();
        match games.iter_mut().find(|g| g.trial_id == trial) {
            Some(g) => g.steps.push(step),
            None => games.push(HumanGame {
                trial_id: trial,
                layout_name: cell(Some(c_name)).to_string(),
                layout: cell(col("layout")).to_string(),
                steps: vec![step],
            }),
        }
    }
    Ok(games)
}

/// A `joint_action` cell: JSON, or the demo's Python form with single quotes (`['INTERACT', [0, 1]]`).
fn parse_joint_action_cell(s: &str) -> Result<Value, String> {
    serde_json::from_str(s).or_else(|first| {
        serde_json::from_str(&s.replace('\'', "\"")).map_err(|_| format!("invalid JSON: {first}"))
    })
}

/// The name coach's layout files use for a layout named in the 2019 human data (`random3` is
/// `counter_circuit_o_1order`, `random0` is `forced_coordination`); other names are unchanged.
pub fn reference_layout_name(name_2019: &str) -> &str {
    match name_2019 {
        "random3" => "counter_circuit_o_1order",
        "random0" => "forced_coordination",
        other => other,
    }
}

impl Kitchen {
    /// Checks that a human game's `layout` cell (a Python list of grid rows) has this kitchen's
    /// terrain. Player start digits are read as floor: the 2019 grids put them elsewhere than
    /// today's layout files do (random3), and a recorded game starts from its first state anyway.
    pub fn check_human_layout(&self, game: &HumanGame) -> Result<(), Error> {
        let bad = |problem: String| Error::invalid("layout", problem);
        let rows: Vec<String> = crate::pyliteral::parse(&game.layout)
            .and_then(|v| v.to_json())
            .map_err(|e| bad(e.to_string()))
            .and_then(|v| {
                serde_json::from_value(v).map_err(|_| bad("expected a list of grid rows".into()))
            })?;
        let terrain = |row: &str| -> String {
            row.chars()
                .map(|c| if c.is_ascii_digit() { ' ' } else { c })
                .collect()
        };
        let ours: Vec<String> = self.layout().grid_string().lines().map(terrain).collect();
        let theirs: Vec<String> = rows.iter().map(|r| terrain(r)).collect();
        if ours != theirs {
            return Err(bad(format!(
                "trial {} was played on {:?}, not on layout {}'s terrain {:?}",
                game.trial_id,
                theirs,
                self.layout().name,
                ours
            )));
        }
        Ok(())
    }

    /// Decodes one human game: its states and joint actions against this kitchen, with its rewards.
    /// Errors name the CSV row and field (`row 14, column state.players[0].position: ...`).
    ///
    /// The real 2019 data has two quirks this absorbs: `timestep` is 0 in every row, so a state's
    /// timestep is taken as the first row's plus its row index; and `all_orders` lists all nine
    /// recipes (a forward-compatibility conversion), so a recorded `all_orders` that contains every
    /// one of this kitchen's orders is read as this kitchen's own. The recorded order of `objects`
    /// is kept as it is (it is not the order the engine produces, but no rule depends on it).
    pub fn episode_from_human_game(&self, game: &HumanGame) -> Result<Episode, Error> {
        let mut ep = Episode {
            states: Vec::with_capacity(game.steps.len()),
            actions: Vec::with_capacity(game.steps.len()),
            rewards: Vec::with_capacity(game.steps.len()),
            dones: Vec::with_capacity(game.steps.len()),
        };
        let own_orders = self.start_state().all_orders;
        let mut first_timestep = 0;
        for (t, st) in game.steps.iter().enumerate() {
            let here = format!("row {}, column ", st.row);
            let mut state = self
                .state_from_json(&st.state)
                .map_err(|e| e.within(&format!("{here}state")))?;
            if t == 0 {
                first_timestep = state.timestep;
            }
            state.timestep = first_timestep + t as u32;
            if state.all_orders != own_orders
                && own_orders.iter().all(|r| state.all_orders.contains(r))
                && state.bonus_orders.iter().all(|r| own_orders.contains(r))
            {
                state.all_orders.clone_from(&own_orders);
            }
            ep.states.push(state);
            ep.actions.push(
                joint_action_from_json(&st.joint_action, self.num_players())
                    .map_err(|e| e.within(&format!("{here}joint_action")))?,
            );
            ep.rewards.push(st.reward);
            ep.dones.push(t + 1 == game.steps.len());
        }
        Ok(ep)
    }
}
