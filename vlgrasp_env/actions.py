"""Reading an agent's action: the grasp index it holds, or an error that says which are valid now."""

from __future__ import annotations

from typing import Any

import numpy as np


def check_action(action: Any, k: int, k_max: int) -> int:
    """The grasp index ``action`` holds, or a ValueError that says which actions are valid now."""
    valid = (
        f"valid actions are the integers 0..{k - 1} (K = {k} grasps this step)"
        if k
        else "no grasp was proposed for this observation, so no action is valid; call reset()"
    )
    index = action_index(action)
    if index is None:
        raise ValueError(f"action {action!r} is not an integer; {valid}")
    if not 0 <= index < k:
        pad = " (a padded index, masked out by action_masks())" if k <= index < k_max else ""
        raise ValueError(f"action {index} is out of range{pad}; {valid}")
    return index


def action_index(action: Any) -> int | None:
    """The integer an action holds (a Python int of any size, a numpy integer, or a 0-d/1-element integer
    array), or None when it is not one (floats, bools, strings, other shapes)."""
    if isinstance(action, bool | np.bool_):
        return None
    if isinstance(action, int | np.integer):
        return int(action)
    arr = np.asarray(action)
    if arr.shape not in ((), (1,)):
        return None
    if arr.dtype == object:  # a Python int beyond int64 (e.g. 10**20) becomes an object array
        item = arr.reshape(()).item()
        return int(item) if isinstance(item, int) and not isinstance(item, bool) else None
    if arr.dtype == np.bool_ or not np.issubdtype(arr.dtype, np.integer):
        return None
    return int(arr.reshape(()))
