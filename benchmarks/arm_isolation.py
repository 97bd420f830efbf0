"""Where does the UR5e lose the grasps the floating gripper makes? The same first attempts, robot by robot.

    python -m benchmarks.arm_isolation --json [--seeds 3] [--workers 2]

Every arrangement of both splits is reset with the same seeds and CLIP Grounding makes its first choice
(both robots see the same observation, so the choice is the same); only the robot that executes it
changes. The variants take the arm apart one piece at a time, each written here as a subclass, so the
env itself is untouched:

- ``floating``: the default robot;
- ``ur5e``: the arm as the env builds it (the gripper loaded, then the arm; the gripper welded to
  ``tool0``, joints position-controlled towards a PyBullet IK solution every step);
- ``ur5e-arm-first``: the same with the arm loaded before the gripper, as the env built it until the
  order was found to matter;
- ``ur5e-exact-ik``: ``ur5e`` with every IK solution corrected until the tool lands on the commanded
  pose (PyBullet's null-space IK leaves it tenths of a millimetre or more off, so each lift starts with a
  sideways jerk);
- ``ur5e-kinematic``: the arm's joints set to the exact IK solution every step (no arm dynamics), the
  gripper unwelded and carried by the floating gripper's own constraint at the commanded pose: the
  gripper moves as the floating one does, the arm only follows;
- ``ur5e-arm-still``: the UR5e's own gripper driven exactly like the floating one while the arm stays at
  home: what remains when the arm does not move at all;
- ``floating-beside-ur5e``: the floating gripper, with the UR5e (arm and welded gripper) standing idle at
  home in the same world;
- ``floating-beside-bare-arm``: the floating gripper beside the UR5e's URDF alone, idle at home;
- ``floating-beside-far-ur5e``: the floating gripper, the idle UR5e standing 7 m away (nothing near);
- ``floating-then-bare-arm``: the floating gripper with the bare arm idle at home, loaded after the gripper
  instead of before it;
- ``floating-shifted``: the floating gripper alone, every pose it is sent to shifted by ``SHIFT`` (one
  micrometre, far below anything physical): how many outcomes the simulation itself decides on a knife
  edge, the yardstick for every other variant's differences.

An outcome is whether the first attempt lifted anything. Agreement with ``floating`` is counted per
attempt, and so is the finger motion: the driver angle after every physics step, compared to the last bit,
so an attempt whose outcome differs says at which step the two runs parted and how far the driver moved in
that one step, and whether the arm's links touched any object during it (``arm_touched_objects``, one
digit per attempt): an outcome that differs where the arm touched nothing is the simulation's, not the
arm's. ``--solver-iterations`` (a diagnostic) solves every world with another iteration count, and
``--solver-residual`` (another) sets the solver's early-exit residual once the scene has settled.
"""

from __future__ import annotations

import argparse
import functools
import sys
import time
import types
from collections import Counter
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from typing import Any

import numpy as np
from numpy.typing import NDArray

from benchmarks.common import publish
from vlgrasp_env.sim.physics import SOLVER_ITERATIONS

VARIANTS = (
    "floating",
    "ur5e",
    "ur5e-arm-first",
    "ur5e-exact-ik",
    "ur5e-kinematic",
    "ur5e-arm-still",
    "floating-beside-ur5e",
    "floating-beside-bare-arm",
    "floating-beside-far-ur5e",
    "floating-then-bare-arm",
    "floating-shifted",
)
#: Where ``floating-beside-far-ur5e`` stands the arm: far from the table, every camera and the parked gripper.
FAR_BASE = (5.0, 5.0, 0.0)
#: How far ``floating-shifted`` moves every pose (m, along the table's x axis).
SHIFT = (1e-6, 0.0, 0.0)
#: Steps before the parting whose driver moves give the scale of an ordinary step.
PRECEDING_STEPS = 10
#: Corrections of the IK target per solution (the test checks that three land within 10 micrometres).
IK_CORRECTIONS = 3


@functools.cache
def _ur5e_classes() -> dict[str, type]:
    """The arm variants, built on the env's own UR5e (imported late: workers import it themselves); made
    once per process, not at every reset."""
    from vlgrasp_env.robots import ur5e
    from vlgrasp_env.robots.floating import CONSTRAINT_FORCE
    from vlgrasp_env.robots.primitive import GripperPrimitive
    from vlgrasp_env.robots.robotiq import Robotiq2F85

    class ExactIK(ur5e.UR5eGripper):
        """Welded and position-controlled as in the env; the IK target is corrected until FK meets it."""

        def _exact_ik(self, position: NDArray[np.float64], orientation: NDArray[np.float64]) -> list[float]:
            b = self.sim.bullet
            saved = b.getJointStates(self.arm, self.joints)
            aim = np.array(position, dtype=np.float64)
            for _ in range(IK_CORRECTIONS):
                q = self._ik(aim, orientation)
                self._reset_arm(q)
                aim = aim + (position - self._tool_pose()[0])
            for joint, state in zip(self.joints, saved, strict=True):
                b.resetJointState(self.arm, joint, state[0], state[1])
            return q

        def _command(self, position: NDArray[np.float64], orientation: NDArray[np.float64]) -> None:
            self._hold(self._exact_ik(position, orientation))

        def _teleport(self, position: NDArray[np.float64], orientation: NDArray[np.float64]) -> bool:
            super()._teleport(position, orientation)  # a start in the right IK branch
            self._reset_arm(self._exact_ik(position, orientation))
            return self._seat(position, orientation)

    class ArmFirst(ur5e.UR5eGripper):
        """The arm loaded before the gripper: what a world holds before the gripper changes its grasps."""

        def _load(self, base_position: tuple[float, float, float]) -> tuple[Robotiq2F85, int]:
            arm = ur5e.load_arm(self.sim, base_position)
            return Robotiq2F85(self.sim), arm

    class Carried(ExactIK):
        """The gripper unwelded and carried by a world constraint, as the floating gripper is."""

        move_arm = True

        def __init__(self, sim: Any) -> None:
            super().__init__(sim)
            b = self.sim.bullet
            b.removeConstraint(self.weld)
            pos, _ = self._tool_pose()
            self.weld = b.createConstraint(
                self.gripper.body, -1, -1, -1, b.JOINT_FIXED, (0, 0, 0), (0, 0, 0), pos.tolist()
            )
            self._carry(*self._tool_pose())

        def _carry(self, position: NDArray[np.float64], orientation: NDArray[np.float64]) -> None:
            self.sim.bullet.changeConstraint(
                self.weld,
                jointChildPivot=list(position),
                jointChildFrameOrientation=list(orientation),
                maxForce=CONSTRAINT_FORCE,
            )

        def _command(self, position: NDArray[np.float64], orientation: NDArray[np.float64]) -> None:
            if self.move_arm:
                q = self._exact_ik(position, orientation)
                self._reset_arm(q)
                self._hold(q)
            self._carry(position, orientation)

        def _teleport(self, position: NDArray[np.float64], orientation: NDArray[np.float64]) -> bool:
            reached = True
            if self.move_arm:
                reached = super()._teleport(position, orientation)
            b = self.sim.bullet
            b.resetBasePositionAndOrientation(self.gripper.body, position.tolist(), orientation.tolist())
            b.resetBaseVelocity(self.gripper.body, (0, 0, 0), (0, 0, 0))
            self._carry(position, orientation)
            return reached

        def _base_position(self) -> NDArray[np.float64]:
            return GripperPrimitive._base_position(self)

        def reset(self) -> None:
            super().reset()
            self._carry(*self._tool_pose())

    class ArmStill(Carried):
        move_arm = False

    return {
        "ur5e-arm-first": ArmFirst,
        "ur5e-exact-ik": ExactIK,
        "ur5e-kinematic": Carried,
        "ur5e-arm-still": ArmStill,
    }


@functools.cache
def _shifted_floating_class() -> type:
    """The floating gripper sent to every pose ``SHIFT`` away (made once per process)."""
    from vlgrasp_env.robots.floating import FloatingGripper

    class Shifted(FloatingGripper):
        def _teleport(self, position: NDArray[np.float64], orientation: NDArray[np.float64]) -> bool:
            b = self.sim.bullet
            b.resetBasePositionAndOrientation(
                self.gripper.body, (position + SHIFT).tolist(), orientation.tolist()
            )
            b.resetBaseVelocity(self.gripper.body, (0, 0, 0), (0, 0, 0))
            self._command(position, orientation)
            return True

        def _command(self, position: NDArray[np.float64], orientation: NDArray[np.float64]) -> None:
            super()._command(position + SHIFT, orientation)

    return Shifted


def _bare_arm_at_home(sim: Any) -> int:
    """The UR5e's URDF alone (no gripper), its joints at the env arm's home pose."""
    from vlgrasp_env.robots import ur5e

    arm = ur5e.load_arm(sim)
    for joint, angle in zip(ur5e.arm_joints(sim, arm), ur5e.HOME, strict=True):
        sim.bullet.resetJointState(arm, joint, angle, 0.0)
    return arm


def _robot_for(variant: str, world: Any) -> Any:
    from vlgrasp_env.robots.ur5e import UR5eGripper

    if variant in ("floating", "ur5e"):
        return world.add_robot(variant)
    if variant == "floating-beside-ur5e":
        world.add_robot("ur5e")
        return world.add_robot("floating")
    if variant == "floating-beside-far-ur5e":
        UR5eGripper(world.sim, base_position=FAR_BASE).reset()
        return world.add_robot("floating")
    if variant in ("floating-beside-bare-arm", "floating-then-bare-arm"):
        floating = world.add_robot("floating") if variant == "floating-then-bare-arm" else None
        _bare_arm_at_home(world.sim)
        return floating or world.add_robot("floating")
    kind = _shifted_floating_class() if variant == "floating-shifted" else _ur5e_classes()[variant]
    robot = kind(world.sim)
    robot.reset()
    world.robot = robot
    return robot


def _record_steps(robot: Any, objects: Sequence[int]) -> tuple[list[float], set[int]]:
    """The finger driver's angle after every physics step of the robot's next grasp, and the objects the
    arm's links touched in any of those steps (both filled as it runs; no arm, no contacts)."""
    angles: list[float] = []
    touched: set[int] = set()
    step = robot._step
    arm = getattr(robot, "arm", None)
    bullet = robot.sim.bullet

    def recorded() -> None:
        step()
        angles.append(robot.gripper.driver_angle())
        if arm is not None:
            touched.update(c[2] for c in bullet.getContactPoints(bodyA=arm) if c[2] in objects)

    robot._step = recorded
    return angles, touched


def first_attempts(
    variant: str, seeds: int, solver_iterations: int | None = None, solver_residual: float | None = None
) -> dict[str, Any]:
    """CLIP Grounding's first attempt on every arrangement x seed, executed by ``variant``."""
    import gymnasium as gym

    import vlgrasp_env.sim  # the package's import registers the env

    if solver_iterations is not None:  # a diagnostic: every Sim of this worker process solves with it
        vlgrasp_env.sim.SOLVER_ITERATIONS = solver_iterations
    # CLIP Grounding reads the default weights here: the question is the grasp's physics, not grounding,
    # so the episodes stay those the results hold (played when it read the default encoder)
    from vlgrasp_agents.encoders.embedded import DEFAULT_WEIGHTS
    from vlgrasp_agents.registry import make_policy
    from vlgrasp_env.rollout import rollout
    from vlgrasp_env.testcases import list_test_cases

    lifted: list[bool] = []
    reasons: Counter[str] = Counter()
    keys: list[str] = []
    drivers: list[list[float]] = []
    arm_touched: list[bool] = []
    start = time.perf_counter()
    for split in ("seen", "unseen"):
        env = gym.make("VLGraspClutter-v0", split=split)
        inner = env.unwrapped

        def add_robot(self: Any, kind: str | None = None, park: bool = True) -> Any:
            if solver_residual is not None:  # a diagnostic: from the robot on (the scene settled as ever)
                self.sim.bullet.setPhysicsEngineParameter(solverResidualThreshold=solver_residual)
            self.robot = _robot_for(variant, self)
            return self.robot

        world = inner.world  # type: ignore[attr-defined]
        world.add_robot = types.MethodType(add_robot, world)
        for case in list_test_cases(split):
            for seed in range(seeds):
                policy = make_policy("clip-grounding", seed=seed, encoder=str(DEFAULT_WEIGHTS))
                watched: list[set[int]] = []

                def act(
                    obs: Any, mask: Any, policy: Any = policy, watched: Any = watched, inner: Any = inner
                ) -> int:
                    action = int(policy.act(obs, mask))
                    angles, touched = _record_steps(inner.robot, inner.scene.bodies)  # type: ignore[attr-defined]
                    drivers.append(angles)
                    watched.append(touched)
                    return action

                played = rollout(env, act, seed=seed, options={"test_case": case}, max_steps=1)
                arm_touched.append(bool(watched[0]))
                lifted.append(played.last_info["grasped"] is not None)
                reasons[inner.last_grasp_outcome.reason] += 1  # type: ignore[attr-defined]
                keys.append(f"{split}/{case.stem} seed {seed}")
        env.close()
    return {
        "variant": variant,
        "attempts": len(lifted),
        "lifted": int(sum(lifted)),
        "lift_rate": float(np.mean(lifted)),
        "outcomes": "".join("1" if x else "0" for x in lifted),
        "arm_touched_objects": "".join("1" if x else "0" for x in arm_touched),
        "reasons": dict(sorted(reasons.items())),
        "keys": keys,
        "drivers": drivers,
        "wall_s": round(time.perf_counter() - start, 1),
    }


def divergence(
    run: list[list[float]], base: list[list[float]], outcomes: str, base_outcomes: str, touched: str
) -> dict[str, Any]:
    """Against the floating gripper's attempts: how many play the same finger motion to the last bit, and,
    for those whose outcome differs, the step at which the motions part, the largest one-step move of the
    driver angle in either run at that step, the floating run's median one-step move over the steps just
    before (how far the driver moves when nothing gives way), and how many of them the arm touched an
    object in (``touched``: a digit per attempt)."""
    same_motion = 0
    parted: list[tuple[int, float, float]] = []
    differs = [a != b for a, b in zip(outcomes, base_outcomes, strict=True)]
    for angles, ref, out, ref_out in zip(run, base, outcomes, base_outcomes, strict=True):
        n = min(len(angles), len(ref))
        differ = [i for i in range(n) if angles[i] != ref[i]]
        if not differ and len(angles) == len(ref):
            same_motion += 1
        if out == ref_out or not differ:
            continue
        i = differ[0]
        jumps = [abs(seq[i] - seq[i - 1]) for seq in (angles, ref) if i > 0]
        before = np.abs(np.diff(ref[max(0, i - PRECEDING_STEPS) : i]))
        parted.append((i, max(jumps, default=0.0), float(np.median(before)) if len(before) else 0.0))
    return {
        "same_finger_motion": same_motion,
        "outcome_differs": sum(differs),
        "outcome_differs_where_the_arm_touched_objects": sum(
            d and t == "1" for d, t in zip(differs, touched, strict=True)
        ),
        "parting_steps": [step for step, _, _ in parted],
        "driver_jump_at_parting_rad": [round(jump, 4) for _, jump, _ in parted],
        "driver_step_before_parting_rad": [round(typical, 4) for _, _, typical in parted],
    }


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seeds", type=int, default=3, help="seeds per arrangement (default 3)")
    parser.add_argument("--workers", type=int, default=2, help="processes, one variant each (default 2)")
    parser.add_argument("--variants", nargs="+", choices=VARIANTS, default=list(VARIANTS))
    parser.add_argument(
        "--solver-iterations",
        type=int,
        default=None,
        help="diagnostic: solve every world with this many iterations (the env's own setting otherwise)",
    )
    parser.add_argument(
        "--solver-residual",
        type=float,
        default=None,
        help="diagnostic: the solver's early-exit residual from the robot's loading on (PyBullet's own "
        "otherwise; 0 runs every iteration)",
    )
    parser.add_argument("--out", default="arm_isolation", help="results name (benchmarks/results/NAME.json)")
    parser.add_argument("--json", action="store_true", help="print one JSON line")
    args = parser.parse_args(argv)
    if args.seeds < 1 or args.workers < 1:
        parser.error(f"--seeds and --workers must be at least 1, got {args.seeds} and {args.workers}")
    if args.solver_iterations is not None and args.solver_iterations < 1:
        parser.error(f"--solver-iterations must be at least 1, got {args.solver_iterations}")
    if args.solver_residual is not None and args.solver_residual < 0:
        parser.error(f"--solver-residual must be at least 0, got {args.solver_residual}")
    import os

    start = time.perf_counter()
    load_start = os.getloadavg()[0]
    with ProcessPoolExecutor(max_workers=args.workers) as pool:
        n = len(args.variants)
        runs = list(
            pool.map(
                first_attempts,
                args.variants,
                [args.seeds] * n,
                [args.solver_iterations] * n,
                [args.solver_residual] * n,
            )
        )
    by_variant = {run["variant"]: run for run in runs}
    keys = runs[0]["keys"]
    base = by_variant.get("floating")
    for run in runs:
        if base is not None:
            same = sum(a == b for a, b in zip(run["outcomes"], base["outcomes"], strict=True))
            run["same_outcome_as_floating"] = same
            run["against_floating"] = divergence(
                run["drivers"], base["drivers"], run["outcomes"], base["outcomes"], run["arm_touched_objects"]
            )
    for run in runs:
        run.pop("keys")
        run.pop("drivers")
    result = {
        "benchmark": "arm_isolation",
        "seeds": args.seeds,
        "solver_iterations": args.solver_iterations or SOLVER_ITERATIONS,
        "solver_residual": args.solver_residual,
        "attempt_keys": keys,
        "variants": by_variant,
        "load_average_start": round(load_start, 2),
        "load_average_end": round(os.getloadavg()[0], 2),
        "wall_s": round(time.perf_counter() - start, 1),
    }
    publish(args.out, result, args.json)
    return 0


if __name__ == "__main__":
    sys.exit(main())
