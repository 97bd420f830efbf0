"""Compiled per-candidate loops of the antipodal proposer: lane search, pad fit, collisions, duplicates.

The numpy versions built (candidate, point) pair arrays and gathered them; these loops test each point
once per candidate and stop a candidate at its first collision, and the fit runs on each lane's rows in
place rather than on padded (candidate, point, bin) arrays. They repeat the numpy arithmetic
operation for operation in float32 (thresholds passed in as float32, as numpy casts them), so the
proposer's candidates are the same. ``cache=True`` keeps the compiled code next to this module (or in
``NUMBA_CACHE_DIR``): the compile is paid once per install, not per process.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import NDArray


@njit(cache=True, inline="always")
def _cell_span(centre: float, extent: float, origin: float, cell: float, count: int) -> tuple[int, int]:
    """First and last grid cell (along one axis, clipped to the grid) that ``centre +- extent`` touches."""
    first = max(int(np.floor((centre - extent - origin) / cell)), 0)
    last = min(int(np.floor((centre + extent - origin) / cell)), count - 1)
    return first, last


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
        ix0, ix1 = _cell_span(ox, ext_x, grid_origin[0], grid_cell, nx)
        iy0, iy1 = _cell_span(oy, ext_y, grid_origin[1], grid_cell, ny)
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
    normals: NDArray[np.float32],
    xy: NDArray[np.float64],
    cell_start: NDArray[np.int64],
    z_range: NDArray[np.float32],
    grid_origin: NDArray[np.float64],
    grid_cell: float,
    grid_shape: NDArray[np.int64],
    origins: NDArray[np.float32],
    rot: NDArray[np.float32],
    u_shift: NDArray[np.float32],
    v_shift: NDArray[np.float32],
    half_width: np.float32,
    max_width: np.float32,
    near: NDArray[np.float64],
    z_bounds: NDArray[np.float64],
    out: NDArray[np.float32],
    out_nrm: NDArray[np.float32],
) -> NDArray[np.int64]:
    """Points in each candidate's pad lane for any frame, written from slot 0 as in
    :func:`lane_points_vertical`: u and v as point . axis - origin . axis (the shifts precomputed as
    numpy does), w from the point's offset. Only points whose ``xy`` (the exact coordinates) lie in the
    box ``near`` (x0, y0, x1, y1, bounds included) count, as the numpy caller's selection does.

    ``points`` are sorted by cell of a 2-D grid as in :func:`lane_points_vertical`, ``z_range[cell]`` the
    lowest and highest point of each cell: a cell (a box) whose every point lies outside the lane by more
    than rounding is skipped, which leaves the lane's points as they were. Where the approach is not
    horizontal, only the cells under the lane's part between the cloud's lowest and highest point
    (``z_bounds``) are visited."""
    c = origins.shape[0]
    nx, ny = grid_shape[0], grid_shape[1]
    half = 0.5 * grid_cell
    counts = np.zeros(c, dtype=np.int64)
    for k in range(c):
        ox, oy, oz = origins[k, 0], origins[k, 1], origins[k, 2]
        r00, r01, r02 = rot[k, 0, 0], rot[k, 0, 1], rot[k, 0, 2]
        r10, r11, r12 = rot[k, 1, 0], rot[k, 1, 1], rot[k, 1, 2]
        r20, r21, r22 = rot[k, 2, 0], rot[k, 2, 1], rot[k, 2, 2]
        x_lo, y_lo, x_hi, y_hi = near[0], near[1], near[2], near[3]
        if abs(r22) > 0.1:
            # the lane's corners at the cloud's lowest and highest z: (u, v) at the lane's edges, with
            # the approach coordinate that reaches that z (widened by a cell for rounding)
            bx0, by0, bx1, by1 = np.inf, np.inf, -np.inf, -np.inf
            for su in (-1.0, 1.0):
                for sv in (-1.0, 1.0):
                    for z in (z_bounds[0], z_bounds[1]):
                        u, v = su * float(max_width), sv * float(half_width)
                        t = (z - oz - u * r20 - v * r21) / r22
                        px = ox + u * r00 + v * r01 + t * r02
                        py = oy + u * r10 + v * r11 + t * r12
                        bx0, by0, bx1, by1 = min(bx0, px), min(by0, py), max(bx1, px), max(by1, py)
            x_lo, y_lo = max(x_lo, bx0 - grid_cell), max(y_lo, by0 - grid_cell)
            x_hi, y_hi = min(x_hi, bx1 + grid_cell), min(y_hi, by1 + grid_cell)
            if x_lo > x_hi or y_lo > y_hi:
                counts[k] = 0
                continue
        ix0, ix1 = _cell_span(0.5 * (x_lo + x_hi), 0.5 * (x_hi - x_lo), grid_origin[0], grid_cell, nx)
        iy0, iy1 = _cell_span(0.5 * (y_lo + y_hi), 0.5 * (y_hi - y_lo), grid_origin[1], grid_cell, ny)
        m = 0
        for ix in range(ix0, ix1 + 1):
            cx = grid_origin[0] + (ix + 0.5) * grid_cell - ox
            for iy in range(iy0, iy1 + 1):
                cell = ix * ny + iy
                if cell_start[cell] == cell_start[cell + 1]:
                    continue
                cy = grid_origin[1] + (iy + 0.5) * grid_cell - oy
                cz = 0.5 * (float(z_range[cell, 0]) + float(z_range[cell, 1])) - oz
                hz = 0.5 * (float(z_range[cell, 1]) - float(z_range[cell, 0]))
                v_reach = half * (abs(r01) + abs(r11)) + hz * abs(r21) + 1e-4
                if abs(cx * r01 + cy * r11 + cz * r21) > half_width + v_reach:
                    continue
                u_reach = half * (abs(r00) + abs(r10)) + hz * abs(r20) + 1e-4
                if abs(cx * r00 + cy * r10 + cz * r20) > max_width + u_reach:
                    continue
                for i in range(cell_start[cell], cell_start[cell + 1]):
                    if not (xy[i, 0] >= near[0] and xy[i, 0] <= near[2]):
                        continue
                    if not (xy[i, 1] >= near[1] and xy[i, 1] <= near[3]):
                        continue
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


@njit(cache=True, inline="always")
def _in_swept(
    dx: np.float32,
    dy: np.float32,
    dz: np.float32,
    y: np.float32,
    r: tuple[np.float32, ...],
    box: tuple[np.float32, ...],
    swept: NDArray[np.bool_],
    a: int,
) -> bool:
    """Whether a point at offset (dx, dy, dz) from the base, with frame y coordinate ``y``, lies in the
    swept voxels of opening ``a``; ``r`` the frame's axes (x then z column), ``box`` the grid's lower
    and upper corners and resolution (see :func:`swept_hits`)."""
    if not (y >= box[1] and y < box[4]):
        return False
    x = dx * r[0] + dy * r[1] + dz * r[2]
    if not (x >= box[0] and x < box[3]):
        return False
    z = dx * r[3] + dy * r[4] + dz * r[5]
    if not (z >= box[2] and z < box[5]):
        return False
    cx = min(int((x - box[0]) / box[6]), swept.shape[1] - 1)
    cy = min(int((y - box[1]) / box[6]), swept.shape[2] - 1)
    cz = min(int((z - box[2]) / box[6]), swept.shape[3] - 1)
    return swept[a, cx, cy, cz]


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
    box = (lo[0], lo[1], lo[2], hi[0], hi[1], hi[2], resolution)
    hit = np.zeros(c, dtype=np.bool_)
    for k in range(c):
        bx, by, bz = base[k, 0], base[k, 1], base[k, 2]
        r01, r11, r21 = rot[k, 0, 1], rot[k, 1, 1], rot[k, 2, 1]
        r = (rot[k, 0, 0], rot[k, 1, 0], rot[k, 2, 0], rot[k, 0, 2], rot[k, 1, 2], rot[k, 2, 2])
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
            if _in_swept(dx, dy, dz, y, r, box, swept, a):
                hit[k] = True
                break
    return hit


@njit(cache=True)
def swept_hits_vertical(
    index: NDArray[np.intp],
    points: NDArray[np.float32],
    cell_start: NDArray[np.int64],
    grid_origin: NDArray[np.float64],
    grid_cell: float,
    grid_shape: NDArray[np.int64],
    base: NDArray[np.float32],
    rot: NDArray[np.float32],
    swept: NDArray[np.bool_],
    lo: NDArray[np.float32],
    hi: NDArray[np.float32],
    resolution: np.float32,
    reach2: float,
) -> NDArray[np.bool_]:
    """:func:`swept_hits` for vertical approaches (``product_y`` False, ``reach2`` >= 0) over points
    sorted by cell of a 2-D grid (as in :func:`lane_points_vertical`): only cells that can hold a point
    within the reach and inside the box's footprint are visited, which leaves every outcome as it was
    (the skipped points fail those tests)."""
    c = base.shape[0]
    nx, ny = grid_shape[0], grid_shape[1]
    reach = np.sqrt(reach2)
    half = 0.5 * grid_cell
    slack = 0.75 * grid_cell + 1e-4  # > half the cell diagonal, plus rounding
    box = (lo[0], lo[1], lo[2], hi[0], hi[1], hi[2], resolution)
    hit = np.zeros(c, dtype=np.bool_)
    for k in range(c):
        bx, by, bz = base[k, 0], base[k, 1], base[k, 2]
        r01, r11, r21 = rot[k, 0, 1], rot[k, 1, 1], rot[k, 2, 1]
        r = (rot[k, 0, 0], rot[k, 1, 0], rot[k, 2, 0], rot[k, 0, 2], rot[k, 1, 2], rot[k, 2, 2])
        a = index[k]
        # the footprint test is exact only for horizontal closing and side axes
        flat = r[2] == 0.0 and r21 == 0.0
        xc, xh = 0.5 * (float(lo[0]) + float(hi[0])), 0.5 * (float(hi[0]) - float(lo[0])) + slack
        yc, yh = 0.5 * (float(lo[1]) + float(hi[1])), 0.5 * (float(hi[1]) - float(lo[1])) + slack
        ix0, ix1 = _cell_span(bx, reach, grid_origin[0], grid_cell, nx)
        iy0, iy1 = _cell_span(by, reach, grid_origin[1], grid_cell, ny)
        done = False
        for ix in range(ix0, ix1 + 1):
            if done:
                break
            cx = grid_origin[0] + (ix + 0.5) * grid_cell - bx
            for iy in range(iy0, iy1 + 1):
                cy = grid_origin[1] + (iy + 0.5) * grid_cell - by
                gx, gy = max(abs(cx) - half, 0.0), max(abs(cy) - half, 0.0)
                if gx * gx + gy * gy > reach2 * (1.0 + 1e-6) + 1e-12:
                    continue
                if flat:
                    if abs(cx * r[0] + cy * r[1] - xc) > xh:
                        continue
                    if abs(cx * r01 + cy * r11 - yc) > yh:
                        continue
                cell = ix * ny + iy
                for i in range(cell_start[cell], cell_start[cell + 1]):
                    dx = points[i, 0] - bx
                    dy = points[i, 1] - by
                    if float(dx) * float(dx) + float(dy) * float(dy) > reach2:
                        continue
                    dz = points[i, 2] - bz
                    if _in_swept(dx, dy, dz, dx * r01 + dy * r11 + dz * r21, r, box, swept, a):
                        hit[k] = True
                        done = True
                        break
                if done:
                    break
    return hit


@njit(cache=True)
def fit_lanes(
    counts: NDArray[np.int64],
    local: NDArray[np.float32],
    normals: NDArray[np.float32],
    contact: NDArray[np.float64],
    frame: NDArray[np.float64],
    below_top: float,
    lowest_base: float,
    thresholds: NDArray[np.float32],
    limits: NDArray[np.float64],
    nbins: int,
    gap_bins: int,
    centre: NDArray[np.float64],
    width: NDArray[np.float64],
    quality: NDArray[np.float64],
    ok: NDArray[np.bool_],
) -> None:
    """The proposer's pad fit (``AntipodalGraspProposer._fit``) for each candidate's lane, read straight
    from the lane search's buffers (``counts[k]`` rows of ``local`` and ``normals`` from slot 0).

    ``thresholds`` are the float32 comparisons and offsets numpy makes: column half-width, pad half
    length, max width, bin, end tolerance, side threshold; ``limits`` the float64 ones: pad half length,
    max width, bin, height step, half a voxel, min width, cone cosine, unseen-side and out-of-cone
    qualities. Writes centre, width, quality and the validity flag per candidate."""
    column32, half_len32, max_w32, bin32, end_tol32, side32 = (
        thresholds[0],
        thresholds[1],
        thresholds[2],
        thresholds[3],
        thresholds[4],
        thresholds[5],
    )
    half_len, max_w, bin_size, height_step = limits[0], limits[1], limits[2], limits[3]
    half_voxel, min_w, cos_cone = limits[4], limits[5], limits[6]
    unseen_q, out_of_cone_q = limits[7], limits[8]
    b0 = int(max_w / bin_size)
    occ = np.zeros(nbins, dtype=np.bool_)
    conn = np.zeros(nbins, dtype=np.bool_)
    label = np.zeros(nbins, dtype=np.int64)
    top_bin = np.empty(nbins)
    bottom_bin = np.empty(nbins)
    slab = np.zeros(local.shape[1], dtype=np.bool_)
    csum = np.zeros(nbins + 1, dtype=np.int64)
    for k in range(counts.shape[0]):
        n = counts[k]
        top = np.inf
        for j in range(n):
            if abs(local[k, j, 0]) < column32:
                w = float(local[k, j, 2])
                if w < top:
                    top = w
        depth = top + below_top if np.isfinite(top) else 0.0
        fzz = frame[k, 2, 2]
        lowest = lowest_base + half_len * abs(fzz)
        cz = contact[k, 2] + frame[k, 2, 2] * depth
        low = cz < lowest
        good = not (low and fzz > -0.3)
        if low and good:
            depth = depth + (lowest - cz) / min(fzz, -0.3)
        c0 = contact[k, 0] + frame[k, 0, 2] * depth
        c1 = contact[k, 1] + frame[k, 1, 2] * depth
        c2 = contact[k, 2] + frame[k, 2, 2] * depth
        depth32 = np.float32(depth)
        in_slab = 0
        occ[:] = False
        top_bin[:] = np.inf
        bottom_bin[:] = -np.inf
        for j in range(n):
            w32 = local[k, j, 2]
            slab[j] = abs(w32 - depth32) < half_len32
            if slab[j]:
                in_slab += 1
                b = int((local[k, j, 0] + max_w32) / bin32)
                b = min(max(b, 0), nbins - 1)
                occ[b] = True
                w = float(w32)
                if w < top_bin[b]:
                    top_bin[b] = w
                if w > bottom_bin[b]:
                    bottom_bin[b] = w
        good = good and in_slab >= 3
        # runs of occupied bins bridged over gaps of up to gap_bins, cut where the top surface steps
        csum[0] = 0
        for i in range(nbins):
            csum[i + 1] = csum[i] + (1 if occ[i] else 0)
        for i in range(nbins):
            left = csum[i] - csum[max(i - gap_bins, 0)] > 0
            right = csum[min(i + 1 + gap_bins, nbins)] - csum[i + 1] > 0
            conn[i] = occ[i] or (left and right)
        prev = -1
        run = 0
        best_dist = nbins + 1
        nearest = 0
        for i in range(nbins):
            step = False
            if occ[i] and prev >= 0:
                separation = max(top_bin[i] - bottom_bin[prev], top_bin[prev] - bottom_bin[i])
                step = separation > height_step
            start = conn[i] and (i == 0 or not conn[i - 1])
            if step and conn[i]:
                start = True
            if start:
                run += 1
            label[i] = run if conn[i] else 0
            if occ[i]:
                d = abs(i - b0)
                if d < best_dist:
                    best_dist = d
                    nearest = i
                prev = i
        target = label[nearest]
        lo_bin, hi_bin = nbins, -1
        if target > 0:
            for i in range(nbins):
                if label[i] == target:
                    lo_bin = min(lo_bin, i)
                    hi_bin = max(hi_bin, i)
        good = good and hi_bin >= 0
        lo = lo_bin * bin_size - max_w
        hi = (hi_bin + 1) * bin_size - max_w
        wd = (hi - lo if good else 0.0) + half_voxel
        good = good and wd <= max_w and wd >= min_w
        shift = 0.5 * (lo + hi) if good else 0.0
        centre[k, 0] = c0 + frame[k, 0, 0] * shift
        centre[k, 1] = c1 + frame[k, 1, 0] * shift
        centre[k, 2] = c2 + frame[k, 2, 0] * shift
        width[k] = wd
        ok[k] = good
        q_all = 1.0
        f00, f10, f20 = np.float32(frame[k, 0, 0]), np.float32(frame[k, 1, 0]), np.float32(frame[k, 2, 0])
        f01, f11, f21 = np.float32(frame[k, 0, 1]), np.float32(frame[k, 1, 1]), np.float32(frame[k, 2, 1])
        # the best normal at each end (lo: outward -1, hi: +1), both ends in one pass over the slab
        lo32, hi32 = np.float32(lo), np.float32(hi)
        minus32, plus32 = np.float32(-1.0), np.float32(1.0)
        seen_lo, seen_hi = False, False
        best_lo, best_hi = -np.inf, -np.inf
        for j in range(n):
            if not slab[j]:
                continue
            at_lo = abs(local[k, j, 0] - lo32) < end_tol32
            at_hi = abs(local[k, j, 0] - hi32) < end_tol32
            if not (at_lo or at_hi):
                continue
            m0, m1, m2 = normals[k, j, 0], normals[k, j, 1], normals[k, j, 2]
            x = m0 * f00 + m1 * f10 + m2 * f20
            y = m0 * f01 + m1 * f11 + m2 * f21
            across = np.sqrt(x * x + y * y)
            if not across > side32:
                continue
            if at_lo:
                seen_lo = True
                best_lo = max(best_lo, float(x * minus32 / across))
            if at_hi:
                seen_hi = True
                best_hi = max(best_hi, float(x * plus32 / across))
        for seen, best in ((seen_lo, best_lo), (seen_hi, best_hi)):
            if seen:
                end_q = best if best >= cos_cone else out_of_cone_q
            else:
                end_q = unseen_q
            q_all = min(q_all, end_q)
        quality[k] = q_all


@njit(cache=True)
def table_clear(
    index: NDArray[np.intp],
    corners: NDArray[np.float64],
    corner_counts: NDArray[np.int64],
    approach: NDArray[np.float64],
    base_z: NDArray[np.float64],
    floor: float,
) -> NDArray[np.bool_]:
    """Per candidate: every hull corner of opening ``index[k]`` (``corners[a, :corner_counts[a]]``, in the
    gripper frame) lies at or above ``floor`` with the base at height ``base_z[k]`` and the frame's third
    row ``approach[k]`` (the world z of its axes): the same multiply-adds as
    :func:`vlgrasp_env.fixed_order.cross_dots`."""
    c = index.shape[0]
    clear = np.ones(c, dtype=np.bool_)
    for k in range(c):
        a = index[k]
        lowest = np.inf
        for v in range(corner_counts[a]):
            z = corners[a, v, 0] * approach[k, 0] + corners[a, v, 1] * approach[k, 1]
            z = z + corners[a, v, 2] * approach[k, 2] + base_z[k]
            if z < lowest:
                lowest = z
        clear[k] = lowest >= floor
    return clear


@njit(cache=True)
def first_of_duplicates(
    centre: NDArray[np.float64],
    axis_bins: NDArray[np.int64],
    quality: NDArray[np.float64],
    ok: NDArray[np.bool_],
    cell: float,
) -> NDArray[np.bool_]:
    """Per valid candidate: whether it is the best of those sharing its centre cell (``floor(centre /
    cell)``) and closing-axis bin, the earlier one winning a tie (what a stable sort by quality and
    ``np.unique``'s first index keep)."""
    c = centre.shape[0]
    keys = np.empty((c, 4), dtype=np.int64)
    for k in range(c):
        for d in range(3):
            keys[k, d] = int(np.floor(centre[k, d] / cell))
        keys[k, 3] = axis_bins[k]
    keep = np.zeros(c, dtype=np.bool_)
    for i in range(c):
        if not ok[i]:
            continue
        best = True
        for j in range(c):
            if j == i or not ok[j]:
                continue
            if keys[j, 0] != keys[i, 0] or keys[j, 1] != keys[i, 1]:
                continue
            if keys[j, 2] != keys[i, 2] or keys[j, 3] != keys[i, 3]:
                continue
            if quality[j] > quality[i] or (quality[j] == quality[i] and j < i):
                best = False
                break
        keep[i] = best
    return keep
