"""The Python API: action forms, bad input, vector stepping and autoreset, seeding, bots, and the
gymnasium and PettingZoo checkers."""

import numpy as np
import pytest

from coach_kitchen import (
    EVENT_NAMES,
    Bot,
    Kitchen,
    VectorKitchen,
    action_index,
    bot_names,
    events_from_bits,
    layout_names,
)
from conftest import need_module


def test_actions_in_every_form_step_the_same():
    forms = [
        [(0, -1), (1, 0)],
        [[0, -1], [1, 0]],
        [0, 2],
        [np.int64(0), np.int32(2)],
        np.array([0, 2]),
    ]
    results = []
    for joint in forms:
        k = Kitchen("cramped_room")
        for _ in range(3):
            k.step(joint)
        k.step(["interact", "INTERACT"])
        k.step(["stay", (0, 0)])
        results.append(k.state)
    assert all(r == results[0] for r in results)
    assert [action_index(a) for a in [(0, -1), (0, 1), (1, 0), (-1, 0), (0, 0), "interact"]] == list(range(6))


def test_step_returns_rewards_and_events_by_agent():
    k = Kitchen("cramped_room")
    saw = set()
    bot0, bot1 = Bot("greedy", k, seed=1), Bot("greedy", k, seed=2)
    total = 0.0
    for _ in range(200):
        state, sparse, shaped, events = k.step([bot0.act(k, 0), bot1.act(k, 1)])
        assert len(sparse) == 2 and len(shaped) == 2 and len(events) == 2
        total += sum(sparse)
        for names in events:
            saw.update(names)
    assert state["timestep"] == 200
    assert total > 0, "two greedy bots deliver soup in 200 steps of cramped_room"
    assert "soup_delivery" in saw and saw <= set(EVENT_NAMES)


@pytest.mark.parametrize(
    "make, message",
    [
        (lambda: Kitchen("no_such_layout"), "no_such_layout"),
        (lambda: Kitchen("cramped_room").step([7, 0]), "joint_action[0]: action index 7"),
        (lambda: Kitchen("cramped_room").step([(2, 0), 0]), "joint_action[0]: unknown action"),
        (lambda: Kitchen("cramped_room").step(["jump", 0]), "unknown action 'jump'"),
        (lambda: Kitchen("cramped_room").step([0]), "1 actions for 2 players"),
        (lambda: Kitchen("cramped_room").step("interact"), "got a string"),
        (lambda: Kitchen("cramped_room").step(5), "one action per player"),
        (lambda: setattr(Kitchen("cramped_room"), "state", {"players": []}), "state"),
        (lambda: setattr(Kitchen("cramped_room"), "state", 3), "must be a JSON object"),
        (lambda: VectorKitchen("cramped_room", 4).step(np.zeros((4, 3), dtype=np.int64)), "shape (4, 3)"),
        (lambda: VectorKitchen("cramped_room", 4).step(np.zeros((4,), dtype=np.int64)), "expected (4, 2)"),
        (lambda: VectorKitchen("cramped_room", 2).step(np.full((2, 2), 6)), "actions[0, 0]: action index 6"),
        (lambda: VectorKitchen("cramped_room", 2).step(np.zeros((2, 2))), "dtype float64"),
        (lambda: VectorKitchen("cramped_room", 0), "num_envs"),
        (lambda: VectorKitchen("cramped_room", 2, encoding="pixels"), "unknown encoding"),
        (lambda: VectorKitchen("cramped_room", 2, encoding="featurized", dtype="uint8"), "uint8"),
        (lambda: VectorKitchen("cramped_room", 2, threads=0), "threads"),
        (lambda: VectorKitchen("cramped_room", 2).state(2), "out of range"),
        (lambda: Bot("nobody", "cramped_room"), "unknown agent"),
        (lambda: Bot("onnx:/no/such/file.onnx", "cramped_room"), "/no/such/file.onnx"),
        (lambda: Bot("greedy", "cramped_room").act({"players": 1}, 0), "state"),
        (lambda: Bot("greedy", "cramped_room").act(Kitchen("cramped_room"), 2), "player 2"),
    ],
)
def test_bad_input_raises_a_clear_exception(make, message):
    with pytest.raises((ValueError, TypeError, IndexError)) as e:
        make()
    assert message in str(e.value)


def test_bad_state_names_the_field():
    k = Kitchen("cramped_room")
    d = k.state
    d["players"][1]["position"] = [0, 0]
    with pytest.raises(ValueError, match=r"players\[1\]"):
        k.state = d
    d = k.state
    d["objects"] = [{"name": "carrot", "position": [0, 1]}]
    with pytest.raises(ValueError, match="carrot"):
        k.state = d


def test_vector_kitchen_autoresets_on_the_next_step():
    v = VectorKitchen("cramped_room", 3, encoding="lossless", horizon=5, threads=2)
    obs, _ = v.reset(seed=0)
    start = obs.copy()
    a = np.ones((3, 2), dtype=np.int64)
    for t in range(5):
        obs, r, term, trunc, info = v.step(a)
        assert r.shape == (3,) and info["shaped_r_by_agent"].shape == (3, 2)
        assert info["sparse_r_by_agent"].shape == (3, 2)
        assert not term.any()
        assert trunc.all() == (t == 4)
    assert (v.timesteps == 5).all()
    obs, r, term, trunc, _ = v.step(a)  # the reset step: actions ignored, zero reward
    assert (v.timesteps == 0).all() and not trunc.any() and not r.any()
    np.testing.assert_array_equal(obs, start)
    obs, *_ = v.step(a)
    assert (v.timesteps == 1).all()


# (encoding, num_envs, horizon, steps): 37 games stay on the calling thread; the larger counts give
# each of 3 threads at least its minimum run (4096 / 512 / 128 games), so the pool steps games too.
THREAD_CASES = [
    (None, 37, 400, 450),
    ("lossless", 37, 400, 450),
    ("featurized", 37, 400, 450),
    (None, 3 * 4096 + 5, 10, 25),
    ("lossless", 3 * 512 + 5, 10, 25),
    ("featurized", 3 * 128 + 5, 10, 25),
]


@pytest.mark.parametrize("encoding,n,horizon,steps", THREAD_CASES)
def test_threads_do_not_change_results(encoding, n, horizon, steps):
    rng = np.random.default_rng(0)
    acts = [rng.integers(0, 6, size=(n, 2)) for _ in range(steps)]
    outs = []
    for threads in [1, 2, 3]:
        v = VectorKitchen("coordination_ring", n, encoding=encoding, threads=threads, horizon=horizon)
        v.reset()
        total = np.zeros((n, 2))
        shaped = np.zeros((n, 2))
        for a in acts:
            obs, r, _, trunc, info = v.step(a)
            total += info["sparse_r_by_agent"]
            shaped += info["shaped_r_by_agent"]
        outs.append((total, shaped, None if obs is None else obs.copy(), v.state(n - 1), v.state(n // 2),
                     trunc.copy(), v.timesteps))
    for o in outs[1:]:
        np.testing.assert_array_equal(o[0], outs[0][0])
        np.testing.assert_array_equal(o[1], outs[0][1])
        if encoding:
            np.testing.assert_array_equal(o[2], outs[0][2])
        assert o[3] == outs[0][3]
        assert o[4] == outs[0][4]
        np.testing.assert_array_equal(o[5], outs[0][5])
        np.testing.assert_array_equal(o[6], outs[0][6])


def test_vector_matches_single_kitchens_rewards_and_events():
    v = VectorKitchen("cramped_room", 2, threads=2)
    v.reset()
    ks = [Kitchen("cramped_room"), Kitchen("cramped_room")]
    bots = [[Bot("greedy", k, seed=i), Bot("greedy", k, seed=10 + i)] for i, k in enumerate(ks)]
    for _ in range(150):
        a = np.array([[b[0].act(k, 0), b[1].act(k, 1)] for k, b in zip(ks, bots)])
        _, r, _, _, info = v.step(a)
        for i, k in enumerate(ks):
            _, sparse, shaped, events = k.step(list(a[i]))
            assert list(info["sparse_r_by_agent"][i]) == sparse and r[i] == sum(sparse)
            assert list(info["shaped_r_by_agent"][i]) == shaped
            assert [events_from_bits(b) for b in info["events"][i]] == events


def test_seeding_is_reproducible():
    def run(seed):
        v = VectorKitchen("cramped_room", 8, encoding="featurized")
        v.reset(seed=seed)
        total = np.zeros((8, 2))
        for _ in range(300):
            _, r, _, _, info = v.step(v.sample_actions())
            total += info["shaped_r_by_agent"]
        return total, [v.state(i) for i in range(8)]

    a, b, c = run([1, 2, 3, 4, 5, 6, 7, 8]), run([1, 2, 3, 4, 5, 6, 7, 8]), run(99)
    np.testing.assert_array_equal(a[0], b[0])
    assert a[1] == b[1]
    assert a[1] != c[1]

    def bot_run(seed):
        k = Kitchen("cramped_room")
        b = Bot("random", k, seed=seed)
        return [b.act(k, 0) for _ in range(50)]

    assert bot_run(4) == bot_run(4) and bot_run(4) != bot_run(5)


def test_bots_act_on_dicts_and_kitchens():
    assert {"greedy", "expert", "ingredients", "delivery"} <= set(bot_names())
    assert "cramped_room" in layout_names()
    k = Kitchen("asymmetric_advantages")
    for name in ["greedy", "ingredients", "delivery", "expert-ingredients", "expert-delivery", "expert", "stay"]:
        b = Bot(name, "asymmetric_advantages", seed=0)
        b2 = Bot(name, k, seed=0)
        a = b.act(k.state, 1)
        assert a == b2.act(k, 1) and 0 <= a < 6
        assert b.act_reference(k, 0) in [(0, -1), (0, 1), (1, 0), (-1, 0), (0, 0), "interact"]


def test_gymnasium_check_env():
    need_module("gymnasium")
    from gymnasium.utils.env_checker import check_env

    from coach_kitchen.gym import KitchenEnv

    for kw in [
        dict(partner="greedy", encoding="lossless"),
        dict(partner="expert", encoding="featurized", randomize_agent_idx=True),
        dict(partner=lambda state, i: "interact", encoding="lossless", dtype=np.uint8),
    ]:
        env = KitchenEnv("cramped_room", horizon=50, **kw)
        check_env(env, skip_render_check=True)
        obs, info = env.reset(seed=3)
        assert obs.shape == ((96,) if kw["encoding"] == "featurized" else (5, 4, 26))
        assert info["agent_idx"] in (0, 1)
        done = False
        steps = 0
        while not done:
            obs, r, term, trunc, info = env.step(env.action_space.sample())
            done = term or trunc
            steps += 1
        assert steps == 50


def test_gym_agent_index_and_observation_order():
    need_module("gymnasium")
    from coach_kitchen.gym import KitchenEnv

    env = KitchenEnv("cramped_room", partner="stay", encoding="featurized", randomize_agent_idx=True,
                     observation="both")
    alone = KitchenEnv("cramped_room", partner="stay", encoding="featurized", randomize_agent_idx=True)
    seen = set()
    for seed in range(20):
        obs, info = env.reset(seed=seed)
        assert obs.shape == (2, 96)
        both = env.kitchen.featurize()
        np.testing.assert_array_equal(obs[0], both[info["agent_idx"]])
        np.testing.assert_array_equal(obs[1], both[info["other_agent_env_idx"]])
        seen.add(info["agent_idx"])
        mine, info2 = alone.reset(seed=seed)
        assert mine.shape == (96,) and info2["agent_idx"] == info["agent_idx"]
        np.testing.assert_array_equal(mine, both[info["agent_idx"]])
    assert seen == {0, 1}


def test_pettingzoo_parallel_api_test():
    need_module("pettingzoo")
    from pettingzoo.test import parallel_api_test

    from coach_kitchen.pettingzoo import KitchenParallelEnv

    for enc in ["featurized", "lossless"]:
        env = KitchenParallelEnv("cramped_room", encoding=enc, horizon=60)
        parallel_api_test(env, num_cycles=100)


def test_vector_kitchen_is_a_gymnasium_vector_env():
    gym = need_module("gymnasium")
    v = VectorKitchen("cramped_room", 4, encoding="lossless", dtype="uint8")
    assert isinstance(v, gym.vector.VectorEnv)
    assert v.single_observation_space.shape == (2, 5, 4, 26)
    obs, _ = v.reset(seed=0)
    assert v.observation_space.contains(obs)
    assert obs.dtype == np.uint8 and obs.shape == (4, 2, 5, 4, 26)
    obs, *_ = v.step(v.action_space.sample())
    assert v.single_observation_space.contains(obs[0])
