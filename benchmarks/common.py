"""What every benchmark shares: where results go and how they are written."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from vlgrasp_env.atomic import write_json_atomic

RESULTS = Path(__file__).resolve().parent / "results"


def write_result(name: str, result: dict[str, Any]) -> Path:
    """Write ``benchmarks/results/<name>.json`` atomically (sorted keys, so diffs stay small)."""
    return write_json_atomic(RESULTS / f"{name}.json", result, indent=2, sort_keys=True)
