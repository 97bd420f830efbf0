"""The observer: what the agent is shown of a world, from renders to the box-grasp map.

Render the top-down and oblique views, fuse them into a segmented point cloud, propose grasps on it, cut
the boxes (crops and centres) from the top-down image, find the object each grasp lies on and build the
(N, K) box-grasp map. The env shows the result as its observation; benchmarks and the encoder's data use
the same :class:`Observer` on a :class:`~vlgrasp_env.world.World` of their own, so what they measure is
what an agent sees.

Observation spaces. The native observation has a variable number of boxes N and grasps K. It uses
``gymnasium.spaces.Sequence(..., stack=True)`` for every per-box and per-grasp array: a stacked Sequence is
a valid Gymnasium space whose members are numpy arrays with a free leading dimension, which is exactly
(N, S, S, 3), (N, 3) and (K, 7). The (N, K) box-grasp map is a stacked Sequence of stacked Sequences of
``Discrete(2)`` (rows of length K). ``instruction`` is a ``Text`` space whose charset holds letters,
digits, space and punctuation. Box spaces with maximum sizes were rejected: they would force padding into
the native observation, which is the wrapper's job (:class:`vlgrasp_env.wrappers.FixedSizeObservation`).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

from vlgrasp_env import camera as cam
from vlgrasp_env.grasping.assignment import grasp_owners
from vlgrasp_env.grasping.base import GraspProposer, GraspSet, PointCloud
from vlgrasp_env.perception import CROP_SOURCES, Detections, box_grasp_map, detect
from vlgrasp_env.task import INSTRUCTION_CHARSET, INSTRUCTION_MAX_LENGTH
from vlgrasp_env.workspace import DEFAULT_WORKSPACE, Workspace
from vlgrasp_env.world import World


def observation_space(crop_size: int) -> spaces.Dict:
    """The native observation's space (see the module docstring) for crops of ``crop_size`` pixels."""
    s = crop_size
    return spaces.Dict(
        {
            "crops": spaces.Sequence(spaces.Box(0, 255, (s, s, 3), np.uint8), stack=True),
            "box_positions": spaces.Sequence(spaces.Box(-np.inf, np.inf, (3,), np.float32), stack=True),
            "instruction": spaces.Text(
                max_length=INSTRUCTION_MAX_LENGTH, min_length=1, charset=INSTRUCTION_CHARSET
            ),
            "grasps": spaces.Sequence(spaces.Box(-np.inf, np.inf, (7,), np.float32), stack=True),
            "box_grasp_map": spaces.Sequence(spaces.Sequence(spaces.Discrete(2), stack=True), stack=True),
        }
    )


@dataclass(frozen=True)
class Observation:
    """One look at the world: the grasps, the cloud they were proposed on, the top-down image and its
    boxes, each grasp's owner body (-1: none) and the box-grasp map; ``timings`` are wall-clock seconds
    of its parts (render, cloud, propose, boxes), for the speed benchmark only."""

    grasps: GraspSet
    cloud: PointCloud
    top_image: Any
    detections: Detections
    owners: NDArray[np.int64]
    box_grasp_map: NDArray[np.int8]
    timings: dict[str, float] = field(default_factory=dict)

    def as_dict(self, instruction: str) -> dict[str, Any]:
        """The Gymnasium observation (copies: the agent may keep or change them)."""
        det = self.detections
        return {
            "crops": det.crops.copy(),
            "box_positions": det.positions.astype(np.float32, copy=True),
            "instruction": instruction,
            "grasps": self.grasps.poses.astype(np.float32, copy=True),
            "box_grasp_map": self.box_grasp_map.astype(np.int8, copy=True),
        }


class Observer:
    """Renders a :class:`World`'s views and turns them into an :class:`Observation`."""

    def __init__(
        self,
        proposer: GraspProposer | None = None,
        workspace: Workspace = DEFAULT_WORKSPACE,
        crop_size: int = 64,
        crop_source: str = "boxes",
        grid: int = 3,
        world: World | None = None,
    ) -> None:
        """``proposer`` defaults to the antipodal one; ``world`` may be given later (before observing)."""
        if crop_source not in CROP_SOURCES:
            raise ValueError(f"crop_source {crop_source!r} is not one of {', '.join(CROP_SOURCES)}")
        if crop_size < 8:
            raise ValueError(f"crop_size must be >= 8 pixels, got {crop_size}")
        if proposer is None:
            from vlgrasp_env.grasping import AntipodalGraspProposer  # type: ignore[attr-defined,unused-ignore]

            proposer = AntipodalGraspProposer()
        self.world = world
        self.proposer: GraspProposer = proposer
        self.workspace = workspace
        self.crop_size = crop_size
        self.crop_source = crop_source
        self.grid = grid
        #: At most this many grasps are shown (the action space's size).
        self.max_grasps = int(proposer.max_grasps)

    def observe(self, bodies: Sequence[int], rng: np.random.Generator) -> Observation:
        """Look at the objects ``bodies`` (the rest of the world is robot and table); ``rng`` drives the
        proposer's sampling."""
        if self.world is None:
            raise RuntimeError(
                "the observer has no world: give it one (Observer(world=...)) before observing"
            )
        t0 = time.perf_counter()
        views = self.world.render_views()
        top = views[0]
        t1 = time.perf_counter()
        cloud = cam.point_cloud_from_images(views, self.workspace, only_bodies=bodies)
        t2 = time.perf_counter()
        grasps = self.proposer.propose(cloud, self.workspace, rng) if len(cloud) else GraspSet()
        t3 = time.perf_counter()
        if len(grasps) > self.max_grasps:
            grasps = grasps.subset(slice(0, self.max_grasps))
        detections = detect(top, bodies, self.crop_size, self.crop_source, grid=self.grid)
        ids = cloud.object_ids
        owners = (
            grasp_owners(cloud.points, ids, grasps.positions)
            if ids is not None
            else np.full(len(grasps), -1, dtype=np.int64)
        )
        grasp_map = box_grasp_map(detections, grasps.positions, top, owners=owners)
        timings = {
            "render_s": t1 - t0,
            "cloud_s": t2 - t1,
            "propose_s": t3 - t2,
            "boxes_s": time.perf_counter() - t3,
        }
        return Observation(grasps, cloud, top, detections, owners, grasp_map, timings)
