"""Every oracle file in ../shared/reference/overcooked_ai/oracle replays through the Python API
exactly: states (to_dict), sparse and shaped rewards by agent, and events by agent."""

import json

from coach_kitchen import Kitchen


def strip_missing_timestep(ours, expected):
    # A few reference files predate `timestep`; reading them defaults it to 0.
    if "timestep" not in expected:
        ours = dict(ours)
        ours.pop("timestep", None)
    return ours


def replay_episode(path, layouts):
    d = json.loads(path.read_text())
    k = Kitchen(str(layouts / f"{d['layout']}.layout"), old_dynamics=d["old_dynamics"])
    states = d["states"]
    assert k.state == states[0], f"{path.name}: start state"
    k.state = states[0]
    for t, joint in enumerate(d["actions"]):
        state, sparse, shaped, events = k.step(joint)
        assert state == states[t + 1], f"{path.name} step {t}: state"
        assert sparse == d["sparse_r_by_agent"][t], f"{path.name} step {t}: sparse"
        assert shaped == d["shaped_r_by_agent"][t], f"{path.name} step {t}: shaped"
        ours = {(name, i) for i, names in enumerate(events) for name in names}
        expected = {(name, i) for name, i in d["events"][t]}
        assert ours == expected, f"{path.name} step {t}: events"
    return len(d["actions"])


def replay_trajectory(path, layouts):
    d = json.loads(path.read_text())
    k = Kitchen(str(layouts / "mdp_test.layout"))
    states, actions, rewards = d["ep_states"][0], d["ep_actions"][0], d["ep_rewards"][0]
    assert strip_missing_timestep(k.state, states[0]) == states[0]
    k.state = states[0]
    total = 0
    for t, joint in enumerate(actions):
        state, sparse, _, _ = k.step(joint)
        total += sum(sparse)
        if t + 1 < len(states):
            assert strip_missing_timestep(state, states[t + 1]) == states[t + 1], f"step {t}"
        assert sum(sparse) == rewards[t], f"{path.name} step {t}: reward"
    assert total == d["ep_returns"][0]
    return len(actions)


def test_every_oracle_file_replays_exactly(oracle_dir, reference_layouts):
    files = sorted(oracle_dir.glob("*.json"))
    steps = 0
    handled = []
    for f in files:
        if "__new__" in f.name or "__old__" in f.name:
            steps += replay_episode(f, reference_layouts)
        elif f.name.endswith(".trajectory.json"):
            steps += replay_trajectory(f, reference_layouts)
        else:
            continue
        handled.append(f.name)
    singles = {f.name for f in files} - set(handled)
    assert singles == {
        "mdp_test__start_state.json",
        "mdp_test__first_step.json",
        "mdp_test__serialized_state.json",
    }, f"an oracle file is neither an episode nor a trajectory: {sorted(singles)}"
    assert steps >= 9000, steps


def test_single_state_files(oracle_dir, reference_layouts):
    k = Kitchen(str(reference_layouts / "mdp_test.layout"))
    start = json.loads((oracle_dir / "mdp_test__start_state.json").read_text())
    assert strip_missing_timestep(k.state, start) == start
    first = json.loads((oracle_dir / "mdp_test__first_step.json").read_text())
    state, sparse, _, _ = k.step([(0, -1), (1, 0)])
    assert strip_missing_timestep(state, first["state"]) == first["state"]
    assert sum(sparse) == first["reward"]
    ser = json.loads((oracle_dir / "mdp_test__serialized_state.json").read_text())
    k.state = ser
    assert strip_missing_timestep(k.state, ser) == ser
