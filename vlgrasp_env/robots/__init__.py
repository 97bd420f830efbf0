"""Robots that execute grasps: a floating Robotiq 2F-85 and a UR5e arm with the same gripper."""

from __future__ import annotations

from typing import TYPE_CHECKING, Literal

from vlgrasp_env.robots.base import GraspOutcome, GraspPrimitive
from vlgrasp_env.robots.floating import FloatingGripper
from vlgrasp_env.sim.physics import TIME_STEP

if TYPE_CHECKING:
    from vlgrasp_env.sim import Sim

ROBOT_KINDS = ("floating", "ur5e")


def make_robot(kind: Literal["floating", "ur5e"] | str, sim: Sim) -> GraspPrimitive:
    """Build a robot by name in a :class:`~vlgrasp_env.sim.Sim`; both kinds share one grasp interface."""
    if kind == "floating":
        return FloatingGripper(sim)
    if kind == "ur5e":
        from vlgrasp_env.robots.ur5e import UR5eGripper

        return UR5eGripper(sim)
    raise ValueError(f"unknown robot kind {kind!r}; valid kinds: {', '.join(ROBOT_KINDS)}")


__all__ = [
    "ROBOT_KINDS",
    "TIME_STEP",
    "FloatingGripper",
    "GraspOutcome",
    "GraspPrimitive",
    "make_robot",
]
