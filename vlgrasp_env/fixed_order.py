"""Arithmetic whose last bits do not depend on the CPU, for the observation path (cloud, proposer, reward).

Why: numpy hands matrix products, 1-D norms, ``inv`` and ``eigh`` to BLAS and LAPACK, and OpenBLAS picks a
kernel per CPU type (Haswell, SkylakeX, Zen, ...), each summing in its own order. An episode's grasps
are thresholds on those numbers, so a last-bit difference in a deprojected point can move a grasp across
a bin edge, and after a grasp that pushes a pile the episodes of two machines part ways
(``OPENBLAS_CORETYPE=Sandybridge`` on one machine reproduces that). These helpers use only elementwise
IEEE operations (multiply, add, divide, square root), which every CPU rounds the same way, and numpy never
fuses them. They cost about what the BLAS calls did at these sizes (3x3 rotations, a few thousand
points).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray


def rotate(points: NDArray[np.floating], rotation: NDArray[np.floating]) -> NDArray[np.float64]:
    """``points @ rotation.T`` for (N, 3) points and a 3x3 rotation, as fixed-order multiply-adds."""
    p = np.asarray(points, dtype=np.float64)
    m = np.asarray(rotation, dtype=np.float64)
    x, y, z = p[:, 0], p[:, 1], p[:, 2]
    return np.stack([x * m[i, 0] + y * m[i, 1] + z * m[i, 2] for i in range(3)], axis=1)


def row_dot(rows: NDArray[np.floating], vector: NDArray[np.floating]) -> NDArray[np.float64]:
    """``rows @ vector`` for (N, 3) rows and a 3-vector."""
    r = np.asarray(rows, dtype=np.float64)
    v = np.asarray(vector, dtype=np.float64)
    return r[:, 0] * v[0] + r[:, 1] * v[1] + r[:, 2] * v[2]


def vector_norm(vector: ArrayLike) -> float:
    """Euclidean length of one short vector, summed in order (``np.linalg.norm`` of a 1-D array goes
    through BLAS)."""
    return math.sqrt(sum(float(x) * float(x) for x in np.asarray(vector, dtype=np.float64).reshape(-1)))


def vector_dot(a: ArrayLike, b: ArrayLike) -> float:
    """Dot product of two short vectors, summed in order (``np.dot`` of 1-D arrays goes through BLAS)."""
    x = np.asarray(a, dtype=np.float64).reshape(-1)
    y = np.asarray(b, dtype=np.float64).reshape(-1)
    if x.shape != y.shape:
        raise ValueError(f"vector_dot of shapes {x.shape} and {y.shape}")
    return sum((float(u) * float(v) for u, v in zip(x, y, strict=True)), 0.0)


def cross_dots(a: NDArray[np.floating], b: NDArray[np.floating]) -> NDArray[np.float64]:
    """``a @ b.T`` for (N, 3) and (M, 3) rows: the (N, M) dot products of every pair, summed in order."""
    u, v = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    return u[:, None, 0] * v[None, :, 0] + u[:, None, 1] * v[None, :, 1] + u[:, None, 2] * v[None, :, 2]


def pairwise_cosines(units: NDArray[np.floating]) -> NDArray[np.float64]:
    """``units @ units.T`` for (N, 3) rows: the (N, N) dot products of every pair."""
    return cross_dots(units, units)


def minor_axes_2x2(matrices: NDArray[np.floating]) -> NDArray[np.float64]:
    """Unit eigenvector (S, 2) of the smaller eigenvalue of each symmetric 2x2 matrix (S, 2, 2).

    Closed form with a square root only, in place of LAPACK's ``eigh``; the sign is chosen as LAPACK's
    usually is (it does not matter to callers: a closing axis and its opposite are the same axis).
    """
    m = np.asarray(matrices, dtype=np.float64)
    a, b, c = m[:, 0, 0], m[:, 0, 1], m[:, 1, 1]
    d = 0.5 * (a - c)
    r = np.sqrt(d * d + b * b)
    v0 = np.where(d >= 0.0, b, d - r)
    v1 = np.where(d >= 0.0, -(d + r), b)
    n = np.sqrt(v0 * v0 + v1 * v1)
    ok = n > 0.0
    safe = np.where(ok, n, 1.0)
    return np.stack([np.where(ok, v0 / safe, 1.0), np.where(ok, v1 / safe, 0.0)], axis=1)


def half_turn_bins(x: NDArray[np.floating], y: NDArray[np.floating], bin_deg: float) -> NDArray[np.int64]:
    """``floor(mod(atan2(y, x), pi) / bin)`` without ``atan2``, whose vectorised versions differ by CPU
    (numpy's AVX-512 routines round otherwise): the direction is folded into [0, 180) degrees and counted
    against each bin edge by the sign of a cross product."""
    x = np.asarray(x, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    flip = (y < 0.0) | ((y == 0.0) & (x < 0.0))
    x, y = np.where(flip, -x, x), np.where(flip, -y, y)
    count = round(180.0 / bin_deg)
    bins = np.zeros(x.shape, dtype=np.int64)
    for k in range(1, count):
        angle = math.radians(k * bin_deg)
        bins += (math.cos(angle) * y - math.sin(angle) * x >= 0.0).astype(np.int64)  # at or past edge k
    return bins
