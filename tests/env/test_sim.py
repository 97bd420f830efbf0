"""The sim layer: PyBullet calls bound to the sim's client, client-free maths, and the world builder."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pybullet as pb
import pytest

from vlgrasp_env.objects import ObjectCatalog
from vlgrasp_env.sim import Sim, SimClosedError
from vlgrasp_env.sim.bullet import bullet_math
from vlgrasp_env.task import STAGES, objects_per_layout
from vlgrasp_env.world import World

ROOT = Path(__file__).resolve().parents[2]


def test_sim_bullet_calls_reach_the_sims_own_client() -> None:
    a, b = Sim(), Sim()
    try:
        shape = a.bullet.createCollisionShape(a.bullet.GEOM_SPHERE, radius=0.05)
        body = a.bullet.createMultiBody(1.0, shape, -1, (0.0, 0.0, 1.0))
        assert a.bullet.getNumBodies() == 1 and b.bullet.getNumBodies() == 0
        assert pb.getNumBodies(physicsClientId=a.client) == 1
        a.bullet.stepSimulation()
        z = a.bullet.getBasePositionAndOrientation(body)[0][2]
        assert z < 1.0  # gravity from the sim's settings
    finally:
        a.close()
        b.close()


def test_a_closed_sims_bullet_raises() -> None:
    sim = Sim()
    sim.close()
    with pytest.raises(SimClosedError):
        sim.bullet.getNumBodies()


def test_bullet_math_is_client_free_and_refuses_world_calls() -> None:
    q = bullet_math.getQuaternionFromEuler((0.1, 0.2, 0.3))
    np.testing.assert_array_equal(q, pb.getQuaternionFromEuler((0.1, 0.2, 0.3)))
    with pytest.raises(AttributeError, match="needs a client"):
        bullet_math.loadURDF  # noqa: B018


def test_only_the_sim_layer_imports_pybullet() -> None:
    importers = sorted(
        path.relative_to(ROOT).as_posix()
        for path in (ROOT / "vlgrasp_env").rglob("*.py")
        if "import pybullet" in path.read_text(encoding="utf-8")
    )
    assert importers == ["vlgrasp_env/sim/__init__.py", "vlgrasp_env/sim/bullet.py"]


def test_the_world_builds_scene_then_robot_and_the_stage_table() -> None:
    assert objects_per_layout() == {"scattered": 8, "cluttered": 15}
    assert {k: (s.objects, s.max_grasps) for k, s in STAGES.items()} == {1: (8, 5), 2: (15, 8)}
    with World(ObjectCatalog.default()) as world:
        with pytest.raises(RuntimeError, match="build_scene"):
            world.drop(["apple"], np.random.default_rng(0), "scattered")
        scene = world.build_scene()
        world.drop(scene.catalog.names("seen")[:2], np.random.default_rng(0), "scattered")
        robot = world.add_robot()
        assert world.robot is robot and robot.gripper.body > max(scene.bodies)
        assert len(world.render_views()) == len(world.cloud_cameras) == 3
    assert world.sim.closed
