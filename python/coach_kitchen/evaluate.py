"""Team scores of a policy in batched games: what the learning checks and the example training
scripts compare against random play. ``act(obs) -> actions`` maps a batch of one player's
observations ``[M, ...]`` to ``M`` action indices."""

import numpy as np

from coach_kitchen.vector import VectorKitchen


def team_scores(act, layout="cramped_room", num_games=32, horizon=400, encoding="featurized",
                partner=None, seed=0, start="fixed", shaped_reward_coef=0.0):
    """Each game's team return over one episode (sparse, plus ``shaped_reward_coef`` times the
    team's shaped reward): ``act`` plays both seats (self-play), or the learner's seat 0 beside
    ``partner`` (a coach agent name)."""
    v = VectorKitchen(layout, num_games, encoding=encoding, horizon=horizon, partner=partner,
                      start=start)
    obs, _ = v.reset(seed=seed)
    total = np.zeros(num_games)
    for _ in range(horizon):
        if partner is None:
            flat = obs.reshape((2 * num_games,) + obs.shape[2:])
            a = np.asarray(act(flat), dtype=np.int64).reshape(num_games, 2)
        else:
            a = np.asarray(act(obs), dtype=np.int64).reshape(num_games)
        obs, r, _, _, info = v.step(a)
        total += r
        if shaped_reward_coef:
            total += shaped_reward_coef * info["shaped_r_by_agent"].sum(axis=1)
    return total


def random_act(seed=0):
    """A uniformly random policy (``act`` for ``team_scores``), seeded."""
    rng = np.random.default_rng(seed)
    return lambda obs: rng.integers(0, 6, size=len(obs))


__all__ = ["random_act", "team_scores"]
