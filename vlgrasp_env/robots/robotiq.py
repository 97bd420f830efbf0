"""The Robotiq 2F-85 gripper from airo-models, made to grasp reliably in PyBullet.

PyBullet ignores URDF mimic tags, so the six revolute finger joints are coupled here by hand: every step the
followers track the *measured* angle of their side's outer knuckle (fixed targets or gear constraints let the
pads tilt). The link masses the URDF leaves out (base, pads) would load as 1 kg each and are reset.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import airo_models
import numpy as np
from numpy.typing import NDArray

from vlgrasp_env.robots.quiet import quiet_stdout
from vlgrasp_env.sim.bullet import bullet_math

if TYPE_CHECKING:
    from vlgrasp_env.sim import Sim

#: Driver (``finger_joint``) range in radians: 0 is fully open, 0.8 closed.
DRIVER_OPEN = 0.0
DRIVER_CLOSED = 0.8
#: Closing speed (rad/s): slower costs steps, 10 rad/s flings small objects.
CLOSE_VELOCITY = 6.0
#: After contact the driver may close only this fast (the squeeze): at full speed the pads sink into the
#: object and it creeps out, much slower and the pads let go under the lift (measured: 1 rad/s drops ~6%).
HOLD_VELOCITY = 2.0
#: Inner gap between the pads when fully open (m), measured from the model at load time.
MAX_OPENING = 0.085
#: Pad box thickness along the closing axis (m), from the URDF.
PAD_THICKNESS = 0.00635
#: Pad centre in its finger link's frame, from the URDF's fixed pad joint.
_PAD_OFFSET = (0.0, -0.0220203446692936, 0.03242)
#: Followers must track within a fraction of a degree, or the pads tilt; default gains lag by 0.1 rad.
FOLLOWER_POSITION_GAIN = 1.0
FOLLOWER_FORCE = 50.0
BASE_MASS = 0.23
FINGER_MASS = 0.015
#: PyBullet multiplies the two bodies' coefficients, so against an object of 0.7 the pads grip with 1.05,
#: about silicone on plastic or card. At 1.0 (0.7 combined) the top grasps of thin objects (an eraser, a
#: phone: held by the pads' lowest millimetres, where the squeeze tilts the fingertips outwards) slid out
#: during the lift; on 26 dev arrangements the oracle failed 21.2% of its attempts at 1.0 against 15.2%
#: at 1.5, and 2.0 did no better over 86 dev arrangements (``benchmarks.clutter_grasps --pad-friction``,
#: docs/grasping.md, "Pad friction").
PAD_FRICTION = 1.5
#: Without spinning friction a curved object held at one point rotates out of the grasp.
PAD_SPINNING_FRICTION = 0.01


@dataclass(frozen=True)
class _Joints:
    driver: int
    right_outer: int
    left_inner_knuckle: int
    left_inner_finger: int
    right_inner_knuckle: int
    right_inner_finger: int

    @property
    def all(self) -> tuple[int, ...]:
        return (
            self.driver,
            self.right_outer,
            self.left_inner_knuckle,
            self.left_inner_finger,
            self.right_inner_knuckle,
            self.right_inner_finger,
        )


class Robotiq2F85:
    """One gripper body: load, open to a width, close with coupled fingers, tell which pads touch what."""

    def __init__(self, sim: Sim, position: tuple[float, float, float] = (0.0, 0.0, 2.0)) -> None:
        self.sim = sim
        with quiet_stdout():
            self.body = self.sim.bullet.loadURDF(
                airo_models.get_urdf_path("robotiq_2f_85"),
                position,
                (0.0, 0.0, 0.0, 1.0),
                flags=self.sim.bullet.URDF_MERGE_FIXED_LINKS,
            )
        names = {
            self.sim.bullet.getJointInfo(self.body, j)[1].decode(): j
            for j in range(self.sim.bullet.getNumJoints(self.body))
        }
        self.joints = _Joints(
            driver=names["finger_joint"],
            right_outer=names["right_outer_knuckle_joint"],
            left_inner_knuckle=names["left_inner_knuckle_joint"],
            left_inner_finger=names["left_inner_finger_joint"],
            right_inner_knuckle=names["right_inner_knuckle_joint"],
            right_inner_finger=names["right_inner_finger_joint"],
        )
        #: The links that carry the pads (merged into the inner fingers).
        self.pad_links = (self.joints.left_inner_finger, self.joints.right_inner_finger)
        self._set_dynamics()
        self._angles, self._gaps, self._depths = self._measure_geometry()
        self.set_opening_angle(DRIVER_OPEN)

    # -- model set-up -------------------------------------------------------------------------------------
    def _set_dynamics(self) -> None:
        self.sim.bullet.changeDynamics(self.body, -1, mass=BASE_MASS)
        for link in self.pad_links:
            self.sim.bullet.changeDynamics(
                self.body,
                link,
                mass=FINGER_MASS,
                lateralFriction=PAD_FRICTION,
                spinningFriction=PAD_SPINNING_FRICTION,
            )
        for j in self.joints.all:
            self.sim.bullet.changeDynamics(self.body, j, linearDamping=0.0, angularDamping=0.0)

    def _joint_targets(self, driver: float, right: float) -> list[float]:
        """Follower angles for a driver angle per side (signs from the URDF mimic multipliers)."""
        return [driver, right, driver, -driver, right, -right]

    def _measure_geometry(self) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """Pad gap and pad-centre depth (along the approach axis) against the driver angle, by FK."""
        saved_pos, saved_orn = self.sim.bullet.getBasePositionAndOrientation(self.body)
        self.sim.bullet.resetBasePositionAndOrientation(self.body, (0, 0, 0), (0, 0, 0, 1))
        angles = np.linspace(DRIVER_OPEN, DRIVER_CLOSED, 41)
        gaps, depths = [], []
        for a in angles:
            self._reset_joints(float(a))
            centres = []
            for link in self.pad_links:
                state = self.sim.bullet.getLinkState(self.body, link, computeForwardKinematics=True)
                centre, _ = bullet_math.multiplyTransforms(state[4], state[5], _PAD_OFFSET, (0, 0, 0, 1))
                centres.append(np.array(centre))
            gaps.append(abs(centres[0][0] - centres[1][0]) - PAD_THICKNESS)
            depths.append(0.5 * (centres[0][2] + centres[1][2]))
        self.sim.bullet.resetBasePositionAndOrientation(self.body, saved_pos, saved_orn)
        return angles, np.array(gaps), np.array(depths)

    # -- geometry -------------------------------------------------------------------------------------------
    @property
    def stroke(self) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """The measured stroke: driver angles (rad), pad gaps (m) and pad-centre depths (m), one per angle."""
        return self._angles, self._gaps, self._depths

    @property
    def max_opening(self) -> float:
        return float(self._gaps[0])

    def angle_for_gap(self, gap: float) -> float:
        """Driver angle that leaves ``gap`` metres between the pads (clamped to the stroke)."""
        gap = float(np.clip(gap, self._gaps[-1], self._gaps[0]))
        return float(np.interp(gap, self._gaps[::-1], self._angles[::-1]))

    def pad_depth(self, angle: float) -> float:
        """Distance from the gripper base to the pad centres along the approach axis at ``angle``."""
        return float(np.interp(angle, self._angles, self._depths))

    # -- joints -----------------------------------------------------------------------------------------
    def _reset_joints(self, angle: float) -> None:
        for j, target in zip(self.joints.all, self._joint_targets(angle, angle), strict=True):
            self.sim.bullet.resetJointState(self.body, j, target, 0.0)

    def set_opening_angle(self, angle: float) -> None:
        """Teleport the fingers to ``angle`` and hold them there (only while nothing is between them)."""
        self._reset_joints(angle)
        self.drive(angle, velocity=CLOSE_VELOCITY)
        self.couple()

    def driver_angle(self) -> float:
        return float(self.sim.bullet.getJointState(self.body, self.joints.driver)[0])

    def driver_velocity(self) -> float:
        return float(self.sim.bullet.getJointState(self.body, self.joints.driver)[1])

    def drive(self, target: float, velocity: float, force: float = 50.0) -> None:
        """Position-control the driver; ``velocity`` (not ``force``) sets how hard it squeezes."""
        self.sim.bullet.setJointMotorControl2(
            self.body,
            self.joints.driver,
            self.sim.bullet.POSITION_CONTROL,
            targetPosition=target,
            maxVelocity=velocity,
            force=force,
        )

    def couple(self) -> None:
        """Make every other joint track the measured angle it mimics; call once per physics step.

        The right outer knuckle follows the driver, and the right inner joints follow the right outer
        knuckle (not the driver): each pad then stays parallel to its own side even while it lags.
        """
        left, left_vel = self.sim.bullet.getJointState(self.body, self.joints.driver)[:2]
        self.sim.bullet.setJointMotorControl2(
            self.body,
            self.joints.right_outer,
            self.sim.bullet.POSITION_CONTROL,
            targetPosition=left,
            targetVelocity=left_vel,
            force=FOLLOWER_FORCE,
            positionGain=FOLLOWER_POSITION_GAIN,
            velocityGain=1.0,
        )
        right, right_vel = self.sim.bullet.getJointState(self.body, self.joints.right_outer)[:2]
        followers = [
            self.joints.left_inner_knuckle,
            self.joints.left_inner_finger,
            self.joints.right_inner_knuckle,
            self.joints.right_inner_finger,
        ]
        self.sim.bullet.setJointMotorControlArray(
            self.body,
            followers,
            self.sim.bullet.POSITION_CONTROL,
            targetPositions=[left, -left, right, -right],
            targetVelocities=[left_vel, -left_vel, right_vel, -right_vel],
            forces=[FOLLOWER_FORCE] * len(followers),
            positionGains=[FOLLOWER_POSITION_GAIN] * len(followers),
            velocityGains=[1.0] * len(followers),
        )

    # -- contacts ---------------------------------------------------------------------------------------
    def pad_contact_force(self, link: int) -> float:
        """Total normal force (N) on one pad link from bodies other than the gripper."""
        points = self.sim.bullet.getContactPoints(bodyA=self.body, linkIndexA=link)
        return float(sum(pt[9] for pt in points if pt[2] != self.body))

    def bodies_touching_pads(self) -> dict[int, int]:
        """Body id -> number of pads (0-2) it touches."""
        touching: dict[int, int] = {}
        for link in self.pad_links:
            points = self.sim.bullet.getContactPoints(bodyA=self.body, linkIndexA=link)
            for other in {pt[2] for pt in points if pt[2] != self.body}:
                touching[other] = touching.get(other, 0) + 1
        return touching

    def remove(self) -> None:
        self.sim.bullet.removeBody(self.body)
