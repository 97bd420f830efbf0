"""Do the floating gripper and the UR5e arm agree on grasp outcomes?

    python -m benchmarks.robot_agreement --json [--grasps 100]

Scenes alternate between stage-I scatters (8 objects) and stage-II piles (15); in each, candidates from
the default proposer (the best one and random others among the top 20) are executed once with each robot
from the same saved simulator state (``pybullet.saveState`` / ``restoreState``). An outcome is the body
lifted (or none); the robots agree when they lift the same body or both lift nothing.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence

import numpy as np
from tqdm import tqdm

from benchmarks.common import publish
from vlgrasp_env import camera as cam
from vlgrasp_env.grasping import AntipodalGraspProposer
from vlgrasp_env.objects import ObjectCatalog
from vlgrasp_env.workspace import DEFAULT_WORKSPACE
from vlgrasp_env.world import STAGES, World

GRASPS_PER_SCENE = 5
TARGET_AGREEMENT = 0.90


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--grasps", type=int, default=100, help="grasps to compare (default 100)")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    if args.grasps < 1:
        parser.error("--grasps must be >= 1")

    catalog = ObjectCatalog.default()
    names = catalog.names("seen")
    world = World(catalog, DEFAULT_WORKSPACE)
    sim = world.sim
    scene = world.build_scene(fresh=False)
    floating = world.add_robot("floating", park=False)
    arm = world.add_robot("ur5e", park=False)
    floating.reset()
    arm.reset()
    cameras = world.cloud_cameras
    proposer = AntipodalGraspProposer(seed=args.seed)
    rng = np.random.default_rng(args.seed)
    records: list[dict] = []
    start = time.perf_counter()
    bar = tqdm(total=args.grasps, desc="grasps", unit="grasp", disable=args.json and not sys.stderr.isatty())
    scene_index = 0
    while len(records) < args.grasps:
        scene.clear()
        clutter = scene_index % 2 == 1
        chosen = list(rng.choice(names, size=STAGES[2 if clutter else 1].objects, replace=False))
        (scene.drop_cluttered if clutter else scene.drop_scattered)(chosen, rng)
        scene.remove_fallen()
        scene_index += 1
        images = [cam.render(c, sim, rgb=False) for c in cameras]
        cloud = cam.point_cloud_from_images(images, DEFAULT_WORKSPACE, only_bodies=scene.bodies)
        grasps = proposer.propose(cloud, DEFAULT_WORKSPACE, rng)
        if len(grasps) == 0:
            continue
        pool = min(20, len(grasps))
        picks = [0, *rng.choice(np.arange(1, pool), size=min(GRASPS_PER_SCENE - 1, pool - 1), replace=False)]
        state = sim.save()
        for k in picks:
            if len(records) >= args.grasps:
                break
            outcome = {}
            for name, robot in (("floating", floating), ("ur5e", arm)):
                sim.restore(state)
                t0 = time.perf_counter()
                result = robot.execute_grasp(
                    grasps.positions[k], grasps.quaternions[k], float(grasps.widths[k]), scene.bodies
                )
                robot.reset()
                outcome[name] = (result, time.perf_counter() - t0)
            (fa, ft), (ua, ut) = outcome["floating"], outcome["ur5e"]
            records.append(
                {
                    "clutter": clutter,
                    "floating": fa.grasped_body,
                    "ur5e": ua.grasped_body,
                    "floating_reason": fa.reason,
                    "ur5e_reason": ua.reason,
                    "floating_s": ft,
                    "ur5e_s": ut,
                    "floating_steps": fa.physics_steps,
                    "ur5e_steps": ua.physics_steps,
                }
            )
            bar.update(1)
        sim.restore(state)
        sim.discard(state)
    bar.close()
    agree = [r["floating"] == r["ur5e"] for r in records]
    disagreements: dict[str, int] = {}
    for r, same in zip(records, agree, strict=True):
        if not same:
            key = f"floating:{r['floating_reason']} / ur5e:{r['ur5e_reason']}"
            disagreements[key] = disagreements.get(key, 0) + 1
    result = {
        "benchmark": "robot_agreement",
        "seed": args.seed,
        "grasps": len(records),
        "scenes": scene_index,
        "agreement": float(np.mean(agree)),
        "target_agreement": TARGET_AGREEMENT,
        "floating_success": float(np.mean([r["floating"] is not None for r in records])),
        "ur5e_success": float(np.mean([r["ur5e"] is not None for r in records])),
        "disagreements": disagreements,
        "median_grasp_s": {
            "floating": float(np.median([r["floating_s"] for r in records])),
            "ur5e": float(np.median([r["ur5e_s"] for r in records])),
        },
        "max_grasp_s": {
            "floating": float(np.max([r["floating_s"] for r in records])),
            "ur5e": float(np.max([r["ur5e_s"] for r in records])),
        },
        "median_physics_steps": {
            "floating": float(np.median([r["floating_steps"] for r in records])),
            "ur5e": float(np.median([r["ur5e_steps"] for r in records])),
        },
        "wall_s": round(time.perf_counter() - start, 1),
    }
    publish("robot_agreement", result, args.json)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
