"""Robots that execute grasps: a floating Robotiq 2F-85 and a UR5e arm with the same gripper."""

from __future__ import annotations

from typing import Literal

from vlgrasp_env.robots.base import GraspOutcome, GraspPrimitive
from vlgrasp_env.robots.floating import FloatingGripper
from vlgrasp_env.robots.physics import TIME_STEP, configure_physics

ROBOT_KINDS = ("floating", "ur5e")


def make_robot(kind: Literal["floating", "ur5e"] | str, client: int) -> GraspPrimitive:
    """Build a robot by name in a PyBullet client; both kinds share one grasp-primitive interface."""
    if kind == "floating":
        return FloatingGripper(client)
    if kind == "ur5e":
        from vlgrasp_env.robots.ur5e import UR5eGripper

        return UR5eGripper(client)
    raise ValueError(f"unknown robot kind {kind!r}; valid kinds: {', '.join(ROBOT_KINDS)}")


__all__ = [
    "ROBOT_KINDS",
    "TIME_STEP",
    "FloatingGripper",
    "GraspOutcome",
    "GraspPrimitive",
    "configure_physics",
    "make_robot",
]
