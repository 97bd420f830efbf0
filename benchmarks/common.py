"""What every benchmark shares: where results go and how they are written."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from vlgrasp_env.atomic import strict_json_value, write_json_atomic

RESULTS = Path(__file__).resolve().parent / "results"


def write_result(name: str, result: dict[str, Any]) -> Path:
    """Write ``benchmarks/results/<name>.json`` atomically (sorted keys, so diffs stay small)."""
    return write_json_atomic(RESULTS / f"{name}.json", result, indent=2, sort_keys=True)


def publish(name: str, result: dict[str, Any], as_json: bool) -> Path:
    """Write the result, then print it: one strict JSON line with ``--json`` (NaN as ``null``, like the file),
    else one ``key value`` line each."""
    path = write_result(name, result)
    if as_json:
        print(json.dumps(strict_json_value(result), sort_keys=True, allow_nan=False))
    else:
        width = max(map(len, result), default=0) + 2
        for key, value in result.items():
            print(f"{key:{width}s} {value}")
        print(f"written to {path}")
    return path


def parse_splits(
    parser: argparse.ArgumentParser, text: str, allowed: tuple[str, ...] = ("seen", "unseen")
) -> list[str]:
    """``--cases seen,unseen`` as a list; anything else is a parser error naming it."""
    splits = [s.strip() for s in text.split(",") if s.strip()]
    for split in splits:
        if split not in allowed:
            parser.error(f"--cases: {split!r} is not one of {', '.join(allowed)}")
    return splits


def max_clears_option(parser: argparse.ArgumentParser, default: int) -> None:
    """``--max-clears N``: the scripted oracle's clearing grasps per episode (-1: no limit)."""
    parser.add_argument(
        "--max-clears",
        type=int,
        default=default,
        help=f"the oracle's clearing grasps per episode (default {default}; -1: no limit)",
    )


def parse_max_clears(parser: argparse.ArgumentParser, value: int) -> int | None:
    """The ``--max-clears`` value as ``oracle_action`` takes it (None: no limit); below -1 is an error."""
    if value < -1:
        parser.error(f"--max-clears must be >= 0, or -1 for no limit, got {value}")
    return None if value == -1 else value


def seed_mean_std(
    seeds: dict[str, Any], measure: str, split: str, scale: float, digits: int, unit: str = ""
) -> str:
    """One measure of a Table I row's ``seeds`` block as "mean ± std" ("mean" with one seed, "-" with
    none)."""
    mean, std = seeds[f"{measure}_mean"][split], seeds[f"{measure}_std"][split]
    if mean is None:
        return "-"
    text = f"{scale * mean:.{digits}f}{unit}"
    return text if std is None else f"{text} ± {scale * std:.{digits}f}{unit}"
