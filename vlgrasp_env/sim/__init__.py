"""A thin PyBullet wrapper: one client, bodies by name, save/restore, deterministic settings.

Every environment owns one :class:`Sim`; nothing else connects to PyBullet or imports it. DIRECT (headless)
by default, GUI for ``render_mode="human"``. The physics settings are fixed here so every run of a seed is
identical. Code that needs a PyBullet call the wrapper has no method for uses :attr:`Sim.bullet`, PyBullet
bound to the sim's client (``sim.bullet.getAABB(body)``); client-free maths (quaternions, view matrices)
goes through :data:`~vlgrasp_env.sim.bullet.bullet_math`. A private world (a measurement, a check) is
just another ``Sim()``.
"""

from __future__ import annotations

import os
import sys
import warnings
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pybullet as pb
import pybullet_data

from vlgrasp_env.sim.bullet import Bullet, BulletError, bullet_math
from vlgrasp_env.sim.physics import GRAVITY, SOLVER_ITERATIONS, TIME_STEP

__all__ = [
    "GRAVITY",
    "SOLVER_ITERATIONS",
    "TIME_STEP",
    "Bullet",
    "BulletError",
    "Sim",
    "SimClosedError",
    "bullet_math",
    "data_path",
    "display_available",
]


def data_path() -> Path:
    """The folder of PyBullet's bundled models (``pybullet_data``), on every sim's search path."""
    return Path(pybullet_data.getDataPath())


def display_available() -> bool:
    """Whether a GUI window can open (PyBullet's GUI needs an X server on Linux)."""
    if sys.platform.startswith("linux"):
        return bool(os.environ.get("DISPLAY"))
    return True


class SimClosedError(RuntimeError):
    """A :class:`Sim` used after :meth:`Sim.close`.

    PyBullet reuses a closed client's id for the next connection, so a stale id would act on another
    world; every use of a closed sim raises this instead.
    """


class Sim:
    """One PyBullet client with named bodies."""

    def __init__(self, gui: bool = False, time_step: float = TIME_STEP) -> None:
        if gui and not display_available():
            # PyBullet's GUI ends the whole process when there is no X server; run headless instead.
            warnings.warn(
                "no display found: the PyBullet GUI is replaced by headless DIRECT mode", stacklevel=2
            )
            gui = False
        self.gui = gui
        self.time_step = time_step
        self._bodies: dict[str, int] = {}
        self._closed = False
        self._client: int = -1
        self._bullet = Bullet(None)
        self._connect()

    def _connect(self) -> None:
        client = int(pb.connect(pb.GUI if self.gui else pb.DIRECT))
        if client < 0:
            raise RuntimeError("could not connect to PyBullet (GUI needs a display)")
        self._client = client
        self._bullet = Bullet(client)
        pb.setAdditionalSearchPath(pybullet_data.getDataPath(), physicsClientId=client)
        self.configure()
        if self.gui:
            pb.configureDebugVisualizer(pb.COV_ENABLE_GUI, 0, physicsClientId=client)
            pb.resetDebugVisualizerCamera(0.9, 90, -50, [0.5, 0.0, 0.0], physicsClientId=client)

    def reconnect(self) -> None:
        """An empty world on a new PyBullet connection (the client id may change).

        A client keeps every file it read, a broken URDF included, even across :meth:`reset_world`;
        only a new connection reads a repaired file again.
        """
        old = self.client
        self._bodies.clear()
        try:
            pb.disconnect(physicsClientId=old)
        except pb.error:
            pass
        self._connect()

    @property
    def client(self) -> int:
        """The PyBullet client id; raises :class:`SimClosedError` once closed (the id may be reused)."""
        if self._closed:
            raise self._closed_error()
        return self._client

    def _closed_error(self) -> SimClosedError:
        return SimClosedError(
            f"this Sim (PyBullet client {self._client}) was closed; PyBullet may have given the id to "
            "another connection, so it is not used again; create a new Sim"
        )

    @property
    def bullet(self) -> Bullet:
        """PyBullet bound to this sim's client (every call gets ``physicsClientId``); raises once closed."""
        if self._closed:
            raise self._closed_error()
        return self._bullet

    def configure(self) -> None:
        """Apply the fixed, deterministic physics settings (also after a reset of the world)."""
        pb.setGravity(0, 0, GRAVITY, physicsClientId=self.client)
        pb.setPhysicsEngineParameter(
            fixedTimeStep=self.time_step,
            numSolverIterations=SOLVER_ITERATIONS,
            deterministicOverlappingPairs=1,
            physicsClientId=self.client,
        )

    # -- bodies by name -------------------------------------------------------------------------------
    def add(self, name: str, body: int) -> int:
        """Register an already created body under ``name`` (unique)."""
        if name in self._bodies:
            raise KeyError(f"a body named {name!r} already exists")
        self._bodies[name] = body
        return body

    def load_urdf(
        self,
        name: str,
        path: str | Path,
        position: tuple[float, float, float] | np.ndarray = (0.0, 0.0, 0.0),
        orientation: tuple[float, float, float, float] | np.ndarray = (0.0, 0.0, 0.0, 1.0),
        fixed: bool = False,
        flags: int = 0,
        global_scaling: float = 1.0,
        maximal_coordinates: bool = False,
    ) -> int:
        """Load a URDF and register it under ``name``.

        ``maximal_coordinates`` loads a single-link object as a plain rigid body: cheaper to simulate than
        a multibody, and it can sleep (see :meth:`sleep`).
        """
        try:
            body = pb.loadURDF(
                str(path),
                basePosition=list(map(float, position)),
                baseOrientation=list(map(float, orientation)),
                useFixedBase=fixed,
                flags=flags,
                globalScaling=global_scaling,
                useMaximalCoordinates=maximal_coordinates,
                physicsClientId=self.client,
            )
        except pb.error as exc:  # PyBullet's message ("Cannot load URDF file.") names no file
            raise RuntimeError(f"PyBullet could not load {path} for body {name!r}: {exc}") from exc
        if body < 0:
            raise RuntimeError(f"PyBullet could not load {path} for body {name!r}")
        return self.add(name, body)

    def body(self, name: str) -> int:
        try:
            return self._bodies[name]
        except KeyError:
            raise KeyError(f"no body named {name!r}; bodies: {sorted(self._bodies)}") from None

    def name_of(self, body: int) -> str | None:
        for name, uid in self._bodies.items():
            if uid == body:
                return name
        return None

    @property
    def names(self) -> list[str]:
        return list(self._bodies)

    def __contains__(self, name: object) -> bool:
        return name in self._bodies

    def remove(self, name: str) -> None:
        pb.removeBody(self.body(name), physicsClientId=self.client)
        del self._bodies[name]

    def pose(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        """Base position (3,) and quaternion xyzw (4,) of a named body."""
        pos, orn = pb.getBasePositionAndOrientation(self.body(name), physicsClientId=self.client)
        return np.array(pos), np.array(orn)

    # -- bodies by id ----------------------------------------------------------------------------------
    def body_pose(self, body: int) -> tuple[tuple[float, float, float], tuple[float, float, float, float]]:
        """A body's base position and quaternion (x, y, z, w), as PyBullet reports them."""
        pos, orn = pb.getBasePositionAndOrientation(body, physicsClientId=self.client)
        return (pos[0], pos[1], pos[2]), (orn[0], orn[1], orn[2], orn[3])

    def set_body_pose(self, body: int, position: Sequence[float], quaternion: Sequence[float]) -> None:
        """Put a body's base at a pose at once (no physics step; its velocity is kept)."""
        pb.resetBasePositionAndOrientation(body, position, quaternion, physicsClientId=self.client)

    def body_velocity(self, body: int) -> tuple[tuple[float, ...], tuple[float, ...]]:
        """A body's base linear and angular velocity."""
        lin, ang = pb.getBaseVelocity(body, physicsClientId=self.client)
        return tuple(lin), tuple(ang)

    def aabb(self, body: int) -> tuple[tuple[float, ...], tuple[float, ...]]:
        """A body's axis-aligned bounding box: (lower corner, upper corner)."""
        lower, upper = pb.getAABB(body, physicsClientId=self.client)
        return tuple(lower), tuple(upper)

    def bodies_in_contact(self, body: int) -> set[int]:
        """The other bodies touching ``body`` after the last physics step."""
        return {c[2] for c in pb.getContactPoints(bodyA=body, physicsClientId=self.client)}

    def body_count(self) -> int:
        """How many bodies the world holds (robots, table and plane included)."""
        return int(pb.getNumBodies(physicsClientId=self.client))

    def body_ids(self) -> list[int]:
        """Every body's id, in PyBullet's order."""
        return [pb.getBodyUniqueId(i, physicsClientId=self.client) for i in range(self.body_count())]

    def overlaps(self, body: int, other: int, link: int | None = None) -> bool:
        """Whether ``body`` (only its ``link``, if given) and ``other`` touch or overlap now (no step)."""
        kwargs = {} if link is None else {"linkIndexA": link}
        return bool(pb.getClosestPoints(body, other, 0.0, physicsClientId=self.client, **kwargs))

    def set_body_velocity(self, body: int, linear: Sequence[float], angular: Sequence[float]) -> None:
        """Set a body's base velocity at once."""
        pb.resetBaseVelocity(body, linear, angular, physicsClientId=self.client)

    # -- constraints -----------------------------------------------------------------------------------
    def hold_in_world(self, body: int, position: Sequence[float], max_force: float) -> int:
        """A fixed constraint between ``body``'s base and the world at ``position``, at most ``max_force``
        (N); returns its id for :meth:`move_hold` and :meth:`release`."""
        constraint = pb.createConstraint(
            body, -1, -1, -1, pb.JOINT_FIXED, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), tuple(position),
            physicsClientId=self.client,
        )  # fmt: skip
        pb.changeConstraint(constraint, maxForce=max_force, physicsClientId=self.client)
        return int(constraint)

    def move_hold(
        self, constraint: int, position: Sequence[float], quaternion: Sequence[float], max_force: float
    ) -> None:
        """Move a world constraint's target pose (the body follows it during the next physics steps)."""
        pb.changeConstraint(
            constraint,
            jointChildPivot=position,
            jointChildFrameOrientation=quaternion,
            maxForce=max_force,
            physicsClientId=self.client,
        )

    def release(self, constraint: int) -> None:
        """Remove a constraint."""
        pb.removeConstraint(constraint, physicsClientId=self.client)

    def ray_hits(
        self, starts: Sequence[Sequence[float]], ends: Sequence[Sequence[float]]
    ) -> list[tuple[int, tuple[float, float, float]]]:
        """For each ray, the body it hits first (-1: none) and the hit position."""
        hits = pb.rayTestBatch(starts, ends, physicsClientId=self.client)
        return [(int(hit[0]), (hit[3][0], hit[3][1], hit[3][2])) for hit in hits]

    # -- time and state -------------------------------------------------------------------------------
    def step(self, n: int = 1) -> None:
        for _ in range(n):
            pb.stepSimulation(physicsClientId=self.client)

    @contextmanager
    def solver_iterations(self, iterations: int) -> Iterator[None]:
        """Temporarily use another solver iteration count (settling needs fewer than grasping)."""
        pb.setPhysicsEngineParameter(numSolverIterations=iterations, physicsClientId=self.client)
        try:
            yield
        finally:
            pb.setPhysicsEngineParameter(numSolverIterations=SOLVER_ITERATIONS, physicsClientId=self.client)

    def allow_sleep(self, body: int) -> None:
        """Let Bullet deactivate the body when it rests (a resting pile then costs almost nothing)."""
        pb.changeDynamics(
            body, -1, activationState=pb.ACTIVATION_STATE_ENABLE_SLEEPING, physicsClientId=self.client
        )

    def sleep(self, bodies: list[int]) -> None:
        """Deactivate resting bodies now; any contact with an awake body (the gripper) wakes them again."""
        for body in bodies:
            pb.changeDynamics(
                body, -1, activationState=pb.ACTIVATION_STATE_SLEEP, physicsClientId=self.client
            )

    def save(self) -> int:
        """Snapshot of the whole world (bodies must not be added or removed before :meth:`restore`)."""
        return int(pb.saveState(physicsClientId=self.client))

    def restore(self, state: int) -> None:
        pb.restoreState(stateId=state, physicsClientId=self.client)

    def discard(self, state: int) -> None:
        pb.removeState(state, physicsClientId=self.client)

    def reset_world(self) -> None:
        """Remove every body and start from an empty world with the same settings."""
        pb.resetSimulation(physicsClientId=self.client)
        self._bodies.clear()
        self.configure()

    @contextmanager
    def no_rendering(self) -> Iterator[None]:
        """Pause GUI drawing while many bodies are loaded (a no-op in DIRECT mode)."""
        if self.gui:
            pb.configureDebugVisualizer(pb.COV_ENABLE_RENDERING, 0, physicsClientId=self.client)
        try:
            yield
        finally:
            if self.gui:
                pb.configureDebugVisualizer(pb.COV_ENABLE_RENDERING, 1, physicsClientId=self.client)

    def close(self) -> None:
        if not self._closed:
            self._closed = True
            try:
                pb.disconnect(physicsClientId=self._client)
            except pb.error:
                pass

    @property
    def closed(self) -> bool:
        return self._closed
