"""Grasp candidates: the proposer protocol, the analytic antipodal proposer and box-grasp assignment."""

from vlgrasp_env.grasping.antipodal import AntipodalGraspProposer
from vlgrasp_env.grasping.assignment import (
    ASSIGNMENT_RADIUS,
    assign_grasps_by_owner,
    assign_grasps_to_boxes,
    grasp_owners,
)
from vlgrasp_env.grasping.base import GraspProposer, GraspSet, PointCloud

__all__ = [
    "ASSIGNMENT_RADIUS",
    "AntipodalGraspProposer",
    "GraspProposer",
    "GraspSet",
    "PointCloud",
    "assign_grasps_by_owner",
    "assign_grasps_to_boxes",
    "grasp_owners",
]
