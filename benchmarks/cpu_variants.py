"""Do episodes and trainings depend on the CPU? Each part played again as other CPUs would play it.

    python -m benchmarks.cpu_variants --json                 # episodes and a short training
    python -m benchmarks.cpu_variants --json --part episodes # in any checkout (a worktree of an old commit)

One machine stands in for others by environment variables read when the libraries load: OpenBLAS's kernel
(``OPENBLAS_CORETYPE``), numba's target CPU (``NUMBA_CPU_NAME``), numpy's SIMD level
(``NPY_DISABLE_CPU_FEATURES``), torch's capability (``ATEN_CPU_CAPABILITY``) and MKL's code path
(``MKL_CBWR``). *Episodes*: the recorded episodes of ``tests/env/test_recorded_episode.py`` played whole in
a fresh process per variant, compared with the default one's (first differing episode and step).
*Training*: a 6-episode smoke run through ``train()`` (which, unlike ``vlgrasp train``, pins nothing) per
variant, compared by the SHA-256 of its ``episodes.csv`` and of its final weights.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from benchmarks.common import publish

ROOT = Path(__file__).resolve().parent.parent
PINNED_NAMES = (
    "MKL_CBWR",
    "ATEN_CPU_CAPABILITY",
    "OPENBLAS_CORETYPE",
    "NUMBA_CPU_NAME",
    "NPY_DISABLE_CPU_FEATURES",
)
EPISODE_VARIANTS: dict[str, dict[str, str]] = {
    "default": {},
    "openblas-sandybridge": {"OPENBLAS_CORETYPE": "Sandybridge"},
    "openblas-prescott": {"OPENBLAS_CORETYPE": "Prescott"},
    "numba-generic": {"NUMBA_CPU_NAME": "generic"},
    "numpy-no-avx2": {"NPY_DISABLE_CPU_FEATURES": "X86_V3"},
}
TRAINING_VARIANTS: dict[str, dict[str, str]] = {
    "default": {},
    "mkl-avx2": {"MKL_CBWR": "AVX2"},
    "aten-default": {"ATEN_CPU_CAPABILITY": "default"},
    "pinned (vlgrasp train)": {"MKL_CBWR": "AVX2", "ATEN_CPU_CAPABILITY": "avx2"},
}
PLAY = (
    "import json, sys\n"
    "from tests.env.test_recorded_episode import EPISODES, play\n"
    "json.dump([play(e['seed'], e['options']) for e in EPISODES], open(sys.argv[1], 'w'))\n"
)
TRAIN = (
    "import hashlib, json, sys, torch\n"
    "from vlgrasp_agents.training import load_config, train\n"
    "run = train(load_config('smoke', stage1_episodes=3, stage2_episodes=3), sys.argv[2], progress=False)\n"
    "state = torch.load(run / 'final_policy.pt', weights_only=False)['state_dict']\n"
    "weights = hashlib.sha256(b''.join(v.numpy().tobytes() for v in state.values())).hexdigest()\n"
    "log = hashlib.sha256((run / 'episodes.csv').read_bytes()).hexdigest()\n"
    "json.dump({'episodes_csv': log[:16], 'weights': weights[:16]}, open(sys.argv[1], 'w'))\n"
)


def _run(code: str, variant: dict[str, str], folder: Path, *args: str) -> Any:
    env = {k: v for k, v in os.environ.items() if k not in PINNED_NAMES}
    env.update(variant, NUMBA_CACHE_DIR=str(folder / "numba"), HF_HUB_OFFLINE="1", PYTHONPATH=str(ROOT))
    out = folder / "out.json"
    done = subprocess.run(
        [sys.executable, "-c", code, str(out), *args], cwd=ROOT, env=env, capture_output=True, text=True
    )
    if done.returncode != 0:
        raise RuntimeError(f"variant {variant} failed:\n{done.stderr[-2000:]}")
    return json.loads(out.read_text())


def _first_difference(a: list[dict[str, Any]], b: list[dict[str, Any]]) -> str | None:
    """Where two plays of the recorded episodes first part ways (None: nowhere)."""
    for number, (x, y) in enumerate(zip(a, b, strict=True)):
        for step, (s, t) in enumerate(zip(x["steps"], y["steps"], strict=False)):
            if s != t:
                return f"episode {number}, step {step + 1}: {s} against {t}"
        if x != y:
            return f"episode {number}: the reset observation or the number of steps"
    return None


def episodes() -> dict[str, Any]:
    with tempfile.TemporaryDirectory() as tmp:
        played = {name: _run(PLAY, env, Path(tmp)) for name, env in EPISODE_VARIANTS.items()}
    base = played["default"]
    return {
        name: {"identical": run == base, "first_difference": _first_difference(base, run)}
        for name, run in played.items()
    }


def training() -> dict[str, Any]:
    out = {}
    for name, env in TRAINING_VARIANTS.items():
        with tempfile.TemporaryDirectory() as tmp:
            out[name] = _run(TRAIN, env, Path(tmp), str(Path(tmp) / "run"))
    base = out["default"]
    for row in out.values():
        row["same_weights_as_default"] = row["weights"] == base["weights"]
        row["same_episodes_as_default"] = row["episodes_csv"] == base["episodes_csv"]
    return out


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--part", choices=("all", "episodes", "training"), default="all")
    parser.add_argument("--json", action="store_true", help="print the result as one JSON object")
    parser.add_argument("--out", default="cpu_variants", help="results file name (benchmarks/results/)")
    args = parser.parse_args(argv)
    result: dict[str, Any] = {"benchmark": "cpu_variants"}
    if args.part in ("all", "episodes"):
        result["episodes"] = episodes()
    if args.part in ("all", "training"):
        result["training"] = training()
    result["load_average_1min"] = round(os.getloadavg()[0], 2)
    publish(args.out, result, args.json)
    return 0


if __name__ == "__main__":
    sys.exit(main())
