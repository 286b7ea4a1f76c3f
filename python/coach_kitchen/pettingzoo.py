"""A PettingZoo ``ParallelEnv``: both players are agents (``agent_0``, ``agent_1``), each seeing its
own player-centric encoding and acting with ``Discrete(6)``; both get the team's sparse reward (plus
``shaped_reward_coef`` times their own shaped reward). Episodes are truncated at ``horizon``."""

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from coach_kitchen._encoded import render, setup
from coach_kitchen.convert import action_index


class KitchenParallelEnv(ParallelEnv):
    """Two agents in one kitchen."""

    metadata = {"name": "coach_kitchen_v0", "render_modes": ["ansi", "rgb_array"], "render_fps": 8}

    def __init__(
        self,
        layout="cramped_room",
        encoding="featurized",
        horizon=400,
        old_dynamics=None,
        dtype=np.float32,
        shaped_reward_coef=0.0,
        render_mode=None,
    ):
        setup(self, layout, encoding, horizon, old_dynamics, dtype, shaped_reward_coef, render_mode)
        self.possible_agents = ["agent_0", "agent_1"]
        self.agents = []
        self._obs_space = self._encoded.space
        self._act_space = spaces.Discrete(6)
        self.observation_spaces = {a: self._obs_space for a in self.possible_agents}
        self.action_spaces = {a: self._act_space for a in self.possible_agents}

    def observation_space(self, agent):
        return self.observation_spaces[agent]

    def action_space(self, agent):
        return self.action_spaces[agent]

    def _observations(self):
        both = self._encoded.encode()
        return {a: both[i] for i, a in enumerate(self.possible_agents)}

    def reset(self, seed=None, options=None):
        if seed is not None:
            for i, a in enumerate(self.possible_agents):
                self.action_spaces[a].seed(seed + i)
        self.kitchen.reset(seed=seed)
        self.agents = list(self.possible_agents)
        return self._observations(), {a: {} for a in self.agents}

    def step(self, actions):
        if not self.agents:
            raise ValueError("step: the episode is over; call reset()")
        missing = [a for a in self.agents if a not in actions]
        if missing:
            raise ValueError(f"actions: no action for {missing}")
        joint = [action_index(actions[a]) for a in self.possible_agents]
        _, sparse, shaped, events = self.kitchen.step(joint, return_state=False)
        team = float(sum(sparse))
        rewards = {
            a: team + self.shaped_reward_coef * shaped[i] for i, a in enumerate(self.agents)
        }
        truncated = self.kitchen.timestep >= self.horizon
        obs = self._observations()
        terms = {a: False for a in self.agents}
        truncs = {a: truncated for a in self.agents}
        infos = {
            a: {"sparse_r": sparse[i], "shaped_r": shaped[i], "events": events[i]}
            for i, a in enumerate(self.agents)
        }
        if truncated:
            self.agents = []
        return obs, rewards, terms, truncs, infos

    def render(self):
        return render(self)
