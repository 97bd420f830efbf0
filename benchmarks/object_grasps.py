"""Each named catalog object alone on the table: does the default proposer's best grasp lift it?

    python -m benchmarks.object_grasps --objects mango,battery --poses 5 --json
    python -m benchmarks.object_grasps --added                # the objects the heavy-clutter files added

A new object must be graspable by the project's gripper before a benchmark asks for it. Each object is
dropped alone ``--poses`` times (random poses, as :mod:`benchmarks.grasp_quality` drops its singles, with
the same cameras, proposer and floating gripper); per object the result gives the top-1 lift rate (the
best candidate executed), the mean lift rate of the top 10, and the poses without any candidate. The
grasp-quality benchmark measures the whole catalog at once; this one measures a few objects quickly.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from collections.abc import Sequence
from typing import Any

import numpy as np

from benchmarks.common import publish
from benchmarks.grasp_quality import Bench, Tally, run_singles
from vlgrasp_env.objects import ObjectCatalog


def measure(names: Sequence[str], poses: int, seed: int, progress: bool) -> dict[str, Any]:
    """Top-1 and top-10 lift rates of every object in ``names`` alone, over ``poses`` drops each."""
    catalog = ObjectCatalog.default()
    bench = Bench(catalog, seed)
    tally = Tally()
    run_singles(bench, names, poses, tally, progress)
    per_object = {
        name: {
            "top1_success": float(np.mean(tally.per_object[name])) if tally.per_object.get(name) else None,
            "top10_mean_success": (
                float(np.mean(tally.per_object_top10[name])) if tally.per_object_top10.get(name) else None
            ),
            "poses": len(tally.per_object.get(name, [])),
            "poses_without_candidates": tally.no_candidates.count(name),
        }
        for name in names
    }
    return {
        "top1_success": float(np.mean(tally.top1)) if tally.top1 else None,
        "trials": len(tally.top1),
        "per_object": per_object,
    }


def main(argv: Sequence[str] | None = None) -> int:
    from vlgrasp_env.testcases.thinkgrasp_ids import ADDED_OBJECTS

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--objects", default=None, help="comma-separated catalog names")
    parser.add_argument(
        "--added",
        action="store_true",
        help=f"the objects ThinkGrasp's heavy-clutter files added to the catalog ({len(ADDED_OBJECTS)})",
    )
    parser.add_argument("--poses", type=int, default=5, help="random drops per object (default 5)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--name", default="object_grasps", help="results file name (benchmarks/results/)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args(argv)
    if (args.objects is None) == (not args.added):
        parser.error("give --objects NAMES or --added (one of the two)")
    if args.poses < 1:
        parser.error(f"--poses must be >= 1, got {args.poses}")
    catalog = ObjectCatalog.default()
    names = list(ADDED_OBJECTS) if args.added else [n.strip() for n in args.objects.split(",") if n.strip()]
    unknown = [n for n in names if n not in catalog]
    if unknown or not names:
        listing = "python -m vlgrasp_env.objects table"
        parser.error(f"--objects: unknown {unknown or 'none given'}; the catalog's names: {listing}")
    start, load = time.perf_counter(), os.getloadavg()[0]
    result = {
        "benchmark": "object_grasps",
        "objects": names,
        "poses_per_object": args.poses,
        "seed": args.seed,
        **measure(names, args.poses, args.seed, progress=not args.json or sys.stderr.isatty()),
        "wall_s": round(time.perf_counter() - start, 1),
        "load_average_start": round(load, 2),
        "load_average_end": round(os.getloadavg()[0], 2),
    }
    publish(args.name, result, args.json)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
