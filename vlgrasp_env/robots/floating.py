"""A free-floating Robotiq 2F-85 carried by a world constraint: the fast default robot."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from vlgrasp_env.robots.primitive import GripperPrimitive
from vlgrasp_env.robots.robotiq import DRIVER_OPEN, Robotiq2F85

if TYPE_CHECKING:
    from vlgrasp_env.sim import Sim

#: Where the gripper waits between grasps: far above and beside the table, outside every camera's view.
PARK_POSITION = (-1.5, 0.0, 2.5)
#: Enough to carry the gripper and a held object at 50 m/s^2, too little to crush the scene.
CONSTRAINT_FORCE = 400.0


class FloatingGripper(GripperPrimitive):
    """The gripper alone, moved by changing a fixed constraint's target each step."""

    def __init__(self, sim: Sim, park_position: tuple[float, float, float] = PARK_POSITION) -> None:
        super().__init__(sim, Robotiq2F85(sim, park_position))
        self.park_position = np.asarray(park_position, dtype=np.float64)
        self._park_orientation = np.array([0.0, 0.0, 0.0, 1.0])
        self.constraint = self.sim.hold_in_world(
            self.gripper.body, tuple(self.park_position), CONSTRAINT_FORCE
        )

    def _robot_bodies(self) -> tuple[int, ...]:
        return (self.gripper.body,)

    def _teleport(self, position: NDArray[np.float64], orientation: NDArray[np.float64]) -> bool:
        self.sim.set_body_pose(self.gripper.body, position.tolist(), orientation.tolist())
        self.sim.set_body_velocity(self.gripper.body, (0, 0, 0), (0, 0, 0))
        self._command(position, orientation)
        return True

    def _command(self, position: NDArray[np.float64], orientation: NDArray[np.float64]) -> None:
        self.sim.move_hold(self.constraint, position.tolist(), orientation.tolist(), CONSTRAINT_FORCE)

    def reset(self) -> None:
        """Open the fingers and teleport to the park pose (no physics step, so nothing is disturbed)."""
        self._teleport(self.park_position, self._park_orientation)
        self.gripper.set_opening_angle(DRIVER_OPEN)

    def remove(self) -> None:
        self.sim.release(self.constraint)
        self.gripper.remove()
