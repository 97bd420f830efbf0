"""Records and caches keyed by the whole package's digest are re-keyed per robot, and only those."""

from __future__ import annotations

import json
from pathlib import Path

from benchmarks.fingerprint_migration import migrate_cache, migrate_records
from vlgrasp_env.fingerprint import env_fingerprint, env_fingerprints

OLD = "a" * 64
BOTH = ("floating", "ur5e")


def test_records_made_on_these_files_are_re_keyed_to_their_robot_and_others_are_left(tmp_path: Path) -> None:
    summary = tmp_path / "run" / "summary.json"
    summary.parent.mkdir()
    summary.write_text(json.dumps({"config": {"robot": "ur5e"}, "env_fingerprint": OLD}), encoding="utf-8")
    table = tmp_path / "table1.json"
    rows = {"ours": {"training": {"env_fingerprint": OLD, "wall_s": 1.0}}}
    table.write_text(
        json.dumps({"benchmark": "table1", "env_fingerprint": OLD, "rows": rows}), encoding="utf-8"
    )
    other = tmp_path / "other.json"
    other.write_text(json.dumps({"env_fingerprint": "b" * 64}), encoding="utf-8")
    (tmp_path / "broken.json").write_text("{", encoding="utf-8")
    files = [summary, table, other, tmp_path / "broken.json"]
    assert migrate_records(files, OLD, BOTH, dry_run=True) == ([summary, table], [other])
    assert (
        json.loads(summary.read_text(encoding="utf-8"))["env_fingerprint"] == OLD
    )  # a dry run changes nothing
    migrate_records(files, OLD, BOTH, dry_run=False)
    run = json.loads(summary.read_text(encoding="utf-8"))
    assert run["env_fingerprint"] == env_fingerprint("ur5e") and run["env_robot"] == "ur5e"
    result = json.loads(table.read_text(encoding="utf-8"))
    assert "env_fingerprint" not in result and result["env_fingerprints"] == env_fingerprints()
    training = result["rows"]["ours"]["training"]
    assert training["env_fingerprint"] == env_fingerprint("floating") and training["env_robot"] == "floating"
    assert json.loads(other.read_text(encoding="utf-8")) == {"env_fingerprint": "b" * 64}
    assert migrate_records(files, OLD, BOTH, dry_run=False) == ([], [other])  # once is enough


def test_cache_folders_move_to_their_rows_robot_and_never_over_another(tmp_path: Path) -> None:
    floating = tmp_path / "ours" / "policy-x" / f"env-{OLD[:12]}"
    arm = tmp_path / "ours-ur5e" / "policy-x" / f"env-{OLD[:12]}"
    unknown = tmp_path / "no-such-row" / "policy-x" / f"env-{OLD[:12]}"
    for folder in (floating, arm, unknown):
        (folder / "train").mkdir(parents=True)
        (folder / "train" / "episode.json").write_text("{}", encoding="utf-8")
    taken = tmp_path / "clip-grounding" / "encoder-y"
    (taken / f"env-{OLD[:12]}").mkdir(parents=True)
    (taken / ("env-" + env_fingerprint("floating")[:12])).mkdir()
    renamed, left = migrate_cache(tmp_path, OLD, BOTH, dry_run=False)
    assert sorted(after.parent.parent.name for _, after in renamed) == ["ours", "ours-ur5e"]
    moved = floating.with_name("env-" + env_fingerprint("floating")[:12])
    assert (moved / "train" / "episode.json").is_file() and not floating.exists()
    assert arm.with_name("env-" + env_fingerprint("ur5e")[:12]).is_dir()
    assert sorted(left) == sorted([taken / f"env-{OLD[:12]}", unknown])


def test_a_robot_whose_files_changed_keeps_its_old_digest_and_its_cache(tmp_path: Path) -> None:
    arm_run = tmp_path / "arm.json"
    arm_run.write_text(json.dumps({"env_fingerprint": OLD, "env_robot": "ur5e"}), encoding="utf-8")
    table = tmp_path / "table1.json"
    table.write_text(json.dumps({"benchmark": "table1", "env_fingerprint": OLD}), encoding="utf-8")
    assert migrate_records([arm_run, table], OLD, ("floating",), dry_run=False) == ([table], [arm_run])
    result = json.loads(table.read_text(encoding="utf-8"))
    assert result["env_fingerprints"] == {"floating": env_fingerprint("floating")}  # UR5e rows: replayed
    arm = tmp_path / "cache" / "ours-ur5e" / "policy-x" / f"env-{OLD[:12]}"
    arm.mkdir(parents=True)
    assert migrate_cache(tmp_path / "cache", OLD, ("floating",), dry_run=False) == ([], [arm])
