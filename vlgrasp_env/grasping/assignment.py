"""Box-grasp assignment: which detected box (object) each grasp candidate belongs to."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

#: The reference implementation's distance (m) within which a grasp belongs to a box centre.
ASSIGNMENT_RADIUS = 0.05


def assign_grasps_to_boxes(
    box_centers: ArrayLike, grasp_positions: ArrayLike, radius: float = ASSIGNMENT_RADIUS
) -> NDArray[np.int8]:
    """(N, K) int8 map: grasp k belongs to its nearest box centre if that is within ``radius``, else none.

    Each column has at most one 1; ties go to the lower box index. Empty inputs give an empty map.
    """
    boxes = np.asarray(box_centers, dtype=np.float64).reshape(-1, 3)
    grasps = np.asarray(grasp_positions, dtype=np.float64).reshape(-1, 3)
    if not np.isfinite(radius) or radius < 0:
        raise ValueError(f"radius must be a finite, non-negative distance in metres, got {radius!r}")
    for name, arr in (("box_centers", boxes), ("grasp_positions", grasps)):
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"{name} contains NaN or infinite values")
    out = np.zeros((len(boxes), len(grasps)), dtype=np.int8)
    if len(boxes) == 0 or len(grasps) == 0:
        return out
    dist = np.linalg.norm(boxes[:, None, :] - grasps[None, :, :], axis=2)
    nearest = np.argmin(dist, axis=0)
    cols = np.flatnonzero(dist[nearest, np.arange(len(grasps))] <= radius)
    out[nearest[cols], cols] = 1
    return out
