#!/usr/bin/env python3
"""The Python reference's observation encodings (overcooked-ai 1.1.0) of given states, for coach's tests.

For each state it calls the reference's own `OvercookedGridworld.lossless_state_encoding(state,
horizon)` and `OvercookedGridworld.featurize_state(state, mlam, num_pots)`, where the MDP is
`OvercookedGridworld.from_layout_name(layout, old_dynamics=...)` and states are read with
`OvercookedState.from_dict`. `featurize_state` only reads `mlam.motion_planner`, and the reference's
MediumLevelActionManager builds that planner as `MotionPlanner(mdp, counter_goals=params["counter_goals"])`
(via JointMotionPlanner); with NO_COUNTERS_PARAMS that is built here directly, once per layout, instead
of the whole manager (whose joint planner takes minutes on larger layouts and is never read).

Usage:
  encode_reference.py batch REQUEST.json OUT.bin
      REQUEST: {"groups": [{"layout": NAME, "old_dynamics": BOOL,
                            "items": [{"state": TO_DICT, "horizon": H, "num_pots": N}, ...]}, ...]}
      OUT.bin: for every item in order, the lossless encoding of both players as int16 little-endian in
      numpy's C order [player][x][y][channel], then the featurized encoding of both players as int16
      [player][feature]. Prints {"states": N} on stdout.
  encode_reference.py json --layout NAME [--old-dynamics] --states FILE --kind lossless|featurized
                           [--horizon H] [--num-pots N]
      Prints {"kind", "shape", "encodings": [[p0, p1], ...]} with numpy's .tolist() of each array,
      the same document `coach encode` writes.
  encode_reference.py bench --layout NAME [--old-dynamics] --states FILE --kind K [--horizon H]
                            [--num-pots N] [--seconds S]
      Encodes the states repeatedly for about S seconds (default 2) and prints
      {"kind", "states_encoded", "seconds"}.
"""

import argparse
import json
import struct
import sys
import time
import warnings

warnings.filterwarnings("ignore")

import numpy as np  # noqa: E402
from overcooked_ai_py.mdp.overcooked_mdp import OvercookedGridworld, OvercookedState  # noqa: E402
from overcooked_ai_py.planning.planners import NO_COUNTERS_PARAMS, MotionPlanner  # noqa: E402


class PlannerOnly:
    """What featurize_state reads of a MediumLevelActionManager built with NO_COUNTERS_PARAMS."""

    def __init__(self, mdp):
        self.motion_planner = MotionPlanner(mdp, counter_goals=NO_COUNTERS_PARAMS["counter_goals"])


def build(layout, old_dynamics):
    # Building the MDP also (re)configures the process-wide Recipe class for this layout.
    mdp = OvercookedGridworld.from_layout_name(layout, old_dynamics=old_dynamics)
    return mdp, PlannerOnly(mdp)


def encode(mdp, mlam, state, kind, horizon, num_pots):
    if kind == "lossless":
        return mdp.lossless_state_encoding(state, horizon=horizon)
    return mdp.featurize_state(state, mlam, num_pots=num_pots)


def as_int16(arrays):
    out = np.stack([np.asarray(a) for a in arrays])
    ints = out.astype(np.int64)
    if not np.array_equal(ints, out) or ints.min() < -32768 or ints.max() > 32767:
        raise SystemExit("an encoding holds a value that is not a 16-bit integer")
    return ints.astype("<i2").tobytes()


def batch(request_path, out_path):
    with open(request_path) as f:
        request = json.load(f)
    n = 0
    with open(out_path, "wb") as out:
        for group in request["groups"]:
            mdp, mlam = build(group["layout"], group["old_dynamics"])
            for item in group["items"]:
                state = OvercookedState.from_dict(item["state"])
                out.write(as_int16(mdp.lossless_state_encoding(state, horizon=item["horizon"])))
                out.write(as_int16(mdp.featurize_state(state, mlam, num_pots=item["num_pots"])))
                n += 1
    print(json.dumps({"states": n}))


def load_states(path):
    with open(path) as f:
        return [OvercookedState.from_dict(d) for d in json.load(f)]


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("mode", choices=["batch", "json", "bench"])
    parser.add_argument("paths", nargs="*")
    parser.add_argument("--layout")
    parser.add_argument("--old-dynamics", action="store_true")
    parser.add_argument("--states")
    parser.add_argument("--kind", choices=["lossless", "featurized"])
    parser.add_argument("--horizon", type=int, default=400)
    parser.add_argument("--num-pots", type=int, default=2)
    parser.add_argument("--seconds", type=float, default=2.0)
    args = parser.parse_args()
    if args.mode == "batch":
        batch(*args.paths)
        return
    mdp, mlam = build(args.layout, args.old_dynamics)
    states = load_states(args.states)
    if args.mode == "json":
        encodings = [[a.tolist() for a in encode(mdp, mlam, s, args.kind, args.horizon, args.num_pots)]
                     for s in states]
        if args.kind == "lossless":
            shape = [int(x) for x in mdp.get_lossless_state_encoding_shape()]
        else:
            shape = [int(x) for x in mdp.get_featurize_state_shape(args.num_pots)]
        json.dump({"kind": args.kind, "shape": shape, "encodings": encodings}, sys.stdout)
        return
    # bench
    encode(mdp, mlam, states[0], args.kind, args.horizon, args.num_pots)  # warm up
    done = 0
    start = time.perf_counter()
    while True:
        for s in states:
            encode(mdp, mlam, s, args.kind, args.horizon, args.num_pots)
        done += len(states)
        elapsed = time.perf_counter() - start
        if elapsed >= args.seconds:
            break
    print(json.dumps({"kind": args.kind, "states_encoded": done, "seconds": elapsed}))


if __name__ == "__main__":
    main()
