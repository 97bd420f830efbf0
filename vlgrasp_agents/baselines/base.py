"""What a policy on the native (variable-size) observation looks like, for evaluation and baselines.

Learned agents work on the padded, encoded observation (SB3 style); baselines and scripted policies are
easier to read on the native one. Both are driven by :func:`vlgrasp_agents.evaluation.evaluate` through
this small protocol.
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray


@runtime_checkable
class NativePolicy(Protocol):
    """Chooses a grasp index from a native observation and the env's action mask."""

    def reset(self, seed: int | None = None) -> None:
        """Called at the start of every episode (re-seeds any randomness)."""
        ...

    def act(self, observation: dict[str, Any], action_mask: NDArray[np.bool_]) -> int:
        """Return an index i with ``action_mask[i]`` true."""
        ...


def valid_indices(action_mask: NDArray[np.bool_]) -> NDArray[np.int64]:
    """Indices of the valid grasps; raises if there are none (the env truncates before that happens)."""
    indices = np.flatnonzero(np.asarray(action_mask, dtype=bool))
    if indices.size == 0:
        raise ValueError("the action mask has no valid grasp: nothing to choose from")
    return indices


class RandomPolicy:
    """A uniformly random valid grasp: the chance floor of every table."""

    def __init__(self, seed: int = 0) -> None:
        self._seed = seed
        self._rng = np.random.default_rng(seed)

    def reset(self, seed: int | None = None) -> None:
        self._rng = np.random.default_rng(self._seed if seed is None else seed)

    def act(self, observation: dict[str, Any], action_mask: NDArray[np.bool_]) -> int:
        return int(self._rng.choice(valid_indices(action_mask)))
