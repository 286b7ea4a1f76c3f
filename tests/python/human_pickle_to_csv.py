"""Convert the 2019 human-human data that ships in the overcooked-ai wheel (pickled pandas DataFrames,
`overcooked_ai_py/data/human_data/clean_{train,test}_trials.pickle`) into the human-trials CSV that
`coach train-bc` reads (the column set of `../shared/reference/human/dummy_2019_hh_trials.csv`).

The pickles use an older state format than the CSV (see ../shared/reference/human/README.md): a state
is a Python literal with objects keyed by "x,y", a player without `held_object` when empty hands, an
`order_list` instead of `all_orders`/`bonus_orders`, and no `timestep`. This script rewrites each state
into the current `to_dict` form (objects as a list; soups keep their legacy `state: [ingredient, n,
cook_tick]`, which coach's state reader understands as the reference's `from_dict` does); everything
else (`joint_action`, `layout`) is written as found. Only `is_leader` rows are kept (each game was
recorded once per player; the clean data already has only the leader's), and both players are human.

A game (`trial_id`) is a run of consecutive rows with the same (workerid_num, run, round_num,
layout_name), in file order.

Usage: python human_pickle_to_csv.py [--layout NAME] PICKLE OUT.csv
Needs pandas (`pip install "pandas==2.2.3"` next to numpy 1.26).
"""

import argparse
import ast
import csv
import json
import sys

import pandas as pd

COLUMNS = [
    "state", "joint_action", "reward", "time_left", "score", "time_elapsed", "cur_gameloop",
    "layout", "layout_name", "trial_id", "player_0_id", "player_1_id", "player_0_is_human",
    "player_1_is_human",
]

THREE_ONIONS = {"ingredients": ["onion", "onion", "onion"]}


def convert_object(obj):
    """One object dict of the old format as a `to_dict` object (soups keep their legacy `state`)."""
    out = {"name": obj["name"], "position": list(obj["position"])}
    if obj["name"] == "soup":
        out["state"] = list(obj["state"])
    return out


def convert_state(text, timestep):
    """An old-format state literal as `to_dict` JSON text."""
    old = ast.literal_eval(text)
    players = []
    for p in old["players"]:
        held = p.get("held_object")
        players.append({
            "position": list(p["position"]),
            "orientation": list(p["orientation"]),
            "held_object": convert_object(held) if held else None,
        })
    objects = old.get("objects", {})
    if isinstance(objects, dict):
        objects = list(objects.values())
    orders = old.get("order_list") or []
    if any(o not in ("onion", "any") for o in orders):
        raise ValueError(f"unexpected order_list {orders!r}")
    return json.dumps({
        "players": players,
        "objects": [convert_object(o) for o in objects],
        "bonus_orders": [],
        "all_orders": [THREE_ONIONS],
        "timestep": timestep,
    })


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("pickle")
    ap.add_argument("out")
    ap.add_argument("--layout", help="only this 2019 layout name (e.g. cramped_room, random3)")
    args = ap.parse_args()
    df = pd.read_pickle(args.pickle)
    if "is_leader" in df.columns:
        df = df[df["is_leader"].astype(bool)]
    if args.layout:
        df = df[df["layout_name"] == args.layout]
    key = None
    trial = -1
    t = 0
    games = 0
    with open(args.out, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(COLUMNS)
        for row in df.itertuples(index=False):
            k = (row.workerid_num, row.run, row.round_num, row.layout_name)
            if k != key:
                key, trial, t = k, trial + 1, 0
                games += 1
            w.writerow([
                convert_state(row.state, t), row.joint_action, row.reward, row.time_left,
                row.score, row.time_elapsed, row.cur_gameloop, row.layout, row.layout_name,
                trial, f"{row.workerid_num}-a", f"{row.workerid_num}-b", True, True,
            ])
            t += 1
    print(f"{args.out}: {games} games, {len(df)} rows", file=sys.stderr)


if __name__ == "__main__":
    main()
