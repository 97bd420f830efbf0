"""CPU time of one grasp proposal on stage-II observations, for comparing two versions of the proposer.

    python -m benchmarks.proposer_timing [--scenes 6 --repeats 3]

Run it alternately in two checkouts (``git worktree add /tmp/old REV``; ``cd /tmp/old && python -m
benchmarks.proposer_timing``), several times each: on a shared machine one run's median moves by about
15%, so only the medians of interleaved runs compare. The clouds are the env's own reset observations of
stage-II scenes (seeds 100 onwards); the kernels are compiled before timing. ``benchmarks.grasp_quality``
gives the figure the bars are checked on; this is the quick A/B.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from collections.abc import Sequence

import numpy as np

from vlgrasp_env.env import VLGraspClutterEnv


def measure(scenes: int, repeats: int) -> dict[str, float | int | None]:
    env = VLGraspClutterEnv()
    clouds = []
    for seed in range(scenes):
        env.reset(seed=100 + seed, options={"stage": 2})
        clouds.append(env.point_cloud)
    proposer = env.proposer
    for cloud in clouds:  # compile, warm caches
        proposer.propose(cloud, env.workspace, np.random.default_rng(0))
    times = []
    for _ in range(repeats):
        for cloud in clouds:
            start = time.process_time()
            proposer.propose(cloud, env.workspace, np.random.default_rng(0))
            times.append(time.process_time() - start)
    env.close()
    return {
        "median_cpu_ms": round(1000 * float(np.median(times)), 1),
        "proposals": len(times),
        "cloud_points_median": int(np.median([len(c) for c in clouds])),
        "load_average_1min": round(os.getloadavg()[0], 2),
    }


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenes", type=int, default=6, help="stage-II scenes (default 6)")
    parser.add_argument("--repeats", type=int, default=3, help="proposals per scene (default 3)")
    args = parser.parse_args(argv)
    if args.scenes < 1 or args.repeats < 1:
        parser.error("--scenes and --repeats must be >= 1")
    print(json.dumps(measure(args.scenes, args.repeats)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
