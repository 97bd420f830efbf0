"""PyBullet bound to one client, and its client-free maths: the only other module that imports PyBullet.

It imports nothing of the package, so the robots can use :data:`bullet_math` while :mod:`vlgrasp_env.sim`
imports their physics constants.
"""

from __future__ import annotations

import functools
from typing import Any

import pybullet as pb

#: PyBullet's exception type (raised by a failed call).
BulletError = pb.error

#: Client-free PyBullet functions: maths on poses and camera matrices that touch no world.
_CLIENT_FREE = frozenset(
    {
        "computeProjectionMatrixFOV",
        "computeViewMatrix",
        "computeViewMatrixFromYawPitchRoll",
        "getEulerFromQuaternion",
        "getMatrixFromQuaternion",
        "getQuaternionFromEuler",
        "invertTransform",
        "multiplyTransforms",
    }
)


class Bullet:
    """PyBullet bound to one client: ``bullet.getAABB(b)`` is ``pybullet.getAABB(b, physicsClientId=c)``.

    Constants and the exception type pass through unchanged. With ``client=None`` only the client-free maths
    is available (see :data:`bullet_math`). Each bound function is made once and then cached on the object.
    """

    def __init__(self, client: int | None) -> None:
        self._client = client

    def __getattr__(self, name: str) -> Any:
        value = getattr(pb, name)
        if callable(value) and not isinstance(value, type):
            if self._client is not None:
                value = functools.partial(value, physicsClientId=self._client)
            elif name not in _CLIENT_FREE:
                raise AttributeError(f"pybullet.{name} needs a client: use Sim.bullet, not bullet_math")
        setattr(self, name, value)
        return value


#: PyBullet's client-free maths (quaternions, transforms, camera matrices) and constants.
bullet_math = Bullet(None)
