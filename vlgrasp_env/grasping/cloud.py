"""Point-cloud preparation for grasp sampling: cleaning, downsampling, normals that point outwards.

Antipodal tests need *outward* normals: with unoriented ones, the two facing sides of a gap between two
objects look like a graspable pair. Normals are flipped to face a camera that actually saw the point; a
point's visibility from each viewpoint is decided by a coarse z-buffer built from the cloud itself.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from vlgrasp_env.fixed_order import row_dot, vector_norm
from vlgrasp_env.grasping._open3d import import_open3d
from vlgrasp_env.grasping.base import PointCloud
from vlgrasp_env.workspace import Workspace

o3d = import_open3d()
o3d.utility.set_verbosity_level(o3d.utility.VerbosityLevel.Error)

#: Below this |cos| between a normal and the ray of the camera that saw it, the view's sign is not trusted.
GRAZING_COS = 0.35


def clean_points(cloud: PointCloud, workspace: Workspace, table_clearance: float) -> PointCloud:
    """Drop non-finite points (and their normals/ids), points outside the workspace and table points."""
    pts = np.asarray(cloud.points, dtype=np.float64).reshape(-1, 3)
    keep = np.all(np.isfinite(pts), axis=1)
    normals = None
    if cloud.normals is not None:
        normals = np.asarray(cloud.normals, dtype=np.float64).reshape(-1, 3)
        if normals.shape != pts.shape:
            raise ValueError(f"PointCloud.normals has shape {normals.shape}, expected {pts.shape}")
        keep &= np.all(np.isfinite(normals), axis=1) & (np.linalg.norm(normals, axis=1) > 1e-9)
    keep[keep] &= workspace.contains(pts[keep])
    keep[keep] &= pts[keep, 2] > workspace.z[0] + table_clearance
    ids = None if cloud.object_ids is None else np.asarray(cloud.object_ids).reshape(-1)[keep]
    views = None
    if cloud.viewpoints is not None:
        views = np.asarray(cloud.viewpoints, dtype=np.float64).reshape(-1, 3)
        views = views[np.all(np.isfinite(views), axis=1)]
    return PointCloud(pts[keep], None if normals is None else normals[keep], ids, views)


def downsample_with_normals(
    cloud: PointCloud, voxel_size: float, normal_radius: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Voxel-downsample and estimate unit normals (kept from the input when it has them)."""
    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(cloud.points))
    if cloud.normals is not None:
        pcd.normals = o3d.utility.Vector3dVector(cloud.normals)
    down = pcd.voxel_down_sample(voxel_size)
    if cloud.normals is None:
        down.estimate_normals(o3d.geometry.KDTreeSearchParamHybrid(radius=normal_radius, max_nn=20))
    pts = np.asarray(down.points, dtype=np.float64)
    normals = np.asarray(down.normals, dtype=np.float64)
    normals /= np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-12)
    return pts, normals


def visible_from(
    points: NDArray[np.float64], viewpoint: NDArray[np.float64], bin_size: float
) -> NDArray[np.bool_]:
    """Points not hidden behind other cloud points as seen from ``viewpoint`` (a coarse z-buffer).

    Rays are binned by a gnomonic projection around the mean viewing direction; ``bin_size`` is the bin
    width at unit distance (radians, roughly).
    """
    rays = points - viewpoint
    dist = np.linalg.norm(rays, axis=1)
    unit = rays / np.maximum(dist[:, None], 1e-12)
    axis = unit.mean(axis=0)
    axis /= vector_norm(axis)
    helper = np.array([1.0, 0.0, 0.0]) if abs(axis[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e1 = np.cross(axis, helper)
    e1 /= vector_norm(e1)
    e2 = np.cross(axis, e1)
    forward = np.maximum(row_dot(unit, axis), 1e-6)
    a = np.floor(row_dot(unit, e1) / forward / bin_size).astype(np.int64)
    b = np.floor(row_dot(unit, e2) / forward / bin_size).astype(np.int64)
    keys = (a - a.min()) * (b.max() - b.min() + 1) + (b - b.min())
    nearest = np.full(int(keys.max()) + 1, np.inf)
    np.minimum.at(nearest, keys, dist)
    return dist <= nearest[keys] + 2.5 * bin_size * dist


def orient_outwards(
    points: NDArray[np.float64], normals: NDArray[np.float64], viewpoints: NDArray[np.float64] | None
) -> NDArray[np.float64]:
    """Flip each normal to face the most frontal viewpoint that sees its point (or upwards if none)."""
    if len(points) == 0:
        return normals
    best = np.zeros(len(points))
    sign = np.where(normals[:, 2] >= 0.0, 1.0, -1.0)  # fallback: point up, away from the table
    for view in [] if viewpoints is None else viewpoints:
        seen = visible_from(points, view, bin_size=0.008)
        to_view = view - points
        to_view /= np.maximum(np.linalg.norm(to_view, axis=1, keepdims=True), 1e-12)
        cos = np.einsum("ij,ij->i", normals, to_view)
        better = seen & (np.abs(cos) > best)
        best[better] = np.abs(cos[better])
        sign[better] = np.sign(cos[better])
    # seen only at a grazing angle (silhouettes): the sign is noise there, so point away from the local
    # centroid instead, which on a convex patch is inside the object
    grazing = np.flatnonzero(best < GRAZING_COS)
    if grazing.size and len(points) > 4:
        _, nb = cKDTree(points).query(points[grazing], k=min(16, len(points)))
        outward = points[grazing] - points[nb].mean(axis=1)
        sign[grazing] = np.where(np.einsum("ij,ij->i", normals[grazing], outward) >= 0.0, 1.0, -1.0)
    return normals * sign[:, None]
