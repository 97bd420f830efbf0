"""The Robotiq 2F-85's collision volume as convex hulls, for checking candidates against a point cloud.

The hulls come from the same URDF and collision meshes the simulator uses (PyBullet collides with the
convex hull of each mesh), posed by forward kinematics at a range of opening angles in a private
:class:`~vlgrasp_env.sim.Sim`, once per process. A proposer then needs no physics: a cloud point collides
when it lies inside a hull, and a grasp only fails for reasons the geometry check could not see.

Frames: hulls are stored in the gripper *base* frame (z = approach, x = closing, as in
:mod:`vlgrasp_env.grasping.base`); the grasp origin sits ``pad_depth`` along z from the base.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import trimesh
from numpy.typing import NDArray

from vlgrasp_env.robots.quiet import quiet_stdout
from vlgrasp_env.robots.robotiq import Robotiq2F85
from vlgrasp_env.sim import Sim
from vlgrasp_env.sim.transforms import GEOM_BOX, GEOM_MESH, rotation_matrix


@dataclass(frozen=True)
class Hull:
    """A convex polytope {x : normals @ x <= offsets}, its vertices (table checks) and bounding box."""

    normals: NDArray[np.float64]
    offsets: NDArray[np.float64]
    vertices: NDArray[np.float64]
    lower: NDArray[np.float64]
    upper: NDArray[np.float64]
    inflate: float = 0.0

    def moved(self, transform: NDArray[np.float64]) -> Hull:
        """The hull after a rigid 4x4 transform."""
        rot, shift = transform[:3, :3], transform[:3, 3]
        normals = self.normals @ rot.T
        vertices = self.vertices @ rot.T + shift
        return Hull(
            normals,
            self.offsets + normals @ shift,
            vertices,
            vertices.min(axis=0) - self.inflate,
            vertices.max(axis=0) + self.inflate,
            self.inflate,
        )


def _hull(vertices: NDArray[np.float64], inflate: float, direction_step: float = 0.15) -> Hull:
    """An outer polytope of the vertices' convex hull with few planes.

    Face normals are snapped to a coarse set of directions and each plane is pushed out to the farthest
    vertex, so the polytope always contains the hull (a slight over-approximation, absorbed by
    ``inflate``) while the plane count, and with it the cost of every point test, drops tenfold.
    """
    hull = trimesh.convex.convex_hull(vertices)
    verts = np.asarray(hull.vertices, dtype=np.float64)
    dirs = np.unique(np.round(np.asarray(hull.face_normals) / direction_step), axis=0) * direction_step
    dirs = dirs[np.linalg.norm(dirs, axis=1) > 1e-9]
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    offsets = (verts @ dirs.T).max(axis=0)
    return Hull(
        dirs,
        offsets + inflate,
        verts,
        verts.min(axis=0) - inflate,
        verts.max(axis=0) + inflate,
        inflate,
    )


def _shape_vertices(shape: tuple, cache: dict[str, NDArray[np.float64]]) -> NDArray[np.float64]:
    """Vertices of one collision shape in its own frame (meshes scaled, boxes as 8 corners)."""
    geom, dims, filename = shape[2], shape[3], shape[4]
    if geom == GEOM_BOX:
        half = np.asarray(dims) / 2.0
        return np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * half
    if geom == GEOM_MESH:
        path = filename.decode() if isinstance(filename, bytes) else str(filename)
        if path not in cache:
            mesh = trimesh.load(Path(path), force="mesh", process=False)
            cache[path] = np.asarray(mesh.vertices, dtype=np.float64)  # type: ignore[attr-defined]
        return cache[path] * np.asarray(dims)
    raise ValueError(f"unsupported collision geometry type {geom} in the gripper model")


#: Voxel grid over the gripper's base frame used for fast point lookups (m).
GRID_RESOLUTION = 0.0025
GRID_LOWER = np.array([-0.095, -0.05, -0.085])
GRID_UPPER = np.array([0.095, 0.05, 0.17])


@dataclass(frozen=True)
class GripperGeometry:
    """Hulls of the gripper per opening angle, and the gap/depth tables of the real model."""

    angles: NDArray[np.float64]
    gaps: NDArray[np.float64]
    depths: NDArray[np.float64]
    #: hulls[i]: every collision hull with the fingers at ``angles[i]`` (base frame).
    hulls: tuple[tuple[Hull, ...], ...]
    #: swept[i]: voxels (base frame, GRID_* layout) the open gripper at ``angles[i]`` occupies at the grasp
    #: or anywhere on the straight approach from ``sweep`` metres back.
    swept: NDArray[np.bool_]
    #: corners[i]: vertices of the convex hull of all hulls at ``angles[i]`` (table checks).
    corners: tuple[NDArray[np.float64], ...]
    sweep: float

    @property
    def max_opening(self) -> float:
        return float(self.gaps[0])

    def angle_for_gap(self, gap: float) -> float:
        gap = float(np.clip(gap, self.gaps[-1], self.gaps[0]))
        return float(np.interp(gap, self.gaps[::-1], self.angles[::-1]))

    def pad_depth_for_gap(self, gap: float) -> float:
        return float(np.interp(self.angle_for_gap(gap), self.angles, self.depths))

    def index_for_gap(self, gap: float) -> int:
        """The tabulated opening no narrower than ``gap`` (so the check is conservative)."""
        idx = int(np.searchsorted(-self.gaps, -gap, side="right")) - 1
        return max(0, min(idx, len(self.gaps) - 1))

    def angles_for_gaps(self, gaps: NDArray[np.floating]) -> NDArray[np.float64]:
        """:meth:`angle_for_gap` for an array of gaps."""
        g = np.clip(np.asarray(gaps, dtype=np.float64), self.gaps[-1], self.gaps[0])
        return np.interp(g, self.gaps[::-1], self.angles[::-1])

    def indices_for_gaps(self, gaps: NDArray[np.floating]) -> NDArray[np.intp]:
        """:meth:`index_for_gap` for an array of gaps."""
        idx = np.searchsorted(-self.gaps, -np.asarray(gaps, dtype=np.float64), side="right") - 1
        return np.clip(idx, 0, len(self.gaps) - 1).astype(np.intp)

    def cloud_hits(
        self,
        index: NDArray[np.intp],
        points: NDArray[np.float32],
        base: NDArray[np.floating],
        frame: NDArray[np.floating],
        pairs: tuple[NDArray[np.intp], NDArray[np.intp]] | None = None,
    ) -> NDArray[np.bool_]:
        """Per candidate k: whether a world point lies in the swept volume of opening ``index[k]`` with
        the gripper base at ``base[k]`` and rotation ``frame[k]`` (columns: closing, y, approach).

        ``pairs`` (candidate, point) restricts the test to the points that may reach each candidate
        (default: every point for every candidate)."""
        lo, hi = GRID_LOWER.astype(np.float32), GRID_UPPER.astype(np.float32)
        rot = np.asarray(frame, dtype=np.float32)
        origin = np.asarray(base, dtype=np.float32)
        hit = np.zeros(len(index), dtype=bool)
        pts_t = np.ascontiguousarray(points.T)
        org_t = np.ascontiguousarray(origin.T)
        rot_t = np.ascontiguousarray(rot.reshape(-1, 9).T)  # row 3 * j + c: rot[:, j, c]
        if pairs is None:
            # the base-frame y of every point for every candidate (broadcast multiply-adds, no BLAS)
            y_all = pts_t[0][:, None] * rot_t[1] + pts_t[1][:, None] * rot_t[4] + pts_t[2][:, None] * rot_t[7]
            y_all -= org_t[0] * rot_t[1] + org_t[1] * rot_t[4] + org_t[2] * rot_t[7]
            m, k = np.nonzero((y_all >= lo[1]) & (y_all < hi[1]))
            d = [pts_t[j][m] - org_t[j][k] for j in range(3)]
            y = y_all[m, k]
        else:
            # per-pair arithmetic on 1-D arrays (gathers of single floats, no (P, 3, 3) copies)
            k, m = pairs
            d = [pts_t[j][m] - org_t[j][k] for j in range(3)]
            # the narrow y extent first, on one coordinate; the full transform only for the pairs left
            y = d[0] * rot_t[1][k] + d[1] * rot_t[4][k] + d[2] * rot_t[7][k]
            near = np.flatnonzero((y >= lo[1]) & (y < hi[1]))
            k, y = k[near], y[near]
            d = [dj[near] for dj in d]
        x = d[0] * rot_t[0][k] + d[1] * rot_t[3][k] + d[2] * rot_t[6][k]
        z = d[0] * rot_t[2][k] + d[1] * rot_t[5][k] + d[2] * rot_t[8][k]
        q = np.stack([x, y, z], axis=1)
        if k.size == 0:
            return hit
        keep = np.all((q >= lo) & (q < hi), axis=1)
        k, q = k[keep], q[keep]
        cells = np.minimum(((q - lo) / GRID_RESOLUTION).astype(np.int64), np.array(self.swept.shape[1:]) - 1)
        occupied = self.swept[index[k], cells[:, 0], cells[:, 1], cells[:, 2]]
        hit[k[occupied]] = True
        return hit

    def hulls_for_gap(self, gap: float) -> tuple[Hull, ...]:
        return self.hulls[self.index_for_gap(gap)]

    def cells_occupied(self, index: NDArray[np.intp], points: NDArray[np.floating]) -> NDArray[np.bool_]:
        """Whether base-frame point i (inside the grid box) is in the swept volume of opening index[i]."""
        cells = ((points - GRID_LOWER.astype(np.float32)) / GRID_RESOLUTION).astype(np.int64)
        cells = np.clip(cells, 0, np.array(self.swept.shape[1:]) - 1)
        return np.asarray(self.swept[index, cells[:, 0], cells[:, 1], cells[:, 2]])

    def sweep_hits(self, index: int, points: NDArray[np.float64]) -> bool:
        """Whether any base-frame point lies in the swept volume of opening ``index``."""
        cells = np.floor((points - GRID_LOWER) / GRID_RESOLUTION).astype(np.int64)
        shape = np.array(self.swept.shape[1:])
        ok = np.all((cells >= 0) & (cells < shape), axis=1)
        if not ok.any():
            return False
        c = cells[ok]
        return bool(self.swept[index, c[:, 0], c[:, 1], c[:, 2]].any())


def _pose_matrix(pos: tuple, orn: tuple) -> NDArray[np.float64]:
    m = np.eye(4)
    m[:3, :3] = rotation_matrix(orn)
    m[:3, 3] = pos
    return m


@functools.lru_cache(maxsize=4)
def robotiq_geometry(num_angles: int = 17, inflate: float = 0.002, sweep: float = 0.06) -> GripperGeometry:
    """Build (once per process) the hull tables of the Robotiq 2F-85; ``inflate`` pads every hull.

    ``sweep`` is the pre-grasp distance the swept-volume grids cover.
    """
    sim = Sim()
    try:
        bullet = sim.bullet
        with quiet_stdout():
            gripper = Robotiq2F85(sim, (0.0, 0.0, 0.0))
        bullet.resetBasePositionAndOrientation(gripper.body, (0, 0, 0), (0, 0, 0, 1))
        body = gripper.body
        cache: dict[str, NDArray[np.float64]] = {}
        shapes = {
            link: bullet.getCollisionShapeData(body, link) for link in range(-1, bullet.getNumJoints(body))
        }
        local_hulls = {
            link: [
                (_pose_matrix(shape[5], shape[6]), _hull(_shape_vertices(shape, cache), inflate))
                for shape in link_shapes
            ]
            for link, link_shapes in shapes.items()
        }
        full = np.linspace(0.0, 0.8, num_angles)
        per_angle: list[tuple[Hull, ...]] = []
        for angle in full:
            gripper.set_opening_angle(float(angle))
            hulls: list[Hull] = []
            for link, entries in local_hulls.items():
                if link == -1:
                    pos, orn = bullet.getBasePositionAndOrientation(body)
                else:
                    state = bullet.getLinkState(body, link, computeForwardKinematics=True)
                    pos, orn = state[0], state[1]
                com = _pose_matrix(pos, orn)
                hulls.extend(hull.moved(com @ local) for local, hull in entries)
            per_angle.append(tuple(hulls))
        stroke_angles, stroke_gaps, stroke_depths = gripper.stroke
        gaps = np.interp(full, stroke_angles, stroke_gaps)
        depths = np.interp(full, stroke_angles, stroke_depths)
        centres, _ = _grid_centres()
        n_base = len(local_hulls[-1])
        base_occupancy = _occupancy(per_angle[0][:n_base], centres)  # the palm does not move
        swept = np.stack(
            [_sweep(base_occupancy | _occupancy(hulls[n_base:], centres), sweep) for hulls in per_angle]
        )
        corners = tuple(
            np.asarray(trimesh.convex.convex_hull(np.concatenate([h.vertices for h in hulls])).vertices)
            for hulls in per_angle
        )
        return GripperGeometry(full, gaps, depths, tuple(per_angle), swept, corners, sweep)
    finally:
        sim.close()


def points_in_hulls(points: NDArray[np.float64], hulls: tuple[Hull, ...]) -> NDArray[np.bool_]:
    """Mask of points (M, 3) inside any hull (same frame)."""
    inside = np.zeros(len(points), dtype=bool)
    for hull in hulls:
        near = np.flatnonzero(np.all((points >= hull.lower) & (points <= hull.upper), axis=1) & ~inside)
        if near.size:
            inside[near] = np.all(points[near] @ hull.normals.T <= hull.offsets, axis=1)
    return inside


def _grid_centres() -> tuple[NDArray[np.float64], tuple[int, int, int]]:
    axes = [
        np.arange(lo, hi, GRID_RESOLUTION) + GRID_RESOLUTION / 2
        for lo, hi in zip(GRID_LOWER, GRID_UPPER, strict=False)
    ]
    shape = (len(axes[0]), len(axes[1]), len(axes[2]))
    return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1), shape


def _occupancy(hulls: tuple[Hull, ...], centres: NDArray[np.float64]) -> NDArray[np.bool_]:
    """Voxels whose centre lies in any hull, evaluating each hull only on its bounding sub-grid."""
    occupied = np.zeros(centres.shape[:3], dtype=bool)
    for hull in hulls:
        lo = np.clip(np.floor((hull.lower - GRID_LOWER) / GRID_RESOLUTION).astype(int), 0, None)
        hi = np.minimum(np.ceil((hull.upper - GRID_LOWER) / GRID_RESOLUTION).astype(int) + 1, occupied.shape)
        if np.any(hi <= lo):
            continue
        block = centres[lo[0] : hi[0], lo[1] : hi[1], lo[2] : hi[2]]
        flat = block.reshape(-1, 3).astype(np.float32)
        inside = np.all(flat @ hull.normals.T.astype(np.float32) <= hull.offsets.astype(np.float32), axis=1)
        occupied[lo[0] : hi[0], lo[1] : hi[1], lo[2] : hi[2]] |= inside.reshape(block.shape[:3])
    return occupied


def _sweep(occupied: NDArray[np.bool_], sweep: float) -> NDArray[np.bool_]:
    """OR the occupancy along the approach: q collides on the way in if q + s*z is inside, s in [0, sweep]."""
    swept = occupied.copy()
    for k in range(1, math.ceil(sweep / GRID_RESOLUTION) + 1):
        swept[:, :, :-k] |= occupied[:, :, k:]
    return swept
