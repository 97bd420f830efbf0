"""Physical checks of catalog objects in PyBullet: drops that must settle, vessels that must hold a ball.

Used by the tests and by ``python -m vlgrasp_env.objects check`` so that the numbers quoted for the catalog
come from one place. Physics settings match the environment's (1/240 s steps, 50 solver iterations).
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass

import numpy as np

from vlgrasp_env.objects.catalog import ObjectCatalog
from vlgrasp_env.sim import Sim
from vlgrasp_env.sim.physics import TIME_STEP
from vlgrasp_env.sim.transforms import quaternion_from_euler
from vlgrasp_env.workspace import DEFAULT_WORKSPACE, Workspace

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
def table_world(table_friction: float = 0.8) -> Iterator[Sim]:
    """A private :class:`Sim` (the env's physics settings) with a table whose top is z = 0."""
    sim = Sim()
    try:
        bullet = sim.bullet
        shape = bullet.createCollisionShape(bullet.GEOM_BOX, halfExtents=[1.0, 1.0, 0.05])
        table = bullet.createMultiBody(0, shape, basePosition=[0.5, 0.0, -0.05])
        bullet.changeDynamics(table, -1, lateralFriction=table_friction)
        yield sim
    finally:
        sim.close()


def drop(
    catalog: ObjectCatalog,
    name: str,
    sim: Sim,
    rng: np.random.Generator,
    seconds: float = 2.0,
    workspace: Workspace = DEFAULT_WORKSPACE,
) -> DropResult:
    """Drop ``name`` at the workspace's drop height in a random orientation and watch it settle."""
    bullet = sim.bullet
    centre = workspace.center
    orn = quaternion_from_euler(rng.uniform(0.0, 2 * np.pi, 3).tolist())
    start = [float(centre[0]), float(centre[1]), workspace.drop_height]
    body = bullet.loadURDF(str(catalog.urdf_path(name)), start, orn)
    steps = round(seconds / TIME_STEP)
    positions = np.empty((steps, 3))
    quats = np.empty((steps, 4))
    try:
        for i in range(steps):
            bullet.stepSimulation()
            pos, orn = bullet.getBasePositionAndOrientation(body)
            positions[i], quats[i] = pos, orn
    finally:
        bullet.removeBody(body)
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
    with table_world() as sim:
        return [drop(catalog, name, sim, rng, seconds) for name in names]


def _inner_bottom(body: int, sim: Sim) -> tuple[float, float, float]:
    """Where vertical rays hit the body lowest: the inside bottom of an upright vessel."""
    bullet = sim.bullet
    lo, hi = bullet.getAABB(body)
    xs = np.linspace(lo[0], hi[0], 15)
    ys = np.linspace(lo[1], hi[1], 15)
    starts = [[x, y, hi[2] + 0.05] for x in xs for y in ys]
    ends = [[x, y, lo[2] - 0.05] for x in xs for y in ys]
    hits = bullet.rayTestBatch(starts, ends)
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
    with table_world() as sim:
        bullet = sim.bullet
        body = bullet.loadURDF(str(catalog.urdf_path(name)), [0.5, 0.0, spec.extents[2] / 2 + 0.001])
        for _ in range(60):
            bullet.stepSimulation()
        x, y, _ = _inner_bottom(body, sim)
        _, hi = bullet.getAABB(body)
        shape = bullet.createCollisionShape(bullet.GEOM_SPHERE, radius=radius)
        ball = bullet.createMultiBody(0.01, shape, basePosition=[x, y, hi[2] + radius + 0.01])
        for _ in range(round(seconds / TIME_STEP)):
            bullet.stepSimulation()
        pos, _ = bullet.getBasePositionAndOrientation(ball)
        lo, hi = bullet.getAABB(body)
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
    with table_world() as sim:
        bullet = sim.bullet
        for name in names:
            x, y = rng.uniform(-0.06, 0.06, 2)
            orn = quaternion_from_euler(rng.uniform(0.0, 2 * np.pi, 3).tolist())
            bullet.loadURDF(str(catalog.urdf_path(name)), [0.5 + x, y, 0.2], orn)
            for _ in range(settle_steps):
                bullet.stepSimulation()
        t0 = time.perf_counter()
        for _ in range(timed_steps):
            bullet.stepSimulation()
        return 1000.0 * (time.perf_counter() - t0) / timed_steps
