"""A gymnasium ``Env`` for one learner playing with a partner, like the reference's ``Overcooked``
wrapper but with gymnasium's 5-tuple and seeding.

By default the observation is the learner's own player-centric encoding alone, ``(96,)`` featurized
or ``(W, H, 26)`` lossless: exactly the input of coach's ``onnx:`` contract (docs/policies.md), so a
policy trained on it exports and plays in ``coach play`` with no reshaping. ``observation="both"``
gives ``[2, ...]`` instead: index 0 the learner's encoding, index 1 the partner's (the reference's
``both_agent_obs`` order), for centralised critics.

The reward is the team's sparse reward plus ``shaped_reward_coef`` times the team's shaped reward.
Episodes never terminate; they are truncated at ``horizon``. ``info`` holds ``agent_idx`` (the
learner's player index), ``other_agent_env_idx``, ``sparse_r_by_agent``, ``shaped_r_by_agent`` and
``events_by_agent``, and at the episode's end ``episode``: the reference's ``ep_sparse_r``,
``ep_shaped_r``, ``ep_sparse_r_by_agent``, ``ep_shaped_r_by_agent``, ``ep_length`` (plus ``r`` and
``l``, which SB3 reads).
"""

import gymnasium
import numpy as np
from gymnasium import spaces

from coach_kitchen._encoded import render, setup
from coach_kitchen._native import Bot
from coach_kitchen.convert import action_index


class KitchenEnv(gymnasium.Env):
    """One learner (``Discrete(6)`` actions) with a partner: a coach bot name (``"greedy"``,
    ``"expert"``, ``"onnx:model.onnx"``, ...) or a Python callable ``partner(state_dict, index)``
    returning an action in any form. ``start="random"`` starts each episode with the players on
    random floor cells drawn from the seeded ``np_random``; ``"random_objects[:P]"`` adds random
    objects (``VectorKitchen``'s docstring)."""

    metadata = {"render_modes": ["ansi", "rgb_array"], "render_fps": 8}

    def __init__(
        self,
        layout="cramped_room",
        partner="greedy",
        encoding="lossless",
        horizon=400,
        randomize_agent_idx=False,
        old_dynamics=None,
        dtype=np.float32,
        shaped_reward_coef=0.0,
        render_mode=None,
        observation="learner",
        start="fixed",
    ):
        if observation not in ("learner", "both"):
            raise ValueError(f"observation: {observation!r} (expected 'learner' or 'both')")
        setup(
            self, layout, encoding, horizon, old_dynamics, dtype, shaped_reward_coef, render_mode,
            start,
        )
        self.observation = observation
        self.randomize_agent_idx = bool(randomize_agent_idx)
        if callable(partner):
            self.partner = partner
            self._bot = None
        else:
            self.partner = str(partner)
            self._bot = Bot(self.partner, self.kitchen, horizon=self.horizon)
        per = self._encoded.space
        if observation == "learner":
            self.observation_space = per
        else:
            self.observation_space = spaces.Box(
                np.broadcast_to(per.low, (2,) + per.shape),
                np.broadcast_to(per.high, (2,) + per.shape),
                dtype=per.dtype,
            )
        self.action_space = spaces.Discrete(6)
        self.agent_idx = 0
        self._totals = np.zeros((2, 2))

    def _obs(self):
        both = self._encoded.encode()
        if self.observation == "learner":
            return both[self.agent_idx].copy()
        return both if self.agent_idx == 0 else both[::-1].copy()

    def _info(self, sparse=(0.0, 0.0), shaped=(0.0, 0.0), events=([], [])):
        return {
            "agent_idx": self.agent_idx,
            "other_agent_env_idx": 1 - self.agent_idx,
            "sparse_r_by_agent": list(sparse),
            "shaped_r_by_agent": list(shaped),
            "events_by_agent": events,
        }

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.kitchen.reset(int(self.np_random.integers(2**63)))
        self.agent_idx = int(self.np_random.integers(2)) if self.randomize_agent_idx else 0
        if self._bot is not None:
            self._bot.reset(int(self.np_random.integers(2**63)))
        self._totals = np.zeros((2, 2))
        return self._obs(), self._info()

    def step(self, action):
        if not self.action_space.contains(action):
            action = action_index(action)
        other = 1 - self.agent_idx
        if self._bot is not None:
            partner_action = self._bot.act(self.kitchen, other)
        else:
            partner_action = self.partner(self.kitchen.state, other)
        joint = [None, None]
        joint[self.agent_idx] = int(action)
        joint[other] = partner_action
        _, sparse, shaped, events = self.kitchen.step(joint, return_state=False)
        self._totals[0] += sparse
        self._totals[1] += shaped
        reward = float(sum(sparse) + self.shaped_reward_coef * sum(shaped))
        truncated = self.kitchen.timestep >= self.horizon
        info = self._info(sparse, shaped, events)
        if truncated:
            info["episode"] = episode_summary(self._totals, self.kitchen.timestep)
        return self._obs(), reward, False, truncated, info

    def render(self):
        return render(self)


def episode_summary(totals, length):
    """The reference's ``info["episode"]`` from ``[[sparse by agent], [shaped by agent]]`` totals,
    plus SB3's ``r`` (the team's sparse return) and ``l``."""
    sparse, shaped = totals
    return {
        "ep_sparse_r": float(sparse.sum()),
        "ep_shaped_r": float(shaped.sum()),
        "ep_sparse_r_by_agent": [float(x) for x in sparse],
        "ep_shaped_r_by_agent": [float(x) for x in shaped],
        "ep_length": int(length),
        "r": float(sparse.sum()),
        "l": int(length),
    }
