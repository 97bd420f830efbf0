"""Your own policy in ``vlgrasp evaluate``: a scripted baseline that takes the highest grasp.

Importing this module registers the policy ``highest``::

    vlgrasp evaluate highest --policy-module examples.highest_grasp --cases seen --runs 3

The ``--policy-module`` flag imports it in the command and in every worker process, so the registration
must happen at import time (not under ``if __name__ == "__main__"``). An installed package declares the
same factory as an entry point instead, and needs no flag::

    [project.entry-points."vlgrasp.policies"]
    highest = "examples.highest_grasp:make_highest"
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from vlgrasp_agents.registry import register_policy


class HighestGrasp:
    """The valid grasp whose centre is highest above the table: what lies on top of a pile comes first."""

    def reset(self, seed: int | None = None) -> None:
        """Nothing to re-seed: the choice is deterministic."""

    def act(self, observation: dict[str, Any], action_mask: NDArray[np.bool_]) -> int:
        grasps = np.asarray(observation["grasps"], dtype=np.float64).reshape(-1, 7)
        valid = np.flatnonzero(np.asarray(action_mask, dtype=bool)[: len(grasps)])
        return int(valid[np.argmax(grasps[valid, 2])])


def make_highest(seed: int = 0) -> HighestGrasp:
    """The registry's factory: called as ``make_highest(seed=...)``."""
    return HighestGrasp()


register_policy("highest", make_highest, overwrite=True)
