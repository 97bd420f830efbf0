"""The table workspace shared by the scene, the cameras, the grasp proposer and the reward.

Limits are the ones of the reference implementation (metres, world frame, table top at z = 0).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray


@dataclass(frozen=True)
class Workspace:
    """Axis-aligned workspace box above the table top (z = 0 is the table surface)."""

    x: tuple[float, float] = (0.276, 0.724)
    y: tuple[float, float] = (-0.224, 0.224)
    z: tuple[float, float] = (-0.0001, 0.4)
    #: Objects are dropped this far inside the x/y limits, at ``drop_height``.
    drop_margin: float = 0.1
    drop_height: float = 0.2
    #: Heightmap resolution used by top-down views (224 x 224 pixels over the x/y limits).
    pixel_size: float = 0.002

    @property
    def bounds(self) -> NDArray[np.float64]:
        """(3, 2) array of [min, max] per axis."""
        return np.array([self.x, self.y, self.z], dtype=np.float64)

    @property
    def center(self) -> NDArray[np.float64]:
        return self.bounds.mean(axis=1)

    @property
    def diagonal(self) -> float:
        """Length of the workspace diagonal, the stage-II reward's ``dist_max``."""
        lo, hi = self.bounds.T
        return float(np.linalg.norm(hi - lo))

    def contains(self, points: NDArray[np.floating], margin: float = 0.0) -> NDArray[np.bool_]:
        """Boolean mask of points (M, 3) inside the box grown by ``margin`` (negative shrinks it)."""
        pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        lo, hi = self.bounds.T
        return np.all((pts >= lo - margin) & (pts <= hi + margin), axis=1)


DEFAULT_WORKSPACE = Workspace()
