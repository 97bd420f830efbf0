"""A UR5e arm carrying the same Robotiq 2F-85, moved by inverse kinematics (the paper's robot).

The gripper is its own body, welded to the arm's ``tool0`` frame by a fixed constraint, so the finger
model, its coupling and the whole grasp sequence are shared with the floating gripper. Each physics step
the arm's joints are driven (position control, the UR5e's torque limits) towards an IK solution for the
next waypoint of the same straight-line schedule; the reach and orientation of every pose are checked.
The gripper is loaded before the arm, so that it comes right after the objects as in the floating env:
with the arm loaded first, the same grasps from the same states lifted 7 of 45 first attempts against the
floating gripper's 16 (PyBullet resolves the finger linkage differently with other bodies before it).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import airo_models
import numpy as np
from numpy.typing import NDArray

from vlgrasp_env.fixed_order import vector_dot, vector_norm
from vlgrasp_env.robots.primitive import GripperPrimitive
from vlgrasp_env.robots.quiet import quiet_stdout
from vlgrasp_env.robots.robotiq import DRIVER_OPEN, Robotiq2F85

if TYPE_CHECKING:
    from vlgrasp_env.sim import Sim

#: The arm stands beside the table, on its near (-x) side, at table height.
BASE_POSITION = (-0.05, 0.0, 0.0)
ARM_JOINTS = (
    "shoulder_pan_joint",
    "shoulder_lift_joint",
    "elbow_joint",
    "wrist_1_joint",
    "wrist_2_joint",
    "wrist_3_joint",
)
#: Home: upright and turned away from the table, where no camera that builds the observation sees it.
HOME = (1.5708, -1.5708, 0.0, -1.5708, 0.0, 0.0)
#: IK rest pose (elbow up, wrist pointing down over the table): keeps solutions in one branch.
REST = (0.0, -1.2, 1.6, -1.97, -1.5708, 0.0)
#: UR5e joint torque limits (N m) from the URDF: shoulder/elbow 150, wrists 28.
JOINT_FORCES = (150.0, 150.0, 150.0, 28.0, 28.0, 28.0)
#: An IK solution must put the tool this close to the target (m, rad) or the pose is unreachable.
REACH_TOLERANCE = 0.005
ANGLE_TOLERANCE = 0.05
IK_ITERATIONS = 4
WELD_FORCE = 2000.0


def load_arm(sim: Sim, base_position: tuple[float, float, float] = BASE_POSITION) -> int:
    """The bare UR5e (no gripper), fixed at ``base_position``; its body id."""
    with quiet_stdout():
        return int(
            sim.bullet.loadURDF(
                airo_models.get_urdf_path("ur5e"), base_position, (0.0, 0.0, 0.0, 1.0), useFixedBase=True
            )
        )


def arm_joints(sim: Sim, arm: int) -> list[int]:
    """The joint indices of ``ARM_JOINTS`` (base to wrist) in a loaded UR5e."""
    names = {sim.bullet.getJointInfo(arm, j)[1].decode(): j for j in range(sim.bullet.getNumJoints(arm))}
    return [names[n] for n in ARM_JOINTS]


class UR5eGripper(GripperPrimitive):
    """UR5e + Robotiq 2F-85; same interface and sequence as :class:`FloatingGripper`."""

    def __init__(self, sim: Sim, base_position: tuple[float, float, float] = BASE_POSITION) -> None:
        self.sim = sim
        gripper, self.arm = self._load(base_position)
        links = {
            self.sim.bullet.getJointInfo(self.arm, j)[12].decode(): j
            for j in range(self.sim.bullet.getNumJoints(self.arm))
        }
        self.joints = arm_joints(sim, self.arm)
        self.tool = links["tool0"]
        lower, upper = [], []
        for j in self.joints:
            info = self.sim.bullet.getJointInfo(self.arm, j)
            lower.append(info[8])
            upper.append(info[9])
        self._lower, self._upper = lower, upper
        self._ranges = [hi - lo for lo, hi in zip(lower, upper, strict=True)]
        self._reset_arm(HOME)
        pos, orn = self._tool_pose()
        super().__init__(sim, gripper)
        g = self.gripper.body
        self.sim.bullet.resetBasePositionAndOrientation(g, pos.tolist(), orn.tolist())
        self.weld = self.sim.bullet.createConstraint(
            self.arm, self.tool, g, -1, self.sim.bullet.JOINT_FIXED, (0, 0, 0), (0, 0, 0), (0, 0, 0)
        )
        self.sim.bullet.changeConstraint(self.weld, maxForce=WELD_FORCE)
        for link in range(-1, self.sim.bullet.getNumJoints(self.arm)):
            for glink in range(-1, self.sim.bullet.getNumJoints(g)):
                self.sim.bullet.setCollisionFilterPair(self.arm, g, link, glink, 0)

    def _load(self, base_position: tuple[float, float, float]) -> tuple[Robotiq2F85, int]:
        """The gripper, then the arm. The order matters: what a world holds before the gripper changes how
        PyBullet resolves its grasps (``benchmarks.arm_isolation``), and loaded first the gripper comes
        right after the objects, as in the floating env."""
        gripper = Robotiq2F85(self.sim)
        return gripper, load_arm(self.sim, base_position)

    # -- kinematics -------------------------------------------------------------------------------------
    def _reset_arm(self, q: tuple[float, ...] | list[float]) -> None:
        for j, angle in zip(self.joints, q, strict=True):
            self.sim.bullet.resetJointState(self.arm, j, angle, 0.0)

    def _arm_angles(self) -> list[float]:
        return [s[0] for s in self.sim.bullet.getJointStates(self.arm, self.joints)]

    def _tool_pose(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        state = self.sim.bullet.getLinkState(self.arm, self.tool, computeForwardKinematics=True)
        return np.asarray(state[4], dtype=np.float64), np.asarray(state[5], dtype=np.float64)

    def _ik(self, position: NDArray[np.float64], orientation: NDArray[np.float64]) -> list[float]:
        q = self.sim.bullet.calculateInverseKinematics(
            self.arm,
            self.tool,
            position.tolist(),
            orientation.tolist(),
            lowerLimits=self._lower,
            upperLimits=self._upper,
            jointRanges=self._ranges,
            restPoses=list(REST),
            maxNumIterations=50,
            residualThreshold=1e-4,
        )
        return list(q[: len(self.joints)])

    def _robot_bodies(self) -> tuple[int, ...]:
        return (self.arm, self.gripper.body)

    def _checked_parts(self) -> list[tuple[int, int | None]]:
        """The gripper and the arm's moving links; the base and shoulder stand on their mount."""
        moving = self.joints[1:]  # links after the shoulder pan joint
        return [(self.gripper.body, None), *((self.arm, j) for j in moving)]

    def _teleport(self, position: NDArray[np.float64], orientation: NDArray[np.float64]) -> bool:
        """Solve IK (refined a few times from its own answer), reset the arm there, check the reach."""
        self._reset_arm(REST)
        for _ in range(IK_ITERATIONS):
            self._reset_arm(self._ik(position, orientation))
        return self._seat(position, orientation)

    def _seat(self, position: NDArray[np.float64], orientation: NDArray[np.float64]) -> bool:
        """Put the gripper on the tool where the arm now stands, hold the arm there, and tell whether the
        tool reached the pose (``REACH_TOLERANCE``, ``ANGLE_TOLERANCE``)."""
        pos, orn = self._tool_pose()
        error = vector_norm(pos - position)
        dot = abs(vector_dot(orn, orientation))
        angle = 2.0 * float(np.arccos(min(1.0, dot)))
        self.sim.bullet.resetBasePositionAndOrientation(self.gripper.body, pos.tolist(), orn.tolist())
        self.sim.bullet.resetBaseVelocity(self.gripper.body, (0, 0, 0), (0, 0, 0))
        self._hold(self._arm_angles())
        return error < REACH_TOLERANCE and angle < ANGLE_TOLERANCE

    def _hold(self, q: list[float]) -> None:
        self.sim.bullet.setJointMotorControlArray(
            self.arm,
            self.joints,
            self.sim.bullet.POSITION_CONTROL,
            targetPositions=q,
            forces=list(JOINT_FORCES),
            positionGains=[0.3] * len(self.joints),
        )

    def _command(self, position: NDArray[np.float64], orientation: NDArray[np.float64]) -> None:
        self._hold(self._ik(position, orientation))

    def _base_position(self) -> NDArray[np.float64]:
        return self._tool_pose()[0]

    def reset(self) -> None:
        """Open the fingers and fold the arm to its home pose, out of the cameras' view (no physics)."""
        self._reset_arm(HOME)
        self._hold(list(HOME))
        pos, orn = self._tool_pose()
        self.sim.bullet.resetBasePositionAndOrientation(self.gripper.body, pos.tolist(), orn.tolist())
        self.sim.bullet.resetBaseVelocity(self.gripper.body, (0, 0, 0), (0, 0, 0))
        self.gripper.set_opening_angle(DRIVER_OPEN)

    def remove(self) -> None:
        self.sim.bullet.removeConstraint(self.weld)
        self.gripper.remove()
        self.sim.bullet.removeBody(self.arm)
