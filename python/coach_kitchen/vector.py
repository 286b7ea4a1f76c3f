"""``VectorKitchen``: N kitchens stepped in one call from Rust, as a gymnasium ``VectorEnv``.

Actions are an ``[N, 2]`` integer array of action indices. ``step`` returns
``(observations [N, 2, ...] or None, sparse rewards [N, 2], terminations [N], truncations [N], infos)``
with the shaped rewards and event bitsets in ``infos``. The arrays belong to the object and are
overwritten by the next call (copy what you keep). Autoreset is gymnasium's default (next step).
"""

import numpy as np

from coach_kitchen import _native

try:
    import gymnasium
    from gymnasium import spaces
    from gymnasium.vector import VectorEnv as _Base

    try:
        from gymnasium.vector import AutoresetMode

        _NEXT_STEP = AutoresetMode.NEXT_STEP
    except ImportError:  # gymnasium < 1.1
        _NEXT_STEP = "NextStep"
except ImportError:  # the package works without gymnasium, minus the spaces
    gymnasium = None
    spaces = None
    _Base = object
    _NEXT_STEP = "NextStep"


def observation_space(encoding, player_shape, dtype):
    """The gymnasium ``Box`` of one player's observation."""
    if dtype == np.uint8:
        return spaces.Box(0, 255, shape=tuple(player_shape), dtype=np.uint8)
    low = 0.0 if encoding == "lossless" else -np.inf
    return spaces.Box(low, np.inf, shape=tuple(player_shape), dtype=np.float32)


def _dtype(encoding, dtype):
    if dtype is None:
        return None if encoding is None else np.float32
    return np.dtype(dtype).type


class VectorKitchen(_Base):
    """``num_envs`` kitchens of ``layout``, stepped by a pool of ``threads`` threads.

    ``encoding`` is None (no observation, the fastest), ``"lossless"`` or ``"featurized"``;
    ``dtype`` is float32 (default) or uint8 for lossless.
    """

    metadata = {"autoreset_mode": _NEXT_STEP, "render_modes": []}

    def __init__(
        self,
        layout,
        num_envs,
        encoding=None,
        threads=1,
        horizon=400,
        old_dynamics=None,
        dtype=None,
        num_pots=2,
    ):
        dt = _dtype(encoding, dtype)
        self._native = _native.VectorKitchen(
            layout,
            int(num_envs),
            encoding=encoding,
            horizon=int(horizon),
            threads=int(threads),
            old_dynamics=old_dynamics,
            dtype=None if dt is None else np.dtype(dt).name,
            num_pots=int(num_pots),
        )
        self.num_envs = int(num_envs)
        self.encoding = encoding
        self.horizon = int(horizon)
        self.dtype = dt
        self._np_random = np.random.default_rng()
        if spaces is not None:
            self.single_action_space = spaces.MultiDiscrete([6, 6])
            self.action_space = spaces.MultiDiscrete(np.full((self.num_envs, 2), 6))
            if encoding is None:
                self.single_observation_space = None
                self.observation_space = None
            else:
                per = observation_space(encoding, self._native.player_shape, dt)
                self.single_observation_space = spaces.Box(
                    np.broadcast_to(per.low, (2,) + per.shape),
                    np.broadcast_to(per.high, (2,) + per.shape),
                    dtype=per.dtype,
                )
                self.observation_space = spaces.Box(
                    np.broadcast_to(per.low, (self.num_envs, 2) + per.shape),
                    np.broadcast_to(per.high, (self.num_envs, 2) + per.shape),
                    dtype=per.dtype,
                )

    @property
    def threads(self):
        """Threads in the stepping pool."""
        return self._native.threads

    def _infos(self):
        return {
            "shaped_r_by_agent": self._native.shaped_rewards,
            "events": self._native.events,
        }

    def reset(self, *, seed=None, options=None):
        """Resets every kitchen; ``seed`` (an int or one int per env) seeds ``sample_actions`` and
        the action space (the kitchen's dynamics themselves are deterministic)."""
        if seed is not None:
            if np.ndim(seed) == 0:
                seeds = [int(seed) + i for i in range(self.num_envs)]
            else:
                seeds = [int(s) for s in seed]
                if len(seeds) != self.num_envs:
                    raise ValueError(f"seed: {len(seeds)} seeds for {self.num_envs} envs")
            self._np_random = np.random.default_rng(np.random.SeedSequence(seeds))
            if spaces is not None:
                self.action_space.seed(seeds[0])
                self.single_action_space.seed(seeds[0])
        obs = self._native.reset()
        return obs, self._infos()

    def sample_actions(self):
        """Uniformly random ``[N, 2]`` action indices from the generator ``reset(seed=...)`` seeded."""
        return self._np_random.integers(0, 6, size=(self.num_envs, 2), dtype=np.int64)

    def step(self, actions):
        """Steps every kitchen by ``actions`` (``[N, 2]`` integer indices 0-5)."""
        a = np.asarray(actions)
        if a.dtype.kind not in "iu":
            raise ValueError(f"actions: dtype {a.dtype}, expected integer action indices")
        if a.shape != (self.num_envs, 2):
            raise ValueError(
                f"actions: shape {a.shape}, expected ({self.num_envs}, 2) (num_envs, players)"
            )
        a = np.ascontiguousarray(a, dtype=np.int64)
        obs, rewards, terminated, truncated = self._native.step(a)
        return obs, rewards, terminated, truncated, self._infos()

    def state(self, i):
        """Kitchen ``i``'s state in the reference's ``to_dict`` form."""
        return self._native.state(i)

    def set_state(self, i, state):
        """Replaces kitchen ``i``'s state with a ``to_dict`` dict."""
        self._native.set_state(i, state)

    @property
    def shaped_rewards(self):
        """The last call's shaped rewards, ``[N, 2]``."""
        return self._native.shaped_rewards

    @property
    def events(self):
        """The last call's events, ``[N, 2]`` uint32 bitsets (see ``events_from_bits``)."""
        return self._native.events

    @property
    def timesteps(self):
        """Each kitchen's timestep."""
        return np.asarray(self._native.timesteps)

    def close(self, **kwargs):
        """Nothing to release (the pool goes with the object)."""
