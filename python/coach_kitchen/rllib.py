"""Ray RLlib (new API stack) on the fast path: ``KitchenMultiAgentEnv`` is an RLlib
``MultiAgentEnv`` over one ``VectorKitchen``, so each ``step`` of its ``num_games`` games (and their
partner bots) is one Rust call, and ``register()`` names it for ``PPOConfig().environment(...)``.

Agents are ``"g{game}_p{seat}"``: in self-play (no ``partner``) both seats of every game; with
``partner="greedy"`` (any coach agent name) only the learner's seat, the partner stepped natively.
Each agent observes its own player-centric encoding (``(96,)`` featurized or ``(W, H, 26)``
lossless, the ``onnx:`` contract's input) and gets the team's sparse reward plus
``shaped_reward_coef`` times the team's shaped reward. All games start and end together (truncated
at ``horizon``), so ``__all__`` ends the env's episode. Map every agent to one policy for self-play::

    from ray.rllib.algorithms.ppo import PPOConfig
    from coach_kitchen.rllib import register
    register()
    config = (PPOConfig().environment("coach_kitchen", env_config={"layout": "cramped_room"})
              .multi_agent(policies={"shared"}, policy_mapping_fn=lambda aid, *a, **k: "shared"))

Ray schedules the env runners (on one machine or a cluster, ``ray start --head`` / ``--address``);
coach makes each runner's environment fast. ``num_envs_per_env_runner > 1`` works (RLlib then steps
several of these envs in one runner): ``reset(seed=s)`` seeds game ``g`` with ``s * num_games + g``,
so the envs RLlib seeds ``s, s + 1, ...`` never share a game's seed.
"""

import numpy as np
from gymnasium import spaces
from ray.rllib.env.multi_agent_env import MultiAgentEnv

from coach_kitchen._onnx_export import write_logits
from coach_kitchen.vector import VectorKitchen

ENV_NAME = "coach_kitchen"


class KitchenMultiAgentEnv(MultiAgentEnv):
    """``num_games`` kitchens as one multi-agent env; ``config`` keys: ``layout``, ``num_games``,
    ``partner``, ``learner``, ``encoding``, ``horizon``, ``threads``, ``shaped_reward_coef``,
    ``cook_reward`` (shaped reward per full pot the team began cooking), ``start``,
    ``old_dynamics``."""

    def __init__(self, config=None):
        super().__init__()
        c = dict(config or {})
        self.num_games = int(c.get("num_games", 1))
        partner = c.get("partner")
        self.shaped_reward_coef = float(c.get("shaped_reward_coef", 0.0))
        self.cook_reward = float(c.get("cook_reward", 0.0))
        self.kitchen = VectorKitchen(
            c.get("layout", "cramped_room"),
            self.num_games,
            encoding=c.get("encoding", "featurized"),
            threads=int(c.get("threads", 1)),
            horizon=int(c.get("horizon", 400)),
            old_dynamics=c.get("old_dynamics"),
            partner=partner,
            learner=int(c.get("learner", 0)),
            start=c.get("start", "fixed"),
            cook_starts=bool(self.cook_reward),
        )
        seats = [int(c.get("learner", 0))] if partner is not None else [0, 1]
        self._seats = seats
        self.possible_agents = [f"g{g}_p{p}" for g in range(self.num_games) for p in seats]
        self.agents = list(self.possible_agents)
        per = self.kitchen.single_player_observation_space
        self.observation_spaces = {a: per for a in self.possible_agents}
        self.action_spaces = {a: spaces.Discrete(6) for a in self.possible_agents}

    def _obs(self, obs):
        flat = obs.reshape((len(self.possible_agents),) + tuple(
            self.kitchen.single_player_observation_space.shape))
        return {a: flat[i].copy() for i, a in enumerate(self.possible_agents)}

    def reset(self, *, seed=None, options=None):
        # Game g of the env seeded s gets s * num_games + g: RLlib seeds the envs of one runner
        # s, s + 1, ..., so `s + g` would give two envs the same games.
        seeds = None
        if seed is not None:
            seeds = [int(seed) * self.num_games + g for g in range(self.num_games)]
        obs, _ = self.kitchen.reset(seed=seeds)
        self.agents = list(self.possible_agents)
        return self._obs(obs), {a: {} for a in self.agents}

    def step(self, action_dict):
        shape = (self.num_games, len(self._seats))
        a = np.full(shape, 4, dtype=np.int64)  # an agent without an action stays
        for i, agent in enumerate(self.possible_agents):
            if agent in action_dict:
                a.flat[i] = int(action_dict[agent])
        if len(self._seats) == 1:
            a = a[:, 0]
        obs, team, term, trunc, info = self.kitchen.step(a)
        reward = team.astype(np.float64)
        if self.shaped_reward_coef:
            shaped = info["shaped_r_by_agent"].sum(axis=1)
            if self.cook_reward:
                shaped = shaped + self.cook_reward * info["cook_starts"]
            reward = reward + self.shaped_reward_coef * shaped
        k = len(self._seats)
        rewards = {ag: float(reward[i // k]) for i, ag in enumerate(self.possible_agents)}
        done = bool(trunc.all() or term.all())
        terms = {ag: bool(term[i // k]) for i, ag in enumerate(self.possible_agents)}
        truncs = {ag: bool(trunc[i // k]) for i, ag in enumerate(self.possible_agents)}
        terms["__all__"] = bool(term.all())
        truncs["__all__"] = done and not terms["__all__"]
        sparse = info["sparse_r_by_agent"]
        seat = [int(ag.rsplit("_p", 1)[1]) for ag in self.possible_agents]
        infos = {
            ag: {"sparse_r": float(sparse[i // k, seat[i]])}
            for i, ag in enumerate(self.possible_agents)
        }
        if done:
            self.agents = []
        return self._obs(obs), rewards, terms, truncs, infos


def register(name=ENV_NAME):
    """Registers ``KitchenMultiAgentEnv`` with Ray Tune under ``name``; returns the name."""
    from ray.tune.registry import register_env

    register_env(name, lambda config: KitchenMultiAgentEnv(config))
    return name


def export_onnx(module, path, obs_shape=(96,), encoding="featurized"):
    """Writes a torch RLModule's (``algo.get_module("shared")``) action logits as an ONNX file in
    coach's ``onnx:`` contract (docs/policies.md): input ``obs`` ``[N, *obs_shape]`` float32 with a
    dynamic batch axis, output ``logits`` ``[N, 6]``, opset 13, metadata ``coach.encoding``.
    Returns ``path``."""
    return write_logits(
        lambda m, obs: m.forward_inference({"obs": obs})["action_dist_inputs"],
        module, obs_shape, path, encoding, "module",
    )


__all__ = ["ENV_NAME", "KitchenMultiAgentEnv", "export_onnx", "register"]
