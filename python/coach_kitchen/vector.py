"""``VectorKitchen``: N kitchens stepped in one call from Rust, as a gymnasium ``VectorEnv``.

Self-play (no ``partner``): actions are ``[N, 2]`` action indices and observations ``[N, 2, ...]``.
With ``partner="greedy"`` (any coach agent name, ``onnx:PATH`` included) a native bot per game plays
the seat that is not ``learner``, inside the same Rust call: actions are the learner's ``[N]`` and
observations ``[N, ...]``, the ``onnx:`` contract's input. Either way ``step`` returns
``(observations or None, team sparse rewards [N], terminations [N], truncations [N], infos)`` with
``infos["sparse_r_by_agent"]`` / ``["shaped_r_by_agent"]`` ``[N, 2]`` and ``infos["events"]``.
The arrays belong to the object and are overwritten by the next call (copy what you keep).
Autoreset is gymnasium's default (next step).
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


def observation_space(encoding, player_shape, dtype, bound):
    """The gymnasium ``Box`` of one player's observation; ``bound`` is the layout's finite bound on
    every value's magnitude (``obs_bound``)."""
    if dtype == np.uint8:
        return spaces.Box(0, 255, shape=tuple(player_shape), dtype=np.uint8)
    low = 0.0 if encoding == "lossless" else -float(bound)
    return spaces.Box(low, float(bound), shape=tuple(player_shape), dtype=np.float32)


def _dtype(encoding, dtype):
    if dtype is None:
        return None if encoding is None else np.float32
    return np.dtype(dtype).type


class VectorKitchen(_Base):
    """``num_envs`` kitchens of ``layout``, stepped by a pool of ``threads`` threads.

    ``encoding`` is None (no observation, the fastest), ``"lossless"`` or ``"featurized"``;
    ``dtype`` is float32 (default) or uint8 for lossless. ``partner`` (a coach agent name) makes it
    single-learner: the partner plays seat ``1 - learner`` in every game, stepped in Rust. ``start``
    is ``"fixed"`` (the layout's start state), ``"random"`` (players on random floor cells, random
    facings, seeded per game by ``reset(seed=...)``) or ``"random_objects"`` / ``"random_objects:P"``
    (also random objects, the reference's ``rnd_obj_prob_thresh`` idea with probability ``P``,
    default 0.5: onions in pots, some cooking; a dish, onion or finished soup in hand; onions and
    dishes on counters). ``cook_starts=True`` counts, per game, the full pots that began cooking at
    each step (``cook_starts``, also ``infos["cook_starts"]``).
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
        partner=None,
        learner=0,
        start="fixed",
        cook_starts=False,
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
            partner=partner,
            learner=int(learner),
            start=start,
            cook_starts=bool(cook_starts),
        )
        self.cook_starts_counted = bool(cook_starts)
        self.num_envs = int(num_envs)
        self.partner = partner
        self.learner = int(learner)
        self.start = start
        seats = () if partner is not None else (2,)
        self.encoding = encoding
        self.horizon = int(horizon)
        self.dtype = dt
        self._np_random = np.random.default_rng()
        if spaces is not None:
            if partner is None:
                self.single_action_space = spaces.MultiDiscrete([6, 6])
                self.action_space = spaces.MultiDiscrete(np.full((self.num_envs, 2), 6))
            else:
                self.single_action_space = spaces.Discrete(6)
                self.action_space = spaces.MultiDiscrete(np.full((self.num_envs,), 6))
            if encoding is None:
                self.single_observation_space = None
                self.observation_space = None
            else:
                per = observation_space(
                    encoding, self._native.player_shape, dt, self._native.obs_bound
                )
                self.single_player_observation_space = per
                self.single_observation_space = spaces.Box(
                    np.broadcast_to(per.low, seats + per.shape),
                    np.broadcast_to(per.high, seats + per.shape),
                    dtype=per.dtype,
                )
                self.observation_space = spaces.Box(
                    np.broadcast_to(per.low, (self.num_envs,) + seats + per.shape),
                    np.broadcast_to(per.high, (self.num_envs,) + seats + per.shape),
                    dtype=per.dtype,
                )

    @property
    def threads(self):
        """Threads in the stepping pool."""
        return self._native.threads

    def _infos(self):
        info = {
            "sparse_r_by_agent": self._native.sparse_rewards,
            "shaped_r_by_agent": self._native.shaped_rewards,
            "events": self._native.events,
        }
        if self.cook_starts_counted:
            info["cook_starts"] = self._native.cook_starts
        return info

    def reset(self, *, seed=None, options=None):
        """Resets every kitchen; ``seed`` (an int, game i then gets ``seed + i``, or one int per env)
        seeds ``sample_actions``, the action space, each game's partner bot and its random start
        (the kitchen's dynamics themselves are deterministic)."""
        seeds = None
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
        obs = self._native.reset(None if seeds is None else [s % 2**64 for s in seeds])
        return obs, self._infos()

    def reset_ended(self):
        """Resets only the games that ended at the last step (same-step autoreset); returns the
        observations."""
        return self._native.reset_ended()

    def sample_actions(self):
        """Uniformly random action indices (``[N, 2]``, or ``[N]`` with a partner) from the
        generator ``reset(seed=...)`` seeded."""
        shape = (self.num_envs,) if self.partner is not None else (self.num_envs, 2)
        return self._np_random.integers(0, 6, size=shape, dtype=np.int64)

    def step(self, actions):
        """Steps every kitchen by ``actions`` (``[N, 2]`` integer indices 0-5; ``[N]``, the
        learner's, with a partner)."""
        a = np.asarray(actions)
        if a.dtype.kind not in "iu":
            raise ValueError(f"actions: dtype {a.dtype}, expected integer action indices")
        if self.partner is not None:
            if a.shape != (self.num_envs,):
                raise ValueError(
                    f"actions: shape {a.shape}, expected ({self.num_envs},) (num_envs; the partner "
                    "plays the other seat)"
                )
        elif a.shape != (self.num_envs, 2):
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
    def sparse_rewards(self):
        """The last call's per-agent sparse rewards, ``[N, 2]``."""
        return self._native.sparse_rewards

    @property
    def shaped_rewards(self):
        """The last call's shaped rewards, ``[N, 2]``."""
        return self._native.shaped_rewards

    @property
    def cook_starts(self):
        """Per game, the full pots that began cooking at the last step, ``[N]`` uint32 (zeros unless
        built with ``cook_starts=True``)."""
        return self._native.cook_starts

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


def make_vector(
    num_envs=1,
    layout="cramped_room",
    partner="greedy",
    encoding="lossless",
    horizon=400,
    old_dynamics=None,
    dtype=None,
    start="fixed",
    threads=1,
    learner=0,
    render_mode=None,
    **unsupported,
):
    """``gymnasium.make_vec("coach/Kitchen-v0", num_envs=N, vectorization_mode="vector_entry_point")``:
    ``KitchenEnv``'s settings as one ``VectorKitchen`` with a native partner per game."""
    if unsupported:
        raise ValueError(
            f"coach/Kitchen-v0 vector entry point: {sorted(unsupported)} not supported "
            "(use vectorization_mode='sync' for KitchenEnv's other options)"
        )
    if render_mode is not None:
        raise ValueError("render_mode: VectorKitchen does not render (render one game with Kitchen)")
    if callable(partner):
        raise ValueError("partner: a Python callable needs KitchenEnv; the vector path takes bot names")
    if dtype is not None and np.dtype(dtype) == np.float32:
        dtype = None
    return VectorKitchen(
        layout,
        num_envs,
        encoding=encoding,
        threads=threads,
        horizon=horizon,
        old_dynamics=old_dynamics,
        dtype=dtype,
        partner=partner,
        learner=learner,
        start=start,
    )
