"""Against the reference ``overcooked_ai`` itself: encodings equal its own, and states round-trip
through its ``OvercookedState``."""

import json
import random
import warnings

import numpy as np
import pytest

from coach_kitchen import Kitchen, from_overcooked_ai, to_overcooked_ai
from conftest import need_module

LAYOUTS = ["cramped_room", "asymmetric_advantages", "coordination_ring", "forced_coordination", "counter_circuit_o_1order"]


@pytest.fixture(scope="module")
def oai():
    need_module("overcooked_ai_py")
    warnings.filterwarnings("ignore")
    from overcooked_ai_py.mdp import overcooked_mdp
    from overcooked_ai_py.planning import planners

    return overcooked_mdp, planners


def plain(x):
    """The reference's to_dict with its tuples as lists (as JSON reads them)."""
    return json.loads(json.dumps(x))


def random_states(layout, old, steps, seed):
    """States from a seeded random rollout of coach's kitchen."""
    k = Kitchen(layout, old_dynamics=old)
    rnd = random.Random(seed)
    out = []
    for _ in range(steps):
        k.step([rnd.randrange(6), rnd.randrange(6)])
        out.append(k.state)
    return k, out


@pytest.mark.parametrize("layout", LAYOUTS)
@pytest.mark.parametrize("old", [False, True])
def test_encodings_equal_the_references(oai, layout, old):
    mdp_mod, planners = oai
    mdp = mdp_mod.OvercookedGridworld.from_layout_name(layout, old_dynamics=old)

    class PlannerOnly:
        motion_planner = planners.MotionPlanner(
            mdp, counter_goals=planners.NO_COUNTERS_PARAMS["counter_goals"]
        )

    k, states = random_states(layout, old, 120, seed=len(layout))
    for t, d in enumerate(states):
        k.state = d
        ref_state = mdp_mod.OvercookedState.from_dict(d)
        ref_ll = np.stack(mdp.lossless_state_encoding(ref_state, horizon=400))
        ref_ft = np.stack(mdp.featurize_state(ref_state, PlannerOnly(), num_pots=2))
        ll = k.lossless()
        assert ll.dtype == np.float32 and ll.shape == ref_ll.shape
        np.testing.assert_array_equal(ll, ref_ll, err_msg=f"{layout} step {t}: lossless")
        np.testing.assert_array_equal(k.lossless("uint8"), ref_ll.astype(np.uint8))
        ft = k.featurize()
        assert ft.dtype == np.float32 and ft.shape == ref_ft.shape
        np.testing.assert_array_equal(ft, ref_ft.astype(np.float32), err_msg=f"{layout} step {t}: featurized")


def test_vector_observations_equal_single_kitchen():
    from coach_kitchen import VectorKitchen

    for enc in ["lossless", "featurized"]:
        v = VectorKitchen("cramped_room", 3, encoding=enc, threads=2)
        obs, _ = v.reset(seed=1)
        ks = [Kitchen("cramped_room") for _ in range(3)]
        rng = np.random.default_rng(5)
        for _ in range(50):
            a = rng.integers(0, 6, size=(3, 2))
            obs, _, _, _, _ = v.step(a)
            for i, k in enumerate(ks):
                k.step(list(a[i]))
                want = k.lossless() if enc == "lossless" else k.featurize()
                np.testing.assert_array_equal(obs[i], want)
                assert v.state(i) == k.state


@pytest.mark.parametrize("layout", LAYOUTS)
def test_states_round_trip_with_overcooked_ai(oai, layout):
    mdp_mod, _ = oai
    mdp = mdp_mod.OvercookedGridworld.from_layout_name(layout)
    k, states = random_states(layout, False, 200, seed=3)
    for d in states:
        k.state = d
        ref = to_overcooked_ai(k)
        assert isinstance(ref, mdp_mod.OvercookedState)
        assert plain(ref.to_dict()) == d
        back = from_overcooked_ai(ref, layout=layout)
        assert back.state == d
    # And the reference steps a converted state to the state coach steps it to.
    k2 = Kitchen(layout)
    rnd = random.Random(9)
    ref = to_overcooked_ai(k2)
    actions = mdp_mod.Action.INDEX_TO_ACTION
    for _ in range(200):
        joint = [rnd.randrange(6), rnd.randrange(6)]
        ref, _ = mdp.get_state_transition(ref, tuple(actions[a] for a in joint))
        k2.step(joint)
        assert k2.state == plain(ref.to_dict())
        assert k2.to_overcooked_ai() == ref
        k2.from_overcooked_ai(ref)
