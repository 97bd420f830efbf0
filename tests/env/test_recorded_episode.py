"""Same seed, same episodes: episodes recorded once are replayed and must match.

A refactor of the env (world, task, observer) must not change what a seed produces. The recording is
compared up to and including the first grasp: the scene, the instruction, the boxes, the grasps and what
the first grasp did. Past a grasp that pushes objects around, the last bits of the floats decide where they
come to rest, and those can differ between machines and builds (a fresh install on an AMD EPYC played the
stage-I episode's first grasp as recorded, then its second grasp left 100 grasps where the recording left
93; the numba kernels are compiled for the host CPU).
So the whole episode is compared with a second play on the same machine instead. To re-record after a
deliberate change of behaviour: ``python -m tests.env.test_recorded_episode --record`` (and say why in
the commit).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

from vlgrasp_env.env import VLGraspClutterEnv
from vlgrasp_env.testcases import list_test_cases

RECORD = Path(__file__).resolve().parent.parent / "data" / "recorded_episodes.json"
EPISODES: list[dict[str, Any]] = [
    {"seed": 11, "options": {"stage": 1}},
    {"seed": 12, "options": {"stage": 2}},
    {"seed": 13, "options": {"test_case": "seen/00_round_a.txt"}},
]


def play(seed: int, options: dict[str, Any]) -> dict[str, Any]:
    """One episode with a seeded random valid grasp per step; what an observer of the env can see."""
    opts = dict(options)
    if "test_case" in opts:
        split, name = opts["test_case"].split("/")
        opts["test_case"] = next(p for p in list_test_cases(split) if p.name == name)
    env = VLGraspClutterEnv()
    try:
        obs, info = env.reset(seed=seed, options=opts)
        rng = np.random.default_rng(seed)
        steps = []
        done = False
        record = {
            "instruction": obs["instruction"],
            "targets": info["targets"],
            "boxes": len(obs["crops"]),
            "grasps": len(obs["grasps"]),
            "first_grasp": [round(float(v), 4) for v in obs["grasps"][0]] if len(obs["grasps"]) else [],
        }
        while not done:
            action = int(rng.choice(np.flatnonzero(env.action_masks())))
            obs, reward, terminated, truncated, info = env.step(action)
            steps.append(
                [action, round(float(reward), 5), info["outcome"], info["grasped"], len(obs["grasps"])]
            )
            done = terminated or truncated
        return {**record, "steps": steps}
    finally:
        env.close()


def test_recorded_episodes_start_exactly_as_recorded_and_replay_exactly() -> None:
    recorded = json.loads(RECORD.read_text(encoding="utf-8"))
    for spec, expected in zip(EPISODES, recorded, strict=True):
        played = play(spec["seed"], spec["options"])
        assert {**played, "steps": played["steps"][:1]} == {**expected, "steps": expected["steps"][:1]}, spec
        assert len(played["steps"]) >= 1, spec
        assert play(spec["seed"], spec["options"]) == played, spec


if __name__ == "__main__" and "--record" in sys.argv:
    from vlgrasp_env.atomic import write_json_atomic

    write_json_atomic(RECORD, [play(e["seed"], e["options"]) for e in EPISODES])
    print(f"recorded {len(EPISODES)} episodes to {RECORD}")
