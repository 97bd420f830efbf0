"""One world set-up: a Sim with the table scene, the env's cameras and a robot, and what they do.

Everything that simulates the task builds its world here (the env, the encoder's scene renderer, the test
arrangement generator, the benchmarks), so a camera, a robot or the order in which bodies are added
changes in one place; a grasp and the settling after it run here too. The robot is added only after
the objects (:meth:`World.add_robot`): object body ids, and with them the order of contacts and the piles
they settle into, do not depend on the robot kind.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
from numpy.typing import NDArray

from vlgrasp_env import camera as cam
from vlgrasp_env.scene import Pose, Scene, SceneObject, SettleResult
from vlgrasp_env.sim import Sim
from vlgrasp_env.workspace import DEFAULT_WORKSPACE, Workspace

if TYPE_CHECKING:
    from vlgrasp_env.robots.base import GraspOutcome, GraspPrimitive

Layout = Literal["scattered", "cluttered"]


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

    def dropped_scene(self, names: Sequence[str], rng: np.random.Generator, layout: Layout) -> Scene:
        """A fresh scene with ``names`` dropped (:meth:`drop`), then the robot (an episode's random scene)."""
        scene = self.build_scene()
        self.drop(names, rng, layout)
        self.add_robot()
        return scene

    def placed_scene(self, placed: Sequence[tuple[Any, Any]]) -> tuple[Scene, list[SceneObject]]:
        """A fresh scene with (reference, pose) pairs placed one after another (a test arrangement), those
        that left the table removed, then the robot; returns the scene and every placed object in order."""
        scene = self.build_scene()
        with self.sim.no_rendering():
            objs = scene.place_sequentially(list(placed))
        scene.remove_fallen()
        self.add_robot()
        return scene, objs

    def add_robot(self, kind: str | None = None, park: bool = True) -> GraspPrimitive:
        """Load a robot (default: the world's kind) after the objects; ``park`` moves it out of view."""
        from vlgrasp_env.robots import make_robot

        with self.sim.no_rendering():
            robot = make_robot(self.robot_kind if kind is None else kind, self.sim)
            if park:
                robot.reset()
        self.robot = robot
        return robot

    def execute_grasp(
        self,
        position: NDArray[np.float64],
        quaternion: NDArray[np.float64],
        width: float,
        on_phase: Callable[[str], None] | None = None,
    ) -> tuple[GraspOutcome, SceneObject | None, dict[int, NDArray[np.float64]]]:
        """Run one grasp with the robot; the object it lifted leaves the world and the robot goes back
        out of view. Returns the outcome, the lifted object (None: nothing) and every object's position
        before the grasp (the reward's distances)."""
        scene, robot = self._scene(), self._robot()
        before = {obj.body: np.array(Pose.from_body(obj.body, self.sim).position) for obj in scene.objects}
        robot.on_phase = on_phase
        outcome = robot.execute_grasp(position, quaternion, width, scene.bodies)
        grasped = scene.by_body(outcome.grasped_body) if outcome.grasped_body is not None else None
        if grasped is not None:
            scene.remove_object(grasped)
        robot.reset()
        return outcome, grasped, before

    def settle_after_grasp(self, max_steps: int) -> SettleResult:
        """Let the pile come to rest after a grasp, remove what left the table, and let it sleep."""
        scene = self._scene()
        settle = scene.settle(max_steps=max_steps)
        scene.remove_fallen()
        self.sim.sleep(scene.bodies)
        return settle

    def _robot(self) -> GraspPrimitive:
        if self.robot is None:
            raise RuntimeError("the world has no robot yet: call add_robot() first")
        return self.robot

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
