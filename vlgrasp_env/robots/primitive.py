"""The grasp sequence shared by every robot: pre-grasp, descend, close, lift, decide.

Robots differ only in how the gripper base is teleported and driven towards a pose (a constraint for the
floating gripper, inverse kinematics for the arm); the sequence, its step bounds and the success test are
written once here, so the two robots can only disagree where their motion really differs.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from vlgrasp_env.fixed_order import vector_dot, vector_norm
from vlgrasp_env.robots.base import GraspOutcome, as_vector
from vlgrasp_env.robots.motion import trapezoid_profile
from vlgrasp_env.robots.robotiq import (
    CLOSE_VELOCITY,
    DRIVER_CLOSED,
    HOLD_VELOCITY,
    Robotiq2F85,
)
from vlgrasp_env.sim.physics import TIME_STEP
from vlgrasp_env.sim.transforms import rotation_matrix

if TYPE_CHECKING:
    from vlgrasp_env.sim import Sim

#: Clearance added to the requested width on each side before the approach; less margin snags.
OPEN_MARGIN = 0.012
#: The pre-grasp pose sits this far back along the approach axis.
PREGRASP_DISTANCE = 0.06
DESCEND_SPEED = 1.0
DESCEND_ACCEL = 20.0
#: The constraint-driven base trails its target by about 15 mm at full speed; much more means blocked.
BLOCKED_LAG = 0.025
#: After the descent schedule, wait (at most SETTLE_STEPS) until the base is this close to the target.
ARRIVED_LAG = 0.002
LIFT_HEIGHT = 0.16
#: The lift's top speed (m/s) and acceleration (m/s^2), about what a UR5e's tool does. The pads must hold
#: m (g + a): at 50 m/s^2 (the first profile) held objects slipped out, and 54% of the
#: oracle's attempts in random stage-II piles lifted nothing; at 2 m/s^2, 13% (benchmarks.clutter_grasps
#: at commit 6c55895, before the grip force below and the proposer's third round).
LIFT_SPEED = 0.3
LIFT_ACCEL = 2.0
#: Grip force (N, on the weaker pad) held during the lift: below it the driver keeps closing at the hold
#: speed, above it the driver holds its angle. An unbounded squeeze (the driver closing until the lift
#: ends) rolls round objects out between the pads; with the bound the top-10 grasps of single objects lift
#: 89% instead of 80%, and the racquetball (27%) and the pear (40%) leave the ten weakest objects
#: (benchmarks.grasp_quality). Holding the angle from the start of the lift instead lets the grip go slack
#: in a pile, where the object drags against its neighbours.
GRIP_FORCE = 20.0
#: Step bounds of the phases that end on a condition rather than a schedule.
MAX_CLOSE_STEPS = 60
HOLD_STEPS = 4
SETTLE_STEPS = 6
#: Normal force (N) on both pads that counts as touching the object.
CONTACT_FORCE = 1.0
#: A body counts as lifted once it has risen this fraction of the lift height.
LIFTED_FRACTION = 0.5
#: During the lift the pads are checked every this many steps; an attempt in which no object touches a
#: pad at two checks in a row has dropped (or never held) its object and ends there, since what is not
#: between the pads cannot be reported held at the end (``benchmarks.early_exit`` compares outcomes with
#: and without this on the same saved states).
DROP_CHECK_STEPS = 6

Pose = tuple[NDArray[np.float64], NDArray[np.float64]]


def max_grasp_steps() -> int:
    """Upper bound on the physics steps of one attempt, whatever happens (the sum of every phase's bound)."""
    descend = len(trapezoid_profile(PREGRASP_DISTANCE, DESCEND_SPEED, DESCEND_ACCEL, TIME_STEP))
    lift = len(trapezoid_profile(LIFT_HEIGHT, LIFT_SPEED, LIFT_ACCEL, TIME_STEP))
    return descend + SETTLE_STEPS + MAX_CLOSE_STEPS + HOLD_STEPS + lift + SETTLE_STEPS


def validate_grasp(position: ArrayLike, quaternion: ArrayLike, width: float) -> tuple[Pose, float]:
    """Check a grasp request; returns (position, unit quaternion) and the width, or raises ValueError."""
    pos = as_vector(position, 3, "position")
    quat = as_vector(quaternion, 4, "quaternion (x, y, z, w)")
    norm = vector_norm(quat)
    if norm < 1e-6:
        raise ValueError(f"quaternion (x, y, z, w) must be non-zero, got {quaternion!r}")
    w = float(width)
    if not np.isfinite(w) or w < 0.0:
        raise ValueError(f"width must be a finite, non-negative number of metres, got {width!r}")
    return (pos, quat / norm), w


def approach_axis(quaternion: NDArray[np.float64]) -> NDArray[np.float64]:
    """The grasp frame's z axis in the world (see :mod:`vlgrasp_env.grasping.base`)."""
    m = rotation_matrix(quaternion.tolist())
    return np.asarray(m[:, 2], dtype=np.float64)


class GripperPrimitive(ABC):
    """A Robotiq 2F-85 that executes grasps; subclasses say how its base is moved."""

    #: Called with the phase name ("pre-grasp", "descended", "closed", "lifted") during a grasp; for
    #: figures and videos only (it must not touch the simulation).
    on_phase: Callable[[str], None] | None = None
    #: End an attempt as soon as no object is between the pads (nothing closed on, or dropped in the
    #: lift), instead of lifting an empty gripper to the top; False plays every phase to its end.
    early_exit: bool = True

    def __init__(self, sim: Sim, gripper: Robotiq2F85) -> None:
        self.sim = sim
        self.gripper = gripper

    # -- robot-specific motion ------------------------------------------------------------------------
    @abstractmethod
    def _teleport(self, position: NDArray[np.float64], orientation: NDArray[np.float64]) -> bool:
        """Put the gripper base at a pose instantly (no physics); False if the robot cannot reach it."""

    @abstractmethod
    def _command(self, position: NDArray[np.float64], orientation: NDArray[np.float64]) -> None:
        """Drive the gripper base towards a pose during the next physics step."""

    @abstractmethod
    def _robot_bodies(self) -> tuple[int, ...]:
        """Every body id that belongs to the robot (excluded from collision checks)."""

    def _base_position(self) -> NDArray[np.float64]:
        pos, _ = self.sim.body_pose(self.gripper.body)
        return np.asarray(pos, dtype=np.float64)

    # -- shared sequence ------------------------------------------------------------------------------
    def _step(self) -> None:
        self.gripper.couple()
        self.sim.step()

    def _checked_parts(self) -> list[tuple[int, int | None]]:
        """(body, link) pairs that must not overlap the scene at the pre-grasp; None means every link."""
        return [(body, None) for body in self._robot_bodies()]

    def _in_collision(self) -> bool:
        """Whether the robot overlaps anything else right now (checked before any physics step)."""
        own = set(self._robot_bodies())
        for other in self.sim.body_ids():
            if other in own:
                continue
            for body, link in self._checked_parts():
                if self.sim.overlaps(body, other, link):
                    return True
        return False

    def execute_grasp(
        self, position: ArrayLike, quaternion: ArrayLike, width: float, object_bodies: list[int]
    ) -> GraspOutcome:
        """Pre-grasp, descend, close, lift, then report the body held between the pads (if any).

        The gripper stays at the lift pose holding what it grasped: the caller removes that body and then
        calls :meth:`reset`. Every phase is bounded in physics steps.
        """
        (pos, quat), width = validate_grasp(position, quaternion, width)
        g = self.gripper
        approach = approach_axis(quat)
        open_angle = g.angle_for_gap(min(width + 2.0 * OPEN_MARGIN, g.max_opening))
        depth = g.pad_depth(g.angle_for_gap(width))
        grasp_base = pos - approach * depth
        pre_base = grasp_base - approach * PREGRASP_DISTANCE
        start_z = {b: self.sim.body_pose(b)[0][2] for b in object_bodies}

        g.set_opening_angle(open_angle)
        if not self._teleport(pre_base, quat):
            self.reset()
            return GraspOutcome(None, 0, "unreachable")
        if self._in_collision():
            self.reset()
            return GraspOutcome(None, 0, "collision")

        self._phase("pre-grasp")
        steps = 0
        # descend along the approach axis
        blocked = False
        for s in trapezoid_profile(PREGRASP_DISTANCE, DESCEND_SPEED, DESCEND_ACCEL, TIME_STEP):
            target = pre_base + approach * s
            self._command(target, quat)
            self._step()
            steps += 1
            if vector_dot(target - self._base_position(), approach) > BLOCKED_LAG:
                blocked = True
                break
        for _ in range(0 if blocked else SETTLE_STEPS):
            if vector_dot(grasp_base - self._base_position(), approach) < ARRIVED_LAG:
                break
            self._step()
            steps += 1
        self._phase("descended")
        # close until both pads press on something or the fingers stop
        g.drive(DRIVER_CLOSED, CLOSE_VELOCITY)
        for i in range(MAX_CLOSE_STEPS):
            self._step()
            steps += 1
            forces = [g.pad_contact_force(link) for link in g.pad_links]
            if min(forces) > CONTACT_FORCE:
                break
            if i > 3 and abs(g.driver_velocity()) < 0.05:
                break
        g.drive(DRIVER_CLOSED, HOLD_VELOCITY)
        for _ in range(HOLD_STEPS):
            self._step()
            steps += 1
        touching_after_close = tuple(sorted(g.bodies_touching_pads().items()))
        self._phase("closed")
        objects = set(object_bodies)
        if self.early_exit and not objects & {body for body, _ in touching_after_close}:
            self._phase("lifted")  # closed on nothing: an empty gripper would lift nothing
            return GraspOutcome(None, steps, "empty", blocked, touching_after_close)
        # lift straight up in the world
        held_pos = self._base_position()
        misses = 0
        for i, s in enumerate(trapezoid_profile(LIFT_HEIGHT, LIFT_SPEED, LIFT_ACCEL, TIME_STEP)):
            self._command(held_pos + np.array([0.0, 0.0, s]), quat)
            self._regulate_grip()
            self._step()
            steps += 1
            if self.early_exit and (i + 1) % DROP_CHECK_STEPS == 0:
                misses = 0 if objects & set(g.bodies_touching_pads()) else misses + 1
                if misses >= 2:
                    self._phase("lifted")  # dropped: nothing between the pads any more
                    return GraspOutcome(None, steps, "empty", blocked, touching_after_close)
        for _ in range(SETTLE_STEPS):
            self._regulate_grip()
            self._step()
            steps += 1
        self._phase("lifted")
        held = self._held_body(object_bodies, start_z)
        reason = "grasped" if held is not None else "empty"
        return GraspOutcome(held, steps, reason, blocked, touching_after_close)

    def _regulate_grip(self) -> None:
        """Squeeze while the weaker pad presses less than GRIP_FORCE, else hold the driver where it is."""
        g = self.gripper
        force = min(g.pad_contact_force(link) for link in g.pad_links)
        g.drive(g.driver_angle() if force > GRIP_FORCE else DRIVER_CLOSED, HOLD_VELOCITY)

    def _phase(self, name: str) -> None:
        if self.on_phase is not None:
            self.on_phase(name)

    def _held_body(self, object_bodies: list[int], start_z: dict[int, float]) -> int | None:
        """The body touching the pads that rose with the gripper; the one touching both pads wins ties."""
        touching = self.gripper.bodies_touching_pads()
        best: tuple[int, float, int] | None = None
        for body in object_bodies:
            pads = touching.get(body, 0)
            if pads == 0:
                continue
            z = self.sim.body_pose(body)[0][2]
            rise = z - start_z[body]
            if rise < LIFTED_FRACTION * LIFT_HEIGHT:
                continue
            key = (pads, rise, body)
            if best is None or key[:2] > best[:2]:
                best = key
        return None if best is None else best[2]

    @abstractmethod
    def reset(self) -> None:
        """Open the fingers and move the robot out of the cameras' view."""

    @abstractmethod
    def remove(self) -> None:
        """Remove the robot's bodies."""
