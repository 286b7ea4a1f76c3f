//! The human-trials CSV of `human_aware_rl` (kitchen-rules.md 3.3): one row per step, games grouped
//! by `trial_id`, `state` the `to_dict` JSON, `joint_action` JSON or a Python literal, `layout` a
//! Python list of grid rows. [`read`] parses it as the real 2019 files are, quirks included
//! ([`episode_from_human_game`]; `tests/it/human_trials.rs`); [`write`] writes coach's games in the same
//! schema, so the field's tools and `coach train-bc` read them.

use serde_json::Value;

use kitchen::{joint_action_from_json, Error, Kitchen};

use crate::Episode;

pub mod read;
pub mod write;

pub use read::human_trials_from_csv;
pub use write::{human_trials_to_csv, joint_action_value, layout_cell, COLUMNS};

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

/// The name coach's layout files use for a layout named in the 2019 human data (`random3` is
/// `counter_circuit_o_1order`, `random0` is `forced_coordination`); other names are unchanged.
pub fn reference_layout_name(name_2019: &str) -> &str {
    match name_2019 {
        "random3" => "counter_circuit_o_1order",
        "random0" => "forced_coordination",
        other => other,
    }
}

/// Checks that a human game's `layout` cell (a Python list of grid rows) has `kitchen`'s
/// terrain. Player start digits are read as floor: the 2019 grids put them elsewhere than
/// today's layout files do (random3), and a recorded game starts from its first state anyway.
pub fn check_human_layout(kitchen: &Kitchen, game: &HumanGame) -> Result<(), Error> {
    let bad = |problem: String| Error::invalid("layout", problem);
    let rows: Vec<String> = kitchen::pyliteral::parse(&game.layout)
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
    let ours: Vec<String> = kitchen
        .layout()
        .grid_string()
        .lines()
        .map(terrain)
        .collect();
    let theirs: Vec<String> = rows.iter().map(|r| terrain(r)).collect();
    if ours != theirs {
        return Err(bad(format!(
            "trial {} was played on {:?}, not on layout {}'s terrain {:?}",
            game.trial_id,
            theirs,
            kitchen.layout().name,
            ours
        )));
    }
    Ok(())
}

/// Decodes one human game: its states and joint actions against `kitchen`, with its rewards.
/// Errors name the CSV row and field (`row 14, column state.players[0].position: ...`).
///
/// The real 2019 data has two quirks this absorbs: `timestep` is 0 in every row, so a state's
/// timestep is taken as the first row's plus its row index; and `all_orders` lists all nine
/// recipes (a forward-compatibility conversion), so a recorded `all_orders` that contains every
/// one of the kitchen's orders is read as the kitchen's own. The recorded order of `objects`
/// is kept as it is (it is not the order the engine produces, but no rule depends on it).
pub fn episode_from_human_game(kitchen: &Kitchen, game: &HumanGame) -> Result<Episode, Error> {
    let mut ep = Episode {
        states: Vec::with_capacity(game.steps.len()),
        actions: Vec::with_capacity(game.steps.len()),
        rewards: Vec::with_capacity(game.steps.len()),
        dones: Vec::with_capacity(game.steps.len()),
    };
    let own_orders = kitchen.start_state().all_orders;
    let mut first_timestep = 0;
    for (t, st) in game.steps.iter().enumerate() {
        let here = format!("row {}, column ", st.row);
        let mut state = kitchen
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
            joint_action_from_json(&st.joint_action, kitchen.num_players())
                .map_err(|e| e.within(&format!("{here}joint_action")))?,
        );
        ep.rewards.push(st.reward);
        ep.dones.push(t + 1 == game.steps.len());
    }
    Ok(ep)
}
