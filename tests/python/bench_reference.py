"""Steps per second of the Python reference kitchen, for same-run ratios against `coach bench kitchen`.

Usage: python bench_reference.py LAYOUT STEPS SEED
Steps the reference's OvercookedGridworld with seeded uniform random joint actions over all six actions,
resetting to the start state every 400 steps (as `coach bench kitchen` does), and prints one JSON line.
Needs `overcooked-ai==1.1.0` (with numpy<2 and scipy).
"""
import json
import random
import sys
import time

from overcooked_ai_py.mdp.actions import Action
from overcooked_ai_py.mdp.overcooked_mdp import OvercookedGridworld


def main():
    layout, steps, seed = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
    mdp = OvercookedGridworld.from_layout_name(layout)
    rng = random.Random(seed)
    start = mdp.get_standard_start_state()
    state = start
    n = len(state.players)
    t0 = time.perf_counter()
    for t in range(steps):
        if t % 400 == 0:
            state = start
        joint = tuple(Action.ALL_ACTIONS[rng.randrange(6)] for _ in range(n))
        state, _ = mdp.get_state_transition(state, joint)
    seconds = time.perf_counter() - t0
    print(json.dumps({"layout": layout, "steps": steps, "seconds": seconds, "steps_per_sec": steps / seconds}))


if __name__ == "__main__":
    main()
