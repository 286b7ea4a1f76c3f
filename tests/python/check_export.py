#!/usr/bin/env python3
"""Check a `coach export --to overcooked-ai` file against the Python reference (overcooked-ai 1.1.0).

Loads the file with the reference's own loader (AgentEvaluator.load_traj_from_json), rebuilds each
episode's MDP from its layout name (OvercookedGridworld.from_layout_name), and steps every joint
action from the first state, comparing each next state's to_dict() with the next ep_state as stored
in the file, and each step's sparse reward with ep_rewards. Also checks ep_returns, ep_lengths,
ep_dones and that mdp_params match the reference's own for that layout.

Usage: check_export.py TRAJECTORY.json
Exit status 0 when everything matches; 1 with the first mismatch on stderr otherwise.
"""

import json
import sys
import warnings

warnings.filterwarnings("ignore")

from overcooked_ai_py.agents.benchmarking import AgentEvaluator  # noqa: E402
from overcooked_ai_py.mdp.overcooked_mdp import OvercookedGridworld  # noqa: E402


def plain(x):
    """JSON round trip: tuples become lists, as in the file."""
    return json.loads(json.dumps(x))


def orders(os_):
    """Orders as sorted ingredient lists, in a canonical order (the reference keeps file order)."""
    return sorted(sorted(o["ingredients"]) for o in os_)


def fail(msg):
    print("MISMATCH: " + msg, file=sys.stderr)
    sys.exit(1)


def check_mdp_params(e, got, mdp):
    want = plain(mdp.mdp_params)
    for key in ("layout_name", "terrain", "start_player_positions", "rew_shaping_params"):
        if got[key] != want[key]:
            fail(f"episode {e}: mdp_params.{key}: file has {got[key]}, reference has {want[key]}")
    for key in ("start_bonus_orders", "start_all_orders"):
        if orders(got[key]) != orders(want[key]):
            fail(f"episode {e}: mdp_params.{key}: file has {got[key]}, reference has {want[key]}")


def main(path):
    with open(path) as f:
        raw = json.load(f)
    # The reference's loader builds Recipe objects, which need the process-wide Recipe class to be
    # configured, and only building an MDP does that: so build the MDPs first (the reference's own
    # tests do the same). One MDP per episode; they share the Recipe configuration, so all episodes
    # must use layouts with the same recipe settings (true for exports of one layout).
    mdps = [OvercookedGridworld.from_layout_name(p["layout_name"]) for p in raw["mdp_params"]]
    traj = AgentEvaluator.load_traj_from_json(path)
    steps = 0
    for e, states in enumerate(traj["ep_states"]):
        params = raw["mdp_params"][e]
        mdp = mdps[e]
        check_mdp_params(e, params, mdp)
        actions = traj["ep_actions"][e]
        rewards = traj["ep_rewards"][e]
        dones = traj["ep_dones"][e]
        n = len(actions)
        if not (len(states) == len(rewards) == len(dones) == n == traj["ep_lengths"][e]):
            fail(f"episode {e}: lengths differ: {len(states)} states, {n} actions, "
                 f"{len(rewards)} rewards, {len(dones)} dones, ep_lengths {traj['ep_lengths'][e]}")
        if sum(rewards) != traj["ep_returns"][e]:
            fail(f"episode {e}: ep_returns {traj['ep_returns'][e]} but rewards sum to {sum(rewards)}")
        if dones != [False] * (n - 1) + [True]:
            fail(f"episode {e}: ep_dones must be False except the last step")
        state = states[0]
        if plain(state.to_dict()) != raw["ep_states"][e][0]:
            fail(f"episode {e}: s_0 does not survive the reference's from_dict/to_dict")
        for t, joint in enumerate(actions):
            state, info = mdp.get_state_transition(state, joint)
            r = sum(info["sparse_reward_by_agent"])
            if r != rewards[t]:
                fail(f"episode {e} step {t}: reward: file has {rewards[t]}, reference gives {r}")
            if t + 1 < n:
                want = raw["ep_states"][e][t + 1]
                got = plain(state.to_dict())
                if got != want:
                    fail(f"episode {e} step {t}: next state: file has {json.dumps(want)}, "
                         f"reference gives {json.dumps(got)}")
            steps += 1
    print(f"ok: {path}: {len(traj['ep_states'])} episode(s), {steps} steps replay in the reference "
          f"with no mismatch")


if __name__ == "__main__":
    if len(sys.argv) != 2:
        print(__doc__, file=sys.stderr)
        sys.exit(2)
    main(sys.argv[1])
