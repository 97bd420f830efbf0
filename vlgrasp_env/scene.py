"""The table scene: plane + table, objects dropped scattered (stage I) or cluttered (stage II), settling.

Every wait is bounded in simulated steps (never wall-clock), with an early exit once everything is still,
so a reset can neither hang nor differ between two runs of one seed. Objects that leave the table are
removed, so the episode logic only ever sees objects in the workspace.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from vlgrasp_env.sim import Sim, SimClosedError
from vlgrasp_env.sim.transforms import euler_from_quaternion, quaternion_from_euler
from vlgrasp_env.workspace import DEFAULT_WORKSPACE, Workspace

#: Table top at z = 0 (the workspace's floor); the table reaches past the workspace on every side.
TABLE_HALF_EXTENTS = (0.35, 0.36, 0.025)
TABLE_CENTRE = (0.5, 0.0, -TABLE_HALF_EXTENTS[2])
TABLE_RGBA = (0.62, 0.57, 0.50, 1.0)
FLOOR_Z = -0.6
#: Stage II drops objects into a square of this half-size (m) so that they touch, pile and occlude.
CLUTTER_HALF_SIZE = 0.075
#: Solver iterations while settling (grasping uses the sim's 50; resting contacts converge with fewer).
SETTLE_SOLVER_ITERATIONS = 10


class ObjectLoadError(RuntimeError):
    """An object whose URDF PyBullet cannot load; the message names the object and the file."""


class SpecLike(Protocol):
    extents: tuple[float, float, float]


class CatalogLike(Protocol):
    """What the scene needs from an object catalog (``vlgrasp_env.objects.ObjectCatalog`` fits)."""

    def __getitem__(self, name: str) -> SpecLike: ...

    def urdf_path(self, name: str) -> Path: ...


@dataclass(frozen=True)
class Pose:
    """A drop pose: position (m) and roll, pitch, yaw (rad), as in arrangement files."""

    x: float
    y: float
    z: float
    roll: float = 0.0
    pitch: float = 0.0
    yaw: float = 0.0

    @property
    def position(self) -> tuple[float, float, float]:
        return (self.x, self.y, self.z)

    @property
    def quaternion(self) -> tuple[float, float, float, float]:
        return quaternion_from_euler((self.roll, self.pitch, self.yaw))

    @staticmethod
    def from_body(body: int, sim: Sim) -> Pose:
        pos, orn = sim.body_pose(body)
        roll, pitch, yaw = euler_from_quaternion(orn)
        return Pose(pos[0], pos[1], pos[2], roll, pitch, yaw)


@dataclass(frozen=True)
class SceneObject:
    """One object in the scene: its catalog ``name`` (or path), PyBullet ``body`` and sim ``key``."""

    name: str
    body: int
    key: str


@dataclass(frozen=True)
class SettleResult:
    steps: int
    settled: bool


class Scene:
    """Static plane + table and the objects on it."""

    def __init__(self, sim: Sim, catalog: CatalogLike, workspace: Workspace = DEFAULT_WORKSPACE) -> None:
        self.sim = sim
        self.catalog = catalog
        self.workspace = workspace
        self.objects: list[SceneObject] = []
        self._counter = 0
        self.settle_iterations = SETTLE_SOLVER_ITERATIONS
        self.build_static()

    # -- static world ---------------------------------------------------------------------------------
    def build_static(self) -> None:
        bullet = self.sim.bullet
        floor = bullet.createCollisionShape(bullet.GEOM_PLANE)
        self.plane = self.sim.add("plane", bullet.createMultiBody(0, floor, -1, (0, 0, FLOOR_Z)))
        col = bullet.createCollisionShape(bullet.GEOM_BOX, halfExtents=TABLE_HALF_EXTENTS)
        vis = bullet.createVisualShape(bullet.GEOM_BOX, halfExtents=TABLE_HALF_EXTENTS, rgbaColor=TABLE_RGBA)
        table = bullet.createMultiBody(0, col, vis, TABLE_CENTRE, useMaximalCoordinates=True)
        self.table = self.sim.add("table", table)
        bullet.changeDynamics(self.table, -1, lateralFriction=0.8)

    @property
    def static_bodies(self) -> tuple[int, int]:
        return (self.plane, self.table)

    # -- objects --------------------------------------------------------------------------------------
    @property
    def bodies(self) -> list[int]:
        return [obj.body for obj in self.objects]

    def by_body(self, body: int) -> SceneObject | None:
        for obj in self.objects:
            if obj.body == body:
                return obj
        return None

    def add_object(self, name: str, pose: Pose) -> SceneObject:
        """Load ``name`` (a catalog name, or a URDF path) at ``pose``, without stepping."""
        path = Path(name) if name.endswith(".urdf") else self.catalog.urdf_path(name)
        key = f"object{self._counter}"
        self._counter += 1
        try:
            body = self.sim.load_urdf(key, path, pose.position, pose.quaternion, maximal_coordinates=True)
        except SimClosedError:
            raise
        except RuntimeError as exc:
            raise ObjectLoadError(
                f"object {name!r}: PyBullet cannot load its URDF {path} ({exc}); fix the file or the meshes "
                "it names, or leave the object out of the catalog"
            ) from exc
        self.sim.allow_sleep(body)
        obj = SceneObject(name=name, body=body, key=key)
        self.objects.append(obj)
        return obj

    def remove_object(self, obj: SceneObject) -> None:
        self.sim.remove(obj.key)
        self.objects.remove(obj)

    def clear(self) -> None:
        for obj in list(self.objects):
            self.remove_object(obj)
        self._counter = 0

    def poses(self) -> list[tuple[str, Pose]]:
        return [(obj.name, Pose.from_body(obj.body, self.sim)) for obj in self.objects]

    # -- settling -------------------------------------------------------------------------------------
    def settle(
        self,
        max_steps: int = 480,
        check_every: int = 8,
        linear_tol: float = 0.02,
        angular_tol: float = 0.3,
        bodies: Sequence[int] | None = None,
        sleep: bool = True,
    ) -> SettleResult:
        """Step until every object is still (or ``max_steps``): a bounded wait with an early exit.

        Settling runs with fewer solver iterations than grasping (resting contacts need no more), and the
        objects are put to sleep at the end, so later physics steps skip the resting pile until something
        touches it.
        """
        watch = list(self.bodies if bodies is None else bodies)
        steps = 0
        settled = False
        with self.sim.solver_iterations(self.settle_iterations):
            while steps < max_steps:
                n = min(check_every, max_steps - steps)
                self.sim.step(n)
                steps += n
                if all(self._still(b, linear_tol, angular_tol) for b in watch):
                    settled = True
                    break
        if settled and sleep and bodies is None:
            self.sim.sleep(self.bodies)
        return SettleResult(steps, settled)

    def _still(self, body: int, linear_tol: float, angular_tol: float) -> bool:
        lin, ang = self.sim.body_velocity(body)
        return math.hypot(*lin) < linear_tol and math.hypot(*ang) < angular_tol

    def off_table(self, obj: SceneObject, margin: float = 0.0) -> bool:
        """True when the object's base left the workspace's x/y box or fell below the table top."""
        pos, _ = self.sim.body_pose(obj.body)
        inside = bool(
            self.workspace.contains(np.array([[pos[0], pos[1], self.workspace.z[1] / 2]]), margin)[0]
        )
        return not inside or pos[2] < self.workspace.z[0] - 0.02 or not np.all(np.isfinite(pos))

    def remove_fallen(self) -> list[SceneObject]:
        """Remove (and return) objects that left the table."""
        gone = [obj for obj in self.objects if self.off_table(obj)]
        for obj in gone:
            self.remove_object(obj)
        return gone

    # -- dropping -------------------------------------------------------------------------------------
    def _half_height(self, name: str) -> float:
        if name.endswith(".urdf"):
            return 0.05
        return 0.5 * float(max(self.catalog[name].extents))

    def _radius(self, name: str) -> float:
        if name.endswith(".urdf"):
            return 0.05
        ex = self.catalog[name].extents
        return 0.5 * float(math.hypot(ex[0], ex[1]))

    def drop_scattered(self, names: Sequence[str], rng: np.random.Generator) -> list[SceneObject]:
        """Stage I: objects spread over the drop area, apart where possible, then settled."""
        lo_x, hi_x = (
            self.workspace.x[0] + self.workspace.drop_margin,
            self.workspace.x[1] - self.workspace.drop_margin,
        )
        lo_y, hi_y = (
            self.workspace.y[0] + self.workspace.drop_margin,
            self.workspace.y[1] - self.workspace.drop_margin,
        )
        placed: list[tuple[float, float, float]] = []
        poses = []
        for name in names:
            r = self._radius(name)
            best, best_gap = (0.0, 0.0), -np.inf
            for _ in range(30):  # rejection sampling: keep the candidate farthest from the others
                x, y = rng.uniform(lo_x, hi_x), rng.uniform(lo_y, hi_y)
                gap = min((math.hypot(x - px, y - py) - r - pr for px, py, pr in placed), default=np.inf)
                if gap > best_gap:
                    best, best_gap = (x, y), gap
                if gap > 0.01:
                    break
            placed.append((best[0], best[1], r))
            z = self._half_height(name) + 0.01 + (0.0 if best_gap > 0 else 0.08)
            poses.append(Pose(best[0], best[1], z, 0.0, 0.0, float(rng.uniform(-math.pi, math.pi))))
        objs = [self.add_object(name, pose) for name, pose in zip(names, poses, strict=True)]
        self.settle()
        self.sim.sleep(self.bodies)
        return objs

    def drop_cluttered(
        self,
        names: Sequence[str],
        rng: np.random.Generator,
        half_size: float = CLUTTER_HALF_SIZE,
        wave: int = 5,
        steps_per_wave: int = 72,
        final_steps: int = 160,
    ) -> list[SceneObject]:
        """Stage II: objects dropped in waves into a small square so they touch, pile and occlude.

        Each object starts just above whatever is already under it (a downward ray test, plus the objects
        of its own wave), with a random orientation; a short bounded settle follows each wave. Low drops
        keep the pile together instead of scattering it, and waves keep the physics steps few.
        """
        ws = self.workspace
        slack = max(0.0, 0.5 * (ws.x[1] - ws.x[0]) - ws.drop_margin - half_size)
        slack_y = max(0.0, 0.5 * (ws.y[1] - ws.y[0]) - ws.drop_margin - half_size)
        cx = float(np.mean(ws.x)) + rng.uniform(-slack, slack)
        cy = float(np.mean(ws.y)) + rng.uniform(-slack_y, slack_y)
        objs: list[SceneObject] = []
        for start in range(0, len(names), max(1, wave)):
            columns: list[tuple[float, float, float, float]] = []  # this wave: x, y, radius, top z
            for name in names[start : start + max(1, wave)]:
                x, y = cx + rng.uniform(-half_size, half_size), cy + rng.uniform(-half_size, half_size)
                r, h = self._radius(name), self._half_height(name)
                below = [top for px, py, pr, top in columns if math.hypot(x - px, y - py) < r + pr]
                z = max([self.surface_height(x, y, r), *below]) + h + 0.005
                columns.append((x, y, r, z + h))
                angles = rng.uniform(-math.pi, math.pi, size=3) * np.array([0.5, 0.5, 1.0])
                objs.append(self.add_object(name, Pose(float(x), float(y), float(z), *map(float, angles))))
            self.settle(max_steps=steps_per_wave)
        self.settle(max_steps=final_steps)
        self.sim.sleep(self.bodies)  # bounded: whatever still creeps after final_steps stops here
        return objs

    def surface_height(self, x: float, y: float, radius: float = 0.0) -> float:
        """Highest object surface under a disc of ``radius`` at (x, y) (0 = the table top)."""
        offsets = [(0.0, 0.0)] + [
            (radius * math.cos(a), radius * math.sin(a))
            for a in np.linspace(0, 2 * math.pi, 8, endpoint=False)
        ]
        top = self.workspace.z[1] + 0.2
        starts = [(x + dx, y + dy, top) for dx, dy in offsets]
        ends = [(x + dx, y + dy, -0.01) for dx, dy in offsets]
        hits = self.sim.ray_hits(starts, ends)
        heights = [at[2] for body, at in hits if body >= 0 and body != self.table]
        return max(heights, default=0.0)

    def place_sequentially(
        self, items: Sequence[tuple[str, Pose]], settle_steps: int = 240
    ) -> list[SceneObject]:
        """Arrangement files: drop objects one by one at their poses, each settled (bounded) first."""
        objs = []
        for name, pose in items:
            obj = self.add_object(name, pose)
            objs.append(obj)
            self.settle(max_steps=settle_steps, bodies=[obj.body])
        self.settle(max_steps=settle_steps)
        self.sim.sleep(self.bodies)
        return objs


def rest_poses_lowest_first(scene: Scene) -> list[tuple[str, Pose]]:
    """Current poses sorted by height, the order in which they can be dropped again to rebuild the pile."""
    return sorted(scene.poses(), key=lambda item: item[1].z)


def positions(scene: Scene) -> NDArray[np.float64]:
    """(N, 3) base positions of the scene's objects, in ``scene.objects`` order."""
    bullet = scene.sim.bullet
    return np.array([bullet.getBasePositionAndOrientation(b)[0] for b in scene.bodies]).reshape(-1, 3)
