"""Re-key training records, Table I results and the episode cache to the per-robot env digests.

Records written while the env had one digest for every robot carry the digest of the whole package. Where
that digest is the package's now with the files changed since as they were then
(:func:`~vlgrasp_env.fingerprint.whole_package_fingerprint`), every other file is as it was, so a record of
a robot whose own digest covers none of the changed files
(:func:`~vlgrasp_env.fingerprint.robots_unchanged_since_whole_package`: the floating gripper) holds
episodes of the env as it is now and is re-keyed to that robot's digest: a training record to the robot it
trained with (its ``env_robot``, else its config's ``robot``, else the floating gripper), a Table I results
file to those robots' digests, a cache folder to its row's robot. Nothing is re-keyed on trust: a record
with any other digest, or of another robot (the UR5e's module changed), is listed and left as it is (its
episodes must be played again).

    python -m benchmarks.fingerprint_migration --dry-run    # what it would change
    python -m benchmarks.fingerprint_migration              # runs/table1-train, runs/table1-cache, ...
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from benchmarks.table1 import BY_KEY, RESULTS, row_robot
from vlgrasp_env.atomic import write_json_atomic
from vlgrasp_env.fingerprint import (
    env_fingerprint,
    robots_unchanged_since_whole_package,
    whole_package_fingerprint,
)

SHIPPED_RECORD = Path(__file__).resolve().parents[1] / "vlgrasp_agents" / "agents" / "vlg_default.json"


def rekey_record(data: Any, legacy: str, robots: Sequence[str]) -> int:
    """Re-key, in place, every mapping inside ``data`` whose ``env_fingerprint`` is ``legacy`` and whose
    robot is one of ``robots``; a Table I results file's own digest becomes those robots' digests (its
    other robots' rows are then not comparable, and are played again). Returns how many were re-keyed."""
    if isinstance(data, list):
        return sum(rekey_record(item, legacy, robots) for item in data)
    if not isinstance(data, dict):
        return 0
    count = sum(rekey_record(value, legacy, robots) for value in data.values())
    if data.get("env_fingerprint") != legacy:
        return count
    if data.get("benchmark") == "table1":
        del data["env_fingerprint"]
        data["env_fingerprints"] = {robot: env_fingerprint(robot) for robot in robots}
        return count + 1
    config = data.get("config")
    robot = data.get("env_robot") or (config.get("robot") if isinstance(config, dict) else None)
    robot = str(robot or "floating")
    if robot not in robots:
        return count
    data["env_fingerprint"], data["env_robot"] = env_fingerprint(robot), robot
    return count + 1


def carries_a_whole_digest(data: Any, legacy: str) -> bool:
    """Whether any mapping inside ``data`` still carries a digest of the whole package: ``legacy`` (of a
    robot whose files changed), or one that names no robot."""
    if isinstance(data, list):
        return any(carries_a_whole_digest(item, legacy) for item in data)
    if not isinstance(data, dict):
        return False
    digest = data.get("env_fingerprint")
    if digest is not None and (digest == legacy or "env_robot" not in data):
        return True
    return any(carries_a_whole_digest(value, legacy) for value in data.values())


def migrate_records(
    files: Sequence[Path], legacy: str, robots: Sequence[str], dry_run: bool
) -> tuple[list[Path], list[Path]]:
    """Re-key the JSON files that carry ``legacy`` for one of ``robots``; returns (re-keyed, still
    carrying a whole-package digest: another one, or of another robot)."""
    changed, foreign = [], []
    for path in files:
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, json.JSONDecodeError):
            continue  # not a record
        if rekey_record(data, legacy, robots):
            changed.append(path)
            if not dry_run:
                write_json_atomic(path, data)
        if carries_a_whole_digest(data, legacy):
            foreign.append(path)
    return changed, foreign


def migrate_cache(
    cache: Path, legacy: str, robots: Sequence[str], dry_run: bool
) -> tuple[list[tuple[Path, Path]], list[Path]]:
    """Rename ``cache/<row>/<policy>/env-<legacy>`` to its row's robot's digest where that robot is one
    of ``robots``; returns (renamed, left: unknown rows, other robots, or a target that exists already)."""
    renamed, left = [], []
    for folder in sorted(cache.glob(f"*/*/env-{legacy[:12]}")):
        row = BY_KEY.get(folder.parent.parent.name)
        robot = None if row is None else row_robot(row)
        target = None if robot not in robots else folder.with_name("env-" + env_fingerprint(str(robot))[:12])
        if target is None or target.exists():
            left.append(folder)
            continue
        renamed.append((folder, target))
        if not dry_run:
            folder.rename(target)
    return renamed, left


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--records",
        nargs="*",
        type=Path,
        default=[Path("runs/table1-train")],
        help="folders whose JSON records (training summaries, policy records) to re-key, recursively",
    )
    parser.add_argument("--cache", type=Path, default=Path("runs/table1-cache"), help="Table I's cache")
    parser.add_argument("--dry-run", action="store_true", help="list what would change; change nothing")
    args = parser.parse_args(argv)
    legacy, robots = whole_package_fingerprint(), robots_unchanged_since_whole_package()
    files = [SHIPPED_RECORD, RESULTS / "table1.json"]
    files += [path for folder in args.records if folder.is_dir() for path in sorted(folder.rglob("*.json"))]
    records = [path for path in files if path.is_file()]
    changed, foreign = migrate_records(records, legacy, robots, args.dry_run)
    renamed, left = (
        migrate_cache(args.cache, legacy, robots, args.dry_run) if args.cache.is_dir() else ([], [])
    )
    verb = "would re-key" if args.dry_run else "re-keyed"
    print(f"whole-package digest of these files: {legacy[:12]}; robots re-keyed: {', '.join(robots)}")
    print(f"{verb} {len(changed)} record(s) and {len(renamed)} cache folder(s)")
    for path in changed:
        print(f"  record {path}")
    for before, after in renamed:
        print(f"  cache {before} -> {after.name}")
    for path in foreign:
        print(f"  left: {path} (made on other files, or by a robot whose files changed: play it again)")
    for folder in left:
        print(f"  left: {folder} (no such row, a robot whose files changed, or its folder exists)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
