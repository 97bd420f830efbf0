"""CLIPort's action space as a grasp proposer: one top-down grasp per image cell and rotation.

Why it exists: the paper's CLIPORT-Grasp baseline learns grasps from scratch, pixel-wise on the top-down
image, instead of choosing among a grasp network's proposals. The env executes whatever grasp set its
``proposer=`` gives (the :class:`~vlgrasp_env.grasping.base.GraspProposer` protocol), so the baseline's
action space is a proposer: grasp ``(row * cells + col) * rotations + r`` is a top-down grasp at the centre
of cell ``(row, col)`` of a ``cells x cells`` image of the top-down camera's view, its fingers closing along
the direction ``r * 180 / rotations`` degrees from world x. Every grasp is proposed in every observation, in
the same order, so an action index always means the same pixel and rotation.

Cells are the pixels of the top-down camera rendered at ``cells`` x ``cells`` (so cell ``(row, col)`` is
the pixel ``(row, col)`` of the policy's image, which is the env's top view resized to that size; see
:func:`vlgrasp_env.camera.top_down_camera`). The grasp's height comes from the point cloud, as CLIPort's
comes from its heightmap: the pads' centre sits ``GRASP_DEPTH`` below the highest point seen in the cell,
never lower than ``MIN_HEIGHT`` above the table (an empty cell grasps at that height and lifts nothing).
The fingers open fully; nothing is checked for collisions: avoiding them is what the policy has to learn.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from vlgrasp_env.camera import Camera, deproject, top_down_camera
from vlgrasp_env.grasping.base import GraspSet, PointCloud
from vlgrasp_env.workspace import DEFAULT_WORKSPACE, Workspace

#: The pads' centre goes this far below the top of what the cell shows (about the pads' half length).
GRASP_DEPTH = 0.02
#: ... and never lower than this above the table, where the pads would touch it.
MIN_HEIGHT = 0.02


@dataclass(frozen=True)
class TopDownGraspGrid:
    """Every cell x rotation of a top-down grid as a grasp, in a fixed order (a ``GraspProposer``).

    :param cells: the grid's side; the policy's image has this many pixels per side.
    :param rotations: closing directions per cell, evenly over 180 degrees (a parallel gripper is
        symmetric under a half turn).
    :param workspace: the workspace the top-down camera frames (the env's).
    """

    cells: int = 32
    rotations: int = 8
    workspace: Workspace = field(default=DEFAULT_WORKSPACE)

    def __post_init__(self) -> None:
        for name in ("cells", "rotations"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 1:
                raise ValueError(f"TopDownGraspGrid: {name} must be an integer >= 1, got {value!r}")

    @property
    def max_grasps(self) -> int:
        """cells * cells * rotations: the number of grasps in every observation."""
        return self.cells * self.cells * self.rotations

    def index(self, row: int, col: int, rotation: int) -> int:
        """The action index of a cell and rotation (the inverse of :meth:`cell_of`)."""
        for name, value, limit in (
            ("row", row, self.cells),
            ("col", col, self.cells),
            ("rotation", rotation, self.rotations),
        ):
            if not 0 <= value < limit:
                raise ValueError(f"{name} {value} is outside 0..{limit - 1}")
        return (row * self.cells + col) * self.rotations + rotation

    def cell_of(self, index: int) -> tuple[int, int, int]:
        """(row, col, rotation) of an action index."""
        if not 0 <= index < self.max_grasps:
            raise ValueError(f"grasp index {index} is outside 0..{self.max_grasps - 1}")
        cell, rotation = divmod(int(index), self.rotations)
        row, col = divmod(cell, self.cells)
        return row, col, rotation

    @cached_property
    def camera(self) -> Camera:
        """The top-down camera at ``cells`` x ``cells`` pixels: one pixel per cell."""
        return top_down_camera(self.workspace, size=self.cells)

    @cached_property
    def cell_centres(self) -> NDArray[np.float64]:
        """(cells * cells, 2) world x, y where each pixel's centre ray meets the table top, row-major."""
        cam = self.camera
        height = float(cam.eye[2])  # down to the table top, z = 0
        points, flat = deproject(np.full((self.cells, self.cells), height), cam)
        centres = np.zeros((self.cells * self.cells, 2))
        centres[flat] = points[:, :2]
        return centres

    @cached_property
    def quaternions(self) -> NDArray[np.float64]:
        """(rotations, 4) top-down grasp frames (x, y, z, w): approach -z, closing along angle r."""
        angles = np.pi * np.arange(self.rotations) / self.rotations
        closing = np.stack([np.cos(angles), np.sin(angles), np.zeros_like(angles)], axis=1)
        approach = np.tile([0.0, 0.0, -1.0], (self.rotations, 1))
        frames = np.stack([closing, np.cross(approach, closing), approach], axis=2)
        return np.asarray(Rotation.from_matrix(frames).as_quat(), dtype=np.float64)

    @cached_property
    def width(self) -> float:
        """The requested opening: the executor adds its clearance and opens as wide as it can."""
        from vlgrasp_env.grasping.gripper_geometry import robotiq_geometry
        from vlgrasp_env.robots.primitive import OPEN_MARGIN

        return max(0.0, robotiq_geometry().max_opening - 2.0 * OPEN_MARGIN)

    def cell_tops(self, points: NDArray[np.floating]) -> NDArray[np.float64]:
        """(cells * cells,) highest z of the points that project into each cell (the table's where none)."""
        tops = np.zeros(self.cells * self.cells, dtype=np.float64)  # the table top is z = 0
        pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        if len(pts):
            uv = np.rint(self.camera.project(pts)).astype(np.int64)
            inside = (uv >= 0).all(axis=1) & (uv < self.cells).all(axis=1)
            cells = uv[inside, 1] * self.cells + uv[inside, 0]
            np.maximum.at(tops, cells, pts[inside, 2])
        return tops

    def propose(
        self,
        cloud: PointCloud,
        workspace: Workspace = DEFAULT_WORKSPACE,
        rng: np.random.Generator | None = None,
    ) -> GraspSet:
        """Every grasp of the grid for this cloud (the same order every time); empty for an empty cloud.

        ``workspace`` must be the grid's own: its cells are pixels of that workspace's top view.
        """
        del rng  # deterministic: the grid does not sample
        if workspace != self.workspace:
            raise ValueError(
                "TopDownGraspGrid was built for another workspace than the env's; build it with "
                "workspace=<the env's workspace>"
            )
        if len(cloud) == 0:
            return GraspSet()
        heights = np.maximum(self.cell_tops(cloud.points) - GRASP_DEPTH, MIN_HEIGHT)
        r = self.rotations
        positions = np.repeat(np.column_stack([self.cell_centres, heights]), r, axis=0)
        quaternions = np.tile(self.quaternions, (self.cells * self.cells, 1))
        k = len(positions)
        return GraspSet(positions, quaternions, np.full(k, self.width), np.zeros(k))
