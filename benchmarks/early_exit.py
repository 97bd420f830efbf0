"""Does ending an empty grasp early change any outcome? Each attempt played both ways from one saved state.

    python -m benchmarks.early_exit --json                       # 40 random stage-II piles, 5 grasps each
    python -m benchmarks.early_exit --json --dev runs/dev-cases  # and the dev arrangements below a folder

The grasp primitive ends an attempt once no object is between the pads (nothing closed on, or the object
dropped during the lift: ``GripperPrimitive.early_exit``, ``DROP_CHECK_STEPS``) instead of lifting the
empty gripper to the top. In each scene the best grasp and random others among the top 20 are executed
twice, each in a fresh build of the same scene (a ``pybullet.saveState`` does not restore the solver's warm
start, so two plays from one saved state can differ on their own): with every phase played to its end and
with the early exit.
An outcome is the body lifted (or none); the two must agree on every attempt. The physics steps and
wall time of both are reported, with the load average. Random piles use seeds from
``benchmarks.clutter_grasps.SCENE_SEED_BASE`` (disjoint from training and validation); dev arrangements
are those the test-case generator makes with other seeds (``benchmarks.clutter_grasps`` says how).
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from benchmarks.clutter_grasps import SCENE_SEED_BASE
from benchmarks.common import publish
from benchmarks.robot_agreement import build_scene, proposed_picks
from vlgrasp_env.grasping import AntipodalGraspProposer
from vlgrasp_env.objects import ObjectCatalog
from vlgrasp_env.task import STAGES
from vlgrasp_env.testcases import load_test_case
from vlgrasp_env.workspace import DEFAULT_WORKSPACE
from vlgrasp_env.world import World


def _specs(scenes: int, dev: Path | None, catalog: ObjectCatalog) -> list[tuple[str, tuple[Any, ...]]]:
    """(name, scene spec of ``build_scene``) of every scene: random piles, then dev arrangements."""
    names = catalog.names("seen")
    specs: list[tuple[str, tuple[Any, ...]]] = []
    for i in range(scenes):
        rng = np.random.default_rng(SCENE_SEED_BASE + i)
        chosen = list(rng.choice(names, size=STAGES[2].objects, replace=False))
        specs.append((f"pile{i}", ("drop", chosen, True, int(rng.integers(2**31)))))
    if dev is not None:
        for path in sorted(dev.rglob("*.txt")):
            specs.append((str(path.relative_to(dev)), ("case", load_test_case(path, catalog))))
    return specs


def compare(scenes: int, dev: Path | None, seed: int = 0, robot: str = "floating") -> dict[str, Any]:
    catalog = ObjectCatalog.default()
    world = World(catalog, DEFAULT_WORKSPACE, robot=robot)
    proposer = AntipodalGraspProposer(seed=seed)
    rng = np.random.default_rng(seed)
    records: list[dict[str, Any]] = []
    specs = _specs(scenes, dev, catalog)
    for name, spec in tqdm(specs, desc="scenes", file=sys.stderr, disable=not sys.stderr.isatty()):
        scene, _ = build_scene(world, spec)
        grasps, picks = proposed_picks(world, scene, proposer, rng)
        for k in picks:
            played: dict[bool, tuple[int | None, int, float, str]] = {}
            for early in (False, True):
                # a fresh build of the same scene each time: PyBullet's restoreState does not restore the
                # solver's warm start, so two plays from one saved state can part ways on their own
                scene, _ = build_scene(world, spec)
                robot_ = world.robot
                assert robot_ is not None
                robot_.early_exit = early
                t0 = time.perf_counter()
                attempt = robot_.execute_grasp(
                    grasps.positions[k], grasps.quaternions[k], float(grasps.widths[k]), scene.bodies
                )
                robot_.reset()
                played[early] = (
                    attempt.grasped_body,
                    attempt.physics_steps,
                    time.perf_counter() - t0,
                    attempt.reason,
                )
            records.append(
                {
                    "scene": name,
                    "grasp": int(k),
                    "full": played[False][0],
                    "early": played[True][0],
                    "full_steps": played[False][1],
                    "early_steps": played[True][1],
                    "full_s": played[False][2],
                    "early_s": played[True][2],
                    "reason": played[False][3],
                }
            )
    robot_ = world.robot
    if robot_ is not None:
        robot_.early_exit = True
    same = [r["full"] == r["early"] for r in records]
    empty = [r for r in records if r["full"] is None]
    return {
        "benchmark": "early_exit",
        "robot": robot,
        "scenes": len(specs),
        "random_piles": scenes,
        "dev_arrangements": len(specs) - scenes,
        "attempts": len(records),
        "same_outcome": float(np.mean(same)) if records else None,
        "differing": [r for r, ok in zip(records, same, strict=True) if not ok],
        "empty_attempts": len(empty),
        **{
            f"{stat.__name__}_{what}": {
                "full": float(stat([r[f"full_{field}"] for r in records])) if records else None,
                "early_exit": float(stat([r[f"early_{field}"] for r in records])) if records else None,
            }
            for stat in (np.median, np.mean)
            for what, field in (("steps", "steps"), ("grasp_s", "s"))
        },
        "load_average_1min": round(os.getloadavg()[0], 2),
    }


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--scenes", type=int, default=40, help="random stage-II piles (default 40)")
    parser.add_argument(
        "--dev", type=Path, default=None, help="folder of dev arrangements (every *.txt below)"
    )
    parser.add_argument("--robot", default="floating", choices=("floating", "ur5e"))
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", action="store_true", help="print the result as one JSON object")
    parser.add_argument("--out", default="early_exit", help="results file name (benchmarks/results/)")
    args = parser.parse_args(argv)
    result = compare(args.scenes, args.dev, args.seed, args.robot)
    publish(args.out, result, args.json)
    return 0


if __name__ == "__main__":
    sys.exit(main())
