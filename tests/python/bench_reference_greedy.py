"""Steps per second of the Python reference's greedy pair, for same-run ratios against `coach bench bots`.

Usage: python bench_reference_greedy.py LAYOUT STEPS
Plays two of the reference's `GreedyHumanModel` (its defaults: `auto_unstuck`, no Boltzmann choices) on
a `MediumLevelActionManager` built with `NO_COUNTERS_PARAMS`, stepping the reference's
`OvercookedGridworld.get_state_transition` from the start state and resetting both agents and the state
every 400 steps, as `coach bench bots --agents greedy:backoff=false,greedy:backoff=false` plays (the
reference has no back-off). The planner is built before the clock starts. Prints one JSON line.
Needs `overcooked-ai==1.1.0` (with numpy<2 and scipy).
"""
import json
import sys
import time
import warnings


def main():
    warnings.filterwarnings("ignore")
    from overcooked_ai_py.agents.agent import GreedyHumanModel
    from overcooked_ai_py.mdp.overcooked_mdp import OvercookedGridworld
    from overcooked_ai_py.planning.planners import NO_COUNTERS_PARAMS, MediumLevelActionManager

    layout, steps = sys.argv[1], int(sys.argv[2])
    mdp = OvercookedGridworld.from_layout_name(layout)
    mlam = MediumLevelActionManager(mdp, NO_COUNTERS_PARAMS)
    agents = [GreedyHumanModel(mlam), GreedyHumanModel(mlam)]
    start = mdp.get_standard_start_state()
    state = start
    sparse = 0
    t0 = time.perf_counter()
    for t in range(steps):
        if t % 400 == 0:
            state = start
            for i, a in enumerate(agents):
                a.reset()  # forgets the agent index too
                a.set_agent_index(i)
                a.set_mdp(mdp)
        joint = tuple(a.action(state)[0] for a in agents)
        state, info = mdp.get_state_transition(state, joint)
        sparse += sum(info["sparse_reward_by_agent"])
    seconds = time.perf_counter() - t0
    print(json.dumps({"layout": layout, "agents": "reference greedy,greedy", "steps": steps,
                      "seconds": seconds, "steps_per_sec": steps / seconds,
                      "mean_score_per_400": sparse * 400 / steps}))


if __name__ == "__main__":
    main()
