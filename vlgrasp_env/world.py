"""One world set-up: a Sim with the table scene, the env's cameras and a robot, and the table of stages.

Everything that simulates the task builds its world here (the env, the encoder's scene renderer, the test
arrangement generator, the benchmarks), so a camera, a robot or the order in which bodies are added
changes in one place. The robot is added only after the objects (:meth:`World.add_robot`): object body
ids, and with them the order of contacts and the piles they settle into, do not depend on the robot kind.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Literal

import numpy as np

from vlgrasp_env import camera as cam
from vlgrasp_env.scene import Scene, SceneObject
from vlgrasp_env.sim import Sim
from vlgrasp_env.workspace import DEFAULT_WORKSPACE, Workspace

if TYPE_CHECKING:
    from vlgrasp_env.robots.base import GraspPrimitive

Layout = Literal["scattered", "cluttered"]


@dataclass(frozen=True)
class Stage:
    """One curriculum stage: how many objects are dropped, how, and how many grasps an episode allows."""

    objects: int
    max_grasps: int
    layout: Layout


#: Stage I: 8 scattered objects, at most 5 grasps. Stage II (and the test arrangements): 15 cluttered
#: objects, at most 8 grasps.
STAGES: dict[int, Stage] = {1: Stage(8, 5, "scattered"), 2: Stage(15, 8, "cluttered")}
#: The stage whose rules a test arrangement follows.
TEST_CASE_STAGE = 2


def objects_per_layout() -> dict[str, int]:
    """Objects dropped per layout: ``{"scattered": 8, "cluttered": 15}``."""
    return {stage.layout: stage.objects for stage in STAGES.values()}


class World:
    """A :class:`Sim` with the table scene, the env's cameras and (after the objects) a robot.

    ``cloud_views`` oblique cameras join the top-down one for the point cloud; ``frame_camera`` is the
    third-person view of ``render()``. The scene is built by :meth:`build_scene`, the robot by
    :meth:`add_robot`.
    """

    def __init__(
        self,
        catalog: Any,
        workspace: Workspace = DEFAULT_WORKSPACE,
        robot: str = "floating",
        gui: bool = False,
        top_view_size: int = 224,
        cloud_views: int = 2,
    ) -> None:
        self.catalog = catalog
        self.workspace = workspace
        self.robot_kind = robot
        self.top_camera = cam.top_down_camera(workspace, size=top_view_size)
        self.cloud_cameras = [self.top_camera, *cam.oblique_cameras(workspace)[:cloud_views]]
        self.frame_camera = cam.third_person_camera()
        self.sim = Sim(gui=gui)
        self.scene: Scene | None = None
        self.robot: GraspPrimitive | None = None

    def build_scene(self, fresh: bool = True) -> Scene:
        """The plane and table; ``fresh`` first empties the world (same body ids for the same seed)."""
        if fresh:
            self.sim.reset_world()
            self.robot = None
        with self.sim.no_rendering():
            self.scene = Scene(self.sim, self.catalog, self.workspace)
        return self.scene

    def drop(self, names: Sequence[str], rng: np.random.Generator, layout: Layout) -> list[SceneObject]:
        """Drop ``names`` scattered (stage I) or cluttered (stage II); remove those that left the table."""
        scene = self._scene()
        with self.sim.no_rendering():
            if layout == "scattered":
                objs = scene.drop_scattered(list(names), rng)
            else:
                objs = scene.drop_cluttered(list(names), rng)
            scene.remove_fallen()
        return objs

    def add_robot(self, kind: str | None = None, park: bool = True) -> GraspPrimitive:
        """Load a robot (default: the world's kind) after the objects; ``park`` moves it out of view."""
        from vlgrasp_env.robots import make_robot

        with self.sim.no_rendering():
            robot = make_robot(self.robot_kind if kind is None else kind, self.sim)
            if park:
                robot.reset()
        self.robot = robot
        return robot

    def render_views(self) -> list[cam.CameraImage]:
        """The cloud cameras' renders: the top-down view in colour first, then the others (depth only)."""
        top = cam.render(self.top_camera, self.sim)
        return [top, *(cam.render(c, self.sim, rgb=False) for c in self.cloud_cameras[1:])]

    def _scene(self) -> Scene:
        if self.scene is None:
            raise RuntimeError("the world has no scene yet: call build_scene() first")
        return self.scene

    def close(self) -> None:
        self.sim.close()

    def __enter__(self) -> World:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
