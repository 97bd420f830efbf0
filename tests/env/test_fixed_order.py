"""The CPU-independent arithmetic of the observation path computes what numpy's BLAS-backed calls do."""

from __future__ import annotations

import math

import numpy as np
import pytest

from vlgrasp_env.fixed_order import (
    half_turn_bins,
    minor_axes_2x2,
    pairwise_cosines,
    rotate,
    row_dot,
    vector_dot,
    vector_norm,
)


def test_products_and_norms_equal_numpys_up_to_rounding() -> None:
    rng = np.random.default_rng(0)
    points, rotation, v = rng.normal(size=(50, 3)), rng.normal(size=(3, 3)), rng.normal(size=3)
    np.testing.assert_allclose(rotate(points, rotation), points @ rotation.T, atol=1e-14)
    np.testing.assert_allclose(row_dot(points, v), points @ v, atol=1e-14)
    np.testing.assert_allclose(pairwise_cosines(points), points @ points.T, atol=1e-13)
    assert vector_norm(v) == pytest.approx(float(np.linalg.norm(v)), abs=1e-15)
    assert vector_dot(v, v[::-1]) == pytest.approx(float(np.dot(v, v[::-1])), abs=1e-15)
    with pytest.raises(ValueError, match="shapes"):
        vector_dot(v, v[:2])


def test_the_minor_axis_is_lapacks_eigenvector_up_to_sign() -> None:
    rng = np.random.default_rng(1)
    m = rng.normal(size=(2000, 2, 2))
    m = m @ m.transpose(0, 2, 1)
    _, vectors = np.linalg.eigh(m)
    ours = minor_axes_2x2(m)
    np.testing.assert_allclose(np.abs(np.einsum("si,si->s", ours, vectors[:, :, 0])), 1.0, atol=1e-9)
    assert minor_axes_2x2(np.zeros((1, 2, 2))).tolist() == [[1.0, 0.0]]  # no direction: any unit axis


def test_half_turn_bins_are_the_atan2_bins() -> None:
    rng = np.random.default_rng(2)
    x, y = rng.normal(size=(2, 20000))
    x = np.r_[x, 1.0, -1.0, 0.0, -1.0]
    y = np.r_[y, 0.0, 0.0, 1.0, -0.0]  # the axis, its opposite, straight up, a negative zero
    expected = np.floor(np.mod(np.arctan2(y, x), np.pi) / math.radians(15.0)).astype(np.int64)
    assert (half_turn_bins(x, y, 15.0) == expected).all()
