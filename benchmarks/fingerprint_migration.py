"""Re-key training records, Table I results and the episode cache to the per-robot env digests.

Records written while the env had one digest for every robot carry the digest of the whole package. Where
that digest is the package's now (:func:`~vlgrasp_env.fingerprint.whole_package_fingerprint`, which hashes
the digest module as it was then), the record and its episodes were made on exactly these files, so each
is re-keyed to the digest of the robot that made them: a training record to the robot it trained with
(its ``env_robot``, else its config's ``robot``, else the floating gripper), a Table I results file to every
robot's digest, a cache folder to its row's robot. Nothing is re-keyed on trust: a record with any other
digest is listed and left as it is (its env is not this one, and its episodes must be played again).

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
from vlgrasp_env.fingerprint import env_fingerprint, env_fingerprints, whole_package_fingerprint

SHIPPED_RECORD = Path(__file__).resolve().parents[1] / "vlgrasp_agents" / "agents" / "vlg_default.json"


def rekey_record(data: Any, legacy: str) -> int:
    """Re-key, in place, every mapping inside ``data`` whose ``env_fingerprint`` is ``legacy``; a Table I
    results file's own digest becomes every robot's. Returns how many were re-keyed."""
    if isinstance(data, list):
        return sum(rekey_record(item, legacy) for item in data)
    if not isinstance(data, dict):
        return 0
    count = sum(rekey_record(value, legacy) for value in data.values())
    if data.get("env_fingerprint") != legacy:
        return count
    if data.get("benchmark") == "table1":
        del data["env_fingerprint"]
        data["env_fingerprints"] = env_fingerprints()
    else:
        config = data.get("config")
        robot = data.get("env_robot") or (config.get("robot") if isinstance(config, dict) else None)
        robot = str(robot or "floating")
        data["env_fingerprint"], data["env_robot"] = env_fingerprint(robot), robot
    return count + 1


def carries_a_whole_digest(data: Any) -> bool:
    """Whether any mapping inside ``data`` still carries a digest of the whole package (one that names
    no robot)."""
    if isinstance(data, list):
        return any(carries_a_whole_digest(item) for item in data)
    if not isinstance(data, dict):
        return False
    if data.get("env_fingerprint") is not None and "env_robot" not in data:
        return True
    return any(carries_a_whole_digest(value) for value in data.values())


def migrate_records(files: Sequence[Path], legacy: str, dry_run: bool) -> tuple[list[Path], list[Path]]:
    """Re-key the JSON files that carry ``legacy``; returns (re-keyed, carrying another whole digest)."""
    changed, foreign = [], []
    for path in files:
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, json.JSONDecodeError):
            continue  # not a record
        if rekey_record(data, legacy):
            changed.append(path)
            if not dry_run:
                write_json_atomic(path, data)
        elif carries_a_whole_digest(data):
            foreign.append(path)
    return changed, foreign


def migrate_cache(cache: Path, legacy: str, dry_run: bool) -> tuple[list[tuple[Path, Path]], list[Path]]:
    """Rename ``cache/<row>/<policy>/env-<legacy>`` to its row's robot's digest; returns (renamed, left:
    unknown rows or a target that exists already)."""
    renamed, left = [], []
    for folder in sorted(cache.glob(f"*/*/env-{legacy[:12]}")):
        row = BY_KEY.get(folder.parent.parent.name)
        target = None if row is None else folder.with_name("env-" + env_fingerprint(row_robot(row))[:12])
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
    legacy = whole_package_fingerprint()
    files = [SHIPPED_RECORD, RESULTS / "table1.json"]
    files += [path for folder in args.records if folder.is_dir() for path in sorted(folder.rglob("*.json"))]
    changed, foreign = migrate_records([path for path in files if path.is_file()], legacy, args.dry_run)
    renamed, left = migrate_cache(args.cache, legacy, args.dry_run) if args.cache.is_dir() else ([], [])
    verb = "would re-key" if args.dry_run else "re-keyed"
    print(f"whole-package digest of these files: {legacy[:12]}")
    print(f"{verb} {len(changed)} record(s) and {len(renamed)} cache folder(s)")
    for path in changed:
        print(f"  record {path}")
    for before, after in renamed:
        print(f"  cache {before} -> {after.name}")
    for path in foreign:
        print(f"  left: {path} (made on other files: its episodes must be played again)")
    for folder in left:
        print(f"  left: {folder} (no such row, or its robot's folder exists)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
