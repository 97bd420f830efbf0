"""Same seed, same episodes, on any CPU: episodes recorded once are replayed and must match whole.

A refactor of the env (world, task, observer) must not change what a seed produces, and neither may the
machine. Episodes used to part ways between CPUs after a grasp that pushed a pile: OpenBLAS picks a
kernel per CPU type, and the matrix products of the cloud and the proposer rounded differently
(``OPENBLAS_CORETYPE=Sandybridge`` reproduced it here). The observation path now computes them in a fixed
order (:mod:`vlgrasp_env.fixed_order`), so the whole recording is compared, and a second test replays it
with another BLAS core, numba compiled for a generic CPU and numpy's AVX2/FMA routines turned off. To
re-record after a deliberate change of behaviour: ``python -m tests.env.test_recorded_episode --record``
(and say why in the commit).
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


def test_recorded_episodes_replay_exactly_as_recorded() -> None:
    recorded = json.loads(RECORD.read_text(encoding="utf-8"))
    for spec, expected in zip(EPISODES, recorded, strict=True):
        played = play(spec["seed"], spec["options"])
        assert played == expected, spec
        assert len(played["steps"]) >= 2, spec  # past a grasp that moved the pile


#: What another machine may differ in: OpenBLAS's kernel, numba's target CPU, numpy's SIMD routines.
OTHER_CPU = {
    "OPENBLAS_CORETYPE": "Prescott",
    "NUMBA_CPU_NAME": "generic",
    "NPY_DISABLE_CPU_FEATURES": "X86_V3",
    "ATEN_CPU_CAPABILITY": "default",
    "OMP_NUM_THREADS": "1",
}


def test_recorded_episodes_replay_exactly_as_another_cpu(tmp_path: Path) -> None:
    import os
    import subprocess

    environment = {**os.environ, **OTHER_CPU, "NUMBA_CACHE_DIR": str(tmp_path / "numba")}
    out = tmp_path / "played.json"
    code = (
        "import json, sys\n"
        "from tests.env.test_recorded_episode import EPISODES, play\n"
        "json.dump([play(e['seed'], e['options']) for e in EPISODES], open(sys.argv[1], 'w'))\n"
    )
    root = Path(__file__).resolve().parents[2]
    done = subprocess.run(
        [sys.executable, "-c", code, str(out)], cwd=root, env=environment, capture_output=True, text=True
    )
    assert done.returncode == 0, done.stderr[-2000:]
    assert json.loads(out.read_text()) == json.loads(RECORD.read_text(encoding="utf-8"))


if __name__ == "__main__" and "--record" in sys.argv:
    from vlgrasp_env.atomic import write_json_atomic

    write_json_atomic(RECORD, [play(e["seed"], e["options"]) for e in EPISODES])
    print(f"recorded {len(EPISODES)} episodes to {RECORD}")
