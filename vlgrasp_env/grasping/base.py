"""Grasp candidates and the protocol every grasp proposer implements.

Grasp frame convention (the single place it is defined; ``docs/grasp_frame.png`` draws it):

- origin: the point midway between the two finger pads, at the pads' centre depth, i.e. where the object
  is held. It is *not* the gripper base or the fingertip ends.
- z axis: the approach direction, pointing from the gripper towards the object (a top-down grasp has
  z = (0, 0, -1) in the world).
- x axis: the closing direction, the line along which the two pads move towards each other.
- y axis: z cross x, completing a right-handed orthonormal frame.

Quaternions are (x, y, z, w), PyBullet's order. ``width`` is the opening the fingers need to pass around
the object at the grasp (metres, without the clearance margin the executor adds).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from vlgrasp_env.workspace import DEFAULT_WORKSPACE, Workspace


@dataclass(frozen=True)
class PointCloud:
    """A scene point cloud in the world frame.

    ``object_ids`` (optional) carries the segmentation id each point came from. Proposers must work without
    it (a bare depth sensor has none); the antipodal proposer uses it, where present, to give every object
    samples and a place in the ranking, and the benchmarks use it to check coverage.
    """

    points: NDArray[np.float64]
    normals: NDArray[np.float64] | None = None
    object_ids: NDArray[np.int64] | None = None
    #: Camera positions (C, 3) the points were seen from; lets a proposer orient normals outwards.
    viewpoints: NDArray[np.float64] | None = None

    def __len__(self) -> int:
        return int(self.points.shape[0])


@dataclass(frozen=True)
class GraspSet:
    """K grasp candidates; row i of every array describes grasp i. K may be zero."""

    positions: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 3)))
    quaternions: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 4)))
    widths: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    scores: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))

    def __post_init__(self) -> None:
        k = self.positions.shape[0]
        shapes = {
            "positions": (self.positions.shape, (k, 3)),
            "quaternions": (self.quaternions.shape, (k, 4)),
            "widths": (self.widths.shape, (k,)),
            "scores": (self.scores.shape, (k,)),
        }
        for name, (got, want) in shapes.items():
            if tuple(got) != want:
                raise ValueError(f"GraspSet.{name} has shape {tuple(got)}, expected {want}")

    def __len__(self) -> int:
        return int(self.positions.shape[0])

    @property
    def poses(self) -> NDArray[np.float32]:
        """(K, 7) position + quaternion (xyzw): the 7-vector the policy sees per grasp."""
        return np.concatenate([self.positions, self.quaternions], axis=1).astype(np.float32)

    def subset(self, index: NDArray[np.integer] | slice) -> GraspSet:
        return GraspSet(
            self.positions[index], self.quaternions[index], self.widths[index], self.scores[index]
        )


@runtime_checkable
class GraspProposer(Protocol):
    """Anything that turns a point cloud into grasp candidates (analytic sampler, learned network, ...)."""

    max_grasps: int

    def propose(
        self,
        cloud: PointCloud,
        workspace: Workspace = DEFAULT_WORKSPACE,
        rng: np.random.Generator | None = None,
    ) -> GraspSet:
        """Return at most ``max_grasps`` candidates, best first; an empty cloud gives an empty set."""
        ...


#: A candidate this close to a grasp that already failed (position, rotation) would fail the same way.
SAME_GRASP_M = 0.015
SAME_GRASP_COS_HALF_ANGLE = float(np.cos(np.radians(20.0) / 2))


def unlike_failed(
    positions: NDArray[np.floating],
    quaternions: NDArray[np.floating],
    failed: Sequence[tuple[NDArray[np.floating], NDArray[np.floating]]],
) -> NDArray[np.bool_]:
    """(K,) bool: True for candidates unlike every grasp that already failed (within 1.5 cm and 20 deg).

    A grasp that lifted nothing leaves the scene as it was, so the same grasp would fail again; scripted
    and learned policies use this to try something else.
    """
    fresh = np.ones(len(positions), dtype=bool)
    for position, quaternion in failed:
        close = np.linalg.norm(np.asarray(positions) - position, axis=1) < SAME_GRASP_M
        aligned = np.abs(np.asarray(quaternions) @ quaternion) > SAME_GRASP_COS_HALF_ANGLE
        fresh &= ~(close & aligned)
    return fresh
