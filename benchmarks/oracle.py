"""Oracle and random policies on the test arrangements: is the environment solvable, and how hard is it?

    python -m benchmarks.oracle --cases seen,unseen --runs 3 --json
    python -m benchmarks.oracle --cases tests/data/thinkgrasp_heavy_unseen --policies oracle \
        --out oracle_thinkgrasp                  # a folder of arrangement files

The oracle knows which objects are targets: it takes the best grasp assigned to a target box, else the best
grasp lying on a target, else the best grasp of the box nearest a target (clearing the way), else the best
grasp overall, passing over grasps like one that already failed; a weak target grasp (a contact outside the
friction cone) gives way to a strong grasp on a touching neighbour, once per episode (see
:func:`oracle_action`). The random policy picks uniformly among the valid grasps. Success = a target
grasped within the 8 attempts; motions = the mean number of grasps of the successful runs (the paper's
Table I measures). Per episode the script also records why each attempt ended, so a shortfall can be
traced to the proposer (no grasp on a visible target), the robot (grasps on the target that fail) or the
arrangement (target hidden).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from benchmarks.common import max_clears_option, parse_max_clears, write_result
from vlgrasp_agents.baselines.oracle import MAX_CLEARS, oracle_action
from vlgrasp_agents.evaluation import run_episode as episode_loop
from vlgrasp_env.env import VLGraspClutterEnv
from vlgrasp_env.testcases import CASE_SETS, grasp_budget, list_test_cases, load_test_case

#: What each attempt records, in the order of the results file.
ATTEMPT_KEYS = (
    "rule",
    "outcome",
    "grasped",
    "target_visible",
    "grasps",
    "grasps_on_target",
    "grasps_assigned_to_target",
)
SUCCESS_BAR = 0.97
MOTION_BAR = 1.6


class ScriptedPolicy:
    """The oracle (or the random policy) as a ``NativePolicy`` that also records why each attempt ended.

    The oracle reads the env's ground truth (targets, grasp owners), so it holds the env; before each
    attempt it notes what the scene offered, and the episode loop's ``on_step`` hook adds the outcome.
    """

    def __init__(self, env: VLGraspClutterEnv, kind: str, max_clears: int | None = MAX_CLEARS) -> None:
        self.env = env
        self.kind = kind
        self.max_clears = max_clears
        self.attempts: list[dict[str, Any]] = []
        self._failed: list[tuple[np.ndarray, np.ndarray]] = []
        self._pending: dict[str, Any] = {}
        self._rng = np.random.default_rng(0)

    def reset(self, seed: int | None = None) -> None:
        self._rng = np.random.default_rng([0 if seed is None else seed, 7])
        self.attempts, self._failed, self._pending = [], [], {}

    @property
    def cleared(self) -> int:
        """Clearing grasps made so far in this episode."""
        return sum(a["rule"] == "clear" for a in self.attempts)

    def choose(self, observation: dict[str, Any]) -> tuple[int, str]:
        """The grasp index and the rule that chose it (subclasses try rules of their own first)."""
        env = self.env
        if self.kind == "oracle":
            return oracle_action(
                env, observation, self._failed, cleared=self.cleared, max_clears=self.max_clears
            )
        return int(self._rng.integers(len(env.grasp_set))), "random"

    def act(self, observation: dict[str, Any], action_mask: np.ndarray) -> int:
        env = self.env
        action, rule = self.choose(observation)
        rows = [i for i, b in enumerate(env.box_bodies) if b in env.target_bodies]
        assigned = int(np.asarray(observation["box_grasp_map"])[rows].any(axis=0).sum()) if rows else 0
        self._pending = {
            "rule": rule,
            "target_visible": bool(set(env.box_bodies.tolist()) & env.target_bodies),
            "grasps": len(env.grasp_set),
            "grasps_on_target": int(np.isin(env.grasp_owners(), list(env.target_bodies)).sum()),
            "grasps_assigned_to_target": assigned,
            "tried": (env.grasp_set.positions[action].copy(), env.grasp_set.quaternions[action].copy()),
        }
        return action

    def on_step(self, action: int, info: dict[str, Any]) -> None:
        del action
        tried = self._pending.pop("tried")
        if info["outcome"] == "failed":
            self._failed.append(tried)
        self.attempts.append({**self._pending, "outcome": info["outcome"], "grasped": info["grasped"]})


def run_episode(
    env: VLGraspClutterEnv,
    case: Any,
    seed: int,
    policy: str,
    max_grasps: int | None = None,
    max_clears: int | None = MAX_CLEARS,
) -> dict[str, Any]:
    """One episode through the project's episode loop, with the per-attempt record."""
    scripted = ScriptedPolicy(env, policy, max_clears)
    options: dict[str, Any] = {"test_case": case}
    if max_grasps is not None:
        options["max_grasps"] = max_grasps
    result = episode_loop(env, scripted, seed, options, on_step=scripted.on_step)
    attempts = [{k: a[k] for k in ATTEMPT_KEYS} for a in scripted.attempts]
    return {
        "case": case.name,
        "seed": seed,
        "success": result.success,
        "grasps": len(attempts),
        "attempts": attempts,
    }


def summarise(episodes: Sequence[dict[str, Any]]) -> dict[str, Any]:
    wins = [e for e in episodes if e["success"]]
    attempts = [a for e in episodes for a in e["attempts"]]
    on_target = [a for a in attempts if a["rule"] in ("target", "owner")]
    return {
        "episodes": len(episodes),
        "success_rate": len(wins) / len(episodes) if episodes else 0.0,
        "motions": float(np.mean([e["grasps"] for e in wins])) if wins else None,
        "attempts": len(attempts),
        "failed_attempts": sum(a["outcome"] == "failed" for a in attempts),
        "target_rule_attempts": len(on_target),
        "target_rule_success": (
            sum(a["outcome"] == "target" for a in on_target) / len(on_target) if on_target else None
        ),
        "no_grasp_on_visible_target": sum(
            a["rule"] not in ("target", "owner", "clear") and a["target_visible"] for a in attempts
        ),
        # Where the missing target grasps went: none proposed near the target's points (proposer), or
        # proposed on it but farther than d from its box centre (assignment), or the target not visible.
        "target_hidden": sum(not a["target_visible"] for a in attempts),
        "visible_target_without_proposed_grasp": sum(
            a["target_visible"] and a["grasps_on_target"] == 0 for a in attempts
        ),
        "target_grasps_not_assigned": sum(
            a["target_visible"] and a["grasps_on_target"] > 0 and a["grasps_assigned_to_target"] == 0
            for a in attempts
        ),
        "mean_grasps_per_observation": float(np.mean([a["grasps"] for a in attempts])) if attempts else None,
    }


def parse_case_sets(parser: argparse.ArgumentParser, text: str) -> dict[str, list[Path]]:
    """``--cases`` as {name: arrangement files}: shipped sets by name, folders by their name; anything else,
    or a set or folder without files, is a parser error naming it."""
    out: dict[str, list[Path]] = {}
    for item in (s.strip() for s in text.split(",") if s.strip()):
        if item in CASE_SETS:
            name, files = item, list_test_cases(item)
        elif Path(item).is_dir():
            name, files = Path(item).name, sorted(Path(item).glob("*.txt"))
        else:
            parser.error(f"--cases: {item!r} is not one of {', '.join(CASE_SETS)} nor a folder")
        if not files:
            parser.error(f"--cases: {item!r} holds no arrangement files (*.txt)")
        out[name] = files
    return out


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--cases",
        default="seen,unseen",
        help="comma-separated: seen, unseen, heavy (30 objects, 50 grasps), or folders of arrangement files "
        "(reported under the folder's name; a file of 30 objects or more gets 50 grasps)",
    )
    parser.add_argument("--runs", type=int, default=3, help="runs per arrangement (seeds 0..runs-1)")
    parser.add_argument("--robot", default="floating", choices=["floating", "ur5e"])
    parser.add_argument("--policies", default="oracle,random")
    max_clears_option(parser, MAX_CLEARS)
    parser.add_argument("--json", action="store_true", help="print the result as one JSON object")
    parser.add_argument("--out", default="oracle", help="results file name (benchmarks/results/NAME.json)")
    args = parser.parse_args(argv)
    splits = parse_case_sets(parser, args.cases)
    policies = [p.strip() for p in args.policies.split(",") if p.strip()]
    for p in policies:
        if p not in ("oracle", "random"):
            parser.error(f"--policies: {p!r} is not one of oracle, random")
    if args.runs < 1:
        parser.error(f"--runs must be >= 1, got {args.runs}")
    max_clears = parse_max_clears(parser, args.max_clears)

    result: dict[str, Any] = {
        "runs": args.runs,
        "robot": args.robot,
        "bar": {"success": SUCCESS_BAR, "motions": MOTION_BAR},
        "max_clears": max_clears,
    }
    episodes: dict[str, dict[str, list[dict[str, Any]]]] = {p: {} for p in policies}
    start = time.perf_counter()
    for split, paths in splits.items():
        env = VLGraspClutterEnv(robot=args.robot, split="unseen" if split == "unseen" else "seen")
        result["proposer"] = type(env.proposer).__name__
        cases = [load_test_case(p, env.catalog) for p in paths]
        jobs = [(policy, case, seed) for policy in policies for case in cases for seed in range(args.runs)]
        for policy, case, seed in tqdm(jobs, desc=f"{split}", file=sys.stderr):
            episode = run_episode(env, case, seed, policy, grasp_budget(case), max_clears)
            episodes[policy].setdefault(split, []).append(episode)
        env.close()
    for policy in policies:
        result[policy] = {split: summarise(eps) for split, eps in episodes[policy].items()}
        result[policy]["per_case"] = {
            f"{split}/{e['case']}": [] for split, eps in episodes[policy].items() for e in eps
        }
        for split, eps in episodes[policy].items():
            for e in eps:
                result[policy]["per_case"][f"{split}/{e['case']}"].append(
                    {
                        "seed": e["seed"],
                        "success": e["success"],
                        "grasps": e["grasps"],
                        "outcomes": [a["outcome"] for a in e["attempts"]],
                    }
                )
    if "oracle" in result:
        result["passes"] = all(
            result["oracle"][s]["success_rate"] >= SUCCESS_BAR
            and result["oracle"][s]["motions"] is not None
            and result["oracle"][s]["motions"] <= MOTION_BAR
            for s in splits
        )
    result["wall_s"] = round(time.perf_counter() - start, 1)
    path = write_result(args.out, result)
    if args.json:
        print(json.dumps(result, sort_keys=True))
    else:
        for policy in policies:
            for split in splits:
                r = result[policy][split]
                print(f"{policy:7s} {split:7s} success {r['success_rate']:.1%}  motions {r['motions']}")
        print(f"written to {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
