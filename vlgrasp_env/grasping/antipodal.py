"""The analytic antipodal grasp proposer: the default, CPU-only, deterministic stand-in for a grasp network.

Pipeline per cloud: clean (NaNs, outside the workspace, table) -> voxel downsample + normals (open3d),
oriented outwards -> sample contact points spread over space -> for each, the nearest partner across the
object whose normal lies in the friction cone -> frames whose approach is as close to straight down as the
closing axis allows (then tilted alternatives, scored lower: the paper's angle-to-gravity preference) ->
reject frames where the gripper's hulls hit the cloud (at the grasp and along the approach) or the table
-> score -> non-maximum suppression and a round-robin over objects so every visible object is
represented before any gets a second helping. Objects are the cloud's segments when it carries them
(``PointCloud.object_ids``), else its connected clusters; with segments, an object that is still without a
grasp after the two sampling rounds gets a third round of contacts sampled on it alone (in a pile, most
contacts on a packed object collide, so a scene-wide sample often misses every free one).

Size: the pipeline's stages sit next to the numpy reference versions of the loops that
:mod:`vlgrasp_env.grasping.kernels` compiles, so each stage and its reference are read together.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree
from scipy.spatial.transform import Rotation

from vlgrasp_env.fixed_order import cross_dots, half_turn_bins, minor_axes_2x2, pairwise_cosines, row_dot
from vlgrasp_env.grasping import kernels
from vlgrasp_env.grasping.base import GraspSet, PointCloud
from vlgrasp_env.grasping.cloud import clean_points, downsample_with_normals, orient_outwards
from vlgrasp_env.grasping.gripper_geometry import (
    GRID_LOWER,
    GRID_RESOLUTION,
    GRID_UPPER,
    GripperGeometry,
    robotiq_geometry,
)
from vlgrasp_env.robots.primitive import OPEN_MARGIN, PREGRASP_DISTANCE
from vlgrasp_env.workspace import DEFAULT_WORKSPACE, Workspace

#: What :meth:`AntipodalGraspProposer._prepare` hands the stages: downsampled points, normals, their tree,
#: each point's segment (None for a bare cloud), the table height and the coarse collision cloud.
_Prepared = tuple[
    NDArray[np.float64], NDArray[np.float64], cKDTree, "NDArray[np.int64] | None", float, NDArray[np.float64]
]

#: Tries per candidate, in order, until one is collision-free: (tilt of the approach away from the most
#: downward direction the closing axis allows, degrees; depth of the pad centres below the local top, m).
#: A shallower grasp leaves the palm more room above a pile; a tilted one reaches past a neighbour.
PASSES = ((0.0, 0.016), (0.0, 0.008), (30.0, 0.016), (-30.0, 0.016), (60.0, 0.016), (-60.0, 0.016))
#: Half-width of the pads across the closing axis (m): the slab the fingers sweep.
PAD_HALF_WIDTH = 0.011
PAD_HALF_LENGTH = 0.01875
#: The fingertips stay this far above the table.
MIN_PAD_CLEARANCE = 0.0025
#: Antipodal quality assumed for a contact side no camera saw (a vertical wall is the common case).
UNSEEN_SIDE_QUALITY = 0.85
#: ... and for a contact side whose observed normals all leave the friction cone.
OUT_OF_CONE_QUALITY = 0.5
#: Closing directions tried at every contact besides "into the surface": the footprint's narrow axis turned
#: by these angles (degrees).
EXTRA_AXIS_TURNS_DEG = (0.0, 60.0, -60.0)
#: The second round samples contacts farther than this (m, horizontally) from every grasp of the first,
#: and tries these closing directions (footprint's narrow axis turned by, degrees) at each.
GUARANTEE_RADIUS = 0.025
GUARANTEE_AXIS_TURNS_DEG = (0.0, 45.0, 90.0, -45.0)
#: The third round (clouds with segments): contacts sampled on each object still without a grasp, and the
#: fewest downsampled points an object needs to get them (a sliver at the image edge is not worth it).
#: 96 rather than 32: on 100 random piles (``benchmarks.clutter_grasps --runs 0 --scenes 100``) it found a
#: grasp on 3 of the 5 visible targets whose own grasp the sampling had missed; 256 found no more.
COVERAGE_SAMPLES = 96
COVERAGE_MIN_POINTS = 8
#: Retries (shallower, tilted) are only spent on contacts in cells of this size (m) without a grasp yet.
RETRY_REGION = 0.02
#: Voxel size (m) of the cloud the collision check uses: fingers and palm are at least 14 mm thick (with the
#: hulls' inflation), so a surface sampled every 9 mm always leaves a sample inside one that crosses it.
COLLISION_VOXEL = 0.009
#: Candidates evaluated together (bounds the memory of the batched transforms). Near-duplicates are
#: suppressed within a chunk, so the chunk size is part of the proposer's behaviour.
CHUNK = 64
#: Candidates of one chunk whose centres share a cell of this size (m) and whose closing axes share a bin
#: of this many degrees are duplicates: only the best is kept.
DUPLICATE_CELL = 0.01
DUPLICATE_AXIS_BIN_DEG = 15.0
#: The outline check of straight-down grasps: at each end, the object's outline seen from above is read
#: over this far on either side of the closing line (m), from the cloud points up to OUTLINE_BAND inside
#: the end (and OUTLINE_OUTSIDE beyond it), in bins of OUTLINE_BIN across the closing line; at least
#: OUTLINE_MIN_BINS bins must hold points for a verdict.
OUTLINE_REACH = 0.018
OUTLINE_BAND = 0.012
OUTLINE_OUTSIDE = 0.012
OUTLINE_BIN = 0.006
OUTLINE_MIN_BINS = 3
#: Whether new proposers run the outline check (the ``outline_check`` argument's default; benchmarks turn it
#: off for a run to measure what it does).
OUTLINE_CHECK = True
#: Bins along the closing axis, and the widest gap (in bins) still counted as the same object.
BIN = 0.002
GAP_BINS = 3
#: Neighbouring bins whose height ranges are further apart than this belong to two objects (m).
HEIGHT_STEP = 0.008


class AntipodalGraspProposer:
    """Antipodal grasps for a parallel-jaw Robotiq 2F-85 from a scene point cloud (see module docstring)."""

    def __init__(
        self,
        max_grasps: int = 100,
        seed: int = 0,
        *,
        voxel_size: float = 0.006,
        normal_radius: float = 0.013,
        num_samples: int = 150,
        friction_coefficient: float = 0.5,
        line_tolerance: float = 0.004,
        min_width: float = 0.004,
        table_clearance: float = 0.003,
        suppression_radius: float = 0.012,
        extra_samples: int = 100,
        geometry: GripperGeometry | None = None,
        compiled: bool = True,
        outline_check: bool | None = None,
    ) -> None:
        if max_grasps < 0:
            raise ValueError(f"max_grasps must be >= 0, got {max_grasps}")
        if voxel_size <= 0 or normal_radius <= 0:
            raise ValueError("voxel_size and normal_radius must be positive (metres)")
        if friction_coefficient <= 0:
            raise ValueError(f"friction_coefficient must be positive, got {friction_coefficient}")
        self.max_grasps = int(max_grasps)
        self.seed = int(seed)
        self.voxel_size = voxel_size
        self.normal_radius = normal_radius
        self.num_samples = num_samples
        self.cos_cone = math.cos(math.atan(friction_coefficient))
        self.line_tolerance = line_tolerance
        self.min_width = min_width
        self.table_clearance = table_clearance
        self.suppression_radius = suppression_radius
        self.extra_samples = int(extra_samples)
        #: Rank straight-down grasps whose pads meet the outline outside the friction cone with those whose
        #: observed normals leave it (see :func:`outline_angles`).
        self.outline_check = OUTLINE_CHECK if outline_check is None else bool(outline_check)
        self.friction_angle = math.degrees(math.atan(friction_coefficient))
        self.geometry = geometry or robotiq_geometry(sweep=PREGRASP_DISTANCE)
        #: False runs the numpy reference of every compiled loop (the same candidates, slower): a check.
        self.compiled = bool(compiled)
        #: Widest object the fingers can pass around with the executor's clearance on each side.
        self.max_width = self.geometry.max_opening - 0.004
        #: The hulls' corners per opening, padded (a corner repeated) into one array for the compiled
        #: table check, and the real count of each.
        corners = self.geometry.corners
        self._corner_counts = np.array([len(c) for c in corners], dtype=np.int64)
        self._corner_table = np.stack(
            [np.r_[c, np.repeat(c[:1], max(self._corner_counts) - len(c), axis=0)] for c in corners]
        )

    # ------------------------------------------------------------------------------------------------
    def propose(
        self,
        cloud: PointCloud,
        workspace: Workspace = DEFAULT_WORKSPACE,
        rng: np.random.Generator | None = None,
    ) -> GraspSet:
        """At most ``max_grasps`` candidates, best first; empty (not an error) when nothing is graspable."""
        rng = np.random.default_rng(self.seed) if rng is None else rng
        prepared = self._prepare(cloud, workspace) if self.max_grasps > 0 else None
        if prepared is None:
            return GraspSet()
        points, normals, tree, segments, table_z, coarse = prepared
        cands = self._candidates(points, normals, tree, rng, table_z, coarse, segments)
        if not cands:
            return GraspSet()
        pos = np.array([c[0] for c in cands])
        rot = np.array([c[1] for c in cands])
        width = np.array([c[2] for c in cands])
        score = np.array([c[3] for c in cands])
        inside = workspace.contains(pos)
        pos, rot, width, score = pos[inside], rot[inside], width[inside], score[inside]
        if len(pos) == 0:
            return GraspSet()
        if self.outline_check:
            # only a grasp scored above the out-of-cone score can be lowered
            weak = OUT_OF_CONE_QUALITY**2
            check = np.flatnonzero(score > weak)
            angles = outline_angles(points, tree, segments, pos[check], rot[check], width[check])
            askew = (np.nan_to_num(angles, nan=0.0) > self.friction_angle).any(axis=1)
            score[check[askew]] = weak  # score is this call's own array (indexed above)
        order = self._diverse_order(pos, rot, score, points, tree, segments)
        order = order[: self.max_grasps]
        quats = Rotation.from_matrix(rot[order]).as_quat()  # (x, y, z, w)
        return GraspSet(pos[order], quats, width[order], score[order])

    def _prepare(self, cloud: PointCloud, workspace: Workspace) -> _Prepared | None:
        """Downsampled points, outward normals, their tree, segments, table height and the collision
        cloud; None when too little of the cloud is left to grasp."""
        clean = clean_points(cloud, workspace, table_clearance=0.0005)
        if len(clean) < 10:
            return None
        points, normals = downsample_with_normals(clean, self.voxel_size, self.normal_radius)
        if cloud.normals is None:
            normals = orient_outwards(points, normals, clean.viewpoints)
        tree = cKDTree(points)
        segments = None
        if clean.object_ids is not None:
            segments = np.asarray(clean.object_ids)[cKDTree(clean.points).query(points)[1]]
        coarse = _voxel_centres(points, COLLISION_VOXEL) if COLLISION_VOXEL > self.voxel_size else points
        return points, normals, tree, segments, workspace.z[0], coarse

    def diagnose(self, cloud: PointCloud, object_id: int, workspace: Workspace = DEFAULT_WORKSPACE) -> str:
        """Why an object of a segmented cloud may have no grasp: every contact on it is tried (not the
        sampled few), and the first stage at which all of them fail is named.

        One of ``"not in the cloud"``, ``"too few points"`` (fewer than ``COVERAGE_MIN_POINTS`` after
        downsampling: the third round skips it), ``"no antipodal fit on it"`` (no frame the pads fit whose
        centre lies on it: its contacts only pair up across a neighbour, as when one lies on top of it),
        ``"every fit on it collides"``, or ``"missed by sampling"`` (a collision-free grasp of its own
        exists that the sampled contacts did not find). Owners follow the env's rule
        (:func:`~vlgrasp_env.grasping.assignment.grasp_owners`). For benchmarks; not used when proposing.
        """
        from vlgrasp_env.grasping.assignment import grasp_owners

        if cloud.object_ids is None:
            raise ValueError("diagnose needs a segmented cloud (PointCloud.object_ids)")
        ids = np.asarray(cloud.object_ids)
        prepared = self._prepare(cloud, workspace)
        if prepared is None:
            return "not in the cloud"
        points, normals, tree, segments, table_z, coarse = prepared
        assert segments is not None
        on = np.flatnonzero(segments == object_id)
        if on.size == 0:
            return "not in the cloud"
        if on.size < COVERAGE_MIN_POINTS:
            return "too few points"
        fitted: list[NDArray[np.float64]] = []
        found = self._evaluate(points, normals, tree, on, table_z, coarse, GUARANTEE_AXIS_TURNS_DEG, fitted)

        def on_it(centres: NDArray[np.float64]) -> bool:
            centres = centres.reshape(-1, 3)
            centres = centres[workspace.contains(centres)] if len(centres) else centres
            return bool((grasp_owners(cloud.points, ids, centres) == object_id).any())

        if not fitted or not on_it(np.concatenate(fitted)):
            return "no antipodal fit on it"
        if not found or not on_it(np.array([c[0] for c in found])):
            return "every fit on it collides"
        return "missed by sampling"

    # ------------------------------------------------------------------------------------------------
    def _sample_order(self, points: NDArray[np.float64], rng: np.random.Generator) -> NDArray[np.intp]:
        """Point indices, one random point per 1.5 cm cell first: small objects get sampled too."""
        cells = np.floor(points / 0.015).astype(np.int64)
        cell_id = _row_inverse(cells)
        perm = rng.permutation(len(points))
        by_cell = perm[np.argsort(cell_id[perm], kind="stable")]
        sorted_cells = cell_id[by_cell]
        starts = np.r_[0, np.flatnonzero(np.diff(sorted_cells)) + 1]
        rank = np.arange(len(by_cell)) - np.repeat(starts, np.diff(np.r_[starts, len(by_cell)]))
        tie = rng.random(len(by_cell))
        return by_cell[np.lexsort((tie, rank))]

    def _contact_axes(
        self,
        points: NDArray[np.float64],
        normals: NDArray[np.float64],
        tree: cKDTree,
        samples: NDArray[np.intp],
        turns: tuple[float, ...] | None = None,
    ) -> tuple[NDArray[np.intp], NDArray[np.float64]]:
        """Closing directions per sampled contact: into the surface, and across the local footprint.

        Returns (contact index, horizontal unit axis) pairs; a contact gets both directions unless they
        agree within 25 degrees.
        """
        n = normals[samples]
        horizontal = np.c_[n[:, :2], np.zeros(len(samples))]
        h_norm = np.linalg.norm(horizontal, axis=1)
        _, foot = tree.query(points[samples], k=24, distance_upper_bound=0.02)
        valid = foot < len(points)
        xy = np.where(valid[..., None], points[np.minimum(foot, len(points) - 1), :2], 0.0)
        count = np.maximum(valid.sum(axis=1), 1)[:, None]
        centred = np.where(valid[..., None], xy - xy.sum(axis=1)[:, None] / count[:, None], 0.0)
        scatter = np.einsum("ski,skj->sij", centred, centred) + 1e-12 * np.eye(2)
        minor = np.c_[minor_axes_2x2(scatter), np.zeros(len(samples))]  # narrowest direction of the footprint
        into = -horizontal / np.maximum(h_norm, 1e-12)[:, None]
        has_into = h_norm > 0.5
        contacts, axes = [samples[has_into]], [into[has_into]]
        # the footprint's narrow direction, then turned by +-60 degrees: in a pile, one of them is
        # usually the direction with room for the fingers
        for turn in EXTRA_AXIS_TURNS_DEG if turns is None else turns:
            a = math.radians(turn)
            cand = np.c_[
                math.cos(a) * minor[:, 0] - math.sin(a) * minor[:, 1],
                math.sin(a) * minor[:, 0] + math.cos(a) * minor[:, 1],
                np.zeros(len(samples)),
            ]
            distinct = ~has_into | (np.abs(np.einsum("ij,ij->i", cand, into)) < math.cos(math.radians(25.0)))
            contacts.append(samples[distinct])
            axes.append(cand[distinct])
        return np.concatenate(contacts), np.concatenate(axes)

    def _candidates(
        self,
        points: NDArray[np.float64],
        normals: NDArray[np.float64],
        tree: cKDTree,
        rng: np.random.Generator,
        table_z: float,
        coarse: NDArray[np.float64],
        segments: NDArray[np.int64] | None = None,
    ) -> list[tuple[NDArray[np.float64], NDArray[np.float64], float, float]]:
        order = self._sample_order(points, rng)
        out = self._evaluate(points, normals, tree, order[: self.num_samples], table_z, coarse)
        sampled = np.zeros(len(points), dtype=bool)
        sampled[order[: self.num_samples]] = True
        if self.extra_samples > 0:
            # second round on what is still bare: contacts sampled only where no grasp centre lies within
            # GUARANTEE_RADIUS (seen from above), with more closing directions per contact
            bare = ~sampled
            if out:
                dist, _ = cKDTree(np.array([c[0][:2] for c in out])).query(
                    points[:, :2], distance_upper_bound=GUARANTEE_RADIUS
                )
                bare &= ~np.isfinite(dist)
            extra = order[bare[order]][: self.extra_samples]
            sampled[extra] = True
            if extra.size:
                out += self._evaluate(points, normals, tree, extra, table_z, coarse, GUARANTEE_AXIS_TURNS_DEG)
        if segments is None:
            return out
        # third round: objects still without a grasp get contacts of their own
        owned = segments[tree.query(np.array([c[0] for c in out]))[1]] if out else np.zeros(0, np.int64)
        ids, counts = np.unique(segments, return_counts=True)
        bare_ids = ids[(counts >= COVERAGE_MIN_POINTS) & ~np.isin(ids, owned)]
        fresh = order[~sampled[order]]
        picks = [fresh[segments[fresh] == i][:COVERAGE_SAMPLES] for i in bare_ids]
        if picks:
            more = np.concatenate(picks)
            out += self._evaluate(points, normals, tree, more, table_z, coarse, GUARANTEE_AXIS_TURNS_DEG)
        return out

    def _evaluate(
        self,
        points: NDArray[np.float64],
        normals: NDArray[np.float64],
        tree: cKDTree,
        samples: NDArray[np.intp],
        table_z: float,
        coarse: NDArray[np.float64],
        turns: tuple[float, ...] | None = None,
        fitted: list[NDArray[np.float64]] | None = None,
        passes: tuple[tuple[float, float], ...] | None = None,
    ) -> list[tuple[NDArray[np.float64], NDArray[np.float64], float, float]]:
        """Collision-free grasps at the sampled contacts: every pass of PASSES, retries only where needed.

        ``fitted``, when given, collects the centres of the frames whose pads fit (before collisions).
        """
        coarse32 = coarse.astype(np.float32)
        contacts, axes = self._contact_axes(points, normals, tree, samples, turns)
        pts32, nrm32 = points.astype(np.float32), normals.astype(np.float32)
        grid = _Grid.build(pts32, nrm32, exact=points)
        coarse_grid = _Grid.build(coarse32, cell=0.02) if self.compiled else None
        down = np.array([0.0, 0.0, -1.0])
        approach = down - row_dot(axes, down)[:, None] * axes
        out: list[tuple[NDArray[np.float64], NDArray[np.float64], float, float]] = []
        # chunks of nearby contacts, so each chunk only needs the cloud around it
        cells = np.floor(points[contacts, :2] / 0.04).astype(np.int64)
        todo = np.lexsort((cells[:, 1], cells[:, 0]))
        # a region that already has a grasp needs no retries: only uncovered regions pay for tilting
        region = _row_inverse(np.floor(points[contacts] / RETRY_REGION).astype(np.int64))
        covered = np.zeros(int(region.max()) + 1 if len(region) else 0, dtype=bool)
        # the gripper's grid box within this distance of the grasp centre, seen from above
        grid_radius = math.hypot(GRID_UPPER[0] - GRID_LOWER[0], GRID_UPPER[1] - GRID_LOWER[1]) / 2 + 1e-3
        # the closing axis does not change with the pass: its duplicate bin is computed once
        axis_bins = half_turn_bins(axes[:, 0], axes[:, 1], DUPLICATE_AXIS_BIN_DEG) if self.compiled else None
        for tilt, below_top in PASSES if passes is None else passes:
            if todo.size == 0:
                break
            retry: list[NDArray[np.intp]] = []
            # every frame of the pass at once (elementwise: the same rotations as chunk by chunk)
            pass_frames = _frames(axes[todo], approach[todo], math.radians(tilt))
            for start in range(0, len(todo), CHUNK):
                chunk = todo[start : start + CHUNK]
                frames = pass_frames[start : start + CHUNK]
                rot = frames.astype(np.float32)
                at = points[contacts[chunk]]
                # the gripper reaches 0.1 m sideways from its axis; a tilted axis leans further out
                margin = 0.11 + 0.22 * math.sin(math.radians(abs(tilt)))
                lo_xy, hi_xy = at[:, :2].min(axis=0) - margin, at[:, :2].max(axis=0) + margin
                at32 = at.astype(np.float32)
                if self.compiled:
                    if tilt == 0.0:  # approach straight down: each lane is a vertical slab
                        buffers = _lane_buffers_vertical(grid, at32, rot, self.max_width)
                    else:  # the points near the chunk, as the numpy path selects them
                        buffers = _lane_buffers(grid, at32, rot, self.max_width, np.r_[lo_xy, hi_xy])
                    centre, width, quality, ok = self._fit_compiled(at, frames, *buffers, table_z, below_top)
                else:
                    near = np.all((points[:, :2] >= lo_xy) & (points[:, :2] <= hi_xy), axis=1)
                    if tilt == 0.0:
                        lanes = _lane_points_vertical(
                            cKDTree(points[:, :2]), pts32, nrm32, at32, rot, self.max_width
                        )
                    else:
                        lanes = _lane_points(pts32[near], nrm32[near], at32, rot, self.max_width)
                    centre, width, quality, ok = self._fit(at, frames, *lanes, table_z, below_top)
                if axis_bins is None:
                    ok &= _first_of_duplicates(centre, frames[:, :, 0], quality, ok)
                else:
                    ok &= kernels.first_of_duplicates(centre, axis_bins[chunk], quality, ok, DUPLICATE_CELL)
                if fitted is not None:
                    fitted.append(centre[ok])
                free = np.zeros(len(chunk), dtype=bool)
                if ok.any():
                    # collisions are checked on a coarser cloud: a finger cannot pass between its samples
                    if tilt == 0.0:
                        # vertical approach: only points within grid_radius of the axis (seen from
                        # above) can reach the gripper's grid box
                        cloud_c, reach, cloud_cells = coarse32, grid_radius, coarse_grid
                    else:
                        near_c = np.all((coarse[:, :2] >= lo_xy) & (coarse[:, :2] <= hi_xy), axis=1)
                        cloud_c, reach, cloud_cells = coarse32[near_c], None, None
                    free[ok] = self._collision_free(
                        cloud_c, reach, at[ok], centre[ok], frames[ok], width[ok], table_z, cloud_cells
                    )
                tilt_cos = -frames[:, 2, 2]  # cosine of the approach's angle to gravity
                for k in np.flatnonzero(free):
                    score = float(quality[k] ** 2 * (0.55 + 0.45 * tilt_cos[k]))
                    out.append((centre[k], frames[k], float(width[k]), score))
                covered[region[chunk[free]]] = True
                # only grasps that fit but collide are retried, with a shallower or tilted approach
                retry.append(chunk[ok & ~free])
            todo = np.concatenate(retry) if retry else np.zeros(0, dtype=np.intp)
            todo = todo[~covered[region[todo]]]
        return out

    def _fit(
        self,
        contact: NDArray[np.float64],
        frame: NDArray[np.float64],
        local: NDArray[np.float32],
        normals: NDArray[np.float32],
        lane: NDArray[np.bool_],
        table_z: float,
        below_top: float = 0.016,
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.bool_]]:
        """Place the pads on the material around each contact along its frame's closing axis (batched).

        ``local`` (C, L, 3) holds the cloud points in the lane the pads sweep, in each candidate's frame at
        its contact, with their ``normals`` (world frame) and a validity mask ``lane`` (rows are padded;
        see :func:`_lane_points`). The grasp
        depth puts the pad centres a little below the local top (as seen along the approach), never so low
        that the fingertips touch the table. The material between the pads is the run of occupied 2 mm
        bins along the closing axis that contains the contact, cut at the first gap (a neighbour). Its two
        ends are the antipodal contacts: an observed normal there must lie in the friction cone, an
        unobserved side (the cameras cannot see every face) gets a neutral quality.
        Returns centres (C, 3), widths, qualities and a validity mask.
        """
        c = len(contact)
        u, w = local[..., 0], local[..., 2]
        column = lane & (np.abs(u) < 0.01)
        top = np.where(column, w, np.inf).min(axis=1).astype(np.float64)
        depth = np.where(np.isfinite(top), top + below_top, 0.0)
        centre = contact + frame[:, :, 2] * depth[:, None]
        fzz = frame[:, 2, 2]
        lowest = table_z + MIN_PAD_CLEARANCE + PAD_HALF_LENGTH * np.abs(fzz)
        low = centre[:, 2] < lowest
        ok = ~(low & (fzz > -0.3))
        depth = depth + np.where(low & ok, (lowest - centre[:, 2]) / np.minimum(fzz, -0.3), 0.0)
        centre = contact + frame[:, :, 2] * depth[:, None]
        slab = lane & (np.abs(w - depth[:, None].astype(np.float32)) < PAD_HALF_LENGTH)
        ok &= slab.sum(axis=1) >= 3
        # occupancy of 2 mm bins along the closing axis, runs bridged over gaps of up to GAP_BINS
        nbins = math.ceil(2 * self.max_width / BIN)
        rows, cols = np.nonzero(slab)
        bins = np.clip(((u[rows, cols] + self.max_width) / BIN).astype(np.int64), 0, nbins - 1)
        occ = np.zeros((c, nbins), dtype=bool)
        occ[rows, bins] = True
        csum = np.concatenate([np.zeros((c, 1), np.int64), np.cumsum(occ, axis=1)], axis=1)
        idx = np.arange(nbins)
        left = csum[:, idx] - csum[:, np.maximum(idx - GAP_BINS, 0)] > 0
        right = csum[:, np.minimum(idx + 1 + GAP_BINS, nbins)] - csum[:, idx + 1] > 0
        conn = occ | (left & right)
        # a step in the top surface between neighbouring occupied bins is where one object meets another
        # (each bin's points span a height range; a steep side of one object fills the range between
        # two bins, the gap between two objects of different heights leaves it empty)
        top_bin = np.full((c, nbins), np.inf)
        bottom_bin = np.full((c, nbins), -np.inf)
        np.minimum.at(top_bin, (rows, bins), w[rows, cols])
        np.maximum.at(bottom_bin, (rows, bins), w[rows, cols])
        prev = np.maximum.accumulate(np.where(occ, idx, -1), axis=1)
        prev = np.concatenate([np.full((c, 1), -1), prev[:, :-1]], axis=1)
        prev_top = np.take_along_axis(top_bin, np.maximum(prev, 0), axis=1)
        prev_bottom = np.take_along_axis(bottom_bin, np.maximum(prev, 0), axis=1)
        with np.errstate(invalid="ignore"):  # empty bins hold +-inf
            separation = np.maximum(top_bin - prev_bottom, prev_top - bottom_bin)
            step = occ & (prev >= 0) & (separation > HEIGHT_STEP)
        starts = conn & ~np.concatenate([np.zeros((c, 1), bool), conn[:, :-1]], axis=1)
        starts |= step & conn
        label = np.where(conn, np.cumsum(starts, axis=1), 0)
        b0 = int(self.max_width / BIN)
        dist = np.where(occ, np.abs(idx - b0), nbins + 1)
        target = label[np.arange(c), np.argmin(dist, axis=1)]
        member = (label == target[:, None]) & (target[:, None] > 0)
        ok &= member.any(axis=1)
        lo_bin = np.where(member, idx, nbins).min(axis=1)
        hi_bin = np.where(member, idx, -1).max(axis=1)
        lo = lo_bin * BIN - self.max_width
        hi = (hi_bin + 1) * BIN - self.max_width
        width = np.where(ok, hi - lo, 0.0) + 0.5 * self.voxel_size  # the solid reaches past the samples
        ok &= (width <= self.max_width) & (width >= self.min_width)
        centre = centre + frame[:, :, 0] * np.where(ok, 0.5 * (lo + hi), 0.0)[:, None]
        quality = np.ones(c)
        for end, outward in ((lo, -1.0), (hi, 1.0)):
            near_end = slab & (np.abs(u - end[:, None].astype(np.float32)) < BIN + 0.5 * self.voxel_size)
            r, k = np.nonzero(near_end)
            seen = np.zeros(c, dtype=bool)
            best = np.full(c, -np.inf)
            if r.size:
                n_local = np.einsum("pj,pjm->pm", normals[r, k], frame[r].astype(np.float32))
                # the pads slide along the approach, so on a convex side they touch where the surface
                # is parallel to the approach: judge the normal's component across the approach only
                across = np.sqrt(n_local[:, 0] * n_local[:, 0] + n_local[:, 1] * n_local[:, 1])
                side = across > 0.3
                seen[r[side]] = True
                np.maximum.at(best, r[side], n_local[side, 0] * outward / across[side])
            # an end whose observed normals all leave the friction cone is most often a neighbour's
            # surface or a noisy normal at a crease: kept, but ranked well below sound grasps
            in_cone = best >= self.cos_cone
            end_quality = np.where(seen, np.where(in_cone, best, OUT_OF_CONE_QUALITY), UNSEEN_SIDE_QUALITY)
            quality = np.minimum(quality, end_quality)
        return centre, width, quality, ok

    def _fit_compiled(
        self,
        contact: NDArray[np.float64],
        frame: NDArray[np.float64],
        counts: NDArray[np.int64],
        local: NDArray[np.float32],
        normals: NDArray[np.float32],
        table_z: float,
        below_top: float = 0.016,
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.bool_]]:
        """:meth:`_fit` as one compiled loop per candidate over the lane search's buffers (``counts[k]``
        rows from slot 0): the same float32 and float64 arithmetic, so the same centres, widths,
        qualities and validity."""
        c = len(contact)
        centre, width, quality = np.empty((c, 3)), np.empty(c), np.empty(c)
        ok = np.empty(c, dtype=bool)
        end_tolerance = BIN + 0.5 * self.voxel_size
        thresholds = np.array(
            [0.01, PAD_HALF_LENGTH, self.max_width, BIN, end_tolerance, 0.3], dtype=np.float32
        )
        limits = np.array(
            [
                PAD_HALF_LENGTH,
                self.max_width,
                BIN,
                HEIGHT_STEP,
                0.5 * self.voxel_size,
                self.min_width,
                self.cos_cone,
                UNSEEN_SIDE_QUALITY,
                OUT_OF_CONE_QUALITY,
            ]
        )
        kernels.fit_lanes(
            counts,
            local,
            normals,
            np.ascontiguousarray(contact, dtype=np.float64),
            np.ascontiguousarray(frame, dtype=np.float64),
            float(below_top),
            float(table_z + MIN_PAD_CLEARANCE),
            thresholds,
            limits,
            math.ceil(2 * self.max_width / BIN),
            GAP_BINS,
            centre,
            width,
            quality,
            ok,
        )
        return centre, width, quality, ok

    def _collision_free(
        self,
        cloud: NDArray[np.float32],
        reach: float | None,
        contact: NDArray[np.float64],
        centre: NDArray[np.float64],
        frame: NDArray[np.float64],
        width: NDArray[np.float64],
        table_z: float,
        cells: _Grid | None = None,
    ) -> NDArray[np.bool_]:
        """Per candidate: the open gripper misses the (coarse) cloud at the grasp and on the approach, and
        the table. ``reach``: only cloud points within this horizontal distance of the gripper base can
        touch it (valid for a vertical approach; None: test every point). ``cells``: the same cloud sorted
        into a grid, which the compiled vertical check visits instead of every point."""
        geo = self.geometry
        if len(centre) == 0:
            return np.ones(0, dtype=bool)
        opening = np.minimum(width + 2.0 * OPEN_MARGIN, geo.max_opening)
        index = geo.indices_for_gaps(opening)
        depth = np.interp(geo.angles_for_gaps(width), geo.angles, geo.depths)
        base = centre - frame[:, :, 2] * depth[:, None]
        floor = table_z + self.table_clearance - 0.002
        if self.compiled:
            approach_z = np.ascontiguousarray(frame[:, 2, :])
            free = kernels.table_clear(
                index, self._corner_table, self._corner_counts, approach_z, base[:, 2].copy(), floor
            )
        else:
            free = np.ones(len(centre), dtype=bool)
            for k in np.unique(index):
                sel = np.flatnonzero(index == k)
                corners_z = cross_dots(frame[sel, 2, :], geo.corners[k]) + base[sel, 2:3]
                free[sel] &= corners_z.min(axis=1) >= floor
        sel = np.flatnonzero(free)
        if sel.size == 0:
            return free
        if not self.compiled:
            pairs = None
            if reach is not None:
                pairs = _ball_pairs(cKDTree(cloud[:, :2].astype(np.float64)), base[sel, :2], reach)
            free[sel] = ~geo.cloud_hits(index[sel], cloud, base[sel], frame[sel], pairs)
            return free
        base32 = np.ascontiguousarray(base[sel], dtype=np.float32)
        frame32 = np.ascontiguousarray(frame[sel], dtype=np.float32)
        box = (GRID_LOWER.astype(np.float32), GRID_UPPER.astype(np.float32), np.float32(GRID_RESOLUTION))
        if cells is not None and reach is not None:
            hits = kernels.swept_hits_vertical(
                index[sel], cells.points, cells.cell_start, cells.origin, cells.cell, cells.shape,
                base32, frame32, geo.swept, *box, reach * reach,
            )  # fmt: skip
        else:
            hits = kernels.swept_hits(
                index[sel],
                np.ascontiguousarray(cloud, dtype=np.float32),
                base32,
                frame32,
                geo.swept,
                *box,
                reach is None,
                -1.0 if reach is None else reach * reach,
            )
        free[sel] = ~hits
        return free

    def _diverse_order(
        self,
        pos: NDArray[np.float64],
        rot: NDArray[np.float64],
        score: NDArray[np.float64],
        points: NDArray[np.float64],
        tree: cKDTree,
        segments: NDArray[np.int64] | None = None,
    ) -> NDArray[np.intp]:
        """Best first after suppressing near-duplicates, interleaving the objects (segments, else the
        connected clusters of the cloud)."""
        by_score = np.argsort(-score, kind="stable")
        p, x = pos[by_score], rot[by_score][:, :, 0]
        close = np.linalg.norm(p[:, None] - p[None], axis=2) < self.suppression_radius
        close &= np.abs(pairwise_cosines(x)) > math.cos(math.radians(20.0))
        suppressed = np.zeros(len(p), dtype=bool)
        kept: list[int] = []
        for n in range(len(p)):
            if not suppressed[n]:
                kept.append(int(by_score[n]))
                suppressed |= close[n]
        kept_arr = np.array(kept, dtype=np.intp)
        cluster = _clusters(points, tree, 2.0 * self.voxel_size) if segments is None else segments
        _, nearest = tree.query(pos[kept_arr])
        labels = cluster[nearest]
        rank = np.zeros(len(kept_arr), dtype=np.int64)
        seen: dict[int, int] = {}
        for n, label in enumerate(labels):
            rank[n] = seen.get(int(label), 0)
            seen[int(label)] = rank[n] + 1
        # kept_arr is already best-first, so a stable sort by rank interleaves the clusters by score
        # (spreading by patches inside a pile was measured: it lowered the lift rate of the top 10)
        return kept_arr[np.argsort(rank, kind="stable")]


def outline_angles(
    points: NDArray[np.float64],
    tree: cKDTree,
    segments: NDArray[np.int64] | None,
    centres: NDArray[np.float64],
    frames: NDArray[np.float64],
    widths: NDArray[np.float64],
) -> NDArray[np.float64]:
    """Per grasp and end (C, 2), the angle (degrees) between the closing axis and the normal of the
    object's outline where that pad meets it, seen from above; NaN where there is no verdict (a tilted
    approach, or too little outline near the end).

    Why: no camera sees most side walls, and an unseen side is given a neutral quality, so a grasp across a
    box's corner (each pad on a wall at 45 degrees to the closing axis) or on a round object's chord far
    from its centre ranked with the sound ones and slid out in the lift. The top face's edge is seen: in
    bins across the closing line, the outermost point of the grasp's own object near each end traces the
    outline, and a straight-line fit gives its slope. Sums are taken with ``np.bincount`` (sequential), so
    the result does not depend on the CPU's vector units.
    """
    c = len(centres)
    angles = np.full((c, 2), np.nan)
    vertical = frames[:, 2, 2] < -0.999
    if c == 0 or not vertical.any():
        return angles
    own = segments[tree.query(centres)[1]] if segments is not None else None
    x, y, z = frames[:, :, 0], frames[:, :, 1], frames[:, :, 2]
    nbins = round(2 * OUTLINE_REACH / OUTLINE_BIN)
    # the approach is vertical (within 2.6 degrees), so the outline's points are found seen from above; the
    # 3 mm spare covers what the slight tilt moves a point along the closing axis
    flat = cKDTree(points[:, :2])
    radius = math.hypot(OUTLINE_REACH, max(OUTLINE_BAND, OUTLINE_OUTSIDE)) + 0.003
    rows = np.flatnonzero(vertical)
    half = 0.5 * widths
    for side, sign in enumerate((-1.0, 1.0)):
        ends = centres + sign * half[:, None] * x
        found = flat.query_ball_point(ends[rows, :2], radius)
        owner = np.repeat(rows, [len(f) for f in found])
        if owner.size == 0:
            continue
        idx = np.fromiter(itertools.chain.from_iterable(found), dtype=np.intp, count=owner.size)
        d = points[idx] - centres[owner]
        u = sign * (d[:, 0] * x[owner, 0] + d[:, 1] * x[owner, 1] + d[:, 2] * x[owner, 2])
        v = d[:, 0] * y[owner, 0] + d[:, 1] * y[owner, 1] + d[:, 2] * y[owner, 2]
        w = d[:, 0] * z[owner, 0] + d[:, 1] * z[owner, 1] + d[:, 2] * z[owner, 2]
        keep = (np.abs(w) < PAD_HALF_LENGTH) & (np.abs(v) < OUTLINE_REACH)
        keep &= (u > half[owner] - OUTLINE_BAND) & (u < half[owner] + OUTLINE_OUTSIDE)
        if segments is not None and own is not None:
            keep &= segments[idx] == own[owner]
        owner, u, v = owner[keep], u[keep], v[keep]
        bins = np.clip(((v + OUTLINE_REACH) / OUTLINE_BIN).astype(np.intp), 0, nbins - 1)
        outer = np.full((c, nbins), -np.inf)
        np.maximum.at(outer, (owner, bins), u)
        filled = np.isfinite(outer)
        count = filled.sum(axis=1)
        centre_v = (np.arange(nbins) + 0.5) * OUTLINE_BIN - OUTLINE_REACH
        r, b = np.nonzero(filled)
        n = np.bincount(r, minlength=c).astype(np.float64)
        sv = np.bincount(r, centre_v[b], minlength=c)
        su = np.bincount(r, outer[r, b], minlength=c)
        svv = np.bincount(r, centre_v[b] * centre_v[b], minlength=c)
        suv = np.bincount(r, centre_v[b] * outer[r, b], minlength=c)
        with np.errstate(invalid="ignore", divide="ignore"):
            slope = (n * suv - sv * su) / (n * svv - sv * sv)
        verdict = count >= OUTLINE_MIN_BINS
        angles[verdict, side] = np.degrees(np.arctan(np.abs(slope[verdict])))
    return angles


def _first_of_duplicates(
    centre: NDArray[np.float64],
    axis: NDArray[np.float64],
    quality: NDArray[np.float64],
    ok: NDArray[np.bool_],
) -> NDArray[np.bool_]:
    """Keep the best of candidates sharing a 1 cm centre cell and a 15 degree closing-axis bin."""
    keep = np.zeros(len(centre), dtype=bool)
    idx = np.flatnonzero(ok)
    if idx.size == 0:
        return keep
    key = np.c_[
        np.floor(centre[idx] / DUPLICATE_CELL).astype(np.int64),
        half_turn_bins(axis[idx, 0], axis[idx, 1], DUPLICATE_AXIS_BIN_DEG),
    ]
    order = np.argsort(-quality[idx], kind="stable")
    _, first = np.unique(_packed_rows(key[order]), return_index=True)
    keep[idx[order[first]]] = True
    return keep


def _ball_pairs(
    tree: cKDTree, centres: NDArray[np.float64], radius: float
) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    """(candidate, point) index pairs with the point within ``radius`` of the candidate's centre.

    One tree-against-tree query that returns arrays (no per-candidate Python lists)."""
    if len(centres) == 0:
        return np.zeros(0, dtype=np.intp), np.zeros(0, dtype=np.intp)
    found = cKDTree(centres).sparse_distance_matrix(tree, radius, output_type="ndarray")
    return found["i"].astype(np.intp), found["j"].astype(np.intp)


#: Discs along the closing axis that together cover a vertical pad lane (see _lane_points_vertical).
LANE_DISCS = 5


def _lane_points_vertical(
    tree: cKDTree,
    points: NDArray[np.float32],
    normals: NDArray[np.float32],
    origins: NDArray[np.float32],
    rot: NDArray[np.float32],
    max_width: float,
) -> tuple[NDArray[np.float32], NDArray[np.float32], NDArray[np.bool_]]:
    """:func:`_lane_points` for frames with a vertical approach (horizontal x and y).

    The lane is then a thin vertical slab; a few small discs along its closing axis (``tree`` holds the
    points' xy) find its points, each point kept only from the disc whose segment of the axis it falls in,
    so nothing is counted twice and the fit sees only the lane.
    """
    c = len(origins)
    seg = 2.0 * max_width / LANE_DISCS
    offsets = (np.arange(LANE_DISCS) + 0.5) * seg - max_width
    x_xy = rot[:, :2, 0].astype(np.float64)
    centres = origins[:, None, :2] + offsets[None, :, None] * x_xy[:, None, :]
    r_disc, col = _ball_pairs(tree, centres.reshape(-1, 2), math.hypot(0.5 * seg, PAD_HALF_WIDTH) + 1e-4)
    r, disc = np.divmod(r_disc, LANE_DISCS)
    # 1-D gathers of single floats (x and y are horizontal here)
    pts_t, org_t = np.ascontiguousarray(points.T), np.ascontiguousarray(origins.T)
    rot_t = np.ascontiguousarray(rot.reshape(-1, 9).T)  # row 3 * j + c: rot[:, j, c]
    dx, dy = pts_t[0][col] - org_t[0][r], pts_t[1][col] - org_t[1][r]
    u = dx * rot_t[0][r] + dy * rot_t[3][r]
    v = dx * rot_t[1][r] + dy * rot_t[4][r]
    lo = (offsets[disc] - 0.5 * seg).astype(np.float32)
    keep = (np.abs(v) < PAD_HALF_WIDTH) & (u >= lo) & (u < lo + seg) & (np.abs(u) < max_width)
    order = np.argsort(r[keep], kind="stable")
    sel = np.flatnonzero(keep)[order]
    r, col = r[sel], col[sel]
    dz = pts_t[2][col] - org_t[2][r]
    w = dx[sel] * rot_t[2][r] + dy[sel] * rot_t[5][r] + dz * rot_t[8][r]
    return _padded(c, r, np.c_[u[sel], v[sel], w].astype(np.float32), normals[col])


def _lane_points(
    points: NDArray[np.float32],
    normals: NDArray[np.float32],
    origins: NDArray[np.float32],
    rot: NDArray[np.float32],
    max_width: float,
) -> tuple[NDArray[np.float32], NDArray[np.float32], NDArray[np.bool_]]:
    """The points in each candidate's pad lane (|v| < pad half width, |u| < max width), in its frame.

    Only two frame coordinates are computed for every point and candidate; the lane is a thin slab, so the
    full transform and the fit then run on a few hundred points per candidate. Returns padded (C, L, 3)
    local points, their world normals (C, L, 3) and the (C, L) mask of real entries.
    """
    c = len(origins)
    rot_t = np.ascontiguousarray(rot.reshape(-1, 9).T)  # row 3 * j + c: rot[:, j, c]
    # u and v of every point for every candidate, (N, C) each (broadcast multiply-adds, no BLAS)
    u = _product(points, rot_t[0::3]) - np.einsum("cj,jc->c", origins, rot_t[0::3])
    v = _product(points, rot_t[1::3]) - np.einsum("cj,jc->c", origins, rot_t[1::3])
    lane = (np.abs(v) < PAD_HALF_WIDTH) & (np.abs(u) < max_width)
    r, col = np.nonzero(lane.T)
    pts_t, org_t = np.ascontiguousarray(points.T), np.ascontiguousarray(origins.T)
    d = [pts_t[j][col] - org_t[j][r] for j in range(3)]
    w = d[0] * rot_t[2][r] + d[1] * rot_t[5][r] + d[2] * rot_t[8][r]
    return _padded(c, r, np.c_[u[col, r], v[col, r], w].astype(np.float32), normals[col])


@dataclass(frozen=True)
class _Grid:
    """The cloud sorted by cell of a 2-D (xy) grid, for the compiled lane searches and collision test."""

    points: NDArray[np.float32]
    #: The points' normals in the same order (None for a grid of points alone).
    normals: NDArray[np.float32] | None
    #: The points' exact (float64) xy in the same order, for selections made on them.
    xy: NDArray[np.float64]
    cell_start: NDArray[np.int64]
    #: Lowest and highest point of each cell (float32; an empty cell holds 0, 0).
    z_range: NDArray[np.float32]
    origin: NDArray[np.float64]
    cell: float
    shape: NDArray[np.int64]

    @staticmethod
    def build(
        points: NDArray[np.float32],
        normals: NDArray[np.float32] | None = None,
        cell: float = 0.01,
        exact: NDArray[np.float64] | None = None,
    ) -> _Grid:
        """``exact``: the float64 points that ``points`` were cast from (default: ``points`` themselves)."""
        xy = points[:, :2].astype(np.float64)
        origin = xy.min(axis=0) if len(xy) else np.zeros(2)
        idx = np.floor((xy - origin) / cell).astype(np.int64)
        shape = idx.max(axis=0) + 1 if len(xy) else np.ones(2, dtype=np.int64)
        key = idx[:, 0] * shape[1] + idx[:, 1]
        order = np.argsort(key, kind="stable")
        cells = int(shape[0] * shape[1])
        cell_start = np.searchsorted(key[order], np.arange(cells + 1)).astype(np.int64)
        z_range = np.zeros((cells, 2), dtype=np.float32)
        filled = np.flatnonzero(np.diff(cell_start))
        if filled.size:
            z = points[order, 2]
            z_range[filled, 0] = np.minimum.reduceat(z, cell_start[filled])
            z_range[filled, 1] = np.maximum.reduceat(z, cell_start[filled])
        exact_xy = xy if exact is None else np.asarray(exact, dtype=np.float64)[:, :2]
        return _Grid(
            np.ascontiguousarray(points[order]),
            None if normals is None else np.ascontiguousarray(normals[order]),
            np.ascontiguousarray(exact_xy[order]),
            cell_start,
            z_range,
            origin,
            cell,
            shape.astype(np.int64),
        )


#: What the compiled lane searches fill: the count per candidate and its rows from slot 0 (local points,
#: world normals), unpadded, as :meth:`AntipodalGraspProposer._fit_compiled` reads them.
_LaneBuffers = tuple[NDArray[np.int64], NDArray[np.float32], NDArray[np.float32]]


def _lane_points_vertical_compiled(
    grid: _Grid,
    origins: NDArray[np.float32],
    rot: NDArray[np.float32],
    max_width: float,
) -> tuple[NDArray[np.float32], NDArray[np.float32], NDArray[np.bool_]]:
    """:func:`_lane_points_vertical` as one compiled loop per candidate (the same points; their order
    within a lane differs, which the fit does not depend on)."""
    return _trimmed(*_lane_buffers_vertical(grid, origins, rot, max_width))


def _lane_buffers_vertical(
    grid: _Grid,
    origins: NDArray[np.float32],
    rot: NDArray[np.float32],
    max_width: float,
) -> _LaneBuffers:
    """The compiled vertical lane search's unpadded buffers (see :func:`_lane_points_vertical_compiled`)."""
    seg = 2.0 * max_width / LANE_DISCS
    offsets = (np.arange(LANE_DISCS) + 0.5) * seg - max_width
    seg_lo = (offsets - 0.5 * seg).astype(np.float32)
    seg_hi = seg_lo + seg  # float32, as the numpy test computes it
    if grid.normals is None:
        raise ValueError("the lane search needs a grid built with the points' normals")
    c, n = len(origins), len(grid.points)
    out = np.empty((c, max(n, 1), 3), dtype=np.float32)
    out_nrm = np.empty((c, max(n, 1), 3), dtype=np.float32)
    counts = kernels.lane_points_vertical(
        grid.points,
        grid.normals,
        grid.cell_start,
        grid.origin,
        grid.cell,
        grid.shape,
        np.ascontiguousarray(origins),
        np.ascontiguousarray(rot),
        seg_lo,
        seg_hi,
        np.float32(PAD_HALF_WIDTH),
        np.float32(max_width),
        out,
        out_nrm,
    )
    return counts, out, out_nrm


def _lane_points_compiled(
    points: NDArray[np.float32],
    normals: NDArray[np.float32],
    origins: NDArray[np.float32],
    rot: NDArray[np.float32],
    max_width: float,
) -> tuple[NDArray[np.float32], NDArray[np.float32], NDArray[np.bool_]]:
    """:func:`_lane_points` as one compiled loop per candidate (the same points; their order within a
    lane differs, which the fit does not depend on)."""
    return _trimmed(*_lane_buffers(_Grid.build(points, normals), origins, rot, max_width))


def _lane_buffers(
    grid: _Grid,
    origins: NDArray[np.float32],
    rot: NDArray[np.float32],
    max_width: float,
    near: NDArray[np.float64] | None = None,
) -> _LaneBuffers:
    """The compiled general lane search's unpadded buffers (see :func:`_lane_points_compiled`), over
    the grid's points whose exact xy lie in ``near`` (x0, y0, x1, y1, bounds included; default all)."""
    if grid.normals is None:
        raise ValueError("the lane search needs a grid built with the points' normals")
    rot_t = np.ascontiguousarray(rot.reshape(-1, 9).T)
    box = np.array([-np.inf, -np.inf, np.inf, np.inf]) if near is None else np.asarray(near, np.float64)
    if not np.all(np.isfinite(box)):  # the whole grid: its own extent
        box = np.r_[grid.origin - grid.cell, grid.origin + (grid.shape + 1) * grid.cell]
    c, n = len(origins), len(grid.points)
    out = np.empty((c, max(n, 1), 3), dtype=np.float32)
    out_nrm = np.empty((c, max(n, 1), 3), dtype=np.float32)
    counts = kernels.lane_points_general(
        grid.points,
        grid.normals,
        grid.xy,
        grid.cell_start,
        grid.z_range,
        grid.origin,
        grid.cell,
        grid.shape,
        np.ascontiguousarray(origins),
        np.ascontiguousarray(rot),
        np.einsum("cj,jc->c", origins, rot_t[0::3]).astype(np.float32),
        np.einsum("cj,jc->c", origins, rot_t[1::3]).astype(np.float32),
        np.float32(PAD_HALF_WIDTH),
        np.float32(max_width),
        box,
        np.array([grid.points[:, 2].min(), grid.points[:, 2].max()] if n else [0.0, 0.0], dtype=np.float64),
        out,
        out_nrm,
    )
    return counts, out, out_nrm


def _trimmed(
    counts: NDArray[np.int64], out: NDArray[np.float32], out_nrm: NDArray[np.float32]
) -> tuple[NDArray[np.float32], NDArray[np.float32], NDArray[np.bool_]]:
    """Per-candidate rows filled from slot 0 (``counts`` each) as the padded arrays of :func:`_padded`."""
    width = max(int(counts.max()) if len(counts) else 0, 1)
    mask = np.arange(width)[None, :] < counts[:, None]
    local, lane_nrm = out[:, :width].copy(), out_nrm[:, :width].copy()
    padding = ~mask[:, :, None]  # copyto with a broadcast mask: half the time of boolean indexing
    np.copyto(local, np.float32(1.0e3), where=padding)  # far outside every test
    np.copyto(lane_nrm, np.float32(0.0), where=padding)
    return local, lane_nrm, mask


def _padded(
    c: int, r: NDArray[np.intp], local: NDArray[np.float32], normals: NDArray[np.float32]
) -> tuple[NDArray[np.float32], NDArray[np.float32], NDArray[np.bool_]]:
    """Rows of per-pair values (sorted by candidate ``r``) as padded (C, L, .) arrays and their mask."""
    counts = np.bincount(r, minlength=c)
    width = max(int(counts.max()) if c and len(r) else 0, 1)
    slot = np.arange(len(r)) - np.repeat(np.cumsum(counts) - counts, counts)
    mask = np.zeros((c, width), dtype=bool)
    mask[r, slot] = True
    out = np.full((c, width, 3), 1.0e3, dtype=np.float32)  # far outside every test
    out[r, slot] = local
    nrm = np.zeros((c, width, 3), dtype=np.float32)
    nrm[r, slot] = normals
    return out, nrm, mask


def _product(points: NDArray[np.float32], matrix: NDArray[np.float32]) -> NDArray[np.float32]:
    """(N, 3) @ (3, M) as three broadcast multiply-adds: a threaded BLAS call costs more CPU than it saves
    at these sizes on a shared machine."""
    out = points[:, 0:1] * matrix[0]
    out += points[:, 1:2] * matrix[1]
    out += points[:, 2:3] * matrix[2]
    return out


def _voxel_centres(points: NDArray[np.float64], voxel: float) -> NDArray[np.float64]:
    """One point (the mean) per occupied voxel."""
    keys = np.floor(points / voxel).astype(np.int64)
    _, inverse, counts = np.unique(_packed_rows(keys), return_inverse=True, return_counts=True)
    # bincount adds in index order, as np.add.at does: the same sums, several times faster
    sums = np.stack([np.bincount(inverse, weights=points[:, j], minlength=len(counts)) for j in range(3)], 1)
    return sums / counts[:, None]


def _packed_rows(keys: NDArray[np.int64]) -> NDArray[np.int64]:
    """Integer rows as one int64 each, in the same lexicographic order: ``np.unique`` of these equals
    ``np.unique(keys, axis=0)`` (inverse, first index and counts) at a fraction of its cost. Rows whose
    ranges would overflow fall back to a dense rank of the rows (the same order, slower)."""
    keys = np.asarray(keys, dtype=np.int64)
    if len(keys) == 0:
        return np.zeros(0, dtype=np.int64)
    low = keys.min(axis=0)
    spans = keys.max(axis=0) - low + 1
    if float(np.prod(spans.astype(np.float64))) >= 2.0**62:
        return np.unique(keys, axis=0, return_inverse=True)[1].reshape(-1).astype(np.int64)
    flat = np.zeros(len(keys), dtype=np.int64)
    for j in range(keys.shape[1]):
        flat = flat * spans[j] + (keys[:, j] - low[j])
    return flat


def _row_inverse(keys: NDArray[np.int64]) -> NDArray[np.intp]:
    """``np.unique(keys, axis=0, return_inverse=True)[1]`` as a flat array (see :func:`_packed_rows`)."""
    return np.unique(_packed_rows(keys), return_inverse=True)[1].reshape(-1)


def _frames(axes: NDArray[np.float64], approach: NDArray[np.float64], tilt: float) -> NDArray[np.float64]:
    """Rotations (C, 3, 3) with columns (closing x, y = z cross x, approach z), approach turned by tilt."""
    approach = approach / np.linalg.norm(approach, axis=1, keepdims=True)
    side = np.cross(approach, axes)
    z = math.cos(tilt) * approach + math.sin(tilt) * side
    y = np.cross(z, axes)
    return np.stack([axes, y, z], axis=2)


def _clusters(points: NDArray[np.float64], tree: cKDTree, radius: float) -> NDArray[np.intp]:
    """Connected-component label per point (points closer than ``radius`` are connected)."""
    pairs = tree.query_pairs(radius, output_type="ndarray")
    n = len(points)
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
    _, labels = connected_components(graph, directed=False)
    return np.asarray(labels, dtype=np.intp)


def compile_kernels() -> None:
    """Compile (or load from numba's cache) every kernel the proposer calls, with the argument types of
    the real calls, so that the first proposal pays nothing extra. Cheap once the cache exists."""
    rng = np.random.default_rng(0)
    pts = rng.uniform(-0.05, 0.05, (32, 3)).astype(np.float32)
    nrm = np.tile(np.array([0.0, 0.0, 1.0], dtype=np.float32), (32, 1))
    origins = pts[:4].copy()
    x = np.c_[np.ones(4), np.zeros(4), np.zeros(4)]
    z = np.tile([0.0, 0.0, -1.0], (4, 1))
    rot = np.stack([x, np.cross(z, x), z], axis=2).astype(np.float32)
    proposer = AntipodalGraspProposer()
    for buffers in (
        _lane_buffers_vertical(_Grid.build(pts, nrm), origins, rot, 0.08),
        _lane_buffers(_Grid.build(pts, nrm), origins, rot, 0.08, np.array([-0.1, -0.1, 0.1, 0.1])),
    ):
        centre, _, quality, ok = proposer._fit_compiled(
            origins.astype(np.float64), rot.astype(np.float64), *buffers, -0.05
        )
        kernels.first_of_duplicates(centre, np.arange(4)[np.arange(4)], quality, ok, DUPLICATE_CELL)
    geo = robotiq_geometry(sweep=PREGRASP_DISTANCE)
    proposer._collision_free(
        pts, 0.1, origins.astype(np.float64), origins.astype(np.float64) + 0.05, rot.astype(np.float64),
        np.full(4, 0.03), -0.05, _Grid.build(pts, cell=0.02),
    )  # fmt: skip
    for reach in (0.1, None):
        kernels.swept_hits(
            np.zeros(4, dtype=np.intp),
            pts,
            origins,
            rot,
            geo.swept,
            GRID_LOWER.astype(np.float32),
            GRID_UPPER.astype(np.float32),
            np.float32(GRID_RESOLUTION),
            reach is None,
            -1.0 if reach is None else reach * reach,
        )


def kernel_signatures() -> int:
    """How many compiled specialisations the kernels hold (a proposal after :func:`compile_kernels`
    that adds one would have compiled during the proposal)."""
    dispatchers = (
        kernels.lane_points_vertical,
        kernels.lane_points_general,
        kernels.swept_hits,
        kernels.swept_hits_vertical,
        kernels.fit_lanes,
        kernels.table_clear,
        kernels.first_of_duplicates,
    )
    return sum(len(d.signatures) for d in dispatchers)
