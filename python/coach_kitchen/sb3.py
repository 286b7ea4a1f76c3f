"""Stable-Baselines3 on the fast path: ``KitchenVecEnv`` is an SB3 ``VecEnv`` over one
``VectorKitchen``, so every ``step`` of N games (and of their partner bots) is one Rust call.

- Self-play (``partner=None``): every seat is a learner. Game ``g``'s seats are SB3 envs ``2g`` and
  ``2g + 1``; each sees its own player-centric encoding and gets the team's reward.
- Learner plus partner (``partner="greedy"``, any coach agent name, ``onnx:PATH`` included): one SB3
  env per game, the learner in seat ``learner``, the partner stepped natively in the same call.

Observations are one player's encoding, ``(96,)`` featurized or ``(W, H, 26)`` lossless: the
``onnx:`` contract's input, so docs/policies.md's export recipe applies as it is. The reward is the
team's sparse reward plus ``shaped_reward_coef`` times the team's shaped reward, to which
``cook_reward`` (default 0) adds that much per full pot the team began cooking (the kitchen counts
them, ``VectorKitchen.cook_starts``; no reference event names it, and under the new dynamics the
reference's shaping gives nothing for it). ``shaped_events`` (``{event name: weight}``, default
None) replaces the kitchen's shaped reward by the weighted count of the team's events of those names
(``EVENT_NAMES``) at each step, e.g. ``{"potting_onion": 3}`` pays for onions put in pots and nothing
for soup or dish pickups (under the new dynamics a pot with one onion can be cooked, and its soup
picked up for the reference's shaping, though it is worth nothing). Autoreset is SB3's
(same step): a finished game's info holds ``terminal_observation``, ``TimeLimit.truncated`` and
``episode`` (``r`` the team's sparse return, ``l`` its length), which SB3's logger reads as it reads
``VecMonitor``'s.
"""

import numpy as np
from gymnasium import spaces
from stable_baselines3.common.vec_env.base_vec_env import VecEnv

from coach_kitchen._onnx_export import write_logits
from coach_kitchen.vector import VectorKitchen


class KitchenVecEnv(VecEnv):
    """``num_games`` kitchens of ``layout`` as ``num_games * seats`` SB3 envs (2 seats in
    self-play, 1 with a partner)."""

    def __init__(
        self,
        layout="cramped_room",
        num_games=8,
        partner=None,
        encoding="featurized",
        learner=0,
        horizon=400,
        threads=1,
        shaped_reward_coef=0.0,
        start="fixed",
        dtype=None,
        old_dynamics=None,
        cook_reward=0.0,
        shaped_events=None,
    ):
        self.cook_reward = float(cook_reward)
        self.shaped_events = _event_weights(shaped_events)
        self.kitchen = VectorKitchen(
            layout,
            int(num_games),
            encoding=encoding,
            threads=threads,
            horizon=horizon,
            old_dynamics=old_dynamics,
            dtype=dtype,
            partner=partner,
            learner=learner,
            start=start,
            cook_starts=bool(cook_reward),
        )
        if encoding is None:
            raise ValueError("encoding: a learner needs observations ('featurized' or 'lossless')")
        self.num_games = int(num_games)
        self.seats = 1 if partner is not None else 2
        self.shaped_reward_coef = float(shaped_reward_coef)
        self.render_mode = None
        n = self.num_games * self.seats
        super().__init__(n, self.kitchen.single_player_observation_space, spaces.Discrete(6))
        self._actions = None
        self._returns = np.zeros(n)
        self._lengths = np.zeros(n, dtype=np.int64)

    def _flat(self, obs):
        """``[games, seats?, ...]`` as ``[envs, ...]``, copied (the kitchen reuses its buffers)."""
        return obs.reshape((self.num_envs,) + obs.shape[1 + (self.seats == 2):]).copy()

    def reset(self):
        seeds = None
        if self._seeds[0] is not None:
            seeds = [int(self._seeds[g * self.seats]) for g in range(self.num_games)]
        obs, _ = self.kitchen.reset(seed=seeds)
        self._reset_seeds()
        self._reset_options()
        self._returns[:] = 0
        self._lengths[:] = 0
        return self._flat(obs)

    def step_async(self, actions):
        self._actions = actions

    def step_wait(self):
        a = np.asarray(self._actions, dtype=np.int64).reshape(
            (self.num_games, 2) if self.seats == 2 else (self.num_games,)
        )
        obs, team, term, trunc, info = self.kitchen.step(a)
        reward = team.astype(np.float64)
        if self.shaped_reward_coef:
            if self.shaped_events is None:
                shaped = info["shaped_r_by_agent"].sum(axis=1)
            else:
                bits = np.asarray(self.kitchen.events, dtype=np.uint32)
                shaped = np.zeros(self.num_games)
                for k, w in self.shaped_events:
                    shaped += w * ((bits >> np.uint32(k)) & np.uint32(1)).sum(axis=1)
            if self.cook_reward:
                shaped = shaped + self.cook_reward * self.kitchen.cook_starts
            reward = reward + self.shaped_reward_coef * shaped
        rewards = np.repeat(reward, self.seats).astype(np.float32)
        truncs = np.repeat(trunc, self.seats)
        dones = truncs | np.repeat(term, self.seats)
        self._returns += np.repeat(team, self.seats)
        self._lengths += 1
        infos = [{} for _ in range(self.num_envs)]
        if dones.any():
            terminal = self._flat(obs)
            obs = self.kitchen.reset_ended()
            for i in np.flatnonzero(dones):
                infos[i] = {
                    "terminal_observation": terminal[i],
                    "TimeLimit.truncated": bool(truncs[i]),
                    "episode": {"r": float(self._returns[i]), "l": int(self._lengths[i])},
                }
            self._returns[dones] = 0
            self._lengths[dones] = 0
        return self._flat(obs), rewards, dones, infos

    def close(self):
        pass

    def get_attr(self, attr_name, indices=None):
        return [getattr(self, attr_name)] * len(list(self._get_indices(indices)))

    def set_attr(self, attr_name, value, indices=None):
        setattr(self, attr_name, value)

    def env_method(self, method_name, *method_args, indices=None, **method_kwargs):
        raise NotImplementedError(
            f"env_method({method_name!r}): KitchenVecEnv has no per-env objects; "
            "use its .kitchen (a VectorKitchen)"
        )

    def env_is_wrapped(self, wrapper_class, indices=None):
        return [False] * len(list(self._get_indices(indices)))




def _event_weights(weights):
    """``{event name: weight}`` as ``[(bit, weight), ...]`` (None stays None), naming an unknown
    event and the known ones."""
    if weights is None:
        return None
    from coach_kitchen import EVENT_NAMES

    out = []
    for name, w in dict(weights).items():
        if name not in EVENT_NAMES:
            known = ", ".join(EVENT_NAMES)
            raise ValueError(f"shaped_events: unknown event {name!r} (known: {known})")
        out.append((EVENT_NAMES.index(name), float(w)))
    return out


def export_onnx(model, path, encoding="featurized", obs_shape=None):
    """Writes an SB3 model's (PPO, A2C, ...) actor logits as an ONNX file in coach's ``onnx:``
    contract (docs/policies.md): input ``obs`` ``[N, ...]`` float32 with a dynamic batch axis,
    output ``logits`` ``[N, 6]``, opset 13, metadata ``coach.encoding``. Returns ``path``."""
    return write_logits(
        lambda policy, obs: policy.get_distribution(obs).distribution.logits,
        model.policy, obs_shape or model.observation_space.shape, path, encoding, "policy",
    )


__all__ = ["KitchenVecEnv", "export_onnx"]
