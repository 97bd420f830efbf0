"""Box-grasp assignment: which detected box (object) each grasp candidate belongs to.

Two rules. The reference implementation's: a grasp belongs to the nearest box centre within 5 cm. In
dense clutter it fails both ways: a box centre is the centre pixel of the *visible* top surface, so a grasp
at the end of a long target lies nearer a neighbour's centre or beyond 5 cm, and the oracle found a grasp on
the target assigned to the target's box in only 58% of its observations of the seen arrangements. The
default rule here: a grasp belongs to the box of the object it lies on, read from the instance
segmentation the boxes themselves come from (the object of the cloud point nearest the grasp centre).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial import cKDTree

#: The reference implementation's distance (m) within which a grasp belongs to a box centre.
ASSIGNMENT_RADIUS = 0.05
#: A grasp lies on the object of the nearest cloud point only if that point is this close (m): a grasp
#: centre sits at most a pad's depth (16 mm) below the surface the cameras saw.
OWNER_RADIUS = 0.02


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


def grasp_owners(
    cloud_points: ArrayLike, object_ids: ArrayLike, grasp_positions: ArrayLike, radius: float = OWNER_RADIUS
) -> NDArray[np.int64]:
    """(K,) the segmentation id of the cloud point nearest each grasp centre; -1 where none is within
    ``radius`` (or the cloud is empty)."""
    points = np.asarray(cloud_points, dtype=np.float64).reshape(-1, 3)
    ids = np.asarray(object_ids, dtype=np.int64).reshape(-1)
    grasps = np.asarray(grasp_positions, dtype=np.float64).reshape(-1, 3)
    if len(ids) != len(points):
        raise ValueError(f"object_ids has {len(ids)} entries for {len(points)} cloud points")
    owners = np.full(len(grasps), -1, dtype=np.int64)
    if len(points) == 0 or len(grasps) == 0:
        return owners
    dist, index = cKDTree(points).query(grasps, distance_upper_bound=radius)
    near = np.isfinite(dist)
    owners[near] = ids[index[near]]
    return owners


def assign_grasps_by_owner(
    box_bodies: ArrayLike,
    owners: ArrayLike,
    box_centers: ArrayLike,
    grasp_positions: ArrayLike,
    radius: float = ASSIGNMENT_RADIUS,
) -> NDArray[np.int8]:
    """(N, K) int8 map: grasp k belongs to the box of the object it lies on (``owners[k]``, see
    :func:`grasp_owners`).

    A grasp on an object without a box (hidden, or too small a sliver to detect) belongs to no box: its
    box would be a neighbour's, and choosing it would lift something else. A grasp on no known object
    (owner -1) falls back to the distance rule of :func:`assign_grasps_to_boxes`.
    """
    bodies = np.asarray(box_bodies, dtype=np.int64).reshape(-1)
    own = np.asarray(owners, dtype=np.int64).reshape(-1)
    out = assign_grasps_to_boxes(box_centers, grasp_positions, radius)
    if out.shape != (len(bodies), len(own)):
        raise ValueError(f"{len(bodies)} boxes and {len(own)} owners for a map of shape {out.shape}")
    known = own >= 0
    out[:, known] = (bodies[:, None] == own[None, known]).astype(np.int8)
    return out
