#!/usr/bin/env python3
"""Check a `coach export --to human-trials-csv` file with the reference's own readers.

The overcooked-ai 1.1.0 wheel does not ship human_aware_rl (its `process_dataframes` and
`data_processing_utils`), so this reads the file the way those modules do, with the wheel's classes:
`pandas.read_csv` into a DataFrame, games grouped by `trial_id`, each `state` cell through
`json.loads` and `OvercookedState.from_dict`, each `joint_action` cell through `json.loads` (else a
Python literal, as the demo wrote 'INTERACT') to actions in `Action.ALL_ACTIONS`, and human_aware_rl's
consistency rule that a trial's rewards sum to its final score. Then it rebuilds each trial's MDP
from `layout_name` (`OvercookedGridworld.from_layout_name`), checks the `layout` grid against its
terrain, and steps every joint action from the trial's first state, comparing each next state with
the next row's and each sparse reward with `reward`.

Usage: check_human_trials.py FILE.csv
Exit status 0 when everything matches; 1 with the first mismatch on stderr otherwise.
"""

import ast
import json
import sys
import warnings

warnings.filterwarnings("ignore")

import pandas as pd  # noqa: E402
from overcooked_ai_py.mdp.actions import Action  # noqa: E402
from overcooked_ai_py.mdp.overcooked_mdp import OvercookedGridworld, OvercookedState  # noqa: E402

COLUMNS = ["state", "joint_action", "reward", "time_left", "score", "time_elapsed", "cur_gameloop",
           "layout", "layout_name", "trial_id", "player_0_id", "player_1_id", "player_0_is_human",
           "player_1_is_human"]


def fail(msg):
    print("MISMATCH: " + msg, file=sys.stderr)
    sys.exit(1)


def action(a):
    a = tuple(a) if isinstance(a, list) else a.lower() if isinstance(a, str) else a
    if a not in Action.ALL_ACTIONS:
        fail(f"{a!r} is not a reference action")
    return a


def joint_action(cell):
    try:
        v = json.loads(cell)
    except json.JSONDecodeError:
        v = ast.literal_eval(cell)
    return tuple(action(a) for a in v)


def plain(x):
    return json.loads(json.dumps(x))


def main(path):
    df = pd.read_csv(path)
    if list(df.columns) != COLUMNS:
        fail(f"columns {list(df.columns)}, expected {COLUMNS}")
    for col in ("player_0_is_human", "player_1_is_human"):
        if df[col].dtype != bool:
            fail(f"{col} reads as {df[col].dtype}, not bool")
    trials = 0
    for trial_id, g in df.groupby("trial_id", sort=False):
        first = g.iloc[0]
        where = f"trial {trial_id}"
        for col in ("layout_name", "layout", "player_0_id", "player_1_id", "player_0_is_human",
                    "player_1_is_human"):
            if g[col].nunique() != 1:
                fail(f"{where}: {col} changes within the trial")
        if list(g["cur_gameloop"]) != list(range(len(g))):
            fail(f"{where}: cur_gameloop is not 0..{len(g) - 1}")
        if sum(g["reward"]) != g["score"].max() or list(g["score"]) != list(g["reward"].cumsum()):
            fail(f"{where}: rewards do not add up to the score")
        mdp = OvercookedGridworld.from_layout_name(first["layout_name"])
        grid = [row.translate(str.maketrans("123456789", " " * 9))
                for row in ast.literal_eval(first["layout"])]
        if grid != ["".join(r) for r in mdp.terrain_mtx]:
            fail(f"{where}: layout {grid} is not {first['layout_name']}'s terrain")
        states = [OvercookedState.from_dict(json.loads(s)) for s in g["state"]]
        actions = [joint_action(a) for a in g["joint_action"]]
        rewards = list(g["reward"])
        state = states[0]
        for t, joint in enumerate(actions):
            if plain(state.to_dict()) != plain(states[t].to_dict()):
                fail(f"{where} step {t}: state: file has {json.dumps(plain(states[t].to_dict()))}, "
                     f"reference gives {json.dumps(plain(state.to_dict()))}")
            state, info = mdp.get_state_transition(state, joint)
            r = sum(info["sparse_reward_by_agent"])
            if r != rewards[t]:
                fail(f"{where} step {t}: reward: file has {rewards[t]}, reference gives {r}")
        trials += 1
    print(f"ok: {path}: {trials} trial(s), {len(df)} rows load into a DataFrame and replay in the "
          f"reference with no mismatch")


if __name__ == "__main__":
    if len(sys.argv) != 2:
        print(__doc__, file=sys.stderr)
        sys.exit(2)
    main(sys.argv[1])
