"""Arm isolation: corrected IK lands the tool on the pose; the carried gripper goes where it is told."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import pytest

from benchmarks.arm_isolation import _ur5e_classes, main
from vlgrasp_env.sim import Sim

POSE = (np.array([0.55, 0.10, 0.30]), np.array([1.0, 0.0, 0.0, 0.0]))  # over the table, pointing down
POSES = [
    POSE,
    (np.array([0.69, 0.13, 0.25]), np.array([0.7018, 0.7124, 0.0, 0.0])),
    (np.array([0.45, -0.15, 0.20]), np.array([1.0, 0.0, 0.0, 0.0])),
]


@pytest.fixture
def sim() -> Iterator[Sim]:
    world = Sim()
    yield world
    world.close()


@pytest.mark.parametrize("position, orientation", POSES)
def test_corrected_ik_lands_where_pybullets_ik_alone_does_not(
    sim: Sim, position: np.ndarray, orientation: np.ndarray
) -> None:
    arm = _ur5e_classes()["ur5e-exact-ik"](sim)
    orientation = orientation / np.linalg.norm(orientation)
    assert arm._teleport(position, orientation)
    assert np.linalg.norm(arm._tool_pose()[0] - position) < 1e-5
    arm._reset_arm(arm._ik(position, orientation))  # PyBullet's IK, started from the exact solution
    assert np.linalg.norm(arm._tool_pose()[0] - position) > 3e-4  # the bias the correction removes


def test_carried_gripper_follows_the_commanded_pose_and_the_still_arm_stays_home(sim: Sim) -> None:
    classes = _ur5e_classes()
    position, orientation = POSE
    for name, arm_moves in (("ur5e-kinematic", True), ("ur5e-arm-still", False)):
        robot = classes[name](sim)
        robot.reset()
        home = robot._arm_angles()
        assert robot._teleport(position, orientation)
        for _ in range(20):
            robot._command(position, orientation)
            robot._step()
        gripper = np.array(sim.bullet.getBasePositionAndOrientation(robot.gripper.body)[0])
        assert np.linalg.norm(gripper - position) < 2e-3, name
        assert (np.linalg.norm(np.subtract(robot._arm_angles(), home)) > 0.1) == arm_moves, name
        robot.remove()


def test_bad_counts_are_refused(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        main(["--seeds", "0"])
    assert "--seeds and --workers must be at least 1" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["--solver-residual", "-1"])
    assert "--solver-residual must be at least 0, got -1.0" in capsys.readouterr().err


def test_divergence_names_the_step_where_differing_attempts_part() -> None:
    from benchmarks.arm_isolation import divergence

    base = [[0.1, 0.2, 0.3], [0.1, 0.2, 0.3]]
    run = [[0.1, 0.2, 0.3], [0.1, 0.2, 0.5]]  # the second attempt parts at step 2 and lifts nothing
    result = divergence(run, base, "11", "10", "01")
    assert result["same_finger_motion"] == 1
    assert result["outcome_differs"] == 1
    assert result["parting_steps"] == [2]
    assert result["driver_jump_at_parting_rad"] == [0.3]  # the larger one-step move there: 0.2 -> 0.5
    assert result["driver_step_before_parting_rad"] == [0.1]  # the floating run's move before it
    assert result["outcome_differs_where_the_arm_touched_objects"] == 1
    assert divergence(run, base, "11", "10", "10")["outcome_differs_where_the_arm_touched_objects"] == 0


def test_the_arm_touching_an_object_is_recorded_and_the_floating_gripper_records_none(sim: Sim) -> None:
    from benchmarks.arm_isolation import _record_steps
    from vlgrasp_env.robots.floating import FloatingGripper

    arm = _ur5e_classes()["ur5e-arm-first"](sim)
    arm.reset()
    b = sim.bullet
    elbow = b.getLinkState(arm.arm, arm.joints[2], computeForwardKinematics=True)[4]
    shape = b.createCollisionShape(b.GEOM_BOX, halfExtents=(0.05, 0.05, 0.05))
    box = b.createMultiBody(baseMass=0.0, baseCollisionShapeIndex=shape, basePosition=elbow)
    apart = b.createMultiBody(baseMass=0.0, baseCollisionShapeIndex=shape, basePosition=(3.0, 3.0, 0.05))
    angles, touched = _record_steps(arm, [box, apart])
    arm._step()
    assert len(angles) == 1 and touched == {box}
    floating = FloatingGripper(sim)
    angles, touched = _record_steps(floating, [box, apart])
    floating._step()
    assert len(angles) == 1 and touched == set()


def test_the_shifted_floating_gripper_goes_one_shift_beside_every_pose(sim: Sim) -> None:
    from benchmarks.arm_isolation import SHIFT, _shifted_floating_class

    robot = _shifted_floating_class()(sim)
    robot.reset()
    position, orientation = POSE
    assert robot._teleport(position, orientation)
    body = np.array(sim.bullet.getBasePositionAndOrientation(robot.gripper.body)[0])
    assert np.allclose(body - position, SHIFT, atol=1e-9)
    robot._command(position, orientation)
    held_at = np.array(sim.bullet.getConstraintInfo(robot.constraint)[7])  # the constraint's world pivot
    assert np.allclose(held_at - position, SHIFT, atol=1e-9)
