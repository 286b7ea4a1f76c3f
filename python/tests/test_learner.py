"""The training-facing API: native partners in ``VectorKitchen`` (equal to a Python loop of
``Bot.act`` and ``Kitchen.step``), gymnasium's vector conventions and ``RecordEpisodeStatistics``,
``gymnasium.make``, the learner-only observation, renders, episode summaries and random starts."""

import numpy as np
import pytest

from coach_kitchen import Bot, Kitchen, VectorKitchen
from conftest import need_module


@pytest.mark.parametrize("learner", [0, 1])
@pytest.mark.parametrize("encoding", ["featurized", "lossless"])
def test_native_partner_equals_a_python_loop_of_bot_act(learner, encoding):
    n, seeds = 3, [7, 8, 9]
    v = VectorKitchen("coordination_ring", n, encoding=encoding, partner="greedy", learner=learner,
                      horizon=60, threads=2)
    obs, _ = v.reset(seed=seeds)
    ks = [Kitchen("coordination_ring", horizon=60) for _ in range(n)]
    bots = [Bot("greedy", k, seed=s, horizon=60) for k, s in zip(ks, seeds)]
    rng = np.random.default_rng(3)
    total = 0.0
    for t in range(60):
        mine = rng.integers(0, 6, size=n)
        obs, r, term, trunc, info = v.step(mine)
        assert obs.shape[0] == n and r.shape == (n,)
        for i, (k, b) in enumerate(zip(ks, bots)):
            joint = [0, 0]
            joint[learner] = int(mine[i])
            joint[1 - learner] = b.act(k, 1 - learner)
            _, sparse, shaped, _ = k.step(joint)
            assert v.state(i) == k.state, f"game {i} step {t}"
            assert r[i] == sum(sparse) and list(info["sparse_r_by_agent"][i]) == sparse
            assert list(info["shaped_r_by_agent"][i]) == shaped
            want = k.lossless() if encoding == "lossless" else k.featurize()
            np.testing.assert_array_equal(obs[i], want[learner])
            total += sum(shaped)
        assert trunc.all() == (t == 59)
    assert total > 0, "greedy picks things up in 60 steps"


# (encoding, start): 3 * 512 + 5 games give every one of 3 threads at least its minimum share
# (512 games with a partner or lossless, 128 featurized), so the workers step games too.
@pytest.mark.parametrize("encoding,start", [(None, "random"), ("featurized", "fixed"),
                                            ("lossless", "random_objects")])
def test_partner_games_are_the_same_on_any_number_of_threads(encoding, start):
    n, horizon = 3 * 512 + 5, 23
    rng = np.random.default_rng(11)
    acts = [rng.integers(0, 6, size=n) for _ in range(3 * horizon + 7)]
    runs = []
    for threads in [1, 2, 3]:
        v = VectorKitchen("coordination_ring", n, encoding=encoding, partner="greedy", learner=1,
                          horizon=horizon, threads=threads, start=start)
        v.reset(seed=5)
        trace = []
        for t, a in enumerate(acts):
            obs, r, term, trunc, info = v.step(a)
            if t == horizon + 3:
                obs = v.reset_ended()  # nothing ended here: a no-op on every thread count
            if t == 2 * horizon:
                obs = v.reset_ended()  # every game just ended: reset them in this call
            trace.append((None if obs is None else obs.copy(), r.copy(), trunc.copy(),
                          info["sparse_r_by_agent"].copy(), info["shaped_r_by_agent"].copy(),
                          info["events"].copy(), list(v.timesteps), v.state(t % n)))
        runs.append((trace, [v.state(i) for i in range(n)]))
    (want, want_states), others = runs[0], runs[1:]
    assert sum(x[4].sum() for x in want) > 0, "greedy does something"
    for trace, states in others:
        assert states == want_states
        for t, (got, exp) in enumerate(zip(trace, want)):
            for a, b in zip(got[:6], exp[:6]):
                if b is not None:
                    np.testing.assert_array_equal(a, b, err_msg=f"step {t}")
            assert got[6] == exp[6] and got[7] == exp[7], f"step {t}"


def test_partner_mode_checks_its_input():
    v = VectorKitchen("cramped_room", 2, partner="greedy")
    with pytest.raises(ValueError, match=r"expected \(2,\)"):
        v.step(np.zeros((2, 2), dtype=np.int64))
    with pytest.raises(ValueError, match=r"actions\[1\]: action index 9"):
        v._native.step(np.array([0, 9], dtype=np.int64))
    with pytest.raises(ValueError, match="partner \"nobody\""):
        VectorKitchen("cramped_room", 2, partner="nobody")
    with pytest.raises(ValueError, match="/no/such.onnx"):
        VectorKitchen("cramped_room", 2, partner="onnx:/no/such.onnx")
    with pytest.raises(ValueError, match="learner"):
        VectorKitchen("cramped_room", 2, partner="greedy", learner=2)
    with pytest.raises(ValueError, match="start"):
        VectorKitchen("cramped_room", 2, start="anywhere")
    with pytest.raises(ValueError, match="seeds"):
        v.reset(seed=[1, 2, 3])


def test_record_episode_statistics_over_both_modes():
    gym = need_module("gymnasium")
    from gymnasium.wrappers.vector import RecordEpisodeStatistics

    for partner in [None, "greedy"]:
        v = VectorKitchen("cramped_room", 4, encoding="featurized", partner=partner, horizon=30)
        env = RecordEpisodeStatistics(v)
        env.reset(seed=0)
        returns = np.zeros(4)
        for t in range(30):
            _, r, _, trunc, info = env.step(v.sample_actions())
            returns += r
        assert trunc.all() and "episode" in info
        np.testing.assert_allclose(info["episode"]["r"], returns)
        assert (info["episode"]["l"] == 30).all()
        assert isinstance(v, gym.vector.VectorEnv)


def test_same_step_reset_of_ended_games():
    v = VectorKitchen("cramped_room", 2, encoding="featurized", partner="greedy", horizon=5)
    start, _ = v.reset(seed=1)
    start = start.copy()
    for _ in range(5):
        obs, r, _, trunc, _ = v.step(np.array([1, 2]))
    assert trunc.all() and (v.timesteps == 5).all()
    obs = v.reset_ended()
    assert (v.timesteps == 0).all()
    np.testing.assert_array_equal(obs, start)
    obs, r, _, trunc, _ = v.step(np.array([1, 2]))
    assert (v.timesteps == 1).all() and not trunc.any()


def test_random_starts_are_seeded_distinct_floor_cells():
    def starts(seed, n=16):
        v = VectorKitchen("counter_circuit_o_1order", n, start="random")
        v.reset(seed=seed)
        return [v.state(i) for i in range(n)]

    a, b, c = starts(5), starts(5), starts(6)
    assert a == b and a != c
    k = Kitchen("counter_circuit_o_1order")
    floor = {(x, y) for y, row in enumerate(k.grid.splitlines()) for x, ch in enumerate(row)
             if ch == " " or ch.isdigit()}
    fixed = k.state
    positions = set()
    for s in a:
        p = [tuple(pl["position"]) for pl in s["players"]]
        assert p[0] != p[1] and set(p) <= floor
        assert s["objects"] == fixed["objects"] and s["timestep"] == 0
        positions.add(tuple(p))
    assert len(positions) > 8, "16 random starts are mostly different"
    v = VectorKitchen("counter_circuit_o_1order", 2)
    v.reset(seed=5)
    assert v.state(0) == fixed
    r1 = Kitchen("cramped_room", start="random")
    r2 = Kitchen("cramped_room", start="random")
    assert r1.reset(seed=3) == r2.reset(seed=3)
    assert any(r1.reset(seed=s) != Kitchen("cramped_room").state for s in range(5))


def test_gymnasium_make_and_make_vec():
    gym = need_module("gymnasium")
    import coach_kitchen  # noqa: F401  (registers coach/Kitchen-v0)

    env = gym.make("coach/Kitchen-v0", layout="cramped_room", encoding="featurized", horizon=20)
    obs, _ = env.reset(seed=0)
    assert obs.shape == (96,)
    assert env.observation_space.contains(obs)
    assert np.isfinite(env.observation_space.low).all() and np.isfinite(env.observation_space.high).all()
    done, steps = False, 0
    while not done:
        obs, r, term, trunc, info = env.step(env.action_space.sample())
        done = term or trunc
        steps += 1
    assert steps == 20 and info["episode"]["ep_length"] == 20
    vec = gym.make_vec("coach/Kitchen-v0", num_envs=3, vectorization_mode="vector_entry_point",
                       layout="cramped_room", encoding="featurized")
    assert isinstance(vec, VectorKitchen) and vec.partner == "greedy"
    obs, _ = vec.reset(seed=0)
    assert obs.shape == (3, 96)
    with pytest.raises(ValueError, match="not supported"):
        gym.make_vec("coach/Kitchen-v0", num_envs=2, vectorization_mode="vector_entry_point",
                     randomize_agent_idx=True)


def test_episode_summary_is_the_references():
    need_module("gymnasium")
    from coach_kitchen.gym import KitchenEnv

    env = KitchenEnv("cramped_room", partner="greedy", encoding="featurized", horizon=120)
    env.reset(seed=0)
    sparse, shaped = np.zeros(2), np.zeros(2)
    greedy = Bot("greedy", env.kitchen, seed=1)
    for t in range(120):
        _, r, _, trunc, info = env.step(greedy.act(env.kitchen, 0))
        sparse += info["sparse_r_by_agent"]
        shaped += info["shaped_r_by_agent"]
        assert ("episode" in info) == (t == 119)
    ep = info["episode"]
    assert ep["ep_sparse_r"] == sparse.sum() == ep["r"] and ep["ep_shaped_r"] == shaped.sum()
    assert ep["ep_sparse_r_by_agent"] == list(sparse) and ep["ep_length"] == 120 == ep["l"]
    assert sparse.sum() > 0, "two greedy bots deliver in 120 steps of cramped_room"


def test_featurized_bounds_are_finite_and_hold():
    need_module("gymnasium")
    from coach_kitchen.gym import KitchenEnv

    for layout in ["cramped_room", "counter_circuit_o_1order"]:
        for enc in ["featurized", "lossless"]:
            env = KitchenEnv(layout, partner="greedy", encoding=enc, horizon=300)
            sp = env.observation_space
            assert np.isfinite(sp.low).all() and np.isfinite(sp.high).all()
            greedy = Bot("greedy", env.kitchen, seed=2)
            obs, _ = env.reset(seed=1)
            for _ in range(300):
                assert sp.contains(obs)
                obs, *_ = env.step(greedy.act(env.kitchen, 0))


def test_renders_number_players_as_the_api_and_draw_like_the_web_page():
    need_module("gymnasium")
    from coach_kitchen.gym import KitchenEnv

    text = KitchenEnv("cramped_room", render_mode="ansi").render()
    assert "player 0 at" in text and "player 1 at" in text and "player 2" not in text
    env = KitchenEnv("cramped_room", partner="greedy", render_mode="rgb_array")
    env.reset(seed=0)
    img = env.render()
    k = env.kitchen
    assert img.dtype == np.uint8 and img.shape == (k.height * 48, k.width * 48, 3)

    def count(rgb):
        return int((img == np.array(rgb, dtype=np.uint8)).all(axis=2).sum())

    # web/render.js's palette: floor, counter, the two chefs' colours, the serving cell.
    for rgb in [(0xef, 0xe4, 0xcc), (0xc2, 0x90, 0x64), (0x2f, 0x74, 0xd0), (0xe8, 0x74, 0x2c),
                (0x2f, 0x6f, 0x5e)]:
        assert count(rgb) > 50, rgb
    # Player 0 stands at its start cell: its body colour is inside that cell.
    x, y = k.state["players"][0]["position"]
    cell = img[y * 48:(y + 1) * 48, x * 48:(x + 1) * 48]
    assert ((cell == np.array([0x2f, 0x74, 0xd0], dtype=np.uint8)).all(axis=2)).sum() > 50
    before = img.copy()
    for _ in range(3):
        env.step(1)
    assert (env.render() != before).any()
    with pytest.raises(ValueError, match="render_mode"):
        KitchenEnv("cramped_room", render_mode="human")
    with pytest.raises(ValueError, match="cell"):
        k.render_rgb(3)


def _soups(state):
    """(pot position, idle, full) of each soup in a pot, read from the state dict (a test's view)."""
    return {tuple(o["position"]): (o["is_idle"], len(o["_ingredients"]))
            for o in state["objects"] if o["name"] == "soup"}


@pytest.mark.parametrize("old_dynamics", [None, True])
def test_cook_starts_count_the_full_pots_the_kitchen_began_cooking(old_dynamics):
    """Counted from the states before and after each step (a greedy partner cooks on its own, the
    learner plays randomly); without ``cook_starts=True`` the array stays zeros."""
    n = 4
    v = VectorKitchen("cramped_room", n, partner="greedy", horizon=200, cook_starts=True,
                      old_dynamics=old_dynamics)
    plain = VectorKitchen("cramped_room", n, partner="greedy", horizon=200,
                          old_dynamics=old_dynamics)
    v.reset(seed=list(range(n)))
    plain.reset(seed=list(range(n)))
    rng = np.random.default_rng(0)
    total = 0
    for _ in range(199):
        before = [_soups(v.state(i)) for i in range(n)]
        a = rng.integers(0, 6, size=n)
        _, _, _, _, info = v.step(a)
        plain.step(a)
        assert not plain.cook_starts.any() and "cook_starts" not in plain._infos()
        np.testing.assert_array_equal(info["cook_starts"], v.cook_starts)
        for i in range(n):
            after = _soups(v.state(i))
            began = sum(1 for pos, (idle, k) in after.items()
                        if not idle and k == 3 and before[i].get(pos, (True, 0))[0])
            assert v.cook_starts[i] == began
            total += began
    assert total > 0, "greedy cooks some soups in 4 x 200 steps"


def test_random_object_starts_are_seeded_and_put_objects_in_pots_hands_and_on_counters():
    def starts(seed, start="random_objects", n=32):
        v = VectorKitchen("counter_circuit_o_1order", n, start=start)
        v.reset(seed=list(range(seed, seed + n)))
        return [v.state(i) for i in range(n)]

    a, b, c = starts(5), starts(5), starts(6)
    assert a == b and a != c
    k = Kitchen("counter_circuit_o_1order")
    grid = k.grid.splitlines()
    held = [p["held_object"]["name"] for s in a for p in s["players"] if p["held_object"]]
    assert {"onion", "dish", "soup"} <= set(held)
    for s in a:
        for o in s["objects"]:
            x, y = o["position"]
            tile = grid[y][x]
            if o["name"] == "soup":
                assert tile == "P" and 1 <= len(o["_ingredients"]) <= 2
            else:
                assert tile == "X" and o["name"] in ("onion", "dish")
        for p in s["players"]:
            if p["held_object"] and p["held_object"]["name"] == "soup":
                assert p["held_object"]["is_ready"]
    kinds = {o["name"] for s in a for o in s["objects"]}
    assert kinds == {"soup", "onion", "dish"}
    cooking = [o for s in a for o in s["objects"] if o["name"] == "soup" and o["is_cooking"]]
    assert cooking, "with P = 0.5 some pots start cooking"
    # P = 1: every pot holds a soup and every player an object; the games then play on.
    full = starts(1, "random_objects:1", n=4)
    for s in full:
        assert all(p["held_object"] for p in s["players"])
        pots = {tuple(o["position"]) for o in s["objects"] if o["name"] == "soup"}
        assert len(pots) == sum(row.count("P") for row in grid)
    v = VectorKitchen("counter_circuit_o_1order", 4, start="random_objects:1")
    v.reset(seed=[0, 1, 2, 3])
    for _ in range(50):
        v.step(np.random.default_rng(1).integers(0, 6, size=(4, 2)))
    # The single-kitchen env takes the same start, seeded by reset.
    r1 = Kitchen("cramped_room", start="random_objects:0.8")
    r2 = Kitchen("cramped_room", start="random_objects:0.8")
    assert r1.reset(seed=3) == r2.reset(seed=3)
    for bad in ("random_objects:0", "random_objects:1.5", "random_objects:x"):
        with pytest.raises(ValueError, match="random_objects:P"):
            VectorKitchen("cramped_room", 1, start=bad)
