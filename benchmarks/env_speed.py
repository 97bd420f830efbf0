"""Environment speed: median reset and step times and physics steps per grasp, for both robots.

    python -m benchmarks.env_speed --json

A step is one grasp attempt, the settling after it and the next observation (renders, point cloud,
grasp proposal, boxes and crops); ``step_split_s`` gives the median of each part (grasp, settle, observe,
and observe's render, cloud, propose and boxes), with the load average beside them. Episodes use a
uniformly random valid grasp, seeds 0..episodes-1, in stage I (8 objects) and stage II (15 objects).
Timings are wall-clock medians on this machine; they move with the load of other processes, so compare
them only within one run.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Sequence
from typing import Any

import numpy as np
from tqdm import tqdm

from benchmarks.common import write_result
from vlgrasp_env.env import VLGraspClutterEnv
from vlgrasp_env.rollout import Transition, rollout

BARS = {"floating": {"step_s": 0.35, "reset_s": 1.0}, "ur5e": {"step_s": 1.0}}


def _median(values: Sequence[float]) -> float | None:
    return float(np.median(values)) if len(values) else None


def measure(robot: str, episodes: int, stages: Sequence[int]) -> dict[str, Any]:
    env = VLGraspClutterEnv(robot=robot)
    resets: dict[int, list[float]] = {s: [] for s in stages}
    steps: list[float] = []
    # a step = grasp + settle + observe; observe = render + cloud + propose + boxes (crops, map)
    split: dict[str, list[float]] = {
        key: [] for key in ("grasp_s", "settle_s", "observe_s", "render_s", "cloud_s", "propose_s", "boxes_s")
    }
    grasp_steps: list[int] = []
    settle_steps: list[int] = []
    env.reset(seed=10_000)  # warm-up: URDF cache, first imports
    jobs = [(s, e) for s in stages for e in range(episodes)]
    for stage, seed in tqdm(jobs, desc=robot, file=sys.stderr):
        rng = np.random.default_rng(seed)
        chosen = [0.0]  # when the last action was chosen: a step's time runs from there

        def act(_obs: Any, _mask: Any, rng: np.random.Generator = rng, chosen: list[float] = chosen) -> int:
            action = int(rng.integers(len(env.grasp_set)))
            chosen[0] = time.perf_counter()
            return action

        def record(step: Transition, chosen: list[float] = chosen) -> None:
            steps.append(time.perf_counter() - chosen[0])
            for key in split:
                split[key].append(env.last_timings[key])
            grasp_steps.append(int(step.info["physics_steps"]))
            settle_steps.append(int(step.info["settle_steps"]))

        played = rollout(env, act, seed=seed, options={"stage": stage}, on_step=record)
        resets[stage].append(played.timings["reset_s"])
    env.close()
    all_resets = [v for values in resets.values() for v in values]
    return {
        "reset_s": _median(all_resets),
        "reset_s_by_stage": {str(s): _median(v) for s, v in resets.items()},
        "step_s": _median(steps),
        "step_split_s": {k: _median(v) for k, v in split.items()},
        "physics_steps_per_grasp": _median(grasp_steps),
        "settle_steps_per_grasp": _median(settle_steps),
        "resets": len(all_resets),
        "steps": len(steps),
    }


def render_costs(repeats: int = 7) -> dict[str, Any]:
    """Median render time per camera on a 15-object stage-II scene (the views' share of a step)."""
    from vlgrasp_env import camera as cam

    env = VLGraspClutterEnv()
    env.reset(seed=0, options={"stage": 2})
    out: dict[str, Any] = {}
    for camera in [*env.cloud_cameras, env.frame_camera]:
        times = []
        for _ in range(repeats):
            t = time.perf_counter()
            cam.render(camera, env.sim)
            times.append(time.perf_counter() - t)
        out[f"{camera.name}_{camera.width}x{camera.height}_ms"] = round(1000 * float(np.median(times)), 1)
    cloud = env.point_cloud
    times = []
    for _ in range(3):
        t = time.perf_counter()
        env.proposer.propose(cloud, env.workspace, np.random.default_rng(0))
        times.append(time.perf_counter() - t)
    out["proposer_ms"] = round(1000 * float(np.median(times)), 1)
    out["cloud_points"] = len(cloud)
    env.close()
    return out


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=6, help="episodes per stage and robot")
    parser.add_argument("--robots", default="floating,ur5e")
    parser.add_argument("--json", action="store_true", help="print the result as one JSON object")
    args = parser.parse_args(argv)
    robots = [r.strip() for r in args.robots.split(",") if r.strip()]
    for r in robots:
        if r not in BARS:
            parser.error(f"--robots: {r!r} is not one of {', '.join(BARS)}")
    if args.episodes < 1:
        parser.error(f"--episodes must be >= 1, got {args.episodes}")
    result: dict[str, Any] = {
        "episodes_per_stage": args.episodes,
        "bars": BARS,
        "observe_parts": render_costs(),
    }
    for robot in robots:
        r = measure(robot, args.episodes, (1, 2))
        r["meets_bars"] = all(r[key] is not None and r[key] <= bar for key, bar in BARS[robot].items())
        result[robot] = r
    try:
        result["load_average_1min"] = round(__import__("os").getloadavg()[0], 2)
    except OSError:
        result["load_average_1min"] = None
    path = write_result("env_speed", result)
    if args.json:
        print(json.dumps(result, sort_keys=True))
    else:
        for robot in robots:
            r = result[robot]
            print(
                f"{robot:8s} reset {r['reset_s']:.3f} s  step {r['step_s']:.3f} s  "
                f"physics steps/grasp {r['physics_steps_per_grasp']}  meets bars: {r['meets_bars']}"
            )
        print(f"written to {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
