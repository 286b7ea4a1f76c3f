"""A two-player ``Kitchen`` with one chosen encoding: what the gymnasium and PettingZoo envs share."""

import numpy as np

from coach_kitchen._native import Kitchen
from coach_kitchen.vector import observation_space


class EncodedKitchen:
    """``kitchen`` plus how to encode it (``encoding``, ``dtype``) and one player's ``space``."""

    def __init__(self, layout, encoding, horizon, old_dynamics, dtype, start="fixed"):
        if encoding not in ("lossless", "featurized"):
            raise ValueError(f"encoding: {encoding!r} (expected 'lossless' or 'featurized')")
        self.kitchen = Kitchen(layout, old_dynamics=old_dynamics, horizon=int(horizon), start=start)
        if self.kitchen.num_players != 2:
            raise ValueError(f"layout {layout}: {self.kitchen.num_players} players (needs 2)")
        self.encoding = encoding
        self.dtype = np.dtype(dtype).type
        if self.dtype is np.uint8 and encoding != "lossless":
            raise ValueError("dtype: uint8 is only for the lossless encoding")
        self.horizon = int(horizon)
        self.space = observation_space(
            encoding, self.encode().shape[1:], self.dtype, self.kitchen.obs_bound
        )

    def encode(self):
        """Both players' encodings of the current state, ``[2, ...]``."""
        if self.encoding == "lossless":
            return self.kitchen.lossless(np.dtype(self.dtype).name)
        return self.kitchen.featurize()


def setup(
    env, layout, encoding, horizon, old_dynamics, dtype, shaped_reward_coef, render_mode, start="fixed"
):
    """Sets what both envs hold: the encoded kitchen, its settings and the render mode."""
    if render_mode not in (None, *env.metadata["render_modes"]):
        raise ValueError(
            f"render_mode: {render_mode!r} (expected None or one of {env.metadata['render_modes']})"
        )
    env._encoded = EncodedKitchen(layout, encoding, horizon, old_dynamics, dtype, start)
    env.kitchen = env._encoded.kitchen
    env.encoding = encoding
    env.dtype = env._encoded.dtype
    env.horizon = int(horizon)
    env.shaped_reward_coef = float(shaped_reward_coef)
    env.render_mode = render_mode


def render(env):
    """What ``env.render()`` returns for its ``render_mode``: ASCII text (players 0 and 1) or an
    RGB ``[H, W, 3]`` uint8 image drawn like the web client's canvas."""
    if env.render_mode == "ansi":
        return env.kitchen.render()
    if env.render_mode == "rgb_array":
        return env.kitchen.render_rgb()
    return None
