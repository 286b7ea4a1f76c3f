"""Conversions between coach and the reference ``overcooked_ai`` (imported only when asked for)."""

from coach_kitchen._native import EVENT_NAMES, Kitchen

_ACTIONS = [(0, -1), (0, 1), (1, 0), (-1, 0), (0, 0), "interact"]


def action_index(action):
    """The index 0-5 (the reference's ``Action.INDEX_TO_ACTION`` order) of an action in any form."""
    if isinstance(action, str):
        name = action.lower()
        if name == "interact":
            return 5
        if name == "stay":
            return 4
    elif not isinstance(action, bool):
        try:
            i = int(action)
        except (TypeError, ValueError):
            i = None
        if i is not None and not isinstance(action, (tuple, list)):
            if 0 <= i < 6:
                return i
            raise ValueError(f"action index {i} is not in 0-5")
        try:
            t = tuple(int(x) for x in action)
        except (TypeError, ValueError):
            t = None
        if t in _ACTIONS:
            return _ACTIONS.index(t)
    raise ValueError(f"unknown action {action!r} (expected an index 0-5, (dx, dy) or 'interact')")


def events_from_bits(bits):
    """Event names in an events bitset (as ``VectorKitchen.events`` holds, bit k = EVENT_NAMES[k])."""
    bits = int(bits)
    return [name for k, name in enumerate(EVENT_NAMES) if bits >> k & 1]


def to_overcooked_ai(kitchen):
    """The kitchen's current state as an ``overcooked_ai_py`` ``OvercookedState``."""
    return kitchen.to_overcooked_ai()


def from_overcooked_ai(state, kitchen=None, layout=None, old_dynamics=None):
    """Reads an ``OvercookedState`` into ``kitchen`` (or a new ``Kitchen`` of ``layout``) and returns
    the kitchen."""
    if kitchen is None:
        if layout is None:
            raise ValueError("from_overcooked_ai: give a kitchen or a layout")
        kitchen = Kitchen(layout, old_dynamics=old_dynamics)
    kitchen.from_overcooked_ai(state)
    return kitchen


__all__ = ["action_index", "events_from_bits", "to_overcooked_ai", "from_overcooked_ai"]
