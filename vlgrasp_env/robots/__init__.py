"""Robots that execute grasps: a floating Robotiq 2F-85 and a UR5e arm with the same gripper."""

from vlgrasp_env.robots.base import GraspOutcome, GraspPrimitive

__all__ = ["GraspOutcome", "GraspPrimitive"]
