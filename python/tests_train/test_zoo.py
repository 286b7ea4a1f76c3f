"""The zoo's PPO training script (models/train/train_ppo.py) still runs: a tiny budget of self-play
and of PPO_BC (the shipped cramped_room BC model as the native partner, old dynamics), each
exported model loaded by `coach play`, and the run seeded (the same arguments write the same
bytes)."""

import hashlib
import importlib.util
import json
import os
import pathlib

from conftest import need_module

ROOT = pathlib.Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "models/train/train_ppo.py"
BC = ROOT / "models/bc_cramped_room_human2019.onnx"


def load_script():
    spec = importlib.util.spec_from_file_location("train_ppo", SCRIPT)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def train(mod, where, partner):
    """One tiny run in directory ``where`` (relative paths, so the recorded command is the same);
    returns the learning-curve lines and the model's bytes."""
    where.mkdir()
    here = os.getcwd()
    os.chdir(where)
    try:
        mod.main(["--layout", "cramped_room", "--old-dynamics", "--partner", partner,
                  "--steps", "1600", "--games", "4", "--horizon", "100", "--every", "800",
                  "--eval-games", "4", "--seed", "3", "--curve", "curve.jsonl",
                  "--out", "m.onnx"])
    finally:
        os.chdir(here)
    lines = [json.loads(x) for x in (where / "curve.jsonl").read_text().splitlines()]
    return lines, (where / "m.onnx").read_bytes()


def test_train_ppo_script_runs_seeded_and_its_models_play(tmp_path, coach_play):
    need_module("torch")
    need_module("stable_baselines3")
    mod = load_script()
    for name, partner in [("sp", "self"), ("bc", f"onnx:{BC}")]:
        lines, model = train(mod, tmp_path / name, partner)
        head, done = lines[0], lines[-1]
        assert head["partner"] == partner and head["dynamics"] == "old"
        assert done["done"] and done["agent_steps"] >= 1600
        assert done["out_sha256"] == hashlib.sha256(model).hexdigest()
        curve = [x for x in lines[1:-1] if x["agent_steps"] > 0]
        assert curve and all("team_score_mean" in x for x in curve), "the curve has points"
        if partner != "self":
            assert head["partner_sha256"] == hashlib.sha256(BC.read_bytes()).hexdigest()
        assert '"onnx:' in coach_play(tmp_path / name / "m.onnx")
        print(f"train_ppo.py {name}: {done['agent_steps']} agent-steps in "
              f"{done['wall_seconds']} s ({done['agent_steps_per_s']}/s)")
    _, model_again = train(mod, tmp_path / "sp-again", "self")
    first = (tmp_path / "sp" / "m.onnx").read_bytes()
    assert model_again == first, "same seed and arguments, same model bytes"


def test_cook_shaping_curriculum_and_init_policy_run_seeded(tmp_path, coach_play):
    """teaching_kitchen's options (new dynamics): the cook-start reward, random-object starts for a
    fraction of the games, both recorded in the curve's head, the run seeded, its model playable; and
    ``--init-policy`` puts an exported actor's weights into a fresh policy (actor and value trunk)."""
    need_module("torch")
    need_module("stable_baselines3")
    mod = load_script()

    def run(name, extra):
        where = tmp_path / name
        where.mkdir()
        here = os.getcwd()
        os.chdir(where)  # relative paths, so the recorded command is the same
        try:
            mod.main(["--layout", "teaching_kitchen", "--partner", "self", "--steps", "1600",
                      "--games", "4", "--horizon", "100", "--eval-games", "4", "--seed", "3",
                      "--cook-shaped", "5", "--start", "random_objects:0.8", "--start-fraction",
                      "0.5", "--curve", "curve.jsonl", "--out", "m.onnx"] + extra)
        finally:
            os.chdir(here)
        lines = [json.loads(x) for x in (where / "curve.jsonl").read_text().splitlines()]
        return lines, (where / "m.onnx").read_bytes()

    lines, first = run("a", [])
    head = lines[0]
    assert head["dynamics"] == "new" and head["cook_shaped"] == 5.0
    assert head["start"] == "random_objects:0.8" and head["start_fraction"] == 0.5
    assert run("b", [])[1] == first, "same seed and arguments, same model bytes"
    assert '"onnx:' in coach_play(tmp_path / "a" / "m.onnx", layout="teaching_kitchen")
    # --init-policy loads the exported actor's weights (and the actor trunk into the value trunk).
    import onnx
    from onnx import numpy_helper
    from stable_baselines3 import PPO

    env = mod.make_env("teaching_kitchen", "self", 2, None, 100, 0.0)
    model = PPO("MlpPolicy", env, seed=9, device="cpu", **mod.HYPER)
    mod.init_policy(model, str(tmp_path / "a" / "m.onnx"))
    sd = model.policy.state_dict()
    inits = onnx.load(str(tmp_path / "a" / "m.onnx")).graph.initializer
    for i in inits:
        key = i.name[len("policy."):]
        w = numpy_helper.to_array(i)
        assert (sd[key].numpy() == w).all(), key
        if "policy_net" in key:
            assert (sd[key.replace("policy_net", "value_net")].numpy() == w).all(), key
    assert {i.name for i in inits} >= {"policy.action_net.weight", "policy.action_net.bias"}


def test_partner_mix_gives_the_helper_a_falling_share_of_the_games_then_none(tmp_path):
    """``--mix greedy:SHARE --mix-until U``: the helper partners SHARE of each seat's training games
    at first, fewer as training goes (whole games, phases ending where games end), none from U of
    the budget on; the phases are recorded in the curve's head, the run is seeded, and a bad
    ``--mix`` is refused naming it."""
    need_module("torch")
    need_module("stable_baselines3")
    import pytest

    mod = load_script()
    phases = mod.mix_phases(2_000_000, 16, 0.5, 0.5, 3200)
    counts = [k for k, _ in phases]
    assert counts == [4, 3, 2, 1, 0], phases
    assert sum(n for _, n in phases) == 2_000_000
    assert all(n % 6400 == 0 for _, n in phases[:-1]), "phases end where the games end"
    t = 0
    for k, n in phases[:-1]:
        mid = (t + n / 2) / 1_000_000  # the linear share, 0.5 at 0 falling to 0 at half the budget
        assert abs(k / 8 - 0.5 * (1 - mid)) <= 1 / 8, (k, t, n)
        t += n
    assert t <= 1_000_000 < t + phases[-1][1], "no helper from --mix-until on"
    assert mod.mix_phases(1000, 16, 0.5, 0.0, 3200) == [(0, 1000)]

    env = mod.make_env("teaching_kitchen", "stay", 8, None, 100, 0.0, helper="greedy",
                       helper_games=1)
    partners = [e.kitchen.partner for seat in env.envs for e in [seat]]
    assert partners == ["greedy", "stay", "greedy", "stay"]
    assert [e.num_envs for e in env.envs] == [1, 3, 1, 3]
    with pytest.raises(ValueError, match="helper_games"):
        mod.make_env("teaching_kitchen", "stay", 8, None, 100, 0.0, helper="greedy",
                     helper_games=5)

    def run(name, mix):
        where = tmp_path / name
        where.mkdir()
        here = os.getcwd()
        os.chdir(where)
        try:
            mod.main(["--layout", "teaching_kitchen", "--partner", f"onnx:{BC}", "--mix", mix,
                      "--mix-until", "0.5", "--steps", "6400", "--games", "4", "--horizon", "100",
                      "--eval-games", "2", "--every", "3200", "--seed", "3", "--curve",
                      "curve.jsonl", "--out", "m.onnx"])
        finally:
            os.chdir(here)
        lines = [json.loads(x) for x in (where / "curve.jsonl").read_text().splitlines()]
        return lines, (where / "m.onnx").read_bytes()

    lines, first = run("a", "greedy:0.5")
    head, done = lines[0], lines[-1]
    assert head["mix"] == {"agent": "greedy", "share": 0.5, "until": 0.5, "phases": [
        {"helper_games_per_seat": 1, "agent_steps": 1600},
        {"helper_games_per_seat": 0, "agent_steps": 4800}]}
    assert {"agent_steps": 1600, "mix_phase": 1, "helper_games_per_seat": 0} in lines
    assert done["done"] and done["agent_steps"] == 6400
    assert run("b", "greedy:0.5")[1] == first, "same seed and arguments, same model bytes"
    for bad in ["greedy", "greedy:0", "greedy:2", ":0.5"]:
        with pytest.raises(SystemExit, match="--mix"):
            run(f"bad{bad.replace(':', '_')}", bad)


def test_shaped_events_pay_the_weighted_count_of_the_teams_events_and_nothing_else(tmp_path):
    """``KitchenVecEnv(shaped_events={"potting_onion": 3})`` (``--shaped-events``): each step's
    reward is the sparse reward plus the coefficient times 3 per onion the team put in a pot (read
    from the kitchen's event bits), not the reference's shaping; an unknown event is refused naming
    it, and train_ppo.py records the weights in the curve's head."""
    need_module("stable_baselines3")
    import numpy as np
    import pytest

    from coach_kitchen import EVENT_NAMES
    from coach_kitchen.sb3 import KitchenVecEnv

    kw = dict(num_games=4, partner="greedy", horizon=400, shaped_reward_coef=0.5)
    env = KitchenVecEnv("cramped_room", shaped_events={"potting_onion": 3}, **kw)
    ref = KitchenVecEnv("cramped_room", **kw)
    env.seed(5)
    ref.seed(5)
    env.reset()
    ref.reset()
    bit = EVENT_NAMES.index("potting_onion")
    rng = np.random.default_rng(0)
    pots = differs = 0
    for _ in range(400):
        a = rng.integers(0, 6, size=4)
        _, r, _, _ = env.step(a)
        _, r_ref, _, _ = ref.step(a)
        bits = np.asarray(env.kitchen.events, dtype=np.int64)
        n = ((bits >> bit) & 1).sum(axis=1)
        sparse = env.kitchen.sparse_rewards.sum(axis=1)
        assert np.allclose(r, sparse + 0.5 * 3 * n), "sparse + coef * 3 per potting"
        assert np.allclose(r_ref - r, 0.5 * (ref.kitchen.shaped_rewards.sum(axis=1) - 3 * n))
        pots += int(n.sum())
        differs += int((ref.kitchen.shaped_rewards.sum(axis=1) != 3 * n).any())
    assert pots > 0, "greedy put onions in pots"
    assert differs > 0, "the reference's shaping (dish and soup pickups) is not paid"
    with pytest.raises(ValueError, match="unknown event 'potting'.*potting_onion"):
        KitchenVecEnv("cramped_room", shaped_events={"potting": 1}, **kw)

    mod = load_script()
    where = tmp_path / "run"
    where.mkdir()
    here = os.getcwd()
    os.chdir(where)
    try:
        mod.main(["--layout", "cramped_room", "--old-dynamics", "--partner", "greedy",
                  "--shaped-events", "potting_onion=3,soup_delivery=1", "--steps", "800",
                  "--games", "4", "--horizon", "100", "--eval-games", "2", "--seed", "3",
                  "--curve", "curve.jsonl", "--out", "m.onnx"])
        with pytest.raises(SystemExit, match="--shaped-events"):
            mod.main(["--layout", "cramped_room", "--partner", "greedy", "--shaped-events",
                      "potting_onion", "--steps", "800", "--out", "bad.onnx"])
        with pytest.raises(SystemExit, match="unknown event 'nope'"):
            mod.main(["--layout", "cramped_room", "--partner", "greedy", "--shaped-events",
                      "nope=1", "--steps", "800", "--out", "bad.onnx"])
    finally:
        os.chdir(here)
    head = json.loads((where / "curve.jsonl").read_text().splitlines()[0])
    assert head["shaped_events"] == {"potting_onion": 3.0, "soup_delivery": 1.0}
