"""Grasp candidates: the proposer protocol, the analytic antipodal proposer and box-grasp assignment."""

from vlgrasp_env.grasping.base import GraspProposer, GraspSet, PointCloud

__all__ = ["GraspProposer", "GraspSet", "PointCloud"]
