"""Compiled per-candidate loops of the antipodal proposer: pad-lane search and swept-volume collisions.

The numpy versions built (candidate, point) pair arrays and gathered them; these loops test each point
once per candidate and stop a candidate at its first collision. They repeat the numpy arithmetic
operation for operation in float32 (thresholds passed in as float32, as numpy casts them), so the
proposer's candidates are the same. ``cache=True`` keeps the compiled code next to this module (or in
``NUMBA_CACHE_DIR``): the compile is paid once per install, not per process.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import NDArray


@njit(cache=True)
def lane_points_vertical(
    points: NDArray[np.float32],
    normals: NDArray[np.float32],
    cell_start: NDArray[np.int64],
    grid_origin: NDArray[np.float64],
    grid_cell: float,
    grid_shape: NDArray[np.int64],
    origins: NDArray[np.float32],
    rot: NDArray[np.float32],
    seg_lo: NDArray[np.float32],
    seg_hi: NDArray[np.float32],
    half_width: np.float32,
    max_width: np.float32,
    out: NDArray[np.float32],
    out_nrm: NDArray[np.float32],
) -> NDArray[np.int64]:
    """Points in each vertical-approach candidate's pad lane: |v| < half width, |u| < max width, u in a
    disc segment (once per segment it falls in), written to ``out`` (local u, v, w) and ``out_nrm`` from
    slot 0; returns the count per candidate.

    ``points`` are sorted by cell of a 2-D grid (``cell_start[cell]`` .. ``cell_start[cell + 1]``; cell =
    ix * ny + iy); only cells whose centre lies within half a cell diagonal of the lane are visited."""
    c, s = origins.shape[0], seg_lo.shape[0]
    nx, ny = grid_shape[0], grid_shape[1]
    slack = 0.75 * grid_cell  # > half the cell diagonal (0.707 cells)
    counts = np.zeros(c, dtype=np.int64)
    for k in range(c):
        ox, oy, oz = origins[k, 0], origins[k, 1], origins[k, 2]
        r00, r01, r02 = rot[k, 0, 0], rot[k, 0, 1], rot[k, 0, 2]
        r10, r11, r12 = rot[k, 1, 0], rot[k, 1, 1], rot[k, 1, 2]
        r22 = rot[k, 2, 2]
        ux, uy, vx, vy = float(r00), float(r10), float(r01), float(r11)
        ext_x = float(max_width) * abs(ux) + float(half_width) * abs(vx) + slack
        ext_y = float(max_width) * abs(uy) + float(half_width) * abs(vy) + slack
        ix0 = max(int(np.floor((ox - ext_x - grid_origin[0]) / grid_cell)), 0)
        ix1 = min(int(np.floor((ox + ext_x - grid_origin[0]) / grid_cell)), nx - 1)
        iy0 = max(int(np.floor((oy - ext_y - grid_origin[1]) / grid_cell)), 0)
        iy1 = min(int(np.floor((oy + ext_y - grid_origin[1]) / grid_cell)), ny - 1)
        m = 0
        for ix in range(ix0, ix1 + 1):
            cx = grid_origin[0] + (ix + 0.5) * grid_cell - ox
            for iy in range(iy0, iy1 + 1):
                cy = grid_origin[1] + (iy + 0.5) * grid_cell - oy
                if abs(cx * ux + cy * uy) > float(max_width) + slack:
                    continue
                if abs(cx * vx + cy * vy) > float(half_width) + slack:
                    continue
                cell = ix * ny + iy
                for i in range(cell_start[cell], cell_start[cell + 1]):
                    dx = points[i, 0] - ox
                    dy = points[i, 1] - oy
                    v = dx * r01 + dy * r11
                    if not abs(v) < half_width:
                        continue
                    u = dx * r00 + dy * r10
                    if not abs(u) < max_width:
                        continue
                    for j in range(s):
                        if u >= seg_lo[j] and u < seg_hi[j]:
                            dz = points[i, 2] - oz
                            out[k, m, 0] = u
                            out[k, m, 1] = v
                            out[k, m, 2] = dx * r02 + dy * r12 + dz * r22
                            out_nrm[k, m, 0] = normals[i, 0]
                            out_nrm[k, m, 1] = normals[i, 1]
                            out_nrm[k, m, 2] = normals[i, 2]
                            m += 1
        counts[k] = m
    return counts


@njit(cache=True)
def lane_points_general(
    points: NDArray[np.float32],
    origins: NDArray[np.float32],
    rot: NDArray[np.float32],
    u_shift: NDArray[np.float32],
    v_shift: NDArray[np.float32],
    half_width: np.float32,
    max_width: np.float32,
    normals: NDArray[np.float32],
    out: NDArray[np.float32],
    out_nrm: NDArray[np.float32],
) -> NDArray[np.int64]:
    """Points in each candidate's pad lane for any frame, written from slot 0 as in
    :func:`lane_points_vertical`: u and v as point . axis - origin . axis (the shifts precomputed as
    numpy does), w from the point's offset."""
    c, n = origins.shape[0], points.shape[0]
    counts = np.zeros(c, dtype=np.int64)
    for k in range(c):
        ox, oy, oz = origins[k, 0], origins[k, 1], origins[k, 2]
        r00, r01, r02 = rot[k, 0, 0], rot[k, 0, 1], rot[k, 0, 2]
        r10, r11, r12 = rot[k, 1, 0], rot[k, 1, 1], rot[k, 1, 2]
        r20, r21, r22 = rot[k, 2, 0], rot[k, 2, 1], rot[k, 2, 2]
        m = 0
        for i in range(n):
            p0, p1, p2 = points[i, 0], points[i, 1], points[i, 2]
            v = p0 * r01 + p1 * r11 + p2 * r21 - v_shift[k]
            if not abs(v) < half_width:
                continue
            u = p0 * r00 + p1 * r10 + p2 * r20 - u_shift[k]
            if not abs(u) < max_width:
                continue
            dx, dy, dz = p0 - ox, p1 - oy, p2 - oz
            out[k, m, 0] = u
            out[k, m, 1] = v
            out[k, m, 2] = dx * r02 + dy * r12 + dz * r22
            out_nrm[k, m, 0] = normals[i, 0]
            out_nrm[k, m, 1] = normals[i, 1]
            out_nrm[k, m, 2] = normals[i, 2]
            m += 1
        counts[k] = m
    return counts


@njit(cache=True)
def swept_hits(
    index: NDArray[np.intp],
    points: NDArray[np.float32],
    base: NDArray[np.float32],
    rot: NDArray[np.float32],
    swept: NDArray[np.bool_],
    lo: NDArray[np.float32],
    hi: NDArray[np.float32],
    resolution: np.float32,
    product_y: bool,
    reach2: float,
) -> NDArray[np.bool_]:
    """Per candidate: whether a point lies in the swept voxels of opening ``index[k]`` at ``base[k]``,
    ``rot[k]``. ``product_y`` computes y as point . axis - base . axis (numpy's unpaired form), else from
    the offset; ``reach2`` (< 0: none) bounds the squared xy distance of a point from the base."""
    c, n = base.shape[0], points.shape[0]
    nx, ny, nz = swept.shape[1], swept.shape[2], swept.shape[3]
    hit = np.zeros(c, dtype=np.bool_)
    for k in range(c):
        bx, by, bz = base[k, 0], base[k, 1], base[k, 2]
        r00, r01, r02 = rot[k, 0, 0], rot[k, 0, 1], rot[k, 0, 2]
        r10, r11, r12 = rot[k, 1, 0], rot[k, 1, 1], rot[k, 1, 2]
        r20, r21, r22 = rot[k, 2, 0], rot[k, 2, 1], rot[k, 2, 2]
        y_shift = bx * r01 + by * r11 + bz * r21
        a = index[k]
        for i in range(n):
            dx = points[i, 0] - bx
            dy = points[i, 1] - by
            if reach2 >= 0.0 and float(dx) * float(dx) + float(dy) * float(dy) > reach2:
                continue
            dz = points[i, 2] - bz
            if product_y:
                y = points[i, 0] * r01 + points[i, 1] * r11 + points[i, 2] * r21 - y_shift
            else:
                y = dx * r01 + dy * r11 + dz * r21
            if not (y >= lo[1] and y < hi[1]):
                continue
            x = dx * r00 + dy * r10 + dz * r20
            if not (x >= lo[0] and x < hi[0]):
                continue
            z = dx * r02 + dy * r12 + dz * r22
            if not (z >= lo[2] and z < hi[2]):
                continue
            cx = min(int((x - lo[0]) / resolution), nx - 1)
            cy = min(int((y - lo[1]) / resolution), ny - 1)
            cz = min(int((z - lo[2]) / resolution), nz - 1)
            if swept[a, cx, cy, cz]:
                hit[k] = True
                break
    return hit


@njit(cache=True)
def scatter_extreme_2d(
    target: NDArray[np.float64],
    rows: NDArray[np.intp],
    cols: NDArray[np.intp],
    values: NDArray[np.float32],
    take_max: bool,
) -> None:
    """``np.minimum.at`` (or ``np.maximum.at``) of ``values`` into ``target[rows, cols]``, in place."""
    for i in range(rows.shape[0]):
        v = float(values[i])
        r, c = rows[i], cols[i]
        if take_max:
            if v > target[r, c]:
                target[r, c] = v
        elif v < target[r, c]:
            target[r, c] = v


@njit(cache=True)
def scatter_max_1d(target: NDArray[np.float64], rows: NDArray[np.intp], values: NDArray[np.float32]) -> None:
    """``np.maximum.at(target, rows, values)``, in place."""
    for i in range(rows.shape[0]):
        v = float(values[i])
        if v > target[rows[i]]:
            target[rows[i]] = v
