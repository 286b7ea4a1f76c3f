"""coach's exact Overcooked-AI kitchen for Python.

- ``Kitchen``: one game; ``reset(seed=...)``, ``step(joint_action)``, states as the reference's
  ``to_dict`` dicts, ``lossless()`` / ``featurize()`` encodings as numpy arrays.
- ``VectorKitchen``: N games stepped in one call, GIL released, across threads (a gymnasium
  ``VectorEnv`` when gymnasium is installed).
- ``Bot``: coach's agents (``greedy``, role bots, ``expert``, ``onnx:PATH``) acting on a state.
- ``coach_kitchen.gym.KitchenEnv``: a gymnasium ``Env`` for one learner with a partner, registered as
  ``gymnasium.make("coach/Kitchen-v0", ...)`` (``gymnasium.make_vec`` gives a ``VectorKitchen`` with
  native partners).
- ``coach_kitchen.sb3.KitchenVecEnv`` (SB3 ``VecEnv``) and ``coach_kitchen.rllib`` (RLlib
  ``MultiAgentEnv``): the training libraries on the batched path.
- ``coach_kitchen.pettingzoo.KitchenParallelEnv``: a PettingZoo ``ParallelEnv``.
- ``from_overcooked_ai`` / ``to_overcooked_ai``: conversions to and from ``overcooked_ai`` objects.
"""

from coach_kitchen._native import (
    ACTION_NAMES,
    EVENT_NAMES,
    Bot,
    Kitchen,
    bot_names,
    layout_names,
)
from coach_kitchen.convert import (
    action_index,
    events_from_bits,
    from_overcooked_ai,
    to_overcooked_ai,
)
from coach_kitchen.vector import VectorKitchen

try:
    import gymnasium as _gymnasium
except ImportError:  # the package works without gymnasium
    _gymnasium = None
if _gymnasium is not None and "coach/Kitchen-v0" not in _gymnasium.registry:
    _gymnasium.register(
        id="coach/Kitchen-v0",
        entry_point="coach_kitchen.gym:KitchenEnv",
        vector_entry_point="coach_kitchen.vector:make_vector",
    )

__all__ = [
    "ACTION_NAMES",
    "EVENT_NAMES",
    "Bot",
    "Kitchen",
    "VectorKitchen",
    "action_index",
    "bot_names",
    "events_from_bits",
    "from_overcooked_ai",
    "layout_names",
    "to_overcooked_ai",
]
