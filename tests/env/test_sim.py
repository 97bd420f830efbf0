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


def test_the_sims_body_methods_report_what_pybullet_does() -> None:
    sim = Sim()
    try:
        c = sim.client
        ground = pb.createMultiBody(
            0, pb.createCollisionShape(pb.GEOM_PLANE, physicsClientId=c), physicsClientId=c
        )
        box = pb.createMultiBody(
            0.1,
            pb.createCollisionShape(pb.GEOM_BOX, halfExtents=(0.02, 0.03, 0.04), physicsClientId=c),
            basePosition=(0.1, 0.2, 0.04),
            physicsClientId=c,
        )
        sim.step(20)
        assert sim.body_count() == 2
        assert sim.bodies_in_contact(box) == {ground}
        lower, upper = sim.aabb(box)
        np.testing.assert_allclose(np.subtract(upper, lower), (0.04, 0.06, 0.08), atol=0.005)
        sim.set_body_pose(box, (0.3, -0.1, 0.5), (0.0, 0.0, 0.0, 1.0))
        position, quaternion = sim.body_pose(box)
        assert position == pytest.approx((0.3, -0.1, 0.5)) and quaternion == pytest.approx((0, 0, 0, 1))
        (hit_box, at_box), (hit_none, _) = sim.ray_hits(
            [(0.3, -0.1, 1.0), (2.0, 2.0, 1.0)], [(0.3, -0.1, 0.3), (2.0, 2.0, 0.5)]
        )
        assert hit_box == box and at_box[2] == pytest.approx(0.54, abs=1e-3) and hit_none == -1
        assert all(v == pytest.approx(0.0) for v in sim.body_velocity(box)[1])
    finally:
        sim.close()


def test_the_transforms_match_pybullets_maths() -> None:
    from vlgrasp_env.sim import transforms

    q = transforms.quaternion_from_euler((0.1, -0.2, 0.3))
    assert q == pytest.approx(bullet_math.getQuaternionFromEuler((0.1, -0.2, 0.3)))
    assert transforms.euler_from_quaternion(q) == pytest.approx((0.1, -0.2, 0.3))
    m = transforms.rotation_matrix(q)
    np.testing.assert_allclose(m @ m.T, np.eye(3), atol=1e-12)
