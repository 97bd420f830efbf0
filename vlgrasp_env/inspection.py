"""Read-only views of the env's state for scripted policies, benchmarks and figures, and its open check.

None of these is part of the Gymnasium contract (an agent sees the observation only); the oracle reads the
targets' true positions, benchmarks the proposer's cloud and each grasp's owner, figures the top-down
image and its boxes. They live beside the env as a mixin so that its own module holds the contract alone.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from gymnasium.error import ClosedEnvironmentError, ResetNeeded
from numpy.typing import NDArray

from vlgrasp_env.grasping.base import GraspSet, PointCloud
from vlgrasp_env.scene import Pose

if TYPE_CHECKING:
    from vlgrasp_env.observer import Observation
    from vlgrasp_env.scene import Scene
    from vlgrasp_env.sim import Sim
    from vlgrasp_env.task import Episode


class EnvInspection:
    """Accessors over the env's last observation and running episode (mixed into the env)."""

    sim: Sim
    scene: Scene | None
    _episode: Episode | None
    _seen: Observation | None

    @property
    def closed(self) -> bool:
        return self.sim.closed

    def _require_open(self, what: str) -> None:
        if self.sim.closed:
            raise ClosedEnvironmentError(
                f"{what} was called on a closed VLGraspClutterEnv; close() released its PyBullet world (and "
                "PyBullet may reuse its id for another env), so make a new env, e.g. gym.make(...)"
            )

    def _last(self, what: str) -> Observation:
        self._require_open(what)
        if self._seen is None:
            raise ResetNeeded(f"no observation yet: call reset() before reading {what}")
        return self._seen

    @property
    def grasp_set(self) -> GraspSet:
        """The current K grasp candidates with widths and scores (the observation has the 7-vectors)."""
        self._require_open("grasp_set")
        return self._seen.grasps if self._seen is not None and self._episode is not None else GraspSet()

    @property
    def target_bodies(self) -> set[int]:
        self._require_open("target_bodies")
        return set(self._episode.target_bodies) if self._episode is not None else set()

    @property
    def point_cloud(self) -> PointCloud:
        """The fused, segmented cloud of the last observation: what the grasp proposer was given."""
        return self._last("point_cloud").cloud

    def grasp_owners(self) -> NDArray[np.int64]:
        """Body each grasp lies on (-1: none within 2 cm of its centre), the rule of the box-grasp map."""
        self._require_open("grasp_owners()")
        if self._seen is None or self._episode is None:
            return np.zeros(0, dtype=np.int64)
        return self._seen.owners.copy()

    def body_position(self, body: int) -> NDArray[np.float64]:
        """World position of a body (the oracle uses the targets' true positions)."""
        self._require_open("body_position()")
        return np.array(Pose.from_body(body, self.sim).position)

    @property
    def top_view(self) -> NDArray[np.uint8]:
        """RGB of the last top-down render, the image boxes and crops were cut from (figures, videos)."""
        rgb: NDArray[np.uint8] = self._last("top_view").top_image.rgb
        return rgb

    @property
    def box_pixels(self) -> NDArray[np.int64]:
        """(N, 4) pixel boxes x0, y0, x1, y1 of the observed boxes in :attr:`top_view`."""
        self._require_open("box_pixels")
        if self._seen is None or self._episode is None:
            return np.zeros((0, 4), np.int64)
        return self._seen.detections.boxes

    @property
    def instruction(self) -> str:
        """The current episode's instruction ("" before the first reset)."""
        return self._episode.instruction if self._episode is not None else ""

    @property
    def target_names(self) -> list[str]:
        """Names of the targets still on the table, sorted (what ``info["targets"]`` lists)."""
        self._require_open("target_names")
        if self.scene is None or self._episode is None:
            return []
        return sorted(obj.name for obj in self.scene.objects if obj.body in self._episode.target_bodies)

    @property
    def box_bodies(self) -> NDArray[np.int64]:
        """Body id behind each observed box (-1 for image/grid crops); for oracles and diagnostics."""
        self._require_open("box_bodies")
        if self._seen is None or self._episode is None:
            return np.zeros(0, np.int64)
        return self._seen.detections.body_ids.copy()
