"""A gymnasium ``Env`` for one learner playing with a partner, like the reference's ``Overcooked``
wrapper (both agents' observations, learner first; a randomised agent index when asked) but with
gymnasium's 5-tuple and seeding.

The observation is ``[2, ...]``: index 0 is the learner's player-centric encoding, index 1 the
partner's (the reference's ``both_agent_obs`` order). The reward is the team's sparse reward plus
``shaped_reward_coef`` times the team's shaped reward. Episodes never terminate; they are truncated
at ``horizon``. ``info`` holds ``agent_idx`` (the learner's player index), ``other_agent_env_idx``,
``sparse_r_by_agent``, ``shaped_r_by_agent`` and ``events_by_agent``.
"""

import gymnasium
import numpy as np
from gymnasium import spaces

from coach_kitchen._encoded import setup
from coach_kitchen._native import Bot
from coach_kitchen.convert import action_index


class KitchenEnv(gymnasium.Env):
    """One learner (``Discrete(6)`` actions) with a partner: a coach bot name (``"greedy"``,
    ``"expert"``, ``"onnx:model.onnx"``, ...) or a Python callable ``partner(state_dict, index)``
    returning an action in any form."""

    metadata = {"render_modes": ["ansi"]}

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
    ):
        setup(self, layout, encoding, horizon, old_dynamics, dtype, shaped_reward_coef, render_mode)
        self.randomize_agent_idx = bool(randomize_agent_idx)
        if callable(partner):
            self.partner = partner
            self._bot = None
        else:
            self.partner = str(partner)
            self._bot = Bot(self.partner, self.kitchen, horizon=self.horizon)
        per = self._encoded.space
        self.observation_space = spaces.Box(
            np.broadcast_to(per.low, (2,) + per.shape),
            np.broadcast_to(per.high, (2,) + per.shape),
            dtype=per.dtype,
        )
        self.action_space = spaces.Discrete(6)
        self.agent_idx = 0

    def _obs(self):
        both = self._encoded.encode()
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
        self.kitchen.reset()
        self.agent_idx = int(self.np_random.integers(2)) if self.randomize_agent_idx else 0
        if self._bot is not None:
            self._bot.reset(int(self.np_random.integers(2**63)))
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
        reward = float(sum(sparse) + self.shaped_reward_coef * sum(shaped))
        truncated = self.kitchen.timestep >= self.horizon
        return self._obs(), reward, False, truncated, self._info(sparse, shaped, events)

    def render(self):
        if self.render_mode == "ansi":
            return self.kitchen.render()
        return None
