"""Physical checks of catalog objects in PyBullet: drops that must settle, vessels that must hold a ball.

Used by the tests and by ``python -m vlgrasp_env.objects check`` so that the numbers quoted for the catalog
come from one place. Physics settings match the environment's (1/240 s steps, 50 solver iterations).
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass

import numpy as np
import pybullet as pb

from vlgrasp_env.objects.catalog import ObjectCatalog
from vlgrasp_env.workspace import DEFAULT_WORKSPACE, Workspace

TIME_STEP = 1.0 / 240.0
#: "At rest from time t": from t to the end of the drop the object moves less than ``REST_DISTANCE`` (m) and
#: turns less than ``REST_ANGLE`` (rad). Judged on the pose, not on velocities, which jitter for light bodies.
REST_DISTANCE = 0.002
REST_ANGLE = 0.03


@dataclass(frozen=True)
class DropResult:
    """Outcome of dropping one object onto the table."""

    name: str
    rest_time: float | None  # simulated seconds until it stayed at rest; None if it never did
    position: tuple[float, float, float]
    inside: bool

    @property
    def ok(self) -> bool:
        return self.rest_time is not None and self.inside


@contextmanager
def table_world(table_friction: float = 0.8) -> Iterator[int]:
    """A DIRECT client with gravity, the env's solver settings and a table whose top is z = 0."""
    client = pb.connect(pb.DIRECT)
    try:
        pb.setGravity(0, 0, -9.81, physicsClientId=client)
        pb.setPhysicsEngineParameter(
            fixedTimeStep=TIME_STEP,
            numSolverIterations=50,
            deterministicOverlappingPairs=1,
            physicsClientId=client,
        )
        shape = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=[1.0, 1.0, 0.05], physicsClientId=client)
        table = pb.createMultiBody(0, shape, basePosition=[0.5, 0.0, -0.05], physicsClientId=client)
        pb.changeDynamics(table, -1, lateralFriction=table_friction, physicsClientId=client)
        yield client
    finally:
        pb.disconnect(client)


def drop(
    catalog: ObjectCatalog,
    name: str,
    client: int,
    rng: np.random.Generator,
    seconds: float = 2.0,
    workspace: Workspace = DEFAULT_WORKSPACE,
) -> DropResult:
    """Drop ``name`` at the workspace's drop height in a random orientation and watch it settle."""
    centre = workspace.center
    orn = pb.getQuaternionFromEuler(rng.uniform(0.0, 2 * np.pi, 3).tolist())
    start = [float(centre[0]), float(centre[1]), workspace.drop_height]
    body = pb.loadURDF(str(catalog.urdf_path(name)), start, orn, physicsClientId=client)
    steps = round(seconds / TIME_STEP)
    positions = np.empty((steps, 3))
    quats = np.empty((steps, 4))
    try:
        for i in range(steps):
            pb.stepSimulation(physicsClientId=client)
            pos, orn = pb.getBasePositionAndOrientation(body, physicsClientId=client)
            positions[i], quats[i] = pos, orn
    finally:
        pb.removeBody(body, physicsClientId=client)
    inside = bool(workspace.contains(positions[-1:])[0])
    moved = np.linalg.norm(positions - positions[-1], axis=1)
    turned = 2 * np.arccos(np.clip(np.abs(quats @ quats[-1]), 0.0, 1.0))
    moving = np.nonzero((moved > REST_DISTANCE) | (turned > REST_ANGLE))[0]
    last_moving = int(moving[-1]) if len(moving) else -1
    # Still moving within the last 0.25 s means it has not been seen at rest.
    rest = None if last_moving >= steps - int(0.25 / TIME_STEP) else (last_moving + 1) * TIME_STEP
    pos = positions[-1]
    return DropResult(name, rest, (float(pos[0]), float(pos[1]), float(pos[2])), inside)


def drop_all(
    catalog: ObjectCatalog, names: Iterable[str], seed: int = 0, seconds: float = 2.0
) -> list[DropResult]:
    """Drop each object in turn (alone on the table) in one physics client."""
    rng = np.random.default_rng(seed)
    with table_world() as client:
        return [drop(catalog, name, client, rng, seconds) for name in names]


def _inner_bottom(body: int, client: int) -> tuple[float, float, float]:
    """Where vertical rays hit the body lowest: the inside bottom of an upright vessel."""
    lo, hi = pb.getAABB(body, physicsClientId=client)
    xs = np.linspace(lo[0], hi[0], 15)
    ys = np.linspace(lo[1], hi[1], 15)
    starts = [[x, y, hi[2] + 0.05] for x in xs for y in ys]
    ends = [[x, y, lo[2] - 0.05] for x in xs for y in ys]
    hits = pb.rayTestBatch(starts, ends, physicsClientId=client)
    points = np.array([h[3] for h in hits if h[0] == body])
    if not len(points):
        raise RuntimeError("no ray hit the vessel")
    # The centre of the lowest hits: the middle of the inside bottom, away from the walls.
    low = points[points[:, 2] < points[:, 2].min() + 0.002]
    x, y = low[:, :2].mean(axis=0)
    return float(x), float(y), float(low[:, 2].min())


def holds_ball(catalog: ObjectCatalog, name: str, radius: float = 0.015, seconds: float = 2.0) -> bool:
    """Stand the vessel upright, drop a small ball into its opening: is the ball still inside it after?"""
    spec = catalog[name]
    with table_world() as client:
        body = pb.loadURDF(
            str(catalog.urdf_path(name)), [0.5, 0.0, spec.extents[2] / 2 + 0.001], physicsClientId=client
        )
        for _ in range(60):
            pb.stepSimulation(physicsClientId=client)
        x, y, _ = _inner_bottom(body, client)
        _, hi = pb.getAABB(body, physicsClientId=client)
        shape = pb.createCollisionShape(pb.GEOM_SPHERE, radius=radius, physicsClientId=client)
        ball = pb.createMultiBody(
            0.01, shape, basePosition=[x, y, hi[2] + radius + 0.01], physicsClientId=client
        )
        for _ in range(round(seconds / TIME_STEP)):
            pb.stepSimulation(physicsClientId=client)
        pos, _ = pb.getBasePositionAndOrientation(ball, physicsClientId=client)
        lo, hi = pb.getAABB(body, physicsClientId=client)
        return all(lo[k] < pos[k] < hi[k] for k in range(3)) and pos[2] > radius + 0.002


def clutter_step_ms(
    catalog: ObjectCatalog,
    names: Sequence[str],
    seed: int = 0,
    settle_steps: int = 60,
    timed_steps: int = 240,
) -> float:
    """Milliseconds per physics step of a pile of ``names`` dropped one by one into a 12 cm square."""
    import time

    rng = np.random.default_rng(seed)
    with table_world() as client:
        for name in names:
            x, y = rng.uniform(-0.06, 0.06, 2)
            orn = pb.getQuaternionFromEuler(rng.uniform(0.0, 2 * np.pi, 3).tolist())
            pb.loadURDF(str(catalog.urdf_path(name)), [0.5 + x, y, 0.2], orn, physicsClientId=client)
            for _ in range(settle_steps):
                pb.stepSimulation(physicsClientId=client)
        t0 = time.perf_counter()
        for _ in range(timed_steps):
            pb.stepSimulation(physicsClientId=client)
        return 1000.0 * (time.perf_counter() - t0) / timed_steps
