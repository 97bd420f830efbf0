"""The grasp primitive: lifts simple shapes, rejects bad poses, stays within its step bound."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import pybullet as p
import pytest

from vlgrasp_env.robots import FloatingGripper, GraspPrimitive, make_robot
from vlgrasp_env.robots.primitive import max_grasp_steps
from vlgrasp_env.sim import Sim

TOP_DOWN = p.getQuaternionFromEuler([np.pi, 0.0, 0.0])


@pytest.fixture
def sim() -> Iterator[Sim]:
    world = Sim()
    plane = p.createCollisionShape(p.GEOM_PLANE, physicsClientId=world.client)
    p.createMultiBody(0.0, plane, physicsClientId=world.client)
    yield world
    world.close()


@pytest.fixture
def gripper(sim: Sim) -> FloatingGripper:
    return FloatingGripper(sim)


def _drop(sim: Sim, kind: str, mass: float = 0.15) -> tuple[int, float]:
    """A shape resting at (0.5, 0, ...): body id and the width across the grasp's closing axis."""
    if kind == "box":
        shape = p.createCollisionShape(
            p.GEOM_BOX, halfExtents=(0.02, 0.03, 0.025), physicsClientId=sim.client
        )
        height, width = 0.025, 0.04
    elif kind == "cylinder":
        shape = p.createCollisionShape(p.GEOM_CYLINDER, radius=0.025, height=0.08, physicsClientId=sim.client)
        height, width = 0.04, 0.05
    else:
        shape = p.createCollisionShape(p.GEOM_SPHERE, radius=0.03, physicsClientId=sim.client)
        height, width = 0.03, 0.06
    body = p.createMultiBody(mass, shape, -1, (0.5, 0.0, height + 0.001), physicsClientId=sim.client)
    p.changeDynamics(body, -1, lateralFriction=0.7, physicsClientId=sim.client)
    for _ in range(30):
        p.stepSimulation(physicsClientId=sim.client)
    return body, width


def _position(sim: Sim, body: int) -> np.ndarray:
    return np.array(p.getBasePositionAndOrientation(body, physicsClientId=sim.client)[0])


@pytest.mark.parametrize("kind", ["box", "cylinder", "sphere"])
def test_floating_gripper_lifts_simple_shapes(sim: Sim, gripper: FloatingGripper, kind: str) -> None:
    body, width = _drop(sim, kind)
    start = _position(sim, body)
    grasp = start.copy()
    grasp[2] = max(grasp[2], 0.022)  # pads must clear the table
    outcome = gripper.execute_grasp(grasp, TOP_DOWN, width, [body])
    assert outcome.grasped_body == body, outcome
    assert outcome.reason == "grasped"
    assert _position(sim, body)[2] > start[2] + 0.08
    assert 0 < outcome.physics_steps <= max_grasp_steps()


def test_a_light_ball_held_above_its_equator_is_not_squeezed_out(sim: Sim, gripper: FloatingGripper) -> None:
    # where the proposer puts a ball's grasp (pads 16 mm below its top): a squeeze that keeps growing
    # through the lift rolls the ball out between the pads before the lift ends
    shape = p.createCollisionShape(p.GEOM_SPHERE, radius=0.029, physicsClientId=sim.client)
    body = p.createMultiBody(0.04, shape, -1, (0.5, 0.0, 0.03), physicsClientId=sim.client)
    p.changeDynamics(body, -1, lateralFriction=0.9, physicsClientId=sim.client)
    for _ in range(30):
        p.stepSimulation(physicsClientId=sim.client)
    start = _position(sim, body)
    outcome = gripper.execute_grasp(start + np.array([0.0, 0.0, 0.013]), TOP_DOWN, 0.06, [body])
    assert outcome.grasped_body == body, outcome
    assert _position(sim, body)[2] > start[2] + 0.08


def test_the_lift_carries_a_heavy_object_and_reports_what_the_pads_held(
    sim: Sim, gripper: FloatingGripper
) -> None:
    # 1 kg with friction 0.4: the pads must hold m (g + a), and a lift at 5 g shook it loose
    body, width = _drop(sim, "box", mass=1.0)
    p.changeDynamics(body, -1, lateralFriction=0.4, physicsClientId=sim.client)
    start = _position(sim, body)
    outcome = gripper.execute_grasp(start, TOP_DOWN, width, [body])
    assert outcome.grasped_body == body, outcome
    assert dict(outcome.touching_after_close) == {body: 2} and not outcome.blocked


def test_a_miss_reports_empty_within_the_step_bound(sim: Sim, gripper: FloatingGripper) -> None:
    body, width = _drop(sim, "box")
    outcome = gripper.execute_grasp((0.65, 0.15, 0.03), TOP_DOWN, width, [body])
    assert outcome.grasped_body is None
    assert outcome.reason == "empty" and outcome.touching_after_close == ()
    assert outcome.physics_steps <= max_grasp_steps()
    gripper.reset()
    gripper.early_exit = False  # every phase played: the empty gripper lifted to the top
    full = gripper.execute_grasp((0.65, 0.15, 0.03), TOP_DOWN, width, [body])
    gripper.early_exit = True
    assert full.grasped_body is None and full.reason == "empty"
    assert outcome.physics_steps < full.physics_steps - 100  # a closure on nothing skips the lift


def test_a_grasp_into_the_table_ends_within_the_step_bound(sim: Sim, gripper: FloatingGripper) -> None:
    body, _ = _drop(sim, "box")
    outcome = gripper.execute_grasp((0.6, 0.1, -0.03), TOP_DOWN, 0.02, [body])
    assert outcome.grasped_body is None
    assert outcome.physics_steps <= max_grasp_steps()


@pytest.mark.parametrize(
    ("position", "quaternion", "width"),
    [
        ((0.5, 0.0, np.nan), TOP_DOWN, 0.04),
        ((0.5, 0.0), TOP_DOWN, 0.04),
        ((0.5, 0.0, 0.05), (0.0, 0.0, 1.0), 0.04),
        ((0.5, 0.0, 0.05), (0.0, 0.0, 0.0, 0.0), 0.04),
        ((0.5, 0.0, 0.05), (np.inf, 0.0, 0.0, 1.0), 0.04),
        ((0.5, 0.0, 0.05), TOP_DOWN, -0.01),
        ((0.5, 0.0, 0.05), TOP_DOWN, float("nan")),
    ],
)
def test_invalid_grasp_requests_raise_value_error(
    gripper: FloatingGripper, position: tuple, quaternion: tuple, width: float
) -> None:
    with pytest.raises(ValueError):
        gripper.execute_grasp(position, quaternion, width, [])


def test_parking_does_not_disturb_the_scene(sim: Sim, gripper: FloatingGripper) -> None:
    body, _ = _drop(sim, "box")
    before = _position(sim, body)
    gripper.reset()
    for _ in range(60):
        p.stepSimulation(physicsClientId=sim.client)
    np.testing.assert_allclose(_position(sim, body), before, atol=1e-4)
    parked = _position(sim, gripper.gripper.body)
    assert parked[2] > 1.5  # far above the table and the cameras


def test_a_pregrasp_inside_an_object_is_refused_without_moving_it(sim: Sim, gripper: FloatingGripper) -> None:
    shape = p.createCollisionShape(p.GEOM_BOX, halfExtents=(0.1, 0.1, 0.15), physicsClientId=sim.client)
    tall = p.createMultiBody(1.0, shape, -1, (0.5, 0.0, 0.15), physicsClientId=sim.client)
    before = _position(sim, tall)
    outcome = gripper.execute_grasp((0.5, 0.0, 0.1), TOP_DOWN, 0.04, [tall])
    assert outcome.reason == "collision"
    assert outcome.physics_steps == 0
    np.testing.assert_allclose(_position(sim, tall), before, atol=1e-9)


def test_grasps_are_reproducible(sim: Sim, gripper: FloatingGripper) -> None:
    body, width = _drop(sim, "cylinder")
    state = p.saveState(physicsClientId=sim.client)
    first = gripper.execute_grasp(_position(sim, body), TOP_DOWN, width, [body])
    end_first = _position(sim, body)
    gripper.reset()
    p.restoreState(stateId=state, physicsClientId=sim.client)
    second = gripper.execute_grasp(_position(sim, body), TOP_DOWN, width, [body])
    assert first == second
    np.testing.assert_allclose(_position(sim, body), end_first, atol=1e-9)


def test_make_robot_builds_the_floating_gripper_and_rejects_unknown_kinds(sim: Sim) -> None:
    robot = make_robot("floating", sim)
    assert isinstance(robot, FloatingGripper)
    primitive: GraspPrimitive = robot
    primitive.remove()
    with pytest.raises(ValueError, match="floating"):
        make_robot("panda", sim)


def test_ur5e_lifts_a_box_and_agrees_with_the_floating_gripper(sim: Sim) -> None:
    from vlgrasp_env.robots.ur5e import UR5eGripper

    body, width = _drop(sim, "box")
    arm, floating = UR5eGripper(sim), FloatingGripper(sim)
    arm.reset()
    floating.reset()
    state = p.saveState(physicsClientId=sim.client)
    grasp = _position(sim, body)
    outcomes = []
    for robot in (arm, floating):
        p.restoreState(stateId=state, physicsClientId=sim.client)
        outcomes.append(robot.execute_grasp(grasp, TOP_DOWN, width, [body]))
        robot.reset()
    assert outcomes[0].grasped_body == body == outcomes[1].grasped_body
    assert outcomes[0].physics_steps <= max_grasp_steps()


def test_ur5e_reports_unreachable_poses_and_parks_out_of_view(sim: Sim) -> None:
    from vlgrasp_env import camera as cam

    robot = make_robot("ur5e", sim)
    outcome = robot.execute_grasp((1.6, 0.0, 0.05), TOP_DOWN, 0.04, [])
    assert outcome.reason == "unreachable" and outcome.physics_steps == 0
    robot.reset()
    for camera in [cam.top_down_camera(), *cam.oblique_cameras()]:
        seg = cam.render(camera, sim, rgb=False).segmentation
        assert not np.isin(seg, list(robot._robot_bodies())).any(), camera.name  # type: ignore[attr-defined]
    robot.remove()
