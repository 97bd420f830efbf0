"""Same seed, same episodes, on any CPU and at the same env version: episodes recorded once are replayed
and must match whole.

This is what keeps :data:`vlgrasp_env.fingerprint.ENV_VERSION` honest: cached episodes and Table I's rows
are keyed by that version, not by the env's source, so a refactor keeps them, and a change of behaviour
must raise the version. Each step's observation arrays are compared bit for bit (through a digest), with
a readable summary beside them, for both robots; the object catalog's and the arrangements' digests are
compared too, since an object that these episodes do not meet changes others. When the env plays
differently on purpose: raise ``ENV_VERSION`` (or the robot's entry in ``ROBOT_VERSIONS`` when only its
episodes change), re-record with ``python -m tests.env.test_recorded_episode --record`` and say why in
the commit. A recording of another version fails too, so neither step can be forgotten.

Episodes used to part ways between CPUs after a grasp that pushed a pile: OpenBLAS picks a kernel per CPU
type, and the matrix products of the cloud and the proposer rounded differently
(``OPENBLAS_CORETYPE=Sandybridge`` reproduced it here). The observation path now computes them in a fixed
order (:mod:`vlgrasp_env.fixed_order`), and a second test replays the recording with another BLAS core,
numba compiled for a generic CPU and numpy's AVX2/FMA routines turned off.
"""

from __future__ import annotations

import hashlib
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

from vlgrasp_env import fingerprint
from vlgrasp_env.env import VLGraspClutterEnv
from vlgrasp_env.testcases import list_test_cases

RECORD = Path(__file__).resolve().parent.parent / "data" / "recorded_episodes.json"
EPISODES: list[dict[str, Any]] = [
    {"robot": "floating", "seed": 11, "options": {"stage": 1}},
    {"robot": "floating", "seed": 12, "options": {"stage": 2}},
    {"robot": "floating", "seed": 13, "options": {"test_case": "seen/00_round_a.txt"}},
    {"robot": "ur5e", "seed": 14, "options": {"stage": 2}},
]


def _observation_digest(obs: dict[str, Any], reward: float = 0.0) -> str:
    """SHA-256 of every value of an observation (arrays: dtype, shape and bytes) and the reward's bits."""
    digest = hashlib.sha256(np.float64(reward).tobytes())
    for key in sorted(obs):
        value = obs[key]
        digest.update(key.encode() + b"\0")
        if isinstance(value, np.ndarray):
            digest.update(f"{value.dtype} {value.shape}".encode() + np.ascontiguousarray(value).tobytes())
        else:
            digest.update(repr(value).encode())
    return digest.hexdigest()[:16]


def play(seed: int, options: dict[str, Any], robot: str = "floating") -> dict[str, Any]:
    """One episode with a seeded random valid grasp per step: a readable summary of what an observer of
    the env sees, and a digest of each observation's exact arrays."""
    opts = dict(options)
    if "test_case" in opts:
        split, name = opts["test_case"].split("/")
        opts["test_case"] = next(p for p in list_test_cases(split) if p.name == name)
    env = VLGraspClutterEnv(robot=robot)
    try:
        obs, info = env.reset(seed=seed, options=opts)
        rng = np.random.default_rng(seed)
        steps = []
        done = False
        record = {
            "robot": robot,
            "instruction": obs["instruction"],
            "targets": info["targets"],
            "boxes": len(obs["crops"]),
            "grasps": len(obs["grasps"]),
            "first_grasp": [round(float(v), 4) for v in obs["grasps"][0]] if len(obs["grasps"]) else [],
        }
        digests = [_observation_digest(obs)]
        while not done:
            action = int(rng.choice(np.flatnonzero(env.action_masks())))
            obs, reward, terminated, truncated, info = env.step(action)
            steps.append(
                [action, round(float(reward), 5), info["outcome"], info["grasped"], len(obs["grasps"])]
            )
            digests.append(_observation_digest(obs, float(reward)))
            done = terminated or truncated
        return {**record, "steps": steps, "observations": digests}
    finally:
        env.close()


def play_all() -> list[dict[str, Any]]:
    return [play(e["seed"], e["options"], e["robot"]) for e in EPISODES]


def recording() -> dict[str, Any]:
    """What the recording file holds: the versions it was made at, the digests of what the env is built
    from, and the episodes."""
    return {
        "env_version": fingerprint.ENV_VERSION,
        "robot_versions": dict(fingerprint.ROBOT_VERSIONS),
        "catalog_digest": fingerprint.catalog_digest(),
        "arrangements_digest": fingerprint.arrangements_digest(),
        "episodes": play_all(),
    }


def _recorded() -> dict[str, Any]:
    return dict(json.loads(RECORD.read_text(encoding="utf-8")))


BUMP = (
    "if the change of behaviour is meant, raise ENV_VERSION in vlgrasp_env/fingerprint.py (or the robot's "
    "entry in ROBOT_VERSIONS when only its episodes differ) and re-record: "
    "python -m tests.env.test_recorded_episode --record"
)


def test_the_recording_is_of_the_declared_env_version() -> None:
    recorded = _recorded()
    assert (recorded["env_version"], recorded["robot_versions"]) == (
        fingerprint.ENV_VERSION,
        fingerprint.ROBOT_VERSIONS,
    ), "the env version was raised: re-record (python -m tests.env.test_recorded_episode --record)"


def test_the_catalog_and_arrangements_are_those_recorded() -> None:
    recorded = _recorded()
    assert recorded["catalog_digest"] == fingerprint.catalog_digest(), f"the object catalog changed; {BUMP}"
    assert recorded["arrangements_digest"] == fingerprint.arrangements_digest(), (
        f"an arrangement changed; {BUMP}"
    )


def test_recorded_episodes_replay_exactly_as_recorded() -> None:
    for spec, expected in zip(EPISODES, _recorded()["episodes"], strict=True):
        played = play(spec["seed"], spec["options"], spec["robot"])
        assert played == expected, f"{spec} plays otherwise than recorded; {BUMP}"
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
        "from tests.env.test_recorded_episode import play_all\n"
        "json.dump(play_all(), open(sys.argv[1], 'w'))\n"
    )
    root = Path(__file__).resolve().parents[2]
    done = subprocess.run(
        [sys.executable, "-c", code, str(out)], cwd=root, env=environment, capture_output=True, text=True
    )
    assert done.returncode == 0, done.stderr[-2000:]
    assert json.loads(out.read_text()) == _recorded()["episodes"]


if __name__ == "__main__" and "--record" in sys.argv:
    from vlgrasp_env.atomic import write_json_atomic

    write_json_atomic(RECORD, recording())
    print(f"recorded {len(EPISODES)} episodes to {RECORD}")
