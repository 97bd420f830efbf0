"""The ``vlgrasp`` command line: one entry point for the jobs a user runs."""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

SPLITS = ("seen", "unseen")
POLICIES = ("clip-grounding", "random")


def _cmd_version(args: argparse.Namespace) -> int:
    import vlgrasp_env

    print(f"vlgrasp {vlgrasp_env.__version__}")
    return 0


def resolve_cases(spec: Sequence[str]) -> list[Path]:
    """``seen`` / ``unseen`` expand to the shipped arrangements; anything else is a path to one file."""
    from vlgrasp_env.testcases import list_test_cases

    cases: list[Path] = []
    for item in spec:
        if item in SPLITS:
            cases.extend(list_test_cases(item))
            continue
        path = Path(item)
        if not path.is_file():
            raise SystemExit(f"vlgrasp: no arrangement file at {path} (give 'seen', 'unseen' or a .txt path)")
        cases.append(path)
    return cases


def make_policy(name: str, seed: int) -> Any:
    from vlgrasp_agents.baselines import CLIPGroundingPolicy, RandomPolicy

    if name == "random":
        return RandomPolicy(seed)
    if name == "clip-grounding":
        from vlgrasp_agents.encoders import load_default_encoder

        return CLIPGroundingPolicy(load_default_encoder(), seed)
    raise SystemExit(f"vlgrasp: unknown policy {name!r}; choose one of {', '.join(POLICIES)}")


def _split_of(case: Path) -> str:
    return "unseen" if case.parent.name == "unseen" else "seen"


def _cmd_evaluate(args: argparse.Namespace) -> int:
    import gymnasium as gym

    import vlgrasp_env  # noqa: F401  (registers the envs)
    from vlgrasp_agents.evaluation import EvaluationReport, evaluate
    from vlgrasp_env.atomic import write_json_atomic

    cases = resolve_cases(args.cases)
    policy = make_policy(args.policy, args.seed)
    report = EvaluationReport()
    for split in SPLITS:
        split_cases = [c for c in cases if _split_of(c) == split]
        if not split_cases:
            continue
        env = gym.make("VLGraspClutter-v0", split=split, robot=args.robot)
        try:
            part = evaluate(env, policy, split_cases, runs=args.runs, seed=args.seed)
        finally:
            env.close()
        report.episodes.extend(part.episodes)
    result = {"policy": args.policy, "robot": args.robot, "runs_per_case": args.runs, **report.to_json()}
    if args.out:
        write_json_atomic(args.out, result)
    print(json.dumps(report.summary(), indent=2))
    return 0


def _cmd_demo(args: argparse.Namespace) -> int:
    """The main job on the embedded defaults: one test arrangement, a GIF and a summary."""
    import gymnasium as gym
    import imageio.v2 as imageio

    import vlgrasp_env
    from vlgrasp_agents.evaluation import run_episode
    from vlgrasp_env.atomic import write_json_atomic

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    case = resolve_cases([args.case])[0]
    policy = make_policy(args.policy, args.seed)
    env = gym.make("VLGraspClutter-v0", split=_split_of(case), render_mode="rgb_array")
    frames: list[Any] = []
    start = time.perf_counter()
    try:
        episode = run_episode(
            env, policy, args.seed, {"test_case": case}, case_name=case.stem, frame_sink=frames.append
        )
    finally:
        env.close()
    seconds = time.perf_counter() - start
    gif = out / "episode.gif"
    tmp = gif.with_suffix(".tmp.gif")
    imageio.mimsave(tmp, frames, duration=1.0, loop=0)
    tmp.replace(gif)
    summary = {
        "vlgrasp": vlgrasp_env.__version__,
        "policy": args.policy,
        "test_case": str(case),
        "instruction": episode.instruction,
        "targets": list(episode.targets),
        "grasped": list(episode.grasped),
        "success": episode.success,
        "motions": episode.grasps,
        "seconds": round(seconds, 2),
        "gif": str(gif),
    }
    write_json_atomic(out / "summary.json", summary)
    print(json.dumps(summary, indent=2))
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="vlgrasp", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    sub.add_parser("version", help="print the installed version").set_defaults(func=_cmd_version)

    demo = sub.add_parser("demo", help="run the main job on the embedded defaults (GIF + summary)")
    demo.add_argument("--out", default="demo_out", help="output folder (default: demo_out)")
    demo.add_argument("--case", default="seen", help="'seen', 'unseen' (first shipped case) or a file")
    demo.add_argument("--policy", default="clip-grounding", choices=POLICIES)
    demo.add_argument("--seed", type=int, default=0)
    demo.set_defaults(func=_cmd_demo)

    ev = sub.add_parser("evaluate", help="run a policy on test arrangements (Table I counting)")
    ev.add_argument("policy", choices=POLICIES, help="which policy to evaluate")
    ev.add_argument("--cases", nargs="+", default=["seen"], help="'seen', 'unseen' and/or arrangement files")
    ev.add_argument("--runs", type=int, default=15, help="runs per arrangement (paper: 15)")
    ev.add_argument("--robot", default="floating", choices=("floating", "ur5e"))
    ev.add_argument("--seed", type=int, default=0)
    ev.add_argument("--out", default=None, help="write the full JSON report here")
    ev.set_defaults(func=_cmd_evaluate)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    return int(args.func(args))


if __name__ == "__main__":
    sys.exit(main())
