"""One grasp-primitive interface for every robot (floating gripper, UR5e arm).

A primitive executes: pre-grasp along the approach axis, descend, close, lift, then decides which object
(if any) was lifted clear of the table between the fingers. Every wait inside it is bounded in simulated
steps, never in wall-clock time.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike


@dataclass(frozen=True)
class GraspOutcome:
    """What one grasp attempt did."""

    #: PyBullet body id of the object held after the lift, or None.
    grasped_body: int | None
    #: Physics steps the attempt took (for the speed benchmark).
    physics_steps: int
    #: Why it ended, for logs: "grasped", "empty", "unreachable", "collision", ...
    reason: str = ""
    #: Diagnostics (they never change what happens): whether the descent stopped early against something,
    #: and which bodies touched how many pads (1 or 2) once the fingers had closed, as (body, pads) pairs.
    blocked: bool = False
    touching_after_close: tuple[tuple[int, int], ...] = field(default=())


class GraspPrimitive(Protocol):
    """A robot that can attempt a grasp given in the convention of :mod:`vlgrasp_env.grasping.base`."""

    #: End an attempt once its outcome is decided empty (see ``GripperPrimitive.early_exit``).
    early_exit: bool
    #: Called with each phase's name during a grasp (figures and videos; it must not touch the world).
    on_phase: Callable[[str], None] | None

    def execute_grasp(
        self, position: ArrayLike, quaternion: ArrayLike, width: float, object_bodies: list[int]
    ) -> GraspOutcome:
        """Attempt one grasp; ``object_bodies`` are the candidate objects that may be picked up."""
        ...

    def reset(self) -> None:
        """Move the robot to its home pose, out of the cameras' view."""
        ...

    def remove(self) -> None:
        """Remove the robot's bodies from the simulation."""
        ...


def as_vector(values: ArrayLike, size: int, name: str) -> np.ndarray:
    """Validate a pose component so bad inputs fail with a message, not deep inside PyBullet."""
    vec = np.asarray(values, dtype=np.float64).reshape(-1)
    if vec.shape != (size,) or not np.all(np.isfinite(vec)):
        raise ValueError(f"{name} must be {size} finite numbers, got {values!r}")
    return vec
