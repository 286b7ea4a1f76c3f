//! The reference's trajectory JSON (`AgentEvaluator.save_traj_as_json`, kitchen-rules.md 3.2): one
//! list per key, one entry per episode; states are s_0..s_{T-1} (the final state is not stored).
//!
//! Reading is two-stage: text to raw data ([`TrajectoryFile`]) with JSON values left as they are, then
//! raw data to a typed [`Episode`] against a [`Kitchen`] ([`episode_from_trajectory`]), which
//! validates every state and action and names the failing one (`ep_states[0][12].players[1].position: ...`).

use serde::{Deserialize, Serialize, Serializer};
use serde_json::{json, Value};

use kitchen::json::recipe_to_json;
use kitchen::{joint_action_from_json, joint_action_to_json, number_to_json};
use kitchen::{Action, Error, Kitchen, State, Tile};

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

/// Decodes episode `e` of a trajectory file, checking every state and action against `kitchen`
/// and that the per-episode lists agree in length.
pub fn episode_from_trajectory(
    kitchen: &Kitchen,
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
            kitchen
                .state_from_json(v)
                .map_err(|err| err.within(&format!("ep_states[{e}][{t}]")))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let actions = actions_v
        .iter()
        .enumerate()
        .map(|(t, v)| {
            joint_action_from_json(v, kitchen.num_players())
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
pub fn mdp_params(kitchen: &Kitchen) -> Value {
    let l = kitchen.layout();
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
        kitchen.all_recipes().to_vec()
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
pub fn trajectory_from_episodes(
    kitchen: &Kitchen,
    episodes: &[Episode],
    horizon: u64,
) -> TrajectoryFile {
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
            .push(ep.states.iter().map(|s| kitchen.state_to_json(s)).collect());
        f.ep_actions
            .push(ep.actions.iter().map(|a| joint_action_to_json(a)).collect());
        f.ep_rewards.push(ep.rewards.clone());
        f.ep_dones.push(ep.dones.clone());
        f.ep_returns.push(ep.rewards.iter().sum());
        f.ep_lengths.push(ep.actions.len() as u64);
        f.mdp_params.push(mdp_params(kitchen));
        f.env_params.push(json!({
            "start_state_fn": null, "horizon": horizon, "info_level": 0, "num_mdp": 1
        }));
    }
    f
}
