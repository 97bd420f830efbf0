"""Policies on random stage-II scenes that neither training nor model selection used.

    python -m benchmarks.random_scenes --json [--scenes 50] [--policies vlg clip-grounding random]
        [--checkpoint vlg=runs/NAME/best_policy.pt]
    python -m benchmarks.random_scenes --policies clip-grounding --vlg-modes greedy-avoid \
        --checkpoint vlg=runs/A/best_policy.pt --vlg-file prior=runs/B/best_policy.pt  # two side by side

Training validates on the first ``validation_scenes`` scenes above the validation seed base (they choose
the checkpoint to ship); this benchmark takes the next ``--scenes`` seeds, so the shipped agent's figure
is not biased by its selection. The test arrangements are not used. Success = a target within 8 grasps;
motions = mean grasps of the successful episodes; 95% Wilson intervals.

``--split unseen`` draws the same seeds' scenes from the unseen objects and their keywords: how a policy
grounds objects training never showed it, measured without the unseen test arrangements (which stay the
exam), so it can choose between policies or encoders.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from collections.abc import Sequence
from typing import Any

import gymnasium as gym

import vlgrasp_env  # noqa: F401  (registers the envs)
from benchmarks.common import publish
from vlgrasp_agents.evaluation import EvaluationReport, run_episode
from vlgrasp_agents.registry import make_policy
from vlgrasp_agents.sac.agent import ACTING_MODES
from vlgrasp_agents.training.config import load_config
from vlgrasp_agents.training.setup import VALIDATION_SEED_BASE


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--scenes", type=int, default=50)
    parser.add_argument(
        "--split", choices=("seen", "unseen"), default="seen", help="objects and keywords of the scenes"
    )
    parser.add_argument("--policies", nargs="*", default=["vlg", "clip-grounding", "random"])
    parser.add_argument("--checkpoint", action="append", default=[], help="NAME=FILE: a policy file for NAME")
    parser.add_argument("--out", default="random_scenes", help="results file name (benchmarks/results/)")
    parser.add_argument(
        "--vlg-modes",
        nargs="*",
        default=[],
        choices=sorted(ACTING_MODES),
        help="also run the vlg policy in these acting modes (greedy, greedy-avoid, sample, sample-avoid)",
    )
    parser.add_argument(
        "--vlg-file",
        action="append",
        default=[],
        metavar="LABEL=FILE",
        help="another vlg policy file, run in every --vlg-mode (results labelled LABEL[mode])",
    )
    parser.add_argument(
        "--max-grasps", type=int, default=None, help="grasp queries of the vlg agent (default: its file's)"
    )
    parser.add_argument(
        "--encoder",
        default=None,
        metavar="FILE",
        help="embedded-encoder weights for clip-grounding and the vlg files (each must have been trained "
        "beside them) instead of the shipped ones",
    )
    args = parser.parse_args(argv)
    for item in (*args.checkpoint, *args.vlg_file):
        if "=" not in item or not item.split("=", 1)[1]:
            parser.error(f"{item!r}: give LABEL=FILE")
    checkpoints = dict(item.split("=", 1) for item in args.checkpoint)
    files = dict(item.split("=", 1) for item in args.vlg_file)
    if files and not args.vlg_modes:
        parser.error("--vlg-file runs in the --vlg-modes given: name at least one (e.g. greedy-avoid)")
    if args.encoder and ("vlg" in args.policies or args.vlg_modes) and "vlg" not in checkpoints:
        parser.error("--encoder with vlg needs --checkpoint vlg=FILE (the shipped agent has its own encoder)")
    jobs: list[tuple[str, str, dict[str, Any]]] = []
    encoder: dict[str, Any] = {"encoder": args.encoder} if args.encoder else {}
    for name in args.policies:
        options: dict[str, Any] = {"checkpoint": checkpoints[name]} if name in checkpoints else {}
        if name in ("clip-grounding", "vlg"):
            options.update(encoder)
        jobs.append((name, name, options))
    for mode in args.vlg_modes:
        options = {"checkpoint": checkpoints["vlg"], **encoder} if "vlg" in checkpoints else {}
        # the --vlg-file policies below take the same --encoder as the vlg one
        if args.max_grasps is not None:
            options["max_grasps"] = args.max_grasps
        jobs.append((f"vlg[{mode}]", "vlg", {**options, **ACTING_MODES[mode]}))
        for label, file in files.items():
            jobs.append((f"{label}[{mode}]", "vlg", {**options, "checkpoint": file, **ACTING_MODES[mode]}))
    first = VALIDATION_SEED_BASE + load_config("default").validation_scenes
    seeds = [first + i for i in range(args.scenes)]
    load = os.getloadavg()[0]
    result: dict[str, Any] = {
        "scenes": args.scenes,
        "split": args.split,
        "encoder": args.encoder,
        "first_seed": first,
        "load_average_1min": load,
    }
    env = gym.make("VLGraspClutter-v0", split=args.split, templates="train")
    try:
        for label, name, options in jobs:
            policy = make_policy(name, seed=0, **options)
            start = time.perf_counter()
            report = EvaluationReport(
                [
                    run_episode(env, policy, seed, {"stage": 2}, case_name=f"random-{args.split}", run=i)
                    for i, seed in enumerate(seeds)
                ]
            )
            summary = report.summary()
            summary.pop("per_case")
            result[label] = {**summary, "options": options, "wall_s": round(time.perf_counter() - start, 1)}
    finally:
        env.close()
    publish(args.out, result, args.json)
    return 0


if __name__ == "__main__":
    sys.exit(main())
