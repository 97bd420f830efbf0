"""Pose and camera maths in the project's words, over PyBullet's client-free functions.

Quaternions are (x, y, z, w), PyBullet's order; angles are radians. Each function returns exactly what the
PyBullet function it names returns (tuples of floats), so code moved onto them computes the same bits.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from vlgrasp_env.sim.bullet import bullet_math

Vector = Sequence[float]

#: Collision-shape kinds as ``getCollisionShapeData`` reports them.
GEOM_BOX: int = bullet_math.GEOM_BOX
GEOM_MESH: int = bullet_math.GEOM_MESH


def quaternion_from_euler(angles: Vector) -> tuple[float, float, float, float]:
    """The quaternion of (roll, pitch, yaw), PyBullet's ``getQuaternionFromEuler``."""
    q = bullet_math.getQuaternionFromEuler(list(angles))
    return (q[0], q[1], q[2], q[3])


def euler_from_quaternion(quaternion: Vector) -> tuple[float, float, float]:
    """(roll, pitch, yaw) of a quaternion, PyBullet's ``getEulerFromQuaternion``."""
    e = bullet_math.getEulerFromQuaternion(quaternion)
    return (e[0], e[1], e[2])


def rotation_matrix(quaternion: Vector) -> NDArray[np.float64]:
    """The 3 x 3 rotation matrix of a quaternion (rows as PyBullet's ``getMatrixFromQuaternion`` lists)."""
    return np.array(bullet_math.getMatrixFromQuaternion(quaternion)).reshape(3, 3)


def view_matrix(eye: Vector, target: Vector, up: Vector) -> tuple[float, ...]:
    """A camera's 4 x 4 view matrix, column-major (PyBullet's ``computeViewMatrix``)."""
    return tuple(bullet_math.computeViewMatrix(eye, target, up))


def projection_matrix(fov_deg: float, aspect: float, near: float, far: float) -> tuple[float, ...]:
    """A perspective camera's 4 x 4 projection matrix, column-major (``computeProjectionMatrixFOV``)."""
    return tuple(bullet_math.computeProjectionMatrixFOV(fov_deg, aspect, near, far))
